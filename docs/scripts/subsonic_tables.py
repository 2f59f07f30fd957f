"""Numbers of docs/validation.md section 13 (subsonic compressible flow), printed as markdown.

1. Goethert's affine rule on the steady coefficients (AR 3 rectangle, cropped delta; M = 0.5, 0.8).
2. Grid convergence of A(ik) at M = 0.5 and 0.8 (cropped delta, six modes, 10 x 8 ... 40 x 32).
3. The classical doublet-lattice method on the same lines against the solver (M = 0, 0.5, 0.8).
4. Flutter against Mach (cropped delta on 20 x 16, Goland on its own grid): the k-method on the
   solver's A(ik), and the nonlinear solver on phi_frequency, Roger (4 lags) and minimum-state
   (4 states) fitted to the same A(ik), with each fit's held-out error.
5. The same with the tabulated A(ik) and the p-k method (the default of a compressible case).
6. Fixed-Mach curves and matched points at sea level and 6000 m, figures docs/figures/matched_*.png.
7. Blair's 3 x 3 box example (WL-TR-92-3028, 1992): his table against doublet_lattice_pressure with
   his scheme and with the project's, which of the scheme's three choices matter, and the lift of
   the same wing on finer grids against the subsonic solver.

Run: python docs/scripts/subsonic_tables.py [--quick] [--part N]
"""
from __future__ import annotations

import argparse
import copy
import time
import tomllib
from pathlib import Path

import numpy as np

import aero.subsonic as S
from aero.conforming import conforming_operator, make_conforming_grid
from aero.grid import Planform
from aero.rational import OscillatingSource
from flutter.app import pipeline
from flutter.casefile import parse_case

ROOT = Path(__file__).resolve().parents[2]
MACHS = (0.0, 0.3, 0.5, 0.7, 0.8)


def load(name, edit=None):
    data = copy.deepcopy(tomllib.loads((ROOT / "cases" / f"{name}.toml").read_text()))
    if edit:
        edit(data)
    return parse_case(data, str(ROOT / "cases" / f"{name}.toml"))


def rel_max(a, b):
    return float(np.abs(a - b).max() / np.abs(b).max())


def goethert():
    print("### Goethert's affine rule, steady (k = 0)\n")
    print("max |A(M; b) - A(0; beta b)/beta| / max |A| on matching grids\n")
    print("| wing | grid | M = 0.5 | M = 0.8 |")
    print("|---|---|---|---|")
    case = load("cropped_delta")
    all_modes = pipeline.aero_modes(case)
    for name, plan, counts, surfaces in (
            ("AR 3 rectangle", lambda s: Planform(semispan=3.0 * s, taper=1.0, kind="rectangular"), (10, 12), ()),
            ("cropped delta", lambda s: Planform(semispan=case.planform.semispan * s, taper=0.17,
                                                 kind="cropped_delta"), (20, 16), case.control_surfaces)):
        row = []
        modes = all_modes if surfaces else tuple(m for m in all_modes if getattr(m, "region", "wing") == "wing")
        for M in (0.5, 0.8):
            beta = np.sqrt(1 - M * M)
            g = make_conforming_grid(plan(1.0), *counts, surfaces)
            ga = make_conforming_grid(plan(beta), *counts, surfaces)
            a = S.subsonic_operator(g, modes, 1, M).transfer(np.array([0.0])).A[0]
            b = conforming_operator(ga, modes, 1).transfer(np.array([0.0])).A[0] / beta
            row.append(f"{rel_max(a, b):.1e}")
        print(f"| {name} | {counts[0]} x {counts[1]} | {' | '.join(row)} |")
    print()


