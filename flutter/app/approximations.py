"""The ``[approximations]`` part of the tool: fits, their roots against speed, JSON, export, report.

``approximations(case)`` fits every method of the case's ``[approximations]`` table
(``aero.rational``) to its source and solves every model against speed (``flutter.statespace.comparison``:
rational fits by their state space, phi, phi_frequency and exact Theodorsen by the nonlinear
solver). ``rfa_payload`` is the JSON of ``flutter-analysis rfa``; ``export_state_spaces`` writes
the state-space matrices of each rational fit at one speed and density as .npz and MATLAB .mat;
``report_outputs`` is what ``run`` adds: the root-locus figure and a report section.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flutter.casefile import TWO_D_MODELS, CaseError

from . import pipeline
from .output import save_figure

FIGURE = "rfa_root_loci.png"


@dataclass(frozen=True, eq=False)
class Approximations:
    """The fitted models and the comparison of their roots.

    options : ApproximationOptions
    source_label : str, what was fitted
    fits : dict label -> fitted model (aero.rational.RationalModel or PhiFrequencyModel)
    methods : dict label -> registry name
    comparison : flutter.statespace.comparison.Comparison (fits, phi and, in 2-D, exact Theodorsen)
    problem : FlutterProblem (the case's structure, first density and last speed)
    """

    options: object
    source_label: str
    fits: dict
    methods: dict
    comparison: object
    problem: object


def _section_models(case):
    from aero.transfer import typical_section_model

    section = case.sections["structure"].model
    hinge = None if section.flap is None else 1.0 + section.flap.hinge
    phi = typical_section_model(section.x_ea, hinge, theory="phi", T=case.aero.T or 4.0,
                                k=case.aero.phi_exponent)
    return phi, typical_section_model(section.x_ea, hinge, theory="theodorsen")


def oscillating_data(case, opts=None, solved=None):
    """A(ik) of the oscillating solver on k = 0, the fit grid of the ``[approximations]`` table ``opts``
    (default the case's) and phi_frequency's k in its range (one vectorized solve of the k the
    case's source has not solved yet: the flutter step's fit shares k = 0 and its 6 values of k)
    -> aero.rational.FrequencyData. ``solved``: ``(p, A)`` of ``solve_data_k``, computed by a
    child process, remembered by the case's source first."""
    opts = case.sections["approximations"] if opts is None else opts
    from aero.rational import FrequencyData

    src = pipeline.oscillating_source(case)
    if solved is not None:
        src.remember(*solved)
    k = data_k(opts)
    return FrequencyData(k, src.A(1j * k), src.names, label="oscillating")


def data_k(opts) -> np.ndarray:
    """The k of ``oscillating_data`` for the ``[approximations]`` table ``opts`` [U/L], increasing."""
    from aero.rational.phi_frequency import case_k

    return np.unique(np.concatenate([[0.0], _table_k(opts), case_k(opts.k_min, opts.k_max)]))


def solve_data_k(case, skip=()) -> tuple:
    """``(p, A(p))`` of the p = ik of ``oscillating_data`` that the case's source has not solved yet,
    but those in ``skip``: the part of ``oscillating_data`` that ``run`` computes in a child process."""
    src = pipeline.oscillating_source(case)
    p = src.missing(1j * data_k(case.sections["approximations"]))
    p = p[~np.isin(p, np.asarray(skip, complex))]
    return p, src.A(p)


def case_fit_p(case) -> np.ndarray:
    """The p = ik at which the flutter step's A(p) samples the oscillating solver, as far as known
    beforehand: k = 0 (A(0)) and, for the default phi_frequency fit, its 6 values of k
    (``aero.rational.phi_frequency.case_k``); a child started before the flutter step skips them."""
    from aero.rational.phi_frequency import case_k

    k = np.concatenate([[0.0], case_k()]) if case.aero.transfer == "phi_frequency" else np.zeros(1)
    return 1j * k


def _table_k(opts):
    """The table's fit grid: n_k geometric values on [k_min, k_max] [U/L]."""
    return np.geomspace(opts.k_min, opts.k_max, opts.n_k)


def fit_models(case, opts, phi, theodorsen=None, indicial_result=None, tick=None, data=None):
    """label -> fitted model for every method of ``opts`` (module docstring); and label -> method.

    One option set comes from the table (n_lags, lags, the k grid: ``k_fit`` of the oscillating
    data or k_min, k_max, n_k; coefficients, the phi exponent); each fit gets only its own
    options (``FitSpec.options_from``). A fit whose spec says ``fits_indicial`` fits the indicial
    run in 3-D; the others fit the table's source (2-D: the section's phi or exact Theodorsen).
    ``tick()``, if given, is called after each fit (progress); ``data``: the oscillating A(ik) of
    ``oscillating_data`` when already computed (``run`` computes it in a child process).
    """
    from aero import rational as rfa

    source = {"phi": phi, "theodorsen": theodorsen}.get(opts.source)
    if opts.source == "oscillating" and data is None:
        data = oscillating_data(case, opts)
    elif opts.source != "oscillating":
        data = None
    common = dict(n_lags=opts.n_lags, lags=None if opts.lags is None else list(opts.lags),
                  coefficients=opts.coefficients, phi_exponent=case.aero.phi_exponent,
                  two_dimensional=opts.two_dimensional)
    common.update(k_min=opts.k_min, k_max=opts.k_max, n_k=opts.n_k)
    if data is not None:
        common["k_fit"] = _table_k(opts)
    fits, methods = {}, {}
    for method in opts.methods:
        spec = rfa.FITS.spec(method)
        kw = spec.options_from(common)
        if spec.fits_indicial and not opts.two_dimensional:
            target = indicial_result if indicial_result is not None else pipeline.indicial(case)
        else:
            target = data if data is not None else source
        model = spec.func(target, **kw)
        label = f"{method} ({kw['coefficients']})" if kw.get("coefficients") else method
        fits[label], methods[label] = model, method
        if tick is not None:
            tick()
    label = data.label if data is not None else opts.source
    return fits, methods, label


def progress_parts(case) -> int:
    """How many times ``report_outputs`` calls its ``tick``: each fit, each model's speed loop (phi,
    exact Theodorsen in 2-D, the fits) and the figure."""
    opts = case.sections["approximations"]
    return 2 * len(opts.methods) + 1 + (case.aero.model in TWO_D_MODELS) + 1


def reference_models(case, indicial_result=None) -> dict:
    """label -> model of the comparison's models that are not fitted: Stark's phi model (3-D: of the
    indicial coefficients, whatever ``aero.transfer`` selects; 2-D: the section's) and, in 2-D, exact
    Theodorsen."""
    if case.aero.model in TWO_D_MODELS:
        phi, theodorsen = _section_models(case)
        return {"phi": phi, "theodorsen": theodorsen}
    from aero.transfer import AeroModel

    indicial_result = indicial_result if indicial_result is not None else pipeline.indicial(case)
    return {"phi": AeroModel.from_indicial(indicial_result, T=case.aero.T)}


def _check_tables(case):
    opts = case.sections.get("approximations")
    if opts is None:
        raise CaseError(case.path, "`approximations` is required for the rfa command (a [approximations] table)")
    if "structure" not in case.sections or "flight" not in case.sections:
        raise CaseError(case.path, "`structure` and `flight` are required for the roots of the approximations")
    return opts


def _sweep_inputs(case, phi):
    """(problem, flight, options) of every model's speed loop: the case's structure with ``phi``."""
    from flutter.options import FlutterOptions

    return (pipeline.flutter_problem(case, aero=phi), case.sections["flight"],
            case.sections.get("flutter") or FlutterOptions())


def reference_loops(case, indicial_result=None) -> dict:
    """label -> FlutterResult of the speed loops of ``reference_models`` (they need no fit: ``run``
    starts them in a child process as soon as the structure is known)."""
    _check_tables(case)
    models = reference_models(case, indicial_result)
    problem, flight, options = _sweep_inputs(case, models["phi"])
    return {label: _speed_loop(problem, label, aero, flight, options) for label, aero in models.items()}


def approximations(case, indicial_result=None, tick=None, data=None, known=None, case_model=None) -> Approximations:
    """Fit the case's ``[approximations]`` and solve every model against speed -> Approximations.

    ``tick()``, if given, is called after each fit and after each model's speed loop (progress).
    What ``run`` has computed already is reused: ``data`` (``oscillating_data``), ``known``
    (label -> FlutterResult, e.g. ``reference_loops``) and ``case_model`` = (A(p), FlutterResult) of
    the flutter step: a fit equal to the case's own A(p) (the default phi_frequency fit of a 3-D
    case) takes that sweep instead of solving the same loop again (``reused_loops``)."""
    opts = _check_tables(case)
    two_d = case.aero.model in TWO_D_MODELS
    if not two_d and indicial_result is None:
        indicial_result = pipeline.indicial(case)
    refs = reference_models(case, indicial_result)
    phi, theodorsen = refs["phi"], refs.get("theodorsen")
    fits, methods, label = fit_models(case, opts, phi, theodorsen, indicial_result, tick=tick, data=data)
    models = {**refs, **fits}
    problem, flight, options = _sweep_inputs(case, phi)
    reference = "theodorsen" if two_d else "phi"
    known = {k: v for k, v in (known or {}).items() if k in models}
    known.update(reused_loops(case, fits, case_model))
    away = [label for label in _speed_loops_away(models) if label not in known]
    if away or known:
        comp = _compare_in_jobs(problem, models, away, flight, options, reference, two_d, tick, known)
    else:
        from flutter.statespace.comparison import compare_models

        comp = compare_models(problem, models, flight.speeds_m_s, flight.densities_kg_m3, options,
                              reference=reference, two_dimensional=two_d,
                              progress=None if tick is None else (lambda k, n: tick()))
    return Approximations(opts, label, fits, methods, comp, problem)


#: Fields of a FlutterResult that ``flutter.app.pipeline.flutter`` sets after the sweep (for the
#: console and the report); a comparison's loop leaves them at their defaults.
_CASE_FIELDS = ("method_title", "reference_length_name", "g_required", "dive_speeds_eas_m_s", "model_range")


#: Fields of a fitted model that say where its data came from, not what A(p) is (the same A(ik) of
#: one source is "oscillating (continuous)" sampled directly, "oscillating" as FrequencyData).
_RECORD_FIELDS = ("source",)


def same_model(a, b) -> bool:
    """Whether two A(p) models are the same model: one class and equal fields (arrays element by
    element; the data's label ``_RECORD_FIELDS`` aside)."""
    from dataclasses import fields, is_dataclass

    if type(a) is not type(b) or not is_dataclass(a):
        return False
    for f in fields(a):
        if f.name in _RECORD_FIELDS:
            continue
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            if not (np.shape(x) == np.shape(y) and np.array_equal(x, y)):
                return False
        elif not (x is y or x == y):
            return False
    return True


def reused_loops(case, fits, case_model) -> dict:
    """label -> FlutterResult for the fits whose speed loop is the flutter step's sweep: the fit equals
    the case's A(p) (``same_model``), both are solved by the nonlinear method on the same speeds and
    densities (true airspeeds given, not EAS), so the loop would compute the same roots again. The
    result's case-level fields (``_CASE_FIELDS``) are set back to a loop's defaults."""
    from dataclasses import fields, replace

    from flutter.sweep.methods import solver_for

    if case_model is None or case_model[0] is None or case_model[1] is None:
        return {}
    aero, result = case_model
    if result.method != "nonlinear" or case.sections["flight"].equivalent:
        return {}
    defaults = {f.name: f.default for f in fields(result) if f.name in _CASE_FIELDS}
    return {label: replace(result, **defaults) for label, model in fits.items()
            if solver_for(model) == "nonlinear" and same_model(model, aero)}


def _speed_loops_away(models) -> list:
    """Labels of the models whose speed loop runs in a child process (flutter.app.parallel): the
    nonlinear ones (phi, exact Theodorsen, phi_frequency: most of the time) but the last, which
    runs here beside them with the cheap state-space loops; none when jobs are not enabled."""
    from flutter.sweep.methods import solver_for

    from . import parallel

    if not parallel.enabled():
        return []
    return [label for label, aero in models.items() if solver_for(aero) == "nonlinear"][:-1]


def _speed_loop(problem, label, aero, flight, options):
    """One model's roots against speed (``compare_models`` of that model alone) -> FlutterResult."""
    from flutter.statespace.comparison import compare_models

    return compare_models(problem, {label: aero}, flight.speeds_m_s, flight.densities_kg_m3, options).models[0].result


def _compare_in_jobs(problem, models, away, flight, options, reference, two_d, tick, known=None):
    """``compare_models`` with the speed loops of ``away`` in child processes, those of ``known``
    (label -> FlutterResult) taken as given, the others here: the same Comparison (each loop is
    independent of the others), in the order of ``models``."""
    from contextlib import nullcontext

    from flutter.statespace.comparison import Comparison, ModelRoots
    from flutter.sweep.methods import solver_for

    from . import parallel

    known = known or {}
    active = parallel.current()
    with (nullcontext(active) if active is not None or not away else parallel.Workers()) as workers:
        jobs = {label: workers.start(_speed_loop, problem, label, models[label], flight, options) for label in away}
        results = {}
        for label, aero in models.items():
            if label in known:
                results[label] = known[label]
            elif label not in jobs:
                results[label] = _speed_loop(problem, label, aero, flight, options)
            else:
                continue
            if tick is not None:
                tick()
        for label, job in jobs.items():
            results[label] = job.result()
            if tick is not None:
                tick()
    roots = tuple(ModelRoots(label, aero, solver_for(aero), results[label]) for label, aero in models.items())
    return Comparison(roots, reference, np.asarray(flight.speeds_m_s, float), tuple(flight.densities_kg_m3), two_d)


# ----------------------------------------------------------------------------- JSON


def _coefficients(model) -> dict:
    from aero.rational import RationalModel

    if isinstance(model, RationalModel):
        return {k: getattr(model, k) for k in ("A0", "A1", "A2", "D", "R", "E")} | {
            "lags": model.lags, "lag_matrices": model.lag_matrices}
    return {"A0": model.K1_inf, "A1": model.K2_inf + model.D1, "A2": model.D2, "B0": model.C1_0,
            "B1": model.C2_0, "T": model.T, "k": model.k}


def _roots(result):
    """Per speed a list of {s_rad_s, kind, branch, density_kg_m3} (every density)."""
    from flutter.statespace import root_kind

    out = []
    for i in range(result.speeds_m_s.size):
        row = []
        for b in result.branches:
            s = b.s[i]
            if np.isfinite(s):
                row.append({"s_rad_s": s, "kind": root_kind(b.name), "branch": b.name,
                            "density_kg_m3": b.density_kg_m3})
        out.append(row)
    return out


def model_entry(label, method, model, roots) -> dict:
    """One entry of ``fits`` (or ``models``) in the rfa JSON."""
    entry = {"method": method, "label": label, "solver": roots.solver,
             "poles": [complex(p) for p in getattr(model, "poles", ())],
             "pole_ranks": list(getattr(model, "pole_ranks", ())),
             "n_lag": int(getattr(model, "n_lag", 0)),
             "fit_error": getattr(model, "fit_error", None),
             "k_grid": getattr(model, "k", None) if hasattr(model, "lags") else getattr(model, "k_fit", None),
             "source": getattr(model, "source", ""),
             "fit_options": dict(getattr(model, "options", {}) or {}),
             "speeds_m_s": roots.result.speeds_m_s,
             "roots": _roots(roots.result),
             "flutter": [c.to_dict() for c in roots.result.flutter],
             "divergence": [c.to_dict() for c in roots.result.divergence],
             "flags": list(roots.result.flags)}
    if method is not None:
        entry["coefficients"] = _coefficients(model)
        err = getattr(model, "fit_error", None)
        entry["fit_error_max"] = None if err is None else float(np.max(err))
    return entry


def rfa_payload(case, approx: Approximations) -> dict:
    """The JSON of ``flutter-analysis rfa``: ``fits`` (one entry per method) and the reference ``models``."""
    comp = approx.comparison
    fits = [model_entry(label, approx.methods[label], model, comp.model(label))
            for label, model in approx.fits.items()]
    refs = [model_entry(m.label, None, m.model, m) for m in comp.models if m.label not in approx.fits]
    return {**pipeline.header(case, "rfa", {"approximations": approx.options.to_dict()}),
            "source": approx.source_label, "modes": list(approx.problem.names),
            "fits": fits, "models": refs, "reference": comp.reference,
            "flutter_table": comp.flutter_table()}


# ----------------------------------------------------------------------------- export


def export_state_spaces(approx: Approximations, folder: Path, speed_m_s: float, density_kg_m3: float) -> list:
    """Write each rational fit's state space at (U, rho) as <label>.npz and <label>.mat; file names.

    The free system (inputs: generalized forces) is ``A, B, C, D``; with a flap coordinate the
    system with the flap motion prescribed (inputs: forces, delta, delta'; velocity states
    w = q' - c_M delta', output q' through D_flap) is
    ``A_flap, B_flap, C_flap, D_flap``. Signal names, U, rho, L, S and the poles come along.
    """
    from dataclasses import replace

    import scipy.io

    from aero.rational import FITS
    from flutter.statespace import default_flap, signal_names, state_space_matrices

    files = []
    for label, model in approx.fits.items():
        if not FITS[approx.methods[label]].returns_rational:
            continue
        P = replace(approx.problem, aero=model).at(U=speed_m_s, rho=density_kg_m3)
        A, B, C, D, states = state_space_matrices(P)
        ins, outs = signal_names(P)
        data = dict(A=A, B=B, C=C, D=D, state_names=np.array(states), input_names=np.array(ins),
                    output_names=np.array(outs), speed_m_s=float(speed_m_s), density_kg_m3=float(density_kg_m3),
                    reference_length_m=P.L, reference_area_m2=P.S,
                    poles_U_L=np.asarray(P.rational().poles, complex),
                    pole_ranks=np.asarray(P.rational().pole_ranks, int), eigenvalues_rad_s=np.linalg.eigvals(A))
        flap = default_flap(P.names)
        if flap is not None:
            A2, B2, C2, D2, states2 = state_space_matrices(P, flap=flap)
            ins2, outs2 = signal_names(P, flap=flap)
            data.update(A_flap=A2, B_flap=B2, C_flap=C2, D_flap=D2, state_names_flap=np.array(states2),
                        input_names_flap=np.array(ins2), output_names_flap=np.array(outs2))
        stem = label.replace(" ", "_").replace("(", "").replace(")", "")
        np.savez(folder / f"{stem}.npz", **data)
        scipy.io.savemat(folder / f"{stem}.mat", data)
        files += [f"{stem}.npz", f"{stem}.mat"]
    return files


# ----------------------------------------------------------------------------- run


def report_outputs(case, folder: Path, indicial_result=None, tick=None, headline=None):
    """What ``run`` adds for a case with [approximations]: (JSON entry, figure names, markdown section).
    ``tick()``, if given, is called ``progress_parts(case)`` times (progress); ``headline`` is the
    case's own FlutterResult (the one flutter speed per density of the summary), against which the
    comparison table gives each model's difference."""
    payload, files, approx, _ = report_outputs_and_fits(case, folder, indicial_result, tick)
    return payload, files, markdown_section(approx, headline)


def report_outputs_and_fits(case, folder: Path, indicial_result=None, tick=None, **computed):
    """(JSON entry, figure names, the Approximations, the fitted models by method ``{method: model}``,
    what ``flutter.app.responses.fitted_models`` fits for the same case), so that ``run``'s responses
    use these fits instead of fitting again; the report's section (``markdown_section``) needs the
    case's flutter result as its headline and is written by the caller once that is known.
    ``computed``: what ``run`` computed already (``data``, ``known``, ``case_model`` of ``approximations``)."""
    approx = approximations(case, indicial_result, tick=tick, **computed)
    fig, _ = approx.comparison.plot()
    files = [save_figure(fig, Path(folder) / FIGURE).name]
    if tick is not None:
        tick()
    fits = {approx.methods[label]: model for label, model in approx.fits.items()}
    return rfa_payload(case, approx), files, approx, fits


def markdown_section(approx: Approximations, headline=None) -> str:
    """The report's section of the approximations: the comparison of models, titled as one, with each
    model's flutter speed against the headline (``headline``: the case's FlutterResult; without it
    against the comparison's reference), the eigenvalue distances and the root-loci figure."""
    comp = approx.comparison
    ref = comp.reference
    rho = comp.densities_kg_m3[0]
    first = None if headline is None else headline.first_flutter(rho)
    if first is not None:
        against = (f"The headline flutter speed is the case's own model's, in the summary: {first.speed_m_s:.2f} m/s, "
                   f"{first.frequency_hz:.3f} Hz at {rho:.4g} kg/m³. The models below are a comparison with it, "
                   "not further answers; the last column is each one's difference from the headline.")
        column = "U − headline"
    else:
        against = f"Differences are against the reference model, {ref}."
        column = "U vs reference"
    lines = ["## Rational approximations and their aerodynamic-lag roots", "",
             f"Fitted to: {approx.source_label}; methods {', '.join(approx.fits)}. Rational fits are solved "
             "as state-space systems (all roots, lag roots included), phi, phi_frequency and exact Theodorsen "
             f"by the nonlinear eigenvalue solver. Reference of the eigenvalue distances: {ref}.", "",
             "### Comparison of aerodynamic models: flutter speed against the headline", "", against, "",
             f"| model | solver | poles [U/L] | max fit error | flutter U [m/s] | f [Hz] | {column} |",
             "|---|---|---|---|---|---|---|"]
    for m in comp.models:
        model = m.model
        poles = getattr(model, "poles", None)
        pl = "-" if poles is None or not len(poles) else ", ".join(f"{p.real:.4g}" for p in np.asarray(poles))
        err = getattr(model, "fit_error", None)
        e = "-" if err is None else f"{100 * float(np.max(err)):.3f} %"
        r = [x for x in comp.flutter_table() if x["model"] == m.label and x["density_kg_m3"] == rho]
        if r:
            r = min(r, key=lambda x: x["speed_m_s"])
            if first is not None:
                dU = r["speed_m_s"] - first.speed_m_s
                d = f"{dU:+.2f} m/s ({100 * dU / first.speed_m_s:+.2f} %)"
            else:
                d = "-" if not np.isfinite(r["d_speed"]) else f"{100 * r['d_speed']:+.3f} %"
            lines.append(f"| {m.label} | {m.solver} | {pl} | {e} | {r['speed_m_s']:.5g} | {r['frequency_hz']:.5g} "
                         f"| {d} |")
        else:
            lines.append(f"| {m.label} | {m.solver} | {pl} | {e} | - | - | - |")
    if comp.two_dimensional and ref is not None:
        lines += ["", "Eigenvalue distance |s - s_ref|/|s_ref| of the structural branches by the exact root's "
                      "angle from the imaginary axis (median):", "",
                  "| model | " + " | ".join(f"{lo:g}-{hi:g} deg" for lo, hi, *_ in comp.by_angle("phi")) + " |",
                  "|---|" + "---|" * (len(comp.by_angle("phi"))) ]
        for m in comp.models:
            if m.label != ref:
                lines.append(f"| {m.label} | " + " | ".join(f"{med:.1e}" for *_, med, _ in comp.by_angle(m.label))
                             + " |")
    lines += ["", f"![Root loci of phi and the fits]({FIGURE})", ""]
    return "\n".join(lines)
