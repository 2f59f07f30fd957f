"""Aeroelastic state-space models of a flutter problem with rational aerodynamics (docs/statespace.md).

With A(p) = A0 + A1 p + A2 p^2 + D (p I - R)^-1 E p (``aero.rfa.RationalModel``), p = s L/U and
q_dyn = rho U^2/2 the flutter equation T(s) q = f (flutter.problem) is exactly

    Mb q'' + Cb q' + Kb q + Dl x = f,        x' = (U/L) R x + E q',

    Mb = M + (rho S L^3/2) A2,   Cb = C + (rho U S L^2/2) A1,   Kb = K + q_dyn S L A0,
    Dl = q_dyn S L D,

the lag states x [-] being the Laplace inverse of (p I - R)^-1 E p q. With the state
z = (q, q', x) this is z' = A z + B u, y = C z + D u (outputs q and q'), a real system of order
2n + m whose eigenvalues are the zeros of det T(s): det(sI - A) = det T(s) det(sI - (U/L) R)/det Mb.
The lag part is reduced to a minimal realization first (``flutter.realization``: per pole as
many states as the rank of its residue), so every eigenvalue is a root of the flutter equation;
those beyond the 2n structural ones are the aerodynamic-lag roots (near s = (U/L) p_j).

Inputs: the generalized forces f [N m] on the free coordinates and, when a coordinate ``flap`` is
prescribed, its motion delta, delta', delta'' (entering through the p, p^2 terms of A and the
structural coupling column M_qf, C_qf, K_qf, and driving the lag states through E_f delta'), or,
with ``actuator=(omega_a, zeta_a)``, the command delta_c of the actuator
delta'' = omega_a^2 (delta_c - delta) - 2 zeta_a omega_a delta' (delta, delta' then states).

The state matrix is A(U) = S0 + U S1 + U^2 S2 at fixed rho with Mb independent of U, so a sweep
over speeds is one stacked eigendecomposition; roots are followed from speed to speed by the
rules of the nonlinear method (flutter.tracking): predicted eigenvalue distance (the tangent
dlambda/dU = l^H A'(U) r at the first speed, secants after it) plus (1 - MAC) of the coordinate
part of the eigenvectors, optimal assignment (``linear_sum_assignment``), the interval halved
when the assignment is ambiguous (docs/statespace.md section 2). Each root is
labelled "structural" or "lag" by its lag participation sum_{k in lag} conj(l_k) r_k at the first
speed (left and right eigenvectors with l^H r = 1): above 1/2 it is a lag root.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.optimize import linear_sum_assignment

from .nep import beyn, winding_number
from .options import FlutterOptions
from .realization import is_rational, lag_realization
from .result import Branch, Crossing, FlutterResult, unstable_at_start
from .roots import check_densities, check_speeds, describe, divergence_crossings, find_humps, name_roots
from .tracking import refine_crossing

__all__ = ["StateSpaceMatrices", "StateSpaceRoots", "RationalParts", "rational_parts", "state_space_matrices",
           "aeroelastic_state_space", "state_space_roots", "state_matrix_stack", "state_space_sweep",
           "signal_names", "default_flap", "root_kind", "ContourCheck", "contour_check", "STATE_SPACE_METHODS",
           "LAG_PREFIX"]

LAG_PREFIX = "lag:"   # branch names of aerodynamic-lag roots: "lag:1", "lag:2", ... (by |s| at the first speed)
LAG_SHARE = 0.5       # lag participation above which a root is an aerodynamic-lag root
REAL_TOL = 1e-9
NULL_SHIFT = 1e-14    # relative diagonal shift of the inverse iteration for the eigenvectors
CLUSTER_TOL = 1e-6    # eigenvalues within this relative distance are one degenerate group in the assignment

STATE_SPACE_METHODS = {
    "eigensolver": "all 2n + m eigenvalues of the real state matrix (LAPACK geev on the stacked speeds), "
                   "minimal realization of the lag part (one state per unit of residue rank)",
    "tracking": "predicted eigenvalue (dlambda/dU = l^H dA/dU r) distance + (1 - MAC) of the coordinate part, "
                "scipy linear_sum_assignment, speed interval halved when ambiguous",
    "labels": "lag participation sum_lag conj(l_k) r_k > 1/2 at the first speed: aerodynamic-lag root",
    "flutter_points": "Newton on Re lambda(U) = 0 with dlambda/dU on T(s) of the rational model (bracketed)",
    "divergence": "generalized eigenproblem det(K + q S L A(0)) = 0 in q",
}


class StateSpaceMatrices(NamedTuple):
    """z' = A z + B u, y = C z + D u; ``state_names`` of z (q_i, dq_i, x_k[, delta, ddelta])."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_names: tuple


