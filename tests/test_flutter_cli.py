"""`flutter-analysis flutter CASE.toml --json FILE`: the JSON fields, and bad input (exit 2, one line)."""
import json
import re
from pathlib import Path

import pytest

from flutter.casefile import parse_case
from flutter.casefile import CaseError
from tests.conftest import run_cli, write_case

ROOT = Path(__file__).resolve().parents[1]
SECTION = (ROOT / "cases" / "typical_section.toml").read_text()


def variant(tmp_path, old, new, name="bad.toml"):
    assert old in SECTION
    path = tmp_path / name
    path.write_text(SECTION.replace(old, new))
    return path


def test_flutter_command_writes_the_documented_json(tmp_path, capsys):
    """`flutter --json` (docs/results.md): the header, `flight`, `natural_frequencies_hz` and the
    flutter result's entries at the top level, the schema of run's results.json `flutter`
    (`flutter` and `divergence` are lists of points, as in earlier versions). In-process (the
    CLI's main, which `python -m flutter` runs: tests/test_cli.py runs it as a process)."""
    case = variant(tmp_path, "n_speeds = 80", "n_speeds = 30", "ts.toml")
    out, csv = tmp_path / "ts.json", tmp_path / "ts.csv"
    code, stdout, err = run_cli(["flutter", case, "--json", out, "--csv", csv], capsys)
    assert code == 0, err
    d = json.loads(out.read_text())
    assert {"case", "version", "options", "modes", "flight", "natural_frequencies_hz", "flutter"} <= set(d)
    assert "grid" not in d["options"] and "symmetry" not in d["options"]   # 3-D settings do not apply in 2-D
    r = d
    assert {"speeds_m_s", "branches", "flutter", "divergence", "count_checks", "methods", "reference_length_m",
            "reference_length"} <= set(r)
    assert r["reference_length"] == "semichord b" and r["reference_length_m"] == 1.0
    assert len(r["speeds_m_s"]) == 30
    b = r["branches"][0]
    assert {"name", "index", "label", "participation", "s_rad_s", "frequency_hz", "damping_g",
            "reduced_frequency", "eigenvectors"} <= set(b)
    assert len(b["s_rad_s"][0]) == 2  # [re, im]
    assert len(b["eigenvectors"][0]) == 2 and len(b["eigenvectors"][0][0]) == 2   # n coordinates of [re, im]
    (f,) = r["flutter"]
    assert {"speed_m_s", "frequency_hz", "branch", "density_kg_m3", "reduced_frequency", "coalescing",
            "eigenvector", "participation"} <= set(f)
    assert f["branch"] == "mode 2" and abs(f["speed_m_s"] - 218.591123857) < 1e-6
    # k = omega b / U with b = 1 m
    assert f["reduced_frequency"] == pytest.approx(2 * 3.141592653589793 * f["frequency_hz"] / f["speed_m_s"])
    assert set(f["coalescing"]) == {"mode 2", "mode 1"}
    assert sum(f["participation"].values()) == pytest.approx(1.0)
    (dv,) = r["divergence"]
    assert {"speed_m_s", "frequency_hz", "branch", "density_kg_m3"} <= set(dv)
    assert all(c["roots_found"] == c["winding_count"] for c in r["count_checks"])
    assert len(r["count_checks"]) == 30
    assert "eigensolver" in r["methods"]
    assert csv.read_text().startswith("density_kg_m3,speed_m_s,branch,branch_index,re_s_rad_s,im_s_rad_s,"
                                      "frequency_hz,damping_g,reduced_frequency")
    # the summary is on stdout as well
    assert "218.59" in stdout and "flutter" in stdout


def test_flutter_command_method_override(tmp_path, capsys):
    case = variant(tmp_path, "n_speeds = 80", "n_speeds = 20", "ts.toml")
    out = tmp_path / "k.json"
    code, _, err = run_cli(["flutter", case, "--json", out, "--method", "k"], capsys)
    assert code == 0, err
    d = json.loads(out.read_text())
    assert d["method"] == "k" and d["count_checks"] == []
    assert abs(d["flutter"][0]["speed_m_s"] - 218.591123857) < 1e-6


