"""Frequency-domain doublet-element solver (aero/oscillating.py) against the time-marching solver.

Formulations: "continuous" (default; continuous time on the elements), "discrete" (the exact
z-transform of the time-marching scheme) and "sheet" (an exact exponential wake sheet behind x_w,
the documented alternative that converges like dx^(1/2)).

Tiers: (a) the 2-D analogue of the formulations against Theodorsen's exact A(p) (the reason for the
formulation choice); (b) identities with the indicial solver on the same grid (steady limit, the
continuous formulation as the Laplace transform of the continuous-time response of the same
elements, the exact z-transform of the time-marching sequence, Woodbury = dense, conjugate
symmetry, Eq. 29 columns, the wake series at p = 0 and its independence of where the tail starts,
second-order convergence of the Filon wake integral against sub-divisions), the relation to Stark's
Eq. 30 (acceptance 2, 2 %); (c) regression pins marked as such; (d) error paths.
"""
from pathlib import Path

import mpmath
import numpy as np
import pytest
from scipy.linalg import lu_factor, lu_solve

import aero.oscillating as osc
from aero import indicial, kernel
from aero.grid import ControlSurface, Planform, make_grid
from aero.indicial import solve_indicial
from aero.modes import stark_modes
from aero.oscillating import (FORMULATIONS, deviation_table, element_average_weights, indicial_discrete_transfer,
                              indicial_laplace_transfer, oscillating_transfer, section_transfer, wake_series)
from aero.transfer import typical_section_model
from flutter.casefile import load_case

CASE = Path(__file__).resolve().parents[1] / "cases" / "cropped_delta.toml"
ALL = tuple(FORMULATIONS)                       # continuous, sheet, discrete


@pytest.fixture(scope="module")
def delta():
    """The paper's cropped delta (24 x 20 grid, six modes of Eq. 27) and its indicial result."""
    case = load_case(CASE)
    grid = case.make_grid()
    return grid, case.modes, solve_indicial(grid, case.modes, n_steps=case.grid.steps)


@pytest.fixture(scope="module")
def coarse():
    """A coarse cropped delta (8 x 6, flap kept) marched long enough to resolve the deficiency."""
    planform = Planform.from_aspect_ratio(2.4, 0.17, "cropped_delta")
    grid = make_grid(planform, 8, 6, [ControlSurface("flap", 20 / 81, 52 / 81, 1.75)])
    modes = stark_modes()
    return grid, modes, solve_indicial(grid, modes, n_steps=1500)


@pytest.fixture(scope="module", params=["continuous", "discrete"])
def sweep(request, delta):
    """Acceptance 3: A(i omega), omega in [0, 2], every (m, n) of modes 1-4 and the flap modes."""
    grid, modes, _ = delta
    return oscillating_transfer(grid, modes, 1j * np.linspace(0.0, 2.0, 21), formulation=request.param)


# ---------------------------------------------------------------------------------------------
# (a) the 2-D analogue against Theodorsen: why "continuous" is built as it is


def test_section_continuous_converges_at_second_order_to_theodorsen():
    """Plunge, pitch about mid-chord, flap hinged at 3/4 chord (on an element edge for n = 2^k - 1):
    every entry of A(p) against the exact theory (typical_section_model, theory="theodorsen").
    Measured at n = 31 (% of the row maximum; lift / moment / hinge moment): p = 2i 0.06 / 0.16 / 0.47,
    p = 0.5i 0.01 / 0.04 / 1.27 (the lattice's steady hinge-moment error, 1.56 % at p = 0, second
    order as well); order 2.0 (hinge row 1.8 at p = 0.5i)."""
    p = np.array([0.5j, 2j])
    ref = typical_section_model(1.0, 1.5, theory="theodorsen").A(p)
    err = {n: np.abs(section_transfer(n, p, 1.0, 1.5) - ref).max(axis=2) / np.abs(ref).max(axis=2)
           for n in (31, 63, 127)}
    assert err[31][1].max() < 0.006 and err[31].max() < 0.015
    order = np.log2(err[63] / err[127])
    assert np.all(order > 1.7)


