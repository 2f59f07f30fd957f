"""The ``run`` pipeline: every analysis a case asks for, its figures, results.json and the report.

A run is two ordered lists over one ``Run`` record (the case, the output folder, the results
dictionary that becomes results.json, the analysis objects in ``data`` and the figure files):

* ``STEPS``: functions ``step(run) -> None`` that compute (indicial coefficients, structure,
  flutter, ...), write their figures into the folder (``run.figure(fig, name)``) and their
  entries into ``run.results``;
* ``REPORT_SECTIONS``: ``(key, function)`` pairs, in the order of the report; each
  ``section(run) -> (markdown, [figure file names]) or None`` (None: nothing to say for this
  case). The order is: summary, model, flutter figures, approximations and root loci,
  responses, aerodynamic tables.

Adding an analysis to the report is one entry in each list. The sections ``approximations``
(rational approximations and their root loci) and ``responses`` (time responses) print what a
step put into ``run.contributed[key]`` as ``(markdown, [figure names])``; a step that computes
them needs nothing else here.

report.md holds the sections in that order with relative image links; report.html is one
self-contained file (the figures embedded as base64 data URIs, its own style sheet), so it can
be mailed or opened anywhere.
"""
from __future__ import annotations

import base64
import html
import re
from contextlib import nullcontext
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import console, pipeline
from .output import save_figure, write_json, write_text


@dataclass
class Run:
    """The working record of one ``run`` (module docstring)."""

    case: object
    folder: Path
    Progress: object
    results: dict
    data: dict = field(default_factory=dict)
    files: list = field(default_factory=list)
    contributed: dict = field(default_factory=dict)
    options: dict = field(default_factory=dict)   # command-line choices, e.g. {"axis": "k"}
    jobs: dict = field(default_factory=dict)      # parts of later steps started early (BACKGROUND)
    completed: list = field(default_factory=list)   # the steps done so far

    def figure(self, fig, name: str) -> str:
        """Save a matplotlib figure into the folder; returns the file name."""
        self.files.append(save_figure(fig, self.folder / name).name)
        return name


# ----------------------------------------------------------------------------- steps


class Ticks:
    """One ``Progress`` line over the parts of a step (flutter.app.cli.Progress: shown when the step
    takes longer than its ``min_seconds``): a solver's own ticks ``(k, n)`` come first (pass the
    object as the solver's ``progress``), then ``tick()`` counts each of ``extra`` further parts (a
    fit, a model's speed loop, a response, a figure). The last tick is ``k == n``, the closing line."""

    def __init__(self, progress, extra: int):
        self.progress, self.extra, self.n, self.k = progress, int(extra), 0, 0

    def __call__(self, k: int, n: int) -> None:
        self.k, self.n = k, n
        self.progress(k, n + self.extra)

    def tick(self, *_ignored) -> None:
        self.k += 1
        self.progress(self.k, self.n + self.extra)

    def done(self) -> None:
        """The closing line, if the parts counted fewer ticks than announced."""
        if self.k < self.n + self.extra:
            self.k = self.n + self.extra
            self.progress(self.k, self.k)


def indicial_step(run: Run) -> None:
    """3-D cases: indicial coefficients under both pressure schemes, Figs. 2-4 of Stark's paper."""
    from flutter.casefile import TWO_D_MODELS

    case = run.case
    if case.aero.model in TWO_D_MODELS:
        return
    ticks = Ticks(run.Progress("indicial steps and Figs. 2-4"), 3)   # the march's steps, then 3 figures
    schemes = pipeline.indicial_schemes(case, ticks)
    indicial = schemes[case.aero.pressure]
    run.data["indicial"] = indicial
    fig, _ = indicial.plot()
    run.figure(fig, "fig2_deficiency.png")
    ticks.tick()
    run.results["indicial"] = indicial.to_dict()
    run.files.append(_theodorsen_figure(case, indicial, run.folder))
    ticks.tick()
    comparison = _transfer_figure(case, schemes, run.folder)
    ticks.tick()
    ticks.done()
    run.files.append(comparison.pop("figure"))
    run.results["transfer_check"] = comparison
    run.data["transfer_check"] = comparison


def structure_step(run: Run) -> None:
    """The structure's M, K, natural frequencies and the natural-mode shapes figure."""
    from structures.plots import plot_natural_modes

    case = run.case
    if "structure" not in case.sections:
        return
    ticks = Ticks(run.Progress("structure and mode shapes"), 2)
    modal = _flutter_subset(case, pipeline.modal_model(case))
    ticks.tick()
    run.data["modal"] = modal
    run.results["modes"] = {"modes": list(modal.names), "natural_frequencies_hz": modal.natural_frequencies_hz}
    if modal.shapes is not None:
        grid = None if modal.two_dimensional else case.make_grid()
        fig, _ = plot_natural_modes(modal, grid)
        run.figure(fig, "mode_shapes.png")
        section = case.sections["structure"]
        if section.kind == "fe_modes":      # the splined FE modes beside the FE nodes
            from structures.plots import plot_fe_modes

            fig, _ = plot_fe_modes(section.model, pipeline.modal_model(case), grid)
            run.figure(fig, "fe_modes.png")
    ticks.tick()
    ticks.done()


def _flutter_subset(case, modal):
    """The structure restricted to ``flutter.modes`` (the coordinates the flutter analysis uses)."""
    from structures.modal import ModalModel

    options = case.sections.get("flutter")
    keep = getattr(options, "modes", None)
    if not keep or tuple(keep) == tuple(modal.names):
        return modal
    i = [modal.names.index(m) for m in keep]
    sub = np.ix_(i, i)
    return ModalModel(M=modal.M[sub], K=modal.K[sub], C=modal.C[sub], names=tuple(keep),
                      shapes=None if modal.shapes is None else tuple(modal.shapes[j] for j in i),
                      reference_length_m=modal.reference_length_m, two_dimensional=modal.two_dimensional,
                      description=modal.description, label=modal.label)


