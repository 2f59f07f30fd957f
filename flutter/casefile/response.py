"""The ``[response]`` table of a case file -> ``ResponseOptions`` (docs/cases.md, docs/response.md).

    [response]
    speed_m_s = 150.0               # airspeed U [m/s] (required)
    density_kg_m3 = 1.225           # rho [kg/m^3] (default: the first of [flight])
    input = "impulse"               # impulse | step | sine | one_minus_cosine | control_surface
    coordinate = "pitch"            # a coordinate name or a list (control_surface: the flap coordinate)
    amplitude = 1.0                 # per coordinate: N m (x s for an impulse; per metre in 2-D), rad for a flap
    frequency_hz = 5.0              # sine only
    pulse_s = 0.05                  # one_minus_cosine, control_surface: pulse length or rise time [s]
    shape = "one_minus_cosine"      # control_surface: one_minus_cosine | smoothed_step
    duration_s = 0.5                # [s] (required)
    n_times = 501                   # output times, equispaced from 0
    method = "residues_contour"     # bromwich | residues_contour | residues | state_space | time_marching
    contour = "hyperbola"           # residues_contour: parabola | hyperbola | talbot
    mu_rad_s = 20.0                 # contour s = shift + mu zeta(theta), |theta| <= theta_max, n_nodes
    shift_rad_s = 0.0               #   (default: chosen per window, shift 0)
    theta_max = 6.0
    n_nodes = 64
    window_ratio = 4.0              # windows [t0, window_ratio t0]
    tol = 1e-10                     # inversion tolerance (relative)
    model = "case"                  # "case" or a method of [approximations] (without that table:
                                    #   jones, roger, minimum_state, phi_frequency with aero.rational's defaults)
    compare = true                  # `run`: overlay phi, exact (2-D) and each rational fit
    root_band = [0.05, 6.0]         # root search: |s| in this band times the natural frequencies ...
    root_g_min = -2.0               # ... and damping g = 2 Re s/Im s >= root_g_min

Parsed after ``[flutter]``: the coordinates are checked against the structure's modes (or the
``[flutter]`` subset). A method that needs a rational model with ``model = "case"`` on a phi or
Theodorsen case is rejected here.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

from aero.rational import FITS
from flutter.response import METHODS
from flutter.response.contours import CONTOURS
from flutter.response.inputs import CONTROL_SHAPES, INPUTS

from .aero import TWO_D_MODELS
from .flutter import structural_mode_names
from .validate import MAX_AMPLITUDE, Table

__all__ = ["ResponseOptions", "parse_response", "model_choices"]


#: The excitation keys and the inputs that read them (docs/cases.md); given with another input
#: they are ignored, and the response command says so (as `flutter` does of its unused keys).
INPUT_KEYS = {"frequency_hz": ("sine",), "pulse_s": ("one_minus_cosine", "control_surface"),
              "shape": ("control_surface",)}


def model_choices(approx=None) -> tuple:
    """``response.model`` without an [approximations] table: "case" (the case's own aerodynamics)
    or a fit of ``aero.rational.FITS`` (the live registry) with its defaults; with the table:
    "case" or one of its methods."""
    return ("case", *(FITS if approx is None else approx.methods))


@dataclass(frozen=True)
class ResponseOptions:
    """A validated ``[response]`` table (module docstring)."""

    speed_m_s: float
    density_kg_m3: float
    input: str
    coordinate: tuple
    amplitude: tuple
    duration_s: float
    n_times: int = 501
    method: str = "residues_contour"
    contour: str = "hyperbola"
    model: str = "case"
    frequency_hz: float | None = None
    pulse_s: float | None = None
    shape: str = "one_minus_cosine"
    contour_parameters: dict | None = None
    window_ratio: float = 4.0
    tol: float = 1e-10
    compare: bool = True
    root_band: tuple = (0.05, 6.0)
    root_g_min: float = -2.0
    #: the keys the case file gave (``unused_input_keys``)
    given: frozenset = field(default=frozenset(), compare=False, repr=False)

    def excitation(self):
        from flutter.response.inputs import Excitation

        return Excitation(self.input, self.coordinate, self.amplitude, frequency_hz=self.frequency_hz,
                          pulse_s=self.pulse_s, shape=self.shape)

    def method_options(self, method: str | None = None) -> dict:
        """Keyword options of ``flutter.response.METHODS[method]`` (default: this table's method):
        of the table's contour, tol, window_ratio, contour_parameters, root_band and root_g_min
        those the method's spec takes (nothing else is passed, so nothing warns)."""
        method = self.method if method is None else method
        table = {"contour": self.contour, "tol": self.tol, "window_ratio": self.window_ratio,
                 "contour_parameters": self.contour_parameters, "root_band": self.root_band,
                 "root_g_min": self.root_g_min}
        return METHODS.only_own(method, table)

    def to_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items() if k != "given"}

    def unused_input_keys(self) -> list:
        """The given keys of the excitation that ``input`` does not read (``INPUT_KEYS``), sorted."""
        return sorted(k for k, kinds in INPUT_KEYS.items() if k in self.given and self.input not in kinds)


def _names(t: Table, key, partial):
    raw = t.raw(key)
    names = [raw] if isinstance(raw, str) else raw
    if not isinstance(names, list) or not names or not all(isinstance(c, str) and c for c in names):
        raise t.error(key, f"must be a coordinate name or a non-empty list of names, got {raw!r}")
    flutter = partial.get("sections", {}).get("flutter")
    known = (flutter.modes if flutter is not None and flutter.modes else None) or structural_mode_names(partial)
    if known is not None:
        bad = [c for c in names if c not in known]
        if bad:
            raise t.error(key, f"names {bad[0]!r}, not a coordinate of the response; valid: {', '.join(known)}")
    return tuple(names)


def _check_flap(t: Table, name: str, partial) -> None:
    """The coordinate of a control_surface input moves a control surface: a mode of
    ``[[modes]]`` whose region is a control surface, or the typical section's ``flap``. (A mode of
    the wing, plunge say, was taken and prescribed as if it were the flap.) The modes of an FE
    model carry no region: there any coordinate is taken."""
    modes = {m.name: m for m in (partial.get("modes") or ())}
    if name in modes:
        if getattr(modes[name], "region", "wing") == "wing":
            raise t.error("coordinate", f"of a control_surface input must be a mode of a control surface (its "
                                        f"`region`), got {name!r}, a mode of the wing")
        return
    structure = partial.get("sections", {}).get("structure")
    section = getattr(structure, "model", None)
    if hasattr(section, "flap") and name != "flap":
        why = "'flap'" if section.flap is not None else "'flap', and the section has none (`[structure.flap]`)"
        raise t.error("coordinate", f"of a control_surface input must be the section's flap coordinate {why}, "
                                    f"got {name!r}")


def _amplitudes(t: Table, n):
    raw = t.raw("amplitude", 1.0)
    vals = [raw] * n if isinstance(raw, (int, float)) and not isinstance(raw, bool) else raw
    if not isinstance(vals, list) or len(vals) != n or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and abs(v) <= MAX_AMPLITUDE for v in vals):
        raise t.error("amplitude", f"must be a number with |amplitude| <= {MAX_AMPLITUDE:g} or a list of {n} "
                                   f"such numbers (one per coordinate), got {raw!r}")
    return tuple(float(v) for v in vals)


