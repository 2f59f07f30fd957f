"""Indicial solver: Stark's Tables 1-3 and T, invariants, convergence and symmetry."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aero.grid import Planform, make_grid
from aero.indicial import FIT_CONVENTION, PRESSURES, fit_amplitude_and_time, fit_characteristic_time, solve_indicial
from aero.modes import stark_modes

PRINTED_ROWS = [0, 1, 2, 3, 5]   # printed row 5 = hinge-moment weight h_6 (docs/validation.md §1)


def deviation(ours, paper):
    return np.abs(np.asarray(ours)[PRINTED_ROWS] / np.asarray(paper) - 1)


def print_deviation_table(r, stark_tables):
    ours = {"K2_steady": r.K_inf[1], "C2_initial": r.C0[1], "D2_apparent_mass": r.D[1]}
    for key in ours:
        print(f"{key}: deviation from the paper [%] (printed row 5 = our m = 6)")
        for row in deviation(ours[key], stark_tables[key]):
            print("  " + " ".join(f"{100 * v:6.2f}" for v in row))
    return ours


@pytest.mark.parametrize("key, core", [("K2_steady", 0.02), ("C2_initial", 0.02), ("D2_apparent_mass", 0.03)])
def test_stark_tables_rows_1_to_4_columns_1_to_5(cropped_delta_indicial, stark_tables, key, core):
    # Source: Stark, Tables 1-3 (tests/data); acceptance: K2(inf), C2(0) within 2 %, D2 within 3 %.
    ours = print_deviation_table(cropped_delta_indicial, stark_tables)
    assert np.max(deviation(ours[key], stark_tables[key])[:4, :5]) < core


@pytest.mark.parametrize("key", ["K2_steady", "C2_initial", "D2_apparent_mass"])
def test_stark_tables_printed_row_5_is_the_hinge_moment(cropped_delta_indicial, stark_tables, key):
    # Printed row 5 against our m = 6 (h = x - x_h on the flap), acceptance tolerance 12 %; h_5 would be
    # about ten times too large (docs/validation.md §1).
    r = cropped_delta_indicial
    ours = {"K2_steady": r.K_inf[1], "C2_initial": r.C0[1], "D2_apparent_mass": r.D[1]}[key]
    paper = np.asarray(stark_tables[key])
    assert np.max(np.abs(ours[5] / paper[4] - 1)) < 0.12
    assert np.min(np.abs(ours[4] / paper[4])) > 5


@pytest.mark.parametrize("key", ["K2_steady", "C2_initial", "D2_apparent_mass"])
def test_stark_tables_column_6(cropped_delta_indicial, stark_tables, key):
    # Column 6 (flap rotation, three elements on the flap chord), rows 1-4: acceptance tolerance 6 %.
    # On Stark's leading-edge grid (cases/cropped_delta.toml) it is within 0.8 % (docs/validation.md).
    r = cropped_delta_indicial
    ours = {"K2_steady": r.K_inf[1], "C2_initial": r.C0[1], "D2_apparent_mass": r.D[1]}[key]
    assert np.max(deviation(ours, stark_tables[key])[:4, 5]) < 0.06


def test_leading_edge_grid_is_what_reproduces_the_tables(cropped_delta_case, stark_tables):
    # The same case on the 'trailing_edge' grid (x = 2 exact, dx = 0.0408126 instead of
    # dy tan(Lambda) = 0.0409877) misses column 6 of D2 by 7 % and printed row 5 by up to 11 %: the
    # grid rule, not the flow model, is what separates the two (docs/validation.md section 1).
    import dataclasses

    from flutter.app import pipeline

    other = dataclasses.replace(cropped_delta_case, grid=dataclasses.replace(cropped_delta_case.grid,
                                                                             rule="trailing_edge"))
    r = pipeline.indicial(other)
    assert np.max(deviation(r.D[1], stark_tables["D2_apparent_mass"])[:4, 5]) > 0.06
    assert np.max(deviation(r.K_inf[1], stark_tables["K2_steady"])[:4, :5]) < 0.01


def test_core_of_tables_within_half_a_percent(cropped_delta_indicial, stark_tables):
    # docs/validation.md §1 measured: K within 1 %, C(0) within 0.7 %, D within 1.5 % (rows 1-4 x columns 1-4);
    # on Stark's leading-edge grid all three are within 0.4 %.
    r = cropped_delta_indicial
    for key, arr in (("K2_steady", r.K_inf[1]), ("C2_initial", r.C0[1]), ("D2_apparent_mass", r.D[1])):
        assert np.max(deviation(arr, stark_tables[key])[:4, :4]) < 0.005, key


def test_characteristic_time_of_the_cropped_delta(cropped_delta_indicial, stark_tables):
    # Stark: T = 2.55 root semichords = 1.82 semispans; acceptance tolerance 3 %.
    r = cropped_delta_indicial
    assert r.T_mean == pytest.approx(stark_tables["T_characteristic_time_root_semichords"], rel=0.03)
    assert r.T_semispan == pytest.approx(stark_tables["T_characteristic_time_semispans"], rel=0.03)
    assert r.T_semispan == pytest.approx(r.T_mean / 1.404, rel=1e-12)


def test_characteristic_time_of_the_rectangular_wing(stark_tables):
    # Stark (earlier work, quoted): AR 3 rectangular wing, T = 1.83 semispans; tolerance 5 %.
    from flutter.app import pipeline
    from flutter.casefile import load_case
    from tests.conftest import ROOT

    case = load_case(ROOT / "cases" / "rectangular_ar3.toml")
    r = pipeline.indicial(case)
    assert r.T_semispan == pytest.approx(stark_tables["rectangular_AR3_T_semispans"], rel=0.05)
    # the continuous pressure scheme (samples at the true times): 1.808 semispans, measured 2026-12-14
    c = solve_indicial(case.make_grid(), case.modes, n_steps=case.grid.steps, pressure="continuous")
    assert c.T_semispan == pytest.approx(stark_tables["rectangular_AR3_T_semispans"], rel=0.05)
    assert c.T_semispan == pytest.approx(1.808, abs=5e-4) and not c.T_failed.any()


def test_eq29_identities(cropped_delta_indicial):
    # Eq. 29: K1_m1 = K1_m2 = K1_m5 = 0, K1_m3 = K2_m1, K1_m4 = K2_m2, K1_m6 = K2_m5 (all t, inf, D).
    r = cropped_delta_indicial
    for name, a in (("K(t)", r.K), ("K(inf)", r.K_inf), ("D", r.D)):
        scale = np.max(np.abs(a[1]))
        for n in (0, 1, 4):
            assert np.max(np.abs(a[0][:, n])) <= 1e-10 * scale, name
        for n1, n2 in ((2, 0), (3, 1), (5, 4)):
            assert np.max(np.abs(a[0][:, n1] - a[1][:, n2])) <= 1e-10 * scale, name


def test_table1_asymmetry_comes_from_the_upstream_edge_weighting(cropped_delta_indicial):
    # docs/methods.md §4: D_13 - D_31 = dx D_11 exactly for this discretization (W symmetric).
    r = cropped_delta_indicial
    D = r.D[1]
    assert D[0, 2] - D[2, 0] == pytest.approx(r.grid.dx * D[0, 0], rel=1e-10)


def test_steady_limit_equals_late_time_extrapolation(cropped_delta_indicial):
    # K(t) = K_inf - B (1 + t/T)^-3 fitted by linear least squares (K_inf, B) on the last half of the
    # steps with the pair's own T; the extrapolated K_inf must match the direct steady solve to 1 %.
    r = cropped_delta_indicial
    t = r.t
    late = slice(t.size // 2, None)
    for m in range(4):
        for n in range(6):
            T = r.T_pairs[1, m, n]
            basis = np.column_stack([np.ones(t[late].size), -(1 + (t[late] - t[0]) / T) ** -3])
            k_inf, _ = np.linalg.lstsq(basis, r.K[1, m, n, late], rcond=None)[0]
            assert k_inf == pytest.approx(r.K_inf[1, m, n], rel=0.01)
            # ... and the direct steady solve is not just the last step
    assert np.max(np.abs(r.K_inf[1] - r.K[1, ..., -1]) / np.abs(r.K_inf[1])) > 1e-3


def test_deficiency_is_monotone_and_positive(cropped_delta_indicial):
    # For the direct (diagonal) pairs of rigid modes the deficiency decays from C(0) towards zero.
    r = cropped_delta_indicial
    for m in range(4):
        c = r.deficiency[1, m, m]
        assert c[0] > 0 and np.all(np.diff(c) < 0) and c[-1] < 0.05 * c[0]


def test_antisymmetric_loading_is_lower_and_both_converge_with_the_grid():
    # s = -1: the loading vanishes at the root, so the half-wing plunge lift is lower than for s = +1;
    # both plunge/plunge K2(inf) change less from grid to grid as the grid is refined.
    pf = Planform.from_aspect_ratio(2.4, 0.17, "cropped_delta")
    modes = stark_modes()[:1]
    values = {1: [], -1: []}
    for i_s, j_s in ((12, 10), (24, 20), (48, 40)):
        g = make_grid(pf, i_s, j_s)
        for s in (1, -1):
            values[s].append(solve_indicial(g, modes, n_steps=4, symmetry=s).K_inf[1, 0, 0])
    for s in (1, -1):
        v = values[s]
        assert abs(v[2] - v[1]) < 0.6 * abs(v[1] - v[0])
    assert all(a < 0.8 * b for a, b in zip(values[-1], values[1]))


def test_fit_recovers_a_known_T():
    t = np.linspace(0, 8, 100)
    T_true = np.array([[2.0, 2.55], [4.0, 5.5]])
    y = (1 + t / T_true[..., None]) ** -3
    np.testing.assert_allclose(fit_characteristic_time(t, y, 3), T_true, rtol=1e-10)


def test_bad_solver_arguments():
    g = make_grid(Planform.from_aspect_ratio(3.0, 1.0), 4, 3)
    with pytest.raises(ValueError, match=r"`grid.steps` must be an integer >= 2"):
        solve_indicial(g, stark_modes()[:2], n_steps=1)
    with pytest.raises(ValueError, match=r"`modes` names must be unique"):
        solve_indicial(g, stark_modes()[:1] * 2, n_steps=4)


def test_plot_draws_one_panel_per_motion_mode_with_phi(cropped_delta_indicial):
    # Fig. 2: six panels (n = 1..6), markers = computed C(t)/C(0) for each m, line = phi(T_mean).
    r = cropped_delta_indicial
    fig, axes = r.plot()
    visible = [a for a in fig.axes if a.get_visible()]
    assert len(visible) == 6
    first = visible[0]
    phi_line = first.lines[-1]
    x, y = phi_line.get_data()
    np.testing.assert_allclose(y, (1 + x / r.T_mean) ** -3, rtol=1e-12)
    markers = first.lines[0]
    np.testing.assert_allclose(markers.get_ydata(), r.normalized_deficiency[1, 0, 0, ::3], rtol=1e-12)
    import matplotlib.pyplot as plt

    plt.close(fig)


# ---------------------------------------------------------------------------------------------
# fit_amplitude_and_time and the "continuous" pressure scheme (aero/indicial.py, "Pressure schemes")

T_FIT = 0.08 * np.arange(1, 101)          # t_k = 2 k dx-like samples (t > 0), 100 steps, t_100 = 8


@pytest.mark.parametrize("k", [1, 2, 3])
def test_fit_amplitude_and_time_recovers_a_and_T(k):
    """Synthetic y = a (1 + t/T)^-k, six curves of shape (2, 3, n) at once (signs, 1e-3 amplitude,
    T from 0.5 to 17): a and T to 1e-10 (the data are exact, so the least-squares minimum is them)."""
    a = np.array([[1.0, -2.5, 0.3], [4.0, 1e-3, -0.7]])
    T = np.array([[2.0, 2.55, 0.5], [4.0, 10.0, 17.0]])
    amp, T_fit = fit_amplitude_and_time(T_FIT, a[..., None] * (1 + T_FIT / T[..., None]) ** -k, k)
    assert amp.shape == T_fit.shape == (2, 3)
    np.testing.assert_allclose(amp, a, rtol=1e-10)
    np.testing.assert_allclose(T_fit, T, rtol=1e-10)


def test_fit_amplitude_and_time_is_the_least_squares_minimum_of_noisy_data():
    """Not only exact data: on a perturbed curve (t starting at 0) the result is the two-parameter
    least-squares minimum found independently by scipy.optimize.least_squares."""
    from scipy.optimize import least_squares

    t = np.linspace(0.0, 8.0, 100)
    y = 1.7 * (1 + t / 2.3) ** -3 + 0.02 * np.sin(3 * t) * np.exp(-t / 4)
    amp, T = fit_amplitude_and_time(t, y, 3)
    ref = least_squares(lambda x: x[0] * (1 + t / x[1]) ** -3 - y, [1.0, 1.0], xtol=1e-15, ftol=1e-15, gtol=1e-15).x
    assert abs(amp / 1.7 - 1) > 1e-4 and abs(T / 2.3 - 1) > 1e-4      # the perturbation moves the fit
    np.testing.assert_allclose([amp, T], ref, rtol=1e-8)


def test_fit_amplitude_and_time_zero_curves_have_zero_amplitude():
    """y = 0 has no defined T (documented: any T, amplitude 0); it must not disturb the other curves."""
    y = np.zeros((2, 3, T_FIT.size))
    y[0, 0] = 3.0 * (1 + T_FIT / 2.0) ** -3
    amp, T = fit_amplitude_and_time(T_FIT, y, 3)
    assert np.all(amp.ravel()[1:] == 0.0)
    assert np.all(np.isfinite(T))
    assert amp[0, 0] == pytest.approx(3.0, rel=1e-10) and T[0, 0] == pytest.approx(2.0, rel=1e-10)


@pytest.mark.parametrize("y", [1 + T_FIT, np.ones(T_FIT.size), -2.0 * np.ones(T_FIT.size), T_FIT],
                         ids=["rising", "constant", "negative_constant", "proportional_to_t"])
def test_fit_amplitude_and_time_without_interior_minimum_raises(y):
    """A rising or constant curve is best fitted by T -> infinity, the end of the searched range."""
    with pytest.raises(RuntimeError, match="no interior minimum"):
        fit_amplitude_and_time(T_FIT, y, 3)
    good = 2.0 * (1 + T_FIT / 3.0) ** -3
    with pytest.raises(RuntimeError, match="no interior minimum"):   # one bad curve in a batch
        fit_amplitude_and_time(T_FIT, np.stack([good, y]), 3)


@settings(max_examples=60, deadline=None)
@given(a=st.floats(0.05, 5.0), negative=st.booleans(), T=st.floats(0.2, 20.0), k=st.sampled_from([1, 2, 3]))
def test_fit_amplitude_and_time_property(a, negative, T, k):
    """|a| in [0.05, 5] with either sign, T in [0.2, 20] L/U, k = 1..3: T recovered to 1e-8."""
    a = -a if negative else a
    amp, T_fit = fit_amplitude_and_time(T_FIT, a * (1 + T_FIT / T) ** -k, k)
    assert T_fit == pytest.approx(T, rel=1e-8)
    assert amp == pytest.approx(a, rel=1e-8)


@pytest.fixture(scope="module")
def continuous(cropped_delta_case):
    """The paper's run (24 x 20, 100 steps, six modes, symmetric, k = 3) with pressure="continuous"."""
    from flutter.app import pipeline

    case = cropped_delta_case
    return solve_indicial(case.make_grid(), pipeline.aero_modes(case), n_steps=case.grid.steps,
                          symmetry=case.aero.symmetry, exponent=case.aero.phi_exponent, pressure="continuous")


