"""Least squares on A(ik) shared by the frequency-domain fits: lags, bases, lag optimization (docs/rfa.md)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .model import RFAError
from .sources import FrequencyData, _apparent_mass, _entry_scale, _frequency_source, _sample, _static, k_grid


#: Range of optimized lags, as multiples of the largest fitted k (a lag far above the fitted
#: range only imitates a p term and gives a stiff, meaningless lag root).
LAG_BOUNDS = (1e-4, 10.0)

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


#: An optimized lag within this relative distance (in ln beta) of a bound of ``LAG_BOUNDS`` is reported
#: as at the bound (the bounded optimizer stays strictly inside: 0.2 % short of it is typical).
AT_BOUND = 0.01


def _optimize_lags(residual, b0, k_max):
    """Nonlinear least squares over u = log beta of a projected residual function(betas).

    Returns the sorted lags and the optimizer's report, with ``sol.at_bound`` (bool per sorted lag):
    the lag ended on ``LAG_BOUNDS`` x k_max, so the optimum lies outside the admitted range (a lag
    far above the fitted k imitates a p term; one far below, a static term).
    """
    lo, hi = np.log(LAG_BOUNDS[0] * k_max), np.log(LAG_BOUNDS[1] * k_max)
    u0 = np.clip(np.log(b0), lo + 1e-6, hi - 1e-6)
    from scipy.optimize import least_squares
    sol = least_squares(lambda u: residual(np.exp(u)), u0, bounds=(lo, hi), xtol=1e-10, ftol=1e-12,
                        max_nfev=400, diff_step=1e-6)
    u = np.sort(sol.x)
    sol.at_bound = (u - lo < AT_BOUND) | (hi - u < AT_BOUND)
    return np.exp(u), sol


def lag_report(sol) -> dict:
    """The optimizer's record of a lag fit: evaluations, status and the lags at their bounds."""
    return {"nfev": int(sol.nfev), "optimizer_status": int(sol.status),
            "lags_at_bound": [int(i) for i in np.flatnonzero(sol.at_bound)], "lag_bounds_k_max": list(LAG_BOUNDS)}

