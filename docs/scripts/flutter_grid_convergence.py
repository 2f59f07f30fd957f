"""Flutter speed and frequency of the bundled cases (and the minimal case of docs/cases.md) on the
bundled grid and on grids that halve dx and dy and double the steps, with the case's default A(p).

Prints one line per case and grid: the first flutter point (density, speed, frequency) per density.
(Stark's grids for the indicial run; the conforming grids of the default A(p) have their study in
docs/scripts/conforming_convergence.py, which the table of docs/cases.md comes from.)
Run from the repository's folder: ``python docs/scripts/flutter_grid_convergence.py [--quick]``.
"""
import re
import sys
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from flutter.app import pipeline  # noqa: E402
from flutter.casefile import parse_case  # noqa: E402


def minimal_case() -> dict:
    text = (ROOT / "docs" / "cases.md").read_text()
    return tomllib.loads(re.search(r"```toml\n(.*?)```", text, re.S).group(1))


def flutter_points(data: dict, name: str, i_s: int, j_s: int, steps: int):
    data = {**data, "grid": {**data.get("grid", {}), "i_s": i_s, "j_s": j_s, "steps": steps}}
    case = parse_case(data, name)
    result = pipeline.flutter(case)
    return [(d, result.first_flutter(d)) for d in case.sections["flight"].densities_kg_m3]


def main(quick: bool = False):
    cases = [("my_wing", minimal_case(), (8, 20, 80)),
             ("cropped_delta", tomllib.loads((ROOT / "cases/cropped_delta.toml").read_text()), (24, 20, 100)),
             ("goland", tomllib.loads((ROOT / "cases/goland.toml").read_text()), (10, 24, 100))]
    factors = (1, 2) if quick else (0.5, 1, 2, 4)
    for name, data, (i_s, j_s, steps) in cases:
        for f in factors:
            if f == 0.5 and name != "my_wing":
                continue
            grid = (int(i_s * f), int(j_s * f), int(steps * f))
            t0 = time.perf_counter()
            points = flutter_points(data, name + ".toml", *grid)
            text = ", ".join(f"rho {d:.4g}: {p.speed_m_s:.2f} m/s {p.frequency_hz:.3f} Hz" if p else f"rho {d:.4g}: none"
                             for d, p in points)
            print(f"{name:14s} {grid[0]:3d} x {grid[1]:3d}, {grid[2]:4d} steps: {text}  ({time.perf_counter() - t0:.1f} s)",
                  flush=True)


if __name__ == "__main__":
    main("--quick" in sys.argv)
