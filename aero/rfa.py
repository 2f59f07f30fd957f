"""Rational function approximations of A(p): Jones, Roger (Vepa), minimum-state; Eq. 34 fitted in k.

Units are Stark's: lengths [L], time [L/U], the Laplace variable p [U/L], generalized forces
[q S] per unit q_n; rows m are weighting modes, columns n motion modes (docs/rfa.md).

Every rational method returns a frozen ``RationalModel``

    A(p) = A0 + A1 p + A2 p^2 + D (p I - R)^-1 E p,                                    (1)

which satisfies the ``aero.transfer.TransferModel`` contract (``n``, ``names``, ``A(p)``, ``dA(p)``)
and has no branch cut: its singularities are the lag poles p_j = -beta_j, eigenvalues of R. Sums
of lag terms sum_j A_{j+2} p/(p + beta_j) are stored in minimal form: per pole the residue matrix
A_{j+2} = U_j V_j^T (SVD truncated at ``RANK_TOL``, rank r_j), D = [U_1 .. U_J],
E = [V_1^T; ..; V_J^T], R = blockdiag(-beta_j I_{r_j}), so the number of lag states is the sum
of the ranks.

Methods (``FITS``; ``fit(method, source, ...)`` dispatches and rejects unknown names):

* ``jones``: the normalized deficiency phi(t) of Eq. 30 replaced by sum_l a_l exp(-t/t_l),
  sum_l a_l = 1, fitted by variable projection to the indicial solver's normalized deficiencies
  (one set shared by all pairs), to Stark's phi(t) = (1 + t/T)^-k, or to the exact 2-D deficiency
  2(1 - Phi_Wagner(t)); or R. T. Jones's, W. P. Jones's or a fitted set of Wagner coefficients
  by name (``JONES_COEFFICIENTS``). Then pL{phi} = sum_l a_l p/(p + 1/t_l) and

      A(p) = K1 + (K2 + D1 - C2 sum a_l) p + D2 p^2 - sum_l a_l (C1 - C2/t_l) p/(p + 1/t_l).

* ``roger``: A0 + A1 p + A2 p^2 + sum_j A_{j+2} p/(p + beta_j) by linear least squares on A(ik)
  over a k grid, the lags given or optimized by variable projection (nonlinear least squares
  over log beta with the linear solve inside).
* ``minimum_state``: Karpel's form (1) with R = diag(-beta_i), n_lag states in all, by
  alternating least squares (D with E fixed, then E with D fixed), the lags given, or those of
  the optimal Roger fit with as many lags, optionally optimized further in an outer loop.
* ``phi_frequency``: the constants of Eq. 34 (A0 = K1(inf), A1 = K2(inf) + D1, A2 = D2,
  B0 = C1(0), B1 = C2(0)) by linear least squares on A(ik) at a few k, T given or found by a 1-D
  search; it returns an ``aero.transfer.AeroModel`` (Stark's phi, no lag poles).

Sources of A(ik): any ``TransferModel`` (the phi model ``aero.transfer.AeroModel``, the exact 2-D
``aero.transfer.TheodorsenModel``), ``OscillatingSource`` (``aero.oscillating.oscillating_transfer``
on a grid), ``FrequencyData`` (samples), or an ``aero.indicial.IndicialResult`` (its phi model).

Fit errors (``entry_errors``) are per entry (m, n), max over k of |A_fit - A_ref| scaled by the
entry's max over k of |A_ref|.
"""
from __future__ import annotations

import inspect
import numbers
from dataclasses import dataclass, field, replace
from types import MappingProxyType

import numpy as np
from scipy.optimize import least_squares, minimize_scalar

from . import theodorsen as _th
from .transfer import AeroModel, TheodorsenModel, _DeficiencyModel

__all__ = [
    "RFAError", "RationalModel", "FrequencyData", "OscillatingSource", "PhiFrequencyModel",
    "FITS", "fit", "jones", "roger", "minimum_state", "phi_frequency",
    "JONES_COEFFICIENTS", "fit_exponentials", "entry_errors", "k_grid", "held_out_k",
    "wagner_fit_coefficients", "minimal_realization", "default_lags", "RANK_TOL",
]

#: Relative singular-value threshold of the residue ranks (minimal realization).
RANK_TOL = 1e-12
#: Range of optimized lags, as multiples of the largest fitted k (a lag far above the fitted
#: range only imitates a p term and gives a stiff, meaningless lag root).
LAG_BOUNDS = (1e-4, 10.0)
#: Values of p an ``OscillatingSource`` remembers.
CACHE_SIZE = 20000
#: Entries whose max over k is below this fraction of the largest entry are scaled by that
#: fraction of the largest entry instead (exact zeros of A, e.g. by symmetry).
ZERO_ENTRY = 1e-12

# Normalized deficiency 2 (1 - Phi(t)) of the classical Wagner approximations (t in semichords):
# Phi = 1 - A1 e^{-b1 t} - A2 e^{-b2 t}  ->  a = 2 (A1, A2), t_l = 1/b_l.
#: Built-in 2-D Jones coefficients: name -> (amplitudes a_l, times t_l [semichords/U]), sum a = 1.
#: "rt_jones": R. T. Jones (NACA Report 681, 1940): Phi = 1 - 0.165 e^{-0.0455 t} - 0.335 e^{-0.3 t}.
#: "wp_jones": W. P. Jones (ARC R&M 2117, 1945): Phi = 1 - 0.165 e^{-0.041 t} - 0.335 e^{-0.32 t}.
#: "fit": two terms, sum a = 1, least squares by ``fit_exponentials`` to the exact normalized
#: deficiency 2 (1 - Phi(t)) of ``aero.theodorsen.wagner`` on t = 0, 0.1, ..., 100 semichords
#: (``wagner_fit_coefficients()`` recomputes it; tests/test_rfa.py checks the digits):
#: Phi = 1 - 0.3914 e^{-0.2387 t} - 0.1086 e^{-0.02931 t} (rms 0.0087, max 0.031 in the
#: deficiency; against Theodorsen's C(k) it is less accurate than R. T. Jones's, whose
#: coefficients were chosen in the frequency domain: docs/rfa.md).
JONES_COEFFICIENTS = MappingProxyType({
    "rt_jones": ((0.33, 0.67), (1.0 / 0.0455, 1.0 / 0.3)),
    "wp_jones": ((0.33, 0.67), (1.0 / 0.041, 1.0 / 0.32)),
    "fit": ((0.78272646, 0.21727354), (4.18994573, 34.1211377)),
})
#: Time grid of the "fit" Wagner coefficients [semichords/U].
WAGNER_FIT_T = (0.0, 100.0, 1001)


class RFAError(ValueError):
    """Inputs of a rational fit that break a stated rule."""


# ----------------------------------------------------------------------------------------------
# the model


