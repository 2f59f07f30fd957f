"""Subsonic oscillating lifting surface on a conforming grid: the doublet-lattice method, 0 <= M <= 0.9
(docs/oscillating.md, "Subsonic compressible flow").

The unknowns are line pressure doublets on the lattice lines of ``aero.conforming``: F_l on the
quarter line of panel l (from the strip's y0 to its ring edge ry1, the same lines that carry the
vortex rings' leading segments), Delta p = sum_l F_l delta(x - xi_l(y)) per unit span, in the units
of ``aero.conforming`` (Delta p = -2 (d/dx + p) Delta phi, A [q S], lengths [L], p [U/L]). A line
doublet of unit F leaves behind it the potential jump -(1/2) e^{-p (x - xi)} (the wake convected at
the free-stream speed), so that its normal wash at a point P is

    W_l(P) = -(1/2) [ D_l(P; M) + dD_l(P; M, k) ],

* D_l(P; M): the steady horseshoe of the line (bound segment plus streamwise legs to +inf) in
  the Prandtl-Glauert coordinates (x / beta, y), ``aero.conforming._line_potentials`` of the
  stretched lattice (beta = sqrt(1 - M^2)); at M = 0 this is the vortex lattice of
  ``aero.conforming`` itself, so that A(0) at M = 0 equals the conforming solver's to rounding;
* dD_l(P; M, k) = -(s/4 pi) int_line N(x0, y0) / y0^2 d(eta), the incremental kernel of the
  doublet-lattice method (Albano & Rodden, AIAA J. 7(2), 1969) with the numerator

      N = e^{-i k x0} K1(k1, u1) - K10,     K1 = -I1(u1, k1) - (M r1 / R) e^{-i k1 u1} / sqrt(1 + u1^2),
      K10 = -1 - x0 / R,   R = sqrt(x0^2 + beta^2 r1^2),   u1 = (M R - x0)/(beta^2 r1),   k1 = k r1,

  (Landahl's planar kernel, AIAA J. 5(5), 1967; x0 = x - xi, y0 = y - eta, r1 = |y0|) sampled at five
  points of the line, fitted by a quartic in eta and integrated against 1/y0^2 in closed form
  (Hadamard's finite part for the line of the point's own strip; Rodden, Taylor & McIntosh,
  J. Aircraft 35(5), 1998); s is the sign that makes the k = 0 part the horseshoe D_l.

I1(u1, k1) = int_{u1}^inf e^{-i k1 u} (1 + u^2)^{-3/2} du is, after one integration by parts,
e^{-i k1 u1} [R(u1) - i k1 sum_n a_n e^{-b_n u1} / (b_n + i k1)] with R(u) = 1 - u/sqrt(1 + u^2) exact
and the exponential sum R(u) ~ sum a_n e^{-b_n u} of ``EXPONENTIAL_FIT`` (u >= 0; u1 < 0 by
I1(u1) = 2 Re I1(0) - conj I1(-u1)).

Collocation at the panels' 3/4 points (``ConformingGrid.X``, ``Y``), boundary condition
w = dh/dx + p h (p = ik), the mirror image about y = 0 with the symmetry s of Eq. 21, and the
generalized forces A_mn = (1/S) sum_l F_l int_line h_m dy (the force of each line on its line, as
the d/dx part of ``aero.conforming``). The steady part D is factored into the solve only through
the total matrix: one complex LU per k.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from math import comb

import numpy as np
from scipy.linalg import lu_factor, lu_solve

__all__ = [
    "EXPONENTIAL_FIT",
    "LASCHKA_FIT",
    "MACH_MAX",
    "SubsonicOperator",
    "doublet_lattice_pressure",
    "doublet_lattice_transfer",
    "kernel_I1",
    "kernel_numerator",
    "kernel_total",
    "line_integral_weights",
    "subsonic_operator",
]

#: Largest Mach number of the subsonic solver (the linear theory's usual limit for thin wings).
MACH_MAX = 0.9

#: Exponential sum R(u) = 1 - u/sqrt(1 + u^2) ~ sum_n a_n exp(-b_n u), u >= 0: Desmarais' 12 terms,
#: b_n = 2^n b, n = 1..12, b = 0.009054814793 (R. N. Desmarais, "An accurate method for evaluating the
#: kernel of the integral equation relating lift to downwash in unsteady potential flow", AIAA Paper
#: 82-687, 1982). |error| <= 2.6e-5 on u >= 0; I1 from it is within 5e-5 max(1, k1) of the quadrature
#: of the exact integral (tests/test_subsonic.py). Rates doubling from term to term: one exp and squarings.
EXPONENTIAL_FIT = (
    np.array([0.000319759140, -0.000055461471, 0.002726074362, 0.005749551566, 0.031455895072, 0.106031126212,
              0.406838011567, 0.798112357155, -0.417749229098, 0.077480713894, -0.012677284771, 0.001787032960]),
    0.009054814793 * 2.0 ** np.arange(1, 13),
)
_B2 = EXPONENTIAL_FIT[1] ** 2

#: Laschka's 11-term sum R(u) ~ sum_n a_n exp(-n c u), c = 0.372 (B. Laschka, Z. Flugwiss. 11(7), 1963), as
#: printed by M. Blair (WL-TR-92-3028, 1992, p. 89) and used by the doublet-lattice programs of Albano &
#: Rodden and Blair: |error| <= 1.4e-3 on u >= 0 (tests/test_subsonic_refs.py). Only for reproducing
#: results computed with it (``doublet_lattice_pressure(exponential_fit="laschka")``).
LASCHKA_FIT = (
    np.array([0.24186198, -2.7918027, 24.991079, -111.59196, 271.43549, -305.75288,
              -41.183630, 545.98537, -644.78155, 328.72755, -64.279511]),
    0.372 * np.arange(1, 12),
)
_FITS = {"desmarais": EXPONENTIAL_FIT, "laschka": LASCHKA_FIT}

#: Sample points of the quartic along each line (fractions of its half-span).
_QUARTIC = np.array([-1.0, -0.5, 0.0, 0.5, 1.0])
#: Sample points of the parabola of Albano & Rodden (1969).
_PARABOLA = np.array([-1.0, 0.0, 1.0])
#: Beyond |sigma| = (distance of the point from the line's centre)/(half-span) > _FAR the quadrature
#: weights of the quartic come from Gauss-Legendre (the closed forms lose digits to cancellation).
_FAR = 3.0
#: Receiving points per block of the kernel evaluation (memory: block x lines x 5 x ~10 complex).
_BLOCK = 64


# ----------------------------------------------------------------------------------------------
# the kernel


def _R(u):
    """R(u) = 1 - u/sqrt(1 + u^2) without cancellation (u >= 0)."""
    s = np.sqrt(1.0 + u * u)
    return 1.0 / (s * (s + u))


def kernel_I1(u1, k1):
    """I1(u1, k1) = int_{u1}^inf e^{-i k1 u} (1 + u^2)^{-3/2} du (module docstring), any real u1, k1 >= 0.

    For u1 < 0, I1(u1) = 2 Re I1(0) - conj I1(-u1) with 2 Re I1(0) = 2 k1 K_1(k1) (the modified Bessel
    function: int_0^inf cos(k1 u) (1 + u^2)^{-3/2} du = k1 K_1(k1); 1 at k1 = 0).

    Parameters
    ----------
    u1, k1 : array_like (broadcast)

    Returns
    -------
    ndarray of complex
    """
    u1, k1 = np.broadcast_arrays(np.asarray(u1, float), np.asarray(k1, float))
    shape = u1.shape
    u1, k1 = u1.reshape(-1), k1.reshape(-1)
    return _Parts.of(u1, np.ones(u1.shape), np.zeros(u1.shape)).I1(k1).reshape(shape)


@dataclass(frozen=True, eq=False)
class _Parts:
    """The k-independent part of the planar kernel at samples (x0, r1) of one Mach number: u1,
    R(|u1|), the exponential terms a_n e^{-b_n |u1|}, K10 and the second term's factor."""

    r1: np.ndarray
    x0: np.ndarray
    u1: np.ndarray
    neg: np.ndarray          # flat indices with u1 < 0
    R_u: np.ndarray
    E: np.ndarray            # (n_terms,) + shape, float32: a_n e^{-b_n |u1|}
    K10: np.ndarray
    second: np.ndarray | None
    on: np.ndarray           # flat indices with r1 = 0

    @staticmethod
    def of(u1, r1, x0, K10=None, second=None, on=None):
        au = np.abs(u1)
        a, b = EXPONENTIAL_FIT
        q = np.exp(-b[0] * au)
        E = np.empty((a.size,) + au.shape)
        for n, an in enumerate(a):
            E[n] = an * q
            q = q * q                                          # b_{n+1} = 2 b_n
        neg = np.flatnonzero(u1.ravel() < 0)
        return _Parts(r1=r1, x0=x0, u1=u1, neg=neg, R_u=_R(au), E=E,
                      K10=np.zeros(u1.shape) if K10 is None else K10, second=second,
                      on=np.zeros(0, int) if on is None else np.flatnonzero(on.ravel()))

    def I1_parts(self, k1):
        """(Re, Im) of I1(u1, k1) at these samples (arrays of at least one dimension)."""
        return self._I1(k1)[:2]

    def _I1(self, k1):
        """(Re I1, Im I1, cos, sin of k1 |u1|)."""
        _, b = EXPONENTIAL_FIT
        k2 = k1 * k1
        D = self.E / (_B2.reshape((-1,) + (1,) * k2.ndim) + k2)
        im = D.sum(axis=0)
        re = np.tensordot(b, D, axes=1)
        phase = k1 * np.abs(self.u1)
        # e^{-i k1 |u1|} [R - i k1 re - k1^2 im]
        ar = self.R_u - k2 * im
        ai = -k1 * re
        c, s = np.cos(phase), np.sin(phase)
        I_r = c * ar + s * ai
        I_i = c * ai - s * ar
        if self.neg.size:
            from scipy.special import k1 as bessel_k1

            flat = I_r.reshape(-1)
            kn = k1.reshape(-1)[self.neg]
            twice = np.where(kn > 0, 2.0 * kn * bessel_k1(np.where(kn > 0, kn, 1.0)), 2.0)
            flat[self.neg] = twice - flat[self.neg]
        return I_r, I_i, c, s

    def I1(self, k1):
        """I1(u1, k1) at these samples."""
        I_r, I_i = self.I1_parts(k1)
        return I_r + 1j * I_i

    def numerator_parts(self, k):
        """(Re, Im) of N = e^{-i k x0} K1 - K10 at reduced frequency k (``kernel_numerator``)."""
        k1 = k * self.r1
        I_r, I_i, c1, s1 = self._I1(k1)
        K1r, K1i = -I_r, -I_i
        sign_u = np.where(self.u1 < 0, -1.0, 1.0)
        if self.second is not None:                            # - second e^{-i k1 u1}, k1 u1 = +-k1 |u1|
            K1r -= self.second * c1
            K1i += self.second * (sign_u * s1)
        if self.second is None:                                # M = 0: k1 |u1| = k |x0|, so e^{-i k x0} from it
            c, s = c1, -sign_u * s1                            # sign(x0) = -sign(u1)
        else:
            ph = k * self.x0
            c, s = np.cos(ph), np.sin(ph)
        Nr = c * K1r + s * K1i - self.K10
        Ni = c * K1i - s * K1r
        if self.on.size:
            x = self.x0.reshape(-1)[self.on]
            behind = x > 0.0
            Nr.reshape(-1)[self.on] = np.where(behind, 2.0 * (1.0 - np.cos(k * x)), 0.0)
            Ni.reshape(-1)[self.on] = np.where(behind, 2.0 * np.sin(k * x), 0.0)
        return Nr, Ni

    def numerator(self, k):
        """N = e^{-i k x0} K1 - K10 at reduced frequency k (``kernel_numerator``)."""
        Nr, Ni = self.numerator_parts(k)
        return Nr + 1j * Ni


