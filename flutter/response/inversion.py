"""Time responses of the flutter equation by Laplace inversion, checked in the time domain.

At one airspeed and density, with zero initial state, the generalized coordinates answer an
input f(t) through (docs/response.md)

    T(s) q^(s) = f^(s),     q(t) = (1/2 pi i) int_{c - i inf}^{c + i inf} e^(st) T(s)^-1 f^(s) ds,

T(s) = M s^2 + C s + K + q_dyn S L A(sL/U) (``flutter.problem``). For a prescribed control-surface
motion delta(t) of coordinate j the unknowns are the others, u, and f^ = -T_uj(s) delta^(s).

``METHODS`` is a registry of ``InversionSpec`` (name, function, options, ``needs_rational``, a
one-line summary; ``register_method(spec)`` adds one) whose functions have one contract,

    method(system: ResponseSystem, times: ndarray, **options) -> ResponseResult

    bromwich          the trapezoidal rule on Re s = c to the right of every singularity, after
                      subtracting the response of the quadratic Q(s) = M_e s^2 + C_e s + K_e that
                      matches T at infinity (its inverse is a residue sum in closed form)
    residues_contour  residues v w^H/(w^H T' v) of the roots to the right of a contour Gamma
                      (parabola, hyperbola or Talbot around the cut, ``flutter.response.contours``)
                      plus the trapezoidal rule on Gamma, Gamma chosen per window of times
                      [t0, Lambda t0]; the enclosed roots are certified by the winding number of
                      det T on Gamma closed by an arc
    residues          rational models: the residue sum over every pole (structural and lag roots,
                      and the poles of the input); the path integral is zero
    state_space       rational models: python-control's simulation of flutter.statespace's model
    time_marching     no transform: Newmark with the aerodynamic convolutions of Stark's Eq. 10
                      (``flutter.response.march``), Richardson-extrapolated over two or more steps

``response(problem, excitation, duration_s, n_times, method, **options)`` builds the system,
the output times t_i = i duration/(n_times - 1) and calls the method; the delays of a pulse are
superposed in the time domain (``flutter.response.inputs``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from aero.rational import is_rational
from aero.registry import Registry, Spec
from flutter.nep import NEPProblem, winding_number
from flutter.options import FlutterOptions
from flutter.sweep.region import region_for
from flutter.response.contours import (CONTOURS, ContourChoiceError, InversionContour, choose_contour,
                                       closed_contour, contour_for_scale, truncation_bound)
from flutter.response.inputs import Excitation, ResponseInputError
from flutter.response.march import MarchError, march, raw_indicial_aero, time_domain_aero
from flutter.sweep.roots import natural_frequencies

__all__ = ["ResponseError", "ResponseSystem", "ResponseResult", "BromwichLine", "Roots", "METHODS",
           "InversionSpec", "register_method", "response", "response_system", "find_roots", "is_rational",
           "lag_poles", "lag_roots", "has_branch_cut", "Excitation"]


class ResponseError(ValueError):
    """A response request that breaks a rule, or a check that failed (names the field)."""


#: Root search region of the inversion methods: |s| in ROOT_BAND times the natural frequencies of
#: the unknowns, damping g = 2 Re s/Im s >= ROOT_G_MIN (``flutter.sweep.region``).
ROOT_BAND = (0.05, 6.0)
ROOT_G_MIN = -2.0


# ----------------------------------------------------------------------------- the system


def _aero_index(problem):
    return list(range(problem.n)) if problem.index is None else list(problem.index)


def _asymptotic(problem):
    """(A2, A1, A0) with A(p) = A2 p^2 + A1 p + A0 + O(1/p) for large |p| off the cut."""
    from aero.transfer import AeroModel, TheodorsenModel

    aero, idx = problem.aero, _aero_index(problem)
    sub = lambda a: np.asarray(a, float)[np.ix_(idx, idx)]
    if isinstance(aero, (AeroModel, TheodorsenModel)):
        # Phi(p) = 1 + phi1/p + ...: phi1 = -k/T (pT F_k(pT)), -1/4 (2(1 - C(-ip)))
        phi1 = -aero.k / aero.T if isinstance(aero, AeroModel) else -0.25
        C1, C2 = sub(aero.C1_0), sub(aero.C2_0)
        return sub(aero.D2), sub(aero.K2_inf) + sub(aero.D1) - C2, sub(aero.K1_inf) - C1 - phi1 * C2
    rat = problem.rational()
    if rat is not None:
        return rat.A2, rat.A1, rat.A0 + rat.D @ rat.E
    P = 1e3 * 2.0 ** np.arange(6)
    Ap = problem.A(P.astype(complex)).real
    basis = np.stack([P * P, P, np.ones_like(P), 1.0 / P, 1.0 / P ** 2], axis=1)
    coef = np.linalg.lstsq(basis, Ap.reshape(P.size, -1), rcond=None)[0]
    n = problem.n
    return coef[0].reshape(n, n), coef[1].reshape(n, n), coef[2].reshape(n, n)


@dataclass(frozen=True, eq=False)
class ResponseSystem(NEPProblem):
    """T_uu(s) q_u^ = B(s) b^(s): the unknowns u, the input map B and the base signal b.

    A ``flutter.nep`` problem (``n``, ``T``, ``dT``, ``poles``) for the unknowns: its poles are the
    problem's restricted to the unknowns (with a control-surface input, the flap-reduced T_uu:
    the ranks of the residues restricted to u, poles of rank 0 there dropped).

    Attributes
    ----------
    problem : FlutterProblem
    excitation : Excitation
    unknown : tuple of int
        Indices of the unknown coordinates in ``problem``.
    flap : int or None
        The prescribed coordinate (control-surface input).
    force : (n_u,) ndarray
        a e: the generalized-force amplitudes on the unknowns (zero for a control input).
    """

    problem: object
    excitation: Excitation
    unknown: tuple
    flap: int | None
    force: np.ndarray

    @property
    def n(self) -> int:
        return len(self.unknown)

    @property
    def names(self) -> tuple:
        return tuple(self.problem.names[i] for i in self.unknown)

    @property
    def flap_amplitude(self) -> float:
        return self.excitation.amplitude[0] if self.flap is not None else 0.0

    def _uu(self, X):
        u = np.asarray(self.unknown)
        return X[..., u[:, None], u[None, :]]

    def T(self, s):
        return self._uu(self.problem.T(s))

    def dT(self, s):
        return self._uu(self.problem.dT(s))

    def poles(self):
        """Poles of T_uu [rad/s] and their ranks (``FlutterProblem.poles`` on the unknowns)."""
        return self.problem.poles(self.unknown)

    def rhs(self, s):
        """B(s) (..., n_u): the force amplitudes, or -a T_uj(s) for the flap."""
        s = np.asarray(s, dtype=complex)
        if self.flap is None:
            return np.broadcast_to(self.force.astype(complex), s.shape + (self.n,))
        return -self.flap_amplitude * self.problem.T(s)[..., np.asarray(self.unknown), self.flap]

    def F(self, s, derivative: bool = False):
        """q_u^(s) = T_uu^-1 B(s) b^(s), times s for qdot; s (...) -> (..., n_u)."""
        s = np.asarray(s, dtype=complex)
        Tm = self.problem.T(s)
        u = np.asarray(self.unknown)
        Tuu = Tm[..., u[:, None], u[None, :]]
        B = self.force.astype(complex) if self.flap is None else -self.flap_amplitude * Tm[..., u, self.flap]
        B = np.broadcast_to(B, s.shape + (self.n,))
        x = np.linalg.solve(Tuu, B[..., None])[..., 0] * self.excitation.base.transform(s)[..., None]
        return x * s[..., None] if derivative else x

    # ---------------------------------------------------------------- the quadratic at infinity
    def quadratic(self):
        """(M_e, C_e, K_e) of all coordinates: T(s) = M_e s^2 + C_e s + K_e + O(1/s)."""
        P = self.problem
        A2, A1, A0 = _asymptotic(P)
        qSL, r = P.q_dyn * P.S * P.L, P.L / P.U
        return P.M + qSL * r * r * A2, P.C + qSL * r * A1, P.K + qSL * A0


def response_system(problem, excitation: Excitation) -> ResponseSystem:
    """The ``ResponseSystem`` of a problem and an excitation (checks the coordinates)."""
    names = tuple(problem.names)
    excitation.check_coordinates(names)
    if excitation.is_control:
        flap = names.index(excitation.coordinate[0])
        if problem.n < 2:
            raise ResponseInputError("`coordinate`: a control-surface input needs at least one other coordinate")
        unknown = tuple(i for i in range(problem.n) if i != flap)
        force = np.zeros(len(unknown))
    else:
        flap, unknown = None, tuple(range(problem.n))
        force = np.zeros(problem.n)
        for c, a in zip(excitation.coordinate, excitation.amplitude):
            force[names.index(c)] = a
    force.setflags(write=False)
    return ResponseSystem(problem, excitation, unknown, flap, force)


# ----------------------------------------------------------------------------- roots


@dataclass(frozen=True, eq=False)
class Roots:
    """Roots of det T_uu found by Beyn + Newton in the search region, with conjugates.

    Attributes
    ----------
    s : (m,) complex
        Roots [rad/s] (complex pairs both listed, real roots once).
    V, W : (n_u, m) complex
        Right and left eigenvectors.
    residuals : (m,) float
    count : int
        Winding number of det T on the search region (upper half plane and real axis).
    found : int
        Roots found inside that region (must equal ``count``).
    """

    s: np.ndarray
    V: np.ndarray
    W: np.ndarray
    residuals: np.ndarray
    count: int
    found: int

    def residue_vectors(self, system: ResponseSystem):
        """r_j = v w^H B(lambda) b^(lambda) / (w^H T'(lambda) v), (m, n_u)."""
        if self.s.size == 0:
            return np.zeros((0, system.n), complex)
        dT = system.dT(self.s)
        denom = np.einsum("am,mab,bm->m", self.W.conj(), dT, self.V)
        B = system.rhs(self.s) * system.excitation.base.transform(self.s)[:, None]
        wB = np.einsum("am,ma->m", self.W.conj(), B)
        return (self.V * (wB / denom)).T


def find_roots(system: ResponseSystem, band=ROOT_BAND, g_min: float = ROOT_G_MIN, n_nodes: int = 128,
               tol: float = 1e-12) -> Roots:
    """All roots of det T_uu in the search region of ``flutter.sweep.region`` (band times the natural
    frequencies of the unknowns, damping down to g_min), refined by Newton, with conjugates."""
    from flutter.sweep.tracking import contour_roots

    u = np.asarray(system.unknown)
    w = natural_frequencies(system.problem.M[np.ix_(u, u)], system.problem.K[np.ix_(u, u)])
    w = w[w > 1e-8 * max(w.max(), 1e-300)]
    if w.size == 0:
        raise ResponseError("`structure`: the unknown coordinates have no nonzero natural frequency")
    try:
        region = region_for(band[0] * w.min(), band[1] * w.max(), g_min)
    except ValueError as exc:
        raise ResponseError(f"`root_g_min`: {exc}") from None
    options = FlutterOptions(n_nodes=n_nodes, tol=tol)
    roots, (count, resolved, _f), reg = contour_roots(system, region, options)
    s, V, W, real = roots["s"], roots["V"], roots["W"], roots["real"]
    cx = ~real
    found = int(np.count_nonzero(real) + 2 * np.count_nonzero(cx & reg.contains(np.conj(s))) +
                np.count_nonzero(cx & ~reg.contains(np.conj(s))))
    s_all = np.concatenate([s, np.conj(s[cx])])
    V_all = np.concatenate([V, np.conj(V[:, cx])], axis=1)
    W_all = np.concatenate([W, np.conj(W[:, cx])], axis=1)
    res = np.concatenate([roots["residuals"], roots["residuals"][cx]])
    if not resolved or count != found:
        raise ResponseError(f"`root_band`: the winding count {count} of det T on the root search region does not "
                            f"match the {found} roots found; widen `root_band` or lower `root_g_min`")
    order = np.lexsort((s_all.imag, s_all.real))
    return Roots(s_all[order], V_all[:, order], W_all[:, order], res[order], int(count), found)


def has_branch_cut(aero) -> bool:
    """True for an aerodynamic model with a branch cut on the negative real axis (Stark's phi,
    exact Theodorsen, the oscillating solver): every model that is not rational. Figures draw the
    cut from this, not from an empty array of poles."""
    return not is_rational(aero)


def lag_roots(system: "ResponseSystem") -> np.ndarray:
    """The lag roots of a rational model [rad/s]: zeros of det T_uu beside the lag poles.

    Eigenvalues lambda of ``rational_state_space(system)`` whose lag participation
    Re sum_lag conj(l_k) r_k exceeds ``flutter.statespace.model.LAG_SHARE`` (its labels' rule), kept when ||T_uu(lambda) v|| is below
    ``flutter.statespace.model.ROOT_RESIDUAL`` relative (the rule of ``verified_roots``; v the coordinate part of the
    eigenvector): an eigenvalue that a non-minimal realization puts on a pole is no zero of det T.
    Empty for models with a branch cut (``has_branch_cut``).
    """
    from flutter.nep import relative_residual
    from flutter.statespace.model import LAG_SHARE, ROOT_RESIDUAL

    if has_branch_cut(system.problem.aero):
        return np.zeros(0, complex)
    A = rational_state_space(system)[0]
    n = system.n
    if A.shape[0] == 2 * n:
        return np.zeros(0, complex)
    lam, Y, X = scipy.linalg.eig(A, left=True, right=True)
    Y = Y / np.einsum("aj,aj->j", Y.conj(), X).conj()
    share = np.einsum("aj,aj->j", Y[2 * n:].conj(), X[2 * n:]).real
    cand, V = lam[share > LAG_SHARE], X[:n, share > LAG_SHARE]
    with np.errstate(all="ignore"):
        res = relative_residual(system.T(cand), system.dT(cand), cand, V.T)
    keep = np.isfinite(res) & (res <= ROOT_RESIDUAL)
    out = cand[keep]
    return out[np.lexsort((out.imag, out.real))]


def lag_poles(problem) -> np.ndarray:
    """The lag poles of a rational A(p) in the s-plane, s = (U/L) eig(R) [rad/s] (empty for cut models).

    Poles of T, not roots: the lag roots are zeros of det T beside them (typical section at
    150 m/s: root -36.79, pole -45 rad/s), found by ``find_roots`` or the state space."""
    rat = problem.rational()
    if rat is None or rat.n_lag == 0:
        return np.zeros(0, complex)
    return np.linalg.eigvals(rat.R).astype(complex) * (problem.U / problem.L)


# ----------------------------------------------------------------------------- result


@dataclass(frozen=True)
class BromwichLine:
    """The Bromwich line Re s = c, trapezoidal nodes omega_k = k h, 0 <= k h <= omega_max."""

    c: float
    h: float
    omega_max: float

    @property
    def n_nodes(self) -> int:
        return int(round(self.omega_max / self.h)) + 1

    def curve(self, n: int = 2):
        return self.c + 1j * np.linspace(-self.omega_max, self.omega_max, n)

    def to_dict(self) -> dict:
        return {"shape": "bromwich", "c_rad_s": self.c, "h_rad_s": self.h, "omega_max_rad_s": self.omega_max,
                "n_nodes": self.n_nodes}


@dataclass(frozen=True, eq=False)
class ResponseResult:
    """A time response q(t) and how it was computed.

    Attributes
    ----------
    method : str
    times : (n_t,) ndarray
        [s].
    q, qdot : (n_t, n_u) ndarray
        Unknown coordinates [-] (rad for rotations) and their rates [1/s].
    names : tuple of str
        Names of the unknown coordinates.
    roots : (m,) complex
        Roots whose residues were summed [rad/s] (both of a pair).
    residues : (m, n_u) complex
        Their residue vectors r_j (q(t) contains e^(lambda_j t) r_j).
    contours : tuple
        ``InversionContour`` per window, or one ``BromwichLine``, or () for methods without one.
    error_estimate : (n_t,) ndarray
        Estimated absolute error of q (max over coordinates).
    checks : tuple of dict
        Certifications (window, winding count, roots enclosed) and convergence tables.
    excitation : Excitation
    speed_m_s, density_kg_m3 : float
    model : str
        Description of the aerodynamic model.
    lag_poles : (l,) complex
        Lag poles of a rational model, (U/L) eig(R) [rad/s] (``lag_poles``); empty otherwise.
    lag_roots : (r,) complex
        Lag roots of a rational model, zeros of det T_uu beside the lag poles (``lag_roots``).
    branch_cut : bool
        The aerodynamic model has a branch cut on the negative real axis (not rational).
    all_roots : (k,) complex
        Every root found (for the s-plane figure).
    message : str
    """

    method: str
    times: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    names: tuple
    roots: np.ndarray
    residues: np.ndarray
    contours: tuple
    error_estimate: np.ndarray
    checks: tuple
    excitation: Excitation
    speed_m_s: float
    density_kg_m3: float
    model: str
    lag_poles: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    lag_roots: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    all_roots: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    message: str = "ok"
    branch_cut: bool = False

    def __post_init__(self):
        for name in ("times", "q", "qdot", "roots", "residues", "error_estimate", "lag_poles", "lag_roots", "all_roots"):
            a = np.array(getattr(self, name))
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    def coordinate(self, name: str) -> np.ndarray:
        """q of one coordinate by name."""
        if name not in self.names:
            raise ResponseError(f"`coordinate` {name!r} is not an unknown of this response; valid: "
                                f"{', '.join(self.names)}")
        return self.q[:, self.names.index(name)]

    @property
    def max_error_estimate(self) -> float:
        return float(np.max(self.error_estimate)) if self.error_estimate.size else 0.0

    def plot(self, ax=None, coordinates=None):
        """Time histories of the unknowns; returns (fig, ax)."""
        from flutter.plots.response import plot_response

        return plot_response(self, ax=ax, coordinates=coordinates)

    def plot_contour(self, ax=None, others=()):
        """The s-plane: contour(s), enclosed roots, other roots, lag poles (also of ``others``) and the cut."""
        from flutter.plots.response import plot_splane

        return plot_splane(self, ax=ax, others=others)

    def to_dict(self) -> dict:
        """JSON-ready: times_s, q (name -> list), qdot, method, contour, roots [[re, im]], ..."""
        pair = lambda z: [[float(np.real(x)), float(np.imag(x))] for x in np.atleast_1d(z)]
        contour = self.contours[0].to_dict() if len(self.contours) == 1 else (
            {"shape": self.contours[0].shape, "windows": [c.to_dict() for c in self.contours]}
            if self.contours else None)
        return {"method": self.method, "model": self.model, "speed_m_s": self.speed_m_s,
                "density_kg_m3": self.density_kg_m3, "input": self.excitation.to_dict(),
                "times_s": self.times.tolist(),
                "q": {nm: self.q[:, i].tolist() for i, nm in enumerate(self.names)},
                "qdot": {nm: self.qdot[:, i].tolist() for i, nm in enumerate(self.names)},
                "contour": contour, "roots": pair(self.roots), "lag_poles": pair(self.lag_poles), "lag_roots": pair(self.lag_roots),
                "max_error_estimate": self.max_error_estimate, "checks": list(self.checks),
                "message": self.message}


# ----------------------------------------------------------------------------- shared pieces


def _model_name(problem) -> str:
    """How the user's text names the aerodynamic model (never a class name): a fit by its method
    ("roger", "pade", ...), the phi models and exact Theodorsen by what they are."""
    from aero.rational import PhiFrequencyModel
    from aero.transfer import AeroModel, TheodorsenModel

    aero = problem.aero
    if isinstance(aero, PhiFrequencyModel):
        return "phi_frequency"
    method = getattr(aero, "method", None)
    if method:
        return str(method)
    if isinstance(aero, AeroModel):
        return "phi"
    if isinstance(aero, TheodorsenModel):
        return "theodorsen"
    return "the case's A(p)"


def _pole_terms(system: ResponseSystem, poles, res, derivative=False):
    """Terms e^(pi t) T_uu(pi)^-1 B(pi) rho of the input's poles pi (residues rho of b^)."""
    if len(poles) == 0:
        return np.zeros(0, complex), np.zeros((0, system.n), complex)
    poles = np.asarray(poles, complex)
    x = np.linalg.solve(system.T(poles), system.rhs(poles)[..., None])[..., 0] * np.asarray(res)[:, None]
    return poles, x * poles[:, None] if derivative else x


def _evaluate(lam, vec, t):
    """sum_j e^(lambda_j t) vec_j, real part; t (n_t,) -> (n_t, n_u)."""
    if len(lam) == 0:
        return np.zeros((t.size, vec.shape[1] if vec.ndim == 2 else 0))
    return np.real(np.exp(np.outer(t, lam)) @ vec)


def _superpose(system: ResponseSystem, times, base_response):
    """q(t) = sum_k c_k g(t - tau_k) for the pieces of the excitation; base_response(tpos) ->
    (q, qdot, err) of the base signal at positive times."""
    times = np.asarray(times, float)
    q = np.zeros((times.size, system.n))
    qd = np.zeros_like(q)
    err = np.zeros(times.size)
    shifted, where = [], []
    for tau, c in system.excitation.pieces:
        on = times > tau
        shifted.append(times[on] - tau)
        where.append((on, c))
    allt = np.concatenate(shifted)
    uniq, inv = np.unique(allt, return_inverse=True)
    gq, gqd, gerr = base_response(uniq)
    pos = 0
    for (on, c), ts in zip(where, shifted):
        k = inv[pos:pos + ts.size]
        pos += ts.size
        q[on] += c * gq[k]
        qd[on] += c * gqd[k]
        err[on] += abs(c) * gerr[k]
    return q, qd, err


def _initial_rate(system: ResponseSystem):
    """qdot(0+): M_e,uu^-1 a for an impulse, 0 otherwise."""
    if system.excitation.kind != "impulse":
        return np.zeros(system.n)
    Me = system.quadratic()[0]
    u = np.asarray(system.unknown)
    return np.linalg.solve(Me[np.ix_(u, u)], system.force)


def _fill_zero_time(system, times, q, qd):
    at0 = times <= 0.0
    q[at0] = 0.0
    qd[at0] = _initial_rate(system)
    return q, qd


def _result(system, method, times, q, qd, roots=(), residues=None, contours=(), err=None, checks=(),
            all_roots=(), message="ok"):
    P = system.problem
    residues = np.zeros((0, system.n), complex) if residues is None else residues
    return ResponseResult(method=method, times=times, q=q, qdot=qd, names=system.names,
                          roots=np.asarray(roots, complex), residues=residues, contours=tuple(contours),
                          error_estimate=np.zeros(times.size) if err is None else err, checks=tuple(checks),
                          excitation=system.excitation, speed_m_s=P.U, density_kg_m3=P.rho, model=_model_name(P),
                          lag_poles=lag_poles(P), lag_roots=lag_roots(system),
                          all_roots=np.asarray(all_roots, complex), message=message,
                          branch_cut=has_branch_cut(P.aero))


# ----------------------------------------------------------------------------- quadratic part


def _quadratic_poles(system: ResponseSystem):
    """Poles mu_j and residue matrices of Q_uu(s)^-1 (companion linearization)."""
    Me, Ce, Ke = system.quadratic()
    u = np.asarray(system.unknown)
    M, C, K = Me[np.ix_(u, u)], Ce[np.ix_(u, u)], Ke[np.ix_(u, u)]
    n = u.size
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ C]])
    mu, Y, X = scipy.linalg.eig(A, left=True, right=True)
    Bq = np.vstack([np.zeros((n, n)), Mi])
    scale = np.einsum("aj,aj->j", Y.conj(), X)
    Rm = np.einsum("aj,jb->jab", X[:n], Y.conj().T @ Bq) / scale[:, None, None]
    return mu, Rm, (Me, Ce, Ke)