def _real_matrix(a, name, shape=None):
    try:
        a = np.array(a, dtype=float)
    except (TypeError, ValueError):
        raise RFAError(f"`{name}` must be a real matrix") from None
    if a.ndim != 2 or (shape is not None and a.shape != shape):
        raise RFAError(f"`{name}` must have shape {shape}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise RFAError(f"`{name}` must be finite")
    a.setflags(write=False)
    return a


def _frozen(a, dtype=float):
    a = np.array(a, dtype=dtype)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class RationalModel:
    """A(p) = A0 + A1 p + A2 p^2 + D (p I - R)^-1 E p (docs/rfa.md Eq. 1), a ``TransferModel``.

    Attributes
    ----------
    method : str
        Registry name ("jones", "roger", "minimum_state").
    names : tuple of str
        Mode names (rows m = weighting, columns n = motion).
    A0, A1, A2 : ndarray, shape (n, n), real
        [q S], [q S L/U], [q S (L/U)^2] per unit q_n.
    D : ndarray, shape (n, m), real
    R : ndarray, shape (m, m), real, eigenvalues = lag poles in p [U/L], Re < 0
    E : ndarray, shape (m, n), real
    lags : ndarray, shape (J,)
        beta_j [U/L] of the unreduced lag terms (poles -beta_j).
    lag_matrices : ndarray, shape (J, n, n)
        A_{j+2} of the unreduced sum sum_j A_{j+2} p/(p + beta_j).
    k : ndarray, shape (n_k,)
        Reduced frequencies [U/L] of the data the errors refer to.
    A_data : ndarray, shape (n_k, n, n), complex
        Reference A(ik) on ``k`` (the fitted data for roger and minimum_state; the source
        model's A(ik) for jones).
    fit_error : ndarray, shape (n, n)
        ``entry_errors`` of A(ik) against ``A_data``.
    source : str
        What was fitted.
    options : mapping
        The options of the fit (lags optimized or given, matching, ...), plus method-specific
        results (e.g. Jones amplitudes and times, iteration counts).

    Notes
    -----
    No branch cut: ``A`` and ``dA`` accept and ignore ``side``. Evaluation uses the eigenvalue
    decomposition of R once (R is diagonal for all methods here).
    """

    method: str
    names: tuple
    A0: np.ndarray
    A1: np.ndarray
    A2: np.ndarray
    D: np.ndarray
    R: np.ndarray
    E: np.ndarray
    lags: np.ndarray
    lag_matrices: np.ndarray
    k: np.ndarray = None
    A_data: np.ndarray = None
    fit_error: np.ndarray = None
    source: str = ""
    options: dict = field(default_factory=dict)
    _modal: tuple = field(init=False, repr=False, compare=False, default=None)

    def __post_init__(self):
        A0 = _real_matrix(self.A0, "A0")
        n = A0.shape[0]
        if A0.shape != (n, n):
            raise RFAError(f"`A0` must be square, got {A0.shape}")
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        set_("A0", A0)
        set_("A1", _real_matrix(self.A1, "A1", (n, n)))
        set_("A2", _real_matrix(self.A2, "A2", (n, n)))
        D = np.asarray(self.D, dtype=float).reshape(n, -1)
        m = D.shape[1]
        set_("D", _real_matrix(D, "D", (n, m)))
        set_("R", _real_matrix(np.asarray(self.R, float).reshape(m, m), "R", (m, m)))
        set_("E", _real_matrix(np.asarray(self.E, float).reshape(m, n), "E", (m, n)))
        names = tuple(f"q{i + 1}" for i in range(n)) if self.names is None else tuple(self.names)
        if len(names) != n:
            raise RFAError(f"`names` must hold {n} names, got {len(names)}")
        set_("names", names)
        set_("lags", _frozen(np.atleast_1d(self.lags).astype(float)))
        set_("lag_matrices", _frozen(np.asarray(self.lag_matrices, float).reshape(-1, n, n)))
        if self.lag_matrices.shape[0] != self.lags.size:
            raise RFAError(f"`lag_matrices` must hold one (n, n) matrix per lag ({self.lags.size}), "
                           f"got {self.lag_matrices.shape[0]}")
        for name in ("k", "fit_error"):
            if getattr(self, name) is not None:
                set_(name, _frozen(getattr(self, name)))
        if self.A_data is not None:
            set_("A_data", _frozen(self.A_data, complex))
        set_("options", dict(self.options))
        lam, V = (np.diag(self.R).astype(complex), np.eye(m)) if _is_diagonal(self.R) else np.linalg.eig(self.R)
        if np.any(lam.real >= 0):
            raise RFAError(f"the lag poles (eigenvalues of `R`) must have Re < 0, got {lam}")
        Dv = self.D @ V
        Ev = np.linalg.solve(V, self.E) if m else self.E.astype(complex)
        set_("_modal", (lam, Dv.astype(complex), Ev.astype(complex)))

    # -- contract ------------------------------------------------------------------------------

    @property
    def n(self) -> int:
        """Number of generalized coordinates."""
        return self.A0.shape[0]

    @property
    def n_lag(self) -> int:
        """Number of lag states m (= sum of the pole ranks in a minimal realization)."""
        return self.R.shape[0]

    def A(self, p, side=None) -> np.ndarray:
        """A(p) of Eq. 1, shape p.shape + (n, n), complex; ``side`` is ignored (no cut).

        Parameters
        ----------
        p : complex array_like, any shape
            Dimensionless Laplace variable [U/L].
        """
        p = _as_p(p)
        flat = p.ravel()[:, None, None]
        lam, Dv, Ev = self._modal
        out = self.A0 + self.A1 * flat + self.A2 * flat**2
        if lam.size:
            g = flat[:, :, 0] / (flat[:, :, 0] - lam)                     # (N, m)
            out = out + np.einsum("im,Nm,mj->Nij", Dv, g, Ev)
        return out.reshape(p.shape + (self.n, self.n))

    def dA(self, p, side=None) -> np.ndarray:
        """dA/dp = A1 + 2 A2 p - D (pI - R)^-2 R E [L/U], shape p.shape + (n, n)."""
        p = _as_p(p)
        flat = p.ravel()[:, None, None]
        lam, Dv, Ev = self._modal
        out = (self.A1 + 2.0 * self.A2 * flat).astype(complex)
        if lam.size:
            g = -lam / (flat[:, :, 0] - lam) ** 2
            out = out + np.einsum("im,Nm,mj->Nij", Dv, g, Ev)
        return out.reshape(p.shape + (self.n, self.n))

    # -- poles ---------------------------------------------------------------------------------

    @property
    def poles(self) -> np.ndarray:
        """Distinct lag poles p_j [U/L] (real for jones/roger/minimum_state), in increasing |p|."""
        groups = _pole_groups(self._modal[0])
        poles = np.array([self._modal[0][g].mean() for g in groups])
        return poles.real if np.all(poles.imag == 0) else poles

    @property
    def pole_ranks(self) -> tuple:
        """Rank of each pole's residue matrix (order of ``poles``)."""
        lam, Dv, Ev = self._modal
        ranks = []
        for g in _pole_groups(lam):
            res = Dv[:, g] @ Ev[g, :]
            ranks.append(_rank(res))
        return tuple(ranks)

    def residues(self) -> np.ndarray:
        """Residue matrices of A at each pole, lim (p - p_j) A(p) = p_j D_j E_j, shape (J, n, n)."""
        lam, Dv, Ev = self._modal
        out = [lam[g].mean() * (Dv[:, g] @ Ev[g, :]) for g in _pole_groups(lam)]
        out = np.array(out).reshape(-1, self.n, self.n)
        return out.real if np.all(np.abs(out.imag) <= 1e-14 * max(1.0, np.abs(out).max(initial=0))) else out

    def unreduced_A(self, p) -> np.ndarray:
        """A0 + A1 p + A2 p^2 + sum_j A_{j+2} p/(p + beta_j) from ``lags``/``lag_matrices``."""
        p = _as_p(p)
        flat = p.ravel()[:, None, None]
        out = self.A0 + self.A1 * flat + self.A2 * flat**2 + 0j
        for beta, Aj in zip(self.lags, self.lag_matrices):
            out = out + Aj * (flat / (flat + beta))
        return out.reshape(p.shape + (self.n, self.n))

    # -- selection, output ---------------------------------------------------------------------

    def index(self, name: str) -> int:
        """Position of a mode by name."""
        try:
            return self.names.index(name)
        except ValueError:
            raise RFAError(f"unknown mode name {name!r}; valid names: {', '.join(self.names)}") from None

    def subset(self, names) -> "RationalModel":
        """The model restricted to the modes ``names`` (rows and columns), re-minimized."""
        names = (names,) if isinstance(names, str) else tuple(names)
        idx = np.array([self.index(s) for s in names])
        if idx.size == 0 or len(set(names)) != len(names):
            raise RFAError(f"`modes` must name distinct modes, got {names!r}")
        ix = np.ix_(idx, idx)
        lagm = self.lag_matrices[:, idx[:, None], idx[None, :]]
        D, R, E, lags, lagm = minimal_realization(self.lags, lagm)
        return replace(self, names=names, A0=self.A0[ix], A1=self.A1[ix], A2=self.A2[ix], D=D, R=R, E=E,
                       lags=lags, lag_matrices=lagm,
                       A_data=None if self.A_data is None else self.A_data[:, idx[:, None], idx[None, :]],
                       fit_error=None if self.fit_error is None else self.fit_error[ix])

    def to_dict(self) -> dict:
        """JSON-ready dictionary: coefficients, poles [re, im], ranks, fit errors, k grid."""
        cx = lambda a: np.stack([np.real(a), np.imag(a)], axis=-1).tolist()  # noqa: E731
        return {
            "method": self.method, "names": list(self.names), "source": self.source,
            "A0": self.A0.tolist(), "A1": self.A1.tolist(), "A2": self.A2.tolist(),
            "D": self.D.tolist(), "R": self.R.tolist(), "E": self.E.tolist(),
            "lags": self.lags.tolist(), "lag_matrices": self.lag_matrices.tolist(),
            "poles": cx(np.asarray(self.poles, complex)), "pole_ranks": list(self.pole_ranks),
            "n_lag": self.n_lag,
            "k": None if self.k is None else self.k.tolist(),
            "fit_error": None if self.fit_error is None else self.fit_error.tolist(),
            "fit_error_max": None if self.fit_error is None else float(np.max(self.fit_error)),
            "options": _jsonable(dict(self.options)),
        }


def _jsonable(x):
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    return x


def _is_diagonal(R):
    return np.count_nonzero(R - np.diag(np.diag(R))) == 0


def _pole_groups(lam, tol=1e-10):
    """Indices of (numerically) equal eigenvalues, groups in increasing |lambda|."""
    order = np.argsort(np.abs(lam), kind="stable")
    groups = []
    for i in order:
        for g in groups:
            if abs(lam[i] - lam[g[0]]) <= tol * max(1.0, abs(lam[g[0]])):
                g.append(i)
                break
        else:
            groups.append([i])
    return [np.array(g) for g in groups]


def _rank(M, tol=RANK_TOL):
    s = np.linalg.svd(M, compute_uv=False)
    return int(np.sum(s > tol * s[0])) if s.size and s[0] > 0 else 0


def _as_p(p):
    try:
        return np.asarray(p, dtype=complex)
    except (TypeError, ValueError):
        raise RFAError(f"`p` must be a complex number or array, got {p!r}") from None


def minimal_realization(lags, lag_matrices, tol=RANK_TOL):
    """D, R, E of sum_j A_j p/(p + beta_j) with as many states per pole as the rank of A_j.

    Parameters
    ----------
    lags : array_like, shape (J,)
        beta_j > 0 [U/L]; equal values are merged (their matrices added).
    lag_matrices : array_like, shape (J, n, n)
    tol : float
        Singular values below tol * s_max of a residue are dropped.

    Returns
    -------
    D (n, m), R (m, m), E (m, n), lags (J',), lag_matrices (J', n, n)
        With A_j = U_j S_j V_j^T: D = [U_j S_j], E = [V_j^T], R = blockdiag(-beta_j I).
    """
    lags = np.atleast_1d(np.asarray(lags, float))
    mats = np.asarray(lag_matrices, float).reshape(lags.size, *np.shape(lag_matrices)[-2:])
    n = mats.shape[-1]
    merged_b, merged_A = [], []
    for b, Aj in zip(lags, mats):
        for i, mb in enumerate(merged_b):
            if abs(b - mb) <= 1e-12 * max(1.0, b):
                merged_A[i] = merged_A[i] + Aj
                break
        else:
            merged_b.append(float(b))
            merged_A.append(Aj.copy())
    Ds, Es, diag = [], [], []
    for b, Aj in zip(merged_b, merged_A):
        U, s, Vt = np.linalg.svd(Aj)
        r = int(np.sum(s > tol * s[0])) if s[0] > 0 else 0
        Ds.append(U[:, :r] * s[:r])
        Es.append(Vt[:r])
        diag += [-b] * r
    D = np.hstack(Ds) if Ds else np.zeros((n, 0))
    E = np.vstack(Es) if Es else np.zeros((0, n))
    return D, np.diag(diag).reshape(len(diag), len(diag)), E, np.array(merged_b), \
        np.array(merged_A).reshape(-1, n, n)


def _rational_from_lags(method, names, A0, A1, A2, lags, lag_matrices, **kw) -> RationalModel:
    D, R, E, lags, lag_matrices = minimal_realization(lags, lag_matrices)
    return RationalModel(method=method, names=names, A0=A0, A1=A1, A2=A2, D=D, R=R, E=E, lags=lags,
                         lag_matrices=lag_matrices, **kw)


# ----------------------------------------------------------------------------------------------
# sources of A(ik)


@dataclass(frozen=True, eq=False)
class FrequencyData:
    """Samples A(ik) to fit: a source of its own.

    Parameters
    ----------
    k : array_like, shape (n_k,)
        Reduced frequencies [U/L], >= 0, increasing.
    A : array_like, shape (n_k, n, n), complex
        A(ik).
    names : sequence of str, optional
    A_static : array_like, shape (n, n), optional
        A(0) (needed by ``match_static`` unless k[0] = 0).
    apparent_mass : array_like, shape (n, n), optional
        The p^2 coefficient (needed by ``apparent_mass=True``).
    label : str
    """

    k: np.ndarray
    A: np.ndarray
    names: tuple = None
    A_static: np.ndarray = None
    apparent_mass: np.ndarray = None
    label: str = "data"

    def __post_init__(self):
        k = np.asarray(self.k, float).ravel()
        A = np.asarray(self.A, complex)
        if A.ndim != 3 or A.shape[0] != k.size or A.shape[1] != A.shape[2]:
            raise RFAError(f"`A` must have shape (n_k, n, n) with n_k = {k.size}, got {A.shape}")
        if k.size < 1 or np.any(k < 0) or np.any(np.diff(k) <= 0) or not np.all(np.isfinite(k)):
            raise RFAError("`k` must be finite, >= 0 and increasing")
        object.__setattr__(self, "k", _frozen(k))
        object.__setattr__(self, "A", _frozen(A, complex))
        n = A.shape[1]
        object.__setattr__(self, "names", tuple(self.names) if self.names else tuple(f"q{i + 1}" for i in range(n)))
        if self.A_static is None and k[0] == 0:
            object.__setattr__(self, "A_static", _frozen(A[0].real))

    @property
    def n(self) -> int:
        return self.A.shape[1]

    def sample(self, k):
        """A(ik) at the stored k (``k`` must be a subset of them)."""
        k = np.asarray(k, float)
        idx = np.searchsorted(self.k, k)
        idx = np.clip(idx, 0, self.k.size - 1)
        if not np.allclose(self.k[idx], k, rtol=1e-12, atol=1e-15):
            raise RFAError("`k` of the fit must be among the k of the FrequencyData (give k_fit among data.k)")
        return self.A[idx]


@dataclass(frozen=True, eq=False)
class OscillatingSource:
    """A(p) of the frequency-domain doublet-element solver (``aero.oscillating.oscillating_transfer``).

    Parameters
    ----------
    grid : aero.grid.Grid
    modes : sequence of modes (``aero.modes``)
    symmetry : {+1, -1}
    formulation : str
        A key of ``aero.oscillating.FORMULATIONS`` (default "continuous").

    Notes
    -----
    Defined for Re p >= 0 (a source to fit, and the k-method's A(ik); not a flutter model of the
    nonlinear solver). Evaluations are remembered by p (up to ``CACHE_SIZE`` values) so that a
    k-method sweep repeated over densities solves each k once. ``apparent_mass()`` is the p^2
    coefficient from real p so large that the wake has vanished (exp(-2 p dx) < 1e-30): there
    A(p) is a quadratic in p.
    """

    grid: object
    modes: tuple
    symmetry: int = 1
    formulation: str = "continuous"
    _operator: object = field(init=False, repr=False, compare=False, default=None)
    _cache: dict = field(init=False, repr=False, compare=False, default=None)

    def __post_init__(self):
        object.__setattr__(self, "modes", tuple(self.modes))
        object.__setattr__(self, "_cache", {})

    @property
    def names(self) -> tuple:
        return tuple(m.name for m in self.modes)

    @property
    def n(self) -> int:
        return len(self.modes)

    def A(self, p, side=None):
        """A(p) [q S] for Re p >= 0, shape p.shape + (n, n) (the operator is set up once)."""
        if self._operator is None:
            from .oscillating import oscillating_operator

            object.__setattr__(self, "_operator", oscillating_operator(self.grid, self.modes, self.symmetry,
                                                                       formulation=self.formulation))
        p = _as_p(p)
        flat = p.ravel()
        cache = self._cache
        missing = np.array([z for z in dict.fromkeys(flat.tolist()) if z not in cache], dtype=complex)
        if missing.size:
            if len(cache) + missing.size > CACHE_SIZE:
                cache.clear()
            cache.update(zip(missing.tolist(), self._operator.transfer(missing).A))
        out = np.array([cache[z] for z in flat.tolist()]).reshape(flat.size, self.n, self.n)
        return out.reshape(p.shape + (self.n, self.n))

    def dA(self, p, side=None):
        """dA/dp by a central difference along the imaginary direction, h = 1e-5 max(1, |p|)
        (A is analytic for Re p > 0; stays on Re p >= 0); about 1e-9 relative."""
        p = _as_p(p)
        h = 1e-5 * np.maximum(1.0, np.abs(p.ravel()))
        A = self.A(np.concatenate([p.ravel() + 1j * h, p.ravel() - 1j * h]))
        d = (A[:h.size] - A[h.size:]) / (2j * h)[:, None, None]
        return d.reshape(p.shape + (self.n, self.n))

    def apparent_mass(self) -> np.ndarray:
        """The p^2 coefficient [q S (L/U)^2] from A at three large real p."""
        P = 35.0 / self.grid.dx                                        # 2 P dx = 70: e^-70 ~ 4e-31
        A = self.A(np.array([P, 2 * P, 3 * P]))
        return ((A[0] - 2 * A[1] + A[2]) / (2 * P * P)).real


def _source_label(source) -> str:
    if isinstance(source, FrequencyData):
        return source.label
    if isinstance(source, OscillatingSource):
        return f"oscillating ({source.formulation})"
    if isinstance(source, TheodorsenModel):
        return "theodorsen"
    if isinstance(source, AeroModel):
        return f"phi (T = {source.T:.6g}, k = {source.k})"
    if _is_indicial(source):
        return f"phi ({source.pressure} pressure)"
    return type(source).__name__


def _is_indicial(source) -> bool:
    return hasattr(source, "normalized_deficiency") and hasattr(source, "K_inf")


def _frequency_source(source):
    """A TransferModel-like object (A, names, n) for roger/minimum_state/phi_frequency."""
    if _is_indicial(source):
        return AeroModel.from_indicial(source)
    if isinstance(source, FrequencyData) or (callable(getattr(source, "A", None)) and hasattr(source, "names")):
        return source
    raise RFAError("`source` must be a TransferModel (A(p), names), an OscillatingSource, FrequencyData or an "
                   f"IndicialResult, got {type(source).__name__}")


def _sample(source, k):
    if isinstance(source, FrequencyData):
        return source.sample(k)
    return np.asarray(source.A(1j * np.asarray(k, float)), complex)


def _static(source):
    if isinstance(source, FrequencyData):
        if source.A_static is None:
            raise RFAError("`match_static` needs A(0): give FrequencyData(A_static=...) or data at k = 0")
        return np.asarray(source.A_static, float)
    return np.asarray(source.A(np.array([0.0 + 0.0j]))[0]).real


def _apparent_mass(source, value):
    """The p^2 coefficient: an (n, n) array, or True for the source's own."""
    if value is True:
        if isinstance(source, FrequencyData):
            if source.apparent_mass is None:
                raise RFAError("`apparent_mass` = True needs FrequencyData(apparent_mass=...)")
            return np.asarray(source.apparent_mass, float)
        if isinstance(source, _DeficiencyModel):
            return np.asarray(source.D2, float)
        if callable(getattr(source, "apparent_mass", None)):
            return np.asarray(source.apparent_mass(), float)
        if isinstance(source, RationalModel):
            return np.asarray(source.A2, float)
        raise RFAError(f"`apparent_mass` = True: the source {type(source).__name__} has no apparent masses; "
                       "pass the (n, n) matrix")
    return _real_matrix(value, "apparent_mass", (source.n, source.n))


# ----------------------------------------------------------------------------------------------
# grids and errors


def _positive_real(value, name, allow_zero=False):
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real) or not np.isfinite(value) \
            or value < 0 or (value == 0 and not allow_zero):
        raise RFAError(f"`{name}` must be a finite number {'>= 0' if allow_zero else '> 0'}, got {value!r}")
    return float(value)


