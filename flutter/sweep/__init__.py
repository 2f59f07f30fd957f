"""Roots of the flutter equation against airspeed (docs/flutter.md, docs/statespace.md).

* ``tracking``: the nonlinear method (contour integrals + Newton, tracked), crossings, ``analyze``;
* ``classical``: the k and p-k methods;
* ``state_space``: all roots of a rational model from its state matrix;
* ``region``: the s-plane search region; ``roots``: naming, MAC, crossings, humps;
* ``result``: ``FlutterResult``, ``Branch``, ``Crossing`` and their ``.plot()``.

Public names are loaded on first use (PEP 562).
"""
from __future__ import annotations

import importlib

#: Public names -> the module that defines them.
_API = {
    "k_method": "flutter.sweep.classical",
    "pk_method": "flutter.sweep.classical",
    "k_eigen": "flutter.sweep.classical",
    "pk_roots": "flutter.sweep.classical",
    "K_METHOD_DESCRIPTIONS": "flutter.sweep.classical",
    "PK_METHOD_DESCRIPTIONS": "flutter.sweep.classical",
    "SearchRegion": "flutter.sweep.region",
    "MappedProblem": "flutter.sweep.region",
    "region_for": "flutter.sweep.region",
    "Branch": "flutter.sweep.result",
    "Crossing": "flutter.sweep.result",
    "Hump": "flutter.sweep.result",
    "CountCheck": "flutter.sweep.result",
    "FlutterResult": "flutter.sweep.result",
    "merge": "flutter.sweep.result",
    "mac_matrix": "flutter.sweep.roots",
    "participation": "flutter.sweep.roots",
    "energy_fractions": "flutter.sweep.roots",
    "natural_fractions": "flutter.sweep.roots",
    "coordinates_are_natural": "flutter.sweep.roots",
    "branch_label": "flutter.sweep.roots",
    "describe": "flutter.sweep.roots",
    "name_roots": "flutter.sweep.roots",
    "natural_frequencies": "flutter.sweep.roots",
    "divergence_points": "flutter.sweep.roots",
    "real_root_near_zero": "flutter.sweep.roots",
    "find_humps": "flutter.sweep.roots",
    "sign_changes": "flutter.sweep.roots",
    "check_speeds": "flutter.sweep.roots",
    "check_densities": "flutter.sweep.roots",
    "divergence_crossings": "flutter.sweep.roots",
    "state_space_sweep": "flutter.sweep.state_space",
    "METHODS": "flutter.sweep.methods",
    "FlutterMethodSpec": "flutter.sweep.methods",
    "analyze": "flutter.sweep.methods",
    "nonlinear": "flutter.sweep.tracking",
    "default_region": "flutter.sweep.tracking",
    "contour_roots": "flutter.sweep.tracking",
    "refine_crossing": "flutter.sweep.tracking",
    "count_roots": "flutter.sweep.tracking",
    "poles_inside": "flutter.sweep.tracking",
    "NONLINEAR_METHOD_DESCRIPTIONS": "flutter.sweep.tracking",
}

__all__ = list(_API)


def __getattr__(name):
    if name in _API:
        return getattr(importlib.import_module(_API[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted([*globals(), *_API])
