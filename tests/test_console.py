"""What the user sees on the console: the summary table (flutter.app.console), warnings on
stderr, `flutter` without --json, `--json -`, run's summary and every command's --help."""
import json
import tomllib
from dataclasses import replace

import numpy as np
import pytest

from flutter.app import console, pipeline
from flutter.atmosphere import equivalent_airspeed
from flutter.casefile import parse_case
from tests.conftest import ROOT, run_cli, write_case

SECTION = (ROOT / "cases" / "typical_section.toml").read_text()


def section(old="n_speeds = 80", new="n_speeds = 40"):
    assert old in SECTION
    return parse_case(tomllib.loads(SECTION.replace(old, new)), "x.toml")


@pytest.fixture(scope="module")
def result():
    return pipeline.flutter(section())


def _row(text, kind):
    lines = text.splitlines()
    head = next(i for i, line in enumerate(lines) if line.startswith("kind"))
    names = [h for h in console.HEADER if h != "altitude [m]"]
    rows = [line.split() for line in lines[head + 2:] if line.startswith(kind + " ")]
    return dict(zip(names, rows[0]))


def test_summary_row_carries_tas_eas_frequency_k_q_and_mode(result):
    text = console.summary(result, "typical_section")
    (f,) = result.flutter
    row = _row(text, "flutter")
    assert float(row["TAS [m/s]"]) == pytest.approx(round(f.speed_m_s, 2))
    assert float(row["EAS [m/s]"]) == pytest.approx(round(float(equivalent_airspeed(f.speed_m_s, 1.225)), 2))
    assert float(row["f [Hz]"]) == pytest.approx(round(f.frequency_hz, 3))
    assert float(row["k"]) == pytest.approx(2 * np.pi * f.frequency_hz * 1.0 / f.speed_m_s, abs=5e-5)
    assert float(row["q [Pa]"]) == pytest.approx(0.5 * 1.225 * f.speed_m_s**2, abs=0.5)
    assert "b_ref = semichord b = 1 m" in text
    assert "nonlinear eigenvalue solution" in text
    assert "mode 2 (16.1 Hz at 5 m/s): 94 % pitch, 6 % plunge" in text
    assert "coalescing with mode 1," in text


def test_range_without_flutter_says_so():
    r = pipeline.flutter(section("speed_range_m_s = [5.0, 400.0]", "speed_range_m_s = [5.0, 150.0]"))
    text = console.summary(r, "typical_section")
    assert "density 1.225 kg/m^3: no flutter between 5 and 150 m/s" in text
    assert "kind" not in text.split("\n\n")[1]   # no table without points


def test_altitude_column_equivalent_note_and_required_damping(result):
    r = replace(result, g_required=0.03)
    text = console.summary(r, altitudes_m=[0.0], equivalent_grid=True)
    assert "altitude [m]" in text and "the true-airspeed grid differs per density" in text
    (c,) = [d for d in r.required_damping_crossings() if d["rising"]]
    assert f"mode 2 at {c['speed_m_s']:.2f} m/s" in text
    assert c["speed_m_s"] > result.flutter[0].speed_m_s   # g = 0.03 is reached after g = 0


def test_warnings_list_flags_and_are_capped(result):
    flags = tuple(f"flag {i}" for i in range(20))
    lines = console.warnings(replace(result, flags=flags))
    assert lines[:2] == ["warning: flag 0", "warning: flag 1"]
    assert len(lines) == console.MAX_WARNINGS + 1 and "12 more" in lines[-1]
    assert console.warnings(result) == []


