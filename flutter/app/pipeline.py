"""The analysis steps of a case, each a function from validated inputs to a result object."""
from __future__ import annotations

from aero.indicial import solve_indicial

from flutter.casefile import CaseError


def modal_model(case):
    """Generalized M, K, C and mode shapes of the case's [structure] -> structures.modal.ModalModel."""
    section = case.sections.get("structure")
    if section is None:
        raise CaseError(case.path, "`structure` is required for the structural model (M, K, C)")
    return section.modal_model(case)


def aero_modes(case) -> tuple:
    """The mode shapes the aerodynamics use: the explicit [[modes]], else the structure's shapes."""
    if case.modes:
        return tuple(case.modes)
    return tuple(modal_model(case).shapes)


def indicial(case, progress=None):
    """Indicial coefficients of all modes of a case (Stark Eqs. 14-26) -> IndicialResult."""
    return solve_indicial(case.make_grid(), aero_modes(case), n_steps=case.grid.steps,
                          symmetry=case.aero.symmetry, exponent=case.aero.phi_exponent,
                          progress=progress, pressure=case.aero.pressure)


def indicial_schemes(case, progress=None) -> dict:
    """The case's indicial coefficients under every pressure scheme, from one march
    (``aero.indicial.solve_indicial_schemes``); the case's own scheme first."""
    from aero.indicial import PRESSURES, solve_indicial_schemes

    order = (case.aero.pressure, *(p for p in PRESSURES if p != case.aero.pressure))
    return solve_indicial_schemes(case.make_grid(), aero_modes(case), n_steps=case.grid.steps,
                                  symmetry=case.aero.symmetry, exponent=case.aero.phi_exponent,
                                  progress=progress, pressures=order)


def header(case, command: str, options: dict | None = None) -> dict:
    """The fields every JSON file carries: case, version, command and options used."""
    from aero import __version__

    from flutter.casefile import TWO_D_MODELS

    aero = {"aero_model": case.aero.model, "mach": case_mach(case), "phi_exponent": case.aero.phi_exponent,
            "T": case.aero.T, "T_source": case.aero.T_source}
    if case.aero.model not in TWO_D_MODELS:   # the 3-D solver's grid and settings only where they apply
        aero = {"grid": {"i_s": case.grid.i_s, "j_s": case.grid.j_s, "steps": case.grid.steps,
                         "rule": case.grid.rule},
                "symmetry": case.aero.symmetry, **aero, "pressure": case.aero.pressure,
                "transfer": case.aero.transfer}
    return {
        "case": case.name,
        "case_file": case.path,
        "source": case.source,
        "version": __version__,
        "command": command,
        "options": {**aero, **(options or {})},
    }


