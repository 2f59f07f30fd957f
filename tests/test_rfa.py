"""Rational approximations of A(p) (aero/rational/, docs/rfa.md): contract, identities, acceptance.

Tiers: (b) every method of ``FITS`` through the TransferModel contract, conjugate symmetry, the
minimal realization against the unreduced sum, exactness where the fit is exact by
construction, pole ranks, variable projection on known exponentials; (a) literature: R. T.
Jones's Wagner approximation against Theodorsen's C(k); acceptance on the paper grid of the
cropped delta against the oscillating solver at held-out k; (d) error paths.
"""
from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aero import rational as rfa
from aero.registry import UnusedOptionWarning
from aero.transfer import AeroModel, check_transfer_model, typical_section_model

# off the imaginary axis, in both half planes, away from the lag poles (real, negative)
P_TEST = np.array([0.3 + 0.7j, -0.2 + 1.1j, 1.5 - 0.4j, -0.7 - 0.3j, 0.05 + 0.02j, 2.0 + 3.0j])


@pytest.fixture(scope="module")
def section():
    """Theodorsen's section, pitch axis at 30 % chord, flap at 80 % chord (exact C(k))."""
    return typical_section_model(0.6, 1.6, theory="theodorsen")


@pytest.fixture(scope="module")
def delta_source(cropped_delta_case):
    """The oscillating solver on the paper grid of the cropped delta (six modes of Eq. 27)."""
    case = cropped_delta_case
    return rfa.OscillatingSource(case.make_grid(), case.modes, case.aero.symmetry)


@pytest.fixture(scope="module")
def delta_data(delta_source):
    """A(ik) of the oscillating solver on k = 0 and a geometric grid of [0.01, 2] (one solve)."""
    k = np.concatenate([[0.0], np.geomspace(0.01, 2.0, 97)])
    return rfa.FrequencyData(k, delta_source.A(1j * k), delta_source.names, label="oscillating")


@pytest.fixture(scope="module")
def delta_fits(delta_source):
    """Each frequency-domain method with its default k grid (roger, minimum_state: 24 geometric
    values in [0.01, 2]; phi_frequency: 6 in [0.05, 2]) on the oscillating solver."""
    return {"roger": rfa.roger(delta_source, n_lags=4),
            "minimum_state": rfa.minimum_state(delta_source, n_lags=4),
            "phi_frequency": rfa.phi_frequency(delta_source)}


def held_out(data, model):
    """Per-entry error at the k of ``data`` in (0, 2] that the model was not fitted on."""
    k_fit = model.k if isinstance(model, rfa.RationalModel) else model.k_fit
    mask = (data.k > 0) & ~np.isin(data.k, k_fit)
    return rfa.entry_errors(model.A(1j * data.k[mask]), data.A[mask])


def all_fits(section, delta_fits, cropped_delta_indicial):
    yield "jones rt_jones 2-D", rfa.jones(section, coefficients="rt_jones")
    yield "jones wagner fit 2-D", rfa.jones(section, n_lags=3)
    yield "roger 2-D", rfa.roger(section, n_lags=3)
    yield "minimum_state 2-D", rfa.minimum_state(section, n_lags=3)
    yield "phi_frequency 2-D", rfa.phi_frequency(section, k=1)
    yield "jones indicial 3-D", rfa.jones(cropped_delta_indicial, n_lags=3)
    for name, model in delta_fits.items():
        yield f"{name} 3-D", model


@pytest.fixture(scope="module")
def fits(section, delta_fits, cropped_delta_indicial):
    return dict(all_fits(section, delta_fits, cropped_delta_indicial))


# ----------------------------------------------------------------------------------------------
# (b) contract and identities, every method


def test_every_registry_method_is_exercised(fits):
    methods = {name.split()[0] for name in fits}
    assert methods == set(rfa.FITS)


def test_transfer_model_contract(fits):
    for name, model in fits.items():
        rep = check_transfer_model(model, P_TEST)
        assert rep["shape_ok"], name
        assert rep["conjugate_error"] < 1e-13, name          # A(conj p) = conj A(p)
        assert rep["derivative_error"] < 1e-6, name          # analytic dA/dp vs central differences
        assert model.A(0.3j).shape == (model.n, model.n)
        assert len(model.names) == model.n