def test_flutter_without_json_prints_both_goland_densities(capfd):
    """In-process, as the commands below: the CLI's main, which `python -m flutter` runs (it was a
    process each, ~1 s of imports; tests/test_cli.py runs the entry point as a process). capfd
    holds what reaches file descriptors 1 and 2 as well as sys.stdout and sys.stderr."""
    code, stdout, err = run_cli(["flutter", ROOT / "cases" / "goland.toml"], capfd)
    assert code == 0, err
    rows = [line.split() for line in stdout.splitlines() if line.startswith("flutter ")]
    # the default A(p) (phi_frequency on the conforming grid), pinned in tests/test_flutter_cases.py:
    # 171.29 m/s at 1.02 kg/m^3, 159.29 m/s at 1.225 kg/m^3
    assert [(r[1], round(float(r[2]), 1)) for r in rows] == [("1.02", 171.3), ("1.225", 159.3)]
    assert "root semichord L = 0.9144 m" in stdout


def test_json_dash_puts_only_json_on_stdout(tmp_path, capfd, monkeypatch):
    case = write_case(tmp_path, SECTION.replace("n_speeds = 80", "n_speeds = 20"))
    monkeypatch.chdir(tmp_path)   # a file named "-" would be written here
    code, stdout, err = run_cli(["flutter", case, "--json", "-"], capfd)
    assert code == 0, err
    d = json.loads(stdout)   # nothing else on stdout (file descriptor 1 included)
    assert d["flutter"][0]["speed_m_s"] == pytest.approx(218.591123857, rel=1e-9)
    assert "Flutter and divergence" in err and "218.59" in err
    assert not list(tmp_path.glob("-"))


def test_readme_first_command_prints_the_flutter_table(bundled_run):
    """`flutter-analysis run cases/cropped_delta.toml` (README): the table on stdout, the same point as
    results.json (README: 95.23 m/s, 13.32 Hz at sea level)."""
    code, out, err, folder = bundled_run
    assert code == 0, err
    row = _row(out, "flutter")
    (point,) = json.loads((folder / "results.json").read_text())["flutter"]["flutter"]
    assert row["TAS [m/s]"] == f"{point['speed_m_s']:.2f}" and row["f [Hz]"] == f"{point['frequency_hz']:.3f}"
    line = next(line for line in out.splitlines() if line.startswith("flutter "))
    assert line.endswith(f"mode {point['branch_index']}")
    assert "wrote" in out.splitlines()[-1]


def test_run_prints_the_flutter_table_before_the_later_steps(tmp_path, capsys, monkeypatch):
    """The flutter table is on stdout (flushed) as soon as the flutter step ends: when the
    approximations step starts, stdout already holds it; the rest of stdout is unchanged."""
    from flutter.app import report

    seen = {}

    def later(run):
        seen["stdout"] = capsys.readouterr().out
        raise RuntimeError("a later step failed")

    steps = [s if s not in (report.approximations_step, report.response_step) else later for s in report.STEPS]
    monkeypatch.setattr(report, "STEPS", steps)
    case = write_case(tmp_path, SECTION.replace("n_speeds = 80", "n_speeds = 40"))
    code, _, _ = run_cli(["run", case, "--out", tmp_path / "o"], capsys)
    assert code == 1   # the later step's internal error
    text = seen["stdout"]
    assert text.startswith("Flutter and divergence") and "wrote" not in text
    row = _row(text, "flutter")
    assert float(row["TAS [m/s]"]) > 0