def flutter_step(run: Run) -> None:
    """Cases with [flight] and [structure]: roots against speed, V-g, V-f and root locus."""
    from .report_flutter import flutter_outputs

    case = run.case
    if not ("flight" in case.sections and "structure" in case.sections):
        return
    from . import grid_error

    refined = None
    if case.grid.target_error is not None and grid_error.applies(case):
        import sys

        refined = grid_error.refine(case)        # the grid that meets the target, and what was computed there
        case, _, aero, source, _, note = refined
        if note:
            print(note, file=sys.stderr)
            run.results["grid_error_note"] = note
    else:
        source = pipeline.oscillating_source(case) if grid_error.applies(case) else None
        aero = pipeline.aero_model(case, run.data.get("indicial"), source=source)
    run.data["aero"] = aero
    run.results["flutter_aero_model"] = _aero_model_record(case, aero)
    from . import parallel
    from .report_flutter import FIGURES

    _start_ready(run, parallel.current())   # the A(p) is known (its source factored): what waited for it
    ticks = Ticks(run.Progress("flutter speeds and figures"), len(FIGURES))
    result = refined[1] if refined is not None else pipeline.flutter(case, progress=ticks, aero=aero,
                                                                     indicial_result=run.data.get("indicial"))
    result, figures, _ = flutter_outputs(case, run.folder, run.data.get("indicial"), progress=ticks,
                                         axis=run.options.get("axis", "speed"), aero=aero, on_figure=ticks.tick,
                                         vg_range=run.options.get("vg_range", "default"), result=result)
    ticks.done()
    if parallel.current() is not None:
        parallel.current().flush_figures()   # V-g, V-f and root locus drawn beside the grid-error estimate
    run.files += figures
    run.data["flutter"] = result
    run.results.update(pipeline.flutter_entries(case, result))
    if source is not None and result.method == "nonlinear":
        job = run.jobs.pop("grid_companions", None)   # the companion grids' A(p), fitted in a child
        found = refined[4] if refined is not None else grid_error.estimates(
            case, result, aero, source, models=None if job is None else job.result())
        if found:
            run.data["grid_error"] = found
            run.results["grid_error"] = min(found, key=lambda e: e.speed_m_s).to_dict()   # the lowest-speed point
            run.results["grid_errors"] = [e.to_dict() for e in found]  # one per density with an onset
    if case.sections["flight"].matched_point:
        matched = pipeline.matched(case)
        run.data["matched"] = matched
        run.results["matched_point"] = matched.to_dict()
        fig, _ = matched.plot()
        run.figure(fig, "matched_point.png")


def approximations_step(run: Run) -> None:
    """Cases with [approximations]: the rational fits, their state-space roots against speed with the
    lag roots, and the root-locus comparison with the case's model (flutter.app.approximations).
    With workers (``BACKGROUND``) the reference models' speed loops and the oscillating A(ik) of the
    fits were started early in child processes and are merged here; a fit equal to the case's own
    A(p) takes the flutter step's sweep (``approximations.reused_loops``)."""
    if "approximations" not in run.case.sections:
        return
    from .approximations import markdown_section, report_outputs_and_fits

    ticks = _approximations_ticks(run)
    computed = {"case_model": (run.data.get("aero"), run.data.get("flutter"))}
    job = run.jobs.pop("approximation_loops", None)
    if job is not None:
        computed["known"] = job.result()
    job = run.jobs.pop("approximation_data", None)
    if job is not None:   # the k a child solved; the others (the flutter step's) are the source's already
        from .approximations import oscillating_data

        computed["data"] = oscillating_data(run.case, solved=job.result())
    payload, figures, approx, fits = report_outputs_and_fits(run.case, run.folder, run.data.get("indicial"),
                                                             tick=ticks.tick, **computed)
    ticks.done()
    section = markdown_section(approx, run.data.get("flutter"))   # against the case's own flutter speed
    run.files += figures
    run.results["approximations"] = {k: payload[k] for k in ("source", "fits", "models", "reference",
                                                              "flutter_table")}
    run.contributed["approximations"] = (section, list(figures))
    run.data["approximation_fits"] = fits   # method -> fitted model, for the responses


def _approximations_ticks(run: Run) -> Ticks:
    from .approximations import progress_parts

    return Ticks(run.Progress("approximations: fits, speed loops and figure"), progress_parts(run.case))


def _loops_ready(run: Run) -> bool:
    """The reference models' speed loops (phi, exact Theodorsen in 2-D) need the structure and, in
    3-D, the indicial result."""
    from flutter.casefile import TWO_D_MODELS

    case = run.case
    return ("approximations" in case.sections and "flight" in case.sections and structure_step in run.completed
            and "structure" in case.sections
            and (case.aero.model in TWO_D_MODELS or "indicial" in run.data))


def _loops_part(run: Run):
    from .approximations import reference_loops

    return reference_loops(run.case, run.data.get("indicial"))


