"""Figures of the flutter results (results keep their ``.plot()``; nothing here calls ``show``).

* ``sweep``: V-g, V-f, root locus; ``response``: time responses and the s-plane of the inversion;
* ``comparison``: root loci of several aerodynamic models.

Public names are loaded on first use (PEP 562).
"""
from __future__ import annotations

import importlib

#: Public names -> the module that defines them.
_API = {
    "plot_root_loci": "flutter.plots.comparison",
    "plot_response": "flutter.plots.response",
    "plot_splane": "flutter.plots.response",
    "plot_overlay": "flutter.plots.response",
    "plot_vg": "flutter.plots.sweep",
    "plot_vf": "flutter.plots.sweep",
    "plot_locus": "flutter.plots.sweep",
    "PLOTS": "flutter.plots.sweep",
}

__all__ = list(_API)


def __getattr__(name):
    if name in _API:
        return getattr(importlib.import_module(_API[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted([*globals(), *_API])
