"""The characteristic time of one planform and the shipped correlation T(A, tau) (aero.correlation;
docs/validation.md section 12), and the case key ``[aero] T = "correlation"``."""
import copy
import tomllib
from dataclasses import replace

import numpy as np
import pytest

from aero.correlation import (
    CORRELATION_MODES,
    PlanformT,
    TrainingSettings,
    correlation_data,
    fit_correlation,
    load_correlation,
    monomials,
    planform_T,
)
from aero.grid import Planform, make_grid
from aero.indicial import solve_indicial
from flutter.casefile import CaseError, parse_case
from tests.conftest import ROOT

COARSE = TrainingSettings(i_s=8, j_s=6)
CROPPED_DELTA = tomllib.loads((ROOT / "cases" / "cropped_delta.toml").read_text())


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
@pytest.mark.parametrize("A, taper", [(1.6, 0.35), (2.4, 0.17)])
def test_shipped_correlation_reproduces_a_planform_computed_here(pressure, A, taper):
    """A planform off the training points (1.6, 0.35) and the held-out cropped delta (2.4, 0.17),
    computed on the training settings (24 x 24, 0.03 s each): the correlation gives their T within
    its stated largest training residual."""
    corr = load_correlation(pressure)
    T = planform_T(A, taper, TrainingSettings(), pressures=(pressure,))[pressure].T
    assert corr.in_range(A, taper)
    assert abs(corr.T(A, taper) / T - 1) <= corr.residual["max_rel"]
    if (A, taper) == (2.4, 0.17):   # the data file's held-out record is this computation
        assert correlation_data()["held_out"][pressure]["cropped_delta"]["T_training_settings"] == pytest.approx(
            T, rel=1e-9)


@pytest.mark.parametrize("pressure", ["stark", "continuous"])
def test_shipped_file_is_the_fit_of_its_samples(pressure):
    """Refitting the shipped samples with the shipped form gives the shipped coefficients and
    residual (the file is what docs/scripts/t_correlation.py fitted), and the residual is the one
    documented in docs/validation.md section 12 (RMS below 1 %, largest below 3 %)."""
    data = correlation_data()
    corr = load_correlation(pressure)
    samples = [PlanformT(A, tau, A * (1 + tau) / 2, pressure, T, rms, mx, 16, 0)
               for A, tau, T, rms, mx in data["samples"][pressure]]
    assert 100 <= len(samples) <= 300
    degree = max(i + j for i, j in corr.terms)
    again = fit_correlation(samples, corr.target, degree, corr.variable)
    assert np.allclose(again.coefficients, corr.coefficients, rtol=1e-6, atol=1e-9)
    assert again.residual["rms_rel"] == pytest.approx(corr.residual["rms_rel"], rel=1e-4)
    assert corr.residual["rms_rel"] < 0.01 and corr.residual["max_rel"] < 0.03
    assert len(corr.terms) <= 10                  # low order: at most cubic
    held = data["held_out"][pressure]
    for name in ("cropped_delta", "rectangular_ar3"):  # not in the training set, reproduced within the residual
        A, tau = held[name]["aspect_ratio"], held[name]["taper"]
        assert all(abs(np.log(a / A)) >= 0.1 or abs(t - tau) >= 0.05 for a, t, *_ in data["samples"][pressure])
        assert abs(held[name]["rel_error"]) <= corr.residual["max_rel"]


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


@pytest.mark.parametrize("pressure", ["stark", "continuous"])
def test_case_key_correlation_gives_the_correlations_T(pressure):
    case = parse_case(_case(pressure=pressure), "cd.toml")
    assert case.aero.T_source == "correlation"
    assert case.aero.T == pytest.approx(load_correlation(pressure).T(2.4, 0.17), rel=1e-15)
    assert 2.3 < case.aero.T < 2.7                  # Stark's 2.55 for this wing, within the grid's spread
    given = parse_case(_case(T=2.6), "cd.toml")
    assert (given.aero.T, given.aero.T_source) == (2.6, "given")
    fit = parse_case(CROPPED_DELTA, "cd.toml")
    assert (fit.aero.T, fit.aero.T_source) == (None, "fit")


def _without_mode(name):
    data = _case()
    data["modes"] = [m for m in data["modes"] if m["name"] != name]
    data["flutter"]["modes"] = [m for m in data["flutter"]["modes"] if m != name]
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
    assert case.aero.T == pytest.approx(load_correlation().T(2.4, 0.17), rel=1e-15)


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
]


@pytest.mark.parametrize("make, message", REFUSED)
def test_case_key_correlation_is_refused_in_one_line(make, message):
    with pytest.raises(CaseError, match=message) as info:
        parse_case(make(), "cd.toml")
    assert "\n" not in str(info.value) and str(info.value).startswith("cd.toml: ")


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


def test_flutter_with_the_correlations_T_costs_a_fifth_of_a_percent(cropped_delta_indicial):
    """The cropped delta's flutter point with the phi model of Stark's scheme (transfer = "phi"),
    T fitted (2.5995 L/U) against T = "correlation" (2.5288 L/U), on the same indicial run.
    Regression pins from docs/scripts/t_correlation.py --flutter (docs/validation.md §12):
    97.386 and 97.595 m/s."""
    from flutter.app import pipeline

    fitted = parse_case(_case(T=None), "cd.toml")
    corr = parse_case(_case(), "cd.toml")
    a, b = (pipeline.flutter(c, indicial_result=cropped_delta_indicial).first_flutter() for c in (fitted, corr))
    assert a.speed_m_s == pytest.approx(97.386, abs=2e-3) and b.speed_m_s == pytest.approx(97.595, abs=2e-3)
    assert abs(b.speed_m_s / a.speed_m_s - 1) < 0.005 and abs(b.frequency_hz / a.frequency_hz - 1) < 0.002


def test_T_source_of_the_2d_default():
    section = tomllib.loads((ROOT / "cases" / "typical_section.toml").read_text())
    section["aero"].pop("T", None)
    case = parse_case(section, "ts.toml")
    assert (case.aero.T, case.aero.T_source) == (4.0, "default")
