"""Closed contours for the nonlinear eigenvalue solvers, and the argument-principle count.

A contour is a frozen dataclass with a 2π-periodic parameterization ``point(theta)``.
``nodes(N)`` returns the trapezoidal rule on the equispaced parameters ``theta_k = 2πk/N``,

    (1/2πi) ∮ f(z) dz  ≈  Σ_k w_k f(z_k),   w_k = z'(theta_k) / (i N),

which converges geometrically, error ~ ρ^N, where ρ = ``distance_ratio(λ)`` < 1 measures how
close the nearest singularity λ of f lies to the contour (ρ → 1 on the contour).

``winding_number`` gives the change of arg det T(s) along a contour, refining the node set
adaptively: the zeros inside minus the poles inside, each pole counted with the rank the problem
declares (``problem.poles()``, ``flutter.nep.problem``); ``WindingCount.zeros`` adds them back.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .problem import poles_inside

__all__ = ["ContourError", "Circle", "Ellipse", "WindingCount", "winding_number"]


class ContourError(ValueError):
    """The contour passes through (or numerically on) an eigenvalue, or T is singular on it.

    Move or resize the contour.  ``s`` carries the offending point(s) when known.
    """

    def __init__(self, message: str, s=None):
        super().__init__(message)
        self.s = s


def _finite_complex(name: str, value) -> complex:
    try:
        z = complex(value)
    except (TypeError, ValueError):
        raise ValueError(f"`{name}` must be a finite complex number, got {value!r}") from None
    if not (math.isfinite(z.real) and math.isfinite(z.imag)):
        raise ValueError(f"`{name}` must be a finite complex number, got {value!r}")
    return z


def _positive(name: str, value) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"`{name}` must be a finite number > 0, got {value!r}") from None
    if not (math.isfinite(x) and x > 0.0):
        raise ValueError(f"`{name}` must be a finite number > 0, got {value!r}")
    return x


def _check_nodes(n_nodes) -> int:
    if isinstance(n_nodes, bool) or not isinstance(n_nodes, (int, np.integer)) or n_nodes < 8:
        raise ValueError(f"`n_nodes` must be an integer >= 8, got {n_nodes!r}")
    return int(n_nodes)


class _Contour:
    """Shared trapezoidal-rule machinery; subclasses define point, dpoint, contains."""

    def nodes(self, n_nodes: int) -> tuple[np.ndarray, np.ndarray]:
        """Trapezoidal nodes and weights for (1/2πi)∮ f(z) dz.

        Parameters
        ----------
        n_nodes : int
            Number N of equispaced parameter values theta_k = 2πk/N (N >= 8).

        Returns
        -------
        z : (N,) complex ndarray
            Nodes on the contour, counter-clockwise.
        w : (N,) complex ndarray
            Weights, so that (1/2πi)∮ f dz ≈ Σ_k w_k f(z_k).
        """
        n = _check_nodes(n_nodes)
        theta = 2.0 * np.pi * np.arange(n) / n
        return self.point(theta), self.dpoint(theta) / (1j * n)

    @property
    def scale(self) -> float:
        """Length used to scale z before forming moments [same unit as z]."""
        raise NotImplementedError


@dataclass(frozen=True)
class Circle(_Contour):
    """Circle |z - center| = radius, counter-clockwise.

    Parameters
    ----------
    center : complex
    radius : float, > 0
    """

    center: complex
    radius: float

    def __post_init__(self):
        object.__setattr__(self, "center", _finite_complex("center", self.center))
        object.__setattr__(self, "radius", _positive("radius", self.radius))

    @property
    def scale(self) -> float:
        return self.radius

    def point(self, theta):
        """z(theta) = center + radius·e^{i theta}; theta (...) -> (...) complex."""
        return self.center + self.radius * np.exp(1j * np.asarray(theta, dtype=float))

    def dpoint(self, theta):
        """dz/dtheta, shape as theta."""
        return 1j * self.radius * np.exp(1j * np.asarray(theta, dtype=float))

    def contains(self, z):
        """True strictly inside; z (...) -> (...) bool."""
        return np.abs(np.asarray(z) - self.center) < self.radius

    def distance_ratio(self, z):
        """Geometric convergence ratio ρ(z) in [0, 1] of the trapezoidal rule for a pole at z.

        ρ = |z - c|/r inside, r/|z - c| outside; the quadrature error of a pole term is
        ~ ρ^N, so ρ^N estimates how well z is resolved (inside) or suppressed (outside).
        """
        d = np.abs(np.asarray(z) - self.center) / self.radius
        with np.errstate(divide="ignore"):
            return np.where(d <= 1.0, d, 1.0 / d)


@dataclass(frozen=True)
class Ellipse(_Contour):
    """Axis-aligned ellipse z = center + a cos(theta) + i b sin(theta), counter-clockwise.

    Parameters
    ----------
    center : complex
    a : float, > 0
        Semi-axis along the real direction.
    b : float, > 0
        Semi-axis along the imaginary direction.
    """

    center: complex
    a: float
    b: float

    def __post_init__(self):
        object.__setattr__(self, "center", _finite_complex("center", self.center))
        object.__setattr__(self, "a", _positive("a", self.a))
        object.__setattr__(self, "b", _positive("b", self.b))

    @property
    def scale(self) -> float:
        return max(self.a, self.b)

    def point(self, theta):
        """z(theta); theta (...) -> (...) complex."""
        t = np.asarray(theta, dtype=float)
        return self.center + self.a * np.cos(t) + 1j * self.b * np.sin(t)

    def dpoint(self, theta):
        """dz/dtheta, shape as theta."""
        t = np.asarray(theta, dtype=float)
        return -self.a * np.sin(t) + 1j * self.b * np.cos(t)

    def contains(self, z):
        """True strictly inside; z (...) -> (...) bool."""
        d = np.asarray(z) - self.center
        return (d.real / self.a) ** 2 + (d.imag / self.b) ** 2 < 1.0

    def distance_ratio(self, z):
        """Convergence ratio ρ(z) in [0, 1] of the trapezoidal rule for a pole at z.

        With u = e^{i theta} the ellipse is z = c + α u + β/u, α = (a+b)/2, β = (a-b)/2;
        a pole at z sits at the roots u_j of α u² - (z-c) u + β = 0 and
        ρ = max_j min(|u_j|, 1/|u_j|) (ρ = 1 on the ellipse).
        """
        d = np.asarray(z, dtype=complex) - self.center
        alpha, beta = 0.5 * (self.a + self.b), 0.5 * (self.a - self.b)
        if beta == 0.0:
            return Circle(self.center, alpha).distance_ratio(z)
        disc = np.sqrt(d * d - 4.0 * alpha * beta)
        roots = np.stack([(d + disc) / (2 * alpha), (d - disc) / (2 * alpha)])
        m = np.abs(roots)
        with np.errstate(divide="ignore"):
            return np.max(np.minimum(m, 1.0 / m), axis=0)


# --------------------------------------------------------------------------- winding number


@dataclass(frozen=True)
class WindingCount:
    """Argument-principle count of the zeros of det T inside a contour.

    Attributes
    ----------
    count : int
        Winding number of det T(z(theta)), theta in [0, 2π): zeros inside with algebraic
        multiplicity minus the poles inside counted with their ranks.
    resolved : bool
        False when the node budget ran out before every phase step was below the limit.
    n_evaluations : int
        Number of points at which det T was evaluated.
    max_phase_step : float
        Largest |Δ arg det T| between neighbouring nodes [rad] at the end.
    poles : int
        Sum of the ranks of the problem's declared poles inside the contour.
    """

    count: int
    resolved: bool
    n_evaluations: int
    max_phase_step: float
    poles: int = 0

    @property
    def zeros(self) -> int:
        """Zeros of det T inside by the argument principle: ``count + poles``."""
        return self.count + self.poles


def _slogdet(problem, theta, contour):
    sign, logabs = np.linalg.slogdet(problem.T(contour.point(theta)))
    return sign, logabs


def _check_on_contour(sign, logabs, theta, contour):
    bad = (sign == 0) | ~np.isfinite(logabs)
    if np.any(bad):
        s = contour.point(theta[bad])
        raise ContourError(f"det T(s) vanishes on the contour at s = {s[0]:.6g}; move the contour", s)


def winding_number(problem, contour, n_nodes: int = 64, *, values=None, max_nodes: int = 4096,
                   max_phase_step: float = np.pi / 2, max_log_step: float = 2.0,
                   min_segment: float = 1e-11, min_nodes: int = 32) -> WindingCount:
    """Count eigenvalues inside ``contour`` by the argument principle, with adaptive refinement.

    count = (1/2π) Σ_k Δ_k,  Δ_k = arg( sgn det T(z_{k+1}) / sgn det T(z_k) ) in (-π, π],
    over a closed node set in theta.  A segment is bisected while |Δ_k| > ``max_phase_step``
    or |Δ log|det T|| > ``max_log_step`` (a zero close to the segment), so no 2π turn is lost.

    Parameters
    ----------
    problem : NEPProblem
        ``T(s)`` (...) -> (..., n, n) and ``poles()`` (counted into ``WindingCount.poles``).
    contour : Circle or Ellipse
    n_nodes : int
        Initial number of equispaced nodes (theta_k = 2πk/N, the quadrature nodes).
    values : (N, n, n) complex ndarray, optional
        T at the initial nodes, to reuse the quadrature evaluations.
    max_nodes : int
        Budget; when exceeded the result has ``resolved=False``.
    max_phase_step, max_log_step : float
        Refinement thresholds [rad] and [-] (natural log of |det| ratio).
    min_segment : float
        Smallest parameter step [rad]; a zero that still needs refining below it lies on
        the contour to working accuracy -> ContourError.
    min_nodes : int
        Coarser initial grids are bisected uniformly up to this size first (a coarse grid
        can alias a whole 2π turn into one innocuous-looking step).

    Returns
    -------
    WindingCount

    Raises
    ------
    ContourError
        det T(s) is zero or non-finite at a node, or a zero lies within ``min_segment``.
    """
    n0 = _check_nodes(n_nodes)
    theta = 2.0 * np.pi * np.arange(n0) / n0
    if values is None:
        sign, logabs = _slogdet(problem, theta, contour)
    else:
        sign, logabs = np.linalg.slogdet(values)
    _check_on_contour(sign, logabs, theta, contour)
    while True:
        dphi, dlog, h = _steps(theta, sign, logabs)
        bad = (np.abs(dphi) > max_phase_step) | (np.abs(dlog) > max_log_step)
        bad |= theta.size < min_nodes
        if not np.any(bad):
            return _winding_result(dphi, theta.size, True, poles_inside(problem, contour))
        if theta.size + np.count_nonzero(bad) > max_nodes:
            return _winding_result(dphi, theta.size, False, poles_inside(problem, contour))
        if np.min(h[bad]) < min_segment:
            k = np.flatnonzero(bad)[np.argmin(h[bad])]
            s = contour.point(theta[k])
            raise ContourError(f"an eigenvalue lies on the contour near s = {s:.6g}; move the contour", s)
        theta, sign, logabs = _bisect(problem, contour, theta, sign, logabs, bad, h)


def _steps(theta, sign, logabs):
    """Phase and log-modulus increments over the closed node set, and segment lengths."""
    sg = np.append(sign, sign[0])
    la = np.append(logabs, logabs[0])
    h = np.diff(np.append(theta, 2.0 * np.pi))
    return np.angle(sg[1:] / sg[:-1]), np.diff(la), h


def _bisect(problem, contour, theta, sign, logabs, bad, h):
    mid = theta[bad] + 0.5 * h[bad]
    s_new, l_new = _slogdet(problem, mid, contour)
    _check_on_contour(s_new, l_new, mid, contour)
    theta = np.concatenate([theta, mid])
    order = np.argsort(theta)
    return theta[order], np.concatenate([sign, s_new])[order], np.concatenate([logabs, l_new])[order]


def _winding_result(dphi, n_eval, resolved, poles) -> WindingCount:
    turns = float(np.sum(dphi)) / (2.0 * np.pi)
    return WindingCount(int(round(turns)), bool(resolved), int(n_eval), float(np.max(np.abs(dphi))), int(poles))
