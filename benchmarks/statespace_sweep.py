"""Benchmark: the state-space eigenvalue sweep against the nonlinear sweep (prints what it measures).

The model and speeds of ``benchmarks/flutter_sweep.py``: Stark's cropped delta
(cases/cropped_delta.toml) with all six coordinates of Eq. 27, A(p) of Eq. 34 from the indicial
solver, rho = 1.225 kg/m^3, 200 speeds from 5 to 200 m/s.

1. The nonlinear method (``flutter.tracking.nonlinear``) on the phi model: contour roots, count
   checks, continuation (best of ``--repeat``).
2. A Roger fit with 4 lags (``aero.rfa.roger``) to the same phi model's A(ik), k in
   [0.01, 2], made once (not timed), and ``flutter.statespace.state_space_sweep`` on it:
   all eigenvalues of the state matrix at every speed, their eigenvectors (coordinate part),
   the branch assignment (MAC + predicted distance, linear_sum_assignment), labels, residuals,
   flutter refinement and divergence (best of ``--repeat``).
3. The ratio of the two times, measured in this one run, against the target of 20.

Run: python benchmarks/statespace_sweep.py [--repeat 5] [--speeds 200] [--lags 4]
"""
from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from aero.rfa import roger
from flutter.app import pipeline
from flutter.casefile import load_case
from flutter.options import FlutterOptions
from flutter.statespace import rational_parts, root_kind, state_space_sweep
from flutter.tracking import METHODS

ROOT = Path(__file__).resolve().parents[1]


def best_of(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), float(np.median(times)), out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--speeds", type=int, default=200)
    ap.add_argument("--lags", type=int, default=4)
    args = ap.parse_args(argv)

    case = load_case(ROOT / "cases" / "cropped_delta.toml")
    six = replace(case.sections["flutter"], modes=None)  # all six coordinates, as flutter_sweep.py
    case = replace(case, sections={**case.sections, "flutter": six})
    problem = pipeline.flutter_problem(case)
    speeds = np.linspace(5.0, 200.0, args.speeds)
    rho = [1.225]
    opts = FlutterOptions()
    t = time.perf_counter()
    fit = roger(problem.aero, n_lags=args.lags, k_min=0.01, k_max=2.0)
    t_fit = time.perf_counter() - t
    rational = replace(problem, aero=fit)
    print(f"model: {case.name}, n = {problem.n} coordinates {problem.names}")
    print(f"Roger fit: {args.lags} lags {np.round(fit.lags, 4).tolist()} [U/L], {fit.n_lag} lag states "
          f"(residue ranks {list(fit.pole_ranks)}), max entry error {np.max(fit.fit_error):.2e} on k in "
          f"[0.01, 2]; fitted in {t_fit:.2f} s (not timed below)")
    print(f"sweep: {speeds.size} speeds {speeds[0]:g} ... {speeds[-1]:g} m/s, rho = {rho[0]} kg/m^3")

    t_nl, med_nl, r = best_of(lambda: METHODS["nonlinear"](problem, speeds, rho, opts), args.repeat)
    print(f"\nnonlinear (phi model): {t_nl:.3f} s (median {med_nl:.3f} s of {args.repeat}), "
          f"{1e3 * t_nl / speeds.size:.2f} ms per speed; count checks ok {sum(c.ok for c in r.count_checks)}/"
          f"{len(r.count_checks)}, max residual {r.max_residual:.1e}")
    for c in r.flutter:
        print(f"  flutter: {c.branch} at U = {c.speed_m_s:.10g} m/s, f = {c.frequency_hz:.10g} Hz")

    t_ss, med_ss, rs = best_of(lambda: state_space_sweep(rational, speeds, rho, opts), args.repeat)
    n_lag = sum(root_kind(b.name) == "lag" for b in rs.branches)
    n_states = 2 * problem.n + rational_parts(rational).R.shape[0]
    print(f"\nstate space (Roger, {n_states} states: lag part at numerical rank 1e-10): {t_ss:.4f} s (median {med_ss:.4f} s), "
          f"{1e3 * t_ss / speeds.size:.3f} ms per speed; {len(rs.branches)} branches ({n_lag} lag), "
          f"max residual {rs.max_residual:.1e}, flags {len(rs.flags)}")
    for c in rs.flutter:
        print(f"  flutter: {c.branch} at U = {c.speed_m_s:.10g} m/s, f = {c.frequency_hz:.10g} Hz")
    ratio = t_nl / t_ss
    verdict = "meets" if ratio >= 20 else "MISSES"
    print(f"\nnonlinear / state space = {ratio:.1f} (best of {args.repeat} each, this run): {verdict} the 20x target")


if __name__ == "__main__":
    main()