def test_continuous_plunge_weighting_row_equals_stark(continuous, cropped_delta_indicial):
    """Exact identity: for the plunge weighting row (h = 1 on the whole wing) g - g_up and g_c - g_up
    are nonzero only on the trailing-edge elements and the schemes' samples coincide (measured 2e-14
    against max 4.7); C(0), D and the fit of that row differ (C(0) by about 12 %)."""
    c, s = continuous, cropped_delta_indicial
    m = c.index("plunge")
    scale = np.max(np.abs(s.K[:, m]))
    assert np.max(np.abs(c.K[:, m] - s.K[:, m])) < 1e-12 * scale
    # ... and only that row: the plunge column (motion) differs
    assert np.max(np.abs(c.K[:, :, m] - s.K[:, :, m])) > 1e-3 * scale
    assert np.min(np.abs(c.C0[1, m] / s.C0[1, m] - 1)) > 0.05
    assert np.min(np.abs(c.D[1, m] / s.D[1, m] - 1)) > 0.03


def test_continuous_steady_limit_is_stark(continuous, cropped_delta_indicial):
    """Same steady solve: K(inf) the same to round-off; same pairs averaged into T_mean."""
    # two separate solves through BLAS: compared to round-off of the array's scale, not bitwise
    # (multithreaded OpenBLAS need not reproduce the last bit across calls)
    ref = cropped_delta_indicial.K_inf
    np.testing.assert_allclose(continuous.K_inf, ref, rtol=0, atol=1e-12 * np.max(np.abs(ref)))
    np.testing.assert_array_equal(continuous.T_used, cropped_delta_indicial.T_used)   # booleans


