"""The flutter methods: a registry of ``FlutterMethodSpec`` (docs/flutter.md, docs/extending.md).

``METHODS`` maps "nonlinear", "k", "pk" and "state_space" to specs whose functions have one
contract: ``method(problem, speeds_m_s, densities_kg_m3, options, progress=None) -> FlutterResult``.
"state_space" (``flutter.sweep.state_space.state_space_sweep``) needs a rational A(p)
(``needs_rational``): a 3-D case selects it with ``flutter.method = "state_space"`` on an
``[aero] transfer`` whose fit returns a rational model. ``register(spec)`` adds a method.
"""
from __future__ import annotations

from dataclasses import dataclass

from aero.registry import Registry, Spec
from flutter.options import FlutterOptions
from flutter.sweep.classical import k_method, pk_method
from flutter.sweep.state_space import state_space_sweep
from flutter.sweep.tracking import nonlinear

__all__ = ["FlutterMethodSpec", "METHODS", "register", "analyze", "solver_for", "method_title"]


@dataclass(frozen=True)
class FlutterMethodSpec(Spec):
    """A flutter method (``aero.registry.Spec``). Its options are fields of ``FlutterOptions``
    (one object, not keywords: ``options`` is empty unless declared); ``needs_rational``: it
    needs a rational A(p) (a state space, no branch cut); ``title``: how the console summary and
    the report name the method."""

    needs_rational: bool = False
    title: str = ""


#: name -> ``FlutterMethodSpec`` (callable as ``METHODS[name](problem, speeds, densities, options)``).
METHODS = Registry("flutter method", FlutterMethodSpec, ValueError, field="`flutter.method`")
for _spec in (
        FlutterMethodSpec("nonlinear", nonlinear, "the nonlinear eigenvalue problem T(s) v = 0 by contour "
                          "integrals and continuation in U (every root in a region, counted)", options=(),
                          title="nonlinear eigenvalue solution (contour integrals + Newton)"),
        FlutterMethodSpec("k", k_method, "the k-method (V-g): artificial damping on a reduced-frequency grid",
                          options=(), title="k-method (V-g; g is the structural damping required for neutral stability)"),
        FlutterMethodSpec("pk", pk_method, "the p-k method (Hassig): A(ik) at the root's frequency, iterated",
                          options=(), title="p-k method"),
        FlutterMethodSpec("state_space", state_space_sweep, "every root of a rational A(p) from the "
                          "eigenvalues of its state space (lag roots included)", options=(),
                          needs_rational=True, title="state space of the rational A(p) (every root, lag roots included)")):
    METHODS.register(_spec)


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
                         f"(got {type(problem.aero).__name__}); choose a rational `aero.transfer`")
    return spec.func(problem, speeds_m_s, densities_kg_m3, options, progress=progress)


def method_title(name: str) -> str:
    """The spec's ``title`` (else its summary, else the name) for prose."""
    spec = METHODS.get(name)
    return (spec.title or spec.summary) if spec is not None else name