def _quadratic_response(system: ResponseSystem, t, derivative=False):
    """Inverse transform of G(s) = Q_uu^-1 B_Q(s) b^(s) by residues (exact), and G itself."""
    mu, Rm, (Me, Ce, Ke) = _quadratic_poles(system)
    u = np.asarray(system.unknown)
    base = system.excitation.base

    def BQ(s):
        s = np.asarray(s, complex)
        if system.flap is None:
            return np.broadcast_to(system.force.astype(complex), s.shape + (system.n,))
        j = system.flap
        return -system.flap_amplitude * (Me[u, j] * s[..., None] ** 2 + Ce[u, j] * s[..., None] + Ke[u, j])

    def Qinv_B(s):
        s = np.asarray(s, complex)
        Q = Me[np.ix_(u, u)] * s[..., None, None] ** 2 + Ce[np.ix_(u, u)] * s[..., None, None] + Ke[np.ix_(u, u)]
        return np.linalg.solve(Q, BQ(s)[..., None])[..., 0]

    vec = np.einsum("jab,jb->ja", Rm, BQ(mu)) * base.transform(mu)[:, None]
    pp, pr = base.poles()
    pvec = Qinv_B(pp) * pr[:, None] if pp.size else np.zeros((0, system.n), complex)
    lam = np.concatenate([mu, pp])
    allv = np.concatenate([vec, pvec])
    if derivative:
        allv = allv * lam[:, None]
    G = lambda s: Qinv_B(s) * base.transform(s)[..., None] * (np.asarray(s, complex)[..., None] if derivative else 1.0)
    return _evaluate(lam, allv, t), G, mu