@pytest.mark.parametrize("command", ["run", "indicial", "modes", "flutter"])
def test_help_lists_outputs_exit_status_and_an_example(command, capsys):
    from flutter.app.cli import main

    with pytest.raises(SystemExit) as exc:
        main([command, "--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    assert "outputs:" in text and "exit status: 0 success; 2 bad input" in text
    assert f"example:\n  flutter-analysis {command} cases/" in text


def test_rfa_summary_lists_each_fit_with_its_poles_and_flutter_point():
    payload = {"case": "c", "fits": [
        {"method": "jones", "n_lag": 2, "fit_error_max": 0.00909, "poles": [[-0.0455, 0.0], [-0.3, 0.0]],
         "flutter": [{"speed_m_s": 217.036, "frequency_hz": 10.2549, "density_kg_m3": 1.225, "onset": True}]},
        {"method": "phi_frequency", "n_lag": 0, "fit_error_max": None, "poles": [], "flutter": []}]}
    text = console.rfa_summary(payload)
    lines = text.splitlines()
    assert lines[4].split()[:4] == ["jones", "2", "0.909", "%"] and "217.04 m/s 10.255 Hz (rho 1.225)" in lines[4]
    assert lines[5].strip() == "poles p [U/L]: -0.0455, -0.3"
    assert lines[6].split()[:3] == ["phi_frequency", "0", "-"] and lines[6].endswith("no flutter in the speed range")


def test_response_summary_gives_each_coordinate_peak():
    import numpy as np
    from types import SimpleNamespace

    t = np.linspace(0.0, 1.0, 11)
    r = SimpleNamespace(speed_m_s=150.0, density_kg_m3=1.225, model="AeroModel", method="bromwich",
                        roots=np.array([1j, -1j]), max_error_estimate=1e-12, names=("plunge", "pitch"),
                        times=t, q=np.column_stack([np.sin(3 * t), -2 * t]), message="ok")
    lines = console.response_summary(r).splitlines()
    assert "method bromwich, 2 roots summed" in lines[0]
    assert lines[2].split() == ["plunge", "max", "|q|", "=", f"{abs(np.sin(3 * 0.5)):.6g}", "at", "t", "=", "0.5", "s"]
    assert lines[3].split()[4] == "2" and lines[3].split()[-2] == "1"
    assert len(lines) == 4 and "warning" not in console.response_summary(r)
    # a result that did not reach its tolerance says so on the console, not only in the JSON
    r.message = "the contour integral did not reach tol=1e-10 (estimate 1.3e-08)"
    assert console.response_summary(r).splitlines()[-1] == f"warning: {r.message}"


PROGRESS_LINE = r"^(?P<label>[^:]+(?::[^:]+)?): (?P<k>\d+)/(?P<n>\d+) \(\d+\.\d s\)$"


def progress_lines(err):
    """label -> [(k, n)] of the progress lines on stderr (flutter.app.cli.Progress's format)."""
    import re

    out = {}
    for line in err.splitlines():
        m = re.match(PROGRESS_LINE, line)
        if m:
            out.setdefault(m["label"], []).append((int(m["k"]), int(m["n"])))
    return out


def test_run_shows_progress_of_every_step(tmp_path, capsys, monkeypatch):
    """Every step of `run` reports progress on stderr in Progress's format, closing with k = n
    (here with the one-second threshold at 0, so that the short steps of this case show too)."""
    from flutter.app import cli

    class Immediate(cli.Progress):
        def __init__(self, label, stream=None, min_seconds=0.0):
            super().__init__(label, stream, min_seconds=0.0)

    monkeypatch.setattr(cli, "Progress", Immediate)
    text = (ROOT / "cases" / "typical_section.toml").read_text()
    lighter = {"n_speeds = 80": "n_speeds = 24", "n_times = 501": "n_times = 101",
               'methods = ["jones", "roger", "minimum_state", "phi_frequency"]': 'methods = ["jones", "roger"]'}
    for old, new in lighter.items():      # every step still runs: fewer speeds, fits and times
        assert old in text
        text = text.replace(old, new)
    case = tmp_path / "typical_section.toml"
    case.write_text(text)
    code, out, err = run_cli(["run", case, "--out", tmp_path / "o"], capsys)
    assert code == 0, err
    lines = progress_lines(err)
    for label in ("structure and mode shapes", "flutter speeds and figures",
                  "approximations: fits, speed loops and figure", "responses and figures"):
        assert label in lines, (label, err)
        k, n = lines[label][-1]
        assert k == n and n >= 2, (label, lines[label])
    assert out.startswith("Flutter and divergence")   # nothing of the progress on stdout


def test_modes_indicial_and_aerodynamics_only_runs_say_what_they_did(tmp_path, capsys):
    """`modes` and `indicial` print a summary on stdout (they printed nothing); `run` on a case
    without [structure] and [flight] says why there is no flutter table; `rfa --export` names the
    files it wrote."""
    from tests.conftest import run_cli

    code, out, _ = run_cli(["modes", ROOT / "cases" / "goland.toml", "--json", tmp_path / "m.json"], capsys)
    model = json.loads((tmp_path / "m.json").read_text())
    assert code == 0 and out.startswith("Structure: goland: 4 generalized coordinates")
    freqs = ", ".join(f"{k + 1}: {f:.4g}" for k, f in enumerate(model["natural_frequencies_hz"]))
    assert out.splitlines()[-1] == f"natural modes [Hz]: {freqs}"
    code, out, _ = run_cli(["indicial", ROOT / "cases" / "rectangular_ar3.toml", "--json", tmp_path / "i.json"], capsys)
    ind = json.loads((tmp_path / "i.json").read_text())
    assert code == 0 and f"characteristic time T = {ind['T_mean']:.4f} L/U" in out
    assert "relative residual of the steady solve" in out
    code, out, _ = run_cli(["run", ROOT / "cases" / "rectangular_ar3.toml", "--out", tmp_path / "ar3"], capsys)
    assert code == 0
    assert out.startswith("No flutter analysis: the case has no [structure] and [flight] tables")
    text = (ROOT / "cases" / "typical_section.toml").read_text().split("[response]")[0]
    path = tmp_path / "section.toml"
    path.write_text(text)
    code, out, err = run_cli(["rfa", path, "--json", tmp_path / "rfa.json", "--export", tmp_path / "ss",
                              "--speed", "150"], capsys)
    assert code == 0, err
    written = sorted(p.name for p in (tmp_path / "ss").iterdir() if not p.name.startswith("."))  # not the marker
    last = out.strip().splitlines()[-1]
    assert last.startswith(f"wrote {len(written)} files to {tmp_path / 'ss'}/: ")
    assert all(name in last for name in written) and "U = 150 m/s, rho = 1.225 kg/m^3" in last


def test_a_branch_unstable_from_the_first_speed_is_said_on_stdout(tmp_path, capsys):
    """Typical section from 250 m/s (flutter at 218.59 m/s lies below the range): stdout says that
    the pitch branch is unstable from the first speed (not 'no flutter'), stderr holds no stability
    fact."""
    from tests.conftest import run_cli

    text = (ROOT / "cases" / "typical_section.toml").read_text().split("[approximations]")[0]
    path = tmp_path / "section.toml"
    path.write_text(text.replace("speed_range_m_s = [5.0, 400.0]", "speed_range_m_s = [250.0, 400.0]"))
    assert "speed_range_m_s = [250.0, 400.0]" in path.read_text()
    code, out, err = run_cli(["flutter", path], capsys)
    assert code == 0, err
    lines = out.splitlines()
    assert "density 1.225 kg/m^3: no flutter onset between 250 and 400 m/s" in lines
    assert any(l.startswith("density 1.225 kg/m^3: ") and "is unstable from the first speed 250 m/s" in l
               for l in lines)
    assert "unstable" not in err


def test_result_summary_and_case_replace_from_python(tmp_path):
    """``FlutterResult.summary()`` is the console table of the `flutter` command; ``Case.replace``
    changes one key and validates it as reading the file does."""
    import pytest as _pytest

    from flutter.app import flutter
    from flutter.casefile import CaseError, load_case
    from tests.conftest import run_cli  # noqa: F401  (the CLI's table is compared below)

    case = load_case(ROOT / "cases" / "typical_section.toml")
    result = flutter(case)
    assert result.summary(case.name) == console.summary(result, case.name)
    assert "method: nonlinear eigenvalue solution" in result.summary()
    stiffer = case.replace("structure.pitch_frequency_rad_s", 110.0)
    assert stiffer.sections["structure"].model != case.sections["structure"].model
    assert case.replace("flight.n_speeds", 40).sections["flight"].n_speeds == 40
    assert flutter(stiffer).first_flutter().speed_m_s > result.first_flutter().speed_m_s
    with _pytest.raises(CaseError, match=r"`structure.pitch_frequency_rad_s`"):
        case.replace("structure.pitch_frequency_rad_s", -1.0)
    with _pytest.raises(CaseError, match=r"`structure.pitch_frequncy_rad_s` is not a key"):
        case.replace("structure.pitch_frequncy_rad_s", 110.0)


def test_least_damping_of_each_branch_and_its_instability_on_stdout(result):
    from flutter.sweep.margins import least_damping

    facts = {d["branch"]: d for d in least_damping(result)}
    (f,) = result.flutter
    # mode 2 flutters: its largest g in the range is positive and it is unstable from the flutter speed
    assert facts["mode 2"]["damping_g_max"] > 0 and facts["mode 2"]["unstable_from_m_s"] == f.speed_m_s
    b = result.branch("mode 1")
    assert facts["mode 1"]["damping_g_max"] == np.nanmax(b.damping_g)
    assert facts["mode 1"]["unstable_from_m_s"] is None
    text = console.summary(result)
    assert "Least damping of each branch between 5 and 400 m/s" in text
    assert f"unstable from {f.speed_m_s:.2f} m/s" in text
    # the real (divergence) branch is no oscillating mode: not in the damping table
    assert "mode 3" not in facts


def test_design_margins_against_one_point_one_five_dive_speed(result):
    """CS 25.629(b): V_F against 1.15 V_D in EAS; AC 25.629-1B: g up to 1.15 V_D against g_required."""
    from flutter.sweep.margins import design_margins

    (f,) = result.flutter              # 218.59 m/s at 1.225 kg/m^3: EAS = TAS to 3e-6 (rho0 = 1.2250)
    eas = float(equivalent_airspeed(f.speed_m_s, 1.225))
    r = replace(result, dive_speeds_eas_m_s=(180.0,), g_required=0.03)
    (m,) = design_margins(r)
    assert m["envelope_eas_m_s"] == pytest.approx(207.0, abs=1e-12)
    assert m["flutter_margin"] == pytest.approx(eas / 207.0 - 1, rel=1e-12) and m["cleared"]
    g_max = max(np.max(b.damping_g[np.isfinite(b.damping_g) & (b.speeds_m_s <= 207.0)])
                for b in r.branches if not b.is_real)
    assert m["damping_g_max"] == pytest.approx(g_max) and m["damping_margin"] == pytest.approx(0.03 - g_max)
    text = console.summary(r)
    assert "1.15 V_D = 207.00 m/s EAS" in text and f"{100 * (eas / 207 - 1):+.1f} % against 1.15 V_D" in text
    assert "clear of the envelope" in text and "against g_required = 0.03: met" in text
    # V_D = 200: 1.15 V_D = 230 lies above the flutter speed
    (m,) = design_margins(replace(r, dive_speeds_eas_m_s=(200.0,)))
    assert m["flutter_margin"] < 0 and not m["cleared"]
    assert "INSIDE the envelope" in console.summary(replace(r, dive_speeds_eas_m_s=(200.0,)))
    # a range that ends below 1.15 V_D cannot show the margin
    short = pipeline.flutter(section("speed_range_m_s = [5.0, 400.0]", "speed_range_m_s = [5.0, 150.0]"))
    (m,) = design_margins(replace(short, dive_speeds_eas_m_s=(180.0,)))
    assert not m["covered"] and not m["cleared"]
    assert "NOT SHOWN" in console.summary(replace(short, dive_speeds_eas_m_s=(180.0,)))
    assert r.to_dict()["design_margins"][0]["flutter_margin"] == pytest.approx(eas / 207.0 - 1)


def test_dive_speed_key_one_or_one_per_density(tmp_path):
    from flutter.casefile import CaseError

    one = section("n_speeds = 80", "n_speeds = 40\ndive_speed_eas_m_s = 150.0")
    assert one.sections["flight"].dive_speeds_eas_m_s == (150.0,)
    assert pipeline.flutter(one).dive_speeds_eas_m_s == (150.0,)
    with pytest.raises(CaseError, match="dive_speed_eas_m_s.*one per density/altitude \\(1\\), got 2"):
        section("n_speeds = 80", "n_speeds = 40\ndive_speed_eas_m_s = [150.0, 160.0]")


def test_humps_are_stated_with_their_threshold(result):
    from flutter.sweep.result import Hump

    r = replace(result, humps=(Hump("mode 1", 1.225, 120.0, -0.02, 7.0),))
    text = console.summary(r)
    assert "hump: mode 1 (rho = 1.225 kg/m^3) rises to g = -0.0200 at 120.00 m/s" in text
    assert "within 0.05 of 0" in text


def test_results_outside_the_models_range_are_stated_on_stdout_and_in_the_json(result):
    """Mach > 0.3 at the ISA speed of sound (340.29 m/s at sea level: sqrt(1.4 R* 288.15 K / M0)), a
    flutter k outside the fitted k range, fewer than 8 elements per wake wavelength 2 pi/(k dx)."""
    from flutter.atmosphere import speed_of_sound_m_s
    from flutter.sweep.validity import model_range

    assert float(speed_of_sound_m_s(0.0)) == pytest.approx(340.294, abs=1e-3)   # the ISA table's 340.29
    (f,) = result.flutter
    (d,) = result.divergence
    found = {(x["check"], x["kind"]): x for x in result.model_range}   # pipeline.flutter on the section
    assert found[("mach", "flutter")]["value"] == pytest.approx(f.speed_m_s / 340.294, rel=1e-5)
    assert found[("mach", "divergence")]["value"] == pytest.approx(d.speed_m_s / 340.294, rel=1e-5)
    assert not [x for x in result.model_range if x["check"] != "mach"]   # 2-D, not fitted
    text = console.summary(result)
    assert "Outside the model's range" in text and "Mach 0.642 > 0.3 at the speed of sound 340.3 m/s" in text
    assert result.to_dict()["model_range"] == list(result.model_range)
    # the fitted range and the grid, on the same point (k = 0.3001)
    k = f.reduced_frequency
    checks = {x["check"]: x for x in model_range(result, [1e6], k_fit=(0.5, 2.0), element_chord=3.0)}
    assert set(checks) == {"k_fit", "grid"}
    assert checks["grid"]["value"] == pytest.approx(2 * np.pi / (k * 3.0))
    assert model_range(result, [1e6], k_fit=(0.1, 2.0), element_chord=0.1) == []   # 209 elements, inside


def test_speed_of_sound_of_a_density_without_altitude():
    from flutter.atmosphere import altitude_of_density_m, density_kg_m3

    assert altitude_of_density_m(float(density_kg_m3(3000.0))) == pytest.approx(3000.0, abs=1e-3)
    assert altitude_of_density_m(1e3) == -5000.0


@pytest.mark.parametrize("method,label", [("k", "flutter densities"), ("pk", "flutter speeds")])
def test_progress_label_counts_what_the_method_ticks(tmp_path, capsys, monkeypatch, method, label):
    """The k-method ticks once per density: its progress line reads "flutter densities: 1/1"."""
    from flutter.app import commands

    seen = []
    original = commands.pipeline.flutter

    def spy(case, progress=None, **kwargs):
        seen.append(progress.label)
        return original(case, progress, **kwargs)

    monkeypatch.setattr(commands.pipeline, "flutter", spy)
    case = write_case(tmp_path, SECTION.replace("n_speeds = 80", "n_speeds = 10"))
    code, _, err = run_cli(["flutter", case, "--method", method], capsys)
    assert code == 0, err
    assert seen == [label]
