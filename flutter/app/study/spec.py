"""The study file: a base case and the keys to vary, validated into one ``Case`` per variant.

A study file (TOML, docs/studies.md) names a base case (``study.base``, relative to the study
file), optional keys set on every variant (``[set]``) and the keys to vary (``[[vary]]``), each
with an explicit list (``values``), a range (``range = [start, stop, n]``, ``numpy.linspace``)
or a distribution (``distribution = "uniform"`` with ``low``/``high``, ``"normal"`` with
``mean``/``std``). Lists and ranges combine as a full grid (``study.combine = "grid"``, the first
key varying slowest) or element by element (``"zip"``); distributions are sampled
``study.samples`` times with ``study.seed`` (Monte Carlo).

Every variant's case goes through ``Case.replace`` here, before any work: a bad key or value
of a list or range is a ``CaseError`` naming the study file, the field and the rule. A random
sample outside a field's valid range is not an error of the file: that variant is kept with
its one-line reason (``Study.invalid``) and recorded as failed, the others go on.
"""
from __future__ import annotations

import itertools
import os
from dataclasses import dataclass, field
from pathlib import Path

from flutter.casefile import CaseError, load_case
from flutter.casefile.validate import Table

__all__ = ["COMBINE", "DISTRIBUTIONS", "Parameter", "Study", "load_study", "study_from_cases"]

#: Distributions of random parameters and the keys each takes.
DISTRIBUTIONS = {"uniform": ("low", "high"), "normal": ("mean", "std")}
#: How several list/range parameters combine: "grid" (every combination), "zip" (element-wise).
COMBINE = ("grid", "zip")
#: Most variants one study may hold (a study file is validated variant by variant up front).
MAX_VARIANTS = 100_000


@dataclass(frozen=True)
class Parameter:
    """One varied case key: its values (list or range) or its distribution.

    key : dotted case key (``Case.replace``), e.g. ``structure.torsion_stiffness_n_m2``.
    values : the explicit or linspace values (None for a distribution).
    distribution : "uniform" or "normal" (None for values); ``arguments`` its (low, high) or (mean, std).
    """

    key: str
    values: tuple | None = None
    distribution: str | None = None
    arguments: tuple = ()

    @property
    def random(self) -> bool:
        return self.distribution is not None


@dataclass(frozen=True)
class Study:
    """A validated study: the base case, the parameters and one case per variant.

    assignments : per variant, the ((key, value), ...) set on the base case.
    cases : per variant, the validated Case (None where ``invalid`` holds the reason).
    invalid : variant index -> the one-line reason its random sample is not a valid case.
    """

    path: str
    name: str
    description: str
    base: object
    parameters: tuple
    assignments: tuple
    cases: tuple
    invalid: dict = field(default_factory=dict)
    samples: int | None = None
    seed: int | None = None
    combine: str = "grid"

    @property
    def keys(self) -> tuple:
        return tuple(p.key for p in self.parameters)

    @property
    def random(self) -> bool:
        return bool(self.parameters) and all(p.random for p in self.parameters)


def load_study(path) -> Study:
    """Read and validate a study file and every variant of it (module docstring).

    Raises
    ------
    CaseError
        One line naming the study file, the field and the rule (also for a bad base case or a
        bad value of a list or range, with the variant's key and value).
    """
    from flutter.casefile.loader import read_toml

    return parse_study(read_toml(path), str(path))