# ----------------------------------------------------------------------------- bromwich


def _bromwich_nodes(tmax, sigma, tol):
    """c = sigma+ + 2/t_max and h from exp(-(c - sigma+) T_p) = tol e^-2, T_p = 2 pi/h >= 2 t_max."""
    kappa = 2.0
    c = max(sigma, 0.0) + kappa / tmax
    Tp = (math.log(1.0 / tol) + 2.0) / (c - max(sigma, 0.0))
    h = 2.0 * math.pi / max(Tp, 2.0 * tmax)
    return c, h



def bromwich(system: ResponseSystem, times, *, tol: float = 1e-10, roots: Roots | None = None,
             max_nodes: int = 400_000, chunk: int = 4096, root_band=ROOT_BAND, root_g_min: float = ROOT_G_MIN) -> ResponseResult:
    """Trapezoidal rule on the Bromwich line Re s = c (module docstring).

    q(t) = q_G(t) + (h e^(ct)/pi) Re sum'_k e^(i w_k t) [F - G](c + i w_k),  w_k = k h,

    G the quadratic part (exact inverse q_G), F - G = O(s^-5) for an impulse. c = sigma + 2/t_max,
    sigma the largest real part of the roots found, of the quadratic's poles, of the lag poles
    and 0; h = 2 pi/T_p with exp(-(c - sigma) T_p) = tol e^-2 (aliasing); nodes are added in
    chunks until the tail bound |F - G|(w_max) w_max e^(c t_max)/pi is below tol times max|q_G|.
    """
    times = np.asarray(times, float)
    roots = find_roots(system, root_band, root_g_min) if roots is None else roots
    mu = _quadratic_poles(system)[0]
    tmax = float(times.max())
    sigma = max([0.0, *np.real(roots.s), *np.real(mu), *np.real(lag_poles(system.problem))])
    c, h = _bromwich_nodes(tmax, sigma, tol)
    reach = {"omega_max": 0.0, "converged": True}

    def base_response(t):
        qG, G, _ = _quadratic_response(system, t, False)
        qdG, Gd, _ = _quadratic_response(system, t, True)
        scale = max(float(np.max(np.abs(qG))) if qG.size else 0.0, 1e-300)
        acc = np.zeros((2, t.size, system.n), complex)
        k0 = 0
        while True:
            k = np.arange(k0, k0 + chunk)
            w = k * h
            s = c + 1j * w
            Fs = system.F(s)
            D = np.stack([Fs - G(s), Fs * s[:, None] - Gd(s)])
            D[:, k == 0] *= 0.5
            E = np.exp(1j * np.outer(t, w))
            acc += np.einsum("tk,xka->xta", E, D)
            k0 += chunk
            tail = float(np.max(np.abs(D[0, -1]))) * w[-1] / math.pi
            if tail * math.exp(c * tmax) <= tol * scale:
                break
            if k0 >= max_nodes:
                reach["converged"] = False
                break
        reach["omega_max"] = max(reach["omega_max"], float(w[-1]))
        grow = (h / math.pi) * np.exp(c * t)[:, None]
        q, qd = qG + grow * acc[0].real, qdG + grow * acc[1].real
        alias = math.exp(-(c - sigma) * 2.0 * math.pi / h) * np.exp(sigma * t) * float(np.max(np.abs(q)))
        return q, qd, tail * np.exp(c * t) + alias

    q, qd, err = _superpose(system, times, base_response)
    q, qd = _fill_zero_time(system, times, q, qd)
    line = BromwichLine(c, h, reach["omega_max"])
    msg = "ok" if reach["converged"] else f"the tail bound did not reach tol={tol:g} within {max_nodes} nodes"
    return _result(system, "bromwich", times, q, qd, contours=(line,), err=err, all_roots=roots.s,
                   checks=({"check": "bromwich_line", "c_rad_s": c, "h_rad_s": h, "sigma_rad_s": sigma,
                            "omega_max_rad_s": reach["omega_max"], "converged": reach["converged"]},),
                   message=msg)


