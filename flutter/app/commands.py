"""Sub-commands of the CLI: each is a ``Command`` with its arguments and a ``run(args, Progress)``.

Later parts of the tool register further commands in ``COMMANDS``.
"""
from __future__ import annotations

import sys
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
    epilog: str = ""   # the --help text after the options: outputs, exit status, an example


EXIT = ("exit status: 0 success; 2 bad input (one line on stderr naming the file, the field and the rule);\n"
        "             1 internal failure")


def _epilog(outputs: str, example: str) -> str:
    return f"outputs:\n{outputs}\n\n{EXIT}\n\nexample:\n  {example}\n"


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
    import json
    import sys

    from . import console
    from .output import to_jsonable

    case = load_case(args.case)
    result = pipeline.flutter(case, Progress("flutter speeds"), method=args.method)
    payload = {**pipeline.header(case, "flutter", {"flutter": result.options}),
               **pipeline.flutter_json(case, result)}
    if args.csv:
        write_text(args.csv, result.csv_text())
    to_stdout = args.json == "-"
    if args.json and not to_stdout:
        write_json(args.json, payload)
    for line in console.warnings(result):
        print(line, file=sys.stderr)
    flight = case.sections["flight"]
    text = console.summary(result, case.name, flight.altitudes_m, flight.equivalent)
    # with `--json -` stdout carries the JSON only; the summary then goes to stderr
    print(text, end="", file=sys.stderr if to_stdout else sys.stdout)
    if to_stdout:
        sys.stdout.write(json.dumps(to_jsonable(payload), indent=1, allow_nan=False) + "\n")
    return 0


def _flutter_arguments(p):
    p.add_argument("--json", metavar="FILE", help="also write the results as JSON to FILE (docs/results.md); "
                   "`--json -` writes the JSON to stdout and the summary to stderr")
    p.add_argument("--csv", metavar="FILE", help="also write one row per branch and speed as CSV to FILE")
    p.add_argument("--method", choices=("nonlinear", "k", "pk"),
                   help="override `flutter.method` of the case (default: the case's, else nonlinear)")


def _run(args, Progress):
    from . import report

    case = load_case(args.case)
    out = Path(args.out) if args.out else Path("out") / case.name
    with staged_directory(out) as stage:
        files, summary, warnings = report.run_all(case, stage, Progress, with_summary=True, axis=args.axis)
    for line in warnings:
        print(line, file=sys.stderr)
    if summary:
        print(summary)
    print(f"wrote {len(files)} files to {out}/: {', '.join(sorted(files))}")
    return 0


def _run_arguments(p):
    p.add_argument("--out", metavar="DIR", help="output folder (default: out/<case name>)")
    p.add_argument("--axis", choices=("speed", "k", "1/k"), default="speed",
                   help="horizontal axis of the V-g and V-f figures: airspeed (default), reduced frequency "
                        "k = omega b_ref/U or 1/k")


COMMANDS = {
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
                     _json_argument, _modes,
                     _epilog("  FILE (--json): M, K, C, natural frequencies and natural modes",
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
}
