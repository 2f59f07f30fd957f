"""The state-space sweep: all 2n + m roots of a rational model against airspeed (docs/statespace.md).

The state matrix A(U) = S0 + U S1 + U^2 S2 at fixed rho (``flutter.statespace.model``) makes a sweep
one stacked eigendecomposition; roots are followed from speed to speed by the rules of the nonlinear
method (``flutter.sweep.tracking``): predicted eigenvalue distance plus (1 - MAC) of the coordinate
part of the eigenvectors, optimal assignment, the interval halved when the assignment is ambiguous
(docs/statespace.md section 2). Each root is labelled structural or lag by its lag participation.
"""
from __future__ import annotations

import numpy as np

from flutter.options import FlutterOptions
from flutter.statespace.model import (CLUSTER_TOL, LAG_PREFIX, LAG_SHARE, NULL_SHIFT, REAL_TOL, STATE_SPACE_DESCRIPTIONS,
                                      _coefficients, _speed_parts, rational_model, root_kind)
from flutter.sweep.result import Branch, Crossing, FlutterResult, unstable_at_start
from flutter.sweep.roots import (bracketed_newton_step, check_densities, check_speeds, describe, divergence_crossings,
                                 find_humps, name_roots)

__all__ = ["state_space_sweep"]

# ----------------------------------------------------------------------------- sweep


def _sweep_system(problem, rat):
    """What a sweep at the problem's density needs: A(U) = S0 + U S1 + U^2 S2 (and the flat indices
    where S1 or S2 is non-zero, ``_stack``), Mb^-1, the problem's
    ``RationalModel`` ``rat`` and the coefficients of T(s; U) as one product (``_t_coefficients``)."""
    co = _coefficients(problem, rat)
    S0, S1, S2, Mi, _ = _speed_parts(problem, co)
    rng = np.random.default_rng(12345)
    probe = rng.standard_normal(problem.n) + 1j * rng.standard_normal(problem.n)
    lam, coef, real = _t_coefficients(problem, co, rat)
    return dict(S=(S0, S1, S2), S_idx=np.flatnonzero((S1 != 0) | (S2 != 0)), Mi=Mi, co=co, rat=rat,
                problem=problem, n=problem.n, probe=probe, t_lam=lam, t_coef=coef, t_real=real)


def _t_coefficients(problem, co, rat):
    """T(s; U) of the rational model as one product basis(s, U) @ coef (docs/statespace.md Eq. 2):

        T = Mb s^2 + C s + K + C1 (U s) + K2 U^2 + sum_g G_g U^2 p/(p - lambda_g),   p = s L/U,

    with Mb, C1, K2 of ``_coefficients`` and G_g = (rho S L/2) sum_{l: lambda_l = lambda_g}
    (D X)[:, l] (X^-1 E)[l] the lag terms of the modal form (``RationalModel.modal``) summed per
    distinct pole (a Roger fit's rank-6 poles: 4 terms instead of 24). Returns (distinct lambda_g
    (G,), coef (5 + G, n * n), real: every coefficient and pole real, so T is real at real s)."""
    lam, Dv, Ev = rat.modal
    n = problem.n
    poles, group = np.unique(lam, return_inverse=True) if lam.size else (lam, np.zeros(0, int))
    lag = np.zeros((poles.size, n, n), complex)
    np.add.at(lag, group, Dv.T[:, :, None] * Ev[:, None, :])
    lag *= 0.5 * problem.rho * problem.S * problem.L
    coef = np.concatenate([np.stack([co["Mb"], co["C"], co["K"], co["C1"], co["K2"]]).astype(complex), lag])
    coef = coef.reshape(-1, n * n)
    real = bool(np.all(coef.imag == 0) and np.all(poles.imag == 0))
    return (poles.real, coef.real.copy(), True) if real else (poles, coef, False)


def _T_at(sy, U, s):
    """T(s; U) (N, n, n) at N pairs U (N,) [m/s], s (N,) [rad/s], by ``_t_coefficients``: real when
    s and the model are real."""
    lam, coef = sy["t_lam"], sy["t_coef"]
    real = sy["t_real"] and not np.iscomplexobj(s)
    if not real:
        coef = coef.astype(complex, copy=False)
        lam = lam.astype(complex, copy=False)
    U2 = U * U
    basis = np.empty((s.size, 5 + lam.size), complex if not real else float)
    basis[:, 0], basis[:, 1], basis[:, 2], basis[:, 3], basis[:, 4] = s * s, s, 1.0, U * s, U2
    p = s * (sy["problem"].L / U)
    basis[:, 5:] = (U2 * p)[:, None] / (p[:, None] - lam)
    n = sy["n"]
    return (basis @ coef).reshape(s.size, n, n)


