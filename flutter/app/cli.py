"""Command-line interface: ``flutter-analysis COMMAND CASE.toml [options]``.

Exit status: 0 on success; 2 for bad input (one line on stderr naming the file, the field and
the rule); 1 for an internal failure. Outputs are written atomically.
"""
from __future__ import annotations

import argparse
import sys
import time

from aero import __version__

from . import commands
from flutter.casefile import CaseError


class Progress:
    """Progress of long loops on stderr: a rewritten line on a terminal, a few lines otherwise."""

    def __init__(self, label: str, stream=None, min_seconds: float = 1.0):
        self.label, self.stream = label, stream or sys.stderr
        self.start = time.perf_counter()
        self.min_seconds = min_seconds
        self.last_fraction = 0.0

    def __call__(self, k: int, n: int) -> None:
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


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="flutter-analysis",
                                     description="Flutter analysis of lifting surfaces in incompressible flow")
    parser.add_argument("--version", action="version", version=f"flutter-analysis {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for name, command in commands.COMMANDS.items():
        p = sub.add_parser(name, help=command.help, description=command.help, epilog=command.epilog or None,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        p.add_argument("case", help="case file (TOML)")
        command.arguments(p)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        command = commands.COMMANDS[args.command]
        return int(command.run(args, Progress) or 0)
    except CaseError as exc:
        print(f"flutter-analysis: {exc}", file=sys.stderr)
        return 2
    except commands.InputError as exc:
        print(f"flutter-analysis: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("flutter-analysis: interrupted", file=sys.stderr)
        return 1
    except Exception as exc:  # an internal failure: say what and where, exit 1
        import traceback

        traceback.print_exc()
        print(f"flutter-analysis: internal error: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
