"""Flutter of the rational fits and of phi against the references (prints what it measures, markdown).

1. 2-D typical section (cases/typical_section.toml): flutter speed and frequency of exact
   Theodorsen (nonlinear solver), Stark's phi (Garrick, k = 1, T = 4), phi_frequency fitted to
   C(k), the Jones approximations (R. T. Jones, W. P. Jones, a two-term fit to Wagner's function)
   and Roger / minimum-state fits to exact Theodorsen (state space); the two lag roots of
   R. T. Jones's model at 150 m/s; state-space roots against the NEP solver on circles that reach
   the negative real axis; the eigenvalue distance to exact Theodorsen per bin of the root's
   angle from the imaginary axis (damping), per branch.
2. 3-D (cropped delta, Goland): the k-method on the oscillating solver's A(ik) (paper / bundled
   grid) as the reference; roger (4 lags), minimum_state (4 states) and phi_frequency (6 k) fitted
   to the oscillating solver on k in [0.01, 2] (every 4th of 97 geometric k; phi_frequency on 6 of
   them), their flutter speeds and frequencies (state space / nonlinear solver) and the case's
   phi model; the eigenvalue differences between the phi model and each fit.

Run: python benchmarks/rfa_flutter.py [--skip-3d]
"""
from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

import aero.rational as rfa
from aero.transfer import typical_section_model
from flutter.app import pipeline
from flutter.casefile import load_case
from flutter.sweep.classical import k_method
from flutter.statespace.comparison import AxisModel, Comparison, compare_models
from flutter.nep import Circle
from flutter.options import FlutterOptions
from flutter.statespace import contour_check, state_space_roots

ROOT = Path(__file__).resolve().parents[1]


def section_models(x_ea, phi):
    th = typical_section_model(x_ea, theory="theodorsen")
    return th, {"theodorsen": th, "phi": phi, "phi_frequency": rfa.phi_frequency(th, k=1),
                "jones (rt_jones)": rfa.jones(th, coefficients="rt_jones"),
                "jones (wp_jones)": rfa.jones(th, coefficients="wp_jones"),
                "jones (fit)": rfa.jones(th, coefficients="fit"),
                "roger": rfa.roger(th, n_lags=4), "minimum_state": rfa.minimum_state(th, n_lags=4)}


def _g_of(angle_deg):
    return "-inf" if angle_deg >= 90 else f"{-2 * np.tan(np.radians(angle_deg)):.2g}"


def flutter_rows(comp):
    print("| model | solver | U_F [m/s] | f_F [Hz] | U_F vs reference | f_F vs reference |")
    print("|---|---|---|---|---|---|")
    for r in comp.flutter_table():
        print(f"| {r['model']} | {r['solver']} | {r['speed_m_s']:.4f} | {r['frequency_hz']:.4f} | "
              f"{100 * r['d_speed']:+.3f} % | {100 * r['d_frequency']:+.3f} % |")


