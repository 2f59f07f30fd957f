"""Tests of aero.theodorsen: F_k, generalized Theodorsen function, C(k), Wagner, Garrick, Jones.

Tiers: (a) literature values, (b) identities and independent references,
(c) regression pins of measured numbers (marked), (d) error paths.
References are computed here with mpmath (no network, no stored data).
"""
from __future__ import annotations

import math
import warnings

import mpmath as mp
import numpy as np
import pytest
from scipy import integrate

from aero import theodorsen as th

# --------------------------------------------------------------------------------------------
# mpmath reference for F_n = e^z E_n(z)
# --------------------------------------------------------------------------------------------
N_MAX = 4


def _mp_reference(z, nmax=N_MAX, dps=30):
    """``[F_1(z), ..., F_nmax(z)]`` and ``[F_1', ..., F_nmax']`` from mpmath.

    ``e^z E_1(z)`` by ``mpmath.e1`` and the exact recurrence ``F_k = (1 - z F_{k-1})/(k-1)``
    carried out in multiprecision with enough guard digits for its |z|^(k-1) growth of
    rounding errors (checked against ``mpmath.expint`` in `test_reference_matches_expint`).
    ``z`` is taken exactly; ``-x + 0j`` is the upper side of the cut (mpmath's principal branch).
    """
    z = complex(z)
    guard = 10 + int(math.ceil(nmax * max(math.log10(abs(z)), 0.0)))
    with mp.workdps(dps + guard):
        zz = mp.mpc(z.real, z.imag)
        fs = [1 / zz, mp.exp(zz) * mp.e1(zz)]
        for k in range(2, nmax + 1):
            fs.append((1 - zz * fs[-1]) / (k - 1))
        values = [complex(f) for f in fs[1:]]
        derivs = [complex(fs[k] - fs[k - 1]) for k in range(1, nmax + 1)]
    return np.array(values), np.array(derivs)


def _subset_grid():
    """Subset of the documented accuracy grid (docs/theodorsen.md, benchmarks/theodorsen.py).

    |z| = 10^(j/4): every decade from 1e-6 to 1e6 plus every quarter decade in [1, 100]
    (where the method switches); the benchmark's angles: every 7.5° on (-π, π] plus
    ±(π - δ), δ = 1e-10, 1e-6, 1e-3, 0.1.  Points exactly on the cut are tested separately
    with `side`.
    """
    j = np.union1d(np.arange(-24, 25, 4), np.arange(0, 9))
    radii = 10.0 ** (j / 4.0)
    delta = np.array([1e-10, 1e-6, 1e-3, 0.1])
    angles = np.concatenate([np.linspace(-np.pi, np.pi, 49)[1:], np.pi - delta, -np.pi + delta])
    return (radii[:, None] * np.exp(1j * angles)[None, :]).ravel(), radii


@pytest.fixture(scope="module")
def grid():
    z, radii = _subset_grid()
    ref = [_mp_reference(q) for q in z]
    cut = -radii + 0j
    ref_cut = [_mp_reference(q) for q in cut]
    return {
        "z": z,
        "F": np.array([r[0] for r in ref]),
        "dF": np.array([r[1] for r in ref]),
        "x": radii,
        "F_cut": np.array([r[0] for r in ref_cut]),
    }


def _rel(a, b):
    return np.abs(a - b) / np.abs(b)


# --------------------------------------------------------------------------------------------
# F_n: accuracy against mpmath
# --------------------------------------------------------------------------------------------
def test_reference_matches_expint():
    """(b) The recurrence reference equals mpmath's own e^z expint(n, z)."""
    points = [1e-5j, 0.7 - 0.2j, -3 + 1e-9j, 20 * np.exp(2.9j), -50 - 1e-8j, 3e5 * np.exp(-2j), -1e6 + 0j]
    with mp.workdps(30):
        for z in points:
            values, _ = _mp_reference(z)
            zz = mp.mpc(z.real, z.imag)
            for n in range(1, N_MAX + 1):
                direct = complex(mp.exp(zz) * mp.expint(n, zz))
                assert abs(values[n - 1] - direct) <= 1e-25 * abs(direct)


