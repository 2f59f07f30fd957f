"""``flutter-analysis import-modes FILE... -o modes.npz``: FE normal modes to the neutral modal file.

The inputs, by suffix: an ``.f06`` listing with its bulk data (``.bdf``, ``.dat``, ``.nas``,
``.blk``, ``.bulk``), read by ``structures.nastran``; an ``.op2`` with its bulk data, read through
pyNastran (the optional extra ``[nastran]``, ``structures.nastran_op2``); or one neutral modal
file (``.npz``, ``.json``, ``.csv``), converted (and its modes selected). Every argument and path
is checked before anything is read; the output is written under a temporary name and renamed,
then read back with ``structures.fe_modes.read_modal_file`` (the checks a case applies).
"""
from __future__ import annotations

import os
import re
import tempfile
from pathlib import Path

import numpy as np

from .errors import InputError
from .output import check_output_file

F06 = (".f06",)
OP2 = (".op2",)
BDF = (".bdf", ".dat", ".nas", ".blk", ".bulk")
NEUTRAL = (".npz", ".json", ".csv")


def arguments(p) -> None:
    p.add_argument("files", nargs="+", metavar="FILE",
                   help="FILE.f06 FILE.bdf, or FILE.op2 FILE.bdf (extra [nastran]), or one neutral modal file")
    p.add_argument("-o", "--output", required=True, metavar="MODES",
                   help="the neutral modal file to write (.npz, .json or .csv)")
    p.add_argument("--units", default="SI", metavar="UNITS",
                   help="the FE model's consistent units: SI (m, kg), mm-t-s (mm, tonne) or in-lbf-s "
                        "(in, lbf s^2/in); default SI (a neutral input file keeps its own)")
    p.add_argument("--modes", metavar="LIST", help="FE mode numbers to keep, e.g. 1,3,7-12 (default: all)")
    p.add_argument("--frequency-range", nargs=2, type=float, metavar=("LOW", "HIGH"),
                   help="keep the modes with LOW <= f <= HIGH [Hz]")
    p.add_argument("--drop-rigid", action="store_true",
                   help="leave out the rigid-body modes (f below 1e-3 of the highest; kept by default with "
                        "f = 0 and zero generalized stiffness)")
    p.add_argument("--axes", default="x,y,z", metavar="AX",
                   help="the aerodynamic frame's x (downstream), y (starboard), z (up) as signed axes of the FE "
                        "basic frame, e.g. --axes=-x,y,-z for x forward and z down; default x,y,z")
    p.add_argument("--symmetry", choices=("symmetric", "antisymmetric"),
                   help="record the half model's symmetry in the file (checked against `aero.symmetry`)")


