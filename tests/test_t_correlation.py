"""The characteristic time of one planform and the shipped correlation T(A, tau) (aero.correlation;
docs/validation.md section 12), and the case key ``[aero] T = "correlation"``."""
import copy
import tomllib
from dataclasses import replace

import numpy as np
import pytest

from aero.correlation import (
    CORRELATION_MODES,
    FlapSample,
    PlanformT,
    TrainingSettings,
    correlation_data,
    correlation_T,
    fit_correlation,
    fit_flap_correction,
    load_correlation,
    load_flap_correction,
    monomials,
    planform_flap_T,
    planform_T,
)
from aero.grid import ControlSurface, Planform, make_grid
from aero.indicial import solve_indicial
from flutter.casefile import CaseError, parse_case
from tests.conftest import ROOT

COARSE = TrainingSettings(i_s=8, j_s=6)
CROPPED_DELTA = tomllib.loads((ROOT / "cases" / "cropped_delta.toml").read_text())
RECTANGLE = tomllib.loads((ROOT / "cases" / "rectangular_ar3.toml").read_text())
#: The cropped delta's flap (cases/cropped_delta.toml).
FLAP = ControlSurface("flap", 20 / 81, 52 / 81, 1.75)


def test_planform_T_is_the_indicial_modules_T_mean_and_phi_error():
    """One planform, coarse grid: T is aero.indicial's T_mean of the four Eq. 27 modes on the
    settings' grid and steps, and the phi error is recomputed here from the deficiency functions."""
    got = planform_T(2.0, 0.5, COARSE)
    grid = make_grid(Planform.from_aspect_ratio(2.0, 0.5), 8, 6)
    steps = COARSE.steps(grid)
    assert steps == int(np.ceil(5.0 * max(grid.planform.semispan, 1.0) / (2 * grid.dx)))
    for pressure in ("stark", "continuous"):
        ref = solve_indicial(grid, CORRELATION_MODES, n_steps=steps, exponent=3, pressure=pressure)
        p = got[pressure]
        assert p.T == ref.T_mean and p.steps == steps and p.n_pairs == int(ref.T_used.sum())
        phi = (1 + ref.fit_time / ref.T_mean) ** -3.0
        dev = np.concatenate([ref.normalized_deficiency[r, m, n] - phi for r, m, n in zip(*np.nonzero(ref.T_used))])
        assert p.phi_rms == pytest.approx(np.sqrt(np.mean(dev ** 2)), rel=1e-12)
        assert p.phi_max == pytest.approx(np.max(np.abs(dev)), rel=1e-12)
        assert 0 < p.phi_rms < 0.05       # the four modes' deficiencies are phi-like on this wing


@pytest.mark.parametrize("pressure", ["stark", "continuous"])
@pytest.mark.parametrize("A, taper, grid", [(1.6, 0.35, (24, 24, "trailing_edge")), (2.4, 0.17, (24, 24, "trailing_edge")),
                                            (1.6, 0.35, (16, 20, "trailing_edge")), (2.4, 0.17, (24, 20, "leading_edge")),
                                            (5.0, 0.8, (12, 14, "trailing_edge"))])
def test_shipped_correlation_reproduces_a_planform_computed_here(pressure, A, taper, grid):
    """Planforms and grids off the training points (1.6, 0.35; 5, 0.8 on 12 x 14) and the held-out
    cropped delta (2.4, 0.17), computed here on the grid given (0.01-0.06 s each): the correlation
    on that grid gives their T within its stated largest training residual."""
    corr = load_correlation(pressure)
    i_s, j_s, rule = grid
    T = planform_T(A, taper, TrainingSettings(i_s=i_s, j_s=j_s, rule=rule), pressures=(pressure,))[pressure].T
    assert corr.in_range(A, taper, i_s, j_s, rule)
    assert abs(corr.T(A, taper, i_s, j_s, rule) / T - 1) <= corr.residual["max_rel"]
    if (A, taper, grid) == (2.4, 0.17, (24, 24, "trailing_edge")):   # the data file's held-out record
        assert correlation_data()["held_out"][pressure]["cropped_delta"]["T_training_settings"] == pytest.approx(
            T, rel=1e-9)


