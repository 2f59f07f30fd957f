"""Running a study: every variant once, on a local process pool or a Dask cluster, resumable.

``run_study(cases_or_study, workers=None, scheduler=None, out=None)``:

* each variant is keyed by its content (``worker.variant_hash``); with ``out`` its record is
  written atomically to ``out/variants/<hash>.json`` as soon as it is done, and a variant whose
  file is already there is read back, not computed (a killed study resumes where it stopped);
* the variants still to compute run in this process (``workers=1``), on a
  ``concurrent.futures.ProcessPoolExecutor`` of ``workers`` processes (default: the cores this
  process may use; each worker pinned to one BLAS thread; forked from this process, which has
  imported the analyses, when it runs a single thread on Linux, else spawned: ``_pool_context``), or, with ``scheduler`` (an
  address or a ``distributed.Client``), on a Dask cluster (the optional extra ``[dask]``). The
  same function computes each variant wherever it runs, so the results are the same;
* A(p) is shared through ``out/cache`` (``worker.aero_for``).
"""
from __future__ import annotations

import json
import os
from contextlib import contextmanager
from pathlib import Path

from .result import StudyResult
from .spec import Study, study_from_cases
from .worker import failed, pin_blas, solve_variant, variant_hash

__all__ = ["connect", "default_workers", "run_study"]


class SchedulerError(ValueError):
    """A Dask scheduler that cannot be used (the extra is not installed, no connection)."""


