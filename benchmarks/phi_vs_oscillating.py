"""Stark's Fig. 4 check: the phi model (Eq. 34) against the oscillating doublet-element solver.

Prints markdown (merged into docs/validation.md by way of docs/validation.md §6) and timings:

1. Paper grid (24 x 20, 100 steps), omega in [0, 2] (21 points): deviation of the phi model
   (k = 3, fitted T) from ``aero.oscillating`` for every pair (m, n), max_w |dA_mn| / max_w |A_mn|,
   for the formulations "continuous" (default) and "discrete" (and "sheet" with --sheet), for the
   phi model of Stark's pressure scheme (``solve_indicial(..., pressure="stark")``, the default) and
   of the continuous pressure scheme (``pressure="continuous"``: C(0) and T fitted on the true times,
   the first step in D; docs/oscillating.md).
2. The phi approximation alone: each phi model against Eq. 30 with its own computed deficiency
   functions (``indicial_laplace_transfer``, continuous Laplace transform; origin "first_step" for
   Stark's scheme, "true_time" for the continuous one) on the same grid, and Eq. 30 of the continuous
   scheme against the oscillating solver.
3. What the paper-grid deviation is made of (lift due to flap rotation and the largest pair):
   Stark's scheme -- the phi fit, the time origin of Eq. 30, and -- exactly, since "discrete" and
   "continuous" share the wake and the potentials -- the time operator and the weighting of the
   marching pressure; the continuous scheme -- the phi fit, the sampling of Eq. 30 against the exact
   transform of the scheme's half-step response, and that transform against the oscillating solver
   (the (p dx)^2/6 of spreading the impulses and the truncated tail). Also the identity of the
   two schemes' samples for the plunge (h = 1) weighting row.
4. Grid dependence: 24 x 20, 36 x 30, 48 x 40 (steps scaled to the same time span; --fine adds
   96 x 80), each source against the dx -> 0 limit (Richardson, first order, from the two finest
   grids of the self-similar family 24/48(/96)), and the table of all pairs after extrapolation.

Run: python benchmarks/phi_vs_oscillating.py [--fine] [--sheet] [--cases] [--figure fig4.png]

"""
from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np
from scipy.linalg import lu_factor, lu_solve

import aero.oscillating as osc
from aero import kernel
from aero.indicial import _march, mode_arrays, solve_indicial
from aero.oscillating import deviation_table, indicial_laplace_transfer, oscillating_transfer
from aero.transfer import AeroModel
from flutter.casefile import load_case

ROOT = Path(__file__).resolve().parents[1]
OMEGA = np.linspace(0.0, 2.0, 21)
GRIDS = ((24, 20, 100), (36, 30, 150), (48, 40, 200))
FINE = (96, 80, 400)
#: the continuous pressure with the whole trailing-edge element (first order in 2-D): a sensitivity.
WHOLE_TE = osc.Formulation("continuous, whole trailing-edge element", osc._wake_chunk, osc._pressure_sheet,
                           False, "element-wise wake, p dphi over whole elements")


def run(case, i_s, j_s, steps, formulations):
    """Sources at p = i OMEGA on one grid: phi model and Eq. 30 of both pressure schemes (Eq. 30 of
    Stark's scheme with both origins), each formulation of the oscillating solver."""
    case = dataclasses.replace(case, grid=dataclasses.replace(case.grid, i_s=i_s, j_s=j_s, steps=steps))
    grid = case.make_grid()
    start = time.perf_counter()
    result = solve_indicial(grid, case.modes, n_steps=steps, symmetry=case.aero.symmetry,
                            exponent=case.aero.phi_exponent)
    t_ind = time.perf_counter() - start
    start = time.perf_counter()
    result_c = solve_indicial(grid, case.modes, n_steps=steps, symmetry=case.aero.symmetry,
                              exponent=case.aero.phi_exponent, pressure="continuous")
    t_ind_c = time.perf_counter() - start
    p = 1j * OMEGA
    model, model_c = AeroModel.from_indicial(result), AeroModel.from_indicial(result_c)
    out = {"model": model, "model_c": model_c, "result": result, "result_c": result_c, "grid": grid,
           "phi": model.A(p), "eq30": indicial_laplace_transfer(result, p),
           "eq30_step": indicial_laplace_transfer(result, p, origin="step"),
           "phi_cont": model_c.A(p), "eq30_cont": indicial_laplace_transfer(result_c, p),
           "times": {"indicial": t_ind, "indicial_c": t_ind_c}}
    for f in formulations:
        start = time.perf_counter()
        out[f if isinstance(f, str) else "whole_te"] = oscillating_transfer(
            grid, case.modes, p, symmetry=case.aero.symmetry, formulation=f).A
        out["times"][f if isinstance(f, str) else "whole_te"] = time.perf_counter() - start
    return out