def _count(value, name, low):
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral) or value < low:
        raise RFAError(f"`{name}` must be an integer >= {low}, got {value!r}")
    return int(value)


def k_grid(k_min: float, k_max: float, n_k: int, spacing: str = "geometric") -> np.ndarray:
    """Reduced frequencies of a fit [U/L], shape (n_k,).

    Parameters
    ----------
    k_min, k_max : float
        0 <= k_min < k_max (k_min > 0 for ``"geometric"``).
    n_k : int
        Number of values, >= 2.
    spacing : {"geometric", "linear"}
        Geometric (denser at low k, where A(ik) has its logarithmic terms) or uniform.
    """
    k_min = _positive_real(k_min, "k_min", allow_zero=True)
    k_max = _positive_real(k_max, "k_max")
    if k_min >= k_max:
        raise RFAError(f"`k_min` must be < `k_max`, got k_min = {k_min} and k_max = {k_max}")
    n_k = _count(n_k, "n_k", 2)
    if spacing == "geometric":
        if k_min == 0:
            raise RFAError("`k_min` must be > 0 for geometric spacing")
        return np.geomspace(k_min, k_max, n_k)
    if spacing == "linear":
        return np.linspace(k_min, k_max, n_k)
    raise RFAError(f"`spacing` must be one of geometric, linear, got {spacing!r}")


