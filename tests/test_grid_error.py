"""The stated discretization error of a flutter point (flutter.app.grid_error)."""
import json
from pathlib import Path

import numpy as np
import pytest

from flutter.app import grid_error, pipeline
from flutter.casefile import load_case
from tests.conftest import run_cli, write_case

ROOT = Path(__file__).resolve().parents[1]


def test_observed_order_recovers_a_known_expansion():
    h = np.array([1.0, 4.0 / 3.0, 2.0]) / 40.0
    V = 10.0 + 3.0 * h**1.5
    q = grid_error.observed_order(h, V)
    assert q == pytest.approx(1.5, abs=1e-9)
    err, method, order = grid_error._stated(h, V)
    assert method == "richardson" and order == pytest.approx(1.5, abs=1e-9)
    assert err == pytest.approx(grid_error.SAFETY * 3.0 * h[0] ** 1.5, rel=1e-8)   # 1.25 x the true error


def test_no_order_from_an_oscillating_sequence_gives_the_plain_difference():
    h = [1.0, 1.5, 2.0]
    assert grid_error.observed_order(h, [1.0, 1.2, 1.1]) is None
    err, method, order = grid_error._stated(h, [1.0, 1.2, 1.1])
    assert method == "difference" and order is None and err == pytest.approx(0.2)


def test_companions_stay_in_the_grid_family():
    case = load_case(ROOT / "cases" / "cropped_delta.toml")            # 40 x 32, family 5 m x 8 m
    assert grid_error.companions(case) == [(30, 24), (20, 16)]
    goland = load_case(ROOT / "cases" / "goland.toml")                 # no knots: any counts
    # 0.75 x (10, 24) rounds to (8, 18), ratios 0.8 and 0.75; 0.8 and 0.6 keep them within 3 %
    assert grid_error.companions(goland) == [(8, 19), (6, 14)]


@pytest.fixture(scope="module")
def goland_small():
    """Goland on a 6 x 12 conforming grid, one density and 13 speeds (fast); its sweep, model, source."""
    case = load_case(ROOT / "cases" / "goland.toml").replace("flight.densities_kg_m3", [1.225])
    case = grid_error.with_counts(case.replace("flight.n_speeds", 13), (6, 12))
    source = pipeline.oscillating_source(case)
    aero = pipeline.aero_model(case, source=source)
    return case, pipeline.flutter(case, aero=aero), aero, source


def test_the_companions_leave_the_case_source_with_what_it_solved(goland_small):
    """The companion grids' sources are not kept (pipeline.oscillating_source(keep=False)): after the
    estimate the case's own source is still the one kept, with its solved k, so the approximations
    and responses of a run do not factor its wing matrix again."""
    case, result, aero, source = goland_small
    grid_error.estimates(case, result, aero, source)
    assert pipeline.oscillating_source(case) is source
    assert source.missing(1j * np.asarray(aero.k_fit)).size == 0   # the fit's k are remembered
    fresh = pipeline.oscillating_source(case, keep=False)
    assert fresh is not source and fresh.missing(1j * np.asarray(aero.k_fit)).size == aero.k_fit.size


def test_locate_finds_the_sweep_point_again(goland_small):
    case, result, aero, _ = goland_small
    c = result.first_flutter()
    problem = pipeline.flutter_problem(case, aero=aero).at(rho=c.density_kg_m3)
    U, w = grid_error.locate(problem, c)
    assert U == pytest.approx(c.speed_m_s, rel=1e-7)
    assert w / (2 * np.pi) == pytest.approx(c.frequency_hz, rel=1e-7)


def test_estimate_uses_the_companions_flutter_points(goland_small):
    case, result, aero, source = goland_small
    est = grid_error.estimate(case, result, aero, source)
    assert est.grids == ((6, 12), *map(tuple, grid_error.companions(case)))
    # each companion's point is the one its own sweep finds
    for counts, U in zip(est.grids[1:], est.speeds_m_s[1:]):
        other = grid_error.with_counts(case, counts)
        assert pipeline.flutter(other).first_flutter().speed_m_s == pytest.approx(U, rel=1e-6)
    assert est.speed_error_m_s > 0 and np.isfinite(est.frequency_error_hz)
    assert 0 <= est.fit_error < 0.05
    assert "± " in est.text() and "(grid)" in est.text()


