"""Frequency-domain doublet-element solver on Stark's grid: A(p) for motions e^{pt}.

Units are Stark's: lengths [L], time [L/U], the Laplace variable p [U/L], pressure [q],
potential [U L]. This is the "independent check" of Stark's Fig. 4 on the *same* spatial elements
as the time-marching solver (``aero.indicial``): the wing matrix W (Eq. 16), the boundary condition
at the element centres, w_n(p) = dh_n/dx + p h_n (Eqs. 3, 15), and the Eq. 26 weighting of the
steady pressure are shared. The formulations (``FORMULATIONS``) differ in how time enters; all add
wake columns U(p) on the trailing-edge elements, W(p) = W + U(p) E^T, and all give A(0) = K1(inf).

``"continuous"`` (default): continuous time on the doublet elements, like Stark's own harmonic
oscillating-surface program (no time step anywhere):

* wake: the sheet behind the trailing edge carries dphi_TE,nu e^{-p (x - 2)} (Kutta/Kelvin,
  convection at the free-stream speed 1). It is represented on the same doublet elements as the
  wing, whose values are the continuous potential jump at each element's 3/4 point (Stark's grid
  is the 1/4-3/4 vortex-lattice arrangement: the jumps at x_i are the lumped vortices, the
  trailing edge x = 2 lies dx/2 ahead of the grid line x_w = x_{i_s+1}, so the trailing-edge value
  is the value at x = 2). Wake element m (from x_w + 2dx (m - 1)) therefore carries dphi_TE z^m,
  z = e^{-2 p dx}: U_e(p) = sum_{m >= 1} H[e + m] z^m;
* pressure Delta p = -2 (d/dx + p) Delta phi: the d/dx part as the jumps at the element edges x_i
  weighted by h_m(x_i, Y_j) (exactly the steady part of Eqs. 24, 26), the p Delta phi part over
  the elements, weighted by the average of h_m over [x_i, x_{i+1}] (two-point Gauss rule, exact
  for degree <= 3 in x), the trailing-edge element only up to its collocation point X_TE = x_w - dx,
  the effective shedding point of the element-wise wake (``element_average_weights``):
  A_mn(p) = -(1/dx) (g - g_up)^T dphi_n - 2 p g_c^T dphi_n.

  In two dimensions this converges at second order in dx to Theodorsen's exact A(p) (plunge, pitch,
  flap, hinge moment; ``benchmarks/oscillating.py --section``, tests/test_oscillating.py).

``"sheet"``: the exact sheet dphi_TE e^{-p xi}, xi = x - x_w, from the grid line x_w, integrated
against the strip density k(a) = -dS/da of the semi-infinite strip kernel S (``_strip_density``):
U_e(p) = int_0^inf e^{-p xi} k(a_e + xi) dxi, a_e = (2e + 1) dx; the p Delta phi part over whole
elements. In elements of length h = 2dx, U_e = sum_{m >= 1} z^{m-1} J_{e+m}(p) with

    J_d(p) = int_0^h e^{-p u} k(a_d + u) du = H[d] + h sum_q c_q(p h) k(a_d + h u_q),

c_q(s) = int_0^1 (e^{-s u} - 1) L_q(u) du the Filon weights of the Lagrange basis at ``wake_nodes``
Gauss-Legendre points u_q (exact in the exponential, spectrally accurate in the smooth kernel;
``_filon_weights``), exactly H[d] at p = 0; beyond A = a_d0 the tail
S(A) - p sum_n sig_n A^{1-2n} F_{2n}(p A) (far-field expansion S(a) = sum_n sig_n a^{-2n}).
A smooth sheet next to the lumped vortices of the wing is not consistent: this formulation
converges like dx^(1/2) in 2-D (against Theodorsen) and like dx^0.6 on the cropped delta
(docs/oscillating.md). It is kept as the documented alternative, not as a reference.

``"discrete"``: the exact z-transform of the time-marching scheme (steady-state response to the
sampled input e^{p t_k}, t_k = k 2dx): the same wake series, and Eq. 24 on the upstream edge,
A_mn(p) = -(1/dx) [g^T - z g_up^T] dphi_n(p). It equals the time-marching solution to round-off
and contains its time step; since the wake is the same, it differs from "continuous" only in the
pressure functional (the p dphi part lagged by about one step and attributed to the downstream
edge, none on the trailing-edge element).

Wake series (``wake_series``). All obey U_e = (first element) + z U_{e+1}, so only the deepest
row e_max = n_cols - 1 is summed: m = 1..M explicitly, then the tail from d0 = e_max + M + 1.
For the element-wise wake by summation by parts (H[d] = S[d] - S[d+1]):

    sum_{k >= 0} H[d0 + k] z^k = S[d0] - (1 - z) sum_{k >= 1} S[d0 + k] z^{k-1},

the remaining sum with the far-field expansion S[d] = sum_n sig_n a_d^{-2n} (convergent for
a_d > y_max, the outermost image corner; d0 is placed where y_max/a_d0 <= 0.1) as Lerch functions
Phi(z, 2n, d0 + 1/2), evaluated by Euler-Maclaurin with F_k(z) = e^z E_k(z). The simple tail
z^{M+1} S[d0] alone needed M = 16384 for 1e-7 in A on the cropped delta; with the expansion
M ~ 300 gives round-off (docs/oscillating.md). For "sheet" the tail above is exact in the
exponential. In all, p = 0 telescopes to the steady strips of ``kernel.steady_wake_matrix``.

Solvers (``METHODS``): "woodbury" factors the real W once and solves the j_s x j_s capacitance
system (I + E^T W^-1 U(p)) per p on the few functionals needed (trailing-edge values and the
pressure weightings), as ``indicial`` does; "dense" builds and solves W(p) per p (cross-check).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import lu_factor, lu_solve

from . import kernel
from .modes import element_average_weights, mode_arrays  # noqa: F401  (public here too)

#: Default truncation target of the far-field expansion of the wake tail (see ``wake_series``).
WAKE_TOL = 1e-13
#: Largest ratio y_max/a_d0 of the spanwise extent to the start of the tail.
RHO_MAX = 0.1
#: Fewest explicit wake terms.
MIN_WAKE_TERMS = 16
#: p values processed together (memory: chunk x n_cols x j_s^2 complex).
CHUNK = 64
#: Gauss-Legendre nodes per wake element of length 2dx in the Filon rule of the "sheet" wake.
WAKE_NODES = 12
#: Gauss points (on [-1, 1]) of the average of h_m in the p dphi pressure term.
_GAUSS2 = np.array([-1.0, 1.0]) / np.sqrt(3.0)


@dataclass(frozen=True, eq=False)
class OscillatingResult:
    """Transfer matrix A(p) of the doublet-element discretization (Stark Eqs. 30-31).

    Attributes
    ----------
    grid : aero.grid.Grid
    modes : tuple of str
        Mode names (rows m = weighting mode, columns n = motion mode).
    symmetry : int
        +1 symmetric, -1 antisymmetric motion (Eq. 21).
    p : ndarray, shape (n_p,), complex
        Laplace variable [U/L], Re p >= 0.
    A : ndarray, shape (n_p, nm, nm), complex
        A_mn(p) = A1_mn(p) + p A2_mn(p), the generalized force coefficient [q S] per unit q_n.
    A_r : ndarray, shape (n_p, 2, nm, nm), complex
        The parts for the normal velocities dh_n/dx (r = 1) and h_n (r = 2) of Eq. 15 (each with the
        full, p-dependent pressure operator).
    residuals : ndarray, shape (n_p,)
        Relative residual ||W(p) dphi - w|| / (||W(p)||_1 ||dphi||) of each solve.
    wake_terms : int
        Explicit wake elements M of the deepest row (``wake_series``).
    wake_estimate : ndarray, shape (n_p,)
        Size of the first omitted far-field term of the wake tail, relative to max |W_ii|.
    method : str
        Solver name (a key of ``METHODS``).
    formulation : str
        Time formulation (a key of ``FORMULATIONS``): "continuous", "sheet" or "discrete".
    wake_nodes : int
        Filon nodes per wake element ("sheet"; 0 otherwise).
    """

    grid: object
    modes: tuple
    symmetry: int
    p: np.ndarray
    A: np.ndarray
    A_r: np.ndarray
    residuals: np.ndarray
    wake_terms: int
    wake_estimate: np.ndarray
    method: str
    formulation: str = "continuous"
    wake_nodes: int = WAKE_NODES

    def index(self, name) -> int:
        """Position of a mode given by name or index."""
        if isinstance(name, (int, np.integer)) and not isinstance(name, bool):
            if not 0 <= name < len(self.modes):
                raise ValueError(f"mode index must be in [0, {len(self.modes)}), got {name}")
            return int(name)
        try:
            return self.modes.index(name)
        except ValueError:
            raise ValueError(f"mode {name!r} is not in this result; modes: {', '.join(self.modes)}") from None

    def plot(self, ax=None, m=0, n=0):
        """Re and Im of A_mn(i omega) against omega (Stark Fig. 4); returns (fig, ax)."""
        from .plots import plot_oscillating

        return plot_oscillating(self, ax=ax, m=m, n=n)

    def to_dict(self) -> dict:
        """JSON-ready dictionary: complex numbers as [re, im], matrices rows m, columns n."""
        cx = lambda a: np.stack([a.real, a.imag], axis=-1).tolist()  # noqa: E731
        return {
            "modes": list(self.modes),
            "symmetry": self.symmetry,
            "p": cx(self.p),
            "A": cx(self.A),
            "residuals": self.residuals.tolist(),
            "wake_terms": int(self.wake_terms),
            "wake_estimate": self.wake_estimate.tolist(),
            "method": self.method,
            "formulation": self.formulation,
            "wake_nodes": int(self.wake_nodes),
            "grid": {"i_s": self.grid.i_s, "j_s": self.grid.j_s, "elements": self.grid.n_elements,
                     "dx": self.grid.dx, "dy": self.grid.dy},
        }


# ----------------------------------------------------------------------------------------------
# inputs


def _check_p(p) -> np.ndarray:
    """p as a 1-D complex array; ValueError unless finite with Re p >= 0."""
    arr = np.atleast_1d(np.asarray(p, dtype=complex))
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"`p` must be a scalar or a non-empty 1-D array, got shape {np.shape(p)}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("`p` must be finite")
    bad = arr.real < 0
    if np.any(bad):
        raise ValueError(f"`p` must satisfy Re p >= 0 (the wake of strength exp(-p xi) diverges for "
                         f"Re p < 0: continue A(p) analytically instead), got p = {arr[bad][0]}")
    return arr


def _check_modes(modes) -> tuple:
    modes = tuple(modes)
    if len(modes) == 0:
        raise ValueError("`modes` must hold at least one mode")
    names = [m.name for m in modes]
    if len(set(names)) != len(names):
        raise ValueError(f"`modes` names must be unique, got {names}")
    return modes


def _check_formulation(formulation):
    """A Formulation from its name (or a Formulation instance, for numerical experiments)."""
    if isinstance(formulation, Formulation):
        return formulation
    if not isinstance(formulation, str) or formulation not in FORMULATIONS:
        raise ValueError(f"`formulation` must be one of {', '.join(FORMULATIONS)}, got {formulation!r}")
    return FORMULATIONS[formulation]


def _check_nodes(nodes):
    if isinstance(nodes, bool) or not isinstance(nodes, (int, np.integer)) or not 2 <= nodes <= 24:
        raise ValueError(f"`wake_nodes` must be an integer in [2, 24], got {nodes!r}")
    return int(nodes)


# ----------------------------------------------------------------------------------------------
# wake series


@dataclass(frozen=True, eq=False)
class _WakeTables:
    """Offset kernels of one grid and symmetry for the wake series.

    H[d] for d = 0..d0 - 1, the semi-infinite strip S[d0], and the far-field (multipole)
    coefficients sig[n] of S[d] = sum_{n >= 1} sig[n] a_d^{-2n}, a_d = (2d - 1) dx. For the
    "sheet" wake also the Filon nodes u_q on [0, 1] and the strip densities
    Kn[d, q] = h k(a_d + h u_q), h = 2dx.
    """

    H: np.ndarray           # (d0, j_s, j_s)
    S0: np.ndarray          # (j_s, j_s), S[d0]
    sig: np.ndarray         # (n_q + 1, j_s, j_s): n = 1..n_q used, n_q + 1 for the error estimate
    d0: int
    e_max: int
    dx: float
    scale: float            # max |W_ii|
    nodes: np.ndarray | None = None   # (n_g,) Filon nodes on [0, 1]
    Kn: np.ndarray | None = None      # (d0, n_g, j_s, j_s)


def _multipoles(grid, symmetry, n_terms):
    """sig[n - 1, j, nu], n = 1..n_terms: S[d, j, nu] = sum_n sig_n a_d^{-2n} for a_d > max |y|.

    From 1/y - R/(a y) = -sum_{n >= 1} binom(1/2, n) y^{2n-1} a^{-2n} (R = sqrt(a^2 + y^2)) in the
    semi-infinite strip kernel, direct strip plus s times the image strip (Eq. 21).
    """
    from scipy.special import binom

    j = np.arange(grid.j_s)[:, None]
    nu = np.arange(grid.j_s)[None, :]
    n = np.arange(1, n_terms + 1)[:, None, None]
    out = 0.0
    for sign, dj in ((1.0, nu - j), (float(symmetry), nu + j + 1)):
        b2, b1 = (2 * dj + 1) * grid.dy, (2 * dj - 1) * grid.dy
        out = out + sign * (b2 ** (2 * n - 1) - b1 ** (2 * n - 1))
    return binom(0.5, n) * out / (4.0 * np.pi)


def _strip_density(grid, a, symmetry):
    """k(a) = -dS/da: normal velocity per unit length of a unit doublet strip at distance a.

    For a point of strip j and the wake strip nu (direct plus s times the image, Eq. 21), from
    d/da [R/(a b)] = -b/(a^2 R): k = (1/4 pi a^2) [[b/R]]_{b1}^{b2}, b_{2,1} = (2 dj +- 1) dy.
    Its integral over [a_d, a_d + 2dx] is H[d] of ``kernel.wake_kernels``.

    Parameters
    ----------
    a : array_like, shape (...)
        Streamwise distances downstream of the collocation point [L], a > 0.

    Returns
    -------
    ndarray, shape (..., j_s, j_s) [U per (U L) per L^2]
    """
    a = np.asarray(a, float)[..., None, None]
    j = np.arange(grid.j_s)[:, None]
    nu = np.arange(grid.j_s)[None, :]
    out = 0.0
    for sign, dj in ((1.0, nu - j), (float(symmetry), nu + j + 1)):
        b2, b1 = (2 * dj + 1) * grid.dy, (2 * dj - 1) * grid.dy
        out = out + sign * (b2 / np.sqrt(a * a + b2 * b2) - b1 / np.sqrt(a * a + b1 * b1))
    return out / (4.0 * np.pi * a * a)


def _filon_nodes(n_nodes):
    """Gauss-Legendre nodes on [0, 1]."""
    x, _ = np.polynomial.legendre.leggauss(n_nodes)
    return 0.5 * (x + 1.0)


def _filon_weights(s, nodes):
    """c[k, q] = int_0^1 (e^{-s_k u} - 1) L_q(u) du for the Lagrange basis L_q of ``nodes``.

    The integral is evaluated by a Gauss-Legendre rule of 2 n_g + 16 + ceil(max |s|) points, exact
    to round-off for the (entire) integrand; expm1 keeps the relative accuracy as s -> 0.

    Parameters
    ----------
    s : ndarray, shape (n,), complex
        p h [-].
    nodes : ndarray, shape (n_g,)

    Returns
    -------
    ndarray, shape (n, n_g), complex
    """
    n_f = 2 * nodes.size + 16 + int(np.ceil(np.max(np.abs(s), initial=0.0)))
    v, w = np.polynomial.legendre.leggauss(n_f)
    v, w = 0.5 * (v + 1.0), 0.5 * w
    L = np.ones((n_f, nodes.size))
    for q in range(nodes.size):
        for r in range(nodes.size):
            if r != q:
                L[:, q] *= (v - nodes[r]) / (nodes[q] - nodes[r])
    return (np.expm1(-s[:, None] * v[None, :]) * w[None, :]) @ L


def _wake_tables(grid, symmetry, tol, W=None, nodes=None) -> _WakeTables:
    """Tables for the wake series: the tail starts where the multipole ratio rho = y_max/a <= 0.1.

    ``nodes`` (Filon nodes per element) adds the strip densities of the "sheet" wake.
    """
    kernel._check_symmetry(symmetry)
    if not (np.isfinite(tol) and 0 < tol < 1):
        raise ValueError(f"`wake_tol` must be in (0, 1), got {tol}")
    e_max = grid.n_cols - 1
    y_max = (4 * grid.j_s - 1) * grid.dy                 # outermost image corner
    d0 = max(int(np.ceil((y_max / RHO_MAX / grid.dx + 1) / 2)), e_max + 1 + MIN_WAKE_TERMS)
    n_q = int(np.clip(np.ceil(np.log(tol) / (2 * np.log(RHO_MAX))), 1, 12))
    H = kernel.wake_kernels(grid, d0, symmetry)
    jj = np.arange(grid.j_s)[:, None]
    nu = np.arange(grid.j_s)[None, :]
    S0 = (kernel.semi_infinite_kernel(d0, nu - jj, grid.dx, grid.dy)
          + symmetry * kernel.semi_infinite_kernel(d0, nu + jj + 1, grid.dx, grid.dy))
    W = kernel.wing_matrix(grid, symmetry) if W is None else W
    scale = float(np.max(np.abs(np.diag(W))))
    Kn = None
    if nodes is not None:
        h = 2.0 * grid.dx
        a = (2.0 * np.arange(d0)[:, None] - 1.0) * grid.dx + h * nodes[None, :]   # (d0, n_g); d = 0 unused
        a[0] = 1.0
        Kn = h * _strip_density(grid, a, symmetry)
        Kn[0] = 0.0
    return _WakeTables(H=H, S0=S0, sig=_multipoles(grid, symmetry, n_q + 1), d0=d0, e_max=e_max,
                       dx=grid.dx, scale=scale, nodes=nodes, Kn=Kn)


def wake_series(grid, p, symmetry: int = 1, tol: float = WAKE_TOL, formulation: str = "continuous",
                wake_nodes: int = WAKE_NODES, _tables=None):
    """Wake columns U_e(p) of either formulation, for every column depth e.

    Parameters
    ----------
    grid : aero.grid.Grid
    p : array_like, shape (n_p,)
        Laplace variable [U/L], Re p >= 0.
    symmetry : {+1, -1}
    tol : float
        Truncation target of the far-field expansion of the tail (relative to the tail).
    formulation : {"continuous", "sheet", "discrete"}
        "continuous" and "discrete" (the same element-wise wake): U_e = sum_{m >= 1} H[e + m] z^m,
        z = exp(-2 p dx) (Eqs. 22-23); "sheet": U_e = int_0^inf e^{-p xi} k(a_e + xi) dxi (the
        exact sheet dphi_TE e^{-p xi} behind x_w).
    wake_nodes : int
        Filon nodes per wake element ("sheet" only).

    Returns
    -------
    U : ndarray, shape (n_p, n_cols, j_s, j_s), complex
        U[k, e, j, nu]: normal velocity at a point of strip j, e columns ahead of the trailing-edge
        column, per unit trailing-edge value of strip nu.
    M : int
        Explicit wake elements of the deepest row (m = 1..M).
    estimate : ndarray, shape (n_p,)
        Size of the first omitted far-field term of the tail, relative to max |W_ii|.

    Notes
    -----
    Element-wise wake: with d0 = e_max + M + 1 and summation by parts (H[d] = S[d] - S[d + 1]),

        sum_{k >= 0} H[d0 + k] z^k = S[d0] - (1 - z) sum_{k >= 1} S[d0 + k] z^{k-1},

    exact at z = 1 (p = 0: the steady strips to round-off); the remaining sum uses the far-field
    expansion S[d] = sum_n sig_n a_d^{-2n} (convergent for a_d > y_max, used with
    y_max/a_d0 <= 0.1), which turns it into Lerch functions (``_lerch``).
    "sheet": U_e = sum_{m=1}^{M} z^{m-1} J_{e+m}(p) + z^M [S(A) - p sum_n sig_n A^{1-2n}
    F_{2n}(p A)], A = a_d0, with the Filon element integrals J_d (module docstring).
    """
    p = _check_p(p)
    form = _check_formulation(formulation)
    nodes = _filon_nodes(_check_nodes(wake_nodes)) if form.filon else None
    tables = _tables or _wake_tables(grid, symmetry, tol, nodes=nodes)
    U = np.empty((p.size, grid.n_cols, grid.j_s, grid.j_s), dtype=complex)
    estimate = np.empty(p.size)
    for start in range(0, p.size, CHUNK):
        sl = slice(start, start + CHUNK)
        U[sl], estimate[sl] = form.wake(p[sl], tables)
    return U, tables.d0 - tables.e_max - 1, estimate


def _tail(p, tables):
    """sum_{k >= 0} H[d0 + k] z^k for each p, shape (n, j_s, j_s), and the truncation estimate."""
    dx, d0 = tables.dx, tables.d0
    sigma = 2.0 * p * dx
    sigma = sigma - 2j * np.pi * np.round(sigma.imag / (2 * np.pi))   # z depends on sigma mod 2 pi i
    one_z = -np.expm1(-sigma)                                          # 1 - z
    n = np.arange(1, tables.sig.shape[0] + 1)
    usable = np.abs(sigma) < 0.95 * 2 * np.pi    # else |z|^(M+1) < e^-(4.7 M): the tail is nil
    sigma = np.where(usable, sigma, 0.0)
    one_z = np.where(usable, one_z, 0.0)
    lerch = _lerch(sigma[:, None], 2 * n[None, :], d0 + 0.5)          # (n_p, n_q + 1)
    coef = lerch * (2.0 * dx) ** (-2.0 * n)[None, :]
    series = np.einsum("pq,qjv->pjv", coef[:, :-1], tables.sig[:-1])
    tail = tables.S0[None] - one_z[:, None, None] * series
    last = np.abs(one_z * coef[:, -1]) * np.max(np.abs(tables.sig[-1]).sum(axis=-1))
    return tail, last / tables.scale


def _wake_chunk(p, tables):
    """Element-wise U for a few p: the deepest row summed explicitly plus the tail, the others by recursion."""
    e_max, H, d0 = tables.e_max, tables.H, tables.d0
    j_s = H.shape[1]
    z = np.exp(-2.0 * p * tables.dx)
    M = d0 - e_max - 1
    Z = z[:, None] ** np.arange(1, M + 1)[None, :]                    # (n, M)
    deep = (Z @ H[e_max + 1:d0].reshape(M, j_s * j_s)).reshape(-1, j_s, j_s)
    tail, estimate = _tail(p, tables)
    zM = z ** (M + 1)
    deep = deep + zM[:, None, None] * tail
    U = np.empty((z.size, e_max + 1, j_s, j_s), dtype=complex)
    U[:, e_max] = deep
    for e in range(e_max - 1, -1, -1):
        U[:, e] = z[:, None, None] * (H[e + 1] + U[:, e + 1])
    return U, np.abs(zM) * estimate


def _tail_sheet(p, tables):
    """int_A^inf e^{-p (a - A)} k(a) da, A = a_d0, shape (n, j_s, j_s), and the truncation estimate.

    = S(A) - p int_A^inf e^{-p (a - A)} S(a) da with S(a) = sum_n sig_n a^{-2n} (a > y_max) and
    int_A^inf e^{-p (a - A)} a^{-2n} da = A^{1 - 2n} F_{2n}(p A). Exactly S(A) at p = 0.
    """
    A = (2.0 * tables.d0 - 1.0) * tables.dx
    n = np.arange(1, tables.sig.shape[0] + 1)
    F = _F_vec(2 * n[None, :], (p * A)[:, None])                      # (n_p, n_q + 1)
    coef = p[:, None] * A ** (1.0 - 2.0 * n)[None, :] * F
    series = np.einsum("pq,qjv->pjv", coef[:, :-1], tables.sig[:-1])
    last = np.abs(coef[:, -1]) * np.max(np.abs(tables.sig[-1]).sum(axis=-1))
    return tables.S0[None] - series, last / tables.scale


def _wake_chunk_sheet(p, tables):
    """Sheet U for a few p: U_e = J_{e+1} + z U_{e+1}, the deepest row summed plus the tail."""
    e_max, H, Kn, d0 = tables.e_max, tables.H, tables.Kn, tables.d0
    j_s, n_g = H.shape[1], Kn.shape[1]
    z = np.exp(-2.0 * p * tables.dx)
    c = _filon_weights(2.0 * tables.dx * p, tables.nodes)             # (n, n_g)
    M = d0 - e_max - 1
    Z = z[:, None] ** np.arange(M)[None, :]                           # z^{m-1}, m = 1..M
    deep_H = Z @ H[e_max + 1:d0].reshape(M, j_s * j_s)
    deep_K = (Z @ Kn[e_max + 1:d0].reshape(M, n_g * j_s * j_s)).reshape(-1, n_g, j_s * j_s)
    deep = (deep_H + np.einsum("nq,nqx->nx", c, deep_K)).reshape(-1, j_s, j_s)
    tail, estimate = _tail_sheet(p, tables)
    zM = z ** M
    U = np.empty((z.size, e_max + 1, j_s, j_s), dtype=complex)
    U[:, e_max] = deep + zM[:, None, None] * tail
    for e in range(e_max - 1, -1, -1):
        J = H[e + 1] + np.einsum("nq,qjv->njv", c, Kn[e + 1])
        U[:, e] = J + z[:, None, None] * U[:, e + 1]
    return U, np.abs(zM) * estimate


def _lerch(sigma, s, v, n_bernoulli: int = 30):
    """Lerch transcendent Phi(e^-sigma, s, v) = sum_{k >= 0} e^{-sigma k} (v + k)^-s.

    For Re sigma >= 0, |Im sigma| <= pi, integer s >= 2 and large v (>= 100): Euler-Maclaurin,

        Phi = v^{1-s} F_s(sigma v) + f(0)/2 - sum_{j=1}^{J} B_2j/(2j)! f^(2j-1)(0),
        f(t) = e^{-sigma t} (v + t)^-s,  f^(n)(0) = sum_i C(n, i) (-sigma)^(n-i) (-1)^i (s)_i v^(-s-i),

    whose remainder falls like (|sigma|/2 pi)^(2J). Broadcasts sigma against s.
    """
    from scipy.special import bernoulli, comb, factorial, poch

    sigma, s = np.broadcast_arrays(np.asarray(sigma, complex), np.asarray(s))
    out = v ** (1.0 - s) * _F_vec(s, sigma * v) + 0.5 * v ** (-s.astype(float))
    B = bernoulli(2 * n_bernoulli)
    for jb in range(1, n_bernoulli + 1):
        n = 2 * jb - 1
        deriv = np.zeros(sigma.shape, complex)
        for i in range(0, min(n, 8) + 1):           # (s)_i v^-i is negligible beyond a few i
            deriv = deriv + comb(n, i) * (-sigma) ** (n - i) * (-1.0) ** i * poch(s, i) * v ** (-s - float(i))
        out = out - B[2 * jb] / factorial(2 * jb) * deriv
    return out


def _F_vec(k, z, max_iter: int = 2000):
    """F_k(z) = e^z E_k(z) for Re z >= 0 and integer k >= 1 (array k broadcast with z).

    |z| < 1: scipy exp1 and the upward recurrence F_k = (1 - z F_{k-1})/(k - 1) (stable there);
    F_k(0) = 1/(k - 1). |z| >= 1: the continued fraction
    e^z E_k(z) = 1/(z + k - 1 k/(z + k + 2 - 2(k + 1)/(z + k + 4 - ...))) by modified Lentz
    (docs/theodorsen.md). Used for the wake tail and the tail of the indicial transform only;
    the project's reference implementation is ``aero.theodorsen.F``.
    """
    k, z = np.broadcast_arrays(np.asarray(k), np.asarray(z, complex))
    small = np.abs(z) < 1
    zero = z == 0
    zs = np.where(small & ~zero, z, 0.5)
    from scipy.special import exp1
    f = np.exp(zs) * exp1(zs)
    small_val = np.where(k == 1, f, 0)
    for kk in range(2, int(k.max()) + 1):
        f = (1.0 - zs * f) / (kk - 1)
        small_val = np.where(k == kk, f, small_val)
    with np.errstate(divide="ignore"):
        small_val = np.where(zero, np.where(k > 1, 1.0 / np.maximum(k - 1, 1), np.inf), small_val)
    zb = np.where(small, 2.0, z)
    tiny = 1e-300
    b = zb + k
    c = np.full(z.shape, 1.0 / tiny, complex)
    d = 1.0 / b
    h = d.copy()
    done = np.zeros(z.shape, bool)
    for i in range(1, max_iter + 1):
        an = -i * (k - 1.0 + i)
        b = b + 2.0
        d = an * d + b
        d = np.where(np.abs(d) < tiny, tiny, d)
        c = b + an / c
        c = np.where(np.abs(c) < tiny, tiny, c)
        d = 1.0 / d
        delta = c * d
        h = np.where(done, h, h * delta)
        done = done | (np.abs(delta - 1.0) < 1e-16)
        if done.all():
            break
    return np.where(small, small_val, h)


# ----------------------------------------------------------------------------------------------
# solvers


@dataclass(frozen=True, eq=False)
class _System:
    """p-independent parts: wing matrix and its LU, right-hand sides, weights, element layout."""

    W: np.ndarray
    lu: tuple
    w: np.ndarray           # (N, 2 nm): r = 1 columns, then r = 2
    g: np.ndarray           # (N, nm): (dS/S) h_m(x_i, Y_j), upstream edge (Eq. 26)
    g_up: np.ndarray        # (N, nm): g of the downstream neighbour (0 at the trailing edge)
    g_c: np.ndarray         # (N, nm): p dphi weights, trailing-edge elements up to X_TE
    g_e: np.ndarray         # (N, nm): p dphi weights, whole elements
    te: np.ndarray          # (j_s,)
    P_E: np.ndarray         # (j_s, N): rows of W^-1 giving the trailing-edge values
    e_idx: np.ndarray       # (N,)
    strip: np.ndarray       # (N,)
    dx: float



def _system(grid, modes, symmetry) -> _System:
    W = kernel.wing_matrix(grid, symmetry)
    w, g, g_up = mode_arrays(grid, modes)
    lu = lu_factor(W)
    te = grid.trailing_edge
    select = np.zeros((grid.n_elements, grid.j_s))
    select[te, np.arange(grid.j_s)] = 1.0
    P_E = lu_solve(lu, select, trans=1).T
    return _System(W=W, lu=lu, w=w, g=g, g_up=g_up, g_c=element_average_weights(grid, modes),
                   g_e=element_average_weights(grid, modes, "element"), te=te,
                   P_E=P_E, e_idx=grid.n_cols - 1 - grid.col, strip=grid.strip, dx=grid.dx)


def _real_matmul(A, B):
    """A @ B for real A (a, N) and complex B (n, N, R), batched over n without casting A."""
    n, N, R = B.shape
    flat = np.moveaxis(B, 0, 1).reshape(N, n * R)
    out = A @ flat.real + 1j * (A @ flat.imag)
    return np.moveaxis(out.reshape(A.shape[0], n, R), 1, 0)


def _element_wake(sys, Ue):
    """U(p) on the elements, shape (n, N, j_s), from U_e (n, n_cols, j_s, j_s)."""
    return Ue[:, sys.e_idx, sys.strip, :]


def _pressure_discrete(sys, p, phi):
    """Eq. 24 on the upstream edge: A^r = -(1/dx)[g^T - z g_up^T] dphi, dphi (n, N, R) -> (n, nm, R)."""
    z = np.exp(-2.0 * p * sys.dx)
    G = _real_matmul(sys.g.T, phi)
    G_up = _real_matmul(sys.g_up.T, phi)
    return -(G - z[:, None, None] * G_up) / sys.dx


def _pressure_continuous(sys, p, phi):
    """Delta p = -2 (d/dx + p) Delta phi: A^r = -(1/dx)(g - g_up)^T dphi - 2 p g_c^T dphi."""
    G = _real_matmul((sys.g - sys.g_up).T, phi)
    G_c = _real_matmul(sys.g_c.T, phi)
    return -G / sys.dx - 2.0 * p[:, None, None] * G_c


def _pressure_sheet(sys, p, phi):
    """As ``_pressure_continuous`` with the p dphi term over whole elements (weights g_e)."""
    G = _real_matmul((sys.g - sys.g_up).T, phi)
    G_e = _real_matmul(sys.g_e.T, phi)
    return -G / sys.dx - 2.0 * p[:, None, None] * G_e


def _residual(sys, U, phi):
    """Relative residual of W(p) dphi = w for each p, shape (n,)."""
    r = _real_matmul(sys.W, phi) + U @ phi[:, sys.te, :] - sys.w[None]
    colsum = np.abs(sys.W).sum(axis=0)
    norms = np.empty(phi.shape[0])
    for k in range(phi.shape[0]):
        c = colsum.copy()
        c[sys.te] = np.abs(sys.W[:, sys.te] + U[k]).sum(axis=0)
        norms[k] = c.max()
    return np.linalg.norm(r, axis=(1, 2)) / (norms * np.maximum(np.linalg.norm(phi, axis=(1, 2)), 1e-300))


def _lu_solve_complex(lu, b):
    """Real LU applied to a complex right-hand side (N, ...)."""
    shape = b.shape
    flat = b.reshape(shape[0], -1)
    out = lu_solve(lu, np.hstack([flat.real, flat.imag]))
    half = flat.shape[1]
    return (out[:, :half] + 1j * out[:, half:]).reshape(shape)


def _solve_woodbury(sys, Ue):
    """W(p) = W + U E^T solved with the real LU of W and a j_s x j_s capacitance matrix per p.

    With c = E^T dphi (trailing-edge values) and P_E = E^T W^-1 (computed once):
    (I + P_E U) c = P_E w, then dphi = W^-1 w - W^-1 (U c). Returns (dphi (n, N, 2nm), U (n, N, j_s)).
    """
    U = _element_wake(sys, Ue)
    n, N, j_s = U.shape
    phi0 = lu_solve(sys.lu, sys.w)                                   # (N, R) real
    cap = np.eye(j_s)[None] + _real_matmul(sys.P_E, U)               # I + E^T W^-1 U
    c = np.linalg.solve(cap, np.broadcast_to(phi0[sys.te], (n, j_s, phi0.shape[1])))
    Uc = np.moveaxis(U @ c, 0, 1)                                    # (N, n, R)
    phi = phi0[None] - np.moveaxis(_lu_solve_complex(sys.lu, Uc), 1, 0)
    return phi, U


def _solve_dense(sys, Ue):
    """W(p) assembled and solved (complex LU) for every p. Returns (dphi, U)."""
    U = _element_wake(sys, Ue)
    phi = np.empty((U.shape[0], sys.W.shape[0], sys.w.shape[1]), dtype=complex)
    for k in range(U.shape[0]):
        Wp = sys.W.astype(complex)
        Wp[:, sys.te] += U[k]
        phi[k] = np.linalg.solve(Wp, sys.w)
    return phi, U


#: Solvers of W(p) dphi = w: name -> function(system, U_e) -> (dphi, U).
METHODS = {"woodbury": _solve_woodbury, "dense": _solve_dense}


@dataclass(frozen=True)
class Formulation:
    """One time formulation: its wake series and its pressure operator (one contract for both).

    Attributes
    ----------
    name : str
    wake : callable(p (n,), _WakeTables) -> (U_e (n, n_cols, j_s, j_s), estimate (n,))
    pressure : callable(_System, p (n,), dphi (n, N, R)) -> A^r (n, nm, R)
    filon : bool
        Whether the wake tables need the Filon strip densities.
    description : str
    """

    name: str
    wake: object
    pressure: object
    filon: bool
    description: str


#: Time formulations: name -> Formulation (module docstring, docs/oscillating.md).
FORMULATIONS = {
    "continuous": Formulation("continuous", _wake_chunk, _pressure_continuous, False,
                              "continuous time: wake elements carry dphi_TE exp(-p 2dx m) (the sheet from the "
                              "trailing edge x = x_w - dx/2 at each element's 3/4 point), pressure "
                              "-2 (d/dx + p) dphi with the p part over the elements up to X_TE"),
    "sheet": Formulation("sheet", _wake_chunk_sheet, _pressure_sheet, True,
                         "continuous time: exact sheet dphi_TE exp(-p (x - x_w)) behind x_w (Filon rule), "
                         "pressure -2 (d/dx + p) dphi with the p part over whole elements"),
    "discrete": Formulation("discrete", _wake_chunk, _pressure_discrete, False,
                            "exact z-transform of the time-marching scheme (steps 2dx, Eqs. 22-24)"),
}


def oscillating_transfer(grid, modes, p, symmetry: int = 1, method: str = "woodbury",
                         wake_tol: float = WAKE_TOL, formulation: str = "continuous",
                         wake_nodes: int = WAKE_NODES) -> OscillatingResult:
    """Transfer matrix A(p) of the doublet-element discretization for motions e^{pt}.

    Parameters
    ----------
    grid : aero.grid.Grid
    modes : sequence of modes (``aero.modes``)
    p : complex or array_like, shape (n_p,)
        Laplace variable [U/L]; Re p >= 0 (p = i omega: harmonic motion at reduced frequency omega
        referred to the root semichord).
    symmetry : {+1, -1}
        Symmetric or antisymmetric motion about the root (Eq. 21).
    method : {"woodbury", "dense"}
        Linear solver (``METHODS``).
    wake_tol : float
        Truncation target of the far-field expansion of the wake tail, in (0, 1)
        (``wake_series``).
    formulation : {"continuous", "sheet", "discrete"} or Formulation
        Time formulation (``FORMULATIONS``): continuous time on the same elements (default), the
        same with an exact exponential sheet behind x_w ("sheet", converges like dx^(1/2)), or the
        exact transfer function of the time-marching scheme ("discrete"). A ``Formulation``
        instance may be passed for numerical experiments (benchmarks/phi_vs_oscillating.py).
    wake_nodes : int
        Filon nodes per wake element of the "sheet" wake, in [2, 24] (ignored otherwise).

    Returns
    -------
    OscillatingResult

    Raises
    ------
    ValueError
        For Re p < 0, a non-finite p, an unknown method or formulation, bad modes, symmetry or
        wake_nodes.
    """
    p = _check_p(p)
    return oscillating_operator(grid, modes, symmetry, method, wake_tol, formulation, wake_nodes).transfer(p)


@dataclass(frozen=True, eq=False)
class OscillatingOperator:
    """The p-independent part of ``oscillating_transfer`` (wing matrix factor, wake tables), built
    once by ``oscillating_operator``; ``transfer(p)`` evaluates A(p) for any number of p."""

    grid: object
    modes: tuple
    symmetry: int
    method: str
    form: Formulation
    n_nodes: int
    sys: object
    tables: object

    def transfer(self, p) -> OscillatingResult:
        """``oscillating_transfer`` at p (Re p >= 0) with the stored operator."""
        return _transfer(self, _check_p(p))


def oscillating_operator(grid, modes, symmetry: int = 1, method: str = "woodbury", wake_tol: float = WAKE_TOL,
                         formulation: str = "continuous", wake_nodes: int = WAKE_NODES) -> OscillatingOperator:
    """Set up ``oscillating_transfer`` once for many calls (same parameters, no p)."""
    modes = _check_modes(modes)
    if method not in METHODS:
        raise ValueError(f"`method` must be one of {', '.join(METHODS)}, got {method!r}")
    form = _check_formulation(formulation)
    n_nodes = _check_nodes(wake_nodes) if form.filon else 0
    sys = _system(grid, modes, symmetry)
    tables = _wake_tables(grid, symmetry, wake_tol, sys.W, _filon_nodes(n_nodes) if form.filon else None)
    return OscillatingOperator(grid=grid, modes=modes, symmetry=symmetry, method=method, form=form,
                               n_nodes=n_nodes, sys=sys, tables=tables)


def _transfer(op, p) -> OscillatingResult:
    grid, modes, symmetry, method, form, n_nodes = op.grid, op.modes, op.symmetry, op.method, op.form, op.n_nodes
    sys, tables = op.sys, op.tables
    nm = len(modes)
    A_r = np.empty((p.size, 2, nm, nm), dtype=complex)
    residuals = np.empty(p.size)
    bound = np.empty(p.size)
    for start in range(0, p.size, CHUNK):                             # memory: CHUNK x n_cols x j_s^2
        sl = slice(start, start + CHUNK)
        Ue, bound[sl] = form.wake(p[sl], tables)
        phi, U = METHODS[method](sys, Ue)
        Ar = form.pressure(sys, p[sl], phi)                           # (n, nm, 2nm)
        A_r[sl, 0], A_r[sl, 1] = Ar[..., :nm], Ar[..., nm:]
        residuals[sl] = _residual(sys, U, phi)
    A = A_r[:, 0] + p[:, None, None] * A_r[:, 1]
    return OscillatingResult(grid=grid, modes=tuple(m.name for m in modes), symmetry=symmetry, p=p, A=A,
                             A_r=A_r, residuals=residuals, wake_terms=tables.d0 - tables.e_max - 1,
                             wake_estimate=bound, method=method, formulation=form.name, wake_nodes=n_nodes)


# ----------------------------------------------------------------------------------------------
# two-dimensional analogue (verification of the formulations against Theodorsen)


def section_transfer(n_elements: int, p, x_axis: float = 1.0, x_hinge=None, formulation: str = "continuous"):
    """A(p) of a 2-D section on Stark's element layout: the formulations' check against Theodorsen.

    The chord 0 <= x <= 2 [b] carries n elements of length 2dx, dx = 1/n, with edges
    x_i = (2i - 3/2) dx, i = 1..n + 1 (leading edge dx/2 ahead of the first edge, trailing edge dx/2
    ahead of x_w = x_{n+1}: the rules of the 3-D grid, docs/methods.md §2) and collocation at the
    centres. The kernels are the infinite-span limit of ``kernel.rectangle_influence``: an element
    [a1, a2] induces (1/2 pi)(1/a1 - 1/a2), a semi-infinite strip (1/2 pi)/a1. Wake and pressure are
    those of the formulation (the element-wise wake sum_m z^m H_m, by summation by parts and the Lerch
    function Phi(z, 1, v); the "sheet" wake in closed form (1/2 pi c) F_2(p c), c = x_w - X_i), the
    pressure functions the same as in 3-D. Modes and normalization are those of
    ``aero.transfer.typical_section_model`` (plunge h = 1, pitch h = -(x - x_axis), flap
    h = -(x - x_hinge) on the elements with X > x_hinge; A = (1/2) int h_m Delta p_n dx), so the
    result compares directly with its ``theory="theodorsen"``.

    Parameters
    ----------
    n_elements : int
        Chordwise elements (>= 2).
    p : array_like, shape (n_p,)
        Re p >= 0 [U/b].
    x_axis, x_hinge : float
        Pitch axis and flap hinge [b from the leading edge]; no flap mode when x_hinge is None.
    formulation : str or Formulation

    Returns
    -------
    ndarray, shape (n_p, nm, nm), complex; nm = 2 or 3
    """
    from types import SimpleNamespace

    p = _check_p(p)
    form = _check_formulation(formulation)
    if isinstance(n_elements, bool) or not isinstance(n_elements, (int, np.integer)) or n_elements < 2:
        raise ValueError(f"`n_elements` must be an integer >= 2, got {n_elements!r}")
    n = int(n_elements)
    dx = 1.0 / n
    xe = (2.0 * np.arange(1, n + 2) - 1.5) * dx
    X = xe[:-1] + dx
    a1, a2 = xe[None, :-1] - X[:, None], xe[None, 1:] - X[:, None]
    W = (1.0 / a1 - 1.0 / a2) / (2.0 * np.pi)
    modes = [(lambda x: np.ones_like(x), lambda x: np.zeros_like(x)),
             (lambda x: -(x - x_axis), lambda x: -np.ones_like(x))]
    if x_hinge is not None:
        modes.append((lambda x: -(x - x_hinge), lambda x: -np.ones_like(x)))
    region = [np.ones(n, bool), np.ones(n, bool)] + ([X > x_hinge] if x_hinge is not None else [])
    w1 = np.column_stack([np.where(r, s(X), 0.0) for (_, s), r in zip(modes, region)])
    w2 = np.column_stack([np.where(r, h(X), 0.0) for (h, _), r in zip(modes, region)])

    def weights(x, length):
        avg = lambda h: 0.5 * sum(h(x + 0.5 * length * (1.0 + g)) for g in _GAUSS2)  # noqa: E731
        return np.column_stack([np.where(r, avg(h) * length / 2.0, 0.0) for (h, _), r in zip(modes, region)])

    g = np.column_stack([np.where(r, h(xe[:-1]), 0.0) for (h, _), r in zip(modes, region)]) * dx
    g_up = np.vstack([g[1:], np.zeros((1, g.shape[1]))])
    full = np.full(n, 2.0 * dx)
    cut = full.copy()
    cut[-1] = dx
    sys = SimpleNamespace(g=g, g_up=g_up, g_c=weights(xe[:-1], cut), g_e=weights(xe[:-1], full), dx=dx)
    U = _section_wake(p, xe[-1] - X, dx, form.filon)                            # (n_p, n)
    nm = len(modes)
    A = np.empty((p.size, nm, nm), complex)
    for k in range(p.size):
        Wp = W.astype(complex)
        Wp[:, -1] += U[k]
        phi = np.linalg.solve(Wp, np.hstack([w1 + p[k] * w2, w2]))
        Ar = form.pressure(sys, p[k:k + 1], phi[None])[0]
        A[k] = Ar[:, :nm]
    return A


def _section_wake(p, c, dx, sheet):
    """2-D wake column at points c = x_w - X_i ahead of the wake, shape (n_p, n)."""
    if sheet:
        return _F_vec(2, p[:, None] * c[None, :]) / (2.0 * np.pi * c[None, :])
    # sum_m z^m (s_m - s_{m+1}), s_m = 1/(2 pi a_m), a_m = c + 2dx (m - 1), by parts:
    # z s_1 - (1 - z) sum_{m >= 2} z^{m-1} s_m = [z/c - (1 - z) (z/2dx) Phi(z, 1, 1 + c/2dx)]/(2 pi)
    sigma = 2.0 * p * dx
    sigma = sigma - 2j * np.pi * np.round(sigma.imag / (2 * np.pi))
    z = np.exp(-sigma)[:, None]
    v = 1.0 + c / (2.0 * dx)
    K = 128                                       # explicit terms; _lerch needs v + K >= 100
    k = np.arange(K)
    head = np.einsum("pk,kc->pc", np.exp(-sigma[:, None] * k[None, :]), 1.0 / (v[None, :] + k[:, None]))
    zero = sigma == 0
    s = np.where(zero, 1.0, sigma)
    tail = _lerch(s[:, None], np.ones((1, c.size), int), (v + K)[None, :])
    phi1 = head + np.exp(-s * K)[:, None] * tail
    U = (z / c[None, :] - (1.0 - z) * (z / (2.0 * dx)) * phi1) / (2.0 * np.pi)
    return np.where(zero[:, None], 1.0 / (2.0 * np.pi * c[None, :]), U)

# ----------------------------------------------------------------------------------------------
# relations to the indicial solution


def indicial_discrete_transfer(result, p, tail_exponent=None, tail_T=None, tail_terms: int = 200_000):
    """A(p) as the exact z-transform of the time-marching sequence (the discrete Eq. 30).

    For the LTI time-marching scheme with step response P_0 = D/(2dx) (the pressure of the first
    step, Eq. 25 spread over one step), P_j = K(t_j) (j >= 1), the steady-state response to the
    sampled input e^{p t_k} is

        A^r(p) = (1 - z) sum_{j >= 0} P^r_j z^j
               = (1 - z) D^r/(2dx) + z K^r(inf) - (1 - z) sum_{j >= 1} C^r(t_j) z^j,

    z = exp(-2 p dx), C(t_j) = K(inf) - K(t_j); A = A^1 + p A^2. Equivalently
    A^r(p) = p L{P_c}(p) for the zero-order hold P_c(t) = P_j on [t_j, t_{j+1}).
    Beyond the computed n steps C(t_j) = C(t_n) ((T + tau_n)/(T + tau_j))^k, tau = t - t_1 (the
    fit's time origin), summed explicitly for ``tail_terms`` more steps (remainder about
    |1 - z| C(t_n) ((T + tau_n)/(T + tau_N))^k (T + tau_N)/(2dx (k - 1))). k = 3, T = T_mean is
    Stark's phi; the deficiency of the discretization itself decays like t^-2 (k = 2 fits it
    better, docs/oscillating.md).

    Parameters
    ----------
    result : aero.indicial.IndicialResult
    p : array_like, shape (n_p,)
        Re p >= 0.
    tail_exponent : int, optional
        k of the tail (>= 2); default ``result.exponent``.
    tail_T : float, optional
        T of the tail [L/U] (>= 0); default ``result.T_mean``.

    Returns
    -------
    ndarray, shape (n_p, nm, nm), complex
    """
    p = _check_p(p)
    if result.pressure != "stark":
        raise ValueError("`indicial_discrete_transfer` is the z-transform of Stark's marching pressure; "
                         f"got a result of pressure={result.pressure!r} (use indicial_laplace_transfer)")
    dx = result.grid.dx
    z = np.exp(-2.0 * p * dx)
    n = result.t.size
    C = result.deficiency                                             # (2, nm, nm, n)
    zj = z[:, None] ** np.arange(1, n + 1)[None, :]                   # (n_p, n)
    sums = np.einsum("pj,rmnj->prmn", zj, C)
    k, T = _tail_model(result, tail_exponent, tail_T)
    tau_n = result.t[-1] - result.t[0]
    j = np.arange(n + 1, n + 1 + tail_terms)
    shape = ((T + tau_n) / (T + 2.0 * dx * (j - 1))) ** k
    tail = np.array([np.sum(shape * np.exp(-2.0 * pk * dx * j)) for pk in p])
    sums = sums + tail[:, None, None, None] * C[None, ..., -1]
    one_z = (1.0 - z)[:, None, None, None]
    Ar = one_z * result.D[None] / (2 * dx) + z[:, None, None, None] * result.K_inf[None] - one_z * sums
    return Ar[:, 0] + p[:, None, None] * Ar[:, 1]


def _tail_model(result, k, T):
    """(k, T) of the deficiency tail, validated; defaults Stark's phi (result.exponent, T_mean)."""
    k = result.exponent if k is None else k
    T = result.T_mean if T is None else T
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 2:
        raise ValueError(f"`tail_exponent` must be an integer >= 2, got {k!r}")
    if not (np.isfinite(T) and T >= 0):
        raise ValueError(f"`tail_T` must be >= 0, got {T}")
    return int(k), float(T)