def aero_model(case, indicial_result=None, source=None, mach=None):
    """The A(p) a flutter analysis of the case uses (docs/rfa.md, docs/validation.md), at Mach
    ``mach`` (default the case's ``flight.mach``; M > 0 only for the fits to the oscillating solver).

    2-D (``aero.model`` = typical_section_phi / typical_section_theodorsen): Theodorsen's section
    about the structure's elastic axis x_axis = 1 + a (and flap hinge 1 + c), with phi(t) of
    ``aero.T`` and ``aero.phi_exponent`` or the exact C(k) -> AeroModel or TheodorsenModel.
    3-D, by ``aero.transfer``:

    * "phi_frequency" (default): Eq. 34 with A0, A1, A2, B0, B1 and T (``aero.T`` if given)
      fitted to the oscillating solver's A(ik) on the case's grid at 6 values of k
      (``aero.rational.phi_frequency``) -> PhiFrequencyModel (an AeroModel);
    * "phi": Eq. 34 from the indicial coefficients (``indicial_result``, computed when not
      given) of ``aero.pressure``, T = ``aero.T`` (a number, or ``aero.correlation``'s value when
      the file says T = "correlation", resolved when the case was read) or the fit -> AeroModel;
    * "roger", "minimum_state": the rational fit with 4 lags to the oscillating solver
      -> aero.rational.RationalModel.
    """
    from aero.transfer import AeroModel, typical_section_model

    from flutter.casefile import TWO_D_MODELS

    mach = case_mach(case) if mach is None else float(mach)
    if mach > 0 and (case.aero.model in TWO_D_MODELS or case.aero.transfer == "phi"):
        raise CaseError(case.path, f"Mach {mach:g}: `aero.model` = {case.aero.model!r} with `aero.transfer` = "
                                   f"{case.aero.transfer!r} is incompressible (M > 0 needs a fit to the oscillating solver)")
    if case.aero.model in ("typical_section_phi", "typical_section_theodorsen"):
        section = case.sections["structure"].model
        hinge = None if section.flap is None else 1.0 + section.flap.hinge
        theory = "phi" if case.aero.model == "typical_section_phi" else "theodorsen"
        return typical_section_model(section.x_ea, hinge, theory=theory, T=case.aero.T or 4.0,
                                     k=case.aero.phi_exponent)
    if case.aero.transfer == "phi":
        result = indicial_result if indicial_result is not None else indicial(case)
        return AeroModel.from_indicial(result, T=case.aero.T)
    return frequency_fit(case, case.aero.transfer, source=source, mach=mach)


#: The oscillating sources of the last two case objects, by Mach number (``oscillating_source``).
_SOURCES: dict = {}


def case_mach(case) -> float:
    """The Mach number of the case's aerodynamics: ``flight.mach`` (0 without a [flight])."""
    flight = case.sections.get("flight")
    return 0.0 if flight is None else float(flight.mach)


def oscillating_source(case, mach=None, keep: bool = True):
    """The oscillating solver on the case's A(p) grid (``grid.kind``) and modes at Mach ``mach``
    (default the case's ``flight.mach``) as a source of A(ik) (aero.rational). The sources of the
    last two case objects are kept, by (case, Mach): the flutter step, the approximations, the
    responses and the matched-point analysis of one run then factor each wing matrix once (the
    source remembers its A(p) by p). ``keep=False``: a new source, not kept, for a case object used
    once (the grid-error estimate's companion grids: kept, they pushed the run's own source out, and
    the approximations factored its wing matrix and solved the flutter fit's k again)."""
    from aero.rational import OscillatingSource

    mach = case_mach(case) if mach is None else float(mach)
    if not keep:
        return OscillatingSource(case.make_aero_grid(), aero_modes(case), case.aero.symmetry, mach=mach)
    key = id(case)
    if key not in _SOURCES or _SOURCES[key][0] is not case:
        if len(_SOURCES) >= 2:
            _SOURCES.pop(next(iter(_SOURCES)))
        _SOURCES[key] = (case, {})                  # the case is kept, so its id is not reused
    by_mach = _SOURCES[key][1]
    if mach not in by_mach:
        by_mach[mach] = OscillatingSource(case.make_aero_grid(), aero_modes(case), case.aero.symmetry, mach=mach)
    return by_mach[mach]


#: Tabulated A(ik) (``aero.transfer = "tabulated"``): up to this multiple of the largest natural
#: frequency's k at the lowest speed (the k-method's default range, docs/flutter.md).
TABULATED_K_FACTOR = 1.5