def held_out_k(k) -> np.ndarray:
    """Mid-points (geometric where k > 0) between consecutive fitted k: k values not in the fit."""
    k = np.asarray(k, float)
    lo, hi = k[:-1], k[1:]
    return np.where(lo > 0, np.sqrt(lo * hi), 0.5 * (lo + hi))


def entry_errors(A_model, A_ref) -> np.ndarray:
    """Per-entry error max_k |A_model - A_ref| / max_k |A_ref|, shape (n, n).

    Entries of A_ref that vanish (max below ``ZERO_ENTRY`` times the largest entry) are scaled by
    ``ZERO_ENTRY`` times the largest entry instead.
    """
    A_model, A_ref = np.asarray(A_model), np.asarray(A_ref)
    if A_model.shape != A_ref.shape or A_ref.ndim != 3:
        raise RFAError(f"A_model and A_ref must both have shape (n_k, n, n), got {A_model.shape} and {A_ref.shape}")
    return np.abs(A_model - A_ref).max(axis=0) / _entry_scale(A_ref)


def _entry_scale(A_ref):
    scale = np.abs(A_ref).max(axis=0)
    return np.maximum(scale, ZERO_ENTRY * scale.max())


# ----------------------------------------------------------------------------------------------
# variable projection for exponentials (Jones)


def fit_exponentials(t, y, n_terms: int, initial=None, sum_one: bool = True):
    """Least squares y(t) ~ sum_l a_l exp(-t/t_l) with sum_l a_l = 1, by variable projection.

    The amplitudes are linear (eliminated: a_J = 1 - sum_{l<J} a_l), the times nonlinear
    (Gauss-Newton/trust region in log(1/t_l) on the projected residual, several starts).

    Parameters
    ----------
    t : array_like, shape (N,)
        Times [L/U], >= 0.
    y : array_like, shape (N,) or (C, N)
        Curves; several curves share one set (least squares over all of them; NaNs are left out).
    n_terms : int
        Number of exponentials, >= 1.
    initial : array_like, shape (n_terms,), optional
        Starting times t_l [L/U] (default: several geometric sets over the data's time span).
    sum_one : bool
        Impose sum a_l = 1 (phi(0) = 1, C(0) kept).

    Returns
    -------
    dict
        ``a`` (n_terms,), ``t`` (n_terms,) in increasing t_l, ``rms`` residual, ``max`` residual,
        ``nfev``.
    """
    t = np.asarray(t, float).ravel()
    Y = np.atleast_2d(np.asarray(y, float))
    if Y.shape[-1] != t.size:
        raise RFAError(f"`y` must have {t.size} samples per curve, got shape {Y.shape}")
    n_terms = _count(n_terms, "n_terms", 1)
    ok = np.isfinite(Y)
    if not ok.any():
        raise RFAError("`y` holds no finite samples")
    weight = ok.sum(axis=0)
    ybar = np.where(ok, Y, 0.0).sum(axis=0) / np.maximum(weight, 1)  # shared set: LSQ of all = LSQ of mean
    keep = weight > 0
    tt, yy, w = t[keep], ybar[keep], np.sqrt(weight[keep])
    if tt.size < 2 * n_terms:
        raise RFAError(f"`y` must have at least {2 * n_terms} samples for {n_terms} terms, got {tt.size}")

    def amplitudes(u):
        Ex = np.exp(-np.outer(tt, np.exp(u)))
        if sum_one:
            M = (Ex[:, :-1] - Ex[:, -1:]) * w[:, None]
            rhs = (yy - Ex[:, -1]) * w
            a = np.linalg.lstsq(M, rhs, rcond=None)[0] if M.shape[1] else np.zeros(0)
            a = np.append(a, 1.0 - a.sum())
        else:
            a = np.linalg.lstsq(Ex * w[:, None], yy * w, rcond=None)[0]
        return a, (Ex @ a - yy) * w

    span = (max(tt.max(), 1e-12), max(np.min(np.diff(np.unique(tt))), 1e-12) if tt.size > 1 else 1.0)
    lo, hi = np.log(0.01 / span[0]), np.log(10.0 / span[1])
    starts = [np.log(1.0 / np.asarray(initial, float))] if initial is not None else \
        [np.linspace(np.log(c0 / span[0]), np.log(c1 / span[0]), n_terms) if n_terms > 1
         else np.array([np.log(c0 / span[0])]) for c0, c1 in ((1.0, 30.0), (3.0, 100.0), (0.3, 10.0), (10.0, 300.0))]
    best, nfev = None, 0
    for u0 in starts:
        u0 = np.clip(u0 + 1e-3 * np.arange(n_terms), lo + 1e-9, hi - 1e-9)
        sol = least_squares(lambda u: amplitudes(u)[1], u0, bounds=(lo, hi), x_scale=1.0,
                            xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=2000)
        nfev += sol.nfev
        if best is None or sol.cost < best.cost:
            best = sol
    a, r = amplitudes(best.x)
    times = np.exp(-best.x)
    order = np.argsort(times)
    resid = (np.exp(-np.outer(t, 1.0 / times)) @ a)[None, :] - Y
    return {"a": a[order], "t": times[order], "rms": float(np.sqrt(np.nanmean(resid**2))),
            "max": float(np.nanmax(np.abs(resid))), "nfev": int(nfev)}