def _null_vectors(sy, U, lam):
    """Coordinate part v of each eigenvector (T(lam) v = 0) by one step of inverse iteration from a
    fixed probe, and its relative residual ||T v||/(||T||_F ||v||); U (N,), lam (N, k).

    LAPACK returns the eigenvalues of a real matrix in exact conjugate pairs, the one with
    Im > 0 first; T(conj s) = conj T(s), so the lower member takes the conjugate vector.
    """
    lower = lam.imag < 0
    pair = np.zeros(lam.shape, bool)
    pair[:, 1:] = lower[:, 1:] & (lam[:, :-1] == lam[:, 1:].conj())
    if np.all(pair == lower):
        v, r = _null_vectors_direct(sy, U, lam, ~lower, moved=False)
        i, j = np.nonzero(lower)
        v[i, j] = v[i, j - 1].conj()
        r[i, j] = r[i, j - 1]
        return np.moveaxis(v, -1, -2), r
    return _null_vectors_direct(sy, U, lam, np.ones(lam.shape, bool))


def _null_vectors_direct(sy, U, lam, mask, moved=True):
    """_null_vectors at the roots ``mask`` (others left zero): the real roots of a real model in real
    arithmetic (``_inverse_step`` with the probe's real and imaginary parts as two right-hand sides),
    the others in complex. Vectors (N, n, k), or (N, k, n) with ``moved=False``."""
    rows, cols = np.nonzero(mask)
    n = sy["n"]
    v_all = np.zeros(lam.shape + (n,), complex)
    r_all = np.full(lam.shape, np.nan)
    s, Uk = lam[rows, cols], np.asarray(U, float)[rows]
    real = (s.imag == 0) if sy["t_real"] else np.zeros(s.size, bool)
    probe = sy["probe"]
    for part, rhs in ((real, np.stack([probe.real, probe.imag], axis=1)), (~real, probe[:, None])):
        if not np.any(part):
            continue
        x = s[part].real if rhs.shape[1] == 2 else s[part]
        v, r = _inverse_step(_T_at(sy, Uk[part], x), rhs)
        v_all[rows[part], cols[part]], r_all[rows[part], cols[part]] = v, r
    return (np.moveaxis(v_all, -1, -2) if moved else v_all), r_all  # (N, n, k), (N, k)


def _inverse_step(T, rhs):
    """One step of inverse iteration on each T (N, n, n) from the probe ``rhs`` (n, 1) complex, or
    (n, 2) its real and imaginary parts for a real T: unit v (N, n) complex and the relative
    residual ||T v||/(||T||_F ||v||) (N,)."""
    N, n = T.shape[:2]
    # shifted by 1e-14 ||T||: a T singular in floating point (a real root) stays solvable, and the
    # solution is the null vector to about 1e-14 over the gap to the next singular value
    tnorm = np.linalg.norm(T.reshape(N, -1), axis=1)
    Ts = T.copy()
    diag = np.arange(n)
    Ts[:, diag, diag] += (NULL_SHIFT * tnorm)[:, None]
    b = np.broadcast_to(rhs, (N,) + rhs.shape)
    with np.errstate(all="ignore"):
        try:
            x = np.linalg.solve(Ts, b)
        except np.linalg.LinAlgError:
            x = np.full(b.shape, np.nan, T.dtype)
    v = x[..., 0] + 1j * x[..., 1] if rhs.shape[1] == 2 else x[..., 0]
    bad = ~np.all(np.isfinite(v), axis=-1)
    if np.any(bad):  # T exactly singular in floating point: its right singular vector
        v[bad] = np.linalg.svd(T[bad])[2][..., -1, :].conj()
    v = v / np.linalg.norm(v, axis=-1, keepdims=True)
    if rhs.shape[1] == 2:   # ||T v||^2 = ||T Re v||^2 + ||T Im v||^2 for a real T
        Tv = T @ np.stack([v.real, v.imag], axis=-1)
        r = np.sqrt(np.einsum("...ij,...ij->...", Tv, Tv)) / tnorm
    else:
        r = np.linalg.norm((T @ v[..., None])[..., 0], axis=-1) / tnorm
    return v, r


