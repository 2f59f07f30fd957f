"""Case files: TOML in, a frozen ``Case`` out, every field validated at the boundary.

The keys are documented in ``docs/cases.md``. Errors are ``CaseError`` (a ValueError) whose
one-line message names the file, the field and the rule.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from aero.grid import GRID_RULES, ControlSurface, GridError, Planform, make_grid
from aero.indicial import PRESSURES
from aero.modes import ModeError, PolynomialMode, TabulatedMode

from .validate import CaseError, Table


@dataclass(frozen=True)
class GridSpec:
    """Element grid and time steps (Stark Eqs. 12-13, t_k = k 2dx)."""

    i_s: int = 24
    j_s: int = 20
    steps: int = 100
    rule: str = "trailing_edge"


#: Aerodynamic models: the 3-D indicial solver, or the 2-D typical section with the phi(t)
#: approximation (generalized Theodorsen function, k = 1, T = 4 by default) or exact Theodorsen.
AERO_MODELS = ("indicial", "typical_section_phi", "typical_section_theodorsen")
TWO_D_MODELS = ("typical_section_phi", "typical_section_theodorsen")


@dataclass(frozen=True)
class AeroOptions:
    """Options of the aerodynamic analysis.

    symmetry : +1 symmetric or -1 antisymmetric motion about the root (Eq. 21).
    phi_exponent : k of phi(t) = 1/(1 + t/T)^k (3 for finite wings, 1 in 2-D).
    model : one of AERO_MODELS.
    T : characteristic time [L/U] overriding the indicial fit (None: the fit; 4 for
        ``typical_section_phi`` unless given).
    pressure : pressure scheme of the indicial solver, a key of ``aero.indicial.PRESSURES``
        ("stark": Eqs. 24-26, reproduces Stark's tables; "continuous": second order in time,
        consistent with the oscillating solver).
    """

    symmetry: int = 1
    phi_exponent: int = 3
    model: str = "indicial"
    T: float | None = None
    pressure: str = "stark"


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


#: Parsers of further top-level tables, name -> function(Table, partial dict) -> object. Each
#: later part of the tool (structure, flight conditions, flutter options) registers its own.
SECTION_PARSERS: dict = {}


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

    aero = _aero(top.table("aero") if top.has("aero") else Table({}, "aero", file))
    if aero.model in TWO_D_MODELS and not top.has("planform"):
        planform, L = None, None  # a 2-D typical section: no planform, L from the structure
        if top.has("control_surfaces"):
            raise CaseError(file, "`control_surfaces` needs a [planform] (the 2-D flap is `structure.flap`)")
    else:
        planform, L = _planform(top.table("planform"), file)
    surfaces = tuple(_control_surface(t, planform, file) for t in top.tables("control_surfaces", []))
    grid = _grid(top.table("grid", {}) if top.has("grid") else Table({}, "grid", file))
    modes = tuple(_mode(t, surfaces, file) for t in top.tables("modes", []))
    names = [m.name for m in modes]
    if len(set(names)) != len(names):
        raise CaseError(file, f"`modes.name` must be unique, got {names}")
    partial = dict(file=file, planform=planform, reference_length_m=L, modes=modes,
                   control_surfaces=surfaces, grid=grid, aero=aero)
    sections = {}
    partial["sections"] = sections  # the tables parsed so far (in SECTION_PARSERS order)
    for key, parser in SECTION_PARSERS.items():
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


def _planform(t: Table, file: str):
    kind = t.string("kind", "tapered", choices=("rectangular", "tapered", "cropped_delta", "delta"))
    L = t.number("reference_length_m", 1.0, low=0, low_open=True)
    by_ratio = t.has("aspect_ratio") or t.has("taper")
    by_chords = t.has("semispan_m") or t.has("root_chord_m") or t.has("tip_chord_m")
    if by_ratio == by_chords:
        raise t.error("aspect_ratio", "or `semispan_m`/`root_chord_m`/`tip_chord_m` must be given (one way, not both)")
    try:
        if by_ratio:
            ar = t.number("aspect_ratio")
            if ar <= 0:
                raise t.error("aspect_ratio", f"must be > 0, got {ar}")
            default_taper = {"rectangular": 1.0, "delta": 0.0}.get(kind)
            taper = t.number("taper", default_taper) if default_taper is not None else t.number("taper")
            if kind != "delta" and not (0 < taper <= 1):
                raise t.error("taper", f"must be in (0, 1], got {taper}")
            planform = Planform.from_aspect_ratio(ar, taper, kind)
        else:
            if t.has("reference_length_m"):
                raise t.error("reference_length_m", "is the root semichord and follows from `root_chord_m`; "
                                                    "do not give both")
            default_tip = 0.0 if kind == "delta" else None
            semispan = t.number("semispan_m", low=0, low_open=True)
            root = t.number("root_chord_m", low=0, low_open=True)
            tip = t.number("tip_chord_m", default_tip) if default_tip is not None else t.number("tip_chord_m")
            if kind != "delta" and not (0 < tip <= root):
                raise t.error("tip_chord_m", f"must be in (0, root_chord_m] (taper in (0, 1]), got {tip}")
            planform, L = Planform.from_chords(semispan, root, tip, kind)
    except GridError as exc:
        raise CaseError(file, str(exc)) from None
    t.finish()
    return planform, L


def _control_surface(t: Table, planform: Planform, file: str) -> ControlSurface:
    name = t.string("name")
    try:
        cs = ControlSurface(name=name, eta_inner=t.number("eta_inner"), eta_outer=t.number("eta_outer"),
                            x_hinge=t.number("x_hinge"))
        cs.check_inside(planform)
    except GridError as exc:
        raise CaseError(file, str(exc)) from None
    t.finish()
    return cs


def _grid(t: Table) -> GridSpec:
    spec = GridSpec(i_s=t.integer("i_s", 24, low=2), j_s=t.integer("j_s", 20, low=1),
                    steps=t.integer("steps", 100, low=2),
                    rule=t.string("rule", "trailing_edge", choices=GRID_RULES))
    t.finish()
    return spec


def _aero(t: Table) -> AeroOptions:
    symmetry = t.integer("symmetry", 1)
    if symmetry not in (1, -1):
        raise t.error("symmetry", f"must be 1 (symmetric) or -1 (antisymmetric), got {symmetry}")
    model = t.string("model", "indicial", choices=AERO_MODELS)
    for key in ("T", "phi_exponent"):
        if model == "typical_section_theodorsen" and t.has(key):
            raise t.error(key, "is not used by `aero.model` = 'typical_section_theodorsen'")
    if model in TWO_D_MODELS and t.has("pressure"):
        raise t.error("pressure", f"is a setting of the 3-D indicial solver, not of `aero.model` = {model!r}")
    T = t.number("T", 4.0 if model == "typical_section_phi" else None, low=0, low_open=True)
    k = t.integer("phi_exponent", 1 if model in TWO_D_MODELS else 3, low=1)
    pressure = t.string("pressure", "stark", choices=tuple(PRESSURES))
    opts = AeroOptions(symmetry=symmetry, phi_exponent=k, model=model, T=T, pressure=pressure)
    t.finish()
    return opts


def _mode(t: Table, surfaces, file: str):
    name = t.string("name")
    kind = t.string("type", "polynomial", choices=("polynomial", "tabulated"))
    regions = ("wing", *(cs.name for cs in surfaces))
    region = t.string("region", "wing", choices=regions)
    try:
        if kind == "polynomial":
            terms = t.raw("terms")
            if not isinstance(terms, list) or not all(isinstance(x, list) and len(x) == 3 for x in terms):
                raise t.error("terms", "must be a list of [x_power, eta_power, coefficient]")
            mode = PolynomialMode(name, tuple(tuple(x) for x in terms), region, t.number("x_shift", 0.0))
        else:
            mode = TabulatedMode(name, t.numbers("x", min_len=2), t.numbers("eta", min_len=2),
                                 t.matrix("values"), region)
    except ModeError as exc:
        raise CaseError(file, str(exc)) from None
    t.finish()
    return mode


from . import case_structure  # noqa: E402,F401  (registers the [structure] and [flight] parsers)
from . import case_flutter  # noqa: E402,F401  (registers the [flutter] parser, after [structure])
