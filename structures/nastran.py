"""NASTRAN normal modes (SOL 103) to the neutral modal file, with numpy only (docs/structures.md section 7).

* ``read_f06``: the REAL EIGENVALUES table (mode no., extraction order, eigenvalue, radians, cycles,
  generalized mass, generalized stiffness) and the REAL EIGENVECTOR NO. n blocks (POINT ID., TYPE,
  T1 T2 T3 R1 R2 R3) of an .f06 listing, across page headers ("1 ... PAGE n" and the repeated
  SUBCASE, EIGENVALUE =, CYCLES = and column-title lines), page breaks inside a block and a block
  continued on the next page. Scalar and extra points (TYPE S, E) are skipped and counted.
* ``read_bdf``: the GRID cards (small-field, large-field ``GRID*`` with its continuation, free-field
  comma format) and the CORD2R frames (origin A, z axis towards B, xz plane through C, all in the
  frame RID; RID chains resolved, cycles refused) of the bulk data; other coordinate cards
  (CORD1R, CORD2C, CORD2S, ...) are refused when a grid uses them.
* ``to_basic``: node positions (CP frame) and eigenvectors (CD frame) in the basic frame:
  x_basic = o_CP + R_CP x_CP, and both the translations and the small rotations of a mode
  u_basic = R_CD u_CD (rotations are axial vectors: a proper rotation maps them as vectors).
* ``modal_data``: the keys of ``structures.fe_modes.write_modal_file`` from an f06 and a bdf,
  with the mode selection and the axes of the aerodynamic frame.

Frames and signs: the aerodynamic frame is x downstream, y to starboard, z up, and R1, R2, R3 are
right-handed rotations about x, y, z, so that R_x = dz/dy and R_y = -dz/dx (R_y > 0 lifts the
leading edge), as ``structures.fe_modes`` and ``structures.splines`` assume. A model whose basic
frame differs is mapped by ``axes`` (e.g. ``("-x", "y", "-z")`` for x forward, z down), a signed
permutation with determinant +1 (a reflection would flip the rotations' sense).
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .fe_modes import ModalFileError

#: Modes with a frequency below this fraction of the highest are rigid-body modes (f = 0, K_gen = 0).
RIGID_RTOL = 1e-3
#: Generalized masses within this of 1 are reported as mass-normalized.
UNIT_MASS_RTOL = 1e-3
AXES = ("x", "y", "z")


class NastranError(ModalFileError):
    """An f06 or bdf that cannot be read or breaks a rule; one line naming the file, the line and the rule."""


# ------------------------------------------------------------------------------------------ f06


@dataclass(frozen=True, eq=False)
class F06Modes:
    """What an f06 holds of a normal-modes run (the model's units).

    Attributes
    ----------
    file : str
    mode_numbers, extraction_order : ndarray of int, shape (n_modes,)
    eigenvalues, radians, cycles, generalized_mass, generalized_stiffness : ndarray, shape (n_modes,)
        lambda = omega^2 [rad^2/s^2], omega [rad/s], f [Hz], M_gen, K_gen.
    vectors : dict
        mode number -> (grid ids, ndarray (n_grids, 6) T1 T2 T3 R1 R2 R3 in each grid's CD frame).
    skipped_scalar_rows : int
        Rows of scalar or extra points (TYPE S, E) left out.
    """

    file: str
    mode_numbers: np.ndarray
    extraction_order: np.ndarray
    eigenvalues: np.ndarray
    radians: np.ndarray
    cycles: np.ndarray
    generalized_mass: np.ndarray
    generalized_stiffness: np.ndarray
    vectors: dict
    skipped_scalar_rows: int = 0


_EIG_TITLE = "R E A L   E I G E N V A L U E S"
_VEC_TITLE = re.compile(r"R E A L\s+E I G E N V E C T O R\s+N O \.\s+(\d+)")
_SPACED_TITLE = re.compile(r"(?:\b[A-Z] ){4,}[A-Z]\b")      # "D I S P L A C E M E N T", any other table
_NEUTRAL = re.compile(r"^\s*(?:SUBCASE\b|EIGENVALUE\s*=|CYCLES\s*=|MODE\s+EXTRACTION|NO\.\s+ORDER|POINT\s+ID\.|"
                      r"\(?\s*AFTER AUGMENTATION|\*\*\*)")


def _float(token: str) -> float:
    t = token.upper().replace("D", "E")
    return float(t)


def read_f06(path) -> F06Modes:
    """Read the eigenvalue table and the eigenvector blocks of an f06 listing.

    Raises
    ------
    NastranError
        No eigenvalue table, a row with the wrong number of values, a number that is not one
        (or NaN/inf), an eigenvector for a mode not in the table, a mode without its eigenvector,
        blocks of different grids, a grid twice in a block.
    """
    name = str(path)
    lines = _read_lines(path)
    state, current = None, None
    table, vectors, skipped, seen_table = [], {}, 0, False

    def fail(n, rule):
        raise NastranError(f"{name}: line {n}: {rule}")

    header = 0
    for n, raw in enumerate(lines, 1):
        line = raw.rstrip()
        if line[:1] == "1":          # a page header (title, date, PAGE n), then the subtitle and label
            header = 2               # lines (the label line carries SUBCASE n): state unchanged
            continue
        if header:
            header -= 1
            continue
        if not line.strip():
            continue
        body = line[1:] if line[0] in " 0-+" else line             # carriage control in column 1
        m = _VEC_TITLE.search(body)
        if m:
            state, current = "vec", int(m.group(1))
            vectors.setdefault(current, ([], []))
            continue
        if _EIG_TITLE in body:
            state, seen_table = "eig", True
            continue
        if _NEUTRAL.match(body):
            continue
        if _SPACED_TITLE.search(body):                               # another table begins
            state = None
            continue
        tokens = body.split()
        if not tokens[0].isdigit():  # "(CONTINUED)", messages: the table goes on
            continue
        if state == "eig":
            if len(tokens) != 7:
                fail(n, f"a row of the REAL EIGENVALUES table needs 7 values (mode, order, eigenvalue, radians, "
                        f"cycles, generalized mass, stiffness), got {len(tokens)} (truncated?)")
            try:
                row = [int(tokens[0]), int(tokens[1])] + [_float(t) for t in tokens[2:]]
            except ValueError:
                fail(n, f"the REAL EIGENVALUES row {' '.join(tokens)!r} holds a value that is not a number")
            if not np.all(np.isfinite(row[2:])):
                fail(n, f"mode {row[0]} of the REAL EIGENVALUES table holds a value that is not finite (NaN or inf)")
            table.append(row)
        elif state == "vec":
            kind = tokens[1] if len(tokens) > 1 else ""
            if kind in ("S", "E", "H"):                              # scalar / extra / fluid points
                skipped += 1
                continue
            if kind != "G":                                          # also a row cut after its id
                fail(n, f"REAL EIGENVECTOR NO. {current}: point {tokens[0]} has TYPE {kind!r}, expected G "
                        f"(grid) or S/E (scalar or extra point, skipped)")
            if len(tokens) != 8:
                fail(n, f"REAL EIGENVECTOR NO. {current}: grid {tokens[0]} needs 6 components T1 T2 T3 R1 R2 R3, "
                        f"got {len(tokens) - 2} (truncated?)")
            try:
                values = [_float(t) for t in tokens[2:]]
            except ValueError:
                fail(n, f"REAL EIGENVECTOR NO. {current}: grid {tokens[0]} holds a value that is not a number")
            if not np.all(np.isfinite(values)):
                comp = ("T1", "T2", "T3", "R1", "R2", "R3")[int(np.argmin(np.isfinite(values)))]
                fail(n, f"REAL EIGENVECTOR NO. {current}: {comp} of grid {tokens[0]} is not finite (NaN or inf)")
            ids, rows = vectors[current]
            ids.append(int(tokens[0]))
            rows.append(values)
    if not seen_table or not table:
        raise NastranError(f"{name}: no REAL EIGENVALUES table (not the f06 of a normal-modes run, or truncated)")
    t = np.array(table, dtype=float)
    modes = t[:, 0].astype(int)
    if np.unique(modes).size != modes.size:
        raise NastranError(f"{name}: the REAL EIGENVALUES table lists mode {modes[np.argmax(np.bincount(modes))]} twice")
    out = {}
    ref = None
    for mode, (ids, rows) in vectors.items():
        if mode not in set(modes.tolist()):
            raise NastranError(f"{name}: REAL EIGENVECTOR NO. {mode} has no row in the REAL EIGENVALUES table")
        ids = np.array(ids, dtype=np.int64)
        if ids.size == 0:
            raise NastranError(f"{name}: REAL EIGENVECTOR NO. {mode} holds no grid point (truncated?)")
        if np.unique(ids).size != ids.size:
            u, c = np.unique(ids, return_counts=True)
            raise NastranError(f"{name}: REAL EIGENVECTOR NO. {mode} lists grid {u[c > 1][0]} twice")
        if ref is None:
            ref = (mode, ids)
        elif ids.size != ref[1].size or np.any(np.sort(ids) != np.sort(ref[1])):
            raise NastranError(f"{name}: REAL EIGENVECTOR NO. {mode} has {ids.size} grid points, NO. {ref[0]} has "
                               f"{ref[1].size} (or other ids): every mode needs the same grids (truncated?)")
        order = np.argsort(ids)
        out[mode] = (ids[order], np.array(rows, float)[order])
    return F06Modes(file=name, mode_numbers=modes, extraction_order=t[:, 1].astype(int), eigenvalues=t[:, 2],
                    radians=t[:, 3], cycles=t[:, 4], generalized_mass=t[:, 5], generalized_stiffness=t[:, 6],
                    vectors=out, skipped_scalar_rows=skipped)


# ------------------------------------------------------------------------------------------ bdf


@dataclass(frozen=True, eq=False)
class BdfGrids:
    """Grids and frames of a bulk data file.

    Attributes
    ----------
    file : str
    ids : ndarray of int, shape (n,)
    xyz : ndarray, shape (n, 3)
        Positions in each grid's CP frame, as written.
    cp, cd : ndarray of int, shape (n,)
    coords : dict
        cid -> (card name, rid, A, B, C, line number) as written.
    """

    file: str
    ids: np.ndarray
    xyz: np.ndarray
    cp: np.ndarray
    cd: np.ndarray
    coords: dict


_IMPLICIT_EXP = re.compile(r"^([-+]?(?:\d+\.?\d*|\.\d+))([-+]\d+)$")


def _real(field: str, default: float = 0.0) -> float:
    f = field.strip().upper().replace("D", "E")
    if not f:
        return default
    m = _IMPLICIT_EXP.match(f)
    if m:
        f = f"{m.group(1)}E{m.group(2)}"
    return float(f)


def _int(field: str, default: int = 0) -> int:
    f = field.strip()
    return default if not f else int(f)


def _cards(lines):
    """(name, fields, line number) of each card: small-field (8 columns), large-field (name ending in
    '*', 16 columns, '*' continuation) and free-field (commas); continuation lines begin with '+',
    '*' or a blank first field; '$' starts a comment."""
    cards, current = [], None
    for n, raw in enumerate(lines, 1):
        line = raw.split("$", 1)[0].rstrip("\r\n").expandtabs(8)
        if not line.strip():
            continue
        if "," in line[:80]:
            parts = [p.strip() for p in line.split(",")]
            head, data = parts[0], parts[1:9]
            large = False
        else:
            head = line[:8].strip()
            large = head.endswith("*") or (current is not None and current[3] and head.startswith("*"))
            width = 16 if large else 8
            data = [line[8 + width * k: 8 + width * (k + 1)] for k in range(4 if large else 8)]
        if head == "" or head.startswith(("+", "*")):
            if current is None:
                raise ValueError(f"line {n}: a continuation line without a card before it")
            current[1].extend(data)
            continue
        current = [head.rstrip("*").upper(), list(data), n, large]
        cards.append(current)
    return [(c[0], c[1], c[2]) for c in cards]


def read_bdf(path) -> BdfGrids:
    """Read the GRID and CORD2R cards of a bulk data file (the bulk data after BEGIN BULK when the
    file has one, up to ENDDATA; INCLUDE is not followed).

    Raises
    ------
    NastranError
        Unreadable, no GRID card, a field that is not a number, a grid defined twice.
    """
    name = str(path)
    lines = _read_lines(path)
    upper = [ln.strip().upper() for ln in lines]
    start = next((k + 1 for k, ln in enumerate(upper) if ln.startswith("BEGIN BULK") or ln == "BEGIN BULK"), 0)
    stop = next((k for k, ln in enumerate(upper) if ln.startswith("ENDDATA") and k >= start), len(lines))
    try:
        cards = _cards([""] * start + lines[start:stop])
    except ValueError as exc:
        raise NastranError(f"{name}: {exc}") from None
    ids, xyz, cp, cd, coords = [], [], [], [], {}
    for card, f, n in cards:
        try:
            if card == "GRID":
                f = f + [""] * (8 - len(f))
                ids.append(_int(f[0], -1))
                cp.append(_int(f[1]))
                xyz.append([_real(v) for v in f[2:5]])
                cd.append(_int(f[5]))
            elif card.startswith("CORD"):
                f = f + [""] * (11 - len(f))
                cid = _int(f[0], -1)
                if cid in coords:
                    raise NastranError(f"{name}: line {n}: coordinate system {cid} is defined twice")
                if card == "CORD2R":
                    coords[cid] = (card, _int(f[1]), [_real(v) for v in f[2:5]], [_real(v) for v in f[5:8]],
                                   [_real(v) for v in f[8:11]], n)
                else:
                    coords[cid] = (card, None, None, None, None, n)
        except ValueError:
            raise NastranError(f"{name}: line {n}: a field of the {card} card is not a number: "
                               f"{', '.join(v.strip() for v in f if v.strip())}") from None
    if not ids:
        raise NastranError(f"{name}: holds no GRID card")
    ids = np.array(ids, dtype=np.int64)
    xyz = np.array(xyz, float)
    if np.any(ids <= 0):
        raise NastranError(f"{name}: a GRID card has no positive id")
    if np.unique(ids).size != ids.size:
        u, c = np.unique(ids, return_counts=True)
        raise NastranError(f"{name}: GRID {u[c > 1][0]} is defined twice")
    if not np.all(np.isfinite(xyz)):
        raise NastranError(f"{name}: GRID {ids[np.argmax(~np.isfinite(xyz).all(1))]} has a coordinate that is not "
                           f"finite")
    return BdfGrids(file=name, ids=ids, xyz=xyz, cp=np.array(cp, np.int64), cd=np.array(cd, np.int64),
                    coords=coords)


def frames(bdf: BdfGrids, needed) -> dict:
    """cid -> (origin [3], R [3 x 3]) in the basic frame (x_basic = origin + R x_cid) for the frames
    in ``needed`` and their RID chains; 0 is the basic frame.

    CORD2R: e_z = (B - A)/|B - A|, e_y = e_z x (C - A) normalized, e_x = e_y x e_z, with A, B, C
    in the frame RID.
    """
    done = {0: (np.zeros(3), np.eye(3))}

    def resolve(cid, chain):
        if cid in done:
            return done[cid]
        if cid not in bdf.coords:
            raise NastranError(f"{bdf.file}: coordinate system {cid} is used but not defined")
        card, rid, a, b, c, n = bdf.coords[cid]
        if card != "CORD2R":
            raise NastranError(f"{bdf.file}: line {n}: coordinate system {cid} is a {card}; only CORD2R "
                               f"(rectangular, by three points) is supported")
        if rid in chain:
            raise NastranError(f"{bdf.file}: line {n}: coordinate systems {' -> '.join(map(str, chain + [rid]))} "
                               f"refer to each other in a cycle")
        o_r, r_r = resolve(rid, chain + [cid])
        a, b, c = (np.asarray(v, float) for v in (a, b, c))
        ez = b - a
        ey = np.cross(ez, c - a)
        if np.linalg.norm(ez) == 0 or np.linalg.norm(ey) <= 1e-12 * np.linalg.norm(ez) * np.linalg.norm(c - a):
            raise NastranError(f"{bdf.file}: line {n}: CORD2R {cid}: the points A, B, C must not be collinear")
        ez, ey = ez / np.linalg.norm(ez), ey / np.linalg.norm(ey)
        ex = np.cross(ey, ez)
        local = np.column_stack([ex, ey, ez])
        done[cid] = (o_r + r_r @ a, r_r @ local)
        return done[cid]

    for cid in sorted({int(v) for v in needed}):
        resolve(cid, [])
    return done


def to_basic(bdf: BdfGrids, ids, vectors) -> tuple:
    """Positions of the grids ``ids`` and their vectors in the basic frame.

    Parameters
    ----------
    bdf : BdfGrids
    ids : array of int, shape (n,)
    vectors : ndarray, shape (n_modes, n, 6)
        T1 T2 T3 R1 R2 R3 in each grid's CD frame.

    Returns
    -------
    xyz : ndarray (n, 3), vectors : ndarray (n_modes, n, 6), both in the basic frame.
    """
    pos = {int(i): k for k, i in enumerate(bdf.ids)}
    missing = [int(i) for i in ids if int(i) not in pos]
    if missing:
        raise NastranError(f"{bdf.file}: grid {missing[0]} of the eigenvectors has no GRID card "
                           f"({len(missing)} missing)")
    k = np.array([pos[int(i)] for i in ids])
    cp, cd = bdf.cp[k], bdf.cd[k]
    fr = frames(bdf, np.concatenate([cp, cd]))
    xyz = np.empty((k.size, 3))
    out = np.array(vectors, float, copy=True)
    for cid in np.unique(cp):
        sel = cp == cid
        o, R = fr[int(cid)]
        xyz[sel] = o + bdf.xyz[k[sel]] @ R.T
    for cid in np.unique(cd):
        sel = cd == cid
        _, R = fr[int(cid)]
        out[:, sel, :3] = out[:, sel, :3] @ R.T
        out[:, sel, 3:] = out[:, sel, 3:] @ R.T
    return xyz, out


def axes_matrix(axes) -> np.ndarray:
    """P with x_aero = P x_basic from ``axes``: the aerodynamic x, y, z as signed basic axes, e.g.
    ("x", "y", "z") (the identity) or ("-x", "y", "-z"). Must be a proper rotation (det P = +1)."""
    axes = tuple(str(a).strip().lower() for a in axes)
    P = np.zeros((3, 3))
    try:
        if len(axes) != 3:
            raise ValueError
        for row, a in enumerate(axes):
            sign = -1.0 if a.startswith("-") else 1.0
            P[row, AXES.index(a.lstrip("+-"))] = sign
    except ValueError:
        raise ValueError(f"must be three signed axes such as x,y,z or -x,y,-z, got {','.join(axes)}") from None
    if abs(np.linalg.det(P) - 1.0) > 1e-12:
        raise ValueError(f"must be a rotation (each axis once, determinant +1; a reflection would turn the "
                         f"rotations' sense), got {','.join(axes)}")
    return P


# ------------------------------------------------------------------------------------------ selection


def select(numbers, frequencies_hz, mode_numbers=None, frequency_range_hz=None, drop_rigid=False,
           rigid=None, label="modes") -> np.ndarray:
    """Indices of the modes kept: by FE mode number, by a frequency range [Hz], without rigid-body modes.

    Raises
    ------
    ValueError
        A requested mode number that is not there, an empty selection.
    """
    numbers = np.asarray(numbers, int)
    f = np.asarray(frequencies_hz, float)
    keep = np.ones(numbers.size, bool)
    if mode_numbers is not None:
        missing = sorted({int(v) for v in mode_numbers} - set(numbers.tolist()))
        if missing:
            raise ValueError(f"mode {missing[0]} is not among the modes {numbers.min()}..{numbers.max()}")
        keep &= np.isin(numbers, np.asarray(mode_numbers, int))
    if frequency_range_hz is not None:
        lo, hi = frequency_range_hz
        keep &= (f >= lo) & (f <= hi)
    if drop_rigid and rigid is not None:
        keep &= ~np.asarray(rigid, bool)
    if not keep.any():
        raise ValueError(f"keeps no mode (frequencies {f.min():.4g} .. {f.max():.4g} Hz)")
    return np.flatnonzero(keep)


def rigid_modes(frequencies_hz) -> np.ndarray:
    """True for the rigid-body modes: f <= ``RIGID_RTOL`` max f."""
    f = np.abs(np.asarray(frequencies_hz, float))
    return f <= RIGID_RTOL * max(float(f.max()), 1e-300)


def mass_normalization(generalized_mass) -> str:
    """'generalized masses 1.000 (mass-normalized)' or the values."""
    m = np.asarray(generalized_mass, float)
    if np.all(np.abs(m - 1.0) <= UNIT_MASS_RTOL):
        return "generalized masses 1.000 (mass-normalized)"
    shown = ", ".join(f"{v:.4g}" for v in m[:8]) + (", ..." if m.size > 8 else "")
    return f"generalized masses {shown} (not mass-normalized)"


def modal_data(f06: F06Modes, bdf: BdfGrids, units="SI", axes=("x", "y", "z"), mode_numbers=None,
               frequency_range_hz=None, drop_rigid=False) -> dict:
    """The keys of ``write_modal_file`` for the selected modes of an f06 and its bdf.

    Rigid-body modes (f <= RIGID_RTOL f_max, including small negative eigenvalues) get f = 0 and
    K_gen = 0 exactly; an eigenvalue below -(RIGID_RTOL 2 pi f_max)^2 is refused. Modes are sorted
    by their mode number; their names are ``mode_<number>`` and the numbers are kept
    (``mode_numbers``).
    """
    lam = f06.eigenvalues
    f = np.where(lam > 0, f06.cycles, 0.0)
    rigid = rigid_modes(np.where(lam > 0, f06.cycles, np.sqrt(np.abs(lam)) / (2 * np.pi)))
    bad = (lam < 0) & ~rigid
    if np.any(bad):
        k = int(np.argmax(bad))
        raise NastranError(f"{f06.file}: mode {f06.mode_numbers[k]} has the negative eigenvalue {lam[k]:.4g}, "
                           f"not a rigid-body mode (|f| above {RIGID_RTOL:g} of the highest): a mechanism or "
                           f"an unconverged run")
    f = np.where(rigid, 0.0, f)
    if np.any(f06.generalized_mass <= 0):
        k = int(np.argmax(f06.generalized_mass <= 0))
        raise NastranError(f"{f06.file}: mode {f06.mode_numbers[k]} has generalized mass "
                           f"{f06.generalized_mass[k]:g}; it must be > 0")
    try:
        keep = select(f06.mode_numbers, f, mode_numbers, frequency_range_hz, drop_rigid, rigid)
    except ValueError as exc:
        raise NastranError(f"{f06.file}: the selection {exc}") from None
    keep = keep[np.argsort(f06.mode_numbers[keep])]
    numbers = f06.mode_numbers[keep]
    no_vector = [int(m) for m in numbers if int(m) not in f06.vectors]
    if no_vector:
        raise NastranError(f"{f06.file}: mode {no_vector[0]} has no REAL EIGENVECTOR block (truncated file, or "
                           f"select the modes printed)")
    ids = f06.vectors[int(numbers[0])][0]
    vec = np.stack([f06.vectors[int(m)][1] for m in numbers])
    xyz, vec = to_basic(bdf, ids, vec)
    P = axes_matrix(axes)
    xyz = xyz @ P.T
    vec[:, :, :3] = vec[:, :, :3] @ P.T
    vec[:, :, 3:] = vec[:, :, 3:] @ P.T
    mgen = f06.generalized_mass[keep]
    kgen = np.where(rigid[keep], 0.0, f06.generalized_stiffness[keep])
    return {"units": units, "node_ids": ids, "node_xyz": xyz, "shapes": vec, "frequencies_hz": f[keep], "generalized_mass": mgen,
                "generalized_stiffness": kgen, "mode_names": [f"mode_{m}" for m in numbers],
                "mode_numbers": numbers.astype(np.int64)}


__all__ = [
    "RIGID_RTOL",
    "UNIT_MASS_RTOL",
    "BdfGrids",
    "F06Modes",
    "NastranError",
    "axes_matrix",
    "frames",
    "mass_normalization",
    "modal_data",
    "read_bdf",
    "read_f06",
    "rigid_modes",
    "select",
    "to_basic",
]


def _read_lines(path) -> list:
    """The lines of a NASTRAN text file (undecodable bytes replaced); a missing or unreadable file is
    a one-line ``NastranError``."""
    try:
        return Path(path).read_text(encoding="utf-8", errors="replace").splitlines()
    except FileNotFoundError:
        raise NastranError(f"{path}: not found") from None
    except OSError as exc:
        raise NastranError(f"{path}: cannot be read: {exc.strerror or exc}") from None
