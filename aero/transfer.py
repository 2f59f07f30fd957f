"""Aerodynamic transfer functions A(p) (Stark Eqs. 30-38) and the 2-D typical section.

Units are Stark's: lengths [L], time [L/U], the Laplace variable p [U/L], generalized forces
K_mn = (1/S) int h_m Delta p_n dS [q] per unit q_n (Eq. 4). Rows m are weighting modes, columns n
motion modes.

The transfer matrix of Eq. 30 with the deficiency functions C^r_mn(t) = C^r_mn(0) phi(t) reads

    A(p) = K1(inf) + [K2(inf) + D1] p + D2 p^2 - [C1(0) + p C2(0)] Phi(p),     Phi(p) = p L{phi, p}.

Two deficiency functions are provided:

* ``AeroModel``: Stark's phi(t) = (1 + t/T)^-k, Phi(p) = pT F_k(pT) (Eqs. 11, 34-37);
* ``TheodorsenModel``: the exact two-dimensional deficiency 2(1 - Phi_Wagner(t)), for which
  Phi(p) = 2 p L{1 - Phi_Wagner, p} = 2 (1 - C(-ip)) (Eq. 33).

Both are analytic in the p-plane cut along the negative real axis (p ln p for k = 1 and for
Theodorsen's function, p^k ln p in general) and real on the positive real axis, so
A(conj p) = conj A(p). On the cut itself the value is the limit from above (``side="above"``,
default) or from below (``side="below"``); ``A(x, "below") = conj A(x, "above")``. p = 0 is the
branch point: A(0) = K1(inf), while dA/dp is infinite there for k = 1 and for Theodorsen's
function (finite, K2(inf) + D1 - C1(0) T/(k - 1), for k >= 2).

Every model here satisfies the ``TransferModel`` contract (``n``, ``names``, ``A(p)``,
``dA(p)``) that the flutter solver uses; ``check_transfer_model`` measures a model against it.
"""
from __future__ import annotations

import numbers
from dataclasses import dataclass, field, replace
from typing import Protocol, runtime_checkable

import numpy as np

from . import theodorsen as _th

__all__ = [
    "TransferError",
    "TransferModel",
    "AeroModel",
    "TheodorsenModel",
    "check_transfer_model",
    "typical_section_model",
    "section_coefficients",
    "t_functions",
    "SECTION_THEORIES",
]

_SIDES = ("above", "below")


class TransferError(ValueError):
    """Inputs of a transfer-function model that break a stated rule."""


@runtime_checkable
class TransferModel(Protocol):
    """Contract of an aerodynamic transfer-function model (the flutter solver's view).

    Attributes
    ----------
    n : int
        Number of generalized coordinates.
    names : tuple of str
        Mode names, in the order of rows (weighting m) and columns (motion n).

    Methods
    -------
    A(p) -> ndarray, shape p.shape + (n, n), complex
        Transfer matrix at dimensionless Laplace variables p [U/L] of any shape.
    dA(p) -> ndarray, shape p.shape + (n, n), complex
        Its derivative d A / d p [L/U].

    Models with a branch cut accept ``side="above" | "below"`` for p on the cut; rational
    approximations need no such argument.
    """

    names: tuple

    @property
    def n(self) -> int: ...

    def A(self, p): ...

    def dA(self, p): ...


# ----------------------------------------------------------------------------------------------
# validation helpers


def _matrix(value, name, n=None):
    """A finite real (n, n) float array (read-only copy)."""
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise TransferError(f"`{name}` must be a real square matrix, got {type(value).__name__}") from None
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        raise TransferError(f"`{name}` must be a square matrix (n, n), got shape {a.shape}")
    if n is not None and a.shape != (n, n):
        raise TransferError(f"`{name}` must have shape ({n}, {n}) like `K1_inf`, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise TransferError(f"`{name}` must be finite")
    a.setflags(write=False)
    return a


def _names(names, n):
    if names is None:
        return tuple(f"q{i + 1}" for i in range(n))
    if isinstance(names, str):
        raise TransferError(f"`names` must be a sequence of {n} strings, got the string {names!r}")
    names = tuple(names)
    if len(names) != n or not all(isinstance(s, str) and s for s in names):
        raise TransferError(f"`names` must hold {n} non-empty strings, got {names!r}")
    if len(set(names)) != n:
        raise TransferError(f"`names` must be unique, got {names!r}")
    return names


def _check_T(T):
    if isinstance(T, (bool, np.bool_)) or not isinstance(T, numbers.Real) or not np.isfinite(T) or T <= 0:
        raise TransferError(f"`T` must be a finite number > 0 [L/U], got {T!r}")
    return float(T)


def _check_k(k):
    top = _th.MAX_ORDER - 1
    if isinstance(k, (bool, np.bool_)) or not isinstance(k, numbers.Integral) or not 1 <= k <= top:
        raise TransferError(f"`k` must be an integer in [1, {top}], got {k!r}")
    return int(k)


def _real(value, name):
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real) or not np.isfinite(value):
        raise TransferError(f"`{name}` must be a finite real number, got {value!r}")
    return float(value)