def relative(A_model, A_ref, scale=None):
    """max_w |A_model - A_ref| / max_w |scale| per pair (scale = A_ref by default), shape (nm, nm)."""
    scale = A_ref if scale is None else scale
    return np.abs(A_model - A_ref).max(axis=0) / np.abs(scale).max(axis=0)


def markdown_table(dev, names, title):
    print(f"\n**{title}** (max_ω |ΔA_mn| / max_ω |A_mn|, %; rows m weighting, columns n motion)\n")
    print("| m \\ n | " + " | ".join(names) + " |\n|---|" + "---|" * len(names))
    for i, name in enumerate(names):
        print(f"| {name} | " + " | ".join(f"{100 * v:.2f}" for v in dev[i]) + " |")
    print(f"\nlargest: {100 * dev.max():.2f} %")


def pressure_split(case, grid):
    """"discrete" minus "continuous" on one grid, split exactly (same wake, same potentials) into
    the time operator ((1 - z)/dx instead of 2p, on the weights g_up) and the weighting (g_up, the
    downstream edge with nothing on the trailing-edge element, instead of g_c)."""
    p = 1j * OMEGA
    sysm = osc._system(grid, case.modes, case.aero.symmetry)
    tables = osc._wake_tables(grid, case.aero.symmetry, osc.WAKE_TOL, sysm.W)
    Ue, _ = osc._wake_chunk(p, tables)
    phi, _ = osc._solve_woodbury(sysm, Ue)
    nm = len(case.modes)
    full = lambda Ar: Ar[..., :nm] + p[:, None, None] * Ar[..., nm:]  # noqa: E731
    z = np.exp(-2 * p * grid.dx)
    G_up = osc._real_matmul(sysm.g_up.T, phi)
    G_c = osc._real_matmul(sysm.g_c.T, phi)
    weighting = full(-2 * p[:, None, None] * (G_up - G_c))
    time_operator = full(-((1 - z) / grid.dx - 2 * p)[:, None, None] * G_up)
    return time_operator, weighting


def continuous_step_parts(case, grid, steps):
    """Q_k = -(1/dx)(g - g_up)^T dphi_k and J_k = -2 g_c^T (dphi_k - dphi_{k-1}), k = 0..steps, of the
    marched potentials (the same march as ``solve_indicial``), shape (2, nm, nm, steps + 1) each."""
    sym = case.aero.symmetry
    nm, j_s = len(case.modes), grid.j_s
    w, g, g_up = mode_arrays(grid, case.modes)
    lu = lu_factor(kernel.wing_matrix(grid, sym))
    select = np.zeros((grid.n_elements, j_s))
    select[grid.trailing_edge, np.arange(j_s)] = 1.0
    P_T = lu_solve(lu, np.hstack([select, g - g_up, osc.element_average_weights(grid, case.modes)]), trans=1).T
    e_idx = grid.n_cols - 1 - grid.col
    H = kernel.wake_kernels(grid, int(e_idx.max()) + steps + 1, sym)
    out = _march(P_T, w, H, e_idx, grid.strip, j_s, steps)
    to_r = lambda a: np.moveaxis(np.stack([a[..., :nm], a[..., nm:]]), 1, -1)  # noqa: E731
    Q = to_r(-out[:, j_s:j_s + nm] / grid.dx)
    J = -2.0 * np.diff(to_r(out[:, j_s + nm:]), axis=-1, prepend=0.0)
    return Q, J


def half_step_transfer(Q, J, K_inf, dx, p):
    """Exact transform A(p) = p L{P} of the half-step response of the continuous scheme: J_0 at t = 0,
    Q_0 on [0, dx), Q_{k-1} + J_k/(2dx) on [t_k - dx, t_k), Q_k + J_k/(2dx) on [t_k, t_k + dx),
    k = 1..n, K(inf) after t_n + dx (the tail truncated); shape (n_p, nm, nm)."""
    n = Q.shape[-1] - 1
    spread = J[..., 1:] / (2.0 * dx)
    vals = np.empty(Q.shape[:-1] + (2 * n + 1,))
    vals[..., 0] = Q[..., 0]
    vals[..., 1::2] = Q[..., :-1] + spread
    vals[..., 2::2] = Q[..., 1:] + spread
    e = np.exp(-p[:, None] * dx * np.arange(2 * n + 2)[None, :])        # e^{-p tau_j}, tau_j = j dx
    Ar = np.einsum("pj,rmnj->prmn", e[:, :-1] - e[:, 1:], vals) + e[:, -1, None, None, None] * K_inf[None] \
        + p[:, None, None, None] * J[None, ..., 0]
    return Ar[:, 0] + p[:, None, None] * Ar[:, 1]


