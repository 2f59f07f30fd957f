"""Karpel's minimum-state form by alternating least squares (docs/rfa.md)."""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from .frequency_fit import (_check_lags, _lag_columns, _optimize_lags, _poly_basis, _prepare, _roger_solve,
                            _solve_columns, default_lags, lag_report)
from .model import RationalModel
from .sources import _count, _source_label, entry_errors
from .spec import FitSpec


def _ms_fit_D(prob, betas, E, W):
    """D (n, m) and the polynomial part for fixed E: one real LSQ per row r."""
    P, Yr = _poly_basis(prob)                                   # (2nk, q), (2nk, n*n)
    G = _lag_columns(prob.k, betas)                             # (2nk, m)
    n = prob.A.shape[1]
    Y = Yr.reshape(-1, n, n)
    q = P.shape[1]
    poly = np.zeros((q, n, n))
    D = np.zeros((n, betas.size))
    for r in range(n):
        # equations (k, c): sum_q P[k, q] X_q[r, c] + sum_i G[k, i] E[i, c] D[r, i] = Y[k, r, c]
        w = W[r]                                                 # (n,) weights of row r's entries
        blocks = [np.kron(np.eye(n), P[:, [j]]) for j in range(q)]  # each (2nk*n, n) ordered c-major
        lagb = np.concatenate([G * E[:, c] for c in range(n)])  # (n*2nk, m)
        M = np.hstack(blocks + [lagb])
        rhs = np.concatenate([Y[:, r, c] for c in range(n)])
        wr = np.repeat(w, P.shape[0])
        X = _solve_columns(M * wr[:, None], rhs * wr)
        for j in range(q):
            poly[j, r] = X[j * n:(j + 1) * n]
        D[r] = X[q * n:]
    return poly, D


def _ms_fit_E(prob, betas, D, W):
    """E (m, n) and the polynomial part for fixed D: one real LSQ per column c."""
    P, Yr = _poly_basis(prob)
    G = _lag_columns(prob.k, betas)
    n = prob.A.shape[1]
    Y = Yr.reshape(-1, n, n)
    q = P.shape[1]
    poly = np.zeros((q, n, n))
    E = np.zeros((betas.size, n))
    for c in range(n):
        w = W[:, c]
        blocks = [np.kron(np.eye(n), P[:, [j]]) for j in range(q)]
        lagb = np.concatenate([G * D[r] for r in range(n)])
        M = np.hstack(blocks + [lagb])
        rhs = np.concatenate([Y[:, r, c] for r in range(n)])
        wr = np.repeat(w, P.shape[0])
        X = _solve_columns(M * wr[:, None], rhs * wr)
        for j in range(q):
            poly[j, :, c] = X[j * n:(j + 1) * n]
        E[:, c] = X[q * n:]
    return poly, E


def _ms_residual(prob, betas, poly, D, E):
    P, Yr = _poly_basis(prob)
    n = prob.A.shape[1]
    G = _lag_columns(prob.k, betas)
    fitted = P @ poly.reshape(poly.shape[0], n * n) + np.einsum("ki,ri,ic->krc", G, D, E).reshape(-1, n * n)
    return (fitted - Yr).reshape(-1, n, n) / prob.scale


def _ms_als(prob, betas, E, max_iter, tol):
    """Alternating least squares from E; returns (poly, D, E, cost history)."""
    W = 1.0 / prob.scale
    history = []
    for _ in range(max_iter):
        poly, D = _ms_fit_D(prob, betas, E, W)
        poly, E = _ms_fit_E(prob, betas, D, W)
        norm = np.linalg.norm(E, axis=1, keepdims=True)          # balance D and E
        norm[norm == 0] = 1.0
        E, D = E / norm, D * norm.T
        cost = float(np.sum(_ms_residual(prob, betas, poly, D, E) ** 2))
        history.append(cost)
        if len(history) > 1 and history[-2] - cost <= tol * history[-2]:
            break
    return poly, D, E, history


def _ms_initial_E(prob, betas):
    """E rows from a Roger fit with the same lags: the first right singular vector of each A_{j+2}."""
    X, _ = _roger_solve(prob, betas)
    n = prob.A.shape[1]
    lagm = X[-betas.size:].reshape(-1, n, n)
    return np.array([np.linalg.svd(Aj / prob.scale)[2][0] for Aj in lagm])


