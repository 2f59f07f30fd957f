"""The ``[flutter]`` table of a case file -> ``FlutterOptions`` (docs/flutter.md, docs/cases.md).

Every key is optional::

    [flutter]
    method = "nonlinear"        # "nonlinear" (default), "k", "pk" or "state_space" (a rational aero.transfer)
    modes = ["plunge", "pitch"] # subset of the structural modes (default: all)
    g_min = -2.0                # search region: damping g down to g_min ...
    band_low = 0.2              # ... for |s| in [band_low w_min, band_high w_max]
    band_high = 3.0
    stretch = 1.5               # zeta-ellipse semi-axis / half band (flutter.sweep.region)
    n_nodes = 128               # contour nodes (Beyn and winding count)
    sweep_every = 20            # full contour sweep every this many speeds
    tol = 1e-12                 # Newton relative residual
    mac_min = 0.8               # smallest MAC of an accepted assignment
    max_halvings = 12           # speed-step halvings before a flagged acceptance
    hump_g = -0.05              # damping maxima in (hump_g, 0) are reported as humps
    k_min = 0.01                # k-method reduced-frequency range (default: from band and speeds)
    k_max = 5.0
    n_k = 400
    pk_tol = 1e-11              # p-k convergence on k
    pk_maxit = 60

Parsed by the loader after ``[structure]``, whose mode names the ``modes`` subset is checked
against (``flutter.modes`` names the field in the error).
"""
from __future__ import annotations

from dataclasses import replace

from aero.rational import FITS
from flutter.options import FlutterOptions
from .validate import CaseError, Table


def method_names() -> tuple:
    """The choices of ``flutter.method``: the live registry ``flutter.sweep.methods.METHODS``."""
    from flutter.sweep.methods import METHODS

    return tuple(METHODS)


def check_method(method, aero, error):
    """A method whose spec ``needs_rational`` needs a 3-D ``aero.transfer`` whose fit returns a
    rational model; ``error(message)`` makes the exception."""
    from flutter.sweep.methods import METHODS

    from .aero import AXIS_METHODS, TABULATED

    transfer = getattr(aero, "transfer", None)
    if transfer == TABULATED and method not in AXIS_METHODS:
        raise error(f"= {method!r} needs A(p) off the imaginary axis, which `aero.transfer` = 'tabulated' does not "
                    f"have: use one of {', '.join(AXIS_METHODS)} or a fit (`aero.transfer` = 'roger', ...)")
    if not METHODS[method].needs_rational:
        return
    if transfer in FITS and FITS[transfer].returns_rational:
        return
    rational = ", ".join(n for n in FITS.names(returns_rational=True) if FITS[n].transfer)
    raise error(f"= {method!r} needs a rational A(p): set `aero.transfer` to one of {rational} "
                f"(a 3-D case), got {transfer!r}")


def parse_flutter(t: Table, partial: dict) -> FlutterOptions:
    """Validate ``[flutter]`` (module docstring) -> FlutterOptions."""
    d = FlutterOptions()
    from .aero import TABULATED

    default = "pk" if getattr(partial.get("aero"), "transfer", None) == TABULATED else d.method
    method = t.string("method", default, choices=method_names())
    check_method(method, partial.get("aero"), lambda msg: t.error("method", msg))
    modes = _modes(t, partial)
    g_min = t.number("g_min", d.g_min, high=0, high_open=True)
    band_low = t.number("band_low", d.band_low, low=0, low_open=True, high=1)
    band_high = t.number("band_high", d.band_high, low=1)
    stretch = t.number("stretch", d.stretch, low=1, low_open=True)
    opts = FlutterOptions(
        method=method, modes=modes, g_min=g_min, band_low=band_low, band_high=band_high, stretch=stretch,
        n_nodes=t.integer("n_nodes", d.n_nodes, low=16), sweep_every=t.integer("sweep_every", d.sweep_every, low=0),
        tol=t.number("tol", d.tol, low=0, low_open=True, high=1e-10), maxit=t.integer("maxit", d.maxit, low=2),
        mac_min=t.number("mac_min", d.mac_min, low=0, high=1), max_halvings=t.integer("max_halvings", d.max_halvings,
                                                                                      low=0, high=40),
        hump_g=t.number("hump_g", d.hump_g, high=0, high_open=True),
        k_min=t.number("k_min", None, low=0, low_open=True), k_max=t.number("k_max", None, low=0, low_open=True),
        n_k=t.integer("n_k", d.n_k, low=10), pk_tol=t.number("pk_tol", d.pk_tol, low=0, low_open=True, high=1e-6),
        pk_maxit=t.integer("pk_maxit", d.pk_maxit, low=2))
    if opts.k_min is not None and opts.k_max is not None and not opts.k_min < opts.k_max:
        raise t.error("k_min", f"must be < `flutter.k_max` = {opts.k_max}, got {opts.k_min}")
    _check_region(t, opts)
    t.finish()
    return replace(opts, given=frozenset(k for k in t.data if isinstance(k, str)))


def _modes(t: Table, partial):
    if not t.has("modes"):
        t.raw("modes", None)
        return None
    raw = t.raw("modes")
    if not isinstance(raw, list) or not raw or not all(isinstance(m, str) and m for m in raw):
        raise t.error("modes", f"must be a non-empty list of mode names, got {raw!r}")
    t.check_distinct("modes", raw, "a mode")
    known = structural_mode_names(partial)
    if known is not None:
        unknown = [m for m in raw if m not in known]
        if unknown:
            raise t.error("modes", f"names unknown mode(s) {', '.join(map(repr, unknown))}; "
                                   f"valid: {', '.join(known)}")
    return tuple(raw)


def structural_mode_names(partial):
    """Mode names of the case's structure (or explicit [[modes]]), None when not known yet."""
    section = partial.get("sections", {}).get("structure")
    if section is not None:
        if not section.cheap:
            return None  # checked when the model is built (pipeline.flutter_problem)
        try:
            return tuple(section.modal_model().names)
        except CaseError:
            return None
    modes = partial.get("modes") or ()
    return tuple(m.name for m in modes) or None


def _check_region(t: Table, opts: FlutterOptions):
    from flutter.sweep.region import region_for

    try:
        region_for(1.0, 10.0, opts.g_min, opts.stretch)
    except ValueError as exc:
        raise t.error("g_min", f"and `flutter.stretch` do not fit clear of the branch cut: {exc}") from None


def check_modes(case, names):
    """Raise CaseError naming `flutter.modes` when the subset names modes the structure lacks."""
    opts = case.sections.get("flutter")
    if opts is None or opts.modes is None:
        return
    unknown = [m for m in opts.modes if m not in names]
    if unknown:
        raise CaseError(case.path, f"`flutter.modes` names unknown mode(s) {', '.join(map(repr, unknown))}; "
                                   f"valid: {', '.join(names)}")