# ----------------------------------------------------------------------------- residues + contour


class _OverS2(NEPProblem):
    """det(T_uu(s)/(s + a)^2) has the zeros of det T_uu right of Gamma (-a < 0 lies outside).

    Its poles: those of T_uu with their ranks, and s = -a, where det has a pole of order 2n."""

    def __init__(self, system, a):
        self.system, self.a, self.n = system, a, system.n

    def T(self, s):
        s = np.asarray(s, complex)
        return self.system.T(s) / ((s + self.a) ** 2)[..., None, None]

    def dT(self, s):
        s = np.asarray(s, complex)
        d = (s + self.a)[..., None, None]
        return self.system.dT(s) / d ** 2 - 2.0 * self.system.T(s) / d ** 3

    def poles(self):
        s, r = self.system.poles()
        return np.append(np.asarray(s, complex), -self.a), np.append(np.asarray(r, int), 2 * self.n)


def _windows(times, ratio):
    """[t0, ratio t0] windows covering the positive times."""
    tpos = np.unique(times[times > 0])
    out = []
    lo = tpos[0]
    while lo <= tpos[-1]:
        hi = lo * ratio
        sel = tpos[(tpos >= lo) & (tpos < hi)]
        if sel.size:
            out.append((float(sel[0]), float(sel[-1]), sel))
        lo = hi
    return out