def parse_study(data: dict, file: str = "<study>") -> Study:
    """Validate a parsed study dictionary (``load_study``)."""
    top = Table(data, "", file)
    meta = top.table("study")
    base_name = meta.string("base")
    name = meta.string("name", Path(file).stem)
    if not name or "/" in name or "\\" in name or name in (".", ".."):
        raise meta.error("name", f"must be a plain file name, got {name!r}")
    description = meta.string("description", "")
    combine = meta.string("combine", "grid", choices=COMBINE)
    samples = meta.integer("samples", None, low=1, high=MAX_VARIANTS)
    seed = meta.integer("seed", None, low=0)
    meta.finish()
    fixed = _flatten(top.raw("set", {}), "set", file)
    parameters = tuple(_parameter(t, file) for t in top.tables("vary", []))
    top.finish()
    if not parameters:
        raise CaseError(file, "`vary` is required: at least one [[vary]] table with `key` and `values`, "
                              "`range` or `distribution`")
    keys = [p.key for p in parameters]
    if len(set(keys)) != len(keys):
        raise CaseError(file, f"`vary.key` must be unique, got {keys}")
    random = [p.random for p in parameters]
    if any(random) and not all(random):
        raise CaseError(file, "`vary`: either every parameter has a `distribution` (Monte Carlo) or none")
    if all(random) and (samples is None or seed is None):
        raise CaseError(file, f"`study.{'samples' if samples is None else 'seed'}` is required with "
                              "`vary.distribution` (the number of random samples and the seed)")
    if not all(random) and samples is not None:
        raise CaseError(file, "`study.samples` is only for parameters with a `distribution`")

    base_path = Path(os.path.normpath(Path(file).parent / base_name))
    try:
        base = load_case(base_path)
    except CaseError as exc:
        raise CaseError(file, f"`study.base` = {base_name!r}: {exc}") from None
    for key, value in fixed:
        base = _replace(base, key, value, file, f"`set.{key}`")
    assignments = _assignments(parameters, combine, samples, seed, file)
    cases, invalid = [], {}
    for i, assignment in enumerate(assignments):
        case = base
        try:
            for key, value in assignment:
                case = _replace(case, key, value, file, f"`vary` {key} = {value!r} (variant {i})")
        except CaseError as exc:
            if not all(random):
                raise
            invalid[i] = _reason(exc)
            case = None
        cases.append(case)
    return Study(path=file, name=name, description=description, base=base, parameters=parameters,
                 assignments=tuple(assignments), cases=tuple(cases), invalid=invalid, samples=samples,
                 seed=seed, combine=combine)


def study_from_cases(cases, name: str = "study") -> Study:
    """A Study over given cases (the Python API: ``run_study(cases)``): its parameters are the
    keys whose values differ between the cases' data."""
    cases = tuple(cases)
    if not cases:
        raise ValueError("run_study needs at least one case")
    if any(getattr(c, "data", None) is None for c in cases):
        raise ValueError("run_study needs cases read by load_case or parse_case (or made by Case.replace): "
                         "a variant is its TOML data, which the workers read again")
    flat = [dict(_leaves(c.data or {}, "")) for c in cases]
    keys = sorted({k for f in flat for k in f})
    missing = object()
    varied = [k for k in keys if len({repr(f.get(k, missing)) for f in flat}) > 1]
    parameters = tuple(Parameter(k, tuple(f.get(k) for f in flat)) for k in varied)
    assignments = tuple(tuple((k, f.get(k)) for k in varied) for f in flat)
    return Study(path="<cases>", name=name, description="", base=cases[0], parameters=parameters,
                 assignments=assignments, cases=cases, combine="zip")