def test_continuous_C0_is_the_least_squares_amplitude_at_T_mean(continuous):
    """C(0) re-fitted at T_mean: recomputed pair by pair with numpy.linalg.lstsq on the deficiency at
    the true times t_k; it is not K(inf) - K(t_1) (Stark's C(0))."""
    r = continuous
    phi = (1 + r.t / r.T_mean) ** -3
    C = r.deficiency
    ref = np.empty(C.shape[:-1])
    for idx in np.ndindex(ref.shape):
        ref[idx] = np.linalg.lstsq(phi[:, None], C[idx], rcond=None)[0][0]
    scale = np.max(np.abs(ref), axis=(-2, -1), keepdims=True)
    assert np.max(np.abs(r.C0 - ref) / scale) < 1e-12
    assert r.C0_fit is r.C0 or np.array_equal(r.C0_fit, r.C0)
    assert np.max(np.abs(r.C0 - C[..., 0]) / scale) > 0.01


def test_continuous_T_pairs_are_the_joint_least_squares_fits(continuous):
    """T of used pairs against scipy.optimize.least_squares of C(t_k) = a (1 + t_k/T)^-3 (no shift of
    the time origin): the same T (to 1e-5; the hinge-moment pair's minimum is flat, the rest agree to
    1e-9) and a residual no larger than scipy's; the Eq. 29 zero pairs are NaN."""
    from scipy.optimize import least_squares

    r = continuous
    t = r.fit_time
    np.testing.assert_array_equal(t, r.t)

    def cost(T, y):
        phi = (1 + t / T) ** -3
        return np.sum((phi @ y / (phi @ phi) * phi - y) ** 2)

    for idx in [(1, 0, 0), (1, 0, 5), (1, 5, 5), (0, 2, 3)]:
        y = r.deficiency[idx]
        x = least_squares(lambda x, y=y: x[0] * (1 + t / x[1]) ** -3 - y, [y[0], 3.0], bounds=([-np.inf, 0.1], np.inf),
                          xtol=1e-15, ftol=1e-15, gtol=1e-15).x
        assert r.T_pairs[idx] == pytest.approx(x[1], rel=1e-5), idx
        assert cost(r.T_pairs[idx], y) <= cost(x[1], y) * (1 + 1e-12), idx
    assert np.all(np.isfinite(r.T_pairs[r.T_used]))
    assert np.all(np.isnan(r.T_pairs[0][:, [0, 1, 4]]))          # Eq. 29: K1 of these columns is 0


