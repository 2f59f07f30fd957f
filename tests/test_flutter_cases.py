"""Flutter sweeps of every bundled case with a structure and flight conditions.

(b) invariants at every speed of every case: roots found = winding-number count, relative
residual <= 1e-10, no mode swaps (continuity + MAC), and the three methods' flutter points
agree (nonlinear = k-method on the imaginary axis, p-k within its tolerance);
(c) regression pins of the bundled cases' flutter points (numbers from this code, see
docs/validation.md; they move when the structure or aerodynamics of a case changes).
"""
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

from flutter.app import pipeline
from flutter.casefile import load_case

from test_flutter import assert_no_swaps

CASES = Path(__file__).resolve().parents[1] / "cases"
# cases in sub-folders (cases/fe_wing/fe_wing.toml, beside its modal file) by their path without ".toml"
BUNDLED = [p.relative_to(CASES).with_suffix("").as_posix() for p in sorted(CASES.rglob("*.toml"))
           if {"structure", "flight"} <= set(load_case(p).sections)]


@lru_cache(maxsize=None)
def case_and_aero(name):
    case = load_case(CASES / f"{name}.toml")
    return case, pipeline.aero_model(case)


@lru_cache(maxsize=None)
def result(name, method="nonlinear"):
    case, aero = case_and_aero(name)
    return pipeline.flutter(case, aero=aero, method=method)


def test_the_bundled_cases_are_found():
    assert {"typical_section", "goland", "cropped_delta"} <= set(BUNDLED)


@pytest.mark.parametrize("name", BUNDLED)
def test_count_checks_and_residuals_at_every_speed(name):
    r = result(name)
    case, _ = case_and_aero(name)
    flight = case.sections["flight"]
    assert len(r.count_checks) == flight.n_speeds * len(flight.densities_kg_m3)
    bad = [(c.density_kg_m3, c.speed_m_s, c.roots_found, c.winding_count) for c in r.count_checks if not c.ok]
    assert not bad
    assert all(c.winding_count >= 1 for c in r.count_checks)
    assert r.max_residual <= 1e-10
    assert not r.flags, r.flags


@pytest.mark.parametrize("name", BUNDLED)
def test_no_mode_swaps(name):
    r = result(name)
    assert_no_swaps(r)
    for b in r.branches:
        assert np.all(np.isfinite(b.mac[1:][b.present[1:] & b.present[:-1]]))


@pytest.mark.parametrize("name", BUNDLED)
def test_classical_methods_find_the_same_flutter_points(name):
    nl = result(name)
    for method in ("k", "pk"):
        other = result(name, method)
        for rho in nl.densities_kg_m3:
            a, b = nl.first_flutter(rho), other.first_flutter(rho)
            assert (a is None) == (b is None), (method, rho)
            if a is None:
                continue
            assert a.branch == b.branch
            assert abs(a.speed_m_s - b.speed_m_s) <= 1e-6 * a.speed_m_s, (method, rho)
            assert abs(a.frequency_hz - b.frequency_hz) <= 1e-6 * a.frequency_hz, (method, rho)


# Regression pins (c): values computed by this code on the bundled case files (docs/validation.md).
# The 3-D pins are those of the default A(p), `aero.transfer` = "phi_frequency" (Eq. 34 fitted to
# the oscillating solver at 6 k), measured with this code when it became the default; with the
# former default (Stark's phi model, `transfer = "phi"`) they were goland 171.6013495163 m/s,
# 11.09384268278 Hz and 159.5706024013 m/s, 11.09862318405 Hz; cropped delta 97.38629088621 m/s,
# 13.41169709412 Hz. Since the oscillating solver runs on the conforming grid (aero.conforming,
# `[grid] kind = "conforming"`, the cropped delta on 40 x 32) the pins are this code's values there;
# on Stark's grids they were goland 171.1818233674 m/s, 10.93825707144 Hz and 159.2012666813 m/s,
# 10.9479797064 Hz; cropped delta (24 x 20) 97.8127353191 m/s, 13.38639324848 Hz.
PINS = {
    "typical_section": [(1.225, 218.5911238570, 10.44144855731, "mode 2")],
    "goland": [(1.02, 171.2874279861, 10.93638614786, "mode 2"),
               (1.225, 159.2887645569, 10.94633535615, "mode 2")],
    "cropped_delta": [(1.225, 95.22904887388, 13.31580714022, "mode 3")],  # 5 modes, 40 x 32 conforming
    # FE modes of cases/fe_wing/fe_wing_modes.csv (docs/scripts/make_fe_wing.py), 12 x 10 grid, 60 steps;
    # A(p) on the 40 x 32 conforming grid (measured with this code when conforming grids became the default)
    "fe_wing/fe_wing": [(1.225, 95.25562485131651, 13.314958083577976, "mode 3")],
}