def indicial_laplace_transfer(result, p, origin: str | None = None, tail_exponent=None, tail_T=None):
    """Stark's Eq. 30 with the computed deficiency functions (continuous Laplace transform).

        A(p) = K1(inf) + [K2(inf) + D1] p + D2 p^2 - [p L{C1} + p^2 L{C2}],

    L{C^r}(p) = int_0^inf C^r(tau) e^{-p tau} dtau with C piecewise linear through the samples
    (integrated exactly against e^{-p tau}: a trapezoid rule without error in the exponential) and,
    beyond the last sample tau_n, C(tau_n) ((T + tau_n)/(T + tau))^k (Stark's phi rescaled to the
    last sample), transformed analytically: C(tau_n) e^{-p tau_n} (T + tau_n) F_k(p (T + tau_n)).

    Parameters
    ----------
    result : aero.indicial.IndicialResult
    p : array_like, shape (n_p,)
        Re p >= 0.
    origin : {"first_step", "step", "true_time"}, optional
        Time of the samples: "first_step" puts C(t_k) at tau = t_k - t_1 (C(0) = K(inf) - K(t_1),
        the convention of the tables and of the fit of T); "step" puts them at t_k with C constant
        = C(t_1) on [0, t_1]; "true_time" puts them at t_k and the result's C(0) at tau = 0 (the
        convention of ``pressure="continuous"``). Default: "first_step" for results of
        ``pressure="stark"``, "true_time" for "continuous".
    tail_exponent : int, optional
        k of the tail (>= 2); default ``result.exponent``.
    tail_T : float, optional
        T of the tail [L/U]; default ``result.T_mean``.

    Returns
    -------
    ndarray, shape (n_p, nm, nm), complex
    """
    p = _check_p(p)
    C = result.deficiency                                             # (2, nm, nm, n)
    if origin is None:
        origin = "first_step" if result.pressure == "stark" else "true_time"
    if origin == "first_step":
        tau, Cs = result.t - result.t[0], C
    elif origin in ("step", "true_time"):
        start = C[..., :1] if origin == "step" else result.C0[..., None]
        tau, Cs = np.concatenate([[0.0], result.t]), np.concatenate([start, C], axis=-1)
    else:
        raise ValueError(f"`origin` must be 'first_step', 'step' or 'true_time', got {origin!r}")
    k, T = _tail_model(result, tail_exponent, tail_T)
    LC = np.einsum("pj,rmnj->prmn", _linear_laplace_weights(tau, p), Cs)
    Tt = T + tau[-1]
    tail = np.exp(-p * tau[-1]) * Tt * _F_vec(k, p * Tt)              # (n_p,)
    LC = LC + tail[:, None, None, None] * Cs[None, ..., -1]
    pp = p[:, None, None]
    K1, K2, D1, D2 = result.K_inf[0], result.K_inf[1], result.D[0], result.D[1]
    return K1 + (K2 + D1) * pp + D2 * pp**2 - (pp * LC[:, 0] + pp**2 * LC[:, 1])