def test_fit_time_depends_on_the_scheme(continuous, cropped_delta_indicial):
    """fit_time: t_k for "continuous", t_k - t_1 for "stark" (the first step taken as t = 0)."""
    s = cropped_delta_indicial
    np.testing.assert_array_equal(continuous.fit_time, continuous.t)
    np.testing.assert_array_equal(s.fit_time, s.t - s.t[0])
    assert s.fit_time[0] == 0.0 and continuous.fit_time[0] == pytest.approx(2 * s.grid.dx, rel=1e-14)


def test_continuous_characteristic_time(continuous, cropped_delta_indicial, stark_tables):
    """Within 3 % of Stark's T = 2.55 root semichords (1.82 semispans) like Stark's scheme;
    regression pin: T_mean = 2.545124 L/U = 1.8128 semispans (measured 2026-12-14 on the paper grid;
    Stark's scheme 2.5995)."""
    r = continuous
    assert r.T_mean == pytest.approx(stark_tables["T_characteristic_time_root_semichords"], rel=0.03)
    assert r.T_semispan == pytest.approx(stark_tables["T_characteristic_time_semispans"], rel=0.03)
    assert r.T_mean == pytest.approx(2.545124, rel=1e-6)
    assert r.T_semispan == pytest.approx(1.8128, rel=1e-4)
    assert cropped_delta_indicial.T_mean == pytest.approx(2.5995, rel=1e-4)


