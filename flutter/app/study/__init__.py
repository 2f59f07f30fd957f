"""Studies: many flutter analyses of one base case at once (docs/studies.md).

* ``spec``: the study file (base case, keys set and varied: lists, ranges, grids, random
  samples) validated into one Case per variant;
* ``worker``: one variant (its content hash, the A(p) cache, the flutter record);
* ``run``: ``run_study`` on this process, a local process pool or a Dask cluster, resumable;
* ``result``, ``plots``, ``report``: the StudyResult table, CSV/JSON, figures and report.html.
"""
from flutter._exports import lazy_names

#: Public names -> their module, imported on first access (PEP 562): ``study.command``, which the
#: CLI imports to register ``study``, loads no case file machinery (benchmarks/imports.py).
_API = {"StudyResult": "flutter.app.study.result", "run_study": "flutter.app.study.run",
        "Study": "flutter.app.study.spec", "load_study": "flutter.app.study.spec"}

__all__ = ["Study", "StudyResult", "load_study", "run_study"]

__getattr__, __dir__ = lazy_names(__name__, _API)