def convergence(quick):
    case = load("cropped_delta")
    modes = pipeline.aero_modes(case)
    grids = [(10, 8), (20, 16), (30, 24)] + ([] if quick else [(40, 32)])
    k = np.array([0.5, 1.0, 2.0])
    print("### Grid convergence of A(ik), cropped delta, six modes of Eq. 27\n")
    print("max over entries of |A_fine - A_coarse| / max |A| between consecutive grids\n")
    print("| M | k | " + " | ".join(f"{a[0]}x{a[1]} -> {b[0]}x{b[1]}" for a, b in zip(grids, grids[1:])) + " |")
    print("|---|---|" + "---|" * (len(grids) - 1))
    for M in (0.5, 0.8):
        A = []
        for c in grids:
            g = case.make_aero_grid(c)
            t = time.perf_counter()
            A.append(S.subsonic_operator(g, modes, 1, M).transfer(1j * k).A)
            print(f"<!-- {c}: {time.perf_counter() - t:.1f} s -->")
        for i, kk in enumerate(k):
            print(f"| {M} | {kk} | " + " | ".join(f"{rel_max(A[j + 1][i], A[j][i]):.2e}" for j in range(len(grids) - 1))
                  + " |")
    print()


def against_dlm(quick):
    case = load("cropped_delta")
    modes = pipeline.aero_modes(case)
    grids = [(10, 8), (20, 16)] + ([] if quick else [(30, 24)])
    k = np.array([0.5, 2.0])
    print("### The classical doublet-lattice method on the same lines\n")
    print("max |A_DLM - A| / max |A| at k = 0.5 and 2 (the difference halves with the panel size)\n")
    print("| M | " + " | ".join(f"{c[0]} x {c[1]}" for c in grids) + " |")
    print("|---|" + "---|" * len(grids))
    for M in (0.0, 0.5, 0.8):
        cells = []
        for c in grids:
            g = case.make_aero_grid(c)
            a = S.subsonic_operator(g, modes, 1, M).transfer(1j * k).A
            b = S.doublet_lattice_transfer(g, modes, 1j * k, 1, M).A
            cells.append(f"{rel_max(b[0], a[0]):.2e}, {rel_max(b[1], a[1]):.2e}")
        print(f"| {M} | " + " | ".join(cells) + " |")
    print()


def held_out(model, src):
    """Max over entries of |fit - A| / max_k |A_mn| at the geometric midpoints of the fit's k."""
    k = getattr(model, "k_fit", None)
    if k is None:
        k = model.k
    k = np.asarray(k, float)
    k = k[k > 0]
    mid = np.sqrt(k[1:] * k[:-1])
    A = src.A(1j * mid)
    F = model.A(1j * mid)
    scale = np.maximum(np.abs(A).max(axis=0), 1e-12 * np.abs(A).max())
    return float((np.abs(F - A) / scale).max())


K_MAX = 2.0


def onset(result, k_max=K_MAX):
    """The lowest-speed flutter onset with k <= k_max (the fits' range: a crossing above it, e.g.
    the k-method's flap mode at k ~ 100 on a coarse grid, is outside what the grid resolves), and
    how many onsets lie above it."""
    pts = [c for c in result.flutter if c.onset]
    ok = [c for c in pts if c.reduced_frequency <= k_max]
    c = min(ok, key=lambda c: c.speed_m_s) if ok else None
    return c, len(pts) - len(ok)


def k_method_references(quick):
    """(case name, case, M, the solver's source, the k-method's onset) for the cropped delta on
    20 x 16 and Goland on its own grid at each Mach number."""
    for name, counts in (("cropped_delta", (20, 16)), ("goland", None)):
        def edit(d, counts=counts):
            if counts:
                d["grid"]["aero_i_s"], d["grid"]["aero_j_s"] = counts
                d["grid"]["error_estimate"] = False
        case = load(name, edit)
        for M in (MACHS[::2] if quick else MACHS):
            src = OscillatingSource(case.make_aero_grid(), pipeline.aero_modes(case), case.aero.symmetry, mach=M)
            rk, _ = onset(pipeline.flutter(case, aero=src, method="k"))
            yield name, case, M, src, rk


