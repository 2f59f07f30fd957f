"""The application: command-line interface, the run pipeline, reports and atomic output.

* ``cli``: ``flutter-analysis`` / ``python -m flutter`` (argument parsing, exit codes, progress);
* ``commands``: one function per sub-command;
* ``pipeline``: the analysis steps of a case (indicial run, A(p), structure, flutter problem);
* ``report``, ``report_flutter``: the figures, results.json and report.md/report.html of ``run``;
* ``output``: output-path checks, JSON conversion, atomic writing, staging folders and their marker;
* ``budget``: the resource estimate of a case and its caps (docs/limits.md).

This is the only layer that reads case files or writes files; it imports everything below it
(``flutter.casefile``, the analyses, ``aero``, ``structures``).
"""
from .pipeline import aero_model, flutter, flutter_problem, indicial, modal_model

__all__ = ["aero_model", "flutter", "flutter_problem", "indicial", "modal_model"]
