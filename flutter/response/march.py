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

from aero.rational import is_rational

__all__ = ["TimeDomainAero", "time_domain_aero", "raw_indicial_aero", "march", "wagner_rate",
           "MarchError"]


class MarchError(ValueError):
    """A time-marching input that breaks a rule."""


# ----------------------------------------------------------------------------- Wagner's rate


_WU = (math.log(1e-15), math.log(40.0), 1.0 / 16.0)


def _wagner_rate_nodes(step=_WU[2], lo=1e-15):
    u = np.arange(math.log(lo), _WU[1] + step / 2, step)
    x = np.exp(u)
    from scipy import special
    k0, k1 = special.kve(0, x), special.kve(1, x)
    i0, i1 = special.ive(0, x), special.ive(1, x)
    g = np.exp(-2.0 * x) / (x * x * ((k1 - k0) ** 2 * np.exp(-4.0 * x) + np.pi ** 2 * (i0 + i1) ** 2))
    return x, step * x * x * g          # d(ln x) x * (x g)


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
    exponentials : tuple of (lam (L,), alpha (L,), B (n, n), r)
        Kernel groups G_r(tau) += sum_l alpha_l e^(lam_l tau) B, r = 1 (acts on q) or 2 (on q')
        [lam in U/L]; complex groups come with their conjugates (the force is the real part).
    sampled : callable or None
        tau (N,) -> ((c1 (K1, N), B1 (K1, n, n)), (c2 (K2, N), B2 (K2, n, n))) for kernels given as
        tables (the raw indicial functions): G_r(tau) = sum_k c_k(tau) B_k.
    source : str
        "phi", "theodorsen", "rational" or "indicial".
    """

    A0: np.ndarray
    A1: np.ndarray
    A2: np.ndarray
    exponentials: tuple
    sampled: object
    source: str


def _sub(a, idx):
    return a[np.ix_(idx, idx)]


def _phi_rate_exponentials(T, k, step=0.25, y_range=(-20.0, 5.0)):
    """phi'(tau) = -(k/T)(1 + tau/T)^-(k+1) as sum_l alpha_l e^(-lam_l tau):
    (1 + x)^-m = (1/Gamma(m)) int e^(m y - e^y) e^(-e^y x) dy (u = e^y), trapezoidal in y
    (101 terms; measured <= 1e-12 relative for k = 1, 3 and 0 <= tau <= 60 T)."""
    m = k + 1
    y = np.arange(y_range[0], y_range[1] + step / 2, step)
    alpha = -(k / T) * step * np.exp(m * y - np.exp(y)) / math.gamma(m)
    return -np.exp(y) / T, alpha


def _wagner_rate_exponentials():
    """phi'(tau) = -2 Phi_Wagner'(tau) as sum_l alpha_l e^(-x_l tau) (the cut integral of ``wagner_rate``)."""
    x, w = _wagner_rate_nodes(step=0.125, lo=1e-12)
    return -x, -2.0 * w


def _deficiency_aero(aero, idx, lam, alpha, source):
    m = {k: _sub(np.asarray(getattr(aero, k), float), idx) for k in ("K1_inf", "K2_inf", "D1", "D2", "C1_0", "C2_0")}
    groups = ((lam, alpha, -m["C1_0"], 1), (lam, alpha, -m["C2_0"], 2))
    return TimeDomainAero(m["K1_inf"] - m["C1_0"], m["K2_inf"] + m["D1"] - m["C2_0"], m["D2"], groups, None, source)


def _rational_aero(rat):
    """Time-domain form of a ``RationalModel`` (already on the used coordinates): one exponential
    group per eigenvalue of R, D (pI - R)^-1 E p = D E + D R (pI - R)^-1 E."""
    if rat.n_lag == 0:
        return TimeDomainAero(rat.A0, rat.A1, rat.A2, (), None, "rational")
    lam, Dv, Ev = rat.modal
    left = Dv * lam                              # (D R X): D X diag(lam)
    groups = tuple((np.array([lam[l]]), np.ones(1), np.outer(left[:, l], Ev[l]), 1) for l in range(lam.size))
    return TimeDomainAero(rat.A0 + rat.D @ rat.E, rat.A1, rat.A2, groups, None, "rational")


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
        return _deficiency_aero(aero, idx, *_phi_rate_exponentials(aero.T, aero.k), "phi")
    if isinstance(aero, TheodorsenModel):
        return _deficiency_aero(aero, idx, *_wagner_rate_exponentials(), "theodorsen")
    if is_rational(aero):
        return _rational_aero(aero.subset([aero.names[i] for i in idx]))
    raise MarchError("`model`: time marching needs a phi, Theodorsen or rational model, got the oscillating solver "
                     "or another model without a time-domain form")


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

    return TimeDomainAero(base.A0, base.A1, base.A2, (), kernel, "indicial")


# ----------------------------------------------------------------------------- Newmark


@dataclass(frozen=True)
class _Marched:
    t: np.ndarray
    q: np.ndarray     # (N+1, n) full coordinates
    v: np.ndarray


def march(problem, td: TimeDomainAero, unknown, duration, n_steps, force, prescribed=None,
          initial_velocity=None) -> _Marched:
    """Newmark (beta = 1/4, gamma = 1/2) with trapezoidal convolutions (module docstring).

    Exponential kernel groups are convolved recursively (P_l <- e^(lam_l h) P_l + y_n, the
    same trapezoidal sum in O(L) per step); sampled kernels by the direct sum.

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
    # exponential groups in physical time, acting on y = (q, qdot): rate lam/r, weights
    # alpha qSL/r on q and alpha qSL on qdot; groups with the same rates share one recursion
    groups = _merged_groups(td.exponentials, n, r, qSL)
    K1, C1 = Ke.astype(complex), Ce.astype(complex)
    for lam, alpha, B in groups:
        G0 = 0.5 * h * alpha.sum() * B
        K1, C1 = K1 + G0[:, :n], C1 + G0[:, n:]
    sampled = td.sampled(t / r) if td.sampled is not None else None
    if sampled is not None:
        (c1, B1), (c2, B2) = sampled
        c1, c2 = c1 * (qSL / r), c2 * qSL
        K1 = K1 + 0.5 * h * np.einsum("k,kab->ab", c1[:, 0], B1)
        C1 = C1 + 0.5 * h * np.einsum("k,kab->ab", c2[:, 0], B2)
    K1, C1 = K1.real, C1.real
    beta, gamma = 0.25, 0.5
    uu, uj = np.ix_(u, u), np.ix_(u, j)
    Sinv = np.linalg.inv(Me[uu] + gamma * h * C1[uu] + beta * h * h * K1[uu])
    C1uu, K1uu, C1uj, K1uj, Meuj = C1[uu], K1[uu], C1[uj], K1[uj], Me[uj]
    F = np.asarray(force(t), float)
    Q = np.zeros((n_steps + 1, n))
    V = np.zeros((n_steps + 1, n))
    A = np.zeros((n_steps + 1, n))
    if j.size:
        pq, pv, pa = prescribed(t)
        Q[:, j], V[:, j], A[:, j] = pq, pv, pa
    if initial_velocity is not None:
        V[0, u] = initial_velocity
    A[0, u] = np.linalg.solve(Me[uu], F[0, u] - Ce[u] @ V[0] - Ke[u] @ Q[0] - Meuj @ A[0, j])
    y0 = np.concatenate([Q[0], V[0]])
    decay = [np.exp(lam * h)[:, None] for lam, _a, _B in groups]
    wdecay = [alpha * np.exp(lam * h) for lam, alpha, _B in groups]
    start = [(alpha * np.exp(np.outer(t, lam))).sum(axis=1) for lam, alpha, _B in groups]   # sum alpha e^(lam t_i)
    run = [np.outer(np.ones(lam.size), y0).astype(complex) for lam, _a, _B in groups]
    forced = F[:, u] - (A[:, j] @ Meuj.T if j.size else 0.0)
    for i in range(1, n_steps + 1):
        hist = np.zeros(n, complex)
        for g, (lam, alpha, B) in enumerate(groups):
            hist += B @ (wdecay[g] @ run[g] - 0.5 * start[g][i] * y0)
        if sampled is not None:
            if c1.shape[0]:
                hist += np.einsum("kab,kb->a", B1, c1[:, i:0:-1] @ Q[:i] - 0.5 * np.outer(c1[:, i], Q[0]))
            if c2.shape[0]:
                hist += np.einsum("kab,kb->a", B2, c2[:, i:0:-1] @ V[:i] - 0.5 * np.outer(c2[:, i], V[0]))
        hist = h * hist.real
        qt = Q[i - 1, u] + h * V[i - 1, u] + (0.5 - beta) * h * h * A[i - 1, u]
        vt = V[i - 1, u] + (1.0 - gamma) * h * A[i - 1, u]
        rhs = forced[i] - C1uu @ vt - K1uu @ qt - hist[u]
        if j.size:
            rhs -= C1uj @ V[i, j] + K1uj @ Q[i, j]
        a = Sinv @ rhs
        A[i, u] = a
        Q[i, u] = qt + beta * h * h * a
        V[i, u] = vt + gamma * h * a
        if groups:
            y = np.concatenate([Q[i], V[i]])
            for g in range(len(groups)):
                run[g] = decay[g] * run[g] + y
    return _Marched(t, Q, V)


def _merged_groups(exponentials, n, r, qSL):
    """Kernel groups in physical time on y = (q, qdot): (rates (L,), weights (L,), B (n, 2n))."""
    out = []
    for lam, alpha, B, which in exponentials:
        lam_p = np.asarray(lam, complex) / r
        w = np.asarray(alpha, complex) * (qSL / r if which == 1 else qSL)
        Bb = np.zeros((n, 2 * n), complex)
        Bb[:, :n] = B if which == 1 else 0.0
        Bb[:, n:] = B if which == 2 else 0.0
        for k, (l2, w2, B2) in enumerate(out):
            if l2.shape == lam_p.shape and np.array_equal(l2, lam_p):
                scale = w / w2
                if np.allclose(scale, scale[0]):
                    out[k] = (l2, w2, B2 + scale[0] * Bb)
                    break
        else:
            out.append((lam_p, w, Bb))
    return out
