"""Generalized Theodorsen function, Theodorsen's C(k), Wagner's function (Stark 1984, Eqs. 33-38).

Everything here is dimensionless, as in the paper: time ``t`` is measured in reference
lengths travelled (t·U/L), the Laplace variable ``p`` in U/L, the characteristic time ``T``
in L/U.  For the two-dimensional functions (Theodorsen, Wagner, Garrick, Jones) the
reference length is the semichord, so ``p = i k`` with the reduced frequency ``k = ωb/U``.

Conventions
-----------
* ``F(n, z) = e^z E_n(z) = ∫_0^∞ e^{-zt} (1+t)^{-n} dt`` (Eqs. 36-37), principal branch,
  analytic in the z-plane cut along the negative real axis.  On the cut itself the
  ``side`` argument picks the limit from above (``z + i0``, the default, which is also
  mpmath's value at ``-x + 0j``) or from below.  The sign of a zero imaginary part is
  never used.
* ``C(k)`` is Theodorsen's function of the reduced frequency for motion ``e^{ikt}``;
  Stark writes ``C(-ip)`` for the Laplace variable, ``pL{1 - Φ, p} = 1 - C(-ip)`` (Eq. 33).
* ``φ(t) = (1 + t/T)^{-k}`` is Stark's normalized deficiency function (Eq. 11);
  ``pL{φ, p} = pT F_k(pT)`` (Eq. 35) and ``1 - pT F_k(pT)/2`` is the generalized
  Theodorsen function.  With ``k = 1``, ``T = 4`` it is Garrick's approximation.

The algorithms and their measured accuracy are described in ``docs/theodorsen.md``.
"""
from __future__ import annotations

import bisect
import cmath
import math
import numbers
from functools import cache, lru_cache

import numpy as np

__all__ = [
    "F",
    "dF",
    "phi_transform",
    "phi_transform_dp",
    "phi_transform_and_dp",
    "generalized_theodorsen",
    "theodorsen",
    "theodorsen_p",
    "wagner",
    "WAGNER_METHODS",
    "garrick_wagner",
    "garrick_theodorsen",
    "jones_wagner",
    "jones_theodorsen",
    "MAX_ORDER",
]

#: Largest order ``n`` of ``F_n`` accepted (accuracy is verified for n = 1..16).
MAX_ORDER = 16

_SIDES = ("above", "below")

# --- tuning constants of F (measured, see docs/theodorsen.md) ----------------------------
_TERM_TOL = 1e-17  # truncation target of the series, relative to the smallest |E_n| served
_SERIES_RADIUS = 1.0  # |z| below which the power series is always used
_SERIES_S_MAX = 3.0  # series also where s = |z| + Re z <= this (near the cut) and |z| < R_n
_CF_S_COEF = 180.0  # continued-fraction depth m ≈ 180/s + 15 (error ~ exp(-2 sqrt(2 m s)))
_CF_S_CONST = 15.0
_HUGE = 1e150  # beyond: F_n = 1/z - n/z² to double precision
_SMALL_BATCH = 128  # batches up to this size go through the scalar loop `_evaluate_small` (measured crossover 64-256)
_SMALL_DEPTH = 128  # deepest continued fraction the scalar loop takes (the general path: 30000)
_SERIES_VECTOR_MIN = 16  # F alone on more points: their series terms summed by NumPy (`_series_terms_summed`)


# ==========================================================================================
# Argument checks
# ==========================================================================================
def _check_order(n, name="n"):
    """Return ``n`` as an int after checking it is an integer in ``[1, MAX_ORDER]``."""
    if isinstance(n, (bool, np.bool_)) or not isinstance(n, (numbers.Integral, float, np.floating)):
        raise ValueError(f"`{name}` must be an integer >= 1, got {n!r}")
    if isinstance(n, (float, np.floating)) and not float(n).is_integer():
        raise ValueError(f"`{name}` must be an integer >= 1, got {n!r}")
    n = int(n)
    if n < 1 or n > MAX_ORDER:
        raise ValueError(f"`{name}` must be an integer in [1, {MAX_ORDER}], got {n}")
    return n


def _check_side(side):
    if side not in _SIDES:
        raise ValueError(f"`side` must be one of {_SIDES}, got {side!r}")
    return 1.0 if side == "above" else -1.0


def _check_positive(value, name):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"`{name}` must be a real number > 0, got {value!r}") from None
    if not (np.isfinite(v) and v > 0):
        raise ValueError(f"`{name}` must be > 0, got {value!r}")
    return v


def _check_time(t):
    t = np.asarray(t, dtype=float)
    if np.any(t < 0):
        raise ValueError(f"`t` must be >= 0, got min {np.nanmin(t)!r}")
    return t


def _as_complex(z, name):
    try:
        return np.asarray(z, dtype=complex)
    except (TypeError, ValueError):
        raise ValueError(f"`{name}` must be a number or array of numbers, got {z!r}") from None