class StateSpaceRoots(NamedTuple):
    """Eigenvalues of the free system at one speed (all 2n + m, in LAPACK's order).

    s : (ns,) complex [rad/s]
    right : (ns, ns) complex, unit right eigenvectors (columns); right[:n] is T(s)'s right vector
    left : (ns, ns) complex, left eigenvectors with left^H right = I
    kinds : tuple of "structural" | "lag"
    lag_participation : (ns,) float, Re sum_{k in lag} conj(l_k) r_k
    residues : (ns, n, n) complex, Res_{s = lambda} T(s)^-1 = r_q l_dq^H Mb^-1
    """

    s: np.ndarray
    right: np.ndarray
    left: np.ndarray
    kinds: tuple
    lag_participation: np.ndarray
    residues: np.ndarray


class RationalParts(NamedTuple):
    """A0, A1, A2 (n, n) of the kept coordinates and the minimal lag realization (D, R, E)."""

    A0: np.ndarray
    A1: np.ndarray
    A2: np.ndarray
    D: np.ndarray
    R: np.ndarray
    E: np.ndarray
    poles: np.ndarray
    ranks: np.ndarray


def rational_parts(problem) -> RationalParts:
    """The rational form of ``problem.aero`` on the problem's coordinates, lag part minimal.

    Raises
    ------
    ValueError
        The aerodynamic model is not rational (no A0, A1, A2, D, R, E): a model with a branch
        cut (phi, Theodorsen, the oscillating solver) has no finite state space.
    """
    aero = problem.aero
    if not is_rational(aero):
        raise ValueError(f"`aero` must be a rational model (A0, A1, A2, D, R, E) for a state space, "
                         f"got {type(aero).__name__}: fit it first (aero.rfa)")
    idx = np.arange(np.asarray(aero.A0).shape[0]) if problem.index is None else np.asarray(problem.index)
    sub = np.ix_(idx, idx)
    lag = lag_realization(aero.D, aero.R, aero.E, idx)
    return RationalParts(np.asarray(aero.A0, float)[sub], np.asarray(aero.A1, float)[sub],
                         np.asarray(aero.A2, float)[sub], lag.D, lag.R, lag.E, lag.poles, lag.ranks)


def default_flap(names):
    """The control-surface coordinate of a problem ("flap" or "flap_rotation"), or None."""
    for cand in ("flap", "flap_rotation"):
        if cand in names:
            return cand
    return None


def root_kind(name: str) -> str:
    """"lag" for an aerodynamic-lag branch name, else "structural"."""
    return "lag" if name.startswith(LAG_PREFIX) else "structural"


# ----------------------------------------------------------------------------- matrices


def _split(problem, flap):
    names = problem.names
    if flap is None:
        return np.arange(problem.n), np.zeros(0, int)
    if flap not in names:
        raise ValueError(f"`flap` must name a coordinate of the problem {list(names)}, got {flap!r}")
    f = names.index(flap)
    return np.array([i for i in range(problem.n) if i != f]), np.array([f])


