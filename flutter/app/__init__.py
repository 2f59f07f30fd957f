"""The application: command-line interface, the run pipeline, reports and atomic output.

* ``cli``: ``flutter-analysis`` / ``python -m flutter`` (argument parsing, exit codes, progress);
* ``commands``: one function per sub-command;
* ``pipeline``: the analysis steps of a case (indicial run, A(p), structure, flutter problem);
* ``report``, ``report_flutter``: the figures, results.json and report.md/report.html of ``run``;
* ``output``: output-path checks, JSON conversion, atomic writing, staging folders and their marker;
* ``budget``: the resource estimate of a case and its caps (docs/limits.md);
* ``study``: many flutter analyses of one base case, on a process pool or Dask (docs/studies.md).
* ``parallel``: the parts of ``run`` that go to child processes (figures, the approximations'
  speed loops), with the results of the serial run.

This is the only layer that reads case files or writes files; it imports everything below it
(``flutter.casefile``, the analyses, ``aero``, ``structures``).
"""
import os

#: The threading policy of the application (benchmarks/threads.py): one OpenBLAS thread. Its
#: problems are small (matrices of a few hundred rows, many of them): a second thread made the
#: paper case's indicial solve 1.45-10x slower and a 200-speed flutter sweep 1.0-1.3x slower (the
#: spread is the load of the shared 2-core machine), the in-process ``run`` of the cropped delta
#: 4.9 s with one thread against 9.8 s with two (benchmarks/run_pipeline.py). A thread
#: count the user sets (OPENBLAS_NUM_THREADS, GOTO_NUM_THREADS or OMP_NUM_THREADS, the variables
#: OpenBLAS reads) is kept. OpenBLAS reads them when numpy loads it, so this holds for
#: ``flutter-analysis`` and ``python -m flutter`` (nothing has loaded numpy before this line) and
#: for a program that imports ``flutter.app`` before numpy.
if not any(os.environ.get(v) for v in ("OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS", "OMP_NUM_THREADS")):
    os.environ["OPENBLAS_NUM_THREADS"] = "1"

from flutter._exports import lazy_names  # noqa: E402

#: Public names -> the module that defines them, imported on first access (PEP 562): the CLI's
#: ``--help`` and the commands that do not need them skip the analyses and scipy
#: (benchmarks/imports.py).
_API = {**dict.fromkeys(("aero_model", "flutter", "flutter_problem", "indicial", "modal_model"), "flutter.app.pipeline"),
        **dict.fromkeys(("StudyResult", "load_study", "run_study"), "flutter.app.study")}

__all__ = ["StudyResult", "aero_model", "flutter", "flutter_problem", "indicial", "load_study", "modal_model",
           "run_study"]

__getattr__, __dir__ = lazy_names(__name__, _API)
