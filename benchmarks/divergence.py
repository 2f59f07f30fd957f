"""Time of the divergence scan (flutter.sweep.roots.divergence_crossings) on a case, against the
loop it replaced: the smallest positive real root of det T near U_D was found by a Python loop of
400 single-point evaluations of T per offset; now one stacked evaluation of T and of det.

    python benchmarks/divergence.py [cases/typical_section.toml] [repeats]

Prints both times, their ratio and the largest relative difference of the divergence speeds and of
the checks' real roots (identical to round-off: the same T and det, only stacked).
"""
import sys
import time

import numpy as np
from scipy.optimize import brentq

from flutter.app import pipeline
from flutter.casefile import load_case
from flutter.sweep import roots


def _loop_real_root_near_zero(problem, x_max, n_grid: int = 400):
    """The former implementation: one evaluation of T and det per grid point."""
    x = np.geomspace(1e-12 * x_max, x_max, n_grid)
    f = np.array([np.linalg.det(problem.T(np.array([xi + 0j]))[0].real) for xi in x])
    sc = np.flatnonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0)
    if sc.size == 0:
        return None
    j = sc[0]

    def g(t):
        return np.linalg.det(problem.T(np.array([t + 0j]))[0].real)

    return float(brentq(g, x[j], x[j + 1], xtol=1e-300, rtol=1e-15, maxiter=200))


def _time(problem, rho, speeds, repeats):
    best, out = np.inf, None
    for _ in range(repeats):
        t = time.perf_counter()
        out = roots.divergence_crossings(problem, rho, speeds)
        best = min(best, time.perf_counter() - t)
    return best, out


def main(path="cases/typical_section.toml", repeats="3"):
    repeats = int(repeats)
    case = load_case(path)
    flight = case.sections["flight"]
    problem = pipeline.flutter_problem(case)
    speeds = flight.speeds_m_s
    for rho in flight.densities_kg_m3:
        P = problem.at(rho=rho)
        t_new, new = _time(P, rho, speeds, repeats)
        vectorized = roots.real_root_near_zero
        roots.real_root_near_zero = _loop_real_root_near_zero
        try:
            t_old, old = _time(P, rho, speeds, repeats)
        finally:
            roots.real_root_near_zero = vectorized
        assert len(old) == len(new), (old, new)
        d_speed = max((abs(a.speed_m_s - b.speed_m_s) / a.speed_m_s for a, b in zip(old, new)), default=0.0)
        d_check = max((abs(ca[1] - cb[1]) / abs(ca[1]) for a, b in zip(old, new) for ca, cb in zip(a.check, b.check)
                       if ca[1] is not None and cb[1] is not None), default=0.0)
        print(f"{case.name}, rho = {rho:g} kg/m^3: {len(new)} divergence point(s) "
              f"{', '.join(f'{c.speed_m_s:.6f}' for c in new)} m/s")
        print(f"  loop       {1e3 * t_old:9.2f} ms")
        print(f"  vectorized {1e3 * t_new:9.2f} ms")
        print(f"  ratio loop/vectorized {t_old / t_new:6.1f}x; max relative difference: speeds {d_speed:.1e}, "
              f"check roots {d_check:.1e}")


if __name__ == "__main__":
    main(*sys.argv[1:])