def _coefficients(problem, parts=None):
    """U-independent pieces at the problem's density: Mb, C, K, c0 A0 (x U^2), c1 A1 (x U), c0 D."""
    parts = parts or rational_parts(problem)
    rho, S, L = problem.rho, problem.S, problem.L
    Mb = problem.M + 0.5 * rho * S * L**3 * parts.A2
    return dict(Mb=Mb, C=np.asarray(problem.C, float), K=np.asarray(problem.K, float),
                K2=0.5 * rho * S * L * parts.A0, C1=0.5 * rho * S * L**2 * parts.A1,
                D2=0.5 * rho * S * L * parts.D, R1=parts.R / L, E=parts.E, parts=parts)


def _check_actuator(actuator):
    if actuator is None:
        return None
    try:
        w, z = (float(v) for v in actuator)
    except (TypeError, ValueError):
        raise ValueError(f"`actuator` must be (omega_rad_s, zeta), got {actuator!r}") from None
    if not (np.isfinite(w) and w > 0 and np.isfinite(z) and z >= 0):
        raise ValueError(f"`actuator` needs omega_rad_s > 0 and zeta >= 0, got {actuator!r}")
    return w, z


def state_space_matrices(problem, flap=None, actuator=None) -> StateSpaceMatrices:
    """Real state-space matrices of the aeroelastic system at the problem's U and rho.

    Parameters
    ----------
    problem : FlutterProblem
        With a rational ``aero`` (A0, A1, A2, D, R, E).
    flap : str, optional
        Coordinate whose motion is prescribed (an input, not a state); default none (all free).
    actuator : (omega_a [rad/s], zeta_a), optional
        With ``flap``: the flap follows delta'' = omega_a^2 (delta_c - delta) - 2 zeta_a omega_a
        delta' and the input is delta_c [rad or -] (delta, delta' become states).

    Returns
    -------
    StateSpaceMatrices
        A (ns, ns), B (ns, ni), C (2 nq, ns), D (2 nq, ni) and the state names. Inputs in
        order: forces f on the free coordinates [N m], then (delta, delta', delta'') or delta_c;
        outputs q then q' of the free coordinates (``signal_names``).
    """
    act = _check_actuator(actuator)
    if act is not None and flap is None:
        raise ValueError("`actuator` needs `flap` (the coordinate it moves)")
    co = _coefficients(problem)
    U = problem.U
    Q, F = _split(problem, flap)
    nq, m = Q.size, co["R1"].shape[0]
    Mi = np.linalg.inv(co["Mb"][np.ix_(Q, Q)])
    Kb = co["K"] + U**2 * co["K2"]
    Cb = co["C"] + U * co["C1"]
    Mb = co["Mb"]
    Dl = U**2 * co["D2"]
    I = np.eye(nq)
    A = np.zeros((2 * nq + m, 2 * nq + m))
    A[:nq, nq:2 * nq] = I
    A[nq:2 * nq, :nq] = -Mi @ Kb[np.ix_(Q, Q)]
    A[nq:2 * nq, nq:2 * nq] = -Mi @ Cb[np.ix_(Q, Q)]
    A[nq:2 * nq, 2 * nq:] = -Mi @ Dl[Q, :]
    A[2 * nq:, nq:2 * nq] = co["E"][:, Q]
    A[2 * nq:, 2 * nq:] = U * co["R1"]
    Bf = np.zeros((2 * nq + m, nq))
    Bf[nq:2 * nq] = Mi
    names = tuple([f"q:{problem.names[i]}" for i in Q] + [f"dq:{problem.names[i]}" for i in Q]
                  + [f"x:{k + 1}" for k in range(m)])
    if F.size == 0:
        B = Bf
    else:
        cK = -Mi @ Kb[np.ix_(Q, F)]
        cC = -Mi @ Cb[np.ix_(Q, F)]
        cM = -Mi @ Mb[np.ix_(Q, F)]
        Bd = np.zeros((2 * nq + m, 3))
        Bd[nq:2 * nq, 0:1], Bd[nq:2 * nq, 1:2], Bd[nq:2 * nq, 2:3] = cK, cC, cM
        Bd[2 * nq:, 1:2] = co["E"][:, F]
        if act is None:
            B = np.hstack([Bf, Bd])
        else:
            w, z = act
            # delta'' = w^2 (delta_c - delta) - 2 z w delta': columns of (delta, delta') into A, delta_c into B
            nz = 2 * nq + m
            Aa = np.zeros((nz + 2, nz + 2))
            Aa[:nz, :nz] = A
            Aa[:nz, nz] = Bd[:, 0] - w * w * Bd[:, 2]
            Aa[:nz, nz + 1] = Bd[:, 1] - 2 * z * w * Bd[:, 2]
            Aa[nz, nz + 1] = 1.0
            Aa[nz + 1, nz] = -w * w
            Aa[nz + 1, nz + 1] = -2 * z * w
            B = np.zeros((nz + 2, nq + 1))
            B[:nz, :nq] = Bf
            B[:nz, nq] = w * w * Bd[:, 2]
            B[nz + 1, nq] = w * w
            A = Aa
            fl = problem.names[F[0]]
            names = names + (f"q:{fl}", f"dq:{fl}")
    C = np.zeros((2 * nq, A.shape[0]))
    C[:, :2 * nq] = np.eye(2 * nq)
    return StateSpaceMatrices(A, B, C, np.zeros((2 * nq, B.shape[1])), names)