def default_workers() -> int:
    """The cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:   # not Linux
        return max(1, os.cpu_count() or 1)


def connect(scheduler):
    """A ``distributed.Client`` for an address (a Client or LocalCluster is used as given).

    Raises
    ------
    SchedulerError
        When ``dask[distributed]`` is not installed or the scheduler does not answer.
    """
    try:
        from distributed import Client
    except ImportError:
        raise SchedulerError("--scheduler needs the optional extra dask[distributed] "
                             "(pip install 'flutter-analysis[dask]')") from None
    if isinstance(scheduler, Client):
        return scheduler
    try:
        return Client(scheduler, timeout="10s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise SchedulerError(f"--scheduler {scheduler}: cannot connect ({type(exc).__name__}: "
                             f"{' '.join(str(exc).split())})") from None


def run_study(cases, workers: int | None = None, scheduler=None, out=None, progress=None,
              name: str = "study") -> StudyResult:
    """Flutter of every variant of a study (module docstring) -> StudyResult.

    Parameters
    ----------
    cases : Study (``load_study``) or a sequence of Case
    workers : int, optional
        Processes of the local pool (default ``default_workers()``; 1: in this process).
    scheduler : str or distributed.Client, optional
        A Dask scheduler address (``tcp://host:8786``) or client: run there instead.
    out : path, optional
        The study folder: ``variants/`` (one record per variant, resume) and ``cache/`` (A(p)).
    progress : callable(k, n), optional
        Called as variants finish (flutter.app.cli.Progress).
    """
    study = cases if isinstance(cases, Study) else study_from_cases(cases, name)
    out = None if out is None else Path(out)
    variants_dir = None if out is None else out / "variants"
    cache_dir = None if out is None else str(out / "cache")
    hashes = [None if c is None else variant_hash(c) for c in study.cases]
    records, todo = {}, {}
    for case, h in zip(study.cases, hashes):
        if case is None:
            continue
        stored = _read_record(variants_dir, h)
        if stored is not None:
            records[h] = stored
        elif h not in todo:
            todo[h] = case
    reused = sorted(records)
    n = len(todo)
    if progress is not None and n:
        progress(0, n)
    finished = _execute(todo, workers, scheduler, cache_dir)
    try:
        for done, (h, rec) in enumerate(finished, start=1):
            records[h] = rec
            if variants_dir is not None:
                _write_record(variants_dir, h, todo[h], rec)
            if progress is not None:
                progress(done, n)
    finally:
        finished.close()   # stops the pool at once when a write or a signal ends the loop
    per_variant = []
    for i, h in enumerate(hashes):
        per_variant.append(failed(study.invalid.get(i, "not computed")) if h is None else records[h])
    return StudyResult(study=study, hashes=tuple(hashes), records=tuple(per_variant),
                       computed=tuple(sorted(todo)), reused=tuple(reused), folder=out)


# ------------------------------------------------------------------------------ where it runs


def _execute(todo: dict, workers, scheduler, cache_dir):
    """Yield (hash, record) as the variants finish."""
    if not todo:
        return
    if scheduler is not None:
        yield from _on_dask(todo, scheduler, cache_dir)
        return
    workers = default_workers() if workers is None else int(workers)
    if workers <= 1 or len(todo) == 1:
        for h, case in todo.items():
            yield h, solve_variant(case.data, case.path, cache_dir)
        return
    yield from _on_pool(todo, min(workers, len(todo)), cache_dir)


@contextmanager
def _single_thread_environment():
    """OPENBLAS/OMP/MKL_NUM_THREADS = 1 while the pool spawns its workers (they read it when
    numpy loads), then the previous values."""
    names = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
    previous = {k: os.environ.get(k) for k in names}
    os.environ.update({k: "1" for k in names})
    try:
        yield
    finally:
        for k, v in previous.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _on_pool(todo, workers, cache_dir):
    from concurrent.futures import ProcessPoolExecutor, as_completed

    pool = ProcessPoolExecutor(max_workers=workers, mp_context=_pool_context(), initializer=_init_worker)
    finished = False
    try:
        with _single_thread_environment():
            futures = {pool.submit(solve_variant, case.data, case.path, cache_dir): h for h, case in todo.items()}
        for future in as_completed(futures):
            yield futures[future], future.result()
        finished = True
    finally:
        if not finished:   # interrupted, killed or failed: stop the variants still running
            for process in list((getattr(pool, "_processes", None) or {}).values()):
                process.terminate()
        pool.shutdown(wait=finished, cancel_futures=True)


#: What a variant's analysis imports (the CLI imports them lazily): loaded before forking workers.
_WORKER_MODULES = ("scipy.linalg", "scipy.optimize", "scipy.special", "scipy.interpolate", "aero.conforming",
                   "aero.oscillating", "aero.rational", "aero.theodorsen", "aero.transfer", "flutter.problem",
                   "flutter.sweep.methods", "flutter.app.pipeline", "structures.beam", "structures.plate",
                   "structures.typical_section")


def _pool_context():
    """The workers' start method: "fork" on Linux when this process runs one thread, after importing
    what a variant needs, so that each worker starts with the analyses loaded (a spawned worker
    pays about a second of imports before its first variant: 20 Goland variants on 2 workers took
    1.5x less time than serially with spawned workers); "spawn" otherwise (threads, other systems)."""
    import multiprocessing
    import sys
    import threading

    if sys.platform.startswith("linux") and threading.active_count() == 1:
        import importlib

        for name in _WORKER_MODULES:          # the analyses, inherited by the forked workers
            importlib.import_module(name)
        return multiprocessing.get_context("fork")
    return multiprocessing.get_context("spawn")


def _init_worker() -> None:
    """A pool worker: one BLAS thread, and SIGINT left to the parent (which stops the pool)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    pin_blas()


def _on_dask(todo, scheduler, cache_dir):
    from distributed import as_completed

    client = connect(scheduler)
    own = client is not scheduler
    try:
        if own:
            client.run(pin_blas)
        futures = {client.submit(solve_variant, case.data, case.path, cache_dir, pure=False): h
                   for h, case in todo.items()}
        try:
            for future in as_completed(futures):
                yield futures[future], future.result()
        finally:
            client.cancel(list(futures))
    finally:
        if own:
            client.close()


# ------------------------------------------------------------------------------ variant files


def _read_record(folder, h):
    """The stored record of variant ``h`` (None when missing, unreadable or not this variant's)."""
    if folder is None:
        return None
    try:
        payload = json.loads((Path(folder) / f"{h}.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(payload, dict) or payload.get("hash") != h or not isinstance(payload.get("record"), dict):
        return None
    return payload["record"]


def _write_record(folder, h, case, rec) -> None:
    from ..output import write_json

    write_json(Path(folder) / f"{h}.json", {"hash": h, "case_file": case.path, "case": case.data, "record": rec})
