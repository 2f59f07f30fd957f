"""One variant of a study, as a worker runs it: the case data in, a JSON-able record out.

``solve_variant(data, path, cache_dir)`` validates the case data again (``parse_case``), takes
A(p) from the aerodynamics cache (``aero_for``), runs ``pipeline.flutter`` and returns the
variant's record (``record``). It never raises for the variant's own failure (a solver error,
an invalid value): the record then holds ``status = "failed"`` and the one-line reason.

The aerodynamics cache is keyed by the content of what A(p) depends on (``aero_key``: the
[planform], [[control_surfaces]], [grid] and [aero] tables and the mode shapes the aerodynamics
use, the explicit [[modes]] or the structure's own shapes, compared bit for bit, and the
version). It lives in memory in each worker process and as one pickle per key in
``cache_dir`` (written atomically; a lock file makes a second worker wait for the first one's
A(p) instead of computing it again), so workers, restarts and Dask workers on a shared
folder share it. 2-D section models are cheap and not cached.
"""
from __future__ import annotations

import hashlib
import json
import os
import pickle
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

__all__ = ["aero_for", "aero_key", "pin_blas", "record", "solve_variant", "variant_hash"]

#: A(p) models kept in memory per worker process (least recently used dropped first).
MEMORY_ENTRIES = 8
_MEMORY: dict = {}
#: Number of A(p) models this process computed (not taken from a cache): tests read it.
COMPUTED = {"aero": 0}


def _version() -> str:
    from aero import __version__

    return __version__


def variant_hash(case) -> str:
    """The variant's content key: SHA-256 of the fully resolved case data and the version (16 hex)."""
    text = json.dumps({"case": case.data, "version": _version()}, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _shape_digest(shape) -> bytes:
    """Bytes of a mode shape's content: its dataclass fields, arrays by dtype, shape and bytes."""
    import dataclasses

    import numpy as np

    if not dataclasses.is_dataclass(shape):
        return pickle.dumps(shape)
    parts = [type(shape).__qualname__.encode()]
    for f in dataclasses.fields(shape):
        value = getattr(shape, f.name)
        if isinstance(value, np.ndarray):
            parts += [f.name.encode(), str(value.dtype).encode(), repr(value.shape).encode(),
                      np.ascontiguousarray(value).tobytes()]
        else:
            parts += [f.name.encode(), repr(value).encode()]
    return b"\0".join(parts)


def aero_key(case) -> str | None:
    """The content key of the case's A(p) (module docstring); None for a 2-D section model."""
    from flutter.casefile import TWO_D_MODELS

    from .. import pipeline

    if case.aero.model in TWO_D_MODELS:
        return None
    data = case.data
    tables = {k: data.get(k) for k in ("planform", "control_surfaces", "grid", "aero")}
    digest = hashlib.sha256(json.dumps({"tables": tables, "version": _version()}, sort_keys=True,
                                       default=repr).encode())
    if case.modes:
        digest.update(json.dumps(data.get("modes"), sort_keys=True, default=repr).encode())
    else:
        for shape in pipeline.aero_modes(case):
            digest.update(_shape_digest(shape))
    return digest.hexdigest()[:24]


@contextmanager
def _lock(path: Path):
    """An exclusive lock on ``path`` (POSIX flock; nothing where it is missing or fails)."""
    try:
        import fcntl

        fh = open(path, "a")  # noqa: SIM115 (held across the yield)
    except (ImportError, OSError):
        yield
        return
    try:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX)
        except OSError:
            pass
        yield
    finally:
        fh.close()


def _read_pickle(path: Path):
    try:
        with open(path, "rb") as fh:
            return pickle.load(fh)
    except (OSError, EOFError, pickle.UnpicklingError, AttributeError, ImportError):
        return None