def test_static_value_is_matched(fits, section, delta_data):
    """Every method here keeps A(0) = K1(inf) (Jones by construction, the others by match_static)."""
    for name, model in fits.items():
        ref = section.K1_inf if "2-D" in name else None
        if ref is None:
            ref = delta_data.A_static if "indicial" not in name else model.A0
        np.testing.assert_allclose(model.A(0.0).real, ref, rtol=0, atol=1e-12 * np.abs(ref).max(), err_msg=name)


def test_rational_models_have_real_negative_poles_and_minimal_ranks(fits):
    for name, model in fits.items():
        if not isinstance(model, rfa.RationalModel):
            assert not hasattr(model, "poles")              # phi_frequency: Stark's phi, no lag poles
            continue
        poles = model.poles
        assert np.isrealobj(poles) and np.all(poles < 0), name
        assert sum(model.pole_ranks) == model.n_lag, name     # minimal: one state per rank
        assert model.R.shape == (model.n_lag, model.n_lag)
        np.testing.assert_allclose(np.sort(poles), np.sort(-model.lags), rtol=1e-14)


def test_minimal_form_reproduces_the_unreduced_sum(fits):
    # the rank rule drops singular values below RANK_TOL (1e-10) of the largest: A(p) to that level
    p = np.concatenate([P_TEST, 1j * np.linspace(0.0, 2.0, 9)])
    for name, model in fits.items():
        if isinstance(model, rfa.RationalModel):
            A, B = model.A(p), model.unreduced_A(p)
            assert np.abs(A - B).max() <= 1e-9 * np.abs(B).max(), name


def _random_lag_sum(rng, n, ranks, repeat, complex_pair):
    """D, R, E of lag terms with residues of the given ranks, the first lag repeated ``repeat``
    times (split residues), optionally a complex pole pair (a real 2 x 2 block, complex residue of
    rank 1), all in a random basis (R not diagonal)."""
    from scipy.linalg import block_diag

    lags = np.cumsum(rng.uniform(0.05, 1.0, len(ranks)))
    Ds, Rs, Es = [], [], []
    for j, (b, r) in enumerate(zip(lags, ranks)):
        for _ in range(repeat if j == 0 else 1):
            Ds.append(rng.standard_normal((n, r)))
            Es.append(rng.standard_normal((r, n)))
            Rs.append(-b * np.eye(r))
    if complex_pair:
        a, w = -rng.uniform(0.1, 1.0), rng.uniform(0.2, 2.0)
        Ds.append(rng.standard_normal((n, 2)))
        Es.append(rng.standard_normal((2, n)))
        Rs.append(np.array([[a, -w], [w, a]]))
    R = block_diag(*Rs)
    T = rng.standard_normal(R.shape) + 3 * np.eye(R.shape[0])
    return np.hstack(Ds) @ T, np.linalg.solve(T, R @ T), np.linalg.solve(T, np.vstack(Es))


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 4), ranks=st.lists(st.integers(0, 4), min_size=1, max_size=3),
       repeat=st.integers(1, 3), complex_pair=st.booleans())
