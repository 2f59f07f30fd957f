"""The public names of a package of rooms: the ``__all__`` of its modules, imported on first use.

``__getattr__, __dir__ = lazy_package(__name__, modules)`` in a package's ``__init__`` (PEP 562)
makes every name of each listed module's ``__all__`` an attribute of the package, the first
module in the list winning where two define one; the package's own ``__all__`` is their union,
built when asked for. Importing the package imports none of its modules.
"""
from __future__ import annotations

import importlib

__all__ = ["lazy_names", "lazy_package"]


def lazy_package(package: str, modules: tuple):
    """(``__getattr__``, ``__dir__``) for ``package`` exporting the ``__all__`` of ``modules``."""

    def _modules():
        return [importlib.import_module(f"{package}.{m}") for m in modules]

    def names():
        return list(dict.fromkeys(n for mod in _modules() for n in mod.__all__))

    def __getattr__(name):
        if name == "__all__":
            return names()
        if not name.startswith("__"):
            for mod in _modules():
                if name in mod.__all__:
                    return getattr(mod, name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__():
        return sorted({*names(), "__all__"})

    return __getattr__, __dir__


def lazy_names(package: str, api: dict):
    """(``__getattr__``, ``__dir__``) for ``package`` exporting ``api``: public name -> module.

    A name of ``api`` is imported from its module on first access (PEP 562), so importing the
    package costs only its own ``__init__``; an attribute that names a sub-module (``aero.indicial``
    after ``import aero``) imports that sub-module, as an eager ``__init__`` used to.
    """

    def __getattr__(name):
        if name in api:
            return getattr(importlib.import_module(api[name]), name)
        if not name.startswith("__"):
            try:
                return importlib.import_module(f"{package}.{name}")
            except ModuleNotFoundError as exc:
                if exc.name != f"{package}.{name}":
                    raise
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__():
        return sorted({*vars(importlib.import_module(package)), *api})

    return __getattr__, __dir__