def _near(A, tau, a, t):
    return abs(np.log(A / a)) < 0.1 and abs(tau - t) < 0.05


@pytest.mark.parametrize("pressure", ["stark", "continuous"])
def test_shipped_file_is_the_fit_of_its_samples(pressure):
    """Refitting the shipped samples (planform x grid) with the shipped form gives the shipped
    coefficients and residual (the file is what docs/scripts/t_correlation.py fitted), the
    residual is the one documented in docs/validation.md section 12, and the bundled wings'
    planforms are not among the samples."""
    data = correlation_data()
    corr = load_correlation(pressure)
    samples = [PlanformT(A, tau, A * (1 + tau) / 2, pressure, T, rms, mx, 16, 0, int(i), int(j),
                         "leading_edge" if le else "trailing_edge")
               for A, tau, i, j, le, T, rms, mx in data["samples"][pressure]]
    assert 2000 <= len(samples) <= 3000 and len({(s.aspect_ratio, s.taper) for s in samples}) == 183
    degree = max(t[0] + t[1] for t in corr.terms)
    grid_degree = max(t[0] + t[1] for t in corr.terms if t[2] or t[3])
    again = fit_correlation(samples, corr.target, degree, corr.variable, grid_degree=grid_degree)
    assert again.terms == corr.terms
    assert np.allclose(again.coefficients, corr.coefficients, rtol=1e-6, atol=1e-9)
    assert again.residual["max_rel"] == pytest.approx(corr.residual["max_rel"], rel=1e-6)
    assert corr.residual["rms_rel"] < 0.01 and corr.residual["max_rel"] < 0.035
    assert corr.grids["trailing_edge"]["i_s"] == [12, 24] and corr.grids["trailing_edge"]["j_s"] == [12, 24]
    for name, (a, t) in {"cropped_delta": (2.4, 0.17), "rectangular_ar3": (3.0, 1.0)}.items():
        assert data["held_out"][pressure][name]["aspect_ratio"] == a
        assert not any(_near(s.aspect_ratio, s.taper, a, t) for s in samples)
        assert not any(_near(r[0], r[1], a, t) for r in data["flap_samples"]["stark"])


def test_shipped_flap_correction_is_the_fit_of_its_samples():
    """The flap correction (Stark's scheme only) refitted from its shipped samples, with its
    residual: the six-mode T predicted through the wing correlation against the computed one."""
    data = correlation_data()
    fc, wing = load_flap_correction("stark"), load_correlation("stark")
    assert load_flap_correction("continuous") is None
    samples = [FlapSample.from_row(r, "stark") for r in data["flap_samples"]["stark"]]
    degree = max(sum(t[:2]) + sum(t[5:7]) for t in fc.terms)
    again = fit_flap_correction(samples, wing, degree, grid=True, chord=any(t[7] for t in fc.terms))
    assert again.terms == fc.terms and np.allclose(again.coefficients, fc.coefficients, rtol=1e-6, atol=1e-9)
    assert again.residual["max_rel"] == pytest.approx(fc.residual["max_rel"], rel=1e-6)
    assert fc.residual["rms_rel"] < 0.01 and fc.residual["max_rel"] < 0.04


def test_planform_flap_T_wing_part_is_the_four_mode_run():
    """The four-mode T of a flap sample (the wing pairs of the six-mode march) is the four-mode
    run's T_mean on the same grid; the six-mode one is the six-mode run's."""
    from aero.correlation import flap_modes
    from aero.grid import GridError

    s = TrainingSettings(i_s=10, j_s=8)
    got = planform_flap_T(3.0, 0.5, 0.2, 0.8, 1.4, s, pressures=("stark",))["stark"]
    grid = make_grid(Planform.from_aspect_ratio(3.0, 0.5), 10, 8, (ControlSurface("flap", 0.2, 0.8, 1.4),))
    steps = s.steps(grid)
    four = solve_indicial(grid, CORRELATION_MODES, n_steps=steps)
    six = solve_indicial(grid, (*CORRELATION_MODES, *flap_modes(1.4)), n_steps=steps)
    with pytest.raises(GridError, match="holds 2 elements chordwise in its thinnest strip, fewer than 3"):
        planform_flap_T(3.0, 0.5, 0.2, 0.8, 1.6, s)          # 0.4 L of flap chord: two elements of 0.2
    assert got.T_wing == pytest.approx(four.T_mean, rel=1e-10) and got.T == pytest.approx(six.T_mean, rel=1e-12)
    assert abs(got.T / got.T_wing - 1) > 1e-4                # the flap modes do move T_mean (by -0.02 % here)


