"""NASTRAN f06 + bdf reader (structures.nastran) and `flutter-analysis import-modes`.

A test-own writer prints the Goland beam modes (the model of tests/test_fe_modes.py's first
acceptance check) in NASTRAN's fixed f06 layout (page headers every 50 lines, blocks broken across
pages, carriage control in column 1) and the grids in small-field, large-field and free-field
cards with rotated CP and CD frames; reading them back gives the numbers written. A hand-written
fragment in tests/data holds NASTRAN's real page layout.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import DATA, run_cli
from test_fe_modes import _goland_file

from structures import nastran
from structures.fe_modes import read_modal_file

FRAGMENT_F06, FRAGMENT_BDF = DATA / "nastran_fragment.f06", DATA / "nastran_fragment.bdf"


# ----------------------------------------------------------------------------- a test-own writer

def _e(v: float) -> str:
    """NASTRAN's E13.6 field ('0.0' for an exact zero)."""
    return f"{'0.0':<13s}" if v == 0 else f"{v:13.6E}"


def _page_header(page: int) -> list:
    return [(f"1    GOLAND WING, SOL 103                                         DECEMBER  19, 2026  MSC.NASTRAN"
            f"  6/ 1/23   PAGE {page:5d}"),
            "     NORMAL MODES",
            ("0                                                                                                  "
            "          SUBCASE 1")]


def write_f06(path, numbers, lam, mgen, ids, vectors, lines_per_page=50, scalar=()):
    """The eigenvalue table and the eigenvector blocks, broken into pages of ``lines_per_page``."""
    out, page = [], [1]

    def new_page():
        out.extend(_page_header(page[0]))
        page[0] += 1

    def emit(line, title=None):
        if len(out) % lines_per_page == 0 or len(out) % lines_per_page > lines_per_page - 2:
            new_page()
            if title:
                out.extend(title)
        out.append(line)

    new_page()
    out += [" ", "                                              R E A L   E I G E N V A L U E S",
            ("   MODE    EXTRACTION      EIGENVALUE            RADIANS             CYCLES            GENERALIZED"
            "         GENERALIZED"),
            ("    NO.       ORDER                                                                       MASS"
            "              STIFFNESS")]
    for k, (n, v, m) in enumerate(zip(numbers, lam, mgen)):
        w = np.sqrt(abs(v))
        out.append(f" {n:8d} {k + 1:9d}        {v:13.6E}       {w:13.6E}       {w / (2 * np.pi):13.6E}       "
                   f"{m:13.6E}       {v * m:13.6E}")
    for n, v, vec in zip(numbers, lam, vectors):
        title = [f"      EIGENVALUE = {v:13.6E}",
                 (f"          CYCLES = {np.sqrt(abs(v)) / (2 * np.pi):13.6E}         R E A L   E I G E N V E C T O R"
                 f"   N O . {n:10d}"), " ",
                 ("      POINT ID.   TYPE          T1             T2             T3             R1             R2"
                 "             R3")]
        new_page()
        out.extend(title)
        for j, (gid, row) in enumerate(zip(ids, vec)):
            cc = "0" if j == 0 else " "
            emit(f"{cc}{gid:13d}      G     " + "  ".join(_e(x) for x in row), title)
        for sid in scalar:
            emit(f" {sid:13d}      S     {_e(0.5)}", title)
    Path(path).write_text("\n".join(out) + "\n")
    return path


def _real8(v: float) -> str:
    """The most digits of v that fit an 8-column field, NASTRAN style ('1.2345-3' for 1.2345e-3)."""
    for p in range(7, 0, -1):
        t = f"{float(v):.{p}g}"
        if "e" in t:
            mant, exp = t.split("e")
            t = f"{mant if '.' in mant else mant + '.'}{int(exp):+d}"
        elif "." not in t:
            t += "."
        if len(t) <= 8:
            return t
    raise ValueError(v)


def _f8(*fields):
    return "".join(f"{x:<8s}" if i == 0 else f"{x:>8s}" for i, x in enumerate(fields))