def test_minimal_realization_of_random_lag_sums(seed, n, ranks, repeat, complex_pair):
    """Repeated poles, low-rank residues, complex pairs, a non-diagonal R: the minimal realization
    has sum(pole_ranks) states, the same A(p), and subset-then-minimize = minimize-then-subset."""
    rng = np.random.default_rng(seed)
    ranks = [min(r, n) for r in ranks]
    D, R, E = _random_lag_sum(rng, n, ranks, repeat, complex_pair)
    model = rfa.RationalModel(method="hand", names=None, A0=np.eye(n), A1=np.eye(n), A2=np.eye(n), D=D, R=R, E=E)
    expect = min(n, repeat * ranks[0]) + sum(ranks[1:]) + (2 if complex_pair else 0)  # pair: rank 1 each
    assert model.n_lag == sum(model.pole_ranks) == expect == model.R.shape[0]
    p = P_TEST
    m = R.shape[0]
    direct = np.eye(n) * (1 + p + p * p)[:, None, None] + np.array(
        [D @ np.linalg.solve(pk * np.eye(m) - R, E) * pk for pk in p]).reshape(p.size, n, n)
    assert np.abs(model.A(p) - direct).max() <= 1e-8 * max(1.0, np.abs(direct).max())
    keep = model.names[::2]
    idx = [model.index(k) for k in keep]
    sub = model.subset(keep)
    k = len(idx)
    raw = rfa.RationalModel(method="hand", names=keep, A0=np.eye(k), A1=np.eye(k), A2=np.eye(k),
                            D=D[idx], R=R, E=E[:, idx])
    assert sub.n_lag == raw.n_lag == sum(sub.pole_ranks) and sub.pole_ranks == raw.pole_ranks
    np.testing.assert_allclose(sub.A(p), raw.A(p), rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(sub.A(p), model.A(p)[:, idx][:, :, idx], rtol=1e-8, atol=1e-10)


def test_defective_R_is_rejected():
    """A Jordan block has no residue-rank realization: RFAError, never a silent 'minimal' model."""
    n = 2
    with pytest.raises(rfa.RFAError, match="defective"):
        rfa.RationalModel(method="hand", names=None, A0=np.eye(n), A1=np.eye(n), A2=np.eye(n),
                          D=np.ones((n, 2)), R=[[-0.5, 1.0], [0.0, -0.5]], E=np.ones((2, n)))
    with pytest.raises(rfa.RFAError, match="defective"):
        rfa.minimal_realization(np.ones((n, 2)), [[-0.5, 1.0], [0.0, -0.5]], np.ones((2, n)))


def test_fit_takes_one_option_set_for_every_method(section):
    """The option set a case section would pass (statespace/rfa command) drives every method, each
    given only its own options."""
    options = dict(n_lags=2, lags=None, k_min=0.01, k_max=2.0, n_k=12, coefficients=None, match_static=True,
                   apparent_mass=False, T=None, k=1)
    for method in rfa.FITS:
        model = rfa.fit(method, section, **rfa.FITS.only_own(method, options))
        assert model.fit_error.max() < 0.03, method
        assert np.abs(model.A(0.0) - section.K1_inf).max() < 1e-12


def test_two_dimensional_lag_terms_have_rank_one(section):
    """The 2-D circulatory part is R Q(p)^T: every Jones residue has rank 1, as many states as poles."""
    for coefficients in rfa.JONES_COEFFICIENTS:
        model = rfa.jones(section, coefficients=coefficients)
        assert model.pole_ranks == (1, 1) and model.n_lag == 2
    no_flap = rfa.jones(typical_section_model(1.0, theory="theodorsen"), coefficients="rt_jones")
    assert no_flap.pole_ranks == (1, 1)
    np.testing.assert_allclose(no_flap.poles, [-0.0455, -0.3], rtol=1e-14)


def test_residues_are_the_limits_at_the_poles(fits):
    model = fits["roger 3-D"]
    for pole, res in zip(model.poles, model.residues()):
        eps = 1e-5 * abs(pole)
        limit = 2.0 * (eps / 2) * model.A(pole + eps / 2) - eps * model.A(pole + eps)   # Richardson
        assert np.abs(limit - res).max() < 1e-6 * np.abs(res).max()
        assert np.linalg.matrix_rank(res, tol=1e-9 * np.abs(res).max()) == model.pole_ranks[list(model.poles).index(pole)]


def test_jones_is_eq30_with_the_exponential_deficiency(section):
    """A_J(p) = K1 + (K2 + D1) p + D2 p^2 - (C1 + p C2) sum a_l p/(p + 1/t_l)  (docs/rfa.md Eq. 3)."""
    model = rfa.jones(section, coefficients="wp_jones")
    a, t = (np.array(v) for v in rfa.JONES_COEFFICIENTS["wp_jones"])
    p = P_TEST[:, None, None]
    phi = sum(al * p / (p + 1.0 / tl) for al, tl in zip(a, t))
    m = section.matrices()
    direct = m["K1_inf"] + (m["K2_inf"] + m["D1"]) * p + m["D2"] * p**2 - (m["C1_0"] + p * m["C2_0"]) * phi
    np.testing.assert_allclose(model.A(P_TEST), direct, rtol=1e-13, atol=1e-13 * np.abs(direct).max())


def test_roger_interpolates_when_unknowns_equal_equations(section):
    """match_static, free A1, A2 and two lags: 4 real unknowns per entry from 2 complex values."""
    model = rfa.roger(section, lags=[0.15, 0.9], k_fit=[0.3, 1.2])
    assert model.fit_error.max() < 1e-12
    assert not model.options["lags_optimized"]


def test_phi_frequency_interpolates_with_two_values_of_k(section):
    model = rfa.phi_frequency(section, k=1, T=4.0, k_fit=[0.2, 1.0])
    assert model.fit_error.max() < 1e-12


def test_fits_recover_a_model_of_their_own_form(fits, cropped_delta_indicial):
    """Exact data of the fitted form is recovered: a Roger model by roger with its lags; the phi
    model of Eq. 34 (T and all constants) by phi_frequency with T searched."""
    target = fits["roger 3-D"]
    again = rfa.roger(target, lags=target.lags, k_fit=target.k)
    for name in ("A0", "A1", "A2"):
        np.testing.assert_allclose(getattr(again, name), getattr(target, name), atol=1e-8 * np.abs(target.A2).max())
    np.testing.assert_allclose(again.lag_matrices, target.lag_matrices, atol=1e-8 * np.abs(target.lag_matrices).max())
    phi = AeroModel.from_indicial(cropped_delta_indicial)
    rec = rfa.phi_frequency(phi, k=3, n_k=8)
    assert rec.T == pytest.approx(phi.T, rel=1e-6)
    np.testing.assert_allclose(rec.C2_0, phi.C2_0, atol=1e-5 * np.abs(phi.C2_0).max())
    np.testing.assert_allclose(rec.K2_inf, phi.K2_inf + phi.D1, atol=1e-5 * np.abs(phi.K2_inf).max())


def test_apparent_mass_option_keeps_the_source_matrix(section):
    model = rfa.roger(section, n_lags=2, apparent_mass=True)
    np.testing.assert_array_equal(model.A2, section.D2)
    given = rfa.phi_frequency(section, k=1, apparent_mass=2.0 * section.D2)
    np.testing.assert_array_equal(given.D2, 2.0 * section.D2)


def test_oscillating_apparent_mass_is_the_p2_coefficient(delta_source):
    """A(p) of the oscillating solver for large real p: the quadratic (the wake has vanished)."""
    D2 = delta_source.apparent_mass()
    P = 50.0 / delta_source.grid.dx
    A = delta_source.A(np.array([P]))[0].real
    rest = A - D2 * P**2
    assert np.abs(rest).max() < 1e-3 * np.abs(D2 * P**2).max()


def test_oscillating_source_is_the_oscillating_solver(delta_source):
    """The source (operator set up once, values remembered by p) gives oscillating_transfer's A
    (to round-off: the batches differ), repeated p included; its dA passes the contract check."""
    from aero.oscillating import oscillating_transfer

    p = np.array([0.4j, 1.3j, 0.4j, 0.2 + 0.9j])
    direct = oscillating_transfer(delta_source.grid, delta_source.modes, p).A
    first = delta_source.A(p)
    np.testing.assert_allclose(first, direct, rtol=0, atol=1e-13 * np.abs(direct).max())
    np.testing.assert_array_equal(delta_source.A(p[::-1]), first[::-1])      # remembered values
    rep = check_transfer_model(delta_source, np.array([0.3 + 0.7j, 1.0 + 0.2j]))
    assert rep["shape_ok"] and rep["conjugate_error"] < 1e-13 and rep["derivative_error"] < 1e-6


def test_subset_matches_rows_and_columns(fits):
    model = fits["roger 3-D"]
    keep = ("plunge", "pitch", "flap_rotation")
    sub = model.subset(keep)
    idx = [model.index(s) for s in keep]
    np.testing.assert_allclose(sub.A(P_TEST), model.A(P_TEST)[:, idx][:, :, idx], rtol=1e-12, atol=1e-14)
    assert sub.names == keep and sum(sub.pole_ranks) == sub.n_lag <= 3 * model.lags.size
    phi = fits["phi_frequency 3-D"]
    psub = phi.subset(keep)
    np.testing.assert_allclose(psub.A(P_TEST), phi.A(P_TEST)[:, idx][:, :, idx], rtol=1e-12, atol=1e-14)
    np.testing.assert_array_equal(psub.fit_error, phi.fit_error[np.ix_(idx, idx)])


def test_variable_projection_recovers_known_exponentials():
    t = np.linspace(0.0, 40.0, 401)
    y = 0.25 * np.exp(-t / 12.0) + 0.6 * np.exp(-t / 2.5) + 0.15 * np.exp(-t / 0.4)
    res = rfa.fit_exponentials(np.tile(t, 1), np.stack([y, y]), 3)
    np.testing.assert_allclose(res["t"], [0.4, 2.5, 12.0], rtol=1e-7)
    np.testing.assert_allclose(res["a"], [0.15, 0.6, 0.25], rtol=1e-7)
    assert res["max"] < 1e-10


def test_wagner_fit_coefficients_are_the_documented_ones():
    """JONES_COEFFICIENTS["fit"]: two terms fitted to 2 (1 - Phi_Wagner) on t = 0 ... 100 semichords."""
    res = rfa.wagner_fit_coefficients()
    a, t = rfa.JONES_COEFFICIENTS["fit"]
    np.testing.assert_allclose(res["a"], a, rtol=1e-6)
    np.testing.assert_allclose(res["t"], t, rtol=1e-6)
    assert sum(a) == pytest.approx(1.0, abs=1e-12)


def test_jones_fits_the_indicial_deficiency_with_sum_one(cropped_delta_indicial):
    """One exponential set shared by all pairs of the paper run; phi(0) = 1 is kept."""
    model = rfa.jones(cropped_delta_indicial, n_lags=3)
    a = np.array(model.options["amplitudes"])
    assert a.sum() == pytest.approx(1.0, abs=1e-12)
    assert model.options["data"] == "indicial"
    # a regression measure, not a literature value: the shared 3-term set follows the mean of
    # the normalized deficiencies within 2 % (measured 0.72 % rms)
    assert model.options["time_rms"] < 0.02
    analytic = rfa.jones(AeroModel.from_indicial(cropped_delta_indicial), n_lags=4)
    assert analytic.options["data"] == "analytic" and analytic.options["time_max"] < 0.01


# ----------------------------------------------------------------------------------------------
# (a) literature and acceptance


def test_rt_jones_against_theodorsen():
    """In 2-D the Jones model differs from Theodorsen's by R Q(p)^T (C_J - C): the lift due to
    plunge gives C_J(k) - C(k) = dA_11/(2 pi ik), which must be R. T. Jones's own approximation
    (aero.theodorsen.jones_theodorsen) minus the exact C(k). Its largest deviation on k in
    [0.001, 10] is a regression value measured here (0.01453 at k = 0.41; 2.3 % of |C|)."""
    th = typical_section_model(1.0, theory="theodorsen")
    model = rfa.jones(th, coefficients="rt_jones")
    k = np.geomspace(1e-3, 10.0, 400)
    dC = (model.A(1j * k) - th.A(1j * k))[:, 0, 0] / (2j * np.pi * k)
    from aero.theodorsen import jones_theodorsen, theodorsen
    np.testing.assert_allclose(dC, jones_theodorsen(1j * k) - theodorsen(k), atol=1e-12)
    assert np.abs(dC).max() == pytest.approx(0.01453, abs=5e-5)


def test_rt_jones_flutter_of_the_typical_section():
    """The bundled typical section with exact Theodorsen against R. T. Jones's coefficients, both
    through the nonlinear flutter solver (the rational model is a TransferModel like any other):
    within 1 % (measured 218.3915 against 217.0362 m/s, -0.62 %; benchmarks/rfa.py --section)."""
    import dataclasses
    from pathlib import Path

    from flutter.app import pipeline
    from flutter.casefile import load_case

    case = load_case(Path(__file__).resolve().parents[1] / "cases" / "typical_section.toml")
    case = dataclasses.replace(case, aero=dataclasses.replace(case.aero, model="typical_section_theodorsen", T=None))
    exact = pipeline.aero_model(case)
    ref = pipeline.flutter(case, aero=exact).first_flutter(1.225)
    res = pipeline.flutter(case, aero=rfa.jones(exact, coefficients="rt_jones"))
    assert res.counts_ok and res.max_residual < 1e-10
    pt = res.first_flutter(1.225)
    assert pt.branch == ref.branch and abs(pt.speed_m_s / ref.speed_m_s - 1) < 0.01


def test_acceptance_roger_four_lags(delta_data, delta_fits):
    """Cropped delta, paper grid, oscillating solver: roger with 4 lags <= 0.5 % per entry at
    held-out k in [0.01, 2] (measured 0.018 %)."""
    assert held_out(delta_data, delta_fits["roger"]).max() <= 0.005


def test_acceptance_minimum_state_four_states(delta_data, delta_fits):
    """minimum_state with 4 lag states in all <= 1 % (measured 0.062 %)."""
    model = delta_fits["minimum_state"]
    assert model.n_lag == 4
    assert held_out(delta_data, model).max() <= 0.01


def test_acceptance_phi_frequency_from_six_k(delta_data, delta_fits):
    """phi_frequency from 6 values of k (its default) <= 1 % (measured 0.16 %, T = 2.073 root semichords)."""
    model = delta_fits["phi_frequency"]
    assert model.k_fit.size == 6
    assert held_out(delta_data, model).max() <= 0.01


def test_phi_frequency_three_values_of_k_suffice(delta_data):
    """The fewest values with A(0) matched: 3 (4 real constants per entry) -- still < 1 % (measured 0.53 %,
    with T = 2.559 root semichords: Stark's 2.55 from the indicial run)."""
    model = rfa.phi_frequency(delta_data, k_fit=delta_data.k[[1, 49, 97]])
    assert model.k_fit.tolist() == [0.01, pytest.approx(np.sqrt(0.02)), 2.0]
    assert held_out(delta_data, model).max() <= 0.01


def _goland(**aero):
    """The bundled Goland case with `[aero]` keys replaced and optionally another grid."""
    import dataclasses
    from pathlib import Path

    from flutter.casefile import load_case

    case = load_case(Path(__file__).resolve().parents[1] / "cases" / "goland.toml")
    grid = aero.pop("grid", None)
    if grid is not None:
        case = dataclasses.replace(case, grid=dataclasses.replace(case.grid, i_s=grid[0], j_s=grid[1]))
    return dataclasses.replace(case, aero=dataclasses.replace(case.aero, **aero)) if aero else case


def _first_flutter(case):
    from flutter.app import pipeline

    res = pipeline.flutter(case)
    return {rho: res.first_flutter(rho) for rho in res.densities_kg_m3}


def test_default_transfer_is_grid_converged_on_goland():
    """Acceptance: with the default A(p) (`aero.transfer` = "phi_frequency") Goland's flutter speed
    and frequency at both densities change by less than 0.3 % between the bundled 10 x 24 grid and
    20 x 48 (measured: speed -0.015 % / -0.001 %, frequency -0.088 % / -0.096 % at rho = 1.02 /
    1.225; Stark's phi model moved +1.2 % in speed, docs/validation.md)."""
    assert _goland().aero.transfer == "phi_frequency"
    coarse, fine = _first_flutter(_goland()), _first_flutter(_goland(grid=(20, 48)))
    for rho in (1.02, 1.225):
        assert abs(fine[rho].speed_m_s / coarse[rho].speed_m_s - 1) < 0.003
        assert abs(fine[rho].frequency_hz / coarse[rho].frequency_hz - 1) < 0.003


@pytest.mark.parametrize("name, rho, k_range, U_ref", [
    # k-method points on conforming grids (this code, when the oscillating solver moved to them; on
    # Stark's grids they were 171.147 and 97.852 m/s): Goland's bundled 10 x 24, the cropped delta on
    # 20 x 16, the coarsest companion of its bundled 40 x 32 (95.196 m/s there), to keep the test short
    ("goland", 1.02, (0.25, 0.6), 171.253),
    ("cropped_delta", 1.225, (0.6, 1.2), 95.852),
])
def test_fits_give_the_k_method_flutter_point(name, rho, k_range, U_ref):
    """Acceptance: roger (4 lags), minimum_state (4 states) and phi_frequency (6 k), each through the
    nonlinear solver, give the flutter speed and frequency of the k-method on the oscillating
    solver's A(ik) within 0.3 % (measured in speed: Goland +0.02, -0.11, +0.02 %; cropped delta
    on 20 x 16 +0.006, -0.013, +0.029 %; docs/validation.md section 8). The k-method runs on a k range around
    the flutter point and finds the point of its full grid (U_ref, benchmarks/rfa.py --flutter)."""
    import dataclasses
    from pathlib import Path

    from flutter.app import pipeline
    from flutter.casefile import load_case
    from flutter.sweep.classical import k_method
    from flutter.options import FlutterOptions

    case = load_case(Path(__file__).resolve().parents[1] / "cases" / f"{name}.toml")
    if name == "cropped_delta":
        from flutter.app.grid_error import with_counts

        case = with_counts(case, (20, 16))
    src = pipeline.oscillating_source(case)
    options = dataclasses.replace(case.sections.get("flutter") or FlutterOptions(), k_min=k_range[0],
                                  k_max=k_range[1], n_k=30)
    ref = k_method(pipeline.flutter_problem(case, aero=src), case.sections["flight"].speeds_m_s, (rho,),
                   options).first_flutter(rho)
    assert ref.speed_m_s == pytest.approx(U_ref, abs=0.01)
    for method in ("roger", "minimum_state", "phi_frequency"):
        model = rfa.fit(method, src, **rfa.FITS.only_own(method, dict(n_lags=4, k=3)))
        pt = pipeline.flutter(case, aero=model).first_flutter(rho)
        assert pt.branch == ref.branch
        assert abs(pt.speed_m_s / ref.speed_m_s - 1) < 0.003, method
        assert abs(pt.frequency_hz / ref.frequency_hz - 1) < 0.003, method


def test_transfer_phi_keeps_stark_phi_model():
    """`aero.transfer` = "phi" is the former default (regression pin of Goland at rho = 1.02 with
    Stark's phi model, tests/test_flutter_cases.py before the switch: 171.6013495163 m/s)."""
    from flutter.app import pipeline

    case = _goland(transfer="phi")
    assert type(pipeline.aero_model(case)) is AeroModel
    assert _first_flutter(case)[1.02].speed_m_s == pytest.approx(171.6013495163, rel=1e-8)


# ----------------------------------------------------------------------------------------------
# (d) error paths


def test_fit_dispatch_and_its_errors(section):
    with pytest.raises(rfa.RFAError, match="`method` must be one of jones, roger, minimum_state, phi_frequency"):
        rfa.fit("pade", section)
    with pytest.raises(rfa.RFAError, match="unknown fit option"):
        rfa.fit("roger", section, n_lag=3)
    # options another method takes are dropped with a warning (as solve_ivp); FITS.only_own passes
    # each method of one option set only its own
    with pytest.warns(UnusedOptionWarning, match="'n_lags', 'coefficients'"):
        model = rfa.fit("phi_frequency", section, n_lags=4, k=1, coefficients=None)
    assert isinstance(model, AeroModel)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rfa.fit("phi_frequency", section, **rfa.FITS.only_own("phi_frequency", dict(n_lags=4, k=1)))
    assert rfa.fit("jones", section, coefficients="rt_jones", n_k=10).k.size == 10


@pytest.mark.parametrize("kwargs, match", [
    (dict(lags=[0.2, -0.1]), "`lags` must be positive"),
    (dict(lags=[]), "`lags` must be positive"),
    (dict(n_lags=0), "`n_lags` must be an integer >= 1"),
    (dict(k_min=2.0, k_max=1.0), "`k_min` must be < `k_max`"),
    (dict(k_min=-0.1), "`k_min` must be a finite number >= 0"),
    (dict(n_k=1), "`n_k` must be an integer >= 2"),
])
def test_frequency_fit_bad_inputs(section, kwargs, match):
    for method in ("roger", "minimum_state"):
        with pytest.raises(rfa.RFAError, match=match):
            rfa.fit(method, section, **kwargs)


def test_jones_bad_inputs(section, cropped_delta_indicial):
    with pytest.raises(rfa.RFAError, match="`coefficients` .* 2-D only"):
        rfa.jones(cropped_delta_indicial, coefficients="rt_jones")
    with pytest.raises(rfa.RFAError, match="`coefficients` must be one of rt_jones, wp_jones, fit"):
        rfa.jones(section, coefficients="garrick")
    with pytest.raises(rfa.RFAError, match="amplitudes summing to 1"):
        rfa.jones(section, coefficients=([0.5, 0.4], [3.0, 20.0]))
    with pytest.raises(rfa.RFAError, match="`data` must be one of"):
        rfa.jones(section, data="table")
    with pytest.raises(rfa.RFAError, match="needs an IndicialResult"):
        rfa.jones(section, data="indicial")
    with pytest.raises(rfa.RFAError, match="the source must be"):
        rfa.jones(rfa.FrequencyData([0.0, 1.0], np.ones((2, 1, 1))), coefficients="rt_jones")


def test_phi_frequency_bad_inputs(section):
    with pytest.raises(rfa.RFAError, match="`n_k` = 2 is too few"):
        rfa.phi_frequency(section, k=1, n_k=2, match_static=False)
    with pytest.raises(rfa.RFAError, match="`T` must be a finite number > 0"):
        rfa.phi_frequency(section, k=1, T=-1.0)


def test_model_and_data_bad_inputs(section):
    n = 2
    with pytest.raises(rfa.RFAError, match="Re < 0"):
        rfa.RationalModel(method="roger", names=("a", "b"), A0=np.eye(n), A1=np.eye(n), A2=np.eye(n),
                          D=np.ones((n, 1)), R=[[0.1]], E=np.ones((1, n)), lags=[-0.1], lag_matrices=np.ones((1, n, n)))
    with pytest.raises(rfa.RFAError, match="`lag_matrices` must hold one"):
        rfa.RationalModel(method="roger", names=("a", "b"), A0=np.eye(n), A1=np.eye(n), A2=np.eye(n),
                          D=np.ones((n, 1)), R=[[-0.1]], E=np.ones((1, n)), lags=[0.1, 0.2],
                          lag_matrices=np.ones((1, n, n)))
    with pytest.raises(rfa.RFAError, match="`k` must be finite, >= 0 and increasing"):
        rfa.FrequencyData([1.0, 0.5], np.ones((2, 1, 1)))
    with pytest.raises(rfa.RFAError, match="match_static` needs A\\(0\\)"):
        rfa.roger(rfa.FrequencyData([0.5, 1.0, 1.5], np.ones((3, 1, 1))), lags=[1.0])
    with pytest.raises(rfa.RFAError, match="unknown mode name"):
        rfa.roger(section, n_lags=2).subset(["plunge", "twist"])


def test_phi_frequency_counts_a_searched_T_among_the_unknowns(section):
    """Two values of k give 4 real equations per entry for A1, A2, B0, B1: every T interpolates them
    exactly, so a searched T needs a third value (docs/rfa.md section 5); with T given two suffice."""
    with pytest.raises(rfa.RFAError, match=r"`n_k` = 2 is too few: 4 real constants per entry and the "
                                           r"searched T need at least 3 values of k \(or give T\)"):
        rfa.phi_frequency(section, k=1, n_k=2)
    given = rfa.phi_frequency(section, k=1, T=4.0, n_k=2)
    assert np.max(given.fit_error) < 1e-10          # interpolates its two k: the fit is exact there
    searched = rfa.phi_frequency(section, k=1, n_k=3)
    k = rfa.held_out_k(rfa.k_grid(0.05, 2.0, 49))
    err = np.max(rfa.entry_errors(searched.A(1j * k), section.A(1j * k)))
    assert err < 0.02, err                          # 3 values determine T (measured 0.51 %, T = 8.28 L/U)


def test_a_lag_at_its_optimizer_bound_is_recorded_and_said():
    """Data with a lag at 30 U/L, above the admitted 10 k_max = 20: the optimized second lag ends on
    the bound, the fit records it and the rfa summary says it (Goland's fourth lag does the same)."""
    from flutter.app.console import bound_warnings

    k = np.linspace(0.01, 2.0, 40)
    p = 1j * k
    A = (1.0 + 0.5 * p + 0.1 * p**2 + 0.3 * p / (p + 0.4) + 2.0 * p / (p + 30.0))[:, None, None]
    model = rfa.roger(rfa.FrequencyData(k, A), n_lags=2, match_static=False)
    assert model.options["lags_at_bound"] == [1]
    assert model.options["lags"][0] == pytest.approx(0.4, rel=1e-3)
    (line,) = bound_warnings(model.options)
    assert line.startswith("1 optimized lag(s) at the search bound (19.9") and "10 x k_max" in line
    inside = rfa.roger(rfa.FrequencyData(k, A - (2.0 * p / (p + 30.0))[:, None, None]), n_lags=1, match_static=False)
    assert inside.options["lags_at_bound"] == [] and bound_warnings(inside.options) == []
