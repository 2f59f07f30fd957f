"""Cost of the grid-error estimate of a flutter run (flutter.app.grid_error).

Two rows, both measured in this run:

1. the requirement as stated for the tool: the ``flutter`` command on the bundled case with the
   estimate against the same command without it (``[grid] error_estimate = false``), as a user runs
   them (fresh interpreters, interleaved, best of ``--repeat``): the extra time over the command
   without it (at most 1/3);
2. in-process, after a warm-up: the analysis (the A(p) fit on the conforming grid and the sweep)
   and the estimate alone (two companion grids, their fits and the flutter point by Newton), best
   of ``--repeat`` each, and their ratio (the estimate's share of the analytic work).

Run: python benchmarks/grid_error.py [CASE.toml] [--repeat N]
"""
import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from flutter.app import grid_error, pipeline  # noqa: E402
from flutter.casefile import load_case  # noqa: E402


def command_seconds(path: Path) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "flutter", "flutter", str(path)], check=True, cwd=ROOT,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def without_estimate(path: Path) -> Path:
    """A copy of the case file beside it (its relative paths hold) with ``[grid] error_estimate =
    false``; the caller removes it."""
    text = path.read_text().replace("[grid]\n", "[grid]\nerror_estimate = false\n", 1)
    with tempfile.NamedTemporaryFile("w", dir=path.parent, prefix=".bench-", suffix=".toml", delete=False) as f:
        f.write(text)
    return Path(f.name)


def main(path: Path, repeat: int) -> None:
    plain = without_estimate(path)
    try:
        with_, without = [], []
        for _ in range(repeat):
            with_.append(command_seconds(path))
            without.append(command_seconds(plain))
    finally:
        plain.unlink()
    a, b = min(with_), min(without)
    print(f"1. `flutter {path.name}`: {a:.2f} s with the estimate, {b:.2f} s without (best of {repeat}): "
          f"the estimate adds {(a - b) / b:.3f} of the command (required <= 0.333)")

    case = load_case(path)
    source = pipeline.oscillating_source(case)
    aero = pipeline.aero_model(case, source=source)
    result = pipeline.flutter(case, aero=aero)          # warm-up: first calls and lazy imports
    grid_error.estimate(case, result, aero, source)
    analysis, estimate = [], []
    for _ in range(repeat):
        t0 = time.perf_counter()
        source = pipeline.oscillating_source(case)
        aero = pipeline.aero_model(case, source=source)
        result = pipeline.flutter(case, aero=aero)
        t1 = time.perf_counter()
        est = grid_error.estimate(case, result, aero, source)
        t2 = time.perf_counter()
        analysis.append(t1 - t0)
        estimate.append(t2 - t1)
    print(f"2. in-process (warm): analysis {min(analysis):.2f} s, estimate {min(estimate):.2f} s "
          f"(best of {repeat}): ratio {min(estimate) / min(analysis):.3f}")
    print(f"   {est.text()}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("case", nargs="?", default=str(ROOT / "cases" / "cropped_delta.toml"))
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    main(Path(args.case).resolve(), args.repeat)
