"""Benchmark of the transfer-function models (prints what it measures).

1. The paper case: phi model (k = 3, fitted T) of the cropped delta, six modes; A(p) and dA(p)
   for 10^4 values of p (right half plane, and the imaginary axis), best of several runs,
   as time and evaluations per second (target: well under 50 ms for A at 10^4 points).
2. Where the time goes: the deficiency transform pT F_k(pT) alone, and the rest.
3. The 2-D typical section (3 modes): phi (k = 1, T = 4) and exact Theodorsen.

Run: python benchmarks/transfer.py
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from aero import theodorsen as th
from aero.indicial import solve_indicial
from aero.transfer import AeroModel, typical_section_model
from flutter.casefile import load_case

ROOT = Path(__file__).resolve().parents[1]
N_P = 10_000


def best_of(fn, repeat=7):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def line(label, seconds, n=N_P):
    print(f"  {label:34s} {1e3 * seconds:8.2f} ms   {n / seconds:12.3e} evaluations/s")


def main():
    case = load_case(ROOT / "cases" / "cropped_delta.toml")
    result = solve_indicial(case.make_grid(), case.modes, n_steps=case.grid.steps, symmetry=case.aero.symmetry,
                            exponent=case.aero.phi_exponent)
    model = AeroModel.from_indicial(result)
    rng = np.random.default_rng(0)
    p_half = rng.uniform(0.0, 3.0, N_P) + 1j * rng.uniform(-3.0, 3.0, N_P)
    p_axis = 1j * np.linspace(0.0, 2.0, N_P)
    model.A(p_half[:10])  # warm-up
    print(f"cropped delta phi model: {model.n} modes, k = {model.k}, T = {model.T:.4f} L/U; {N_P} values of p")
    t_A = best_of(lambda: model.A(p_half))
    line("A(p), right half plane", t_A)
    line("A(i omega), omega in [0, 2]", best_of(lambda: model.A(p_axis)))
    line("dA(p), right half plane", best_of(lambda: model.dA(p_half)))
    t_F = best_of(lambda: th.phi_transform(p_half, model.T, model.k))
    line("  of which pT F_k(pT) alone", t_F)
    print(f"  A(p) for {N_P} p: {1e3 * t_A:.2f} ms (target well under 50 ms): "
          f"{'met' if t_A < 0.05 else 'NOT met'}")
    for theory in ("phi", "theodorsen"):
        sec = typical_section_model(0.7, 1.5, theory=theory)
        sec.A(p_half[:10])
        print(f"2-D typical section, plunge/pitch/flap, theory = {theory}:")
        line("A(p)", best_of(lambda: sec.A(p_half)))
        line("dA(p)", best_of(lambda: sec.dA(p_half)))


if __name__ == "__main__":
    main()
