"""Time and peak memory of the indicial solve against its bare linear algebra.

For the paper case (cases/cropped_delta.toml: 24 x 20, 100 steps) and the 96 x 80 grid with 400
steps (``grid.rule = "trailing_edge"``, as in benchmarks/budget.py), prints

- the wall time of the indicial solve (``flutter.app.pipeline.indicial``: the case's scheme);
- the "bare linear algebra" floor: one ``lu_factor`` of W plus the back-substitutions the solve
  needs (``lu_solve`` of the t = 0 right-hand sides, and with W^T of the trailing-edge selectors
  and the weights), and the ratio solve / floor; and benchmarks/indicial.py's floor, one LU plus
  one back-substitution of the 2 n_m right-hand sides per step (what marching by solves costs),
  the one the target of "1.2 times its bare linear algebra" refers to;
- the peak traced memory (tracemalloc) of the solve, also as a multiple of 8 N^2 (the size of W).

Times are the best of several runs (one for the large grid); memory from a separate traced run.
Run: ``python benchmarks/indicial_memory.py [--skip-fine]``. To compare with older code, put that
code first on PYTHONPATH.
"""
from __future__ import annotations

import argparse
import sys
import tracemalloc
from dataclasses import replace
from pathlib import Path

import numpy as np
from scipy.linalg import lu_factor, lu_solve

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.append(str(ROOT))

from aero import kernel  # noqa: E402
from aero.modes import mode_arrays  # noqa: E402
from flutter.app import pipeline  # noqa: E402
from flutter.casefile import load_case  # noqa: E402
from indicial import best_of  # noqa: E402  (benchmarks/ is the script's folder)


def traced_peak(fn):
    tracemalloc.start()
    fn()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak


def bare(case):
    """One LU of W and the back-substitutions of the solve (W assembled outside the timing)."""
    grid = case.make_grid()
    modes = pipeline.aero_modes(case)
    W = kernel.wing_matrix(grid, case.aero.symmetry)
    w, g, g_up = mode_arrays(grid, modes)
    rhs_T = np.hstack([np.zeros((grid.n_elements, grid.j_s)), g, g_up])

    def run():
        lu = lu_factor(W)
        lu_solve(lu, rhs_T, trans=1)
        lu_solve(lu, w)

    def per_step():
        lu = lu_factor(W)
        for _ in range(case.grid.steps):
            lu_solve(lu, w)
    return run, per_step


def report(label, case, repeat):
    pipeline.indicial(case)                          # warm-up
    t_solve = best_of(lambda: pipeline.indicial(case), repeat)
    minimal, per_step = bare(case)
    t_bare = best_of(minimal, repeat)
    t_steps = best_of(per_step, repeat)
    peak = traced_peak(lambda: pipeline.indicial(case))
    n = case.make_grid().n_elements
    print(f"{label} ({n} elements, {case.grid.steps} steps)", flush=True)
    print(f"  indicial solve                 {t_solve:9.4f} s", flush=True)
    print(f"  bare LU + back-substitutions   {t_bare:9.4f} s", flush=True)
    print(f"  ratio solve / bare             {t_solve / t_bare:9.2f}", flush=True)
    print(f"  LU + {case.grid.steps} back-substitutions     {t_steps:9.4f} s   (benchmarks/indicial.py's floor: "
          "one solve per step)", flush=True)
    print(f"  ratio solve / that             {t_solve / t_steps:9.2f}   (target <= 1.2 on the paper case)",
          flush=True)
    print(f"  peak traced memory             {peak / 1e6:9.1f} MB  (8 N^2 = {8e-6 * n * n:.1f} MB; "
          f"{peak / (8.0 * n * n):.2f} x 8 N^2)", flush=True)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--skip-fine", action="store_true")
    args = parser.parse_args()
    import aero
    print(f"aero from {Path(aero.__file__).parent}")
    delta = load_case(ROOT / "cases" / "cropped_delta.toml")
    report("paper case 24 x 20", delta, 9)
    if not args.skip_fine:
        fine = replace(delta, grid=replace(delta.grid, i_s=96, j_s=80, steps=400, rule="trailing_edge"))
        report("fine grid 96 x 80", fine, 1)


if __name__ == "__main__":
    main()