def test_companions_are_distinct_and_coarser_in_both_directions():
    """A companion equal to the case's grid (or coarsened in one direction only) would state an
    error of 0: on the cropped delta's family (i_s = 5 m, j_s = 8 m) 10 x 8 has no coarser grid and
    20 x 16 only 10 x 8; then the estimate is the plain difference, or none ("± ?")."""
    case = load_case(ROOT / "cases" / "cropped_delta.toml")
    assert grid_error.estimate_grids(grid_error.with_counts(case, (40, 32))) == [(40, 32), (30, 24), (20, 16)]
    assert grid_error.estimate_grids(grid_error.with_counts(case, (20, 16))) == [(20, 16), (10, 8)]
    assert grid_error.estimate_grids(grid_error.with_counts(case, (10, 8))) == [(10, 8)]
    assert grid_error._stated([0.1], [95.0]) == (pytest.approx(np.nan, nan_ok=True), "none", None)
    err, method, order = grid_error._stated([0.1, 0.2], [95.0, 95.5])
    assert (err, method, order) == (pytest.approx(0.5), "difference", None)
    none = grid_error.GridEstimate(speed_m_s=95.0, frequency_hz=13.0, speed_error_m_s=float("nan"),
                                   frequency_error_hz=float("nan"), method="none", order=None, grids=((10, 8),),
                                   speeds_m_s=(95.0,), frequencies_hz=(13.0,), fit_error=0.0,
                                   reduced_frequency=0.9)
    assert "U_F = 95.00 m/s ± ? (grid)" in none.text() and "no estimate" in none.text()


def test_every_density_gets_its_own_estimate_from_the_same_companions():
    """Two densities: one estimate each, in the case's order, each the continuation of that density's
    own flutter point (and the single-density estimate of the same point equals it)."""
    case = load_case(ROOT / "cases" / "goland.toml").replace("flight.n_speeds", 13)
    case = grid_error.with_counts(case, (6, 12))
    source = pipeline.oscillating_source(case)
    aero = pipeline.aero_model(case, source=source)
    result = pipeline.flutter(case, aero=aero)
    found = grid_error.estimates(case, result, aero, source)
    assert [e.density_kg_m3 for e in found] == [1.02, 1.225]         # the case's order
    assert grid_error.estimate(case, result, aero, source) == found[1]   # 159 m/s, the lowest
    for e in found:
        assert e.speed_m_s == result.first_flutter(e.density_kg_m3).speed_m_s
        assert e.speed_error_m_s > 0 and f"(rho = {e.density_kg_m3:.4g} kg/m^3)" in e.text()
    one = grid_error.with_counts(case.replace("flight.densities_kg_m3", [1.02]), (6, 12))  # replace re-reads the data
    alone = grid_error.estimate(one, pipeline.flutter(one, aero=aero), aero, source)
    assert alone.speeds_m_s == pytest.approx(found[0].speeds_m_s, rel=1e-7)


def test_flutter_command_prints_and_writes_the_error(tmp_path, capsys):
    text = (ROOT / "cases" / "goland.toml").read_text().replace("[grid]\n", "[grid]\naero_i_s = 6\naero_j_s = 12\n")
    text = text.replace("n_speeds = 49", "n_speeds = 13").replace("densities_kg_m3 = [1.02, 1.225]", "densities_kg_m3 = [1.225]")
    path = write_case(tmp_path, text)
    out = tmp_path / "f.json"
    code, stdout, _ = run_cli(["flutter", path, "--json", out], capsys)
    assert code == 0
    data = json.loads(out.read_text())
    ge = data["grid_error"]
    assert ge["grids"][0] == [6, 12] and ge["speed_error_m_s"] > 0
    assert ge["speed_m_s"] == pytest.approx(data["flutter"][0]["speed_m_s"], rel=1e-12) or any(
        p["speed_m_s"] == pytest.approx(ge["speed_m_s"], rel=1e-12) for p in data["flutter"])
    assert f"{ge['speed_m_s']:.2f} m/s ± " in stdout


def test_target_error_says_when_the_caps_stop_it(goland_small, monkeypatch):
    case, *_ = goland_small
    from dataclasses import replace

    monkeypatch.setattr(grid_error, "MAX_REFINED_PANELS", 100)
    strict = replace(case, grid=replace(case.grid, target_error=1e-4))
    final, _result, (est,), note = grid_error.flutter_with_error(strict)
    assert final.grid.aero_counts == (6, 12)                # 9 x 18 = 162 panels is over the cap
    assert note.startswith(f"{case.path}: `grid.target_error` = 0.0001 not reached") and "\n" not in note
    assert est.relative_speed_error > 1e-4


def test_target_error_refines_until_it_holds(goland_small):
    case, *_ = goland_small
    from dataclasses import replace

    loose = replace(case, grid=replace(case.grid, target_error=0.5))
    final, _result, (est,), note = grid_error.flutter_with_error(loose)
    assert note == "" and est.relative_speed_error <= 0.5 and final.grid.aero_counts == (6, 12)
