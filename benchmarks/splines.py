"""Splining 2000 scattered FE nodes onto 4500 aerodynamic points (values and slopes, 6 modes):
the infinite-plate spline's N + 3 system factored once for all modes, the kernel vectorized.
Run: python benchmarks/splines.py
"""
import time

import numpy as np

from structures.splines import InfinitePlateSpline

rng = np.random.default_rng(0)
n_nodes, n_elem, n_modes = 2000, 4500, 6
x, y = rng.uniform(0, 2, n_nodes), rng.uniform(0, 6, n_nodes)
w = np.column_stack([np.sin(k * x) * np.cos(y / (k + 1)) for k in range(n_modes)])
xe, ye = rng.uniform(0, 2, n_elem), rng.uniform(0, 6, n_elem)
best = np.inf
for _ in range(3):
    t0 = time.perf_counter()
    sp = InfinitePlateSpline(x, y, w)
    h, dh = sp.value(xe, ye), sp.slope(xe, ye)
    best = min(best, time.perf_counter() - t0)
print(f"infinite-plate spline, {n_nodes} nodes -> {n_elem} elements, {n_modes} modes (value + slope): "
      f"{best:.3f} s (best of 3)")
