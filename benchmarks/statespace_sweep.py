"""Benchmark: the state-space eigenvalue sweep against the nonlinear sweep (prints what it measures).

The model and speeds of ``benchmarks/flutter_sweep.py``: Stark's cropped delta
(cases/cropped_delta.toml) with all six coordinates of Eq. 27, the case's A(p)
(``flutter.app.pipeline.aero_model``), rho = 1.225 kg/m^3, 200 speeds from 5 to 200 m/s.

1. The nonlinear method (``flutter.sweep.tracking.nonlinear``) on that A(p): contour roots, count
   checks, continuation (best of ``--repeat``).
2. A Roger fit with 4 lags and a minimum-state fit with 4 states (``aero.rational``) to the same
   model's A(ik), k in [0.01, 2], made once (not timed), and ``flutter.sweep.state_space.state_space_sweep``
   on each:
   all eigenvalues of the state matrix at every speed, their eigenvectors (coordinate part),
   the branch assignment (MAC + predicted distance, linear_sum_assignment), labels, residuals,
   flutter refinement and divergence (best of ``--repeat``).
3. The ratio of the two times, measured in this one run, against the target of 20, and the time
   of the sweep's stacked eigenvalue call alone (``np.linalg.eigvals`` of the state matrices at all
   speeds): nonlinear / that time bounds the ratio any sweep taking all eigenvalues so can reach;
   then the time of the eigenvectors the branches carry (``_null_vectors``, inverse iteration on
   T(s) at every kept root) and the rest of the sweep, as fractions of it.

Times are CPU seconds of this process (best of ``--repeat``); run with OPENBLAS_NUM_THREADS=1.

Run: OPENBLAS_NUM_THREADS=1 python benchmarks/statespace_sweep.py [--repeat 5] [--speeds 200] [--lags 4]
"""
from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np

from aero.rational import minimum_state, roger
from flutter_sweep import best_of as _best_of  # benchmarks/ is the script's folder
from flutter_sweep import six_coordinate_problem
from flutter.options import FlutterOptions
from flutter.statespace import rational_model, root_kind
from flutter.sweep import state_space_sweep
from flutter.sweep.state_space import _null_vectors, _stack, _sweep_system
from flutter.sweep.methods import METHODS



def best_of(fn, repeat):
    """``flutter_sweep.best_of`` in CPU seconds of this process (``time.process_time``: on the shared
    machine the wall clock measured the other processes' load)."""
    return _best_of(fn, repeat, clock=time.process_time)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--speeds", type=int, default=200)
    ap.add_argument("--lags", type=int, default=4)
    args = ap.parse_args(argv)

    case, problem = six_coordinate_problem()  # the model of flutter_sweep.py
    speeds = np.linspace(5.0, 200.0, args.speeds)
    rho = [1.225]
    opts = FlutterOptions()
    t = time.perf_counter()
    fits = {f"roger, {args.lags} lags": roger(problem.aero, n_lags=args.lags, k_min=0.01, k_max=2.0),
            f"minimum_state, {args.lags} states": minimum_state(problem.aero, n_lags=args.lags, k_min=0.01,
                                                                 k_max=2.0)}
    t_fit = time.perf_counter() - t
    print(f"model: {case.name}, n = {problem.n} coordinates {problem.names}, A(p): {type(problem.aero).__name__}")
    for label, fit in fits.items():
        print(f"{label}: poles {np.round(np.sort(fit.poles.real), 4).tolist()} [U/L], {fit.n_lag} lag states "
              f"(residue ranks {list(fit.pole_ranks)}), max entry error {np.max(fit.fit_error):.2e} on k in [0.01, 2]")
    print(f"fits made in {t_fit:.2f} s (not timed below)")
    print(f"sweep: {speeds.size} speeds {speeds[0]:g} ... {speeds[-1]:g} m/s, rho = {rho[0]} kg/m^3")

    t_nl, med_nl, r = best_of(lambda: METHODS["nonlinear"](problem, speeds, rho, opts), args.repeat)
    print(f"\nnonlinear (the case's A(p)): {t_nl:.3f} s (median {med_nl:.3f} s of {args.repeat}), "
          f"{1e3 * t_nl / speeds.size:.2f} ms per speed; count checks ok {sum(c.ok for c in r.count_checks)}/"
          f"{len(r.count_checks)}, max residual {r.max_residual:.1e}")
    for c in r.flutter:
        print(f"  flutter: {c.branch} at U = {c.speed_m_s:.10g} m/s, f = {c.frequency_hz:.10g} Hz")

    for label, fit in fits.items():
        rational = replace(problem, aero=fit)
        t_ss, med_ss, rs = best_of(lambda: state_space_sweep(rational, speeds, rho, opts), args.repeat)
        n_lag = sum(root_kind(b.name) == "lag" for b in rs.branches)
        n_states = 2 * problem.n + rational_model(rational).n_lag
        print(f"\nstate space ({label}, {n_states} states): {t_ss:.4f} s (median {med_ss:.4f} s), "
              f"{1e3 * t_ss / speeds.size:.3f} ms per speed; {len(rs.branches)} branches ({n_lag} lag), "
              f"max residual {rs.max_residual:.1e}, flags {len(rs.flags)}")
        for c in rs.flutter:
            print(f"  flutter: {c.branch} at U = {c.speed_m_s:.10g} m/s, f = {c.frequency_hz:.10g} Hz")
        ratio = t_nl / t_ss
        verdict = "meets" if ratio >= 20 else "MISSES"
        print(f"  nonlinear / state space = {ratio:.1f} (best of {args.repeat} each, this run): "
              f"{verdict} the 20x target")
        P = rational.at(rho=rho[0])
        sy = _sweep_system(P, rational_model(P))
        t_eig, _, _ = best_of(lambda: np.linalg.eigvals(_stack(sy, speeds)), args.repeat)
        print(f"  its stacked eigenvalue call alone ({speeds.size} x {n_states}^2, np.linalg.eigvals): {t_eig:.4f} s "
              f"= {t_eig / t_ss:.0%} of the sweep; nonlinear / eigenvalues alone = {t_nl / t_eig:.1f} "
              f"(the most any sweep that takes all eigenvalues this way can reach)")
        lam = np.linalg.eigvals(_stack(sy, speeds))
        t_vec, _, _ = best_of(lambda sy=sy, lam=lam: _null_vectors(sy, speeds, lam), args.repeat)
        print(f"  its eigenvectors (coordinate part, inverse iteration on T at every kept root): {t_vec:.4f} s "
              f"= {t_vec / t_ss:.0%}; nonlinear / (eigenvalues + eigenvectors) = {t_nl / (t_eig + t_vec):.1f}, "
              f"the rest of the sweep (tracking, labels, flutter points, branches) {t_ss - t_eig - t_vec:.4f} s "
              f"= {(t_ss - t_eig - t_vec) / t_ss:.0%}")


if __name__ == "__main__":
    main()
