"""Published subsonic doublet-lattice results reproduced (aero.subsonic; docs/validation.md §13).

Reference: M. Blair, "A Compilation of the Mathematics Leading to the Doublet Lattice Method",
WL-TR-92-3028, Wright Laboratory, 1992, the worked example of the appendix: a square half wing
(chord = semispan, rectangular), symmetric about the root, 3 x 3 equal boxes, M = 0.5, reduced
frequency k = omega b / U = 1 on the semichord b, normal wash w/U = -i at every box's 3/4-chord point,
Delta C_p of the nine boxes printed to five significant digits. Blair's program is Albano & Rodden's
original scheme: the whole kernel e^{-ikx0} K1 (steady part included) fitted by a parabola along each
doublet line, I1 from Laschka's 11-term sum (printed on his p. 89). ``doublet_lattice_pressure`` with
those three choices reproduces the table to its printed digits; the project's scheme (exact steady
horseshoes, quartic increment, Desmarais' sum) gives 0.91-0.93 of it on the same boxes, and the
difference is the parabola's fit of the steady kernel (below).

Sign: the project's normal wash w = dh/dx + p h has Blair's sign (w/U = -alpha for a plate at incidence
alpha), its Delta p/q is Blair's Delta C_p with the opposite sign; the boxes are numbered strip by strip
from the root, each strip from the leading edge (as the table, read strip by strip).
"""
import numpy as np
import pytest

import aero.subsonic as S
from aero.conforming import make_conforming_grid
from aero.grid import Planform

#: Blair (WL-TR-92-3028, 1992), appendix example: Delta C_p, strip 1 (root) boxes 1-3 (leading edge
#: first), strip 2, strip 3.
BLAIR = np.array([-5.4900e-01 + 6.2682e+00j, -3.8862e+00 + 2.4495e+00j, -3.8736e+00 + 1.1745e+00j,
                  -5.9144e-01 + 5.8092e+00j, -3.6405e+00 + 2.1530e+00j, -3.6234e+00 + 1.0281e+00j,
                  -5.8286e-01 + 4.5474e+00j, -2.8983e+00 + 1.4663e+00j, -2.8893e+00 + 7.1186e-01j])
BLAIR_SCHEME = {"line_fit": "parabolic", "steady": "kernel", "exponential_fit": "laschka"}


@pytest.fixture(scope="module")
def square():
    """Blair's wing in the project's units: chord 2 (L = semichord, so k = omega b/U), semispan 2."""
    return make_conforming_grid(Planform(semispan=2.0, taper=1.0, kind="rectangular"), 3, 3)


def _blair_cp(grid, k=1.0, w=-1j, **scheme):
    return -S.doublet_lattice_pressure(grid, w * np.ones(grid.n_elements), k, 1, 0.5, **scheme)


def test_blair_3x3_table(square):
    """All nine box pressures within 1e-4 (measured 5.1e-5): the table prints five significant digits,
    so its entries above 1 carry 1e-4 in their last digit, and Blair's program may round differently."""
    cp = _blair_cp(square, **BLAIR_SCHEME)
    assert np.abs(cp.real - BLAIR.real).max() < 1e-4
    assert np.abs(cp.imag - BLAIR.imag).max() < 1e-4


def test_blair_needs_the_parabola_on_the_whole_kernel(square):
    """Which of Blair's choices make his numbers (docs/validation.md §13): Laschka's sum instead of
    Desmarais' moves them by 0.1 % (measured 6.5e-3 abs); the exact steady horseshoes with the parabola
    for the increment alone, or the quartic on the whole kernel, leave 4-9 % (0.30, 0.48 abs); the
    project's scheme 7-9 % (0.51 abs)."""
    desmarais = _blair_cp(square, line_fit="parabolic", steady="kernel")
    assert 1e-3 < np.abs(desmarais - BLAIR).max() < 1e-2
    for scheme in ({"line_fit": "parabolic", "exponential_fit": "laschka"},
                   {"steady": "kernel", "exponential_fit": "laschka"}, {}):
        ratio = np.abs(_blair_cp(square, **scheme) / BLAIR)
        assert 0.9 < ratio.min() and ratio.max() < 0.965


