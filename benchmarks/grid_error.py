"""Cost of the grid-error estimate of a flutter run (flutter.app.grid_error).

Times the bundled cropped delta's flutter analysis (the A(p) fit on its conforming grid and the
sweep) without the estimate, then the estimate alone (two companion grids, their fits and the
flutter point by Newton), in the same process, and prints the ratio estimate/analysis (the
requirement: at most 1/3). Run: python benchmarks/grid_error.py [CASE.toml]
"""
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from flutter.app import grid_error, pipeline
from flutter.casefile import load_case


def main(path):
    case = load_case(path)
    t0 = time.perf_counter()
    source = pipeline.oscillating_source(case)
    aero = pipeline.aero_model(case, source=source)
    result = pipeline.flutter(case, aero=aero)
    t1 = time.perf_counter()
    est = grid_error.estimate(case, result, aero, source)
    t2 = time.perf_counter()
    print(est.text())
    print(f"analysis without the estimate: {t1 - t0:.2f} s; estimate: {t2 - t1:.2f} s; "
          f"ratio estimate/analysis = {(t2 - t1) / (t1 - t0):.3f} (required <= 0.333)")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else Path(__file__).resolve().parents[1] / "cases" / "cropped_delta.toml")
