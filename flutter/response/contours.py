"""Inversion contours Gamma for the Laplace inversion of a response (docs/response.md).

A contour is s(theta) = mu zeta(theta), -Theta <= theta <= Theta, traversed upwards, that
crosses the positive real axis and opens to the left around the branch cut (-inf, 0] of the
aerodynamic transfer functions. The shapes zeta are the optimized ones of Trefethen, Weideman
and Schmelzer (BIT 46, 2006), for which mu = N/t with N nodes on theta in (-pi, pi) is optimal
for a single time t:

    parabola   zeta = 0.1309 - 0.1194 theta^2 + 0.2500 i theta
    hyperbola  zeta = 2.246 [1 - sin(1.1721 - 0.3443 i theta)]
    talbot     zeta = -0.6122 + 0.5017 theta cot(0.6407 theta) + 0.2645 i theta

Im zeta grows monotonically with theta, so "to the right of Gamma" is decided in closed form.
Here mu, Theta and N are free: ``choose_contour`` picks mu away from the roots and the cut,
Theta so that the neglected ends are below the tolerance, and the response routine doubles N
until two node sets agree.

``closed_contour`` closes Gamma by the arc |s| = R = |s(Theta)| through the positive real axis:
the argument-principle count of det T on it must equal the number of roots found inside.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aero.registry import Registry, Spec

__all__ = ["CONTOURS", "ContourSpec", "register_contour", "InversionContour", "ClosedContour", "choose_contour",
           "contour_for_scale", "closed_contour", "truncation_bound", "ContourChoiceError"]


class ContourChoiceError(ValueError):
    """Contour parameters that break a rule (crossing a root or the cut, bad values)."""


# ------------------------------------------------------------------------- the shapes


def _parabola(th):
    return 0.1309 - 0.1194 * th * th + 0.25j * th


def _dparabola(th):
    return -0.2388 * th + 0.25j


def _parabola_theta(im):
    return im / 0.25


_HA, _HB, _HC = 1.1721, 0.3443, 2.246


def _hyperbola(th):
    return _HC * (1.0 - np.sin(_HA - 1j * _HB * th))


def _dhyperbola(th):
    return _HC * 1j * _HB * np.cos(_HA - 1j * _HB * th)


def _hyperbola_theta(im):
    return np.arcsinh(im / (_HC * math.cos(_HA))) / _HB


_TA, _TB, _TS, _TN = 0.6407, 0.5017, -0.6122, 0.2645


def _parabola_preimages(z):
    root = np.sqrt(-0.0625 - 4.0 * 0.1194 * (z - 0.1309) + 0j)
    return np.stack([(0.25j + root) / 0.2388, (0.25j - root) / 0.2388])


def _hyperbola_preimages(z):
    a = np.arcsin(1.0 - z / _HC + 0j)
    phis = [a, np.pi - a, a + 2 * np.pi, a - 2 * np.pi, -np.pi - a, 3 * np.pi - a]
    return np.stack([(_HA - ph) / (1j * _HB) for ph in phis])


def _talbot(th):
    th = np.asarray(th, dtype=complex)
    small = np.abs(th) < 1e-8
    x = np.where(small, 1.0, _TA * th)
    val = _TS + _TB * np.where(small, 1.0 / _TA, th / np.tan(x)) + 1j * _TN * th
    return val


def _dtalbot(th):
    th = np.asarray(th, dtype=complex)
    small = np.abs(th) < 1e-8
    x = np.where(small, 1.0, _TA * th)
    d = np.where(small, 0.0, 1.0 / np.tan(x) - x / np.sin(x) ** 2)
    return _TB * d + 1j * _TN


def _talbot_theta(im):
    return im / _TN


@dataclass(frozen=True)
class ContourSpec(Spec):
    """A contour shape zeta(theta) (``aero.registry.Spec``: ``func`` is zeta; no options).

    The shape contract: ``func(theta)`` -> zeta (vectorized, complex), ``dzeta(theta)`` its
    derivative, Im zeta increasing in theta with ``theta_of_imag(y)`` the real theta of
    Im zeta = y, zeta(0) > 0 real, Re zeta -> -inf (or the ends below the tolerance) as |theta|
    grows, conjugate symmetry zeta(-theta) = conj zeta(theta); ``theta_limit`` the largest
    admissible Theta; ``preimages(z)`` (optional) the complex theta candidates with zeta(theta) = z,
    stacked along a first axis (else Newton from theta_of_imag(Im z))."""

    dzeta: object = None
    theta_of_imag: object = None
    theta_limit: float = math.inf
    preimages: object = None

    @property
    def zeta(self):
        return self.func


#: The contour shapes: name -> ``ContourSpec`` (module docstring); ``register_contour`` adds one.
CONTOURS = Registry("inversion contour", ContourSpec, ContourChoiceError, field="`contour`")
for _spec in (
        ContourSpec("parabola", _parabola, "Weideman-Trefethen parabola 0.1309 - 0.1194 theta^2 + 0.25 i theta",
                    options=(), dzeta=_dparabola, theta_of_imag=_parabola_theta, preimages=_parabola_preimages),
        ContourSpec("hyperbola", _hyperbola, "Weideman-Trefethen hyperbola 2.246 [1 - sin(1.1721 - 0.3443 i theta)]",
                    options=(), dzeta=_dhyperbola, theta_of_imag=_hyperbola_theta,
                    preimages=_hyperbola_preimages),
        ContourSpec("talbot", _talbot, "modified Talbot -0.6122 + 0.5017 theta cot(0.6407 theta) + 0.2645 i theta",
                    options=(), dzeta=_dtalbot, theta_of_imag=_talbot_theta, theta_limit=0.995 * math.pi / _TA)):
    CONTOURS.register(_spec)


def register_contour(spec: ContourSpec, replace: bool = False) -> ContourSpec:
    """Add a contour shape to ``CONTOURS`` at run time (docs/extending.md); returns the spec."""
    return CONTOURS.register(spec, replace=replace)


def _shape(name):
    return CONTOURS.spec(name)


# ------------------------------------------------------------------------- a contour


@dataclass(frozen=True)
class InversionContour:
    """Gamma: s(theta) = mu zeta(theta), |theta| <= theta_max, upwards (module docstring).

    Attributes
    ----------
    shape : str
        A key of ``CONTOURS``.
    mu : float
        Scale [rad/s].
    theta_max : float
        Half range Theta of the parameter.
    n_nodes : int
        Trapezoidal intervals N on [-Theta, Theta] (even); N/2 + 1 evaluations (conjugate symmetry).
    t_window : (float, float)
        The times [s] the contour was chosen for.
    shift : float
        sigma [rad/s]: s = sigma + mu zeta(theta) (0 unless given). The contour must cross the
        real axis at s(0) = sigma + mu zeta(0) > 0, right of the cut (and of any lag pole).
    """

    shape: str
    mu: float
    theta_max: float
    n_nodes: int
    t_window: tuple = (0.0, 0.0)
    shift: float = 0.0

    def __post_init__(self):
        sh = _shape(self.shape)
        for name in ("mu", "theta_max"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float, np.floating)) and math.isfinite(v) and v > 0):
                raise ContourChoiceError(f"`contour.{name}` must be a finite number > 0, got {v!r}")
        if self.theta_max > sh.theta_limit:
            raise ContourChoiceError(f"`contour.theta_max` must be <= {sh.theta_limit:.4g} for the "
                                     f"{self.shape} contour, got {self.theta_max!r}")
        n = self.n_nodes
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 8 or n % 2:
            raise ContourChoiceError(f"`contour.n_nodes` must be an even integer >= 8, got {n!r}")
        if not (isinstance(self.shift, (int, float, np.floating)) and math.isfinite(self.shift)):
            raise ContourChoiceError(f"`contour.shift` must be a finite number, got {self.shift!r}")
        x0 = self.shift + self.mu * sh.zeta(0j).real
        if x0 <= 0:
            raise ContourChoiceError(f"`contour`: the {self.shape} with mu = {self.mu:g} rad/s and shift = "
                                     f"{self.shift:g} rad/s crosses the negative real axis (the branch cut) at "
                                     f"s = {x0:.6g}; it must cross the real axis at s > 0")

    def point(self, theta):
        """s(theta) [rad/s]."""
        return self.shift + self.mu * _shape(self.shape).zeta(np.asarray(theta, dtype=complex))

    def dpoint(self, theta):
        """ds/dtheta [rad/s]."""
        return self.mu * _shape(self.shape).dzeta(np.asarray(theta, dtype=complex))

    def nodes(self):
        """Upper-half nodes theta_k = k h, k = 0..N/2, h = 2 Theta/N, and the weights w_k with

            (1/2 pi i) int_Gamma g(s) ds = Re sum_k w_k g(s_k)       for g(conj s) = conj g(s),

        w_k = h s'(theta_k)/(pi i), halved at theta = 0 (the end nodes are negligible by the
        choice of Theta)."""
        h = 2.0 * self.theta_max / self.n_nodes
        th = h * np.arange(self.n_nodes // 2 + 1)
        s, ds = self.point(th), self.dpoint(th)
        w = h * ds / (np.pi * 1j)
        w[0] *= 0.5
        return s, w

    def refined(self) -> "InversionContour":
        """The same contour with twice the nodes (every old node is a new one)."""
        return InversionContour(self.shape, self.mu, self.theta_max, 2 * self.n_nodes, self.t_window, self.shift)

    @property
    def radius(self) -> float:
        """R = |s(Theta)| [rad/s]: where Gamma is truncated."""
        return float(abs(self.point(self.theta_max)))

    def right_of(self, z):
        """True where z lies to the right of Gamma (extended by its formula) and |z| < R."""
        z = np.asarray(z, dtype=complex)
        sh = _shape(self.shape)
        th = sh.theta_of_imag(z.imag / self.mu)
        th = np.clip(th, -0.999 * sh.theta_limit, 0.999 * sh.theta_limit) if math.isfinite(sh.theta_limit) else th
        edge = self.shift + self.mu * sh.zeta(th.astype(complex)).real
        return (z.real > edge) & (np.abs(z) < self.radius)

    def preimage(self, z, iterations: int = 60):
        """theta* with s(theta*) = z nearest the real theta axis: closed form for the parabola and
        the hyperbola, Newton from the real theta of the same Im s for Talbot. |Im theta*| is
        the distance that limits the trapezoidal rule; NaN where no preimage was found."""
        z = (np.atleast_1d(np.asarray(z, dtype=complex)) - self.shift) / self.mu
        sh = _shape(self.shape)
        cand = sh.preimages(z) if sh.preimages is not None else self._newton(z, iterations)[None]
        best = np.argmin(np.where(np.isfinite(cand), np.abs(cand.imag), np.inf), axis=0)
        th = np.take_along_axis(cand, best[None], axis=0)[0]
        ok = np.abs(_shape(self.shape).zeta(th) - z) <= 1e-9 * np.maximum(1.0, np.abs(z))
        return np.where(ok, th, np.nan)

    def _newton(self, z, iterations):
        sh = _shape(self.shape)
        lim = 0.999 * sh.theta_limit
        th = np.clip(sh.theta_of_imag(z.imag), -0.9 * lim, 0.9 * lim).astype(complex)
        for _ in range(iterations):
            step = (sh.zeta(th) - z) / sh.dzeta(th)
            step = np.where(np.abs(step) > 1.0, step / np.maximum(np.abs(step), 1e-300), step)
            th = th - step
            th = np.where(np.abs(th.real) > lim, np.sign(th.real) * lim + 1j * th.imag, th)
        return th

    def distance(self, z):
        """|Im theta*| for each z (``preimage``); 0 where no preimage was found (taken as on it)."""
        th = self.preimage(z)
        return np.where(np.isfinite(th), np.abs(th.imag), 0.0)

    def curve(self, n: int = 400):
        """Points of Gamma for plots, (n,) complex."""
        return self.point(np.linspace(-self.theta_max, self.theta_max, n))

    def to_dict(self) -> dict:
        return {"shape": self.shape, "mu_rad_s": self.mu, "shift_rad_s": self.shift, "theta_max": self.theta_max,
                "n_nodes": int(self.n_nodes), "t_window_s": list(self.t_window), "radius_rad_s": self.radius}


# ------------------------------------------------------------------------- closing and certifying


@dataclass(frozen=True)
class ClosedContour:
    """Gamma (reversed) closed by the arc |s| = R through the positive real axis.

    Counter-clockwise, 2 pi-periodic parameter (the ``flutter.nep`` contour contract for
    ``winding_number``): theta in [0, pi) the arc from s(-Theta) to s(Theta), [pi, 2 pi) Gamma
    back from s(Theta) to s(-Theta).
    """

    gamma: InversionContour

    @property
    def center(self) -> complex:
        return complex(0.5 * self.gamma.radius)

    @property
    def scale(self) -> float:
        return self.gamma.radius

    def point(self, theta):
        theta = np.mod(np.asarray(theta, dtype=float), 2.0 * np.pi)
        g = self.gamma
        end = g.point(g.theta_max)
        a0 = -float(np.angle(end))                 # arg s(-Theta), in (-pi, 0)
        arc = theta < np.pi
        phi = a0 + (theta / np.pi) * (-2.0 * a0)
        back = g.theta_max * (1.0 - 2.0 * (theta - np.pi) / np.pi)
        return np.where(arc, g.radius * np.exp(1j * phi), g.point(np.where(arc, 0.0, back)))

    def contains(self, z):
        return self.gamma.right_of(z)


def closed_contour(gamma: InversionContour) -> ClosedContour:
    """The certification contour of ``gamma`` (``ClosedContour``)."""
    return ClosedContour(gamma)


# ------------------------------------------------------------------------- choosing the parameters


def _theta_for_tail(shape, mu, t0, tol, shift=0.0):
    """Smallest Theta with exp(t0 (shift + mu Re zeta(Theta))) <= tol (the neglected ends)."""
    sh = _shape(shape)
    target = (math.log(tol) / t0 - shift) / mu
    lo, hi = 0.5, 1.0
    while sh.zeta(complex(hi)).real > target:
        if hi >= sh.theta_limit:
            return sh.theta_limit
        lo, hi = hi, min(2.0 * hi, sh.theta_limit)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if sh.zeta(complex(mid)).real > target else (lo, mid)
    return hi


def _theta_for_radius(shape, mu, theta, radius):
    """Theta grown until |s(Theta)| >= radius (within the shape's limit)."""
    sh = _shape(shape)
    while abs(mu * sh.zeta(complex(theta))) < radius and theta < sh.theta_limit:
        theta = min(1.1 * theta, sh.theta_limit)
    return theta


def _cut_points(mu):
    return -mu * np.array([0.0, 1e-3, 1e-2, 0.1, 1.0, 10.0]) + 0j


def choose_contour(shape: str, t0: float, t1: float, singular=(), *, tol: float = 1e-10,
                   growth: float = 12.0, n_mu: int = 41) -> tuple[InversionContour, float]:
    """Parameters of Gamma for the times [t0, t1] [s].

    mu is scanned on ``n_mu`` logarithmic values of [mu_hi e^-6, mu_hi], mu_hi = growth/(Re zeta(0) t1)
    (the amplification exp(mu t1 Re zeta(0)) of rounding errors stays below exp(growth)), and the
    value with the largest d/Theta is kept, d the smallest parameter distance |Im theta*| of the
    roots and poles ``singular`` and of the branch point from the real theta axis (the
    trapezoidal error goes like exp(-2 pi d/h), h = 2 Theta/N). Theta makes the neglected ends
    exp(mu t0 Re zeta(Theta)) <= tol and |s(Theta)| >= 2 max |singular|. N is the first even
    number with exp(-2 pi d/h) <= tol (at least 32, at most 8192).

    Returns
    -------
    (InversionContour, d) : the contour and its limiting distance d.
    """
    _shape(shape)
    z0 = _shape(shape).zeta(0j).real
    mu_hi = growth / (z0 * t1)
    mus = mu_hi * np.exp(np.linspace(-6.0, 0.0, n_mu))
    best = None
    sing = np.asarray(list(singular), dtype=complex)
    rmin = 2.0 * float(np.max(np.abs(sing))) if sing.size else 0.0
    for mu in mus:
        th = _theta_for_tail(shape, mu, t0, tol)
        if rmin > 0:
            th = _theta_for_radius(shape, mu, th, rmin)
        g = InversionContour(shape, float(mu), float(th), 32, (t0, t1))
        d = _distance(g, sing)
        score = d / th
        if best is None or score > best[0]:
            best = (score, g, d)
    _, g, d = best
    return InversionContour(shape, g.mu, g.theta_max, _node_count(g.theta_max, d, tol), (t0, t1)), d


def _node_count(theta_max, d, tol, n_max=8192):
    """The first even N >= 32 with exp(-2 pi d/h) <= tol, h = 2 Theta/N (at most ``n_max``)."""
    n = int(math.ceil(2.0 * theta_max * math.log(1.0 / tol) / (2.0 * math.pi * max(d, 1e-3))))
    return min(max(32, n + (n % 2)), n_max)


def _distance(g, singular):
    """d: the smallest parameter distance |Im theta*| of ``singular`` and of the cut from the real axis."""
    cut = g.preimage(_cut_points(g.mu))
    cut = np.abs(cut[np.isfinite(cut)].imag)
    return min(float(np.min(g.distance(singular), initial=np.inf)), float(np.min(cut, initial=np.inf)))


def contour_for_scale(shape: str, mu: float, t0: float, t1: float, singular=(), *, tol: float = 1e-10,
                      shift: float | None = None, growth: float = 12.0) -> tuple[InversionContour, float]:
    """Gamma of a given scale ``mu`` [rad/s] for the times [t0, t1] [s], the rest chosen for it.

    The crossing x0 = shift + mu Re zeta(0) is kept at or below growth/t1 (rounding amplified by at
    most e^growth, as ``choose_contour`` does by its choice of mu): without a given ``shift`` a
    scale too large for the window is moved left by shift = growth/t1 - mu Re zeta(0) (x0 > 0
    still, right of the cut). Theta makes the neglected ends exp(t0 Re s(Theta)) <= tol and
    |s(Theta)| >= 2 max |singular|; N follows from the distance d as in ``choose_contour``.

    Raises
    ------
    ContourChoiceError
        A given shift that amplifies rounding by more than e^growth, or a scale for which no
        Theta within the shape's limit neglects the ends to ``tol``.
    """
    sh = _shape(shape)
    z0 = sh.zeta(0j).real
    x_max = growth / t1
    if shift is None:
        shift = min(0.0, x_max - mu * z0)
    elif shift + mu * z0 > x_max * (1.0 + 1e-12):
        raise ContourChoiceError(f"`contour`: the {shape} with mu = {mu:g} rad/s and shift = {shift:g} rad/s crosses "
                                 f"the real axis at s = {shift + mu * z0:.4g} rad/s, which amplifies rounding by "
                                 f"e^{(shift + mu * z0) * t1:.3g} at t = {t1:g} s; give shift_rad_s <= "
                                 f"{x_max - mu * z0:.4g} or leave it out")
    InversionContour(shape, float(mu), 1.0, 32, (t0, t1), float(shift))   # mu and the crossing x0 > 0 checked
    th = _theta_for_tail(shape, mu, t0, tol, shift)
    if th >= sh.theta_limit and (shift + mu * sh.zeta(complex(0.999 * th)).real) * t0 > math.log(tol):
        raise ContourChoiceError(f"`contour`: the {shape} with mu = {mu:g} rad/s cannot neglect its ends to "
                                 f"tol = {tol:g} at t = {t0:g} s within theta <= {sh.theta_limit:.4g}; "
                                 "give a larger mu_rad_s or another contour")
    sing = np.asarray(list(singular), dtype=complex)
    if sing.size:
        g = InversionContour(shape, float(mu), float(th), 32, (t0, t1), float(shift))
        th = _theta_for_radius_shifted(g, 2.0 * float(np.max(np.abs(sing))))
    g = InversionContour(shape, float(mu), float(th), 32, (t0, t1), float(shift))
    d = _distance(g, sing)
    return InversionContour(shape, float(mu), float(th), _node_count(th, d, tol), (t0, t1), float(shift)), d


def _theta_for_radius_shifted(g, radius):
    """Theta of ``g`` grown until |s(Theta)| >= radius (within the shape's limit)."""
    sh = _shape(g.shape)
    theta = g.theta_max
    while abs(g.point(theta)) < radius and theta < sh.theta_limit:
        theta = min(1.1 * theta, sh.theta_limit)
    return theta


def truncation_bound(gamma, F_end, t) -> np.ndarray:
    """Bound of the neglected ends |theta| > Theta of (1/2 pi i) int e^{st} F ds, per time t (N,).

    With Re s decreasing at least linearly beyond Theta (every shape here), the tail is at most
    |F(s(Theta)) s'(Theta)| e^{t Re s(Theta)} / (pi t |d Re s/d theta (Theta)|) (both ends).
    ``F_end`` is the largest entry |F(s(Theta))| of the transform at the end node.
    """
    t = np.asarray(t, float)
    s, ds = gamma.point(gamma.theta_max), gamma.dpoint(gamma.theta_max)
    slope = max(abs(float(np.real(ds))), 1e-300)
    return F_end * abs(ds) * np.exp(t * float(np.real(s))) / (np.pi * t * slope)