def _full(sy, U):
    """Eigenvalues, right vectors and rows of V^-1 (left vectors l^H) of A(U)."""
    S0, S1, S2 = sy["S"]
    lam, V = np.linalg.eig(S0 + U * S1 + U * U * S2)
    return lam, V, np.linalg.inv(V)


def _assign(lam0, slope, lam1, MAC, h, mac_min):
    """Assignment of lam1 to the tracked lam0 (module docstring); (columns, good (m,), MAC of the pairs)."""
    pred = lam0 + h * slope
    Dst = np.abs(lam1[None, :] - pred[:, None])
    scale = np.maximum(np.abs(lam0), 1e-12 * max(np.max(np.abs(lam0)), 1e-300))
    from scipy.optimize import linear_sum_assignment
    _, col = linear_sum_assignment(Dst / scale[:, None] + (1.0 - MAC))
    rows = np.arange(lam0.size)
    own = Dst[rows, col]
    # eigenvalues coinciding to CLUSTER_TOL (the lag roots of one pole of a full-rank residue at
    # low speed) form one numerically degenerate group: no order within it can be told apart
    new = lam1[col]
    cluster = np.abs(lam1[None, :] - new[:, None]) <= CLUSTER_TOL * np.maximum(np.abs(new), 1e-300)[:, None]
    other = np.where(cluster, np.inf, Dst)
    sep = own <= 0.5 * np.min(other, axis=1) if lam0.size > 1 else np.ones(1, bool)
    mac = MAC[rows, col]
    return col, sep & ((mac >= mac_min) | (cluster.sum(axis=1) > 1)), mac


def _mac(Va, Vb):
    """MAC of unit columns, Va (n, a), Vb (n, b) -> (a, b)."""
    return np.abs(Va.conj().T @ Vb) ** 2


def _interval(sy, Ua, Ub, a, b, mac_ab, options, depth):
    """Permutation of the eigenvalues at Ub (b = (lam, Vq)) into the tracked order at Ua
    (a = (lam, Vq, slope)), halving the interval while the assignment is ambiguous."""
    lam0, V0, d0 = a
    lam1, V1 = b
    col, good, mac = _assign(lam0, d0, lam1, _mac(V0, V1) if mac_ab is None else mac_ab, Ub - Ua, options.mac_min)
    if np.all(good) or depth >= options.max_halvings:
        return col, mac, bool(np.all(good))
    Um = 0.5 * (Ua + Ub)
    lm = np.linalg.eigvals(_stack(sy, [Um]))
    Vm = _null_vectors(sy, np.array([Um]), lm)[0][0]
    lm = lm[0]
    p1, mac1, ok1 = _interval(sy, Ua, Um, a, (lm, Vm), None, options, depth + 1)
    lm, Vm = lm[p1], Vm[:, p1]
    p2, mac2, ok2 = _interval(sy, Um, Ub, (lm, Vm, (lm - lam0) / (Um - Ua)), b, None, options, depth + 1)
    return p2, np.minimum(mac1, mac2), ok1 and ok2


def _stack(sy, speeds):
    """A(U) = S0 + U S1 + U^2 S2 at all ``speeds`` (N, ns, ns): S0 copied, and the sum formed only on
    the entries where S1 or S2 is non-zero (the q' rows and the lag diagonal, 240 of 1296 for the
    cropped delta's Roger model); bitwise the dense sum."""
    S0, S1, S2 = sy["S"]
    idx = sy["S_idx"]
    U = np.asarray(speeds, dtype=float)[:, None]
    ns = S0.shape[0]
    A = np.empty((U.shape[0], ns * ns))
    A[:] = S0.ravel()
    A[:, idx] = S0.ravel()[idx] + U * S1.ravel()[idx] + (U * U) * S2.ravel()[idx]
    return A.reshape(-1, ns, ns)


