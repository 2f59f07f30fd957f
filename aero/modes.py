"""Deflection modes h_n(x, y) as data (Stark Eq. 1): polynomials and tabulated shapes.

A mode is a frozen dataclass with a ``name``, a ``region`` ("wing" or the name of a control
surface of the grid: the mode is zero off that region) and two pure methods,

* ``value(x, eta)``: h [L] at points x [L], eta = y/b, ignoring the region;
* ``slope(x, eta)``: dh/dx [-] at the same points (needed for r = 1, Eq. 15).

``evaluate(mode, grid, where)`` applies the region mask of the grid's elements (membership by
element centre). Modes are those of one half wing; their symmetry about the root (Eq. 21) is a
property of the analysis (``symmetry = +1`` or ``-1``), not of each mode.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


class ModeError(ValueError):
    """A mode definition that breaks a stated rule."""


@dataclass(frozen=True)
class PolynomialMode:
    """h(x, eta) = sum_k c_k x^a_k eta^b_k on a region, zero elsewhere.

    Parameters
    ----------
    name : str
    terms : tuple of (a, b, c)
        Non-negative integer powers of x [L] and eta = y/b, and the coefficient c.
    region : str
        "wing" or a control-surface name.
    x_shift : float
        The polynomial is in (x - x_shift); e.g. x_shift = x_h gives h = x - x_h (Eq. 27).
    """

    name: str
    terms: tuple
    region: str = "wing"
    x_shift: float = 0.0

    def __post_init__(self):
        if not self.name:
            raise ModeError("`modes.name` must be a non-empty string")
        if len(self.terms) == 0:
            raise ModeError(f"`modes.{self.name}.terms` must hold at least one term")
        for term in self.terms:
            if len(term) != 3:
                raise ModeError(f"`modes.{self.name}.terms` entries must be [x_power, eta_power, coefficient], "
                                f"got {term!r}")
            a, b, c = term
            if any(isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0 for v in (a, b)):
                raise ModeError(f"`modes.{self.name}.terms` powers must be integers >= 0, got {term!r}")
            if not np.isfinite(c):
                raise ModeError(f"`modes.{self.name}.terms` coefficients must be finite, got {term!r}")

    def value(self, x, eta):
        """h [L] at x [L], eta [-] (arrays of one shape)."""
        xs = np.asarray(x, float) - self.x_shift
        eta = np.asarray(eta, float)
        return sum(c * xs**a * eta**b for a, b, c in self.terms) + np.zeros(np.broadcast(xs, eta).shape)

    def slope(self, x, eta):
        """dh/dx [-] at x [L], eta [-]."""
        xs = np.asarray(x, float) - self.x_shift
        eta = np.asarray(eta, float)
        out = np.zeros(np.broadcast(xs, eta).shape)
        for a, b, c in self.terms:
            if a > 0:
                out = out + c * a * xs ** (a - 1) * eta**b
        return out


@dataclass(frozen=True, eq=False)
class TabulatedMode:
    """h tabulated on a tensor grid of (x, eta), interpolated by a smoothing-free bicubic spline.

    Parameters
    ----------
    name : str
    x : array, shape (nx,)
        Strictly increasing chordwise stations [L] covering the region, nx >= 2.
    eta : array, shape (ne,)
        Strictly increasing spanwise stations (y/b) covering the region, ne >= 2.
    values : array, shape (nx, ne)
        h [L] at the stations.
    region : str
        "wing" or a control-surface name.

    Notes
    -----
    The interpolant is ``scipy.interpolate.RectBivariateSpline`` of degree min(3, n - 1) in each
    direction (exact for shapes linear in x, such as beam modes h = w(y) + (x - x_ea) theta(y),
    when nx = 2). Evaluation outside the table extrapolates the end polynomial pieces.
    """

    name: str
    x: np.ndarray
    eta: np.ndarray
    values: np.ndarray
    region: str = "wing"

    def __post_init__(self):
        x = np.asarray(self.x, float)
        eta = np.asarray(self.eta, float)
        values = np.asarray(self.values, float)
        for label, arr in (("x", x), ("eta", eta)):
            if arr.ndim != 1 or arr.size < 2 or np.any(np.diff(arr) <= 0):
                raise ModeError(f"`modes.{self.name}.{label}` must be strictly increasing with at least 2 points")
        if values.shape != (x.size, eta.size):
            raise ModeError(f"`modes.{self.name}.values` must have shape ({x.size}, {eta.size}), got {values.shape}")
        if not np.all(np.isfinite(values)):
            raise ModeError(f"`modes.{self.name}.values` must be finite")
        from scipy.interpolate import RectBivariateSpline

        spline = RectBivariateSpline(x, eta, values, kx=min(3, x.size - 1), ky=min(3, eta.size - 1), s=0)
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "eta", eta)
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "_spline", spline)

    def value(self, x, eta):
        """h [L] at x [L], eta [-]."""
        x, eta = np.broadcast_arrays(np.asarray(x, float), np.asarray(eta, float))
        return self._spline.ev(x, eta)

    def slope(self, x, eta):
        """dh/dx [-] at x [L], eta [-].

        With two x stations the interpolant is linear in x and its slope is the difference
        quotient (a degree-1 spline has no derivative routine in FITPACK).
        """
        x, eta = np.broadcast_arrays(np.asarray(x, float), np.asarray(eta, float))
        if self.x.size == 2:
            x0, x1 = self.x
            return (self._spline.ev(np.full_like(x, x1), eta) - self._spline.ev(np.full_like(x, x0), eta)) / (x1 - x0)
        return self._spline.ev(x, eta, dx=1)


@dataclass(frozen=True, eq=False)
class PiecewiseMode:
    """A mode made of parts, each serving one region of the grid (a splined FE mode whose flap
    carries its own spline).

    Parameters
    ----------
    name : str
    parts : tuple of (region, mode)
        The first part serves the whole wing; each later part replaces it on the elements of its
        region (membership by element centre, as ``evaluate``).

    ``value`` and ``slope`` (ignoring regions) are the first part's; ``evaluate`` and
    ``element_average_weights`` use each element's own part.
    """

    name: str
    parts: tuple
    region: str = "wing"

    def value(self, x, eta):
        return self.parts[0][1].value(x, eta)

    def slope(self, x, eta):
        return self.parts[0][1].slope(x, eta)


def _on_regions(mode, grid, x, eta, derivative=False):
    """Mode values (or slopes) at one point per element, zero off the mode's region; a
    ``PiecewiseMode`` takes each element's value from the part of its region."""
    def fn(m, xx, ee):
        return m.slope(xx, ee) if derivative else m.value(xx, ee)

    parts = getattr(mode, "parts", None)
    if parts is None:
        return np.where(grid.surface(mode.region), fn(mode, x, eta), 0.0)
    out = np.zeros(grid.n_elements)
    for k, (region, part) in enumerate(parts):
        mask = grid.surface(region) if k else np.ones(grid.n_elements, bool)
        if mask.any():
            out[mask] = fn(part, x[mask], eta[mask])
    return out