def _write_pickle(path: Path, obj) -> None:
    """Atomic: a temporary file in the same folder, then rename (a failure leaves no file)."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            pickle.dump(obj, fh, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def aero_for(case, cache_dir=None) -> tuple:
    """The case's A(p) and where it came from: ("memory" | "disk" | "computed" | "2-D", model)."""
    from .. import pipeline

    key = aero_key(case)
    if key is None:
        return "2-D", pipeline.aero_model(case)
    if key in _MEMORY:
        _MEMORY[key] = _MEMORY.pop(key)   # most recently used last
        return "memory", _MEMORY[key]
    source, model = "computed", None
    if cache_dir is not None:
        folder = Path(cache_dir)
        try:
            folder.mkdir(parents=True, exist_ok=True)
            file = folder / f"aero-{key}.pkl"
            with _lock(folder / f"aero-{key}.lock"):
                model = _read_pickle(file) if file.is_file() else None
                if model is not None:
                    source = "disk"
                else:
                    model = _compute(case)
                    _write_pickle(file, model)
        except OSError:   # an unwritable or unshared cache folder: compute here, keep it in memory
            model = model if model is not None else _compute(case)
    else:
        model = _compute(case)
    _MEMORY[key] = model
    while len(_MEMORY) > MEMORY_ENTRIES:
        _MEMORY.pop(next(iter(_MEMORY)))
    return source, model


def _compute(case):
    from .. import pipeline

    COMPUTED["aero"] += 1
    return pipeline.aero_model(case)


def record(case, result) -> dict:
    """The study's record of one variant: per density the first flutter onset and the lowest
    divergence (speed, frequency, reduced frequency, branch and its label), the checks."""
    import numpy as np

    rows = []
    for rho in result.densities_kg_m3:
        f = result.first_flutter(rho)
        div = [c for c in result.divergence if c.density_kg_m3 == rho]
        d = min(div, key=lambda c: c.speed_m_s) if div else None
        rows.append({
            "density_kg_m3": float(rho),
            "flutter_speed_m_s": None if f is None else float(f.speed_m_s),
            "flutter_frequency_hz": None if f is None else float(f.frequency_hz),
            "flutter_reduced_frequency": None if f is None or f.reduced_frequency is None
            else float(f.reduced_frequency),
            "flutter_branch": None if f is None else f.branch,
            "flutter_mode": None if f is None else f.branch_label,
            "divergence_speed_m_s": None if d is None else float(d.speed_m_s),
            "divergence_branch": None if d is None else d.branch,
        })
    residual = result.max_residual
    return {"status": "ok", "reason": "", "rows": rows,
            "max_residual": float(residual) if np.isfinite(residual) else None,
            "counts_ok": bool(result.counts_ok), "flags": list(result.flags)}


def failed(reason: str) -> dict:
    return {"status": "failed", "reason": " ".join(str(reason).split()), "rows": []}


def pin_blas() -> None:
    """One BLAS thread in this worker: ``threadpoolctl`` when installed (effective after numpy
    loaded), and the OpenBLAS/OpenMP/MKL variables for anything loaded later."""
    for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[name] = "1"
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return
    threadpool_limits(1)


def solve_variant(data: dict, path: str, cache_dir=None) -> dict:
    """Flutter of one variant (module docstring) -> its record with ``seconds`` and ``aero``
    (where A(p) came from)."""
    import warnings

    from flutter.casefile import parse_case

    from .. import pipeline

    start = time.perf_counter()
    try:
        case = parse_case(data, path)
        source, model = aero_for(case, cache_dir)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            result = pipeline.flutter(case, aero=model)
        out = record(case, result)
        out["warnings"] = list(dict.fromkeys(" ".join(str(w.message).split()) for w in caught))
    except Exception as exc:  # noqa: BLE001 (the variant's own failure: recorded, the study goes on)
        out, source = failed(f"{type(exc).__name__}: {exc}"), None
    out.update(aero=source, seconds=time.perf_counter() - start)
    return out
