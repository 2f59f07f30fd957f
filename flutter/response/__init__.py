"""Time responses by Laplace inversion (docs/response.md).

* ``inversion``: ``response``, the inversion methods (Bromwich line, residues + contour, rational
  residues, state space, time marching), ``ResponseResult``;
* ``contours``: the inversion contours (parabola, hyperbola, Talbot) and their parameters;
* ``inputs``: excitations (gusts, flap motions, initial conditions);
* ``march``: time marching with the indicial or rational aerodynamics.

Public names are loaded on first use (PEP 562).
"""
from __future__ import annotations

import importlib

#: Public names -> the module that defines them.
_API = {
    "CONTOURS": "flutter.response.contours",
    "InversionContour": "flutter.response.contours",
    "ClosedContour": "flutter.response.contours",
    "choose_contour": "flutter.response.contours",
    "closed_contour": "flutter.response.contours",
    "ContourChoiceError": "flutter.response.contours",
    "Excitation": "flutter.response.inputs",
    "INPUTS": "flutter.response.inputs",
    "CONTROL_SHAPES": "flutter.response.inputs",
    "BaseSignal": "flutter.response.inputs",
    "ResponseInputError": "flutter.response.inputs",
    "ResponseError": "flutter.response.inversion",
    "ResponseSystem": "flutter.response.inversion",
    "ResponseResult": "flutter.response.inversion",
    "BromwichLine": "flutter.response.inversion",
    "Roots": "flutter.response.inversion",
    "METHODS": "flutter.response.inversion",
    "InversionSpec": "flutter.response.inversion",
    "register_method": "flutter.response.inversion",
    "ContourSpec": "flutter.response.contours",
    "register_contour": "flutter.response.contours",
    "response": "flutter.response.inversion",
    "response_system": "flutter.response.inversion",
    "find_roots": "flutter.response.inversion",
    "lag_poles": "flutter.response.inversion",
    "TimeDomainAero": "flutter.response.march",
    "time_domain_aero": "flutter.response.march",
    "raw_indicial_aero": "flutter.response.march",
    "march": "flutter.response.march",
    "wagner_rate": "flutter.response.march",
    "MarchError": "flutter.response.march",
}

__all__ = list(_API)


def __getattr__(name):
    if name in _API:
        return getattr(importlib.import_module(_API[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted([*globals(), *_API])
