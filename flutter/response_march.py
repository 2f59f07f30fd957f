"""Time marching of the flutter equation with the aerodynamic forces as convolutions (docs/response.md).

No Laplace transform: Stark's Eq. 10 integrated by parts (zero initial state) reads, in the
dimensionless time tau = t U/L,

    K(tau) = A0' q + A1' q' + A2 q'' + int_0^tau G1(tau - s) q(s) ds + int_0^tau G2(tau - s) q'(s) ds

with, for a common deficiency function C^r(t) = C^r(0) phi(t) (phi(0) = 1),

    A0' = K1(inf) - C1(0),  A1' = K2(inf) + D1 - C2(0),  A2 = D2,  G_r(tau) = -C^r(0) phi'(tau)

(phi = (1 + t/T)^-k for the phi model, 2(1 - Phi_Wagner) for exact Theodorsen). A rational
model A0 + A1 p + A2 p^2 + D (pI - R)^-1 E p gives A0' = A0 + D E, A1' = A1, G1 = D R e^(R tau) E,
G2 = 0. The solver's raw indicial coefficients give G_r = -dC^r/dtau of the tabulated
C^r(t_k) = K^r(inf) - K^r(t_k) (piecewise linear).

Every kernel is a sum of terms c_k(tau) B_k. The equations of motion

    M q.. + C q. + K q + q_dyn S L K(t) = f(t)

are integrated with Newmark's average-acceleration rule (beta = 1/4, gamma = 1/2) and the
convolutions with the trapezoidal rule on the same steps (the current-step term enters the
implicit matrix, factored once). Both are second order: two or more step sizes h, h/2, ...
give Richardson's extrapolation, its error estimate and the observed order.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from scipy import special

__all__ = ["TimeDomainAero", "time_domain_aero", "raw_indicial_aero", "march", "wagner_rate",
           "MarchError"]


class MarchError(ValueError):
    """A time-marching input that breaks a rule."""


# ----------------------------------------------------------------------------- Wagner's rate


_WU = (math.log(1e-15), math.log(40.0), 1.0 / 16.0)


def _wagner_rate_nodes():
    u = np.arange(_WU[0], _WU[1] + _WU[2] / 2, _WU[2])
    x = np.exp(u)
    k0, k1 = special.kve(0, x), special.kve(1, x)
    i0, i1 = special.ive(0, x), special.ive(1, x)
    g = np.exp(-2.0 * x) / (x * x * ((k1 - k0) ** 2 * np.exp(-4.0 * x) + np.pi ** 2 * (i0 + i1) ** 2))
    return x, _WU[2] * x * x * g          # d(ln x) x * (x g)


def wagner_rate(t):
    """dPhi/dt of Wagner's function, t in semichords (t >= 0).

    Phi(t) = 1 - int_0^inf e^(-x t) g(x) dx, g = 1/(x^2 [(K1 - K0)^2 + pi^2 (I0 + I1)^2]) (the jump
    of C(-ip)/p across the cut, docs/theodorsen.md), so Phi'(t) = int_0^inf x g(x) e^(-x t) dx,
    trapezoidal rule in ln x (step 1/16 on [1e-15, 40]).
    """
    t = np.asarray(t, dtype=float)
    x, w = _wagner_rate_nodes()
    flat = t.ravel()
    out = np.empty(flat.shape)
    for lo in range(0, flat.size, 2048):
        out[lo:lo + 2048] = np.exp(-np.outer(flat[lo:lo + 2048], x)) @ w
    return out.reshape(t.shape)


# ----------------------------------------------------------------------------- time-domain aero


@dataclass(frozen=True, eq=False)
class TimeDomainAero:
    """K(tau) of the module docstring for n coordinates.

    Attributes
    ----------
    A0, A1, A2 : (n, n) real
        A0', A1', A2 (dimensionless).
    kernel : callable
        tau (N,) [L/U] -> ((c1 (K1, N), B1 (K1, n, n)), (c2 (K2, N), B2 (K2, n, n))):
        G1(tau) = sum_k c1_k(tau) B1_k, G2 likewise (c may be complex; the force is real).
    source : str
        "phi", "theodorsen", "rational" or "indicial".
    """

    A0: np.ndarray
    A1: np.ndarray
    A2: np.ndarray
    kernel: object
    source: str


def _sub(a, idx):
    return a[np.ix_(idx, idx)]


def _deficiency_aero(aero, idx, dphi, source):
    m = {k: _sub(np.asarray(getattr(aero, k), float), idx) for k in ("K1_inf", "K2_inf", "D1", "D2", "C1_0", "C2_0")}

    def kernel(tau):
        c = dphi(np.asarray(tau, float))[None, :]
        return (c, -m["C1_0"][None]), (c, -m["C2_0"][None])

    return TimeDomainAero(m["K1_inf"] - m["C1_0"], m["K2_inf"] + m["D1"] - m["C2_0"], m["D2"], kernel, source)


def _rational_aero(aero, idx):
    idx = np.asarray(idx)
    A0, A1, A2 = (np.asarray(getattr(aero, k), float)[np.ix_(idx, idx)] for k in ("A0", "A1", "A2"))
    D, R, E = np.asarray(aero.D, float)[idx, :], np.asarray(aero.R, float), np.asarray(aero.E, float)[:, idx]
    n = idx.size
    if R.size == 0:
        empty = (np.zeros((0, 1)), np.zeros((0, n, n)))
        return TimeDomainAero(A0, A1, A2, lambda tau: ((np.zeros((0, np.size(tau))), empty[1]),
                                                        (np.zeros((0, np.size(tau))), empty[1])), "rational")
    lam, P = np.linalg.eig(R)
    Pinv = np.linalg.inv(P)
    left = (D @ R @ P).astype(complex)          # (n, m)
    right = (Pinv @ E).astype(complex)          # (m, n)
    B1 = np.einsum("al,lb->lab", left, right)

    def kernel(tau):
        c1 = np.exp(np.outer(lam, np.asarray(tau, float)))
        return (c1, B1), (np.zeros((0, c1.shape[1])), np.zeros((0, n, n)))

    return TimeDomainAero(A0 + D @ E, A1, A2, kernel, "rational")


def _is_rational(aero) -> bool:
    return all(hasattr(aero, k) for k in ("A0", "A1", "A2", "D", "R", "E"))


def time_domain_aero(aero, index) -> TimeDomainAero:
    """The time-domain form of an aerodynamic model (module docstring).

    Parameters
    ----------
    aero : aero.transfer.AeroModel, aero.transfer.TheodorsenModel or a rational model
        (attributes A0, A1, A2, D, R, E of docs/response.md).
    index : sequence of int
        The aerodynamic modes used (rows and columns), in order.

    Raises
    ------
    MarchError
        For a model with no time-domain form here.
    """
    from aero.transfer import AeroModel, TheodorsenModel

    idx = list(index)
    if isinstance(aero, AeroModel):
        T, k = aero.T, aero.k
        return _deficiency_aero(aero, idx, lambda tau: -(k / T) * (1.0 + tau / T) ** (-k - 1), "phi")
    if isinstance(aero, TheodorsenModel):
        return _deficiency_aero(aero, idx, lambda tau: -2.0 * wagner_rate(tau), "theodorsen")
    if _is_rational(aero):
        return _rational_aero(aero, idx)
    raise MarchError(f"`model`: time marching needs a phi, Theodorsen or rational model, got {type(aero).__name__}")


def raw_indicial_aero(aero, indicial, index) -> TimeDomainAero:
    """Time-domain aerodynamics with the solver's raw deficiency functions C^r(t_k).

    C^r(0) and the steady/apparent-mass matrices are those of ``aero`` (an ``AeroModel`` built
    from ``indicial``); G_r = -dC^r/dtau of the piecewise-linear C^r through (0, C^r(0)) and
    (t_k, K^r(inf) - K^r(t_k)), zero beyond the last step (valid for tau <= t_last only).
    """
    idx = list(index)
    base = time_domain_aero(aero, idx)
    t = np.concatenate([[0.0], np.asarray(indicial.t, float)])
    C = np.asarray(indicial.K_inf)[..., None] - np.asarray(indicial.K)       # (2, nm, nm, steps)
    C0 = np.stack([aero.C1_0, aero.C2_0])[..., None]
    C = np.concatenate([C0, C], axis=-1)[:, idx][:, :, idx]                    # (2, n, n, steps+1)
    slope = np.diff(C, axis=-1) / np.diff(t)                                   # (2, n, n, steps)
    n = len(idx)
    units = np.zeros((n * n, n, n))
    units[np.arange(n * n), np.repeat(np.arange(n), n), np.tile(np.arange(n), n)] = 1.0

    def kernel(tau):
        tau = np.asarray(tau, float)
        j = np.clip(np.searchsorted(t, tau, side="right") - 1, 0, t.size - 2)
        g = -slope[..., j]                                                     # (2, n, n, N)
        g = np.where(tau <= t[-1], g, 0.0)
        return (g[0].reshape(n * n, -1), units), (g[1].reshape(n * n, -1), units)

    return TimeDomainAero(base.A0, base.A1, base.A2, kernel, "indicial")


# ----------------------------------------------------------------------------- Newmark


@dataclass(frozen=True)
class _Marched:
    t: np.ndarray
    q: np.ndarray     # (N+1, n) full coordinates
    v: np.ndarray


def march(problem, td: TimeDomainAero, unknown, duration, n_steps, force, prescribed=None,
          initial_velocity=None) -> _Marched:
    """Newmark (beta = 1/4, gamma = 1/2) with trapezoidal convolutions (module docstring).

    Parameters
    ----------
    problem : FlutterProblem
        M, C, K, q_dyn, S, L, U (all n coordinates).
    td : TimeDomainAero
        For the same n coordinates.
    unknown : sequence of int
        Coordinates integrated; the others are prescribed.
    duration : float
        [s].
    n_steps : int
        Steps N (h = duration/N).
    force : callable
        t (N+1,) -> (N+1, n) generalized forces [N m] (rows of prescribed coordinates unused).
    prescribed : callable, optional
        t -> (q, qdot, qddot) each (N+1, n_prescribed) for the other coordinates.
    initial_velocity : (n_u,) array, optional
        qdot(0+) of the unknowns (an impulse: M_eff^-1 times the impulse).
    """
    n = problem.n
    u = np.asarray(unknown, int)
    j = np.setdiff1d(np.arange(n), u)
    h = duration / n_steps
    t = h * np.arange(n_steps + 1)
    qSL = problem.q_dyn * problem.S * problem.L
    r = problem.L / problem.U
    Me = problem.M + qSL * r * r * td.A2
    Ce = problem.C + qSL * r * td.A1
    Ke = problem.K + qSL * td.A0
    (c1, B1), (c2, B2) = td.kernel(t / r)
    c1 = c1 * (qSL / r)             # G1 in physical time (U/L) G1(t U/L), times q_dyn S L
    c2 = c2 * qSL
    K1 = Ke + 0.5 * h * np.real(np.einsum("k,kab->ab", c1[:, 0], B1))
    C1 = Ce + 0.5 * h * np.real(np.einsum("k,kab->ab", c2[:, 0], B2))
    beta, gamma = 0.25, 0.5
    S = Me[np.ix_(u, u)] + gamma * h * C1[np.ix_(u, u)] + beta * h * h * K1[np.ix_(u, u)]
    lu = scipy.linalg.lu_factor(S)
    F = np.asarray(force(t), float)
    Q = np.zeros((n_steps + 1, n))
    V = np.zeros((n_steps + 1, n))
    A = np.zeros((n_steps + 1, n))
    if j.size:
        pq, pv, pa = prescribed(t)
        Q[:, j], V[:, j], A[:, j] = pq, pv, pa
    if initial_velocity is not None:
        V[0, u] = initial_velocity
    A[0, u] = np.linalg.solve(Me[np.ix_(u, u)], F[0, u] - Ce[u] @ V[0] - Ke[u] @ Q[0] - Me[np.ix_(u, j)] @ A[0, j])
    for i in range(1, n_steps + 1):
        hist = np.zeros(n)
        if c1.shape[0]:
            z1 = c1[:, i:0:-1] @ Q[:i] - 0.5 * np.outer(c1[:, i], Q[0])
            hist += np.real(np.einsum("kab,kb->a", B1, z1))
        if c2.shape[0]:
            z2 = c2[:, i:0:-1] @ V[:i] - 0.5 * np.outer(c2[:, i], V[0])
            hist += np.real(np.einsum("kab,kb->a", B2, z2))
        hist *= h
        qt = Q[i - 1, u] + h * V[i - 1, u] + (0.5 - beta) * h * h * A[i - 1, u]
        vt = V[i - 1, u] + (1.0 - gamma) * h * A[i - 1, u]
        rhs = F[i, u] - C1[np.ix_(u, u)] @ vt - K1[np.ix_(u, u)] @ qt - hist[u]
        if j.size:
            rhs -= Me[np.ix_(u, j)] @ A[i, j] + C1[np.ix_(u, j)] @ V[i, j] + K1[np.ix_(u, j)] @ Q[i, j]
        a = scipy.linalg.lu_solve(lu, rhs)
        A[i, u] = a
        Q[i, u] = qt + beta * h * h * a
        V[i, u] = vt + gamma * h * a
    return _Marched(t, Q, V)
