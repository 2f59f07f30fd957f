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
BUNDLED = [p.stem for p in sorted(CASES.glob("*.toml")) if {"structure", "flight"} <= set(load_case(p).sections)]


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
    "typical_section": [(1.225, 218.5911238570, 10.44144855731, "pitch")],
    "goland": [(1.02, 171.2874279861, 10.93638614786, "torsion_1"),
               (1.225, 159.2887645569, 10.94633535615, "torsion_1")],
    "cropped_delta": [(1.225, 95.22904887388, 13.31580714022, "pitch_bending")],  # 5 modes, 40 x 32 conforming
}


@pytest.mark.parametrize("name", sorted(PINS))
def test_regression_pins_of_the_bundled_flutter_points(name):
    r = result(name)
    for rho, U, f, branch in PINS[name]:
        c = r.first_flutter(rho)
        assert c.branch == branch
        assert abs(c.speed_m_s - U) <= 1e-8 * U and abs(c.frequency_hz - f) <= 1e-8 * f