def wagner_fit_coefficients(n_terms: int = 2) -> dict:
    """The exact 2-D normalized deficiency 2 (1 - Phi_Wagner(t)) fitted by ``fit_exponentials``
    on ``WAGNER_FIT_T`` (t in semichords): the numbers of ``JONES_COEFFICIENTS["fit"]``."""
    t = np.linspace(*WAGNER_FIT_T)
    return fit_exponentials(t, 2.0 * (1.0 - _th.wagner(t)), n_terms)


# ----------------------------------------------------------------------------------------------
# Jones


def _jones_terms(source, n_lags, coefficients, data, T, k, t_max, n_t):
    """(a, t_l, fit info, description) of the Jones deficiency."""
    if coefficients is not None:
        if _is_indicial(source):
            raise RFAError("`coefficients` (Wagner approximations) are 2-D only: the source is a 3-D indicial "
                           "result; fit its deficiency data instead (coefficients = None)")
        if isinstance(coefficients, str):
            if coefficients not in JONES_COEFFICIENTS:
                raise RFAError(f"`coefficients` must be one of {', '.join(JONES_COEFFICIENTS)} or (a, t), "
                               f"got {coefficients!r}")
            a, tl = JONES_COEFFICIENTS[coefficients]
            label = coefficients
        else:
            try:
                a, tl = (np.asarray(c, float).ravel() for c in coefficients)
            except (TypeError, ValueError):
                raise RFAError("`coefficients` must be a name or a pair (amplitudes, times)") from None
            label = "given"
        a, tl = np.asarray(a, float), np.asarray(tl, float)
        if a.size != tl.size or a.size < 1 or np.any(tl <= 0) or not np.all(np.isfinite(tl)) \
                or abs(a.sum() - 1.0) > 1e-9:
            raise RFAError("`coefficients` must hold equally many amplitudes and times, times > 0, "
                           f"amplitudes summing to 1, got a = {a}, t = {tl}")
        return a, tl, {"coefficients": label}
    n_lags = _count(n_lags, "n_lags", 1)
    kind = data or ("indicial" if _is_indicial(source) else "wagner" if isinstance(source, TheodorsenModel)
                    else "analytic")
    if kind == "indicial":
        if not _is_indicial(source):
            raise RFAError("`data` = 'indicial' needs an IndicialResult as the source")
        tt = source.fit_time
        y = source.normalized_deficiency[source.T_used]                 # (pairs, n_steps)
    elif kind == "analytic":
        if T is None:
            T = source.T if isinstance(source, AeroModel) else source.T_mean if _is_indicial(source) else None
        if k is None:
            k = source.k if isinstance(source, AeroModel) else source.exponent if _is_indicial(source) else None
        if T is None or k is None:
            raise RFAError("`data` = 'analytic' needs `T` and `k` (or a phi model as the source)")
        T, k = _positive_real(T, "T"), _count(k, "k", 1)
        t_max = 20.0 * T if t_max is None else _positive_real(t_max, "t_max")
        tt = np.linspace(0.0, t_max, _count(n_t, "n_t", 2 * n_lags))
        y = (1.0 + tt / T) ** -float(k)
    elif kind == "wagner":
        t_max = WAGNER_FIT_T[1] if t_max is None else _positive_real(t_max, "t_max")
        tt = np.linspace(0.0, t_max, _count(n_t, "n_t", 2 * n_lags))
        y = 2.0 * (1.0 - _th.wagner(tt))
    else:
        raise RFAError(f"`data` must be one of indicial, analytic, wagner, got {data!r}")
    res = fit_exponentials(tt, y, n_lags)
    info = {"data": kind, "time_rms": res["rms"], "time_max": res["max"], "t_fit": [float(tt[0]), float(tt[-1]), int(tt.size)]}
    if kind == "analytic":
        info.update(T=T, k=k)
    return res["a"], res["t"], info


def _deficiency_matrices(source):
    if _is_indicial(source):
        return AeroModel.from_indicial(source).matrices(), tuple(source.modes)
    if isinstance(source, _DeficiencyModel):
        return source.matrices(), source.names
    raise RFAError("`jones` needs the matrices of Eq. 30: the source must be an IndicialResult, an AeroModel or "
                   f"a TheodorsenModel, got {type(source).__name__}")


def _jones_reference(source, k):
    if _is_indicial(source):
        from .oscillating import indicial_laplace_transfer

        return indicial_laplace_transfer(source, 1j * k)
    return source.A(1j * k)


def jones(source, *, n_lags: int = 2, coefficients=None, data=None, T=None, k=None, t_max=None,
          n_t: int = 501, k_min: float = 0.01, k_max: float = 2.0, n_k: int = 40) -> RationalModel:
    """Jones-type approximation: phi(t) ~ sum_l a_l exp(-t/t_l), sum a_l = 1 (docs/rfa.md Eqs. 4-5).

    Parameters
    ----------
    source : IndicialResult, AeroModel or TheodorsenModel
        Gives the matrices K1(inf), K2(inf), D1, D2, C1(0), C2(0) of Eq. 30 and, unless
        ``coefficients`` is given, the data fitted.
    n_lags : int
        Number of exponential terms (= lag poles), >= 1.
    coefficients : {"rt_jones", "wp_jones", "fit"} or (amplitudes, times), optional
        2-D Wagner approximations (``JONES_COEFFICIENTS``; t in semichords) instead of a fit.
        Rejected for an IndicialResult source (3-D).
    data : {"indicial", "analytic", "wagner"}, optional
        What is fitted: the indicial solver's normalized deficiencies C(t_k)/C(0) of the pairs
        averaged into T (one set shared by all pairs; time axis ``fit_time``); Stark's
        (1 + t/T)^-k on t in [0, t_max]; or the exact 2-D deficiency 2 (1 - Phi_Wagner(t)).
        Default: "indicial" for an IndicialResult, "wagner" for a TheodorsenModel, else
        "analytic".
    T, k : float, int, optional
        phi of "analytic" [L/U] (default: the source's T and exponent).
    t_max, n_t : float, int
        Time span [L/U] (default 20 T, or 100 for "wagner") and samples of "analytic"/"wagner".
    k_min, k_max, n_k : float, float, int
        Geometric grid of reduced frequencies on which ``fit_error`` is measured against the
        source's A(ik) (for an IndicialResult: Eq. 30 with the computed deficiencies,
        ``aero.oscillating.indicial_laplace_transfer``).

    Returns
    -------
    RationalModel
        With lags 1/t_l, ``options`` holding a_l and t_l.
    """
    a, tl, info = _jones_terms(source, n_lags, coefficients, data, T, k, t_max, n_t)
    mats, names = _deficiency_matrices(source)
    K1, K2, D1, D2, C1, C2 = (mats[m] for m in ("K1_inf", "K2_inf", "D1", "D2", "C1_0", "C2_0"))
    betas = 1.0 / tl
    lag_matrices = np.array([-al * (C1 - b * C2) for al, b in zip(a, betas)])
    kk = k_grid(k_min, k_max, n_k)
    model = _rational_from_lags("jones", names, K1, K2 + D1 - a.sum() * C2, D2, betas, lag_matrices,
                                source=_source_label(source),
                                options={"amplitudes": a.tolist(), "times": tl.tolist(), **info,
                                         "k_min": k_min, "k_max": k_max, "n_k": n_k})
    ref = _jones_reference(source, kk)
    return replace(model, k=kk, A_data=ref, fit_error=entry_errors(model.A(1j * kk), ref))