def _check_side(side):
    if side not in _SIDES:
        raise TransferError(f"`side` must be one of {_SIDES}, got {side!r}")
    return side


def _as_p(p):
    try:
        return np.asarray(p, dtype=complex)
    except (TypeError, ValueError):
        raise TransferError(f"`p` must be a complex number or array, got {p!r}") from None


# ----------------------------------------------------------------------------------------------
# Eq. 30 with a common deficiency function


_MATRICES = ("K1_inf", "K2_inf", "D1", "D2", "C1_0", "C2_0")


class _DeficiencyModel:
    """Shared part of the Eq. 30 models: matrices, evaluation, subsets (a mixin)."""

    def _setup(self):
        K1 = _matrix(self.K1_inf, "K1_inf")
        n = K1.shape[0]
        object.__setattr__(self, "K1_inf", K1)
        for name in _MATRICES[1:]:
            object.__setattr__(self, name, _matrix(getattr(self, name), name, n))
        object.__setattr__(self, "names", _names(self.names, n))
        # A(p) = sum_j basis_j(p) coef_j with basis (1, p, p^2, Phi, p Phi)
        coef = np.stack([self.K1_inf, self.K2_inf + self.D1, self.D2, -self.C1_0, -self.C2_0])
        object.__setattr__(self, "_coef", coef.reshape(5, n * n).astype(complex))

    # -- contract ------------------------------------------------------------------------------

    @property
    def n(self) -> int:
        """Number of generalized coordinates."""
        return self.K1_inf.shape[0]

    def A(self, p, side: str = "above") -> np.ndarray:
        """Transfer matrix A(p) of Eq. 30 (Eq. 34 for Stark's phi).

        Parameters
        ----------
        p : complex array_like, shape (...)
            Dimensionless Laplace variable [U/L]; p = i omega for harmonic motion.
        side : {"above", "below"}
            Limit taken for p on the branch cut (negative real axis).

        Returns
        -------
        ndarray, shape (..., n, n), complex
            A_mn(p) [q S per unit q_n]; rows weighting modes m, columns motion modes n.
        """
        p = _as_p(p)
        flat = p.ravel()
        phi = self._deficiency(flat, _check_side(side))
        basis = np.stack([np.ones_like(flat), flat, flat * flat, phi, flat * phi], axis=-1)
        return (basis @ self._coef).reshape(p.shape + (self.n, self.n))

    def dA(self, p, side: str = "above") -> np.ndarray:
        """Analytic derivative dA/dp [L/U], same shapes as ``A``.

        dA/dp = K2(inf) + D1 + 2 D2 p - C2(0) Phi(p) - [C1(0) + p C2(0)] Phi'(p);
        infinite at p = 0 when Phi'(0) is (k = 1, Theodorsen).
        """
        p = _as_p(p)
        flat = p.ravel()
        side = _check_side(side)
        phi, dphi = self._deficiency(flat, side), self._deficiency_dp(flat, side)
        return self._dA_from(flat, phi, dphi).reshape(p.shape + (self.n, self.n))

    def A_and_dA(self, p, side: str = "above"):
        """``(A(p), dA/dp)`` from one evaluation of the deficiency function and its derivative.

        Equal to ``(A(p, side), dA(p, side))`` (to ~1e-15 relative, tests/test_theodorsen_fast.py);
        the flutter equation's Newton steps need both at the same points
        (``flutter.problem.FlutterProblem``), and for Stark's phi both come from one F_{k+1}
        (``aero.theodorsen.phi_transform_and_dp``).

        Parameters
        ----------
        p : complex array_like, shape (...)
            Dimensionless Laplace variable [U/L].
        side : {"above", "below"}
            Limit taken for p on the branch cut.

        Returns
        -------
        A : ndarray, shape (..., n, n), complex
        dA : ndarray, shape (..., n, n), complex [L/U]
        """
        p = _as_p(p)
        flat = p.ravel()
        phi, dphi = self._deficiency_both(flat, _check_side(side))
        shape = p.shape + (self.n, self.n)
        N = flat.size
        if N and np.all(flat != 0):    # one product for both: rows (1, p, p^2, Phi, p Phi), (0, 1, 2p, Phi', Phi + p Phi')
            basis = np.empty((2 * N, 5), complex)
            basis[:N, 0], basis[:N, 1], basis[:N, 2], basis[:N, 3], basis[:N, 4] = 1.0, flat, flat * flat, phi, flat * phi
            basis[N:, 0], basis[N:, 1], basis[N:, 2], basis[N:, 3], basis[N:, 4] = 0.0, 1.0, 2.0 * flat, dphi, \
                phi + flat * dphi
            out = basis @ self._coef
            return out[:N].reshape(shape), out[N:].reshape(shape)
        basis = np.stack([np.ones_like(flat), flat, flat * flat, phi, flat * phi], axis=-1)
        return (basis @ self._coef).reshape(shape), self._dA_from(flat, phi, dphi).reshape(shape)

    def _deficiency_both(self, p, side):
        return self._deficiency(p, side), self._deficiency_dp(p, side)

    def _dA_from(self, flat, phi, dphi):
        """dA/dp (N, n^2) from Phi and Phi' at the flat points (see ``dA``)."""
        zero = flat == 0
        finite = np.where(zero, 0.0, dphi)           # p Phi'(p) -> 0 at the branch point
        basis = np.stack([np.ones_like(flat), 2.0 * flat, finite, phi + flat * finite], axis=-1)
        out = basis @ self._coef[[1, 2, 3, 4]]
        if np.any(zero):                              # - C1(0) Phi'(0): infinite where C1 != 0
            with np.errstate(invalid="ignore"):
                singular = np.where(self._coef[3] != 0, dphi[zero].real[:, None] * self._coef[3].real, 0.0)
            out[zero] += singular
        return out

    # -- selection -----------------------------------------------------------------------------

    def index(self, name: str) -> int:
        """Position of a mode by name."""
        try:
            return self.names.index(name)
        except ValueError:
            raise TransferError(f"unknown mode name {name!r}; valid names: {', '.join(self.names)}") from None

    def subset(self, names):
        """The model restricted to the modes ``names`` (rows and columns), in the given order."""
        if isinstance(names, str):
            names = (names,)
        names = tuple(names)
        if not names:
            raise TransferError("`modes` must name at least one mode")
        unknown = [s for s in names if s not in self.names]
        if unknown:
            raise TransferError(f"unknown mode name(s) {', '.join(map(repr, unknown))}; "
                                f"valid names: {', '.join(self.names)}")
        if len(set(names)) != len(names):
            raise TransferError(f"`modes` must not repeat a name, got {names!r}")
        idx = np.array([self.names.index(s) for s in names])
        sel = {m: getattr(self, m)[np.ix_(idx, idx)] for m in _MATRICES}
        return replace(self, names=names, **sel)

    def matrices(self) -> dict:
        """The six matrices of Eq. 30 by name (read-only arrays)."""
        return {m: getattr(self, m) for m in _MATRICES}

    def _matrices_dict(self) -> dict:
        return {"names": list(self.names), **{m: getattr(self, m).tolist() for m in _MATRICES}}