def evaluate(mode, grid, where: str = "centre", derivative: bool = False) -> np.ndarray:
    """Mode values on the grid's elements, zero off the mode's region.

    Parameters
    ----------
    mode : PolynomialMode or TabulatedMode
    grid : aero.grid.Grid
    where : {"centre", "upstream", "downstream"}
        Element centre (X_i, Y_j) (boundary condition, Eq. 15), upstream edge (x_i, Y_j)
        (pressure weighting, Eq. 26), or downstream edge (x_{i+1}, Y_j).
    derivative : bool
        Return dh/dx instead of h.

    Returns
    -------
    ndarray, shape (N,)
    """
    x = {"centre": grid.X, "upstream": grid.x_upstream, "downstream": grid.x_upstream + 2.0 * grid.dx}[where]
    eta = grid.Y / grid.planform.semispan
    return _on_regions(mode, grid, np.asarray(x, float), eta, derivative)


def stark_modes(x_hinge: float = 1.75, flap: str = "flap") -> tuple:
    """The six modes of Stark's Eq. 27 with g(eta) = 1.2 eta^2 - 0.2 eta^4 (Eq. 28).

    1: h = 1; 2: g(eta); 3: x; 4: x g(eta); 5: 1 on the flap; 6: x - x_h on the flap.
    """
    g = ((0, 2, 1.2), (0, 4, -0.2))
    return (
        PolynomialMode("plunge", ((0, 0, 1.0),)),
        PolynomialMode("bending", g),
        PolynomialMode("pitch", ((1, 0, 1.0),)),
        PolynomialMode("pitch_bending", tuple((1, b, c) for _, b, c in g)),
        PolynomialMode("flap_plunge", ((0, 0, 1.0),), region=flap),
        PolynomialMode("flap_rotation", ((1, 0, 1.0),), region=flap, x_shift=x_hinge),
    )


