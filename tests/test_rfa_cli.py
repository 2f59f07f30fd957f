"""`flutter-analysis rfa CASE.toml --json FILE [--export DIR --speed U --density RHO]` and the
[approximations] section: the documented JSON, the exported state spaces, bad input (exit 2, one line)."""
import json
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from tests.conftest import run_cli, write_case

ROOT = Path(__file__).resolve().parents[1]
SECTION = (ROOT / "cases" / "typical_section.toml").read_text()
DELTA = (ROOT / "cases" / "cropped_delta.toml").read_text()


def with_approximations(text, block, n_speeds=None):
    """The case text with its [approximations] table replaced by ``block``."""
    head = text.split("\n[approximations]")[0]
    head = head.rsplit("\n# Rational approximations", 1)[0]
    if n_speeds is not None:
        head = head.replace("n_speeds = 80", f"n_speeds = {n_speeds}")
    return head + "\n[approximations]\n" + block + "\n"


@pytest.fixture(scope="module")
def rfa_run(tmp_path_factory):
    """The bundled typical section's [approximations] on 40 speeds, with an export at 150 m/s."""
    import io
    from contextlib import redirect_stderr, redirect_stdout

    from flutter.app.cli import main

    tmp = tmp_path_factory.mktemp("rfa")
    case = write_case(tmp, SECTION.replace("n_speeds = 80", "n_speeds = 40"), "ts.toml")
    out, exp = tmp / "ts.json", tmp / "export"
    with redirect_stdout(io.StringIO()), redirect_stderr(io.StringIO()) as err:
        code = main(["rfa", str(case), "--json", str(out), "--export", str(exp), "--speed", "150"])
    assert code == 0, err.getvalue()
    return json.loads(out.read_text()), exp


def test_rfa_json_has_one_entry_per_method_with_the_stable_names(rfa_run):
    d, _ = rfa_run
    assert {"case", "version", "options", "fits"} <= set(d)
    assert [f["method"] for f in d["fits"]] == ["jones", "roger", "minimum_state", "phi_frequency"]
    for f in d["fits"]:
        assert {"method", "poles", "fit_error", "speeds_m_s", "roots", "flutter", "divergence"} <= set(f)
        assert len(f["roots"]) == len(f["speeds_m_s"]) == 40
        kinds = {r["kind"] for row in f["roots"] for r in row}
        assert kinds <= {"structural", "lag"}
        assert all(len(r["s_rad_s"]) == 2 for row in f["roots"] for r in row)
        for c in f["flutter"] + f["divergence"]:
            assert {"speed_m_s", "frequency_hz", "density_kg_m3", "branch"} <= set(c)
    jones = d["fits"][0]
    # R. T. Jones's poles -0.0455 and -0.3 [U/b] as [re, im]; rank-1 residues in 2-D: one lag root each
    np.testing.assert_allclose(sorted(p[0] for p in jones["poles"]), [-0.3, -0.0455], rtol=1e-12)
    assert all(p[1] == 0 for p in jones["poles"])
    assert sum(r["kind"] == "lag" for r in jones["roots"][20]) == 2
    assert d["fits"][3]["poles"] == []  # phi_frequency: Stark's phi form, no lag poles


def test_rfa_flutter_of_rt_jones_within_one_percent_of_exact_theodorsen(rfa_run):
    d, _ = rfa_run
    exact = next(m for m in d["models"] if m["label"] == "theodorsen")
    ue = min(c["speed_m_s"] for c in exact["flutter"] if c["onset"])
    uj = min(c["speed_m_s"] for c in d["fits"][0]["flutter"] if c["onset"])
    assert abs(uj / ue - 1) < 0.01


def test_export_writes_npz_and_mat_with_the_state_space(rfa_run):
    _, exp = rfa_run
    names = sorted(p.name for p in exp.iterdir() if p.name != ".flutter-analysis.json")   # the output marker
    assert names == ["jones_rt_jones.mat", "jones_rt_jones.npz", "minimum_state.mat", "minimum_state.npz",
                     "roger.mat", "roger.npz"]
    npz = np.load(exp / "jones_rt_jones.npz")
    mat = scipy.io.loadmat(exp / "jones_rt_jones.mat")
    np.testing.assert_array_equal(npz["A"], mat["A"])
    assert npz["A"].shape == (6, 6) and npz["B"].shape == (6, 2) and float(npz["speed_m_s"]) == 150.0
    lag = np.sort(np.linalg.eigvals(npz["A"]).real[np.linalg.eigvals(npz["A"]).imag == 0])
    np.testing.assert_allclose(lag, [-36.79492558, -6.287135820], rtol=1e-8)  # the lag roots at 150 m/s
    assert list(npz["state_names"])[-2:] == ["x:1", "x:2"]