def tabulated_k_max(case) -> float:
    """k_max of the case's tabulated A(ik): ``TABULATED_K_FACTOR`` w_max L / U_min (at least 2), the
    k-method's range: every root of the p-k method lies below it. Above what the grid resolves the
    solver's A(ik) is that of an unresolved wake, as for the k-method on the solver itself; a root
    there is listed outside the model's range (``flutter.sweep.validity``: fewer than 8 chordwise panels
    per wake wavelength). (A quadratic continuation from the resolved k instead made the high modes of
    a coarse grid unstable at the lowest speeds.)"""
    import numpy as np

    from flutter.sweep.roots import natural_frequencies

    modal = modal_model(case)
    options = case.sections.get("flutter")
    names = list(modal.names)
    keep = [names.index(m) for m in options.modes] if options is not None and options.modes else list(range(len(names)))
    w = natural_frequencies(np.asarray(modal.M)[np.ix_(keep, keep)], np.asarray(modal.K)[np.ix_(keep, keep)])
    flight = case.sections["flight"]
    speeds = [np.min(flight.true_airspeeds_m_s(rho)) for rho in flight.densities_kg_m3] if flight.equivalent \
        else [np.min(flight.speeds_m_s)]
    return max(2.0, TABULATED_K_FACTOR * float(np.max(w)) * case.reference_length_m / float(min(speeds)))


def frequency_fit(case, method: str, source=None, mach=None):
    """``aero.rational.fit(method, ...)`` of the oscillating solver's A(ik) (``source``, default
    ``oscillating_source(case, mach)``) with, of the case's phi exponent k and T and 4 lags, the
    options the method takes (phi_frequency: k, T; the rational forms: n_lags); "tabulated": the
    source's A(ik) at ``aero.rational.TABULATED_K`` values of k up to ``tabulated_k_max(case)``, splined
    in k (``aero.rational.TabulatedSource``; the k and p-k methods)."""
    from aero import rational as rfa

    if method == "tabulated":
        return rfa.TabulatedSource(source if source is not None else oscillating_source(case, mach),
                                   tabulated_k_max(case))
    options = rfa.FITS.only_own(method, dict(k=case.aero.phi_exponent, T=case.aero.T, n_lags=4))
    return rfa.fit(method, source if source is not None else oscillating_source(case, mach), **options)


def flutter_problem(case, aero=None, indicial_result=None):
    """FlutterProblem of a case (structure + A(p) + the first flight condition), for the
    ``[flutter]`` mode subset. Raises CaseError for missing tables or unknown mode names."""
    from flutter.casefile.flutter import check_modes
    from flutter.options import FlutterOptions
    from flutter.problem import problem_from_models, reference_area_m2

    flight = case.sections.get("flight")
    if flight is None:
        raise CaseError(case.path, "`flight` is required for a flutter analysis (densities and speed range)")
    options = case.sections.get("flutter") or FlutterOptions()
    modal = modal_model(case)
    check_modes(case, modal.names)
    aero = aero if aero is not None else aero_model(case, indicial_result)
    try:
        return problem_from_models(modal, aero, reference_area_m2(case, modal), flight.densities_kg_m3[0],
                                   flight.speed_range_m_s[1], modes=options.modes)
    except ValueError as exc:
        raise CaseError(case.path, str(exc)) from None


def flutter_entries(case, result) -> dict:
    """The entries of run's results.json for a flutter analysis (docs/results.md): ``modes`` (the
    structure's coordinates and natural frequencies), ``flight`` and ``flutter`` (the result)."""
    modal = modal_model(case)
    return {"modes": {"modes": list(modal.names), "natural_frequencies_hz": modal.natural_frequencies_hz},
            "flight": case.sections["flight"].to_dict(), "flutter": result.to_dict()}


def flutter_json(case, result) -> dict:
    """The body of ``flutter --json`` (docs/results.md): the result's entries at the top level (the
    same schema as results.json's ``flutter``: ``flutter`` and ``divergence`` are lists of points),
    with ``flight`` and the structure's ``natural_frequencies_hz`` beside them."""
    modal = modal_model(case)
    return {"flight": case.sections["flight"].to_dict(), "natural_frequencies_hz": modal.natural_frequencies_hz,
            **result.to_dict()}


def reference_length_name(case) -> str:
    """What the reduced frequency's b_ref = L is: the root semichord (3-D) or the semichord b (2-D)."""
    from flutter.casefile import TWO_D_MODELS

    return "semichord b" if case.aero.model in TWO_D_MODELS else "root semichord L"


