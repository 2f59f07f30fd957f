"""Splining 2000 scattered FE nodes onto 4500 aerodynamic points (values and slopes, 6 modes):
the infinite-plate spline's N + 3 system factored once for all modes, the kernel vectorized.

Prints the wall time (best of 3) and, as the machine-independent figure, its ratio to a floor
measured in the same run: one LU factorization of a dense (N + 3) x (N + 3) matrix plus one
(points x N) array of r^2 ln r^2 (the two things a spline cannot avoid).
Run: python benchmarks/splines.py
"""
import time

import numpy as np
import scipy.linalg

from structures.splines import InfinitePlateSpline


def best_of(fn, repeats=3):
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


rng = np.random.default_rng(0)
n_nodes, n_elem, n_modes = 2000, 4500, 6
x, y = rng.uniform(0, 2, n_nodes), rng.uniform(0, 6, n_nodes)
w = np.column_stack([np.sin(k * x) * np.cos(y / (k + 1)) for k in range(n_modes)])
xe, ye = rng.uniform(0, 2, n_elem), rng.uniform(0, 6, n_elem)


def spline():
    sp = InfinitePlateSpline(x, y, w)
    sp.value(xe, ye), sp.slope(xe, ye)


A = rng.normal(size=(n_nodes + 3, n_nodes + 3))


def floor():
    scipy.linalg.lu_factor(A, check_finite=False)
    r2 = (xe[:, None] - x[None, :]) ** 2 + (ye[:, None] - y[None, :]) ** 2
    r2 * np.log(r2)


t_spline, t_floor = best_of(spline), best_of(floor)
print(f"infinite-plate spline, {n_nodes} nodes -> {n_elem} elements, {n_modes} modes (value + slope): "
      f"{t_spline:.3f} s (best of 3) = {t_spline / t_floor:.2f} x the floor (one LU of the N + 3 system and one "
      f"kernel array: {t_floor:.3f} s)")