# ==========================================================================================
# F_n(z) = e^z E_n(z): region selection, power series, continued fraction
# ==========================================================================================
@lru_cache(maxsize=None)
def _stokes_radius(n):
    """Radius ``R_n`` beyond which the continued fraction is used even on the cut.

    The continued fraction (and the asymptotic series it reproduces at large |z|) misses
    the exponentially small term ``±iπ x^{n-1} e^{-x}/(n-1)!`` near the negative real axis;
    ``R_n`` is the smallest x where that term, relative to ``|F_n| ≈ 1/x``, is below 1e-17
    (R_1 = 44.5, R_3 = 51.5, R_4 = 54.5, R_16 = 100.5), and large enough for the large-|z| depth rule of `_cf_depth`.
    """
    x = 1.0
    floor = 1.5 * math.exp((6.0 + 0.15 * n) / 2.0)
    while True:
        log_rel = math.log(math.pi) + n * math.log(x) - x - math.lgamma(n)
        if log_rel < math.log(_TERM_TOL) and x > floor:
            return x
        x += 0.5


@lru_cache(maxsize=1)
def _series_radii():
    """Radii ``r_K`` up to which truncating the series after term ``K`` is enough.

    Criterion: ``r^K/K! < 1e-17 · max(0.1, e^{r - s_max}/(2(r + 1)))``, the second factor
    being a lower bound of ``|E_n|`` where the series is used (|E_n| ≈ e^{-Re z}/|z + n|).
    The table covers the series region of every order up to `MAX_ORDER`.
    """
    r_max = 1.01 * _stokes_radius(MAX_ORDER)
    r = np.geomspace(1e-12, r_max, 4000)
    scale = np.maximum(0.1, np.exp(r - _SERIES_S_MAX) / (2.0 * (r + 1.0)))
    log_tol = np.log(_TERM_TOL * scale)
    radii = []
    while True:
        k = len(radii)
        bad = np.nonzero(k * np.log(r) - math.lgamma(k + 1) >= log_tol)[0]
        if bad.size == 0:
            radii.append(np.inf)
            return np.array(radii)
        radii.append(r[bad[0] - 1] if bad[0] > 0 else 0.0)


def _series_terms(r):
    """Number of the last series term needed at radius ``r`` (int16 array)."""
    return np.searchsorted(_series_radii(), r, side="left").astype(np.int16)


def _cf_depth(n, r, s):
    """Depth ``m`` of the continued fraction at ``|z| = r``, ``s = |z| + Re z`` (int16 array).

    ``m = ceil(180/s + 15)`` (convergence like ``exp(-2 sqrt(2 m s))``, fitted on n = 1..8);
    for ``r >= R_n`` also at most ``ceil((30 - L)/(2L - 5 - 0.15 n))``, ``L = ln(r/1.5)``
    (measured depth at which the fraction reaches its large-|z| limit to 2e-16).
    """
    with np.errstate(divide="ignore"):
        m = _CF_S_COEF / s + _CF_S_CONST
    big = r >= _stokes_radius(n)
    L = np.log(r[big] / 1.5)
    m[big] = np.minimum(m[big], (30.0 - L) / (2.0 * L - 5.0 - 0.15 * n))
    return np.clip(np.ceil(m), 1, 30000).astype(np.int16)


def _level_counts(depth_sorted_desc, top):
    """``counts[j]`` = number of entries with depth >= j, for j = 0..top+1."""
    return np.searchsorted(-depth_sorted_desc.astype(np.int64), -np.arange(top + 2), side="right")


def _continued_fraction(n, z, m):
    """Continued fraction of ``F_n`` at points ``z`` (|z| >= 1) with depths ``m``.

    ``F_n(z) = 1/(z + n - 1·n/(z + n + 2 - 2(n+1)/(z + n + 4 - ...)))``, evaluated
    backwards from level ``m`` (points sorted by depth so every level works on a prefix).

    Returns
    -------
    f : complex ndarray, shape of z
        ``F_n(z)``.
    d : complex ndarray, shape of z
        ``F_n'(z) = F_n (n/t_1 - 1)/z`` with ``t_1`` the first tail of the fraction; this
        equals ``F_n - F_{n-1}`` without its cancellation at large |z|.
    """
    order = np.argsort(-m, kind="stable")
    zo = z[order]
    zn = zo + n
    ms = m[order]
    top = int(ms[0]) if ms.size else 0
    counts = _level_counts(ms, top)
    t = np.empty_like(zn)
    t1 = t
    for j in range(top, 0, -1):
        lo, hi = counts[j + 1], counts[j]
        t[lo:hi] = zn[lo:hi] + 2 * j  # new points start at b_j
        if j == 1:
            t1 = t.copy()
        tt = t[:hi]
        np.divide(-j * (n + j - 1), tt, out=tt)
        tt += zn[:hi]
        if j > 1:
            tt += 2 * (j - 1)
    f = np.empty_like(t)
    d = np.empty_like(t)
    fs = 1.0 / t
    f[order] = fs
    d[order] = fs * (n / t1 - 1.0) / zo
    return f, d


def _log_with_side(z, r, on_cut, sign):
    """``log z`` with the value on the cut chosen by ``sign`` (+1 above, -1 below)."""
    logz = np.log(z)
    logz[on_cut] = np.log(r[on_cut]) + 1j * sign * np.pi
    return logz