def _density(t: Table, partial):
    flight = partial.get("sections", {}).get("flight")
    default = flight.densities_kg_m3[0] if flight is not None else None
    if default is None and not t.has("density_kg_m3"):
        raise t.error("density_kg_m3", "is required when the case has no [flight] densities")
    return t.number("density_kg_m3", default, low=0, low_open=True)


#: Largest |zeta(theta_max)| of a given contour: its ends at |s| <= 1e6 mu (mu <= 1e8 rad/s) keep
#: T(s) ~ M s^2 far from overflow; the hyperbola's theta_max = 1000 reached |zeta| = 4e149.
MAX_ZETA = 1e6


def _check_theta_max(t: Table, contour: str, theta_max: float) -> None:
    """``theta_max`` within the shape's limit and with |zeta(theta_max)| <= ``MAX_ZETA``."""
    shape = CONTOURS[contour]
    def ok(th):
        return th <= shape.theta_limit and abs(shape.zeta(complex(th))) <= MAX_ZETA

    if ok(theta_max):
        return
    lo, hi = 0.0, min(theta_max, shape.theta_limit)
    for _ in range(60):            # the largest admissible theta_max, for the message
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    raise t.error("theta_max", f"must be <= {lo:.4g} for the {contour} contour (its ends within the shape's limit "
                               f"and |zeta| <= {MAX_ZETA:g}), got {theta_max:g}")