def _follow(sy, speeds, options, flags):
    """All eigenvalues at all speeds in tracked order: lam (N, ns), Vq (N, n, ns), residuals and MAC (N, ns).

    Eigenvalues by one stacked LAPACK call; the coordinate part of the eigenvectors by inverse
    iteration on T (n x n, batched); the exact tangent dlambda/dU = l^H A'(U) r at the first speed
    and secants after it as the predictor; MAC of consecutive speeds in one batched product.
    """
    l0, V0, W0 = _full(sy, speeds[0])
    lam = np.empty((speeds.size, l0.size), complex)
    lam[0] = l0                             # the first speed's from its full decomposition
    lam[1:] = np.linalg.eigvals(_stack(sy, speeds[1:]))
    Vq, res = _null_vectors(sy, speeds, lam)
    S0, S1, S2 = sy["S"]
    slope = np.einsum("ij,ji->i", W0, (S1 + 2.0 * speeds[0] * S2) @ V0)
    MAC = np.abs(np.swapaxes(Vq[:-1].conj(), -1, -2) @ Vq[1:]) ** 2
    fast, fast_col = _clear_steps(lam, speeds, MAC, options.mac_min)
    N, ns = lam.shape
    perm = np.empty((N, ns), int)  # perm[i]: raw indices at speed i in tracked order
    perm[0] = np.arange(ns)
    slow_mac = {}
    for i in range(1, N):
        if fast[i - 1]:
            perm[i] = fast_col[i - 1][perm[i - 1]]
            continue
        p0 = perm[i - 1]
        if i >= 2:
            slope = (lam[i - 1][p0] - lam[i - 2][perm[i - 2]]) / (speeds[i - 1] - speeds[i - 2])
        col, mac, ok = _interval(sy, speeds[i - 1], speeds[i], (lam[i - 1][p0], Vq[i - 1][:, p0], slope),
                                 (lam[i], Vq[i]), MAC[i - 1][p0], options, 0)
        perm[i], slow_mac[i] = col, mac
        if not ok:
            flags.append(f"U = {speeds[i]:.6g} m/s: ambiguous assignment accepted at the smallest step "
                         f"(min MAC {np.min(mac):.3f})")
    lam = np.take_along_axis(lam, perm, axis=1)
    Vq = np.take_along_axis(Vq, perm[:, None, :], axis=2)
    res = np.take_along_axis(res, perm, axis=1)
    mac_out = np.full((N, ns), np.nan)
    mac_out[1:] = MAC[np.arange(N - 1)[:, None], perm[:-1], perm[1:]]
    for i, mac in slow_mac.items():
        mac_out[i] = mac
    return lam, Vq, res, mac_out, (l0, V0, W0)


def _clear_steps(lam, speeds, MAC, mac_min):
    """Speed steps whose assignment is clear from a simple predictor, for all steps at once.

    The prediction is the previous eigenvalue, scaled by U_b/U_a for roots more than 45 degrees
    from the imaginary axis in the left half plane (lag roots stay near a fixed p = s L/U, beside
    their pole). When every root's cheapest partner
    (distance/|lambda| + 1 - MAC) is a different root, at no more than half the distance of any
    other, with MAC >= mac_min, that row-wise choice is the optimal assignment and passes the
    acceptance test of ``_assign``; the other steps go through ``_interval``.
    Returns (clear (N-1,) bool, columns (N-1, ns) in the raw order of both speeds).
    """
    a, b = lam[:-1], lam[1:]
    ratio = (speeds[1:] / speeds[:-1])[:, None]
    pred = np.where((a.real < 0) & (np.abs(a.imag) < -a.real), a * ratio, a)
    Dst = np.abs(b[:, None, :] - pred[:, :, None])
    scale = np.maximum(np.abs(a), 1e-12 * np.max(np.abs(a), axis=1, keepdims=True))
    col = np.argmin(Dst / scale[:, :, None] + (1.0 - MAC), axis=2)
    ns = lam.shape[1]
    perm = np.all(np.sort(col, axis=1) == np.arange(ns), axis=1)
    own = np.take_along_axis(Dst, col[:, :, None], axis=2)[:, :, 0]
    mac = np.take_along_axis(MAC, col[:, :, None], axis=2)[:, :, 0]
    # the nearest distance to any other root of each row: its own column masked (the values of
    # np.partition's two nearest, one masked pass cheaper than the partial sort)
    rest = Dst.copy()
    np.put_along_axis(rest, col[:, :, None], np.inf, axis=2)
    other = np.min(rest, axis=2)
    good = (own <= 0.5 * other) & (mac >= mac_min)
    # rows that fail: the test again with the numerically coincident partners (CLUSTER_TOL) left out
    for i, j in zip(*np.nonzero(perm[:, None] & ~good)):
        new = b[i, col[i, j]]
        cluster = np.abs(b[i] - new) <= CLUSTER_TOL * abs(new)
        good[i, j] = own[i, j] <= 0.5 * np.min(np.where(cluster, np.inf, Dst[i, j])) and (
            mac[i, j] >= mac_min or cluster.sum() > 1)
    return perm & np.all(good, axis=1), col


