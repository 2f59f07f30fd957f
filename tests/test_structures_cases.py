"""The bundled structural cases, the [structure]/[flight]/[aero] keys and the `modes` command."""
import json
import math

import numpy as np
import pytest

from aero.modes import TabulatedMode
from flutter.app import pipeline
from flutter.casefile import load_case, parse_case
from flutter.casefile import FlightConditions
from flutter.casefile import CaseError
from tests.conftest import ROOT, run_cli, write_case as write

CASES = ROOT / "cases"
TYPICAL = (CASES / "typical_section.toml").read_text()
GOLAND = (CASES / "goland.toml").read_text()
DELTA = (CASES / "cropped_delta.toml").read_text()


def replace(text, old, new):
    assert text.count(old) == 1, old
    return text.replace(old, new)


# ------------------------------------------------------------------------------ bundled cases


@pytest.mark.parametrize("name", ["typical_section", "goland", "cropped_delta"])
def test_modes_command_writes_the_documented_json(name, tmp_path, capsys):
    out = tmp_path / "modes.json"
    code, _, err = run_cli(["modes", CASES / f"{name}.toml", "--json", out], capsys)
    assert code == 0, err
    data = json.loads(out.read_text())
    for key in ("case", "version", "options", "modes", "M", "K", "C", "natural_frequencies_hz"):
        assert key in data, key
    M, K = np.array(data["M"]), np.array(data["K"])
    n = len(data["modes"])
    assert M.shape == K.shape == (n, n) == np.shape(data["C"])
    assert np.all(np.linalg.eigvalsh(M) > 0)
    model = pipeline.modal_model(load_case(CASES / f"{name}.toml"))
    np.testing.assert_allclose(data["natural_frequencies_hz"], model.natural_frequencies_hz, rtol=1e-12)
    assert data["case"] == name and data["options"]["structure"]


def test_every_case_names_its_source():
    for path in CASES.rglob("*.toml"):
        assert load_case(path).source, path.name


def test_typical_section_case():
    case = load_case(CASES / "typical_section.toml")
    assert case.planform is None and case.reference_length_m == 1.0
    assert (case.aero.model, case.aero.phi_exponent, case.aero.T) == ("typical_section_phi", 1, 4.0)
    model = pipeline.modal_model(case)
    m = 20 * math.pi * 1.225                                  # mu pi rho b^2 [kg/m]
    np.testing.assert_allclose(model.M, [[m, -0.1 * m], [-0.1 * m, 0.24 * m]], rtol=1e-14)
    np.testing.assert_allclose(np.diag(model.K), [m * 40.0**2, 0.24 * m * 100.0**2], rtol=1e-14)
    assert model.two_dimensional and model.names == ("plunge", "pitch")
    assert case.sections["flight"] == FlightConditions((1.225,), (5.0, 400.0), 80)


def test_typical_section_with_exact_theodorsen(tmp_path):
    text = replace(TYPICAL, 'model = "typical_section_phi"', 'model = "typical_section_theodorsen"')
    text = replace(text, "phi_exponent = 1 ", "# ")
    text = replace(text, "T = 4.0 ", "# ")
    case = load_case(write(tmp_path, text))
    assert case.aero.model == "typical_section_theodorsen" and case.aero.T is None


def test_theodorsen_model_rejects_T(tmp_path):
    text = replace(TYPICAL, 'model = "typical_section_phi"', 'model = "typical_section_theodorsen"')
    with pytest.raises(CaseError, match=r"`aero.(T|phi_exponent)` is not used"):
        load_case(write(tmp_path, text))


def test_goland_case_hands_tabulated_beam_modes_to_the_aerodynamics():
    case = load_case(CASES / "goland.toml")
    shapes = pipeline.aero_modes(case)
    assert all(isinstance(s, TabulatedMode) for s in shapes)
    assert [s.name for s in shapes] == ["bending_1", "torsion_1", "torsion_2", "bending_2"]
    assert case.reference_length_m == pytest.approx(0.9144)
    np.testing.assert_allclose(pipeline.modal_model(case).natural_frequencies_hz[:2], [7.664, 15.235], rtol=2e-4)
    assert case.sections["flight"].densities_kg_m3 == (1.02, 1.225)


