"""Benchmark of the flutter sweep (prints what it measures).

The model: Stark's cropped delta (cases/cropped_delta.toml) with all six modes of Eq. 27, A(p) of Eq. 34 from the
indicial solver (phi = 1/(1 + t/T)^3, T fitted), the illustrative plate structure of the case,
rho = 1.225 kg/m^3. The sweep: 200 speeds from 5 to 200 m/s.

1. The nonlinear method (``flutter.sweep.tracking.nonlinear``) with a winding-number count at every
   speed and a full Beyn sweep every 20 speeds: total time, time per speed, how the count
   checks and residuals went (best of ``--repeat`` runs).
2. The p-k method on the same speeds and model, and the ratio of the two times.
3. The k-method on its default k grid (400 reduced frequencies), for reference.
4. The generic solver alone (``flutter.nep.solve``): 200 solves of a 6 x 6 random quadratic
   eigenvalue problem (Circle(2j, 2.5), 64 nodes, with the winding count; the problem of
   tests/test_nep.py), by Beyn and by the companion linearization (its peer), and their ratio.
   The test suite asserts no wall time; docs/nep.md quotes this one.

Run: python benchmarks/flutter_sweep.py [--repeat 5] [--speeds 200] [--nep-only]
"""
from __future__ import annotations

import argparse
from dataclasses import replace
import time
from pathlib import Path


import numpy as np

from flutter.app import pipeline
from flutter.casefile import load_case
from flutter.options import FlutterOptions
from flutter.sweep.methods import METHODS

ROOT = Path(__file__).resolve().parents[1]


def best_of(fn, repeat, clock=time.perf_counter):
    """(best, median, last result) of ``repeat`` runs of ``fn`` timed by ``clock`` (seconds)."""
    times, out = [], None
    for _ in range(repeat):
        t = clock()
        out = fn()
        times.append(clock() - t)
    return min(times), float(np.median(times)), out


def six_coordinate_problem():
    """The benchmark model: the cropped delta with all six coordinates of Eq. 27 (the case's
    [flutter] table keeps five: no flap plunge) and the case's A(p) -> (case, FlutterProblem)."""
    case = load_case(ROOT / "cases" / "cropped_delta.toml")
    six = replace(case.sections["flutter"], modes=None)
    case = replace(case, sections={**case.sections, "flutter": six})
    return case, pipeline.flutter_problem(case)


def quadratic_six(seed=3, damping=0.05):
    """M s^2 + C s + K with random SPD 6 x 6 M, K and small SPD C (tests/test_nep.py's quadratic(6, 3))."""
    from flutter.nep import PolynomialProblem

    rng = np.random.default_rng(seed)

    def spd(n):
        a = rng.standard_normal((n, n))
        return a @ a.T + n * np.eye(n)

    M, K, C = spd(6), 10.0 * spd(6), damping * spd(6)
    return PolynomialProblem([K, C, M])


def nep_sweep(repeat, n_solves=200):
    """Part 4: best-of times of ``n_solves`` solves by beyn and by linearize -> printed lines."""
    from flutter.nep import Circle, solve

    problem, contour = quadratic_six(), Circle(2j, 2.5)
    out = {}
    for method in ("beyn", "linearize"):
        solve(problem, contour, method)   # warm-up
        best, med, results = best_of(lambda m=method: [solve(problem, contour, m) for _ in range(n_solves)], repeat)
        out[method] = (best, med, all(r.ok for r in results))
    (tb, mb, okb), (tl, ml, okl) = out["beyn"], out["linearize"]
    return [f"\nnep.solve, 6 x 6 quadratic, {n_solves} solves, 64 nodes with counts: beyn {tb:.3f} s "
            f"(median {mb:.3f} s, {1e3 * tb / n_solves:.2f} ms per solve, all ok: {okb}); "
            f"linearize {tl:.3f} s (median {ml:.3f} s, all ok: {okl}); beyn / linearize = {tb / tl:.2f}"]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--speeds", type=int, default=200)
    ap.add_argument("--nep-only", action="store_true", help="only part 4 (the generic solver)")
    args = ap.parse_args(argv)
    if args.nep_only:
        print("\n".join(nep_sweep(args.repeat)).lstrip())
        return

    t = time.perf_counter()
    case, problem = six_coordinate_problem()
    t_setup = time.perf_counter() - t
    speeds = np.linspace(5.0, 200.0, args.speeds)
    rho = [1.225]
    opts = FlutterOptions()
    print(f"model: {case.name}, n = {problem.n} modes {problem.names}, T = {problem.aero.T:.4f} L/U, "
          f"k = {problem.aero.k}; indicial + A(p) + structure set-up {t_setup:.2f} s (not timed below)")
    print(f"sweep: {speeds.size} speeds {speeds[0]:g} ... {speeds[-1]:g} m/s, rho = {rho[0]} kg/m^3, "
          f"contour nodes {opts.n_nodes}, full contour sweep every {opts.sweep_every} speeds")

    t_nl, med_nl, r = best_of(lambda: METHODS["nonlinear"](problem, speeds, rho, opts), args.repeat)
    sweeps = sum(c.sweep for c in r.count_checks)
    ok = sum(c.ok for c in r.count_checks)
    print(f"\nnonlinear: {t_nl:.3f} s (median {med_nl:.3f} s of {args.repeat}), "
          f"{1e3 * t_nl / speeds.size:.2f} ms per speed")
    print(f"  count checks: {ok}/{len(r.count_checks)} speeds with roots found == winding count "
          f"(count {min(c.winding_count for c in r.count_checks)}..{max(c.winding_count for c in r.count_checks)}), "
          f"{sweeps} full Beyn sweeps; max relative residual {r.max_residual:.2e}; flags: {len(r.flags)}")
    for c in r.flutter:
        print(f"  flutter: {c.branch} at U = {c.speed_m_s:.10g} m/s, f = {c.frequency_hz:.10g} Hz")

    t_pk, med_pk, rp = best_of(lambda: METHODS["pk"](problem, speeds, rho, opts), args.repeat)
    print(f"\np-k: {t_pk:.3f} s (median {med_pk:.3f} s), {1e3 * t_pk / speeds.size:.2f} ms per speed; "
          f"nonlinear / p-k = {t_nl / t_pk:.2f}")
    for c in rp.flutter:
        print(f"  flutter: {c.branch} at U = {c.speed_m_s:.10g} m/s, f = {c.frequency_hz:.10g} Hz")

    t_k, med_k, rk = best_of(lambda: METHODS["k"](problem, speeds, rho, opts), args.repeat)
    print(f"\nk-method: {t_k:.3f} s (median {med_k:.3f} s) for {opts.n_k} reduced frequencies")
    for c in rk.flutter:
        print(f"  flutter: {c.branch} at U = {c.speed_m_s:.10g} m/s, f = {c.frequency_hz:.10g} Hz")
    verdict = "meets" if t_nl < 2.0 else "MISSES"
    print(f"\n{verdict} the 2 s target for {speeds.size} speeds with count checks ({t_nl:.3f} s)")
    print("\n".join(nep_sweep(args.repeat)))


if __name__ == "__main__":
    main()