def _series(n, z, logz, K):
    """Power series of ``F_n`` at points ``z`` with truncation orders ``K``.

    ``E_n(z) = (-z)^{n-1}/(n-1)! (ψ(n) - log z) - Σ_{k≠n-1} (-z)^k/((k-n+1) k!)``
    (DLMF 8.19.8; Eq. 38 for n = 1), summed in nested form
    ``d_0 + w(d_1 + w/2 (d_2 + w/3 (...)))``, ``w = -z``, ``d_k = -1/(k-n+1)``, and
    multiplied by ``e^z``.  Returns complex ndarray, shape of z.
    """
    order = np.argsort(-K, kind="stable")
    w = -z[order]
    Ks = K[order]
    top = int(Ks[0]) if Ks.size else 0
    counts = _level_counts(Ks, top)
    d = [0.0 if k == n - 1 else -1.0 / (k - n + 1) for k in range(top + 1)]
    S = np.empty_like(w)
    for k in range(top, -1, -1):
        lo, hi = counts[k + 1], counts[k]
        S[lo:hi] = d[k]  # new points start at d_K
        ss = S[:lo]
        ss *= w[:lo]
        ss *= 1.0 / (k + 1)
        ss += d[k]
    wn = np.ones_like(w)
    for _ in range(n - 1):
        wn *= w
    psi = -np.euler_gamma + sum(1.0 / j for j in range(1, n))
    E = wn * ((psi - logz[order]) / math.factorial(n - 1)) + S
    out = np.empty_like(E)
    out[order] = np.exp(-w) * E
    return out


def _cut_half_jump(n, x, sign):
    """``F_n(-x ± i0) - Re F_n(-x)`` = ∓iπ x^{n-1} e^{-x}/(n-1)! and its z-derivative."""
    with np.errstate(divide="ignore"):
        logx = np.log(x)
    base = -sign * 1j * np.pi
    j = base * np.exp((n - 1) * logx - x - math.lgamma(n))
    jm = base * np.exp((n - 2) * logx - x - math.lgamma(n)) * (n - 1) if n > 1 else 0.0
    return j, j - jm


def _evaluate(n, z, sign, derivative):
    """``F_n`` (and ``F_n'`` if ``derivative``) on a flat complex array (see `F`)."""
    if z.size <= _SMALL_BATCH:
        small = _evaluate_small(n, z, derivative)
        if small is not None:
            return small[0], small[1]
    f, d, _ = _evaluate_general(n, z, sign, derivative)
    return f, d


def _evaluate_general(n, z, sign, derivative):
    """The vectorized evaluation: ``(F_n, F_n' or None, F_{n-1} or None)`` (see `_evaluate`).

    ``F_{n-1}`` is the second series in the series region and ``F_n - F_n'`` elsewhere
    (``F_0 = 1/z``); it is what `phi_transform_and_dp` reads for the value of ``φ``.
    """
    f = np.empty_like(z)
    d = np.empty_like(z) if derivative else None
    finite = np.isfinite(z)
    with np.errstate(invalid="ignore", over="ignore"):  # inf/nan entries are filled last
        r = np.abs(z)
        s = r + z.real
    finite &= np.isfinite(r)
    zero = r == 0
    on_cut = (z.imag == 0) & (z.real < 0)
    huge = finite & (r > _HUGE)
    series = finite & ~zero & ((r < _SERIES_RADIUS) | ((s <= _SERIES_S_MAX) & (r < _stokes_radius(n))))
    frac = finite & ~zero & ~series & ~huge

    below = np.empty_like(z) if derivative else None
    idx = np.nonzero(series)[0]
    if idx.size:
        zs, rs = z[idx], r[idx]
        logz = _log_with_side(zs, rs, on_cut[idx], sign)
        K = _series_terms(rs)
        f[idx] = _series(n, zs, logz, K)
        if derivative:
            prev = _series(n - 1, zs, logz, K) if n > 1 else 1.0 / zs
            d[idx] = f[idx] - prev
            below[idx] = prev

    idx = np.nonzero(frac)[0]
    if idx.size:
        zs, rs = z[idx], r[idx]
        fc, dc = _continued_fraction(n, zs, _cf_depth(n, rs, s[idx]))
        cut = np.nonzero(on_cut[idx])[0]
        if cut.size:
            jf, jd = _cut_half_jump(n, rs[cut], sign)
            fc[cut] += jf
            dc[cut] += jd
        f[idx] = fc
        if derivative:
            d[idx] = dc

    if np.any(huge):
        w = np.reciprocal(z[huge] / 16.0) / 16.0  # scaled: 1/z itself overflows near 1e308
        f[huge] = w * (1.0 - n * w)
        if derivative:
            d[huge] = -w * w * (1.0 - 2.0 * n * w)

    _fill_special(n, z, f, d, zero, finite)
    if derivative:
        rest = ~series
        below[rest] = f[rest] - d[rest]
    return f, d, below


def _fill_special(n, z, f, d, zero, finite):
    """Values at z = 0 (F_1 = ∞, F_n = 1/(n-1)) and at non-finite z (0 at ∞, nan at nan)."""
    inf = complex(np.inf, 0.0)
    f[zero] = inf if n == 1 else 1.0 / (n - 1)
    bad = ~finite
    f[bad] = np.where(np.isnan(z[bad]), complex(np.nan, np.nan), 0.0)
    if d is not None:
        d[zero] = inf if n <= 2 else 1.0 / (n - 1) - 1.0 / (n - 2)
        d[bad] = f[bad]


# --- scalar loop for small batches ---------------------------------------------------------
# A flutter solve asks for F at a handful of points at a time (one per root: 1-12), where the
# vectorized path costs ~15 NumPy calls per level of the series or fraction whatever the batch
# size.  The loop below does the same arithmetic in the same order on Python complex numbers.
# It takes points off the cut with 0 < |z| <= _HUGE; a batch with any other point goes the
# general way.


@cache
def _series_radii_list():
    return _series_radii().tolist()


