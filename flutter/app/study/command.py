"""``flutter-analysis study STUDY.toml [-o DIR] [--workers N] [--scheduler ADDRESS]``.

``prepare`` does every check before any work (the study file and each variant's case, the
output folder, the scheduler, the resource estimate of each variant); ``run`` computes the
variants not yet stored in DIR/variants and writes DIR/study.csv, study.json, the figure and
report.html (docs/studies.md).

Importing this module registers the command in ``flutter.app.commands.COMMANDS`` (the CLI
imports it).
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

from ..commands import COMMANDS, Command, InputError
from ..signals import Terminated

__all__ = ["EPILOG", "HELP", "STUDY_FILES", "arguments", "prepare", "run"]

HELP = "many flutter analyses of one base case: keys varied by list, range, grid or random samples"
#: The files a study writes into its folder besides variants/ and cache/.
STUDY_FILES = ("study.csv", "study.json", "report.html")
EPILOG = ("outputs:\n"
          "  stdout: the study summary (flutter speed range per density, failed variants), the files written\n"
          "  stderr: progress (variants done) and what is read back from DIR/variants\n"
          "  DIR/study.csv, study.json: one row per variant and density (docs/studies.md)\n"
          "  DIR/report.html (self-contained) and the figure; DIR/variants/<hash>.json (resume), DIR/cache/\n\n"
          "exit status: 0 success (also with failed variants, listed); 2 bad input (one line on stderr\n"
          "             naming the file, the field and the rule); 130 SIGINT; 143 SIGTERM (finished\n"
          "             variants stay in DIR/variants: the next run resumes); 1 internal failure\n\n"
          "example:\n  flutter-analysis study studies/goland_stiffness.toml -o out/goland_stiffness --workers 2\n")


def arguments(p) -> None:
    p.add_argument("-o", "--output", dest="study_out", metavar="DIR",
                   help="study folder (default: out/<study name>); a rerun resumes from DIR/variants")
    p.add_argument("--workers", type=_workers, metavar="N",
                   help="local worker processes (default: the cores this process may use; 1: in this process)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on this Dask distributed scheduler (e.g. tcp://host:8786) instead; "
                        "needs the extra dask[distributed]")


def _workers(text):
    import argparse

    try:
        value = int(text)
    except ValueError:
        value = 0
    if not 1 <= value <= 4096:
        raise argparse.ArgumentTypeError(f"must be an integer in [1, 4096], got {text!r}")
    return value


def default_out(study) -> Path:
    return Path("out") / study.name


def check_study_dir(path) -> None:
    """The study folder: a folder that may be written, or a new one; a folder of ``run`` results
    (report.html without study.json) is not taken over."""
    from ..output import OutputError, check_output_dir

    folder = Path(path)
    if folder.is_dir() and ((folder / "study.json").is_file() or (folder / "variants").is_dir()):
        if not os.access(folder, os.W_OK | os.X_OK):
            raise OutputError(f"-o {path}: no permission to write into this folder")
        return
    if folder.is_dir() and any((folder / name).exists() for name in ("results.json", "report.md")):
        raise OutputError(f"-o {path}: holds the results of a `run` (results.json/report.md); "
                          "choose another folder for the study")
    check_output_dir(folder, "-o")


def prepare(args) -> None:
    """Every check before any work (module docstring); the study and the client are kept in args."""
    from .. import budget
    from .run import SchedulerError, connect
    from .spec import load_study

    study = load_study(args.case)
    out = Path(args.study_out) if args.study_out else default_out(study)
    check_study_dir(out)
    caps = budget.Caps.from_settings(args.max_memory_gb, args.max_hours)
    seconds = []
    for case in study.cases:
        if case is not None:
            parts = budget.check(case, "flutter", caps, force=args.force)
            seconds.append((case, budget.totals(parts)[1]))
    if args.force and any(c is not None for c in study.cases):
        print(f"flutter-analysis: per variant {budget.describe(parts)} (--force)", file=sys.stderr)
    if args.scheduler is None and not args.force:
        _check_study_time(args, study, out, seconds, caps)
    client = None
    if args.scheduler is not None:
        if args.workers is not None:
            raise InputError("--workers and --scheduler exclude each other (the cluster has its own workers)")
        try:
            client = connect(args.scheduler)
        except SchedulerError as exc:
            raise InputError(str(exc)) from None
    args.study, args.study_folder, args.client = study, out, client


def _check_study_time(args, study, out: Path, seconds, caps) -> None:
    """The variants still to compute (no record in ``out``/variants), shared by the local workers,
    against the time cap: each variant was checked alone, so 100 000 variants of 0.8 s were taken
    (about 11 h on two workers) without a word."""
    from ..budget import BudgetError, _time
    from .run import default_workers
    from .worker import variant_hash

    todo = {}
    for case, s in seconds:
        h = variant_hash(case)
        if h not in todo and not (out / "variants" / f"{h}.json").is_file():
            todo[h] = s
    workers = args.workers or default_workers()
    total = sum(todo.values()) / workers
    if total > caps.seconds:
        raise BudgetError(f"{args.case}: `vary` = {len(todo)} variants to compute need about {_time(total)} on "
                          f"{workers} worker process(es) (cap {_time(caps.seconds)}); fewer variants, more --workers, "
                          f"raise the cap (--max-hours, FLUTTER_MAX_HOURS) or give --force (docs/limits.md)")


def run(args, Progress) -> int:
    from .report import write_outputs
    from .run import default_workers, run_study

    study, out, client = args.study, args.study_folder, args.client
    try:
        where = (f"the Dask scheduler {args.scheduler}" if client is not None else
                 f"{args.workers or default_workers()} worker process(es)")
        print(f"study {study.name}: {len(study.cases)} variants on {where}; records in {out}/variants",
              file=sys.stderr)
        try:
            result = run_study(study, workers=args.workers, scheduler=client, out=out,
                               progress=Progress("study variants"))
        except (KeyboardInterrupt, Terminated):
            done = len(list((out / "variants").glob("*.json"))) if (out / "variants").is_dir() else 0
            print(f"study {study.name}: stopped; {done} variant records stay in {out}/variants and a rerun "
                  f"computes only the others", file=sys.stderr)
            raise
        print(f"study {study.name}: {len(result.computed)} variants computed, {len(result.reused)} read back "
              f"from {out}/variants", file=sys.stderr)
        names = write_outputs(result, out)
    finally:
        if client is not None:
            client.close()
    print(result.summary(), end="")
    print(f"wrote {len(names)} files to {out}/: {', '.join(names)}")
    return 0


COMMANDS["study"] = Command(HELP, arguments, run, EPILOG, prepare=prepare, input="study file (TOML, docs/studies.md)")