def parse_response(t: Table, partial: dict) -> ResponseOptions:
    """Validate ``[response]`` (module docstring) -> ResponseOptions."""
    d = ResponseOptions
    speed = t.number("speed_m_s", low=0, low_open=True)
    density = _density(t, partial)
    kind = t.string("input", choices=INPUTS)
    coords = _names(t, "coordinate", partial)
    if kind == "control_surface" and len(coords) != 1:
        raise t.error("coordinate", f"of a control_surface input must be one flap coordinate, got {list(coords)}")
    if kind == "control_surface":
        _check_flap(t, coords[0], partial)
    amps = _amplitudes(t, len(coords))
    duration = t.number("duration_s", low=0, low_open=True)
    n_times = t.integer("n_times", d.n_times, low=2, high=1_000_000)
    method = t.string("method", d.method, choices=tuple(METHODS))
    contour = t.string("contour", d.contour, choices=tuple(CONTOURS))
    approx = partial.get("sections", {}).get("approximations")
    choices = model_choices(approx)
    model = t.string("model", d.model, choices=choices)
    rational = tuple(m for m in choices[1:] if m in FITS and FITS[m].returns_rational)
    aero = partial.get("aero")
    transfer = getattr(aero, "transfer", None)
    own_rational = aero is not None and transfer in FITS and FITS[transfer].returns_rational and \
        aero.model not in TWO_D_MODELS
    if METHODS[method].needs_rational and model not in rational and not (model == "case" and own_rational):
        raise t.error("method", f"= {method!r} needs a rational aerodynamic model: set `response.model` to one of "
                                f"{', '.join(rational)}")
    freq = t.number("frequency_hz", None, low=0, low_open=True)
    if kind == "sine" and freq is None:
        raise t.error("frequency_hz", "is required for a sine input")
    pulse = t.number("pulse_s", None, low=0, low_open=True)
    if kind in ("one_minus_cosine", "control_surface") and pulse is None:
        raise t.error("pulse_s", f"is required for a {kind} input")
    shape = t.string("shape", d.shape, choices=CONTROL_SHAPES)
    params = {}
    for key in ("mu_rad_s", "theta_max"):
        v = t.number(key, None, low=0, low_open=True)
        if v is not None:
            params[key] = v
    if "theta_max" in params:
        _check_theta_max(t, contour, params["theta_max"])
    shift = t.number("shift_rad_s", None)
    if shift is not None:
        params["shift_rad_s"] = shift
    nn = t.integer("n_nodes", None, low=8, high=8192)
    if nn is not None:
        if nn % 2:
            raise t.error("n_nodes", f"must be even, got {nn}")
        params["n_nodes"] = nn
    band = tuple(t.numbers("root_band", list(d.root_band), min_len=2, low=0, low_open=True))
    if len(band) != 2 or not band[0] < 1 < band[1]:
        raise t.error("root_band", f"must be [low, high] with low < 1 < high (times the natural frequencies), got {list(band)}")
    opts = ResponseOptions(speed, density, kind, coords, amps, duration, n_times, method, contour, model, freq,
                           pulse, shape, params or None,
                           t.number("window_ratio", d.window_ratio, low=1, low_open=True, high=100),
                           t.number("tol", d.tol, low=1e-14, high=1e-3),
                           t.boolean("compare", True), band,
                           t.number("root_g_min", d.root_g_min, high=0, high_open=True))
    t.finish()
    return replace(opts, given=frozenset(k for k in t.data if isinstance(k, str)))
