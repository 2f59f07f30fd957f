"""Sub-commands of the CLI: each is a ``Command`` with its arguments and a ``run(args, Progress)``.

Later parts of the tool register further commands in ``COMMANDS``.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from .errors import InputError  # noqa: F401  (commands.InputError: the CLI catches it)
from .output import staged_directory, write_json, write_text

# ``pipeline`` and ``load_case`` are imported by the commands that use them, not here: building the
# parser (``--help``) then loads neither the analyses nor scipy (benchmarks/imports.py).


def __getattr__(name):
    if name == "pipeline":   # ``commands.pipeline``, as before the imports moved into the commands
        from . import pipeline
        return pipeline
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@dataclass(frozen=True)
class Command:
    help: str
    arguments: Callable
    run: Callable
    epilog: str = ""   # the --help text after the options: outputs, exit status, an example
    takes_case: bool = True   # the positional CASE.toml, its checks and resource estimate (cli.prepare)
    prepare: Callable | None = None   # the checks before any work, instead of reading a case file
    input: str = "case file (TOML)"   # the help of the positional argument


EXIT = ("exit status: 0 success; 2 bad input (one line on stderr naming the file, the field and the rule;\n"
        "             also a bad output path, an estimate over the resource caps, memory exhausted);\n"
        "             130 SIGINT; 143 SIGTERM; 1 internal failure (docs/limits.md)")


def _epilog(outputs: str, example: str) -> str:
    return f"outputs:\n{outputs}\n\n{EXIT}\n\nexample:\n  {example}\n"


def _json_argument(p):
    p.add_argument("--json", required=True, metavar="FILE", help="write the results as JSON to FILE")


def _indicial(args, Progress):
    from flutter.casefile import load_case
    from . import pipeline
    case = load_case(args.case)
    result = pipeline.indicial(case, Progress("indicial steps"))
    payload = {**pipeline.header(case, "indicial"), **result.to_dict()}
    write_json(args.json, payload)
    from . import console

    print(console.indicial_summary(result, case.name), end="", file=sys.stderr if args.json == "-" else sys.stdout)
    return 0


def _modes(args, Progress):
    from flutter.casefile import load_case
    from . import pipeline
    case = load_case(args.case)
    model = pipeline.modal_model(case)
    section = case.sections["structure"]
    options = {"structure": section.kind, "damping": None if section.damping is None else
               {"key": section.damping.key, "values": list(section.damping.values), "basis": section.damping.basis}}
    payload = {**pipeline.header(case, "modes", options), **model.to_dict()}
    write_json(args.json, payload)
    if args.figure:
        _modes_figure(case, model, args.figure)
    from . import console

    print(console.modes_summary(model, case.name), end="", file=sys.stderr if args.json == "-" else sys.stdout)
    return 0


def _modes_arguments(p):
    _json_argument(p)
    p.add_argument("--figure", metavar="FILE", help="also draw the natural modes to FILE (.png); with "
                   "`structure.kind = \"fe_modes\"` each splined FE mode on the grid beside the FE nodes")


def _modes_figure(case, model, path):
    from structures.plots import plot_fe_modes, plot_natural_modes

    from .output import save_figure

    section = case.sections["structure"]
    if section.kind == "fe_modes":
        fig, _ = plot_fe_modes(section.model, model, case.make_grid())
    else:
        fig, _ = plot_natural_modes(model, None if model.two_dimensional else case.make_grid())
    import os

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".{path.stem}.{os.getpid()}.tmp{path.suffix}"       # written, then renamed
    try:
        save_figure(fig, tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def _flutter(args, Progress):
    from flutter.casefile import load_case
    from . import pipeline
    import json
    import sys

    from . import console
    from .output import to_jsonable

    case = load_case(args.case)
    if args.method is not None:
        _check_method(args.method, case)
    from . import grid_error

    method = args.method or getattr(case.sections.get("flutter"), "method", None) or "nonlinear"
    case, result, found, note = grid_error.flutter_with_error(
        case, Progress, method=args.method, label=f"flutter {PROGRESS_UNITS.get(method, 'speeds')}")
    payload = {**pipeline.header(case, "flutter", {"flutter": result.options}),
               **pipeline.flutter_json(case, result)}
    if found:
        payload["grid_error"] = min(found, key=lambda e: e.speed_m_s).to_dict()   # the lowest-speed point
        payload["grid_errors"] = [e.to_dict() for e in found]  # one per density with a flutter onset
    if note:
        payload["grid_error_note"] = note
        print(note, file=sys.stderr)
    matched = None
    if case.sections["flight"].matched_point:
        matched = pipeline.matched(case, method=args.method)
        payload["matched_point"] = matched.to_dict()
    if args.csv:
        write_text(args.csv, result.csv_text(case.sections["flight"].altitudes_m))
    to_stdout = args.json == "-"
    if args.json and not to_stdout:
        write_json(args.json, payload)
    for line in console.warnings(result) + ([] if matched is None else matched.warnings()):
        print(line, file=sys.stderr)
    flight = case.sections["flight"]
    text = console.summary(result, case.name, flight.altitudes_m, flight.equivalent,
                           notes=[e.text() for e in found])   # the grid error beside the points
    if matched is not None:
        text += "\n" + "\n".join(matched.summary_lines()) + "\n"
    # with `--json -` stdout carries the JSON only; the summary then goes to stderr
    print(text, end="", file=sys.stderr if to_stdout else sys.stdout)
    if to_stdout:
        sys.stdout.write(json.dumps(to_jsonable(payload), indent=1, allow_nan=False) + "\n")
    return 0


#: What a flutter method's progress ticks count (the k-method and the state space solve a density at a
#: time: "flutter densities: 1/1", not "flutter speeds: 1/1").
PROGRESS_UNITS = {"k": "densities", "state_space": "densities"}


def _flutter_arguments(p):
    p.add_argument("--json", metavar="FILE", help="also write the results as JSON to FILE (docs/results.md); "
                   "`--json -` writes the JSON to stdout and the summary to stderr")
    p.add_argument("--csv", metavar="FILE", help="also write one row per branch and speed as CSV to FILE")
    p.add_argument("--method", metavar="METHOD",
                   help="override `flutter.method` of the case: a name of flutter.sweep.methods.METHODS, "
                        "nonlinear|k|pk|state_space (state_space: a rational `aero.transfer`; "
                        "default: the case's, else nonlinear)")


def _check_method(method, case):
    """``--method`` against the live registry of flutter methods (read when used, not at import)."""
    from flutter.casefile.flutter import check_method
    from flutter.sweep.methods import METHODS

    if method not in METHODS:
        raise InputError(f"--method must be one of {', '.join(METHODS)}, got {method!r}")
    check_method(method, case.aero, lambda msg: InputError(f"--method {msg}"))


def _response(args, Progress):
    from flutter.casefile import load_case
    from . import pipeline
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
    from . import console

    print(console.response_summary(result), end="")
    return 0


def _response_arguments(p):
    _json_argument(p)
    p.add_argument("--csv", metavar="FILE", help="also write t and q of every coordinate as CSV to FILE")
def _rfa(args, Progress):
    from flutter.casefile import load_case
    from .approximations import approximations, export_state_spaces, rfa_payload

    if args.export is None and (args.speed is not None or args.density is not None):
        raise InputError("--speed and --density need --export DIR")
    if args.export is not None and args.speed is None:
        raise InputError("--export needs --speed (the airspeed [m/s] of the exported state space)")
    from flutter.casefile.validate import PHYSICAL_RANGES

    # the ranges of the case's speeds and densities (docs/limits.md): inf and 1e300 ended in tracebacks
    for name, field in (("speed", "flight.speeds_m_s"), ("density", "flight.densities_kg_m3")):
        value = getattr(args, name)
        low, high = PHYSICAL_RANGES[field]
        if value is not None and not value > 0:
            raise InputError(f"--{name} must be > 0, got {value}")
        if value is not None and not low <= value <= high:
            raise InputError(f"--{name} must be in [{low:g}, {high:g}] (the range of `{field}`, docs/limits.md), "
                             f"got {value:g}")
    case = load_case(args.case)
    approx = approximations(case)
    if args.export is not None:
        rho = args.density if args.density is not None else case.sections["flight"].densities_kg_m3[0]
        with staged_directory(Path(args.export)) as stage:
            exported = export_state_spaces(approx, stage, args.speed, rho)
    payload = rfa_payload(case, approx)
    write_json(args.json, payload)
    from . import console

    print(console.rfa_summary(payload), end="")
    if args.export is not None:
        print(f"wrote {len(exported)} files to {args.export}/: {', '.join(exported)} "
              f"(state spaces at U = {args.speed:g} m/s, rho = {rho:g} kg/m^3)")
    return 0


def _rfa_arguments(p):
    _json_argument(p)
    p.add_argument("--export", metavar="DIR", help="write each rational fit's state-space matrices to DIR "
                                                   "(.npz and MATLAB .mat)")
    p.add_argument("--speed", type=float, metavar="U", help="airspeed [m/s] of the exported state space")
    p.add_argument("--density", type=float, metavar="RHO",
                   help="density [kg/m^3] of the exported state space (default: the first of [flight])")


def _run(args, Progress):
    from flutter.casefile import load_case
    from . import report

    case = load_case(args.case)
    out = Path(args.out) if args.out else default_out(case)
    shown = []

    def show(summary, warnings):
        # the flutter table as soon as the flutter step ends (the fits, responses and report follow)
        for line in warnings:
            print(line, file=sys.stderr)
        if summary:
            print(summary)
        sys.stdout.flush()
        shown.append(True)

    with staged_directory(out) as stage:
        from .budget import Caps

        cap = Caps.from_settings(args.max_memory_gb, args.max_hours).memory_bytes
        files, summary, warnings = report.run_all(case, stage, Progress, with_summary=True, on_summary=show,
                                                  axis=args.axis, vg_range=args.vg_range, memory_cap_bytes=cap)
    if not shown:
        show(summary, warnings)
    print(f"wrote {len(files)} files to {out}/: {', '.join(sorted(files))}")
    return 0


def default_out(case) -> Path:
    """``run``'s output folder when ``--out`` is not given: out/<case.name>."""
    return Path("out") / case.name


