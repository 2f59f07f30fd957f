"""Numbers of docs/flutter.md and the flutter part of docs/validation.md, printed as markdown.

1. Typical section (cases/typical_section.toml, Hodges & Pierce's example): flutter speed and
   frequency with Stark's phi (Garrick, k = 1, T = 4) and exact Theodorsen, from the nonlinear
   solver, the k-method (g = 0) and the p-k method, and their differences.
2. Where the p-k method differs off the imaginary axis: damping g and frequency of the stable
   roots against the nonlinear solver's, per branch, on every bundled case.
3. Goland wing: flutter speed and frequency against the aerodynamic grid and the number of
   structural (natural beam) modes.
4. Cropped delta: the same against the grid and the number of Ritz modes (Eq. 27 subsets), and
   with the phi models of both pressure schemes of the indicial solver.
5. Count checks and residuals of every bundled case.

All of it with Stark's phi model of the indicial solver (`[aero] transfer = "phi"` is set on the
3-D cases): the convergence of that model is what these tables document. The default A(p) of a
flutter run and its own numbers are in docs/validation.md section 9 (benchmarks/rfa.py).

Run: python docs/scripts/validation_flutter.py [--quick]
"""
from __future__ import annotations

import argparse
import copy
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

from aero.transfer import AeroModel
from flutter.app import pipeline
from flutter.casefile import parse_case

ROOT = Path(__file__).resolve().parents[2]
CASES = ROOT / "cases"


def load(name, edit=None):
    """The bundled case (3-D ones with `aero.transfer` = "phi": Stark's phi model), optionally edited."""
    data = copy.deepcopy(tomllib.loads((CASES / f"{name}.toml").read_text()))
    if data.get("aero", {}).get("model", "indicial") == "indicial":
        data["aero"] = {**data.get("aero", {}), "transfer": data.get("aero", {}).get("transfer", "phi")}
    if edit:
        edit(data)
    return parse_case(data, str(CASES / f"{name}.toml"))


def first(r, rho=None):
    c = r.first_flutter(rho)
    return (np.nan, np.nan, "-") if c is None else (c.speed_m_s, c.frequency_hz, c.branch)


def rel(a, b):
    return abs(a - b) / abs(b)


# ----------------------------------------------------------------------------- 1


def section_table():
    print("## Typical section: nonlinear solver, k-method and p-k on the same A(p)\n")
    print("Hodges & Pierce's section (mu = 20, a = -1/5, x_theta = 0.1, r^2 = 6/25, sigma = 2/5), "
          "b = 1 m, w_theta = 100 rad/s, rho = 1.225 kg/m^3 (cases/typical_section.toml).\n")
    print("| aerodynamics | method | U_F [m/s] | U_F/(b w_theta) | f_F [Hz] | w_F/w_theta | "
          "rel. diff. U_F vs nonlinear | rel. diff. f_F vs nonlinear |")
    print("|---|---|---|---|---|---|---|---|")
    out = {}
    for model in ("typical_section_phi", "typical_section_theodorsen"):
        def edit(d, model=model):
            d["aero"] = {"model": model}
        case = load("typical_section", edit)
        aero = pipeline.aero_model(case)
        res = {m: pipeline.flutter(case, aero=aero, method=m) for m in ("nonlinear", "k", "pk")}
        U0, f0, _ = first(res["nonlinear"])
        for m, r in res.items():
            U, f, _ = first(r)
            d = "" if m == "nonlinear" else f"{rel(U, U0):.1e} | {rel(f, f0):.1e}"
            print(f"| {model.split('_')[-1]} | {m} | {U:.10f} | {U / 100:.6f} | {f:.10f} | "
                  f"{2 * np.pi * f / 100:.6f} | {d or '- | -'} |")
        out[model] = res
    Uphi, fphi, _ = first(out["typical_section_phi"]["nonlinear"])
    Uth, fth, _ = first(out["typical_section_theodorsen"]["nonlinear"])
    print(f"\nphi (Garrick) against exact Theodorsen: U_F {rel(Uphi, Uth):+.2e} relative "
          f"({Uphi - Uth:+.4f} m/s), f_F {rel(fphi, fth):+.2e} ({fphi - fth:+.4f} Hz).")
    d = out["typical_section_phi"]["nonlinear"].divergence
    if d:
        print(f"Divergence (both theories, det(K + q S L A(0)) = 0): U_D = {d[0].speed_m_s:.10f} m/s "
              f"(formula b w_theta sqrt(mu r^2 / (2 (1/2 + a))) = {100 * np.sqrt(20 * 0.24 / 0.6):.10f}); "
              "real root just above U_D: "
              + ", ".join(f"U = {U:.6g}: s = {x:.3e}" for U, x in d[0].check) + " rad/s.")
    return out


# ----------------------------------------------------------------------------- 2