def _certify(system, gamma, enclosed, window):
    """Winding number of det(T_uu/(s + mu)^2) on Gamma closed by the arc: zeros minus poles inside
    (the lag poles of a rational model, each with the rank of its residue restricted to the
    unknowns, as ``system.poles()`` declares) must equal enclosed - that rank sum."""
    closed = closed_contour(gamma)
    # as many nodes as the trapezoidal rule on Gamma needs: the phase of det T varies on the same
    # scale (128 on a parabola reaching |s| = 2e4 for a small user's mu counted 2 of 4 roots)
    n = max(128, gamma.n_nodes)
    wc = winding_number(_OverS2(system, gamma.mu), closed, n)
    while not wc.resolved and n < 65536:
        n *= 4
        wc = winding_number(_OverS2(system, gamma.mu), closed, n)
    ok = wc.resolved and wc.zeros == enclosed
    return ok, {"check": "enclosed_roots", "window_s": list(window), "winding_count": int(wc.count),
                "roots_enclosed": int(enclosed), "lag_poles_enclosed": int(wc.poles),
                "resolved": bool(wc.resolved), "radius_rad_s": gamma.radius}


def _contour_integral(system, gamma, t, deriv):
    s, w = gamma.nodes()
    Fs = system.F(s, deriv)
    return np.real(np.exp(np.outer(t, s)) @ (Fs * w[:, None]))


def _given_contour(shape, window, spec, singular, tol):
    """The user's contour parameters for a window (the rest chosen), checked against the roots."""
    t0, t1 = window
    if "mu_rad_s" in spec:       # truncation, nodes (and a shift unless given) chosen for this scale
        auto, _ = contour_for_scale(shape, spec["mu_rad_s"], t0, t1, singular, tol=tol,
                                    shift=spec.get("shift_rad_s"))
    else:
        auto, _ = choose_contour(shape, t0, t1, singular, tol=tol)
        if "shift_rad_s" in spec:   # a shift alone: checked and the rest chosen for it, as with a scale
            # (applied unchecked, a shift of 1e4 rad/s gave NaN and 100 an error estimate of 32, exit 0)
            auto, _ = contour_for_scale(shape, auto.mu, t0, t1, singular, tol=tol, shift=spec["shift_rad_s"])
    g = InversionContour(shape, auto.mu, spec.get("theta_max", auto.theta_max),
                         spec.get("n_nodes", auto.n_nodes), (t0, t1), spec.get("shift_rad_s", auto.shift))
    sing = np.asarray(singular, complex)
    if sing.size:
        dist = g.distance(sing)
        if np.min(dist) < 1e-3:
            z = sing[np.argmin(dist)]
            raise ContourChoiceError(f"`contour`: the {shape} with mu = {g.mu:g} rad/s crosses the root "
                                     f"s = {z:.6g}; change mu_rad_s, shift_rad_s or theta_max")
    return g


