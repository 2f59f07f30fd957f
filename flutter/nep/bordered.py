"""Bordered Newton refinement of eigenpairs of T(λ)v = 0, left vectors, sensitivities.

For an eigenpair (λ, v) with normalization uᴴv = 1, Newton's method on
F(v, λ) = [T(λ)v; uᴴv - 1] solves, at every step,

    [ T(λ)   T'(λ)v ] [Δv]     [ T(λ)v   ]
    [ uᴴ       0    ] [Δλ] = - [ uᴴv - 1 ],

which converges quadratically to a simple eigenvalue (the bordered matrix is then
nonsingular).  All functions here are vectorized over a batch of m pairs: one stacked
``np.linalg.solve`` of shape (m, n+1, n+1) per iteration.

Residual norm used everywhere (scale-free, in T and in s):

    res(λ, v) = ||T(λ) v||_2 / ((||T(λ)||_F + |λ| ||T'(λ)||_F) ||v||_2).

The term |λ| ||T'(λ)|| is the size of T's coefficients near λ (for T = Σ A_j s^j it is
Σ j |λ|^j ||A_j|| to within the norms' factors); ||T(λ)|| alone degenerates for n = 1, where
T(λ) is the scalar t(λ) and |t v|/(|t| |v|) = 1 at every λ. For n = 1 the residual is
|t|/(|t| + |λ t'|) ≈ |λ - λ*|/|λ|, the relative distance to the root λ*. (A 1 x 1 problem
with a root at λ = 0 exactly has no such scale: shift s.)
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["NewtonResult", "NewtonBatch", "newton", "newton_many", "relative_residual",
           "left_vectors", "eigenvalue_derivative"]


def relative_residual(Tlam, dTlam, lam, v):
    """Relative residual ||T v||_2 / ((||T||_F + |λ| ||T'||_F) ||v||_2) (module docstring).

    Parameters
    ----------
    Tlam, dTlam : (..., n, n) complex ndarray
        T(λ) and T'(λ) for each pair.
    lam : (...,) complex array_like
    v : (..., n) complex ndarray

    Returns
    -------
    (...,) float ndarray
    """
    r = np.linalg.norm(np.einsum("...ij,...j->...i", Tlam, v), axis=-1)
    size = np.linalg.norm(Tlam, axis=(-2, -1)) + np.abs(lam) * np.linalg.norm(dTlam, axis=(-2, -1))
    scale = size * np.linalg.norm(v, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(scale > 0, r / np.where(scale > 0, scale, 1.0), np.where(r > 0, np.inf, 0.0))


def _phase_normalize(v):
    """Unit 2-norm, largest-modulus component real and positive; v (m, n) -> (m, n)."""
    v = v / np.linalg.norm(v, axis=-1, keepdims=True)
    k = np.argmax(np.abs(v), axis=-1)
    p = np.take_along_axis(v, k[:, None], axis=-1)
    return v * (np.abs(p) / p)


def left_vectors(Tlam):
    """Left null vectors w with wᴴ T(λ) ≈ 0, from the SVD (smallest singular value).

    The SVD is used instead of inverse iteration with T(λ)ᴴ because T(λ) is singular to
    working precision; it gives ||T(λ)ᴴ w|| = σ_min(T(λ)) exactly up to rounding.

    Parameters
    ----------
    Tlam : (m, n, n) complex ndarray

    Returns
    -------
    (m, n) complex ndarray, unit norm, largest component real positive.
    """
    if Tlam.shape[0] == 0:
        return np.zeros(Tlam.shape[:2], dtype=complex)
    u, _, _ = np.linalg.svd(Tlam)
    return _phase_normalize(u[:, :, -1])


def _right_null(Tlam):
    """Right singular vector of the smallest singular value; (m, n, n) -> (m, n)."""
    _, _, vh = np.linalg.svd(Tlam)
    return vh[:, -1, :].conj()


def _solve_stack(J, rhs):
    """Batched solve with a per-item least-squares fallback for singular systems."""
    try:
        return np.linalg.solve(J, rhs[..., None])[..., 0]
    except np.linalg.LinAlgError:
        return np.stack([np.linalg.lstsq(a, b, rcond=None)[0] for a, b in zip(J, rhs)])


def _bordered_step(Tm, dTm, lam, v, u):
    """One bordered Newton step for a batch; returns the new (λ, v)."""
    m, n = v.shape
    J = np.zeros((m, n + 1, n + 1), dtype=complex)
    J[:, :n, :n] = Tm
    J[:, :n, n] = np.einsum("mij,mj->mi", dTm, v)
    J[:, n, :n] = u.conj()
    rhs = np.concatenate([-np.einsum("mij,mj->mi", Tm, v),
                          (1.0 - np.sum(u.conj() * v, axis=-1))[:, None]], axis=1)
    d = _solve_stack(J, rhs)
    return lam + d[:, n], v + d[:, :n]


@dataclass(frozen=True, eq=False)
class NewtonBatch:
    """Result of ``newton_many`` for m starting values.

    Attributes
    ----------
    eigenvalues : (m,) complex
    right : (n, m) complex, unit-norm columns
    left : (n, m) complex, unit-norm columns, wᴴ T(λ) ≈ 0
    residuals : (m,) float, relative residual (module docstring)
    iterations : (m,) int, Newton steps taken (including one polishing step after tol)
    converged : (m,) bool, residual <= tol reached
    history : (maxit + 2, m) float, residual at each iterate (nan after stopping)
    """

    eigenvalues: np.ndarray
    right: np.ndarray
    left: np.ndarray
    residuals: np.ndarray
    iterations: np.ndarray
    converged: np.ndarray
    history: np.ndarray


@dataclass(frozen=True, eq=False)
class NewtonResult:
    """One refined eigenpair; unpacks as ``lam, v, w, residual, iterations, converged``.

    ``history`` holds the residual of every iterate (starting value first).
    """

    eigenvalue: complex
    right: np.ndarray
    left: np.ndarray
    residual: float
    iterations: int
    converged: bool
    history: np.ndarray

    def _astuple(self):
        return (self.eigenvalue, self.right, self.left, self.residual, self.iterations,
                self.converged)

    def __iter__(self):
        return iter(self._astuple())

    def __len__(self):
        return 6

    def __getitem__(self, i):
        return self._astuple()[i]


def _initial_vectors(problem, lam, v0):
    m, n = lam.size, problem.n
    if v0 is None:
        return _phase_normalize(_right_null(problem.T(lam))) if m else np.zeros((0, n), complex)
    v = np.asarray(v0, dtype=complex).reshape(n, -1).T
    if v.shape[0] != m:
        raise ValueError(f"`v0` must have shape (n, m) = ({n}, {m}), got {np.shape(v0)}")
    if np.any(np.linalg.norm(v, axis=1) == 0) or not np.all(np.isfinite(v)):
        raise ValueError("`v0` columns must be finite and nonzero")
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def newton_many(problem, s0, v0=None, *, tol: float = 1e-12, maxit: int = 20) -> NewtonBatch:
    """Bordered Newton from m starting values at once (vectorized over the batch).

    Parameters
    ----------
    problem : object with ``n``, ``T(s)``, ``dT(s)`` (vectorized)
    s0 : (m,) complex array_like
        Starting eigenvalue estimates.
    v0 : (n, m) complex array_like, optional
        Starting eigenvectors; default: right singular vector of σ_min(T(s0)).
        Normalization u = v0/||v0|| is kept fixed during the iteration.
    tol : float
        Convergence when the relative residual <= tol; then one polishing step is taken
        and kept only if it lowers the residual.
    maxit : int
        Maximum number of Newton steps.

    Returns
    -------
    NewtonBatch
    """
    if not (tol > 0):
        raise ValueError(f"`tol` must be > 0, got {tol!r}")
    if int(maxit) < 1:
        raise ValueError(f"`maxit` must be >= 1, got {maxit!r}")
    lam = np.atleast_1d(np.asarray(s0, dtype=complex)).ravel().copy()
    v = _initial_vectors(problem, lam, v0)
    u = v.copy()
    state = _iterate(problem, lam, v, u, tol, int(maxit))
    return _finish(problem, *state)


def _iterate(problem, lam, v, u, tol, maxit):
    m = lam.size
    best_lam, best_v = lam.copy(), v.copy()
    best_res = np.full(m, np.inf)
    hist = np.full((maxit + 2, m), np.nan)
    iters = np.zeros(m, dtype=int)
    conv = np.zeros(m, dtype=bool)
    active = np.isfinite(lam)
    for it in range(maxit + 2):
        a = np.flatnonzero(active)
        if a.size == 0:
            break
        Tm, dTm = problem.T(lam[a]), problem.dT(lam[a])
        res = relative_residual(Tm, dTm, lam[a], v[a])
        hist[it, a] = res
        better = res < best_res[a]
        best_lam[a[better]], best_v[a[better]], best_res[a[better]] = lam[a[better]], v[a[better]], res[better]
        stop = conv[a] | ~np.isfinite(res) | (iters[a] >= maxit)
        conv[a] |= res <= tol
        go = ~stop
        active[a[stop]] = False
        if np.any(go):
            g = a[go]
            lam[g], v[g] = _bordered_step(Tm[go], dTm[go], lam[g], v[g], u[g])
            iters[g] += 1
            active[g] &= np.isfinite(lam[g]) & np.all(np.isfinite(v[g]), axis=1)
    return best_lam, best_v, best_res, iters, conv, hist


def _finish(problem, lam, v, res, iters, conv, hist):
    n = problem.n
    if lam.size == 0:
        e = np.zeros((n, 0), complex)
        return NewtonBatch(lam, e, e.copy(), res, iters, conv, hist)
    ok = np.isfinite(lam)
    Tm = problem.T(np.where(ok, lam, 0.0))
    w = left_vectors(Tm)
    vn = _phase_normalize(np.where(np.all(np.isfinite(v), axis=1)[:, None], v, 1.0))
    return NewtonBatch(lam, vn.T, w.T, res, iters, conv & ok, hist)


def newton(problem, s0, v0=None, *, tol: float = 1e-12, maxit: int = 20) -> NewtonResult:
    """Bordered Newton for one eigenpair from a predicted value (continuation step).

    Parameters
    ----------
    problem : object with ``n``, ``T(s)``, ``dT(s)``
    s0 : complex
        Starting eigenvalue.
    v0 : (n,) complex array_like, optional
        Starting eigenvector (default: σ_min right singular vector of T(s0)).
    tol, maxit : see ``newton_many``.

    Returns
    -------
    NewtonResult
        Unpacks as ``(lam, v, w, residual, iterations, converged)``; v, w unit norm.
    """
    v = None if v0 is None else np.asarray(v0, dtype=complex).reshape(-1, 1)
    b = newton_many(problem, [complex(s0)], v, tol=tol, maxit=maxit)
    h = b.history[:, 0]
    return NewtonResult(complex(b.eigenvalues[0]), b.right[:, 0], b.left[:, 0], float(b.residuals[0]),
                        int(b.iterations[0]), bool(b.converged[0]), h[np.isfinite(h)])


def eigenvalue_derivative(w, v, dTdparam, dTds):
    """First-order sensitivity of a simple eigenvalue to a parameter U (docs/flutter.md §1).

        dλ/dU = - wᴴ (∂T/∂U) v / (wᴴ T'(λ) v)

    Parameters
    ----------
    w, v : (..., n) complex
        Left and right eigenvectors at λ (any scaling).
    dTdparam : (..., n, n) complex
        ∂T/∂U at (λ, U).
    dTds : (..., n, n) complex
        ∂T/∂s at (λ, U).

    Returns
    -------
    (...) complex
        dλ/dU [unit of s per unit of U].
    """
    w, v = np.asarray(w), np.asarray(v)
    num = np.einsum("...i,...ij,...j->...", w.conj(), dTdparam, v)
    den = np.einsum("...i,...ij,...j->...", w.conj(), dTds, v)
    return -num / den
