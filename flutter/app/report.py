"""The ``run`` pipeline: every analysis a case asks for, its figures, results.json and a report."""
from __future__ import annotations

import html
from pathlib import Path


from . import pipeline
from .output import save_figure, write_json, write_text


def run_all(case, folder: Path, Progress) -> list:
    """Run the pipeline for ``case`` and write everything into ``folder``; returns file names.

    Steps: indicial coefficients (3-D cases) -> A(p) -> structure -> flutter (cases with a
    ``[flight]`` table) -> rational approximations (cases with ``[approximations]``), each with
    its figures, one results.json and report.md/report.html.
    """
    from flutter.casefile import TWO_D_MODELS
    from .report_flutter import flutter_outputs

    files, sections = [], []
    results = pipeline.header(case, "run")
    indicial = None
    if case.aero.model not in TWO_D_MODELS:
        schemes = pipeline.indicial_schemes(case, Progress("indicial steps"))
        indicial = schemes[case.aero.pressure]
        fig, _ = indicial.plot()
        files.append(save_figure(fig, folder / "fig2_deficiency.png").name)
        results["indicial"] = indicial.to_dict()
        sections.append(_indicial_section(case, indicial))
        files.append(_theodorsen_figure(case, indicial, folder))
        comparison = _transfer_figure(case, schemes, folder)
        files.append(comparison.pop("figure"))
        results["transfer_check"] = comparison
        sections.append(_transfer_section(comparison))
    if "structure" in case.sections:
        modal = pipeline.modal_model(case)
        results["modes"] = {"modes": list(modal.names), "natural_frequencies_hz": modal.natural_frequencies_hz}
        sections.append(_modes_section(modal))
    if "flight" in case.sections and "structure" in case.sections:
        aero = pipeline.aero_model(case, indicial)
        results["flutter_aero_model"] = _aero_model_record(case, aero)
        sections.append(_aero_model_section(results["flutter_aero_model"]))
        flutter, figures, section = flutter_outputs(case, folder, indicial, progress=Progress("flutter speeds"),
                                                    aero=aero)
        files += figures
        results["flutter"] = flutter.to_dict()
        sections.append(section)
    if "approximations" in case.sections:
        from .approximations import report_outputs

        payload, figures, section = report_outputs(case, folder, indicial)
        files += figures
        results["approximations"] = {k: payload[k] for k in ("source", "fits", "models", "reference",
                                                              "flutter_table")}
        sections.append(section)
    if "response" in case.sections and "structure" in case.sections:
        from .report_response import response_outputs

        extra, figures, section = response_outputs(case, folder, indicial)
        results.update(extra)
        files += figures
        sections.append(section)
    files.append(write_json(folder / "results.json", results).name)
    text = _markdown(case, sections)
    files.append(write_text(folder / "report.md", text).name)
    files.append(write_text(folder / "report.html", _html(case, text)).name)
    return files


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
}


def _aero_model_record(case, aero) -> dict:
    """Which A(p) the flutter analysis uses and why (results.json and the report)."""
    from flutter.casefile import TWO_D_MODELS

    if case.aero.model in TWO_D_MODELS:
        return {"model": case.aero.model, "why": "the case's 2-D `aero.model`"}
    record = {"model": case.aero.transfer, "why": _TRANSFER_WHY[case.aero.transfer]}
    if hasattr(aero, "T"):
        record["T"] = float(aero.T)
    fit_error = getattr(aero, "fit_error", None)
    if fit_error is not None:
        record["fit_error_max"] = float(fit_error.max())
        record["fit_k"] = [float(k) for k in (getattr(aero, "k_fit", None) if hasattr(aero, "k_fit") else aero.k)]
    return record


