"""Writes the bundled FE case cases/fe_wing/: fe_wing.toml and its neutral modal file fe_wing_modes.csv.

Source of the modes: the project's own Rayleigh-Ritz Kirchhoff plate of cases/cropped_delta.toml
(Stark's cropped delta, A = 2.4, taper 0.17: a swept leading edge and an unswept trailing edge,
with the trailing-edge flap; the plate, its root springs and hinge spring are illustrative, not
from the paper). Its five natural modes of the flutter coordinates (plunge, bending, pitch,
pitch_bending, flap_rotation) are sampled at 60 seeded random nodes off the flap, 15 on it and
the nodes of the wing's and the flap's edges (docs/scripts/fe_modes_convergence.py,
``write_delta_file``: translations and rotations, each mode scaled arbitrarily as an FE solver
would), as an FE model would give them; the case splines them back with one surface spline for
the wing and one for the flap (their own nodes, by a box), slopes from the rotations, on a
coarse 12 x 10 grid so that `flutter-analysis run cases/fe_wing/fe_wing.toml` takes seconds.
Run: python docs/scripts/make_fe_wing.py
"""
from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "docs" / "scripts"))

from fe_modes_convergence import load_case, write_delta_file  # noqa: E402

OUT = ROOT / "cases" / "fe_wing"
N_WING, N_FLAP, SEED = 60, 15, 0


def case_text(modal_name: str) -> str:
    delta = load_case(ROOT / "cases" / "cropped_delta.toml")
    f, b = delta.control_surfaces[0], delta.planform.semispan
    # the flap's nodes, its edges included (write_delta_file puts nodes on them), with 1 nm to spare:
    # a flap-edge node left to the wing spline would carry the flap's motion into the wing
    eps = 1e-9
    box = [f.x_hinge - eps, 2.0 + eps, f.eta_inner * b - eps, f.eta_outer * b + eps]
    return f'''# FE modes of a swept wing with an unswept trailing edge, splined onto Stark's elements.
# Written by docs/scripts/make_fe_wing.py (which says how): the natural modes of the illustrative
# Rayleigh-Ritz plate of cases/cropped_delta.toml sampled at {N_WING} + {N_FLAP} scattered nodes plus the
# edges, in fe_wing_modes.csv (a neutral modal file, docs/cases.md); the wing and the flap carry
# their own surface splines.

[case]
name = "fe_wing"
source = "cases/cropped_delta.toml's plate modes at scattered FE nodes (docs/scripts/make_fe_wing.py)"
description = "Cropped delta wing (A = 2.4, taper 0.17) with a flap: FE modes from a modal file, surface splines"

[planform]
kind = "cropped_delta"
aspect_ratio = 2.4
taper = 0.17
reference_length_m = 1.0

[[control_surfaces]]
name = "flap"
eta_inner = {f.eta_inner!r}
eta_outer = {f.eta_outer!r}
x_hinge = {f.x_hinge!r}

[grid]
i_s = 12
j_s = 10
steps = 60

[aero]
symmetry = 1
phi_exponent = 3

[structure]
kind = "fe_modes"
file = "{modal_name}"

[[structure.splines]]
kind = "surface"
region = "wing"
slope = "rotations"

[[structure.splines]]
kind = "surface"
region = "flap"
slope = "rotations"
box = {box}            # [x_min, x_max, y_min, y_max] [m]: the flap's nodes

[flight]
densities_kg_m3 = [1.225]
speed_range_m_s = [5.0, 200.0]
n_speeds = 40
'''


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    write_delta_file(OUT / "fe_wing_modes.csv", N_WING, N_FLAP, SEED)
    (OUT / "fe_wing.toml").write_text(case_text("fe_wing_modes.csv"))
    print(f"wrote {OUT / 'fe_wing.toml'} and {OUT / 'fe_wing_modes.csv'}")


if __name__ == "__main__":
    main()