def signal_names(problem, flap=None, actuator=None):
    """(input names, output names) of ``state_space_matrices`` with the same arguments."""
    Q, F = _split(problem, flap)
    fq = [f"f:{problem.names[i]}" for i in Q]
    if F.size:
        fl = problem.names[F[0]]
        fq += [f"{fl}_command"] if actuator is not None else [fl, f"d{fl}", f"dd{fl}"]
    out = [f"q:{problem.names[i]}" for i in Q] + [f"dq:{problem.names[i]}" for i in Q]
    return tuple(fq), tuple(out)


def aeroelastic_state_space(problem, flap=None, actuator=None):
    """``control.StateSpace`` of ``state_space_matrices`` with named states, inputs and outputs."""
    import control

    A, B, C, D, states = state_space_matrices(problem, flap, actuator)
    inputs, outputs = signal_names(problem, flap, actuator)
    return control.ss(A, B, C, D, states=list(states), inputs=list(inputs), outputs=list(outputs),
                      name="aeroelastic")


# ----------------------------------------------------------------------------- eigenvalues


def _speed_parts(problem, co=None):
    """S0, S1, S2 with A(U) = S0 + U S1 + U^2 S2 (free system) at the problem's density."""
    co = co or _coefficients(problem)
    n, m = problem.n, co["R1"].shape[0]
    Mi = np.linalg.inv(co["Mb"])
    ns = 2 * n + m
    S0, S1, S2 = np.zeros((ns, ns)), np.zeros((ns, ns)), np.zeros((ns, ns))
    S0[:n, n:2 * n] = np.eye(n)
    S0[n:2 * n, :n] = -Mi @ co["K"]
    S0[n:2 * n, n:2 * n] = -Mi @ co["C"]
    S0[2 * n:, n:2 * n] = co["E"]
    S1[n:2 * n, n:2 * n] = -Mi @ co["C1"]
    S1[2 * n:, 2 * n:] = co["R1"]
    S2[n:2 * n, :n] = -Mi @ co["K2"]
    S2[n:2 * n, 2 * n:] = -Mi @ co["D2"]
    return S0, S1, S2, Mi


def state_matrix_stack(problem, speeds_m_s):
    """State matrices A(U) of the free system at many speeds, (N, ns, ns), and dA/dU (N, ns, ns)."""
    S0, S1, S2, _ = _speed_parts(problem)
    U = np.asarray(speeds_m_s, dtype=float)[:, None, None]
    return S0 + U * S1 + (U * U) * S2, S1 + (2.0 * U) * S2