BAD = [
    ("speed_range_m_s = [5.0, 400.0]", "speed_range_m_s = []", "flight.speed_range_m_s"),
    ("speed_range_m_s = [5.0, 400.0]", "speed_range_m_s = [400.0, 5.0]", "flight.speed_range_m_s"),
    ("speed_range_m_s = [5.0, 400.0]", "speed_range_m_s = [5.0, 5.0]", "flight.speed_range_m_s"),
    ("densities_kg_m3 = [1.225]", "densities_kg_m3 = [1.225, 0.0]", "flight.densities_kg_m3"),
    ("densities_kg_m3 = [1.225]", "densities_kg_m3 = [-1.0]", "flight.densities_kg_m3"),
    ("n_speeds = 80", "n_speeds = 1", "flight.n_speeds"),
    ("n_speeds = 80", 'n_speeds = 80\n\n[flutter]\nmodes = ["plunge", "torsion"]', "flutter.modes"),
    ("n_speeds = 80", 'n_speeds = 80\n\n[flutter]\nmethod = "p-k"', "flutter.method"),
    ("n_speeds = 80", "n_speeds = 80\n\n[flutter]\ng_min = 0.5", "flutter.g_min"),
    ("n_speeds = 80", "n_speeds = 80\n\n[flutter]\nmac_min = 1.5", "flutter.mac_min"),
    ("n_speeds = 80", "n_speeds = 80\n\n[flutter]\nsweeps = 3", "flutter.sweeps"),
]


@pytest.mark.parametrize("old,new,field", BAD, ids=[b[2] + ":" + b[1].split("\n")[-1] for b in BAD])
def test_bad_input_exits_2_with_one_line_naming_the_field(tmp_path, capsys, old, new, field):
    """In-process (the CLI's main, which a process runs; tests/test_malformed.py runs the
    oversized and signalled cases as processes)."""
    case = variant(tmp_path, old, new)
    out = tmp_path / "out.json"
    code, _, err = run_cli(["flutter", case, "--json", out], capsys)
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and re.search(re.escape(f"`{field}`"), lines[0]), err
    assert "Traceback" not in err and not out.exists()


def test_flutter_table_defaults_and_values():
    import tomllib

    data = tomllib.loads(SECTION + '\n[flutter]\nmethod = "pk"\nmodes = ["pitch", "plunge"]\nn_nodes = 96\n')
    opts = parse_case(data, "x.toml").sections["flutter"]
    assert opts.method == "pk" and opts.modes == ("pitch", "plunge") and opts.n_nodes == 96
    with pytest.raises(CaseError, match=r"`flutter.modes` names unknown mode\(s\) 'flap'"):
        parse_case(tomllib.loads(SECTION + '\n[flutter]\nmodes = ["flap"]\n'), "x.toml")


def test_mode_subset_runs_a_smaller_problem():
    import tomllib

    from flutter.app import pipeline

    case = parse_case(tomllib.loads(SECTION.replace("n_speeds = 80", "n_speeds = 10")
                                    + '\n[flutter]\nmodes = ["pitch"]\n'), "x.toml")
    P = pipeline.flutter_problem(case)
    assert P.n == 1 and P.names == ("pitch",)
    r = pipeline.flutter(case, method="pk")
    assert [b.name for b in r.branches] == ["mode 1"] and set(r.branches[0].participation) == {"pitch"}


def test_a_flutter_key_the_method_does_not_read_is_warned_in_one_line(tmp_path, capsys):
    """`[flutter] n_k` is the k-method's; with method = "nonlinear" it is read, kept and reported as
    unused (as solve_ivp warns of options its method ignores); the run goes on."""
    from aero.registry import UnusedOptionWarning
    from flutter.casefile import load_case

    text = (ROOT / "cases" / "typical_section.toml").read_text()
    path = write_case(tmp_path, text.split("[approximations]")[0] + "\n[flutter]\nn_k = 50\npk_tol = 1e-9\n")
    from flutter.app.pipeline import warn_unused_flutter_keys
    from dataclasses import replace

    case = load_case(path)
    assert case.sections["flutter"].given == {"n_k", "pk_tol"}
    with pytest.warns(UnusedOptionWarning, match=r"`flutter.n_k`, `flutter.pk_tol` not used by `flutter.method` "
                                                 r"= 'nonlinear' \(it reads g_min, band_low"):
        warn_unused_flutter_keys(case, case.sections["flutter"])
    with pytest.warns(UnusedOptionWarning, match=r"`flutter.pk_tol` not used by `flutter.method` = 'k' "):
        warn_unused_flutter_keys(case, replace(case.sections["flutter"], method="k"))   # n_k is the k-method's
    code, out, err = run_cli(["flutter", path, "--json", tmp_path / "out.json"], capsys)
    lines = err.strip().splitlines()
    assert code == 0
    assert [l for l in lines if "warning" in l] == [
        f"flutter-analysis: warning: {path}: `flutter.n_k`, `flutter.pk_tol` not used by `flutter.method` = "
        "'nonlinear' (it reads g_min, band_low, band_high, stretch, n_nodes, sweep_every, tol, maxit, mac_min, "
        "max_halvings); ignored"]


