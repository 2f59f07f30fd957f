"""`flutter-analysis response` and the [response] table: JSON/CSV outputs and exit-2 errors."""
import json

import pytest

from tests.conftest import ROOT, run_cli, write_case

SECTION = (ROOT / "cases" / "typical_section.toml").read_text().split("[response]")[0]


def case_with(tmp_path, **keys):
    base = dict(speed_m_s=150.0, density_kg_m3=1.225, input='"impulse"', coordinate='"pitch"', amplitude=1.0,
                duration_s=0.2, n_times=101, method='"residues_contour"', contour='"hyperbola"')
    base.update(keys)
    body = "\n".join(f"{k} = {v}" for k, v in base.items() if v is not None)
    return write_case(tmp_path, SECTION + "\n[response]\n" + body + "\n")


def test_response_json_and_csv(tmp_path, capsys):
    path = case_with(tmp_path)
    code, _out, err = run_cli(["response", path, "--json", tmp_path / "r.json", "--csv", tmp_path / "r.csv"], capsys)
    assert code == 0, err
    d = json.loads((tmp_path / "r.json").read_text())
    assert d["method"] == "residues_contour" and d["contour"]["shape"] == "hyperbola"
    assert set(d["q"]) == {"plunge", "pitch"} and len(d["times_s"]) == 101 == len(d["q"]["pitch"])
    assert len(d["roots"]) == 4 and all(len(z) == 2 for z in d["roots"])
    lines = (tmp_path / "r.csv").read_text().splitlines()
    assert lines[0] == "t_s,plunge,pitch" and len(lines) == 102


def test_bundled_cases_ask_for_a_response():
    from flutter.casefile import load_case

    for name, coord in (("typical_section", ("pitch",)), ("cropped_delta", ("flap_rotation",))):
        opts = load_case(ROOT / "cases" / f"{name}.toml").sections["response"]
        assert opts.coordinate == coord


@pytest.mark.parametrize("keys, match", [
    (dict(duration_s=0.0), "`response.duration_s` must be > 0"),
    (dict(coordinate='"flap"'), "`response.coordinate` names 'flap'"),
    (dict(method='"residues"'), "`response.method` = 'residues' needs a rational aerodynamic model"),
    (dict(input='"ramp"'), "`response.input` must be one of"),
    (dict(contour='"circle"'), "`response.contour` must be one of"),
    # the parabola 314.194 (0.1309 - 0.1194 th^2 + 0.25 i th) passes through the root -5.965 + 88.006i
    (dict(contour='"parabola"', mu_rad_s=314.1942409470571), "`response.contour`: the parabola with mu = 314.194 rad/s crosses the root"),
])
def test_errors_exit_2_with_one_line(tmp_path, capsys, keys, match):
    path = case_with(tmp_path, **keys)
    code, _out, err = run_cli(["response", path, "--json", tmp_path / "r.json"], capsys)
    assert code == 2
    assert match in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "r.json").exists()


@pytest.mark.parametrize("keys, match", [
    (dict(root_band="[2.0, 3.0]"), "`response.root_band` must be [low, high] with low < 1 < high"),
    (dict(root_g_min=-10.0), "`response.root_g_min`:"),
    (dict(input='"sine"'), "`response.frequency_hz` is required for a sine input"),
    (dict(input='"control_surface"', pulse_s=0.02, coordinate='["plunge", "pitch"]'),
     "`response.coordinate` of a control_surface input must be one flap coordinate"),
])
def test_more_errors_exit_2(tmp_path, capsys, keys, match):
    code, _out, err = run_cli(["response", case_with(tmp_path, **keys), "--json", tmp_path / "r.json"], capsys)
    assert code == 2 and match in err and len(err.strip().splitlines()) == 1


def test_user_text_names_the_model_not_its_class(tmp_path, capsys):
    """The response's model is named as the case file names it ("phi" for the typical section's
    Stark phi, the fit's method for a fitted model), never by a Python class ("AeroModel" before)."""
    code, out, err = run_cli(["response", ROOT / "cases" / "typical_section.toml", "--json", tmp_path / "r.json"],
                             capsys)
    assert code == 0, err
    payload = json.loads((tmp_path / "r.json").read_text())
    assert payload["model"] == "phi" and "model phi," in out.splitlines()[0]
    assert not any(name in out + json.dumps(payload) for name in ("AeroModel", "TheodorsenModel", "RationalModel"))