def _data_ready(run: Run) -> bool:
    """The oscillating A(ik) of the fits (a 3-D case's table with ``source = "oscillating"``): at the
    start of the run where the source solves each k alone (``OscillatingSource.solves_each_p_alone``:
    the conforming grid at M = 0) and the memory of this part beside the indicial, transfer,
    structure and flutter steps stays within the run's estimate (``budget.concurrent_memory_ok``),
    so that the child has the other core while this process draws its first figures: the wing
    matrix is factored here first (the flutter step needs it), the child inherits it and skips
    the k of the flutter step's fit (``case_fit_p``).
    Otherwise once the flutter step has its A(p), so that the child inherits the factored wing
    matrix and the k solved for that fit, beside the structure and the flutter step only within
    the memory estimate (a fine grid's oscillating solves)."""
    from flutter.casefile import TWO_D_MODELS

    from . import budget

    case = run.case
    opts = case.sections.get("approximations")
    if opts is None or opts.source != "oscillating" or case.aero.model in TWO_D_MODELS:
        return False
    cap = run.options.get("memory_cap_bytes")
    if _data_early(run) and budget.concurrent_memory_ok(
            case, "approximations", ("indicial (both pressure schemes)", "transfer", "structure", "flutter"),
            cap_bytes=cap):
        pipeline.oscillating_source(case).prepare()
        return True
    return (("aero" in run.data or flutter_step in run.completed)
            and budget.concurrent_memory_ok(case, "approximations", ("transfer", "structure", "flutter"),
                                            cap_bytes=cap))


def _data_early(run: Run) -> bool:
    """Before the flutter step, on a source that solves each k alone (``_data_ready``), in a case with
    the [structure] and [flight] the approximations need (else they refuse the case: nothing to start)."""
    sections = run.case.sections
    return "aero" not in run.data and flutter_step not in run.completed and "structure" in sections \
        and "flight" in sections and pipeline.oscillating_source(run.case).solves_each_p_alone


def _companions_ready(run: Run) -> bool:
    """The companion grids' A(p) of the flutter step's grid-error estimate (``grid_error.companion_models``):
    from the start of the run, where the flutter step will estimate (a conforming-grid fit solved by
    the nonlinear method, no ``grid.target_error`` refinement) and the memory of this part beside the
    others stays within the run's estimate, so that the child fits them while this process factors
    the case's wing matrix and draws the first figures."""
    from . import budget, grid_error

    case = run.case
    sections = case.sections
    if "aero" in run.data or flutter_step in run.completed or "flight" not in sections or "structure" not in sections:
        return False
    method = getattr(sections.get("flutter"), "method", None) or "nonlinear"
    return (method == "nonlinear" and case.grid.target_error is None and grid_error.applies(case)
            and len(grid_error.estimate_grids(case)) > 1
            and budget.concurrent_memory_ok(case, "grid error", ("indicial (both pressure schemes)", "transfer",
                                                                 "structure", "flutter", "approximations"),
                                            cap_bytes=run.options.get("memory_cap_bytes")))


def _companions_part(run: Run):
    from . import grid_error

    return grid_error.companion_models(run.case)


def _data_part(run: Run):
    from .approximations import case_fit_p, solve_data_k

    return solve_data_k(run.case, skip=case_fit_p(run.case) if _data_early(run) else ())


def response_step(run: Run) -> None:
    """Cases with [response] and a structure: the time histories of the case's model (and exact
    Theodorsen in 2-D, and each rational fit) and the s-plane picture of the inversion contour."""
    if not ("response" in run.case.sections and "structure" in run.case.sections):
        return
    from .report_response import progress_parts, response_outputs

    ticks = Ticks(run.Progress("responses and figures"), progress_parts(run.case))
    extra, figures, section = response_outputs(run.case, run.folder, run.data.get("indicial"), tick=ticks.tick,
                                               fits=run.data.get("approximation_fits"),
                                               case_aero=run.data.get("aero"))
    ticks.done()
    run.results.update(extra)
    run.files += figures
    run.contributed["responses"] = (section, list(figures))


#: The analyses of ``run``, in order (module docstring).
STEPS = [indicial_step, structure_step, flutter_step, approximations_step, response_step]

#: Parts of later steps that need only what earlier steps computed: ``(key, step, ready(run),
#: part(run))``. With workers (flutter.app.parallel) ``part`` starts in a child process as soon as
#: ``ready(run)`` holds (checked after each step, and in the flutter step once its A(p) is known),
#: while the main process goes on with the steps in between; ``step`` merges ``run.jobs[key]`` at its
#: own place, so results.json and the report are those of the serial run.
BACKGROUND = [("grid_companions", flutter_step, _companions_ready, _companions_part),
              ("approximation_loops", approximations_step, _loops_ready, _loops_part),
              ("approximation_data", approximations_step, _data_ready, _data_part)]


def _start_ready(run: Run, workers) -> None:
    """Start the ``BACKGROUND`` parts whose inputs are known and whose step is still to come."""
    if workers is None:
        return
    for key, step, ready, part in BACKGROUND:
        if key in run.jobs or step not in STEPS or step in run.completed or not ready(run):
            continue
        run.jobs[key] = workers.start(part, run)


def run_steps(run: Run, after_step=None) -> None:
    """``STEPS`` in order on ``run``, with the ``BACKGROUND`` parts in child processes where
    ``flutter.app.parallel.enabled()``; ``after_step(step)`` is called after each step. The
    workers must be active (``with parallel.Workers()``) for the figures to render in children."""
    from . import parallel

    workers = parallel.current()
    _start_ready(run, workers)   # what needs nothing computed (the oscillating A(ik) of the fits)
    if workers is not None:
        _warm_up_text()
    for step in STEPS:
        step(run)
        run.completed.append(step)
        _start_ready(run, workers)
        if workers is not None and step is not STEPS[-1]:
            workers.flush_figures()   # the step's figures in one child (the last step's: join_figures)
        if after_step is not None:
            after_step(step)