@pytest.mark.parametrize("n", range(1, N_MAX + 1))
def test_F_against_mpmath_on_grid(grid, n):
    """(b) max relative error <= 1e-12 on the grid subset, near-cut points on both sides."""
    err = _rel(th.F(n, grid["z"]), grid["F"][:, n - 1])
    assert err.max() <= 1e-12, f"n={n}: worst {err.max():.2e} at z={grid['z'][err.argmax()]}"


@pytest.mark.parametrize("n", range(1, N_MAX + 1))
def test_F_side_exactly_on_cut(grid, n):
    """(b) On the cut: 'above' is mpmath's value at -x + 0j, 'below' its conjugate.

    The sign of a zero imaginary part is ignored: -x - 0j is on the cut like -x + 0j.
    """
    x, ref = grid["x"], grid["F_cut"][:, n - 1]
    minus_zero = np.conj(-x + 0j)
    assert np.all(np.signbit(minus_zero.imag))
    for z in (-x + 0j, minus_zero, -x):  # complex +0, complex -0, real input
        assert _rel(th.F(n, z), ref).max() <= 1e-12
        assert _rel(th.F(n, z, side="below"), np.conj(ref)).max() <= 1e-12


@pytest.mark.parametrize("n", range(1, N_MAX + 1))
def test_dF_against_mpmath(grid, n):
    """(b) dF_n = F_n - F_{n-1} (F_0 = 1/z) against the multiprecision difference."""
    err = _rel(th.dF(n, grid["z"]), grid["dF"][:, n - 1])
    assert err.max() <= 1e-12


def test_dF_central_difference():
    """(b) dF against a central difference, h = 1e-5 |z|, off the cut (rel 1e-7)."""
    r = np.geomspace(0.05, 200, 15)[:, None]
    z = (r * np.exp(1j * np.linspace(-3.0, 3.0, 13))[None, :]).ravel()
    h = 1e-5 * np.abs(z)
    for n in range(1, N_MAX + 1):
        numeric = (th.F(n, z + h) - th.F(n, z - h)) / (2 * h)
        assert _rel(th.dF(n, z), numeric).max() <= 1e-7


def test_phi_transform_dp_central_difference():
    """(b) d/dp [pT F_k(pT)] against a central difference (rel 1e-7)."""
    p = (np.geomspace(0.02, 50, 11)[:, None] * np.exp(1j * np.linspace(-2.8, 2.8, 9))[None, :]).ravel()
    h = 1e-5 * np.abs(p)
    for T, k in ((2.55, 3), (4.0, 1), (5.5, 2)):
        numeric = (th.phi_transform(p + h, T, k) - th.phi_transform(p - h, T, k)) / (2 * h)
        assert _rel(th.phi_transform_dp(p, T, k), numeric).max() <= 1e-7
    assert th.phi_transform_dp(0.0, 2.55, 3) == pytest.approx(2.55 / 2)


