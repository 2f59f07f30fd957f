"""Cropped delta against Stark's Tables 1-3 and T, printed as markdown (docs/validation.md).

Run: python docs/scripts/validation_indicial.py
"""
import json
from pathlib import Path

import numpy as np

from flutter.app import pipeline
from flutter.casefile import load_case

ROOT = Path(__file__).resolve().parents[2]
ROWS = [0, 1, 2, 3, 5]   # printed row 5 = our m = 6 (hinge-moment weight)


def table(title, ours, paper):
    ours = np.asarray(ours)[ROWS]
    paper = np.asarray(paper)
    dev = 100 * (ours / paper - 1)
    print(f"\n**{title}**: ours / paper / deviation [%]\n")
    print("| m \\ n | " + " | ".join(str(n) for n in range(1, 7)) + " |\n|---|" + "---|" * 6)
    for i, label in enumerate(["1", "2", "3", "4", "5 (m = 6)"]):
        cells = [f"{o:.4f} / {p:.4f} / {d:+.2f}" for o, p, d in zip(ours[i], paper[i], dev[i])]
        print(f"| {label} | " + " | ".join(cells) + " |")
    core = np.abs(dev[:4, :5]).max()
    print(f"\nmax |deviation|: rows 1-4 x columns 1-5 {core:.2f} %, printed row 5 {np.abs(dev[4]).max():.2f} %, "
          f"column 6 (rows 1-4) {np.abs(dev[:4, 5]).max():.2f} %")


if __name__ == "__main__":
    ref = json.loads((ROOT / "tests" / "data" / "stark_cropped_delta_tables.json").read_text())
    r = pipeline.indicial(load_case(ROOT / "cases" / "cropped_delta.toml"))
    table("Table 1, apparent masses D2", r.D[1], ref["D2_apparent_mass"])
    table("Table 2, initial deficiency C2(0)", r.C0[1], ref["C2_initial"])
    table("Table 3, steady limits K2(inf)", r.K_inf[1], ref["K2_steady"])
    print(f"\nT_mean = {r.T_mean:.4f} L/U (paper 2.55, {100 * (r.T_mean / 2.55 - 1):+.2f} %), "
          f"T_semispan = {r.T_semispan:.4f} (paper 1.82, {100 * (r.T_semispan / 1.82 - 1):+.2f} %), "
          f"{int(r.T_used.sum())} pairs; range of the pairs {np.nanmin(r.T_pairs[r.T_used]):.3f} ... "
          f"{np.nanmax(r.T_pairs[r.T_used]):.3f}")
    rect = pipeline.indicial(load_case(ROOT / "cases" / "rectangular_ar3.toml"))
    print(f"\nRectangular AR 3 (12 x 20, 150 steps): T_mean = {rect.T_mean:.4f} L/U (paper 5.5), "
          f"T_semispan = {rect.T_semispan:.4f} (paper 1.83, {100 * (rect.T_semispan / 1.83 - 1):+.2f} %)")