def kernel_parts(x0, y0, mach) -> _Parts:
    """The k-independent part of the planar kernel at (x0, y0) [L] and Mach ``mach`` (``_Parts``)."""
    x0, y0 = np.broadcast_arrays(np.asarray(x0, float), np.asarray(y0, float))
    beta2 = 1.0 - mach * mach
    r1 = np.abs(y0)
    on = r1 == 0.0
    r1s = np.where(on, 1.0, r1)
    R = np.sqrt(x0 * x0 + beta2 * r1s * r1s)
    u1 = (mach * R - x0) / (beta2 * r1s)
    second = (mach * r1s / R) / np.sqrt(1.0 + u1 * u1) if mach else None
    return _Parts.of(u1, r1s, x0, K10=-1.0 - x0 / R, second=second, on=on)


def kernel_numerator(x0, y0, k, mach):
    """N = e^{-i k x0} K1 - K10 of the planar kernel (module docstring), any x0, y0 [L], k >= 0 [U/L].

    At r1 = |y0| = 0: N = 2 (1 - e^{-i k x0}) behind the doublet (x0 > 0) and 0 ahead of it (the
    limits of K1 and K10 there).
    """
    x0, y0 = np.broadcast_arrays(np.asarray(x0, float), np.asarray(y0, float))
    return kernel_parts(x0.reshape(-1), y0.reshape(-1), mach).numerator(k).reshape(x0.shape)


