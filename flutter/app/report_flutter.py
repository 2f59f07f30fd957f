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


def flutter_outputs(case, folder: Path, indicial_result=None, progress=None, aero=None):
    """Run the case's flutter analysis and write its figures into ``folder``.

    ``aero``: the A(p) to use (default ``pipeline.aero_model(case, indicial_result)``).

    Returns
    -------
    result : FlutterResult
    files : list of str
        Names of the figure files written.
    section : str
        Markdown section for report.md.
    """
    result = pipeline.flutter(case, progress=progress, aero=aero, indicial_result=indicial_result)
    files = []
    for kind, name in FIGURES.items():
        fig, _ = result.plot(kind)
        files.append(save_figure(fig, Path(folder) / name).name)
    return result, files, markdown_section(result)


def markdown_section(result) -> str:
    """A short markdown summary of a FlutterResult (points, checks, flags, figures)."""
    lines = [f"## Flutter ({result.method})", ""]
    lines.append(f"Speeds {result.speeds_m_s[0]:g} ... {result.speeds_m_s[-1]:g} m/s ({result.speeds_m_s.size}), "
                 f"densities {', '.join(f'{d:g}' for d in result.densities_kg_m3)} kg/m^3, modes: "
                 f"{', '.join(result.modes)}.")
    lines.append("")
    if result.flutter or result.divergence:
        lines += ["| kind | density [kg/m^3] | speed [m/s] | frequency [Hz] | branch | onset |",
                  "|---|---|---|---|---|---|"]
        for c in (*result.flutter, *result.divergence):
            lines.append(f"| {c.kind} | {c.density_kg_m3:g} | {c.speed_m_s:.6g} | {c.frequency_hz:.6g} | {c.branch} | "
                         f"{'yes' if c.onset else 'no (recovery)'} |")
    else:
        lines.append("No flutter or divergence in the speed range.")
    lines.append("")
    if result.count_checks:
        n_ok = sum(c.ok for c in result.count_checks)
        lines.append(f"Count checks: roots found = winding-number count at {n_ok} of {len(result.count_checks)} "
                     f"speeds; largest relative residual {result.max_residual:.1e}.")
    for h in result.humps:
        lines.append(f"Hump: {h.branch} (rho = {h.density_kg_m3:g}) reaches g = {h.damping_g:.4f} at "
                     f"{h.speed_m_s:.4g} m/s.")
    for u in result.unstable_at_start:
        lines.append(f"Unstable from the first speed: {u['branch']} (rho = {u['density_kg_m3']:g}), "
                     f"g = {u['damping_g']:.2e} at {u['speed_m_s']:g} m/s.")
    if result.flags:
        lines.append("")
        lines.append("Flags:")
        lines += [f"- {f}" for f in result.flags]
    lines += ["", *(f"![{k}]({v})" for k, v in FIGURES.items()), ""]
    return "\n".join(lines)
