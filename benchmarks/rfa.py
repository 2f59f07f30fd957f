"""Rational and frequency-domain fits of A(p) (aero/rational/): fit errors, timings, accuracy table.

Prints markdown (copied into docs/validation.md, section "Which A(p) a flutter run uses"):

1. Fits on each case's bundled grid (cropped delta on the paper grid, Goland, rectangular AR 3):
   time and fit error of every method, and the acceptance measure -- per entry, scaled by the
   entry's max over k, at held-out k in [0.01, 2], against the oscillating solver on the same
   grid (the data the frequency-domain fits were fitted to).
2. Accuracy table: every model (the phi model of both pressure schemes of the indicial solver,
   phi_frequency, each rational fit) against the oscillating solver on a grid twice as fine in
   both directions, per entry scaled by the entry's max over k, at k in [0.01, 2] not used by any
   fit (geometric grid of 41 values, mid-way between the fits' k).
3. (--flutter) Flutter speed and frequency of each model (nonlinear solver, cases with a
   structure) against the k-method on the bundled-grid oscillating solver's A(ik).
4. (--section) The 2-D typical section: Jones (R. T. Jones, W. P. Jones, fitted Wagner), Roger,
   minimum-state and phi_frequency fits of exact Theodorsen, their errors and flutter points.
5. (--grid-check) Goland with the default model (``[aero] transfer``): flutter speed and
   frequency at both densities on the bundled grid and on 20 x 48.

Run: python benchmarks/rfa.py [--cases cropped_delta goland rectangular_ar3] [--flutter] [--grid-check] [--section]
"""
from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np

from aero import rational as rfa
from aero.transfer import AeroModel
from flutter.app import pipeline
from flutter.casefile import load_case

ROOT = Path(__file__).resolve().parents[1]
K_MIN, K_MAX = 0.01, 2.0
#: reference k: geometric, and mid-way (in log k) between the points of the fits' grids
K_REF = np.geomspace(K_MIN, K_MAX, 41)


def with_grid(case, i_s, j_s, steps=None):
    grid = dataclasses.replace(case.grid, i_s=i_s, j_s=j_s, steps=steps or case.grid.steps)
    return dataclasses.replace(case, grid=grid)


def timed(func, *args, **kwargs):
    start = time.perf_counter()
    out = func(*args, **kwargs)
    return out, time.perf_counter() - start


def source(case):
    return rfa.OscillatingSource(case.make_grid(), pipeline.aero_modes(case), case.aero.symmetry)


def models_of(case):
    """Every model of the table on the case's bundled grid, with the time each took."""
    schemes, t_ind = timed(pipeline.indicial_schemes, case)
    src = source(case)
    out, times = {}, {}
    for name in ("stark", "continuous"):
        out[f"phi ({name})"] = AeroModel.from_indicial(schemes[name])
        times[f"phi ({name})"] = t_ind
    out["phi_frequency (6 k)"], times["phi_frequency (6 k)"] = timed(rfa.phi_frequency, src, k=case.aero.phi_exponent)
    out["roger (4 lags)"], times["roger (4 lags)"] = timed(rfa.roger, src, n_lags=4)
    out["minimum_state (4 states)"], times["minimum_state (4 states)"] = timed(rfa.minimum_state, src, n_lags=4)
    for name in ("stark", "continuous"):
        key = f"jones (3 terms, {name} data)"
        out[key], times[key] = timed(rfa.jones, schemes[name], n_lags=3)
    return out, times, src


def fitted_k(model):
    if isinstance(model, rfa.PhiFrequencyModel):
        return model.k_fit
    if isinstance(model, rfa.RationalModel) and model.method != "jones":
        return model.k
    return np.zeros(0)


def held_out(models, k=K_REF):
    """The reference k that no frequency-domain fit used (relative distance > 1e-9)."""
    used = np.concatenate([fitted_k(m) for m in models.values()])
    far = np.all(np.abs(k[:, None] - used[None, :]) > 1e-9 * k[:, None], axis=1)
    return k[far]


def error_row(model, A_ref, k, names):
    err = rfa.entry_errors(model.A(1j * k), A_ref)
    m, n = np.unravel_index(np.argmax(err), err.shape)
    return err, f"{100 * err.max():.3f}", f"{names[m]} / {names[n]}", f"{100 * np.median(err):.3f}"


def fits_section(case_name, models, times, src, k):
    print(f"\n### {case_name}: fits on the bundled grid, against the oscillating solver on the same grid\n")
    print(f"held-out k: {k.size} values in [{k[0]:.3g}, {k[-1]:.3g}] (geometric), none used in a fit\n")
    print("| model | time [s] | lags [U/L] | lag states | T [L/U] | fit error (fitted points) [%] "
          "| held-out error, max entry [%] | entry (m / n) | median entry [%] |")
    print("|---|---|---|---|---|---|---|---|---|")
    A_ref = src.A(1j * k)
    for name, model in models.items():
        _, worst, where, median = error_row(model, A_ref, k, src.names)
        lags = " ".join(f"{b:.4g}" for b in model.lags) if isinstance(model, rfa.RationalModel) else "-"
        states = model.n_lag if isinstance(model, rfa.RationalModel) else 0
        T = f"{model.T:.4f}" if isinstance(model, AeroModel) else "-"
        fe = getattr(model, "fit_error", None)
        fe = f"{100 * np.max(fe):.3f}" if fe is not None else "-"
        print(f"| {name} | {times[name]:.2f} | {lags} | {states} | {T} | {fe} | {worst} | {where} | {median} |")


