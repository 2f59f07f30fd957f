"""Splines from structural (FE) nodes onto the aerodynamic elements (docs/structures.md section 6).

Coordinates: x downstream, y to starboard, z up, in units of the reference length L (the aerodynamic
grid's x and y = eta b); a spline is fitted once to the z values (and rotations) of all modes at its
nodes, then evaluated anywhere, for all modes at once.

* ``InfinitePlateSpline``: Harder & Desmarais (J. Aircraft 9(2), 1972; NASTRAN SPLINE1)

      w(x, y) = c0 + c1 x + c2 y + sum_i a_i K(r_i),   K(r) = r^2 ln r^2,   r_i^2 = (x-x_i)^2 + (y-y_i)^2

  with the N + 3 system  [[K_ij + C delta_ij, P], [P^T, 0]] [a; c] = [w; 0],  P = [1 x_i y_i],
  C >= 0 the attachment flexibility (C = 0 interpolates the nodes exactly; C > 0 smooths). The
  system is LU-factored once for every mode; the slope is the analytic derivative
  dw/dx = c1 + sum_i a_i 2 (x - x_i) (ln r_i^2 + 1).
* ``BeamSpline``: stick models (NASTRAN SPLINE2-like), along an elastic axis through the nodes,

      w(x, y) = w_ea(y) - (x - x_ea(y)) theta(y),   dw/dx = -theta(y),

  theta positive nose up (leading edge up). w_ea is a cubic in y (Hermite with the nodes' bending
  slopes dw/dy = R_x, or a natural cubic spline of w when there are no rotations); theta is the
  piecewise-linear interpolant of the nodes' R_y (the rotation about +y: with z up and x
  downstream a positive R_y lifts the leading edge), or, without rotations, the slope of the line
  fitted through the fore and aft nodes of each station.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg

from .modal import StructureError

#: Nodes closer than this fraction of their spread are one station of a beam spline.
STATION_RTOL = 1e-6
#: Nodes whose second singular value of the centred (x, y) cloud is below this fraction of the first
#: are collinear for a surface spline.
COLLINEAR_RTOL = 1e-8
SLOPES = ("spline", "rotations")


def plate_kernel(r2):
    """K = r^2 ln r^2 (0 at r = 0), elementwise; r2 = r^2 [L^2]."""
    r2 = np.asarray(r2, float)
    out = np.zeros_like(r2)
    pos = r2 > 0
    out[pos] = r2[pos] * np.log(r2[pos])
    return out


def _kernel_and_slope(x, y, xn, yn, slope: bool):
    dx = x[:, None] - xn[None, :]
    r2 = dx * dx + (y[:, None] - yn[None, :]) ** 2
    pos = r2 > 0
    logr = np.log(np.where(pos, r2, 1.0))
    if slope:                                   # d/dx (r^2 ln r^2) = 2 dx (ln r^2 + 1); 0 at r = 0
        return np.where(pos, 2.0 * dx * (logr + 1.0), 0.0)
    return r2 * logr


class InfinitePlateSpline:
    """Harder-Desmarais infinite-plate spline on N nodes (x_i, y_i) [L] for a set of columns.

    Parameters
    ----------
    x, y : array, shape (N,)
        Node positions [L].
    values : array, shape (N, n)
        w at the nodes, one column per mode (and per quantity splined).
    flexibility : float
        Attachment flexibility C >= 0 added to the kernel's diagonal [L^2] (0: interpolating).
    label : str
        Named in errors (e.g. the file and the spline).

    Raises
    ------
    StructureError
        Fewer than 3 nodes, or nodes on a line (the [1 x y] part is singular): use a beam spline.
    """

    def __init__(self, x, y, values, flexibility: float = 0.0, label: str = "spline"):
        x, y = np.asarray(x, float).ravel(), np.asarray(y, float).ravel()
        values = np.asarray(values, float).reshape(x.size, -1)
        if x.size < 3:
            raise StructureError(f"{label}: a surface spline needs at least 3 nodes, got {x.size}; "
                                 f"use `kind = \"beam\"` for a stick model")
        sv = np.linalg.svd(np.column_stack([x - x.mean(), y - y.mean()]), compute_uv=False)
        if sv[1] <= COLLINEAR_RTOL * max(sv[0], 1e-300):
            raise StructureError(f"{label}: the nodes lie on a line, a surface spline cannot span them; "
                                 f"use a beam spline (`kind = \"beam\"`) for a stick model")
        if not (np.isfinite(flexibility) and flexibility >= 0):
            raise StructureError(f"{label}: `flexibility` must be >= 0, got {flexibility}")
        n = x.size
        A = np.zeros((n + 3, n + 3))
        A[:n, :n] = _kernel_and_slope(x, y, x, y, False) + flexibility * np.eye(n)
        P = np.column_stack([np.ones(n), x, y])
        A[:n, n:], A[n:, :n] = P, P.T
        rhs = np.zeros((n + 3, values.shape[1]))
        rhs[:n] = values
        self.lu = scipy.linalg.lu_factor(A, check_finite=False)
        coef = scipy.linalg.lu_solve(self.lu, rhs, check_finite=False)
        self.x, self.y, self.flexibility = x, y, float(flexibility)
        self.a, self.c = coef[:n], coef[n:]
        self._cache = {}

    def _matrix(self, x, y, slope):
        key = (x.tobytes(), y.tobytes(), slope)
        if key not in self._cache:
            if len(self._cache) >= 4:
                self._cache.pop(next(iter(self._cache)))
            self._cache[key] = _kernel_and_slope(x, y, self.x, self.y, slope)
        return self._cache[key]

    def value(self, x, y, columns=slice(None)):
        """w at points (x, y) [L]: shape (n_points, n_columns)."""
        x, y = np.broadcast_arrays(np.asarray(x, float).ravel(), np.asarray(y, float).ravel())
        c = self.c[:, columns]
        return self._matrix(x, y, False) @ self.a[:, columns] + c[0] + x[:, None] * c[1] + y[:, None] * c[2]

    def slope(self, x, y, columns=slice(None)):
        """Analytic dw/dx at points (x, y) [L]: shape (n_points, n_columns)."""
        x, y = np.broadcast_arrays(np.asarray(x, float).ravel(), np.asarray(y, float).ravel())
        c = self.c[:, columns]
        return self._matrix(x, y, True) @ self.a[:, columns] + c[1] + 0.0 * x[:, None]


def _stations(y, tol):
    """Group sorted spanwise positions into stations (|dy| <= tol): (unique y, index of each node)."""
    order = np.argsort(y, kind="stable")
    ys = y[order]
    new = np.concatenate([[True], np.diff(ys) > tol])
    label = np.cumsum(new) - 1
    idx = np.empty(y.size, int)
    idx[order] = label
    centres = np.bincount(idx, y) / np.bincount(idx)
    return centres, idx


class BeamSpline:
    """Beam spline along an elastic axis for a set of modes (w = w_ea(y) - (x - x_ea(y)) theta(y)).

    Parameters
    ----------
    x, y : array, shape (N,)
        Node positions [L]. With rotations: the nodes on the elastic axis, one per station. Without:
        at least two nodes with distinct x at every station (elastic axis plus fore and aft points).
    w : array, shape (N, n)
        z translation [L] per mode.
    rx, ry : array, shape (N, n), optional
        Rotations about +x (dw/dy) and +y (theta, nose up) [rad].
    slope : {"rotations", "spline"}
        "rotations": theta from R_y and w_ea Hermite-cubic with w' = R_x (needs rotations).
        "spline": translations only: theta and w_ea from the line through each station's nodes,
        w_ea a natural cubic spline of y.
    label : str
    """

    def __init__(self, x, y, w, rx=None, ry=None, slope: str = "rotations", label: str = "spline"):
        x, y = np.asarray(x, float).ravel(), np.asarray(y, float).ravel()
        w = np.asarray(w, float).reshape(x.size, -1)
        if slope not in SLOPES:
            raise StructureError(f"{label}: `slope` must be one of {', '.join(map(repr, SLOPES))}, got {slope!r}")
        if slope == "rotations" and (rx is None or ry is None):
            raise StructureError(f"{label}: `slope = \"rotations\"` needs the nodes' rotations (shapes with 6 "
                                 f"components); give fore and aft points with `slope = \"spline\"`")
        span = max(np.ptp(y), np.ptp(x), 1e-300)
        ys, idx = _stations(y, STATION_RTOL * span)
        if ys.size < 2:
            raise StructureError(f"{label}: a beam spline needs nodes at 2 or more spanwise stations, got {ys.size}")
        ns = ys.size
        counts = np.bincount(idx, minlength=ns)
        xa = np.bincount(idx, x, minlength=ns) / counts                       # the axis: station centroid
        if slope == "rotations":
            if np.any(counts != 1):
                raise StructureError(f"{label}: with `slope = \"rotations\"` each spanwise station holds one "
                                     f"elastic-axis node; station y = {ys[np.argmax(counts != 1)]:.6g} L has "
                                     f"{counts.max()}")
            order = np.argsort(idx)
            wa, dw, th = w[order], np.asarray(rx, float).reshape(w.shape)[order], \
                np.asarray(ry, float).reshape(w.shape)[order]
        else:
            dx = x - xa[idx]
            sxx = np.bincount(idx, dx * dx, minlength=ns)
            if np.any(sxx <= (STATION_RTOL * span) ** 2):
                bad = ys[np.argmax(sxx <= (STATION_RTOL * span) ** 2)]
                raise StructureError(f"{label}: station y = {bad:.6g} L has no fore and aft nodes (distinct x): "
                                     f"the twist needs them, or rotations with `slope = \"rotations\"`")
            wa = np.stack([np.bincount(idx, w[:, k], minlength=ns) for k in range(w.shape[1])], 1) / counts[:, None]
            th = -np.stack([np.bincount(idx, dx * w[:, k], minlength=ns) for k in range(w.shape[1])], 1) \
                / sxx[:, None]
            dw = None
        from scipy.interpolate import CubicHermiteSpline, CubicSpline

        self.w_ea = CubicHermiteSpline(ys, wa, dw, axis=0) if dw is not None else \
            CubicSpline(ys, wa, axis=0, bc_type="natural")
        self.ys, self.xa, self.theta_nodes, self.slope_source = ys, xa, th, slope

    def _theta(self, y):
        return np.stack([np.interp(y, self.ys, self.theta_nodes[:, k]) for k in range(self.theta_nodes.shape[1])], 1)

    def value(self, x, y, columns=slice(None)):
        """w(x, y) = w_ea(y) - (x - x_ea(y)) theta(y) [L]: shape (n_points, n_columns)."""
        x, y = np.broadcast_arrays(np.asarray(x, float).ravel(), np.asarray(y, float).ravel())
        xe = np.interp(y, self.ys, self.xa)
        return (self.w_ea(y) - (x - xe)[:, None] * self._theta(y))[:, columns]

    def slope(self, x, y, columns=slice(None)):
        """dw/dx = -theta(y): shape (n_points, n_columns)."""
        x, y = np.broadcast_arrays(np.asarray(x, float).ravel(), np.asarray(y, float).ravel())
        return -self._theta(y)[:, columns]


class RotationSlope:
    """A surface spline whose slope comes from the FE rotations: dw/dx = -R_y splined (same nodes).

    The value is the translation spline's; the slope is a second infinite-plate spline of -R_y on
    the same factorization (``slope = "rotations"`` of a surface spline).
    """

    def __init__(self, x, y, w, ry, flexibility=0.0, label="spline"):
        n = np.asarray(w).reshape(np.size(x), -1).shape[1]
        self.n = n
        self.spline = InfinitePlateSpline(x, y, np.hstack([np.asarray(w).reshape(-1, n),
                                                           -np.asarray(ry).reshape(-1, n)]), flexibility, label)

    def value(self, x, y, columns=slice(None)):
        return self.spline.value(x, y)[:, :self.n][:, columns]

    def slope(self, x, y, columns=slice(None)):
        return self.spline.value(x, y)[:, self.n:][:, columns]
