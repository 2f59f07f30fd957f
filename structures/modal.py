"""Generalized (modal) mass, stiffness and damping for the mode shapes the aerodynamics use.

Coordinates and units (docs/structures.md): the deflection is z = L * sum_n h_n(x, eta) q_n(t)
with z upward [m], L the reference length (root semichord) [m], h_n [L] the mode shapes handed
to ``aero`` and q_n dimensionless. Then

    M_mn = integral of m (L h_m)(L h_n) dA   [kg m^2]      (half wing, or per unit span in 2-D)
    K_mn                                      [N m]
    C_mn                                      [N m s]

and the flutter equation (docs/flutter.md §1) is [M s^2 + C s + K + q_dyn S L A(p)] q = 0.

Damping is given either as viscous matrices or built from structural damping g or damping
ratios zeta through one of the ``DAMPING_BASES`` (``with_damping``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg


class StructureError(ValueError):
    """A structural model or input that breaks a stated rule; the message names the field."""


#: Relative tolerance of the symmetry and definiteness checks (to the largest |entry|).
SYMMETRY_RTOL = 1e-10
DEFINITENESS_RTOL = 1e-10


@dataclass(frozen=True, eq=False)
class ModalModel:
    """Generalized mass, stiffness and damping of a set of mode shapes.

    Parameters
    ----------
    M : array, shape (n, n)
        Generalized mass [kg m^2], symmetric positive definite.
    K : array, shape (n, n)
        Generalized stiffness [N m], symmetric positive semidefinite.
    C : array, shape (n, n), optional
        Viscous generalized damping [N m s]; zero when omitted. Symmetric positive
        semidefinite.
    names : sequence of str, length n
        Mode names (unique).
    shapes : sequence of modes, length n, optional
        The mode shapes h_n(x, eta) [L] as ``aero.modes`` objects (PolynomialMode,
        TabulatedMode), in the same order as the rows of M.
    reference_length_m : float
        L [m], the length that scales the shapes (z = L h q).
    two_dimensional : bool
        True for a typical section: M, K, C are per unit span ([kg m^2/m], [N m/m], ...).
    description : str
        What the model is (for reports).
    label : str
        Field name used in error messages ("structure" by default).

    Raises
    ------
    StructureError
        When sizes do not match, entries are not finite, M is not symmetric positive definite,
        K or C is not symmetric positive semidefinite.
    """

    M: np.ndarray
    K: np.ndarray
    names: tuple
    C: np.ndarray | None = None
    shapes: tuple | None = None
    reference_length_m: float = 1.0
    two_dimensional: bool = False
    description: str = ""
    label: str = "structure"

    def __post_init__(self):
        f = self.label
        names = tuple(self.names)
        n = len(names)
        if n == 0:
            raise StructureError(f"`{f}.modes` must hold at least one mode")
        if len(set(names)) != n:
            raise StructureError(f"`{f}.modes` names must be unique, got {list(names)}")
        M = _square(self.M, n, f"{f}.mass_matrix")
        K = _square(self.K, n, f"{f}.stiffness_matrix")
        C = np.zeros((n, n)) if self.C is None else _square(self.C, n, f"{f}.damping_matrix")
        _check_symmetric(M, f"{f}.mass_matrix")
        _check_symmetric(K, f"{f}.stiffness_matrix")
        _check_symmetric(C, f"{f}.damping_matrix")
        _check_definite(M, f"{f}.mass_matrix", strict=True)
        _check_definite(K, f"{f}.stiffness_matrix", strict=False)
        _check_definite(C, f"{f}.damping_matrix", strict=False)
        if self.shapes is not None:
            shapes = tuple(self.shapes)
            if len(shapes) != n:
                raise StructureError(f"`{f}.shapes` must hold {n} mode shapes (one per mode), got {len(shapes)}")
            object.__setattr__(self, "shapes", shapes)
        if not (np.isfinite(self.reference_length_m) and self.reference_length_m > 0):
            raise StructureError(f"`{f}.reference_length_m` must be > 0, got {self.reference_length_m}")
        for name, arr in (("M", M), ("K", K), ("C", C)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "_eigen", _natural(K, M))

    # ------------------------------------------------------------------ natural modes
    @property
    def n_modes(self) -> int:
        return len(self.names)

    @property
    def natural_frequencies(self) -> np.ndarray:
        """Undamped natural frequencies omega_r [rad/s], ascending, shape (n,) (K phi = w^2 M phi)."""
        return np.sqrt(self._eigen[0])

    @property
    def natural_frequencies_hz(self) -> np.ndarray:
        """omega_r / 2 pi [Hz], shape (n,)."""
        return self.natural_frequencies / (2.0 * np.pi)

    @property
    def natural_modes(self) -> np.ndarray:
        """Mass-normalized eigenvectors Phi (Phi^T M Phi = I), columns by ascending frequency, shape (n, n)."""
        return self._eigen[1]

    # ------------------------------------------------------------------ damping
    def with_damping(self, structural_damping=None, damping_ratios=None, basis: str = "natural"):
        """A copy with C built from structural damping g or damping ratios zeta.

        Parameters
        ----------
        structural_damping : float or sequence of float, optional
            g per mode (>= 0); equivalent viscous damping at the natural frequency,
            zeta = g/2 (a hysteretic K(1 + i g) has the same loss per cycle at omega_r).
        damping_ratios : float or sequence of float, optional
            zeta per mode (>= 0). Give one of the two.
        basis : {"natural", "coordinates"}
            ``"natural"``: per natural mode r (ascending frequency),
            C = M Phi diag(2 zeta_r omega_r) Phi^T M, so Phi^T C Phi = diag(2 zeta_r omega_r).
            ``"coordinates"``: per generalized coordinate n, diagonal
            C_nn = 2 zeta_n omega_n M_nn with omega_n = sqrt(K_nn/M_nn) (= 2 zeta_n sqrt(K_nn M_nn)).
            The two agree when M and K are diagonal.

        Returns
        -------
        ModalModel
        """
        if (structural_damping is None) == (damping_ratios is None):
            raise StructureError(f"`{self.label}.damping`: give one of `structural_damping` (g) or "
                                 f"`damping_ratios` (zeta)")
        if basis not in DAMPING_BASES:
            raise StructureError(f"`{self.label}.damping.basis` must be one of "
                                 f"{', '.join(map(repr, DAMPING_BASES))}, got {basis!r}")
        key, values = ("structural_damping", structural_damping) if damping_ratios is None \
            else ("damping_ratios", damping_ratios)
        zeta = _per_mode(values, self.n_modes, f"{self.label}.damping.{key}")
        if damping_ratios is None:
            zeta = zeta / 2.0
        C = DAMPING_BASES[basis](self, zeta)
        return ModalModel(M=self.M, K=self.K, C=C, names=self.names, shapes=self.shapes,
                          reference_length_m=self.reference_length_m, two_dimensional=self.two_dimensional,
                          description=self.description, label=self.label)

    # ------------------------------------------------------------------ output
    def to_dict(self) -> dict:
        """JSON-ready dictionary (matrices as lists of rows m, columns n)."""
        return {
            "modes": list(self.names),
            "M": self.M.tolist(),
            "K": self.K.tolist(),
            "C": self.C.tolist(),
            "natural_frequencies_hz": self.natural_frequencies_hz.tolist(),
            "natural_modes": self.natural_modes.tolist(),
            "reference_length_m": self.reference_length_m,
            "two_dimensional": self.two_dimensional,
            "units": {"M": "kg m^2" + ("/m" if self.two_dimensional else ""),
                      "K": "N m" + ("/m" if self.two_dimensional else ""),
                      "C": "N m s" + ("/m" if self.two_dimensional else ""),
                      "coordinates": "z = L sum_n h_n(x, eta) q_n, q_n dimensionless"},
            "description": self.description,
        }

    def plot(self, ax=None, **kwargs):
        """Mode shapes along the span (or the chord in 2-D); returns (fig, ax)."""
        from .plots import plot_mode_shapes

        return plot_mode_shapes(self, ax=ax, **kwargs)


def _natural(K: np.ndarray, M: np.ndarray):
    """Eigenvalues omega^2 (round-off negatives set to 0) and mass-normalized vectors, largest entry > 0."""
    lam, phi = scipy.linalg.eigh(K, M)
    lam = np.where(np.abs(lam) < DEFINITENESS_RTOL * max(np.max(np.abs(lam)), 1e-300), 0.0, lam)
    phi = phi * np.sign(phi[np.argmax(np.abs(phi), axis=0), np.arange(phi.shape[1])])
    for a in (lam, phi):
        a.setflags(write=False)
    return np.maximum(lam, 0.0), phi


def _natural_damping(model: ModalModel, zeta: np.ndarray) -> np.ndarray:
    M, phi, w = model.M, model.natural_modes, model.natural_frequencies
    C = M @ phi @ np.diag(2.0 * zeta * w) @ phi.T @ M
    return 0.5 * (C + C.T)


def _coordinate_damping(model: ModalModel, zeta: np.ndarray) -> np.ndarray:
    d = np.diag(model.K).clip(min=0.0) * np.diag(model.M)
    return np.diag(2.0 * zeta * np.sqrt(d))


#: How per-mode damping values are turned into a viscous matrix (``ModalModel.with_damping``).
DAMPING_BASES = {"natural": _natural_damping, "coordinates": _coordinate_damping}


def _per_mode(values, n: int, name: str) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(values, dtype=float))
    if arr.size == 1:
        arr = np.full(n, float(arr[0]))
    if arr.shape != (n,):
        raise StructureError(f"`{name}` must be one number or {n} numbers (one per mode), got {arr.size}")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise StructureError(f"`{name}` must be finite and >= 0, got {arr.tolist()}")
    return arr


def _square(a, n: int, name: str) -> np.ndarray:
    arr = np.array(a, dtype=float, copy=True)
    if arr.shape != (n, n):
        raise StructureError(f"`{name}` must be {n} x {n} (one row and column per mode), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise StructureError(f"`{name}` must hold finite numbers")
    return arr


def _check_symmetric(a: np.ndarray, name: str) -> None:
    scale = max(np.max(np.abs(a)), 1e-300)
    err = np.max(np.abs(a - a.T)) / scale
    if err > SYMMETRY_RTOL:
        raise StructureError(f"`{name}` must be symmetric, got max |A - A^T| / max |A| = {err:.3g}")


def _check_definite(a: np.ndarray, name: str, strict: bool) -> None:
    lam = np.linalg.eigvalsh(0.5 * (a + a.T))
    scale = np.max(np.abs(lam)) if lam.size else 0.0
    if strict:
        if scale == 0 or lam[0] <= DEFINITENESS_RTOL * scale:
            raise StructureError(f"`{name}` must be positive definite, got smallest eigenvalue {lam[0]:.6g} "
                                 f"(largest {lam[-1]:.6g})")
    elif scale > 0 and lam[0] < -DEFINITENESS_RTOL * scale:
        raise StructureError(f"`{name}` must be positive semidefinite, got smallest eigenvalue {lam[0]:.6g} "
                             f"(largest {lam[-1]:.6g})")