def _I1_fit(u1, k1, fit):
    """I1(u1, k1) (module docstring) with the exponential sum ``fit`` = (a, b); for u1 < 0 the reflection
    I1(u1) = 2 Re I1(0) - conj I1(-u1) with I1(0) from the same sum (Blair 1992, Eq. 275)."""
    a, b = fit

    def pos(u):
        E = a[:, None] * np.exp(-b[:, None] * u[None, :])
        J = (E / (b[:, None] + 1j * k1[None, :])).sum(axis=0)
        return np.exp(-1j * k1 * u) * (_R(u) - 1j * k1 * J)

    au = np.abs(u1)
    out = pos(au)
    neg = u1 < 0
    if neg.any():
        twice = 2.0 * pos(np.zeros(au.shape)).real
        out = np.where(neg, twice - out.conj(), out)
    return out


def kernel_total(x0, y0, k, mach, fit=EXPONENTIAL_FIT):
    """e^{-i k x0} K1(x0, y0): the planar kernel numerator with its steady part (module docstring; the
    doublet-lattice kernel before the horseshoe is split off), any x0, y0 [L], k >= 0 [U/L].

    I1 comes from the exponential sum ``fit`` = (a, b) (``EXPONENTIAL_FIT`` or ``LASCHKA_FIT``), for
    u1 < 0 through I1(u1) = 2 Re I1(0) - conj I1(-u1) with I1(0) from the same sum. At r1 = |y0| = 0:
    -2 e^{-i k x0} behind the doublet (x0 > 0), 0 ahead of it.
    """
    x0, y0 = np.broadcast_arrays(np.asarray(x0, float), np.asarray(y0, float))
    shape = x0.shape
    x0, y0 = x0.reshape(-1), y0.reshape(-1)
    beta2 = 1.0 - mach * mach
    r1 = np.abs(y0)
    on = r1 == 0.0
    r1s = np.where(on, 1.0, r1)
    R = np.sqrt(x0 * x0 + beta2 * r1s * r1s)
    u1 = (mach * R - x0) / (beta2 * r1s)
    k1 = k * r1s
    K1 = -_I1_fit(u1, k1, (np.asarray(fit[0], float), np.asarray(fit[1], float)))
    K1 = K1 - (mach * r1s / R) * np.exp(-1j * k1 * u1) / np.sqrt(1.0 + u1 * u1)
    out = np.exp(-1j * k * x0) * K1
    out = np.where(on, np.where(x0 > 0.0, -2.0 * np.exp(-1j * k * x0), 0.0), out)
    return out.reshape(shape)