def test_flutter_method_state_space_on_a_rational_transfer(tmp_path, capsys):
    """`flutter --method state_space` on the cropped delta with `[aero] transfer = "roger"`: every root
    from the state matrix, the flutter point of the nonlinear method on the same A(p) (measured
    95.858 m/s both on a 20 x 16 conforming grid), the lag roots among the branches."""
    import re as _re

    text = (ROOT / "cases" / "cropped_delta.toml").read_text().replace("[aero]\n", '[aero]\ntransfer = "roger"\n', 1)
    text = text.replace("aero_i_s = 40", "aero_i_s = 20").replace("aero_j_s = 32", "aero_j_s = 16")   # short
    text = _re.sub(r"\n\[response\].*", "\n", text.split("[approximations]")[0], flags=_re.S)
    path = write_case(tmp_path, text)
    points = {}
    for method in ("state_space", "nonlinear"):
        code, out, err = run_cli(["flutter", path, "--method", method, "--json", tmp_path / f"{method}.json"], capsys)
        assert code == 0, err
        payload = json.loads((tmp_path / f"{method}.json").read_text())
        points[method] = payload["flutter"][0]
        if method == "state_space":
            assert "state space of the rational A(p)" in out
            assert any(b["name"].startswith("lag:") for b in payload["branches"])
    assert points["state_space"]["speed_m_s"] == pytest.approx(points["nonlinear"]["speed_m_s"], rel=1e-9)
    assert points["state_space"]["frequency_hz"] == pytest.approx(points["nonlinear"]["frequency_hz"], rel=1e-9)
    # Roger's value on the 20 x 16 conforming grid (this code; 95.199 on the bundled 40 x 32, 97.858
    # on Stark's 24 x 20)
    assert points["state_space"]["speed_m_s"] == pytest.approx(95.858, abs=5e-3)


def test_csv_has_the_equivalent_airspeed_and_the_altitude(tmp_path, capsys):
    """The CSV's last two columns: EAS = TAS sqrt(rho/rho0) and the case's altitude of the row's
    density (empty for a case that gives densities)."""
    import csv as _csv

    from flutter.atmosphere import RHO0_KG_M3
    from flutter.atmosphere import density_kg_m3 as density

    text = (ROOT / "cases" / "typical_section.toml").read_text().split("[approximations]")[0]
    text = text.replace("densities_kg_m3 = [1.225]", "altitudes_m = [0.0, 3000.0]")
    path = write_case(tmp_path, text)
    assert "altitudes_m = [0.0, 3000.0]" in path.read_text()
    code, _, err = run_cli(["flutter", path, "--csv", tmp_path / "out.csv"], capsys)
    assert code == 0, err
    rows = list(_csv.DictReader((tmp_path / "out.csv").open()))
    assert {r["altitude_m"] for r in rows} == {"0", "3000"}
    for r in rows[:: max(1, len(rows) // 20)]:
        rho, tas = float(r["density_kg_m3"]), float(r["speed_m_s"])
        assert float(r["eas_m_s"]) == pytest.approx(tas * (rho / RHO0_KG_M3) ** 0.5, rel=1e-9)
        assert rho == pytest.approx(density(float(r["altitude_m"])), rel=1e-9)


def test_k_method_labels_name_a_speed_of_the_flight_range(tmp_path, capsys):
    """The k-method's branches start at U(k) of the highest k, below the flight speeds; their labels
    are taken at the lowest speed within the range ("14.6 Hz at 0.6201 m/s" before)."""
    text = (ROOT / "cases" / "typical_section.toml").read_text().split("[approximations]")[0]
    path = write_case(tmp_path, text + '\n[flutter]\nmethod = "k"\n')
    code, _, err = run_cli(["flutter", path, "--json", tmp_path / "k.json"], capsys)
    assert code == 0, err
    payload = json.loads((tmp_path / "k.json").read_text())
    low = min(payload["flight"]["speeds_m_s"]) if "speeds_m_s" in payload["flight"] else 5.0
    speeds = [float(re.search(r" at ([0-9.e+-]+) m/s\)", b["label"]).group(1)) for b in payload["branches"]]
    assert speeds and all(s >= low * (1 - 1e-9) for s in speeds), speeds