def _kept(lam):
    """Upper half plane and real axis (conjugates are implied)."""
    return np.isfinite(lam) & ((lam.imag > REAL_TOL * np.abs(lam)) | (lam.imag == 0))


def _shares(sy, speeds, lam, keep, first_eig):
    """Lag participation of each track at the first speed it is kept (full eigendecomposition there)."""
    n = sy["n"]
    N, ns = lam.shape
    first = np.array([np.argmax(keep[:, j]) if keep[:, j].any() else -1 for j in range(ns)])
    share = np.zeros(ns)
    cache = {0: first_eig}
    for j in range(ns):
        i = first[j]
        if i < 0:
            continue
        if i not in cache:
            cache[i] = _full(sy, speeds[i])
        l, V, W = cache[i]
        k = int(np.argmin(np.abs(l - lam[i, j])))
        share[j] = np.real(W[k, 2 * n:] @ V[2 * n:, k])
    return first, share


def _names(lam, Vq, first, share, M, names):
    """(track, name) in output order: structural by |s| at their first speed, then lag:1, lag:2 ..."""
    tracks = [j for j in range(lam.shape[1]) if first[j] >= 0]
    lag = sorted((j for j in tracks if share[j] > LAG_SHARE), key=lambda j: abs(lam[first[j], j]))
    struct = sorted((j for j in tracks if share[j] <= LAG_SHARE), key=lambda j: abs(lam[first[j], j]))
    out = {j: f"{LAG_PREFIX}{k + 1}" for k, j in enumerate(lag)}
    if struct:
        Vs = np.stack([Vq[first[j], :, j] for j in struct], axis=1)
        real = np.array([lam[first[j], j].imag == 0 for j in struct])
        out.update(zip(struct, name_roots(Vs, M, names, (), real)))
    return [(j, out[j]) for j in struct + lag]


def _refine(sy, Ua, Ub, la, lb, tol: float = 1e-11, maxit: int = 40):
    """Speed where Re lambda(U) = 0 between grid speeds Ua, Ub (roots la, lb of one branch there).

    The bracketed Newton iteration of ``flutter.sweep.tracking.refine_crossing`` (secant start,
    bisection when a step leaves the bracket, 1e-11 relative in U, one more root at the last
    step), with lambda(U) the eigenvalue of A(U) nearest the first-order prediction and
    dlambda/dU = l^H A'(U) r (l^H r = 1) from the same eigendecomposition (docs/statespace.md
    section 2, step 5). Returns (U, lambda, converged).
    """
    S0, S1, S2 = sy["S"]
    lo, hi, flo = Ua, Ub, la.real
    U = Ua - la.real * (Ub - Ua) / (lb.real - la.real)
    pred = la + (U - Ua) * (lb - la) / (Ub - Ua)
    lam, done = pred, False
    for _ in range(maxit):
        l, V = np.linalg.eig(S0 + U * S1 + U * U * S2)
        k = int(np.argmin(np.abs(l - pred)))
        lam = l[k]
        w = np.linalg.solve(V.T, np.eye(V.shape[0])[k])      # row k of V^-1: the left vector l^H
        d = w @ (S1 + 2.0 * U * S2) @ V[:, k]
        f = lam.real
        Un, lo, hi, flo = bracketed_newton_step(U, f, d.real, lo, hi, flo)
        pred = lam + (Un - U) * d
        if abs(Un - U) <= tol * abs(U) or f == 0.0:
            done = True
            if f != 0.0:
                U = Un
                l = np.linalg.eigvals(S0 + U * S1 + U * U * S2)
                lam = l[int(np.argmin(np.abs(l - pred)))]
            break
        U = Un
    return float(U), complex(lam), done


def _crossing_steps(S):
    """Speed steps i where each track (columns of S, NaN where absent) crosses Re s = 0 in the
    upper half plane between speeds i and i + 1: (N-1, tracks) bool, all tracks at once."""
    a_, b_ = S[:-1], S[1:]
    ok = np.isfinite(a_) & np.isfinite(b_)
    a0, b0 = np.where(ok, a_, 0), np.where(ok, b_, 0)
    return ok & (a0.imag > 0) & (b0.imag > 0) & ((a0.real < 0) != (b0.real < 0))