def phi_frequency_section(case_name, case, src, k):
    """How few k values phi_frequency needs: held-out error against n_k, T searched or given."""
    A_ref = src.A(1j * k)
    b = case.make_grid().planform.semispan
    print(f"\n### {case_name}: phi_frequency against the number of fitted k (geometric in [0.05, 2], A(0) matched)\n")
    print("| n_k | T searched [L/U] | held-out max entry [%] | T = 1.82 semispans: held-out max entry [%] |")
    print("|---|---|---|---|")
    for n_k in (3, 4, 5, 6, 8, 12):
        free = rfa.phi_frequency(src, k=case.aero.phi_exponent, n_k=n_k)
        fixed = rfa.phi_frequency(src, k=case.aero.phi_exponent, n_k=n_k, T=1.82 * b)
        keep = ~np.isin(k, free.k_fit)
        e_free = rfa.entry_errors(free.A(1j * k[keep]), A_ref[keep]).max()
        e_fixed = rfa.entry_errors(fixed.A(1j * k[keep]), A_ref[keep]).max()
        print(f"| {n_k} | {free.T:.4f} | {100 * e_free:.3f} | {100 * e_fixed:.3f} |")


def accuracy_section(case_name, case, models, k):
    fine = with_grid(case, 2 * case.grid.i_s, 2 * case.grid.j_s, 2 * case.grid.steps)
    src_fine = source(fine)
    A_ref, t_ref = timed(src_fine.A, 1j * k)
    print(f"\n### {case_name}: accuracy against the oscillating solver on {fine.grid.i_s} x {fine.grid.j_s} "
          f"({t_ref:.1f} s for {k.size} k)\n")
    options = case.sections.get("flutter")
    keep = tuple(options.modes) if options is not None and options.modes else src_fine.names
    sub = np.array([src_fine.names.index(m) for m in keep])
    print(f"flutter modes: {', '.join(keep)}\n")
    print("| model | max entry [%] | entry (m / n) | median entry [%] | max entry, k <= 1.5 [%] "
          "| max entry, flutter modes [%] | median entry, flutter modes [%] |")
    print("|---|---|---|---|---|---|---|")
    low = k <= 1.5
    rows = {}
    for name, model in list(models.items()) + [("(oscillating solver, bundled grid)", source(case))]:
        err, worst, where, median = error_row(model, A_ref, k, src_fine.names)
        e15 = rfa.entry_errors(model.A(1j * k[low]), A_ref[low]).max()
        rows[name] = float(err[np.ix_(sub, sub)].max())
        print(f"| {name} | {worst} | {where} | {median} | {100 * e15:.3f} | {100 * rows[name]:.3f} "
              f"| {100 * np.median(err[np.ix_(sub, sub)]):.3f} |")
    lag_free = {n: v for n, v in rows.items() if n.startswith("phi")}
    best = min(lag_free, key=lag_free.get)
    print(f"\nmost accurate lag-free model (flutter modes): {best} ({100 * lag_free[best]:.3f} %)")
    return rows


def first_points(result):
    """{density: (speed, frequency, branch)} of the lowest flutter onset, densities in order."""
    out = {}
    for c in sorted((c for c in result.flutter if c.onset), key=lambda c: c.speed_m_s):
        out.setdefault(c.density_kg_m3, (c.speed_m_s, c.frequency_hz, c.branch))
    return {rho: out[rho] for rho in sorted(out)}


def flutter_section(case_name, case, models, src):
    from flutter.sweep.classical import k_method
    from flutter.options import FlutterOptions

    flight = case.sections["flight"]
    # k <= 3 (U/L): beyond, the bundled grids do not resolve the motion (2 k dx > 0.24 rad per
    # element on the paper grid) and the k-method finds spurious high-k crossings
    options = dataclasses.replace(case.sections.get("flutter") or FlutterOptions(), k_max=3.0)
    problem = pipeline.flutter_problem(case, aero=src)
    ref, t_ref = timed(k_method, problem, flight.speeds_m_s, flight.densities_kg_m3, options)
    ref = first_points(ref)
    print(f"\n### {case_name}: flutter against the k-method on the oscillating solver's A(ik) "
          f"(bundled grid, {t_ref:.0f} s)\n")
    print("| model | " + " | ".join(f"rho = {r:g}: speed [m/s], frequency [Hz], dU, df [%]" for r in ref) + " | time [s] |")
    print("|---|" + "---|" * (len(ref) + 1))
    print("| k-method, oscillating A(ik) | " + " | ".join(f"{u:.3f}, {f:.4f} ({b})" for u, f, b in ref.values())
          + f" | {t_ref:.1f} |")
    for name, model in models.items():
        res, t = timed(pipeline.flutter, case, aero=model)
        pts = first_points(res)
        cells = []
        for rho, (u0, f0, _) in ref.items():
            if rho in pts:
                u, f, b = pts[rho]
                cells.append(f"{u:.3f}, {f:.4f}, {100 * (u / u0 - 1):+.2f}, {100 * (f / f0 - 1):+.2f}")
            else:
                cells.append("no flutter")
        print(f"| {name} | " + " | ".join(cells) + f" | {t:.1f} |")