def warn_unused_flutter_keys(case, options):
    """The ``[flutter]`` keys the method that runs does not read: an ``UnusedOptionWarning`` (as
    ``solve_ivp`` warns of options its method ignores), named with the file and the method."""
    import warnings

    from aero.registry import UnusedOptionWarning
    from flutter.sweep.methods import METHODS, unused_options

    unused = unused_options(options.method, options.given)
    if unused:
        reads = ", ".join(METHODS.spec(options.method).options) or "none of them"
        warnings.warn(f"{case.path}: {', '.join(f'`flutter.{k}`' for k in unused)} not used by `flutter.method` = "
                      f"{options.method!r} (it reads {reads}); ignored", UnusedOptionWarning, stacklevel=3)


def flutter(case, progress=None, aero=None, indicial_result=None, method=None):
    """Roots against speed for every density of ``[flight]`` with the ``[flutter]`` options
    (``method`` overrides ``flutter.method``) -> flutter.sweep.result.FlutterResult.

    Speeds given as equivalent airspeed (``flight.airspeed = "equivalent"``) are a different
    true-airspeed grid at each density: one analysis per density, merged
    (``flutter.sweep.result.merge``)."""
    from dataclasses import replace

    from flutter.options import FlutterOptions
    from flutter.sweep.result import merge
    from flutter.sweep.methods import analyze

    options = case.sections.get("flutter") or FlutterOptions()
    if method is not None:
        options = replace(options, method=method)
    warn_unused_flutter_keys(case, options)
    problem = flutter_problem(case, aero, indicial_result)
    flight = case.sections["flight"]
    if options.method == "k":
        grids = ([flight.true_airspeeds_m_s(rho) for rho in flight.densities_kg_m3] if flight.equivalent
                 else [flight.speeds_m_s])
        for speeds in grids:
            check_k_range(case, problem, options, speeds)
    if flight.equivalent:
        dens = flight.densities_kg_m3
        parts = []
        for i, rho in enumerate(dens):
            step = None if progress is None else (lambda k, n, i=i: progress(i * n + k, n * len(dens)))
            parts.append(analyze(problem, flight.true_airspeeds_m_s(rho), [rho], options, progress=step))
        result = merge(parts)
    else:
        result = analyze(problem, flight.speeds_m_s, flight.densities_kg_m3, options, progress=progress)
    result = replace(result, reference_length_name=reference_length_name(case), g_required=flight.g_required,
                     dive_speeds_eas_m_s=flight.dive_speeds_eas_m_s, mach=flight.mach)
    return replace(result, model_range=tuple(model_range_findings(case, problem, result)))


def fitted_k_range(aero):
    """(k_min, k_max) of the reduced frequencies an A(p) fit used (phi_frequency, roger, minimum_state),
    or None for a model that is not fitted (phi from the indicial coefficients, the 2-D sections)."""
    import numpy as np

    if getattr(aero, "fit_error", None) is None:
        return None
    k = getattr(aero, "k_fit", None)
    k = getattr(aero, "k", None) if k is None else k
    k = np.atleast_1d(np.asarray(k, dtype=float)) if k is not None else np.zeros(0)
    return (float(k.min()), float(k.max())) if k.size >= 2 else None


def model_range_findings(case, problem, result) -> list:
    """``flutter.sweep.validity.model_range`` of a case's result: the speed of sound of each density
    (ISA temperature, with ``flight.temperature_offset_k``, of the case's altitude, else of the standard
    altitude of the density), the fitted k range of its A(p), the chordwise element size of its grid
    (3-D) and the Mach number of its aerodynamics (``result.mach``)."""
    from flutter.casefile import TWO_D_MODELS
    from flutter.sweep.validity import model_range

    flight = case.sections["flight"]
    sound = list(flight.speeds_of_sound_m_s())
    dx = None if case.aero.model in TWO_D_MODELS else 2.0 * float(case.make_grid().dx)
    return model_range(result, sound, fitted_k_range(problem.aero), dx, mach=result.mach)