@cache
def _series_coefficients(n):
    """``d_j = -1/(j - n + 1)`` (0 for j = n - 1) and the constants of `_series` for order n."""
    top = len(_series_radii_list())
    d = [0.0 if j == n - 1 else -1.0 / (j - n + 1) for j in range(top + 1)]
    inv = [1.0 / (j + 1) for j in range(top + 1)]
    psi = -np.euler_gamma + sum(1.0 / j for j in range(1, n))
    return d, inv, float(psi), float(math.factorial(n - 1))


@cache
def _fraction_coefficients(n):
    """``(-j (n + j - 1), 2 (j - 1))`` for levels j = 1 .. _SMALL_DEPTH of `_continued_fraction`."""
    return [(float(-j * (n + j - 1)), float(2 * (j - 1))) for j in range(1, _SMALL_DEPTH + 1)]


def _series_scalar(n, z, logz, K):
    """`_series` at one point (Python complex)."""
    d, inv, psi, fact = _series_coefficients(n)
    w = -z
    S = d[K]
    for j in range(K - 1, -1, -1):
        S = S * w * inv[j] + d[j]
    wn = 1.0
    for _ in range(n - 1):
        wn *= w
    return cmath.exp(z) * (wn * ((psi - logz) / fact) + S)


def _series_pair_scalar(n, z, logz, K):
    """``(F_n, F_{n-1})`` by `_series` at one point, the two sums in one loop (n >= 2)."""
    d, inv, psi, fact = _series_coefficients(n)
    e, _, psi0, fact0 = _series_coefficients(n - 1)
    w = -z
    S, S0 = d[K], e[K]
    for j in range(K - 1, -1, -1):
        c = inv[j]
        S = S * w * c + d[j]
        S0 = S0 * w * c + e[j]
    wn0 = 1.0
    for _ in range(n - 2):
        wn0 *= w
    ez = cmath.exp(z)
    return ez * (wn0 * w * ((psi - logz) / fact) + S), ez * (wn0 * ((psi0 - logz) / fact0) + S0)


def _evaluate_small(n, z, derivative):
    """``(F_n, F_n', F_{n-1})`` on a short flat array by scalar loops, or None.

    None when a point is on the cut, zero, beyond `_HUGE` or not finite, or needs a deeper
    fraction than `_SMALL_DEPTH` (the general path handles those).  The derivative and
    ``F_{n-1}`` are None unless ``derivative``.
    """
    radii = _series_radii_list()
    stokes = _stokes_radius(n)
    cf = _fraction_coefficients(n)
    fs, ds, bs = [], [], []
    later = [] if not derivative and z.size > _SERIES_VECTOR_MIN else None
    for i, q in enumerate(z.tolist()):
        x = q.real
        if not (q.imag != 0.0 or x > 0.0):
            return None
        r = abs(q)
        if not r <= _HUGE:  # also nan
            return None
        s = r + x
        if r < _SERIES_RADIUS or (s <= _SERIES_S_MAX and r < stokes):
            K = bisect.bisect_left(radii, r)
            if later is not None:
                later.append((i, K))
                fs.append(0j)
                continue
            logz = cmath.log(q)
            if derivative and n > 1:
                f, prev = _series_pair_scalar(n, q, logz, K)
            else:
                f = _series_scalar(n, q, logz, K)
                prev = 1.0 / q
            fs.append(f)
            if derivative:
                ds.append(f - prev)
                bs.append(prev)
            continue
        m = _CF_S_COEF / s + _CF_S_CONST if s > 0.0 else math.inf  # s = 0 on the cut's edge
        if r >= stokes:
            L = math.log(r / 1.5)
            m = min(m, (30.0 - L) / (2.0 * L - 5.0 - 0.15 * n))
        if not m <= _SMALL_DEPTH:
            return None
        m = max(math.ceil(m), 1)
        zn = q + n
        t = zn + 2 * m
        for a, b in cf[m - 1:0:-1]:
            t = a / t + zn + b
        t1 = t
        t = cf[0][0] / t + zn
        f = 1.0 / t
        fs.append(f)
        if derivative:
            dd = f * (n / t1 - 1.0) / q
            ds.append(dd)
            bs.append(f - dd)
    f = np.array(fs, dtype=complex)
    if later:
        idx, K = np.array(later).T
        f[idx] = _series_terms_summed(n, z[idx], K.max())
    if not derivative:
        return f, None, None
    return f, np.array(ds, dtype=complex), np.array(bs, dtype=complex)


def _series_terms_summed(n, z, K):
    """The power series of `_series` at points z off the cut, summed term by term to order K.

    ``S = Σ_j d_j w^j/j!`` with ``w^j/j!`` by a cumulative product (so no factorial is formed),
    every point to the largest order K of the batch (the terms past a point's own order are
    below 1e-17 of its sum), for many series points at once in a few NumPy calls instead of a
    Python loop over their terms; same error as the nested form (eps times the largest term).
    """
    d, _, psi, fact = _series_coefficients(n)
    w = -z
    with np.errstate(under="ignore"):
        terms = np.cumprod(w[:, None] / np.arange(1.0, K + 1.0), axis=1)
    S = terms @ np.asarray(d[1:K + 1]) + d[0]
    return np.exp(z) * (w ** (n - 1) * ((psi - np.log(z)) / fact) + S)


def _evaluate_with_below(n, z, sign):
    """``(F_n, F_n', F_{n-1})`` on a flat complex array, by the scalar loop when it applies."""
    if z.size <= _SMALL_BATCH:
        small = _evaluate_small(n, z, True)
        if small is not None:
            return small
    return _evaluate_general(n, z, sign, True)


