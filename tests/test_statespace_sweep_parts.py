"""The state-space sweep's inner steps against their definitions (flutter/sweep/state_space.py,
docs/statespace.md section 2): the stacked state matrices against the dense sum S0 + U S1 + U^2 S2,
T(s; U) as one product (the lag terms summed per distinct pole) against the problem's own T(s),
and the eigenvectors of real roots in real arithmetic against the same step in complex arithmetic.

Models: the typical section (cases/typical_section.toml) with R. T. Jones's Wagner lags built by
hand (tests/rational_models.py) plus a second lag term at the pole -0.3 (its residue then of rank
2: two modal terms summed into one), and the Jones lags with a conjugate pair of poles added
(complex modal form, the complex path).
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from flutter.app import pipeline
from flutter.casefile import load_case
from flutter.statespace import rational_model
from flutter.sweep.state_space import _inverse_step, _null_vectors, _stack, _sweep_system, _T_at

from rational_models import RT_JONES, jones_section, with_complex_pole

ROOT = Path(__file__).resolve().parents[1]
SPEEDS = np.linspace(5.0, 120.0, 9)


def _rank_two_pole(model, pole, scale=0.05, seed=2):
    """``model`` plus a random lag term at its existing real ``pole`` [U/L]: that pole's residue
    becomes rank 2 (two lag states, one distinct pole)."""
    from aero.rational import RationalModel

    rng = np.random.default_rng(seed)
    n = model.n
    D = np.hstack([model.D, scale * rng.standard_normal((n, 1))])
    E = np.vstack([model.E, rng.standard_normal((1, n))])
    R = np.diag(np.append(np.diag(model.R), pole))
    return RationalModel(method="hand", names=model.names, A0=model.A0, A1=model.A1, A2=model.A2, D=D, R=R, E=E)


@pytest.fixture(scope="module")
def systems():
    """(label, problem at rho = 1.225, its sweep system) for a real and a complex-pole model."""
    case = load_case(ROOT / "cases" / "typical_section.toml")
    problem = pipeline.flutter_problem(case)
    x_ea = case.sections["structure"].model.x_ea
    out = []
    for label, aero in (("real poles", _rank_two_pole(jones_section(x_ea, RT_JONES), -0.3)),
                        ("complex pair", with_complex_pole(jones_section(x_ea, RT_JONES), -0.1 + 0.4j))):
        P = replace(problem, aero=aero).at(rho=1.225)
        out.append((label, P, _sweep_system(P, rational_model(P))))
    return out


def test_real_model_is_detected_and_complex_one_is_not(systems):
    assert [sy["t_real"] for _, _, sy in systems] == [True, False]
    # three lag states (the pole -0.3 of rank 2), two distinct poles: one summed term per pole
    sy = systems[0][2]
    assert sy["rat"].n_lag == 3 and sorted(sy["rat"].pole_ranks) == [1, 2]
    np.testing.assert_array_equal(np.sort(sy["t_lam"]), [-0.3, -0.0455])
    assert sy["t_coef"].shape[0] == 5 + 2


def test_stack_is_bitwise_the_dense_sum(systems):
    for _, _, sy in systems:
        S0, S1, S2 = sy["S"]
        U = SPEEDS[:, None, None]
        assert np.array_equal(_stack(sy, SPEEDS), S0 + U * S1 + (U * U) * S2)
        assert sy["S_idx"].size < S0.size      # the sparse update is a strict subset


def test_T_at_is_the_problems_T(systems):
    """T(s; U) by the one product against FlutterProblem.T at the same U, relative to ||T||_F,
    at complex points, real points and points within 1e-6 of a lag pole (where the lag term is
    1e6 times its size elsewhere)."""
    rng = np.random.default_rng(3)
    for label, P, sy in systems:
        U = np.repeat(SPEEDS, 4)
        s = np.concatenate([rng.uniform(-20, 5, 18) + 1j * rng.uniform(0, 150, 18), rng.uniform(-60, -0.5, 18)])
        pole = sy["t_lam"][np.argmin(np.abs(sy["t_lam"].imag))]
        U, s = np.append(U, [40.0, 40.0]), np.append(s, pole * 40.0 / P.L * (1 + np.array([1e-6, 1e-7])))
        for x in (s, s[np.abs(s.imag) == 0].real):
            Uk = U[: x.size] if x.dtype == complex else U[np.flatnonzero(s.imag == 0)]
            got = _T_at(sy, Uk, x)
            ref = np.stack([P.at(U=u).T(np.array([z]))[0] for u, z in zip(Uk, x)])
            err = np.linalg.norm(got - ref, axis=(1, 2)) / np.linalg.norm(ref, axis=(1, 2))
            assert np.max(err) <= 1e-13, label
            assert (got.dtype == float) == (sy["t_real"] and x.dtype == float), label


def test_real_roots_vectors_in_real_arithmetic_are_the_complex_steps(systems):
    """At the real eigenvalues of the state matrices the real path (probe's two parts as right-hand
    sides) gives the vector and residual of the complex step on the same T, to rounding."""
    sy = systems[0][2]
    lam = np.linalg.eigvals(_stack(sy, SPEEDS))
    rows, cols = np.nonzero(lam.imag == 0)
    assert rows.size >= SPEEDS.size          # the lag roots of the Jones model are real
    T = _T_at(sy, SPEEDS[rows], lam[rows, cols].real)
    probe = sy["probe"]
    v_r, r_r = _inverse_step(T, np.stack([probe.real, probe.imag], axis=1))
    v_c, r_c = _inverse_step(T.astype(complex), probe[:, None])
    mac = np.abs(np.sum(v_r.conj() * v_c, axis=1)) ** 2
    assert np.max(1.0 - mac) <= 1e-12
    np.testing.assert_allclose(r_r, r_c, rtol=0, atol=1e-14)
    assert np.max(r_r) <= 1e-10                  # they are null vectors


def test_null_vectors_solve_T(systems):
    """Every kept root's vector of the sweep (both paths) solves T(s) v = 0 to its residual, and the
    residual is small: ||T v|| / ||T||_F recomputed from FlutterProblem.T."""
    for label, P, sy in systems:
        lam = np.linalg.eigvals(_stack(sy, SPEEDS))
        V, r = _null_vectors(sy, SPEEDS, lam)
        for i in (0, SPEEDS.size - 1):
            up = lam[i].imag >= 0
            T = P.at(U=SPEEDS[i]).T(lam[i, up])
            v = V[i][:, up].T
            res = np.linalg.norm(np.einsum("kij,kj->ki", T, v), axis=1) / np.linalg.norm(T, axis=(1, 2))
            np.testing.assert_allclose(res, r[i, up], rtol=1e-6, atol=1e-15)
            assert np.max(res) <= 1e-9, label