def write_bdf(path, ids, xyz_local, cp, cd, frames):
    """GRID cards cycling through small-field, large-field and free-field; ``frames`` cid ->
    (rid, A, B, C) as CORD2R cards with continuation lines."""
    lines = ["$ test-own bulk data", "SOL 103", "CEND", "BEGIN BULK"]
    for cid, (rid, a, b, c) in frames.items():
        lines.append(_f8("CORD2R", str(cid), str(rid), *(_real8(v) for v in (*a, *b))) + f"+C{cid}")
        lines.append(_f8(f"+C{cid}", *(_real8(v) for v in c)))
    for k, (gid, x, p, d) in enumerate(zip(ids, xyz_local, cp, cd)):
        style = k % 3
        if style == 0:
            lines.append(_f8("GRID", str(gid), str(p) if p else "", *(_real8(v) for v in x), str(d) if d else ""))
        elif style == 1:
            lines.append("GRID*   " + "".join(f"{s:>16s}" for s in (str(gid), str(p), f"{x[0]:.10g}", f"{x[1]:.10g}"))
                         + f"*G{gid}")
            lines.append(f"*G{gid:<6d}" + "".join(f"{s:>16s}" for s in (f"{x[2]:.10g}", str(d))))
        else:
            lines.append(f"GRID,{gid},{p},{float(x[0])!r},{float(x[1])!r},{float(x[2])!r},{d}")
    lines.append("ENDDATA")
    Path(path).write_text("\n".join(lines) + "\n")
    return path


def _frame(rid_origin_R, a, b, c):
    a, b, c = (np.asarray(v, float) for v in (a, b, c))
    ez = (b - a) / np.linalg.norm(b - a)
    ey = np.cross(ez, c - a)
    ey /= np.linalg.norm(ey)
    o, R = rid_origin_R
    return o + R @ a, R @ np.column_stack([np.cross(ey, ez), ey, ez])


@pytest.fixture(scope="module")
def goland_nastran(tmp_path_factory):
    """The Goland neutral file and its f06 + bdf: CP frame 7 (a CORD2R in frame 3, itself a CORD2R
    in the basic frame) for every other grid, CD frame 3 (rotated 30 deg about z and tilted) for
    every third."""
    tmp = tmp_path_factory.mktemp("goland_nastran")
    ref = read_modal_file(_goland_file(tmp / "goland.npz"))
    n = ref.node_ids.size
    c30, s30 = np.cos(np.pi / 6), np.sin(np.pi / 6)
    frames = {3: (0, (0.2, -0.1, 0.05), (0.2, -0.1 + 0.3, 0.05 + 1.0), (0.2 + c30, -0.1 + s30, 0.05)),
              7: (3, (1.0, 2.0, 0.5), (1.0, 2.0, 1.5), (1.0, 3.0, 0.5))}
    basic = {0: (np.zeros(3), np.eye(3))}
    basic[3] = _frame(basic[0], *frames[3][1:])
    basic[7] = _frame(basic[3], *frames[7][1:])
    cp = np.where(np.arange(n) % 2 == 1, 7, 0)
    cd = np.where(np.arange(n) % 3 == 2, 3, 0)
    local = np.array([basic[p][1].T @ (x - basic[p][0]) for x, p in zip(ref.node_xyz, cp)])
    vec = ref.shapes.copy()
    for j, d in enumerate(cd):
        R = basic[int(d)][1]
        vec[:, j, :3] = vec[:, j, :3] @ R            # R^T u, row-wise
        vec[:, j, 3:] = vec[:, j, 3:] @ R
    lam = (2 * np.pi * ref.frequencies_hz) ** 2
    numbers = np.arange(1, ref.n_modes + 1) + 2       # NASTRAN numbers 3, 4, ... (two modes not printed)
    f06 = write_f06(tmp / "goland.f06", numbers, lam, ref.generalized_mass, ref.node_ids, vec, scalar=(9001,))
    bdf = write_bdf(tmp / "goland.bdf", ref.node_ids, local, cp, cd, frames)
    return {"ref": ref, "f06": f06, "bdf": bdf, "tmp": tmp, "numbers": numbers, "cd": cd}


# ----------------------------------------------------------------------------- the reader


