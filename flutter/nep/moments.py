"""Kernels of Beyn's contour-integral method with higher moments (Beyn 2012, §3 and §5).

With the scaled variable ζ = (z - c)/ρ_s (contour center c, scale ρ_s) and a probe block
V̂ (n × l), the moments

    A_p = (1/2πi) ∮ ζ^p T(z)^{-1} V̂ dζ ≈ Σ_k (w_k/ρ_s) ζ_k^p X_k,   X_k = T(z_k)^{-1} V̂,

p = 0 … 2K-1, fill the block Hankel matrices (Kn × Kl)

    B0 = [A_{i+j}]_{i,j<K},   B1 = [A_{i+j+1}]_{i,j<K}.

If the m eigenvalues inside are semisimple and Kl >= m, rank B0 = m.  With the thin SVD
B0 = V0 Σ0 W0ᴴ truncated to that rank, the eigenvalues μ of V0ᴴ B1 W0 Σ0^{-1} are the
scaled eigenvalues, λ = c + ρ_s μ, and the first n rows of V0 s give eigenvectors.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .contours import ContourError

__all__ = ["BeynCandidates", "probe_block", "resolvent_probes", "moments", "hankel",
           "numerical_rank", "reduced_eigenpairs", "beyn_candidates"]


def probe_block(n: int, l: int, rng) -> np.ndarray:
    """Random complex Gaussian probe block, (n, l), from a numpy Generator or seed."""
    g = np.random.default_rng(rng)
    return (g.standard_normal((n, l)) + 1j * g.standard_normal((n, l))) / np.sqrt(2.0)


def resolvent_probes(Tz, V, z=None):
    """X_k = T(z_k)^{-1} V̂ for all nodes in one stacked solve.

    Parameters
    ----------
    Tz : (N, n, n) complex
    V : (n, l) complex
    z : (N,) complex, optional (only for the error message)

    Returns
    -------
    (N, n, l) complex

    Raises
    ------
    ContourError
        T is singular at a node (an eigenvalue on the contour).
    """
    try:
        X = np.linalg.solve(Tz, np.broadcast_to(V, (Tz.shape[0],) + V.shape))
    except np.linalg.LinAlgError:
        raise ContourError("T(s) is singular at a contour node; move the contour", z) from None
    if not np.all(np.isfinite(X)):
        raise ContourError("T(s)^{-1} is not finite at a contour node; move the contour", z)
    return X


def moments(zeta, wzeta, X, n_moments: int):
    """A_p = Σ_k wζ_k ζ_k^p X_k, p = 0 … n_moments-1; (N,), (N,), (N, n, l) -> (P, n, l)."""
    P = wzeta[:, None] * zeta[:, None] ** np.arange(n_moments)
    return np.einsum("kp,kij->pij", P, X)


def hankel(A, K: int, shift: int = 0):
    """Block Hankel [A_{i+j+shift}]_{i,j<K}; A (P, n, l) -> (K n, K l)."""
    return np.block([[A[i + j + shift] for j in range(K)] for i in range(K)])


def numerical_rank(sv, rank_tol: float, floor: float) -> int:
    """Number of singular values > max(rank_tol·σ_1, floor)."""
    if sv.size == 0:
        return 0
    return int(np.count_nonzero(sv > max(rank_tol * sv[0], floor)))


def reduced_eigenpairs(B0, B1, k: int, n: int):
    """Eigenvalues μ (k,) and eigenvector estimates (n, k) of the rank-k reduced pencil."""
    U, s, Wh = np.linalg.svd(B0, full_matrices=False)
    V0, S0, W0 = U[:, :k], s[:k], Wh[:k].conj().T
    mu, Y = np.linalg.eig(V0.conj().T @ B1 @ W0 / S0[None, :])
    return mu, V0[:n] @ Y


@dataclass(frozen=True, eq=False)
class BeynCandidates:
    """Unrefined output of Beyn's method.

    eigenvalues (k,), vectors (n, k), rank_sv: singular values of the final B0,
    n_moments: K used, saturated: rank == K l even at the largest K allowed.
    """

    eigenvalues: np.ndarray
    vectors: np.ndarray
    rank_sv: np.ndarray
    n_moments: int
    saturated: bool


def beyn_candidates(Tz, z, w, center, scale, V, *, rank_tol=1e-8, null_tol=1e-12,
                    max_moments=8, expected=None) -> BeynCandidates:
    """Beyn's method on precomputed T(z_k), choosing the number K of moment levels.

    K grows from 1 until the rank r_K of B0 is below the block size K l and either reaches
    ``expected`` (the winding count) or, when that is unknown or not reached, stops growing
    (r_K == r_{K-1}) with K l > expected.  r_1 alone is not enough: when all eigenvalues of a
    polynomial are enclosed, A_0 = 0 although m > 0.

    Parameters
    ----------
    Tz : (N, n, n) complex, T at the nodes
    z, w : (N,) complex, nodes and weights of (1/2πi)∮ dz
    center : complex, scale : float
        Shift and scaling of ζ = (z - center)/scale.
    V : (n, l) complex probe block
    rank_tol : float
        Relative rank threshold on σ_i/σ_1.
    null_tol : float
        Absolute floor relative to Σ_k |w_k/scale| ||X_k||_F (the size of the integrand);
        below it B0 is quadrature noise (no eigenvalue inside).
    max_moments : int
        Largest K.
    expected : int, optional
        Number of eigenvalues inside (winding count), if known.

    Returns
    -------
    BeynCandidates
    """
    n, l = V.shape
    X = resolvent_probes(Tz, V, z)
    zeta, wz = (z - center) / scale, w / scale
    A = moments(zeta, wz, X, 2 * max_moments)
    floor = null_tol * float(np.sum(np.abs(wz) * np.linalg.norm(X, axis=(1, 2))))
    k_prev = -1
    for K in range(1, max_moments + 1):
        B0 = hankel(A, K)
        sv = np.linalg.svd(B0, compute_uv=False)
        k = numerical_rank(sv, rank_tol, floor)
        if k < K * l and _enough(k, k_prev, K * l, expected):
            break
        k_prev = k
    saturated = k == K * l
    if k == 0:
        return BeynCandidates(np.zeros(0, complex), np.zeros((n, 0), complex), sv, K, saturated)
    mu, vec = reduced_eigenpairs(B0, hankel(A, K, 1), k, n)
    return BeynCandidates(center + scale * mu, vec, sv, K, saturated)


def _enough(k, k_prev, block, expected) -> bool:
    """Stop growing K: rank reaches the count, or has stabilized with room to spare.

    A rank above the count is kept: the extra directions are eigenvalues just outside the
    contour that leak through the quadrature filter (~ρ^N); Newton refines and rejects them.
    """
    if expected is not None:
        return k >= expected or (k == k_prev and block > expected)
    return k == k_prev
