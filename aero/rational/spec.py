"""The spec of a fit form (``FitSpec``): what an entry of ``aero.rational.FITS`` is.

A fit form is one file of ``aero/rational/`` with its function ``f(source, *, options...)`` and a
``SPEC = FitSpec(...)`` beside it; ``aero.rational`` registers the built-in ones, and
``aero.rational.register(spec)`` adds one at run time (docs/extending.md).
"""
from __future__ import annotations

from dataclasses import dataclass

from ..registry import Spec

__all__ = ["FitSpec"]


@dataclass(frozen=True)
class FitSpec(Spec):
    """A fit form of A(p) (``aero.registry.Spec`` plus the flags below).

    Attributes
    ----------
    returns_rational : bool
        The fit returns a ``RationalModel`` (lag poles, a state space); else a model with a
        branch cut (solved by the nonlinear eigenvalue solver).
    needs_lags : bool
        ``n_lags`` must be >= 1 (or ``lags`` given) in an ``[approximations]`` table.
    transfer : bool
        Selectable as ``[aero] transfer`` of a 3-D case (fitted to the oscillating solver with
        4 lags, ``flutter.app.pipeline.frequency_fit``).
    fits_indicial : bool
        A 3-D case fits the indicial run's deficiencies (``aero.indicial.IndicialResult``)
        rather than samples of A(ik).
    case_options : callable or None
        ``f(common: dict) -> dict``: this fit's options from the option set of an
        ``[approximations]`` table (keys n_lags, lags, k_min, k_max, n_k or k_fit, coefficients,
        phi_exponent, two_dimensional). None: the common options this fit takes (``options``).
    """

    returns_rational: bool = True
    needs_lags: bool = False
    transfer: bool = False
    fits_indicial: bool = False
    case_options: object = None

    def options_from(self, common: dict) -> dict:
        """This fit's options out of a table's common option set (``case_options``)."""
        if self.case_options is not None:
            return dict(self.case_options(dict(common)))
        return {k: v for k, v in common.items() if k in self.options}