def _direct_march(grid, modes, n_steps):
    """dphi(t_k), k = 0..n, shape (n + 1, N, 2 nm), by re-summing the whole wake at every step (not the
    recursion of ``aero.indicial._march``): wake element m steps old carries dphi_TE(t_{k - m})."""
    from scipy.linalg import lu_factor, lu_solve

    from aero import indicial, kernel

    w, _, _ = indicial.mode_arrays(grid, modes)
    lu = lu_factor(kernel.wing_matrix(grid, 1))
    e, j, te = grid.n_cols - 1 - grid.col, grid.strip, grid.trailing_edge
    H = kernel.wake_kernels(grid, int(e.max()) + n_steps + 1, 1)
    phis = [lu_solve(lu, w)]
    for k in range(1, n_steps + 1):
        phis.append(lu_solve(lu, w - sum(H[e + m, j] @ phis[k - m][te] for m in range(1, k + 1))))
    return np.array(phis)


def test_continuous_samples_and_apparent_mass_from_the_potentials():
    """The module docstring's formulas recomputed from directly marched potentials (12 x 10 cropped
    delta with flap, 40 steps): Q_k = -(1/dx)(g - g_up)^T dphi_k, J_k = -2 g_c^T (dphi_k - dphi_{k-1}),
    K(t_k) = (Q_{k-1} + Q_k)/2 + J_k/(2dx), D_initial = J_0 and
    D = J_0 + t_1 Q_0 + J_1/2 - t_1 K(inf) + C(0) int_0^t1 phi dt (phi integrated by quadrature):
    the impulse of [0, t_1] that C(0) phi does not carry enters D."""
    from scipy.integrate import quad

    from aero import indicial
    from aero.grid import ControlSurface
    from aero.oscillating import element_average_weights

    grid = make_grid(Planform.from_aspect_ratio(2.4, 0.17, "cropped_delta"), 12, 10,
                     [ControlSurface("flap", 20 / 81, 52 / 81, 1.75)])
    modes, n = stark_modes(), 40
    r = solve_indicial(grid, modes, n_steps=n, pressure="continuous")
    phis = _direct_march(grid, modes, n)
    _, g, g_up = indicial.mode_arrays(grid, modes)
    g_c = element_average_weights(grid, modes)
    nm, dx = len(modes), grid.dx

    def split(a):                                    # (k, nm, 2 nm) -> (k, 2, nm, nm): r = 1, 2
        return np.stack([a[..., :nm], a[..., nm:]], axis=-3)

    Q = split(-np.einsum("im,kir->kmr", g - g_up, phis) / dx)
    Gc = split(np.einsum("im,kir->kmr", g_c, phis))
    J = -2.0 * np.diff(Gc, axis=0, prepend=0.0 * Gc[:1])
    K = np.moveaxis(0.5 * (Q[:-1] + Q[1:]) + J[1:] / (2 * dx), 0, -1)
    assert np.max(np.abs(K - r.K)) < 1e-12 * np.max(np.abs(K))
    np.testing.assert_allclose(r.D_initial, J[0], rtol=0, atol=1e-13 * np.max(np.abs(J[0])))
    t1 = r.t[0]
    phi_int = quad(lambda s: (1 + s / r.T_mean) ** -3, 0, t1, epsabs=0, epsrel=1e-13)[0]
    D = J[0] + t1 * Q[0] + 0.5 * J[1] - t1 * r.K_inf + r.C0 * phi_int
    assert np.max(np.abs(D - r.D)) < 1e-12 * np.max(np.abs(D))
    assert np.max(np.abs(r.D - r.D_initial)) > 1e-3 * np.max(np.abs(D))   # the first-step term matters