@dataclass(frozen=True, eq=False)
class AeroModel(_DeficiencyModel):
    """Stark's approximation of the transfer functions with phi(t) = (1 + t/T)^-k (Eq. 34).

        A(p) = K1(inf) + [K2(inf) + D1] p + D2 p^2 - [C1(0) + p C2(0)] pT F_k(pT)

    Parameters
    ----------
    K1_inf, K2_inf : array_like, shape (n, n)
        Steady limits K^r_mn(inf) of the indicial coefficients (r = 1: normal velocity dh_n/dx,
        r = 2: h_n, Eq. 5) [q S].
    D1, D2 : array_like, shape (n, n)
        Apparent-mass coefficients D^r_mn (Eq. 9) [q S L/U].
    C1_0, C2_0 : array_like, shape (n, n)
        Initial values C^r_mn(0) of the deficiency functions [q S].
    T : float
        Characteristic time [L/U], > 0.
    k : int
        Exponent of phi, 1 <= k <= 15 (3 for finite wings, 1 in 2-D).
    names : sequence of str, optional
        Mode names (default q1, q2, ...).

    Notes
    -----
    Analytic in the p-plane cut along the negative real axis; see the module docstring for the
    cut, p = 0 and conjugate symmetry. Evaluation is vectorized: one F_k evaluation and one
    (N, 5) x (5, n^2) product for N values of p.
    """

    K1_inf: np.ndarray
    K2_inf: np.ndarray
    D1: np.ndarray
    D2: np.ndarray
    C1_0: np.ndarray
    C2_0: np.ndarray
    T: float
    k: int
    names: tuple = None
    _coef: np.ndarray = field(init=False, repr=False, compare=False, default=None)

    def __post_init__(self):
        object.__setattr__(self, "T", _check_T(self.T))
        object.__setattr__(self, "k", _check_k(self.k))
        self._setup()

    @classmethod
    def from_indicial(cls, result, T=None, k=None, modes=None) -> "AeroModel":
        """Eq. 34 from an ``aero.indicial.IndicialResult``.

        Parameters
        ----------
        result : aero.indicial.IndicialResult
            Arrays indexed [r - 1, m, n].
        T : float, optional
            Characteristic time [L/U]; default the fitted ``result.T_mean``.
        k : int, optional
            Exponent of phi; default ``result.exponent``.
        modes : sequence of str, optional
            Subset of the result's modes, in the given order (default all).

        Raises
        ------
        TransferError
            For an unknown mode name (the message lists the valid ones), a bad T or k.
        """
        model = cls(K1_inf=result.K_inf[0], K2_inf=result.K_inf[1], D1=result.D[0], D2=result.D[1],
                    C1_0=result.C0[0], C2_0=result.C0[1],
                    T=result.T_mean if T is None else T, k=result.exponent if k is None else k,
                    names=tuple(result.modes))
        return model if modes is None else model.subset(modes)

    def _deficiency(self, p, side):
        return _th.phi_transform(p, self.T, self.k, side=side)

    def _deficiency_dp(self, p, side):
        return _th.phi_transform_dp(p, self.T, self.k, side=side)

    def _deficiency_both(self, p, side):
        return _th.phi_transform_and_dp(p, self.T, self.k, side=side)

    def to_dict(self) -> dict:
        """JSON-ready dictionary (matrices as lists of rows m, columns n)."""
        return {"model": "phi", "T": self.T, "k": self.k, **self._matrices_dict()}


