"""The rational model A(p) = A0 + A1 p + A2 p^2 + D (pI - R)^-1 E p and its minimal realization (docs/rfa.md)."""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np



#: Relative singular-value threshold of the residue ranks (minimal realization).
RANK_TOL = 1e-12
#: Range of optimized lags, as multiples of the largest fitted k (a lag far above the fitted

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