def test_pressure_is_validated():
    g = make_grid(Planform.from_aspect_ratio(3.0, 1.0), 4, 3)
    with pytest.raises(ValueError, match=r"`pressure` must be one of stark, continuous, got 'upstream'"):
        solve_indicial(g, stark_modes()[:2], n_steps=4, pressure="upstream")
    assert tuple(PRESSURES) == ("stark", "continuous") and PRESSURES["stark"].fitting_convention == FIT_CONVENTION
    assert PRESSURES["stark"].shifted_origin and not PRESSURES["continuous"].shifted_origin
    assert PRESSURES["continuous"].needs_averages and not PRESSURES["stark"].needs_averages


def test_to_dict_carries_the_pressure_and_its_fitting_convention(continuous, cropped_delta_indicial):
    import json

    d = continuous.to_dict()
    assert d["pressure"] == "continuous"
    assert d["fitting_convention"] == PRESSURES["continuous"].fitting_convention
    assert "C(0) and T" in d["fitting_convention"] and "true times" in d["fitting_convention"]
    assert d["C2_0"] == continuous.C0_fit[1].tolist() and d["T_mean"] == continuous.T_mean
    json.dumps(d)
    s = cropped_delta_indicial.to_dict()
    assert s["pressure"] == "stark" and s["fitting_convention"] == FIT_CONVENTION
    assert cropped_delta_indicial.C0_fit is None and cropped_delta_indicial.D_initial is None