def _linear_laplace_weights(tau, p):
    """Weights w[k, j] with sum_j w[k, j] f_j = int_{tau_0}^{tau_n} f_lin(t) e^{-p_k t} dt, exact for
    piecewise-linear f through (tau_j, f_j) (shape (n_p, n))."""
    h = np.diff(tau)[None, :]
    s = p[:, None] * h
    e0 = np.exp(-p[:, None] * tau[None, :-1])
    a, b = _phi12(s)                       # int_0^1 e^{-s u} du, int_0^1 u e^{-s u} du
    w = np.zeros((p.size, tau.size), dtype=complex)
    w[:, :-1] += h * e0 * (a - b)
    w[:, 1:] += h * e0 * b
    return w


def _phi12(s):
    """(1 - e^-s)/s and (1 - (1 + s) e^-s)/s^2, with series for |s| < 0.1."""
    s = np.asarray(s, complex)
    small = np.abs(s) < 0.1
    ss = np.where(small, 1.0, s)
    em = np.exp(-ss)
    a = np.where(small, 0, (1.0 - em) / ss)
    b = np.where(small, 0, (1.0 - (1.0 + ss) * em) / ss**2)
    a_ser = np.zeros_like(s)
    b_ser = np.zeros_like(s)
    term = np.ones_like(s)                 # (-s)^k / k!
    for k in range(12):
        a_ser = a_ser + term / (k + 1)
        b_ser = b_ser + term / (k + 2)
        term = term * (-s) / (k + 1)
    return np.where(small, a_ser, a), np.where(small, b_ser, b)


