"""State space of rational aerodynamics (flutter.statespace), its roots and their consistency
with the nonlinear eigenvalue solver (docs/statespace.md).

The rational models are built by hand in tests/rational_models.py (the typical section of
cases/typical_section.toml with R. T. Jones's Wagner approximation), independent of aero.rational.
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from flutter.app import pipeline
from flutter.casefile import load_case
from flutter.nep import Circle
from flutter.options import FlutterOptions
from aero.rational import minimal_realization
from flutter.statespace import (LAG_PREFIX, aeroelastic_state_space, contour_check, root_kind,
                                signal_names, state_matrix_stack, state_space_matrices, state_space_roots)
from flutter.sweep import state_space_sweep
from flutter.sweep.methods import METHODS
from flutter.sweep.tracking import contour_roots, count_roots, default_region, found_in_region, poles_inside
from flutter.problem import FlutterProblem

from rational_models import RT_JONES, WP_JONES, jones_section, with_complex_pole

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def section():
    case = load_case(ROOT / "cases" / "typical_section.toml")
    problem = pipeline.flutter_problem(case)
    x_ea = case.sections["structure"].model.x_ea
    return problem, x_ea


@pytest.fixture(scope="module")
def jones(section):
    problem, x_ea = section
    return replace(problem, aero=jones_section(x_ea, RT_JONES)).at(U=150.0)


def _transfer(sys_m, s):
    A, B, C, D, _ = sys_m
    return C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B) + D


# ----------------------------------------------------------------------------- realization


def test_minimal_realization_drops_the_states_a_rank_one_residue_does_not_need(section):
    """n states per pole (non-minimal) -> one per pole; the transfer function is unchanged."""
    _, x_ea = section
    full = jones_section(x_ea, RT_JONES, full_rank_states=True, raw=True)
    D, R, E, poles, ranks = minimal_realization(full.D, full.R, full.E)
    assert full.R.shape == (4, 4) and R.shape == (2, 2)
    np.testing.assert_allclose(np.sort(poles.real), [-0.3, -0.0455], rtol=1e-12)
    assert list(ranks) == [1, 1]
    for p in (0.3j, -0.1 + 0.7j, 2.0):
        G_full = full.D @ np.linalg.solve(p * np.eye(4) - full.R, full.E)
        G_min = D @ np.linalg.solve(p * np.eye(2) - R, E)
        np.testing.assert_allclose(G_min, G_full, rtol=1e-12, atol=1e-14)


def test_non_minimal_model_leaves_eigenvalues_at_the_poles_the_minimal_one_does_not(section):
    """A rank-1 residue in a 2-state-per-pole realization leaves an eigenvalue exactly at the pole
    that is not a zero of det T (docs/statespace.md); the state space reduces it away."""
    problem, x_ea = section
    raw = jones_section(x_ea, RT_JONES, full_rank_states=True, raw=True)
    P = replace(problem, aero=jones_section(x_ea, RT_JONES, full_rank_states=True)).at(U=150.0)
    A = state_space_matrices(P).A
    assert A.shape == (6, 6)  # 2n + sum of ranks, not 2n + n * n_poles = 8
    S0 = np.zeros((8, 8))
    # the non-minimal system built by hand has the poles -beta U/L among its eigenvalues
    n = 2
    Mb = P.M + 0.5 * P.rho * P.S * P.L**3 * raw.A2
    Mi = np.linalg.inv(Mb)
    qSL = P.q_dyn * P.S * P.L
    S0[:n, n:2 * n] = np.eye(n)
    S0[n:2 * n, :n] = -Mi @ (P.K + qSL * raw.A0)
    S0[n:2 * n, n:2 * n] = -Mi @ (P.C + qSL * P.L / P.U * raw.A1)
    S0[n:2 * n, 2 * n:] = -Mi @ (qSL * raw.D)
    S0[2 * n:, n:2 * n] = raw.E
    S0[2 * n:, 2 * n:] = P.U / P.L * raw.R
    ev_full = np.linalg.eigvals(S0)
    ev_min = np.linalg.eigvals(A)
    poles = -np.array(RT_JONES[1]) * P.U / P.L
    for pole in poles:
        assert np.min(np.abs(ev_full - pole)) < 1e-8 * abs(pole)
        assert np.min(np.abs(ev_min - pole)) > 1e-3 * abs(pole)
    assert P.rational().R.shape == (2, 2) and P.rational().pole_ranks == (1, 1)


# ----------------------------------------------------------------------------- matrices


def test_state_space_transfer_is_the_inverse_flutter_matrix(jones):
    """C (sI - A)^-1 B from the forces to q equals T(s)^-1 with A(p) evaluated by the model."""
    m = state_space_matrices(jones)
    assert m.state_names == ("q:plunge", "q:pitch", "dq:plunge", "dq:pitch", "x:1", "x:2")
    for s in (30j, -5 + 60j, 12.0):
        G = _transfer(m, s)
        Tinv = np.linalg.inv(jones.T(np.array([s]))[0])
        np.testing.assert_allclose(G[:2], Tinv, rtol=1e-11, atol=1e-16)
        np.testing.assert_allclose(G[2:], s * Tinv, rtol=1e-11, atol=1e-16)


def test_prescribed_flap_motion_enters_through_p_and_p2_terms_and_the_coupling_column(section):
    """With the flap prescribed, G(s) [1, s] on (delta, delta') = -T_qq^-1 T_qf(s) (G with the
    feed-through D of the change of state w = q' - c_M delta': no delta'' input); with an actuator,
    -T_qq^-1 T_qf(s) w^2/(s^2 + 2 z w s + w^2)."""
    problem, x_ea = section
    aero = jones_section(x_ea, RT_JONES, x_hinge=1.6)
    n = 3
    M = np.zeros((n, n))
    M[:2, :2] = problem.M
    M[2, 2] = 0.4
    M[1, 2] = M[2, 1] = 0.3
    M[0, 2] = M[2, 0] = 0.5
    K = np.diag([problem.K[0, 0], problem.K[1, 1], 2.0e4])
    C = np.diag([10.0, 5.0, 1.0])
    P = FlutterProblem(M=M, C=C, K=K, aero=aero, L=1.0, S=2.0, rho=1.225, U=120.0, names=aero.names)
    m = state_space_matrices(P, flap="flap")
    ins, outs = signal_names(P, flap="flap")
    assert ins == ("f:plunge", "f:pitch", "flap", "dflap") and outs[:2] == ("q:plunge", "q:pitch")
    assert m.state_names[2:4] == ("w:plunge", "w:pitch") and np.any(m.D != 0)
    w, z = 150.0, 0.6
    ma = state_space_matrices(P, flap="flap", actuator=(w, z))
    assert ma.state_names[-2:] == ("q:flap", "dq:flap")
    for s in (20j, -3 + 45j):
        T = P.T(np.array([s]))[0]
        ref = -np.linalg.solve(T[:2, :2], T[:2, 2])
        G = _transfer(m, s)
        np.testing.assert_allclose(G[:2, 2:] @ np.array([1, s]), ref, rtol=1e-10)
        np.testing.assert_allclose(G[2:4, 2:] @ np.array([1, s]), s * ref, rtol=1e-10)   # the q' outputs
        np.testing.assert_allclose(G[:2, :2], np.linalg.inv(T[:2, :2]), rtol=1e-10)
        Ga = _transfer(ma, s)
        np.testing.assert_allclose(Ga[:2, 2], ref * w * w / (s * s + 2 * z * w * s + w * w), rtol=1e-10)
    with pytest.raises(ValueError, match="`flap` must name a coordinate"):
        state_space_matrices(P, flap="aileron")
    with pytest.raises(ValueError, match="`actuator` needs `flap`"):
        state_space_matrices(P, actuator=(w, z))


def test_control_state_space_has_the_roots_and_named_signals(jones):
    sys = aeroelastic_state_space(jones)
    assert list(sys.input_labels) == ["f:plunge", "f:pitch"]
    assert list(sys.state_labels)[-2:] == ["x:1", "x:2"]
    np.testing.assert_allclose(np.sort_complex(sys.poles()), np.sort_complex(state_space_roots(jones).s), rtol=1e-12)


def test_state_matrix_stack_is_the_matrix_at_each_speed(jones):
    U = np.array([40.0, 150.0, 310.0])
    A, dA = state_matrix_stack(jones, U)
    for k, u in enumerate(U):
        np.testing.assert_allclose(A[k], state_space_matrices(jones.at(U=u)).A, rtol=1e-13, atol=1e-12)
    h = 1e-4
    fd = (state_matrix_stack(jones, [150.0 + h])[0][0] - state_matrix_stack(jones, [150.0 - h])[0][0]) / (2 * h)
    np.testing.assert_allclose(dA[1], fd, rtol=1e-6, atol=1e-8)


def test_a_model_with_a_branch_cut_has_no_state_space(section):
    problem, _ = section
    with pytest.raises(ValueError, match="must be a rational model"):
        state_space_matrices(problem)


# ----------------------------------------------------------------------------- roots


def test_roots_at_150_m_s_two_lag_roots_near_the_jones_poles(jones):
    """R. T. Jones's coefficients: 2n + 2 = 6 eigenvalues, two of them aerodynamic-lag roots.
    Regression pin (this implementation, 2026-12): lag roots -36.7949 and -6.28714 rad/s
    (poles -beta U/b = -45 and -6.825 rad/s)."""
    r = state_space_roots(jones)
    lag = np.sort(r.s[np.array(r.kinds) == "lag"].real)
    assert len(lag) == 2
    np.testing.assert_allclose(lag, [-36.79492558, -6.287135820], rtol=1e-8)
    assert np.all(r.s[np.array(r.kinds) == "lag"].imag == 0)
    assert np.all(r.lag_participation[np.array(r.kinds) == "structural"] < 0.1)
    # every eigenvalue is a zero of T(s) of the model itself
    for j, s in enumerate(r.s):
        T = jones.T(np.array([s]))[0]
        v = r.right[:2, j]
        assert np.linalg.norm(T @ v) / (np.linalg.norm(T) * np.linalg.norm(v)) < 1e-13
    np.testing.assert_allclose(r.left.conj().T @ r.right, np.eye(6), atol=1e-10)


def test_residues_of_the_inverse_flutter_matrix(jones):
    """Res_{s=lambda} T^-1 = r_q l_dq^H Mb^-1: (s - lambda) T(s)^-1 -> it as s -> lambda."""
    r = state_space_roots(jones)
    for j in range(r.s.size):
        lam = r.s[j]
        eps = 1e-6 * abs(lam)
        approx = eps * np.linalg.inv(jones.T(np.array([lam + eps]))[0])
        np.testing.assert_allclose(approx, r.residues[j], rtol=1e-4, atol=1e-6 * np.abs(r.residues[j]).max())


# ----------------------------------------------------------------------------- NEP consistency


@pytest.mark.parametrize("contour, winding", [
    (Circle(-20.0, 120.0), 4),     # all 6 zeros and both poles: 6 - 2
    (Circle(-45.0, 4.0), -1),      # the pole -0.3 U/b alone: -rank
    (Circle(-6.5, 1.0), 0),        # the pole -0.0455 U/b and the lag root beside it
    (Circle(-40.0, 6.0), 0),       # the other pole with its lag root
    (Circle(-7.0 + 43j, 3.0), 1),  # a structural root alone
])
def test_nep_solver_finds_exactly_the_state_space_roots_and_the_winding_counts_poles(jones, contour, winding):
    """Beyn + Newton on T(s) with the rational A(p) against the state-space eigenvalues
    (relative 1e-10), on circles reaching the negative real axis; the winding number equals
    zeros minus poles counted with the rank of their residues (rank 1 each here)."""
    r = state_space_roots(jones)
    cc = contour_check(jones, contour)
    inside = r.s[contour.contains(r.s)]
    assert cc.winding == winding
    assert cc.certified and cc.zeros_certified == inside.size == cc.roots.n_inside
    found = np.sort_complex(cc.roots.eigenvalues)
    for s in inside:
        assert np.min(np.abs(found - s)) <= 1e-10 * abs(s)


def test_tracking_count_check_adds_the_poles_inside_the_region(section):
    """A complex pole pair of A (minimum-state-like block) inside the default search region: the
    winding number alone is short by the residue ranks, count_roots adds them back and matches
    the state-space roots in the region."""
    problem, x_ea = section
    aero = with_complex_pole(jones_section(x_ea, RT_JONES), -0.1 + 0.4j)
    P = replace(problem, aero=aero).at(U=150.0)
    region = default_region(P, FlutterOptions())
    s_pole, ranks = P.poles()
    assert np.any(region.contains(s_pole))
    assert poles_inside(P, region) == 1  # the upper pole, rank 1 (the conjugate lies outside)
    (count, resolved, _), reg = count_roots(P, region, 128)
    r = state_space_roots(P)
    upper = r.s[(r.s.imag > 0) | ((r.s.imag == 0) & (r.s.real > 0))]
    assert resolved and count == found_in_region(reg, upper, upper.imag == 0)
    # Beyn + Newton in the same region (no moment cap from the raw winding number): the same roots
    roots, (count2, resolved2, _), reg2 = contour_roots(P, region, FlutterOptions())
    assert resolved2 and count2 == count == found_in_region(reg2, roots["s"], roots["real"])
    inside = upper[reg2.contains(upper)]
    for s in inside:
        assert np.min(np.abs(roots["s"] - s)) <= 1e-10 * abs(s)


# ----------------------------------------------------------------------------- sweep


@pytest.fixture(scope="module")
def sweeps(section):
    problem, x_ea = section
    speeds = np.linspace(5.0, 400.0, 80)
    out = {name: state_space_sweep(replace(problem, aero=jones_section(x_ea, coef)), speeds, [1.225])
           for name, coef in (("rt_jones", RT_JONES), ("wp_jones", WP_JONES))}
    from aero.transfer import typical_section_model

    exact = METHODS["nonlinear"](replace(problem, aero=typical_section_model(x_ea, theory="theodorsen")), speeds,
                                 [1.225])
    return out, exact, speeds


def test_rt_jones_flutter_speed_within_one_percent_of_exact_theodorsen(sweeps, section):
    """Acceptance: R. T. Jones's coefficients give the exact-Theodorsen flutter speed within 1 %
    (exact: 218.39 m/s by the nonlinear method on C(k)); the crossing is refined to 1e-6: the
    state matrix at U_F has the eigenvalue i omega_F (|Re| <= 1e-6 |s|)."""
    out, exact, _ = sweeps
    problem, x_ea = section
    fj, fe = out["rt_jones"].first_flutter(), exact.first_flutter()
    assert fj.branch == fe.branch == "mode 2"
    assert abs(fj.speed_m_s / fe.speed_m_s - 1) < 0.01
    assert abs(fj.frequency_hz / fe.frequency_hz - 1) < 0.01
    P = replace(problem, aero=jones_section(x_ea, RT_JONES)).at(U=fj.speed_m_s)
    ev = state_space_roots(P).s
    j = np.argmin(np.abs(ev - fj.s))
    assert abs(ev[j].real) <= 1e-6 * abs(ev[j]) and abs(ev[j].imag - fj.s.imag) <= 1e-6 * abs(ev[j])
    # 1e-6 in speed: Re s changes sign within U_F (1 +- 1e-6)
    lo = state_space_roots(P.at(U=fj.speed_m_s * (1 - 1e-6))).s
    hi = state_space_roots(P.at(U=fj.speed_m_s * (1 + 1e-6))).s
    assert lo[np.argmin(np.abs(lo - fj.s))].real < 0 < hi[np.argmin(np.abs(hi - fj.s))].real


def test_sweep_labels_and_branch_names(sweeps):
    res = sweeps[0]["rt_jones"]
    names = [b.name for b in res.branches]
    assert names[:2] == ["mode 1", "mode 2"] and sorted(names[2:]) == ["lag:1", "lag:2"]
    assert [root_kind(n) for n in names] == ["structural"] * 2 + ["lag"] * 2
    assert res.method == "state_space" and res.max_residual < 1e-10
    # lag roots start near the poles -beta U/b at the first speed
    lag = sorted(b.s[0].real for b in res.branches if b.name.startswith(LAG_PREFIX))
    np.testing.assert_allclose(lag, [-0.3 * 5.0, -0.0455 * 5.0], rtol=0.05)


def test_state_space_branches_follow_the_nonlinear_method_on_the_same_model(section, sweeps):
    """Same identity rules: the nonlinear tracker on T(s) of the same rational model gives the
    structural branches of the state space at every speed (relative 1e-9) and the same flutter point."""
    problem, x_ea = section
    speeds = sweeps[2]
    P = replace(problem, aero=jones_section(x_ea, RT_JONES))
    nl = METHODS["nonlinear"](P, speeds, [1.225])
    ss = sweeps[0]["rt_jones"]
    for name in ("mode 1", "mode 2"):
        a, b = nl.branch(name).s, ss.branch(name).s
        both = np.isfinite(a) & np.isfinite(b)
        assert both.sum() > 0.8 * speeds.size
        assert np.max(np.abs(a[both] - b[both]) / np.abs(b[both])) < 1e-9
    assert abs(nl.first_flutter().speed_m_s / ss.first_flutter().speed_m_s - 1) < 1e-9


def test_sweep_rejects_a_model_with_a_branch_cut(section):
    problem, _ = section
    with pytest.raises(ValueError, match="must be a rational model"):
        state_space_sweep(problem, [10.0, 20.0], [1.225])


def test_ambiguous_steps_are_halved_and_flagged(section):
    """A MAC limit no step can meet forces the halving path down to max_halvings, then a flagged
    acceptance; the branches are the same as with the default rules."""
    problem, x_ea = section
    P = replace(problem, aero=jones_section(x_ea, RT_JONES))
    speeds = np.linspace(100.0, 200.0, 6)
    strict = state_space_sweep(P, speeds, [1.225], FlutterOptions(mac_min=1.0 + 1e-9, max_halvings=2))
    normal = state_space_sweep(P, speeds, [1.225])
    assert len(strict.flags) == speeds.size - 1 and "ambiguous assignment" in strict.flags[0]
    assert not normal.flags
    for b in normal.branches:
        np.testing.assert_allclose(strict.branch(b.name).s, b.s, rtol=1e-12)


# ----------------------------------------------------------------------------- with aero.rational


def test_rfa_jones_models_through_the_state_space(section):
    """aero.rational's R. T. Jones model (the registry's, not the hand-built one): the same roots as the
    hand-built model at 150 m/s, the NEP solver agreeing to 1e-10 on a circle over both lag roots."""
    from aero import rational as rfa
    from aero.transfer import typical_section_model

    problem, x_ea = section
    model = rfa.jones(typical_section_model(x_ea, theory="theodorsen"), coefficients="rt_jones")
    P = replace(problem, aero=model).at(U=150.0)
    ours = np.sort_complex(state_space_roots(replace(problem, aero=jones_section(x_ea, RT_JONES)).at(U=150.0)).s)
    r = state_space_roots(P)
    np.testing.assert_allclose(np.sort_complex(r.s), ours, rtol=1e-10)
    cc = contour_check(P, Circle(-25.0, 22.0))
    lag = r.s[np.array(r.kinds) == "lag"]
    assert cc.certified and cc.winding == 0 and cc.roots.n_inside == 2
    for s in lag:
        assert np.min(np.abs(cc.roots.eigenvalues - s)) <= 1e-10 * abs(s)


# Regression pins: the k-method (flutter.sweep.classical.k_method, 200 k) on the oscillating solver's A(ik)
# (aero.rational.OscillatingSource, the bundled grids), printed by benchmarks/rfa_flutter.py (2026-12).
# Each pin is checked below: T(i omega_F; U_F) of the oscillating solver is singular at it.
K_METHOD_OSCILLATING = {
    "cropped_delta": {1.225: ("mode 3", 97.8515504781316, 13.386210675545922)},
    "goland": {1.02: ("mode 2", 171.14728746949385, 10.940874231956418),
               1.225: ("mode 2", 159.15979479342886, 10.94941373608177)},
}


@pytest.fixture(scope="module", params=sorted(K_METHOD_OSCILLATING))
def oscillating_fits(request):
    """Roger (4 lags), minimum_state (4 states) and phi_frequency (6 k) fitted to the oscillating
    solver on k in [0.01, 2] (every 4th of 97 geometric k), as in benchmarks/rfa_flutter.py."""
    from aero import rational as rfa

    from flutter.statespace.comparison import AxisModel

    case = load_case(ROOT / "cases" / f"{request.param}.toml")
    src = rfa.OscillatingSource(case.make_grid(), pipeline.aero_modes(case), case.aero.symmetry)
    k = np.concatenate([[0.0], np.geomspace(0.01, 2.0, 97)])
    data = rfa.FrequencyData(k, src.A(1j * k), src.names, label="oscillating")
    fits = {"roger": rfa.roger(data, n_lags=4, k_fit=data.k[1::4]),
            "minimum_state": rfa.minimum_state(data, n_lags=4, k_fit=data.k[1::4]),
            "phi_frequency": rfa.phi_frequency(data, k_fit=data.k[1::16][[0, 1, 2, 3, 4, 6]])}
    return request.param, case, fits, AxisModel(src)


def test_pinned_k_method_points_are_flutter_points_of_the_oscillating_solver(oscillating_fits):
    """sigma_min/sigma_max of T(i omega_F; U_F) with the oscillating solver's A: below 1e-9 at each pin
    (5.7e-8 for a speed 1e-4 off on the cropped delta)."""
    name, case, _, axis = oscillating_fits
    P = pipeline.flutter_problem(case, aero=axis)
    for rho, (_, U, f) in K_METHOD_OSCILLATING[name].items():
        sv = np.linalg.svd(P.at(U=U, rho=rho).T(np.array([2j * np.pi * f]))[0], compute_uv=False)
        assert sv[-1] / sv[0] < 1e-9


def test_fits_give_the_k_method_flutter_of_the_oscillating_solver_within_0_3_percent(oscillating_fits):
    """Acceptance: each fit's flutter speed and frequency (state space for roger and minimum_state,
    the nonlinear solver for phi_frequency) within 0.3 % of the k-method on the oscillating solver.
    Measured (benchmarks/rfa_flutter.py): cropped delta +0.007/-0.032/+0.027 % in speed, Goland
    +0.021/-0.105/+0.029 % (rho = 1.02), frequencies within 0.07 %."""
    name, case, fits, _ = oscillating_fits
    flight = case.sections["flight"]
    opts = case.sections.get("flutter") or FlutterOptions()
    for label, model in fits.items():
        P = pipeline.flutter_problem(case, aero=model)
        method = state_space_sweep if label != "phi_frequency" else METHODS["nonlinear"]
        res = method(P, flight.speeds_m_s, flight.densities_kg_m3, opts)
        for rho, (branch, U, f) in K_METHOD_OSCILLATING[name].items():
            c = res.first_flutter(rho)
            assert c.branch == branch, (label, rho)
            assert abs(c.speed_m_s / U - 1) < 0.003, (label, rho, c.speed_m_s)
            assert abs(c.frequency_hz / f - 1) < 0.003, (label, rho, c.frequency_hz)


# ----------------------------------------------------------------------------- comparison, figure, export


def test_comparison_of_models_tables_and_root_locus_figure(section):
    """compare_models: exact Theodorsen as the reference (distance 0 to itself), the hand-built
    Jones model through the state space; the figure draws lag roots apart and the cut."""
    from matplotlib.collections import PolyCollection

    from aero.transfer import typical_section_model
    from flutter.statespace.comparison import compare_models

    problem, x_ea = section
    models = {"theodorsen": typical_section_model(x_ea, theory="theodorsen"), "phi": problem.aero,
              "jones": jones_section(x_ea, RT_JONES)}
    speeds = np.linspace(150.0, 260.0, 12)
    comp = compare_models(problem, models, speeds, [1.225], reference="theodorsen", two_dimensional=True)
    assert [m.solver for m in comp.models] == ["nonlinear", "nonlinear", "state_space"]
    rows = {r["model"]: r for r in comp.flutter_table()}
    assert rows["theodorsen"]["d_speed"] == 0.0 and abs(rows["jones"]["d_speed"]) < 0.01
    assert np.nanmax(comp.distances("theodorsen")["mode 2"]["distance"]) == 0.0
    d = comp.distances("jones")
    assert set(d) == {"mode 1", "mode 2"} and np.nanmax(d["mode 1"]["distance"]) < 0.2
    bins = comp.by_angle("phi")
    assert sum(n for _, _, n, *_ in bins) == np.count_nonzero(
        np.isfinite(np.concatenate([v["distance"] for v in comp.distances("phi").values()]))
        & (np.concatenate([v["angle_deg"] for v in comp.distances("phi").values()]) > 0))
    fig, (a1, a2) = comp.plot()
    # panel 1: each model's eigenvalue distance from the reference against speed, log scale
    assert a1.get_yscale() == "log" and "distance from the reference model" in a1.get_title()
    (phi_line,) = [ln for ln in a1.lines if ln.get_label() == "phi: mode 2"]
    np.testing.assert_allclose(phi_line.get_xdata(), speeds)
    np.testing.assert_allclose(phi_line.get_ydata(), comp.distances("phi")["mode 2"]["distance"])
    assert not [ln for ln in a1.lines if ln.get_label().startswith("theodorsen")]   # the reference itself
    widths = {ln.get_label().split(":")[0]: ln.get_linewidth() for ln in a1.lines if ": mode" in ln.get_label()}
    assert widths["phi"] > widths["jones"]   # drawn first and wider: models whose distances coincide stay visible
    # panel 2: the s-plane where they differ, the lag roots drawn above the cut (a band beneath them)
    crosses = [ln for ln in a2.lines if ln.get_marker() == "x"]
    assert len(crosses) == 1 and np.all(np.asarray(crosses[0].get_ydata()) == 0)  # real lag roots
    (cut,) = [ln for ln in a2.lines if ln.get_label().startswith("branch cut")]
    assert cut.get_zorder() < crosses[0].get_zorder()
    assert not any(isinstance(c, PolyCollection) for c in a2.collections)  # no hatched band over them
    lo, hi = a2.get_xlim()
    assert lo <= np.min(crosses[0].get_xdata()) and "where the models differ" in a2.get_title()
    with pytest.raises(ValueError, match="`reference` must be one of the models"):
        compare_models(problem, models, speeds, [1.225], reference="exact")


def test_export_writes_the_free_and_the_prescribed_flap_systems(tmp_path, section):
    from flutter.app.approximations import Approximations, export_state_spaces

    problem, x_ea = section
    aero = jones_section(x_ea, RT_JONES, x_hinge=1.6)
    M = np.diag([problem.M[0, 0], problem.M[1, 1], 0.5])
    M[:2, :2] = problem.M
    P = FlutterProblem(M=M, C=None, K=np.diag([problem.K[0, 0], problem.K[1, 1], 2.0e4]), aero=aero, L=1.0, S=2.0,
                       rho=1.225, U=100.0, names=aero.names)
    approx = Approximations(None, "hand", {"jones (rt_jones)": aero}, {"jones (rt_jones)": "jones"}, None, P)
    files = export_state_spaces(approx, tmp_path, 120.0, 1.0)
    assert files == ["jones_rt_jones.npz", "jones_rt_jones.mat"]
    import scipy.io

    mat = scipy.io.loadmat(tmp_path / "jones_rt_jones.mat")
    ref = state_space_matrices(P.at(U=120.0, rho=1.0), flap="flap")
    np.testing.assert_allclose(mat["A_flap"], ref.A)
    np.testing.assert_allclose(mat["B_flap"], ref.B)
    assert mat["A"].shape == (6 + 2, 6 + 2) and mat["B_flap"].shape == (4 + 2, 4)  # rank-1 residues: 2 lag states
    np.testing.assert_allclose(mat["D_flap"], ref.D)
    assert [s.strip() for s in mat["input_names_flap"]] == ["f:plunge", "f:pitch", "flap", "dflap"]


@pytest.fixture(scope="module")
def clustered_lags(cropped_delta_case, cropped_delta_indicial):
    """Roger (4 lags) of the paper's indicial run on the five [flutter] coordinates at 77.9 m/s: lag
    roots cluster at their poles (residue ranks 3, 4, 4, 4; the nearest root 6e-10 of its pole)."""
    from aero.rational import fit
    from flutter.app import pipeline

    A = fit("roger", cropped_delta_indicial)
    return pipeline.flutter_problem(cropped_delta_case, aero=A).at(U=77.9, rho=1.225)


def test_clustered_lag_roots_in_3d_are_certified_complete_or_flagged(clustered_lags):
    """About each lag pole of rank r the winding count certifies r zeros. Beyn misses a root that
    lies within about 1e-9 of its pole (its residue in T^-1 is that small) on two of the four;
    contour_check then takes the verified state-space eigenvalues and is complete. The same T
    without its rational form (a bare nep problem declaring the same poles) is flagged there,
    never silently short."""
    from flutter.nep import MatrixFunctionProblem
    from flutter.nep import relative_residual

    P = clustered_lags
    s, ranks = P.poles()
    assert list(ranks) == [3, 4, 4, 4]
    bare = MatrixFunctionProblem(P.n, P.T, P.dT, s, ranks)
    sources = []
    for pole, rank in zip(s, ranks):
        circle = Circle(pole, 0.02 * abs(pole))
        cc = contour_check(P, circle)
        assert cc.resolved and cc.winding == 0 and cc.zeros_certified == rank
        assert cc.certified and cc.zeros.size == rank and np.all(circle.contains(cc.zeros))
        Tz = P.T(cc.zeros)
        v = np.array([np.linalg.svd(T)[2][-1].conj() for T in Tz])
        assert np.max(relative_residual(Tz, P.dT(cc.zeros), cc.zeros, v)) < 1e-8
        sources.append(cc.source)
        flagged = contour_check(bare, circle)
        assert flagged.zeros_certified == rank
        assert flagged.certified == (flagged.zeros.size == rank)     # short means not certified
        if cc.source == "state_space":
            assert not flagged.certified and flagged.zeros.size < rank
    assert "state_space" in sources and "beyn" in sources          # measured: 3 of 4 by Beyn at two poles
