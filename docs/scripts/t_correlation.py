"""Generate the correlations shipped in aero/data/t_correlation.json (docs/validation.md §12).

Wing: for every planform of the training set (A geometric in [1, 8], 17 values; tau = 0, 0.1, ...,
1; the neighbourhoods |ln(A/A_c)| < 0.1, |tau - tau_c| < 0.05 of the bundled cases' planforms left
out) ``aero.correlation.planform_T`` gives T of the four wing modes, both pressure schemes, on
the grids i_s x j_s = {12, 18, 24} x {12, 16, 20, 24} of the "trailing_edge" rule and, where the
"leading_edge" rule admits an i_s in 12 ... 32 (taper up to about 0.6), on j_s = 12, 16, 20, 24 of
that rule. For each scheme the form (u = 1/A or ln A, log T or T/b, total degree 2 ... 4 in u and
tau, grid terms hx m, hy m, le hy m with m of degree 0 ... 2 in u and tau;
``aero.correlation.wing_terms``) with the smallest 5-fold held-out RMS relative error (whole
planforms held out) is kept.

Flap (Stark's scheme): ``aero.correlation.planform_flap_T`` gives the four-mode and the six-mode T
(the flap's plunge and rotation) for A geometric in [1, 8] (8 values), tau = 0, 0.2, ..., 1 (the
bundled planforms' neighbourhoods left out), flaps eta_inner = 0, 0.2, 0.4 x eta_outer = 0.6, 0.8,
1 x x_h = 1.5, 1.8 (those inside the wing, holding at least ``MIN_FLAP_ELEMENTS`` = 3 elements
chordwise in every strip) on the grids 12 x 12, 18 x 16 and 24 x 24 ("trailing_edge"); ln(T_6/T_4)
is fitted (``aero.correlation.flap_terms``, degree chosen by
held-out error) and its residual is that of the six-mode T predicted through the wing correlation.

The bundled cases are then computed as their files give them (``flutter.app.pipeline``) and
against the correlation at their own grid and mode set. Writes aero/data/t_correlation.json and
docs/figures/t_correlation.png; prints the tables of docs/validation.md §12. Run: python
docs/scripts/t_correlation.py [--processes 2]; with ``--flutter`` (after the data file exists) it
prints instead the flutter speeds of the cropped delta with the phi model, T fitted against
T = "correlation".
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
    fit_flap_correction,
    planform_flap_T,
    planform_T,
)
from aero.grid import GridError, Planform

ROOT = Path(__file__).resolve().parents[2]
SETTINGS = TrainingSettings()
ASPECT_RATIOS = np.geomspace(1.0, 8.0, 17)
TAPERS = np.round(np.linspace(0.0, 1.0, 11), 10)
#: The trailing-edge-rule grids (i_s, j_s) and the leading-edge-rule j_s trained.
GRIDS = tuple((i, j) for i in (12, 18, 24) for j in (12, 16, 20, 24))
LE_J = (12, 16, 20, 24)
LE_I_RANGE = (12, 32)
#: The flap set: planforms, spans, hinges and grids.
FLAP_ASPECT_RATIOS = np.geomspace(1.0, 8.0, 8)
FLAP_TAPERS = np.round(np.linspace(0.0, 1.0, 6), 10)
FLAP_SPANS = tuple((a, b) for a in (0.0, 0.2, 0.4) for b in (0.6, 0.8, 1.0))
FLAP_HINGES = (1.5, 1.8)
FLAP_GRIDS = ((12, 12), (18, 16), (24, 24))
#: The bundled cases whose planform is held out: name -> (A, tau).
HELD_OUT = {"cropped_delta": (2.4, 0.17), "rectangular_ar3": (3.0, 1.0)}
NEIGHBOURHOOD = (0.1, 0.05)   # |ln(A/A_c)|, |tau - tau_c|


def near_held_out(A: float, tau: float) -> bool:
    return any(abs(np.log(A / a)) < NEIGHBOURHOOD[0] and abs(tau - t) < NEIGHBOURHOOD[1]
               for a, t in HELD_OUT.values())


def leading_edge_i_s(A: float, tau: float, j_s: int) -> int | None:
    """The i_s the "leading_edge" rule admits for j_s (dx = dy tan Lambda, (2 i_s + 1) dx ~ 2), or
    None outside ``LE_I_RANGE`` or for an unswept leading edge."""
    planform = Planform.from_aspect_ratio(A, tau)
    if planform.tan_sweep_le <= 0:
        return None
    dx = planform.semispan / (2 * j_s + 0.5) * planform.tan_sweep_le
    i_s = round((2.0 / dx - 1.0) / 2.0)
    return i_s if LE_I_RANGE[0] <= i_s <= LE_I_RANGE[1] else None


def wing_grids(A: float, tau: float) -> list:
    grids = [replace(SETTINGS, i_s=i, j_s=j) for i, j in GRIDS]
    for j in LE_J:
        i = leading_edge_i_s(A, tau, j)
        if i is not None:
            grids.append(replace(SETTINGS, i_s=i, j_s=j, rule="leading_edge"))
    return grids


def one(point):
    """All grids of one planform: (point, [pressure -> PlanformT per grid], seconds on 24 x 24, refused)."""
    A, tau = point
    out, seconds, refused = [], np.nan, []
    for s in wing_grids(A, tau):
        try:
            t0 = time.perf_counter()
            out.append(planform_T(A, tau, s))
            if (s.i_s, s.j_s, s.rule) == (24, 24, "trailing_edge"):
                seconds = time.perf_counter() - t0
        except GridError as exc:
            refused.append(((s.i_s, s.j_s, s.rule), str(exc)))
    return point, out, seconds, refused


def one_flap(job):
    A, tau, (e0, e1), xh, (i, j) = job
    try:
        return job, planform_flap_T(A, tau, e0, e1, xh, replace(SETTINGS, i_s=i, j_s=j),
                                    pressures=("stark", "continuous"))
    except GridError:
        return job, None


def flap_jobs() -> list:
    jobs = []
    for A in FLAP_ASPECT_RATIOS:
        for tau in FLAP_TAPERS:
            if near_held_out(A, tau):
                continue
            planform = Planform.from_aspect_ratio(float(A), float(tau))
            for span in FLAP_SPANS:
                for xh in FLAP_HINGES:
                    if xh <= float(planform.x_le(span[1] * planform.semispan)) + 0.05:
                        continue    # the hinge must lie behind the leading edge with a margin
                    jobs += [(float(A), float(tau), span, xh, g) for g in FLAP_GRIDS]
    return jobs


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


def case_prediction(corr, flap, case) -> tuple:
    """(T of the correlations for the case's planform, grid and mode set, residual that applies,
    which correlation)."""
    A, tau, g = case.planform.aspect_ratio, case.planform.taper, case.grid
    T = corr.T(A, tau, g.i_s, g.j_s, g.rule)
    surfaces = {m.region for m in case.modes if m.region != "wing"}
    if not surfaces:
        return T, corr.residual["max_rel"], "wing"
    (cs,) = [c for c in case.control_surfaces if c.name in surfaces]
    if flap is None:
        return float("nan"), float("nan"), "none"
    return (T * flap.ratio(A, tau, cs.eta_inner, cs.eta_outer, cs.x_hinge, g.i_s, g.j_s),
            flap.residual["max_rel"], "wing x flap")


#: Wing forms tried: total degree in (u, tau) and degree of the grid terms' factor m(u, tau).
DEGREES = (2, 3, 4)
GRID_DEGREES = (0, 1, 2)
FLAP_DEGREES = (1, 2, 3)


def choose(samples):
    """Every (variable, target, degree, grid degree) with its held-out error, best first by 5-fold
    RMS relative error (whole planforms held out)."""
    table = []
    for variable in VARIABLES:
        for target in TARGETS:
            for degree in DEGREES:
                for gd in GRID_DEGREES:
                    corr = fit_correlation(samples, target, degree, variable, grid_degree=gd)
                    table.append((corr.residual["cv_rms_rel"], variable, target, degree, gd, corr))
    table.sort(key=lambda row: row[0])
    return table


def choose_flap(samples, wing):
    table = []
    for degree in FLAP_DEGREES:
        for chord in (False, True):
            fc = fit_flap_correction(samples, wing, degree, grid=True, chord=chord)
            table.append((fc.residual["cv_rms_rel"], degree, chord, fc))
    table.sort(key=lambda row: row[0])
    return table


def flutter_cost(name: str = "cropped_delta") -> None:
    """Flutter of a bundled case with the phi model (``aero.transfer = "phi"``) of each pressure
    scheme, T fitted against T = "correlation" (the speeds of docs/validation.md §12)."""
    from flutter.app import flutter
    from flutter.app.pipeline import indicial
    from flutter.casefile import CaseError, load_case

    base = load_case(ROOT / "cases" / f"{name}.toml").replace("aero.transfer", "phi")
    print(f"\n| {name}: pressure | T fitted [L/U] | U_F, f_F fitted | T correlation | U_F, f_F correlation "
          "| change |\n|---|---|---|---|---|---|")
    for pressure in ("stark", "continuous"):
        fitted = base.replace("aero.pressure", pressure)
        T_fit = indicial(fitted).T_mean
        try:
            corr = fitted.replace("aero.T", "correlation")
        except CaseError as exc:
            print(f"| {pressure} | {T_fit:.4f} | | refused: {str(exc).split(': ', 1)[1]} | | |")
            continue
        a, b = (flutter(c).first_flutter() for c in (fitted, corr))
        print(f"| {pressure} | {T_fit:.4f} | {a.speed_m_s:.3f} m/s, {a.frequency_hz:.4f} Hz | {corr.aero.T:.4f} | "
              f"{b.speed_m_s:.3f} m/s, {b.frequency_hz:.4f} Hz | {100 * (b.speed_m_s / a.speed_m_s - 1):+.2f} %, "
              f"{100 * (b.frequency_hz / a.frequency_hz - 1):+.2f} % |")


def pct(x) -> str:
    return f"{100 * x:.2f}"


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
    jobs = flap_jobs()
    t0 = time.perf_counter()
    with Pool(args.processes) as pool:
        rows = pool.map(one, points, chunksize=2)
        t1 = time.perf_counter()
        flap_rows = pool.map(one_flap, jobs, chunksize=8)
    t2 = time.perf_counter()
    refused = [(p, g, why) for p, _, _, ref in rows for g, why in ref]
    n_runs = sum(len(r[1]) for r in rows)
    print(f"wing: {len(rows)} planforms ({len(excluded)} held out near the bundled cases), {n_runs} grids "
          f"({len(refused)} refused), in {t1 - t0:.1f} s on {args.processes} processes; 24 x 24 per planform: "
          f"median {np.nanmedian([r[2] for r in rows]):.3f} s")
    for p, g, why in refused:
        print(f"  refused {p} {g}: {why}")
    flap_ok = [r for _, r in flap_rows if r is not None]
    print(f"flap: {len(flap_ok)} of {len(jobs)} (planform, flap, grid) computed in {t2 - t1:.1f} s "
          f"({len(jobs) - len(flap_ok)} refused: outside the grid, or fewer than 3 flap elements chordwise in a strip)")

    schemes = list(rows[0][1][0])
    le_i = sorted({s.i_s for r in rows for g in r[1] for s in g.values() if s.rule == "leading_edge"})
    out = {"description": "Characteristic time T(A, tau; grid) of Stark's phi(t) = 1/(1 + t/T)^k from the indicial "
                          "solver, its least-squares correlation, and the correction for a trailing-edge flap's "
                          "two modes (docs/validation.md section 12; generated by docs/scripts/t_correlation.py)",
           "built_for": {"modes": [{"name": m.name, "terms": [list(t) for t in m.terms]} for m in CORRELATION_MODES],
                         "flap_modes": ["h = 1 on the flap (flap plunge)", "h = x - x_h on the flap (flap rotation)"],
                         "phi_exponent": SETTINGS.exponent, "symmetry": SETTINGS.symmetry,
                         "settings": SETTINGS.to_dict(),
                         "steps": "ceil(window max(b, 1) / (2 dx)), at least 10"},
           "training": {"aspect_ratios": ASPECT_RATIOS.tolist(), "tapers": TAPERS.tolist(),
                        "grids_trailing_edge": [list(g) for g in GRIDS], "grids_leading_edge_j_s": list(LE_J),
                        "leading_edge_i_s": le_i,
                        "held_out": {k: list(v) for k, v in HELD_OUT.items()},
                        "neighbourhood": {"abs_log_A": NEIGHBOURHOOD[0], "abs_tau": NEIGHBOURHOOD[1]},
                        "excluded": excluded, "refused": [[*p, *g] for p, g, _ in refused],
                        "flap": {"aspect_ratios": FLAP_ASPECT_RATIOS.tolist(), "tapers": FLAP_TAPERS.tolist(),
                                 "spans": [list(s) for s in FLAP_SPANS], "hinges": list(FLAP_HINGES),
                                 "grids": [list(g) for g in FLAP_GRIDS]}},
           "correlations": {}, "flap_corrections": {}, "samples": {}, "flap_samples": {}, "held_out": {},
           "selection": {}, "flap_selection": {}}
    cases = {name: case_T(name) for name in HELD_OUT}
    four = {name: case_grid_four_modes(case) for name, (_, case) in cases.items()}
    held = {name: planform_T(A, tau, SETTINGS) for name, (A, tau) in HELD_OUT.items()}
    for p in schemes:
        samples = [g[p] for r in rows for g in r[1]]
        table = choose(samples)
        best = table[0][5]
        out["correlations"][p] = best.to_dict()
        out["selection"][p] = [{"variable": v, "target": t, "degree": d, "grid_degree": gd,
                                "cv_rms_rel": c.residual["cv_rms_rel"], "cv_max_rel": c.residual["cv_max_rel"],
                                "rms_rel": c.residual["rms_rel"], "max_rel": c.residual["max_rel"]}
                               for _, v, t, d, gd, c in table]
        out["samples"][p] = [[s.aspect_ratio, s.taper, s.i_s, s.j_s, int(s.rule == "leading_edge"), s.T,
                              round(s.phi_rms, 6), round(s.phi_max, 6)] for s in samples]
        print(f"\n## pressure {p!r}: wing forms by 5-fold held-out RMS relative error (first 8 of {len(table)})\n\n"
              "| u | form | degree | grid degree | terms | held-out RMS, max [%] | training RMS, max [%] |\n"
              "|---|---|---|---|---|---|---|")
        for cv, v, t, d, gd, c in table[:8]:
            print(f"| {v} | {t} | {d} | {gd} | {len(c.terms)} | {pct(cv)}, {pct(c.residual['cv_max_rel'])} | "
                  f"{pct(c.residual['rms_rel'])}, {pct(c.residual['max_rel'])} |")
        r = best.residual
        fine = np.array([s.T for s in samples])
        print(f"\nchosen: {best.formula()}\nresidual over {r['n']} (planform, grid) of {r['planforms']} planforms: "
              f"RMS {pct(r['rms_rel'])} %, max {pct(r['max_rel'])} %; RMS {r['rms']:.4f}, max {r['max']:.4f} L/U; "
              f"T spans {fine.min():.3f} ... {fine.max():.3f} L/U; grids {best.grids}")
        rel = best.T(*(np.array([getattr(s, k) for s in samples]) for k in ("aspect_ratio", "taper", "i_s", "j_s")),
                     np.array([s.rule for s in samples])) / fine - 1
        for rule in ("trailing_edge", "leading_edge"):
            on = np.array([s.rule == rule for s in samples])
            print(f"  {rule}: {on.sum()} samples, RMS {pct(np.sqrt(np.mean(rel[on] ** 2)))} %, "
                  f"max {pct(np.max(np.abs(rel[on])))} %")
        std = np.array([(s.i_s, s.j_s, s.rule) == (24, 24, "trailing_edge") for s in samples])
        print(f"  24 x 24 trailing_edge alone: RMS {pct(np.sqrt(np.mean(rel[std] ** 2)))} %, "
              f"max {pct(np.max(np.abs(rel[std])))} %")
        phi = np.array([[s.phi_rms, s.phi_max] for s in samples if (s.i_s, s.j_s, s.rule) == (24, 24, "trailing_edge")])
        print(f"phi fit error on 24 x 24: RMS median {np.median(phi[:, 0]):.4f} (max {phi[:, 0].max():.4f}), "
              f"largest |phi - C/C(0)| {phi[:, 1].max():.4f}")
        flap = None
        fs = [r[p] for r in flap_ok]
        ratio = np.array([s.T / s.T_wing - 1 for s in fs])
        print(f"flap modes change T_mean by {pct(ratio.min())} ... {pct(ratio.max())} % (RMS {pct(np.sqrt(np.mean(ratio ** 2)))} %) "
              f"over {len(fs)} (planform, flap, grid)")
        if p == "stark":
            ftable = choose_flap(fs, best)
            flap = ftable[0][3]
            out["flap_corrections"][p] = flap.to_dict()
            out["flap_samples"][p] = [s.to_row() for s in fs]
            out["flap_selection"][p] = [{"degree": d, "chord": c, "terms": len(f.terms), **f.residual}
                                        for _, d, c, f in ftable]
            print("\n| flap: degree | c_f terms | terms | held-out RMS, max [%] | training RMS, max [%] | ratio alone RMS, max [%] |\n"
                  "|---|---|---|---|---|---|")
            for cv, d, c, f in ftable:
                fr = f.residual
                print(f"| {d} | {c} | {len(f.terms)} | {pct(cv)}, {pct(fr['cv_max_rel'])} | {pct(fr['rms_rel'])}, "
                      f"{pct(fr['max_rel'])} | {pct(fr['ratio_rms'])}, {pct(fr['ratio_max'])} |")
            print(f"\nchosen flap correction: {flap.formula()}")
        else:
            # the same low-order form on this scheme's flap samples, to show what it would give
            trial = min((fit_flap_correction(fs, best, d) for d in FLAP_DEGREES), key=lambda f: f.residual["cv_rms_rel"])
            print(f"(not shipped) best flap correction of this scheme: held-out RMS {pct(trial.residual['cv_rms_rel'])} %, "
                  f"max {pct(trial.residual['cv_max_rel'])} %; training max {pct(trial.residual['max_rel'])} %")
            out["flap_selection"][p] = {"not_shipped": True, **trial.residual}
        out["held_out"][p] = {}
        print("\n| bundled case | scheme | T 24 x 24, 4 modes | T correlation there | T case grid, 4 modes | "
              "T case file (its grid, modes) | T correlation (its grid, modes) | error | stated residual |\n"
              "|---|---|---|---|---|---|---|---|---|")
        for name, (A, tau) in HELD_OUT.items():
            (Tc, case) = cases[name]
            T_pred, resid, which = case_prediction(best, flap, case)
            err = T_pred / Tc[p] - 1
            rec = {"aspect_ratio": A, "taper": tau, "T_training_settings": held[name][p].T,
                   "T_correlation_training_settings": best.T(A, tau), "T_case_grid_four_modes": four[name][p],
                   "T_case_file": Tc[p], "grid": [case.grid.i_s, case.grid.j_s, case.grid.rule],
                   "T_correlation": T_pred, "rel_error": err, "residual_max": resid, "used": which,
                   "within_residual_max": bool(abs(err) <= resid)}
            if which == "none":     # refused: no flap correction for this scheme (JSON has no NaN)
                rec.update(T_correlation=None, rel_error=None, residual_max=None, within_residual_max=None)
            out["held_out"][p][name] = rec
            print(f"| {name} | {p} | {held[name][p].T:.4f} | {best.T(A, tau):.4f} | {four[name][p]:.4f} | {Tc[p]:.4f} | "
                  + (f"{T_pred:.4f} ({which}) | {100 * err:+.2f} % | {pct(resid)} % |" if which != "none"
                     else "refused (no flap correction) | | |"))
        if p == "stark":
            std_samples = [s for s in samples if (s.i_s, s.j_s, s.rule) == (24, 24, "trailing_edge")]
            fig, _ = best.plot(std_samples, [(n, *HELD_OUT[n], held[n][p].T) for n in HELD_OUT])
            Path(args.figure).parent.mkdir(parents=True, exist_ok=True)
            fig.savefig(args.figure, dpi=80, bbox_inches="tight")
    Path(args.data).parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps(out, indent=1)
    # one line per sample row (a list of numbers) keeps the file small and readable
    text = re.sub(r"\[\s+([-0-9.e, \n]+?)\s+\]", lambda m: "[" + " ".join(m.group(1).split()) + "]", text)
    Path(args.data).write_text(text + "\n", encoding="utf-8")
    print(f"\nwrote {args.data} and {args.figure} (total {time.perf_counter() - t0:.1f} s)")


if __name__ == "__main__":
    main()
