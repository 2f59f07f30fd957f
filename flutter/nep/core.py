"""Solvers of nonlinear eigenvalue problems T(s) v = 0 inside a contour (docs/nep.md).

Independent of aerodynamics.  A *problem* derives from ``NEPProblem`` (``flutter.nep.problem``):

    n        : int, matrix size
    T(s)     : s complex (...) -> (..., n, n), vectorized, meromorphic inside the contours used
    dT(s)    : dT/ds, same shapes
    poles()  : (s_j, ranks): poles of T and the order of det T's pole at each (rank of the
               residue of a simple pole); ``NEPProblem``'s default is none

``solve(problem, contour, method="beyn", **options)`` dispatches to ``SOLVERS``; every method
returns an ``NEPResult`` (eigenvalues inside the contour, right/left vectors, residuals,
Newton convergence, the argument-principle count, and ``ok``).  See docs/nep.md.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import scipy.linalg

from .moments import beyn_candidates, probe_block
from .problem import NEPProblem, no_poles, poles_inside
from .contours import Circle, ContourError, Ellipse, WindingCount, winding_number
from .bordered import (NewtonBatch, NewtonResult, eigenvalue_derivative, left_vectors,
                         newton, newton_many, relative_residual)

__all__ = ["NEPProblem", "no_poles", "poles_inside", "MatrixFunctionProblem", "PolynomialProblem", "NEPResult", "SOLVERS", "solve",
           "beyn", "newton_solver", "linearize", "Circle", "Ellipse", "ContourError",
           "WindingCount", "winding_number", "newton", "newton_many", "NewtonResult",
           "NewtonBatch", "eigenvalue_derivative", "relative_residual", "left_vectors"]

DEFAULT_TOL = 1e-12
FILTER_TOL = 1e-6  # unconverged candidates above this residual are discarded as spurious


# ----------------------------------------------------------------------------- problems


@dataclass(frozen=True, eq=False)
class MatrixFunctionProblem(NEPProblem):
    """Adaptor for a user-supplied meromorphic matrix function.

    Parameters
    ----------
    n : int
        Matrix size.
    T, dT : callable
        s (...) complex -> (..., n, n) complex; T(s) and dT/ds, vectorized.
    pole_s : (J,) complex array_like, optional
        Poles of T (default none).
    pole_ranks : (J,) int array_like, optional
        Order of det T's pole at each (the rank of the residue of a simple pole of T).
    """

    n: int
    T: Callable
    dT: Callable
    pole_s: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    pole_ranks: np.ndarray = field(default_factory=lambda: np.zeros(0, int))

    def __post_init__(self):
        if isinstance(self.n, bool) or not isinstance(self.n, (int, np.integer)) or self.n < 1:
            raise ValueError(f"`n` must be a positive integer, got {self.n!r}")
        for name in ("T", "dT"):
            if not callable(getattr(self, name)):
                raise ValueError(f"`{name}` must be callable")
        s = np.atleast_1d(np.asarray(self.pole_s, complex)).ravel()
        r = np.atleast_1d(np.asarray(self.pole_ranks)).ravel()
        if r.shape != s.shape or (r.size and (not np.all(r == np.round(r)) or np.any(r < 0))):
            raise ValueError("`pole_ranks` must hold one integer >= 0 per pole of `pole_s`")
        s.setflags(write=False)
        r = r.astype(int)
        r.setflags(write=False)
        object.__setattr__(self, "pole_s", s)
        object.__setattr__(self, "pole_ranks", r)

    def poles(self):
        """The declared poles and ranks."""
        return self.pole_s, self.pole_ranks


@dataclass(frozen=True, eq=False)
class PolynomialProblem(NEPProblem):
    """T(s) = Σ_j A_j s^j (entire: no poles).

    Parameters
    ----------
    coeffs : (d+1, n, n) array_like
        A_0 … A_d, d >= 1.
    """

    coeffs: np.ndarray

    def __post_init__(self):
        c = np.array(self.coeffs, dtype=complex)
        if c.ndim != 3 or c.shape[1] != c.shape[2] or c.shape[0] < 2 or c.shape[1] < 1:
            raise ValueError(f"`coeffs` must have shape (d+1, n, n) with d >= 1, got {c.shape}")
        if not np.all(np.isfinite(c)):
            raise ValueError("`coeffs` must be finite")
        c.setflags(write=False)
        object.__setattr__(self, "coeffs", c)

    @property
    def n(self) -> int:
        return self.coeffs.shape[1]

    @property
    def degree(self) -> int:
        return self.coeffs.shape[0] - 1

    def T(self, s):
        """Σ_j A_j s^j by Horner; s (...) -> (..., n, n)."""
        return _horner(self.coeffs, s)

    def dT(self, s):
        """Σ_j j A_j s^{j-1}; s (...) -> (..., n, n)."""
        j = np.arange(1, self.degree + 1)[:, None, None]
        return _horner(j * self.coeffs[1:], s)

    def linearization(self):
        """Companion pencil (A, B), A x = λ B x with x = [v; λv; …; λ^{d-1} v]; (dn, dn) each."""
        d, n = self.degree, self.n
        A = np.zeros((d * n, d * n), dtype=complex)
        B = np.eye(d * n, dtype=complex)
        A[: (d - 1) * n, n:] = np.eye((d - 1) * n)
        A[(d - 1) * n:, :] = -np.concatenate(list(self.coeffs[:-1]), axis=1)
        B[(d - 1) * n:, (d - 1) * n:] = self.coeffs[-1]
        return A, B


def _horner(coeffs, s):
    s = np.asarray(s, dtype=complex)[..., None, None]
    out = np.broadcast_to(coeffs[-1], s.shape[:-2] + coeffs.shape[1:]).copy()
    for a in coeffs[-2::-1]:
        out = out * s + a
    return out


def _check_problem(problem):
    if not isinstance(problem, NEPProblem):
        raise ValueError(f"problem must derive from flutter.nep.NEPProblem (n, T(s), dT(s), poles()), "
                         f"got {type(problem).__name__}")


def _check_contour(contour):
    for name in ("nodes", "contains", "distance_ratio", "point", "center", "scale"):
        if not hasattr(contour, name):
            raise ValueError(f"contour must be a Circle or Ellipse (missing `{name}`)")


# ----------------------------------------------------------------------------- result


@dataclass(frozen=True, eq=False)
class NEPResult:
    """Eigenvalues of T(s) inside a contour, with how the computation went.

    Attributes
    ----------
    eigenvalues : (m,) complex
        Sorted by imaginary, then real part.
    right : (n, m) complex
        Unit-norm right eigenvectors, T(λ)v ≈ 0.
    left : (n, m) complex
        Unit-norm left eigenvectors, wᴴ T(λ) ≈ 0.
    residuals : (m,) float
        ||T(λ)v||_2 / ((||T(λ)||_F + |λ| ||T'(λ)||_F) ||v||_2) (``relative_residual``).
    converged : (m,) bool
        Newton reached ``tol``.
    newton_iterations : (m,) int
    count : int or None
        Zeros of det T inside by the argument principle: the winding number of det T along the
        contour plus the ranks of the problem's poles inside (None when not requested).
    count_resolved : bool
        The winding count refined to the phase-step limit within its budget.
    n_inside : int
        Number of converged eigenvalues returned (all inside the contour).
    rank_sv : (r,) float
        Singular values of B0 used in the rank test (empty for non-contour methods).
    n_moments : int
        Number K of block-Hankel moment levels used (0 for non-contour methods).
    max_distance_ratio : float
        Largest trapezoidal ratio ρ (contour.distance_ratio) over the refined eigenvalues,
        inside or just outside; close to 1 means an eigenvalue hugs the contour.
    tol : float
    method : str
    message : str
    contour : Circle or Ellipse
    """

    eigenvalues: np.ndarray
    right: np.ndarray
    left: np.ndarray
    residuals: np.ndarray
    converged: np.ndarray
    newton_iterations: np.ndarray
    count: int | None
    count_resolved: bool
    n_inside: int
    rank_sv: np.ndarray
    n_moments: int
    max_distance_ratio: float
    tol: float
    method: str
    message: str
    contour: object = field(repr=False)

    def __post_init__(self):
        for name in ("eigenvalues", "right", "left", "residuals", "converged", "newton_iterations",
                     "rank_sv"):
            a = np.array(getattr(self, name))
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    @property
    def ok(self) -> bool:
        """All converged, residuals <= tol, and (when counted) n_inside == count, resolved."""
        good = bool(np.all(self.converged)) and bool(np.all(self.residuals <= self.tol))
        if self.count is None:
            return good
        return good and self.count_resolved and self.n_inside == self.count

    def plot(self, ax=None):
        """Eigenvalues and contour in the complex plane; returns (fig, ax)."""
        from .plots import plot_nep_result

        return plot_nep_result(self, ax=ax)


# ----------------------------------------------------------------------------- assembly


def _select(contour, nb: NewtonBatch, merge_tol: float):
    """Indices kept: inside, finite, converged or low residual; duplicates merged."""
    lam = nb.eigenvalues
    fin = np.isfinite(lam)
    inside = fin & contour.contains(np.where(fin, lam, contour.center))
    keep = inside & (nb.converged | (nb.residuals <= FILTER_TOL))
    order = np.flatnonzero(keep)[np.argsort(nb.residuals[keep], kind="stable")]
    accepted: list[int] = []
    for i in order:
        if not any(_same_pair(nb, i, j, merge_tol * contour.scale) for j in accepted):
            accepted.append(i)
    idx = np.array(accepted, dtype=int)
    return idx[np.lexsort((lam[idx].real, lam[idx].imag))] if idx.size else idx


def _same_pair(nb, i, j, dist) -> bool:
    close = abs(nb.eigenvalues[i] - nb.eigenvalues[j]) <= dist
    return close and abs(np.vdot(nb.right[:, i], nb.right[:, j])) > 0.99


def _max_ratio(contour, nb: NewtonBatch) -> float:
    lam = nb.eigenvalues[nb.converged & np.isfinite(nb.eigenvalues)]
    return float(np.max(contour.distance_ratio(lam))) if lam.size else 0.0


def _assemble(problem, contour, nb: NewtonBatch, *, tol, merge_tol, count: WindingCount | None,
              rank_sv, n_moments, method, notes) -> NEPResult:
    idx = _select(contour, nb, merge_tol)
    conv = nb.converged[idx]
    n_inside = int(np.count_nonzero(conv))
    notes = list(notes)
    if not np.all(conv):
        notes.append(f"{np.count_nonzero(~conv)} eigenvalue(s) did not converge to tol={tol:g}")
    if count is not None:
        if not count.resolved:
            notes.append("winding count not resolved within the node budget")
        if count.zeros != n_inside:
            notes.append(f"winding count {count.zeros} != {n_inside} eigenvalues found; "
                         "move or enlarge the contour or raise n_nodes")
    return NEPResult(
        eigenvalues=nb.eigenvalues[idx], right=nb.right[:, idx], left=nb.left[:, idx],
        residuals=nb.residuals[idx], converged=conv, newton_iterations=nb.iterations[idx],
        count=None if count is None else count.zeros,
        count_resolved=True if count is None else count.resolved,
        n_inside=n_inside, rank_sv=np.asarray(rank_sv, float), n_moments=int(n_moments),
        max_distance_ratio=_max_ratio(contour, nb), tol=float(tol), method=method,
        message="; ".join(notes) if notes else "ok", contour=contour)


def _count(problem, contour, do_count, n_nodes, values=None):
    if not do_count:
        return None
    return winding_number(problem, contour, n_nodes, values=values)


# ----------------------------------------------------------------------------- methods


def beyn(problem, contour, *, n_nodes: int = 64, probe_width: int | None = None, rng=0,
         rank_tol: float = 1e-8, null_tol: float = 1e-12, max_moments: int | None = None,
         tol: float = DEFAULT_TOL, maxit: int = 20, merge_tol: float = 1e-8,
         count: bool = True) -> NEPResult:
    """Beyn's contour-integral method with higher moments, refined by bordered Newton.

    Parameters
    ----------
    problem : n, T, dT
    contour : Circle or Ellipse
    n_nodes : int
        Trapezoidal nodes N (also the initial nodes of the winding count).
    probe_width : int, optional
        l <= n columns of the random probe block; default min(n, 16).
    rng : int or numpy.random.Generator
        Seed/generator of the probe block (default 0: reproducible).
    rank_tol : float
        Relative singular-value threshold σ_i > rank_tol σ_1 (1e-8: docs/flutter.md §1).
    null_tol : float
        Absolute floor relative to the integrand size (no eigenvalue inside).
    max_moments : int, optional
        Largest K of the block Hankel matrices; default max(1, N // 8).
    tol, maxit : Newton residual tolerance and step limit.
    merge_tol : float
        Candidates converging within merge_tol·contour.scale with parallel vectors are one.
    count : bool
        Compute the winding-number count (reuses the N evaluations of T).

    Returns
    -------
    NEPResult
    """
    n = problem.n
    l = _probe_width(n, probe_width)
    K_max = max(1, n_nodes // 8) if max_moments is None else int(max_moments)
    if K_max < 1:
        raise ValueError(f"`max_moments` must be >= 1, got {max_moments!r}")
    z, w = contour.nodes(n_nodes)
    Tz = problem.T(z)
    wc = _count(problem, contour, count, n_nodes, Tz)
    expected = wc.zeros if wc is not None and wc.resolved else None
    cand = beyn_candidates(Tz, z, w, contour.center, contour.scale, probe_block(n, l, rng),
                           rank_tol=rank_tol, null_tol=null_tol, max_moments=K_max,
                           expected=expected)
    near = np.abs(cand.eigenvalues - contour.center) <= 2.0 * contour.scale
    nb = newton_many(problem, cand.eigenvalues[near], cand.vectors[:, near], tol=tol, maxit=maxit)
    notes = _beyn_notes(cand, l, expected)
    rho = _max_ratio(contour, nb)
    if rho**n_nodes > 0.1:
        notes.append(f"an eigenvalue lies close to the contour (ρ^N = {rho**n_nodes:.2g}); "
                     "consider moving it")
    return _assemble(problem, contour, nb, tol=tol, merge_tol=merge_tol,
                     count=wc, rank_sv=cand.rank_sv,
                     n_moments=cand.n_moments, method="beyn", notes=notes)


def _beyn_notes(cand, l, expected):
    notes = []
    if cand.saturated:
        notes.append(f"rank saturated at K={cand.n_moments}, l={l}: raise max_moments")
    rank = cand.eigenvalues.size
    if expected is not None and rank < expected:
        notes.append(f"rank {rank} < count {expected} at K={cand.n_moments}: raise max_moments")
    return notes


def _probe_width(n, probe_width):
    if probe_width is None:
        return min(n, 16)
    if isinstance(probe_width, bool) or int(probe_width) != probe_width or not 1 <= probe_width <= n:
        raise ValueError(f"`probe_width` must be an integer in [1, n={n}], got {probe_width!r}")
    return int(probe_width)


def default_starts(contour, n_rings: int = 2, n_angles: int = 8) -> np.ndarray:
    """Starting values spread inside a contour: its center and rings at j/(n_rings+1)."""
    theta = 2.0 * np.pi * np.arange(n_angles) / n_angles
    rings = [contour.center + (j / (n_rings + 1)) * (contour.point(theta) - contour.center)
             for j in range(1, n_rings + 1)]
    return np.concatenate([[contour.center], *rings])


def newton_solver(problem, contour, *, s0=None, v0=None, tol: float = DEFAULT_TOL, maxit: int = 20,
                  merge_tol: float = 1e-8, count: bool = True, n_nodes: int = 64) -> NEPResult:
    """Bordered Newton from given starting values (continuation), results kept inside.

    Parameters
    ----------
    s0 : (m,) complex, optional
        Starting eigenvalues; default ``default_starts(contour)`` (multi-start: may miss some,
        which the count reveals).
    v0 : (n, m) complex, optional
        Starting eigenvectors.
    n_nodes : int
        Initial nodes of the winding count.
    Other parameters as in ``beyn``.
    """
    s = default_starts(contour) if s0 is None else np.atleast_1d(np.asarray(s0, complex)).ravel()
    nb = newton_many(problem, s, v0, tol=tol, maxit=maxit)
    return _assemble(problem, contour, nb, tol=tol, merge_tol=merge_tol,
                     count=_count(problem, contour, count, n_nodes), rank_sv=np.zeros(0),
                     n_moments=0, method="newton", notes=[])


def linearize(problem, contour, *, tol: float = DEFAULT_TOL, maxit: int = 20,
              merge_tol: float = 1e-8, count: bool = True, n_nodes: int = 64) -> NEPResult:
    """Companion linearization + scipy.linalg.eig (PolynomialProblem only), Newton-polished.

    Raises
    ------
    ValueError
        The problem has no ``linearization()`` (not polynomial).
    """
    if not hasattr(problem, "linearization"):
        raise ValueError("method 'linearize' needs a PolynomialProblem (a `linearization()` method)")
    A, B = problem.linearization()
    lam, X = scipy.linalg.eig(A, B)
    fin = np.isfinite(lam)
    lam, X = lam[fin], X[:, fin]
    near = contour.contains(lam) | (contour.distance_ratio(lam) > 0.5)
    v = _companion_block(X[:, near], problem.n)
    nb = newton_many(problem, lam[near], v, tol=tol, maxit=maxit)
    return _assemble(problem, contour, nb, tol=tol, merge_tol=merge_tol,
                     count=_count(problem, contour, count, n_nodes), rank_sv=np.zeros(0),
                     n_moments=0, method="linearize", notes=[])


def _companion_block(X, n):
    """Largest n-block of each companion eigenvector x = [v; λv; …]; (dn, k) -> (n, k)."""
    blocks = X.reshape(-1, n, X.shape[1])
    j = np.argmax(np.linalg.norm(blocks, axis=1), axis=0)
    return blocks[j, :, np.arange(X.shape[1])].T


SOLVERS: dict[str, Callable[..., NEPResult]] = {
    "beyn": beyn,
    "newton": newton_solver,
    "linearize": linearize,
}


def solve(problem, contour, method: str = "beyn", **options) -> NEPResult:
    """Eigenvalues of ``problem`` inside ``contour`` by a registered method.

    Parameters
    ----------
    problem : NEPProblem
    contour : Circle or Ellipse
    method : str
        A key of ``SOLVERS``.
    **options
        Passed to the method (see ``beyn``, ``newton_solver``, ``linearize``).

    Returns
    -------
    NEPResult

    Raises
    ------
    ValueError
        Unknown method (the message lists the valid names), bad problem/contour/options.
    ContourError
        The contour passes through an eigenvalue.
    """
    if method not in SOLVERS:
        raise ValueError(f"`method` must be one of {sorted(SOLVERS)}, got {method!r}")
    _check_problem(problem)
    _check_contour(contour)
    return SOLVERS[method](problem, contour, **options)
