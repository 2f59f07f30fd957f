"""Registries of specs: a name -> a small frozen spec that says what the entry is (docs/extending.md).

Modelled on ``scipy.integrate.solve_ivp``'s ``METHODS`` of ``OdeSolver`` classes. Every registry of
the project (the fits of ``aero.rational``, the pressure schemes of ``aero.indicial``, the
inversion methods and contours of ``flutter.response``, the flutter methods of ``flutter.sweep``,
the structural models of ``flutter.casefile.structure``) is a ``Registry`` of frozen dataclasses
derived from ``Spec``:

* ``name``: the registry key (what a case file or the command line names);
* ``func``: the callable (a spec is callable too: ``spec(...)`` is ``spec.func(...)``);
* ``summary``: one line, used by the report's prose and ``--help``;
* ``options``: the keyword options the entry takes, derived from the keyword-only parameters
  of ``func`` when not declared;
* flags particular to the registry (``returns_rational``, ``needs_lags``, ``needs_rational``, ...).

Options are checked as ``solve_ivp`` does (``Registry.options_for``): a name that no entry of the
registry takes raises the registry's error (a ``ValueError`` subclass naming the option and the
valid ones); a name the chosen entry does not take is dropped with an ``UnusedOptionWarning``.

``Registry.register(spec)`` adds an entry at run time (a test, a plug-in); ``unregister(name)``
removes it. Everything that validates or lists names (case files, the command line's choices,
the resource estimate, the report) reads the live registry when it is used.
"""
from __future__ import annotations

import inspect
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field

__all__ = ["Spec", "Registry", "UnusedOptionWarning", "keyword_options"]


class UnusedOptionWarning(UserWarning):
    """An option the chosen registry entry does not take (it was dropped)."""


def keyword_options(func) -> tuple:
    """The keyword-only parameter names of ``func`` (its options), in signature order."""
    return tuple(name for name, p in inspect.signature(func).parameters.items() if p.kind == p.KEYWORD_ONLY)


@dataclass(frozen=True)
class Spec:
    """One registry entry (module docstring). ``options=None`` derives them from ``func``."""

    name: str
    func: object = field(repr=False)
    summary: str = ""
    options: tuple = None

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"`name` of a spec must be a non-empty string, got {self.name!r}")
        if not callable(self.func):
            raise ValueError(f"`func` of spec {self.name!r} must be callable, got {self.func!r}")
        opts = keyword_options(self.func) if self.options is None else tuple(self.options)
        object.__setattr__(self, "options", opts)

    def __call__(self, *args, **kwargs):
        return self.func(*args, **kwargs)


class Registry(Mapping):
    """name -> spec, in registration order (module docstring).

    Parameters
    ----------
    what : str
        What an entry is, for messages ("fit", "inversion method", ...).
    spec_type : type
        The spec class entries must be instances of.
    error : type
        The ValueError subclass raised for unknown names and options.
    field : str
        The field named in messages (e.g. "`method`").
    """

    def __init__(self, what: str, spec_type=Spec, error=ValueError, field: str = "`method`"):
        self.what, self.spec_type, self.error, self.field = what, spec_type, error, field
        self._specs = {}

    # -- Mapping
    def __getitem__(self, name):
        try:
            return self._specs[name]
        except (KeyError, TypeError):
            raise KeyError(name) from None

    def __iter__(self):
        return iter(self._specs)

    def __len__(self):
        return len(self._specs)

    def __repr__(self):
        return f"Registry({self.what!r}: {', '.join(self._specs)})"

    # -- changes
    def register(self, spec, replace: bool = False):
        """Add ``spec`` (an instance of ``spec_type``); an existing name needs ``replace=True``. Returns spec."""
        if not isinstance(spec, self.spec_type):
            raise TypeError(f"a {self.what} spec must be a {self.spec_type.__name__}, got {type(spec).__name__}")
        if spec.name in self._specs and not replace:
            raise ValueError(f"{self.what} {spec.name!r} is registered already (give replace=True)")
        self._specs[spec.name] = spec
        return spec

    def unregister(self, name: str):
        """Remove ``name``; returns its spec."""
        return self._specs.pop(name)

    def snapshot(self) -> dict:
        """The entries as a dict (``restore`` puts them back): for tests that register entries."""
        return dict(self._specs)

    def restore(self, snapshot: dict):
        self._specs = dict(snapshot)

    # -- queries
    def names(self, **flags) -> tuple:
        """Names whose spec has every given flag value, e.g. ``names(returns_rational=True)``."""
        return tuple(n for n, s in self._specs.items() if all(getattr(s, k) == v for k, v in flags.items()))

    def spec(self, name):
        """The spec of ``name``; unknown names raise ``error`` listing the valid ones."""
        if name not in self._specs:
            raise self.error(f"{self.field} must be one of {', '.join(self._specs)}, got {name!r}")
        return self._specs[name]

    def all_options(self) -> tuple:
        """Every option some entry takes, sorted."""
        return tuple(sorted(set().union(*(s.options for s in self._specs.values()))))

    def options_for(self, name, options: dict, stacklevel: int = 3) -> dict:
        """``options`` checked for entry ``name`` (module docstring): unknown to every entry ->
        ``error``; not taken by ``name`` -> ``UnusedOptionWarning`` and dropped. Returns the rest."""
        spec = self.spec(name)
        known = set(self.all_options())
        unknown = sorted(set(options) - known)
        if unknown:
            raise self.error(f"unknown {self.what} option(s) {', '.join(map(repr, unknown))}; "
                             f"valid: {', '.join(sorted(known))}")
        unused = [k for k in options if k not in spec.options]
        if unused:
            warnings.warn(f"{self.what} {name!r} does not use option(s) {', '.join(map(repr, unused))} "
                          f"(it takes: {', '.join(spec.options) or 'none'}); ignored",
                          UnusedOptionWarning, stacklevel=stacklevel)
        return {k: v for k, v in options.items() if k in spec.options}

    def only_own(self, name, options: dict) -> dict:
        """The subset of ``options`` that entry ``name`` takes (for callers that drive several
        entries with one option set: nothing is passed that the entry does not take)."""
        own = self.spec(name).options
        return {k: v for k, v in options.items() if k in own}