def _run_arguments(p):
    p.add_argument("--out", metavar="DIR", help="output folder (default: out/<case name>)")
    p.add_argument("--axis", choices=("speed", "k", "1/k"), default="speed",
                   help="horizontal axis of the V-g and V-f figures: airspeed (default), reduced frequency "
                        "k = omega b_ref/U (logarithmic) or 1/k")
    p.add_argument("--vg-range", choices=("default", "all"), default="default",
                   help="vertical range of the V-g figure: within g = +-0.5 but containing every crossing and hump "
                        "(default), or every branch's whole range (all)")


def _import_modes_arguments(p):
    from . import import_modes

    import_modes.arguments(p)


def _import_modes(args, Progress):
    from . import import_modes

    return import_modes.run(args, Progress)


COMMANDS = {
    "response": Command("time response at the [response] speed: Laplace inversion (Bromwich line or residues + "
                        "contour), rational residues, state space or time marching", _response_arguments, _response,
                        _epilog("  FILE (--json): times_s, q (coordinate -> values), qdot, method, contour, the roots\n"
                                "               summed (rad/s), residues, error estimates (docs/response.md)\n"
                                "  --csv FILE: one row per output time, one column per coordinate",
                                "flutter-analysis response cases/typical_section.toml --json response.json")),
    "run": Command("run the whole pipeline and write figures, results.json and a report", _run_arguments, _run,
                   _epilog("  stdout: the flutter and divergence summary table, then the files written\n"
                           "  stderr: progress and warnings\n"
                           "  DIR/report.html (self-contained), report.md, results.json (docs/results.md),\n"
                           "  DIR/*.png: Stark's Figs. 2-4 (3-D cases), mode shapes, V-g, V-f, root locus",
                           "flutter-analysis run cases/cropped_delta.toml --out out/cropped_delta")),
    "indicial": Command("indicial coefficients, steady limits, apparent masses and T", _json_argument, _indicial,
                        _epilog("  FILE (--json): the indicial coefficients K(t), K(inf), C(0), D and T",
                                "flutter-analysis indicial cases/cropped_delta.toml --json indicial.json")),
    "modes": Command("generalized mass, stiffness, damping and natural frequencies of the structure",
                     _modes_arguments, _modes,
                     _epilog("  FILE (--json): M, K, C, natural frequencies and natural modes\n"
                             "  --figure FILE: the natural modes (fe_modes: the splined FE modes and the FE nodes)",
                             "flutter-analysis modes cases/goland.toml --json modes.json")),
    "flutter": Command("roots against speed (nonlinear eigenvalue solver, k or p-k), flutter and divergence points",
                       _flutter_arguments, _flutter,
                       _epilog("  stdout: the flutter and divergence summary (speed TAS and EAS, frequency, reduced\n"
                               "          frequency, dynamic pressure, mode); with `--json -` the JSON instead and\n"
                               "          the summary on stderr\n"
                               "  stderr: progress and warnings (lost roots, count mismatches, flags)\n"
                               "  --json FILE: every branch at every speed and the points (docs/results.md)\n"
                               "  --csv FILE: one row per branch and speed",
                               "flutter-analysis flutter cases/goland.toml --json goland.json --csv goland.csv")),
    "rfa": Command("rational approximations of A(p) ([approximations]): fits, state-space roots against speed "
                   "with their aerodynamic-lag roots, flutter and divergence points", _rfa_arguments, _rfa,
                   _epilog("  FILE (--json): fits (method, poles [U/L], fit_error, roots per speed with their kind\n"
                           "               structural or lag), flutter and divergence per fit (docs/statespace.md)\n"
                           "  --export DIR: the state-space matrices at --speed/--density as .npz and MATLAB .mat",
                           "flutter-analysis rfa cases/typical_section.toml --json rfa.json")),
    "import-modes": Command("FE normal modes (NASTRAN f06 + bdf, op2 + bdf with the extra [nastran], or a neutral "
                            "file) to the neutral modal file of `structure.kind = \"fe_modes\"`",
                            _import_modes_arguments, _import_modes,
                            _epilog("  MODES (-o): the neutral modal file (docs/cases.md)\n"
                                    "  stdout: the nodes, modes, frequencies and the mass normalization found",
                                    "flutter-analysis import-modes wing.f06 wing.bdf --units mm-t-s -o wing_modes.npz"),
                            takes_case=False),
}