def grid_check(case):
    print("\n### goland: the default model on the bundled grid and on 20 x 48\n")
    print(f"default `[aero] transfer` = {case.aero.transfer!r}\n")
    print("| grid | " + " | ".join(f"rho = {r:g}: speed [m/s], frequency [Hz]" for r in
                                   sorted(case.sections["flight"].densities_kg_m3)) + " | time [s] |")
    print("|---|---|---|---|")
    first = None
    for i_s, j_s in ((case.grid.i_s, case.grid.j_s), (20, 48)):
        c = with_grid(case, i_s, j_s)
        res, t = timed(pipeline.flutter, c)
        pts = first_points(res)
        print(f"| {i_s} x {j_s} | " + " | ".join(f"{u:.3f}, {f:.4f}" for u, f, _ in pts.values()) + f" | {t:.1f} |")
        if first is None:
            first = pts
        else:
            change = [(100 * (pts[r][0] / first[r][0] - 1), 100 * (pts[r][1] / first[r][1] - 1)) for r in pts]
            print("\nchange from the bundled grid [%]: " +
                  "; ".join(f"rho = {r:g}: speed {du:+.3f}, frequency {df:+.3f}" for r, (du, df) in zip(pts, change)))


def section_check():
    """2-D typical section (cases/typical_section.toml with exact Theodorsen): every fit's error
    against Theodorsen's A(ik) and its flutter point (nonlinear solver) against Theodorsen's."""
    case = load_case(ROOT / "cases" / "typical_section.toml")
    case = dataclasses.replace(case, aero=dataclasses.replace(case.aero, model="typical_section_theodorsen", T=None))
    exact = pipeline.aero_model(case)
    ref = pipeline.flutter(case, aero=exact).first_flutter(1.225)
    models = {f"jones {c}": rfa.jones(exact, coefficients=c) for c in rfa.JONES_COEFFICIENTS}
    models["jones (4 terms fitted to Wagner)"] = rfa.jones(exact, n_lags=4)
    models["roger (4 lags)"] = rfa.roger(exact, n_lags=4)
    models["minimum_state (2 states)"] = rfa.minimum_state(exact, n_lags=2)
    models["phi_frequency (6 k, k = 1)"] = rfa.phi_frequency(exact, k=1)
    k = np.geomspace(0.0114, 1.75, 39)
    A_ref = exact.A(1j * k)
    print("\n### typical section: fits of exact Theodorsen and their flutter points\n")
    print(f"exact Theodorsen: {ref.speed_m_s:.4f} m/s, {ref.frequency_hz:.4f} Hz ({ref.branch})\n")
    print("| model | lags [U/b] | lag states | max entry vs Theodorsen [%] | U_F [m/s] | f_F [Hz] | dU, df [%] |")
    print("|---|---|---|---|---|---|---|")
    for name, model in models.items():
        err = rfa.entry_errors(model.A(1j * k), A_ref).max()
        pt = pipeline.flutter(case, aero=model).first_flutter(1.225)
        lags = " ".join(f"{b:.4g}" for b in model.lags) if isinstance(model, rfa.RationalModel) else "-"
        states = model.n_lag if isinstance(model, rfa.RationalModel) else 0
        print(f"| {name} | {lags} | {states} | {100 * err:.3f} | {pt.speed_m_s:.4f} | {pt.frequency_hz:.4f} | "
              f"{100 * (pt.speed_m_s / ref.speed_m_s - 1):+.2f}, {100 * (pt.frequency_hz / ref.frequency_hz - 1):+.2f} |")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", nargs="*", default=["cropped_delta", "goland", "rectangular_ar3"],
                        help="3-D cases (none: only the other parts asked for)")
    parser.add_argument("--flutter", action="store_true", help="flutter speeds against the k-method (slow)")
    parser.add_argument("--grid-check", action="store_true", help="Goland: default model on 10 x 24 and 20 x 48")
    parser.add_argument("--section", action="store_true", help="2-D typical section: fits of exact Theodorsen")
    args = parser.parse_args(argv)
    if args.section:
        section_check()
    for name in args.cases:
        case = load_case(ROOT / "cases" / f"{name}.toml")
        start = time.perf_counter()
        models, times, src = models_of(case)
        k = held_out(models)
        fits_section(name, models, times, src, k)
        phi_frequency_section(name, case, src, k)
        accuracy_section(name, case, models, k)
        if args.flutter and "structure" in case.sections and "flight" in case.sections:
            flutter_section(name, case, models, src)
        print(f"\n({name}: {time.perf_counter() - start:.0f} s)")
    if args.grid_check:
        grid_check(load_case(ROOT / "cases" / "goland.toml"))


if __name__ == "__main__":
    main()