def pk_damping(name, nl, pk, g_floor=-2.0):
    """Largest differences of the p-k roots from the nonlinear ones, per branch."""
    rows = []
    for b in nl.branches:
        if b.is_real:
            continue
        try:
            p = pk.branch(b.name, b.density_kg_m3)
        except KeyError:
            continue
        both = b.present & p.present & (b.damping_g >= g_floor)
        if not np.any(both):
            continue
        dg = np.abs(p.damping_g[both] - b.damping_g[both])
        df = np.abs(p.frequency_hz[both] - b.frequency_hz[both]) / b.frequency_hz[both]
        j = np.argmax(dg)
        U = b.speeds_m_s[both][j]
        near = np.abs(b.damping_g[both]) <= 0.1
        dg_near = f"{dg[near].max():.1e}" if np.any(near) else "-"
        lost = [f for f in pk.flags if b.name in f and f"rho = {b.density_kg_m3:g}" in f]
        rows.append((name, b.name, b.density_kg_m3, dg.max(), U, b.damping_g[both][j], p.damping_g[both][j],
                     dg_near, df.max(), "; ".join(x.split(": ", 1)[1] for x in lost)))
    return rows


def pk_table(results):
    print("\n## p-k against the nonlinear solver off the imaginary axis\n")
    print("Per branch, over the speeds where both exist and the nonlinear g >= -2: the largest "
          "|g_pk - g_nl|, where it occurs, and the largest relative frequency difference. The flutter "
          "points themselves agree to the p-k tolerance (g = 0 is on the axis, where p-k is exact).\n")
    print("| case | branch | rho | max abs(g_pk - g_nl) | at U [m/s] | g_nl there | g_pk there | "
          "max abs(g_pk - g_nl) where abs(g_nl) <= 0.1 | max rel. freq. diff. | p-k notes |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, (nl, pk) in results.items():
        for row in pk_damping(name, nl, pk):
            print("| {} | {} | {:g} | {:.2e} | {:.4g} | {:.4f} | {:.4f} | {} | {:.2e} | {} |".format(*row))


# ----------------------------------------------------------------------------- 3, 4


def convergence(name, grids, mode_sets, structure_edit=None, densities=None, quick=False, grid_edit=None):
    print(f"\n## {name}: convergence in the aerodynamic grid and the number of structural modes\n")

    def with_grid(i_s, j_s, steps):
        def edit(d):
            d["grid"] = {**d.get("grid", {}), "i_s": i_s, "j_s": j_s, "steps": steps}
            if grid_edit:
                grid_edit(d)
        return edit

    print("| i_s x j_s (steps) | elements | T [L/U] | " + " | ".join(
        f"U_F [m/s], f_F [Hz] at rho = {r:g}" for r in densities) + " | indicial [s] |")
    print("|---|---|---|" + "---|" * len(densities) + "---|")
    speeds = {rho: [] for rho in densities}
    for i_s, j_s, steps in grids[: 3 if quick else None]:
        case = load(name, with_grid(i_s, j_s, steps))
        t = time.perf_counter()
        ind = pipeline.indicial(case)
        t_ind = time.perf_counter() - t
        aero = pipeline.aero_model(case, ind)
        r = pipeline.flutter(case, aero=aero)
        cells = []
        for rho in densities:
            U, f, br = first(r, rho)
            speeds[rho].append(U)
            cells.append(f"{U:.4f}, {f:.4f} ({br})")
        print(f"| {i_s} x {j_s} ({steps}) | {ind.grid.n_elements} | {aero.T:.4f} | " + " | ".join(cells)
              + f" | {t_ind:.1f} |")
    if all(len(v) >= 3 for v in speeds.values()):
        cells = []
        for rho in densities:
            f1, f2, f3 = speeds[rho][-3:]
            if (f2 - f1) * (f3 - f2) > 0:
                p = np.log2(abs(f2 - f1) / abs(f3 - f2))
                cells.append(f"{f3 + (f3 - f2) / (2**p - 1):.2f} (p = {p:.2f})")
            else:
                cells.append(f"not monotone: last change {f3 - f2:+.3f}")
        print("| Richardson, 3 finest | | | " + " | ".join(cells) + " | |")

    print()
    base_edit = structure_edit
    case = load(name, base_edit)
    T_case = pipeline.aero_model(load(name)).T  # Stark's T is a mean over the modes' pairs: keep the case's
    aero = AeroModel.from_indicial(pipeline.indicial(case), T=T_case)
    print(f"(T fixed at the bundled case's {T_case:.4f} L/U, so that only the structural basis changes)\n")
    print("| structural modes | " + " | ".join(f"U_F [m/s], f_F [Hz] at rho = {r:g}" for r in densities) + " |")
    print("|---|" + "---|" * len(densities))
    for modes in mode_sets:
        def edit(d, modes=modes):
            if base_edit:
                base_edit(d)
            d["flutter"] = {"modes": list(modes)}
            d.pop("response", None)        # its coordinate may be one of the modes left out
            d.pop("approximations", None)
        c = load(name, edit)
        r = pipeline.flutter(c, aero=aero)
        cells = []
        for rho in densities:
            U, f, br = first(r, rho)
            cells.append(f"{U:.4f}, {f:.4f} ({br})")
        print(f"| {len(modes)}: {', '.join(modes)} | " + " | ".join(cells) + " |")


def goland(quick):
    def eight(d):
        d["structure"]["n_modes"] = 8

    case = load("goland", eight)
    names = pipeline.modal_model(case).names
    by_freq = [n for _, n in sorted(zip(pipeline.modal_model(case).natural_frequencies, names))]
    sets = [by_freq[:k] for k in (2, 3, 4, 5, 6, 8)]
    convergence("goland", [(5, 12, 50), (10, 24, 100), (20, 48, 200), (40, 96, 400)], sets, structure_edit=eight,
                densities=(1.02, 1.225), quick=quick)
    print("\n(grid rows: the case's 4 structural modes; mode rows: 8 natural modes computed, subsets of the "
          "lowest k used, on the case grid 10 x 24, 100 steps. "
          "Natural-mode order by frequency: " + ", ".join(by_freq) + ".)")


def cropped_delta(quick):
    sets = [("plunge", "bending", "pitch", "pitch_bending"),
            ("plunge", "bending", "pitch", "pitch_bending", "flap_rotation"),
            ("plunge", "bending", "pitch", "pitch_bending", "flap_plunge", "flap_rotation")]
    convergence("cropped_delta", [(12, 10, 50), (24, 20, 100), (48, 40, 200), (96, 80, 400)], sets,
                densities=(1.225,),
                quick=quick)
    print("\n(grid rows: the case's [flutter] coordinates; mode rows: Stark's grid 24 x 20, 100 steps.)")


def pressure_schemes(quick):
    """Cropped delta: flutter with the phi models of both pressure schemes of the indicial solver."""
    print("\n## cropped_delta: flutter with Stark's and the continuous pressure scheme\n")
    print("| i_s x j_s (steps) | T stark / continuous [L/U] | U_F stark [m/s], f_F [Hz] | "
          "U_F continuous [m/s], f_F [Hz] | difference |")
    print("|---|---|---|---|---|")
    for i_s, j_s, steps in [(24, 20, 100), (48, 40, 200), (96, 80, 400)][: 2 if quick else None]:
        cells, Ts, speeds = [], [], []
        for pressure in ("stark", "continuous"):
            def edit(d, pressure=pressure):
                d["grid"] = {**d.get("grid", {}), "i_s": i_s, "j_s": j_s, "steps": steps}
                d["aero"] = {**d.get("aero", {}), "pressure": pressure}
            case = load("cropped_delta", edit)
            aero = pipeline.aero_model(case)
            U, f, br = first(pipeline.flutter(case, aero=aero), 1.225)
            Ts.append(aero.T)
            speeds.append(U)
            cells.append(f"{U:.3f}, {f:.3f} ({br})")
        print(f"| {i_s} x {j_s} ({steps}) | {Ts[0]:.4f} / {Ts[1]:.4f} | {cells[0]} | {cells[1]} | "
              f"{100 * (speeds[1] / speeds[0] - 1):+.2f} % |")


# ----------------------------------------------------------------------------- 5


def checks(results):
    print("\n## Count checks and residuals of the bundled cases\n")
    print("| case | speeds x densities | roots found == winding count | count range | full Beyn sweeps | "
          "max relative residual | smallest MAC | flags | flutter (rho: U_F, f_F, branch) | humps |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, (r, _) in results.items():
        cc = r.count_checks
        mac = min(np.nanmin(b.mac) for b in r.branches if np.any(np.isfinite(b.mac)))
        fl = "; ".join(f"{c.density_kg_m3:g}: {c.speed_m_s:.4f} m/s, {c.frequency_hz:.4f} Hz, {c.branch}"
                       for c in r.flutter if c.onset)
        humps = "; ".join(f"{h.branch} g = {h.damping_g:.4f} at {h.speed_m_s:.4g} m/s" for h in r.humps) or "none"
        print(f"| {name} | {len(cc)} | {sum(c.ok for c in cc)}/{len(cc)} | "
              f"{min(c.winding_count for c in cc)}-{max(c.winding_count for c in cc)} | {sum(c.sweep for c in cc)} | "
              f"{r.max_residual:.1e} | {mac:.6f} | {len(r.flags)} | {fl} | {humps} |")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="skip the finest grid")
    args = ap.parse_args(argv)
    sec = section_table()
    results = {"typical_section (phi)": (sec["typical_section_phi"]["nonlinear"], sec["typical_section_phi"]["pk"]),
               "typical_section (Theodorsen)": (sec["typical_section_theodorsen"]["nonlinear"],
                                                sec["typical_section_theodorsen"]["pk"])}
    for name in ("goland", "cropped_delta"):
        case = load(name)
        aero = pipeline.aero_model(case)
        results[name] = (pipeline.flutter(case, aero=aero), pipeline.flutter(case, aero=aero, method="pk"))
    checks(results)
    pk_table(results)
    goland(args.quick)
    cropped_delta(args.quick)
    pressure_schemes(args.quick)
    sys.stdout.flush()


if __name__ == "__main__":
    main()