def parse_mode_list(text: str) -> list:
    """'1,3,7-9' -> [1, 3, 7, 8, 9]."""
    out = []
    for part in text.split(","):
        m = re.fullmatch(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?", part)
        if not m or (m.group(2) and int(m.group(2)) < int(m.group(1))):
            raise InputError(f"--modes {text!r}: must be mode numbers and ranges such as 1,3,7-12")
        lo = int(m.group(1))
        out.extend(range(lo, int(m.group(2) or lo) + 1))
    return sorted(set(out))


def classify(files) -> tuple:
    """('f06' | 'op2' | 'neutral', {suffix group: Path}), or InputError naming the rule."""
    groups = {"f06": [], "op2": [], "bdf": [], "neutral": []}
    for f in files:
        path = Path(f)
        suffix = path.suffix.lower()
        kind = next((k for k, s in (("f06", F06), ("op2", OP2), ("bdf", BDF), ("neutral", NEUTRAL))
                     if suffix in s), None)
        if kind is None:
            raise InputError(f"{f}: must end in one of {', '.join(F06 + OP2 + BDF + NEUTRAL)} (an f06 or op2 with "
                             f"its bulk data, or a neutral modal file)")
        if not path.is_file():
            raise InputError(f"{f}: not found (or not a file)")
        if not os.access(path, os.R_OK):
            raise InputError(f"{f}: cannot be read (permission denied)")
        groups[kind].append(path)
    counts = {k: len(v) for k, v in groups.items()}
    if counts["neutral"] == 1 and sum(counts.values()) == 1:
        return "neutral", {"neutral": groups["neutral"][0]}
    for kind in ("f06", "op2"):
        if counts[kind] == 1 and counts["bdf"] == 1 and sum(counts.values()) == 2:
            return kind, {kind: groups[kind][0], "bdf": groups["bdf"][0]}
    raise InputError(f"FILE: give one .f06 and one bulk data file ({'/'.join(BDF)}), one .op2 and one bulk data "
                     f"file, or one neutral modal file; got {' '.join(map(str, files))}")


def check_arguments(args):
    from structures.fe_modes import UNITS
    from structures.nastran import axes_matrix

    if args.units not in UNITS:
        raise InputError(f"--units must be one of {', '.join(UNITS)}, got {args.units!r}")
    try:
        axes_matrix(args.axes.split(","))
    except ValueError as exc:
        raise InputError(f"--axes {exc}") from None
    if args.frequency_range is not None:
        lo, hi = args.frequency_range
        if not (np.isfinite(lo) and np.isfinite(hi) and 0 <= lo <= hi):
            raise InputError(f"--frequency-range must be LOW HIGH with 0 <= LOW <= HIGH [Hz], got {lo:g} {hi:g}")
    modes = parse_mode_list(args.modes) if args.modes else None
    check_output_file(args.output, "-o")
    if str(args.output) == "-" or Path(args.output).suffix.lower() not in NEUTRAL:
        raise InputError(f"-o {args.output}: must end in .npz, .json or .csv (the neutral modal file)")
    kind, paths = classify(args.files)
    out = os.path.realpath(args.output)
    if any(os.path.realpath(p) == out for p in paths.values()):
        raise InputError(f"-o {args.output}: names an input file")
    return kind, paths, modes


def convert(kind, paths, args, modes) -> dict:
    """The keys of ``write_modal_file`` (and what was found) for the inputs."""
    from structures import nastran
    from structures.fe_modes import read_modal_file, select_modes

    axes = args.axes.split(",")
    if kind == "neutral":
        m = read_modal_file(paths["neutral"])
        m = select_modes(m, modes, args.frequency_range)
        rigid = nastran.rigid_modes(m.frequencies_hz)
        if args.drop_rigid and rigid.any():
            m = select_modes(m, m.mode_numbers[~rigid].tolist())
        P = nastran.axes_matrix(axes)
        shapes = m.shapes.copy()
        shapes[:, :, :3] = shapes[:, :, :3] @ P.T
        if m.has_rotations:
            shapes[:, :, 3:] = shapes[:, :, 3:] @ P.T
        data = {"units": "SI", "node_ids": m.node_ids, "node_xyz": m.node_xyz @ P.T, "shapes": shapes,
                    "frequencies_hz": m.frequencies_hz, "generalized_mass": m.generalized_mass,
                    "generalized_stiffness": m.generalized_stiffness, "damping_ratios": m.damping_ratios,
                    "mode_names": list(m.mode_names), "mode_numbers": m.mode_numbers}
        if m.symmetry is not None:
            data["symmetry"] = {1: "symmetric", -1: "antisymmetric"}[m.symmetry]
        return data
    if kind == "f06":
        f06 = nastran.read_f06(paths["f06"])
        bdf = nastran.read_bdf(paths["bdf"])
        skipped = f06.skipped_scalar_rows
    else:
        from structures import nastran_op2

        f06, bdf = nastran_op2.read_op2(paths["op2"], paths["bdf"])
        skipped = f06.skipped_scalar_rows
    data = nastran.modal_data(f06, bdf, units=args.units, axes=axes, mode_numbers=modes,
                              frequency_range_hz=args.frequency_range, drop_rigid=args.drop_rigid)
    data["_skipped"] = skipped
    return data


def run(args, Progress) -> int:
    from structures.fe_modes import read_modal_file, write_modal_file
    from structures.modal import StructureError
    from structures.nastran import mass_normalization, rigid_modes

    kind, paths, modes = check_arguments(args)
    try:
        data = convert(kind, paths, args, modes)
    except StructureError as exc:          # NastranError, ModalFileError: one line naming the file
        raise InputError(str(exc)) from None
    skipped = data.pop("_skipped", 0)
    if args.symmetry:
        data["symmetry"] = args.symmetry
    out = Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.{os.getpid()}.", suffix=out.suffix, dir=out.parent)
    os.close(fd)
    try:
        write_modal_file(tmp, **data)
        try:
            m = read_modal_file(tmp)          # the checks a case applies, before the name is taken
        except StructureError as exc:
            raise InputError(str(exc).replace(tmp, str(out))) from None
        os.replace(tmp, out)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    f = m.frequencies_hz
    rigid = rigid_modes(f)
    lines = [f"import-modes: {' + '.join(p.name for p in paths.values())} -> {out}",
             (f"  nodes: {m.node_ids.size} (ids {m.node_ids.min()}..{m.node_ids.max()}), "
             f"{'6 components (translations and rotations)' if m.has_rotations else '3 components (translations)'}"),
             f"  units: {data['units']} -> SI; frame: aero x,y,z = basic {args.axes}",
             (f"  modes: {m.n_modes} (FE numbers {', '.join(map(str, m.mode_numbers[:16]))}"
             f"{' ...' if m.n_modes > 16 else ''}), {int(rigid.sum())} rigid-body"),
             "  frequencies [Hz]: " + ", ".join(f"{v:.4g}" for v in f[:16]) + (" ..." if f.size > 16 else ""),
             f"  {mass_normalization(data['generalized_mass'])}"]
    if skipped:
        lines.append(f"  skipped {skipped} rows of scalar or extra points (TYPE S, E)")
    print("\n".join(lines))
    return 0


__all__ = ["arguments", "classify", "convert", "parse_mode_list", "run"]