# ----------------------------------------------------------------------------------------------
# integration along a line


@cache
def _quartic_inverse():
    """V^{-1} of the quartic's sample points: coefficients c_m = V^{-1} N_s of N(s) = sum c_m s^m."""
    V = np.vander(_QUARTIC, 5, increasing=True)
    return np.linalg.inv(V)


def _fp_moments(sigma):
    """w_m(sigma) = FP int_{-1}^{1} s^m/(s - sigma)^2 ds, m = 0..4 (closed form; |sigma| != 1)."""
    sg = np.asarray(sigma, float)
    t1, t0 = 1.0 - sg, -1.0 - sg                                # t = s - sigma at s = 1 and s = -1
    # int t^{j-2} dt over [t0, t1]: j = 0 (finite part), 1 (principal value), 2..4
    P = [-1.0 / t1 + 1.0 / t0, np.log(np.abs(t1 / t0))]
    P += [(t1 ** (j - 1) - t0 ** (j - 1)) / (j - 1) for j in range(2, 5)]
    out = []
    for m in range(5):
        acc = np.zeros(sg.shape)
        for j in range(m + 1):
            acc = acc + comb(m, j) * sg ** (m - j) * P[j]
        out.append(acc)
    return np.stack(out, axis=-1)


def _gauss_moments(sigma, nodes: int = 10):
    """w_m(sigma) by Gauss-Legendre, for |sigma| > _FAR (the integrand is regular)."""
    s, w = np.polynomial.legendre.leggauss(nodes)
    sg = np.asarray(sigma, float)[..., None]
    f = w / (s - sg) ** 2
    return np.stack([(f * s ** m).sum(axis=-1) for m in range(5)], axis=-1)


def line_integral_weights(sigma, degree: int = 4):
    """Weights omega_s (..., degree + 1) with FP int_{-1}^{1} N(s)/(s - sigma)^2 ds = sum_s omega_s N(s_s)
    for the polynomial through the samples: ``degree=4`` the quartic through s_s = -1, -1/2, 0, 1/2, 1
    (Rodden, Taylor & McIntosh 1998), ``degree=2`` the parabola through -1, 0, 1 (Albano & Rodden 1969);
    exact for N of that degree.

    Parameters
    ----------
    sigma : array_like
        The point's position relative to the line's centre, in half-spans.
    degree : {4, 2}
    """
    if degree not in (2, 4):
        raise ValueError(f"`degree` must be 4 (quartic) or 2 (parabola), got {degree!r}")
    sg = np.asarray(sigma, float)
    far = np.abs(sg) > _FAR
    m = np.empty(sg.shape + (5,))
    m[far] = _gauss_moments(sg[far])
    m[~far] = _fp_moments(sg[~far])
    if degree == 4:
        return m @ _quartic_inverse()
    return m[..., :3] @ np.linalg.inv(np.vander(_PARABOLA, 3, increasing=True))


# ----------------------------------------------------------------------------------------------
# the operator


def _check_mach(mach) -> float:
    if isinstance(mach, bool) or not isinstance(mach, (int, float, np.integer, np.floating)):
        raise TypeError(f"`mach` must be a number, got {mach!r}")
    mach = float(mach)
    if not (0.0 <= mach <= MACH_MAX):
        raise ValueError(f"`mach` must be in [0, {MACH_MAX:g}] (subsonic lifting-surface theory), got {mach!r}")
    return mach


def _check_ik(p) -> np.ndarray:
    """p = i k, k real (A(-ik) = conj A(ik): the kernel's k enters through e^{-i k ...} only)."""
    p = np.atleast_1d(np.asarray(p, complex)).ravel()
    if not np.all(np.isfinite(p)):
        raise ValueError("`p` must be finite")
    if np.any(p.real != 0.0):
        raise ValueError("`p` of the subsonic solver must be i k with k real (harmonic motion; the kernel "
                         "is that of oscillating flow): continue A(p) off the axis through a fit")
    return p