def test_fragment_in_nastrans_page_layout_reads_exactly():
    """tests/data/nastran_fragment.*: page headers, a block continued on the next page after a
    '(CONTINUED)' line, scalar points (skipped and counted), a displacement table after the modes
    (not read), GRID / GRID* / free-field cards, CP and CD frame 5 = basic turned 90 deg about z."""
    f06 = nastran.read_f06(FRAGMENT_F06)
    bdf = nastran.read_bdf(FRAGMENT_BDF)
    np.testing.assert_array_equal(f06.mode_numbers, [1, 2])
    np.testing.assert_allclose(f06.cycles, [5.592106, 35.14581], rtol=0)
    np.testing.assert_allclose(f06.generalized_stiffness, [1.234568e3, 4.876543e4], rtol=0)
    assert f06.skipped_scalar_rows == 2
    ids, v1 = f06.vectors[1]
    np.testing.assert_array_equal(ids, [101, 102, 103])
    np.testing.assert_allclose(v1[2], [1e-3, 0, 0.5, -0.02, 0.03, 0], rtol=0)
    np.testing.assert_array_equal(bdf.cp, [0, 0, 5])
    np.testing.assert_array_equal(bdf.cd, [0, 5, 0])
    np.testing.assert_allclose(bdf.xyz[1], [0.5, 0.0, 0.0])        # '5.-1' is 5e-1
    d = nastran.modal_data(f06, bdf)
    np.testing.assert_allclose(d["node_xyz"], [[0, 0, 0], [0.5, 0, 0], [0.5, 1.0, 0]], atol=1e-15)
    # grid 102 in CD 5: (R1, R2) = (0.25, -0.1) there is 0.25 e_y + 0.1 e_x in the basic frame
    np.testing.assert_allclose(d["shapes"][0, 1], [0, 0, 0.75, 0.1, 0.25, 0], atol=1e-15)
    np.testing.assert_allclose(d["shapes"][1, 1], [0, 0, 0.5, 2.0, 1.5, 0], atol=1e-15)
    assert d["mode_names"] == ["mode_1", "mode_2"]
    assert nastran.mass_normalization(d["generalized_mass"]) == "generalized masses 1.000 (mass-normalized)"


def test_goland_round_trip_through_f06_and_bdf(goland_nastran):
    g = goland_nastran
    f06, bdf = nastran.read_f06(g["f06"]), nastran.read_bdf(g["bdf"])
    assert len(f06.vectors) == g["ref"].n_modes and f06.skipped_scalar_rows == g["ref"].n_modes
    text = g["f06"].read_text()
    assert text.count("R E A L   E I G E N V E C T O R") > g["ref"].n_modes      # blocks broken across pages
    d = nastran.modal_data(f06, bdf)
    ref = g["ref"]
    np.testing.assert_array_equal(d["node_ids"], ref.node_ids)
    # small-field GRID cards hold 8 columns (6 digits): 1e-5 of the model's size
    np.testing.assert_allclose(d["node_xyz"], ref.node_xyz, atol=1e-5 * np.abs(ref.node_xyz).max())
    # E13.6 prints 7 significant digits: 1e-6 of each mode's largest component
    scale = np.abs(ref.shapes).max(axis=(1, 2))[:, None, None]
    np.testing.assert_allclose(d["shapes"] / scale, ref.shapes / scale, atol=2e-6)
    np.testing.assert_allclose(d["frequencies_hz"], ref.frequencies_hz, rtol=1e-6)
    np.testing.assert_allclose(d["generalized_mass"], ref.generalized_mass, rtol=1e-6)
    np.testing.assert_array_equal(d["mode_numbers"], g["numbers"])
    assert np.any(g["cd"] == 3)           # the rotated CD frame was exercised


def test_grid_formats_and_frame_chain_match_the_written_positions(goland_nastran):
    bdf = nastran.read_bdf(goland_nastran["bdf"])
    fr = nastran.frames(bdf, [7])
    _o7, R7 = fr[7]
    np.testing.assert_allclose(R7.T @ R7, np.eye(3), atol=1e-14)     # orthonormal
    assert np.linalg.det(R7) == pytest.approx(1.0)
    # frame 7's z axis is frame 3's z: B - A = (0, 0, 1) in frame 3
    np.testing.assert_allclose(R7[:, 2], fr[3][1][:, 2], atol=1e-14)