def _leaves(data, prefix):
    """(dotted key, value) of every non-table value of nested TOML data (arrays are leaves)."""
    for key, value in data.items():
        if isinstance(value, dict):
            yield from _leaves(value, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", value


# ------------------------------------------------------------------------------ parsing


def _parameter(t: Table, file: str) -> Parameter:
    key = t.string("key")
    if not key or any(not part for part in key.split(".")):
        raise t.error("key", f"must be a dotted case key such as `structure.torsion_stiffness_n_m2`, got {key!r}")
    given = [k for k in ("values", "range", "distribution") if t.has(k)]
    if len(given) != 1:
        raise t.error("values", f"give exactly one of `values`, `range` or `distribution` for {key!r}"
                                f"{', got ' + ', '.join(given) if given else ''}")
    if given[0] == "values":
        values = t.raw("values")
        if not isinstance(values, list) or not values:
            raise t.error("values", f"must be a non-empty array, got {values!r}")
        parameter = Parameter(key, tuple(values))
    elif given[0] == "range":
        parameter = Parameter(key, _range(t))
    else:
        dist = t.string("distribution", choices=tuple(DISTRIBUTIONS))
        a, b = DISTRIBUTIONS[dist]
        if dist == "uniform":
            low = t.number(a)
            high = t.number(b)
            if not high > low:
                raise t.error(b, f"must be > `low` = {low:g}, got {high:g}")
            parameter = Parameter(key, None, dist, (low, high))
        else:
            parameter = Parameter(key, None, dist, (t.number(a), t.number(b, low=0.0, low_open=True)))
    t.finish()
    return parameter


def _range(t: Table) -> tuple:
    import numpy as np

    value = t.raw("range")
    if (not isinstance(value, list) or len(value) != 3 or not all(isinstance(v, (int, float))
                                                                   and not isinstance(v, bool) for v in value)):
        raise t.error("range", f"must be [start, stop, n] (numbers, n an integer >= 2), got {value!r}")
    start, stop, n = value
    if not isinstance(n, int) or not 2 <= n <= MAX_VARIANTS:
        raise t.error("range", f"n (the third entry) must be an integer in [2, {MAX_VARIANTS}], got {n!r}")
    if not all(np.isfinite([start, stop])):
        raise t.error("range", f"start and stop must be finite, got {start!r}, {stop!r}")
    if start == stop:
        raise t.error("range", f"start and stop must differ (else every variant is the same case), got {start!r} twice")
    points = np.linspace(start, stop, n)
    if isinstance(start, int) and isinstance(stop, int) and np.all(points == np.round(points)):
        return tuple(int(v) for v in points)   # an integer key (grid.i_s, flight.n_speeds) stays integer
    return tuple(float(v) for v in points)


def _flatten(value, prefix: str, file: str) -> tuple:
    """``[set]`` as ((dotted key, value), ...): nested TOML tables and quoted dotted keys alike."""
    if not isinstance(value, dict):
        raise CaseError(file, f"`{prefix}` must be a table of case keys and values")
    out = []
    for key, item in value.items():
        if isinstance(item, dict):
            out.extend((f"{key}.{k}", v) for k, v in _flatten(item, f"{prefix}.{key}", file))
        else:
            out.append((key, item))
    return tuple(out)


def _assignments(parameters, combine, samples, seed, file) -> list:
    """Per variant, the ((key, value), ...) of the parameters (module docstring)."""
    if parameters[0].random:
        import numpy as np

        rng = np.random.default_rng(seed)
        columns = []
        for p in parameters:   # one stream, parameter after parameter: the samples are reproducible
            a, b = p.arguments
            draw = rng.uniform(a, b, samples) if p.distribution == "uniform" else rng.normal(a, b, samples)
            columns.append([float(v) for v in draw])
        rows = list(zip(*columns))
    elif combine == "zip":
        lengths = {p.key: len(p.values) for p in parameters}
        if len(set(lengths.values())) != 1:
            raise CaseError(file, f"`study.combine` = \"zip\" needs equally many values of every key, got {lengths}")
        rows = list(zip(*(p.values for p in parameters)))
    else:
        count = 1
        for p in parameters:
            count *= len(p.values)
        if count > MAX_VARIANTS:
            raise CaseError(file, f"`vary`: the grid has {count} variants; at most {MAX_VARIANTS}")
        rows = list(itertools.product(*(p.values for p in parameters)))
    keys = [p.key for p in parameters]
    if not parameters[0].random:
        _check_distinct(rows, parameters, combine, file)
    return [tuple(zip(keys, row)) for row in rows]


def _check_distinct(rows, parameters, combine, file) -> None:
    """No variant twice: a repeated value computed the same case again and counted it twice in the
    summary ("2 of 2 variants flutter")."""
    seen = set()
    for row in rows:
        mark = _mark(row)
        if mark in seen:
            break
        seen.add(mark)
    else:
        return
    if combine == "zip":
        raise CaseError(file, f"`vary` with `study.combine` = \"zip\" must not repeat a variant, got "
                              f"{dict(zip((p.key for p in parameters), row))} twice")
    i, p = next((i, p) for i, p in enumerate(parameters) if len({_mark(v) for v in p.values}) < len(p.values))
    raise CaseError(file, f"`vary[{i}].values` must not repeat a value, got {list(p.values)}")


def _mark(value) -> str:
    """A value as compared for repeats: 100 and 100.0 are one value (the case reads both as 100.0)."""
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_mark(v) for v in value) + "]"
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return repr(float(value))
    return repr(value)


def _replace(case, key, value, file, where):
    try:
        return case.replace(key, value)
    except CaseError as exc:
        raise CaseError(file, f"{where}: {_reason(exc)} (base case {case.path})") from None


def _reason(exc: CaseError) -> str:
    """The message of a CaseError without its file prefix."""
    text = str(exc)
    prefix = f"{exc.file}: "
    return text.removeprefix(prefix)