def residues_contour(system: ResponseSystem, times, *, contour: str = "hyperbola", tol: float = 1e-10,
                     window_ratio: float = 4.0, roots: Roots | None = None, contour_parameters=None,
                     certify: bool = True, max_nodes: int = 8192, root_band=ROOT_BAND,
                     root_g_min: float = ROOT_G_MIN) -> ResponseResult:
    """Residues of the roots right of Gamma plus the trapezoidal rule on Gamma (module docstring).

    For each window [t0, t1], t1 < window_ratio t0, Gamma = ``choose_contour`` (or the user's
    ``contour_parameters`` {mu_rad_s, theta_max, n_nodes}); N is doubled until two node sets agree
    to tol times the scale of the residue part (the difference is the error estimate). The roots
    right of Gamma (and within R = |s(Theta)|) must equal the winding number of det T on Gamma
    closed by the arc |s| = R, else ResponseError.
    """
    CONTOURS.spec(contour)
    times = np.asarray(times, float)
    roots = find_roots(system, root_band, root_g_min) if roots is None else roots
    rvec = roots.residue_vectors(system)
    pp, pr = system.excitation.base.poles()
    ppos, pvec = _pole_terms(system, pp[pp != 0], pr[pp != 0])
    lags = lag_poles(system.problem)
    singular = np.concatenate([roots.s, ppos, lags])
    contours, checks, used = [], [], np.zeros(roots.s.size, bool)
    tpos = np.unique(times[times > 0])
    res_part = _evaluate(roots.s, rvec, tpos)
    scale = max(float(np.max(np.abs(res_part))) if res_part.size else 0.0, 1e-300)

    def base_response(t):
        q = np.zeros((t.size, system.n))
        qd = np.zeros_like(q)
        err = np.zeros(t.size)
        for t0, t1, _sel in _windows(t, window_ratio):
            on = (t >= t0) & (t <= t1)
            tw = t[on]
            if contour_parameters:
                g = _given_contour(contour, (t0, t1), dict(contour_parameters), singular, tol)
            else:
                g = choose_contour(contour, t0, t1, singular, tol=tol)[0]
            inside = g.right_of(roots.s)
            pin = g.right_of(ppos)
            if system.flap is not None and np.any(g.right_of(lags)):
                raise ResponseError(f"`contour`: the {contour} for t in [{t0:g}, {t1:g}] s encloses lag poles of the "
                                    "rational model, whose residues a control-surface input would need; use "
                                    "`method` = 'residues' for rational models")
            if certify:
                ok, chk = _certify(system, g, int(np.count_nonzero(inside)), (t0, t1))
                checks.append(chk)
                if not ok and not chk["resolved"]:
                    raise ResponseError(f"`contour`: the phase of det T on the closed {contour} (mu = {g.mu:g} rad/s, "
                                        f"|s| up to {g.radius:.3g} rad/s) for t in [{t0:g}, {t1:g}] s is not resolved "
                                        "by 65536 nodes, so its roots cannot be counted; give another mu_rad_s or "
                                        "leave it to be chosen")
                if not ok:
                    raise ResponseError(f"`contour`: the winding count {chk['winding_count']} of det T on the "
                                        f"closed {contour} for t in [{t0:g}, {t1:g}] s does not match the "
                                        f"{chk['roots_enclosed']} roots found inside; widen `root_band`")
            used[inside] = True
            lam = np.concatenate([roots.s[inside], ppos[pin]])
            vec = np.concatenate([rvec[inside], pvec[pin]])
            base_q, base_qd = _evaluate(lam, vec, tw), _evaluate(lam, vec * lam[:, None], tw)
            Iq = _contour_integral(system, g, tw, False)
            while True:
                g2 = g.refined()
                Iq2 = _contour_integral(system, g2, tw, False)
                e = np.max(np.abs(Iq2 - Iq), axis=1)
                g, Iq = g2, Iq2
                if np.max(e) <= tol * scale or g.n_nodes >= max_nodes:
                    break
            Iqd = _contour_integral(system, g, tw, True)
            F_end = float(np.max(np.abs(system.F(np.atleast_1d(g.point(g.theta_max)), False))))
            q[on], qd[on], err[on] = base_q + Iq, base_qd + Iqd, e + truncation_bound(g, F_end, tw)
            contours.append(g)
        return q, qd, err

    q, qd, err = _superpose(system, times, base_response)
    q, qd = _fill_zero_time(system, times, q, qd)
    msg = "ok" if np.max(err, initial=0.0) <= 10 * tol * scale else \
        f"the contour integral did not reach tol={tol:g} (estimate {np.max(err):.2g})"
    return _result(system, "residues_contour", times, q, qd, roots=roots.s[used], residues=rvec[used],
                   contours=_unique_contours(contours), err=err, checks=checks, all_roots=roots.s, message=msg)


def _unique_contours(contours):
    out, seen = [], set()
    for g in sorted(contours, key=lambda g: g.t_window):
        key = (g.t_window, g.n_nodes)
        if key not in seen:
            seen.add(key)
            out.append(g)
    return tuple(out)


# ----------------------------------------------------------------------------- rational models


def _require_rational(system, method):
    if not is_rational(system.problem.aero):
        raise ResponseError(f"`method` = {method!r} needs a rational aerodynamic model (`model` = jones, roger or "
                            f"minimum_state: an aero.rational fit), got {_model_name(system.problem)}")


#: Largest relative residual ||T_uu(lambda) v|| / ||T_uu(lambda)||_2 of a root of ``residues``
#: (v the unit coordinate part of its eigenvector); above it the response raises.
ROOT_RESIDUAL_TOL = 1e-4


def rational_state_space(system: ResponseSystem):
    """The state space of a rational model with the unknowns u (docs/response.md Eq. 4):
    ``flutter.statespace.state_space_matrices`` with the system's flap prescribed (the lag part
    minimal for the rows u and the columns u and the flap: 2 n_u + sum(ranks) states, every
    eigenvalue a zero of det T_uu). Returns (A, B(s), C_q) with (sI - A) z^ = B(s) b^(s) and
    q_u = C_q z: the force column, or the flap's (delta, delta') columns as B_delta + s B_delta'
    (delta(0) = delta'(0) = 0 for every flap input)."""
    from flutter.statespace import state_space_matrices

    P = system.problem
    flap = None if system.flap is None else P.names[system.flap]
    A, Bm, C, _, _ = state_space_matrices(P, flap=flap)
    n = system.n
    col = Bm[:, :n] @ system.force if flap is None else None

    def B(s):
        s = np.asarray(s, complex)[..., None]
        if flap is None:
            return np.broadcast_to(col, s.shape[:-1] + col.shape).astype(complex)
        return system.flap_amplitude * (Bm[:, n] + s * Bm[:, n + 1])

    return A, B, C[:n]


def root_residuals(system: ResponseSystem, lam, X) -> np.ndarray:
    """||T_uu(lambda_j) v_j|| / ||T_uu(lambda_j)||_2 with v_j the unit coordinate part X[:n, j]."""
    n = system.n
    v = X[:n] / np.linalg.norm(X[:n], axis=0)
    T = system.T(lam)
    return np.linalg.norm(np.einsum("jab,bj->ja", T, v), axis=1) / np.linalg.norm(T, ord=2, axis=(1, 2))


def residues(system: ResponseSystem, times) -> ResponseResult:
    """Residue sum over every pole of q^ (rational models): the eigenvalues lambda_j of the
    minimal state matrix (``rational_state_space``: the 2 n_u + sum(ranks) zeros of det T_uu,
    structural and lag roots) with C x_j y_j^H B(lambda_j) b^(lambda_j)/(y_j^H x_j), and the poles
    of b^ with T_uu^-1 B rho. No path integral remains (q^ -> 0 at infinity and there is no cut).

    Each root is checked by ``root_residuals`` (a lag root can lie within 1e-8 of its pole, so the
    distance to a pole is no test); the residuals are in ``checks`` and a residual above
    ``ROOT_RESIDUAL_TOL`` raises ResponseError."""
    _require_rational(system, "residues")
    times = np.asarray(times, float)
    A, B, Cq = rational_state_space(system)
    lam, Y, X = scipy.linalg.eig(A, left=True, right=True)
    res = root_residuals(system, lam, X)
    if np.any(res > ROOT_RESIDUAL_TOL):
        j = int(np.argmax(res))
        raise ResponseError(f"`residues`: the state-matrix eigenvalue {lam[j]:.6g} has relative residual "
                            f"||T v||/||T|| = {res[j]:.3g} > {ROOT_RESIDUAL_TOL:g}: not a root of det T")
    base = system.excitation.base
    yB = np.einsum("aj,ja->j", Y.conj(), B(lam)) / np.einsum("aj,aj->j", Y.conj(), X)
    vec = (Cq @ X * yB).T * base.transform(lam)[:, None]
    pp, pr = base.poles()
    ppv = _pole_terms(system, pp, pr)[1]
    L = np.concatenate([lam, pp])
    V = np.concatenate([vec, ppv])

    def base_response(t):
        return _evaluate(L, V, t), _evaluate(L, V * L[:, None], t), np.zeros(t.size)

    q, qd, err = _superpose(system, times, base_response)
    q, qd = _fill_zero_time(system, times, q, qd)
    return _result(system, "residues", times, q, qd, roots=lam, residues=vec, all_roots=lam,
                   checks=({"check": "state_matrix_roots", "n_roots": int(lam.size),
                            "root_residuals": res.tolist(), "max_root_residual": float(np.max(res, initial=0.0)),
                            "residual_tol": ROOT_RESIDUAL_TOL},))


