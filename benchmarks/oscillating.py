"""Time per p of the frequency-domain doublet-element solver on the paper's grid, and the 2-D check.

Usage: python benchmarks/oscillating.py [--repeat R] [--dense] [--section]


Prints, for a few numbers of p values on the imaginary axis, the best wall time of R runs of
``aero.oscillating.oscillating_transfer`` (set-up included: wing matrix, its LU, wake tables),
the time per p and the number of p per second, for each formulation with the Woodbury solver and
(with --dense) the dense complex solve per p. The case is cases/cropped_delta.toml (24 x 20 grid,
290 elements, six modes).

--section: the 2-D analogue of the formulations (``aero.oscillating.section_transfer``) against
Theodorsen's exact A(p) (plunge, pitch about mid-chord, flap hinged at 3/4 chord on an element
edge), errors in % of each row's largest entry and the observed order of convergence.
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from aero.oscillating import FORMULATIONS, oscillating_transfer, section_transfer
from aero.transfer import typical_section_model
from flutter.casefile import load_case

CASE = Path(__file__).resolve().parents[1] / "cases" / "cropped_delta.toml"


def best_time(fn, repeat: int) -> float:
    """Smallest wall time of ``repeat`` calls [s]."""
    best = np.inf
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def section_study(sizes=(15, 31, 63, 127), p=(0.5j, 2j), x_hinge=1.5):
    """Markdown table: 2-D formulations against Theodorsen (rows lift / moment / hinge moment)."""
    p = np.asarray(p, complex)
    ref = typical_section_model(1.0, x_hinge, theory="theodorsen").A(p)
    print("\n**2-D section on Stark's element layout against Theodorsen** (max over columns of |ΔA_mn| / "
          "max_n |A_mn|, %, rows lift / pitching moment / hinge moment; order from the last two sizes)\n")
    print("| formulation | p | " + " | ".join(f"n = {n}" for n in sizes) + " | order |\n|---|---|"
          + "---|" * (len(sizes) + 1))
    for name in FORMULATIONS:
        err = np.array([np.abs(section_transfer(n, p, 1.0, x_hinge, name) - ref).max(axis=2)
                        / np.abs(ref).max(axis=2) for n in sizes])            # (sizes, p, rows)
        order = np.log2(err[-2] / err[-1])
        for k, pk in enumerate(p):
            cells = " | ".join(" / ".join(f"{100 * v:.3g}" for v in err[i, k]) for i in range(len(sizes)))
            print(f"| {name} | {pk.imag:g}i | {cells} | {' / '.join(f'{o:.2f}' for o in order[k])} |")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--dense", action="store_true", help="also time the dense solver")
    parser.add_argument("--section", action="store_true", help="print the 2-D check against Theodorsen")
    args = parser.parse_args(argv)
    case = load_case(CASE)
    grid = case.make_grid()
    print(f"case {case.name}: {grid.n_elements} elements, {grid.j_s} strips, {len(case.modes)} modes")
    oscillating_transfer(grid, case.modes, [0.1j])        # warm-up (imports, first BLAS calls)
    print(f"{'formulation':>11} {'method':>9} {'n_p':>6} {'total [s]':>10} {'per p [ms]':>11} {'p per s':>9}")
    for formulation in FORMULATIONS:
        for method in ("woodbury", "dense") if args.dense else ("woodbury",):
            for n_p in (1, 16, 128, 1024):
                if method == "dense" and n_p > 128:
                    continue
                p = 1j * np.linspace(0.0, 2.0, n_p)
                t = best_time(lambda p=p, m=method, f=formulation: oscillating_transfer(
                    grid, case.modes, p, method=m, formulation=f), args.repeat)
                print(f"{formulation:>11} {method:>9} {n_p:>6} {t:>10.3f} {1e3 * t / n_p:>11.2f} {n_p / t:>9.0f}")
    if args.section:
        section_study()


if __name__ == "__main__":
    main()