@dataclass(frozen=True, eq=False)
class SubsonicOperator:
    """The k-independent part of the subsonic solver on one grid, modes and Mach; ``transfer(p)``
    gives A(ik) (an ``aero.oscillating.OscillatingResult``; module docstring)."""

    grid: object
    modes: tuple
    symmetry: int
    mach: float
    ring: object             # aero.conforming.ConformingOperator: today's incompressible solver
    dD_steady: np.ndarray    # (N, N) D(M) - D(0), steady horseshoes in Prandtl-Glauert coordinates
    T: tuple                 # (d0, d1, s0, s1): F = (T0 + p T1) dphi, T = diag(d0 + p d1) + subdiag(s0 + p s1)
    lines: tuple             # (xc, yc, e, slope) of the quarter lines

    def increments(self, ks) -> np.ndarray:
        """dD(M, k) - dD(0, k) for each k >= 0 of ``ks``, shape (n_k, N, N): the incremental kernels'
        difference (module docstring), with the image of the symmetry folded in."""
        return _increments_at(self.grid.X, self.grid.Y, self.lines, np.asarray(ks, float), self.mach, 0.0,
                              self.symmetry)

    def transfer(self, p):
        """A(ik) for p = i k (k real), an ``aero.oscillating.OscillatingResult``; at M = 0 the result of
        ``aero.conforming`` itself."""
        from .conforming import _wake_columns
        from .oscillating import OscillatingResult

        p = _check_ik(p)
        ring = self.ring
        if self.mach == 0.0:
            return ring.transfer(p)
        nm = len(self.modes)
        S = self.grid.S_ref
        te = self.grid.trailing_edge
        ks = np.abs(p.imag)
        A_r = np.empty((p.size, 2, nm, nm), complex)
        res = np.empty(p.size)
        rhs = ring.w.astype(complex)
        chunk = _k_chunk(self.grid.n_elements)
        for first in range(0, p.size, chunk):
            dD = self.increments(ks[first:first + chunk])
            for j, k in enumerate(ks[first:first + chunk]):
                i = first + j
                pk = 1j * k
                W = ring.W.astype(complex)
                W[:, te] += _wake_columns(pk, ring.wake)
                W -= 0.5 * _times_T(self.dD_steady + dD[j], self.T, pk)
                phi = lu_solve(lu_factor(W, check_finite=False), rhs, check_finite=False)
                res[i] = _residual(W, phi, rhs)
                Ar = (-2.0 * ring.g_line.T @ phi - 2.0 * pk * ring.g_area.T @ phi) / S
                A_r[i, 0], A_r[i, 1] = Ar[:, :nm], Ar[:, nm:]
        neg = p.imag < 0
        A_r[neg] = A_r[neg].conj()
        A = A_r[:, 0] + p[:, None, None] * A_r[:, 1]
        return OscillatingResult(grid=self.grid, modes=tuple(m.name for m in self.modes), symmetry=self.symmetry,
                                 p=p, A=A, A_r=A_r, residuals=res, wake_terms=int(ring.wake.M.max()),
                                 wake_estimate=np.zeros(p.size), method="dense",
                                 formulation=f"conforming, M = {self.mach:g}", wake_nodes=ring.wake.M.size)


def _residual(W, x, b) -> float:
    """||W x - b|| / (||W||_1 ||x||)."""
    return float(np.linalg.norm(W @ x - b) / (np.abs(W).sum(axis=0).max() * max(np.linalg.norm(x), 1e-300)))


def _dlm_collocation(grid, yc):
    """The 3/4 points of the boxes at the lines' centre y: (X, Y)."""
    t = (yc - grid.y0) / grid.width
    x34 = grid.xl + 0.75 * (grid.xt - grid.xl)
    return x34[:, 0] + t * (x34[:, 1] - x34[:, 0]), yc


def _dlm_matrix(grid, k, symmetry, mach, tip_inset):
    """-(1/2) [D(M) + dD(M, k)] (N, N) of the classical doublet-lattice method on the panels' quarter
    lines, collocated at the 3/4 point of each panel at the lines' centre y, and the lines' corners."""
    beta = np.sqrt(1.0 - mach * mach)
    xc, yc, e, slope, corners = _line_geometry(grid, tip_inset)
    X, Y = _dlm_collocation(grid, yc)
    lines = (corners[0, 0] / beta, corners[0, 1], corners[3, 0] / beta, corners[3, 1])
    D = _horseshoes(X / beta, Y, lines)
    if symmetry:
        D += symmetry * _horseshoes(X / beta, -Y, lines)
    if k:
        D = D + _increments_at(X, Y, (xc, yc, e, slope), np.array([abs(k)]), mach, None, symmetry)[0]
    W = -0.5 * D
    return (W.conj() if k < 0 else W), corners