@pytest.mark.parametrize("name", sorted(PINS))
def test_regression_pins_of_the_bundled_flutter_points(name):
    r = result(name)
    for rho, U, f, branch in PINS[name]:
        c = r.first_flutter(rho)
        assert c.branch == branch
        assert abs(c.speed_m_s - U) <= 1e-8 * U and abs(c.frequency_hz - f) <= 1e-8 * f


@pytest.mark.parametrize("name", BUNDLED)
def test_the_flutter_branch_has_one_name_in_console_json_csv_and_legends(name):
    """The name of the flutter branch ("mode N") is the same in the console summary, the JSON point
    and branch, the CSV rows and the V-g/V-f/locus legends, and the shares of its eigenvector at the
    flutter point are >= 0 and sum to 1 in every JSON entry."""
    import csv
    import io

    import matplotlib.pyplot as plt

    from flutter.app import console

    case, _ = case_and_aero(name)
    r = result(name)
    flight = case.sections["flight"]
    first = r.first_flutter()
    branch = first.branch
    assert branch.startswith("mode ") and branch == f"mode {first.branch_index}"
    text = console.summary(r, name, flight.altitudes_m)
    table_row = next(line for line in text.splitlines() if line.startswith("flutter "))
    assert table_row.split()[-1] == branch.split()[-1] and f"): {branch} (" in text
    data = r.to_dict()
    (entry,) = [p for p in data["flutter"] if p["speed_m_s"] == first.speed_m_s]
    assert entry["branch"] == branch and entry["branch_label"].startswith(branch + " (")
    assert branch in {b["name"] for b in data["branches"]}
    rows = list(csv.DictReader(io.StringIO(r.csv_text(flight.altitudes_m))))
    assert {row["branch_index"] for row in rows if row["branch"] == branch} == {str(first.branch_index)}
    for kind in ("vg", "vf", "locus"):
        fig, ax = r.plot(kind)
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert any(t.startswith(branch + " (") for t in labels), labels
        plt.close(fig)
    for p in data["flutter"] + data["divergence"] + data["branches"]:
        for shares in (p["participation"], p["natural_participation"] or {}):
            if shares:
                assert min(shares.values()) >= 0 and abs(sum(shares.values()) - 1) <= 1e-6, (p.get("branch"), shares)


def test_vg_default_range_holds_every_crossing_and_hump_within_half():
    """V-g: the default vertical range lies within g = +-0.5 (plus 5 % margins) and holds g = 0,
    g_required and every hump; `g_range="all"` shows every branch's whole range; the k axis is
    logarithmic; g_required is a black dashed line of its own."""
    from dataclasses import replace

    import matplotlib.pyplot as plt

    from flutter.plots.sweep import G_LIMIT, g_limits
    from flutter.sweep.result import Hump

    r = replace(result("typical_section"), g_required=0.03,
                humps=(Hump("mode 1", 1.225, 100.0, -0.04, 7.0),))
    g = np.concatenate([b.damping_g[np.isfinite(b.damping_g)] for b in r.branches])
    assert g.max() > G_LIMIT          # the flutter branch reaches g > 0.5 at 400 m/s: clipped by default
    lo, hi = g_limits(r, 0.03)
    assert -G_LIMIT * 1.1 - 1e-12 <= lo < -0.04 and 0.03 < hi <= G_LIMIT * 1.1 + 1e-12
    lo_all, hi_all = g_limits(r, 0.03, "all")
    assert lo_all <= g.min() and hi_all >= g.max()
    fig, ax = r.plot("vg")
    assert ax.get_ylim() == pytest.approx((lo, hi))
    (req,) = [ln for ln in ax.get_lines() if ln.get_label().startswith("required damping")]
    assert req.get_color() == "k" and req.get_linestyle() != "-"
    modes = [ln for ln in ax.get_lines() if ln.get_label().startswith("mode ")]
    assert modes and all((ln.get_color(), ln.get_linestyle()) != (req.get_color(), req.get_linestyle())
                         for ln in modes)
    plt.close(fig)
    fig, ax = r.plot("vg", x="k")
    assert ax.get_xscale() == "log"
    plt.close(fig)
    with pytest.raises(ValueError, match="g_range"):
        r.plot("vg", g_range="some")


def test_legends_name_the_altitude_and_four_digit_densities():
    import matplotlib.pyplot as plt

    r = result("goland")
    fig, ax = r.plot("vg", altitudes_m=[1800.0, 0.0])
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any("altitude 1800 m" in t and "1.02 kg" in t for t in labels)
    assert any("altitude 0 m" in t and "1.225 kg" in t for t in labels)
    plt.close(fig)