@pytest.mark.parametrize("formulation, order, lo", [("discrete", 1.0, 0.06), ("sheet", 0.5, 0.1)])
def test_section_discrete_is_first_order_and_sheet_half_order(formulation, order, lo):
    """The time-marching transfer function converges at first order (6.4 % at n = 31, p = 2i); the
    exact sheet behind x_w next to the lumped wing vorticity only like n^-1/2 (12-66 % at n = 31)."""
    p = np.array([2j])
    ref = typical_section_model(1.0, 1.5, theory="theodorsen").A(p)
    err = {n: np.abs(section_transfer(n, p, 1.0, 1.5, formulation) - ref).max() / np.abs(ref).max()
           for n in (31, 63, 127)}
    assert err[31] > lo
    assert abs(np.log2(err[63] / err[127]) - order) < 0.15


def test_section_steady_limit_and_errors():
    A = section_transfer(15, [0.0, 0.3j], 1.0)
    ref = typical_section_model(1.0, theory="theodorsen").A(0.0)
    assert np.max(np.abs(A[0] - ref)) < 1e-12 * np.max(np.abs(ref))      # 1/4-3/4 rule: exact steady lift
    with pytest.raises(ValueError, match=r"`n_elements` must be an integer >= 2"):
        section_transfer(1, 0.1j)


# ---------------------------------------------------------------------------------------------
# acceptance 1: steady limit


@pytest.mark.parametrize("formulation", ALL)
def test_A0_is_the_steady_limit_of_the_indicial_solver(delta, formulation):
    grid, modes, ind = delta
    res = oscillating_transfer(grid, modes, 0.0, formulation=formulation)
    assert res.formulation == formulation
    assert np.max(np.abs(res.A[0] - ind.K_inf[0])) < 1e-8          # A(0) = K1(inf)
    assert np.max(np.abs(res.A_r[0, 1] - ind.K_inf[1])) < 1e-8     # r = 2 part: K2(inf)
    assert np.max(np.abs(res.A[0].imag)) == 0.0


@pytest.mark.parametrize("formulation", ALL)
def test_A0_antisymmetric(coarse, formulation):
    grid, modes, _ = coarse
    ind = solve_indicial(grid, modes, n_steps=2, symmetry=-1)
    res = oscillating_transfer(grid, modes, 0.0, symmetry=-1, formulation=formulation)
    assert np.max(np.abs(res.A_r[0] - ind.K_inf)) < 1e-10


@pytest.mark.parametrize("symmetry", [1, -1])
@pytest.mark.parametrize("formulation", ["continuous", "sheet"])
def test_wake_series_at_p0_is_the_steady_semi_infinite_strip(coarse, symmetry, formulation):
    grid = coarse[0]
    U, _, _ = wake_series(grid, [0.0], symmetry, formulation=formulation)
    e = grid.n_cols - 1 - grid.col
    on_elements = U[0][e, grid.strip, :]
    steady = kernel.steady_wake_matrix(grid, symmetry)
    assert np.max(np.abs(on_elements - steady)) < 1e-13 * np.max(np.abs(steady))


def test_slope_at_p0_is_the_discrete_one(coarse):
    """O(p) of "discrete": dA/dp(0) = K2(inf) + D1 - 2dx K1(inf) - 2dx sum_j C1(t_j), the discrete
    form of Eq. 30's K2(inf) + D1 - int C1 dt. The deficiency of the discretization decays like
    t^-2 (measured), so the sum beyond the 1500 steps is C1(t_n) n^2 psi'(n + 1)."""
    from scipy.special import polygamma

    grid, modes, ind = coarse
    h = 1e-6
    res = oscillating_transfer(grid, modes, [0.0, h], formulation="discrete")
    slope = (res.A[1] - res.A[0]).real / h
    dx, n = grid.dx, ind.t.size
    C1 = ind.deficiency[0]
    predicted = (ind.K_inf[1] + ind.D[0] - 2 * dx * ind.K_inf[0]
                 - 2 * dx * (C1.sum(axis=-1) + C1[..., -1] * n**2 * polygamma(1, n + 1)))
    assert np.max(np.abs(slope - predicted)) < 1e-5 * np.max(np.abs(predicted))
    # ... and K2(inf) + D1 alone is not the slope (the deficiency integral is part of O(p))
    assert np.max(np.abs(slope - ind.K_inf[1] - ind.D[0])) > 0.05 * np.max(np.abs(predicted))