@dataclass(frozen=True, eq=False)
class TheodorsenModel(_DeficiencyModel):
    """Eq. 30 with the exact two-dimensional deficiency (Wagner's function, Eq. 33).

        A(p) = K1(inf) + [K2(inf) + D1] p + D2 p^2 - [C1(0) + p C2(0)] 2 (1 - C(-ip))

    C(-ip) = K1(p)/(K0(p) + K1(p)) (``aero.theodorsen.theodorsen_p``). The matrices have the
    meaning of ``AeroModel``'s, with C^r(0) the initial deficiency (C^r(t) = C^r(0) 2(1 - Phi(t))).

    Notes
    -----
    Theodorsen's theory is derived for harmonic and growing motions, Re p >= 0; elsewhere this is
    its analytic continuation off the cut (negative real axis), which is what the Laplace-domain
    flutter equation needs. dC/dp = 2C - 1 - C(1 - C)/p (from K0' = -K1, K1' = -K0 - K1/p).
    """

    K1_inf: np.ndarray
    K2_inf: np.ndarray
    D1: np.ndarray
    D2: np.ndarray
    C1_0: np.ndarray
    C2_0: np.ndarray
    names: tuple = None
    _coef: np.ndarray = field(init=False, repr=False, compare=False, default=None)

    def __post_init__(self):
        self._setup()

    def _deficiency(self, p, side):
        return 2.0 * (1.0 - _th.theodorsen_p(p, side=side))

    def _deficiency_dp(self, p, side):
        return self._deficiency_both(p, side)[1]

    def _deficiency_both(self, p, side):
        C = _th.theodorsen_p(p, side=side)
        out = np.full(p.shape, complex(np.inf, 0.0))
        nz = p != 0
        out[nz] = -2.0 * (2.0 * C[nz] - 1.0 - C[nz] * (1.0 - C[nz]) / p[nz])
        return 2.0 * (1.0 - C), out

    def to_dict(self) -> dict:
        """JSON-ready dictionary (matrices as lists of rows m, columns n)."""
        return {"model": "theodorsen", **self._matrices_dict()}