def F(n, z, side="above"):
    """``F_n(z) = e^z E_n(z) = ∫_0^∞ e^{-zt} (1+t)^{-n} dt`` (Stark Eqs. 36-37).

    Parameters
    ----------
    n : int
        Order, ``1 <= n <= MAX_ORDER``.
    z : complex or real array_like, any shape
        Argument [-] (for Stark's Eq. 35, ``z = pT``).
    side : {"above", "below"}
        Limit taken for ``z`` exactly on the branch cut (negative real axis, whatever the
        sign of a zero imaginary part): ``z + i0`` (default; mpmath's value at ``-x + 0j``)
        or ``z - i0``.

    Returns
    -------
    complex ndarray, shape of ``z``
        ``F_n(z)``, principal branch; ``F_1(0) = ∞``, ``F_n(0) = 1/(n-1)``; 0 at ∞.

    Notes
    -----
    Power series for ``|z| < 1`` and near the cut (``|z| + Re z <= 3``, ``|z| < R_n``);
    backward-evaluated continued fraction elsewhere, with an analytic cut term for
    ``|z| >= R_n``.  No ``e^z`` or ``E_n`` is formed alone where either could overflow.
    Measured accuracy: max relative error ≈ 1e-14 against mpmath over
    ``1e-6 <= |z| <= 1e6``, all angles (``docs/theodorsen.md``).
    """
    n = _check_order(n)
    sign = _check_side(side)
    z = _as_complex(z, "z")
    f, _ = _evaluate(n, z.ravel(), sign, derivative=False)
    return f.reshape(z.shape)


def dF(n, z, side="above"):
    """Derivative ``dF_n/dz = F_n - F_{n-1}``, ``F_0 = 1/z``.

    Parameters
    ----------
    n : int
        Order, ``1 <= n <= MAX_ORDER``.
    z : complex or real array_like, any shape
        Argument [-].
    side : {"above", "below"}
        Side of the cut for ``z`` on the negative real axis (see `F`).

    Returns
    -------
    complex ndarray, shape of ``z``
        ``F_n'(z)``.  Where the continued fraction is used it is computed as
        ``F_n (n/t_1 - 1)/z`` (``t_1`` its first tail), which avoids the cancellation of
        ``F_n - F_{n-1} ≈ -1/z²`` at large |z|.  ``∞`` at ``z = 0`` for n <= 2.
    """
    n = _check_order(n)
    sign = _check_side(side)
    z = _as_complex(z, "z")
    _, d = _evaluate(n, z.ravel(), sign, derivative=True)
    return d.reshape(z.shape)


# ==========================================================================================
# Generalized Theodorsen function (Eqs. 34-35)
# ==========================================================================================
def phi_transform(p, T, k, side="above"):
    """``pL{φ, p} = pT F_k(pT)`` for ``φ(t) = (1 + t/T)^{-k}`` (Stark Eqs. 11, 35).

    Parameters
    ----------
    p : complex array_like, any shape
        Dimensionless Laplace variable [U/L].
    T : float
        Characteristic time [L/U], ``T > 0`` (Stark: 2.55 for the cropped delta, 4 for
        Garrick's 2-D approximation with L = semichord).
    k : int
        Exponent of φ, ``k >= 1`` (1 two-dimensional, 3 three-dimensional flow).
    side : {"above", "below"}
        Side of the cut for ``p`` on the negative real axis (see `F`).

    Returns
    -------
    complex ndarray, shape of ``p``
        ``pT F_k(pT)``; 0 at ``p = 0``.
    """
    T = _check_positive(T, "T")
    k = _check_order(k, "k")
    z = _as_complex(p, "p") * T
    out = np.zeros_like(z)
    nz = z != 0
    out[nz] = z[nz] * F(k, z[nz], side=side)
    return out


def phi_transform_dp(p, T, k, side="above"):
    """``d/dp [pT F_k(pT)] = T (F_k(z) + z F_k'(z))``, ``z = pT``.

    Computed as ``-k T F_{k+1}'(z)`` (from ``z F_k = 1 - k F_{k+1}``, Eq. 36), which has no
    cancellation at large |z|.  Used by the Newton iterations of the flutter solver.

    Parameters
    ----------
    p : complex array_like, any shape
        Dimensionless Laplace variable [U/L].
    T : float
        Characteristic time [L/U], ``T > 0``.
    k : int
        Exponent of φ, ``1 <= k < MAX_ORDER``.
    side : {"above", "below"}
        Side of the cut for ``p`` on the negative real axis (see `F`).

    Returns
    -------
    complex ndarray, shape of ``p``
        The derivative [L/U]; ``T/(k-1)`` at ``p = 0`` for k >= 2, ``∞`` for k = 1.
    """
    T = _check_positive(T, "T")
    k = _check_order(k, "k")
    if k >= MAX_ORDER:
        raise ValueError(f"`k` must be an integer in [1, {MAX_ORDER - 1}], got {k}")
    z = _as_complex(p, "p") * T
    out = np.full_like(z, complex(np.inf, 0.0) if k == 1 else T / (k - 1))
    nz = z != 0
    out[nz] = -k * T * dF(k + 1, z[nz], side=side)
    return out