def test_axes_map_a_z_down_model_and_refuse_reflections():
    P = nastran.axes_matrix(["-x", "y", "-z"])
    np.testing.assert_array_equal(P, np.diag([-1.0, 1.0, -1.0]))
    with pytest.raises(ValueError, match="rotation"):
        nastran.axes_matrix(["x", "y", "-z"])
    with pytest.raises(ValueError, match="three signed axes"):
        nastran.axes_matrix(["x", "w", "z"])
    f06, bdf = nastran.read_f06(FRAGMENT_F06), nastran.read_bdf(FRAGMENT_BDF)
    a = nastran.modal_data(f06, bdf)
    b = nastran.modal_data(f06, bdf, axes=("-x", "y", "-z"))
    np.testing.assert_allclose(b["shapes"][:, :, 2], -a["shapes"][:, :, 2])     # z up = -(z down)
    np.testing.assert_allclose(b["shapes"][:, :, 4], a["shapes"][:, :, 4])      # R_y: about the same y
    np.testing.assert_allclose(b["shapes"][:, :, 3], -a["shapes"][:, :, 3])


def test_rigid_body_modes_get_zero_stiffness_or_are_dropped(tmp_path):
    """A free-free model: two rigid modes with tiny eigenvalues (one negative) get f = 0, K_gen = 0;
    --drop-rigid leaves them out; a large negative eigenvalue is refused."""
    ids = np.array([1, 2, 3])
    vec = np.zeros((3, 3, 6))
    vec[0, :, 2] = 1.0
    vec[1, :, 4] = 1.0
    vec[1, :, 2] = -np.array([0.0, 1.0, 0.5])
    vec[2, :, 2] = [0.3, -1.0, 0.7]
    lam = np.array([-2e-6, 3e-5, (2 * np.pi * 12.0) ** 2])
    write_f06(tmp_path / "free.f06", [1, 2, 3], lam, [2.0, 3.0, 1.5], ids, vec)
    write_bdf(tmp_path / "free.bdf", ids, [[0, 0, 0], [1, 0, 0], [0.5, 1, 0]], [0, 0, 0], [0, 0, 0], {})
    f06, bdf = nastran.read_f06(tmp_path / "free.f06"), nastran.read_bdf(tmp_path / "free.bdf")
    d = nastran.modal_data(f06, bdf)
    np.testing.assert_array_equal(d["frequencies_hz"][:2], 0.0)
    np.testing.assert_array_equal(d["generalized_stiffness"][:2], 0.0)
    assert d["frequencies_hz"][2] == pytest.approx(12.0, rel=1e-6)
    assert nastran.mass_normalization(d["generalized_mass"]).endswith("(not mass-normalized)")
    assert nastran.modal_data(f06, bdf, drop_rigid=True)["mode_names"] == ["mode_3"]
    assert nastran.modal_data(f06, bdf, frequency_range_hz=(1.0, 20.0))["mode_names"] == ["mode_3"]
    assert nastran.modal_data(f06, bdf, mode_numbers=[2, 3])["mode_names"] == ["mode_2", "mode_3"]
    lam[0] = -(2 * np.pi * 3.0) ** 2
    write_f06(tmp_path / "bad.f06", [1, 2, 3], lam, [2.0, 3.0, 1.5], ids, vec)
    with pytest.raises(nastran.NastranError, match="negative eigenvalue"):
        nastran.modal_data(nastran.read_f06(tmp_path / "bad.f06"), bdf)


def test_unsupported_frames_and_bad_cards_are_named(tmp_path):
    (tmp_path / "c.bdf").write_text("BEGIN BULK\nCORD2C,4,0,0.,0.,0.,0.,0.,1.\n,1.,0.,0.\nGRID,1,4,1.,0.,0.\n"
                                    "ENDDATA\n")
    with pytest.raises(nastran.NastranError, match=r"c\.bdf: line 2: coordinate system 4 is a CORD2C"):
        nastran.frames(nastran.read_bdf(tmp_path / "c.bdf"), [4])
    (tmp_path / "cyc.bdf").write_text("CORD2R,1,2,0.,0.,0.,0.,0.,1.\n,1.,0.,0.\nCORD2R,2,1,0.,0.,0.,0.,0.,1.\n"
                                      ",1.,0.,0.\nGRID,1,1,1.,0.,0.\n")
    with pytest.raises(nastran.NastranError, match="cycle"):
        nastran.frames(nastran.read_bdf(tmp_path / "cyc.bdf"), [1])
    (tmp_path / "x.bdf").write_text("GRID,1,,1.,abc,0.\n")
    with pytest.raises(nastran.NastranError, match=r"line 1: a field of the GRID card is not a number"):
        nastran.read_bdf(tmp_path / "x.bdf")


