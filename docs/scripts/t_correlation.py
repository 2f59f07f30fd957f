"""Generate the correlation T(A, tau) shipped in aero/data/t_correlation.json (docs/validation.md §12).

For every planform of the training set (A geometric in [1, 8], 17 values; tau = 0, 0.1, ..., 1;
the neighbourhoods |ln(A/A_c)| < 0.1, |tau - tau_c| < 0.05 of the bundled cases' planforms left
out) ``aero.correlation.planform_T`` gives T of both pressure schemes on the training grid
(24 x 24) and on a coarser grid (16 x 16, the grid sensitivity). For each scheme the form
(``aero.correlation.VARIABLES`` u = 1/A or ln A, x ``TARGETS`` log T or T/b, x total degree
1..3 in u and tau) with the smallest 5-fold held-out RMS relative error is kept (the quartics are
printed for comparison). The held-out planforms are then computed on the training
settings and, as given in cases/*.toml (their own grid, modes and steps), through
``flutter.app.pipeline``.

Writes aero/data/t_correlation.json and docs/figures/t_correlation.png; prints the tables of
docs/validation.md §12. Run: python docs/scripts/t_correlation.py [--processes 2]; with
``--flutter`` (after the data file exists) it prints instead the flutter speeds of the cropped
delta with the phi model of each pressure scheme, T fitted against T = "correlation".
"""
from __future__ import annotations

import argparse
import json
import re
import time
from dataclasses import replace
from multiprocessing import Pool
from pathlib import Path

import numpy as np

from aero.correlation import (
    CORRELATION_MODES,
    TARGETS,
    VARIABLES,
    TrainingSettings,
    fit_correlation,
    planform_T,
)
from aero.grid import GridError

ROOT = Path(__file__).resolve().parents[2]
SETTINGS = TrainingSettings()
COARSE = replace(SETTINGS, i_s=16, j_s=16)
ASPECT_RATIOS = np.geomspace(1.0, 8.0, 17)
TAPERS = np.round(np.linspace(0.0, 1.0, 11), 10)
#: The bundled cases whose planform is held out: name -> (A, tau).
HELD_OUT = {"cropped_delta": (2.4, 0.17), "rectangular_ar3": (3.0, 1.0)}
NEIGHBOURHOOD = (0.1, 0.05)   # |ln(A/A_c)|, |tau - tau_c|


def near_held_out(A: float, tau: float) -> bool:
    return any(abs(np.log(A / a)) < NEIGHBOURHOOD[0] and abs(tau - t) < NEIGHBOURHOOD[1]
               for a, t in HELD_OUT.values())


def one(point):
    A, tau = point
    try:
        t0 = time.perf_counter()
        fine = planform_T(A, tau, SETTINGS)
        seconds = time.perf_counter() - t0
        coarse = planform_T(A, tau, COARSE)
    except GridError as exc:
        return point, None, None, str(exc)
    return point, fine, coarse, seconds


def case_T(name: str) -> dict:
    """The fitted T of a bundled case as its file gives it (own grid, modes, steps): pressure -> T."""
    from flutter.app.pipeline import indicial_schemes
    from flutter.casefile import load_case

    case = load_case(ROOT / "cases" / f"{name}.toml")
    return {p: r.T_mean for p, r in indicial_schemes(case).items()}, case


def case_grid_four_modes(case) -> dict:
    """T of the correlation's four modes on the case's own grid and steps: pressure -> T."""
    from aero.indicial import solve_indicial_schemes

    res = solve_indicial_schemes(case.make_grid(), CORRELATION_MODES, n_steps=case.grid.steps,
                                 symmetry=1, exponent=3)
    return {p: r.T_mean for p, r in res.items()}


#: Total degrees tried: at most cubic (10 terms), the low-order forms; the quartic (15 terms) is
#: printed for comparison but not chosen.
DEGREES = (1, 2, 3)