def flutter_vs_mach(quick):
    print("### Flutter against Mach (fixed Mach, sea-level density)\n")
    print("Lowest flutter onset with k <= 2 (the fits' range); held-out: max over entries of the fit's error "
          "at the midpoints of its k, relative to the entry's largest value.\n")
    print("| case | M | k-method U_F [m/s], f_F [Hz] | phi_frequency: U_F, f_F, dU vs k, held-out | "
          "Roger: U_F, dU, held-out | minimum-state: U_F, dU, held-out |")
    print("|---|---|---|---|---|---|")
    for name, case, M, src, rk in k_method_references(quick):
        Uk, fk = (rk.speed_m_s, rk.frequency_hz) if rk else (np.nan, np.nan)
        cells = [f"{Uk:.2f}, {fk:.3f}"]
        for method in ("phi_frequency", "roger", "minimum_state"):
            model = pipeline.frequency_fit(case, method, source=src)
            r, above = onset(pipeline.flutter(case, aero=model, method="nonlinear"))
            U, f = (r.speed_m_s, r.frequency_hz) if r else (np.nan, np.nan)
            d = (U - Uk) / Uk
            cell = f"{U:.2f}, {f:.3f}, {d:+.2%}" if method == "phi_frequency" else f"{U:.2f}, {d:+.2%}"
            cells.append(f"{cell}, {held_out(model, src):.1e}" + (f" ({above} onset(s) at k > 2)" if above else ""))
        print(f"| {name} | {M} | " + " | ".join(cells) + " |", flush=True)
    print()


def tabulated_vs_mach(quick):
    print("### The tabulated A(ik) with p-k (the default of a compressible case)\n")
    print("| case | M | k-method U_F [m/s], f_F [Hz] | tabulated + p-k U_F, f_F | dU, df vs k | k_max of the table |")
    print("|---|---|---|---|---|---|")
    for name, case, M, src, rk in k_method_references(quick):
        tab = pipeline.frequency_fit(case, "tabulated", source=src)
        rp, _ = onset(pipeline.flutter(case, aero=tab, method="pk"))
        print(f"| {name} | {M} | {rk.speed_m_s:.2f}, {rk.frequency_hz:.3f} | {rp.speed_m_s:.3f}, "
              f"{rp.frequency_hz:.4f} | {(rp.speed_m_s - rk.speed_m_s) / rk.speed_m_s:+.1e}, "
              f"{(rp.frequency_hz - rk.frequency_hz) / rk.frequency_hz:+.1e} | {tab.k_max:.2f} |", flush=True)
    print()


def matched_points(quick):
    """Fixed-Mach curves and matched points of Goland and the cropped delta (20 x 16) at sea level and
    6000 m, with the default of a compressible case (tabulated A(ik), p-k); figures
    docs/figures/matched_<case>.png."""
    import matplotlib

    matplotlib.use("Agg")
    print("### Fixed-Mach flutter and the matched point (ISA, tabulated A(ik) with p-k)\n")
    print("| case | altitude [m] | " + " | ".join(f"V_F, f_F at M = {M}" for M in MACHS) + " | matched: M*, V_F [m/s], f_F [Hz] |")
    print("|---|---|" + "---|" * (len(MACHS) + 1))
    for name, counts in (("goland", None), ("cropped_delta", (20, 16))):
        def edit(d, counts=counts):
            if counts:
                d["grid"]["aero_i_s"], d["grid"]["aero_j_s"] = counts
            d["grid"]["error_estimate"] = False
            d["flight"].pop("densities_kg_m3", None)
            d["flight"].update(altitudes_m=[0.0, 6000.0], matched_point=True, mach_numbers=list(MACHS))
        case = load(name, edit)
        result = pipeline.matched(case)
        for point, curve in zip(result.points, result.curves):
            cells = []
            for M in MACHS:
                j = int(np.argmin(np.abs(np.asarray(curve.mach) - M)))
                cells.append(f"{curve.speed_m_s[j]:.2f}, {curve.frequency_hz[j]:.3f}")
            m = (f"{point.mach:.4f}, {point.speed_m_s:.2f}, {point.frequency_hz:.3f}" if point.converged
                 else point.message)
            print(f"| {name} | {point.altitude_m:.0f} | " + " | ".join(cells) + f" | {m} |", flush=True)
        fig, _ = result.plot()
        fig.savefig(ROOT / "docs" / "figures" / f"matched_{name}.png", dpi=90)
    print()


