"""Sub-commands of the CLI: each is a ``Command`` with its arguments and a ``run(args, Progress)``.

Later parts of the tool register further commands in ``COMMANDS``.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from . import pipeline
from flutter.casefile import load_case
from .output import staged_directory, write_json, write_text


class InputError(ValueError):
    """Bad command-line input (not in a case file): reported with exit status 2."""


@dataclass(frozen=True)
class Command:
    help: str
    arguments: Callable
    run: Callable


def _json_argument(p):
    p.add_argument("--json", required=True, metavar="FILE", help="write the results as JSON to FILE")


def _indicial(args, Progress):
    case = load_case(args.case)
    result = pipeline.indicial(case, Progress("indicial steps"))
    payload = {**pipeline.header(case, "indicial"), **result.to_dict()}
    write_json(args.json, payload)
    return 0


def _modes(args, Progress):
    case = load_case(args.case)
    model = pipeline.modal_model(case)
    section = case.sections["structure"]
    options = {"structure": section.kind, "damping": None if section.damping is None else
               {"key": section.damping.key, "values": list(section.damping.values), "basis": section.damping.basis}}
    payload = {**pipeline.header(case, "modes", options), **model.to_dict()}
    write_json(args.json, payload)
    return 0


def _flutter(args, Progress):
    case = load_case(args.case)
    result = pipeline.flutter(case, Progress("flutter speeds"), method=args.method)
    payload = {**pipeline.header(case, "flutter", {"flutter": result.options}), **result.to_dict()}
    if args.csv:
        write_text(args.csv, result.csv_text())
    write_json(args.json, payload)
    return 0


def _flutter_arguments(p):
    _json_argument(p)
    p.add_argument("--csv", metavar="FILE", help="also write one row per branch and speed as CSV to FILE")
    p.add_argument("--method", choices=("nonlinear", "k", "pk"),
                   help="override `flutter.method` of the case (default: the case's, else nonlinear)")


def _response(args, Progress):
    from .responses import response

    case = load_case(args.case)
    if "response" not in case.sections:
        raise pipeline.CaseError(case.path, "`response` is required: add a [response] table (docs/cases.md)")
    result = response(case)
    payload = {**pipeline.header(case, "response", {"response": case.sections["response"].to_dict()}),
               **result.to_dict()}
    if args.csv:
        rows = ["t_s," + ",".join(result.names)]
        rows += [",".join(f"{v:.12g}" for v in (t, *q)) for t, q in zip(result.times, result.q)]
        write_text(args.csv, "\n".join(rows) + "\n")
    write_json(args.json, payload)
    return 0


def _response_arguments(p):
    _json_argument(p)
    p.add_argument("--csv", metavar="FILE", help="also write t and q of every coordinate as CSV to FILE")
def _rfa(args, Progress):
    from .approximations import approximations, export_state_spaces, rfa_payload

    if args.export is None and (args.speed is not None or args.density is not None):
        raise InputError("--speed and --density need --export DIR")
    if args.export is not None and args.speed is None:
        raise InputError("--export needs --speed (the airspeed [m/s] of the exported state space)")
    for name in ("speed", "density"):
        value = getattr(args, name)
        if value is not None and not value > 0:
            raise InputError(f"--{name} must be > 0, got {value}")
    case = load_case(args.case)
    approx = approximations(case)
    if args.export is not None:
        rho = args.density if args.density is not None else case.sections["flight"].densities_kg_m3[0]
        with staged_directory(Path(args.export)) as stage:
            export_state_spaces(approx, stage, args.speed, rho)
    write_json(args.json, rfa_payload(case, approx))
    return 0


def _rfa_arguments(p):
    _json_argument(p)
    p.add_argument("--export", metavar="DIR", help="write each rational fit's state-space matrices to DIR "
                                                   "(.npz and MATLAB .mat)")
    p.add_argument("--speed", type=float, metavar="U", help="airspeed [m/s] of the exported state space")
    p.add_argument("--density", type=float, metavar="RHO",
                   help="density [kg/m^3] of the exported state space (default: the first of [flight])")


def _run(args, Progress):
    from . import report

    case = load_case(args.case)
    out = Path(args.out) if args.out else Path("out") / case.name
    with staged_directory(out) as stage:
        files = report.run_all(case, stage, Progress)
    print(f"wrote {len(files)} files to {out}/: {', '.join(sorted(files))}")
    return 0


def _run_arguments(p):
    p.add_argument("--out", metavar="DIR", help="output folder (default: out/<case name>)")


COMMANDS = {
    "response": Command("time response at the [response] speed: Laplace inversion (Bromwich line or residues + "
                        "contour), rational residues, state space or time marching", _response_arguments, _response),
    "run": Command("run the whole pipeline and write figures, results.json and a report", _run_arguments, _run),
    "indicial": Command("indicial coefficients, steady limits, apparent masses and T", _json_argument, _indicial),
    "modes": Command("generalized mass, stiffness, damping and natural frequencies of the structure",
                     _json_argument, _modes),
    "flutter": Command("roots against speed (nonlinear eigenvalue solver, k or p-k), flutter and divergence points",
                       _flutter_arguments, _flutter),
    "rfa": Command("rational approximations of A(p) ([approximations]): fits, state-space roots against speed "
                   "with their aerodynamic-lag roots, flutter and divergence points", _rfa_arguments, _rfa),
}