def _generator(base):
    """(G, g0, h0, h1): the base signal as the output of g' = G g, g(0) = g0, with
    b(t) = h0 . g and b'(t) = h1 . g exactly (docs/response.md): a constant state for the step,
    a harmonic pair for the sine, both for the versine (1 - cos w t)/2."""
    w = base.omega
    rot = np.array([[0.0, -w], [w, 0.0]])          # (c, s) = (cos w t, sin w t)
    if base.kind == "step":
        return np.zeros((1, 1)), np.ones(1), np.ones(1), np.zeros(1)
    if base.kind == "sine":
        return rot, np.array([1.0, 0.0]), np.array([0.0, 1.0]), np.array([w, 0.0])
    G = np.zeros((3, 3))
    G[1:, 1:] = rot                                  # (1, c, s)
    return G, np.array([1.0, 1.0, 0.0]), np.array([0.5, -0.5, 0.0]), np.array([0.0, 0.0, 0.5 * w])


def _propagate(M, x0, t):
    """x(t) = expm(M t) x0 at the sorted times t > 0 (N,) -> (N, n): one matrix exponential per
    distinct step, the steps chained from t = 0."""
    out = np.empty((t.size, x0.size))
    x, prev, cache = x0.astype(float), 0.0, {}
    for i, ti in enumerate(t):
        h = float(ti - prev)
        key = round(h, 15)
        if key not in cache:
            cache[key] = scipy.linalg.expm(M * h)
        x = cache[key] @ x
        out[i], prev = x, ti
    return out


def state_space(system: ResponseSystem, times) -> ResponseResult:
    """The aeroelastic state space (``flutter.statespace.state_space_matrices``, rational models)
    driven by the exact generator of the input (``_generator``): the base signal's states join
    the system's, and the response of the autonomous whole is expm(M t) x0 at the output times,
    superposed over the input's delays; an impulse is the free response from z(0) = B f. A
    control-surface input drives the (delta, delta') inputs of the system with the flap
    prescribed. Exact up to the matrix exponential (no sampling of the input)."""
    _require_rational(system, "state_space")
    from flutter import statespace

    times = np.asarray(times, float)
    P, exc = system.problem, system.excitation
    flap = None if system.flap is None else P.names[system.flap]
    A, B, C, D, _ = statespace.state_space_matrices(P, flap=flap)
    n, nz = system.n, A.shape[0]
    e0, e1 = np.zeros(B.shape[1]), np.zeros(B.shape[1])
    if flap is None:
        e0[:n] = system.force
    else:
        e0[n], e1[n + 1] = system.flap_amplitude, system.flap_amplitude
    if exc.kind == "impulse":
        M, x0 = A, B @ e0
        out = C
    else:
        G, g0, h0, h1 = _generator(exc.base)
        M = np.block([[A, np.outer(B @ e0, h0) + np.outer(B @ e1, h1)], [np.zeros((G.shape[0], nz)), G]])
        x0 = np.concatenate([_initial_state(B, e1, h1, g0, n, flap), g0])
        out = np.hstack([C, np.outer(D @ e0, h0) + np.outer(D @ e1, h1)])

    def base_response(tp):
        y = _propagate(M, x0, tp) @ out.T
        return y[:, :n], y[:, n:2 * n], np.zeros(tp.size)

    q, qd, _ = _superpose(system, times, base_response)
    q, qd = _fill_zero_time(system, times, q, qd)
    return _result(system, "state_space", times, q, qd,
                   checks=({"check": "state_space", "n_states": int(nz), "generator_states": int(M.shape[0] - nz),
                            "note": "exact input generator; error of the matrix exponential only"},))


def _initial_state(B, e1, h1, g0, n, flap):
    """z(0): at rest, q = q' = 0; with the flap prescribed the velocity states are w = q' - c_M delta',
    so w(0) = -c_M delta'(0) (c_M: the rows of B on q for delta', docs/statespace.md)."""
    z = np.zeros(B.shape[0])
    if flap is not None:
        z[n:2 * n] = -B[:n] @ e1 * float(h1 @ g0)
    return z


# ----------------------------------------------------------------------------- time marching


def _march_levels(system, td, duration, n_out, step, levels):
    P = system.problem
    u = list(system.unknown)
    exc = system.excitation

    def force(t):
        F = np.zeros((t.size, P.n))
        if system.flap is None:
            F[:, u] = np.outer(exc.signal(t, jumps="mean"), system.force)
        return F

    def prescribed(t):
        a = system.flap_amplitude
        return tuple((a * exc.signal(t, d, jumps="mean"))[:, None] for d in (0, 1, 2))

    v0 = _initial_rate(system) if exc.kind == "impulse" else None
    m = max(1, int(math.ceil(duration / (n_out - 1) / step)))
    out = []
    for lev in range(levels):
        mm = m * 2 ** lev
        res = march(P, td, u, duration, (n_out - 1) * mm, force, prescribed if system.flap is not None else None,
                    v0)
        out.append((duration / ((n_out - 1) * mm), res.q[::mm][:, u], res.v[::mm][:, u]))
    return out


#: Observed orders within this distance of 2 confirm the Richardson estimate of ``time_marching``.
ORDER_TOL = 0.5


