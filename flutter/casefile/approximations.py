"""The ``[approximations]`` table of a case file -> ``ApproximationOptions`` (docs/cases.md).

Rational approximations of A(p) (``aero.rational``), their state-space roots against speed and the
comparison with the phi model (``flutter-analysis rfa``, ``run``). Every key is optional::

    [approximations]
    methods = ["jones", "roger", "minimum_state", "phi_frequency"]   # registry names (aero.rational.FITS)
    n_lags = 4               # lag terms (roger), lag states (minimum_state), exponentials (jones fit)
    lags = [0.1, 0.4, 1.0]   # given beta_j > 0 [U/L] instead of optimized ones (length = n_lags)
    k_min = 0.01             # reduced-frequency range of the fits, k_min < k_max
    k_max = 2.0
    n_k = 24                 # fit grid (geometric); phi_frequency uses 6 values of k
    source = "oscillating"   # what is fitted: "phi", "oscillating" (3-D) or "theodorsen" (2-D)
    coefficients = "rt_jones"  # jones in 2-D: "rt_jones", "wp_jones" or "fit" (Wagner)

Parsed after ``[aero]`` (2-D or 3-D decides the allowed ``source`` and ``coefficients``).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

from aero.rational import FITS, JONES_COEFFICIENTS

from .aero import TWO_D_MODELS
from .validate import Table

SOURCES = ("phi", "oscillating", "theodorsen")


@dataclass(frozen=True)
class ApproximationOptions:
    """Options of the rational approximations (module docstring).

    methods : tuple of registry names of ``aero.rational.FITS`` (read when a table is parsed)
    n_lags : int, lag terms / states / exponentials
    lags : tuple of float or None, given beta_j [U/L]
    k_min, k_max : float, reduced frequencies of the fits [U/L]
    n_k : int, k values of the roger and minimum_state fits
    source : "phi", "oscillating" or "theodorsen"
    coefficients : None or "rt_jones", "wp_jones", "fit" (jones, 2-D)
    two_dimensional : bool (from [aero])
    """

    methods: tuple = ("jones", "roger", "minimum_state", "phi_frequency")
    n_lags: int = 4
    lags: tuple | None = None
    k_min: float = 0.01
    k_max: float = 2.0
    n_k: int = 24
    source: str = "oscillating"
    coefficients: str | None = None
    two_dimensional: bool = False

    def to_dict(self) -> dict:
        d = asdict(self)
        d["methods"] = list(self.methods)
        d["lags"] = None if self.lags is None else list(self.lags)
        return d


def _methods(t: Table):
    raw = t.raw("methods", list(ApproximationOptions.methods))
    valid = ", ".join(FITS)
    if not isinstance(raw, list) or not raw or not all(isinstance(m, str) for m in raw):
        raise t.error("methods", f"must be a non-empty list of method names, valid: {valid}")
    unknown = [m for m in raw if m not in FITS]
    if unknown:
        raise t.error("methods", f"names unknown method {unknown[0]!r}; valid: {valid}")
    t.check_distinct("methods", raw, "a method")
    return tuple(raw)


def _lags(t: Table, n_lags_given, n_lags):
    if not t.has("lags"):
        t.raw("lags", None)
        return None, n_lags
    raw = t.raw("lags")
    if not isinstance(raw, list) or not raw:
        raise t.error("lags", f"must be a non-empty list of numbers > 0 [U/L], got {raw!r}")
    for v in raw:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0 or v == float("inf"):
            raise t.error("lags", f"must hold lags > 0 [U/L] (poles -beta), got {v!r}")
        t.check_range("lags", float(v))
    t.check_distinct("lags", raw, "a lag")   # a repeated lag is a second, identical lag state and root
    if n_lags_given and len(raw) != n_lags:
        raise t.error("lags", f"must hold `approximations.n_lags` = {n_lags} values, got {len(raw)}")
    return tuple(float(v) for v in raw), len(raw)


def parse_approximations(t: Table, partial: dict) -> ApproximationOptions:
    """Validate ``[approximations]`` (module docstring) -> ApproximationOptions."""
    aero = partial.get("aero")
    two_d = aero is not None and aero.model in TWO_D_MODELS
    d = ApproximationOptions()
    methods = _methods(t)
    n_given = t.has("n_lags")
    n_lags = t.integer("n_lags", d.n_lags, low=0)
    lags, n_lags = _lags(t, n_given, n_lags)
    if n_lags < 1:
        need = [m for m in methods if FITS[m].needs_lags]
        if need:
            raise t.error("n_lags", f"must be >= 1 (or give `approximations.lags`): {need[0]} needs lags")
    k_min = t.number("k_min", d.k_min, low=0, low_open=True)
    k_max = t.number("k_max", d.k_max, low=0, low_open=True)
    if not k_min < k_max:
        raise t.error("k_min", f"must be < `approximations.k_max` = {k_max}, got {k_min}")
    n_k = t.integer("n_k", d.n_k, low=4)
    source = t.string("source", "theodorsen" if two_d else "oscillating", choices=SOURCES)
    if two_d and source == "oscillating":
        raise t.error("source", "'oscillating' needs a 3-D [planform]; a 2-D section fits 'theodorsen' or 'phi'")
    if not two_d and source == "theodorsen":
        raise t.error("source", "'theodorsen' is the exact 2-D function; a 3-D wing fits 'oscillating' or 'phi'")
    coefficients = t.string("coefficients", None, choices=tuple(JONES_COEFFICIENTS))
    if coefficients is not None and not two_d:
        raise t.error("coefficients", "are Wagner-function approximations for a 2-D typical section only; "
                                      "a 3-D jones fit uses the indicial solver's deficiencies")
    takes = [m for m in FITS if "coefficients" in FITS[m].options]
    if coefficients is not None and not any(m in methods for m in takes):
        raise t.error("coefficients", f"are used by the {' or '.join(f'`{m}`' for m in takes)} method only: "
                                      "add it to `approximations.methods`")
    need = [m for m in methods if m in takes]
    if need and coefficients is None and n_lags < 1:
        raise t.error("n_lags", f"must be >= 1 for a {need[0]} fit (or give `approximations.coefficients`)")
    t.finish()
    return ApproximationOptions(methods=methods, n_lags=n_lags, lags=lags, k_min=k_min, k_max=k_max, n_k=n_k,
                                source=source, coefficients=coefficients, two_dimensional=two_d)