# ----------------------------------------------------------------------------- modes on a grid

_GAUSS2 = np.array([-1.0, 1.0]) / np.sqrt(3.0)

def mode_arrays(grid, modes):
    """Right-hand sides and pressure weights of the modes on a grid.

    Returns
    -------
    w : ndarray, shape (N, 2 nm)
        Normal velocity at the element centres: columns [dh_n/dx for all n (r = 1),
        h_n for all n (r = 2)] (Eq. 15).
    g : ndarray, shape (N, nm)
        (Delta S / S) h_m(x_i, Y_j) (Eq. 26).
    g_up : ndarray, shape (N, nm)
        The weight of each element's downstream neighbour (zero at the trailing edge), so that
        g_up^T dphi = sum_ij g_ij dphi_{i-1,j} (Eq. 24).
    """
    slope = np.column_stack([evaluate(m, grid, "centre", derivative=True) for m in modes])
    value = np.column_stack([evaluate(m, grid, "centre") for m in modes])
    g = np.column_stack([evaluate(m, grid, "upstream") for m in modes]) * (grid.element_area / grid.area)
    down = grid.downstream
    g_up = np.where((down >= 0)[:, None], g[np.maximum(down, 0)], 0.0)
    return np.hstack([slope, value]), g, g_up

def element_average_weights(grid, modes, trailing_edge: str = "collocation") -> np.ndarray:
    """Weights of the p dphi pressure term: (Delta S / S) (l_e / 2dx) times the average of h_m over
    the streamwise interval [x_i, x_i + l_e] of each element, at the strip centre Y_j.

    l_e = 2dx for every element except the trailing-edge elements, where

    * ``trailing_edge="collocation"`` (the "continuous" formulation): l_e = dx, the interval ends at
      the collocation point X_TE = x_w - dx, the effective shedding point of the element-wise wake
      (the impulse of the wake lattice, sum_m x_m p dphi_TE (z^(m-1) - z^m) = dphi_TE
      + p (x_w - dx) dphi_TE + O(p^2 dx^2), docs/oscillating.md);
    * ``trailing_edge="element"`` (the "sheet" formulation): l_e = 2dx, the whole element.

    The average is a two-point Gauss rule in x (exact for modes of degree <= 3 in x; for Stark's
    modes, degree <= 1, it is h_m at the interval's centre). In y the strip centre Y_j is used, as in
    Eq. 26 (midpoint rule, O(dy^2)). Zero off the mode's region (membership by element centre, as
    ``aero.modes.evaluate``).

    Returns
    -------
    ndarray, shape (N, nm)
    """
    if trailing_edge not in ("collocation", "element"):
        raise ValueError(f"`trailing_edge` must be 'collocation' or 'element', got {trailing_edge!r}")
    length = np.full(grid.n_elements, 2.0 * grid.dx)
    if trailing_edge == "collocation":
        length[grid.trailing_edge] = grid.dx
    mid = grid.x_upstream + 0.5 * length
    eta = grid.Y / grid.planform.semispan
    cols = []
    for mode in modes:
        avg = sum(_on_regions(mode, grid, mid + 0.5 * g * length, eta) for g in _GAUSS2) * 0.5
        cols.append(np.where(grid.surface(mode.region), avg * length / (2.0 * grid.dx), 0.0))
    return np.column_stack(cols) * (grid.element_area / grid.area)