def _aero_model_section(record) -> str:
    text = f"## Aerodynamic model of the flutter analysis\n\n`{record['model']}`: {record['why']}."
    if "T" in record:
        text += f" T = {record['T']:.4f} L/U."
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
    label = lambda name: f"phi model, {name} pressure"  # noqa: E731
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
    return ("## Transfer functions: phi model against the oscillating solver (Stark Fig. 4)\n\n"
            f"A_{{{m}, {n}}}(i omega), omega in [0, 2], max |A_phi - A_osc| / max |A_osc|:\n\n" + "\n".join(lines) +
            "\n\nStark's pressure (Eqs. 24-26) differs from the oscillating solver at first order in the element "
            "size; the continuous scheme is second order in time and consistent with it (docs/validation.md "
            "section 6, docs/oscillating.md).\n\n![Transfer function](fig4_transfer.png)\n")


def _modes_section(modal) -> str:
    freqs = ", ".join(f"{f:.4g}" for f in modal.natural_frequencies_hz)
    return (f"## Structure\n\nGeneralized coordinates: {', '.join(modal.names)}. "
            f"Natural frequencies (in vacuo): {freqs} Hz.\n")


def _matrix_md(names, a, fmt="{:.4f}") -> str:
    head = "| m \\ n | " + " | ".join(names) + " |\n|---|" + "---|" * len(names) + "\n"
    rows = "".join(f"| {names[m]} | " + " | ".join(fmt.format(v) for v in a[m]) + " |\n" for m in range(len(names)))
    return head + rows


def _indicial_section(case, res) -> str:
    names = list(res.modes)
    g = res.grid
    return (
        "## Indicial aerodynamics (Stark Eqs. 14-26)\n\n"
        f"Grid i_s = {g.i_s}, j_s = {g.j_s}: {g.n_elements} elements on the half wing, dx = {g.dx:.6f}, "
        f"dy = {g.dy:.6f}; {res.t.size} steps of 2dx to t = {res.t[-1]:.3f} L/U; symmetry s = {res.symmetry}; "
        f"pressure scheme '{res.pressure}' (aero.indicial.PRESSURES).\n\n"
        f"Characteristic time of phi = 1/(1 + t/T)^{res.exponent}: T = {res.T_mean:.4f} L/U = "
        f"{res.T_semispan:.4f} semispans (mean over {int(res.T_used.sum())} pairs).\n\n"
        "![Normalized deficiency functions](fig2_deficiency.png)\n\n"
        "![Generalized Theodorsen function](fig3_generalized_theodorsen.png)\n\n"
        "### Steady limits K2(inf)\n\n" + _matrix_md(names, res.K_inf[1]) +
        "\n### Initial deficiency C2(0)\n\n" + _matrix_md(names, res.C0[1]) +
        "\n### Apparent masses D2\n\n" + _matrix_md(names, res.D[1]) +
        f"\nSolve residuals: {', '.join(f'{k} {v:.1e}' for k, v in res.residuals.items())}.\n"
    )


def _markdown(case, sections) -> str:
    head = f"# flutter-analysis report: {case.name}\n\n{case.description}\n\nSource: {case.source}\n\n"
    return head + "\n".join(sections)


def _html(case, markdown_text: str) -> str:
    """A plain HTML rendering of the report (headings, tables, images, lists, paragraphs)."""
    out, table, items = [], [], []
    for line in markdown_text.splitlines() + [""]:
        if line.startswith("- "):
            items.append(f"<li>{html.escape(line[2:])}</li>")
            continue
        if items:
            out.append("<ul>" + "".join(items) + "</ul>")
            items = []
        if line.startswith("|"):
            cells = [html.escape(c.strip()) for c in line.strip("|").split("|")]
            if not set("".join(cells)) <= set("-"):
                table.append(cells)
            continue
        if table:
            rows = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in table)
            out.append(f"<table border='1' cellpadding='3'>{rows}</table>")
            table = []
        if line.startswith("#"):
            level = len(line) - len(line.lstrip("#"))
            out.append(f"<h{level}>{html.escape(line.lstrip('#').strip())}</h{level}>")
        elif line.startswith("!["):
            alt, src = line[2:].split("](")
            out.append(f"<p><img src='{html.escape(src.rstrip(')'))}' alt='{html.escape(alt)}' width='640'></p>")
        elif line.strip():
            out.append(f"<p>{html.escape(line)}</p>")
    return f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(case.name)}</title></head><body>" \
           + "\n".join(out) + "</body></html>\n"