def _warm_up_text() -> None:
    """Draw a tiny figure with plain and math text once in this process, so that every figure job
    starts with the fonts loaded and the mathtext parser built (each paid them again otherwise),
    and load PIL's image plug-ins, which the first ``Image.save`` of each child imported (five modules)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from PIL import Image

    fig = Figure(figsize=(1.0, 1.0), dpi=20)
    ax = fig.add_subplot()
    ax.set_title(r"warm-up $h_r$")
    ax.set_xlabel("x")
    FigureCanvasAgg(fig).draw()
    Image.preinit()


# ----------------------------------------------------------------------------- sections


def _points_table(result, altitudes) -> str:
    head = ["kind", "density [kg/m³]"] + (["altitude [m]"] if altitudes is not None else []) + \
        ["true airspeed [m/s]", "equivalent airspeed [m/s]", "frequency [Hz]", "reduced frequency k [–]",
         "dynamic pressure [Pa]", "mode", "eigenvector at the point", "coalescing with"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    names = {(b.name, b.density_kg_m3): b for b in result.branches}
    for row, c in zip(console.point_rows(result, altitudes), console.ordered_points(result)):
        cells = row[:2] + ([row[2]] if altitudes is not None else []) + row[3:8]
        cells.append(c.branch_label or c.branch)
        cells.append(console.point_shares(c) or "–")
        partner = names.get((c.coalescing[1], c.density_kg_m3)) if len(c.coalescing) == 2 else None
        cells.append("–" if partner is None else f"{partner.name} ({c.partner_frequency_hz:.2f} Hz at this speed)")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def summary_section(run: Run):
    """The flutter and divergence table first, with the no-flutter statements and the required damping."""
    result = run.data.get("flutter")
    if result is None:
        return None
    flight = run.case.sections["flight"]
    parts = ["## Summary", "",
             f"Method: {console.method_title(result.method)}; {console.mach_line(result)}. Reduced frequency "
             f"k = ω b_ref / U with b_ref = {result.reference_length_name} = {result.reference_length_m:.4g} m; "
             "equivalent airspeed = true airspeed × √(ρ / 1.225 kg/m³)." +
             (" Speeds were given as equivalent airspeed: the true-airspeed grid differs per density."
              if flight.equivalent else ""), ""]
    if result.flutter or result.divergence:
        parts.append(_points_table(result, flight.altitudes_m))
    parts += [f"- {line.replace('kg/m^3', 'kg/m³')}" for line in console.no_flutter_lines(result)]
    crossings = result.required_damping_crossings()
    if result.g_required is not None:
        parts.append("")
        if crossings:
            parts.append(f"Required damping g = {result.g_required:g} is crossed by:")
            parts.append("")
            parts += [f"- {d['branch']} at {d['speed_m_s']:.2f} m/s, "
                      f"{d['frequency_hz']:.3f} Hz, density {d['density_kg_m3']:.4g} kg/m³"
                      f" ({'rising' if d['rising'] else 'falling'})" for d in crossings]
        else:
            parts.append(f"No branch crosses the required damping g = {result.g_required:g}.")
    if result.model_range:
        parts += ["", "Outside the model's range (docs/limits.md):", ""]
        parts += [f"- {d['message'].replace('kg/m^3', 'kg/m³')}" for d in result.model_range]
    from flutter.sweep.summary import hump_lines, least_damping_rows, margin_lines

    head, rows = least_damping_rows(result, flight.altitudes_m)
    if rows:
        parts += ["", "Least damping of each branch in the speed range (docs/results.md §6):", "",
                  "| " + " | ".join(h.replace("kg/m^3", "kg/m³") for h in head) + " |", "|" + "---|" * len(head)]
        parts += ["| " + " | ".join(c or "–" for c in r) + " |" for r in rows]
    notes = hump_lines(result) + margin_lines(result, flight.altitudes_m)
    if notes:
        parts.append("")
        parts += [f"- {line.strip().replace('kg/m^3', 'kg/m³')}" for line in notes]
    return "\n".join(parts) + "\n", []


def _aero_sentence(case, run) -> str:
    from flutter.casefile import TWO_D_MODELS

    a = case.aero
    if a.model == "typical_section_theodorsen":
        return "Aerodynamics: two-dimensional thin-airfoil theory with Theodorsen's exact function C(k)."
    if a.model in TWO_D_MODELS:
        return (f"Aerodynamics: two-dimensional thin-airfoil theory with Stark's indicial approximation "
                f"φ(t) = 1/(1 + t/T)^{a.phi_exponent}, T = {a.T:g} semichords/U.")
    ind = run.data.get("indicial")
    T = a.T if a.T is not None else (ind.T_mean if ind is not None else float("nan"))
    g = case.make_grid()
    motion = "symmetric" if a.symmetry == 1 else "antisymmetric"
    scheme = "Stark's pressure differences (Eqs. 24-26)" if a.pressure == "stark" else \
        "the second-order continuous pressure scheme"
    return (f"Aerodynamics: Stark's doublet-element method for incompressible flow, {motion} motion about the root; "
            f"{g.n_elements} elements on the half wing ({case.grid.i_s} chordwise in the root strip × "
            f"{case.grid.j_s} spanwise strips), {case.grid.steps} time steps, {scheme}; "
            + (f"the unsteady forces use φ(t) = 1/(1 + t/T)^{a.phi_exponent} with T = {T:.4f} root semichords/U "
               f"(Eq. 34)." if a.transfer == "phi" else
               "the unsteady forces of the flutter analysis are the model named below.")
            + _mach_sentence(case))


def _mach_sentence(case) -> str:
    """What the flutter analysis's A(ik) is at a Mach number M > 0 (the indicial march stays incompressible)."""
    mach = pipeline.case_mach(case)
    if mach == 0:
        return ""
    return (f" The A(ik) of the flutter analysis is the oscillating solver's at Mach {mach:g} (subsonic compressible "
            "flow); the indicial coefficients and Stark's figures are those of incompressible flow.")