def _lag_share(W, V, n):
    """Re sum_{k in lag} conj(l_k) r_k per eigenvector; W = V^-1 (rows l^H), V (ns, ns)."""
    return np.einsum("jk,kj->j", W[:, 2 * n:], V[2 * n:, :]).real


def state_space_roots(problem) -> StateSpaceRoots:
    """All eigenvalues of the free aeroelastic system at the problem's U and rho, labelled.

    Returns
    -------
    StateSpaceRoots
        Eigenvalues s [rad/s] (the zeros of det T(s) of the rational model), right and left
        eigenvectors (left^H right = I), kinds ("lag" when the lag participation exceeds 1/2),
        and the residues of T(s)^-1 at each eigenvalue (for Laplace inversion by residues).
    """
    S0, S1, S2, Mi = _speed_parts(problem)
    U = problem.U
    lam, V = np.linalg.eig(S0 + U * S1 + U * U * S2)
    Wh = np.linalg.inv(V)
    n = problem.n
    share = _lag_share(Wh, V, n)
    kinds = tuple("lag" if x > LAG_SHARE else "structural" for x in share)
    res = np.einsum("ij,jk->jik", V[:n, :], Wh[:, n:2 * n] @ Mi)
    return StateSpaceRoots(lam, V, Wh.conj().T, kinds, share, res)


# ----------------------------------------------------------------------------- sweep


def _sweep_system(problem, parts):
    """What a sweep at the problem's density needs: A(U) = S0 + U S1 + U^2 S2, Mb^-1, and the lag
    part diagonalized once (R/L = X diag(mu) X^-1) to assemble T(s) at many roots."""
    co = _coefficients(problem, parts)
    S0, S1, S2, Mi = _speed_parts(problem, co)
    m = co["R1"].shape[0]
    if m:
        mu, X = np.linalg.eig(co["R1"])
        DX, XE = co["D2"] @ X, np.linalg.solve(X, co["E"])
    else:
        mu, DX, XE = np.zeros(0), np.zeros((problem.n, 0)), np.zeros((0, problem.n))
    rng = np.random.default_rng(12345)
    probe = rng.standard_normal(problem.n) + 1j * rng.standard_normal(problem.n)
    # T(s; U) = sum_k basis_k(s, U) Z_k with basis (s^2, s, U s, 1, U^2, U^2 s/(s - U mu_j)) and
    # Z_k the flattened (n, n) coefficients (the lag rows Z[j, (i, l)] = DX[i, j] XE[j, l]): one product
    n2 = problem.n**2
    Z = np.vstack([co["Mb"].reshape(1, n2), co["C"].reshape(1, n2), co["C1"].reshape(1, n2),
                   co["K"].reshape(1, n2), co["K2"].reshape(1, n2),
                   (DX.T[:, :, None] * XE[:, None, :]).reshape(mu.size, n2)]).astype(complex)
    return dict(S=(S0, S1, S2), Mi=Mi, co=co, mu=mu, Z=Z, n=problem.n, probe=probe)


def _T_batch(sy, U, lam):
    """T(lam; U) = Mb s^2 + Cb s + Kb + Dl (sI - U R/L)^-1 E s from the realization; U (N,), lam (N, k)."""
    U = np.broadcast_to(np.asarray(U, float)[:, None], lam.shape)
    U2 = U * U
    basis = np.empty(lam.shape + (5 + sy["mu"].size,), complex)
    basis[..., 0], basis[..., 1], basis[..., 2], basis[..., 3], basis[..., 4] = lam * lam, lam, U * lam, 1.0, U2
    if sy["mu"].size:
        basis[..., 5:] = (U2 * lam)[..., None] / (lam[..., None] - U[..., None] * sy["mu"])
    n = sy["n"]
    return (basis @ sy["Z"]).reshape(lam.shape + (n, n))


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
        v, r = _null_vectors_direct(sy, U, lam, ~lower)
        idx = np.nonzero(lower)
        v[idx[0], :, idx[1]] = v[idx[0], :, idx[1] - 1].conj()
        r[idx] = r[idx[0], idx[1] - 1]
        return v, r
    return _null_vectors_direct(sy, U, lam, np.ones(lam.shape, bool))