@pytest.mark.parametrize("block, field", [
    ('methods = ["roger", "pade"]', "approximations.methods"),
    ('methods = ["roger"]\nn_lags = 0', "approximations.n_lags"),
    ('methods = ["roger"]\nk_min = 2.0\nk_max = 1.0', "approximations.k_min"),
    ('methods = ["roger"]\nk_min = 0.5\nk_max = 0.5', "approximations.k_min"),
    ('methods = ["roger"]\nlags = [0.1, -0.3]', "approximations.lags"),
    ('methods = ["roger"]\nlags = [0.1, 0.0]', "approximations.lags"),
    ('methods = ["roger"]\nn_lags = 3\nlags = [0.1, 0.3]', "approximations.lags"),
    ('methods = ["jones"]\ncoefficients = "garrick"', "approximations.coefficients"),
    ('methods = ["roger"]\nsource = "oscillating"', "approximations.source"),
    ('methods = ["roger"]\norder = 3', "approximations.order"),
])
def test_bad_approximations_exit_2_with_one_line_naming_the_field(tmp_path, capsys, block, field):
    case = write_case(tmp_path, with_approximations(SECTION, block))
    code, out, err = run_cli(["rfa", case, "--json", tmp_path / "x.json"], capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and f"`{field}`" in lines[0] and str(case) in lines[0]
    assert not (tmp_path / "x.json").exists()


@pytest.mark.parametrize("block, field", [
    ('methods = ["jones"]\ncoefficients = "rt_jones"', "approximations.coefficients"),
    ('methods = ["roger"]\nsource = "theodorsen"', "approximations.source"),
])
def test_two_dimensional_keys_in_a_3d_case_exit_2(tmp_path, capsys, block, field):
    case = write_case(tmp_path, with_approximations(DELTA, block))
    code, _, err = run_cli(["rfa", case, "--json", tmp_path / "x.json"], capsys)
    assert code == 2 and f"`{field}`" in err and len(err.strip().splitlines()) == 1


def test_rfa_without_approximations_or_with_bad_export_options_exits_2(tmp_path, capsys):
    case = write_case(tmp_path, SECTION.split("\n[approximations]")[0])
    code, _, err = run_cli(["rfa", case, "--json", tmp_path / "x.json"], capsys)
    assert code == 2 and "`approximations`" in err
    case = write_case(tmp_path, SECTION, "ok.toml")
    code, _, err = run_cli(["rfa", case, "--json", tmp_path / "x.json", "--export", tmp_path / "e"], capsys)
    assert code == 2 and "--export needs --speed" in err
    code, _, err = run_cli(["rfa", case, "--json", tmp_path / "x.json", "--export", tmp_path / "e", "--speed", "-3"],
                           capsys)
    assert code == 2 and "--speed must be > 0" in err


def test_approximations_section_defaults_and_round_trip():
    from flutter.casefile import parse_case
    import tomllib

    case = parse_case(tomllib.loads(SECTION), "ts.toml")
    opts = case.sections["approximations"]
    assert opts.methods == ("jones", "roger", "minimum_state", "phi_frequency") and opts.two_dimensional
    assert opts.coefficients == "rt_jones" and opts.source == "theodorsen" and opts.n_lags == 4
    delta = parse_case(tomllib.loads(DELTA), "cd.toml").sections["approximations"]
    assert delta.source == "oscillating" and not delta.two_dimensional and delta.coefficients is None
    assert delta.to_dict()["methods"] == ["roger", "minimum_state", "phi_frequency"]


def test_rfa_and_flutter_fit_phi_frequency_on_one_grid(cropped_delta_case):
    """The `rfa` command's phi_frequency (from the table's oscillating data) is the flutter
    command's A(p) (pipeline.frequency_fit): the same k, T and constants. They differed before
    (k >= 0.01 against k >= 0.05: 97.835 against 97.813 m/s)."""
    from dataclasses import replace

    from aero.rational.phi_frequency import K_MAX, K_MIN, N_K
    from flutter.app import pipeline
    from flutter.app.approximations import fit_models
    from flutter.casefile.approximations import ApproximationOptions

    case = cropped_delta_case
    opts = replace(ApproximationOptions(), methods=("phi_frequency",), source="oscillating")
    fits, _, _ = fit_models(case, opts, phi=None)
    rfa_model, flutter_model = fits["phi_frequency"], pipeline.frequency_fit(case, "phi_frequency")
    np.testing.assert_allclose(rfa_model.k_fit, np.geomspace(K_MIN, K_MAX, N_K), rtol=1e-15)
    np.testing.assert_allclose(rfa_model.k_fit, flutter_model.k_fit, rtol=1e-15)
    # the same minimum of the T search; its position is flat to rounding of the two solves (measured 4e-8)
    assert rfa_model.T == pytest.approx(flutter_model.T, rel=1e-6)
    p = np.array([0.3j, 1.1j, 0.2 + 0.5j])
    A = flutter_model.A(p)
    np.testing.assert_allclose(rfa_model.A(p), A, rtol=0, atol=1e-6 * np.abs(A).max())
