"""Command-line interface: ``flutter-analysis COMMAND CASE.toml [options]``.

Exit status: 0 on success; 2 for bad input or an environment that cannot hold the work (one
line on stderr naming the file or argument, the field and the rule: a bad case file, an output
path that cannot be written, an estimate over the resource caps, memory exhausted, a search
region in which a solver cannot place its contour: ``ContourError``, naming the fields); 130 after
SIGINT and 143 after SIGTERM (one line, previous results intact, no staging folder left); 1 for
an internal failure. Outputs are written atomically.
"""
from __future__ import annotations

import argparse
import warnings
import sys
import time

from aero import __version__
from aero.registry import UnusedOptionWarning

from . import budget, commands, signals
from .study import command as _study_command  # noqa: F401  (registers the `study` command in COMMANDS)
from .budget import DEFAULT_HOURS, DEFAULT_MEMORY_GB, BudgetError
from .output import OutputError, check_output_arguments, check_output_dir
from .signals import Terminated
from flutter.casefile.validate import CaseError
from flutter.nep.contours import ContourError


#: The case fields that place the contours of each command's eigenvalue searches: named when a
#: solver cannot place its contour (ContourError), so the user knows what to change.
CONTOUR_FIELDS = {
    "response": "`response.mu_rad_s`, `response.theta_max`, `response.n_nodes` or `response.root_band`",
}
FLUTTER_CONTOUR_FIELDS = "`flutter.band_high`, `flutter.band_low`, `flutter.g_min` or `flutter.stretch`"




class Progress:
    """Progress of long loops on stderr: a rewritten line on a terminal, a few lines otherwise."""

    def __init__(self, label: str, stream=None, min_seconds: float = 1.0):
        self.label, self.stream = label, stream or sys.stderr
        self.start = time.perf_counter()
        self.min_seconds = min_seconds
        self.last_fraction = 0.0

    def __call__(self, k: int, n: int) -> None:
        signals.check()   # a safe point for a signal received during an import or a finalizer
        elapsed = time.perf_counter() - self.start
        if elapsed < self.min_seconds:
            return
        fraction = k / n
        tty = getattr(self.stream, "isatty", lambda: False)()
        if tty:
            end = "\n" if k == n else ""
            self.stream.write(f"\r{self.label}: {k}/{n} ({elapsed:.1f} s){end}")
        elif fraction - self.last_fraction >= 0.25 or k == n:
            self.stream.write(f"{self.label}: {k}/{n} ({elapsed:.1f} s)\n")
            self.last_fraction = fraction
        self.stream.flush()


class OneLineParser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose usage errors are one line on stderr, exit status 2 (argparse
    prints the usage first: four lines and more); the sub-command parsers are of this class too."""

    def error(self, message):
        self.exit(2, f"{self.prog}: {' '.join(message.split())} (see `{self.prog} --help`)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="flutter-analysis",
                                     description="Flutter analysis of lifting surfaces in incompressible flow")
    parser.add_argument("--version", action="version", version=f"flutter-analysis {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for name, command in commands.COMMANDS.items():
        p = sub.add_parser(name, help=command.help, description=command.help, epilog=command.epilog or None,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        if command.takes_case:
            p.add_argument("case", help=command.input)
        command.arguments(p)
        if command.takes_case:
            _limit_arguments(p)
    return parser


def _limit_arguments(p):
    limits = p.add_argument_group("resource limits (docs/limits.md)")
    limits.add_argument("--force", action="store_true",
                        help="go on when the resource estimate exceeds the caps (the estimate is printed)")
    limits.add_argument("--max-memory-gb", type=_positive, metavar="GB",
                        help=f"memory cap of the estimate (default: FLUTTER_MAX_MEMORY_GB, else {DEFAULT_MEMORY_GB:g})")
    limits.add_argument("--max-hours", type=_positive, metavar="H",
                        help=f"time cap of the estimate (default: FLUTTER_MAX_HOURS, else {DEFAULT_HOURS:g})")


def _positive(text):
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not (value > 0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"must be a number > 0, got {text!r}")
    return value


def prepare(args) -> None:
    """Before any computation: the output paths, the case file and its resource estimate (or the
    command's own checks)."""
    check_output_arguments(args)
    own = commands.COMMANDS[args.command].prepare
    if own is not None:
        own(args)
        return
    from flutter.casefile import load_case   # here, not at import: ``--help`` loads no analysis

    case = load_case(args.case)
    if getattr(args, "out", "") is None:
        check_output_dir(commands.default_out(case))
    caps = budget.Caps.from_settings(args.max_memory_gb, args.max_hours)
    parts = budget.check(case, args.command, caps, force=args.force)
    if args.force:
        print(f"flutter-analysis: {budget.describe(parts)} (--force)", file=sys.stderr)


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    previous = signals.install()
    try:
        command = commands.COMMANDS[args.command]
        with warnings.catch_warnings():
            warnings.simplefilter("always", UnusedOptionWarning)
            warnings.showwarning = _one_line_warnings()
            if command.takes_case:
                prepare(args)
            code = int(command.run(args, Progress) or 0)
        signals.check()
        return code
    except (CaseError, commands.InputError, OutputError, BudgetError) as exc:
        return _fail(str(exc), 2)
    except ContourError as exc:  # the search region the case sets up cannot hold a contour
        fields = CONTOUR_FIELDS.get(args.command, FLUTTER_CONTOUR_FIELDS)
        return _fail(f"{args.case}: the eigenvalue search cannot place its contour ({exc}); "
                     f"change {fields} (docs/cases.md, docs/limits.md)", 2)
    except MemoryError:
        return _fail("out of memory: the case needs more memory than this machine gives it "
                     "(see the resource estimate, docs/limits.md)", 2)
    except KeyboardInterrupt:
        return _fail("interrupted (SIGINT); no results written", 130)
    except Terminated:
        return _fail("terminated (SIGTERM); no results written", 143)
    except OSError as exc:  # the environment: disk full, permissions changed during the run
        where = f" {exc.filename}" if exc.filename else ""
        return _fail(f"cannot write{where}: {exc.strerror or exc}", 2)
    except Exception as exc:  # an internal failure: say what and where, exit 1
        import traceback

        traceback.print_exc()
        print(f"flutter-analysis: internal error: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    finally:
        signals.restore(previous)


def _one_line_warnings():
    """A ``warnings.showwarning`` that writes each warning once, in one line on stderr (an option
    that was given but is not used, say; the case file is read more than once in a run)."""
    seen = set()

    def show(message, category, filename, lineno, file=None, line=None):
        text = " ".join(str(message).split())
        if text not in seen:
            seen.add(text)
            print(f"flutter-analysis: warning: {text}", file=sys.stderr)

    return show


def _fail(message: str, code: int) -> int:
    print(f"flutter-analysis: {' '.join(message.split())}", file=sys.stderr)
    return code


if __name__ == "__main__":
    sys.exit(main())
