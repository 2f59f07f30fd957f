"""Jones's form: the normalized deficiency as a sum of exponentials (docs/rfa.md)."""
from __future__ import annotations

from dataclasses import replace
from types import MappingProxyType

import numpy as np

from .. import theodorsen as _th
from ..transfer import AeroModel, TheodorsenModel, _DeficiencyModel
from .model import RFAError, RationalModel, _rational_from_lags
from .sources import _count, _is_indicial, _positive_real, _source_label, entry_errors, k_grid
from .spec import FitSpec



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
        from scipy.optimize import least_squares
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
        from ..oscillating import indicial_laplace_transfer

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



def _jones_case_options(common):
    """[approximations]: a named coefficient set if given, else ``n_lags`` exponentials."""
    if common.get("coefficients"):
        return {"coefficients": common["coefficients"]}
    return {"n_lags": common["n_lags"]}


SPEC = FitSpec("jones", jones, "Jones's form: the deficiency phi(t) as a sum of exponentials, "
               "fitted in time to the indicial deficiencies (or Wagner coefficients by name)",
               returns_rational=True, needs_lags=False, transfer=False, fits_indicial=True,
               case_options=_jones_case_options)