#: Blair's example (M. Blair, WL-TR-92-3028, 1992): Delta C_p of the 3 x 3 boxes of a square half wing
#: (chord = semispan), M = 0.5, k = omega b/U = 1 (b the semichord), normal wash w/U = -i, symmetric;
#: strip by strip from the root, each from the leading edge (as tests/test_subsonic_refs.py).
BLAIR = np.array([-5.4900e-01 + 6.2682e+00j, -3.8862e+00 + 2.4495e+00j, -3.8736e+00 + 1.1745e+00j,
                  -5.9144e-01 + 5.8092e+00j, -3.6405e+00 + 2.1530e+00j, -3.6234e+00 + 1.0281e+00j,
                  -5.8286e-01 + 4.5474e+00j, -2.8983e+00 + 1.4663e+00j, -2.8893e+00 + 7.1186e-01j])
BLAIR_SCHEME = {"line_fit": "parabolic", "steady": "kernel", "exponential_fit": "laschka"}


def blair(quick):
    from aero.modes import PolynomialMode

    square = Planform(semispan=2.0, taper=1.0, kind="rectangular")
    g = make_conforming_grid(square, 3, 3)
    w = -1j * np.ones(9)
    print("Blair's 3 x 3 example: Blair's Delta C_p against -doublet_lattice_pressure (its sign convention)")
    print()
    print("| box (strip, chordwise) | Blair | Blair's scheme | project's scheme |")
    print("|---|---|---|---|")
    mine = -S.doublet_lattice_pressure(g, w, 1.0, 1, 0.5, **BLAIR_SCHEME)
    ours = -S.doublet_lattice_pressure(g, w, 1.0, 1, 0.5)
    for i in range(9):
        print(f"| {i // 3 + 1}, {i % 3 + 1} | {BLAIR[i].real:+.4f} {BLAIR[i].imag:+.4f}i | "
              f"{mine[i].real:+.5f} {mine[i].imag:+.5f}i | {ours[i].real:+.4f} {ours[i].imag:+.4f}i |")
    print()
    print("| line fit | steady part | I1 sum | max abs difference | ratio to Blair (modulus) |")
    print("|---|---|---|---|---|")
    for lf in ("parabolic", "quartic"):
        for st in ("kernel", "horseshoe"):
            for fit in ("laschka", "desmarais"):
                c = -S.doublet_lattice_pressure(g, w, 1.0, 1, 0.5, line_fit=lf, steady=st, exponential_fit=fit)
                r = np.abs(c / BLAIR)
                print(f"| {lf} | {st} | {fit} | {np.abs(c - BLAIR).max():.2e} | {r.min():.4f} - {r.max():.4f} |")
    print()
    print("Lift of the square wing, C_L = mean Delta C_p = A_11 of plunge (k = 1, M = 0.5), on n x n grids:")
    print()
    print("| n | DLM, Blair's scheme | DLM, project's scheme | subsonic solver A_11 |")
    print("|---|---|---|---|")
    plunge = (PolynomialMode("plunge", ((0, 0, 1.0),)),)
    for n in ((3, 6, 12) if quick else (3, 6, 12, 24)):
        g = make_conforming_grid(square, n, n)
        w = -1j * np.ones(g.n_elements)
        area = (g.xt - g.xl).mean(axis=1) * np.diff(g.y_edges)[g.strip]
        cl = [complex((-S.doublet_lattice_pressure(g, w, 1.0, 1, 0.5, **kw) * area).sum() / area.sum())
              for kw in (BLAIR_SCHEME, {})]
        A = S.subsonic_operator(g, plunge, 1, 0.5).transfer(np.array([1j])).A[0, 0, 0]
        print(f"| {n} | {cl[0]:.4f} | {cl[1]:.4f} | {A:.4f} |")
    print()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--part", type=int, default=0)
    a = ap.parse_args()
    parts = {1: goethert, 2: lambda: convergence(a.quick), 3: lambda: against_dlm(a.quick),
             4: lambda: flutter_vs_mach(a.quick), 5: lambda: tabulated_vs_mach(a.quick),
             6: lambda: matched_points(a.quick), 7: lambda: blair(a.quick)}
    for i, f in parts.items():
        if a.part in (0, i):
            f()


if __name__ == "__main__":
    main()