def phi_transform_and_dp(p, T, k, side="above"):
    """``pT F_k(pT)`` and its p-derivative from one evaluation (`phi_transform`, `phi_transform_dp`).

    Both come from ``F_{k+1}`` at ``z = pT``: ``d/dp = -kT F_{k+1}'(z)`` as in
    `phi_transform_dp`, and ``F_k = F_{k+1} - F_{k+1}'`` (``F_k`` is the second series where
    the power series is used).  Agrees with the two separate functions to ~1e-15 relative
    (tests/test_theodorsen_fast.py); a flutter iteration needs both at the same points.

    Parameters
    ----------
    p : complex array_like, any shape
        Dimensionless Laplace variable [U/L].
    T : float
        Characteristic time [L/U], ``T > 0``.
    k : int
        Exponent of φ, ``1 <= k < MAX_ORDER``.
    side : {"above", "below"}
        Side of the cut for ``p`` on the negative real axis (see `F`).

    Returns
    -------
    phi : complex ndarray, shape of ``p``
        ``pT F_k(pT)`` [-]; 0 at ``p = 0``.
    dphi : complex ndarray, shape of ``p``
        Its derivative [L/U]; ``T/(k-1)`` at ``p = 0`` for k >= 2, ``∞`` for k = 1.
    """
    T = _check_positive(T, "T")
    k = _check_order(k, "k")
    if k >= MAX_ORDER:
        raise ValueError(f"`k` must be an integer in [1, {MAX_ORDER - 1}], got {k}")
    sign = _check_side(side)
    z = _as_complex(p, "p") * T
    flat = z.ravel()
    nz = flat != 0
    if nz.all():
        _, d, below = _evaluate_with_below(k + 1, flat, sign)
        return (flat * below).reshape(z.shape), ((-k * T) * d).reshape(z.shape)
    phi = np.zeros_like(flat)
    dphi = np.full_like(flat, complex(np.inf, 0.0) if k == 1 else T / (k - 1))
    if np.any(nz):
        zs = flat[nz]
        _, d, below = _evaluate_with_below(k + 1, zs, sign)
        phi[nz] = zs * below
        dphi[nz] = (-k * T) * d
    return phi.reshape(z.shape), dphi.reshape(z.shape)


def generalized_theodorsen(p, T, k, side="above"):
    """Generalized Theodorsen function ``1 - pT F_k(pT)/2`` (Stark Eqs. 34-37, Fig. 3).

    The counterpart of ``C(-ip)``: ``pL{φ, p}`` replaces ``pL{1 - Φ, p}/(1 - Φ(0))`` =
    ``2(1 - C(-ip))`` of Eq. 33.  With ``k = 1, T = 4`` it is Garrick's approximation.

    Parameters
    ----------
    p : complex array_like, any shape
        Dimensionless Laplace variable [U/L]; ``p = ik`` for harmonic motion.
    T : float
        Characteristic time [L/U], ``T > 0``.
    k : int
        Exponent of φ, ``k >= 1``.
    side : {"above", "below"}
        Side of the cut for ``p`` on the negative real axis (see `F`).

    Returns
    -------
    complex ndarray, shape of ``p``
        ``1 - pT F_k(pT)/2``; 1 at ``p = 0``, tends to 1/2 as ``|p| → ∞``.
    """
    return np.asarray(1.0 - 0.5 * phi_transform(p, T, k, side=side))


# ==========================================================================================
# Theodorsen's function
# ==========================================================================================
def theodorsen(k):
    """Theodorsen's function ``C(k) = H1^(2)(k)/(H1^(2)(k) + i H0^(2)(k))``.

    Parameters
    ----------
    k : real or complex array_like, any shape
        Reduced frequency ``ωb/U`` [-] (b = semichord), motion ``e^{ikt}``.

    Returns
    -------
    complex ndarray, shape of ``k``
        ``C(k) = F + iG``.  Real ``k > 0``: Hankel form (scipy.special.hankel2);
        ``C(0) = 1``; real ``k < 0``: ``conj C(-k)``; otherwise the analytic continuation
        ``C(k) = theodorsen_p(ik)``, analytic in the k-plane cut along the positive
        imaginary axis (p = ik on the negative real axis, the cut of Stark's C(-ip)).
    """
    k = _as_complex(k, "k")
    out = np.empty_like(k)
    real = k.imag == 0
    pos = real & (k.real >= _THEO_SMALL) & (k.real <= _THEO_LARGE)
    kp = k.real[pos]
    from scipy import special
    h1 = special.hankel2(1, kp)
    out[pos] = h1 / (h1 + 1j * special.hankel2(0, kp))
    out[real & (k.real == 0)] = 1.0
    neg = real & (k.real < 0)
    if np.any(neg):
        out[neg] = np.conj(theodorsen(-k.real[neg]))
    other = ~(pos | (real & (k.real <= 0)))  # complex k, and real k outside the Hankel range
    if np.any(other):
        out[other] = theodorsen_p(1j * k[other])
    return out