# ----------------------------------------------------------------------------------------------
# contract check


def check_transfer_model(model, p, step: float = 1e-5, side: str | None = None) -> dict:
    """Measure a model against the ``TransferModel`` contract at points p.

    Parameters
    ----------
    model : TransferModel
    p : complex array_like, shape (N,)
        Test points, away from the cut and from singularities by much more than ``step``.
    step : float
        Relative step of the central differences (h = step * max(1, |p|)), real and imaginary.
    side : str, optional
        Passed to ``A``/``dA`` when given.

    Returns
    -------
    dict
        ``shape_ok`` (A and dA of shape (N, n, n) and (n, n) for a scalar), ``conjugate_error``
        max |A(conj p) - conj A(p)| / max |A(p)|, ``derivative_error`` max over p and both
        directions of |dA - central difference| / max |dA(p)|.
    """
    kw = {} if side is None else {"side": side}
    p = np.atleast_1d(np.asarray(p, dtype=complex))
    n = model.n
    A, dA = model.A(p, **kw), model.dA(p, **kw)
    shape_ok = (A.shape == dA.shape == p.shape + (n, n)) and model.A(p[0], **kw).shape == (n, n) \
        and len(model.names) == n
    scale = np.abs(A).max(axis=(-2, -1))
    conj = np.abs(model.A(np.conj(p), **kw) - np.conj(A)).max(axis=(-2, -1)) / scale
    h = (step * np.maximum(1.0, np.abs(p)))[:, None, None]
    errs = []
    dscale = np.abs(dA).max(axis=(-2, -1))
    for direction in (1.0, 1j):
        hh = h[:, 0, 0] * direction
        fd = (model.A(p + hh, **kw) - model.A(p - hh, **kw)) / (2.0 * hh[:, None, None])
        errs.append(np.abs(fd - dA).max(axis=(-2, -1)) / dscale)
    return {"shape_ok": bool(shape_ok), "conjugate_error": float(conj.max()),
            "derivative_error": float(np.max(errs))}


# ----------------------------------------------------------------------------------------------
# 2-D typical section (Theodorsen 1935 in Stark's normalization)


def t_functions(c: float, a: float = 0.0) -> dict:
    """Theodorsen's flap functions T1 ... T14 (NACA Report 496, 1935).

    Parameters
    ----------
    c : float
        Hinge position in semichords from mid-chord, -1 < c < 1 (x_hinge - 1 in Stark's x).
    a : float
        Axis position in semichords from mid-chord (x_axis - 1); only T9, T13, T14 depend on it.

    Returns
    -------
    dict
        {1: T1, ..., 14: T14} (T6 = T2).
    """
    s, ac = np.sqrt(1.0 - c * c), np.arccos(c)
    T = {
        1: -s * (2.0 + c * c) / 3.0 + c * ac,
        2: c * (1.0 - c * c) - s * (1.0 + c * c) * ac + c * ac**2,
        3: (-(0.125 + c * c) * ac**2 + 0.25 * c * s * ac * (7.0 + 2.0 * c * c)
            - 0.125 * (1.0 - c * c) * (5.0 * c * c + 4.0)),
        4: -ac + c * s,
        5: -(1.0 - c * c) - ac**2 + 2.0 * c * s * ac,
        7: -(0.125 + c * c) * ac + 0.125 * c * s * (7.0 + 2.0 * c * c),
        8: -s * (2.0 * c * c + 1.0) / 3.0 + c * ac,
        10: s + ac,
        11: ac * (1.0 - 2.0 * c) + s * (2.0 - c),
        12: s * (2.0 + c) - ac * (2.0 * c + 1.0),
        14: 1.0 / 16.0 + 0.5 * a * c,
    }
    T[6] = T[2]
    T[9] = 0.5 * (s**3 / 3.0 + a * T[4])
    T[13] = 0.5 * (-T[7] - (c - a) * T[1])
    return dict(sorted(T.items()))