def _structure_sentence(case, modal) -> str:
    section = case.sections["structure"]
    f = ", ".join(f"{v:.3g}" for v in modal.natural_frequencies_hz)
    text = (f"Structure: {section.spec.prose or section.kind}, coordinates {', '.join(modal.names)}; "
            f"natural frequencies in vacuo {f} Hz.")
    d = section.damping
    if d is None:
        text += " Damping: none (undamped structure)."
    else:
        what = "structural damping g" if d.key == "structural_damping" else "damping ratios ζ"
        text += f" Damping: {what} = {', '.join(f'{v:g}' for v in d.values)} per {d.basis} mode."
    return text


def _flight_sentence(flight) -> str:
    dens = ", ".join(f"{d:.4g}" for d in flight.densities_kg_m3)
    text = f"Flight: density {dens} kg/m³"
    if flight.altitudes_m is not None:
        text += f" (altitudes {', '.join(f'{z:g}' for z in flight.altitudes_m)} m, 1976 standard atmosphere)"
    if flight.temperature_offset_k:
        text += f", ISA {flight.temperature_offset_k:+g} K"
    U = flight.speeds_m_s
    kind = "equivalent" if flight.equivalent else "true"
    mach = f"Mach {flight.mach:g}" + (" (incompressible)" if flight.mach == 0 else "")
    return text + f"; {U.size} {kind} airspeeds from {U[0]:.4g} to {U[-1]:.4g} m/s; aerodynamics at {mach}."


def model_section(run: Run):
    """The model in one paragraph (aerodynamics, grid, structure, damping, flight), then the mode shapes."""
    case = run.case
    parts = [_aero_sentence(case, run)]
    modal = run.data.get("modal")
    if modal is not None:
        parts.append(_structure_sentence(case, modal))
    if "flight" in case.sections:
        parts.append(_flight_sentence(case.sections["flight"]))
    figures = ["mode_shapes.png"] if "mode_shapes.png" in run.files else []
    text = "## Model\n\n" + " ".join(parts) + "\n"
    record = run.results.get("flutter_aero_model")
    if record is not None:
        text += "\n" + _aero_model_section(record)
    if figures:
        text += "\n![Natural modes of the structure](mode_shapes.png)\n"
    if "fe_modes.png" in run.files:
        figures.append("fe_modes.png")
        text += "\n![FE modes splined onto the grid, the FE nodes as markers](fe_modes.png)\n"
    return text, figures


def matched_section(run: Run):
    """The matched-point analysis (``flight.matched_point``): one line per altitude and its figure."""
    matched = run.data.get("matched")
    if matched is None:
        return None
    head, *lines = matched.summary_lines()
    text = ("## Matched-point flutter\n\n" + head + "\n\n"
            + "".join(f"- {line.strip().replace('kg/m^3', 'kg/m³')}\n" for line in lines))
    text += ("\n![Flutter speed and frequency against the Mach number of the aerodynamics: the fixed-Mach "
             "curves, the lines V = M a(h) and the matched points](matched_point.png)\n")
    return text, ["matched_point.png"]


def flutter_section(run: Run):
    """V-g, V-f and root locus, then the branch table, checks and flags."""
    from .report_flutter import FIGURES, markdown_section

    result = run.data.get("flutter")
    if result is None:
        return None
    text = markdown_section(result)
    found = run.data.get("grid_error", ())
    if found:
        text += ("\nDiscretization error (companion grids, docs/validation.md §11):\n\n"
                 + "".join(f"- {e.text()}\n" for e in found))
    return text, list(FIGURES.values())


def _contributed(key):
    def section(run: Run):
        return run.contributed.get(key)

    section.__name__ = f"{key}_section"
    section.__doc__ = f"What a step put into ``run.contributed[{key!r}]`` (module docstring)."
    return section


def aerodynamics_section(run: Run):
    """Stark's Figs. 2-4 for this case and the tables of steady limits, deficiencies, apparent masses."""
    ind = run.data.get("indicial")
    if ind is None:
        return None
    text = _indicial_section(run.case, ind) + "\n" + _transfer_section(run.data["transfer_check"])
    return text, ["fig2_deficiency.png", "fig3_generalized_theodorsen.png", "fig4_transfer.png"]


#: The report, in order (module docstring): (key, section(run) -> (markdown, figures) or None).
REPORT_SECTIONS = [
    ("summary", summary_section),
    ("model", model_section),
    ("flutter", flutter_section),
    ("matched_point", matched_section),
    ("approximations", _contributed("approximations")),   # rational approximations and root loci
    ("responses", _contributed("responses")),             # time responses
    ("aerodynamics", aerodynamics_section),
]


def run_all(case, folder: Path, Progress, with_summary: bool = False, on_summary=None, **options):
    """Run ``STEPS`` for ``case``, write results.json and the report into ``folder``.

    ``options`` reach the steps as ``run.options`` (``axis``: the V-g/V-f horizontal axis).
    Returns the written file names; with ``with_summary`` also the console summary (or "") and
    the warnings (``flutter.app.console``).

    ``on_summary(summary, warnings)``, when given, is called as soon as ``flutter_step`` is done,
    before the approximations, responses, figures of later steps and the report: the flutter table
    is known then, and the user should not wait for the rest of the run to see it.
    """
    from . import parallel

    run = Run(case=case, folder=Path(folder), Progress=Progress, results=pipeline.header(case, "run"),
              options=options)

    def summary(step):
        if step is flutter_step and on_summary is not None:
            on_summary(*_summary_and_warnings(run))

    with parallel.quiet_collector(), parallel.Workers() if parallel.enabled() else nullcontext() as workers:
        run_steps(run, after_step=summary)
        if workers is not None:
            workers.draw_pending()   # the last step's figures, while the other batches draw
        run.files.append(write_json(run.folder / "results.json", run.results).name)
        sections = [out for _, section in REPORT_SECTIONS if (out := section(run)) is not None]
        text = _markdown(case, [md for md, _ in sections])
        run.files.append(write_text(run.folder / "report.md", text).name)
        if workers is not None:
            workers.join_figures()   # the report embeds them: wait for the batches
        run.files.append(write_text(run.folder / "report.html", _html(case, text, run.folder)).name)
    if not with_summary:
        return run.files
    return (run.files, *_summary_and_warnings(run))