# ----------------------------------------------------------------------------------------------
# Roger (Vepa)


def _check_lags(lags, name="lags"):
    try:
        b = np.atleast_1d(np.asarray(lags, float)).ravel()
    except (TypeError, ValueError):
        raise RFAError(f"`{name}` must be a list of positive numbers [U/L], got {lags!r}") from None
    if b.size == 0 or not np.all(np.isfinite(b)) or np.any(b <= 0):
        raise RFAError(f"`{name}` must be positive numbers [U/L] (poles -beta), got {lags!r}")
    return b


def default_lags(n_lags: int, k_min: float, k_max: float) -> np.ndarray:
    """Starting lags: geometric over [max(k_min, k_max/50), k_max] [U/L]."""
    return np.geomspace(max(k_min, k_max / 50.0), k_max, n_lags) if n_lags > 1 else np.array([0.5 * k_max])


@dataclass(frozen=True)
class _Problem:
    """The data of a frequency-domain fit: k, A(ik) and what is held fixed."""
    k: np.ndarray
    A: np.ndarray            # (n_k, n, n)
    A0: np.ndarray | None    # fixed static term
    A2: np.ndarray | None    # fixed apparent mass
    scale: np.ndarray        # (n, n) entry scales


def _prepare(source, k_min, k_max, n_k, k_fit, match_static, apparent_mass):
    src = _frequency_source(source)
    if k_fit is None and isinstance(src, FrequencyData):
        k = src.k
    elif k_fit is None:
        k = k_grid(k_min, k_max, n_k)
    else:
        k = np.asarray(k_fit, float).ravel()
        if k.size < 2 or np.any(k < 0) or np.any(np.diff(k) <= 0):
            raise RFAError("`k_fit` must hold at least 2 increasing values >= 0")
    A = _sample(src, k)
    A0 = _static(src) if match_static else None
    A2 = None if apparent_mass is False or apparent_mass is None else _apparent_mass(src, apparent_mass)
    return src, _Problem(k=k, A=A, A0=A0, A2=A2, scale=_entry_scale(A))


def _poly_basis(prob):
    """Real design columns (2 n_k, q) of the polynomial part and the data with fixed parts removed."""
    k = prob.k
    z, o = np.zeros_like(k), np.ones_like(k)
    cols = []
    Y = prob.A.copy()
    if prob.A0 is None:
        cols.append(np.concatenate([o, z]))
    else:
        Y = Y - prob.A0
    cols.append(np.concatenate([z, k]))
    if prob.A2 is None:
        cols.append(np.concatenate([-k * k, z]))
    else:
        Y = Y + (k * k)[:, None, None] * prob.A2
    n = prob.A.shape[1]
    Yr = np.concatenate([Y.real, Y.imag]).reshape(2 * k.size, n * n)
    return np.array(cols).T, Yr


def _lag_columns(k, betas):
    g = (1j * k)[:, None] / (1j * k[:, None] + betas[None, :])
    return np.concatenate([g.real, g.imag])


def _solve_columns(M, Y):
    """Least squares M X = Y with the columns of M scaled to unit norm."""
    s = np.linalg.norm(M, axis=0)
    s[s == 0] = 1.0
    X = np.linalg.lstsq(M / s, Y, rcond=None)[0]
    return X / (s[:, None] if X.ndim == 2 else s)


def _roger_solve(prob, betas):
    """Linear least squares for fixed lags -> (coefficients (q + J, n^2), residual (2 n_k, n^2))."""
    P, Yr = _poly_basis(prob)
    M = np.hstack([P, _lag_columns(prob.k, betas)])
    X = _solve_columns(M, Yr)
    return X, M @ X - Yr


def _unpack_roger(prob, X, n_poly, n):
    rows = iter(X[:n_poly])
    A0 = prob.A0 if prob.A0 is not None else next(rows).reshape(n, n)
    A1 = next(rows).reshape(n, n)
    A2 = prob.A2 if prob.A2 is not None else next(rows).reshape(n, n)
    lagm = X[n_poly:].reshape(-1, n, n)
    return A0, A1, A2, lagm


def _optimize_lags(residual, b0, k_max):
    """Nonlinear least squares over u = log beta of a projected residual function(betas)."""
    lo, hi = np.log(LAG_BOUNDS[0] * k_max), np.log(LAG_BOUNDS[1] * k_max)
    u0 = np.clip(np.log(b0), lo + 1e-6, hi - 1e-6)
    sol = least_squares(lambda u: residual(np.exp(u)), u0, bounds=(lo, hi), xtol=1e-10, ftol=1e-12,
                        max_nfev=400, diff_step=1e-6)
    return np.sort(np.exp(sol.x)), sol


def roger(source, *, n_lags: int = 4, lags=None, optimize: bool | None = None, k_min: float = 0.01,
          k_max: float = 2.0, n_k: int = 24, k_fit=None, match_static: bool = True,
          apparent_mass=False) -> RationalModel:
    """Roger's (Vepa's matrix) form A0 + A1 p + A2 p^2 + sum_j A_{j+2} p/(p + beta_j) (docs/rfa.md Eqs. 2, 6).

    Parameters
    ----------
    source : TransferModel, OscillatingSource, FrequencyData or IndicialResult
        Where A(ik) comes from (an IndicialResult means its phi model).
    n_lags : int
        Number of lags J (used when ``lags`` is None), >= 1.
    lags : sequence of float, optional
        beta_j > 0 [U/L]; given lags are kept unless ``optimize`` is True.
    optimize : bool, optional
        Optimize the lags by variable projection (default: True when ``lags`` is None).
    k_min, k_max, n_k : float, float, int
        Geometric grid of the fit [U/L] (``k_grid``), unless ``k_fit`` is given (or the source is
        ``FrequencyData``, whose k are all used by default).
    k_fit : array_like, optional
        Explicit reduced frequencies of the fit.
    match_static : bool
        A0 = A(0) of the source exactly (else A0 is fitted).
    apparent_mass : bool or array_like (n, n)
        A2 taken from the source's apparent masses (True) or given; False fits A2.

    Returns
    -------
    RationalModel
        ``options`` records the lags, whether they were optimized, and the optimizer's report.
    """
    src, prob = _prepare(source, k_min, k_max, n_k, k_fit, match_static, apparent_mass)
    n = src.n
    given = lags is not None
    betas = _check_lags(lags) if given else default_lags(_count(n_lags, "n_lags", 1), k_min, prob.k.max())
    optimize = (not given) if optimize is None else bool(optimize)
    info = {}
    if optimize:
        w = np.tile(1.0 / prob.scale.ravel(), 1)

        def residual(b):
            return (_roger_solve(prob, b)[1] * w).ravel()

        betas, sol = _optimize_lags(residual, betas, prob.k.max())
        info = {"nfev": int(sol.nfev), "optimizer_status": int(sol.status)}
    X, _ = _roger_solve(prob, betas)
    n_poly = _poly_basis(prob)[0].shape[1]
    A0, A1, A2, lagm = _unpack_roger(prob, X, n_poly, n)
    model = _rational_from_lags("roger", src.names, A0, A1, A2, betas, lagm, source=_source_label(source),
                                options={"lags": betas.tolist(), "lags_optimized": optimize,
                                         "match_static": bool(match_static),
                                         "apparent_mass": apparent_mass is not False and apparent_mass is not None,
                                         "k_min": float(prob.k.min()), "k_max": float(prob.k.max()),
                                         "n_k": int(prob.k.size), **info})
    return replace(model, k=prob.k, A_data=prob.A, fit_error=entry_errors(model.A(1j * prob.k), prob.A))


