"""The OP2 path through pyNastran (structures.nastran_op2, the optional extra [nastran]).

Skipped when pyNastran is not installed (it needs numpy < 2; `.ci/run` runs this module in a
numpy-1.26 venv with `.[test,nastran]`). pyNastran 1.4.1's OP2 writer skips hand-built
eigenvector tables, so the conversion is tested from pyNastran's own objects built here: the
f06 fragment of tests/data as a RealEigenvectorArray, a RealEigenvalues table and a BDF model
(written and read back by pyNastran) must give what the numpy f06 + bdf reader gives.
"""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pyNastran")

from conftest import DATA, run_cli  # noqa: E402

from structures import nastran, nastran_op2  # noqa: E402


def _pynastran_fragment(tmp_path):
    from pyNastran.bdf.bdf import BDF
    from pyNastran.op2.tables.lama_eigenvalues.lama_objects import RealEigenvalues
    from pyNastran.op2.tables.oug.oug_eigenvectors import RealEigenvectorArray

    f06 = nastran.read_f06(DATA / "nastran_fragment.f06")
    ids = f06.vectors[1][0]
    data = np.stack([f06.vectors[m][1] for m in (1, 2)])
    data = np.concatenate([data, np.zeros((2, 1, 6))], axis=1)           # + scalar point 900
    data[:, -1, 0] = [1.25e-2, -3e-2]
    gt = np.column_stack([np.append(ids, 900), [1, 1, 1, 2]])
    vec = RealEigenvectorArray.add_modal_case("OUGV1", gt, data, 1, np.array([1, 2]), f06.eigenvalues, f06.cycles)
    ev = RealEigenvalues("SUBCASE 1", "LAMA", 2)
    for key in ("mode", "extraction_order", "eigenvalues", "radians", "cycles", "generalized_mass",
                "generalized_stiffness"):
        setattr(ev, key, np.asarray(getattr(f06, {"mode": "mode_numbers"}.get(key, key))))
    model = BDF(debug=None, log=None)
    model.add_cord2r(5, [1.0, 0.0, 0.0], [1.0, 0.0, 1.0], [1.0, 1.0, 0.0], rid=0)
    model.add_grid(101, [0.0, 0.0, 0.0])
    model.add_grid(102, [0.5, 0.0, 0.0], cd=5)
    model.add_grid(103, [1.0, 0.5, 0.0], cp=5)
    model.write_bdf(str(tmp_path / "p.bdf"))
    back = BDF(debug=None, log=None)
    back.read_bdf(str(tmp_path / "p.bdf"), xref=True)
    return vec, ev, back


def test_pynastran_objects_convert_as_the_f06_path(tmp_path):
    vec, ev, model = _pynastran_fragment(tmp_path)
    f06, bdf = nastran_op2.from_pynastran(vec, ev, model, "p.op2", tmp_path / "p.bdf")
    assert f06.skipped_scalar_rows == 1
    got = nastran.modal_data(f06, bdf)
    ref = nastran.modal_data(nastran.read_f06(DATA / "nastran_fragment.f06"),
                             nastran.read_bdf(DATA / "nastran_fragment.bdf"))
    for key in ("node_ids", "node_xyz", "shapes", "frequencies_hz", "generalized_mass", "generalized_stiffness"):
        np.testing.assert_allclose(got[key], ref[key], rtol=1e-12, atol=1e-14, err_msg=key)
    # and the numpy bdf reader reads pyNastran's own bulk data to the same basic positions
    mine = nastran.read_bdf(tmp_path / "p.bdf")
    xyz, _ = nastran.to_basic(mine, mine.ids, np.zeros((1, mine.ids.size, 6)))
    np.testing.assert_allclose(xyz, [model.nodes[int(i)].get_position() for i in mine.ids], atol=1e-12)


def test_a_cylindrical_cd_frame_is_refused(tmp_path):
    vec, ev, model = _pynastran_fragment(tmp_path)
    model.add_cord2c(8, [0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0])
    model.nodes[101].cd = 8
    model.cross_reference()
    with pytest.raises(nastran.NastranError, match="only rectangular"):
        nastran_op2.from_pynastran(vec, ev, model, "p.op2", "p.bdf")


def test_import_modes_op2_that_is_not_one_fails_in_one_line(tmp_path, capsys):
    (tmp_path / "bad.op2").write_bytes(b"\x00\x01not an op2 file")
    code = run_cli(["import-modes", tmp_path / "bad.op2", DATA / "nastran_fragment.bdf", "-o", tmp_path / "m.npz"],
                   capsys)
    lines = [ln for ln in code[2].splitlines() if ln.strip()]
    assert code[0] == 2 and len(lines) == 1 and "bad.op2" in lines[0], lines
    assert not (tmp_path / "m.npz").exists()
