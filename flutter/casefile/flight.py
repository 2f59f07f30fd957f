"""The ``[flight]`` table of a case file: densities or altitudes, the speeds (docs/cases.md).

Densities are given directly (``densities_kg_m3``) or as geometric altitudes (``altitudes_m``,
the 1976 U.S. Standard Atmosphere, ``flutter.atmosphere``). Speeds are a range
(``speed_range_m_s`` and ``n_speeds``) or an explicit increasing list (``speeds_m_s``), of true
airspeed (the default) or of equivalent airspeed (``airspeed = "equivalent"``: then every
density has its own true-airspeed grid TAS = EAS sqrt(rho0/rho)). ``g_required`` is the
required damping line of the V-g plots; ``dive_speed_eas_m_s`` the design dive speed V_D (EAS),
one for all densities or one per density, for the flutter and damping margins against 1.15 V_D
(docs/results.md §6).

Mach (docs/cases.md, docs/flutter.md "Mach number"): ``mach`` is the Mach number of the
aerodynamics of the flutter analysis (0, the incompressible solver, by default);
``temperature_offset_k`` an ISA deviation of the altitudes (for their densities and speeds of
sound); ``matched_point = true`` adds the matched-point analysis (``flutter.sweep.matched``) on
the Mach numbers ``mach_numbers``: it needs altitudes (a speed of sound per condition).
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from flutter.atmosphere import (
    MAX_ALTITUDE_M,
    altitude_of_density_m,
    density_kg_m3,
    speed_of_sound_m_s,
    true_airspeed,
)

from .validate import Table

AIRSPEEDS = ("true", "equivalent")

#: Largest Mach number of the aerodynamics (the subsonic solver's range).
MACH_MAX = 0.9
#: ``flight.mach_numbers`` when not given (those up to 0.9 are kept: all of them).
DEFAULT_MACH_NUMBERS = (0.0, 0.3, 0.5, 0.7, 0.8)


@dataclass(frozen=True)
class FlightConditions:
    """Densities and speeds of a flutter analysis.

    Attributes
    ----------
    densities_kg_m3 : tuple of float
        Air densities [kg/m^3], each > 0 (from ``altitudes_m`` when those are given).
    speed_range_m_s : (float, float)
        First and last airspeed of the grid [m/s], 0 < start < stop (U = 0 has no reduced
        frequency); true or equivalent airspeed as ``airspeed`` says.
    n_speeds : int
        Number of equally spaced speeds, >= 2 (ignored when ``speed_list_m_s`` is given).
    altitudes_m : tuple of float or None
        Geometric altitudes [m] the densities come from (1976 standard atmosphere), else None.
    speed_list_m_s : tuple of float or None
        An explicit increasing speed grid [m/s] (replaces the range).
    airspeed : {"true", "equivalent"}
        What the speeds are.
    g_required : float or None
        Required structural damping g (e.g. 0.03): the line on the V-g plots and the speed
        where each branch's g crosses it.
    dive_speeds_eas_m_s : tuple of float or None
        Design dive speed V_D [m/s, equivalent airspeed] per density (the margins of
        ``flutter.sweep.margins.design_margins``), else None.
    mach : float
        Mach number of the aerodynamics of the flutter analysis, 0 <= M <= 0.9 (0: incompressible).
    temperature_offset_k : float
        ISA deviation dT [K] of the altitudes (``flutter.atmosphere``); 0 without altitudes.
    matched_point : bool
        Add the matched-point analysis (``flutter.sweep.matched``; needs altitudes).
    mach_numbers : tuple of float
        The Mach numbers of the matched-point analysis, increasing, in [0, 0.9].
    """

    densities_kg_m3: tuple
    speed_range_m_s: tuple
    n_speeds: int = 50
    altitudes_m: tuple | None = None
    speed_list_m_s: tuple | None = None
    airspeed: str = "true"
    g_required: float | None = None
    dive_speeds_eas_m_s: tuple | None = None
    mach: float = 0.0
    temperature_offset_k: float = 0.0
    matched_point: bool = False
    mach_numbers: tuple = DEFAULT_MACH_NUMBERS

    @property
    def speeds_m_s(self) -> np.ndarray:
        """The speed grid as given [m/s] (true or equivalent airspeed), shape (n,)."""
        if self.speed_list_m_s is not None:
            return np.array(self.speed_list_m_s, dtype=float)
        return np.linspace(self.speed_range_m_s[0], self.speed_range_m_s[1], self.n_speeds)

    @property
    def equivalent(self) -> bool:
        """True when the speeds are equivalent airspeeds (a true-airspeed grid per density)."""
        return self.airspeed == "equivalent"

    def true_airspeeds_m_s(self, density_kg_m3: float) -> np.ndarray:
        """True-airspeed grid [m/s] at one density: the grid itself, or EAS sqrt(rho0/rho)."""
        U = self.speeds_m_s
        return true_airspeed(U, density_kg_m3) if self.equivalent else U

    def speeds_of_sound_m_s(self) -> tuple:
        """Speed of sound [m/s] per density: of the altitude (with the ISA deviation), else of the
        standard altitude of the density (``flutter.atmosphere``)."""
        z = self.altitudes_m or [altitude_of_density_m(r) for r in self.densities_kg_m3]
        return tuple(float(a) for a in speed_of_sound_m_s(list(z), self.temperature_offset_k))

    def to_dict(self) -> dict:
        """JSON-ready description (docs/results.md, ``flight``)."""
        return {"densities_kg_m3": list(self.densities_kg_m3),
                "mach": self.mach, "temperature_offset_k": self.temperature_offset_k,
                "speeds_of_sound_m_s": list(self.speeds_of_sound_m_s()),
                "matched_point": self.matched_point,
                "mach_numbers": list(self.mach_numbers) if self.matched_point else None,
                "altitudes_m": None if self.altitudes_m is None else list(self.altitudes_m),
                "airspeed": self.airspeed, "speeds_m_s": self.speeds_m_s,
                "true_airspeeds_m_s": [self.true_airspeeds_m_s(d) for d in self.densities_kg_m3],
                "g_required": self.g_required,
                "dive_speeds_eas_m_s": None if self.dive_speeds_eas_m_s is None else list(self.dive_speeds_eas_m_s)}


def _speeds(t: Table):
    if t.has("speeds_m_s"):
        if t.has("speed_range_m_s") or t.has("n_speeds"):
            raise t.error("speeds_m_s", "replaces `speed_range_m_s` and `n_speeds`: give one or the other")
        speeds = t.numbers("speeds_m_s", min_len=2, low=0, low_open=True)
        if any(b <= a for a, b in itertools.pairwise(speeds)):
            raise t.error("speeds_m_s", f"must be increasing, got {speeds}")
        return (speeds[0], speeds[-1]), len(speeds), tuple(speeds)
    speeds = t.numbers("speed_range_m_s", min_len=2, low=0, low_open=True)
    if len(speeds) != 2 or not speeds[1] > speeds[0]:
        raise t.error("speed_range_m_s", f"must be [start, stop] with 0 < start < stop, got {speeds}")
    return tuple(speeds), t.integer("n_speeds", 50, low=2), None


def _densities(t: Table):
    if t.has("altitudes_m"):
        if t.has("densities_kg_m3"):
            raise t.error("altitudes_m", "replaces `densities_kg_m3`: give one or the other")
        z = t.numbers("altitudes_m", low=-5000.0)
        if max(z) > MAX_ALTITUDE_M:
            raise t.error("altitudes_m", f"must be <= {MAX_ALTITUDE_M:g} m (1976 standard atmosphere), got {max(z)}")
        t.check_distinct("altitudes_m", z, "an altitude")   # the same analysis twice, its branches listed twice
        dT = t.number("temperature_offset_k", 0.0)
        return tuple(float(r) for r in density_kg_m3(z, dT)), tuple(z), dT
    if t.has("temperature_offset_k") and t.number("temperature_offset_k") != 0.0:   # its own rules first
        raise t.error("temperature_offset_k", "must come with `flight.altitudes_m` (it is an ISA deviation of the "
                                              "altitudes), not with `densities_kg_m3`")
    densities = t.numbers("densities_kg_m3", low=0, low_open=True)
    t.check_distinct("densities_kg_m3", densities, "a density")
    return tuple(densities), None, 0.0


def _mach(t: Table, partial: dict, altitudes):
    """``mach``, ``matched_point`` and ``mach_numbers`` (docs/cases.md)."""
    from .aero import TWO_D_MODELS

    mach = t.number("mach", 0.0, low=0.0, high=MACH_MAX)
    matched = t.boolean("matched_point", False)
    aero = partial.get("aero")
    model = getattr(aero, "model", None)
    needs = [k for k, used in (("mach", mach > 0), ("matched_point", matched)) if used]
    for key in needs:
        if model in TWO_D_MODELS:
            raise t.error(key, f"must have the 3-D oscillating solver's A(ik): `aero.model` = {model!r} is "
                               "incompressible (the 2-D section has no Mach number)")
        if getattr(aero, "transfer", None) == "phi":
            raise t.error(key, "must have an A(p) fitted to the oscillating solver's A(ik): `aero.transfer` = 'phi' "
                               "(the indicial solver) is incompressible")
    if matched and altitudes is None:
        raise t.error("matched_point", "= true must come with `flight.altitudes_m` (the speed of sound of each "
                                       "altitude): densities alone give no temperature")
    if not t.has("mach_numbers"):
        return mach, matched, DEFAULT_MACH_NUMBERS
    numbers = t.numbers("mach_numbers", min_len=2, low=0.0)
    if any(m > MACH_MAX for m in numbers) or any(b <= a for a, b in itertools.pairwise(numbers)):
        raise t.error("mach_numbers", f"must be increasing values in [0, {MACH_MAX:g}], got {numbers}")
    if not matched:
        raise t.error("mach_numbers", "must come with `flight.matched_point = true` (they are the Mach numbers of "
                                      "the matched-point analysis)")
    return mach, matched, tuple(numbers)


def parse_flight(t: Table, partial: dict) -> FlightConditions:
    """``[flight]``: densities_kg_m3 or altitudes_m (temperature_offset_k); speed_range_m_s + n_speeds
    or speeds_m_s; airspeed ("true"/"equivalent"); g_required; dive_speed_eas_m_s; mach,
    matched_point, mach_numbers (docs/cases.md)."""
    densities, altitudes, dT = _densities(t)
    speed_range, n, speed_list = _speeds(t)
    airspeed = t.string("airspeed", "true", choices=AIRSPEEDS)
    g_required = t.number("g_required", None, low=0.0, high=1.0)
    dive = _dive_speeds(t, len(densities))
    mach, matched, mach_numbers = _mach(t, partial, altitudes)
    t.finish()
    return FlightConditions(densities_kg_m3=densities, speed_range_m_s=speed_range, n_speeds=n,
                            altitudes_m=altitudes, speed_list_m_s=speed_list, airspeed=airspeed,
                            g_required=g_required, dive_speeds_eas_m_s=dive, mach=mach,
                            temperature_offset_k=dT, matched_point=matched, mach_numbers=mach_numbers)


def _dive_speeds(t: Table, n_densities: int):
    """``dive_speed_eas_m_s``: one V_D [m/s EAS] for every density, or a list of one per density."""
    key = "dive_speed_eas_m_s"
    if not t.has(key):
        return None
    if isinstance(t.raw(key), list):
        speeds = t.numbers(key, low=0, low_open=True)
        if len(speeds) != n_densities:
            raise t.error(key, f"must be one speed or a list of one per density/altitude ({n_densities}), "
                               f"got {len(speeds)}")
        return tuple(speeds)
    return (t.number(key, low=0, low_open=True),) * n_densities