def _dlm_matrix_sampled(grid, k, symmetry, mach, tip_inset, degree, steady, fit):
    """The doublet-lattice matrix W (N, N) (F = W^{-1} w, as ``_dlm_matrix``) with the line integral of
    every pair from the polynomial of ``degree`` through the kernel's samples at all distances, the
    kernel's I1 from ``fit``, and the steady part either the horseshoes (``steady="horseshoe"``: the
    polynomial fits e^{-ikx0} K1 - K10) or in the fitted kernel itself (``"kernel"``: e^{-ikx0} K1, as
    Albano & Rodden's and Blair's programs)."""
    xc, yc, e, slope, corners = _line_geometry(grid, tip_inset)
    X, Y = _dlm_collocation(grid, yc)
    s = _QUARTIC if degree == 4 else _PARABOLA
    ka = abs(float(k))
    W = np.zeros((X.size, xc.size), complex)
    rows = max(1, _SAMPLES_PER_BLOCK // (len(fit[0]) * s.size * xc.size))     # the sums' terms per block
    for sign, Y_img in ((1.0, Y), (float(symmetry), -Y)):
        if sign == 0.0:
            continue
        for r in range(0, X.size, rows):
            px, py = X[r:r + rows], Y_img[r:r + rows]
            sigma = (py[:, None] - yc[None, :]) / e[None, :]
            w = line_integral_weights(sigma, degree) / e[None, :, None]
            eta = e[None, :, None] * s
            x0 = px[:, None, None] - (xc[None, :, None] + slope[None, :, None] * eta)
            y0 = py[:, None, None] - (yc[None, :, None] + eta)
            N = kernel_total(x0, y0, ka, mach, fit)
            if steady == "horseshoe":
                R = np.sqrt(x0 * x0 + (1.0 - mach * mach) * y0 * y0)
                N = N - np.where(y0 == 0.0, np.where(x0 > 0.0, -2.0, 0.0), -1.0 - x0 / np.where(R > 0.0, R, 1.0))
            W[r:r + rows] += sign * _KERNEL_SIGN / (8.0 * np.pi) * (w * N).sum(axis=-1)
    if steady == "horseshoe":
        W += _dlm_matrix(grid, 0.0, symmetry, mach, tip_inset)[0]
    return (W.conj() if k < 0 else W), corners


_LINE_FITS = {"quartic": 4, "parabolic": 2}
_STEADY = ("horseshoe", "kernel")


def doublet_lattice_pressure(grid, w, k: float, symmetry: int = 1, mach: float = 0.0, tip_inset: bool = False, *,
                             line_fit: str = "quartic", steady: str = "horseshoe",
                             exponential_fit: str = "desmarais"):
    """Pressure coefficients Delta p / q of the classical doublet-lattice method for a normal wash w/U.

    Each panel is a box with its doublet line on its quarter line and its collocation point at the
    3/4 point of its centre line; ``tip_inset=False`` (default) takes the boxes to the tip, as Albano &
    Rodden do, ``True`` ends the tip strip's lines a quarter of its width inboard (``aero.conforming``).

    The defaults are the project's scheme (the steady horseshoes in Prandtl-Glauert coordinates, the
    quartic for the oscillatory increment, Desmarais' sum, the two-point rule beyond 4 half-spans).
    ``line_fit="parabolic", steady="kernel", exponential_fit="laschka"`` is the original method of
    Albano & Rodden as Blair's compendium programs it (M. Blair, WL-TR-92-3028, 1992): the whole kernel
    e^{-ikx0} K1, steady part included, fitted by a parabola along each line, I1 from Laschka's sum
    (docs/validation.md §13: it reproduces Blair's tabulated example). Any other combination samples
    the chosen polynomial at all distances.

    Parameters
    ----------
    grid : aero.conforming.ConformingGrid
    w : array_like, shape (N,) or (N, m), complex
        Normal wash w/U at the collocation points.
    k : float
        Reduced frequency [U/L].
    symmetry : {+1, -1, 0}
    mach : float
    tip_inset : bool
    line_fit : {"quartic", "parabolic"}
        The polynomial through the kernel's samples along each line (5 or 3 points).
    steady : {"horseshoe", "kernel"}
        The steady part as exact horseshoes, or inside the fitted kernel.
    exponential_fit : {"desmarais", "laschka"}
        The sum for I1 (``EXPONENTIAL_FIT``, ``LASCHKA_FIT``).

    Returns
    -------
    ndarray, shape of w, complex: Delta p/q of each box (F_l over the box's chord at the line's centre),
    positive with the normal wash's sign convention of ``aero.conforming`` (Blair's Delta C_p is its
    negative: Blair's normal wash has the project's sign, his Delta C_p the opposite one).
    """
    from .kernel import _check_symmetry

    _check_symmetry(symmetry)
    mach = _check_mach(mach)
    for name, value, allowed in (("line_fit", line_fit, tuple(_LINE_FITS)), ("steady", steady, _STEADY),
                                 ("exponential_fit", exponential_fit, tuple(_FITS))):
        if value not in allowed:
            raise ValueError(f"`{name}` must be one of {', '.join(allowed)}, got {value!r}")
    if (line_fit, steady, exponential_fit) == ("quartic", "horseshoe", "desmarais"):
        W, _ = _dlm_matrix(grid, float(k), symmetry, mach, tip_inset)
    else:
        W, _ = _dlm_matrix_sampled(grid, float(k), symmetry, mach, tip_inset, _LINE_FITS[line_fit], steady,
                                   _FITS[exponential_fit])
    F = np.linalg.solve(W, np.asarray(w, complex))
    _, yc, _, _, _ = _line_geometry(grid, tip_inset)
    t = (yc - grid.y0) / grid.width
    c = grid.xt - grid.xl
    chord = c[:, 0] + t * (c[:, 1] - c[:, 0])
    return F / (chord if F.ndim == 1 else chord[:, None])


def doublet_lattice_transfer(grid, modes, p, symmetry: int = 1, mach: float = 0.0):
    """A(ik) of the classical doublet-lattice method on the lattice lines of ``aero.conforming`` (an
    independent check of ``subsonic_operator``): the line doublets F_l are the unknowns,
    -(1/2) [D(M) + dD(M, k)] F = w, A = (1/S) sum_l F_l int_line h_m dy. At k = 0 it is the conforming
    lattice in Prandtl-Glauert coordinates exactly; at k > 0 it converges to the same A(ik) at about
    first order in the panel size (docs/oscillating.md)."""
    from .conforming import _line_weights, _mode_values
    from .kernel import _check_symmetry
    from .oscillating import OscillatingResult, _check_modes

    _check_symmetry(symmetry)
    modes = _check_modes(modes)
    mach = _check_mach(mach)
    p = _check_ik(p)
    n = grid.n_elements
    X, Y = grid.X, grid.Y
    idx = np.arange(n)
    eta = Y / grid.planform.semispan
    rhs = np.hstack([np.column_stack([_mode_values(m, grid, idx, X, eta, True) for m in modes]),
                     np.column_stack([_mode_values(m, grid, idx, X, eta) for m in modes])]).astype(complex)
    nm = len(modes)
    A_r = np.empty((p.size, 2, nm, nm), complex)
    res = np.empty(p.size)
    line = None
    for i, pk in enumerate(p):
        W, corners = _dlm_matrix(grid, float(pk.imag), symmetry, mach, True)
        if line is None:
            line = _line_weights(grid, modes, np.column_stack([corners[0, 0], corners[3, 0]]))
        F = np.linalg.solve(W, rhs)
        res[i] = _residual(W, F, rhs)
        Ar = line.T @ F / grid.S_ref
        A_r[i, 0], A_r[i, 1] = Ar[:, :nm], Ar[:, nm:]
    return OscillatingResult(grid=grid, modes=tuple(m.name for m in modes), symmetry=symmetry, p=p,
                             A=A_r[:, 0] + p[:, None, None] * A_r[:, 1], A_r=A_r, residuals=res, wake_terms=0,
                             wake_estimate=np.zeros(p.size), method="dense",
                             formulation=f"doublet lattice, M = {mach:g}", wake_nodes=0)


#: Samples per block of rows (their geometry; memory about 5 float64 per sample).
_SAMPLES_PER_BLOCK = 400_000
#: Samples per chunk of the kernel evaluation: its ~20 float64 arrays per Mach number stay in cache.
_CHUNK = 4096
#: |sigma| bound of the line-integration rules: the quartic with the closed-form finite-part weights up
#: to _NEAR half-spans from the line's centre; beyond, N linear through its values at the 2 Gauss-
#: Legendre points, integrated against 1/y0^2 exactly (A(ik) within 1e-4 of the quartic everywhere:
#: 8.5e-5 on the cropped delta's 10 x 8 grid, 4.4e-5 on 20 x 16, at M = 0.8; tests/test_subsonic.py;
#: a constant N at the centre instead errs by 7e-4).
_NEAR = 4.0
#: Largest (n_k, N, N) complex block of increments held at once [bytes].
_INCREMENT_BYTES = 512 * 2**20


def _k_chunk(n: int) -> int:
    return max(1, int(_INCREMENT_BYTES // (16 * n * n)))


def _samples(px, py, lines, weight=1.0):
    """The line integrals int_line N/y0^2 d(eta) for points (px, py) (n,) against all lines, by rule:
    a list of (pair (m,), x0 (m, n_s), y0 (m, n_s), w (m, n_s)) with the pair index i N + l, the
    samples' x - xi, y - eta and the weights (the rule's, 1/y0^2 of the Gauss rules included, times
    ``weight``)."""
    xc, yc, e, slope = lines
    N = xc.size
    sigma = (py[:, None] - yc[None, :]) / e[None, :]
    a = np.abs(sigma)
    out = []
    for sel, rule in ((a <= _NEAR, None), (a > _NEAR, 2)):
        ri, li = np.nonzero(sel)
        if ri.size == 0:
            continue
        s = _QUARTIC if rule is None else np.polynomial.legendre.leggauss(rule)[0]
        eta = e[li, None] * s[None, :]
        x0 = px[ri, None] - (xc[li, None] + slope[li, None] * eta)
        y0 = py[ri, None] - (yc[li, None] + eta)
        w = _rule_weights(sigma[ri, li], rule) / e[li, None]
        out.append((ri * N + li, x0, y0, weight * w))
    return out


def _rule_weights(sigma, rule):
    """Weights (m, n_s) of FP int_{-1}^{1} N(s)/(s - sigma)^2 ds from N at the rule's nodes: the quartic
    (``line_integral_weights``), or N linear through the two Gauss points, integrated exactly."""
    if rule is None:
        return line_integral_weights(sigma)
    m0 = 2.0 / (sigma * sigma - 1.0)                           # int 1/(s - sigma)^2 ds
    m1 = sigma * m0 + np.log(np.abs((1.0 - sigma) / (-1.0 - sigma)))   # int s/(s - sigma)^2 ds
    g = 1.0 / np.sqrt(3.0)                                     # N = N_- (g - s)/(2g) + N_+ (s + g)/(2g)
    return np.column_stack([(g * m0 - m1) / (2 * g), (g * m0 + m1) / (2 * g)])


def _increments_at(X, Y, lines, ks, mach, minus, symmetry):
    """``_increments`` at the points (X, Y): rows in blocks, each rule's samples in chunks of
    ``_CHUNK`` that stay in cache while every k is evaluated on them."""
    n = X.size
    N = lines[0].size
    out = np.zeros((ks.size, n * N), complex)
    live = [j for j, k in enumerate(ks) if k != 0.0]
    rows = max(1, _SAMPLES_PER_BLOCK // (2 * 5 * N))
    for start in range(0, n, rows):
        sl = slice(start, min(n, start + rows))
        rules = _samples(X[sl], Y[sl], lines)
        if symmetry:
            rules += _samples(X[sl], -Y[sl], lines, float(symmetry))
        for pair, x0, y0, w in rules:
            pair = pair + start * N
            step = max(1, _CHUNK // x0.shape[1])
            for c in range(0, pair.size, step):
                cs = slice(c, c + step)
                kp = kernel_parts(x0[cs], y0[cs], mach)
                kq = kernel_parts(x0[cs], y0[cs], minus) if minus is not None else None
                wc = w[cs]
                for j in live:
                    Nr, Ni = kp.numerator_parts(ks[j])
                    if kq is not None:
                        Qr, Qi = kq.numerator_parts(ks[j])
                        Nr -= Qr
                        Ni -= Qi
                    out[j, pair[cs]] += (Nr * wc).sum(axis=1) + 1j * (Ni * wc).sum(axis=1)
    out *= -_KERNEL_SIGN / (4.0 * np.pi)
    return out.reshape(ks.size, n, N)


#: Sign s of the kernel integral against the horseshoe (module docstring): the steady horseshoe of
#: ``aero.conforming`` is D = -(s/4 pi) int K10/y0^2 d(eta) with this s (tests/test_subsonic.py).
_KERNEL_SIGN = 1.0


def _line_geometry(grid, tip_inset: bool = True):
    """Quarter lines of the panels (the lattice lines that lead each ring): centre (xc, yc), half-span
    e and slope dx/dy, shape (N,). ``tip_inset=False``: lines over the whole strip (the boxes of the
    classical doublet-lattice method) instead of the lattice's tip rule."""
    from .conforming import _rings

    corners, _, _, _ = _rings(grid)
    if not tip_inset:
        corners = corners.copy()
        xq = grid.xl + 0.25 * (grid.xt - grid.xl)
        corners[0, 0], corners[3, 0] = xq[:, 0], xq[:, 1]
        corners[3, 1] = grid.y1
    y0, y1 = corners[0, 1], corners[3, 1]
    xa, xb = corners[0, 0], corners[3, 0]
    e = 0.5 * (y1 - y0)
    return 0.5 * (xa + xb), 0.5 * (y0 + y1), e, (xb - xa) / (y1 - y0), corners


def _horseshoes(px, py, lines):
    """Normal wash (n, N) at points (px, py) (n,) of the horseshoes of unit Delta phi behind each line:
    ``aero.conforming._line_potentials`` (which leaves out the x-independent part of the streamwise
    legs, since it cancels in a ring) plus that part, (1/4 pi) [1/(p_y - y1) - 1/(p_y - y0)]."""
    from .conforming import _line_potentials

    _, y0, _, y1 = lines
    py = py[:, None]
    D = _line_potentials(px[:, None], py, lines)
    D += (1.0 / (py - y1) - 1.0 / (py - y0)) / (4.0 * np.pi)
    return D


def _times_T(M, T, p):
    """M (T0 + p T1) for the bidiagonal T of ``_ring_pressure_lines`` (column j: its own line and the next)."""
    d0, d1, s0, s1 = T
    out = M * (d0 + p * d1)[None, :]
    out[:, :-1] += M[:, 1:] * (s0 + p * s1)[None, :]
    return out


def _ring_pressure_lines(grid):
    """(d0, d1, s0, s1): the bidiagonal T0 + p T1 (diagonal d, subdiagonal s) of the line doublets
    F = (T0 + p T1) dphi that carry the rings' pressure
    Delta p = -2 (d/dx + p) dphi: the jumps -2 (dphi_l - dphi_{l-1}) on the quarter lines, and each
    ring's p part -2 p dphi_i l_i (l_i its length at the collocation y, to the trailing edge for the
    last ring of a strip) lumped half on its own line and half on the next (all on the last line)."""
    from .conforming import _rings

    _, q, nxt, _ = _rings(grid)
    n = grid.n_elements
    te = grid.trailing_edge
    is_te = np.zeros(n, bool)
    is_te[te] = True
    t = (grid.Y - grid.y0) / grid.ring_width
    qc = q[:, 0] + t * (q[:, 1] - q[:, 0])
    nc = nxt[:, 0] + t * (nxt[:, 1] - nxt[:, 0])
    length = np.where(is_te, 2.0 - qc, nc - qc)
    d0 = np.full(n, -2.0)
    d1 = np.where(is_te, -2.0, -1.0) * length
    s0 = np.where(is_te, 0.0, 2.0)[:-1]                        # T[j + 1, j]: zero across strips
    s1 = np.where(is_te, 0.0, -length)[:-1]
    return d0, d1, s0, s1


def subsonic_operator(grid, modes, symmetry: int = 1, mach: float = 0.0) -> SubsonicOperator:
    """Set up the subsonic solver on a conforming grid (module docstring).

    Parameters
    ----------
    grid : aero.conforming.ConformingGrid
    modes : sequence of modes (``aero.modes``)
    symmetry : {+1, -1}
    mach : float
        Free-stream Mach number, 0 <= M <= ``MACH_MAX``.
    """
    from .conforming import _lattice_lines, conforming_operator

    mach = _check_mach(mach)
    if getattr(grid, "kind", None) != "conforming":
        raise ValueError("the subsonic solver runs on a conforming grid (aero.conforming.make_conforming_grid)")
    ring = conforming_operator(grid, modes, symmetry)
    beta = np.sqrt(1.0 - mach * mach)
    xc, yc, e, slope, corners = _line_geometry(grid)
    x0l, y0l, x1l, y1l, _, _ = _lattice_lines(grid, corners)
    n = grid.n_elements
    X, Y = grid.X, grid.Y
    steady = np.zeros((n, n))
    for b, sign in ((beta, 1.0), (1.0, -1.0)):
        lines = (x0l[:n] / b, y0l[:n], x1l[:n] / b, y1l[:n])
        D = _horseshoes(X / b, Y, lines)
        if symmetry:
            D += symmetry * _horseshoes(X / b, -Y, lines)
        steady += sign * D
    return SubsonicOperator(grid=grid, modes=ring.modes, symmetry=symmetry, mach=mach, ring=ring,
                            dD_steady=steady, T=_ring_pressure_lines(grid), lines=(xc, yc, e, slope))

