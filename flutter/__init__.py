"""Flutter analysis: the flutter equation T(s; U, rho) q = 0 and its analyses.

Sub-packages, each importing only those below it::

    flutter.app        CLI, commands, the run pipeline, report, atomic output
    flutter.casefile   TOML case file -> frozen Case (one module per section)
    flutter            the analyses: problem, tracking against speed, k and p-k methods,
                       results and their plots, options, the search region
    flutter.nep        generic nonlinear eigenvalue solvers (no aerodynamics)

``aero`` and ``structures`` sit below ``flutter``. Importing ``flutter`` imports nothing else:
the names of ``__all__`` are loaded on first use (PEP 562), so ``import flutter.nep`` stands
alone.

Deprecated import paths of earlier versions (``flutter.case``, ``flutter.cli``,
``flutter.pipeline``, ``flutter.nep_beyn``, ...) still resolve to the modules that replaced
them (``_DEPRECATED``), with a DeprecationWarning.
"""
from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import warnings
from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("flutter-analysis")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

#: Public names -> the module that defines them (imported on first access).
_API = {
    "FlutterProblem": "flutter.problem", "problem_from_models": "flutter.problem",
    "reference_area_m2": "flutter.problem",
    "FlutterOptions": "flutter.options",
    "analyze": "flutter.tracking", "nonlinear": "flutter.tracking", "METHODS": "flutter.tracking",
    "k_method": "flutter.classical", "pk_method": "flutter.classical",
    "FlutterResult": "flutter.result", "Branch": "flutter.result", "Crossing": "flutter.result",
    "SearchRegion": "flutter.region", "region_for": "flutter.region",
    "load_case": "flutter.casefile", "Case": "flutter.casefile", "CaseError": "flutter.casefile",
}

__all__ = ["__version__", *_API]

#: Old module paths -> their new homes.
_DEPRECATED = {
    "flutter.case": "flutter.casefile",
    "flutter.case_structure": "flutter.casefile.structure",
    "flutter.case_flutter": "flutter.casefile.flutter",
    "flutter.validate": "flutter.casefile.validate",
    "flutter.cli": "flutter.app.cli",
    "flutter.commands": "flutter.app.commands",
    "flutter.pipeline": "flutter.app.pipeline",
    "flutter.report": "flutter.app.report",
    "flutter.report_flutter": "flutter.app.report_flutter",
    "flutter.output": "flutter.app.output",
    "flutter.nep_beyn": "flutter.nep.moments",
    "flutter.nep_contour": "flutter.nep.contours",
    "flutter.nep_newton": "flutter.nep.bordered",
    "flutter.nep_plots": "flutter.nep.plots",
}


def __getattr__(name):
    if name in _API:
        return getattr(importlib.import_module(_API[name]), name)
    if f"{__name__}.{name}" in _DEPRECATED:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted([*globals(), *_API])


class _DeprecatedPaths(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Resolves an old module path to the module that replaced it (the same module object)."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname in _DEPRECATED:
            return importlib.util.spec_from_loader(fullname, self)
        return None

    def create_module(self, spec):
        new = _DEPRECATED[spec.name]
        warnings.warn(f"`{spec.name}` is deprecated; import `{new}`", DeprecationWarning, stacklevel=2)
        return importlib.import_module(new)

    def exec_module(self, module):
        pass


if not any(isinstance(f, _DeprecatedPaths) for f in sys.meta_path):
    sys.meta_path.append(_DeprecatedPaths())
