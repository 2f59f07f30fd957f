"""Time-marching doublet-element solver for indicial coefficients (Stark Eqs. 14, 22-26).

Units are Stark's: lengths [L], time t [L/U], pressure [q], potential [U L].

The method, for motions r = 1 (normal velocity dh_n/dx) and r = 2 (normal velocity h_n) of all
modes at once:

1. The wing matrix W (Eq. 16) is the same at every step; it is factored once.
2. At t_k = k 2dx the wake element m rows behind the trailing edge carries the trailing-edge
   value shed m steps earlier (Eq. 23), so the wake is the history of the j_s trailing-edge
   values and its normal velocity at the wing is a discrete convolution whose kernels depend
   only on index offsets. Writing e for the number of columns between a collocation point
   and the trailing edge, the wake velocity obeys

       V(e, k) = V(e + 1, k - 1) + H_{e+1} c(k - 1),

   so V is constant along e + k = const except for the newest wake element: each step adds
   one block product per column (``_march``) instead of re-summing the whole wake.
3. Only a few linear functionals of the potential jumps are needed: the trailing-edge values
   (for the wake) and the weighted sums of Eq. 26. Since W is fixed, the rows of W^-1 that give
   them are computed once by back-substitution with W^T, and every step costs one small
   matrix product.
4. The pressure of Eq. 24 at t_{k+1} uses dphi_ij(t_{k+1}) - dphi_{i-1,j}(t_k) and sits on the
   upstream edge x_i, weighted by h_m(x_i, Y_j) (Eq. 26); the apparent mass uses
   -2 dphi(0) (Eq. 25).
5. The steady limit K(inf) is solved directly with semi-infinite wake strips: a rank-j_s change
   of W in its trailing-edge columns, solved with W's LU by the Woodbury formula (``_steady``).

Pressure schemes (``PRESSURES``; the potentials and the wake are the same in both):

``"stark"`` (default): Eqs. 24-26 as above; C(0) = K(inf) - K(t_1) and the fit of T on t_k - t_1
(the first step taken as t = 0). This reproduces Tables 1-3 (docs/validation.md section 1).

``"continuous"``: the time-domain counterpart of the "continuous" formulation of
``aero.oscillating``, Delta p = -2 (d/dx + d/dt) Delta phi on the same elements. Between steps the
semi-discrete potentials are constant (the wake is a delay line of steps 2dx), so with

    Q_k = -(1/dx) (g - g_up)^T dphi_k        (the d/dx part: Eq. 24 without time change)
    J_k = -2 g_c^T (dphi_k - dphi_{k-1})     (the d/dt part: an impulse at t_k; dphi_{-1} = 0)

(g_c: element averages of h_m, the trailing-edge element up to its collocation point,
``aero.modes.element_average_weights``) the step response is Q_k on [t_k, t_{k+1}) plus the
impulses J_k. Each J_k (k >= 1) is spread over the step centred on t_k (transform error
(p dx)^2/6), which gives second-order samples at the true times t_k = 2k dx:

    K(t_k) = (Q_{k-1} + Q_k)/2 + J_k/(2dx),  k = 1..n.

C(0) and T are then fitted together, C(t_k) = C(0) phi(t_k) by least squares with no shift of the
time origin (T per pair, T_mean over the same pairs as "stark", C(0) re-fitted at T_mean), and the
first step, which the time grid cannot resolve (the starting vortex leaves the trailing-edge grid
line), enters the apparent mass so that the impulse delivered in [0, t_1] is exact:

    D = J_0 + int_0^{t_1} [K_h(t) - K(inf) + C(0) phi(t)] dt
      = J_0 + 2dx Q_0 + J_1/2 - 2dx K(inf) + C(0) int_0^{t_1} phi dt,

K_h = Q_0 on [0, dx) and Q_0 + J_1/(2dx) on [dx, t_1). On the paper's cropped delta the phi model
(Eq. 34) of these coefficients reproduces the continuous oscillating solver's A(i omega),
omega <= 2, within 2.8 % of max|A_mn| for all 36 pairs (Stark's pressure: up to 47 %), and it is as
close to the dx -> 0 limit as that solver (docs/validation.md section 6).
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from scipy.linalg import lu_factor, lu_solve

from . import kernel
from .registry import Registry, Spec
from .modes import element_average_weights, evaluate, mode_arrays  # noqa: F401  (mode_arrays: public here too)

FIT_CONVENTION = ("least squares in T of phi(t) = 1/(1 + t/T)^k to C(t_j)/C(t_1), j = 1..n_steps, "
                  "with the first step taken as t = 0 (t = t_j - t_1); T_mean is the mean over the pairs "
                  "(r, m, n) listed in T_pairs_used")
@dataclass(frozen=True)
class PressureSpec(Spec):
    """A pressure scheme of ``solve_indicial`` (``aero.registry.Spec``; module docstring).

    ``func(sums, dx, common) -> IndicialResult`` turns the weighted sums of the marched potentials
    (``sums``: "G", "G_up" of the downstream and upstream edge weights, "G_c" of the element
    averages when ``needs_averages``; each (2, nm, nm, n + 1)) into the result. ``fitting_convention``
    is written to the JSON; ``shifted_origin``: T is fitted on t_k - t_1 (the first step as t = 0).
    """

    fitting_convention: str = ""
    needs_averages: bool = False
    shifted_origin: bool = False


#: Pressure schemes of ``solve_indicial``: name -> ``PressureSpec`` (registered below the schemes).
PRESSURES = Registry("pressure scheme", PressureSpec, ValueError, field="`pressure`")


@dataclass(frozen=True, eq=False)
class IndicialResult:
    """Indicial coefficients of a set of modes on one grid (Stark Eqs. 9, 25, 26).

    Index convention for the arrays: [r - 1, m, n], r = 1, 2 (Eq. 5), m = weighting mode,
    n = motion mode.

    Attributes
    ----------
    grid : aero.grid.Grid
    modes : tuple of str
        Mode names.
    symmetry : int
        +1 symmetric, -1 antisymmetric motion (Eq. 21).
    t : ndarray, shape (n_steps,)
        Times t_k = k 2dx, k = 1..n_steps [L/U].
    K : ndarray, shape (2, nm, nm, n_steps)
        K^r_mn(t_k) (Eq. 26).
    K_inf : ndarray, shape (2, nm, nm)
        Steady limits K^r_mn(inf).
    D : ndarray, shape (2, nm, nm)
        Apparent-mass coefficients D^r_mn (Eq. 25).
    exponent : int
        k of phi(t) = 1/(1 + t/T)^k used in the fit.
    T_pairs : ndarray, shape (2, nm, nm)
        Least-squares T of each normalized deficiency function [L/U]; NaN where C(0) vanishes.
    T_used : ndarray of bool, shape (2, nm, nm)
        Pairs included in T_mean.
    residuals : dict
        Relative residuals ||W x - b|| / (||W|| ||x||) of the t = 0 and steady solves.
    pressure : str
        Pressure scheme (a key of ``PRESSURES``).
    C0_fit : ndarray, shape (2, nm, nm), optional
        C^r_mn(0) of the "continuous" scheme (least-squares amplitude of phi); None for "stark",
        whose C(0) is K(inf) - K(t_1).
    D_initial : ndarray, shape (2, nm, nm), optional
        "continuous": the impulse of the initial potential, -2 g_c^T dphi(0), before the first-step
        correction that gives ``D``; None for "stark" (where D is Eq. 25 itself).
    T_failed : ndarray of bool, shape (2, nm, nm), optional
        "continuous": pairs with a significant deficiency that does not decay like phi (no interior
        least-squares T; they are left out of T_mean and their T_pairs is NaN). "stark": the pairs
        whose Gauss-Newton fit of T does not converge (left out likewise), None when there are none.
    """

    grid: object
    modes: tuple
    symmetry: int
    t: np.ndarray
    K: np.ndarray
    K_inf: np.ndarray
    D: np.ndarray
    exponent: int
    T_pairs: np.ndarray
    T_used: np.ndarray
    residuals: dict = field(default_factory=dict)
    pressure: str = "stark"
    C0_fit: np.ndarray | None = None
    D_initial: np.ndarray | None = None
    T_failed: np.ndarray | None = None

    @property
    def C0(self) -> np.ndarray:
        """C^r_mn(0), shape (2, nm, nm): K(inf) - K(t_1) for "stark" (docs/validation.md §1), the
        fitted amplitude of phi for "continuous"."""
        return self.K_inf - self.K[..., 0] if self.C0_fit is None else self.C0_fit

    @property
    def deficiency(self) -> np.ndarray:
        """C^r_mn(t_k) = K(inf) - K(t_k) (Eq. 9 for t > 0), shape (2, nm, nm, n_steps)."""
        return self.K_inf[..., None] - self.K

    @property
    def normalized_deficiency(self) -> np.ndarray:
        """C(t_k)/C(0), NaN where C(0) vanishes, shape (2, nm, nm, n_steps)."""
        c0 = self.C0
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(_significant(c0)[..., None], self.deficiency / c0[..., None], np.nan)

    @property
    def fit_time(self) -> np.ndarray:
        """Time axis of the fit [L/U], shape (n_steps,): t_k - t_1 for "stark" (the first step as
        t = 0), t_k for "continuous"."""
        return self.t - self.t[0] if PRESSURES.spec(self.pressure).shifted_origin else self.t.copy()

    @property
    def T_mean(self) -> float:
        """Mean least-squares characteristic time [L/U]."""
        return float(np.mean(self.T_pairs[self.T_used]))

    @property
    def T_semispan(self) -> float:
        """T_mean referred to the semispan, T_mean / b [b/U]."""
        return self.T_mean / self.grid.planform.semispan

    def index(self, name: str) -> int:
        """Position of a mode by name."""
        try:
            return self.modes.index(name)
        except ValueError:
            raise ValueError(f"mode {name!r} is not in this result; modes: {', '.join(self.modes)}") from None

    def plot(self, ax=None, r: int = 2, weighting=None):
        """Normalized deficiency functions against phi (Stark Fig. 2); returns (fig, ax)."""
        from .plots import plot_deficiency

        return plot_deficiency(self, ax=ax, r=r, weighting=weighting)

    def to_dict(self) -> dict:
        """JSON-ready dictionary (matrices as lists of rows m, columns n)."""
        used = [[int(r + 1), self.modes[m], self.modes[n]] for r, m, n in zip(*np.nonzero(self.T_used))]
        initial = {} if self.D_initial is None else {"D1_initial": self.D_initial[0].tolist(),
                                                      "D2_initial": self.D_initial[1].tolist()}
        if self.T_failed is not None:
            initial["T_pairs_not_phi_like"] = [[int(r + 1), self.modes[m], self.modes[n]]
                                               for r, m, n in zip(*np.nonzero(self.T_failed))]
        return {
            "modes": list(self.modes),
            "symmetry": self.symmetry,
            "t": self.t.tolist(),
            "D1": self.D[0].tolist(), "D2": self.D[1].tolist(), **initial,
            "C1_0": self.C0[0].tolist(), "C2_0": self.C0[1].tolist(),
            "K1_inf": self.K_inf[0].tolist(), "K2_inf": self.K_inf[1].tolist(),
            "normalized_deficiency": {
                "r1": _nan_to_none(self.normalized_deficiency[0]),
                "r2": _nan_to_none(self.normalized_deficiency[1]),
            },
            "T_pairs": {"r1": _nan_to_none(self.T_pairs[0]), "r2": _nan_to_none(self.T_pairs[1])},
            "T_pairs_used": used,
            "T_mean": self.T_mean,
            "T_semispan": self.T_semispan,
            "phi_exponent": self.exponent,
            "pressure": self.pressure,
            "fitting_convention": PRESSURES.spec(self.pressure).fitting_convention,
            "grid": {"i_s": self.grid.i_s, "j_s": self.grid.j_s, "steps": int(self.t.size),
                     "elements": self.grid.n_elements, "dx": self.grid.dx, "dy": self.grid.dy,
                     "rule": self.grid.rule},
            "residuals": dict(self.residuals),
        }


def _nan_to_none(a):
    return [[None if not np.isfinite(v) else float(v) for v in row] for row in np.asarray(a).reshape(a.shape[0], -1)] \
        if a.ndim == 2 else [_nan_to_none(x) for x in a]


def _significant(c0, rel: float = 1e-9):
    """Pairs whose C(0) is not round-off relative to the largest of the same r."""
    scale = np.max(np.abs(c0), axis=(-2, -1), keepdims=True)
    return np.abs(c0) > rel * np.where(scale > 0, scale, 1.0)



def _column_abs_sums(A, block_bytes: int = 8 * 2**20) -> np.ndarray:
    """Column sums of |A| over row blocks (no N x N temporary of |A|)."""
    rows = max(1, block_bytes // (8 * max(A.shape[1], 1)))
    sums = np.zeros(A.shape[1])
    for start in range(0, A.shape[0], rows):
        sums += np.abs(A[start:start + rows]).sum(axis=0)
    return sums


def _norm1(A) -> float:
    """||A||_1, the largest column sum of |A|."""
    return float(_column_abs_sums(A).max(initial=0.0))


def _relative_residual(A, x, b):
    r = A @ x - b
    return float(np.linalg.norm(r) / (_norm1(A) * max(np.linalg.norm(x), 1e-300)))


def _march(P_T, w, H, e_idx, j_idx, j_s, n_steps, progress=None):
    """Advance the wake n_steps steps; returns the functionals P_T dphi(t_k), k = 0..n_steps.

    Parameters
    ----------
    P_T : ndarray, shape (n_out, N)
        Rows of W^-1 for the outputs; the first j_s rows give the trailing-edge values.
    w : ndarray, shape (N, R)
        Normal velocities (right-hand sides).
    H : ndarray, shape (n_off, j_s, j_s)
        Wake kernels by column offset (``kernel.wake_kernels``).
    e_idx, j_idx : ndarray of int, shape (N,)
        Columns between each element and the trailing edge; strip of each element.

    Returns
    -------
    ndarray, shape (n_steps + 1, n_out, R)
    """
    R = w.shape[1]
    a_max = int(e_idx.max()) + n_steps
    B = np.zeros((a_max + 1, j_s, R))  # B[e + k] = wake velocity at distance e, step k
    base = P_T @ w
    out = np.empty((n_steps + 1,) + base.shape)
    out[0] = base
    for k in range(1, n_steps + 1):
        c = out[k - 1, :j_s]
        depth = a_max - k + 1
        B[k:] += (H[1:depth + 1].reshape(depth * j_s, j_s) @ c).reshape(depth, j_s, R)
        out[k] = base - P_T @ B[e_idx + k, j_idx]
        if progress is not None:
            progress(k, n_steps)
    return out


def solve_indicial(grid, modes, n_steps: int = 100, symmetry: int = 1, exponent: int = 3,
                   progress=None, pressure: str = "stark") -> IndicialResult:
    """Indicial coefficients K^r_mn(t), their steady limits and apparent masses for all modes.

    Parameters
    ----------
    grid : aero.grid.Grid
    modes : sequence of modes (``aero.modes``)
    n_steps : int
        Time steps of length 2dx [L/U] (Stark: 100).
    symmetry : {+1, -1}
        Symmetric or antisymmetric motion about the root (Eq. 21).
    exponent : int
        k of phi(t) = (1 + t/T)^-k for the fit of T (3 for finite wings).
    progress : callable(k, n_steps), optional
        Called after every step.
    pressure : {"stark", "continuous"}
        Pressure scheme (``PRESSURES``, module docstring): Stark's Eqs. 24-26 (reproduces his
        tables) or the second-order scheme consistent with ``aero.oscillating``'s "continuous"
        formulation.

    Returns
    -------
    IndicialResult
    """
    return solve_indicial_schemes(grid, modes, n_steps, symmetry, exponent, progress, (pressure,))[pressure]


def solve_indicial_schemes(grid, modes, n_steps: int = 100, symmetry: int = 1, exponent: int = 3,
                           progress=None, pressures=None) -> dict:
    """``solve_indicial`` for several pressure schemes from one march (the potentials are shared).

    Parameters are those of ``solve_indicial``; ``pressures`` is a sequence of keys of ``PRESSURES``
    (default: every registered scheme).

    Returns
    -------
    dict
        Pressure scheme -> IndicialResult.
    """
    modes = tuple(modes)
    _check_inputs(modes, n_steps, exponent)
    pressures = tuple(dict.fromkeys(PRESSURES if pressures is None else pressures))
    if not pressures:
        raise ValueError(f"`pressure` must be one of {', '.join(PRESSURES)}, got {pressures!r}")
    specs = [PRESSURES.spec(p) for p in pressures]
    names = tuple(m.name for m in modes)
    nm, j_s, dx = len(modes), grid.j_s, grid.dx
    w, g, g_up = mode_arrays(grid, modes)
    weights = [g, g_up]
    if any(s.needs_averages for s in specs):
        weights.append(element_average_weights(grid, modes))

    W = kernel.wing_matrix(grid, symmetry)
    lu = lu_factor(W)
    te = grid.trailing_edge
    select = np.zeros((grid.n_elements, j_s))
    select[te, np.arange(j_s)] = 1.0
    P_T = lu_solve(lu, np.hstack([select, *weights]), trans=1).T

    e_idx = grid.n_cols - 1 - grid.col
    H = kernel.wake_kernels(grid, int(e_idx.max()) + n_steps + 1, symmetry)
    out = _march(P_T, w, H, e_idx, grid.strip, j_s, n_steps, progress)
    to_r = lambda a: np.stack([a[..., :nm], a[..., nm:]])  # noqa: E731 (split r = 1, 2)
    # weighted sums of dphi(t_k), k = 0..n, as (2, nm, nm, n + 1): [r - 1, m, n, k]
    G, G_up, *G_c = (np.moveaxis(to_r(out[:, j_s + i * nm:j_s + (i + 1) * nm]), 1, -1) for i in range(len(weights)))
    dphi0 = lu_solve(lu, w)
    K_inf, steady_residual = _steady(grid, W, w, g - g_up, symmetry, lu=lu, dphi0=dphi0)
    common = dict(grid=grid, modes=names, symmetry=symmetry, t=2.0 * dx * np.arange(1, n_steps + 1),
                  K_inf=to_r(K_inf), exponent=exponent,
                  residuals={"initial_solve": _relative_residual(W, dphi0, w), "steady_solve": steady_residual})
    sums = {"G": G, "G_up": G_up, **({"G_c": G_c[0]} if G_c else {})}
    return {s.name: replace(s.func(sums, dx, common), pressure=s.name) for s in specs}


def _stark_result(sums, dx, common) -> IndicialResult:
    """Eqs. 24-26 on the upstream edge, Eq. 25, C(0) = K(inf) - K(t_1), fit on t_k - t_1."""
    G, G_up = sums["G"], sums["G_up"]
    t, K_inf, exponent = common["t"], common["K_inf"], common["exponent"]
    K = -(G[..., 1:] - G_up[..., :-1]) / dx                      # (2, nm, nm, n)
    D = -2.0 * G[..., 0]
    c0 = K_inf - K[..., 0]
    sig = _significant(c0)
    T = np.full(sig.shape, np.nan)
    if sig.any():  # only the significant pairs are fitted (the others are NaN): most pairs are zeros
        T[sig] = fit_characteristic_time(t - t[0], (K_inf[sig][:, None] - K[sig]) / c0[sig][:, None], exponent,
                                         on_failure="nan")
    # a pair whose deficiency does not decay like phi (e.g. natural-mode coordinates mixing shapes of
    # opposite-signed deficiencies) has no least-squares T: left out of T_mean, as in "continuous"
    failed = sig & np.isnan(T)
    used = _pairs_for_mean(c0, sig) & ~failed
    if not used.any():
        raise RuntimeError("no deficiency function of this grid decays like phi(t) = 1/(1 + t/T)^k: "
                           "the characteristic time cannot be fitted (refine the grid or run more steps)")
    return IndicialResult(K=K, D=D, T_pairs=T, T_used=used, pressure="stark",
                          T_failed=failed if failed.any() else None, **common)


def _continuous_result(sums, dx, common) -> IndicialResult:
    """The "continuous" scheme (module docstring): Q_k, J_k, samples at t_k, joint fit, first step in D."""
    G_net, G_c = sums["G"] - sums["G_up"], sums["G_c"]
    t, K_inf, exponent = common["t"], common["K_inf"], common["exponent"]
    Q = -G_net / dx                                               # (2, nm, nm, n + 1)
    J = -2.0 * np.diff(G_c, axis=-1, prepend=0.0)
    K = 0.5 * (Q[..., :-1] + Q[..., 1:]) + J[..., 1:] / (2.0 * dx)
    C = K_inf[..., None] - K
    sig = _significant(C[..., 0])
    T = np.full(sig.shape, np.nan)
    if sig.any():  # only the significant pairs are fitted (the others are NaN)
        T[sig] = fit_amplitude_and_time(t, C[sig], exponent, on_failure="nan")[1]
    failed = sig & np.isnan(T)
    used = _pairs_for_mean(C[..., 0], sig) & ~failed
    if not used.any():
        raise RuntimeError("no deficiency function of this grid decays like phi(t) = 1/(1 + t/T)^k: "
                           "the characteristic time cannot be fitted (refine the grid or run more steps)")
    T_mean = float(np.mean(T[used]))
    phi = (1.0 + t / T_mean) ** -float(exponent)
    C0 = C @ phi / (phi @ phi)
    t1 = t[0]
    phi_int = (T_mean * np.log1p(t1 / T_mean) if exponent == 1 else
               T_mean / (exponent - 1.0) * (1.0 - (1.0 + t1 / T_mean) ** (1.0 - exponent)))
    D0 = J[..., 0]
    D = D0 + t1 * Q[..., 0] + 0.5 * J[..., 1] - t1 * K_inf + C0 * phi_int
    return IndicialResult(K=K, D=D, T_pairs=T, T_used=used, C0_fit=C0, D_initial=D0, pressure="continuous",
                          T_failed=failed, **common)


PRESSURES.register(PressureSpec(
    "stark", _stark_result, "Stark's Eqs. 24-26: the marching pressure of the paper (reproduces Tables 1-3)",
    options=(), fitting_convention=FIT_CONVENTION, shifted_origin=True))
PRESSURES.register(PressureSpec(
    "continuous", _continuous_result, "the second-order counterpart of the oscillating solver's continuous "
    "formulation: samples at the true times, C(0) and T fitted together",
    options=(), needs_averages=True,
    fitting_convention=("least squares in C(0) and T of C(t_j) = C(0) phi(t_j), phi(t) = 1/(1 + t/T)^k, "
                        "j = 1..n_steps at the true times t_j = 2 j dx; T_mean is the mean of the per-pair T over "
                        "the pairs (r, m, n) listed in T_pairs_used, C(0) the least-squares amplitude at T_mean; "
                        "D carries the impulse of the first step not carried by C(0) phi(t)")))


def _check_inputs(modes, n_steps, exponent):
    if len(modes) == 0:
        raise ValueError("`modes` must hold at least one mode")
    names = [m.name for m in modes]
    if len(set(names)) != len(names):
        raise ValueError(f"`modes` names must be unique, got {names}")
    if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or n_steps < 2:
        raise ValueError(f"`grid.steps` must be an integer >= 2, got {n_steps!r}")
    if isinstance(exponent, bool) or not isinstance(exponent, (int, np.integer)) or exponent < 1:
        raise ValueError(f"`exponent` must be an integer >= 1, got {exponent!r}")


def _steady(grid, W, w, g_net, symmetry, lu=None, dphi0=None):
    """K(inf) by one direct solve with semi-infinite wake strips; returns (K_inf, residual).

    The steady matrix is W_s = W + S E^T: the semi-infinite strips (S, N x j_s,
    ``kernel.steady_wake_matrix``) add to the trailing-edge columns only (E^T x = x[te]), a
    change of rank j_s. With the LU of W (``lu``; factored here if not given) and W^-1 w
    (``dphi0``), the Sherman-Morrison-Woodbury formula gives

        W_s^-1 w = dphi0 - Z (I + Z[te])^-1 dphi0[te],   Z = W^-1 S,

    i.e. j_s back-substitutions and a j_s x j_s solve instead of a second dense factorization.
    The residual is the true one of this solution against W_s, computed as W x + S x[te] - w
    (W_s is never formed).
    """
    te = grid.trailing_edge
    S = kernel.steady_wake_matrix(grid, symmetry)
    if lu is None:
        lu = lu_factor(W)
    if dphi0 is None:
        dphi0 = lu_solve(lu, w)
    Z = lu_solve(lu, S)
    capacitance = np.eye(S.shape[1]) + Z[te]
    dphi = dphi0 - Z @ np.linalg.solve(capacitance, dphi0[te])
    return -(g_net.T @ dphi) / grid.dx, _low_rank_residual(W, S, te, dphi, w)


def _low_rank_residual(W, S, te, x, b):
    """``_relative_residual`` of W_s = W + S E^T (S added to the columns ``te``) without forming W_s:
    ||W x + S x[te] - b|| / (||W_s||_1 ||x||)."""
    r = W @ x + S @ x[te] - b
    sums = _column_abs_sums(W)
    sums[te] = np.abs(W[:, te] + S).sum(axis=0)        # the trailing-edge columns of W_s
    return float(np.linalg.norm(r) / (float(sums.max(initial=0.0)) * max(np.linalg.norm(x), 1e-300)))


def solve_steady(grid, modes, symmetry: int = 1) -> np.ndarray:
    """Steady limits K^r_mn(inf) alone (no time marching), shape (2, nm, nm).

    The same direct solve as ``solve_indicial``: every wake strip is semi-infinite and carries
    its trailing-edge value; the pressure is Eq. 24 with no time change.
    """
    modes = tuple(modes)
    _check_inputs(modes, 2, 1)
    nm = len(modes)
    w, g, g_up = mode_arrays(grid, modes)
    K_inf, _ = _steady(grid, kernel.wing_matrix(grid, symmetry), w, g - g_up, symmetry)
    return np.stack([K_inf[:, :nm], K_inf[:, nm:]])


def _pairs_for_mean(c0, significant):
    """Pairs averaged into T_mean: r = 2 pairs with a significant C(0), plus the r = 1 pairs
    whose C(0) is not a copy of an r = 2 column (Eq. 29 duplicates would count twice)."""
    used = significant.copy()
    r1, r2 = c0[0], c0[1]
    # copy[n, k]: column n of r = 1 equals column k of r = 2 (np.allclose(..., rtol=1e-9, atol=0))
    copy = np.all(np.abs(r1[:, :, None] - r2[:, None, :]) <= 1e-9 * np.abs(r2[:, None, :]), axis=0)
    used[0][:, copy.any(axis=1)] = False
    return used


def fit_characteristic_time(t, y, exponent: int = 3, max_iter: int = 60, tol: float = 1e-13,
                            on_failure: str = "raise"):
    """Least-squares T of phi(t) = 1/(1 + t/T)^k to normalized deficiency functions.

    Minimizes sum_j (phi(t_j; T) - y_j)^2 for every curve at once by Gauss-Newton in log T. Each
    curve stops at its own first step below the tolerance, so its T does not depend on which other
    curves are fitted with it (fitting a subset gives the same T as fitting all and selecting).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Times [L/U], t >= 0.
    y : ndarray, shape (..., n)
        Normalized deficiency values (1 at t = 0).
    exponent : int
        k.
    on_failure : {"raise", "nan"}
        A curve that has not converged in ``max_iter`` iterations (a deficiency that does not decay
        like phi) raises, or gets T = NaN.

    Returns
    -------
    ndarray, shape (...)
        T [L/U].

    Raises
    ------
    RuntimeError
        If Gauss-Newton has not converged in ``max_iter`` iterations (``on_failure="raise"``).
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    u = np.log(_initial_T(t, y, exponent))
    kappa = float(exponent)
    shape = u.shape
    u, y = u.reshape(-1), y.reshape(-1, t.size)
    active = np.arange(u.size)                       # curves still iterating
    for _ in range(max_iter):
        if active.size == 0:
            return np.exp(u).reshape(shape)
        T = np.exp(u[active])[:, None]
        base = 1.0 + t / T
        r = base ** -kappa - y[active]
        J = kappa * base ** (-kappa - 1.0) * t / T
        step = -np.sum(J * r, axis=-1) / np.maximum(np.sum(J * J, axis=-1), 1e-300)
        step = np.clip(step, -1.0, 1.0)
        u[active] = u[active] + step
        active = active[np.abs(step) >= tol ** 0.5 * 1e-3]
    if active.size == 0:
        return np.exp(u).reshape(shape)
    if on_failure == "nan":
        u[active] = np.nan
        return np.exp(u).reshape(shape)
    raise RuntimeError(f"fit of T did not converge in {max_iter} iterations (last step {np.max(np.abs(step)):.2e})")


