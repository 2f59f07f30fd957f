"""NASTRAN normal modes from an OP2 and its bulk data through pyNastran (the optional extra
``[nastran]``: ``pip install "flutter-analysis[nastran]"``, pyNastran >= 1.4.1; docs/structures.md
section 7).

pyNastran reads the binary results (the LAMA eigenvalue table and the OUGV1 eigenvectors, in
each grid's CD frame) and the bulk data (every coordinate card; node positions come out in the
basic frame). ``from_pynastran`` turns its objects into the ``F06Modes`` and ``BdfGrids`` of
``structures.nastran``, so the frames, the selection, the rigid-body modes and the checks are the
f06 path's (``structures.nastran.modal_data``). Only rectangular CD frames are accepted (the
eigenvectors of a cylindrical or spherical CD frame depend on the position).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .nastran import BdfGrids, F06Modes, NastranError

#: pyNastran's grid types in ``node_gridtype``: 1 grid, 2 scalar point, 7 extra point.
GRID_TYPE = 1


def _require():
    try:
        import pyNastran  # noqa: F401
    except ImportError:
        raise NastranError("reading an .op2 needs pyNastran: pip install \"flutter-analysis[nastran]\" "
                           "(or convert the f06 listing, which needs nothing else)") from None


def from_pynastran(eigenvectors, eigenvalues, model, op2_file="<op2>", bdf_file="<bdf>") -> tuple:
    """(F06Modes, BdfGrids) from pyNastran objects.

    Parameters
    ----------
    eigenvectors : pyNastran RealEigenvectorArray
        ``data`` (n_modes, n_points, 6), ``node_gridtype`` (n_points, 2), ``modes``.
    eigenvalues : pyNastran RealEigenvalues
        ``mode``, ``extraction_order``, ``eigenvalues``, ``radians``, ``cycles``,
        ``generalized_mass``, ``generalized_stiffness``.
    model : pyNastran BDF
        With ``nodes`` and ``coords`` (cross-referenced).
    """
    data = np.asarray(eigenvectors.data, float)
    gt = np.asarray(eigenvectors.node_gridtype)
    grid = gt[:, 1] == GRID_TYPE
    modes = np.asarray(eigenvectors.modes, int).ravel()
    if data.ndim != 3 or data.shape[1:] != (gt.shape[0], 6) or modes.size != data.shape[0]:
        raise NastranError(f"{op2_file}: the eigenvector table has shape {data.shape} for {gt.shape[0]} points and "
                           f"{modes.size} modes (expected modes x points x 6)")
    if not np.all(np.isfinite(data)):
        raise NastranError(f"{op2_file}: the eigenvectors hold values that are not finite (NaN or inf)")
    ids = gt[grid, 0].astype(np.int64)
    vectors = {int(m): (ids, data[k][grid]) for k, m in enumerate(modes)}
    ev = eigenvalues
    table = [np.asarray(getattr(ev, key), float).ravel() for key in
             ("mode", "extraction_order", "eigenvalues", "radians", "cycles", "generalized_mass",
              "generalized_stiffness")]
    if len({t.size for t in table}) != 1 or not all(np.all(np.isfinite(t)) for t in table):
        raise NastranError(f"{op2_file}: the eigenvalue table (LAMA) is ragged or holds values that are not finite")
    f06 = F06Modes(file=str(op2_file), mode_numbers=table[0].astype(int), extraction_order=table[1].astype(int),
                   eigenvalues=table[2], radians=table[3], cycles=table[4], generalized_mass=table[5],
                   generalized_stiffness=table[6], vectors=vectors, skipped_scalar_rows=int((~grid).sum()))
    nids = np.array(sorted(model.nodes), dtype=np.int64)
    if nids.size == 0:
        raise NastranError(f"{bdf_file}: holds no GRID card")
    xyz = np.array([model.nodes[int(n)].get_position() for n in nids], float)
    cd = np.array([int(model.nodes[int(n)].Cd()) for n in nids], dtype=np.int64)
    coords = {}
    for cid in sorted(set(cd.tolist()) - {0}):
        c = model.coords[cid]
        if c.Type != "R":
            raise NastranError(f"{bdf_file}: coordinate system {cid} ({c.type}) is a CD frame of some grids; only "
                               f"rectangular frames are supported")
        o, beta = np.asarray(c.origin, float), np.asarray(c.beta(), float)    # beta rows: e_x, e_y, e_z (basic)
        coords[cid] = ("CORD2R", 0, list(o), list(o + beta[2]), list(o + beta[0]), 0)
    bdf = BdfGrids(file=str(bdf_file), ids=nids, xyz=xyz, cp=np.zeros(nids.size, np.int64), cd=cd, coords=coords)
    return f06, bdf


def read_op2(op2_path, bdf_path) -> tuple:
    """(F06Modes, BdfGrids) of the first subcase's real eigenvectors of an OP2 and its bulk data.

    Raises
    ------
    NastranError
        pyNastran missing, a file it cannot read, no eigenvectors or eigenvalue table.
    """
    _require()
    from pyNastran.bdf.bdf import BDF
    from pyNastran.op2.op2 import OP2

    op2_path, bdf_path = Path(op2_path), Path(bdf_path)
    try:
        op2 = OP2(debug=None, log=None)
        op2.read_op2(str(op2_path), build_dataframe=False)
    except Exception as exc:       # pyNastran raises many kinds for a bad file  # noqa: BLE001
        raise NastranError(f"{op2_path}: pyNastran cannot read it: {type(exc).__name__}: "
                           f"{str(exc).splitlines()[0] if str(exc) else ''}") from None
    if not op2.eigenvectors:
        raise NastranError(f"{op2_path}: holds no real eigenvectors (OUGV1): not a normal-modes run")
    if not op2.eigenvalues:
        raise NastranError(f"{op2_path}: holds no eigenvalue table (LAMA)")
    vec = op2.eigenvectors[sorted(op2.eigenvectors)[0]]
    ev = next(iter(op2.eigenvalues.values()))
    try:
        model = BDF(debug=None, log=None)
        model.read_bdf(str(bdf_path), xref=True)
    except Exception as exc:       # noqa: BLE001
        raise NastranError(f"{bdf_path}: pyNastran cannot read it: {type(exc).__name__}: "
                           f"{str(exc).splitlines()[0] if str(exc) else ''}") from None
    return from_pynastran(vec, ev, model, op2_path, bdf_path)


__all__ = ["GRID_TYPE", "from_pynastran", "read_op2"]
