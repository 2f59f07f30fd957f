"""Minimal realization of the lag part of a rational transfer matrix (docs/statespace.md).

A rational aerodynamic model (``aero.rational.RationalModel``) is

    A(p) = A0 + A1 p + A2 p^2 + D (p I - R)^-1 E p,                      p [U/L]

with R (m, m) real. Its poles are the eigenvalues of R; the residue of the lag term at a pole
p_j of R (semisimple, eigenvectors X_j, left rows Y_j) is p_j D X_j Y_j E, whose rank r_j is the
number of lag states that pole needs. A flutter problem may keep only some coordinates (rows and
columns ``index``): the residues of the kept block can have lower rank, and the realization is
then reduced to sum_j r_j states per pole group so that every lag state is an eigenvalue of the
aeroelastic system (no eigenvalue exactly at a pole that is not a zero of det T).

``lag_realization`` returns real (D, R, E) of minimal size and the distinct poles with their
residue ranks. It imports nothing from the rest of the package.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["LagRealization", "lag_realization", "is_rational", "RANK_TOL", "POLE_TOL"]

RANK_TOL = 1e-10   # singular values of a residue below RANK_TOL x the largest of all residues are zero
POLE_TOL = 1e-9    # eigenvalues of R closer than POLE_TOL |p| are one pole (a repeated Roger lag)


class LagRealization(NamedTuple):
    """Real minimal realization of D (p I - R)^-1 E on the kept coordinates.

    D : (n, m) float, R : (m, m) float, E : (m, n) float
    poles : (J,) complex, the distinct poles p_j [U/L] (one of each conjugate pair with Im >= 0)
    ranks : (J,) int, rank of each pole's residue matrix (a complex pole's conjugate has the same)
    minimal : bool, the input realization was already minimal (then D, R, E are it, unchanged)
    """

    D: np.ndarray
    R: np.ndarray
    E: np.ndarray
    poles: np.ndarray
    ranks: np.ndarray
    minimal: bool


def is_rational(aero) -> bool:
    """True when ``aero`` carries the rational form (A0, A1, A2, D, R, E)."""
    return all(hasattr(aero, k) for k in ("A0", "A1", "A2", "D", "R", "E"))


def _groups(lam):
    """Indices of the eigenvalues of R grouped by equality within POLE_TOL |lambda|."""
    left = list(range(lam.size))
    out = []
    while left:
        i = left.pop(0)
        tol = POLE_TOL * max(abs(lam[i]), 1.0)
        same = [j for j in left if abs(lam[j] - lam[i]) <= tol]
        for j in same:
            left.remove(j)
        out.append([i, *same])
    return out


def lag_realization(D, R, E, index=None) -> LagRealization:
    """Poles, residue ranks and a minimal real realization of D (pI - R)^-1 E on ``index``.

    Parameters
    ----------
    D : (n_a, m) array_like, R : (m, m) array_like, E : (m, n_a) array_like
        The lag part of A(p) (without the factor p).
    index : sequence of int, optional
        Coordinates kept (rows of D, columns of E); default all.

    Returns
    -------
    LagRealization

    Notes
    -----
    R is diagonalized (R = X diag(lambda) X^-1); each group g of equal eigenvalues has the
    residue N_g = (D X)_g (X^-1 E)_g of rank r_g (singular values above RANK_TOL x the largest
    of all groups). When sum r_g = m the given (D, R, E) is returned as it is. Otherwise each group
    is refactored N_g = U_g W_g (SVD, r_g columns), real poles as R_g = lambda_g I, a conjugate
    pair a +- ib as the real block [[a I, -b I], [b I, a I]] with E = [Re W; Im W] and
    D = [2 Re U, -2 Im U]. A defective R (eigenvector matrix with condition number > 1e10) is
    returned unchanged, with the ranks of its distinct eigenvalues taken as their multiplicities.
    """
    D = np.asarray(D, dtype=float)
    R = np.asarray(R, dtype=float)
    E = np.asarray(E, dtype=float)
    if index is not None:
        idx = np.asarray(index, dtype=int)
        D, E = D[idx, :], E[:, idx]
    n, m = D.shape[0], R.shape[0]
    if m == 0:
        return LagRealization(D.reshape(n, 0), R.reshape(0, 0), E.reshape(0, n), np.zeros(0, complex),
                              np.zeros(0, int), True)
    lam, X = np.linalg.eig(R)
    if np.linalg.cond(X) > 1e10:
        upper = [g for g in _groups(lam) if lam[g[0]].imag >= 0]
        return LagRealization(D, R, E, np.array([lam[g[0]] for g in upper]), np.array([len(g) for g in upper]), True)
    Xi = np.linalg.inv(X)
    DX, XE = D.astype(complex) @ X, Xi @ E.astype(complex)
    groups = [g for g in _groups(lam) if lam[g[0]].imag >= -POLE_TOL * max(abs(lam[g[0]]), 1.0)]
    parts = []
    for g in groups:
        N = DX[:, g] @ XE[g, :]
        U, sv, Wh = np.linalg.svd(N)
        parts.append((complex(np.mean(lam[g])), U, sv, Wh))
    smax = max((p[2][0] if p[2].size else 0.0) for p in parts)
    ranks = np.array([int(np.count_nonzero(p[2] > RANK_TOL * smax)) if smax > 0 else 0 for p in parts])
    real = np.array([abs(p[0].imag) <= POLE_TOL * max(abs(p[0]), 1.0) for p in parts])
    states = int(np.sum(np.where(real, ranks, 2 * ranks)))
    poles = np.array([p[0].real if r else p[0] for p, r in zip(parts, real)], dtype=complex)
    if states == m:
        return LagRealization(D, R, E, poles, ranks, True)
    Ds, Rs, Es = [], [], []
    for (pj, U, sv, Wh), r, is_real in zip(parts, ranks, real):
        if r == 0:
            continue
        Ug, Wg = U[:, :r] * np.sqrt(sv[:r]), np.sqrt(sv[:r])[:, None] * Wh[:r, :]
        if is_real:
            # N_g is real up to round-off for a real pole: take a real factorization of Re N_g
            Ur, svr, Whr = np.linalg.svd((Ug @ Wg).real)
            Ds.append(Ur[:, :r] * np.sqrt(svr[:r]))
            Es.append(np.sqrt(svr[:r])[:, None] * Whr[:r, :])
            Rs.append(pj.real * np.eye(r))
        else:
            a, b = pj.real, pj.imag
            Ds.append(np.hstack([2.0 * Ug.real, -2.0 * Ug.imag]))
            Es.append(np.vstack([Wg.real, Wg.imag]))
            Rs.append(np.block([[a * np.eye(r), -b * np.eye(r)], [b * np.eye(r), a * np.eye(r)]]))
    if not Ds:
        return LagRealization(np.zeros((n, 0)), np.zeros((0, 0)), np.zeros((0, n)), poles, ranks, False)
    from scipy.linalg import block_diag

    return LagRealization(np.hstack(Ds), block_diag(*Rs), np.vstack(Es), poles, ranks, False)