def test_fit_amplitude_and_time_nan_for_curves_that_do_not_decay():
    """on_failure="nan": a rising curve in a batch gets NaN, the good one is still fitted exactly."""
    good = 2.0 * (1 + T_FIT / 3.0) ** -3
    amp, T = fit_amplitude_and_time(T_FIT, np.stack([good, 1 + T_FIT]), 3, on_failure="nan")
    assert np.isnan(amp[1]) and np.isnan(T[1])
    assert amp[0] == pytest.approx(2.0, rel=1e-10) and T[0] == pytest.approx(3.0, rel=1e-10)
    with pytest.raises(ValueError, match="`on_failure` must be 'raise' or 'nan'"):
        fit_amplitude_and_time(T_FIT, good, 3, on_failure="skip")


def test_continuous_scheme_on_a_coarse_grid_leaves_out_pairs_that_are_not_phi_like():
    """8 x 6 cropped delta with flap, 200 steps: on this grid some hinge-moment deficiencies (weighting
    flap_rotation) change sign and have no least-squares T. They are listed, left out of T_mean and
    their T is NaN; every other pair is fitted. The phi model of this scheme still follows the
    oscillating solver closely for Stark's Fig. 4 pair (measured 1.44 % of max|A|), where Stark's
    pressure is far off on so coarse a grid (22.7 %)."""
    from aero.grid import ControlSurface
    from aero.oscillating import oscillating_transfer
    from aero.transfer import AeroModel

    grid = make_grid(Planform.from_aspect_ratio(2.4, 0.17, "cropped_delta"), 8, 6,
                     [ControlSurface("flap", 20 / 81, 52 / 81, 1.75)])
    modes = stark_modes()
    r = solve_indicial(grid, modes, n_steps=200, pressure="continuous")
    failed = r.T_failed
    assert failed.any() and np.all(np.argwhere(failed)[:, 1] == r.index("flap_rotation"))
    assert np.all(np.isnan(r.T_pairs[failed])) and not np.any(r.T_used & failed)
    assert np.all(np.isfinite(r.T_pairs[r.T_used])) and np.isfinite(r.T_mean)
    listed = r.to_dict()["T_pairs_not_phi_like"]
    assert len(listed) == int(failed.sum()) and all(row[1] == "flap_rotation" for row in listed)
    p = 1j * np.linspace(0.0, 2.0, 21)
    osc = oscillating_transfer(grid, modes, p).A
    m, n = r.index("plunge"), r.index("flap_rotation")

    def dev(model):
        return np.max(np.abs(model.A(p)[:, m, n] - osc[:, m, n])) / np.max(np.abs(osc[:, m, n]))

    stark = solve_indicial(grid, modes, n_steps=200)
    assert dev(AeroModel.from_indicial(r)) < 0.02 < 0.2 < dev(AeroModel.from_indicial(stark))


