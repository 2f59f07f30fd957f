"""Grid convergence of the flutter point and of the flap's hinge-moment entries on conforming grids
(aero.conforming), the tables of docs/validation.md §10 and the grid guidance of docs/cases.md.

For the cropped delta (grid family i_s = 5 m, j_s = 8 m: the knots of the mappings are the same on
every member) and Goland's wing (no knots: any counts), on four or more grids: the first flutter
point per density, A_ff(ik) (flap rotation row and column) at k = 0.5 and 0.88, the observed order
from the three finest grids and the Richardson-extrapolated value (flutter.app.grid_error).
Slow (the finest grids take minutes); tests do not run it.
Run from the repository's folder: ``python docs/scripts/conforming_convergence.py [--quick]``.
"""
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from flutter.app import grid_error, pipeline
from flutter.casefile import load_case

GRIDS = {"cropped_delta": [(20, 16), (30, 24), (40, 32), (60, 48), (80, 64)],
         "goland": [(5, 12), (10, 24), (14, 34), (20, 48), (40, 96)]}


def extrapolate(counts, values):
    """(order, extrapolated value) from the three finest grids (None, nan when not monotone)."""
    h = [1.0 / np.sqrt(i * j) for i, j in counts[-3:]][::-1]
    v = values[-3:][::-1]
    q = grid_error.observed_order(h, v)
    if q is None:
        return None, float("nan")
    r = h[1] / h[0]
    return q, v[0] - (v[1] - v[0]) / (r**q - 1.0)


def main(quick=False):
    for name, grids in GRIDS.items():
        case = load_case(ROOT / "cases" / f"{name}.toml")
        grids = grids[:-1] if quick else grids
        rows = {}
        ff = []
        for counts in grids:
            c = grid_error.with_counts(case, counts)
            t = time.perf_counter()
            src = pipeline.oscillating_source(c)
            result = pipeline.flutter(c, aero=pipeline.aero_model(c, source=src))
            if "flap_rotation" in src.names:
                f = src.names.index("flap_rotation")
                ff.append(src.A(1j * np.array([0.5, 0.88]))[:, f, f])
            for rho in result.densities_kg_m3:
                p = result.first_flutter(rho)
                rows.setdefault(rho, []).append((p.speed_m_s, p.frequency_hz))
            print(f"{name} {counts[0]}x{counts[1]} ({c.make_aero_grid().n_elements} panels): "
                  + "; ".join(f"rho {rho:g}: {v[-1][0]:.4f} m/s {v[-1][1]:.4f} Hz" for rho, v in rows.items())
                  + (f"; A_ff(0.5i) = {ff[-1][0]:.5f}, A_ff(0.88i) = {ff[-1][1]:.5f}" if ff else "")
                  + f"  [{time.perf_counter() - t:.1f} s]", flush=True)
        for rho, v in rows.items():
            for label, col in (("speed", 0), ("frequency", 1)):
                q, x = extrapolate(grids, [p[col] for p in v])
                print(f"{name} rho {rho:g} {label}: observed order {q if q is None else round(q, 2)}, "
                      f"extrapolated {x:.4f}")
        if ff:
            for kk, k in enumerate((0.5, 0.88)):
                for part in ("real", "imag"):
                    vals = [getattr(a[kk], part) for a in ff]
                    q, x = extrapolate(grids, vals)
                    print(f"{name} A_ff({k}i).{part}: observed order {q if q is None else round(q, 2)}, "
                          f"extrapolated {x:.5f}")


if __name__ == "__main__":
    main("--quick" in sys.argv)