def fit_amplitude_and_time(t, y, exponent: int = 3, tol: float = 1e-6, max_iter: int = 200,
                           on_failure: str = "raise"):
    """Least-squares amplitude a and time T of y(t) ~ a phi(t), phi = 1/(1 + t/T)^k, per curve.

    Variable projection: for a given T the best a is (phi . y)/(phi . phi), and the residual
    |y|^2 - (phi . y)^2/(phi . phi) is minimized in log T, first on 49 values of T from
    min(t)/100 to 100 max(t), then by golden-section search between the neighbours of the best one
    (to ``tol`` in log T), and polished by Gauss-Newton steps in (a, log T) that lower the residual
    (``_gauss_newton_polish``).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Times [L/U], t > 0 at least at one sample.
    y : ndarray, shape (..., n)
        Deficiency values.
    exponent : int
        k.
    on_failure : {"raise", "nan"}
        What a curve whose best T lies at an end of the searched range (no interior minimum: the
        curve does not decay like phi, e.g. it rises or changes sign) does: raise, or give NaN for
        its a and T while the other curves are fitted.

    Returns
    -------
    (a, T) : ndarrays, shape (...)
        Amplitude [units of y] and T [L/U].

    Raises
    ------
    RuntimeError
        If a curve has no interior minimum (with ``on_failure="raise"``) or the search has not
        converged in ``max_iter`` iterations.
    """
    if on_failure not in ("raise", "nan"):
        raise ValueError(f"`on_failure` must be 'raise' or 'nan', got {on_failure!r}")
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    kappa = float(exponent)
    positive = t[t > 0]
    lo, hi = np.log(positive.min() / 100.0), np.log(t.max() * 100.0)

    def cost(u):
        phi = (1.0 + t / np.exp(u)[..., None]) ** -kappa
        return -np.sum(phi * y, axis=-1) ** 2 / np.sum(phi * phi, axis=-1)

    grid = np.linspace(lo, hi, 49)
    costs = np.stack([cost(np.full(y.shape[:-1], u)) for u in grid])
    best = np.argmin(costs, axis=0)
    flat = np.all(costs == costs[:1], axis=0)                     # y = 0: any T, amplitude 0
    failed = ((best == 0) | (best == grid.size - 1)) & ~flat
    if on_failure == "raise" and np.any(failed):
        raise RuntimeError("fit of C(0) and T has no interior minimum in "
                           f"T = {np.exp(lo):.3g} ... {np.exp(hi):.3g} L/U")
    best = np.where(failed, grid.size // 2, best)                 # fitted, then set to NaN
    a, b = grid[np.clip(best - 1, 0, None)], grid[np.clip(best + 1, None, grid.size - 1)]
    ratio = (np.sqrt(5.0) - 1.0) / 2.0
    c, d = b - ratio * (b - a), a + ratio * (b - a)
    fc, fd = cost(c), cost(d)
    for _ in range(max_iter):
        if np.all(b - a < tol):
            break
        left = fc < fd                                            # the minimum is in [a, d]
        a, b = np.where(left, a, c), np.where(left, d, b)
        c, d = np.where(left, b - ratio * (b - a), d), np.where(left, c, a + ratio * (b - a))
        fc, fd = cost(c), cost(d)
    else:
        raise RuntimeError(f"fit of C(0) and T did not converge in {max_iter} iterations")
    u = np.where(failed, 0.0, 0.5 * (a + b))
    amp = _projected_amplitude(t, y, u, kappa)
    amp, u = _gauss_newton_polish(t, y, amp, u, kappa, active=~failed & ~flat)
    return np.where(failed, np.nan, amp), np.where(failed, np.nan, np.exp(u))


def _gauss_newton_polish(t, y, amp, u, kappa, active, max_iter: int = 50):
    """Gauss-Newton steps in (a, log T) from the golden-section result, each kept only where it
    lowers the residual; a curve stops when its step in log T is below 1e-12 or is refused (large
    residuals make Gauss-Newton slow: the golden-section value, good to ``tol``, is then kept)."""
    def residual(amp, u):
        return np.sum((amp[..., None] * (1.0 + t / np.exp(u)[..., None]) ** -kappa - y) ** 2, axis=-1)

    active = active.copy()
    cost = residual(amp, u)
    for _ in range(max_iter):
        if not active.any():
            break
        T = np.exp(u)[..., None]
        base = 1.0 + t / T
        phi = base ** -kappa
        J_a, J_u = phi, amp[..., None] * kappa * base ** (-kappa - 1.0) * t / T
        r = amp[..., None] * phi - y
        m11, m12, m22 = (J_a * J_a).sum(-1), (J_a * J_u).sum(-1), (J_u * J_u).sum(-1)
        g1, g2 = (J_a * r).sum(-1), (J_u * r).sum(-1)
        det = m11 * m22 - m12 ** 2
        ok = active & (det > 1e-14 * np.maximum(m11 * m22, 1e-300))
        det = np.where(ok, det, 1.0)
        du = np.where(ok, (m11 * g2 - m12 * g1) / det, 0.0)
        da = np.where(ok, (m22 * g1 - m12 * g2) / det, 0.0)
        trial_amp, trial_u = amp - da, u - du
        trial = residual(trial_amp, trial_u)
        keep = ok & (trial <= cost)
        amp, u, cost = np.where(keep, trial_amp, amp), np.where(keep, trial_u, u), np.where(keep, trial, cost)
        active = keep & (np.abs(du) >= 1e-12)
    return amp, u


def _projected_amplitude(t, y, u, kappa):
    """Best amplitude (phi . y)/(phi . phi) for T = exp(u)."""
    phi = (1.0 + t / np.exp(u)[..., None]) ** -kappa
    return np.sum(phi * y, axis=-1) / np.sum(phi * phi, axis=-1)


def _initial_T(t, y, exponent):
    """T from the time at which y first falls to 1/2: (1 + t/T)^k = 2."""
    below = y <= 0.5
    first = np.where(below.any(axis=-1), np.argmax(below, axis=-1), t.size - 1)
    t_half = np.maximum(t[first], t[1] if t.size > 1 else 1.0)
    return t_half / (2.0 ** (1.0 / exponent) - 1.0)
