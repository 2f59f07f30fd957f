"""Studies: many flutter analyses of one base case at once (docs/studies.md).

* ``spec``: the study file (base case, keys set and varied: lists, ranges, grids, random
  samples) validated into one Case per variant;
* ``worker``: one variant (its content hash, the A(p) cache, the flutter record);
* ``run``: ``run_study`` on this process, a local process pool or a Dask cluster, resumable;
* ``result``, ``plots``, ``report``: the StudyResult table, CSV/JSON, figures and report.html.
"""
from .result import StudyResult
from .run import run_study
from .spec import Study, load_study

__all__ = ["Study", "StudyResult", "load_study", "run_study"]