def bundled_cases():
    """Both pressure schemes on every bundled 3-D case and both symmetries, each on its own grid:
    the phi model against the oscillating solver (largest and median deviation over all pairs)."""
    from aero.indicial import solve_indicial_schemes
    from flutter.app import pipeline

    print("\n### Both pressure schemes on the bundled 3-D cases (each case's grid, omega in [0, 2])\n")
    print("| case | symmetry | T stark / continuous [L/U] | φ (stark) vs osc.: largest, median | "
          "φ (continuous) vs osc.: largest, median | pairs not φ-like (continuous) |")
    print("|---|---|---|---|---|---|")
    for name in ("cropped_delta", "rectangular_ar3", "goland"):
        case = load_case(ROOT / "cases" / f"{name}.toml")
        modes = pipeline.aero_modes(case)
        grid = case.make_grid()
        for sym in (1, -1):
            res = solve_indicial_schemes(grid, modes, case.grid.steps, symmetry=sym, exponent=case.aero.phi_exponent)
            osc = oscillating_transfer(grid, modes, 1j * OMEGA, symmetry=sym).A
            dev = {k: 100 * relative(AeroModel.from_indicial(r).A(1j * OMEGA), osc) for k, r in res.items()}
            cells = [f"{np.nanmax(d):.2f}, {np.nanmedian(d):.2f} %" for d in (dev["stark"], dev["continuous"])]
            print(f"| {name} ({grid.i_s} × {grid.j_s}, {case.grid.steps} steps) | {sym:+d} | "
                  f"{res['stark'].T_mean:.3f} / {res['continuous'].T_mean:.3f} | {cells[0]} | {cells[1]} | "
                  f"{int(res['continuous'].T_failed.sum())} |")


