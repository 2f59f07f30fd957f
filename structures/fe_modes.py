"""Finite-element modes from a neutral modal file, splined onto the aerodynamic grid.

The file (``.npz``, or ``.json`` / ``.csv`` for small hand-written models; docs/cases.md
"The neutral modal file") holds the nodes, the mode shapes per unit modal coordinate, the natural
frequencies and the generalized masses of a half model. ``read_modal_file`` checks it and converts
it to SI; ``FEStructure.modal_model`` splines the z translations (and rotations) onto the
aerodynamic shapes h_n (``structures.splines``) and returns the ModalModel the other kinds return:

    h_n = z_n / (L s_n),   s_n = max_nodes |z_n| / L (sign: the largest value positive),
    M_nn = M_gen,n / s_n^2,   K_nn = K_gen,n / s_n^2 (K_gen = (2 pi f)^2 M_gen when not given),
    C_nn = 2 zeta_n omega_n M_nn,

so that z = L sum h_n q_n with q_n = s_n q_fe,n.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, replace
from functools import cached_property
from pathlib import Path

import numpy as np

from aero.modes import PiecewiseMode

from .modal import ModalModel, StructureError
from .splines import BeamSpline, InfinitePlateSpline, RotationSlope, SLOPES

#: Consistent unit sets: name -> (metres per length unit, kilograms per mass unit).
UNITS = {"SI": (1.0, 1.0),                      # m, kg, s, N
         "mm-t-s": (1e-3, 1e3),                 # mm, tonne, s, N (NASTRAN's usual metric set)
         "in-lbf-s": (0.0254, 4.4482216152605 / 0.0254)}   # in, lbf s^2/in, s, lbf
#: |K_gen - (2 pi f)^2 M_gen| <= KGEN_RTOL max(K_gen, (2 pi f)^2 M_gen) when both are given.
KGEN_RTOL = 1e-3
#: Two nodes closer than this fraction of the reference chord (2 L) are duplicates.
DUPLICATE_RTOL = 1e-6
SPLINE_KINDS = ("surface", "beam")
REQUIRED = ("units", "node_ids", "node_xyz", "shapes", "frequencies_hz", "generalized_mass")
OPTIONAL = ("generalized_stiffness", "damping_ratios", "mode_names", "symmetry", "mode_numbers")


class ModalFileError(StructureError):
    """A neutral modal file that cannot be read or breaks a rule; one line naming the file and the field."""


@dataclass(frozen=True, eq=False)
class ModalFile:
    """The content of a neutral modal file, in SI.

    Attributes
    ----------
    file : str
    node_ids : ndarray, shape (n_nodes,), int
    node_xyz : ndarray, shape (n_nodes, 3)
        Aircraft frame [m]: x downstream, y to starboard, z up.
    shapes : ndarray, shape (n_modes, n_nodes, 3 or 6)
        Translations [m] (and rotations [rad]) per unit modal coordinate.
    frequencies_hz, generalized_mass, generalized_stiffness, damping_ratios : ndarray, shape (n_modes,)
        [Hz], [kg m^2], [N m] (from f and M_gen when not given), [-] (zeros when not given).
    mode_names : tuple of str
    symmetry : int or None
        +1 symmetric, -1 antisymmetric half model (None: not stated).
    units : str
        The file's unit set (a key of ``UNITS``), already converted.
    mode_numbers : ndarray, shape (n_modes,), int
        The FE model's mode numbers (``mode_numbers`` of the file; default 1, 2, ...), which
        ``structure.mode_numbers`` selects by.
    """

    file: str
    node_ids: np.ndarray
    node_xyz: np.ndarray
    shapes: np.ndarray
    frequencies_hz: np.ndarray
    generalized_mass: np.ndarray
    generalized_stiffness: np.ndarray
    damping_ratios: np.ndarray
    mode_names: tuple
    symmetry: int | None
    units: str
    mode_numbers: np.ndarray = None

    @property
    def n_modes(self) -> int:
        return self.shapes.shape[0]

    @property
    def has_rotations(self) -> bool:
        return self.shapes.shape[2] == 6


def _load_raw(path: Path) -> dict:
    name = str(path)
    suffix = path.suffix.lower()
    if suffix not in (".npz", ".json", ".csv"):
        raise ModalFileError(f"{name}: `file` must end in .npz, .json or .csv, got {path.suffix!r}")
    try:
        if suffix == ".csv":
            return _read_csv(path.read_text(encoding="utf-8"))
        if suffix == ".npz":
            with np.load(path, allow_pickle=False) as data:
                return {k: data[k] for k in data.files}
        raw = json.loads(path.read_text(encoding="utf-8"))
        if not isinstance(raw, dict):
            raise ValueError("the top level is not an object")
        return raw
    except FileNotFoundError:
        raise ModalFileError(f"{name}: `file` not found") from None
    except Exception as exc:        # zipfile.BadZipFile, EOFError, OSError, ValueError, JSONDecodeError, ...
        raise ModalFileError(f"{name}: cannot be read (truncated or not a modal file): "
                             f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}") from None


_COMPONENTS = ("T1", "T2", "T3", "R1", "R2", "R3")


def _read_csv(text: str) -> dict:
    """The CSV layout: ``# key = v1, v2, ...`` lines for the per-file and per-mode keys, then a
    table with a header ``node_id, x, y, z, T1_1, T2_1, T3_1[, R1_1, R2_1, R3_1], T1_2, ...``
    (component, underscore, 1-based mode number) and one row per node."""
    raw, rows = {}, []
    for line in text.splitlines():
        if line.startswith("#"):
            key, sep, value = line[1:].partition("=")
            if not sep:
                continue
            items = [v.strip() for v in value.split(",")]
            key = key.strip()
            if key in ("units", "symmetry"):
                raw[key] = items[0]
            elif key == "mode_names":
                raw[key] = items
            else:
                raw[key] = [float(v) for v in items]
        elif line.strip():
            rows.append([v.strip() for v in line.split(",")])
    if not rows:
        raise ValueError("no node table")
    header, body = rows[0], rows[1:]
    if header[:4] != ["node_id", "x", "y", "z"]:
        raise ValueError(f"the table's header must start with node_id, x, y, z, got {', '.join(header[:4])}")
    if any(len(r) != len(header) for r in body):
        raise ValueError(f"every row needs {len(header)} values (a truncated line?)")
    table = np.array([[float(v) for v in r] for r in body]).reshape(len(body), len(header))
    cols = header[4:]
    n_comp = 6 if "R1_1" in cols else 3
    n_modes = len(cols) // n_comp
    expect = [f"{c}_{k + 1}" for k in range(n_modes) for c in _COMPONENTS[:n_comp]]
    if cols != expect:
        raise ValueError(f"the shape columns must be {', '.join(expect[:n_comp])}, ... per mode")
    raw["node_ids"] = table[:, 0]
    raw["node_xyz"] = table[:, 1:4]
    raw["shapes"] = table[:, 4:].reshape(len(body), n_modes, n_comp).transpose(1, 0, 2)
    return raw


def _array(raw, key, name, ndim, dtype=float):
    try:
        arr = np.asarray(raw[key], dtype=dtype)
    except (ValueError, TypeError):
        raise ModalFileError(f"{name}: `{key}` must be a regular array of numbers") from None
    if arr.ndim != ndim:
        raise ModalFileError(f"{name}: `{key}` must have {ndim} dimension(s), got shape {arr.shape}")
    if dtype is float and not np.all(np.isfinite(arr)):
        raise ModalFileError(f"{name}: `{key}` must hold finite numbers (found NaN or inf)")
    return arr


def read_modal_file(path, reference_chord_m: float | None = None) -> ModalFile:
    """Read and check a neutral modal file (.npz or .json), converting it to SI.

    Parameters
    ----------
    path : str or Path
    reference_chord_m : float, optional
        The duplicate-node tolerance is ``DUPLICATE_RTOL`` times this length [m] (default: the
        nodes' extent).

    Raises
    ------
    ModalFileError
        One line naming the file and the field: unreadable/truncated, missing key, unknown units,
        non-finite numbers, inconsistent shapes, M_gen <= 0, K_gen far from (2 pi f)^2 M_gen,
        duplicate node ids or positions.
    """
    path = Path(path)
    name = str(path)
    raw = _load_raw(path)
    for key in REQUIRED:
        if key not in raw:
            raise ModalFileError(f"{name}: `{key}` is missing (required: {', '.join(REQUIRED)})")
    unknown = sorted(set(raw) - set(REQUIRED) - set(OPTIONAL))
    if unknown:
        raise ModalFileError(f"{name}: `{unknown[0]}` is not a key of the modal file "
                             f"(keys: {', '.join(REQUIRED + OPTIONAL)})")
    units = str(np.asarray(raw["units"]).item()) if np.asarray(raw["units"]).ndim == 0 else None
    if units not in UNITS:
        raise ModalFileError(f"{name}: `units` must be one of {', '.join(map(repr, UNITS))}, got {raw['units']!r}")
    ids = _array(raw, "node_ids", name, 1)
    if np.any(ids != np.round(ids)):
        raise ModalFileError(f"{name}: `node_ids` must be integers")
    ids = ids.astype(np.int64)
    xyz = _array(raw, "node_xyz", name, 2)
    shapes = _array(raw, "shapes", name, 3)
    f = _array(raw, "frequencies_hz", name, 1)
    mgen = _array(raw, "generalized_mass", name, 1)
    n_nodes, n_modes = ids.size, f.size
    if n_modes == 0 or n_nodes == 0:
        raise ModalFileError(f"{name}: `shapes` must hold at least one mode and one node")
    if xyz.shape != (n_nodes, 3):
        raise ModalFileError(f"{name}: `node_xyz` must have shape ({n_nodes}, 3) (one row per node id), "
                             f"got {xyz.shape}")
    if shapes.shape[:2] != (n_modes, n_nodes) or shapes.shape[2] not in (3, 6):
        raise ModalFileError(f"{name}: `shapes` must have shape ({n_modes}, {n_nodes}, 3 or 6) "
                             f"(modes x nodes x components), got {shapes.shape}")
    if mgen.shape != (n_modes,):
        raise ModalFileError(f"{name}: `generalized_mass` must hold {n_modes} numbers (one per mode), got {mgen.size}")
    if np.any(mgen <= 0):
        k = int(np.argmax(mgen <= 0))
        raise ModalFileError(f"{name}: `generalized_mass` must be > 0, got {mgen[k]:g} for mode {k + 1}")
    if np.any(f < 0):
        raise ModalFileError(f"{name}: `frequencies_hz` must be >= 0, got {f.min():g}")
    lf, mf = UNITS[units]
    xyz, shapes = xyz * lf, shapes.copy()
    shapes[:, :, :3] *= lf
    mgen = mgen * mf * lf**2
    w2m = (2 * np.pi * f) ** 2 * mgen
    if "generalized_stiffness" in raw:
        kgen = _array(raw, "generalized_stiffness", name, 1)
        if kgen.shape != (n_modes,):
            raise ModalFileError(f"{name}: `generalized_stiffness` must hold {n_modes} numbers, got {kgen.size}")
        kgen = kgen * mf * lf**2
        scale = np.maximum(np.maximum(np.abs(kgen), w2m), 1e-12 * max(w2m.max(), 1e-300))
        err = np.abs(kgen - w2m) / scale
        if np.any(err > KGEN_RTOL):
            k = int(np.argmax(err))
            raise ModalFileError(f"{name}: `generalized_stiffness` of mode {k + 1} differs from (2 pi f)^2 M_gen by "
                                 f"{100 * err[k]:.3g} % (allowed {100 * KGEN_RTOL:g} %)")
    else:
        kgen = w2m
    zeta = np.zeros(n_modes)
    if "damping_ratios" in raw:
        zeta = _array(raw, "damping_ratios", name, 1)
        if zeta.shape != (n_modes,) or np.any(zeta < 0):
            raise ModalFileError(f"{name}: `damping_ratios` must hold {n_modes} numbers >= 0")
    names = tuple(f"mode_{k + 1}" for k in range(n_modes))
    if "mode_names" in raw:
        names = tuple(str(v) for v in np.asarray(raw["mode_names"]).ravel())
        if len(names) != n_modes or len(set(names)) != n_modes:
            raise ModalFileError(f"{name}: `mode_names` must hold {n_modes} distinct names")
    numbers = np.arange(1, n_modes + 1)
    if "mode_numbers" in raw:
        numbers = _array(raw, "mode_numbers", name, 1)
        if numbers.shape != (n_modes,) or np.any(numbers != np.round(numbers)) or np.unique(numbers).size != n_modes:
            raise ModalFileError(f"{name}: `mode_numbers` must hold {n_modes} distinct integers (one per mode)")
        numbers = numbers.astype(np.int64)
    symmetry = None
    if "symmetry" in raw:
        s = np.asarray(raw["symmetry"]).item()
        symmetry = {"symmetric": 1, "antisymmetric": -1, 1: 1, -1: -1}.get(s)
        if symmetry is None:
            raise ModalFileError(f"{name}: `symmetry` must be 1 (\"symmetric\") or -1 (\"antisymmetric\"), got {s!r}")
    if np.unique(ids).size != n_nodes:
        u, c = np.unique(ids, return_counts=True)
        raise ModalFileError(f"{name}: `node_ids` must be unique, node {u[c > 1][0]} appears {c.max()} times")
    tol = DUPLICATE_RTOL * (reference_chord_m or max(np.ptp(xyz, axis=0).max(), 1e-300))
    from scipy.spatial import cKDTree

    pairs = cKDTree(xyz).query_pairs(tol, output_type="ndarray")
    if len(pairs):
        a, b = pairs[0]
        raise ModalFileError(f"{name}: `node_xyz`: nodes {ids[a]} and {ids[b]} coincide (closer than {tol:.3g} m, "
                             f"{DUPLICATE_RTOL:g} of the reference chord)")
    return ModalFile(file=name, node_ids=ids, node_xyz=xyz, shapes=shapes, frequencies_hz=f, generalized_mass=mgen,
                     generalized_stiffness=kgen, damping_ratios=zeta, mode_names=names, symmetry=symmetry, units=units,
                     mode_numbers=numbers)


def select_modes(modal: ModalFile, mode_numbers=None, frequency_range_hz=None) -> ModalFile:
    """The modes of ``modal`` whose ``mode_numbers`` are listed and whose frequency lies in
    ``frequency_range_hz`` = (low, high) [Hz] (None: no condition), in the file's order.

    Truncating the modal basis gives the flutter of the reduced model: the dropped modes take part
    neither in the dynamics nor as static (residual) flexibility (docs/structures.md section 7).

    Raises
    ------
    ModalFileError
        A listed number that is not in the file, or a selection that keeps no mode.
    """
    keep = np.ones(modal.n_modes, bool)
    if mode_numbers is not None:
        missing = sorted(set(int(v) for v in mode_numbers) - set(modal.mode_numbers.tolist()))
        if missing:
            raise ModalFileError(f"{modal.file}: mode number {missing[0]} is not in the file (its modes: "
                                 f"{', '.join(map(str, modal.mode_numbers[:12]))}{' ...' if modal.n_modes > 12 else ''})")
        keep &= np.isin(modal.mode_numbers, np.asarray(list(mode_numbers), int))
    if frequency_range_hz is not None:
        lo, hi = frequency_range_hz
        keep &= (modal.frequencies_hz >= lo) & (modal.frequencies_hz <= hi)
    if not keep.any():
        raise ModalFileError(f"{modal.file}: the mode selection keeps no mode (frequencies "
                             f"{modal.frequencies_hz.min():.4g} .. {modal.frequencies_hz.max():.4g} Hz)")
    k = np.flatnonzero(keep)
    return replace(modal, shapes=modal.shapes[k], frequencies_hz=modal.frequencies_hz[k],
                   generalized_mass=modal.generalized_mass[k], generalized_stiffness=modal.generalized_stiffness[k],
                   damping_ratios=modal.damping_ratios[k], mode_names=tuple(modal.mode_names[i] for i in k),
                   mode_numbers=modal.mode_numbers[k])


def write_modal_file(path, *, units, node_ids, node_xyz, shapes, frequencies_hz, generalized_mass, **optional):
    """Write a neutral modal file (.npz, .json or .csv by the suffix); keys as ``read_modal_file``."""
    path = Path(path)
    data = dict(units=units, node_ids=np.asarray(node_ids), node_xyz=np.asarray(node_xyz, float),
                shapes=np.asarray(shapes, float), frequencies_hz=np.asarray(frequencies_hz, float),
                generalized_mass=np.asarray(generalized_mass, float))
    for key, value in optional.items():
        if key not in OPTIONAL:
            raise ValueError(f"`{key}` is not a key of the modal file")
        data[key] = value if isinstance(value, str) else np.asarray(value)
    if path.suffix.lower() == ".json":
        path.write_text(json.dumps({k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in data.items()}))
    elif path.suffix.lower() == ".csv":
        sh = data["shapes"]
        n_comp = sh.shape[2]
        lines = [f"# {k} = " + (v if isinstance(v, str) else ", ".join(str(x) if isinstance(x, str) else repr(x)
                                                         for x in np.atleast_1d(v).tolist()))
                 for k, v in data.items() if k not in ("node_ids", "node_xyz", "shapes")]
        lines.append(", ".join(["node_id", "x", "y", "z"] + [f"{c}_{k + 1}" for k in range(sh.shape[0])
                                                             for c in _COMPONENTS[:n_comp]]))
        for i, nid in enumerate(data["node_ids"]):
            lines.append(", ".join([str(int(nid))] + [repr(float(v)) for v in data["node_xyz"][i]]
                                   + [repr(float(v)) for v in sh[:, i, :].ravel()]))
        path.write_text("\n".join(lines) + "\n")
    else:
        np.savez(path, **data)
    return path


@dataclass(frozen=True)
class SplineSpec:
    """One spline of ``[[structure.splines]]``.

    kind : "surface" (infinite plate) or "beam"; region : "wing" or a control surface;
    nodes : node ids, or () for a box or the nodes no other spline names; box : (x_min, x_max,
    y_min, y_max) [m] in the aircraft frame, or None; flexibility : attachment flexibility [L^2]
    (surface); slope : "spline" or "rotations" (None: rotations when the file has them for a beam,
    the spline's derivative for a surface).
    """

    kind: str = "surface"
    region: str = "wing"
    nodes: tuple = ()
    box: tuple | None = None
    flexibility: float = 0.0
    slope: str | None = None


@dataclass(frozen=True, eq=False)
class SplinedMode:
    """One FE mode on the aerodynamic grid: h = spline(x, eta b) (column ``column``)."""

    name: str
    spline: object
    column: int
    semispan: float
    region: str = "wing"

    def value(self, x, eta):
        x, eta = np.broadcast_arrays(np.asarray(x, float), np.asarray(eta, float))
        return self.spline.value(x.ravel(), eta.ravel() * self.semispan, [self.column])[:, 0].reshape(x.shape)

    def slope(self, x, eta):
        x, eta = np.broadcast_arrays(np.asarray(x, float), np.asarray(eta, float))
        return self.spline.slope(x.ravel(), eta.ravel() * self.semispan, [self.column])[:, 0].reshape(x.shape)


@dataclass(frozen=True, eq=False)
class FEStructure:
    """FE modes of a modal file with the splines that carry them onto a planform.

    Parameters
    ----------
    modal : ModalFile
    splines : tuple of SplineSpec
        One per region; a "wing" spline is required.
    reference_length_m : float
        L [m]; node positions are taken relative to ``origin_m`` (the root leading edge).
    semispan : float
        b [L] of the planform.
    origin_m : (float, float, float)
        The root leading edge in the aircraft frame [m].
    label : str
        Named in errors (the case file's field).
    """

    modal: ModalFile
    splines: tuple
    reference_length_m: float
    semispan: float
    origin_m: tuple = (0.0, 0.0, 0.0)
    label: str = "structure.splines"

    def node_sets(self) -> list:
        """Indices of the nodes of each spline (ids, box, or every node no other spline names)."""
        m = self.modal
        pos = {int(i): k for k, i in enumerate(m.node_ids)}
        sets, claimed = [], np.zeros(m.node_ids.size, bool)
        for k, sp in enumerate(self.splines):
            if sp.nodes:
                missing = [i for i in sp.nodes if int(i) not in pos]
                if missing:
                    raise StructureError(f"`{self.label}[{k}].nodes`: node {missing[0]} is not in {m.file}")
                idx = np.array([pos[int(i)] for i in sp.nodes])
            elif sp.box is not None:
                x0, x1, y0, y1 = sp.box
                x, y = m.node_xyz[:, 0], m.node_xyz[:, 1]
                idx = np.flatnonzero((x >= x0) & (x <= x1) & (y >= y0) & (y <= y1))
            else:
                idx = None
            if idx is not None:
                claimed[idx] = True
            sets.append(idx)
        rest = np.flatnonzero(~claimed)
        return [rest if idx is None else idx for idx in sets]

    def node_shapes(self) -> tuple:
        """(x, y, h) of the FE nodes for figures: positions [m] from ``origin_m`` in the aircraft
        frame, and each mode's h = z / (L s_n) there (nodes x modes; the values the splines fit)."""
        m, L = self.modal, self.reference_length_m
        rel = m.node_xyz - np.asarray(self.origin_m, float)
        z = m.shapes[:, :, 2].T / L
        big = z[np.argmax(np.abs(z), axis=0), np.arange(m.n_modes)]
        return rel[:, 0], rel[:, 1], z / np.where(big != 0, big, 1.0)

    @property
    def n_modes(self) -> int:
        """The number of modes of the file (after the case's selection)."""
        return self.modal.n_modes

    def modal_model(self) -> ModalModel:
        """The splined ModalModel (fitted once, then reused)."""
        return self._modal_model

    @cached_property
    def _modal_model(self) -> ModalModel:
        m, L = self.modal, self.reference_length_m
        rel = (m.node_xyz - np.asarray(self.origin_m, float)) / L                     # [L]
        z = m.shapes[:, :, 2].T / L                                                   # (nodes, modes) [L]
        big = z[np.argmax(np.abs(z), axis=0), np.arange(m.n_modes)]
        if np.any(big == 0):
            k = int(np.argmax(big == 0))
            raise StructureError(f"{m.file}: `shapes`: mode {k + 1} has no z translation at any node")
        h = z / big
        # rotations: dh/dy = R_x / big, dh/dx = -R_y / big (x, y in L, h = z / (L big))
        rot = m.shapes[:, :, 3:5].transpose(1, 0, 2) / big[None, :, None] if m.has_rotations else None
        parts = []
        for k, (sp, idx) in enumerate(zip(self.splines, self.node_sets())):
            label = f"{m.file}: `{self.label}[{k}]` ({sp.kind}, region {sp.region!r})"
            if idx.size == 0:
                what = "`box` must contain" if sp.box is not None else "must name"
                raise StructureError(f"{label}: {what} at least one node of the file (it names none)")
            x, y = rel[idx, 0], rel[idx, 1]
            slope = sp.slope or ("rotations" if (sp.kind == "beam" and m.has_rotations) else "spline")
            if slope == "rotations" and not m.has_rotations:
                raise StructureError(f"{label}: `slope = \"rotations\"` needs shapes with 6 components "
                                     f"(the file has translations only)")
            rx = rot[idx, :, 0] if rot is not None else None
            ry = rot[idx, :, 1] if rot is not None else None
            if sp.kind == "beam":
                spline = BeamSpline(x, y, h[idx], rx, ry, slope=slope, label=label)
            elif slope == "rotations":
                spline = RotationSlope(x, y, h[idx], ry, sp.flexibility, label=label)
            else:
                spline = InfinitePlateSpline(x, y, h[idx], sp.flexibility, label=label)
            parts.append((sp.region, spline))
        shapes = []
        for n, name in enumerate(m.mode_names):
            pieces = tuple((region, SplinedMode(name, spline, n, self.semispan)) for region, spline in parts)
            shapes.append(pieces[0][1] if len(pieces) == 1 else PiecewiseMode(name, pieces))
        s2 = big**2
        M, K = m.generalized_mass / s2, m.generalized_stiffness / s2
        C = 2.0 * m.damping_ratios * 2 * np.pi * m.frequencies_hz * M
        return ModalModel(M=np.diag(M), K=np.diag(K), C=np.diag(C), names=m.mode_names, shapes=tuple(shapes),
                          reference_length_m=L,
                          description=f"FE modes of {Path(m.file).name} ({m.n_modes} modes, {m.node_ids.size} nodes, "
                                      f"units {m.units}), splined: "
                                      + ", ".join(f"{sp.kind} on {sp.region}" for sp in self.splines))


__all__ = ["UNITS", "KGEN_RTOL", "DUPLICATE_RTOL", "SPLINE_KINDS", "SLOPES", "ModalFile", "ModalFileError",
           "read_modal_file", "write_modal_file", "select_modes", "SplineSpec", "SplinedMode", "FEStructure"]
