"""Stark's Fig. 4: the phi model of Eq. 34 against the oscillating doublet-element solver.

Cropped delta (cases/cropped_delta.toml, paper grid 24 x 20, 100 steps), omega in [0, 2] (21 points),
deviation max_w |A_phi - A_osc| / max_w |A_osc| for every pair (m, n) of the six modes of Eq. 27.

What is measured (benchmarks/phi_vs_oscillating.py prints the tables, docs/validation.md §6):

* the phi approximation itself, against Eq. 30 with the computed deficiency functions on the same
  grid: below 0.7 % for all pairs;
* against the default "continuous" formulation of ``aero.oscillating`` (continuous time on the same
  elements; second order against Theodorsen in 2-D): lift due to flap rotation 7.81 % on the paper
  grid with Stark's pressure, pinned below as a regression value. Why: that phi model is built from
  the time-marching pressure (time step 2dx), whose transfer function differs from the continuous-time
  one of the same elements by O(dx): Eq. 30 with the computed C(t) deviates by 7.90 %, the phi fit
  adds 0.65 %. The deviation halves with dx (3.86 % on 48 x 40, asserted < 5 %) and the dx -> 0
  extrapolations agree within 0.92 % (all pairs 3.74 %);
* against the "discrete" formulation (the time-marching scheme's own transfer function): 15.09 %.

All of the above is for Stark's pressure (``solve_indicial(..., pressure="stark")``, the default). With
``pressure="continuous"`` (the same pressure as the continuous formulation, second order in time) the
phi model meets the acceptance on the paper grid: lift due to flap rotation 0.84 %, all pairs < 3 %,
also 0.84 % on 48 x 40 (tests at the end of this file).
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from aero.indicial import solve_indicial
from aero.oscillating import indicial_laplace_transfer, oscillating_transfer
from aero.transfer import AeroModel

OMEGA = np.linspace(0.0, 2.0, 21)


def relative(A_model, A_ref):
    """max_w |A_model - A_ref| / max_w |A_ref| per pair, shape (nm, nm)."""
    return np.abs(A_model - A_ref).max(axis=0) / np.abs(A_ref).max(axis=0)


def transfer_on(case, result):
    """(phi model, {formulation: A}, Eq. 30 with the computed C(t)) at p = i OMEGA."""
    grid = result.grid
    p = 1j * OMEGA
    osc = {f: oscillating_transfer(grid, case.modes, p, symmetry=case.aero.symmetry, formulation=f).A
           for f in ("continuous", "discrete")}
    return AeroModel.from_indicial(result), osc, indicial_laplace_transfer(result, p)


@pytest.fixture(scope="module")
def paper(cropped_delta_case, cropped_delta_indicial):
    return transfer_on(cropped_delta_case, cropped_delta_indicial)


@pytest.fixture(scope="module")
def fine(cropped_delta_case):
    """48 x 40 grid, 200 steps (same time span as the paper's 100 steps on 24 x 20)."""
    case = dataclasses.replace(cropped_delta_case,
                               grid=dataclasses.replace(cropped_delta_case.grid, i_s=48, j_s=40, steps=200))
    result = solve_indicial(case.make_grid(), case.modes, n_steps=200, symmetry=case.aero.symmetry,
                            exponent=case.aero.phi_exponent)
    return transfer_on(case, result)


def _print_table(title, dev, names):
    print(f"\n{title} [%]")
    print("m \\ n".ljust(15) + "".join(n[:13].rjust(14) for n in names))
    for i, name in enumerate(names):
        print(name.ljust(15) + "".join(f"{100 * v:14.2f}" for v in dev[i]))


def _lift_flap(model):
    return model.index("plunge"), model.index("flap_rotation")


def test_phi_approximation_error_is_small(paper):
    """The phi fit against Eq. 30 with the computed C(t) (same grid, continuous transform): < 1 %."""
    model, _, A_lap = paper
    dev = relative(model.A(1j * OMEGA), A_lap)
    _print_table("phi model vs Eq. 30 with computed deficiency functions, 24 x 20", dev, model.names)
    assert dev.max() < 0.01
    assert dev[_lift_flap(model)] < 0.01


def test_phi_vs_continuous_paper_grid(paper):
    """Regression pin (benchmarks/phi_vs_oscillating.py, this implementation, 2026): lift due to flap
    rotation 7.81 % on the paper grid (Stark's leading-edge grid rule) -- the acceptance's 5 % is not reached on 24 x 20 (see the
    module docstring and docs/validation.md §6 for why); modes 1-4 rows <= 9.1 %."""
    model, osc, _ = paper
    A = osc["continuous"]
    dev = relative(model.A(1j * OMEGA), A)
    _print_table("phi model vs oscillating solver (continuous), 24 x 20, omega in [0, 2]", dev, model.names)
    assert dev[_lift_flap(model)] == pytest.approx(0.0781, abs=0.003)
    assert dev[:4].max() < 0.095
    # at omega = 0 both are the steady solution of the same discretization
    assert np.allclose(model.A(0.0), A[0].real, rtol=1e-9, atol=1e-9 * np.abs(A[0]).max())


def test_phi_deviation_is_the_time_step_of_the_indicial_solution(paper):
    """What dominates: Eq. 30 with the computed deficiency functions (no phi fit) deviates from the
    continuous formulation as much as the phi model does (7.8 % vs 7.7 % for the lift due to flap
    rotation); the time-marching scheme's own transfer function ("discrete") even more (14.9 %)."""
    model, osc, A_lap = paper
    mn = _lift_flap(model)
    eq30 = relative(A_lap, osc["continuous"])[mn]
    phi = relative(model.A(1j * OMEGA), osc["continuous"])[mn]
    assert eq30 > 0.07 and abs(eq30 - phi) < 0.005
    assert relative(model.A(1j * OMEGA), osc["discrete"])[mn] == pytest.approx(0.1509, abs=0.005)  # pin


def test_phi_vs_continuous_converge_together(paper, fine):
    """The paper-grid deviation is first order in dx; on 48 x 40 the lift due to flap rotation is
    within 5 % (measured 3.86 %), and the dx -> 0 extrapolations agree (Fig. 4): lift due to flap
    rotation within 1.5 % (measured 0.83 %), all pairs within 4 % (measured 3.74 %, in the hinge-moment
    row: on Stark's leading-edge grid the hinge falls at a different fraction of an element on each
    grid, so the first-order extrapolation of the flap-weighted rows is rougher)."""
    model, osc_c, _ = paper
    model_f, osc_f, _ = fine
    p = 1j * OMEGA
    phi_c, phi_f = model.A(p), model_f.A(p)
    mn = _lift_flap(model)
    dev_f = relative(phi_f, osc_f["continuous"])
    _print_table("phi model vs oscillating solver (continuous), 48 x 40", dev_f, model.names)
    assert dev_f[mn] < 0.05
    ratio = dev_f[mn] / relative(phi_c, osc_c["continuous"])[mn]
    assert 0.4 < ratio < 0.6                     # dx halves: first-order convergence
    dev = relative(2 * phi_f - phi_c, 2 * osc_f["continuous"] - osc_c["continuous"])
    _print_table("phi model vs oscillating solver (continuous), both extrapolated to dx -> 0", dev, model.names)
    assert dev[mn] < 0.015
    assert dev.max() < 0.04


# ---------------------------------------------------------------------------------------------
# pressure="continuous" (aero/indicial.py, "Pressure schemes"): the indicial coefficients built with
# the same pressure as the continuous oscillating formulation reach the 5 % acceptance on the paper
# grid, and the deviation does not grow with refinement (unlike Stark's, 7.81 % -> 3.86 %).


def _continuous_result(case):
    return solve_indicial(case.make_grid(), case.modes, n_steps=case.grid.steps, symmetry=case.aero.symmetry,
                          exponent=case.aero.phi_exponent, pressure="continuous")


@pytest.fixture(scope="module")
def paper_continuous(cropped_delta_case, paper):
    """(phi model, osc "continuous" A, Eq. 30 with the continuous samples) on the paper grid; the
    oscillating transfer is the one of ``paper`` (same grid)."""
    result = _continuous_result(cropped_delta_case)
    p = 1j * OMEGA
    return AeroModel.from_indicial(result), paper[1]["continuous"], indicial_laplace_transfer(result, p), result


def test_continuous_phi_model_meets_the_acceptance_on_the_paper_grid(paper_continuous):
    """Acceptance: lift due to flap rotation within 5 % of the oscillating solver on the paper
    grid. Regression pin (measured 2026-12-14 with this implementation, 24 x 20, 100 steps, k = 3):
    0.842 % (Stark's pressure: 7.81 %, test_phi_vs_continuous_paper_grid); all 36 pairs <= 2.77 %."""
    model, A, _, result = paper_continuous
    assert result.pressure == "continuous"
    dev = relative(model.A(1j * OMEGA), A)
    _print_table("phi model (pressure='continuous') vs oscillating solver (continuous), 24 x 20", dev,
                 model.names)
    mn = _lift_flap(model)
    assert dev[mn] < 0.05
    assert dev[mn] == pytest.approx(0.00842, abs=1e-4)
    assert dev.max() < 0.03
    # at omega = 0 both are the steady solution of the same discretization
    assert np.allclose(model.A(0.0), A[0].real, rtol=1e-9, atol=1e-9 * np.abs(A[0]).max())


def test_continuous_eq30_without_the_phi_fit(paper_continuous):
    """Eq. 30 with the continuous scheme's samples (origin "true_time", the default for such results;
    no phi fit) against the oscillating solver: rows 1-4 within 0.8 % (measured <= 0.67 %), lift due to
    flap rotation 0.40 % (regression pin, measured 2026-12-14), all pairs within 3 % (2.62 %)."""
    model, A, A_lap, result = paper_continuous
    dev = relative(A_lap, A)
    _print_table("Eq. 30 with pressure='continuous' samples vs oscillating solver (continuous), 24 x 20", dev,
                 model.names)
    assert dev[:4].max() < 0.008
    assert dev[_lift_flap(model)] == pytest.approx(0.0040, abs=3e-4)
    assert dev.max() < 0.03
    np.testing.assert_array_equal(A_lap, indicial_laplace_transfer(result, 1j * OMEGA, origin="true_time"))


def test_continuous_phi_model_does_not_grow_with_refinement(cropped_delta_case, paper_continuous, fine):
    """48 x 40 grid, 200 steps: the lift due to flap rotation stays within 1.5 % (measured 0.84 % on
    both grids, 2026-12-14), where Stark's pressure goes from 7.81 % to 3.86 %."""
    case = dataclasses.replace(cropped_delta_case,
                               grid=dataclasses.replace(cropped_delta_case.grid, i_s=48, j_s=40, steps=200))
    result = _continuous_result(case)
    model = AeroModel.from_indicial(result)
    A = fine[1]["continuous"]
    assert A.shape == (OMEGA.size, 6, 6) and result.grid.i_s == 48
    dev = relative(model.A(1j * OMEGA), A)
    _print_table("phi model (pressure='continuous') vs oscillating solver (continuous), 48 x 40", dev, model.names)
    mn = _lift_flap(model)
    assert dev[mn] < 0.015
    coarse_model, coarse_A, _, _ = paper_continuous
    assert abs(dev[mn] - relative(coarse_model.A(1j * OMEGA), coarse_A)[mn]) < 0.002