def test_parabola_misfits_the_steady_kernel(square):
    """The mechanism: at k = 0 the parabola through the whole kernel's three samples per line gives box
    pressures 0.94-1.04 times the horseshoe lattice's (exact for the discrete lines; measured
    0.942-1.042), the quartic within 2e-3 of it (measured 2.0e-3)."""
    lattice = _blair_cp(square, k=0.0, w=-1.0)
    parabola = _blair_cp(square, k=0.0, w=-1.0, **BLAIR_SCHEME)
    quartic = _blair_cp(square, k=0.0, w=-1.0, steady="kernel", exponential_fit="laschka")
    r = (parabola / lattice).real
    assert 0.93 < r.min() < 0.95 and 1.03 < r.max() < 1.05
    assert np.abs(quartic / lattice - 1).max() < 3e-3


def test_sampled_scheme_is_the_default_scheme(square):
    """The sampled path with the default choices (quartic at every distance, horseshoes, Desmarais) is
    the default matrix but for its two-point rule beyond 4 half-spans and I1(0) from the sum instead of
    the Bessel function: within 1e-4 of its largest entry (measured 2.8e-5)."""
    W0, _ = S._dlm_matrix(square, 1.0, 1, 0.5, False)
    W1, _ = S._dlm_matrix_sampled(square, 1.0, 1, 0.5, False, 4, "horseshoe", S.EXPONENTIAL_FIT)
    assert np.abs(W1 - W0).max() / np.abs(W0).max() < 1e-4


def test_laschka_fit_accuracy():
    """Laschka's 11 terms: |1 - u/sqrt(1 + u^2) - sum| <= 1.4e-3 on u >= 0 (measured 1.34e-3 at u = 15)."""
    a, b = S.LASCHKA_FIT
    u = np.concatenate([np.linspace(0, 20, 4001), np.geomspace(20, 1e4, 2000)])
    err = np.exp(-np.outer(u, b)) @ a - (1 - u / np.sqrt(1 + u * u))
    assert 1e-3 < np.abs(err).max() < 1.4e-3
    assert np.allclose(b, 0.372 * np.arange(1, 12))


def test_kernel_total_is_the_numerator_plus_the_steady_kernel():
    """kernel_total with Desmarais' sum = kernel_numerator + K10 (K10 = -1 - x0/R, -2 behind on the
    line): the same kernel but for 2 Re I1(0) from the sum instead of 2 k1 K_1(k1) in the u1 < 0
    reflection, i.e. twice the sum's I1 error of 5e-5 max(1, k1) (tests/test_subsonic.py; measured
    1.1e-4 at k1 = 1.7)."""
    rng = np.random.default_rng(3)
    x0 = rng.uniform(-3, 3, 40)
    y0 = np.concatenate([rng.uniform(-2, 2, 36), [0.0, 0.0, 0.0, 0.0]])
    x0[-4:] = [1.0, -1.0, 0.5, 2.0]
    for M in (0.0, 0.5, 0.8):
        R = np.sqrt(x0**2 + (1 - M * M) * y0**2)
        K10 = np.where(y0 == 0, np.where(x0 > 0, -2.0, 0.0), -1 - x0 / R)
        for k in (0.3, 1.0, 2.5):
            total = S.kernel_total(x0, y0, k, M)
            err = np.abs(total - K10 - S.kernel_numerator(x0, y0, k, M))
            assert np.all(err < 1e-4 * np.maximum(1.0, k * np.abs(y0)))


def test_parabolic_line_weights_exact_for_quadratics():
    """degree=2 weights integrate quadratics exactly (finite part on the line, regular off it)."""
    sigma = np.array([0.0, 0.3, -0.7, 1.6, -2.5, 5.0])
    w = S.line_integral_weights(sigma, degree=2)
    q = S.line_integral_weights(sigma)                # the quartic is exact for quadratics too
    for N in (lambda s: 1 + 0 * s, lambda s: s, lambda s: 3 * s * s - s + 2):
        assert np.allclose(w @ N(np.array([-1.0, 0.0, 1.0])), q @ N(np.array([-1.0, -0.5, 0.0, 0.5, 1.0])),
                           rtol=1e-11, atol=1e-11)
    with pytest.raises(ValueError, match="degree"):
        S.line_integral_weights(sigma, degree=3)


@pytest.mark.parametrize("key, value", [("line_fit", "cubic"), ("steady", "none"), ("exponential_fit", "watkins")])
def test_scheme_options_validated(square, key, value):
    with pytest.raises(ValueError, match=key):
        S.doublet_lattice_pressure(square, np.ones(9), 1.0, 1, 0.5, **{key: value})