# ----------------------------------------------------------------------------- import-modes


def test_import_modes_writes_the_neutral_file_and_says_what_it_found(goland_nastran, tmp_path, capsys):
    g = goland_nastran
    out = tmp_path / "g.npz"
    code, stdout, err = run_cli(["import-modes", g["f06"], g["bdf"], "-o", out], capsys)
    assert code == 0, err
    m = read_modal_file(out)
    np.testing.assert_allclose(m.frequencies_hz, g["ref"].frequencies_hz, rtol=1e-6)
    assert f"nodes: {g['ref'].node_ids.size}" in stdout and "generalized masses" in stdout
    assert "not mass-normalized" in stdout and "skipped 4 rows of scalar" in stdout
    code, stdout, _ = run_cli(["import-modes", g["f06"], g["bdf"], "-o", tmp_path / "s.json", "--modes", "3,5-6",
                               "--units", "mm-t-s"], capsys)
    s = read_modal_file(tmp_path / "s.json")
    assert code == 0 and s.mode_names == ("mode_3", "mode_5", "mode_6")
    np.testing.assert_allclose(s.node_xyz, g["ref"].node_xyz * 1e-3, atol=1e-5 * 1e-3 * g["ref"].node_xyz.max())
    code, stdout, _ = run_cli(["import-modes", tmp_path / "s.json", "-o", tmp_path / "s2.csv",
                               "--frequency-range", "0", str(s.frequencies_hz[1] * 1.001)], capsys)
    assert code == 0 and read_modal_file(tmp_path / "s2.csv").mode_names == ("mode_3", "mode_5")


def _cli_error(args, capsys):
    code, _out, err = run_cli(["import-modes", *args], capsys)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    return code, lines


def test_import_modes_bad_files_and_arguments_fail_in_one_line(goland_nastran, tmp_path, capsys):
    g = goland_nastran
    text = g["f06"].read_text()
    lines = text.splitlines()
    rows = [k for k, ln in enumerate(lines) if ln[1:].split()[1:2] == ["G"]]
    variants = {
        "truncated.f06": ("\n".join(lines[: rows[-1]]) + "\n" + lines[rows[-1]][:40], "truncated"),
        "short.f06": ("\n".join(lines[: rows[-1]]), "grid points"),
        "nan.f06": (text.replace(lines[rows[5]], lines[rows[5]][:-13] + "          NaN"), "not finite"),
        "noeig.f06": ("\n".join(ln for ln in lines if "E I G E N V A L U E S" not in ln), "REAL EIGENVALUES"),
    }
    # a mode with zero generalized mass: the first row's mass column
    eig = next(k for k, ln in enumerate(lines) if ln.startswith(" ") and ln.split()[:2] == ["3", "1"])
    parts = lines[eig].split()
    zero = lines[eig].replace(parts[5], "0.000000E+00")
    variants["zero_mass.f06"] = ("\n".join(lines[:eig] + [zero] + lines[eig + 1:]), "generalized mass 0")
    out = tmp_path / "never.npz"
    for name, (body, message) in variants.items():
        (tmp_path / name).write_text(body + "\n")
        code, err = _cli_error([tmp_path / name, g["bdf"], "-o", out], capsys)
        assert code == 2 and len(err) == 1 and message in err[0] and name in err[0], (name, err)
        assert not out.exists() and not list(tmp_path.glob(".never*"))
    for args, message in [([g["f06"], "-o", out], "give one .f06 and one bulk data"),
                          ([g["f06"], g["bdf"], "-o", tmp_path / "m.txt"], "must end in .npz"),
                          ([tmp_path / "nope.f06", g["bdf"], "-o", out], "not found"),
                          ([g["f06"], g["bdf"], "-o", out, "--units", "furlongs"], "--units must be one of"),
                          ([g["f06"], g["bdf"], "-o", out, "--modes", "3,x"], "--modes"),
                          ([g["f06"], g["bdf"], "-o", out, "--modes", "1"], "mode 1 is not among"),
                          ([g["f06"], g["bdf"], "-o", out, "--axes", "x,y,-z"], "--axes"),
                          ([g["f06"], g["bdf"], "-o", tmp_path / "nodir" / "x" / "m.npz"], None),
                          ([g["f06"], g["bdf"], "-o", out, "--frequency-range", "5", "1"], "--frequency-range")]:
        code, err = _cli_error(args, capsys)
        if message is None:                     # a missing output folder is created
            assert code == 0, err
            continue
        assert code == 2 and len(err) == 1 and message in err[0], (args, err)
        assert not out.exists()


