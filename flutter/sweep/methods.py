"""The flutter methods: a registry of ``FlutterMethodSpec`` (docs/flutter.md, docs/extending.md).

``METHODS`` maps "nonlinear", "k", "pk" and "state_space" to specs whose functions have one
contract: ``method(problem, speeds_m_s, densities_kg_m3, options, progress=None) -> FlutterResult``.
"state_space" (``flutter.sweep.state_space.state_space_sweep``) needs a rational A(p)
(``needs_rational``): a 3-D case selects it with ``flutter.method = "state_space"`` on an
``[aero] transfer`` whose fit returns a rational model. ``register(spec)`` adds a method.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

from aero.registry import Registry, Spec
from flutter.options import FlutterOptions
from flutter.sweep.classical import k_method, pk_method
from flutter.sweep.state_space import state_space_sweep
from flutter.sweep.tracking import nonlinear

__all__ = [
    "COMMON_OPTIONS",
    "METHODS",
    "FlutterMethodSpec",
    "analyze",
    "method_title",
    "register",
    "solver_for",
    "unused_options",
]


#: Fields of ``FlutterOptions`` that every method takes (the pipeline reads them, not the method).
COMMON_OPTIONS = ("method", "modes", "hump_g")
_NONLINEAR = ("g_min", "band_low", "band_high", "stretch", "n_nodes", "sweep_every", "tol", "maxit", "mac_min",
              "max_halvings")

# Time constants of the estimates (flutter.app.budget; measured by benchmarks/budget.py, docs/limits.md).
CONTOUR_BYTES = 400.0            # per contour node and matrix entry (T, dT, Beyn probes) [bytes]
NODE_S = 5e-7                    # per contour node and speed (winding count or sweep) [s / n^2]
SPEED_S = 0.01                   # per speed: Newton on every branch, assignment, steps [s]
BRANCH_BYTES = 600.0             # stored per speed and branch, plus 64 n [bytes]
K_POINT_BYTES = 300.0            # per reduced frequency and matrix entry of the k-method [bytes]
K_POINT_S = 1e-4                 # per reduced frequency [s / n^2]
K_FIXED_S = 0.2                  # k-method per density: the search set-up and the crossings [s]
PK_S = 2e-5                      # per speed, branch and p-k iteration [s / n]
NEWTON_STEP_S = 2e-3             # per speed, branch and Newton step of the sweep beyond the default
                                 # maxit (measured 1.0-1.3e-3 with an unreachable tol, all steps run)
STATE_LAGS = 4                   # lag states per coordinate assumed by the state-space estimate
STATE_SPEED_S = 0.005            # per speed of the state-space sweep: assignment, labels, steps [s]
STATE_EIG_S = 3e-9               # per speed: the eigendecomposition of the state matrix [s / ns^3]


def _speeds(D, V):
    """The fields a speed loop's cost grows with: the speeds, and the densities when there are several
    (100 000 densities were reported as `flight.n_speeds` = 80)."""
    if D == 1:
        return "flight.n_speeds", str(V)
    return "flight.n_speeds x flight.densities_kg_m3", f"{V} x {D} densities"


def _speed_loop(n, D, V):
    return ("speed loop", *_speeds(D, V), D * V * n * (BRANCH_BYTES + 64.0 * n), D * V * SPEED_S)


def _nonlinear_cost(n, D, V, options):
    """SPEED_S covers Newton converging within the default ``maxit``; steps a larger ``maxit``
    allows are counted in full (a root that does not converge takes every one of them)."""
    parts = [("contour sweeps", "flutter.n_nodes", str(options.n_nodes), CONTOUR_BYTES * options.n_nodes * n * n,
              D * V * NODE_S * options.n_nodes * n * n), _speed_loop(n, D, V)]
    extra = options.maxit - FlutterOptions.maxit
    if extra > 0:
        parts.append(("Newton steps", "flutter.maxit", str(options.maxit), 0.0, D * V * n * extra * NEWTON_STEP_S))
    return parts


def _k_cost(n, D, V, options):
    return [("k-method", "flutter.n_k", str(options.n_k), K_POINT_BYTES * options.n_k * n * n,
             D * (K_FIXED_S + K_POINT_S * options.n_k * n * n))]


def _pk_cost(n, D, V, options):
    return [("p-k speed loop", *_speeds(D, V), D * V * n * (BRANCH_BYTES + 64.0 * n),
             D * PK_S * V * n * options.pk_maxit)]


def _state_space_cost(n, D, V, options):
    ns = 2 * n + STATE_LAGS * n
    return [("state-space sweep", *_speeds(D, V), D * V * ns * (BRANCH_BYTES + 16.0 * ns),
             D * V * (STATE_SPEED_S + STATE_EIG_S * ns**3))]


@dataclass(frozen=True)
class FlutterMethodSpec(Spec):
    """A flutter method (``aero.registry.Spec``). ``options``: the fields of ``FlutterOptions`` it
    reads (besides ``COMMON_OPTIONS``; a ``[flutter]`` key it does not read is reported as unused);
    ``needs_rational``: it needs a rational A(p) (a state space, no branch cut); ``title``: how
    the console summary and the report name the method; ``cost(n, D, V, options)``: the resource
    estimate, a list of (step, field, value, bytes, seconds) for n coordinates, D densities and V
    speeds per density (``flutter.app.budget``)."""

    needs_rational: bool = False
    title: str = ""
    cost: object = field(default=None, repr=False)


#: name -> ``FlutterMethodSpec`` (callable as ``METHODS[name](problem, speeds, densities, options)``).
METHODS = Registry("flutter method", FlutterMethodSpec, ValueError, field="`flutter.method`")
for _spec in (
        FlutterMethodSpec("nonlinear", nonlinear, "the nonlinear eigenvalue problem T(s) v = 0 by contour "
                          "integrals and continuation in U (every root in a region, counted)", options=_NONLINEAR,
                          title="nonlinear eigenvalue solution (contour integrals + Newton)", cost=_nonlinear_cost),
        FlutterMethodSpec("k", k_method, "the k-method (V-g): artificial damping on a reduced-frequency grid",
                          options=("k_min", "k_max", "n_k", "mac_min"), cost=_k_cost,
                          title="k-method (V-g; g is the structural damping required for neutral stability)"),
        FlutterMethodSpec("pk", pk_method, "the p-k method (Hassig): A(ik) at the root's frequency, iterated",
                          options=("pk_tol", "pk_maxit"), title="p-k method", cost=_pk_cost),
        FlutterMethodSpec("state_space", state_space_sweep, "every root of a rational A(p) from the "
                          "eigenvalues of its state space (lag roots included)", options=("mac_min", "max_halvings"),
                          needs_rational=True, cost=_state_space_cost,
                          title="state space of the rational A(p) (every root, lag roots included)")):
    METHODS.register(_spec)


def unused_options(method: str, given) -> list:
    """The ``FlutterOptions`` fields among ``given`` that ``method`` does not read (sorted)."""
    spec = METHODS.spec(method)
    return sorted(k for k in given if k not in COMMON_OPTIONS and k not in spec.options)


def register(spec: FlutterMethodSpec, replace: bool = False) -> FlutterMethodSpec:
    """Add a flutter method to ``METHODS`` at run time; returns the spec."""
    return METHODS.register(spec, replace=replace)


def _rational(aero) -> bool:
    from aero.rational import is_rational

    return is_rational(aero)


def solver_for(aero) -> str:
    """The method a comparison of models solves ``aero`` with: the first registered method that
    needs a rational model when ``aero`` is rational (all roots at once), else "nonlinear"."""
    if _rational(aero):
        return next(n for n, s in METHODS.items() if s.needs_rational)
    return "nonlinear"


def analyze(problem, speeds_m_s, densities_kg_m3, options: FlutterOptions | None = None, progress=None):
    """Run ``options.method`` of ``METHODS`` (unknown names are rejected with the valid list; a
    method that ``needs_rational`` is refused for a model with a branch cut)."""
    options = options or FlutterOptions()
    spec = METHODS.spec(options.method)
    if spec.needs_rational and not _rational(problem.aero):
        raise ValueError(f"`flutter.method` = {options.method!r} needs a rational A(p) "
                         "(the case's A(p) has a branch cut); choose a rational `aero.transfer`")
    result = spec.func(problem, speeds_m_s, densities_kg_m3, options, progress=progress)
    return replace(result, method_title=method_title(options.method))


def method_title(name: str) -> str:
    """The spec's ``title`` (else its summary, else the name) for prose."""
    spec = METHODS.get(name)
    return (spec.title or spec.summary) if spec is not None else name