def two_d():
    case = load_case(ROOT / "cases" / "typical_section.toml")
    P = pipeline.flutter_problem(case)
    x_ea = case.sections["structure"].model.x_ea
    th, models = section_models(x_ea, P.aero)
    speeds = np.linspace(5.0, 400.0, 80)
    t = time.perf_counter()
    comp = compare_models(P, models, speeds, [1.225], reference="theodorsen", two_dimensional=True)
    print(f"## Typical section: {len(models)} models, {speeds.size} speeds ({time.perf_counter() - t:.1f} s)\n")
    flutter_rows(comp)
    print("\nJones coefficients (normalized deficiency sum_l a_l e^(-t/t_l), t in semichords):\n")
    print("| name | a_1 | a_2 | 1/t_1 | 1/t_2 |")
    print("|---|---|---|---|---|")
    for name, (a, tl) in rfa.JONES_COEFFICIENTS.items():
        print(f"| {name} | {a[0]:.4f} | {a[1]:.4f} | {1 / tl[0]:.4f} | {1 / tl[1]:.4f} |")
    rt = replace(P, aero=models["jones (rt_jones)"]).at(U=150.0)
    r = state_space_roots(rt)
    lag = sorted(s.real for s, k in zip(r.s, r.kinds) if k == "lag")
    poles = sorted((rt.poles()[0]).real)
    print(f"\nR. T. Jones, U = 150 m/s: lag roots {lag[0]:.6f}, {lag[1]:.6f} rad/s (poles {poles[0]:.4f}, "
          f"{poles[1]:.4f} rad/s); structural roots "
          + ", ".join(f"{s.real:.4f} + {s.imag:.4f}i" for s, k in zip(r.s, r.kinds)
                      if k == "structural" and s.imag > 0))
    worst = 0.0
    for c, expect in ((Circle(-20.0, 120.0), 4), (Circle(-45.0, 4.0), -1), (Circle(-6.5, 1.0), 0)):
        cc = contour_check(rt, c)
        inside = r.s[c.contains(r.s)]
        for s in inside:
            worst = max(worst, np.min(np.abs(cc.roots.eigenvalues - s)) / abs(s))
        print(f"  circle |s - ({c.center.real:g})| < {c.radius:g}: winding {cc.winding} (expected {expect}), "
              f"zeros certified {cc.zeros_certified}, found {cc.roots.n_inside}, certified {cc.certified}")
    print(f"  NEP (Beyn + Newton) against the state-space eigenvalues: max relative difference {worst:.1e}")
    print("\nEigenvalue distance |s - s_Theodorsen|/|s_Theodorsen| of the structural branches, per bin of "
          "the exact root's angle theta from the imaginary axis (g = -2 tan theta), median (max):\n")
    bins = comp.by_angle("phi")
    print("| model | " + " | ".join(f"{lo:g}-{hi:g} deg (g {_g_of(lo)} ... {_g_of(hi)})" for lo, hi, *_ in bins) + " |")
    print("|---|" + "---|" * len(bins))
    for label in models:
        if label == "theodorsen":
            continue
        rows = comp.by_angle(label)
        print(f"| {label} | " + " | ".join(f"{med:.1e} ({mx:.1e})" for *_, med, mx in rows) + " |")
    print("| points per bin | " + " | ".join(str(n) for _, _, n, *_ in bins) + " |")
    print("\nPer branch, distance to exact Theodorsen at selected speeds (g of the exact root):\n")
    sel = [10, 30, 50, 70, 79]
    print("| branch | model | " + " | ".join(f"U = {speeds[i]:.0f}" for i in sel) + " |")
    print("|---|---|" + "---|" * len(sel))
    for branch in ("mode 1", "mode 2"):
        g = comp.distances("phi")[branch]["g_ref"]
        print(f"| {branch} | g exact | " + " | ".join(f"{g[i]:.3f}" for i in sel) + " |")
        for label in ("phi", "phi_frequency", "jones (rt_jones)", "roger"):
            d = comp.distances(label)[branch]["distance"]
            print(f"| {branch} | {label} | " + " | ".join(f"{d[i]:.1e}" for i in sel) + " |")
    return comp