@pytest.mark.parametrize("name, data", [("cropped_delta", CROPPED_DELTA), ("rectangular_ar3", RECTANGLE)])
def test_bundled_case_files_fitted_T_within_the_stated_residual(name, data):
    """The acceptance item of docs/validation.md section 12: the T a bundled case file fits (its
    own grid, steps and mode set, as ``flutter.app.pipeline.indicial`` computes it: 2.5995 L/U for
    the cropped delta's 24 x 20 leading-edge grid with two flap modes, 5.6074 L/U for the
    rectangle's 12 x 20) against ``T = "correlation"`` on the same file; both planforms were held
    out of the training. Within the residual stated for that mode set (the flap correction's for
    the cropped delta, the wing correlation's for the rectangle)."""
    from flutter.app import pipeline

    fitted = parse_case(data, f"{name}.toml")
    T_fit = pipeline.indicial(fitted).T_mean
    corr = parse_case({**data, "aero": {**data["aero"], "T": "correlation", "transfer": "phi"}}, f"{name}.toml")
    flap = name == "cropped_delta"
    stated = (load_flap_correction("stark") if flap else load_correlation("stark")).residual["max_rel"]
    assert abs(corr.aero.T / T_fit - 1) <= stated
    record = correlation_data()["held_out"]["stark"][name]
    assert record["T_case_file"] == pytest.approx(T_fit, rel=1e-9)
    assert record["T_correlation"] == pytest.approx(corr.aero.T, rel=1e-12)
    assert abs(corr.aero.T / T_fit - 1) < 0.005     # docs/validation.md §12: -0.18 % and -0.19 %, measured


def test_fit_correlation_recovers_an_exact_form():
    """Samples of an exact cubic in (ln A, tau) for log T: the fit returns its coefficients and
    zero training and held-out residuals."""
    rng = np.random.default_rng(3)
    A, tau = rng.uniform(1, 8, 60), rng.uniform(0, 1, 60)
    terms = monomials(3)
    coef = rng.normal(scale=0.2, size=len(terms))
    logT = sum(c * np.log(A) ** i * tau ** j for c, (i, j) in zip(coef, terms))
    samples = [PlanformT(a, t, a * (1 + t) / 2, "stark", float(np.exp(y)), 0.0, 0.0, 16, 10)
               for a, t, y in zip(A, tau, logT)]
    corr = fit_correlation(samples, "log T", 3, "ln A")
    assert np.allclose(corr.coefficients, coef, atol=1e-10)
    assert corr.residual["max_rel"] < 1e-10 and corr.residual["cv_max_rel"] < 1e-10
    assert corr.T(A[0], tau[0]) == pytest.approx(samples[0].T, rel=1e-12)
    with pytest.raises(ValueError, match="one pressure scheme"):
        fit_correlation([*samples[:20], replace(samples[20], pressure="continuous")])


def test_plot_draws_both_panels():
    corr = load_correlation("stark")
    fig, (ax_T, ax_r) = corr.plot([PlanformT(2.0, 0.5, 1.5, "stark", 3.0, 0.0, 0.0, 16, 10)],
                                  [("held", 2.4, 0.17, 2.55)])
    assert ax_T.get_ylabel().startswith("T / b") and len(ax_r.collections) == 1
    import matplotlib.pyplot as plt

    plt.close(fig)


# ------------------------------------------------------------------------ [aero] T = "correlation"

def _case(**aero):
    data = copy.deepcopy(CROPPED_DELTA)
    data["aero"].update(T="correlation", transfer="phi")
    data["aero"].update(aero)
    return {**data, "aero": {k: v for k, v in data["aero"].items() if v is not None}}