def test_deficiency_of_the_discretization_decays_like_t_to_minus_2(coarse):
    """Measured, not Stark's t^-3: log-slope of C(t) between the last 750 and 1500 steps."""
    ind = coarse[2]
    C, t = ind.deficiency[1, 0, 0], ind.t
    slope = np.log(C[-1] / C[t.size // 2 - 1]) / np.log(t[-1] / t[t.size // 2 - 1])
    assert abs(slope + 2.0) < 0.01


# ---------------------------------------------------------------------------------------------
# identities with the time-marching sequence


def _marched_functionals(grid, modes, n_steps):
    """Potentials of the time-marching scheme through the functionals of the continuous pressure:
    (g - g_up)^T dphi(t_k) and g_c^T dphi(t_k), k = 0..n, each (n + 1, nm, 2 nm)."""
    w, g, g_up = indicial.mode_arrays(grid, modes)
    g_c = element_average_weights(grid, modes)
    lu = lu_factor(kernel.wing_matrix(grid))
    select = np.zeros((grid.n_elements, grid.j_s))
    select[grid.trailing_edge, np.arange(grid.j_s)] = 1.0
    P_T = lu_solve(lu, np.hstack([select, g - g_up, g_c]), trans=1).T
    e_idx = grid.n_cols - 1 - grid.col
    H = kernel.wake_kernels(grid, int(e_idx.max()) + n_steps + 1)
    out = indicial._march(P_T, w, H, e_idx, grid.strip, grid.j_s, n_steps)
    nm = len(modes)
    return out[:, grid.j_s:grid.j_s + nm], out[:, grid.j_s + nm:]


def test_continuous_is_the_laplace_transform_of_the_continuous_time_response(coarse):
    """For a step in w the element-wise wake holds dphi_TE(t - 2dx m), so the potential of the
    continuous-time problem is the marching one held over each step, dphi(t) = dphi_k on
    [t_k, t_{k+1}), and its pressure is the steady part plus impulses at the t_k:
    A^r(p) = (1 - z) sum_k Ks_k z^k + p sum_k J_k z^k, Ks_k = -(1/dx)(g - g_up)^T dphi_k,
    J_k = -2 g_c^T (dphi_k - dphi_{k-1}). Exact where z^1500 is negligible."""
    grid, modes, _ = coarse
    n = 1500
    Gs, Gc = _marched_functionals(grid, modes, n)
    p = np.array([0.3, 0.3 + 0.5j, 0.2 + 2j, 1.0, 0.1 + 0.1j])
    z = np.exp(-2 * p * grid.dx)
    assert np.all(np.abs(z) ** n < 1e-15)
    zk = z[:, None] ** np.arange(n + 1)[None, :]
    Ks = -Gs / grid.dx
    J = -2.0 * np.diff(np.concatenate([np.zeros_like(Gc[:1]), Gc]), axis=0)
    Ar = (1 - z)[:, None, None] * np.einsum("pk,kmr->pmr", zk, Ks) + p[:, None, None] * np.einsum("pk,kmr->pmr", zk, J)
    nm = len(modes)
    ref = Ar[..., :nm] + p[:, None, None] * Ar[..., nm:]
    A = oscillating_transfer(grid, modes, p).A
    assert np.max(np.abs(A - ref)) < 1e-11 * np.max(np.abs(ref))


def test_exact_z_transform_of_the_time_marching_sequence(coarse):
    """"discrete": A(p) = (1 - z) [D/(2dx) + sum_j K(t_j) z^j] exactly where z^1500 is negligible."""
    grid, modes, ind = coarse
    p = np.array([0.3, 0.3 + 0.5j, 0.2 + 2j, 1.0, 0.1 + 0.1j])
    assert np.all(np.abs(np.exp(-2 * p * grid.dx)) ** ind.t.size < 1e-15)
    A = oscillating_transfer(grid, modes, p, formulation="discrete").A
    ref = indicial_discrete_transfer(ind, p)
    assert np.max(np.abs(A - ref)) < 1e-11 * np.max(np.abs(ref))


def test_z_transform_on_the_imaginary_axis_paper_grid(delta):
    """On the imaginary axis the indicial sequence (100 steps) needs a tail beyond t_100; the
    deviation measures that tail only. Observed: 1.9e-4 with Stark's phi (k = 3, T_mean),
    9e-5 with C ~ tau^-2 (k = 2, T = 0); 5e-8 with 1000 steps and k = 2 (docs/oscillating.md)."""
    grid, modes, ind = delta
    p = 1j * np.array([0.02, 0.1, 0.5, 1.0, 2.0])
    A = oscillating_transfer(grid, modes, p, formulation="discrete").A
    phi_tail = indicial_discrete_transfer(ind, p)
    power_tail = indicial_discrete_transfer(ind, p, tail_exponent=2, tail_T=0.0)
    assert np.max(np.abs(A - phi_tail) / np.abs(A)) < 5e-4
    assert np.max(np.abs(A - power_tail) / np.abs(A)) < 2e-4


# ---------------------------------------------------------------------------------------------
# acceptance 2: Stark's Eq. 30 with the computed deficiency functions


@pytest.mark.parametrize("omega", [0.005, 0.01])
def test_small_p_continuous_agrees_with_the_laplace_transform_of_the_indicial_response(delta, omega):
    """Every entry within 2 % (observed 0.49 % and 0.98 %, largest in the flap-plunge row)."""
    grid, modes, ind = delta
    p = np.array([1j * omega])
    A = oscillating_transfer(grid, modes, p).A[0]
    for origin in ("first_step", "step"):
        L = indicial_laplace_transfer(ind, p, origin=origin)[0]
        assert np.max(np.abs(A - L) / np.abs(L)) < 0.02


@pytest.mark.parametrize("omega", [0.02, 0.05, 0.1])
def test_small_p_continuous_wing_rows(delta, omega):
    """Rows of modes 1-4 (wing forces) within 1 % up to |p| = 0.1 (observed 0.11 %, 0.26 %, 0.50 %).
    The flap-plunge row grows like |p| (1.9 %, 4.8 %, 9.5 %): its entries vanish or are small at p = 0
    and the p^2 apparent-mass term carries the O(dx) weighting difference between Eq. 25 (upstream
    edges) and the element averages used here (docs/oscillating.md)."""
    grid, modes, ind = delta
    p = np.array([1j * omega])
    A = oscillating_transfer(grid, modes, p).A[0]
    L = indicial_laplace_transfer(ind, p)[0]
    rel = np.abs(A - L) / np.abs(L)
    assert np.max(rel[:4]) < 0.01
    assert np.max(rel[4]) > 1.5 * np.max(rel[:4])       # the flap-plunge row is where it differs


@pytest.mark.parametrize("omega", [0.02, 0.05, 0.1])
def test_small_p_discrete_agrees_with_the_laplace_transform_of_the_indicial_response(delta, omega):
    grid, modes, ind = delta
    p = np.array([1j * omega])
    A = oscillating_transfer(grid, modes, p, formulation="discrete").A[0]
    for origin in ("first_step", "step"):
        L = indicial_laplace_transfer(ind, p, origin=origin)[0]
        assert np.max(np.abs(A - L) / np.abs(L)) < 0.02
    # Regression pin (this implementation, 2026): the deviation is a one-step delay,
    # A(p) ~ e^{-2 p dx} x Eq. 30 (first-step origin); observed 0.03 %, 0.06 %, 0.14 % left.
    z = np.exp(-2 * p[0] * grid.dx)
    L = indicial_laplace_transfer(ind, p, origin="first_step")[0]
    assert np.max(np.abs(A / z - L) / np.abs(L)) < 0.003


# ---------------------------------------------------------------------------------------------
# acceptance 3: the cropped delta on [0, 2]


def test_sweep_shape_and_residuals(sweep, delta):
    _, modes, ind = delta
    assert sweep.A.shape == (21, 6, 6) and sweep.A.dtype == complex
    assert sweep.modes == tuple(m.name for m in modes)
    assert np.all(sweep.residuals < 1e-13)
    assert np.max(np.abs(sweep.A[0] - ind.K_inf[0])) < 1e-8


def test_sweep_eq29_columns(sweep):
    """Eq. 29: dh/dx of pitch is plunge, of pitch-bending is bending, of flap rotation is the flap."""
    A1, A2 = sweep.A_r[:, 0], sweep.A_r[:, 1]
    for n_r1, n_r2 in ((2, 0), (3, 1), (5, 4)):
        assert np.max(np.abs(A1[:, :, n_r1] - A2[:, :, n_r2])) < 1e-12
    for n in (0, 1, 4):
        assert np.max(np.abs(A1[:, :, n])) < 1e-12


def test_sweep_conjugate_symmetry_and_damping(sweep, delta):
    grid, modes, _ = delta
    omega = sweep.p.imag
    mirrored = oscillating_transfer(grid, modes, -1j * omega[1::5], formulation=sweep.formulation)
    assert np.max(np.abs(mirrored.A - np.conj(sweep.A[1::5]))) < 1e-12
    # plunge: positive aerodynamic damping, Im A_11(i omega) > 0 (docs/flutter.md §1)
    assert np.all(sweep.A[1:, 0, 0].imag > 0)
    # lift due to flap rotation (Fig. 4): Re A_15(0) = K1_15(inf) > 0, smooth in omega
    a = sweep.A[:, 0, 5]
    assert a[0].real > 0
    assert np.max(np.abs(np.diff(a, 2))) < 0.05 * np.max(np.abs(a))


def test_sweep_lift_due_to_flap_rotation_pin(sweep):
    """Regression pin (this implementation, 2026; benchmarks/phi_vs_oscillating.py): A_{plunge,
    flap_rotation}(2i) on the paper grid (Stark's leading-edge grid rule), continuous 0.5797 + 0.3384i,
    discrete 0.6037 + 0.2897i (the dx -> 0 limit of both, 0.619 + 0.347i, docs/oscillating.md)."""
    expected = {"continuous": 0.5797 + 0.3384j, "discrete": 0.6037 + 0.2897j}[sweep.formulation]
    assert abs(sweep.A[-1, 0, 5] - expected) < 5e-4


@pytest.mark.parametrize("formulation", ALL)
def test_real_p_gives_real_A_and_conjugate_symmetry(delta, formulation):
    grid, modes, _ = delta
    res = oscillating_transfer(grid, modes, [0.3, 2.0, 50.0], formulation=formulation)
    assert np.max(np.abs(res.A.imag)) < 1e-13 * np.max(np.abs(res.A))
    p = np.array([0.2 + 0.7j, 1e-3 + 1.9j])
    a = oscillating_transfer(grid, modes, p, formulation=formulation).A
    b = oscillating_transfer(grid, modes, np.conj(p), formulation=formulation).A
    assert np.max(np.abs(a - np.conj(b))) < 1e-12 * np.max(np.abs(a))


@pytest.mark.parametrize("formulation", ALL)
def test_dense_and_woodbury_agree(delta, formulation):
    grid, modes, _ = delta
    p = [0.0, 1e-4, 0.1j, 1j, 0.5 + 3j, 40j]
    a = oscillating_transfer(grid, modes, p, method="woodbury", formulation=formulation).A
    b = oscillating_transfer(grid, modes, p, method="dense", formulation=formulation).A
    assert np.max(np.abs(a - b)) < 1e-12 * np.max(np.abs(b))


def test_continuous_and_discrete_differ_only_in_the_pressure(delta):
    """Same wake, same potentials: a hybrid with the continuous wake and the discrete pressure
    reproduces "discrete" to round-off (the formulations differ only in the pressure functional)."""
    grid, modes, _ = delta
    p = 1j * np.array([0.1, 1.0, 2.0])
    hybrid = osc.Formulation("hybrid", FORMULATIONS["continuous"].wake, FORMULATIONS["discrete"].pressure,
                             False, "continuous wake, discrete pressure")
    a = oscillating_transfer(grid, modes, p, formulation=hybrid)
    b = oscillating_transfer(grid, modes, p, formulation="discrete")
    assert a.formulation == "hybrid"
    assert np.max(np.abs(a.A - b.A)) < 1e-13 * np.max(np.abs(b.A))


def test_element_average_weights(delta):
    """Stark's modes are linear in x: the average is h at the interval centre; trailing-edge elements
    count up to X_TE (half their length) for "continuous" and whole for "sheet"."""
    grid, modes, _ = delta
    g_c = element_average_weights(grid, modes)
    g_e = element_average_weights(grid, modes, "element")
    scale = grid.element_area / grid.area
    te = grid.trailing_edge
    x_mid = grid.X.copy()
    x_mid[te] = grid.x_upstream[te] + 0.5 * grid.dx
    pitch = modes[2]
    assert np.allclose(g_e[:, 2], scale * grid.X)
    expected = scale * pitch.value(x_mid, 0.0)
    expected[te] *= 0.5
    assert np.allclose(g_c[:, 2], expected)
    assert np.allclose(np.delete(g_c, te, axis=0), np.delete(g_e, te, axis=0))
    assert np.all(g_c[~grid.surface("flap"), 4] == 0.0)
    with pytest.raises(ValueError, match=r"`trailing_edge` must be"):
        element_average_weights(grid, modes, "edge")


# ---------------------------------------------------------------------------------------------
# wake series and its special functions


@pytest.mark.parametrize("formulation", ["continuous", "sheet"])
def test_wake_tail_independent_of_where_it_starts(delta, monkeypatch, formulation):
    grid = delta[0]
    p = np.array([1e-4, 0.02j, 0.3j, 2j, 0.01 + 0.1j, 38j])
    monkeypatch.setattr(osc, "RHO_MAX", 0.3)
    U_short, M_short, _ = wake_series(grid, p, tol=1e-14, formulation=formulation)
    monkeypatch.setattr(osc, "RHO_MAX", 0.05)
    U_long, M_long, _ = wake_series(grid, p, formulation=formulation)
    assert M_long > 5 * M_short
    assert np.max(np.abs(U_short - U_long)) < 1e-12 * np.max(np.abs(U_long))


def test_wake_series_against_a_long_direct_sum():
    """Direct sum of 200000 wake elements (its own tail error < 1e-9 here) on a 4 x 2 grid."""
    grid = make_grid(Planform(semispan=1.0, taper=1.0, kind="rectangular"), 4, 2)
    p = np.array([0.01, 0.5j, 0.05 + 1j])
    U, _, _ = wake_series(grid, p)
    n = 200_000
    H = kernel.wake_kernels(grid, grid.n_cols + n, 1)
    z = np.exp(-2 * p * grid.dx)
    e = grid.n_cols - 1
    direct = np.stack([np.tensordot(zk ** np.arange(1, n + 1), H[e + 1:e + n + 1], axes=1) for zk in z])
    assert np.max(np.abs(U[:, e] - direct)) < 1e-9 * np.max(np.abs(direct))


def _subdivided_element(grid, d, p, s, symmetry=1):
    """int_0^h e^{-p u} k(a_d + u) du by s sub-elements, each the exact sub-strip kernel times the
    exact sub-element average of e^{-p u} (second order in h/s), shape (n_p, j_s, j_s)."""
    h = 2 * grid.dx
    j = np.arange(grid.j_s)[:, None]
    nu = np.arange(grid.j_s)[None, :]
    a = (2 * d - 1) * grid.dx + h * np.arange(s + 1) / s
    sub = 0.0
    for sign, dj in ((1.0, nu - j), (float(symmetry), nu + j + 1)):
        b2, b1 = (2 * dj + 1) * grid.dy, (2 * dj - 1) * grid.dy
        sub = sub + sign * kernel.rectangle_influence(a[:-1, None, None], a[1:, None, None], b1, b2)
    sigma = p[:, None] * h / s
    avg = np.exp(-sigma * np.arange(s)[None, :]) * (-np.expm1(-sigma)) / sigma       # (n_p, s)
    return np.einsum("ps,sjv->pjv", avg, sub)


def test_sheet_wake_element_integrals_against_subdivision(delta):
    """The Filon element integrals J_d(p) of the "sheet" wake against the sub-division rule: the
    rule converges at second order (error ratio 4 per halving) to the Filon value, and its
    Richardson extrapolation from 128/256 sub-elements agrees to 2e-9 (observed 2e-13 ... 9e-10, the
    round-off of the closed-form kernel of tiny sub-elements far downstream)."""
    grid = delta[0]
    p = np.array([0.3j, 2j, 0.5 + 1j, 20j])
    nodes = osc._filon_nodes(osc.WAKE_NODES)
    tables = osc._wake_tables(grid, 1, osc.WAKE_TOL, nodes=nodes)
    c = osc._filon_weights(2 * grid.dx * p, nodes)
    for d in (1, 2, 10, 100):
        filon = tables.H[d][None] + np.einsum("pq,qjv->pjv", c, tables.Kn[d])
        errs = [np.max(np.abs(_subdivided_element(grid, d, p, s) - filon)) for s in (8, 16, 32)]
        ratios = np.array(errs[:-1]) / np.array(errs[1:])
        assert np.all(np.abs(ratios - 4.0) < 0.2)
        extrap = (4 * _subdivided_element(grid, d, p, 256) - _subdivided_element(grid, d, p, 128)) / 3
        assert np.max(np.abs(extrap - filon)) < 2e-9 * np.max(np.abs(filon))


def test_sheet_wake_converges_in_the_filon_nodes(delta):
    grid = delta[0]
    p = np.array([0.02j, 1j, 2j, 0.3 + 0.5j, 40j])
    """Geometric convergence, about a factor 10 per node (worst: the first element of the trailing-edge
    row); the default 12 nodes agree with 20 to 1e-13 for |p| <= 2 and 1e-12 at 40i (observed)."""
    U12, _, _ = wake_series(grid, p, formulation="sheet")
    U20, _, _ = wake_series(grid, p, formulation="sheet", wake_nodes=20)
    assert np.max(np.abs(U12 - U20)) < 1e-11 * np.max(np.abs(U20))


def test_lerch_and_F_against_references():
    sigma = np.array([1e-6, 1e-3 + 0.01j, 0.1j, 1j, 3j, 0.05 + 2j])
    for s in (1, 2):
        got = osc._lerch(sigma, np.full(sigma.shape, s), 300.5)
        ref = np.array([complex(mpmath.lerchphi(mpmath.exp(-mpmath.mpc(x)), s, 300.5)) for x in sigma])
        assert np.max(np.abs(got - ref) / np.abs(ref)) < 1e-11
    # z = -1 (sigma = i pi), where mpmath.lerchphi is off by 1e-9: direct sums, remainder < 1e-25
    sigma = np.array([0.1j, np.pi * 1j, 0.05 + 2j])
    k = np.arange(400_000)
    for s in (6, 12):
        got = osc._lerch(sigma, np.full(sigma.shape, s), 300.5)
        ref = np.array([np.sum(np.exp(-x * k) * (300.5 + k) ** (-float(s))) for x in sigma])
        assert np.max(np.abs(got - ref) / np.abs(ref)) < 1e-12
    zs = np.array([1e-8, 0.3j, 1.0, 5j, 30j + 0.1, 3000j])
    for order in (1, 3, 12):
        got = osc._F_vec(order, zs)
        ref = np.array([complex(mpmath.exp(z) * mpmath.expint(order, z)) for z in zs])
        assert np.max(np.abs(got - ref) / np.abs(ref)) < 1e-12
    assert osc._F_vec(3, 0.0) == 0.5


# ---------------------------------------------------------------------------------------------
# result object, plot, deviation table


def test_plot_shows_re_and_im_against_omega(sweep):
    import matplotlib

    matplotlib.use("Agg")
    fig, ax = sweep.plot(m="plunge", n="flap_rotation")
    re, im = ax.lines[0], ax.lines[1]
    assert np.allclose(re.get_xdata(), sweep.p.imag)
    assert np.allclose(re.get_ydata(), sweep.A[:, 0, 5].real)
    assert np.allclose(im.get_ydata(), sweep.A[:, 0, 5].imag)
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_to_dict_complex_as_pairs(sweep):
    d = sweep.to_dict()
    assert d["A"][3][0][5] == [sweep.A[3, 0, 5].real, sweep.A[3, 0, 5].imag]
    assert d["modes"][5] == "flap_rotation"
    assert d["formulation"] == sweep.formulation


def test_deviation_table():
    rng = np.random.default_rng(0)
    ref = rng.normal(size=(5, 2, 2)) + 1j * rng.normal(size=(5, 2, 2))
    rows = deviation_table(ref, ref * 1.01, ["a", "b"], p=1j * np.arange(5))
    assert len(rows) == 4 and rows[1]["m"] == "a" and rows[1]["n"] == "b"
    for row in rows:
        assert row["max_rel"] <= 0.01 + 1e-12 and row["max_rel"] > 0.001
    with pytest.raises(ValueError, match="must both have shape"):
        deviation_table(ref, ref[:, :1], ["a", "b"])


# ---------------------------------------------------------------------------------------------
# error paths


def test_negative_real_part_is_rejected(coarse):
    grid, modes, _ = coarse
    with pytest.raises(ValueError, match=r"`p` must satisfy Re p >= 0"):
        oscillating_transfer(grid, modes, [0.1j, -1e-3 + 1j])
    with pytest.raises(ValueError, match=r"`p` must be finite"):
        oscillating_transfer(grid, modes, [np.nan])
    with pytest.raises(ValueError, match=r"`p` must be a scalar or a non-empty 1-D array"):
        oscillating_transfer(grid, modes, [])


def test_bad_arguments_are_rejected(coarse, sweep):
    grid, modes, ind = coarse
    with pytest.raises(ValueError, match=r"`method` must be one of woodbury, dense"):
        oscillating_transfer(grid, modes, 0.1j, method="lu")
    with pytest.raises(ValueError, match=r"`formulation` must be one of continuous, sheet, discrete"):
        oscillating_transfer(grid, modes, 0.1j, formulation="harmonic")
    with pytest.raises(ValueError, match=r"`wake_nodes` must be an integer in \[2, 24\]"):
        oscillating_transfer(grid, modes, 0.1j, formulation="sheet", wake_nodes=1)
    with pytest.raises(ValueError, match=r"`symmetry` must be \+1"):
        oscillating_transfer(grid, modes, 0.1j, symmetry=0)
    with pytest.raises(ValueError, match=r"`wake_tol` must be in \(0, 1\)"):
        oscillating_transfer(grid, modes, 0.1j, wake_tol=0.0)
    with pytest.raises(ValueError, match=r"`modes` must hold at least one mode"):
        oscillating_transfer(grid, [], 0.1j)
    with pytest.raises(ValueError, match=r"`origin` must be"):
        indicial_laplace_transfer(ind, 0.1j, origin="middle")
    with pytest.raises(ValueError, match=r"`tail_exponent` must be an integer >= 2"):
        indicial_discrete_transfer(ind, 0.1j, tail_exponent=1)
    with pytest.raises(ValueError, match=r"`tail_T` must be >= 0"):
        indicial_laplace_transfer(ind, 0.1j, tail_T=-1.0)
    with pytest.raises(ValueError, match=r"mode 'lift' is not in this result"):
        sweep.plot(m="lift")
    real_only = oscillating_transfer(grid, modes, [0.5])
    with pytest.raises(ValueError, match=r"no imaginary p"):
        real_only.plot()


# ---------------------------------------------------------------------------------------------
# results of pressure="continuous" (aero/indicial.py, "Pressure schemes")


@pytest.fixture(scope="module")
def delta_continuous(delta):
    grid, modes, _ = delta
    return solve_indicial(grid, modes, n_steps=delta[2].t.size, pressure="continuous")


def test_true_time_origin_on_a_stark_result_is_the_step_origin(delta):
    """For Stark's scheme C(0) = K(inf) - K(t_1) = C(t_1), so "true_time" (C(0) at tau = 0, samples at
    t_k) is "step" (C(t_1) held on [0, t_1]) exactly; "first_step" (samples shifted by t_1) is not."""
    _, _, ind = delta
    assert ind.pressure == "stark"
    p = 1j * np.array([0.0, 0.1, 1.0, 2.0])
    true_time = indicial_laplace_transfer(ind, p, origin="true_time")
    np.testing.assert_array_equal(true_time, indicial_laplace_transfer(ind, p, origin="step"))
    first_step = indicial_laplace_transfer(ind, p, origin="first_step")
    np.testing.assert_array_equal(indicial_laplace_transfer(ind, p), first_step)    # Stark's default
    assert np.max(np.abs(true_time - first_step)) > 1e-3


def test_default_origin_of_a_continuous_result_is_true_time(delta_continuous):
    """Default origin for pressure="continuous": "true_time", which uses the fitted C(0) (not C(t_1))."""
    r = delta_continuous
    p = 1j * np.array([0.1, 1.0, 2.0])
    default = indicial_laplace_transfer(r, p)
    np.testing.assert_array_equal(default, indicial_laplace_transfer(r, p, origin="true_time"))
    assert np.max(np.abs(default - indicial_laplace_transfer(r, p, origin="step"))) > 1e-4 * np.max(np.abs(default))


def test_bad_origin_names_the_three_origins(delta_continuous):
    with pytest.raises(ValueError, match=r"`origin` must be 'first_step', 'step' or 'true_time', got 'true'"):
        indicial_laplace_transfer(delta_continuous, 0.1j, origin="true")


def test_discrete_transfer_rejects_a_continuous_result(delta_continuous):
    """The z-transform is that of Stark's marching pressure only."""
    with pytest.raises(ValueError, match=r"pressure='continuous'.*indicial_laplace_transfer"):
        indicial_discrete_transfer(delta_continuous, 0.1j)