# ----------------------------------------------------------------------------------------------
# minimum state (Karpel)


def _ms_fit_D(prob, betas, E, W):
    """D (n, m) and the polynomial part for fixed E: one real LSQ per row r."""
    P, Yr = _poly_basis(prob)                                   # (2nk, q), (2nk, n*n)
    G = _lag_columns(prob.k, betas)                             # (2nk, m)
    n = prob.A.shape[1]
    Y = Yr.reshape(-1, n, n)
    q = P.shape[1]
    poly = np.zeros((q, n, n))
    D = np.zeros((n, betas.size))
    for r in range(n):
        # equations (k, c): sum_q P[k, q] X_q[r, c] + sum_i G[k, i] E[i, c] D[r, i] = Y[k, r, c]
        w = W[r]                                                 # (n,) weights of row r's entries
        blocks = [np.kron(np.eye(n), P[:, [j]]) for j in range(q)]  # each (2nk*n, n) ordered c-major
        lagb = np.concatenate([G * E[:, c] for c in range(n)])  # (n*2nk, m)
        M = np.hstack(blocks + [lagb])
        rhs = np.concatenate([Y[:, r, c] for c in range(n)])
        wr = np.repeat(w, P.shape[0])
        X = _solve_columns(M * wr[:, None], rhs * wr)
        for j in range(q):
            poly[j, r] = X[j * n:(j + 1) * n]
        D[r] = X[q * n:]
    return poly, D


def _ms_fit_E(prob, betas, D, W):
    """E (m, n) and the polynomial part for fixed D: one real LSQ per column c."""
    P, Yr = _poly_basis(prob)
    G = _lag_columns(prob.k, betas)
    n = prob.A.shape[1]
    Y = Yr.reshape(-1, n, n)
    q = P.shape[1]
    poly = np.zeros((q, n, n))
    E = np.zeros((betas.size, n))
    for c in range(n):
        w = W[:, c]
        blocks = [np.kron(np.eye(n), P[:, [j]]) for j in range(q)]
        lagb = np.concatenate([G * D[r] for r in range(n)])
        M = np.hstack(blocks + [lagb])
        rhs = np.concatenate([Y[:, r, c] for r in range(n)])
        wr = np.repeat(w, P.shape[0])
        X = _solve_columns(M * wr[:, None], rhs * wr)
        for j in range(q):
            poly[j, :, c] = X[j * n:(j + 1) * n]
        E[:, c] = X[q * n:]
    return poly, E


def _ms_residual(prob, betas, poly, D, E):
    P, Yr = _poly_basis(prob)
    n = prob.A.shape[1]
    G = _lag_columns(prob.k, betas)
    fitted = P @ poly.reshape(poly.shape[0], n * n) + np.einsum("ki,ri,ic->krc", G, D, E).reshape(-1, n * n)
    return (fitted - Yr).reshape(-1, n, n) / prob.scale


def _ms_als(prob, betas, E, max_iter, tol):
    """Alternating least squares from E; returns (poly, D, E, cost history)."""
    W = 1.0 / prob.scale
    history = []
    for _ in range(max_iter):
        poly, D = _ms_fit_D(prob, betas, E, W)
        poly, E = _ms_fit_E(prob, betas, D, W)
        norm = np.linalg.norm(E, axis=1, keepdims=True)          # balance D and E
        norm[norm == 0] = 1.0
        E, D = E / norm, D * norm.T
        cost = float(np.sum(_ms_residual(prob, betas, poly, D, E) ** 2))
        history.append(cost)
        if len(history) > 1 and history[-2] - cost <= tol * history[-2]:
            break
    return poly, D, E, history


def _ms_initial_E(prob, betas):
    """E rows from a Roger fit with the same lags: the first right singular vector of each A_{j+2}."""
    X, _ = _roger_solve(prob, betas)
    n = prob.A.shape[1]
    lagm = X[-betas.size:].reshape(-1, n, n)
    return np.array([np.linalg.svd(Aj / prob.scale)[2][0] for Aj in lagm])


def minimum_state(source, *, n_lags: int = 4, lags=None, optimize: bool = False, k_min: float = 0.01,
                  k_max: float = 2.0, n_k: int = 24, k_fit=None, match_static: bool = True,
                  apparent_mass=False, max_iter: int = 200, tol: float = 1e-10) -> RationalModel:
    """Karpel's minimum-state form A0 + A1 p + A2 p^2 + D (pI - R)^-1 E p (docs/rfa.md Eq. 1, section 4).

    R = diag(-beta_i), i = 1..n_lags: ``n_lags`` lag states in all. Alternating least squares
    (D with E fixed, E with D fixed; each entry weighted by 1/max_k |A_mn|) from the E of a Roger
    fit with the same lags; the lags given, or those of the optimal Roger fit with as many lags
    (variable projection), optionally optimized further by nonlinear least squares over log beta
    with the alternating solve inside (``optimize``).

    Parameters
    ----------
    source, k_min, k_max, n_k, k_fit, match_static, apparent_mass
        As for ``roger``.
    n_lags : int
        Number of lag states m (used when ``lags`` is None).
    lags : sequence of float, optional
        beta_i > 0 [U/L], one per state (length = number of states); default the lags of
        ``roger`` with ``n_lags`` optimized lags on the same data.
    optimize : bool
        Optimize the lags on the minimum-state cost itself (outer nonlinear least squares around
        the alternating solve; measured 30 s and 0.061 % -> 0.053 % on the cropped delta).
    max_iter, tol : int, float
        Alternating iterations and relative decrease of the cost that stops them.

    Returns
    -------
    RationalModel
        ``options`` records lags, ALS iterations and the final weighted cost.
    """
    src, prob = _prepare(source, k_min, k_max, n_k, k_fit, match_static, apparent_mass)
    n = src.n
    given = lags is not None
    betas = _check_lags(lags) if given else default_lags(_count(n_lags, "n_lags", 1), k_min, prob.k.max())
    optimize = bool(optimize)
    max_iter = _count(max_iter, "max_iter", 1)
    info = {}
    if not given:                                   # Roger's optimal lags (variable projection)
        w = 1.0 / prob.scale.ravel()
        betas, _ = _optimize_lags(lambda b: (_roger_solve(prob, b)[1] * w).ravel(), betas, prob.k.max())
    if optimize:
        # outer loop over the ALS cost in log beta (slow: about 30 s for 6 modes, 4 states)
        state = {"E": None}

        def residual(b):
            E0 = _ms_initial_E(prob, b) if state["E"] is None else state["E"]
            poly, D, E, _ = _ms_als(prob, b, E0, 30, 1e-8)
            state["E"] = E
            return _ms_residual(prob, b, poly, D, E).ravel()

        betas, sol = _optimize_lags(residual, betas, prob.k.max())
        info = {"nfev": int(sol.nfev), "optimizer_status": int(sol.status)}
    poly, D, E, history = _ms_als(prob, betas, _ms_initial_E(prob, betas), max_iter, tol)
    q = poly.shape[0]
    rows = iter(range(q))
    A0 = prob.A0 if prob.A0 is not None else poly[next(rows)]
    A1 = poly[next(rows)]
    A2 = prob.A2 if prob.A2 is not None else poly[next(rows)]
    order = np.argsort(betas)
    betas, D, E = betas[order], D[:, order], E[order]
    lagm = np.einsum("ri,ic->irc", D, E)
    model = RationalModel(method="minimum_state", names=src.names, A0=A0, A1=A1, A2=A2, D=D, R=np.diag(-betas), E=E,
                          lags=betas, lag_matrices=lagm, source=_source_label(source),
                          options={"lags": betas.tolist(), "lags_optimized": optimize,
                                   "match_static": bool(match_static),
                                   "apparent_mass": apparent_mass is not False and apparent_mass is not None,
                                   "k_min": float(prob.k.min()), "k_max": float(prob.k.max()),
                                   "n_k": int(prob.k.size), "als_iterations": len(history),
                                   "als_cost": history[-1], **info})
    return replace(model, k=prob.k, A_data=prob.A, fit_error=entry_errors(model.A(1j * prob.k), prob.A))