def test_case_key_correlation_gives_the_correlations_T():
    """T = "correlation" on the cropped delta: the wing correlation on the case's grid (24 x 20,
    leading-edge rule) times the flap correction of its two flap modes; without the flap modes
    (any pressure scheme) the wing correlation alone."""
    case = parse_case(_case(), "cd.toml")
    assert case.aero.T_source == "correlation"
    wing = load_correlation("stark").T(2.4, 0.17, 24, 20, "leading_edge")
    ratio = load_flap_correction("stark").ratio(2.4, 0.17, 20 / 81, 52 / 81, 1.75, 24, 20)
    assert case.aero.T == pytest.approx(wing * ratio, rel=1e-14)
    assert case.aero.T == pytest.approx(correlation_T("stark", 2.4, 0.17, 24, 20, "leading_edge", FLAP)[0], rel=1e-15)
    assert 2.5 < case.aero.T < 2.7                  # the case's own fit: 2.5995 (Stark: 2.55)
    for pressure in ("stark", "continuous"):
        four = parse_case(_without_mode("flap_plunge", "flap_rotation", pressure=pressure), "cd.toml")
        assert four.aero.T == pytest.approx(load_correlation(pressure).T(2.4, 0.17, 24, 20, "leading_edge"), rel=1e-15)
    given = parse_case(_case(T=2.6), "cd.toml")
    assert (given.aero.T, given.aero.T_source) == (2.6, "given")
    fit = parse_case(CROPPED_DELTA, "cd.toml")
    assert (fit.aero.T, fit.aero.T_source) == (None, "fit")


def _without_mode(*names, **aero):
    data = _case(**aero)
    data["modes"] = [m for m in data["modes"] if m["name"] not in names]
    data["flutter"]["modes"] = [m for m in data["flutter"]["modes"] if m not in names]
    data.pop("response", None)    # its input is the flap rotation
    return data


def _scaled_and_renamed():
    data = _case()
    data["modes"][0] = {"name": "heave", "terms": [[0, 0, 2.5]]}
    data["flutter"]["modes"][0] = "heave"
    return data


def _shifted_pitch():
    data = _case()
    data["modes"][2] = {"name": "pitch", "terms": [[1, 0, 1.0]], "x_shift": 0.8}
    return data


def test_modes_up_to_a_factor_and_any_name_are_the_correlations_mode_set():
    case = parse_case(_scaled_and_renamed(), "cd.toml")
    assert case.aero.T == pytest.approx(parse_case(_case(), "cd.toml").aero.T, rel=1e-15)


def _grid(**keys):
    data = _case()
    data["grid"].update(keys)
    return data


def _flap_rotation_about(x_shift):
    data = _case()
    data["modes"][5] = {**data["modes"][5], "x_shift": x_shift}
    return data


def _planform(**keys):
    data = _case()
    data["planform"].update(keys)
    return data


REFUSED = [
    (lambda: _case(T="fitted"), r"`aero\.T` must be a number > 0 or 'correlation', got 'fitted'"),
    (lambda: {**_case(), "aero": {"T": "correlation", "phi_exponent": 3}},
     r"`aero\.T` = 'correlation' .* needs `aero\.transfer` = 'phi' \(got 'phi_frequency'"),
    (lambda: _case(transfer="roger"), r"needs `aero\.transfer` = 'phi' \(got 'roger'"),
    (lambda: _case(phi_exponent=2), r"`aero\.T` = 'correlation' was built for `aero\.phi_exponent` = 3, got 2"),
    (lambda: _case(symmetry=-1), r"`aero\.T` = 'correlation' was built for `aero\.symmetry` = 1"),
    (lambda: _planform(aspect_ratio=10.0), r"`aero\.T` = 'correlation' holds for aspect ratio 1 \.\.\. 8 .* A = 10"),
    (lambda: _planform(aspect_ratio=0.8), r"holds for aspect ratio 1 \.\.\. 8 .* A = 0\.8"),
    (lambda: _without_mode("bending"), r"`aero\.T` = 'correlation' was built for the wing modes .* differ"),
    (_shifted_pitch, r"the case's wing modes \(plunge, bending, pitch, pitch_bending\) differ"),
    (lambda: _without_mode("flap_plunge"), (r"knows control-surface modes only as one trailing-edge flap's plunge "
                                            r".* the case's modes on flap \(flap_rotation\) differ")),
    (lambda: _flap_rotation_about(1.7), r"rotation \(h = x - x_h, `x_shift` = x_hinge\)"),
    (lambda: _case(pressure="continuous"), r"has no flap correction for `aero\.pressure` = 'continuous'"),
    (lambda: _grid(i_s=30, j_s=20, rule="trailing_edge"),
     r"was trained on the grids trailing_edge: i_s 12 \.\.\. 24, j_s 12 \.\.\. 24.* the case's grid is 30 x 20"),
]


