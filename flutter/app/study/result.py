"""The result of a study: one table row per variant and density, its CSV/JSON, figures, report.

Columns of ``StudyResult.table`` (docs/studies.md): ``variant`` (index), ``hash`` (the variant's
content key), ``status`` ("ok" or "failed"), ``reason`` (failed: one line), one column per
varied key, ``density_kg_m3``, ``flutter_speed_m_s``, ``flutter_frequency_hz``,
``flutter_reduced_frequency`` (k = omega L/U), ``flutter_branch``, ``flutter_mode`` (the
branch's label), ``divergence_speed_m_s``, ``divergence_branch``; empty (None) where the range
holds no such point.
"""
from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

__all__ = ["COLUMNS", "StudyResult"]

#: The result columns after the variant's own (module docstring).
COLUMNS = ("density_kg_m3", "flutter_speed_m_s", "flutter_frequency_hz", "flutter_reduced_frequency",
           "flutter_branch", "flutter_mode", "divergence_speed_m_s", "divergence_branch")


@dataclass(frozen=True)
class StudyResult:
    """Records of every variant of a study (``run_study``).

    study : the Study; hashes, records : per variant; computed, reused : the variant hashes
    computed by this call and those read back from ``folder/variants``.
    """

    study: object
    hashes: tuple
    records: tuple
    computed: tuple = ()
    reused: tuple = ()
    folder: Path | None = None

    @property
    def keys(self) -> tuple:
        return self.study.keys

    @property
    def failed(self) -> list:
        """(variant index, reason) of every failed variant."""
        return [(i, r["reason"]) for i, r in enumerate(self.records) if r.get("status") != "ok"]

    @property
    def table(self) -> list:
        """One dict per variant and density (module docstring), in variant order."""
        rows = []
        for i, (h, rec, assignment) in enumerate(zip(self.hashes, self.records, self.study.assignments)):
            head = {"variant": i, "hash": h, "status": rec.get("status", "failed"), "reason": rec.get("reason", "")}
            head.update({k: v for k, v in assignment})
            if not rec.get("rows"):
                rows.append({**head, **{c: None for c in COLUMNS}})
            rows.extend({**head, **{c: r.get(c) for c in COLUMNS}} for r in rec.get("rows", ()))
        return rows

    @property
    def columns(self) -> tuple:
        return ("variant", "hash", "status", "reason", *self.keys, *COLUMNS)

    def to_csv(self, path=None) -> str:
        """The table as CSV (numbers with 12 significant digits; empty for none); written
        atomically to ``path`` when given."""
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(self.columns)
        for row in self.table:
            writer.writerow([_cell(row.get(c)) for c in self.columns])
        text = buffer.getvalue()
        if path is not None:
            from ..output import write_text

            write_text(path, text)
        return text

    def to_dict(self) -> dict:
        """The JSON body: the study, its parameters, the failed variants and the table."""
        s = self.study
        return {"study": s.name, "study_file": s.path, "base_case": s.base.path, "description": s.description,
                "parameters": [{"key": p.key, "values": None if p.values is None else list(p.values),
                                "distribution": p.distribution, "arguments": list(p.arguments)}
                               for p in s.parameters],
                "combine": s.combine, "samples": s.samples, "seed": s.seed, "variants": len(self.records),
                "computed": len(self.computed), "reused": len(self.reused),
                "failed": [{"variant": i, "reason": r} for i, r in self.failed],
                "columns": list(self.columns), "table": self.table}

    def to_json(self, path=None) -> dict:
        """``to_dict()``, written atomically to ``path`` when given."""
        payload = self.to_dict()
        if path is not None:
            from ..output import write_json

            write_json(path, payload)
        return payload

    def summary(self) -> str:
        """A few lines: the count of variants, the range of flutter speeds per density, failures."""
        lines = [(f"study {self.study.name}: {len(self.records)} variants ({len(self.computed)} computed, "
                  f"{len(self.reused)} read back), {len(self.failed)} failed")]
        for rho, speeds in self._speeds_by_density().items():
            finite = [v for v in speeds if v is not None]
            if finite:
                lines.append(f"  rho = {rho:g} kg/m^3: flutter {min(finite):.2f} .. {max(finite):.2f} m/s "
                             f"({len(finite)} of {len(speeds)} variants flutter in the range)")
            else:
                lines.append(f"  rho = {rho:g} kg/m^3: no flutter in the range")
        warned = sum(1 for r in self.records if r.get("warnings"))
        if warned:
            lines.append(f"  {warned} variants with warnings (lost roots, count checks): their `warnings` "
                         f"in variants/<hash>.json")
        for i, reason in self.failed[:5]:
            lines.append(f"  variant {i} failed: {reason}")
        if len(self.failed) > 5:
            lines.append(f"  ({len(self.failed) - 5} more failed; see the table)")
        return "\n".join(lines) + "\n"

    def _speeds_by_density(self, column: str = "flutter_speed_m_s") -> dict:
        out = {}
        for row in self.table:
            if row["density_kg_m3"] is not None:
                out.setdefault(row["density_kg_m3"], []).append(row[column])
        return out

    # ---------------------------------------------------------------------- figures
    def plot_kind(self) -> str:
        """"histogram" (random samples), "map" (two keys on a grid), else "line"."""
        if self.study.random:
            return "histogram"
        if len(self.keys) == 2 and self.study.combine == "grid":
            return "map"
        return "line"

    def plot(self, kind: str | None = None, column: str = "flutter_speed_m_s", ax=None):
        """The study's figure -> (fig, ax): ``"line"`` (``column`` against the first varied key, one
        line per density), ``"map"`` (a colour map over two keys, one panel per density) or
        ``"histogram"`` (the samples' distribution with the 5, 50 and 95 % quantiles)."""
        from .plots import colour_map, histogram, line

        kind = kind or self.plot_kind()
        if kind not in ("line", "map", "histogram"):
            raise ValueError(f"kind must be 'line', 'map' or 'histogram', got {kind!r}")
        if kind == "map" and len(self.keys) != 2:
            raise ValueError(f"a colour map needs two varied keys, the study has {len(self.keys)}")
        return {"line": line, "map": colour_map, "histogram": histogram}[kind](self, column, ax)


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return "" if not math.isfinite(value) else f"{value:.12g}"
    if isinstance(value, (list, tuple, dict)):
        import json

        return json.dumps(value)
    return str(value)