def section_coefficients(x_axis: float, x_hinge=None) -> dict:
    """Theodorsen's typical section as A(p) = N0 + N1 p + N2 p^2 + R Q(p)^T C(-ip).

    Stark's normalization: L = b (semichord), x from 0 (leading edge) to 2 (trailing edge),
    S = 2 per unit span, A_mn = (1/2) int_0^2 h_m Delta p_n dx, Delta p = (p_upper - p_lower)/q.
    Coordinates: q1 plunge (h1 = 1, z = b q1 upward), q2 pitch nose-up about x_axis
    (h2 = -(x - x_axis)), optionally q3 flap rotation trailing edge down about x_hinge
    (h3 = -(x - x_hinge) for x >= x_hinge).

    Conversion from Theodorsen's lift P (down), moments M_alpha (nose up) and M_beta (trailing
    edge down) with h_T = -b q1, alpha = q2, beta = q3 and rho = U = b = 1 (q S L = 1):
    A_1n = P, A_2n = -M_alpha, A_3n = -M_beta per unit q_n, d/dt -> p.

    Parameters
    ----------
    x_axis : float
        Pitch axis [b from the leading edge].
    x_hinge : float, optional
        Hinge line, 0 < x_hinge < 2 [b from the leading edge]; no flap when None.

    Returns
    -------
    dict
        ``N0, N1, N2`` (n, n), ``R`` (n,) circulatory weights (1/pi) int h_m sqrt((1-xi)/(1+xi)),
        ``Q0, Q1`` (n,) with Q_n(p) = Q0 + p Q1 = 2 int w_n sqrt((1+xi)/(1-xi)) d xi,
        w_n = h_n' + p h_n, ``D1`` (n, n) apparent masses of the r = 1 motion (w = h_n'),
        ``names``.
    """
    x_axis = _real(x_axis, "x_axis")
    if x_hinge is not None:
        x_hinge = _real(x_hinge, "x_hinge")
        if not 0.0 < x_hinge < 2.0:
            raise TransferError(f"`x_hinge` must be in (0, 2) (semichords from the leading edge), got {x_hinge!r}")
    a = x_axis - 1.0
    pi = np.pi
    if x_hinge is None:
        N0 = np.zeros((2, 2))
        N1 = np.array([[0.0, -pi], [0.0, pi * (0.5 - a)]])
        N2 = np.array([[pi, pi * a], [pi * a, pi * (0.125 + a * a)]])
        R = np.array([1.0, a + 0.5])
        Q0 = np.array([0.0, -2.0 * pi])
        Q1 = np.array([2.0 * pi, -2.0 * pi * (0.5 - a)])
        D1 = np.array([[0.0, -pi], [0.0, -a * pi]])
        return dict(N0=N0, N1=N1, N2=N2, R=R, Q0=Q0, Q1=Q1, D1=D1, names=("plunge", "pitch"))

    c = x_hinge - 1.0
    T = t_functions(c, a)
    s, ac = np.sqrt(1.0 - c * c), np.arccos(c)
    N0, N1, N2 = np.zeros((3, 3)), np.zeros((3, 3)), np.zeros((3, 3))
    # column 1: plunge (h_T = -q1)
    N2[:, 0] = [pi, pi * a, T[1]]
    # column 2: pitch (alpha = q2)
    N1[:, 1] = [-pi, pi * (0.5 - a), -2.0 * T[9] - T[1] + T[4] * (a - 0.5)]
    N2[:, 1] = [pi * a, pi * (0.125 + a * a), 2.0 * T[13]]
    # column 3: flap (beta = q3)
    N0[:, 2] = [0.0, T[4] + T[10], (T[5] - T[4] * T[10]) / pi]
    N1[:, 2] = [T[4], T[1] - T[8] - (c - a) * T[4] + 0.5 * T[11], -T[4] * T[11] / (2.0 * pi)]
    N2[:, 2] = [T[1], -(T[7] + (c - a) * T[1]), -T[3] / pi]
    R = np.array([1.0, a + 0.5, -T[12] / (2.0 * pi)])
    Q0 = np.array([0.0, -2.0 * pi, -2.0 * T[10]])
    Q1 = np.array([2.0 * pi, -2.0 * pi * (0.5 - a), -T[11]])
    # D1_mn = M(h_m, h_n'): h1' = 0, h2' = -h1, h3' = -(1 on the flap); M the added-mass form
    J = ac * (s**3 / 3.0 + 0.5 * c * T[4]) + (s / 3.0) * (ac * (0.5 + c * c) - 1.5 * c * s)
    D1 = np.zeros((3, 3))
    D1[:, 1] = -N2[:, 0]
    D1[:, 2] = [T[4], s**3 / 3.0 + a * T[4], 2.0 * J / pi]
    return dict(N0=N0, N1=N1, N2=N2, R=R, Q0=Q0, Q1=Q1, D1=D1, names=("plunge", "pitch", "flap"))