def test_goland_indicial_runs_on_the_beam_shapes(tmp_path):
    text = replace(GOLAND, "i_s = 10", "i_s = 6")
    text = replace(text, "j_s = 24", "j_s = 8")
    text = replace(text, "steps = 100", "steps = 20")
    case = load_case(write(tmp_path, text))
    result = pipeline.indicial(case)
    assert result.modes == ("bending_1", "torsion_1", "torsion_2", "bending_2")
    # bending (r = 2, plunge-like) damping term K2(inf) is positive on the diagonal
    assert result.K_inf[1, 0, 0] > 0


def test_cropped_delta_plate_uses_the_six_explicit_modes():
    case = load_case(CASES / "cropped_delta.toml")
    model = pipeline.modal_model(case)
    assert model.names == case.mode_names and pipeline.aero_modes(case) == case.modes
    f = model.natural_frequencies_hz
    assert 1.0 < f[0] < 10.0 and f[1] < 30.0                  # "a few Hz to tens of Hz"
    assert case.sections["structure"].kind == "plate"


def test_indicial_of_a_two_dimensional_case_is_a_clear_input_error(tmp_path, capsys):
    code, _, err = run_cli(["indicial", CASES / "typical_section.toml", "--json", tmp_path / "x.json"], capsys)
    assert code == 2 and "`planform` is required" in err


# ------------------------------------------------------------------------------ [flight]


@pytest.mark.parametrize("old, new, match", [
    ("densities_kg_m3 = [1.225]", "densities_kg_m3 = [-1.0]", r"`flight.densities_kg_m3` must be > 0"),
    ("speed_range_m_s = [5.0, 400.0]", "speed_range_m_s = [400.0, 5.0]", r"`flight.speed_range_m_s` must be \[start"),
    ("speed_range_m_s = [5.0, 400.0]", "speed_range_m_s = [5, 7, 9]", r"`flight.speed_range_m_s` must be \[start"),
    ("n_speeds = 80", "n_speeds = 1", r"`flight.n_speeds` must be >= 2"),
    ("speed_range_m_s = [5.0, 400.0]", "speed_range_m_s = [0.0, 400.0]", r"`flight.speed_range_m_s` must be > 0"),
    ("n_speeds = 80", "n_speed = 80", r"`flight.n_speed` is not a key of \[flight\]; did you mean `n_speeds`"),
])
def test_bad_flight_conditions(tmp_path, old, new, match):
    with pytest.raises(CaseError, match=match):
        load_case(write(tmp_path, replace(TYPICAL, old, new)))


def test_flight_speeds():
    f = FlightConditions((1.0,), (10.0, 20.0), 3)
    np.testing.assert_allclose(f.speeds_m_s, [10.0, 15.0, 20.0])


# ------------------------------------------------------------------------------ bad input, CLI


MATRICES = replace(DELTA, DELTA[DELTA.index("[structure]"):DELTA.index("[flight]")], """[structure]
kind = "matrices"
mass_matrix = [[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, 0, 1, 0, 0, 0],
               [0, 0, 0, 1, 0, 0], [0, 0, 0, 0, 1, 0], [0, 0, 0, 0, 0, -1]]
stiffness_matrix = [[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, 0, 1, 0, 0, 0],
                    [0, 0, 0, 1, 0, 0], [0, 0, 0, 0, 1, 0], [0, 0, 0, 0, 0, 1]]

""")

