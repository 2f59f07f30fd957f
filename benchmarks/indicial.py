"""Benchmark of the indicial solver (prints what it measures).

1. The paper case: cropped delta, 24 x 20 grid (290 elements), six modes, r = 1 and 2 (12
   right-hand sides), 100 steps and the steady limit; the best of several runs.
   The same with pressure="continuous", and both schemes from one march.
2. The bare linear algebra of the same size in the same run: one LU of the wing matrix plus
   100 back-substitutions with the same 12 right-hand sides, and the ratio.
3. A fine grid (i_s = 96, j_s = 80, 4520 elements, 400 steps) in a child process, for its time
   and peak memory (ru_maxrss of the child).
4. How time grows with elements N and steps n (a small sweep).

Run: python benchmarks/indicial.py [--skip-fine]
"""
from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import time

from scipy.linalg import lu_factor, lu_solve

from aero import kernel
from aero.grid import ControlSurface, Planform, make_grid
from aero.indicial import mode_arrays, solve_indicial, solve_indicial_schemes
from aero.modes import stark_modes


def paper_grid(i_s=24, j_s=20):
    pf = Planform.from_aspect_ratio(2.4, 0.17, "cropped_delta")
    return make_grid(pf, i_s, j_s, [ControlSurface("flap", 20 / 81, 52 / 81, 1.75)], rule="leading_edge")


def best_of(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def bare_linear_algebra(grid, n_steps):
    """One LU of W and n_steps back-substitutions with the 12 right-hand sides."""
    W = kernel.wing_matrix(grid)
    w, _, _ = mode_arrays(grid, stark_modes())

    def run():
        lu = lu_factor(W)
        for _ in range(n_steps):
            lu_solve(lu, w)
    return run


def fine_child():
    g = paper_grid(96, 80)
    t0 = time.perf_counter()
    r = solve_indicial(g, stark_modes(), n_steps=400)
    dt = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024**2
    print(f"{g.n_elements} {dt:.3f} {peak:.3f} {r.T_mean:.4f} {r.K_inf[1, 0, 0]:.5f}")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--skip-fine", action="store_true")
    parser.add_argument("--fine-child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.fine_child:
        return fine_child()

    g = paper_grid()
    modes = stark_modes()
    solve_indicial(g, modes, 100)  # warm-up (imports, caches)
    t_solver = best_of(lambda: solve_indicial(g, modes, 100), 7)
    t_bare = best_of(bare_linear_algebra(g, 100), 7)
    print("paper case: cropped delta 24 x 20 (290 elements), 6 modes, r = 1 and 2, 100 steps + steady limit")
    print(f"  solver                         {1e3 * t_solver:8.2f} ms   (target < 100 ms)")
    print(f"  bare LU + 100 back-substitutions {1e3 * t_bare:6.2f} ms")
    print(f"  ratio solver / bare            {t_solver / t_bare:8.2f}     (target <= 3)")
    t_cont = best_of(lambda: solve_indicial(g, modes, 100, pressure="continuous"), 7)
    t_both = best_of(lambda: solve_indicial_schemes(g, modes, 100), 7)
    print(f"  pressure='continuous'          {1e3 * t_cont:8.2f} ms   (joint fit of C(0) and T per pair)")
    print(f"  both schemes from one march    {1e3 * t_both:8.2f} ms   (solve_indicial_schemes)")

    print("scaling (6 modes, r = 1 and 2): time [s] by elements N and steps n")
    for i_s, j_s in ((24, 20), (48, 40), (96, 80)):
        gg = paper_grid(i_s, j_s)
        row = []
        for n in (100, 200, 400):
            row.append(best_of(lambda: solve_indicial(gg, modes, n), 1 if i_s == 96 else 2))
        print(f"  N = {gg.n_elements:5d}: " + "  ".join(f"n={n}: {t:7.3f}" for n, t in zip((100, 200, 400), row)))

    if not args.skip_fine:
        out = subprocess.run([sys.executable, __file__, "--fine-child"], capture_output=True, text=True, check=True)
        n_el, dt, peak, T, k11 = out.stdout.split()
        print(f"fine grid: i_s = 96, j_s = 80 ({n_el} elements), 400 steps, 6 modes, r = 1 and 2")
        print(f"  time {float(dt):.2f} s (target < 30 s), peak memory {float(peak):.2f} GB (target < 4 GB)")
        print(f"  T_mean = {T}, K2_inf(plunge, plunge) = {k11}")


if __name__ == "__main__":
    main()
