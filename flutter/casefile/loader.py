"""The case-file loader: TOML in, a frozen ``Case`` out, every field validated at the boundary.

The loader composes the section parsers explicitly, in the order in which later sections
depend on earlier ones (``SECTIONS``): [aero], the geometry tables, then [structure] (which may
supply the mode shapes), [flight], [flutter] (whose mode subset is checked against the
structure) and [response] (whose coordinates are checked against both). The keys are
documented in ``docs/cases.md``. Errors are ``CaseError`` (a
ValueError) whose one-line message names the file, the field and the rule.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from aero.grid import GridError, Planform, make_grid

from .aero import TWO_D_MODELS, AeroOptions, parse_aero
from .approximations import parse_approximations
from .flight import parse_flight
from .flutter import parse_flutter
from .geometry import GridSpec, parse_control_surface, parse_grid, parse_mode, parse_planform
from .response import parse_response
from .structure import parse_structure
from .validate import CaseError, Table


#: The optional top-level sections after the geometry, in the order they are parsed: each
#: parser is ``f(Table, partial) -> object`` and sees the sections parsed before it in
#: ``partial["sections"]``.
SECTIONS = (("structure", parse_structure), ("flight", parse_flight), ("flutter", parse_flutter),
            ("approximations", parse_approximations), ("response", parse_response))


@dataclass(frozen=True)
class Case:
    """A validated case file."""

    path: str
    name: str
    source: str
    description: str
    planform: Planform | None
    reference_length_m: float
    control_surfaces: tuple
    grid: GridSpec
    aero: AeroOptions
    modes: tuple
    sections: dict = field(default_factory=dict)

    @property
    def mode_names(self) -> tuple:
        return tuple(m.name for m in self.modes)

    def make_grid(self):
        """The element grid of the case (validated when the case was loaded)."""
        if self.planform is None:
            raise CaseError(self.path, f"`planform` is required for a 3-D element grid "
                                       f"(`aero.model` = {self.aero.model!r} has none)")
        return make_grid(self.planform, self.grid.i_s, self.grid.j_s, self.control_surfaces, self.grid.rule)


def load_case(path) -> Case:
    """Read and validate a case file.

    Raises
    ------
    CaseError
        For a missing or unreadable file, bad TOML, unknown keys, wrong types or values.
    """
    path = Path(path)
    file = str(path)
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise CaseError(file, "file not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(file, f"is not valid TOML: {exc}") from None
    return parse_case(data, file)


def parse_case(data: dict, file: str = "<case>") -> Case:
    """Validate a parsed case dictionary (see ``load_case``)."""
    top = Table(data, "", file)
    meta = top.table("case", {})
    meta = meta if isinstance(meta, Table) else Table(meta, "case", file)
    name = meta.string("name", Path(file).stem)
    source = meta.string("source", "")
    description = meta.string("description", "")
    meta.finish()

    aero = parse_aero(top.table("aero") if top.has("aero") else Table({}, "aero", file))
    if aero.model in TWO_D_MODELS and not top.has("planform"):
        planform, L = None, None  # a 2-D typical section: no planform, L from the structure
        if top.has("control_surfaces"):
            raise CaseError(file, "`control_surfaces` needs a [planform] (the 2-D flap is `structure.flap`)")
    else:
        planform, L = parse_planform(top.table("planform"), file)
    surfaces = tuple(parse_control_surface(t, planform, file) for t in top.tables("control_surfaces", []))
    grid = parse_grid(top.table("grid", {}) if top.has("grid") else Table({}, "grid", file))
    modes = tuple(parse_mode(t, surfaces, file) for t in top.tables("modes", []))
    names = [m.name for m in modes]
    if len(set(names)) != len(names):
        raise CaseError(file, f"`modes.name` must be unique, got {names}")
    partial = dict(file=file, planform=planform, reference_length_m=L, modes=modes,
                   control_surfaces=surfaces, grid=grid, aero=aero)
    sections = {}
    partial["sections"] = sections  # the tables parsed so far (in SECTIONS order)
    for key, parser in SECTIONS:
        if top.has(key):
            sections[key] = parser(top.table(key), partial)
    top.finish()
    if not modes and "structure" not in sections:
        raise CaseError(file, "`modes` is required (or a [structure] that supplies the mode shapes)")
    if L is None:
        L = sections["structure"].reference_length_m if "structure" in sections else 1.0
    case = Case(path=file, name=name, source=source, description=description, planform=planform,
                reference_length_m=L, control_surfaces=surfaces, grid=grid, aero=aero, modes=modes,
                sections=sections)
    if planform is not None:
        try:
            case.make_grid()
        except GridError as exc:
            raise CaseError(file, str(exc)) from None
    return case