BAD = [
    ("negative mass", GOLAND, "mass_per_length_kg_m = 35.71", "mass_per_length_kg_m = -3",
     "`structure.mass_per_length_kg_m` must be > 0, got -3"),
    ("missing stiffness", GOLAND, "torsion_stiffness_n_m2 = 0.987e6", "",
     "`structure.torsion_stiffness_n_m2` is required"),
    ("elastic axis off the chord (beam)", GOLAND, "elastic_axis_chord_fraction = 0.33",
     "elastic_axis_chord_fraction = 1.3", "`structure.elastic_axis_chord_fraction` must be < 1"),
    ("elastic axis off the chord (section)", TYPICAL, "elastic_axis = -0.2 ", "elastic_axis = -1.5 ",
     "`structure.elastic_axis` must be > -1"),
    ("non-positive-definite M", MATRICES, "", "", "`structure.mass_matrix` must be positive definite"),
    ("M indefinite from the section data", TYPICAL, "cg_offset = 0.1 ", "cg_offset = 0.6 ",
     "`structure.mass_matrix` must be positive definite"),
    ("negative areal density", DELTA, "areal_density_kg_m2 = 15.0", "areal_density_kg_m2 = -15.0",
     "`structure.areal_density_kg_m2` must be > 0"),
    ("unknown key", GOLAND, "elements = 20", "element = 20", "`structure.element` is not a key of [structure]; did you mean `elements`?"),
    ("unknown kind", GOLAND, 'kind = "beam"', 'kind = "shell"', "`structure.kind` must be one of"),
    ("missing section stiffness", TYPICAL, "pitch_frequency_rad_s = 100.0", "",
     "`structure.pitch_frequency_rad_s` is required"),
    ("hinge on a missing surface", DELTA, 'surface = "flap"', 'surface = "aileron"',
     "`structure.hinges[0].surface` must be one of"),
    ("damping of the wrong length", GOLAND, "stations_per_element = 2",
     "stations_per_element = 2\n[structure.damping]\nstructural_damping = [0.02, 0.02]",
     "`structure.damping.structural_damping` must be one number or 4 numbers"),
    ("negative damping", GOLAND, "stations_per_element = 2",
     "stations_per_element = 2\n[structure.damping]\ndamping_ratios = -0.01",
     "`structure.damping.damping_ratios` must be a number >= 0"),
]


@pytest.mark.parametrize("label, base, old, new, message", BAD, ids=[b[0] for b in BAD])
def test_bad_structure_gives_exit_status_2_and_one_line(tmp_path, capsys, label, base, old, new, message):
    text = replace(base, old, new) if old else base
    path = write(tmp_path, text)
    code, out, err = run_cli(["modes", path, "--json", tmp_path / "m.json"], capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and message in lines[0], err
    assert not (tmp_path / "m.json").exists()


def test_section_with_indicial_aero_is_rejected_by_the_structure(tmp_path):
    text = replace(TYPICAL, 'model = "typical_section_phi"', 'model = "indicial"')
    text = replace(text, "phi_exponent = 1 ", "# ")
    text = replace(text, "T = 4.0 ", "# ")
    text = "[planform]\nkind = \"rectangular\"\naspect_ratio = 4.0\n" + text
    with pytest.raises(CaseError, match=r"`structure.kind` 'typical_section' needs `aero.model`"):
        load_case(write(tmp_path, text))


def test_modes_with_a_beam_are_rejected(tmp_path):
    text = GOLAND + '\n[[modes]]\nname = "plunge"\nterms = [[0, 0, 1.0]]\n'
    with pytest.raises(CaseError, match=r"`modes` must not be given with `structure.kind` = 'beam'"):
        load_case(write(tmp_path, text))


def test_a_case_without_modes_or_structure_is_rejected():
    with pytest.raises(CaseError, match=r"`modes` is required"):
        parse_case({"planform": {"kind": "rectangular", "aspect_ratio": 3.0}})


def test_modal_damping_from_the_case(tmp_path):
    text = replace(GOLAND, "stations_per_element = 2",
                   "stations_per_element = 2\n[structure.damping]\nstructural_damping = 0.02")
    model = pipeline.modal_model(load_case(write(tmp_path, text)))
    # natural coordinates: C = g w M (zeta = g/2)
    np.testing.assert_allclose(np.diag(model.C), 0.02 * model.natural_frequencies * np.diag(model.M), rtol=1e-8)


@pytest.mark.parametrize("name", ["typical_section", "goland", "cropped_delta"])
def test_mode_shape_figures(name):
    import matplotlib.pyplot as plt

    case = load_case(CASES / f"{name}.toml")
    model = pipeline.modal_model(case)
    fig, ax = model.plot(control_surfaces=case.control_surfaces)
    labels = [ln.get_label() for ln in ax.get_lines() if not ln.get_label().startswith("_")]
    assert labels == list(model.names)
    plt.close(fig)


def test_beam_mode_figure():
    import matplotlib.pyplot as plt

    modes = load_case(CASES / "goland.toml").sections["structure"].model.modes()
    fig, ax = modes.plot()
    assert len([ln for ln in ax.get_lines() if not ln.get_label().startswith("_")]) == len(modes.names)
    plt.close(fig)
