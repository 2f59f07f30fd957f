"""FE modes from a neutral modal file, splined onto the aerodynamic grid (structures.fe_modes,
structures.splines, `structure.kind = "fe_modes"`)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from conftest import run_cli, write_case
from structures.fe_modes import read_modal_file, write_modal_file
from structures.modal import StructureError
from structures.splines import BeamSpline, InfinitePlateSpline

ROOT = Path(__file__).resolve().parents[1]
GOLAND = ROOT / "cases" / "goland.toml"
DELTA = ROOT / "cases" / "cropped_delta.toml"


# ----------------------------------------------------------------------------- splines


def test_plate_spline_reproduces_planes_and_interpolates_nodes():
    rng = np.random.default_rng(1)
    x, y = rng.uniform(0, 2, 30), rng.uniform(0, 3, 30)
    plane = 0.3 - 1.2 * x + 0.7 * y
    wiggle = np.sin(x) * np.cos(2 * y)
    sp = InfinitePlateSpline(x, y, np.column_stack([plane, wiggle]))
    xe, ye = rng.uniform(-1, 3, 50), rng.uniform(-1, 4, 50)
    np.testing.assert_allclose(sp.value(xe, ye)[:, 0], 0.3 - 1.2 * xe + 0.7 * ye, atol=1e-10)
    np.testing.assert_allclose(sp.slope(xe, ye)[:, 0], -1.2, atol=1e-10)
    np.testing.assert_allclose(sp.value(x, y)[:, 1], wiggle, atol=1e-10)     # zero flexibility: exact at nodes
    smooth = InfinitePlateSpline(x, y, wiggle[:, None], flexibility=1.0)
    assert np.max(np.abs(smooth.value(x, y)[:, 0] - wiggle)) > 1e-4         # flexibility smooths


def test_plate_spline_slope_is_the_derivative():
    rng = np.random.default_rng(2)
    x, y = rng.uniform(0, 2, 25), rng.uniform(0, 3, 25)
    sp = InfinitePlateSpline(x, y, (np.sin(2 * x) * y**2)[:, None])
    xe, ye, d = rng.uniform(0.1, 1.9, 40), rng.uniform(0.1, 2.9, 40), 1e-6
    fd = (sp.value(xe + d, ye) - sp.value(xe - d, ye)) / (2 * d)
    np.testing.assert_allclose(sp.slope(xe, ye), fd, atol=1e-6 * max(1.0, np.abs(fd).max()))


def test_plate_spline_refuses_collinear_nodes():
    t = np.linspace(0, 1, 10)
    with pytest.raises(StructureError, match="beam spline"):
        InfinitePlateSpline(0.6 + 0 * t, 3 * t, t[:, None])


def test_beam_spline_reproduces_rigid_pitch_and_plunge():
    y = np.linspace(0, 5, 6)
    x = np.full(6, 0.66)
    plunge, theta = 0.2, 0.05                      # w = 0.2 everywhere; pitch 0.05 rad nose up
    w = np.column_stack([np.full(6, plunge), np.zeros(6)])
    rx, ry = np.zeros((6, 2)), np.column_stack([np.zeros(6), np.full(6, theta)])
    sp = BeamSpline(x, y, w, rx, ry, slope="rotations")
    xe, ye = np.random.default_rng(3).uniform(0, 2, 30), np.random.default_rng(4).uniform(0, 5, 30)
    np.testing.assert_allclose(sp.value(xe, ye)[:, 0], plunge, atol=1e-13)
    np.testing.assert_allclose(sp.value(xe, ye)[:, 1], -(xe - 0.66) * theta, atol=1e-13)   # leading edge up
    np.testing.assert_allclose(sp.slope(xe, ye)[:, 1], -theta, atol=1e-13)
    # the same from fore and aft points (translations only)
    xf = np.concatenate([np.full(6, 0.2), np.full(6, 1.8)])
    yf = np.concatenate([y, y])
    wf = np.column_stack([np.full(12, plunge), -(xf - 1.0) * theta])
    sp2 = BeamSpline(xf, yf, wf, slope="spline")
    np.testing.assert_allclose(sp2.value(xe, ye), np.column_stack([np.full(30, plunge), -(xe - 1.0) * theta]),
                               atol=1e-13)


# ----------------------------------------------------------------------------- Goland as FE nodes


def _goland_file(path):
    from flutter.casefile.loader import load_case

    bw = load_case(GOLAND).sections["structure"].model
    modes = bw.modes()
    K, M = bw.beam.matrices()
    v = modes.dofs[3:] * np.array([0.02, -0.5, 3.0, 0.1])[None, :]       # any scaling: M_gen is not 1
    mgen = np.einsum("in,ij,jn->n", v, M, v)
    d = np.vstack([np.zeros((3, v.shape[1])), v]).reshape(-1, 3, v.shape[1])   # (nodes, [w, w', theta], modes)
    y = bw.beam.nodes_m
    L = bw.reference_length_m
    n = y.size
    shapes = np.zeros((v.shape[1], n, 6))
    shapes[:, :, 2] = d[:, 0].T
    shapes[:, :, 3] = d[:, 1].T        # R_x = dw/dy
    shapes[:, :, 4] = d[:, 2].T        # R_y = theta, nose up
    xyz = np.column_stack([np.full(n, bw.x_ea * L), y, np.zeros(n)])
    write_modal_file(path, units="SI", node_ids=np.arange(1, n + 1) * 10, node_xyz=xyz, shapes=shapes,
                     frequencies_hz=modes.frequencies_hz, generalized_mass=mgen, symmetry="symmetric",
                     generalized_stiffness=modes.omega**2 * mgen, mode_names=list(modes.names))
    return path


def _fe_case(case_path, modal_name, structure_lines):
    text = case_path.read_text()
    head, rest = text.split("[structure]", 1)
    tail = rest[rest.index("\n[", 1):] if "\n[" in rest else ""
    while tail.lstrip().startswith("[[structure."):
        tail = tail[tail.index("\n[", 2):]
    return head + f'[structure]\nkind = "fe_modes"\nfile = "{modal_name}"\n' + structure_lines + "\n" + tail


GOLAND_ONE_DENSITY = ("densities_kg_m3 = [1.02, 1.225]", "densities_kg_m3 = [1.02]")


@pytest.fixture(scope="module")
def goland_ref_speed(tmp_path_factory):
    """The flutter speed of cases/goland.toml at its first density alone, the reference of both
    Goland FE tests below (computed once for the module)."""
    from flutter.app.pipeline import flutter
    from flutter.casefile.loader import load_case

    ref_text = GOLAND.read_text().replace(*GOLAND_ONE_DENSITY)
    return flutter(load_case(write_case(tmp_path_factory.mktemp("goland_ref"), ref_text, "ref.toml"))).flutter[0].speed_m_s


def test_goland_beam_modes_as_fe_nodes_flutter(tmp_path, goland_ref_speed):
    from flutter.app.pipeline import flutter
    from flutter.casefile.loader import load_case

    _goland_file(tmp_path / "goland_modes.npz")
    text = _fe_case(GOLAND, "goland_modes.npz", '[[structure.splines]]\nkind = "beam"\nslope = "rotations"\n')
    text = text.replace(*GOLAND_ONE_DENSITY)
    fe = flutter(load_case(write_case(tmp_path, text)))
    u_fe, u_ref = fe.flutter[0].speed_m_s, goland_ref_speed
    print("GOLAND", u_fe, u_ref, u_fe / u_ref - 1)
    assert abs(u_fe / u_ref - 1) < 0.003, (u_fe, u_ref)


# ----------------------------------------------------------------------------- cropped delta, scattered nodes


def _convergence_script():
    import importlib.util

    spec = importlib.util.spec_from_file_location("fe_modes_convergence",
                                                  ROOT / "docs" / "scripts" / "fe_modes_convergence.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def delta_40_10(tmp_path_factory):
    """``a_error(40, 10, slope="rotations")`` on the script's k values, once for the module:
    (the A error, the FE case). The case depends only on the nodes and the slope rule, not on the
    k values of the error, so the two flutter/indicial tests below take it from here."""
    return _convergence_script().a_error(40, 10, workdir=tmp_path_factory.mktemp("delta_40_10"), slope="rotations")


@pytest.mark.parametrize("n_wing, n_flap", [(40, 10), (200, 40)])
def test_cropped_delta_plate_modes_at_scattered_nodes_give_the_plates_A(tmp_path, n_wing, n_flap, request):
    if (n_wing, n_flap) == (40, 10):
        err, _ = request.getfixturevalue("delta_40_10")
    else:
        err, _ = _convergence_script().a_error(n_wing, n_flap, workdir=tmp_path, slope="rotations")
    assert err < 0.005, err


# ----------------------------------------------------------------------------- bad files


def _bad(tmp_path, capsys, mutate=None, raw=None, suffix=".npz", splines=""):
    path = tmp_path / f"modes{suffix}"
    if raw is not None:
        path.write_bytes(raw)
    else:
        _goland_file(tmp_path / "good.npz")
        data = dict(np.load(tmp_path / "good.npz"))
        if mutate:
            mutate(data)
        np.savez(path, **data)
    text = _fe_case(GOLAND, path.name, splines or '[[structure.splines]]\nkind = "beam"\n')
    code, out, err = run_cli(["indicial", write_case(tmp_path, text), "--json", tmp_path / "x.json"], capsys)
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    return code, lines


def test_bad_modal_files_fail_in_one_line(tmp_path, capsys):
    _goland_file(tmp_path / "good.npz")
    whole = (tmp_path / "good.npz").read_bytes()

    def nan(d):
        d["shapes"] = d["shapes"].copy()
        d["shapes"][1, 3, 2] = np.nan

    def zero_mass(d):
        d["generalized_mass"] = d["generalized_mass"].copy()
        d["generalized_mass"][2] = 0.0

    cases = [(dict(raw=whole[: len(whole) // 2]), "cannot be read"),
             (dict(mutate=lambda d: d.update(shapes=d["shapes"][:, :-1])), "`shapes` must have shape"),
             (dict(mutate=nan), "`shapes` must hold finite numbers"),
             (dict(mutate=zero_mass), "`generalized_mass` must be > 0"),
             (dict(mutate=lambda d: d.update(units="furlongs")), "`units` must be one of"),
             (dict(mutate=lambda d: d.update(generalized_stiffness=d["generalized_stiffness"] * 1.1)),
              "`generalized_stiffness` of mode"),
             (dict(mutate=lambda d: d.update(node_xyz=np.vstack([d["node_xyz"][:1], d["node_xyz"][:-1]]))),
              "coincide"),
             (dict(splines='[[structure.splines]]\nkind = "surface"\n'), "beam spline")]
    for kwargs, message in cases:
        code, lines = _bad(tmp_path, capsys, **kwargs)
        assert code == 2, (message, lines)
        assert len(lines) == 1 and message in lines[0] and "modes.npz" in lines[0], (message, lines)


def test_json_modal_file_reads_as_the_npz(tmp_path):
    _goland_file(tmp_path / "m.npz")
    _goland_file(tmp_path / "m.json")
    a, b = read_modal_file(tmp_path / "m.npz"), read_modal_file(tmp_path / "m.json")
    np.testing.assert_allclose(a.shapes, b.shapes, rtol=1e-15)
    assert a.mode_names == b.mode_names and a.symmetry == b.symmetry == 1
    assert json.loads((tmp_path / "m.json").read_text())["units"] == "SI"


def test_units_are_converted_on_reading(tmp_path):
    _goland_file(tmp_path / "m.npz")
    d = dict(np.load(tmp_path / "m.npz"))
    si = read_modal_file(tmp_path / "m.npz")
    d["units"], d["node_xyz"] = "mm-t-s", d["node_xyz"] * 1e3
    d["shapes"] = d["shapes"].copy()
    d["shapes"][:, :, :3] *= 1e3
    d["generalized_mass"] = d["generalized_mass"] * 1e3          # kg m^2 = t mm^2 * 1e3 * 1e-6
    d["generalized_stiffness"] = d["generalized_mass"] * (2 * np.pi * d["frequencies_hz"]) ** 2
    np.savez(tmp_path / "mm.npz", **d)
    mm = read_modal_file(tmp_path / "mm.npz")
    np.testing.assert_allclose(mm.node_xyz, si.node_xyz, rtol=1e-12)
    np.testing.assert_allclose(mm.shapes, si.shapes, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(mm.generalized_mass, si.generalized_mass, rtol=1e-12)


def test_goland_from_fore_and_aft_points_without_rotations(tmp_path, goland_ref_speed):
    """The elastic axis plus fore and aft points, translations only (`slope = "spline"`): the twist
    from the line through each station, the bending a natural cubic spline."""
    from flutter.app.pipeline import flutter
    from flutter.casefile.loader import load_case

    _goland_file(tmp_path / "axis.npz")
    d = dict(np.load(tmp_path / "axis.npz"))
    xyz, sh = d["node_xyz"], d["shapes"]
    n = xyz.shape[0]
    offsets = (-0.5, 0.0, 0.5)                                  # [m] fore, on and aft of the axis
    new_xyz = np.vstack([xyz + [o, 0, 0] for o in offsets])
    new_sh = np.concatenate([np.stack([0 * sh[:, :, 2], 0 * sh[:, :, 2], sh[:, :, 2] - o * sh[:, :, 4]], 2)
                             for o in offsets], axis=1)
    write_modal_file(tmp_path / "fore_aft.json", units="SI", node_ids=np.arange(3 * n) + 1, node_xyz=new_xyz,
                     shapes=new_sh, frequencies_hz=d["frequencies_hz"], generalized_mass=d["generalized_mass"],
                     mode_names=list(d["mode_names"]))
    text = _fe_case(GOLAND, "fore_aft.json", '[[structure.splines]]\nkind = "beam"\nslope = "spline"\n')
    text = text.replace(*GOLAND_ONE_DENSITY)
    u_fe = flutter(load_case(write_case(tmp_path, text))).flutter[0].speed_m_s
    u_ref = goland_ref_speed
    print("GOLAND_FORE_AFT", u_fe, u_ref, u_fe / u_ref - 1)
    assert abs(u_fe / u_ref - 1) < 0.003, (u_fe, u_ref)


def test_cropped_delta_flutter_from_scattered_nodes(delta_40_10):
    from flutter.app.pipeline import flutter
    from flutter.casefile.loader import load_case

    _, fe_case = delta_40_10
    u_fe = flutter(fe_case).flutter[0].speed_m_s
    u_ref = flutter(load_case(DELTA)).flutter[0].speed_m_s
    print("DELTA", u_fe, u_ref, u_fe / u_ref - 1)
    assert abs(u_fe / u_ref - 1) < 0.005, (u_fe, u_ref)


def test_splined_natural_modes_feed_the_indicial_solver(tmp_path, delta_40_10):
    """Natural-mode coordinates mix deficiency functions; pairs that do not decay like phi are left
    out of T_mean (Stark's scheme as the continuous one) and K(inf) is the plate's, transformed."""
    from flutter.app.pipeline import indicial

    script = _convergence_script()
    _, fe_case = delta_40_10
    _, T = script.write_delta_file(tmp_path / "again.npz", 40, 10)
    case, shapes, _, _ = script.delta_modes()
    from aero.indicial import solve_indicial

    ref = solve_indicial(case.make_grid(), shapes, n_steps=case.grid.steps, symmetry=1,
                         exponent=case.aero.phi_exponent, pressure=case.aero.pressure)
    fe = indicial(fe_case)
    K_ref = np.einsum("mr,...mn,ns->...rs", T, ref.K_inf, T)
    assert np.max(np.abs(fe.K_inf - K_ref)) < 0.005 * np.max(np.abs(K_ref))
    assert np.isfinite(fe.T_mean) and fe.T_mean > 0


def test_fit_of_T_can_mark_curves_that_do_not_decay_like_phi():
    from aero.indicial import fit_characteristic_time

    t = np.linspace(0, 20, 60)
    good = (1 + t / 2.0) ** -3
    bad = np.cos(t)                                         # oscillates: no least-squares T
    T = fit_characteristic_time(t, np.vstack([good, bad]), 3, on_failure="nan")
    assert abs(T[0] - 2.0) < 1e-8 and np.isnan(T[1])
    with pytest.raises(RuntimeError):
        fit_characteristic_time(t, np.vstack([good, bad]), 3)


def test_more_bad_inputs_fail_in_one_line(tmp_path, capsys):
    _goland_file(tmp_path / "good.npz")
    good = dict(np.load(tmp_path / "good.npz"))
    cases = [(dict(mutate=lambda d: d.update(symmetry="antisymmetric")), "`aero.symmetry`"),
             (dict(mutate=lambda d: d.update(colour=np.ones(3))), "`colour` is not a key"),
             (dict(mutate=lambda d: d.pop("generalized_mass")), "`generalized_mass` is missing"),
             (dict(splines='[[structure.splines]]\nkind = "beam"\nnodes = [10, 20, 99999]\n'), "node 99999"),
             (dict(raw=b'{"units": "SI", "node_ids": [1, 2'), "cannot be read")]
    for kwargs, message in cases:
        suffix = ".json" if "raw" in kwargs else ".npz"
        code, lines = _bad(tmp_path, capsys, suffix=suffix, **kwargs)
        assert code == 2 and len(lines) == 1 and message in lines[0], (message, lines)
    assert good["units"] == "SI"


def test_generalized_matrices_follow_the_file(tmp_path):
    """M = M_gen / s^2, K = K_gen / s^2, C = 2 zeta omega M with s the mode's largest |z| / L, and the
    natural frequencies are the file's."""
    from flutter.casefile.loader import load_case

    _goland_file(tmp_path / "g.npz")
    d = dict(np.load(tmp_path / "g.npz"))
    d["damping_ratios"] = np.array([0.01, 0.02, 0.0, 0.03])
    np.savez(tmp_path / "g.npz", **d)
    case = load_case(write_case(tmp_path, _fe_case(GOLAND, "g.npz", '[[structure.splines]]\nkind = "beam"\n')))
    model = case.sections["structure"].modal_model(case)
    L = case.reference_length_m
    z = d["shapes"][:, :, 2]
    s = z[np.arange(4), np.argmax(np.abs(z), axis=1)] / L
    np.testing.assert_allclose(np.diag(model.M), d["generalized_mass"] / s**2, rtol=1e-12)
    np.testing.assert_allclose(np.sort(model.natural_frequencies_hz), np.sort(d["frequencies_hz"]), rtol=1e-10)
    w = 2 * np.pi * d["frequencies_hz"]
    np.testing.assert_allclose(np.diag(model.C), 2 * d["damping_ratios"] * w * d["generalized_mass"] / s**2,
                               rtol=1e-12)
    assert model.names == tuple(d["mode_names"])
    h = np.array([m.value(np.full(21, float(case.sections["structure"].model.modal.node_xyz[0, 0] / L)),
                          np.linspace(0, 1, 21)) for m in model.shapes])
    assert np.max(np.abs(h)) == pytest.approx(1.0, rel=1e-12)      # max |h| = 1 at the nodes


def test_spline_node_ids_must_be_integers(tmp_path, capsys):
    code, lines = _bad(tmp_path, capsys, splines='[[structure.splines]]\nkind = "beam"\nnodes = [10.5, 20]\n')
    assert code == 2 and len(lines) == 1 and "structure.splines" in lines[0] and "integers" in lines[0], lines


def test_csv_modal_file_reads_as_the_npz(tmp_path):
    _goland_file(tmp_path / "m.npz")
    _goland_file(tmp_path / "m.csv")
    a, b = read_modal_file(tmp_path / "m.npz"), read_modal_file(tmp_path / "m.csv")
    for key in ("node_ids", "node_xyz", "shapes", "frequencies_hz", "generalized_mass", "generalized_stiffness"):
        np.testing.assert_allclose(getattr(a, key), getattr(b, key), rtol=1e-15)
    assert a.mode_names == b.mode_names and b.symmetry == 1 and b.units == "SI"
    lines = (tmp_path / "m.csv").read_text().splitlines()
    (tmp_path / "cut.csv").write_text("\n".join(lines[:-1] + [lines[-1][: len(lines[-1]) // 2]]))
    with pytest.raises(StructureError, match=r"cut\.csv: cannot be read .*truncated"):
        read_modal_file(tmp_path / "cut.csv")


# ----------------------------------------------------------------------------- the bundled FE case

FE_WING = ROOT / "cases" / "fe_wing" / "fe_wing.toml"


def test_bundled_fe_wing_runs_end_to_end_with_the_fe_nodes_figure(tmp_path, capsys):
    """`flutter-analysis run cases/fe_wing/fe_wing.toml`: the flutter table (pinned in
    tests/test_flutter_cases.py), the report with the splined modes beside the FE nodes."""
    out = tmp_path / "out"
    code, stdout, err = run_cli(["run", FE_WING, "--out", out], capsys)
    assert code == 0, err
    assert "95.26" in stdout and "fe_modes.png" in stdout
    assert (out / "fe_modes.png").stat().st_size > 10_000
    assert "fe_modes.png" in (out / "report.md").read_text()


def test_modes_figure_draws_the_fe_nodes(tmp_path, capsys):
    _goland_file(tmp_path / "g.npz")
    case = write_case(tmp_path, _fe_case(GOLAND, "g.npz", '[[structure.splines]]\nkind = "beam"\n'))
    code, _, err = run_cli(["modes", case, "--json", tmp_path / "m.json", "--figure", tmp_path / "m.png"], capsys)
    assert code == 0, err
    assert (tmp_path / "m.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob(".m.*"))                       # the temporary name is gone


def test_a_flap_carries_its_own_spline():
    """fe_wing's flap spline (its box of nodes) gives the shapes on the flap's elements, the wing
    spline (every other node) those elsewhere; naming the flap's nodes by id is the same spline."""
    from dataclasses import replace

    from aero.modes import evaluate
    from flutter.casefile.loader import load_case

    case = load_case(FE_WING)
    fe = case.sections["structure"].model
    wing_idx, flap_idx = fe.node_sets()
    assert wing_idx.size + flap_idx.size == fe.modal.node_ids.size and not set(wing_idx) & set(flap_idx)
    model = fe.modal_model()
    grid = case.make_grid()
    flap = case.control_surfaces[0]
    xc, eta = grid.X, grid.Y / case.planform.semispan
    on_flap = flap.contains(xc, eta)
    assert 0 < on_flap.sum() < on_flap.size
    x, y, h = fe.node_shapes()
    L = fe.reference_length_m
    wing_sp = InfinitePlateSpline(x[wing_idx] / L, y[wing_idx] / L, h[wing_idx])
    flap_sp = InfinitePlateSpline(x[flap_idx] / L, y[flap_idx] / L, h[flap_idx])
    H = np.stack([evaluate(m, grid) for m in model.shapes], axis=1)
    Y = eta * fe.semispan
    np.testing.assert_allclose(H[on_flap], flap_sp.value(xc[on_flap], Y[on_flap]), atol=1e-10)
    np.testing.assert_allclose(H[~on_flap], wing_sp.value(xc[~on_flap], Y[~on_flap]), atol=1e-10)
    # the hinge line is a discontinuity: wing and flap splines differ there
    assert np.max(np.abs(wing_sp.value(xc[on_flap], Y[on_flap]) - H[on_flap])) > 1e-3
    by_id = replace(fe, splines=(fe.splines[0], replace(fe.splines[1], box=None,
                                                        nodes=tuple(fe.modal.node_ids[flap_idx].tolist()))))
    H2 = np.stack([evaluate(m, grid) for m in by_id.modal_model().shapes], axis=1)
    np.testing.assert_allclose(H2, H, atol=1e-12)


def test_mode_selection_keys_and_rigid_modes_in_a_case(tmp_path, capsys):
    """`structure.mode_numbers` and `structure.frequency_range_hz` keep the file's modes they name;
    a rigid-body mode (f = 0) is kept with zero stiffness."""
    from flutter.casefile.loader import load_case

    _goland_file(tmp_path / "g.npz")
    d = dict(np.load(tmp_path / "g.npz"))
    d["mode_numbers"] = np.array([11, 12, 13, 14])
    np.savez(tmp_path / "g.npz", **d)
    beam = '[[structure.splines]]\nkind = "beam"\n'
    sel = load_case(write_case(tmp_path, _fe_case(GOLAND, "g.npz", "mode_numbers = [12, 14]\n" + beam)))
    assert sel.sections["structure"].modal_model(sel).names == (d["mode_names"][1], d["mode_names"][3])
    f = d["frequencies_hz"]
    band = load_case(write_case(tmp_path, _fe_case(GOLAND, "g.npz", f"frequency_range_hz = [0, {f[1] * 1.01}]\n"
                                                   + beam)))
    assert band.sections["structure"].modal_model(band).n_modes == 2
    code, _, err = run_cli(["modes", write_case(tmp_path, _fe_case(GOLAND, "g.npz", "mode_numbers = [1]\n" + beam)),
                            "--json", tmp_path / "x.json"], capsys)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1 and "mode number 1 is not in the file" in lines[0], lines
    d["frequencies_hz"] = np.concatenate([[0.0], f[1:]])
    d["generalized_stiffness"] = (2 * np.pi * d["frequencies_hz"]) ** 2 * d["generalized_mass"]
    np.savez(tmp_path / "rigid.npz", **d)
    rigid = load_case(write_case(tmp_path, _fe_case(GOLAND, "rigid.npz", beam)))
    model = rigid.sections["structure"].modal_model(rigid)
    assert model.K[0, 0] == 0.0 and model.M[0, 0] > 0


def test_a_huge_modal_file_is_refused_by_the_resource_estimate_before_the_spline(tmp_path, capsys):
    """20 000 nodes in one surface spline: the N + 3 system alone is 8 (N + 3)^2 x 6 bytes = 19 GB;
    the case loads (the spline is not fitted while it is read) and the estimate refuses it in one
    line naming `structure.file` (exit 2) before any work."""
    from flutter.casefile.loader import load_case

    rng = np.random.default_rng(5)
    n = 20_000
    xyz = np.column_stack([rng.uniform(0, 2, n), rng.uniform(0, 1.4, n), np.zeros(n)])
    shapes = np.zeros((1, n, 3))
    shapes[0, :, 2] = 1.0 + xyz[:, 0]
    write_modal_file(tmp_path / "huge.npz", units="SI", node_ids=np.arange(n) + 1, node_xyz=xyz, shapes=shapes,
                     frequencies_hz=[5.0], generalized_mass=[1.0])
    text = FE_WING.read_text().replace('file = "fe_wing_modes.csv"', 'file = "huge.npz"')
    text = text[: text.index("[[structure.splines]]")] + text[text.index("[flight]"):]
    case_path = write_case(tmp_path, text)
    assert not load_case(case_path).sections["structure"].cheap
    code, out, err = run_cli(["modes", case_path, "--json", tmp_path / "m.json"], capsys)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1 and "structure.file" in lines[0] and "20000 nodes" in lines[0], lines
    assert not (tmp_path / "m.json").exists()


def test_bundled_fe_wing_is_what_its_script_writes_and_matches_the_plate(tmp_path):
    """cases/fe_wing/fe_wing_modes.csv is docs/scripts/make_fe_wing.py's output (the plate's natural
    modes at 60 + 15 seeded nodes and the edges), and its splined A(ik) on the case's 12 x 10 grid is
    within 0.5 % of the plate's on the same grid (measured 0.18 %; a flap-edge node left to the
    wing spline made it 8 %)."""
    from aero.oscillating import oscillating_transfer
    from flutter.casefile.loader import load_case

    script = _convergence_script()
    _, T = script.write_delta_file(tmp_path / "again.csv", 60, 15, 0)
    a, b = read_modal_file(tmp_path / "again.csv"), read_modal_file(FE_WING.parent / "fe_wing_modes.csv")
    np.testing.assert_array_equal(a.node_xyz, b.node_xyz)       # the seeded nodes
    # the plate's eigenvectors to rounding (LAPACK builds differ in the last digits)
    np.testing.assert_allclose(a.shapes, b.shapes, rtol=0, atol=1e-8 * np.abs(b.shapes).max())
    fe = load_case(FE_WING)
    _, shapes, _, _ = script.delta_modes()
    grid, p = fe.make_grid(), 1j * np.array([0.1, 0.5, 1.0])
    A_ref = np.einsum("mr,kmn,ns->krs", T, oscillating_transfer(grid, shapes, p, symmetry=1).A, T)
    A_fe = oscillating_transfer(grid, fe.sections["structure"].modal_model(fe).shapes, p, symmetry=1).A
    err = np.max(np.abs(A_fe - A_ref)) / np.max(np.abs(A_ref))
    print("FE_WING dA", err)
    assert err < 0.005, err