def three_d(name):
    case = load_case(ROOT / "cases" / f"{name}.toml")
    modes = pipeline.aero_modes(case)
    grid = case.make_grid()
    src = rfa.OscillatingSource(grid, modes, case.aero.symmetry)
    t = time.perf_counter()
    k = np.concatenate([[0.0], np.geomspace(0.01, 2.0, 97)])
    data = rfa.FrequencyData(k, src.A(1j * k), src.names, label="oscillating")
    k_fit = data.k[1::4]
    fits = {"roger": rfa.roger(data, n_lags=4, k_fit=k_fit),
            "minimum_state": rfa.minimum_state(data, n_lags=4, k_fit=k_fit),
            "phi_frequency": rfa.phi_frequency(data, k_fit=data.k[1::16][[0, 1, 2, 3, 4, 6]])}
    t_fit = time.perf_counter() - t
    flight = case.sections["flight"]
    opts = case.sections.get("flutter") or FlutterOptions()
    base = pipeline.flutter_problem(case)
    t = time.perf_counter()
    axis = AxisModel(src)
    Pk = pipeline.flutter_problem(case, aero=axis)
    kopts = replace(opts, n_k=200)
    from flutter.sweep.classical import _k_grid

    axis.prefetch(1j * _k_grid(Pk, flight.speeds_m_s, kopts))
    ref = k_method(Pk, flight.speeds_m_s, flight.densities_kg_m3, kopts)
    t_ref = time.perf_counter() - t
    from aero.transfer import AeroModel

    phi = AeroModel.from_indicial(pipeline.indicial(case), T=case.aero.T)  # Stark's phi, whatever aero.transfer says
    models = {"phi": phi, **fits}
    comp = compare_models(base, models, flight.speeds_m_s, flight.densities_kg_m3, opts, reference="phi")
    print(f"\n## {name}: grid {case.grid.i_s} x {case.grid.j_s}, {len(modes)} aerodynamic modes, "
          f"coordinates {base.names}\n")
    print(f"A(ik) of the oscillating solver on 98 k and the fits: {t_fit:.1f} s; k-method reference on the "
          f"oscillating solver ({kopts.n_k} k): {t_ref:.1f} s\n")
    print("| model | solver | rho | branch | U_F [m/s] | f_F [Hz] | U_F vs k-method (oscillating) | "
          "f_F vs k-method | max held-out fit error |")
    print("|---|---|---|---|---|---|---|---|---|")
    for rho in flight.densities_kg_m3:
        for m in comp.models:
            c = m.result.first_flutter(rho)
            cr = [x for x in ref.flutter if x.onset and x.density_kg_m3 == rho and c is not None
                  and x.branch == c.branch]
            err = "-"
            if m.label in fits:
                model = fits[m.label]
                kf = model.k if isinstance(model, rfa.RationalModel) else model.k_fit
                mask = (data.k > 0) & ~np.isin(data.k, kf)
                err = f"{100 * rfa.entry_errors(model.A(1j * data.k[mask]), data.A[mask]).max():.3f} %"
            if c is None or not cr:
                print(f"| {m.label} | {m.solver} | {rho} | - | - | - | - | - | {err} |")
                continue
            print(f"| {m.label} | {m.solver} | {rho} | {c.branch} | {c.speed_m_s:.3f} | {c.frequency_hz:.4f} | "
                  f"{100 * (c.speed_m_s / cr[0].speed_m_s - 1):+.3f} % | "
                  f"{100 * (c.frequency_hz / cr[0].frequency_hz - 1):+.3f} % | {err} |")
        for x in ref.flutter:
            if x.onset and x.density_kg_m3 == rho:
                print(f"| k-method (oscillating) | k | {rho} | {x.branch} | {x.speed_m_s:.3f} | "
                      f"{x.frequency_hz:.4f} | | | |")
    print(f"\nDifferences of each fit's structural roots from the phi model's (rho = {flight.densities_kg_m3[0]}), "
          "per bin of the phi root's angle from the imaginary axis, median (max):\n")
    bins = comp.by_angle("roger")
    print("| fit | " + " | ".join(f"{lo:g}-{hi:g} deg" for lo, hi, *_ in bins) + " |")
    print("|---|" + "---|" * len(bins))
    for label in fits:
        rows = comp.by_angle(label)
        print(f"| {label} | " + " | ".join(f"{med:.1e} ({mx:.1e})" for *_, med, mx in rows) + " |")
    print("| points per bin | " + " | ".join(str(n) for _, _, n, *_ in bins) + " |")
    among = Comparison(comp.models, "phi_frequency", comp.speeds_m_s, comp.densities_kg_m3)
    print("\nThe fits among themselves (against phi_frequency), median (max):\n")
    print("| fit | " + " | ".join(f"{lo:g}-{hi:g} deg" for lo, hi, *_ in bins) + " |")
    print("|---|" + "---|" * len(bins))
    for label in ("roger", "minimum_state"):
        rows = among.by_angle(label)
        print(f"| {label} | " + " | ".join(f"{med:.1e} ({mx:.1e})" for *_, med, mx in rows) + " |")
    return comp, ref


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skip-3d", action="store_true")
    args = ap.parse_args(argv)
    two_d()
    if not args.skip_3d:
        for name in ("cropped_delta", "goland"):
            three_d(name)


if __name__ == "__main__":
    main()