def _crossings(sy, s, name, speeds, rho, flags, steps):
    """Flutter points of one branch (s at the speeds, NaN where absent) at its crossing ``steps``:
    speed and frequency by ``_refine``, the residual ||T v||/(||T||_F ||v||) of T(s) there."""
    out = []
    for i in steps:
        U, lf, done = _refine(sy, speeds[i], speeds[i + 1], s[i], s[i + 1])
        res = float(_null_vectors_direct(sy, np.array([U]), np.array([[lf]]), np.ones((1, 1), bool))[1][0, 0])
        if not done:
            flags.append(f"{name}: flutter point near U = {U:.6g} m/s did not converge")
        out.append(Crossing(kind="flutter", speed_m_s=U, frequency_hz=abs(lf.imag) / (2 * np.pi), branch=name,
                            density_kg_m3=float(rho), s=complex(0.0, lf.imag), onset=bool(s[i + 1].real > s[i].real),
                            dynamic_pressure_pa=0.5 * rho * U**2, residual=res))
    return out


def _sweep_density(problem, speeds, rho, options, flags, parts):
    P = problem.at(rho=rho)
    sy = _sweep_system(P, parts)
    lam, Vq, res, mac, first_eig = _follow(sy, speeds, options, flags)
    keep = _kept(lam)
    first, share = _shares(sy, speeds, lam, keep, first_eig)
    nan = np.nan + 1j * np.nan
    # every track's samples where kept, NaN elsewhere, in one pass (the branches copy their columns)
    S = np.where(keep, lam, nan)
    R = np.where(keep, res, np.nan)
    MAC = np.where(keep, mac, np.nan)
    V = np.where(keep[:, None, :], Vq, nan)
    cross = _crossing_steps(S)
    branches, flutter = [], []
    for j, name in _names(lam, Vq, first, share, P.M, P.names):
        branches.append(Branch(name=name, density_kg_m3=float(rho), speeds_m_s=speeds, s=S[:, j],
                               residuals=R[:, j], mac=MAC[:, j], vectors=V[:, :, j].T))
        if cross[:, j].any():
            flutter.extend(_crossings(sy, S[:, j], name, speeds, rho, flags, np.flatnonzero(cross[:, j])))
    return branches, flutter, divergence_crossings(P, rho, speeds)


def state_space_sweep(problem, speeds_m_s, densities_kg_m3, options: FlutterOptions | None = None,
                      progress=None) -> FlutterResult:
    """Roots of the rational model's flutter equation against speed from its state space.

    The contract of ``flutter.sweep.methods.METHODS``: (problem, speeds, densities, options,
    progress) -> FlutterResult with method "state_space". Lag roots are the branches whose names
    start with ``LAG_PREFIX`` (``root_kind``). No winding-number count is needed: the dense
    eigendecomposition returns all 2n + m roots; residuals ||T(s) v||/(||T||_F ||v||) are those
    of A(p) itself.
    """
    options = options or FlutterOptions()
    speeds = check_speeds(speeds_m_s)
    dens = check_densities(densities_kg_m3)
    parts = rational_model(problem)
    branches, flutter, divergence, humps, flags = [], [], [], [], []
    for d, rho in enumerate(dens):
        br, fl, dv = _sweep_density(problem, speeds, rho, options, flags, parts)
        branches.extend(br)
        flutter.extend(fl)
        divergence.extend(dv)
        for b in br:
            if root_kind(b.name) == "structural":  # humps are of structural modes (lag roots are real)
                humps.extend(find_humps(b, options.hump_g))
        if progress is not None:
            progress(d + 1, len(dens))
    flutter.sort(key=lambda c: (c.density_kg_m3, c.speed_m_s))
    return describe(FlutterResult(method="state_space", speeds_m_s=speeds, densities_kg_m3=tuple(dens),
                                  branches=tuple(branches), flutter=tuple(flutter), divergence=tuple(divergence),
                                  humps=tuple(humps), count_checks=(), modes=problem.names,
                                  methods=dict(STATE_SPACE_DESCRIPTIONS), options=options.to_dict(), flags=tuple(flags),
                                  region=None, unstable_at_start=unstable_at_start(branches, speeds)), problem)