# --------------------------------------------------------------------------------------------
# F_n: identities
# --------------------------------------------------------------------------------------------
def test_garrick_identity():
    """(b) pT F_1(pT) with T = 4 equals 2(1 - garrick_theodorsen(p)) (Stark Eqs. 35-37)."""
    p = np.array([0.01j, 0.3j, 2j, 0.5 + 0.5j, -0.2 + 0.1j, 3.0, -0.4 - 1e-3j])
    direct = 4 * p * th.F(1, 4 * p)
    np.testing.assert_allclose(direct, 2 * (1 - th.garrick_theodorsen(p)), rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(th.garrick_theodorsen(p), th.generalized_theodorsen(p, 4, 1), rtol=1e-15)


@pytest.mark.parametrize("k", range(1, N_MAX + 1))
def test_jump_across_cut(k):
    """(b) F_k(-x + i0) - F_k(-x - i0) = -2πi x^(k-1) e^(-x)/(k-1)! (docs/theodorsen.md)."""
    x = np.geomspace(1e-4, 300, 60)
    jump = th.F(k, -x, side="above") - th.F(k, -x, side="below")
    expected = -2j * np.pi * x ** (k - 1) * np.exp(-x) / math.factorial(k - 1)
    assert _rel(jump, expected).max() <= 1e-12
    # the limits are approached from either side (1e-10 rad from the cut)
    x = np.geomspace(1e-3, 40, 12)
    for sign, side in ((1, "above"), (-1, "below")):
        near = th.F(k, x * np.exp(1j * sign * (np.pi - 1e-10)), side="above")
        assert _rel(near, th.F(k, -x, side=side)).max() <= 1e-8


def test_generalized_theodorsen_jump():
    """(b) 1 - ½pTF_k(pT) jumps by -iπ X^k e^(-X)/(k-1)!, X = xT, at p = -x (Fig. 3)."""
    x, T, k = np.linspace(0.05, 3, 20), 2.55, 3
    jump = th.generalized_theodorsen(-x, T, k) - th.generalized_theodorsen(-x, T, k, side="below")
    X = x * T
    np.testing.assert_allclose(jump, -1j * np.pi * X**k * np.exp(-X) / math.factorial(k - 1), rtol=1e-12)


def test_recurrence_moderate_z():
    """(b) F_k = (1 - z F_{k-1})/(k-1) (Eq. 36), 0.1 <= |z| <= 10 where it is stable."""
    z = (np.geomspace(0.1, 10, 9)[:, None] * np.exp(1j * np.linspace(-3.1, 3.1, 11))[None, :]).ravel()
    for k in range(2, N_MAX + 1):
        recur = (1 - z * th.F(k - 1, z)) / (k - 1)
        assert _rel(th.F(k, z), recur).max() <= 1e-12


def test_conjugate_symmetry():
    """(b) F(conj z) = conj F(z) off the cut, to rounding."""
    z = (np.geomspace(1e-5, 1e5, 21)[:, None] * np.exp(1j * np.linspace(-3.14, 3.14, 15))[None, :]).ravel()
    for n in range(1, N_MAX + 1):
        assert _rel(th.F(n, np.conj(z)), np.conj(th.F(n, z))).max() <= 1e-15


@pytest.mark.parametrize("n", range(1, N_MAX + 1))
def test_large_z_asymptotics(n):
    """(b) F_n(z) ~ (1/z)(1 - n/z + n(n+1)/z²) at |z| = 1e8: finite, no overflow warnings."""
    z = 1e8 * np.exp(1j * np.concatenate([np.linspace(-np.pi, np.pi, 33)[1:], [np.pi - 1e-10]]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        values = [th.F(n, z), th.F(n, -1e8, side="below"), th.dF(n, z)]
    assert all(np.all(np.isfinite(v)) for v in values)
    asym = (1 - n / z + n * (n + 1) / z**2) / z
    assert _rel(values[0], asym).max() <= 1e-15
    assert _rel(values[2], -(1 - 2 * n / z) / z**2).max() <= 1e-14


def test_F_special_values_and_shapes():
    """(b) F_1(0) = ∞, F_n(0) = 1/(n-1), F(∞) = 0; output has z's shape and complex dtype."""
    assert np.isinf(th.F(1, 0.0))
    assert th.F(3, 0.0) == pytest.approx(0.5)
    assert th.F(2, np.inf) == 0
    out = th.F(3, np.ones((2, 3)))
    assert out.shape == (2, 3) and out.dtype == complex
    assert th.F(2, 1.5).shape == ()


# --------------------------------------------------------------------------------------------
# Theodorsen's function
# --------------------------------------------------------------------------------------------
def test_theodorsen_tabulated_values():
    """(a) Theodorsen, NACA Report 496 (1935), table of F(k), G(k) (4 decimals).

    Computed values: C(0.1) = 0.83192 - 0.17230i, C(0.5) = 0.59794 - 0.15071i,
    C(1.0) = 0.53943 - 0.10027i (F(0.1) rounds to 0.8319; 0.8320 is within the tolerance).
    """
    table = {0.1: (0.8320, -0.1723), 0.5: (0.5979, -0.1507), 1.0: (0.5394, -0.1003)}
    for k, (F, G) in table.items():
        c = th.theodorsen(k)
        assert abs(c.real - F) <= 1e-4 and abs(c.imag - G) <= 1e-4


def test_theodorsen_limits_and_symmetry():
    """(a) C(0) = 1, C(k) → 1/2 - i/(8k) as k → ∞; C(-k) = conj C(k)."""
    assert th.theodorsen(0.0) == 1
    assert abs(th.theodorsen(1e-8) - 1) < 1e-6
    big = np.array([1e3, 1e5, 1e7])
    np.testing.assert_allclose(th.theodorsen(big), 0.5 - 1j / (8 * big), rtol=1e-6)
    k = np.geomspace(0.01, 10, 7)
    np.testing.assert_allclose(th.theodorsen(-k), np.conj(th.theodorsen(k)), rtol=1e-15)


def test_theodorsen_p_matches_hankel_form():
    """(b) theodorsen_p(ik) (K-Bessel form) == theodorsen(k) (Hankel form) on the imaginary axis."""
    k = np.geomspace(1e-6, 1e6, 61)
    np.testing.assert_allclose(th.theodorsen_p(1j * k), th.theodorsen(k), rtol=2e-15)
    kc = np.array([0.3 + 0.2j, 1.0 - 0.4j])  # complex k: continuation through p = ik
    np.testing.assert_allclose(th.theodorsen(kc), th.theodorsen_p(1j * kc), rtol=1e-15)


def test_theodorsen_p_against_mpmath():
    """(b) C(-ip) = K1/(K0 + K1) against mpmath.besselk, both half-planes, near and on the cut."""
    p = np.array([1e-7 + 2e-7j, 0.05j, 0.4 + 0.3j, -0.5 + 0.5j, -2 + 1e-10j, -2 - 1e-10j, -7 + 3j, 30 - 5j, 2e5j])
    with mp.workdps(30):
        for q in p:
            qq = mp.mpc(q.real, q.imag)
            k1, k0 = mp.besselk(1, qq), mp.besselk(0, qq)
            ref = complex(k1 / (k0 + k1))
            assert abs(th.theodorsen_p(q) - ref) <= 1e-14 * abs(ref)
        x = mp.mpf(1.5)  # on the cut: mpmath's principal value at -x + 0j is the upper side
        ref = complex(mp.besselk(1, -x) / (mp.besselk(0, -x) + mp.besselk(1, -x)))
    assert abs(th.theodorsen_p(-1.5) - ref) <= 1e-14 * abs(ref)
    assert abs(th.theodorsen_p(-1.5, side="below") - np.conj(ref)) <= 1e-14 * abs(ref)


def test_garrick_vs_exact_theodorsen():
    """(c) Regression pin, measured here: max |Garrick - C(k)| on k in [0.01, 10] is 0.02293,
    at k = 0.0616 (docs/theodorsen.md).  Bound 0.0230."""
    k = np.geomspace(0.01, 10, 4001)
    diff = np.abs(th.garrick_theodorsen(1j * k) - th.theodorsen(k))
    assert 0.0225 < diff.max() <= 0.0230
    assert 0.05 < k[diff.argmax()] < 0.075


def test_jones_theodorsen_is_transform_of_jones_wagner():
    """(b) jones_theodorsen(p) = p L{jones_wagner}(p) (quadrature at real p)."""
    for p in (0.1, 1.0):
        val, _ = integrate.quad(lambda t: th.jones_wagner(t) * np.exp(-p * t), 0, np.inf, epsabs=1e-13)
        assert p * val == pytest.approx(th.jones_theodorsen(p).real, rel=1e-10)


# --------------------------------------------------------------------------------------------
# Wagner's function
# --------------------------------------------------------------------------------------------
T_WAGNER = np.concatenate([[1e-6, 1e-3], np.linspace(0.05, 20, 40), np.geomspace(20, 1e6, 15)])


def test_wagner_two_inversions_agree():
    """(b) Cut integral and fixed Talbot inversion agree to 1e-10 (measured 1e-12)."""
    cut = th.wagner(T_WAGNER, method="cut")
    talbot = th.wagner(T_WAGNER, method="talbot")
    assert np.max(np.abs(cut - talbot)) <= 1e-10


def test_wagner_laplace_transform_is_theodorsen():
    """(b) ∫ Φ(t) e^{-pt} dt = C(-ip)/p (Eq. 33), by quadrature of the computed Φ."""
    for p in (0.25, 2.0):
        val, _ = integrate.quad(lambda t: th.wagner(t) * np.exp(-p * t), 0, np.inf, epsabs=1e-13, limit=200)
        assert val == pytest.approx(th.theodorsen_p(p).real / p, rel=1e-10)


def test_wagner_limits():
    """(a) Φ(0) = 1/2, Φ'(0) = 1/8 (from C → 1/2 + 1/(8p)), Φ(∞) = 1 with 1 - Φ ~ 1/t."""
    assert th.wagner(0.0) == pytest.approx(0.5, abs=1e-13)
    assert th.wagner(1e-6) == pytest.approx(0.5 + 1e-6 / 8, abs=1e-12)
    assert 1 - th.wagner(1e8) == pytest.approx(1e-8, rel=1e-3)
    assert np.all(np.diff(th.wagner(np.linspace(0, 100, 201))) > 0)


def test_garrick_and_jones_close_to_wagner():
    """(a)/(c) Stark: Garrick's Φ 'deviates less than 2%'; measured max |Δ| = 0.0202 at t ≈ 17.
    R. T. Jones's fit: measured max |Δ| = 0.0096 at t ≈ 82 (within its known 1-2 %)."""
    t = np.geomspace(1e-3, 1e4, 3000)
    exact = th.wagner(t)
    garrick = np.abs(th.garrick_wagner(t) - exact)
    jones = np.abs(th.jones_wagner(t) - exact)
    assert garrick.max() <= 0.0205 and 14 < t[garrick.argmax()] < 20
    assert jones.max() <= 0.0100


# --------------------------------------------------------------------------------------------
# Plot (data drawn is the function's)
# --------------------------------------------------------------------------------------------
def test_plot_generalized_theodorsen_draws_the_function():
    from aero.plots import plot_generalized_theodorsen

    fig, ax = plot_generalized_theodorsen(T=2.55, k=3)
    line = ax.get_lines()[0]
    w = line.get_xdata()
    np.testing.assert_allclose(line.get_ydata(), th.generalized_theodorsen(1j * w, 2.55, 3).real)
    assert len(ax.get_lines()) >= 6 and "ω" in ax.get_xlabel()
    fig.clf()


# --------------------------------------------------------------------------------------------
# Error paths
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: th.F(0, 1.0), "`n` must be an integer in"),
        (lambda: th.F(1.5, 1.0), "`n` must be an integer"),
        (lambda: th.F(True, 1.0), "`n` must be an integer"),
        (lambda: th.F(th.MAX_ORDER + 1, 1.0), r"`n` must be an integer in \[1, 16\]"),
        (lambda: th.F(1, 1.0, side="left"), "`side` must be one of"),
        (lambda: th.dF(2, 1.0, side=None), "`side` must be one of"),
        (lambda: th.generalized_theodorsen(1j, -1, 3), "`T` must be > 0, got -1"),
        (lambda: th.generalized_theodorsen(1j, 0.0, 3), "`T` must be > 0"),
        (lambda: th.generalized_theodorsen(1j, "a", 3), "`T` must be a real number"),
        (lambda: th.generalized_theodorsen(1j, 2.55, 0), "`k` must be an integer in"),
        (lambda: th.phi_transform(1j, 2.55, 2.5), "`k` must be an integer"),
        (lambda: th.phi_transform_dp(1j, np.nan, 3), "`T` must be > 0"),
        (lambda: th.wagner(-1.0), "`t` must be >= 0"),
        (lambda: th.wagner(1.0, method="fourier"), "`method` must be one of"),
        (lambda: th.garrick_wagner([1.0, -2.0]), "`t` must be >= 0"),
        (lambda: th.theodorsen_p(1j, side="up"), "`side` must be one of"),
        (lambda: th.F(1, "abc"), "`z` must be a number"),
    ],
)
def test_bad_arguments(call, match):
    with pytest.raises(ValueError, match=match):
        call()