def _null_vectors_direct(sy, U, lam, mask):
    """_null_vectors at the roots ``mask`` (others left zero)."""
    rows, cols = np.nonzero(mask)
    n = sy["n"]
    v_all = np.zeros(lam.shape + (n,), complex)
    r_all = np.full(lam.shape, np.nan)
    T = _T_batch(sy, np.asarray(U, float)[rows], lam[rows, cols][:, None])[:, 0]
    b = np.broadcast_to(sy["probe"], T.shape[:-1])[..., None]
    # shifted by 1e-14 ||T||: a T singular in floating point (a real root) stays solvable, and the
    # solution is the null vector to about 1e-14 over the gap to the next singular value
    tnorm = np.linalg.norm(T.reshape(T.shape[0], -1), axis=1)
    Ts = T.copy()
    diag = np.arange(n)
    Ts[:, diag, diag] += (NULL_SHIFT * tnorm)[:, None]
    with np.errstate(all="ignore"):
        try:
            v = np.linalg.solve(Ts, b)[..., 0]
        except np.linalg.LinAlgError:
            v = np.full(T.shape[:-1], np.nan, complex)
    bad = ~np.all(np.isfinite(v), axis=-1)
    if np.any(bad):  # T exactly singular in floating point: its right singular vector
        v[bad] = np.linalg.svd(T[bad])[2][..., -1, :].conj()
    v = v / np.linalg.norm(v, axis=-1, keepdims=True)
    r = np.linalg.norm((T @ v[..., None])[..., 0], axis=-1) / tnorm
    v_all[rows, cols], r_all[rows, cols] = v, r
    return np.moveaxis(v_all, -1, -2), r_all  # (N, n, k), (N, k)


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
    S0, S1, S2 = sy["S"]
    U = np.asarray(speeds, dtype=float)[:, None, None]
    return S0 + U * S1 + (U * U) * S2


def _follow(sy, speeds, options, flags):
    """All eigenvalues at all speeds in tracked order: lam (N, ns), Vq (N, n, ns), residuals and MAC (N, ns).

    Eigenvalues by one stacked LAPACK call; the coordinate part of the eigenvectors by inverse
    iteration on T (n x n, batched); the exact tangent dlambda/dU = l^H A'(U) r at the first speed
    and secants after it as the predictor; MAC of consecutive speeds in one batched product.
    """
    lam = np.linalg.eigvals(_stack(sy, speeds))
    l0, V0, W0 = _full(sy, speeds[0])
    lam[0] = l0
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
    two = np.partition(Dst, 1, axis=2)[:, :, :2]  # the nearest two distances of each row
    other = np.where(own <= two[:, :, 0], two[:, :, 1], two[:, :, 0])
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


def _triplet(sy, U, target):
    """(U, lambda, v, w, dlambda/dU) of the eigenvalue nearest ``target`` at U (for refine_crossing)."""
    n = sy["n"]
    l, V, W = _full(sy, U)
    k = int(np.argmin(np.abs(l - target)))
    S0, S1, S2 = sy["S"]
    d = W[k] @ (S1 + 2.0 * U * S2) @ V[:, k]
    v = V[:n, k] / np.linalg.norm(V[:n, k])
    w = sy["Mi"].conj().T @ W[k, n:2 * n].conj()
    return (float(U), complex(l[k]), v, w / np.linalg.norm(w), complex(d))