def flutter_cost(name: str = "cropped_delta") -> None:
    """Flutter of a bundled case with the phi model (``aero.transfer = "phi"``) of each pressure
    scheme, T fitted against T = "correlation" (the speeds of docs/validation.md §12)."""
    from flutter.app import flutter
    from flutter.app.pipeline import indicial
    from flutter.casefile import load_case

    base = load_case(ROOT / "cases" / f"{name}.toml").replace("aero.transfer", "phi")
    print(f"\n| {name}: pressure | T fitted [L/U] | U_F, f_F fitted | T correlation | U_F, f_F correlation "
          "| change |\n|---|---|---|---|---|---|")
    for pressure in ("stark", "continuous"):
        fitted = base.replace("aero.pressure", pressure)
        corr = fitted.replace("aero.T", "correlation")
        T_fit = indicial(fitted).T_mean
        a, b = (flutter(c).first_flutter() for c in (fitted, corr))
        print(f"| {pressure} | {T_fit:.4f} | {a.speed_m_s:.3f} m/s, {a.frequency_hz:.4f} Hz | {corr.aero.T:.4f} | "
              f"{b.speed_m_s:.3f} m/s, {b.frequency_hz:.4f} Hz | {100 * (b.speed_m_s / a.speed_m_s - 1):+.2f} %, "
              f"{100 * (b.frequency_hz / a.frequency_hz - 1):+.2f} % |")