def _summary_and_warnings(run: Run):
    """The console summary of the run's flutter result (or "") and its warnings."""
    result = run.data.get("flutter")
    if result is None:
        missing = [s for s in ("structure", "flight") if s not in run.case.sections]
        return (f"No flutter analysis: the case has no [{'] and ['.join(missing)}] "
                f"table{'s' if len(missing) > 1 else ''} "
                f"(aerodynamics only: the indicial coefficients, T and Stark's figures are in the report)"
                if missing else ""), []
    flight = run.case.sections["flight"]
    text = console.summary(result, run.case.name, flight.altitudes_m, flight.equivalent,
                           notes=[e.text() for e in run.data.get("grid_error", ())])
    matched = run.data.get("matched")
    if matched is None:
        return text, console.warnings(result)
    text += "\n" + "\n".join(matched.summary_lines()) + "\n"
    return text, console.warnings(result) + matched.warnings()


# ----------------------------------------------------------------------------- figures and tables of Stark's paper


#: Why each 3-D choice of ``aero.transfer`` is what it is (docs/validation.md, "Which A(p) a
#: flutter run uses").
_TRANSFER_WHY = {
    "phi_frequency": "the default: the most accurate lag-free model of the accuracy table in docs/validation.md "
                     "(Eq. 34 with its constants and T fitted to the oscillating solver's A(ik) at 6 values of k; "
                     "the phi model of Stark's pressure scheme is first order in the element size)",
    "phi": "selected by `aero.transfer` = 'phi': Eq. 34 from the indicial coefficients of the case's pressure "
           "scheme (Stark's single-T phi model)",
    "roger": "selected by `aero.transfer` = 'roger': Roger's rational fit with 4 lags to the oscillating solver "
             "(adds aerodynamic-lag roots)",
    "minimum_state": "selected by `aero.transfer` = 'minimum_state': Karpel's minimum-state fit with 4 lag states "
                     "to the oscillating solver (adds aerodynamic-lag roots)",
    "tabulated": "the oscillating solver's own A(ik) at 49 values of k, splined in k, with the p-k or k method: the "
                 "default of a compressible case, whose fits stray from the k-method by up to 5 % at M >= 0.5 "
                 "(docs/validation.md §13)",
}


def _transfer_why(name: str) -> str:
    """The report's reason for a 3-D ``aero.transfer``: the measured one of the built-in choices,
    else the spec's own summary (a fit form registered at run time, docs/extending.md)."""
    if name in _TRANSFER_WHY:
        return _TRANSFER_WHY[name]
    from aero.rational import FITS

    return f"selected by `aero.transfer` = '{name}': {FITS.spec(name).summary}"


def _aero_model_record(case, aero) -> dict:
    """Which A(p) the flutter analysis uses and why (results.json and the report)."""
    from flutter.casefile import TWO_D_MODELS

    if case.aero.model in TWO_D_MODELS:
        return {"model": case.aero.model, "why": "the case's 2-D `aero.model`"}
    record = {"model": case.aero.transfer, "why": _transfer_why(case.aero.transfer)}
    if hasattr(aero, "T"):
        record["T"] = float(aero.T)
    if hasattr(aero, "k_max") and not hasattr(aero, "fit_error"):       # the tabulated A(ik)
        record["tabulated_k"] = [float(k) for k in aero.k]
    fit_error = getattr(aero, "fit_error", None)
    if fit_error is not None:
        record["fit_error_max"] = float(fit_error.max())
        k_fit = aero.k_fit if hasattr(aero, "k_fit") else aero.k      # PhiFrequencyModel.k is phi's exponent
        record["fit_k"] = [float(k) for k in k_fit]
    return record


def _aero_model_section(record) -> str:
    text = f"Aerodynamic model of the flutter analysis: `{record['model']}`, {record['why']}."
    if "T" in record and record["model"] == "phi":
        text += f" T = {record['T']:.4f} L/U."
    elif "T" in record:   # one T per report: the fit's own parameter, named as such
        text += (f" Fitted T of `{record['model']}` = {record['T']:.4f} L/U (a parameter of this fit, not the "
                 "indicial coefficients' T of the aerodynamics section).")
    if "fit_error_max" in record:
        text += (f" Largest fit error per entry (scaled by the entry's max over k) at the {len(record['fit_k'])} "
                 f"fitted k: {100 * record['fit_error_max']:.3f} %.")
    return text + "\n"


def _theodorsen_figure(case, indicial, folder: Path) -> str:
    """Stark's Fig. 3 for the case's phi: 1 - pT F_k(pT)/2 on p = i omega, with C(k) and Garrick."""
    from aero.plots import plot_generalized_theodorsen

    T = case.aero.T or indicial.T_mean
    fig, _ = plot_generalized_theodorsen(T=T, k=indicial.exponent)
    return save_figure(fig, folder / "fig3_generalized_theodorsen.png").name


