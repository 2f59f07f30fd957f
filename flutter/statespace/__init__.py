"""The aeroelastic state-space model of a rational A(p) and the comparison of models (docs/statespace.md).

* ``model``: state matrices, ``control.StateSpace`` objects, all roots at one speed, NEP check;
* ``realization``: the minimal lag realization of a problem's coordinates;
* ``comparison``: roots of several aerodynamic models against speed, root by root.

Public names are loaded on first use (PEP 562).
"""
from __future__ import annotations

import importlib

#: Public names -> the module that defines them.
_API = {
    "ModelRoots": "flutter.statespace.comparison",
    "Comparison": "flutter.statespace.comparison",
    "compare_models": "flutter.statespace.comparison",
    "branch_distance": "flutter.statespace.comparison",
    "ANGLE_BINS": "flutter.statespace.comparison",
    "AxisModel": "flutter.statespace.comparison",
    "StateSpaceMatrices": "flutter.statespace.model",
    "StateSpaceRoots": "flutter.statespace.model",
    "rational_model": "flutter.statespace.model",
    "state_space_matrices": "flutter.statespace.model",
    "aeroelastic_state_space": "flutter.statespace.model",
    "state_space_roots": "flutter.statespace.model",
    "state_matrix_stack": "flutter.statespace.model",
    "signal_names": "flutter.statespace.model",
    "default_flap": "flutter.statespace.model",
    "root_kind": "flutter.statespace.model",
    "ContourCheck": "flutter.statespace.model",
    "contour_check": "flutter.statespace.model",
    "STATE_SPACE_DESCRIPTIONS": "flutter.statespace.model",
    "LAG_PREFIX": "flutter.statespace.model",
}

__all__ = list(_API)


def __getattr__(name):
    if name in _API:
        return getattr(importlib.import_module(_API[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted([*globals(), *_API])
