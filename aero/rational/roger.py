"""Roger's form: A0 + A1 p + A2 p^2 + sum_j A_{j+2} p/(p + beta_j) (docs/rfa.md)."""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from .frequency_fit import (_check_lags, _optimize_lags, _poly_basis, _prepare, _roger_solve, _unpack_roger,
                            default_lags, lag_report)
from .model import RationalModel, _rational_from_lags
from .sources import _count, _source_label, entry_errors
from .spec import FitSpec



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
        info = lag_report(sol)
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


SPEC = FitSpec("roger", roger, "Roger's form: A0 + A1 p + A2 p^2 + sum_j A_j+2 p/(p + beta_j) by least squares "
               "on A(ik), lags given or optimized", returns_rational=True, needs_lags=True, transfer=True)