def theodorsen_p(p, side="above"):
    """``C(-ip) = K1(p)/(K0(p) + K1(p))`` in the Laplace variable (Stark Eq. 33).

    Parameters
    ----------
    p : complex array_like, any shape
        Dimensionless Laplace variable [U/b] (b = semichord).
    side : {"above", "below"}
        Limit for ``p`` exactly on the cut (negative real axis): ``p + i0`` or ``p - i0``.

    Returns
    -------
    complex ndarray, shape of ``p``
        ``C(-ip)``, analytic in the p-plane cut along the negative real axis; 1 at p = 0,
        1/2 as ``|p| → ∞``.  On the imaginary axis it equals the Hankel form:
        ``theodorsen_p(ik) = theodorsen(k)``.

    Notes
    -----
    ``1e-100 <= |p| <= 1e4``: exponentially scaled ``scipy.special.kve`` (no overflow); on
    the cut ``K_ν(x e^{±iπ}) = (-1)^ν K_ν(x) ∓ iπ I_ν(x)`` (DLMF 10.34.2) with scaled ``ive``.
    ``|p| > 1e4``: Hankel expansions of K0, K1 to ``p^-4``.  ``|p| < 1e-100``:
    ``1/(1 - p(ln(p/2) + γ))``.  Measured relative error vs mpmath: <= 5e-16.
    """
    sign = _check_side(side)
    p = _as_complex(p, "p")
    flat = p.ravel()
    out = np.empty_like(flat)
    r = np.abs(flat)
    cut = (flat.imag == 0) & (flat.real < 0)
    small = r < _THEO_SMALL
    large = r > _THEO_LARGE
    mid = ~(small | large)
    plain = mid & ~cut
    from scipy import special
    k1 = special.kve(1, flat[plain])
    out[plain] = k1 / (special.kve(0, flat[plain]) + k1)
    on_cut = mid & cut
    out[on_cut] = _theodorsen_on_cut(-flat.real[on_cut], sign)
    out[small] = _theodorsen_small(flat[small], r[small], cut[small], sign)
    out[large] = _theodorsen_large(flat[large])
    return out.reshape(p.shape)


_THEO_SMALL = 1e-100  # below: C = 1/(1 - p(ln(p/2) + γ)), exact to double
_THEO_LARGE = 1e4  # above: Hankel expansions of K0, K1 to 1/p^4 (error < 1e-16)
_HANKEL_K0 = (1.0, -1.0 / 8, 9.0 / 128, -225.0 / 3072, 11025.0 / 98304)
_HANKEL_K1 = (1.0, 3.0 / 8, -15.0 / 128, 315.0 / 3072, -14175.0 / 98304)


def _theodorsen_on_cut(x, sign):
    """``C(-ip)`` at ``p = -x ± i0`` from ``K_ν(x e^{±iπ}) = (-1)^ν K_ν(x) ∓ iπ I_ν(x)``.

    Both numerator and denominator are multiplied by ``e^{-x}`` so that the scaled
    ``kve = K e^x`` and ``ive = I e^{-x}`` appear (no overflow).
    """
    e = np.exp(-2.0 * x)
    from scipy import special
    k0 = e * special.kve(0, x) - sign * 1j * np.pi * special.ive(0, x)
    k1 = -e * special.kve(1, x) - sign * 1j * np.pi * special.ive(1, x)
    return k1 / (k0 + k1)


def _theodorsen_small(p, r, cut, sign):
    """``C(-ip)`` for ``|p| < 1e-100``: ``K1 ≈ 1/p``, ``K0 ≈ -(ln(p/2) + γ)``."""
    out = np.ones_like(p)
    nz = r > 0
    logp = _log_with_side(p[nz], r[nz], cut[nz], sign)
    out[nz] = 1.0 / (1.0 - p[nz] * (logp - math.log(2.0) + np.euler_gamma))
    return out


def _theodorsen_large(p):
    """``C(-ip)`` for ``|p| > 1e4`` from the Hankel expansions (DLMF 10.40.2); → 1/2 + 1/(8p)."""
    w = np.reciprocal(p / 16.0) / 16.0
    a0 = np.polynomial.polynomial.polyval(w, _HANKEL_K0)
    a1 = np.polynomial.polynomial.polyval(w, _HANKEL_K1)
    return a1 / (a0 + a1)


# ==========================================================================================
# Wagner's function
# ==========================================================================================
_WAGNER_DU = 0.125  # trapezoid step in u = ln x for the cut integral
_WAGNER_U = (math.log(1e-15), math.log(30.0))
_TALBOT_M = 24  # nodes of the fixed Talbot contour (roundoff ~ e^{0.4 M} eps)


@lru_cache(maxsize=1)
def _wagner_cut_nodes():
    """Nodes ``x_j`` and weights ``w_j g(x_j) e^{-2 x_j}`` of the cut integral (see `_wagner_cut`)."""
    u = np.arange(_WAGNER_U[0], _WAGNER_U[1] + _WAGNER_DU / 2, _WAGNER_DU)
    x = np.exp(u)
    from scipy import special
    k0, k1 = special.kve(0, x), special.kve(1, x)
    i0, i1 = special.ive(0, x), special.ive(1, x)
    denom = x**2 * ((k1 - k0) ** 2 * np.exp(-4.0 * x) + np.pi**2 * (i0 + i1) ** 2)
    weight = _WAGNER_DU * x * np.exp(-2.0 * x) / denom
    return x, weight


def _wagner_cut(t):
    """Φ(t) from the jump of C(-ip)/p across the negative real axis.

    ``Φ(t) = 1 - ∫_0^∞ e^{-xt} dx / (x² [(K1(x) - K0(x))² + π² (I0(x) + I1(x))²])``,
    from deforming the Bromwich contour of ``L^{-1}{C(-ip)/p}`` onto the cut (the pole at
    0 gives the 1; ``Im C(-x+i0) = -1/(x|D|²)`` by the Wronskian ``I0 K1 + I1 K0 = 1/x``).
    Trapezoid rule in ``u = ln x`` on [ln 1e-15, ln 30], step 1/8.
    """
    x, w = _wagner_cut_nodes()
    out = np.empty(t.shape)
    flat_t, flat_o = t.ravel(), out.reshape(-1)
    for lo in range(0, flat_t.size, 4096):
        tt = flat_t[lo : lo + 4096]
        flat_o[lo : lo + 4096] = 1.0 - np.exp(-np.outer(tt, x)) @ w
    return out