def choose(samples):
    """Every (variable, target, degree) with its held-out error, best first by 5-fold RMS
    relative error; the quartics of each form follow, for comparison only."""
    table, quartic = [], []
    for variable in VARIABLES:
        for target in TARGETS:
            for degree in (*DEGREES, 4):
                corr = fit_correlation(samples, target, degree, variable)
                (table if degree in DEGREES else quartic).append((corr.residual["cv_rms_rel"], variable, target,
                                                                  degree, corr))
    table.sort(key=lambda row: row[0])
    quartic.sort(key=lambda row: row[0])
    return table + quartic


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--processes", type=int, default=2)
    parser.add_argument("--flutter", action="store_true",
                        help="only the flutter speeds of cropped_delta with fitted T against T = 'correlation'")
    parser.add_argument("--figure", default=str(ROOT / "docs" / "figures" / "t_correlation.png"))
    parser.add_argument("--data", default=str(ROOT / "aero" / "data" / "t_correlation.json"))
    args = parser.parse_args()
    if args.flutter:
        flutter_cost()
        return
    points = [(float(A), float(t)) for A in ASPECT_RATIOS for t in TAPERS if not near_held_out(A, t)]
    excluded = [(float(A), float(t)) for A in ASPECT_RATIOS for t in TAPERS if near_held_out(A, t)]
    t0 = time.perf_counter()
    with Pool(args.processes) as pool:
        rows = pool.map(one, points, chunksize=4)
    wall = time.perf_counter() - t0
    refused = [(p, why) for p, fine, _, why in rows if fine is None]
    rows = [r for r in rows if r[1] is not None]
    seconds = [r[3] for r in rows]
    print(f"{len(rows)} planforms ({len(refused)} refused by the grid, {len(excluded)} held out near the bundled "
          f"cases) in {wall:.1f} s on {args.processes} processes; per planform on 24 x 24: median "
          f"{np.median(seconds):.3f} s, max {np.max(seconds):.3f} s")
    for p, why in refused:
        print(f"  refused {p}: {why}")

    schemes = list(rows[0][1])
    out = {"description": "Characteristic time T(A, tau) of Stark's phi(t) = 1/(1 + t/T)^k from the indicial "
                          "solver, and its least-squares correlation (docs/validation.md section 12; generated by "
                          "docs/scripts/t_correlation.py)",
           "built_for": {"modes": [{"name": m.name, "terms": [list(t) for t in m.terms]} for m in CORRELATION_MODES],
                         "phi_exponent": SETTINGS.exponent, "symmetry": SETTINGS.symmetry,
                         "control_surfaces": [], "settings": SETTINGS.to_dict(),
                         "steps": "ceil(window max(b, 1) / (2 dx)), at least 10"},
           "training": {"aspect_ratios": ASPECT_RATIOS.tolist(), "tapers": TAPERS.tolist(),
                        "held_out": {k: list(v) for k, v in HELD_OUT.items()},
                        "neighbourhood": {"abs_log_A": NEIGHBOURHOOD[0], "abs_tau": NEIGHBOURHOOD[1]},
                        "excluded": excluded, "refused": [list(p) for p, _ in refused]},
           "correlations": {}, "samples": {}, "grid_sensitivity": {}, "held_out": {}, "selection": {}}
    held = {name: planform_T(A, tau, SETTINGS) for name, (A, tau) in HELD_OUT.items()}
    cases = {name: case_T(name) for name in HELD_OUT}
    four = {name: case_grid_four_modes(case) for name, (_, case) in cases.items()}
    for p in schemes:
        samples = [r[1][p] for r in rows]
        coarse = np.array([r[2][p].T for r in rows])
        fine = np.array([s.T for s in samples])
        change = fine / coarse - 1.0
        out["grid_sensitivity"][p] = {"coarse": COARSE.to_dict(), "median_abs_rel": float(np.median(np.abs(change))),
                                      "max_abs_rel": float(np.max(np.abs(change))),
                                      "mean_rel": float(np.mean(change))}
        table = choose(samples)
        best = table[0][4]
        out["correlations"][p] = best.to_dict()
        out["selection"][p] = [{"variable": v, "target": t, "degree": d, "cv_rms_rel": c.residual["cv_rms_rel"],
                                "cv_max_rel": c.residual["cv_max_rel"], "rms_rel": c.residual["rms_rel"]}
                               for _, v, t, d, c in table]
        out["samples"][p] = [[s.aspect_ratio, s.taper, s.T, round(s.phi_rms, 6), round(s.phi_max, 6)]
                             for s in samples]
        out["held_out"][p] = {}
        print(f"\n## pressure {p!r}: forms by 5-fold held-out RMS relative error\n\n"
              "| u | form | degree | terms | held-out RMS, max [%] | training RMS [%] |\n|---|---|---|---|---|---|")
        for cv, v, t, d, c in table:
            print(f"| {v} | {t} | {d} | {len(c.terms)} | {100 * cv:.2f}, {100 * c.residual['cv_max_rel']:.2f} | "
                  f"{100 * c.residual['rms_rel']:.2f} |")
        r = best.residual
        print(f"\nchosen: {best.formula()}\nresidual: RMS {100 * r['rms_rel']:.2f} %, max {100 * r['max_rel']:.2f} % "
              f"relative; RMS {r['rms']:.4f}, max {r['max']:.4f} L/U; T spans {fine.min():.3f} ... {fine.max():.3f} L/U")
        phi = np.array([[s.phi_rms, s.phi_max] for s in samples])
        print(f"phi fit error over the training set: RMS median {np.median(phi[:, 0]):.4f} (max {phi[:, 0].max():.4f}), "
              f"largest |phi - C/C(0)| {phi[:, 1].max():.4f}")
        g = out["grid_sensitivity"][p]
        print(f"grid 16 x 16 -> 24 x 24: T changes by median {100 * g['median_abs_rel']:.2f} %, max "
              f"{100 * g['max_abs_rel']:.2f} % (mean {100 * g['mean_rel']:+.2f} %)")
        print("\n| held-out case | A, tau | T training settings [L/U] | T correlation | error | "
              "T case grid, 4 modes | T case file (its modes) |\n|---|---|---|---|---|---|---|")
        for name, (A, tau) in HELD_OUT.items():
            T_train = held[name][p].T
            T_corr = best.T(A, tau)
            rel = T_corr / T_train - 1.0
            out["held_out"][p][name] = {"aspect_ratio": A, "taper": tau, "T_training_settings": T_train,
                                        "T_correlation": T_corr, "rel_error": rel,
                                        "T_case_grid_four_modes": four[name][p], "T_case_file": cases[name][0][p],
                                        "within_residual_max": bool(abs(rel) <= r["max_rel"])}
            print(f"| {name} | {A}, {tau} | {T_train:.4f} | {T_corr:.4f} | {100 * rel:+.2f} % | {four[name][p]:.4f} | "
                  f"{cases[name][0][p]:.4f} |")
        if p == "stark":
            fig, _ = best.plot(samples, [(n, *HELD_OUT[n], held[n][p].T) for n in HELD_OUT])
            Path(args.figure).parent.mkdir(parents=True, exist_ok=True)
            fig.savefig(args.figure, dpi=80, bbox_inches="tight")
    Path(args.data).parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps(out, indent=1)
    # one line per sample row (a list of numbers) keeps the file small and readable
    text = re.sub(r"\[\s+([-0-9.e, \n]+?)\s+\]", lambda m: "[" + " ".join(m.group(1).split()) + "]", text)
    Path(args.data).write_text(text + "\n", encoding="utf-8")
    print(f"\nwrote {args.data} and {args.figure}")


if __name__ == "__main__":
    main()