def _transfer_figure(case, schemes, folder: Path) -> dict:
    """Stark's Fig. 4: A_{1,n}(i omega) of the phi model (Eq. 34) against the oscillating solver on
    the same grid, n = the case's last mode (the flap rotation of the paper's case), omega in [0, 2];
    the phi models of every pressure scheme (``schemes``, the case's own first), with the largest
    deviation of each pair.
    """
    import numpy as np

    from aero.oscillating import oscillating_transfer
    from aero.plots import plot_transfer_comparison
    from aero.transfer import AeroModel

    omega = np.linspace(0.0, 2.0, 21)
    own = case.aero.pressure
    indicial = schemes[own]
    A_phi = {own: AeroModel.from_indicial(indicial, T=case.aero.T).A(1j * omega)}
    for name, result in schemes.items():
        if name != own:
            A_phi[name] = AeroModel.from_indicial(result).A(1j * omega)
    A_osc = oscillating_transfer(indicial.grid, pipeline.aero_modes(case), 1j * omega, case.aero.symmetry).A
    m, n = 0, len(indicial.modes) - 1
    label = lambda name: f"Stark's φ approximation, {name} pressure"
    fig, _ = plot_transfer_comparison(omega, A_phi[own], A_osc, m, n, labels=(label(own), "oscillating solver"),
                                      extra=[(label(k), A) for k, A in A_phi.items() if k != own])
    scale = np.max(np.abs(A_osc), axis=0)
    scale = np.where(scale > 0, scale, 1.0)
    deviation = {k: np.max(np.abs(A - A_osc), axis=0) / scale for k, A in A_phi.items()}
    return {"figure": save_figure(fig, folder / "fig4_transfer.png").name, "omega": omega,
            "pair": [indicial.modes[m], indicial.modes[n]], "pressure": own,
            "A_phi": A_phi[own][:, m, n], "A_oscillating": A_osc[:, m, n],
            "max_deviation_over_max_abs": deviation[own],
            "by_pressure": {k: {"A_phi": A[:, m, n], "max_deviation_over_max_abs": deviation[k],
                                "T": float(schemes[k].T_mean)} for k, A in A_phi.items()},
            "modes": list(indicial.modes)}


def _transfer_section(check) -> str:
    m, n = check["pair"]
    i, j = check["modes"].index(m), check["modes"].index(n)
    lines = []
    for name, entry in check["by_pressure"].items():
        d = entry["max_deviation_over_max_abs"]
        own = " (this case's)" if name == check["pressure"] else ""
        lines.append(f"- {name} pressure scheme{own}, T = {entry['T']:.4f} L/U: {100 * d[i, j]:.2f} %; "
                     f"over all pairs {100 * d.min():.2f} ... {100 * d.max():.2f} %")
    return ("### Transfer functions: Stark's φ approximation against the oscillating-surface solution (Fig. 4)\n\n"
            f"A_{{{m}, {n}}}(iω) for reduced frequencies ω L/U in [0, 2]; largest difference over the largest "
            "value, in percent:\n\n" + "\n".join(lines) +
            "\n\nStark's pressure (Eqs. 24-26) differs from the oscillating solver at first order in the element "
            "size; the continuous scheme is second order in time and consistent with it (docs/validation.md "
            "section 6, docs/oscillating.md).\n")



def _matrix_md(names, a, fmt="{:.4f}") -> str:
    head = "| m \\ n | " + " | ".join(names) + " |\n|---|" + "---|" * len(names) + "\n"
    rows = "".join(f"| {names[m]} | " + " | ".join(fmt.format(v) for v in a[m]) + " |\n" for m in range(len(names)))
    return head + rows


def _indicial_section(case, res) -> str:
    names = list(res.modes)
    g = res.grid
    sym = "symmetric" if res.symmetry == 1 else "antisymmetric"
    return (
        "## Aerodynamics: indicial coefficients (Stark Eqs. 14-26)\n\n"
        f"{g.n_elements} elements on the half wing ({g.i_s} chordwise in the root strip, {g.j_s} spanwise strips; "
        f"element size {2 * g.dx:.5f} × {2 * g.dy:.5f} root semichords L); {res.t.size} time steps of "
        f"{2 * g.dx:.5f} L/U to t = {res.t[-1]:.3f} L/U; {sym} motion; pressure scheme '{res.pressure}'.\n\n"
        f"Characteristic time of φ(t) = 1/(1 + t/T)^{res.exponent}: T = {res.T_mean:.4f} L/U = "
        f"{res.T_semispan:.4f} semispan/U (mean over {int(res.T_used.sum())} mode pairs).\n\n"
        "![Normalized deficiency functions (Stark Fig. 2)](fig2_deficiency.png)\n\n"
        "![Generalized Theodorsen function (Stark Fig. 3)](fig3_generalized_theodorsen.png)\n\n"
        "![Transfer function against the oscillating-surface solution (Stark Fig. 4)](fig4_transfer.png)\n\n"
        "### Steady limits K²(∞) [–] (rows: weighting mode, columns: motion mode)\n\n" + _matrix_md(names, res.K_inf[1]) +
        "\n### Initial deficiencies C²(0) [–]\n\n" + _matrix_md(names, res.C0[1]) +
        "\n### Apparent masses D² [–]\n\n" + _matrix_md(names, res.D[1]) +
        f"\nRelative residuals of the linear solves: {', '.join(f'{k} {v:.1e}' for k, v in res.residuals.items())}.\n"
    )




def _markdown(case, sections) -> str:
    head = f"# Flutter analysis: {case.name}\n\n{case.description}\n\n" + \
        (f"Source: {case.source}\n\n" if case.source else "")
    return head + "\n".join(sections)


CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,Helvetica,Arial,sans-serif;line-height:1.5;
color:#1d232a;background:#fff;margin:0}
main{max-width:1240px;margin:0 auto;padding:1.5rem 2rem 4rem;box-sizing:border-box}
h1{font-size:1.7rem;margin:.5rem 0 .25rem;border-bottom:2px solid #2b5797;padding-bottom:.3rem}
h2{font-size:1.3rem;margin-top:2.2rem;color:#2b5797;border-bottom:1px solid #d0d7de;padding-bottom:.2rem}
h3{font-size:1.05rem;margin-top:1.5rem}
table{border-collapse:collapse;margin:.8rem 0;font-size:.9rem;max-width:100%}
th,td{border:1px solid #d0d7de;padding:.3rem .5rem;text-align:left;vertical-align:top;overflow-wrap:break-word}
td.num{text-align:right;white-space:nowrap;font-variant-numeric:tabular-nums}
th{background:#f0f3f6;font-weight:600}
th.num{text-align:right}
tr:nth-child(even) td{background:#fafbfc}
figure{margin:1.2rem 0}
figure img{max-width:100%;height:auto;display:block;border:1px solid #e5e8eb;box-sizing:border-box}
figcaption{font-size:.85rem;color:#57606a;margin-top:.3rem}
code{background:#f0f3f6;padding:0 .2rem;border-radius:3px}
"""


def _inline(text: str) -> str:
    """Escape, then render `code` spans."""
    parts = html.escape(text).split("`")
    return "".join(f"<code>{p}</code>" if i % 2 else p for i, p in enumerate(parts))


def png_info(data: bytes) -> dict:
    """Pixel size, resolution and text chunks of a PNG: {"width", "height" [px], "dpi" (None without a
    pHYs chunk in metres), "text": {key: value}} (the PNG specification's IHDR, pHYs and tEXt chunks)."""
    import struct

    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("not a PNG file")
    info = {"width": None, "height": None, "dpi": None, "text": {}}
    pos = 8
    while pos + 8 <= len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            info["width"], info["height"] = struct.unpack(">II", body[:8])
        elif kind == b"pHYs" and body[8:9] == b"\x01":
            info["dpi"] = struct.unpack(">I", body[:4])[0] * 0.0254
        elif kind == b"tEXt" and b"\x00" in body:
            key, value = body.split(b"\x00", 1)
            info["text"][key.decode("latin-1")] = value.decode("latin-1")
        elif kind == b"IEND":
            break
        pos += 12 + length
    return info


def _image(src: str, alt: str, folder: Path | None) -> str:
    """A figure at its natural size: ``width``/``height`` its pixels (1 PNG pixel = 1 CSS px, so never
    up-scaled and sharp), ``max-width: 100%`` so a wider one shrinks to the column; ``data-legend-px``
    the smallest legend font in PNG pixels (``flutter.app.output.LEGEND_PX_KEY``)."""
    from .output import LEGEND_PX_KEY

    path = None if folder is None else Path(folder) / src
    size = ""
    if path is not None and path.is_file():
        raw = path.read_bytes()
        url = f"data:image/png;base64,{base64.b64encode(raw).decode('ascii')}"
        try:
            info = png_info(raw)
        except ValueError:
            info = None
        if info and info["width"]:
            size = f" width=\"{info['width']}\" height=\"{info['height']}\""
            if LEGEND_PX_KEY in info["text"]:
                size += f" data-legend-px=\"{html.escape(info['text'][LEGEND_PX_KEY])}\""
    else:
        url = html.escape(src)
    return (f"<figure><img src=\"{url}\" alt=\"{html.escape(alt)}\"{size}>"
            f"<figcaption>{html.escape(alt)}</figcaption></figure>")


_NUMBER = re.compile(r"[-+−]?(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?( ?%)?|[–-]")


def _numeric(cell: str) -> bool:
    """A table cell that is a number (or a dash for none): right-aligned in report.html."""
    return bool(_NUMBER.fullmatch(cell.strip().strip("`")))


def _html(case, markdown_text: str, folder: Path | None = None) -> str:
    """The report as one HTML page: headings, tables (first row the header), lists, paragraphs and
    the figures of ``folder`` embedded as data URIs."""
    out, table, items = [], [], []
    for line in markdown_text.splitlines() + [""]:
        if line.startswith("- "):
            items.append(f"<li>{_inline(line[2:])}</li>")
            continue
        if items:
            out.append("<ul>" + "".join(items) + "</ul>")
            items = []
        if line.startswith("|"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if not set("".join(cells)) <= set("-"):
                table.append(cells)
            continue
        if table:
            cls = [' class="num"' if table[1:] and all(_numeric(r[i]) for r in table[1:] if i < len(r)) else ""
                   for i in range(max(len(r) for r in table))]
            head = "<thead><tr>" + "".join(f"<th{cls[i]}>{_inline(c)}</th>" for i, c in enumerate(table[0])) + \
                "</tr></thead>"
            body = "".join("<tr>" + "".join(f"<td{cls[i]}>{_inline(c)}</td>" for i, c in enumerate(r)) + "</tr>"
                           for r in table[1:])
            out.append(f"<table>{head}<tbody>{body}</tbody></table>")
            table = []
        if line.startswith("#"):
            level = len(line) - len(line.lstrip("#"))
            title = line.lstrip("#").strip()
            slug = "".join(ch if ch.isalnum() else "-" for ch in title.lower()).strip("-")
            out.append(f"<h{level} id=\"{html.escape(slug)}\">{_inline(title)}</h{level}>")
        elif line.startswith("!["):
            alt, src = line[2:].split("](")
            out.append(_image(src.rstrip(")"), alt, folder))
        elif line.strip():
            out.append(f"<p>{_inline(line)}</p>")
    return ("<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
            f"<title>Flutter analysis: {html.escape(case.name)}</title><style>{CSS}</style></head>"
            "<body><main>\n" + "\n".join(out) + "\n</main></body></html>\n")