# ----------------------------------------------------------------------------------------------
# Eq. 34 fitted in the frequency domain


@dataclass(frozen=True, eq=False)
class PhiFrequencyModel(AeroModel):
    """Stark's Eq. 34 with constants fitted to A(ik): an ``AeroModel`` plus its fit record.

    K1_inf = A0, K2_inf = A1 (the sum K2(inf) + D1: D1 = 0), D2 = A2, C1_0 = B0, C2_0 = B1.

    Attributes (besides AeroModel's)
    --------------------------------
    k_fit : ndarray (n_k,)
        Reduced frequencies of the fit [U/L].
    A_data : ndarray (n_k, n, n)
        The fitted A(ik).
    fit_error : ndarray (n, n)
        ``entry_errors`` at ``k_fit``.
    source : str
    options : mapping
        ``T_optimized``, the search record, matching options.
    """

    k_fit: np.ndarray = None
    A_data: np.ndarray = None
    fit_error: np.ndarray = None
    source: str = ""
    options: dict = field(default_factory=dict)
    method: str = "phi_frequency"

    def subset(self, names) -> "PhiFrequencyModel":
        """The model restricted to the modes ``names``, its fit record sliced alike."""
        sub = super().subset(names)
        idx = np.array([self.index(s) for s in sub.names])
        ix = np.ix_(idx, idx)
        return replace(sub, A_data=_frozen(self.A_data[:, idx[:, None], idx[None, :]], complex),
                       fit_error=_frozen(self.fit_error[ix]))

    def to_dict(self) -> dict:
        out = super().to_dict()
        out.update(model="phi_frequency", source=self.source, k=self.k_fit.tolist(),
                   fit_error=self.fit_error.tolist(), fit_error_max=float(self.fit_error.max()),
                   options=_jsonable(dict(self.options)))
        return out


def _phi_solve(prob, T, k):
    """Linear LSQ of Eq. 34's constants for fixed T -> (X, weighted residual)."""
    P, Yr = _poly_basis(prob)
    phi = _th.phi_transform(1j * prob.k, T, k)
    pphi = 1j * prob.k * phi
    M = np.hstack([P, -np.concatenate([phi.real, phi.imag])[:, None], -np.concatenate([pphi.real, pphi.imag])[:, None]])
    X = _solve_columns(M, Yr)
    return X, (M @ X - Yr) / prob.scale.ravel()


def phi_frequency(source, *, T=None, k: int = 3, k_min: float = 0.05, k_max: float = 2.0, n_k: int = 6,
                  k_fit=None, match_static: bool = True, apparent_mass=False,
                  T_bounds=(0.2, 50.0)) -> PhiFrequencyModel:
    """Eq. 34's constants A0, A1, A2, B0, B1 by least squares on A(ik) (docs/rfa.md Eq. 7).

    A(p) = A0 + A1 p + A2 p^2 - (B0 + B1 p) pT F_k(pT): linear in the constants for fixed T;
    T given, or minimizing the scaled residual by a 1-D search in log T (a scan of 41 values
    over ``T_bounds``, then Brent's method between the neighbours of the best).

    Parameters
    ----------
    source : TransferModel, OscillatingSource, FrequencyData or IndicialResult
        Usually ``OscillatingSource``.
    T : float, optional
        Characteristic time [L/U] (e.g. 1.82 semispans = 2.55 root semichords on the cropped
        delta); optimized when None.
    k : int
        Exponent of phi (3 in 3-D, 1 in 2-D).
    k_min, k_max, n_k, k_fit
        Reduced frequencies of the fit (geometric ``k_grid`` unless ``k_fit``); with
        ``match_static`` 3 values are the fewest (4 real constants per entry, 2 equations per k).
    match_static : bool
        A0 = A(0) exactly.
    apparent_mass : bool or array_like (n, n)
        A2 from the source's apparent masses (True) or given.
    T_bounds : (float, float)
        Search interval of T [L/U].

    Returns
    -------
    PhiFrequencyModel
        An ``aero.transfer.AeroModel`` (no lag poles).
    """
    src, prob = _prepare(source, k_min, k_max, n_k, k_fit, match_static, apparent_mass)
    k = _count(k, "k", 1)
    n_unknown = 3 + (prob.A0 is None) - (prob.A2 is not None) + 1
    if 2 * prob.k.size - (prob.k[0] == 0) < n_unknown:
        raise RFAError(f"`n_k` = {prob.k.size} is too few: {n_unknown} real constants per entry need at least "
                       f"{(n_unknown + 1) // 2} values of k")
    info = {"T_optimized": T is None}
    if T is None:
        lo, hi = (np.log(_positive_real(b, "T_bounds")) for b in T_bounds)
        if lo >= hi:
            raise RFAError(f"`T_bounds` must be increasing, got {T_bounds!r}")
        cost = lambda u: float(np.sum(_phi_solve(prob, float(np.exp(u)), k)[1] ** 2))  # noqa: E731
        scan = np.linspace(lo, hi, 41)
        costs = np.array([cost(u) for u in scan])
        i = int(np.argmin(costs))
        a, b = scan[max(i - 1, 0)], scan[min(i + 1, scan.size - 1)]
        sol = minimize_scalar(cost, bounds=(a, b), method="bounded", options={"xatol": 1e-10})
        T = float(np.exp(sol.x))
        info.update(T_search=[float(np.exp(lo)), float(np.exp(hi))], T_at_bound=bool(i in (0, scan.size - 1)),
                    nfev=int(sol.nfev) + scan.size)
    else:
        T = _positive_real(T, "T")
    X, _ = _phi_solve(prob, T, k)
    n = src.n
    rows = iter(X)
    A0 = prob.A0 if prob.A0 is not None else next(rows).reshape(n, n)
    A1 = next(rows).reshape(n, n)
    A2 = prob.A2 if prob.A2 is not None else next(rows).reshape(n, n)
    B0, B1 = next(rows).reshape(n, n), next(rows).reshape(n, n)
    zero = np.zeros((n, n))
    info.update(match_static=bool(match_static),
                apparent_mass=apparent_mass is not False and apparent_mass is not None, n_k=int(prob.k.size))
    model = PhiFrequencyModel(K1_inf=A0, K2_inf=A1, D1=zero, D2=A2, C1_0=B0, C2_0=B1, T=T, k=k, names=src.names,
                              k_fit=_frozen(prob.k), A_data=_frozen(prob.A, complex), source=_source_label(source),
                              options=info)
    return replace(model, fit_error=_frozen(entry_errors(model.A(1j * prob.k), prob.A)))


# ----------------------------------------------------------------------------------------------
# registry

#: Fitting methods: name -> function(source, **options). rational ones return RationalModel,
#: ``phi_frequency`` an AeroModel (``PhiFrequencyModel``).
FITS = MappingProxyType({"jones": jones, "roger": roger, "minimum_state": minimum_state,
                         "phi_frequency": phi_frequency})

#: Methods that return a RationalModel (with lag poles).
RATIONAL_METHODS = ("jones", "roger", "minimum_state")


def _options_of(func):
    return tuple(name for name, p in inspect.signature(func).parameters.items() if p.kind == p.KEYWORD_ONLY)


def fit(method: str, source, **options):
    """Fit ``source`` with the registry method ``method``.

    Parameters
    ----------
    method : str
        A key of ``FITS``: "jones", "roger", "minimum_state", "phi_frequency".
    source
        See the method.
    **options
        Keyword options of any method (n_lags, lags, k_min, k_max, n_k, coefficients,
        match_static, apparent_mass, T, k, ...). Options the chosen method does not take are
        ignored (so one option set can drive several methods); a name that no method takes is
        rejected. Call the method itself for strict checking.

    Returns
    -------
    RationalModel or PhiFrequencyModel

    Raises
    ------
    RFAError
        Unknown method (the message lists the valid names) or option.
    """
    if method not in FITS:
        raise RFAError(f"`method` must be one of {', '.join(FITS)}, got {method!r}")
    known = set().union(*(_options_of(f) for f in FITS.values()))
    unknown = sorted(set(options) - known)
    if unknown:
        raise RFAError(f"unknown fit option(s) {', '.join(unknown)}; valid: {', '.join(sorted(known))}")
    func = FITS[method]
    accepted = _options_of(func)
    return func(source, **{k: v for k, v in options.items() if k in accepted})