def main():
    t_start = time.perf_counter()
    parser = argparse.ArgumentParser()
    parser.add_argument("--fine", action="store_true", help="add the 96 x 80 grid (about 30 s more)")
    parser.add_argument("--sheet", action="store_true", help="also the 'sheet' formulation")
    parser.add_argument("--figure", help="write Stark's Fig. 4 (paper grid) to this PNG")
    parser.add_argument("--cases", action="store_true", help="also both schemes on every bundled 3-D case")
    args = parser.parse_args()
    case = load_case(ROOT / "cases" / "cropped_delta.toml")
    forms = ["continuous", "discrete", WHOLE_TE] + (["sheet"] if args.sheet else [])
    grids = GRIDS + ((FINE,) if args.fine else ())
    runs = {g[0]: run(case, *g, forms) for g in grids}
    paper = runs[24]
    model, names = paper["model"], paper["model"].names
    model_c, res, res_c = paper["model_c"], paper["result"], paper["result_c"]
    m, n = names.index("plunge"), names.index("flap_rotation")
    A_phi, A_phic = paper["phi"], paper["phi_cont"]
    rows = deviation_table(paper["continuous"], A_phi, names, 1j * OMEGA)
    assert np.allclose([r["max_rel"] for r in rows], relative(A_phi, paper["continuous"]).ravel())

    print(f"### φ model (Eq. 34, k = {model.k}, T = {model.T:.4f} L/U fitted) against the oscillating "
          f"solver, cropped delta\n")
    print(f"ω = 0 … 2 ({OMEGA.size} points), p = iω [U/L]; `python benchmarks/phi_vs_oscillating.py --fine --sheet`.")
    print(f"\nT_mean: Stark's pressure scheme {res.T_mean:.4f} L/U = {res.T_semispan:.4f} semispans; "
          f"continuous pressure scheme {res_c.T_mean:.4f} L/U = {res_c.T_semispan:.4f} semispans "
          f"(paper 2.55 / 1.82; {int(res.T_used.sum())} and {int(res_c.T_used.sum())} pairs, per-pair T "
          f"{np.min(res.T_pairs[res.T_used]):.3f} … {np.max(res.T_pairs[res.T_used]):.3f} and "
          f"{np.min(res_c.T_pairs[res_c.T_used]):.3f} … {np.max(res_c.T_pairs[res_c.T_used]):.3f}, median "
          f"{np.median(res.T_pairs[res.T_used]):.4f} and {np.median(res_c.T_pairs[res_c.T_used]):.4f}).")
    markdown_table(relative(A_phi, paper["continuous"]), names,
                   "Paper grid 24 × 20, 100 steps: φ model vs oscillating solver, formulation \"continuous\" (default)")
    markdown_table(relative(A_phic, paper["continuous"]), names,
                   f"Paper grid: φ model of the continuous pressure scheme (T = {model_c.T:.4f} L/U) vs "
                   f"oscillating solver, formulation \"continuous\"")
    markdown_table(relative(A_phi, paper["discrete"]), names,
                   "Paper grid: φ model vs oscillating solver, formulation \"discrete\" (the time-marching scheme's "
                   "transfer function)")
    if args.sheet:
        markdown_table(relative(A_phi, paper["sheet"]), names,
                       "Paper grid: φ model vs oscillating solver, formulation \"sheet\"")
    markdown_table(relative(A_phi, paper["eq30"]), names,
                   "Same grid: φ model vs Eq. 30 with the computed deficiency functions (the φ approximation alone)")
    markdown_table(relative(A_phic, paper["eq30_cont"]), names,
                   "Same grid, continuous pressure scheme: φ model vs Eq. 30 with its computed deficiency "
                   "functions (origin \"true_time\"; the φ approximation alone)")
    markdown_table(relative(paper["eq30_cont"], paper["continuous"]), names,
                   "Paper grid: Eq. 30 with the continuous scheme's samples (no φ fit) vs oscillating solver, "
                   "formulation \"continuous\"")
    other = [("discrete", "discrete")] + ([("sheet", "sheet")] if args.sheet else [])
    print("\nφ model of the continuous pressure scheme against the other formulations (paper grid): "
          + "; ".join(f"\"{label}\" {100 * relative(A_phic, paper[key])[m, n]:.2f} % for the lift due to flap "
                      f"rotation, largest {100 * relative(A_phic, paper[key]).max():.2f} %" for key, label in other)
          + ".")

    # --- what the paper-grid deviation is made of
    ref = paper["continuous"]
    t_op, weighting = pressure_split(case, paper["grid"])
    pieces = [
        ("φ fit: φ model − Eq. 30 (computed C(t), first-step origin)", A_phi - paper["eq30"]),
        ("time origin: Eq. 30 (first-step origin) − discrete", paper["eq30"] - paper["discrete"]),
        ("marching time operator: (1 − z)/dx instead of 2p", t_op),
        ("marching weighting: g_up (downstream edge, none on the TE element) instead of g_c", weighting),
        ("**total: φ model − continuous**", A_phi - ref),
        ("Eq. 30 (first-step origin) − continuous", paper["eq30"] - ref),
        ("Eq. 30 (step origin) − continuous", paper["eq30_step"] - ref),
    ]

    def pieces_table(pieces, caption, note):
        print(f"\n**{caption}** (max_ω |piece| / max_ω |A_continuous|, %; {note}; the last three columns: largest "
              f"over modes 1–4 rows, over all pairs)\n")
        print("| piece | lift due to flap rotation | at ω = 2 | rows 1–4 | all |\n|---|---|---|---|---|")
        for label, piece in pieces:
            dev = relative(ref + piece, ref)
            print(f"| {label} | {100 * dev[m, n]:.2f} | {piece[-1, m, n].real:+.4f} {piece[-1, m, n].imag:+.4f}i | "
                  f"{100 * dev[:4].max():.2f} | {100 * dev.max():.2f} |")

    pieces_table(pieces, "What the paper-grid deviation is made of, Stark's pressure scheme",
                 "the first four add up to the total")
    start = time.perf_counter()
    Q, J = continuous_step_parts(case, paper["grid"], case.grid.steps)
    dx = paper["grid"].dx
    K_rebuilt = 0.5 * (Q[..., :-1] + Q[..., 1:]) + J[..., 1:] / (2.0 * dx)
    assert np.allclose(K_rebuilt, res_c.K, rtol=0, atol=1e-12 * np.abs(res_c.K).max())
    A_half = half_step_transfer(Q, J, res_c.K_inf, dx, 1j * OMEGA)
    t_half = time.perf_counter() - start
    pieces_c = [
        ("φ fit: φ model − Eq. 30 (continuous samples, true-time origin)", A_phic - paper["eq30_cont"]),
        ("sampling: Eq. 30 − exact transform of the half-step response", paper["eq30_cont"] - A_half),
        ("half-step response − continuous ((p dx)²/6 of the spread impulses, truncated tail)", A_half - ref),
        ("**total: φ model (continuous pressure) − continuous**", A_phic - ref),
        ("Eq. 30 (continuous samples) − continuous", paper["eq30_cont"] - ref),
    ]
    pieces_table(pieces_c, "What the paper-grid deviation is made of, continuous pressure scheme",
                 "the first three add up to the total")
    h1 = names.index("plunge")
    same = np.abs(res_c.K[:, h1] - res.K[:, h1]).max()
    print(f"\nPlunge (h = 1) weighting row: the continuous scheme's samples K(t_k) equal Stark's to "
          f"{same:.1e} absolute ({same / np.abs(res.K[:, h1]).max():.1e} of max |K|; both r, all motions and "
          f"steps); their C(0), T fit and D differ. "
          f"C(0) of the lift due to flap rotation (r = 1, 2): Stark {res.C0[0, m, n]:.4f}, {res.C0[1, m, n]:.4f}; "
          f"continuous {res_c.C0[0, m, n]:.4f}, {res_c.C0[1, m, n]:.4f}. "
          f"D: Stark {res.D[0, m, n]:.4f}, {res.D[1, m, n]:.4f}; continuous {res_c.D[0, m, n]:.4f}, "
          f"{res_c.D[1, m, n]:.4f} (impulse of the initial potential alone {res_c.D_initial[0, m, n]:.4f}, "
          f"{res_c.D_initial[1, m, n]:.4f}). Half-step transform: {t_half:.2f} s.")

    # --- grid dependence against the dx -> 0 limit
    family = [k for k in (24, 48, 96) if k in runs]
    lo, hi = family[-2], family[-1]
    srcs = ("phi", "phi_cont", "eq30", "eq30_cont", "continuous", "discrete", "whole_te") + \
        (("sheet",) if args.sheet else ())
    limit = {s: 2 * runs[hi][s] - runs[lo][s] for s in srcs}
    print(f"\n**Lift due to flap rotation by grid** (%; \"limit\": Richardson, first order, from {lo} and {hi} "
          f"chordwise elements of the continuous formulation; phi, eq30: Stark's pressure scheme; phi_cont, "
          f"eq30_cont: the continuous pressure scheme)\n")
    head = "| grid | dx | T fitted (Stark / continuous) | φ vs continuous | φ_cont vs continuous | φ vs discrete | " \
           "φ vs Eq. 30 | φ_cont vs Eq. 30 (cont.) | " + " | ".join(f"{s} vs limit" for s in srcs) + \
           " | time indicial Stark / indicial continuous / osc. continuous / osc. discrete [s] |"
    print(head + "\n" + "|---" * (head.count("|") - 1) + "|")
    for i_s, j_s, steps in grids:
        r = runs[i_s]
        tm = r["times"]
        print(f"| {i_s} × {j_s}, {steps} steps | {r['grid'].dx:.4f} | {r['model'].T:.4f} / {r['model_c'].T:.4f} | "
              f"{100 * relative(r['phi'], r['continuous'])[m, n]:.2f} | "
              f"{100 * relative(r['phi_cont'], r['continuous'])[m, n]:.2f} | "
              f"{100 * relative(r['phi'], r['discrete'])[m, n]:.2f} | "
              f"{100 * relative(r['phi'], r['eq30'])[m, n]:.2f} | "
              f"{100 * relative(r['phi_cont'], r['eq30_cont'])[m, n]:.2f} | "
              + " | ".join(f"{100 * relative(r[s], limit['continuous'])[m, n]:.2f}" for s in srcs)
              + f" | {tm['indicial']:.2f} / {tm['indicial_c']:.2f} / {tm['continuous']:.2f} / {tm['discrete']:.2f} |")
    print("\nLargest over all pairs, φ_cont vs continuous by grid: "
          + ", ".join(f"{i_s} × {j_s} {100 * relative(runs[i_s]['phi_cont'], runs[i_s]['continuous']).max():.2f} %"
                      for i_s, j_s, _ in grids) + "; φ (Stark) vs continuous: "
          + ", ".join(f"{i_s} × {j_s} {100 * relative(runs[i_s]['phi'], runs[i_s]['continuous']).max():.2f} %"
                      for i_s, j_s, _ in grids) + ".")
    print("\nLimits against the continuous formulation's limit (lift due to flap rotation): "
          + ", ".join(f"{s} {100 * relative(limit[s], limit['continuous'])[m, n]:.2f} %" for s in srcs)
          + f"; at ω = 2 the limit is {limit['continuous'][-1, m, n]:.4f}.")
    markdown_table(relative(runs[24]["continuous"], limit["continuous"]), names,
                   "Paper grid: continuous formulation vs its dx → 0 limit (its own discretization error)")
    markdown_table(relative(A_phi, limit["continuous"]), names, "Paper grid: φ model vs the dx → 0 limit")
    markdown_table(relative(A_phic, limit["continuous"]), names,
                   "Paper grid: φ model of the continuous pressure scheme vs the dx → 0 limit")
    x24 = {s: 2 * runs[48][s] - runs[24][s] for s in ("phi", "phi_cont", "continuous")}
    markdown_table(relative(x24["phi"], x24["continuous"]), names,
                   "Both extrapolated to dx → 0 (24 × 20 and 48 × 40): φ model vs continuous oscillating solver")
    markdown_table(relative(x24["phi_cont"], x24["continuous"]), names,
                   "Both extrapolated to dx → 0 (24 × 20 and 48 × 40): φ model of the continuous pressure scheme "
                   "vs continuous oscillating solver")
    wt = relative(paper["whole_te"], limit["continuous"])
    print(f"\nSensitivity (not used): the continuous pressure with the whole trailing-edge element in the p Δφ "
          f"term (first order in 2-D) gives φ vs oscillating {100 * relative(A_phi, paper['whole_te'])[m, n]:.2f} % "
          f"for the lift due to flap rotation on the paper grid "
          f"(largest over rows 1–4 {100 * relative(A_phi, paper['whole_te'])[:4].max():.2f} %), but it is itself "
          f"{100 * wt[m, n]:.2f} % (rows 1–4 up to {100 * wt[:4].max():.2f} %, hinge-moment row up to "
          f"{100 * wt[-1].max():.2f} %) from the dx → 0 limit, where \"continuous\" is "
          f"{100 * relative(ref, limit['continuous'])[m, n]:.2f} % (rows 1–4, columns 1–4 up to "
          f"{100 * relative(ref, limit['continuous'])[:4, :4].max():.2f} %): it agrees with the φ model by sharing "
          f"its O(dx) error.")
    stark_T = AeroModel.from_indicial(solve_indicial(case.make_grid(), case.modes, n_steps=case.grid.steps),
                                      T=2.55).A(1j * OMEGA)
    print(f"\nWith Stark's T = 2.55 instead of the fitted T (paper grid): lift due to flap rotation φ vs "
          f"continuous {100 * relative(stark_T, ref)[m, n]:.2f} %, φ vs Eq. 30 {100 * relative(stark_T, paper['eq30'])[m, n]:.2f} %.")
    dev_s, dev_c = relative(A_phi, ref), relative(A_phic, ref)
    print(f"\nAcceptance (lift due to flap rotation within 5 % of the oscillating solver on the paper grid): "
          f"φ model of the continuous pressure scheme {100 * dev_c[m, n]:.2f} % "
          f"({'met' if dev_c[m, n] < 0.05 else 'NOT met'}; rows 1–4 up to {100 * dev_c[:4].max():.2f} %, all pairs "
          f"up to {100 * dev_c.max():.2f} %), φ model of Stark's pressure scheme {100 * dev_s[m, n]:.2f} % "
          f"({'met' if dev_s[m, n] < 0.05 else 'NOT met'}; all pairs up to {100 * dev_s.max():.2f} %).")
    if args.cases:
        bundled_cases()
    print(f"\nTotal run time {time.perf_counter() - t_start:.1f} s (grids: {', '.join(f'{g[0]} × {g[1]}' for g in grids)}"
          f"{'; with sheet' if args.sheet else ''}).")

    if args.figure:
        from aero.plots import plot_transfer_comparison

        fig, _ = plot_transfer_comparison(OMEGA, A_phi, ref, m, n,
                                          labels=(f"φ model, k = 3, T = {model.T:.3f}",
                                                  "oscillating solver (continuous), 24 × 20"),
                                          extra=((f"φ model, continuous pressure, T = {model_c.T:.3f}", A_phic),))
        fig.savefig(args.figure, dpi=120)


if __name__ == "__main__":
    main()
