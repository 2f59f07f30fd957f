"""Tests of the generic nonlinear-eigenvalue solvers (flutter.nep, docs/flutter.md §1).

Tier (b) invariants: eigenvalues against companion linearization + scipy.linalg.eig,
residuals, argument-principle counts, left vectors, analytic vs finite-difference
sensitivities, quadratic Newton convergence.  Tier (d): error paths.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.linalg

from flutter.nep import (SOLVERS, Circle, ContourError, Ellipse, MatrixFunctionProblem,
                         NEPResult, PolynomialProblem, eigenvalue_derivative, newton,
                         newton_many, relative_residual, solve, winding_number)


# ----------------------------------------------------------------------------- helpers


def spd(n, rng, shift=None):
    a = rng.standard_normal((n, n))
    return a @ a.T + (n if shift is None else shift) * np.eye(n)


def quadratic(n, seed, damping=0.05):
    """M s² + C s + K with random SPD M, K and small SPD damping C."""
    rng = np.random.default_rng(seed)
    M, K, C = spd(n, rng), 10.0 * spd(n, rng), damping * spd(n, rng)
    return PolynomialProblem([K, C, M])


def reference_eigenvalues(problem):
    """Companion linearization + scipy.linalg.eig (independent of flutter.nep solvers)."""
    d, n = problem.degree, problem.n
    A = np.zeros((d * n, d * n), complex)
    A[: (d - 1) * n, n:] = np.eye((d - 1) * n)
    A[(d - 1) * n:] = -np.hstack(problem.coeffs[:-1])
    B = np.eye(d * n, dtype=complex)
    B[(d - 1) * n:, (d - 1) * n:] = problem.coeffs[-1]
    lam = scipy.linalg.eig(A, B, right=False)
    return lam[np.isfinite(lam)]


def assert_same_set(found, expected, rtol):
    """Same multiset of complex numbers within rtol·max(1, |λ|) (greedy one-to-one match)."""
    found, expected = list(np.asarray(found)), list(np.asarray(expected))
    assert len(found) == len(expected), (found, expected)
    for x in expected:
        d = np.abs(np.array(found) - x)
        j = int(np.argmin(d))
        assert d[j] <= rtol * max(1.0, abs(x)), (x, found)
        found.pop(j)


def same_set(found, expected, rtol=1e-9):
    try:
        assert_same_set(found, expected, rtol)
    except AssertionError:
        return False
    return True


def independent_residual(problem, lam, v):
    T = problem.T(np.asarray(lam))
    return np.array([np.linalg.norm(T[i] @ v[:, i]) / (np.linalg.norm(T[i]) * np.linalg.norm(v[:, i]))
                     for i in range(len(lam))])


def log_problem(n=3, seed=5, c=0.05):
    """T(s) = M s² + K + c·s·log(s)·B: analytic off the branch cut s <= 0 (principal log)."""
    rng = np.random.default_rng(seed)
    M, K, B = spd(n, rng), 4.0 * spd(n, rng), c * spd(n, rng)

    def T(s):
        s = np.asarray(s, complex)[..., None, None]
        return M * s**2 + K + s * np.log(s) * B

    def dT(s):
        s = np.asarray(s, complex)[..., None, None]
        return 2.0 * M * s + (np.log(s) + 1.0) * B

    return MatrixFunctionProblem(n, T, dT), M, K


# ----------------------------------------------------------------------------- contours


def test_trapezoid_rule_residue_and_geometric_error():
    # (1/2πi)∮ dz/(z-a) = 1 inside, 0 outside; the error decays like distance_ratio^N.
    for contour in (Circle(1 + 2j, 1.5), Ellipse(1 + 2j, 2.0, 0.8)):
        for a in (1.9 + 2.1j, 1 + 2j + 2.5):
            exact = 1.0 if contour.contains(a) else 0.0
            rho = float(contour.distance_ratio(a))
            errs = []
            for N in (16, 32):
                z, w = contour.nodes(N)
                errs.append(abs(np.sum(w / (z - a)) - exact))
            assert errs[1] < 1e-3
            assert errs[1] / errs[0] == pytest.approx(rho**16, rel=0.2)


def test_contour_membership_and_nodes_on_contour():
    e = Ellipse(1j, 2.0, 0.5)
    z, _ = e.nodes(64)
    assert np.allclose(((z - 1j).real / 2.0) ** 2 + ((z - 1j).imag / 0.5) ** 2, 1.0)
    assert e.contains(1j + 1.9) and not e.contains(1j + 0.6j)
    assert np.allclose(e.distance_ratio(z), 1.0)
    assert Circle(0, 1).contains(np.array([0.5, 1.5])).tolist() == [True, False]


# ----------------------------------------------------------------------------- accuracy


@pytest.mark.parametrize("n,seed", [(3, 0), (4, 1), (5, 2), (6, 3)])
def test_quadratic_matches_companion_linearization(n, seed):
    problem = quadratic(n, seed)
    ref = reference_eigenvalues(problem)
    contour = Circle(0.0 + 0.5 * np.median(np.abs(ref.imag)) * 1j + 0.0, 0.6 * np.max(np.abs(ref)))
    inside = ref[contour.contains(ref)]
    assert inside.size > n // 2  # a non-trivial set

    r = solve(problem, contour)

    assert r.ok, r.message
    assert_same_set(r.eigenvalues, inside, 1e-10)
    assert r.count == inside.size == r.n_inside
    assert winding_number(problem, contour).count == inside.size
    assert np.all(r.residuals <= 1e-10)
    assert np.all(independent_residual(problem, r.eigenvalues, r.right) <= 1e-10)


def test_more_eigenvalues_than_matrix_size_uses_higher_moments():
    # n = 2, all 4 eigenvalues inside: A_0 = 0 (polynomial fully enclosed) and m > l,
    # so K >= 2 levels of moments are needed.
    problem = quadratic(2, 3, damping=0.1)
    ref = reference_eigenvalues(problem)
    contour = Circle(0.0, 1.5 * np.max(np.abs(ref)))
    assert np.all(contour.contains(ref)) and ref.size == 4

    r = solve(problem, contour)
    assert r.ok, r.message
    assert r.n_moments >= 2
    assert_same_set(r.eigenvalues, ref, 1e-10)

    # Negative control: one moment level cannot see 4 eigenvalues with a 2-column probe.
    r1 = solve(problem, contour, max_moments=1)
    assert not r1.ok
    assert r1.n_inside < 4 and "max_moments" in r1.message


def test_branch_cut_problem_in_upper_half_plane():
    problem, M, K = log_problem()
    omega = np.sqrt(scipy.linalg.eigh(K, M, eigvals_only=True))
    contour = Ellipse(1j * omega.mean(), 1.0, 0.6 * np.ptp(omega) + 0.5)
    z, _ = contour.nodes(64)
    assert np.min(z.imag) > 0.5  # clear of the cut s <= 0

    r = solve(problem, contour)

    assert r.ok, r.message
    assert r.count == r.n_inside == 3
    assert np.all(independent_residual(problem, r.eigenvalues, r.right) <= 1e-12)
    # Newton from independent starts (undamped frequencies) converges to the same set.
    starts = [newton(problem, 1j * w) for w in omega]
    assert all(s.converged for s in starts)
    assert_same_set([s.eigenvalue for s in starts], r.eigenvalues, 1e-11)
    # damping from the s·log(s) term: all roots in the left half plane here
    assert np.all(r.eigenvalues.real < 0)


def test_no_eigenvalue_inside_gives_empty_result():
    problem = quadratic(4, 1)
    r = solve(problem, Circle(30 + 30j, 1.0))
    assert r.ok and r.count == 0 and r.eigenvalues.shape == (0,) and r.right.shape == (4, 0)


# ----------------------------------------------------------------------------- contract


@pytest.mark.parametrize("method", sorted(SOLVERS))
def test_solver_contract(method):
    problem = quadratic(3, 7)
    ref = reference_eigenvalues(problem)
    contour = Circle(1j * np.median(np.abs(ref.imag)), 0.5 * np.ptp(np.abs(ref.imag)) + 0.3)
    inside = ref[contour.contains(ref)]

    r = solve(problem, contour, method)

    assert isinstance(r, NEPResult) and r.method == method
    m = r.eigenvalues.size
    assert r.right.shape == r.left.shape == (3, m)
    assert r.residuals.shape == r.converged.shape == r.newton_iterations.shape == (m,)
    assert np.allclose(np.linalg.norm(r.right, axis=0), 1.0)
    assert np.allclose(np.linalg.norm(r.left, axis=0), 1.0)
    assert np.all(contour.contains(r.eigenvalues))
    assert np.allclose(r.residuals, independent_residual(problem, r.eigenvalues, r.right), atol=1e-15)
    T = problem.T(r.eigenvalues)
    assert np.all(np.linalg.norm(np.einsum("ki,kij->kj", r.left.T.conj(), T), axis=1)
                  <= 1e-10 * np.linalg.norm(T, axis=(1, 2)))
    assert r.count == inside.size  # the winding count does not depend on the method
    for lam in r.eigenvalues[r.converged]:  # nothing spurious
        assert np.min(np.abs(ref - lam)) < 1e-9 * abs(lam)
    assert r.ok == same_set(r.eigenvalues, inside)  # ok <=> the complete set
    if method in ("beyn", "linearize"):  # complete methods
        assert r.ok, r.message
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.count = 0
    with pytest.raises(ValueError):
        r.eigenvalues[0] = 0.0  # read-only arrays


def test_newton_solver_from_given_starts():
    problem = quadratic(4, 2)
    ref = reference_eigenvalues(problem)
    contour = Circle(1j * np.median(np.abs(ref.imag)), 1.5)
    inside = ref[contour.contains(ref)]
    r = solve(problem, contour, "newton", s0=inside * (1 + 0.01j))
    assert r.ok, r.message
    assert_same_set(r.eigenvalues, inside, 1e-10)


# ----------------------------------------------------------------------------- near the contour


def test_eigenvalue_near_contour_is_found_or_reported():
    problem = quadratic(4, 1)
    ref = reference_eigenvalues(problem)
    upper = np.sort_complex(ref[ref.imag > 0])
    lam0, c0 = upper[1], upper[1] + 0.3 - 0.4j
    radius0 = abs(lam0 - c0)
    for N in (12, 32, 64):
        for d in (1e-2, 1e-5, 1e-9):
            for sign in (1.0, -1.0):
                contour = Circle(c0, radius0 + sign * d)
                inside = ref[contour.contains(ref)]
                try:
                    r = solve(problem, contour, n_nodes=N)
                except ContourError:
                    continue
                if r.ok:  # never a silent wrong set
                    assert_same_set(r.eigenvalues, inside, 1e-9)
                else:
                    assert r.n_inside != r.count or not np.all(r.converged)
                # the proximity is reported, whether the eigenvalue fell inside or outside
                assert r.max_distance_ratio >= 1.0 - 2.0 * d / radius0
                assert "close to the contour" in r.message
    # Through the eigenvalue: a ContourError, and a moved contour resolves it.
    with pytest.raises(ContourError, match="move the contour"):
        solve(problem, Circle(c0, radius0))
    moved = Circle(c0, radius0 + 0.1)
    r = solve(problem, moved)
    assert r.ok, r.message
    assert np.min(np.abs(r.eigenvalues - lam0)) <= 1e-10 * abs(lam0)
    assert_same_set(r.eigenvalues, ref[moved.contains(ref)], 1e-10)


def test_too_few_moments_is_reported_not_wrong():
    # n = 2 and 3 eigenvalues inside, but 12 nodes allow only K = 1 (l <= 2): the rank test
    # cannot see all three; the winding count exposes it instead of a silent short list.
    problem = quadratic(2, 8)
    ref = reference_eigenvalues(problem)
    w1, w2 = np.sort(np.abs(ref.imag))[::2]
    c = 0.5 * (w2 - w1)
    contour = Circle(1j * c, 0.5 * (max(w1 + c, w2 - c) + w2 + c))
    inside = ref[contour.contains(ref)]
    assert inside.size == 3

    r = solve(problem, contour, n_nodes=12)
    assert not r.ok
    assert r.count == 3 and r.n_inside < 3 and "max_moments" in r.message
    assert all(np.min(np.abs(ref - x)) < 1e-9 for x in r.eigenvalues)  # what it gives is right
    fixed = solve(problem, contour, n_nodes=12, max_moments=2)
    assert fixed.ok, fixed.message
    assert_same_set(fixed.eigenvalues, inside, 1e-10)


# ----------------------------------------------------------------------------- winding number


def test_winding_number_counts_with_multiplicity_and_refines():
    # det T = (s - 1)^2 (s - 0.5i)(s + 3): inside |s| < 2 -> 3 with multiplicity.
    def T(s):
        s = np.asarray(s, complex)
        out = np.zeros(s.shape + (3, 3), complex)
        out[..., 0, 0], out[..., 1, 1], out[..., 2, 2] = (s - 1) ** 2, s - 0.5j, s + 3
        return out

    problem = MatrixFunctionProblem(3, T, T)
    assert winding_number(problem, Circle(0, 2)).count == 3
    # a zero 1e-6 outside the contour: refinement resolves the fast phase swing
    wc = winding_number(problem, Circle(-3 + 1e-6 + 1.0, 1.0), n_nodes=16)
    assert wc.resolved and wc.count == 0 and wc.n_evaluations > 16
    wc = winding_number(problem, Circle(-3 - 1e-6 + 1.0, 1.0), n_nodes=16)
    assert wc.count == 1
    assert not winding_number(problem, Circle(-3 + 1e-6 + 1.0, 1.0), n_nodes=16,
                              max_nodes=40).resolved
    with pytest.raises(ContourError):
        winding_number(problem, Circle(1.0 - 0.5, 0.5))


# ----------------------------------------------------------------------------- Newton


def test_newton_converges_quadratically_with_left_vector():
    problem = quadratic(5, 11)
    ref = reference_eigenvalues(problem)
    lam_ref = ref[np.argmax(ref.imag)]
    res = newton(problem, lam_ref * (1 + 2e-2), tol=1e-14)
    lam, v, w, residual, iterations, converged = res
    assert converged and residual <= 1e-14
    assert abs(lam - lam_ref) <= 1e-12 * abs(lam_ref)
    h = res.history[res.history > 1e-15]
    # order p ≈ log(r_{k+1}/r_k) / log(r_k/r_{k-1}) -> 2 for quadratic convergence
    orders = np.log(h[2:] / h[1:-1]) / np.log(h[1:-1] / h[:-2])
    assert h.size >= 4 and np.max(orders) > 1.8
    T = problem.T(lam)
    assert np.linalg.norm(w.conj() @ T) <= 1e-10 * np.linalg.norm(T)
    assert np.linalg.norm(T @ v) <= 1e-12 * np.linalg.norm(T)


def test_newton_many_flags_nonconvergence():
    problem = quadratic(3, 0)
    b = newton_many(problem, [1e6 + 1e6j, 1.0j], maxit=3)
    assert b.eigenvalues.shape == (2,) and b.right.shape == (3, 2)
    assert not b.converged[0] and b.iterations[0] == 3


def test_eigenvalue_derivative_matches_finite_difference():
    rng = np.random.default_rng(21)
    n = 4
    M, K, C = spd(n, rng), 10 * spd(n, rng), 0.1 * spd(n, rng)
    D, E = 0.3 * rng.standard_normal((2, n, n))

    def problem_at(U):
        return PolynomialProblem([K + U**2 * E, C + U * D, M])

    U = 0.7
    ref = reference_eigenvalues(problem_at(U))
    s0 = ref[np.argmax(ref.imag)]
    lam, v, w, *_ = newton(problem_at(U), s0)
    dTdU = D * lam + 2.0 * U * E
    dlam = eigenvalue_derivative(w, v, dTdU, problem_at(U).dT(lam))

    h = 1e-4
    lp = newton(problem_at(U + h), lam, v).eigenvalue
    lm = newton(problem_at(U - h), lam, v).eigenvalue
    fd = (lp - lm) / (2 * h)
    assert abs(dlam - fd) <= 1e-6 * abs(fd)


def test_relative_residual_definition():
    """||T v|| / ((||T|| + |lam| ||T'||) ||v||)."""
    T = np.array([[[2.0, 0.0], [0.0, 0.0]]], complex)
    dT = np.array([[[1.0, 0.0], [0.0, 0.0]]], complex)
    assert relative_residual(T, dT, np.array([0.0]), np.array([[0.0, 1.0]]))[0] == 0.0
    assert relative_residual(T, dT, np.array([0.0]), np.array([[1.0, 0.0]]))[0] == pytest.approx(1.0)
    assert relative_residual(T, dT, np.array([2.0j]), np.array([[1.0, 0.0]]))[0] == pytest.approx(0.5)


# ----------------------------------------------------------------------------- errors


def test_unknown_method_lists_valid_names():
    with pytest.raises(ValueError, match=r"beyn.*linearize.*newton.*got 'qz'"):
        solve(quadratic(3, 0), Circle(0, 1), method="qz")


@pytest.mark.parametrize("make,match", [
    (lambda: Circle(0, 0.0), r"`radius` must be a finite number > 0, got 0.0"),
    (lambda: Circle(0, -1), r"`radius` must be"),
    (lambda: Circle(np.nan, 1), r"`center` must be a finite complex number"),
    (lambda: Ellipse(0, 1.0, -2.0), r"`b` must be a finite number > 0"),
    (lambda: Ellipse(0, np.inf, 1.0), r"`a` must be"),
    (lambda: Circle(0, 1).nodes(4), r"`n_nodes` must be an integer >= 8"),
    (lambda: PolynomialProblem(np.zeros((2, 2, 3))), r"`coeffs` must have shape"),
    (lambda: MatrixFunctionProblem(0, np.sin, np.cos), r"`n` must be a positive integer"),
    (lambda: solve(quadratic(3, 0), Circle(0, 1), probe_width=4), r"`probe_width` must be"),
    (lambda: solve(log_problem()[0], Circle(2j, 1), "linearize"), r"needs a PolynomialProblem"),
    (lambda: solve(quadratic(3, 0), "circle"), r"contour must be"),
])
def test_bad_arguments_are_rejected(make, match):
    with pytest.raises(ValueError, match=match):
        make()


# ----------------------------------------------------------------------------- performance, plot


def test_sweep_six_modes_repeats_its_answer():
    """Repeated solves of a 6 x 6 quadratic (N = 64 nodes, with counts) all succeed with the
    eigenvalues of the companion linearization inside. Their time (about 0.3 s for 200) is
    measured by benchmarks/flutter_sweep.py, not asserted here: a wall time depends on the load."""
    problem = quadratic(6, 3)
    contour = Circle(2j, 2.5)
    lam = reference_eigenvalues(problem)
    inside = lam[contour.contains(lam)]
    results = [solve(problem, contour) for _ in range(5)]
    assert all(r.ok for r in results)
    assert all(same_set(r.eigenvalues, inside) for r in results) and inside.size > 0


def test_plot_returns_figure():
    r = solve(quadratic(3, 0), Circle(2j, 2.0))
    fig, ax = r.plot()
    assert len(ax.lines) >= 2
    import matplotlib.pyplot as plt

    plt.close(fig)
