"""The complete minimal case at the top of docs/cases.md parses, runs, and gives the numbers printed there."""
import re
import tomllib

import pytest

from tests.conftest import ROOT


def doc_case():
    text = (ROOT / "docs" / "cases.md").read_text()
    block = re.search(r"```toml\n(.*?)```", text, re.S)
    assert block, "docs/cases.md must start with a complete case in a toml block"
    return text, block.group(1)


def test_the_documented_minimal_case_runs_and_matches_its_numbers():
    from flutter.app import pipeline
    from flutter.casefile import parse_case

    text, toml = doc_case()
    case = parse_case(tomllib.loads(toml), "my_wing.toml")
    flight = case.sections["flight"]
    assert [round(d, 4) for d in flight.densities_kg_m3] == [1.2250, 0.9093]
    r = pipeline.flutter(case)
    sea, high = (r.first_flutter(d) for d in flight.densities_kg_m3)
    # docs/cases.md prints the table of `flutter-analysis flutter my_wing.toml` (2 decimals)
    assert f"flutter  1.225         0             {sea.speed_m_s:.2f}" in text
    assert f"flutter  0.9093        3000          {high.speed_m_s:.2f}" in text
    # regression pin: measured with the default A(p) (`aero.transfer` = "phi_frequency"); the phi model gave 158.13, 180.11
    assert sea.speed_m_s == pytest.approx(163.74, abs=0.01) and high.speed_m_s == pytest.approx(186.23, abs=0.01)
    assert set(sea.coalescing) == {"mode 2", "mode 1"}