def deviation_table(A_ref, A_model, names, p=None):
    """Largest deviation of a model A(p) from a reference per pair (m, n).

    Parameters
    ----------
    A_ref, A_model : ndarray, shape (n_p, nm, nm), complex
    names : sequence of str
        Mode names.
    p : array_like, optional
        The p values (for reporting where the largest deviation occurs).

    Returns
    -------
    list of dict
        One row per (m, n): ``m``, ``n``, ``max_abs`` = max_p |A_model - A_ref|, ``max_rel`` =
        max_abs / max_p |A_ref| (NaN when the reference vanishes), ``p_at_max`` ([re, im]).
    """
    A_ref, A_model = np.asarray(A_ref), np.asarray(A_model)
    if A_ref.shape != A_model.shape or A_ref.ndim != 3 or A_ref.shape[1:] != (len(names), len(names)):
        raise ValueError(f"`A_ref` and `A_model` must both have shape (n_p, {len(names)}, {len(names)}), "
                         f"got {A_ref.shape} and {A_model.shape}")
    diff = np.abs(A_model - A_ref)
    scale = np.abs(A_ref).max(axis=0)
    rows = []
    for m, mn in enumerate(names):
        for n, nn in enumerate(names):
            k = int(np.argmax(diff[:, m, n]))
            rows.append({"m": mn, "n": nn, "max_abs": float(diff[k, m, n]),
                         "max_rel": float(diff[k, m, n] / scale[m, n]) if scale[m, n] > 0 else float("nan"),
                         "p_at_max": None if p is None else [float(np.real(p[k])), float(np.imag(p[k]))]})
    return rows