def _crossings(sy, problem, s, name, speeds, rho, flags):
    """Flutter points of one branch (s at the speeds, NaN where absent) between grid speeds."""
    a_, b_ = s[:-1], s[1:]
    ok = np.isfinite(a_) & np.isfinite(b_)
    a0, b0 = np.where(ok, a_, 0), np.where(ok, b_, 0)
    out = []
    for i in np.flatnonzero(ok & (a0.imag > 0) & (b0.imag > 0) & ((a0.real < 0) != (b0.real < 0))):
        pa = _triplet(sy, speeds[i], s[i])
        pb = _triplet(sy, speeds[i + 1], s[i + 1])
        U, lf, v, res, done = refine_crossing(problem, pa, pb)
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
    branches, flutter = [], []
    for j, name in _names(lam, Vq, first, share, P.M, P.names):
        s = np.where(keep[:, j], lam[:, j], nan)
        branches.append(Branch(name=name, density_kg_m3=float(rho), speeds_m_s=speeds, s=s,
                               residuals=np.where(keep[:, j], res[:, j], np.nan),
                               mac=np.where(keep[:, j], mac[:, j], np.nan),
                               vectors=np.where(keep[None, :, j], Vq[:, :, j].T, nan)))
        flutter.extend(_crossings(sy, P, s, name, speeds, rho, flags))
    return branches, flutter, divergence_crossings(P, rho, speeds)


def state_space_sweep(problem, speeds_m_s, densities_kg_m3, options: FlutterOptions | None = None,
                      progress=None) -> FlutterResult:
    """Roots of the rational model's flutter equation against speed from its state space.

    The contract of ``flutter.tracking.METHODS``: (problem, speeds, densities, options,
    progress) -> FlutterResult with method "state_space". Lag roots are the branches whose names
    start with ``LAG_PREFIX`` (``root_kind``). No winding-number count is needed: the dense
    eigendecomposition returns all 2n + m roots; residuals ||T(s) v||/(||T||_F ||v||) are those
    of A(p) itself.
    """
    options = options or FlutterOptions()
    speeds = check_speeds(speeds_m_s)
    dens = check_densities(densities_kg_m3)
    parts = rational_parts(problem)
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
                                  methods=dict(STATE_SPACE_METHODS), options=options.to_dict(), flags=tuple(flags),
                                  region=None, unstable_at_start=unstable_at_start(branches, speeds)), problem)


# ----------------------------------------------------------------------------- NEP consistency


class ContourCheck(NamedTuple):
    """The NEP solver on T(s) of a rational model inside an s-plane contour, with its count.

    roots : flutter.nep.NEPResult (Beyn + Newton, all zeros of det T inside)
    winding : int, winding number of det T along the contour
    resolved : bool, the winding count met its phase-step limit
    poles : (J,) complex [rad/s], poles of T inside; ranks : (J,) int, ranks of their residues
    zeros_certified : int, winding + sum(ranks): the number of zeros inside by the argument principle
    certified : bool, resolved and the solver found exactly ``zeros_certified`` converged zeros
    """

    roots: object
    winding: int
    resolved: bool
    poles: np.ndarray
    ranks: np.ndarray
    zeros_certified: int
    certified: bool


def contour_check(problem, contour, n_nodes: int = 128, **beyn_options) -> ContourCheck:
    """Zeros of det T(s) inside ``contour`` (s-plane Circle or Ellipse) and their certified count.

    T(s) of a rational model is meromorphic: by the argument principle the winding number of
    det T is (zeros inside) - (poles inside, each counted with the rank of its residue), e.g.
    -rank on a circle around a pole alone, 0 around a pole and the lag root beside it. Beyn's
    method integrates T(s)^-1, analytic at the poles, so it sees the zeros only; its moment growth
    is left to the rank test (``count=False``) and the count is checked here.
    """
    res = beyn(problem, contour, n_nodes=n_nodes, count=False, **beyn_options)
    wc = winding_number(problem, contour, n_nodes)
    s, r = problem.aero_poles()
    inside = contour.contains(s) if s.size else np.zeros(0, bool)
    zeros = int(wc.count + np.sum(r[inside]))
    return ContourCheck(res, int(wc.count), bool(wc.resolved), s[inside], r[inside], zeros,
                        bool(wc.resolved and res.n_inside == zeros and np.all(res.converged)))
