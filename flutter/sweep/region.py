"""The search region of the flutter roots: an ellipse in the logarithmic variable zeta.

With s = i w0 e^zeta (zeta = log(-i s/w0), principal branch),

    Re zeta = log(|s|/w0)          (log of the frequency scale),
    Im zeta = theta,  s = |s| (i cos theta - sin theta),   g = 2 Re s / Im s = -2 tan theta.

theta = 0 is the positive imaginary axis (undamped), theta > 0 stable roots, theta -> pi/2 the
negative real axis (the branch cut of A, never reached), theta = -pi/2 the positive real axis
(divergence roots), theta < -pi/2 the lower half plane next to it. A rectangle in zeta is a
band of frequencies times a band of damping: the region of interest, which no circle or ellipse
in the s-plane fits. The contour is an ellipse in zeta:

* it covers log-frequencies [log f_lo, log f_hi] with semi-axis a = `stretch` times their
  half-span, so that near the two ends the damping range is still sqrt(1 - 1/stretch^2) of the
  central one;
* in theta it spans [theta_c - b, theta_c + b], chosen so that at the frequency ends it reaches
  g_min above and `real_margin` below the positive real axis, and its top stays `cut_margin`
  below the cut (theta = pi/2) everywhere.

The mapped problem T~(zeta) = T(s(zeta))/s (``MappedProblem``) has the same eigenvectors; the
winding number of det T~ along the zeta-ellipse counts the roots s in the image region (the map
is one-to-one there). Roots are refined by Newton on T itself.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flutter.nep import Ellipse, NEPProblem

__all__ = ["SearchRegion", "MappedProblem", "region_for"]


@dataclass(frozen=True, eq=False)
class MappedProblem(NEPProblem):
    """T~(zeta) = T(s)/s with s = i w0 e^zeta (NEP problem contract).

    Dividing by s (analytic and nonzero in the zeta plane) leaves the eigenvalues and vectors
    unchanged and balances det T~ between the two ends of the band (~ s^-n at low frequency,
    ~ s^n at high frequency instead of ~ 1 and ~ s^2n), which keeps the phase and log-modulus
    steps of the winding count small. dT~/dzeta = T'(s) - T(s)/s (ds/dzeta = s).

    The poles of T~ are those of T at zeta(s_j) (and their images zeta + 2 pi i k, T~ being
    2 pi i-periodic; k = -1, 0, 1 cover every region of ``region_for``), with the same ranks:
    the map is conformal and s != 0 adds none.
    """

    problem: object
    omega0: float

    @property
    def n(self) -> int:
        return self.problem.n

    def s(self, zeta):
        return 1j * self.omega0 * np.exp(np.asarray(zeta, dtype=complex))

    def T(self, zeta):
        s = self.s(zeta)
        return self.problem.T(s) / s[..., None, None]

    def dT(self, zeta):
        s = self.s(zeta)
        return self.problem.dT(s) - self.problem.T(s) / s[..., None, None]

    def poles(self):
        s, r = self.problem.poles()
        s, r = np.asarray(s, complex), np.asarray(r, int)
        keep = s != 0
        z = np.log(-1j * s[keep] / self.omega0)
        k = 2j * np.pi * np.array([-1, 0, 1])
        return (z[None, :] + k[:, None]).ravel(), np.tile(r[keep], 3)


@dataclass(frozen=True)
class SearchRegion:
    """Ellipse in zeta = log(-i s/omega0) (module docstring).

    Attributes
    ----------
    omega0 : float
        Frequency scale [rad/s] (geometric mean of the band).
    ellipse : Ellipse
        The contour in the zeta plane.
    f_lo, f_hi : float
        Band of |s| [rad/s] covered with the full damping range.
    g_min : float
        Most negative damping g covered at the ends of the band.
    """

    omega0: float
    ellipse: Ellipse
    f_lo: float
    f_hi: float
    g_min: float

    def zeta(self, s):
        """zeta(s) = log(-i s/omega0); s (...) -> (...)."""
        return np.log(-1j * np.asarray(s, dtype=complex) / self.omega0)

    def s(self, zeta):
        return 1j * self.omega0 * np.exp(np.asarray(zeta, dtype=complex))

    def contains(self, s):
        """True for s strictly inside the region (s = 0 and the cut are never inside)."""
        s = np.asarray(s, dtype=complex)
        ok = np.isfinite(s) & (s != 0)
        z = self.zeta(np.where(ok, s, 1j * self.omega0))
        return ok & self.ellipse.contains(z)

    def mapped(self, problem) -> MappedProblem:
        return MappedProblem(problem, self.omega0)

    def boundary(self, n: int = 400):
        """Points of the boundary in the s-plane, (n,) complex (for plots)."""
        return self.s(self.ellipse.point(np.linspace(0.0, 2.0 * np.pi, n)))

    def scaled(self, factor: float) -> "SearchRegion":
        """The same region with both semi-axes times ``factor`` (to move a contour off a root)."""
        e = self.ellipse
        return SearchRegion(self.omega0, Ellipse(e.center, e.a * factor, e.b * factor), self.f_lo, self.f_hi,
                            self.g_min)

    def to_dict(self) -> dict:
        e = self.ellipse
        return {"omega0_rad_s": self.omega0, "f_lo_rad_s": self.f_lo, "f_hi_rad_s": self.f_hi,
                "g_min": self.g_min, "zeta_center": e.center, "zeta_a": e.a, "zeta_b": e.b}


def region_for(f_lo: float, f_hi: float, g_min: float = -2.0, stretch: float = 1.5,
               real_margin: float = 0.15, cut_margin: float = 0.3) -> SearchRegion:
    """The zeta-ellipse for a frequency band and a damping limit (module docstring).

    Parameters
    ----------
    f_lo, f_hi : float
        Band of |s| [rad/s], 0 < f_lo < f_hi.
    g_min : float
        Damping g = 2 Re s/Im s down to which roots are covered at the band ends (< 0).
    stretch : float
        a / (half-span of the band in log), > 1.
    real_margin : float
        Angle [rad] below the positive real axis reached at the band ends.
    cut_margin : float
        Smallest angular distance [rad] of the contour from the negative real axis.

    Raises
    ------
    ValueError
        When the damping range, the real-axis margin and the cut margin cannot all be met.
    """
    if not (0 < f_lo < f_hi and math.isfinite(f_hi)):
        raise ValueError(f"the search band must satisfy 0 < f_lo < f_hi, got {f_lo!r}, {f_hi!r}")
    if not g_min < 0:
        raise ValueError(f"`flutter.g_min` must be < 0, got {g_min!r}")
    if not stretch > 1:
        raise ValueError(f"`flutter.stretch` must be > 1, got {stretch!r}")
    x_lo, x_hi = math.log(f_lo), math.log(f_hi)
    omega0 = math.exp(0.5 * (x_lo + x_hi))
    a = stretch * 0.5 * (x_hi - x_lo)
    c_end = math.sqrt(1.0 - 1.0 / stretch**2)  # fraction of b available at the band ends
    top_end = math.atan(-0.5 * g_min)  # theta of g_min
    bottom_end = -0.5 * math.pi - real_margin
    b = 0.5 * (top_end - bottom_end) / c_end
    theta_c = 0.5 * (top_end + bottom_end)
    if theta_c + b > 0.5 * math.pi - cut_margin:
        b_max_top = 0.5 * math.pi - cut_margin - theta_c
        raise ValueError(f"`flutter.g_min` = {g_min} with stretch {stretch} reaches within {cut_margin} rad of "
                         f"the branch cut (needs b <= {b_max_top:.3f}, got {b:.3f}); raise g_min or stretch")
    return SearchRegion(omega0=omega0, ellipse=Ellipse(complex(0.0, theta_c), a, b), f_lo=f_lo, f_hi=f_hi,
                        g_min=g_min)