def test_nastran_signs_reach_the_aerodynamic_slope(tmp_path):
    """A rigid pitch written as NASTRAN would (z = -(x - x0) theta, R2 = theta: nose up, right-handed
    about +y) reaches the aerodynamics with dh/dx = -R_y / s from the rotations equal to the
    translations' own slope; and a z-down model read with --axes=-x,y,-z gives the same shape."""
    from structures.fe_modes import FEStructure, SplineSpec, write_modal_file

    rng = np.random.default_rng(3)
    n, theta, x0 = 12, 0.02, 0.5
    xyz = np.column_stack([rng.uniform(0, 2, n), rng.uniform(0, 3, n), np.zeros(n)])
    vec = np.zeros((1, n, 6))
    vec[0, :, 2] = -(xyz[:, 0] - x0) * theta
    vec[0, :, 4] = theta
    ids = np.arange(1, n + 1)
    write_f06(tmp_path / "p.f06", [1], [(2 * np.pi * 3.0) ** 2], [1.0], ids, vec)
    write_bdf(tmp_path / "p.bdf", ids, xyz, [0] * n, [0] * n, {})
    # the same model in a basic frame with x forward and z down
    flip = np.diag([-1.0, 1.0, -1.0])
    vec_d = vec.copy()
    vec_d[0, :, :3] = vec[0, :, :3] @ flip
    vec_d[0, :, 3:] = vec[0, :, 3:] @ flip
    write_f06(tmp_path / "d.f06", [1], [(2 * np.pi * 3.0) ** 2], [1.0], ids, vec_d)
    write_bdf(tmp_path / "d.bdf", ids, xyz @ flip, [0] * n, [0] * n, {})
    slopes = []
    for stem, axes in (("p", ("x", "y", "z")), ("d", ("-x", "y", "-z"))):
        d = nastran.modal_data(nastran.read_f06(tmp_path / f"{stem}.f06"), nastran.read_bdf(tmp_path / f"{stem}.bdf"),
                               axes=axes)
        path = write_modal_file(tmp_path / f"{stem}.npz", **d)
        modal = read_modal_file(path)
        for slope in ("rotations", "spline"):
            fe = FEStructure(modal=modal, splines=(SplineSpec(slope=slope),), reference_length_m=1.0, semispan=3.0)
            mode = fe.modal_model().shapes[0]
            xe, eta = rng.uniform(0.2, 1.8, 20), rng.uniform(0.1, 0.9, 20)
            slopes.append(mode.slope(xe, eta))
            s = np.max(np.abs(d["shapes"][0, :, 2]))             # h = z / s, the largest |z| made +1
            sign = np.sign(d["shapes"][0, np.argmax(np.abs(d["shapes"][0, :, 2])), 2])
            # E13.6 prints 7 digits: 1e-5 of h (order 1) and of the slope
            np.testing.assert_allclose(mode.value(xe, eta), -(xe - x0) * theta / (sign * s), atol=1e-5)
    for other in slopes[1:]:
        np.testing.assert_allclose(other, slopes[0], atol=1e-5 * np.abs(slopes[0]).max())
    assert np.all(slopes[0] != 0)