def _section_matrices(x_axis, x_hinge):
    """The six matrices of Eq. 30 for the typical section (C^r(0) with the 2-D normalization)."""
    co = section_coefficients(x_axis, x_hinge)
    RQ0, RQ1 = np.outer(co["R"], co["Q0"]), np.outer(co["R"], co["Q1"])
    # A = N(p) + R Q^T C = [N + R Q^T] - R Q^T (1 - C), and 1 - C = Phi/2: C^r(0) = R Q_r^T / 2
    K1 = co["N0"] + RQ0
    B = co["N1"] + RQ1
    mats = dict(K1_inf=K1, K2_inf=B - co["D1"], D1=co["D1"], D2=co["N2"], C1_0=0.5 * RQ0, C2_0=0.5 * RQ1)
    return mats, co["names"]


def _phi_section(x_axis, x_hinge, T, k):
    mats, names = _section_matrices(x_axis, x_hinge)
    return AeroModel(**mats, T=T, k=k, names=names)


def _theodorsen_section(x_axis, x_hinge, T, k):
    mats, names = _section_matrices(x_axis, x_hinge)
    return TheodorsenModel(**mats, names=names)


#: Theories of ``typical_section_model``: name -> builder(x_axis, x_hinge, T, k).
SECTION_THEORIES = {"phi": _phi_section, "theodorsen": _theodorsen_section}


def typical_section_model(x_axis: float, x_hinge=None, theory: str = "phi", T: float = 4.0, k: int = 1):
    """A(p) per unit span of a 2-D typical section in incompressible flow (Theodorsen 1935).

    Reference length L = b (semichord), x from 0 (leading edge) to 2 (trailing edge), S = 2 per
    unit span; A_mn = (1/S) int h_m Delta p_n dx per unit q_n (Stark Eq. 4).
    Coordinates: ``plunge`` h1 = 1 (z = b q1, upward), ``pitch`` h2 = -(x - x_axis) (nose up),
    and with ``x_hinge`` ``flap`` h3 = -(x - x_hinge) on x >= x_hinge (trailing edge down).

    Parameters
    ----------
    x_axis : float
        Pitch axis [b from the leading edge] (1: mid-chord).
    x_hinge : float, optional
        Flap hinge, 0 < x_hinge < 2 [b from the leading edge].
    theory : {"phi", "theodorsen"}
        "phi": C(-ip) -> 1 - pT F_k(pT)/2 (Stark's Eq. 34; k = 1, T = 4 is Garrick's
        approximation) -> ``AeroModel``; "theodorsen": exact C(-ip) -> ``TheodorsenModel``
        (valid for Re p >= 0, continued analytically off the cut; T and k unused).
    T : float
        Characteristic time [b/U] ("phi").
    k : int
        Exponent of phi ("phi").

    Returns
    -------
    AeroModel or TheodorsenModel
        With Stark's Eq. 32 as the special case x_axis = 1, no flap, in Stark's sign of the pitch
        coordinate (h = x - 1 = -h2): A_Stark = diag(1, -1) A diag(1, -1).

    Notes
    -----
    The matrices come from Theodorsen's lift, moment and hinge moment with his T-functions
    (``section_coefficients``); the split of the p-coefficient into K2(inf) and D1 uses the
    apparent masses of the r = 1 motion, D1_mn = -int h_m Delta phi_nc[h_n'] dx.
    """
    if theory not in SECTION_THEORIES:
        raise TransferError(f"`theory` must be one of {', '.join(SECTION_THEORIES)}, got {theory!r}")
    return SECTION_THEORIES[theory](x_axis, x_hinge, T, k)