def minimum_state(source, *, n_lags: int = 4, lags=None, optimize: bool = False, k_min: float = 0.01,
                  k_max: float = 2.0, n_k: int = 24, k_fit=None, match_static: bool = True,
                  apparent_mass=False, max_iter: int = 200, tol: float = 1e-10) -> RationalModel:
    """Karpel's minimum-state form A0 + A1 p + A2 p^2 + D (pI - R)^-1 E p (docs/rfa.md Eq. 1, section 4).

    R = diag(-beta_i), i = 1..n_lags: ``n_lags`` lag states in all. Alternating least squares
    (D with E fixed, E with D fixed; each entry weighted by 1/max_k |A_mn|) from the E of a Roger
    fit with the same lags; the lags given, or those of the optimal Roger fit with as many lags
    (variable projection), optionally optimized further by nonlinear least squares over log beta
    with the alternating solve inside (``optimize``).

    Parameters
    ----------
    source, k_min, k_max, n_k, k_fit, match_static, apparent_mass
        As for ``roger``.
    n_lags : int
        Number of lag states m (used when ``lags`` is None).
    lags : sequence of float, optional
        beta_i > 0 [U/L], one per state (length = number of states); default the lags of
        ``roger`` with ``n_lags`` optimized lags on the same data.
    optimize : bool
        Optimize the lags on the minimum-state cost itself (outer nonlinear least squares around
        the alternating solve; measured 30 s and 0.061 % -> 0.053 % on the cropped delta).
    max_iter, tol : int, float
        Alternating iterations and relative decrease of the cost that stops them.

    Returns
    -------
    RationalModel
        ``options`` records lags, ALS iterations and the final weighted cost.
    """
    src, prob = _prepare(source, k_min, k_max, n_k, k_fit, match_static, apparent_mass)
    n = src.n
    given = lags is not None
    betas = _check_lags(lags) if given else default_lags(_count(n_lags, "n_lags", 1), k_min, prob.k.max())
    optimize = bool(optimize)
    max_iter = _count(max_iter, "max_iter", 1)
    info = {}
    if not given:                                   # Roger's optimal lags (variable projection)
        w = 1.0 / prob.scale.ravel()
        betas, sol = _optimize_lags(lambda b: (_roger_solve(prob, b)[1] * w).ravel(), betas, prob.k.max())
        info = {"roger_" + key: value for key, value in lag_report(sol).items()}
    if optimize:
        # outer loop over the ALS cost in log beta (slow: about 30 s for 6 modes, 4 states)
        state = {"E": None}

        def residual(b):
            E0 = _ms_initial_E(prob, b) if state["E"] is None else state["E"]
            poly, D, E, _ = _ms_als(prob, b, E0, 30, 1e-8)
            state["E"] = E
            return _ms_residual(prob, b, poly, D, E).ravel()

        betas, sol = _optimize_lags(residual, betas, prob.k.max())
        info.update(lag_report(sol))
    poly, D, E, history = _ms_als(prob, betas, _ms_initial_E(prob, betas), max_iter, tol)
    q = poly.shape[0]
    rows = iter(range(q))
    A0 = prob.A0 if prob.A0 is not None else poly[next(rows)]
    A1 = poly[next(rows)]
    A2 = prob.A2 if prob.A2 is not None else poly[next(rows)]
    order = np.argsort(betas)
    betas, D, E = betas[order], D[:, order], E[order]
    lagm = np.einsum("ri,ic->irc", D, E)
    model = RationalModel(method="minimum_state", names=src.names, A0=A0, A1=A1, A2=A2, D=D, R=np.diag(-betas), E=E,
                          lags=betas, lag_matrices=lagm, source=_source_label(source),
                          options={"lags": betas.tolist(), "lags_optimized": optimize,
                                   "match_static": bool(match_static),
                                   "apparent_mass": apparent_mass is not False and apparent_mass is not None,
                                   "k_min": float(prob.k.min()), "k_max": float(prob.k.max()),
                                   "n_k": int(prob.k.size), "als_iterations": len(history),
                                   "als_cost": history[-1], **info})
    return replace(model, k=prob.k, A_data=prob.A, fit_error=entry_errors(model.A(1j * prob.k), prob.A))




SPEC = FitSpec("minimum_state", minimum_state, "Karpel's minimum-state form A0 + A1 p + A2 p^2 + D (pI - R)^-1 E p "
               "by alternating least squares on A(ik)", returns_rational=True, needs_lags=True, transfer=True)