def time_marching(system: ResponseSystem, times, *, step_s: float | None = None, levels: int = 3,
                  omega_h: float = 0.02, indicial=None) -> ResponseResult:
    """Newmark with the aerodynamic convolutions (``flutter.response.march``), ``levels`` steps
    h_0, h_0/2, ... (h_0 = ``step_s`` or 2^(levels-1) omega_h/omega_max, omega_max the largest
    |pole| of the quadratic at infinity), Richardson-extrapolated from the two finest:
    q = q_f + (q_f - q_c)/3, error estimate |q_f - q_c|/3. ``times`` must be equispaced from 0.
    The estimate assumes second order; with three or more levels (the default) the observed order
    log2 of successive changes is checked and a result off 2 by more than ``ORDER_TOL`` says so
    in its message; with two levels the message says the estimate is unverified.

    With ``indicial`` (an ``aero.indicial.IndicialResult`` of the phi model's run) the same
    marching with the raw deficiency functions over t <= t_last L/U is compared with the phi
    model; the difference is reported in ``checks``.
    """
    times = np.asarray(times, float)
    n_out = times.size
    if n_out < 2 or times[0] != 0.0 or not np.allclose(np.diff(times), times[1] - times[0], rtol=1e-9, atol=0):
        raise ResponseError("`times`: time marching needs equispaced output times starting at 0")
    if levels < 2:
        raise ResponseError(f"`levels` must be >= 2 (Richardson extrapolation), got {levels!r}")
    duration = float(times[-1])
    P = system.problem
    try:
        td = time_domain_aero(P.aero, _aero_index(P))
    except MarchError as exc:
        raise ResponseError(str(exc)) from None
    mu = _quadratic_poles(system)[0]
    wmax = float(np.max(np.abs(mu)))
    h0 = step_s if step_s is not None else omega_h / wmax * 2 ** (levels - 1)
    runs = _march_levels(system, td, duration, n_out, h0, levels)
    (_, qc, vc), (_, qf, vf) = runs[-2], runs[-1]
    q = qf + (qf - qc) / 3.0
    qd = vf + (vf - vc) / 3.0
    err = np.max(np.abs(qf - qc), axis=1) / 3.0
    diffs = [float(np.max(np.abs(runs[i + 1][1] - runs[i][1]))) for i in range(levels - 1)]
    orders = [math.log2(diffs[i] / diffs[i + 1]) if diffs[i + 1] > 0 else math.inf for i in range(len(diffs) - 1)]
    checks = [{"check": "step_convergence", "steps_s": [r[0] for r in runs], "max_change": diffs,
               "observed_order": orders, "richardson_error": float(np.max(err))}]
    if indicial is not None:
        checks.append(_indicial_check(system, td, indicial, times, runs[-1][0]))
    return _result(system, "time_marching", times, q, qd, err=err, checks=checks,
                   message=_order_message(orders))


def _order_message(orders) -> str:
    """"ok" when the finest observed order is second order within ``ORDER_TOL`` (docs/response.md)."""
    if not orders:
        return "error estimate unverified: two levels cannot show the order (give levels >= 3)"
    p = orders[-1]
    if not abs(p - 2.0) <= ORDER_TOL:
        return (f"observed order {p:.2f} of the time march, not 2: the Richardson error estimate is "
                "unreliable (smaller step_s or more levels)")
    return "ok"


def _indicial_check(system, td, indicial, times, h):
    """Marching with the raw indicial deficiency functions against Stark's phi model of the same
    indicial run (Eq. 34, its fitted T), over the time the indicial run covers."""
    from aero.transfer import AeroModel

    P = system.problem
    names = [P.aero.names[i] for i in _aero_index(P)] if getattr(P.aero, "names", None) else list(P.names)
    missing = [nm for nm in names if nm not in indicial.modes]
    if missing:
        raise ResponseError(f"`indicial`: the indicial run has no mode(s) {missing}; modes: {list(indicial.modes)}")
    phi = AeroModel.from_indicial(indicial)
    idx = [list(indicial.modes).index(nm) for nm in names]
    smooth = time_domain_aero(phi, idx)
    raw = raw_indicial_aero(phi, indicial, idx)
    t_end = float(indicial.t[-1]) * P.L / P.U
    sel = times[times <= t_end]
    if sel.size < 3:
        return {"check": "raw_indicial", "t_end_s": t_end, "note": "indicial run shorter than two output steps"}
    dur, step = float(sel[-1]), 2.0 * h      # a physical comparison (percent level): a coarser step suffices
    a = _march_levels(system, smooth, dur, sel.size, step, 1)[-1][1]
    b = _march_levels(system, raw, dur, sel.size, step, 1)[-1][1]
    scale = float(np.max(np.abs(a))) or 1.0
    return {"check": "raw_indicial", "t_end_s": dur, "T_phi": phi.T, "max_difference": float(np.max(np.abs(a - b))),
            "relative_difference": float(np.max(np.abs(a - b)) / scale)}


# ----------------------------------------------------------------------------- registry and driver

@dataclass(frozen=True)
class InversionSpec(Spec):
    """An inversion method (``aero.registry.Spec``: name, func(system, times, *, options...),
    summary, options from the keyword-only signature) and ``needs_rational``: it needs a
    rational aerodynamic model (no branch cut; ``[response] model`` must name one)."""

    needs_rational: bool = False


#: Inversion methods: name -> ``InversionSpec`` (callable as ``METHODS[name](system, times, **options)``).
METHODS = Registry("inversion method", InversionSpec, ResponseError)
for _spec in (
        InversionSpec("bromwich", bromwich, "the trapezoidal rule on the Bromwich line Re s = c, the quadratic "
                      "part at infinity subtracted"),
        InversionSpec("residues_contour", residues_contour, "residues of the roots right of a contour around the "
                      "branch cut plus the trapezoidal rule on it, certified by a winding number"),
        InversionSpec("residues", residues, "the residue sum over every pole of a rational model (no path integral)",
                      needs_rational=True),
        InversionSpec("state_space", state_space, "python-control's simulation of the aeroelastic state space "
                      "of a rational model", needs_rational=True),
        InversionSpec("time_marching", time_marching, "Newmark with the aerodynamic convolutions, "
                      "Richardson-extrapolated from the two finest of three step sizes, its order checked")):
    METHODS.register(_spec)


def register_method(spec: InversionSpec, replace: bool = False) -> InversionSpec:
    """Add an inversion method to ``METHODS`` at run time (docs/extending.md); returns the spec."""
    return METHODS.register(spec, replace=replace)


def output_times(duration_s, n_times) -> np.ndarray:
    """t_i = i duration/(n_times - 1), i = 0..n_times-1 [s]."""
    if isinstance(duration_s, bool) or not isinstance(duration_s, (int, float, np.floating)) or \
            not math.isfinite(duration_s) or duration_s <= 0:
        raise ResponseError(f"`duration_s` must be a finite number > 0, got {duration_s!r}")
    if isinstance(n_times, bool) or not isinstance(n_times, (int, np.integer)) or n_times < 2:
        raise ResponseError(f"`n_times` must be an integer >= 2, got {n_times!r}")
    return np.linspace(0.0, float(duration_s), int(n_times))


def response(problem, excitation: Excitation, duration_s: float, n_times: int = 501,
             method: str = "residues_contour", **options) -> ResponseResult:
    """The response of ``problem`` to ``excitation`` at its (U, rho) on [0, duration_s].

    Parameters
    ----------
    problem : FlutterProblem
    excitation : Excitation
    duration_s : float
        > 0 [s].
    n_times : int
        Output times (equispaced, from 0).
    method : str
        A key of ``METHODS``.
    **options
        Options of the method (its spec's ``options``, e.g. ``contour``, ``tol``, ``levels``,
        ``roots``). A name that no method takes raises ResponseError; a name this method does
        not take is dropped with an ``aero.registry.UnusedOptionWarning`` (as ``solve_ivp``).

    Raises
    ------
    ResponseError, ResponseInputError, ContourChoiceError (all ValueError)
    """
    spec = METHODS.spec(method)
    options = METHODS.options_for(method, options)
    times = output_times(duration_s, n_times)
    system = response_system(problem, excitation)
    return spec.func(system, times, **options)