def check_k_range(case, problem, options, speeds) -> None:
    """``flutter.k_min``/``k_max`` given alone must lie on the right side of the default of the
    other (docs/flutter.md: k_max = 1.5 w_max L/U_first, k_min = 0.3 w_min L/U_last)."""
    import numpy as np

    from flutter.sweep.roots import natural_frequencies

    w = natural_frequencies(problem.M, problem.K)
    w = w[w > 1e-8 * max(w.max(), 1e-300)]
    if options.k_min is not None and options.k_max is None:
        default = 1.5 * w.max() * problem.L / float(np.min(speeds))
        if not options.k_min < default:
            raise CaseError(case.path, f"`flutter.k_min` = {options.k_min:g} must be < the default `flutter.k_max` "
                                       f"= {default:.4g} (1.5 w_max L/U at the first speed); give `flutter.k_max`")
    if options.k_max is not None and options.k_min is None:
        default = 0.3 * w.min() * problem.L / float(np.max(speeds))
        if not options.k_max > default:
            raise CaseError(case.path, f"`flutter.k_max` = {options.k_max:g} must be > the default `flutter.k_min` "
                                       f"= {default:.4g} (0.3 w_min L/U at the last speed); give `flutter.k_min`")


def matched(case, progress=None, source_at=None, method=None):
    """The matched-point analysis of ``flight.matched_point`` (``flutter.sweep.matched``): A(ik) of
    the oscillating solver at ``flight.mach_numbers`` (``source_at(M)``, default
    ``oscillating_source(case, M)``), interpolated in beta = sqrt(1 - M^2)
    (``aero.rational.mach.MachInterpolation``), refitted with ``aero.transfer`` at every Mach the
    iteration asks for, and solved with the case's flutter method (``method`` overrides it) at each
    altitude's speed of sound (``flight.temperature_offset_k`` included) -> MatchedResult."""
    from dataclasses import replace

    from aero.rational.mach import MachInterpolation

    from flutter.options import FlutterOptions
    from flutter.sweep.matched import matched_analysis

    flight = case.sections.get("flight")
    if flight is None or not flight.altitudes_m:
        raise CaseError(case.path, "`flight.matched_point` needs `flight.altitudes_m` (the speed of sound of each "
                                   "altitude)")
    options = case.sections.get("flutter") or FlutterOptions()
    if method is not None:
        options = replace(options, method=method)
    source_at = source_at or (lambda M: oscillating_source(case, M))
    interpolation = MachInterpolation(flight.mach_numbers, [source_at(M) for M in flight.mach_numbers])
    fitted: dict = {}

    def problem_at(M):
        aero = frequency_fit(case, case.aero.transfer, source=interpolation.at(M))
        if not fitted:
            fitted["base"] = flutter_problem(case, aero=aero)
        return replace(fitted["base"], aero=aero)

    speeds = [flight.true_airspeeds_m_s(rho) for rho in flight.densities_kg_m3]
    return matched_analysis(problem_at, flight.densities_kg_m3, flight.speeds_of_sound_m_s(), speeds,
                            flight.mach_numbers, options, altitudes_m=flight.altitudes_m,
                            interpolation=interpolation.variable, progress=progress, k_resolved=resolved_k(case))


def resolved_k(case) -> float:
    """The largest k the case's aerodynamic grid resolves: 2 pi/(n c_max), n =
    ``flutter.sweep.validity.ELEMENTS_PER_WAVELENGTH_MIN`` chordwise panels of the longest panel c_max [L]
    per wake wavelength (the model-range rule, docs/limits.md)."""
    import numpy as np

    from flutter.sweep.validity import ELEMENTS_PER_WAVELENGTH_MIN

    return 2.0 * np.pi / (ELEMENTS_PER_WAVELENGTH_MIN * float(np.max(case.make_aero_grid().length)))