def test_both_schemes_from_one_march_equal_separate_solves(cropped_delta_case, continuous, cropped_delta_indicial):
    """solve_indicial_schemes shares the march; its results are those of separate solve_indicial calls."""
    from aero.indicial import solve_indicial_schemes
    from flutter.app import pipeline

    case = cropped_delta_case
    both = solve_indicial_schemes(case.make_grid(), pipeline.aero_modes(case), n_steps=case.grid.steps,
                                  pressures=("continuous", "stark"))
    assert list(both) == ["continuous", "stark"]
    # Not bitwise: the shared march solves with more right-hand sides per BLAS call than the
    # separate solves, and multithreaded OpenBLAS splits such calls differently, so round-off
    # differs (measured: 60 of 7200 entries of K by up to 1.1e-14 with 2 threads). Equal to
    # round-off, relative to each array's scale, is what "the same results" means here.
    for name, single in (("stark", cropped_delta_indicial), ("continuous", continuous)):
        for attr in ("K", "D"):
            ref = getattr(single, attr)
            np.testing.assert_allclose(getattr(both[name], attr), ref, rtol=0, atol=1e-12 * np.max(np.abs(ref)),
                                       err_msg=f"{name}.{attr}")
        assert both[name].T_mean == pytest.approx(single.T_mean, rel=1e-10) and both[name].pressure == name
    with pytest.raises(ValueError, match="`pressure` must be one of"):
        solve_indicial_schemes(case.make_grid(), pipeline.aero_modes(case), n_steps=4, pressures=("stark", "x"))
