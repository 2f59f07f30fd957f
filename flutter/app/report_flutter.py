"""The flutter part of ``run``: figures, the results.json entry and a report.md section.

``flutter_outputs(case, folder, ...)`` is what ``flutter.app.report.run_all`` calls after the
indicial step (it reuses the indicial result): V-g, V-f and root-locus figures in ``folder``, the
``FlutterResult``, its JSON dictionary and a short markdown section.
"""
from __future__ import annotations

from pathlib import Path

from . import pipeline
from .output import save_figure

FIGURES = {"vg": "flutter_vg.png", "vf": "flutter_vf.png", "locus": "flutter_locus.png"}


def flutter_outputs(case, folder: Path, indicial_result=None, progress=None, axis: str = "speed", aero=None,
                    on_figure=None, vg_range: str = "default", result=None):
    """Run the case's flutter analysis and write its figures into ``folder``.

    ``axis`` is the horizontal axis of the V-g and V-f figures: "speed", "k" or "1/k"
    (``flutter.plots.AXES``); ``aero`` the A(p) to use (default ``pipeline.aero_model(case,
    indicial_result)``); ``on_figure()``, if given, is called after each figure is saved (progress);
    ``vg_range`` the V-g figure's vertical range ("default": within +-0.5 but every crossing and hump,
    "all": every branch's whole range; ``flutter.plots.sweep.g_limits``); ``result`` a sweep of this
    case already computed (then only the figures are made).

    Returns
    -------
    result : FlutterResult
    files : list of str
        Names of the figure files written.
    section : str
        Markdown section for report.md.
    """
    if result is None:
        result = pipeline.flutter(case, progress=progress, aero=aero, indicial_result=indicial_result)
    files = []
    altitudes = case.sections["flight"].altitudes_m
    for kind, name in FIGURES.items():
        options = {"altitudes_m": altitudes, **({} if kind == "locus" else {"x": axis}),
                   **({"g_range": vg_range} if kind == "vg" else {})}
        fig, _ = result.plot(kind, **options)
        files.append(save_figure(fig, Path(folder) / name).name)
        if on_figure is not None:
            on_figure()
    return result, files, markdown_section(result)


CAPTIONS = {"vg": "Damping against airspeed (V-g)", "vf": "Frequency against airspeed (V-f)",
            "locus": "Roots in the complex plane as the airspeed increases (root locus)"}


def markdown_section(result) -> str:
    """The flutter figures (full width), then the branches, checks and flags of a FlutterResult."""
    from .console import method_title

    lines = ["## Flutter: damping, frequency and roots against airspeed", ""]
    method = method_title(result.method)
    lines.append(f"{method[0].upper() + method[1:]}. Speeds {result.speeds_m_s[0]:.4g} ... "
                 f"{result.speeds_m_s[-1]:.4g} m/s, densities {', '.join(f'{d:.4g}' for d in result.densities_kg_m3)} "
                 "kg/m³. Flutter points are marked F, divergence points D.")
    lines.append("")
    lines += [f"![{CAPTIONS[k]}]({v})\n" for k, v in FIGURES.items()]
    lines += ["### Branches", "",
              "Each branch is a root of the flutter equation followed against airspeed, numbered by its frequency "
              "at the lowest speed (\"mode N\", the name every output uses); participation is the diagonal "
              "kinetic-energy share |v_j|² M_jj / Σ of the eigenvector in each coordinate (and its share in each "
              "natural mode), docs/flutter.md §7.", "",
              "| branch | density [kg/m³] | frequency at the lowest speed [Hz] | lowest speed [m/s] | participation |",
              "|---|---|---|---|---|"]
    for b in sorted(result.branches, key=lambda b: (b.density_kg_m3, b.index)):
        j = b.lowest
        if j is None:
            continue
        share = b.label.split(": ", 1)[1] if ": " in b.label else ""
        lines.append(f"| {b.name} | {b.density_kg_m3:.4g} | {b.frequency_hz[j]:.3f} | {b.speeds_m_s[j]:.4g} | "
                     f"{share} |")
    lines.append("")
    if result.count_checks:
        n_ok = sum(c.ok for c in result.count_checks)
        lines.append(f"Checks: the roots found equal the argument-principle count of det T inside the search region "
                     f"at {n_ok} of {len(result.count_checks)} speeds; largest relative residual "
                     f"{result.max_residual:.1e}.")
    for h in result.humps:
        lines.append(f"Hump: {h.branch} (density {h.density_kg_m3:.4g} kg/m³) reaches g = {h.damping_g:.4f} at "
                     f"{h.speed_m_s:.4g} m/s without crossing zero.")
    for u in result.unstable_at_start:
        lines.append(f"Unstable from the first speed: {u['branch']} (density {u['density_kg_m3']:.4g} kg/m³), "
                     f"g = {u['damping_g']:.2e} at {u['speed_m_s']:g} m/s.")
    if result.flags:
        lines += ["", "Warnings:", ""]
        lines += [f"- {f}" for f in result.flags]
    lines.append("")
    return "\n".join(lines)
