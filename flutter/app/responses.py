"""The ``[response]`` of a case: its aerodynamic model, problem and time response (docs/response.md).

``response_aero`` gives the model that responds: the case's own A(p) (``model = "case"``) or
one method of the case's ``[approximations]`` fitted with that table's options
(``flutter.app.approximations.fit_models``); without an ``[approximations]`` table a fit of
``aero.rational`` with its defaults (2-D: to exact Theodorsen, R. T. Jones's coefficients for
"jones"; 3-D: to the indicial coefficients).
"""
from __future__ import annotations

from flutter.casefile import TWO_D_MODELS, CaseError

from . import pipeline


def _sources(case, indicial_result):
    from aero.transfer import AeroModel

    from .approximations import _section_models

    if case.aero.model in TWO_D_MODELS:
        phi, theodorsen = _section_models(case)
        return phi, theodorsen, indicial_result
    indicial_result = indicial_result if indicial_result is not None else pipeline.indicial(case)
    return AeroModel.from_indicial(indicial_result, T=case.aero.T), None, indicial_result


def fitted_models(case, methods, indicial_result=None) -> dict:
    """method -> fitted model for ``methods`` (module docstring), each fitted once."""
    from aero import rational as rfa

    from .approximations import fit_models

    methods = [m for m in dict.fromkeys(methods) if m != "case"]
    if not methods:
        return {}
    phi, theodorsen, indicial_result = _sources(case, indicial_result)
    opts = case.sections.get("approximations")
    out = {}
    if opts is not None and any(m in opts.methods for m in methods):
        fits, labels, _source = fit_models(case, opts, phi, theodorsen, indicial_result)
        out = {m: fits[label] for label, m in labels.items() if m in methods}
    for m in methods:
        if m in out:
            continue
        if theodorsen is not None:
            out[m] = rfa.jones(theodorsen, coefficients="rt_jones") if m == "jones" else rfa.fit(m, theodorsen)
        else:
            out[m] = rfa.fit(m, indicial_result)
    return out


def response_aero(case, model: str, indicial_result=None):
    """The aerodynamic model of a response (module docstring). "case" of a case whose A(ik) is tabulated
    (a compressible case: no A(p) off the imaginary axis, where the inversion contours run) is the
    Roger fit with 4 lags to the same A(ik) (docs/rfa.md §8)."""
    if model == "case":
        if getattr(case.aero, "transfer", None) == "tabulated":
            return pipeline.frequency_fit(case, "roger")
        return pipeline.aero_model(case, indicial_result)
    return fitted_models(case, [model], indicial_result)[model]


def flutter_problem_at(case, aero):
    """FlutterProblem of the structure and ``aero`` for the ``[flutter]`` modes (U, rho set later)."""
    from flutter.casefile.flutter import check_modes
    from flutter.options import FlutterOptions
    from flutter.problem import problem_from_models, reference_area_m2

    options = case.sections.get("flutter") or FlutterOptions()
    modal = pipeline.modal_model(case)
    check_modes(case, modal.names)
    try:
        return problem_from_models(modal, aero, reference_area_m2(case, modal), 1.0, 1.0, modes=options.modes)
    except ValueError as exc:
        raise CaseError(case.path, str(exc)) from None


def response_problem(case, model: str | None = None, indicial_result=None, aero=None):
    """FlutterProblem of a case at the ``[response]`` speed and density (``[flutter]`` modes), with
    ``aero`` or the model named ``model`` (default: the table's)."""
    opts = case.sections.get("response")
    if opts is None:
        raise CaseError(case.path, "`response` is required for a response (speed, input, duration)")
    if aero is None:
        aero = response_aero(case, opts.model if model is None else model, indicial_result)
    return flutter_problem_at(case, aero).at(U=opts.speed_m_s, rho=opts.density_kg_m3)


def warn_unused_response_keys(case, opts) -> None:
    """The ``[response]`` keys of the excitation its ``input`` does not read (``frequency_hz`` of an
    impulse, say): an ``UnusedOptionWarning`` naming the file and the input; they were ignored
    without a word."""
    import warnings

    from aero.registry import UnusedOptionWarning

    unused = opts.unused_input_keys()
    if unused:
        warnings.warn(f"{case.path}: {', '.join(f'`response.{k}`' for k in unused)} not used by `response.input` = "
                      f"{opts.input!r}; ignored", UnusedOptionWarning, stacklevel=3)


def response(case, model: str | None = None, indicial_result=None, method: str | None = None, aero=None):
    """The ``[response]`` of a case -> flutter.response.ResponseResult; a ValueError of the
    analysis becomes a CaseError naming ``response.<field>``."""
    from flutter.response import response as run_response

    problem = response_problem(case, model, indicial_result, aero)
    opts = case.sections["response"]
    warn_unused_response_keys(case, opts)
    m = opts.method if method is None else method
    try:
        return run_response(problem, opts.excitation(), opts.duration_s, opts.n_times, m, **opts.method_options(m))
    except ValueError as exc:
        msg = str(exc)
        raise CaseError(case.path, msg.replace("`", "`response.", 1) if msg.startswith("`") else
                        f"`response`: {msg}") from None