@pytest.mark.parametrize("make, message", REFUSED)
def test_case_key_correlation_is_refused_in_one_line(make, message):
    with pytest.raises(CaseError, match=message) as info:
        parse_case(make(), "cd.toml")
    assert "\n" not in str(info.value) and str(info.value).startswith("cd.toml: ")


def test_case_key_correlation_follows_the_case_grid():
    """Another grid of the case gives the correlation's T on that grid (coarser: larger T, Stark's
    scheme being first order in dx)."""
    coarse = parse_case(_grid(i_s=20, j_s=16, rule="trailing_edge"), "cd.toml").aero.T
    assert coarse == pytest.approx(correlation_T("stark", 2.4, 0.17, 20, 16, "trailing_edge", FLAP)[0], rel=1e-15)
    assert coarse > parse_case(_case(), "cd.toml").aero.T
    with pytest.raises(CaseError, match=r"trained on flaps of at least 3 elements chordwise in every strip; `flap` "
                                        r"holds 2 in its thinnest strip on the case's grid"):
        parse_case(_grid(i_s=16, j_s=12, rule="trailing_edge"), "cd.toml")   # 0.25 L of flap, elements of 0.12


def test_correlation_is_refused_for_modes_from_the_structure_and_for_2d_models():
    goland = tomllib.loads((ROOT / "cases" / "goland.toml").read_text())
    goland["aero"].update(T="correlation", transfer="phi")
    with pytest.raises(CaseError, match=r"this case takes its modes from \[structure\]"):
        parse_case(goland, "goland.toml")
    section = tomllib.loads((ROOT / "cases" / "typical_section.toml").read_text())
    section["aero"]["T"] = "correlation"
    with pytest.raises(CaseError, match=r"`aero\.T` = 'correlation' is a correlation of the 3-D .* "
                                         r"'typical_section_phi'"):
        parse_case(section, "ts.toml")


def test_flutter_with_the_correlations_T_costs_a_hundredth_of_a_percent(cropped_delta_indicial):
    """The cropped delta's flutter point with the phi model of Stark's scheme (transfer = "phi"),
    T fitted (2.5995 L/U) against T = "correlation" (2.5949 L/U: its grid and flap modes), on the
    same indicial run. Regression pins from docs/scripts/t_correlation.py --flutter
    (docs/validation.md §12): 97.386 and 97.400 m/s."""
    from flutter.app import pipeline

    fitted = parse_case(_case(T=None), "cd.toml")
    corr = parse_case(_case(), "cd.toml")
    a, b = (pipeline.flutter(c, indicial_result=cropped_delta_indicial).first_flutter() for c in (fitted, corr))
    assert a.speed_m_s == pytest.approx(97.386, abs=2e-3) and b.speed_m_s == pytest.approx(97.400, abs=2e-3)
    assert abs(b.speed_m_s / a.speed_m_s - 1) < 0.0005 and abs(b.frequency_hz / a.frequency_hz - 1) < 0.0002


def test_T_source_of_the_2d_default():
    section = tomllib.loads((ROOT / "cases" / "typical_section.toml").read_text())
    section["aero"].pop("T", None)
    case = parse_case(section, "ts.toml")
    assert (case.aero.T, case.aero.T_source) == (4.0, "default")
