"""Rayleigh-Ritz plate: generalized mass and Kirchhoff stiffness of any mode shapes on a planform.

Coordinates are those of ``aero`` (docs/structures.md section 3): x, y in units of L (root
semichord), eta = y/b, deflection z = L sum_n h_n(x, eta) q_n. For a uniform plate of areal
density m'' [kg/m^2] and flexural rigidity D = E t^3 / (12 (1 - nu^2)) [N m]:

    M_mn = m'' L^4  int int h_m h_n dx dy                                           [kg m^2]
    K_mn = D  int int [ h_m,xx h_n,xx + h_m,yy h_n,yy + nu (h_m,xx h_n,yy + h_m,yy h_n,xx)
                        + 2 (1 - nu) h_m,xy h_n,xy ] dx dy                           [N m]

(the second derivatives of z in metres are h_..../L and dA = L^2 dx dy, so L cancels in K).
Each mode is zero off its region; on a control surface the modes restricted to it describe
the motion relative to the wing, and their (rigid-body) curvature is zero there.

Springs add point and line terms (pitch angle theta = -dz/dX, nose up):

* support at (x_s, eta_s): k_z L^2 h_m h_n + k_theta h_m,x h_n,x at the point;
* hinge spring of a control surface, spread uniformly along the hinge line x = x_h:
  k_beta <h_m,x h_n,x> + k_t L^2 <h_m h_n>, where <.> is the mean over the hinge span and
  only the modes restricted to that surface enter (the relative rotation and translation of
  the surface at its hinge).

Quadrature: the planform is cut into pieces on which every mode is one polynomial (spanwise at
0, 1 and every control-surface bound; chordwise at every hinge line), each piece a trapezoid
x_a(y) <= x <= x_b(y) with straight sides, mapped to x = x_a + (x_b - x_a) xi. Gauss-Legendre
rules of n_xi and n_y points are exact when, for polynomial modes of x-degree p and eta-degree
q (largest over the modes), n_xi >= (2p + 1)/2 and n_y >= (4p + 2q + 2)/2 (the integrand has
degree 2p in xi and at most 2p + 2q + 1 in y). Other modes (tabulated) use
``DEFAULT_POINTS`` per direction unless ``quadrature_points`` is given.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aero.grid import Planform
from aero.modes import PolynomialMode, TabulatedMode

from .modal import DEFINITENESS_RTOL, ModalModel, StructureError

#: Gauss points per direction and piece for modes that are not polynomials.
DEFAULT_POINTS = 16


@dataclass(frozen=True)
class Support:
    """A point support spring on the plate.

    Parameters
    ----------
    x : float
        Chordwise position [L] of the point (and of the spanwise pitch axis through it).
    eta : float
        Spanwise position y/b, 0 <= eta <= 1.
    plunge_stiffness_n_m : float
        k_z [N/m] on the deflection z at the point, >= 0.
    pitch_stiffness_n_m_rad : float
        k_theta [N m/rad] on the pitch angle theta = -dz/dX at the point, >= 0.
    """

    x: float
    eta: float = 0.0
    plunge_stiffness_n_m: float = 0.0
    pitch_stiffness_n_m_rad: float = 0.0

    def __post_init__(self):
        if not np.isfinite(self.x):
            raise StructureError(f"`structure.supports.x` must be finite, got {self.x}")
        if not (np.isfinite(self.eta) and 0 <= self.eta <= 1):
            raise StructureError(f"`structure.supports.eta` must be in [0, 1], got {self.eta}")
        for name in ("plunge_stiffness_n_m", "pitch_stiffness_n_m_rad"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise StructureError(f"`structure.supports.{name}` must be >= 0, got {v}")


@dataclass(frozen=True)
class HingeSpring:
    """Springs between a control surface and the wing, spread along the hinge line.

    Parameters
    ----------
    surface : str
        Control-surface name.
    rotation_stiffness_n_m_rad : float
        k_beta [N m/rad], total over the hinge, >= 0.
    translation_stiffness_n_m : float
        k_t [N/m], total over the hinge, on the relative deflection at the hinge line, >= 0.
    """

    surface: str
    rotation_stiffness_n_m_rad: float
    translation_stiffness_n_m: float = 0.0

    def __post_init__(self):
        for name in ("rotation_stiffness_n_m_rad", "translation_stiffness_n_m"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise StructureError(f"`structure.hinges.{name}` must be >= 0, got {v}")


@dataclass(frozen=True, eq=False)
class Quadrature:
    """Points and weights on the half wing.

    Attributes
    ----------
    x, eta : ndarray, shape (P,)
        Points [L] and [-].
    weights : ndarray, shape (P,)
        Area weights [L^2] (sum = planform area b (1 + tau)).
    """

    x: np.ndarray
    eta: np.ndarray
    weights: np.ndarray


@dataclass(frozen=True)
class Plate:
    """A uniform Kirchhoff plate over the half wing with support and hinge springs.

    Parameters
    ----------
    planform : aero.grid.Planform
    reference_length_m : float
        L [m].
    areal_density_kg_m2 : float
        m'' [kg/m^2], > 0.
    flexural_rigidity_n_m : float
        D [N m], >= 0.
    poisson_ratio : float
        nu, in (-1, 0.5].
    control_surfaces : tuple of aero.grid.ControlSurface
    supports : tuple of Support
    hinges : tuple of HingeSpring
    quadrature_points : int, optional
        Gauss points per direction and piece; default exact for polynomial modes
        (``DEFAULT_POINTS`` otherwise).
    """

    planform: Planform
    reference_length_m: float
    areal_density_kg_m2: float
    flexural_rigidity_n_m: float
    poisson_ratio: float = 0.3
    control_surfaces: tuple = ()
    supports: tuple = ()
    hinges: tuple = ()
    quadrature_points: int | None = None

    def __post_init__(self):
        if not (np.isfinite(self.reference_length_m) and self.reference_length_m > 0):
            raise StructureError(f"`planform.reference_length_m` must be > 0, got {self.reference_length_m}")
        if not (np.isfinite(self.areal_density_kg_m2) and self.areal_density_kg_m2 > 0):
            raise StructureError(f"`structure.areal_density_kg_m2` must be > 0, got {self.areal_density_kg_m2}")
        if not (np.isfinite(self.flexural_rigidity_n_m) and self.flexural_rigidity_n_m >= 0):
            raise StructureError(f"`structure.flexural_rigidity_n_m` must be >= 0, got {self.flexural_rigidity_n_m}")
        if not (np.isfinite(self.poisson_ratio) and -1 < self.poisson_ratio <= 0.5):
            raise StructureError(f"`structure.poisson_ratio` must be in (-1, 0.5], got {self.poisson_ratio}")
        q = self.quadrature_points
        if q is not None and (isinstance(q, bool) or not isinstance(q, (int, np.integer)) or q < 1):
            raise StructureError(f"`structure.quadrature_points` must be an integer >= 1, got {q!r}")
        names = {cs.name for cs in self.control_surfaces}
        for h in self.hinges:
            if h.surface not in names:
                raise StructureError(f"`structure.hinges.surface` must name a control surface "
                                     f"({', '.join(sorted(names)) or 'none defined'}), got {h.surface!r}")
        object.__setattr__(self, "control_surfaces", tuple(self.control_surfaces))
        object.__setattr__(self, "supports", tuple(self.supports))
        object.__setattr__(self, "hinges", tuple(self.hinges))

    # ------------------------------------------------------------------ quadrature
    def points_needed(self, modes) -> tuple[int, int]:
        """(n_xi, n_y) Gauss points per piece: exact for polynomial modes (module docstring)."""
        if self.quadrature_points is not None:
            return self.quadrature_points, self.quadrature_points
        degrees = [_degree(m) for m in modes]
        if any(d is None for d in degrees):
            return DEFAULT_POINTS, DEFAULT_POINTS
        p = max(d[0] for d in degrees)
        q = max(d[1] for d in degrees)
        return max(1, math.ceil((2 * p + 1) / 2)), max(1, math.ceil((4 * p + 2 * q + 2) / 2))

    def quadrature(self, n_xi: int, n_y: int) -> Quadrature:
        """Gauss-Legendre points on the pieces of the half wing (module docstring)."""
        return planform_quadrature(self.planform, self.control_surfaces, n_xi, n_y)

    # ------------------------------------------------------------------ matrices
    def mass_matrix(self, modes) -> np.ndarray:
        """M_mn = m'' L^4 int h_m h_n dA [kg m^2], shape (n, n)."""
        quad = self.quadrature(*self.points_needed(modes))
        H = np.stack([self._masked(m, quad.x, quad.eta)["h"] for m in modes])
        return self.areal_density_kg_m2 * self.reference_length_m**4 * (H * quad.weights) @ H.T

    def plate_stiffness(self, modes) -> np.ndarray:
        """Kirchhoff bending stiffness [N m], shape (n, n) (module docstring), no springs."""
        quad = self.quadrature(*self.points_needed(modes))
        d = [self._masked(m, quad.x, quad.eta) for m in modes]
        xx, yy, xy = (np.stack([e[k] for e in d]) for k in ("xx", "yy", "xy"))
        nu, w = self.poisson_ratio, quad.weights
        K = (xx * w) @ xx.T + (yy * w) @ yy.T + nu * ((xx * w) @ yy.T + (yy * w) @ xx.T) \
            + 2.0 * (1.0 - nu) * (xy * w) @ xy.T
        return self.flexural_rigidity_n_m * K

    def spring_stiffness(self, modes) -> np.ndarray:
        """Support and hinge springs [N m], shape (n, n)."""
        n, L = len(modes), self.reference_length_m
        K = np.zeros((n, n))
        for s in self.supports:
            d = [self._masked(m, np.array([s.x]), np.array([s.eta])) for m in modes]
            h = np.array([e["h"][0] for e in d])
            hx = np.array([e["x"][0] for e in d])
            K += s.plunge_stiffness_n_m * L**2 * np.outer(h, h) + s.pitch_stiffness_n_m_rad * np.outer(hx, hx)
        for spring in self.hinges:
            cs = next(c for c in self.control_surfaces if c.name == spring.surface)
            n_pts = max(self.points_needed(modes))
            t, wt = np.polynomial.legendre.leggauss(n_pts)
            eta = cs.eta_inner + (cs.eta_outer - cs.eta_inner) * (t + 1) / 2
            wt = wt / 2.0                                 # mean over the hinge span
            x = np.full_like(eta, cs.x_hinge)
            on = np.array([m.region == cs.name for m in modes], dtype=float)
            h = np.stack([_derivatives(m, x, eta, self.planform.semispan)["h"] for m in modes]) * on[:, None]
            hx = np.stack([_derivatives(m, x, eta, self.planform.semispan)["x"] for m in modes]) * on[:, None]
            K += spring.rotation_stiffness_n_m_rad * (hx * wt) @ hx.T \
                + spring.translation_stiffness_n_m * L**2 * (h * wt) @ h.T
        return K

    def stiffness_matrix(self, modes) -> np.ndarray:
        """Plate plus spring stiffness [N m], shape (n, n)."""
        return self.plate_stiffness(modes) + self.spring_stiffness(modes)

    def modal_model(self, modes) -> ModalModel:
        """ModalModel of the given mode shapes (``aero.modes`` objects)."""
        modes = tuple(modes)
        M = self.mass_matrix(modes)
        _check_independent(M, modes)
        K = self.stiffness_matrix(modes)
        return ModalModel(M=M, K=0.5 * (K + K.T), names=tuple(m.name for m in modes),
                          shapes=modes, reference_length_m=self.reference_length_m,
                          description=f"Ritz plate, m'' = {self.areal_density_kg_m2} kg/m^2, "
                                      f"D = {self.flexural_rigidity_n_m} N m, nu = {self.poisson_ratio}")

    def _masked(self, mode, x, eta) -> dict:
        d = _derivatives(mode, x, eta, self.planform.semispan)
        mask = region_mask(mode.region, x, eta, self.control_surfaces)
        return {k: np.where(mask, v, 0.0) for k, v in d.items()}


def region_mask(region: str, x, eta, control_surfaces) -> np.ndarray:
    """True where (x, eta) lies on the region ("wing" or a control surface, as ``aero.grid.make_grid``)."""
    x, eta = np.broadcast_arrays(np.asarray(x, float), np.asarray(eta, float))
    if region == "wing":
        return np.ones(x.shape, dtype=bool)
    for cs in control_surfaces:
        if cs.name == region:
            return cs.contains(x, eta)
    valid = ", ".join(["wing", *(cs.name for cs in control_surfaces)])
    raise StructureError(f"`modes.region` {region!r} is not defined; valid regions: {valid}")


def planform_quadrature(planform: Planform, control_surfaces, n_xi: int, n_y: int) -> Quadrature:
    """Gauss-Legendre quadrature on the half wing, split at control-surface edges and hinges.

    Parameters
    ----------
    planform : aero.grid.Planform
    control_surfaces : sequence of aero.grid.ControlSurface
    n_xi, n_y : int
        Points per piece chordwise (in the mapped coordinate xi) and spanwise.

    Returns
    -------
    Quadrature
        Points (x [L], eta) and area weights [L^2].
    """
    b = planform.semispan
    cuts = sorted({0.0, 1.0, *(c.eta_inner for c in control_surfaces), *(c.eta_outer for c in control_surfaces)})
    txi, wxi = np.polynomial.legendre.leggauss(n_xi)
    ty, wy = np.polynomial.legendre.leggauss(n_y)
    xi, wxi = (txi + 1) / 2, wxi / 2
    xs, etas, ws = [], [], []
    for lo, hi in zip(cuts[:-1], cuts[1:]):
        hinges = sorted({c.x_hinge for c in control_surfaces if c.eta_inner <= lo and hi <= c.eta_outer})
        eta = lo + (hi - lo) * (ty + 1) / 2
        w_eta = wy * (hi - lo) / 2 * b                   # dy = b d eta
        x_le = planform.x_le(eta * b)
        edges = [x_le, *(np.full_like(eta, h) for h in hinges), np.full_like(eta, 2.0)]
        for xa, xb in zip(edges[:-1], edges[1:]):
            X = xa[:, None] + (xb - xa)[:, None] * xi[None, :]
            W = (w_eta * (xb - xa))[:, None] * wxi[None, :]
            xs.append(X.ravel())
            etas.append(np.repeat(eta, xi.size))
            ws.append(W.ravel())
    return Quadrature(x=np.concatenate(xs), eta=np.concatenate(etas), weights=np.concatenate(ws))


def _degree(mode):
    """(x-degree, eta-degree) of a PolynomialMode, None for other modes."""
    if isinstance(mode, PolynomialMode):
        return max(a for a, _, _ in mode.terms), max(b for _, b, _ in mode.terms)
    return None


def _derivatives(mode, x, eta, semispan: float) -> dict:
    """h [L] and its derivatives in x, y [L] (y = b eta) at points, region ignored.

    Returns a dict with "h", "x" (dh/dx), "xx", "yy", "xy", each of the points' shape.
    """
    x, eta = np.broadcast_arrays(np.asarray(x, float), np.asarray(eta, float))
    b = semispan
    if isinstance(mode, PolynomialMode):
        xs = x - mode.x_shift
        out = {k: np.zeros(x.shape) for k in ("h", "x", "xx", "yy", "xy")}
        for a, e, c in mode.terms:
            out["h"] = out["h"] + c * _pw(xs, a) * _pw(eta, e)
            out["x"] = out["x"] + c * a * _pw(xs, a - 1) * _pw(eta, e)
            out["xx"] = out["xx"] + c * a * (a - 1) * _pw(xs, a - 2) * _pw(eta, e)
            out["yy"] = out["yy"] + c * e * (e - 1) * _pw(xs, a) * _pw(eta, e - 2) / b**2
            out["xy"] = out["xy"] + c * a * e * _pw(xs, a - 1) * _pw(eta, e - 1) / b
        return out
    if isinstance(mode, TabulatedMode):
        s = mode._spline  # the interpolant aero itself evaluates (RectBivariateSpline)
        return {"h": s.ev(x, eta), "x": s.ev(x, eta, dx=1), "xx": s.ev(x, eta, dx=2),
                "yy": s.ev(x, eta, dy=2) / b**2, "xy": s.ev(x, eta, dx=1, dy=1) / b}
    raise StructureError(f"`modes.{getattr(mode, 'name', '?')}`: the Ritz plate needs a PolynomialMode or "
                         f"TabulatedMode, got {type(mode).__name__}")


def _pw(base, power: int):
    """base**power with zero for negative powers (derivative of a constant)."""
    if power < 0:
        return np.zeros_like(base)
    return base**power


def _check_independent(M: np.ndarray, modes) -> None:
    """The plate's generalized mass of ``[[modes]]`` must be positive definite: a zero shape, or
    shapes that repeat or combine to zero on the wing, make it singular. Reported with the modes
    of that combination (it was reported as `structure.mass_matrix`, a key a plate does not have)."""
    lam, vec = np.linalg.eigh(0.5 * (M + M.T))
    scale = np.max(np.abs(lam)) if lam.size else 0.0
    if scale > 0 and lam[0] > DEFINITENESS_RTOL * scale:
        return
    weight = np.abs(vec[:, 0])
    names = [m.name for m, w in zip(modes, weight) if w > 0.1 * weight.max()]
    what = f"mode {names[0]!r} is zero" if len(names) == 1 else f"modes {', '.join(map(repr, names))} combine to zero"
    raise StructureError(f"`modes` must be independent shapes on the wing: {what} there (the plate's generalized "
                         f"mass matrix has smallest eigenvalue {lam[0]:.3g}, largest {lam[-1]:.3g})")
