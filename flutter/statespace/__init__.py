"""The aeroelastic state-space model of a rational A(p) and the comparison of models (docs/statespace.md).

* ``model``: state matrices, ``control.StateSpace`` objects, all roots at one speed, NEP check;
* ``comparison``: roots of several aerodynamic models against speed, root by root.

The public names are those of the modules' ``__all__``, loaded on first use (``flutter._exports``).
"""
from flutter._exports import lazy_package

__getattr__, __dir__ = lazy_package(__name__, ("model", "comparison"))
