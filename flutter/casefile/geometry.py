"""The geometry tables of a case file: ``[planform]``, ``[[control_surfaces]]``, ``[grid]`` and
``[[modes]]`` (docs/cases.md)."""
from __future__ import annotations

from dataclasses import dataclass

from aero.grid import GRID_RULES, ControlSurface, GridError, Planform
from aero.modes import ModeError, PolynomialMode, TabulatedMode

from .validate import CaseError, Table


#: Grids of the oscillating solver's A(p) (``[grid] kind``): conforming quadrilaterals
#: (``aero.conforming``) or Stark's uniform elements (``aero.grid``).
GRID_KINDS = ("conforming", "stark")


@dataclass(frozen=True)
class GridSpec:
    """Element grids and time steps.

    ``i_s``, ``j_s``, ``steps``, ``rule``: Stark's grid of the indicial march (Eqs. 12-13,
    t_k = k 2dx). ``kind``: the grid of the oscillating solver's A(ik) (the default A(p) of 3-D
    flutter runs): "conforming" (``aero.conforming``, ``aero_i_s`` x ``aero_j_s``, default the
    same counts) or "stark" (the march's grid). ``error_estimate``: state the discretization
    error of the flutter point from a companion grid; ``target_error``: refine until the
    estimated relative error of the flutter speed is below it (``flutter.app.grid_error``).
    """

    i_s: int = 24
    j_s: int = 20
    steps: int = 100
    rule: str = "trailing_edge"
    kind: str = "conforming"
    aero_i_s: int | None = None
    aero_j_s: int | None = None
    error_estimate: bool = True
    target_error: float | None = None

    @property
    def aero_counts(self) -> tuple:
        """(i_s, j_s) of the oscillating solver's conforming grid."""
        return (self.aero_i_s or self.i_s, self.aero_j_s or self.j_s)


def parse_grid(t: Table) -> GridSpec:
    spec = GridSpec(i_s=t.integer("i_s", 24, low=2), j_s=t.integer("j_s", 20, low=1),
                    steps=t.integer("steps", 100, low=2),
                    rule=t.string("rule", "trailing_edge", choices=GRID_RULES),
                    kind=t.string("kind", "conforming", choices=GRID_KINDS),
                    aero_i_s=t.integer("aero_i_s", None, low=2), aero_j_s=t.integer("aero_j_s", None, low=1),
                    error_estimate=t.boolean("error_estimate", True),
                    target_error=t.number("target_error", None, low=0, low_open=True))
    t.finish()
    return spec


def parse_planform(t: Table, file: str):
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


def parse_control_surface(t: Table, planform: Planform, file: str) -> ControlSurface:
    name = t.string("name")
    try:
        cs = ControlSurface(name=name, eta_inner=t.number("eta_inner"), eta_outer=t.number("eta_outer"),
                            x_hinge=t.number("x_hinge"))
        cs.check_inside(planform)
    except GridError as exc:
        raise CaseError(file, str(exc)) from None
    t.finish()
    return cs


#: Highest power of x or eta in a polynomial mode: x reaches 2 L, and 2^20 ~ 1e6 already makes
#: the other terms round-off; higher powers overflow the quadrature (docs/limits.md).
MAX_POWER = 20
#: Largest |coefficient| of a polynomial term (shapes are normalized; docs/limits.md).
MAX_COEFFICIENT = 1e6


def _terms(t: Table) -> tuple:
    """``terms`` of a polynomial mode: [x_power, eta_power, coefficient] triples."""
    terms = t.raw("terms")
    if not isinstance(terms, list) or not terms or not all(isinstance(x, list) and len(x) == 3 for x in terms):
        raise t.error("terms", f"must be a non-empty list of [x_power, eta_power, coefficient], got {_short(terms)}")
    out = []
    for a, b, c in terms:
        for power in (a, b):
            if isinstance(power, bool) or not isinstance(power, int) or not 0 <= power <= MAX_POWER:
                raise t.error("terms", f"powers must be integers in [0, {MAX_POWER}], got {_short([a, b, c])}")
        if isinstance(c, bool) or not isinstance(c, (int, float)) or not abs(c) <= MAX_COEFFICIENT:
            raise t.error("terms", f"coefficients must be numbers with |c| <= {MAX_COEFFICIENT:g} "
                                   f"(not strings or booleans), got {_short([a, b, c])}")
        out.append((a, b, float(c)))
    return tuple(out)


def _short(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _check_covers(t: Table, mode, region: str, surfaces) -> None:
    """A tabulated mode's stations must span its region (the wing: x in [0, 2] L, eta in [0, 1]; a
    control surface: behind its hinge, between its stations): outside the table the end pieces
    are extrapolated, and a table over a corner of the wing was taken for the whole wing."""
    cs = next((c for c in surfaces if c.name == region), None)
    need = {"x": (0.0, 2.0) if cs is None else (cs.x_hinge, 2.0),
            "eta": (0.0, 1.0) if cs is None else (cs.eta_inner, cs.eta_outer)}
    for key, (low, high) in need.items():
        values = [float(v) for v in t.data[key]]
        if values[0] > low + 1e-9 or values[-1] < high - 1e-9:
            raise t.error(key, f"must span the region {region!r} ({key} from {low:g} to {high:g}): outside the table "
                               f"its end pieces are extrapolated, got {values[0]:g} .. {values[-1]:g}")


def parse_mode(t: Table, surfaces, file: str):
    name = t.string("name")
    kind = t.string("type", "polynomial", choices=("polynomial", "tabulated"))
    regions = ("wing", *(cs.name for cs in surfaces))
    region = t.string("region", "wing", choices=regions)
    try:
        if kind == "polynomial":
            mode = PolynomialMode(name, _terms(t), region, t.number("x_shift", 0.0, low=-10.0, high=10.0))
        else:
            mode = TabulatedMode(name, t.numbers("x", min_len=2), t.numbers("eta", min_len=2),
                                 t.matrix("values"), region)
            _check_covers(t, mode, region, surfaces)
    except ModeError as exc:
        raise CaseError(file, str(exc)) from None
    t.finish()
    return mode