def _wagner_talbot(t):
    """Φ(t) by the fixed Talbot inversion of ``C(-ip)/p`` (Abate & Valkó 2004), M = 24.

    ``f(t) ≈ (r/M)[f̂(r)e^{rt}/2 + Σ_{j=1}^{M-1} Re(e^{tδ_j} f̂(δ_j)(1 + iσ_j))]``,
    ``r = 2M/(5t)``, ``δ_j = rθ_j(cot θ_j + i)``, ``σ_j = θ_j + (θ_j cot θ_j - 1) cot θ_j``,
    ``θ_j = jπ/M``.  ``Φ(0) = 1/2`` is returned exactly at ``t = 0``.
    """
    M = _TALBOT_M
    theta = np.arange(1, M) * np.pi / M
    cot = 1.0 / np.tan(theta)
    sigma = theta + (theta * cot - 1.0) * cot
    flat = t.ravel()
    out = np.full(flat.shape, 0.5)
    pos = flat > 0
    tp = flat[pos][:, None]
    r = 2.0 * M / (5.0 * tp)
    delta = r * theta * (cot + 1j)
    fhat = theodorsen_p(delta) / delta
    terms = np.real(np.exp(tp * delta) * fhat * (1.0 + 1j * sigma))
    f0 = theodorsen_p(r[:, 0]) / r[:, 0] * np.exp(r[:, 0] * tp[:, 0])
    out[pos] = r[:, 0] / M * (0.5 * f0.real + terms.sum(axis=1))
    return out.reshape(t.shape)


#: Registry of Wagner-function inversion methods (name -> function of a float array t >= 0).
WAGNER_METHODS = {"cut": _wagner_cut, "talbot": _wagner_talbot}


def wagner(t, method="cut"):
    """Wagner's function Φ(t): lift growth after a step change of angle of attack.

    ``Φ(t) = L^{-1}{C(-ip)/p}`` (Stark Eq. 33: ``pL{1 - Φ, p} = 1 - C(-ip)``).

    Parameters
    ----------
    t : array_like, any shape
        Time in semichords travelled (tU/b), ``t >= 0``.
    method : {"cut", "talbot"}
        ``"cut"``: real integral over the branch cut (default, ~1e-13);
        ``"talbot"``: fixed Talbot contour, M = 24 (~1e-11).

    Returns
    -------
    float ndarray, shape of ``t``
        Φ(t); Φ(0) = 1/2, Φ(∞) = 1.
    """
    if method not in WAGNER_METHODS:
        raise ValueError(f"`method` must be one of {sorted(WAGNER_METHODS)}, got {method!r}")
    t = _check_time(t)
    return WAGNER_METHODS[method](t)


# ==========================================================================================
# Classical approximations
# ==========================================================================================
_JONES_A = (0.165, 0.335)
_JONES_B = (0.0455, 0.3)


def garrick_wagner(t):
    """Garrick's approximation ``Φ(t) ≈ 1 - (1/2)/(1 + t/4)`` (Stark, introduction).

    Parameters
    ----------
    t : array_like
        Time in semichords travelled, ``t >= 0``.

    Returns
    -------
    float ndarray, shape of ``t``
    """
    t = _check_time(t)
    return np.asarray(1.0 - 0.5 / (1.0 + t / 4.0))


def garrick_theodorsen(p, side="above"):
    """Garrick's approximation ``C(-ip) ≈ 1 - (1/2) 4p F_1(4p)`` = ``generalized_theodorsen(p, 4, 1)``.

    Parameters
    ----------
    p : complex array_like, any shape
        Laplace variable [U/b]; ``p = ik`` for reduced frequency k.
    side : {"above", "below"}
        Side of the cut for ``p`` on the negative real axis.

    Returns
    -------
    complex ndarray, shape of ``p``
    """
    return generalized_theodorsen(p, 4.0, 1, side=side)


def jones_wagner(t):
    """R. T. Jones's (1938) approximation ``Φ(t) ≈ 1 - 0.165 e^{-0.0455 t} - 0.335 e^{-0.3 t}``.

    Parameters
    ----------
    t : array_like
        Time in semichords travelled, ``t >= 0``.

    Returns
    -------
    float ndarray, shape of ``t``
    """
    t = _check_time(t)
    return np.asarray(1.0 - sum(a * np.exp(-b * t) for a, b in zip(_JONES_A, _JONES_B)))


def jones_theodorsen(p):
    """Laplace counterpart of `jones_wagner`: ``1 - 0.165 p/(p + 0.0455) - 0.335 p/(p + 0.3)``.

    Parameters
    ----------
    p : complex array_like, any shape
        Laplace variable [U/b].

    Returns
    -------
    complex ndarray, shape of ``p``
        ``pL{Φ_Jones, p}``; poles at ``p = -0.0455`` and ``-0.3``.
    """
    p = _as_complex(p, "p")
    return np.asarray(1.0 - sum(a * p / (p + b) for a, b in zip(_JONES_A, _JONES_B)))
