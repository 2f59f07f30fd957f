"""Stark's Eq. 34 with its constants fitted to A(ik) (docs/rfa.md)."""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .. import theodorsen as _th
from ..transfer import AeroModel
from .frequency_fit import _poly_basis, _prepare, _solve_columns
from .model import RFAError, _frozen, _jsonable
from .sources import _count, _positive_real, _source_label, entry_errors
from .spec import FitSpec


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


#: The default fit grid of ``phi_frequency`` [U/L]: n_k geometric values on [k_min, k_max]. Every
#: command fits on it (the ``[approximations]`` table clips k_min to at least K_MIN), so ``rfa`` and
#: ``flutter`` give the same model.
K_MIN, K_MAX, N_K = 0.05, 2.0, 6


def case_k(k_min: float = K_MIN, k_max: float = K_MAX) -> np.ndarray:
    """The fit grid of ``phi_frequency`` within a table's range [k_min, k_max] [U/L] (N_K values)."""
    return np.geomspace(max(float(k_min), K_MIN), float(k_max), N_K)


def phi_frequency(source, *, T=None, k: int = 3, k_min: float = K_MIN, k_max: float = K_MAX, n_k: int = N_K,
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
        Reduced frequencies of the fit (geometric ``k_grid`` unless ``k_fit``). Each k gives 2 real
        equations per entry (1 at k = 0); the unknowns are 4 real constants per entry with
        ``match_static`` (5 without, one fewer with ``apparent_mass``) and, when T is searched,
        T itself: with as many equations as linear constants every T interpolates exactly and the
        search would return rounding noise, so with ``match_static`` and T searched 3 values of
        k are the fewest (2 with T given). Fewer raise ``RFAError``.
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
    n_linear = 4 + (prob.A0 is None) - (prob.A2 is not None)   # A0?, A1, A2?, B0, B1 per entry
    n_unknown = n_linear + (T is None)   # a searched T is one more: with exactly n_linear equations
    n_equations = 2 * prob.k.size - int(prob.k[0] == 0)   # every T interpolates and T is rounding noise
    if n_equations < n_unknown:
        what = f"{n_linear} real constants per entry" + (" and the searched T" if T is None else "")
        need = next(m for m in range(1, n_unknown + 2) if 2 * m - int(prob.k[0] == 0) >= n_unknown)
        raise RFAError(f"`n_k` = {prob.k.size} is too few: {what} need at least {need} values of k"
                       + (" (or give T)" if T is None else ""))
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
        from scipy.optimize import minimize_scalar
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


def _phi_case_options(common):
    """[approximations]: Stark's exponent and the default grid ``case_k`` in the table's range (the
    flutter command's grid for the default range; the oscillating data holds these k too)."""
    return {"k_fit": case_k(common["k_min"], common["k_max"]), "k": common.get("phi_exponent", 3)}


SPEC = FitSpec("phi_frequency", phi_frequency, "Stark's Eq. 34 (phi(t) = (1 + t/T)^-k) with its constants and T "
               "fitted to A(ik): no lag poles, a branch cut", returns_rational=False, needs_lags=False,
               transfer=True, case_options=_phi_case_options)
