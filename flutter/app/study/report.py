"""The files of a study folder: study.csv, study.json, the figures and a self-contained report.html
(the ``run`` report's HTML renderer: headings, tables and the figures embedded as data URIs)."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path
from types import SimpleNamespace

__all__ = ["FIGURES", "MAX_REPORT_ROWS", "markdown", "write_outputs"]

#: The figure file of each plot kind.
FIGURES = {"line": "study_flutter_speed.png", "map": "study_flutter_map.png",
           "histogram": "study_flutter_histogram.png"}
#: Rows of the table shown in report.html (study.csv holds them all).
MAX_REPORT_ROWS = 200


def _save(fig, path: Path) -> None:
    """``save_figure`` to a temporary name in the folder, then rename (no half-written figure)."""
    from ..output import save_figure

    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".png", dir=path.parent)
    os.close(fd)
    try:
        save_figure(fig, tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_outputs(result, folder) -> list:
    """Write study.csv, study.json, the figure and report.html into ``folder``; returns the names."""
    from ..output import write_text
    from ..report import _html

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    result.to_csv(folder / "study.csv")
    result.to_json(folder / "study.json")
    names = ["study.csv", "study.json"]
    figure = None
    if any(r["flutter_speed_m_s"] is not None for r in result.table):
        kind = result.plot_kind()
        figure = FIGURES[kind]
        fig, _ = result.plot(kind)
        _save(fig, folder / figure)
        names.append(figure)
    text = markdown(result, figure)
    write_text(folder / "report.html", _html(SimpleNamespace(name=f"study {result.study.name}"), text, folder))
    names.append("report.html")
    return names


def _fmt(value) -> str:
    if value is None:
        return "–"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value).replace("|", "/")


def markdown(result, figure: str | None = None) -> str:
    """The report's text (rendered by the ``run`` report's HTML helper)."""
    s = result.study
    lines = [f"# Flutter study: {s.name}", ""]
    if s.description:
        lines += [s.description, ""]
    lines += [f"Base case: `{s.base.path}`; study file: `{s.path}`.", ""]
    for p in s.parameters:
        what = (f"{p.distribution} ({', '.join(f'{a:g}' for a in p.arguments)})" if p.random
                else f"{len(p.values)} values from {_fmt(p.values[0])} to {_fmt(p.values[-1])}")
        lines.append(f"- `{p.key}`: {what}")
    if s.parameters:
        how = (f"{s.samples} random samples (seed {s.seed})" if s.random else
               "every combination" if s.combine == "grid" else "element by element")
        lines += [f"- variants: {len(result.records)}, {how}", ""]
    lines += ["## Summary", ""] + [line.strip() for line in result.summary().splitlines()] + [""]
    if figure:
        lines += [f"![{s.name}: flutter speed]({figure})", ""]
    keys = list(s.keys)
    head = ["variant", *keys, "density kg/m^3", "flutter m/s", "f Hz", "k", "mode", "divergence m/s", "status"]
    lines += ["## Table", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    table = result.table
    for row in table[:MAX_REPORT_ROWS]:
        status = row["status"] if row["status"] == "ok" else f"failed: {row['reason']}"
        cells = [row["variant"], *(row[k] for k in keys), row["density_kg_m3"], row["flutter_speed_m_s"],
                 row["flutter_frequency_hz"], row["flutter_reduced_frequency"], row["flutter_branch"],
                 row["divergence_speed_m_s"], status]
        lines.append("| " + " | ".join(_fmt(c) for c in cells) + " |")
    if len(table) > MAX_REPORT_ROWS:
        lines += ["", f"({len(table) - MAX_REPORT_ROWS} more rows in study.csv)"]
    return "\n".join(lines) + "\n"
