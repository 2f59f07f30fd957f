"""The ``[flight]`` table of a case file: densities and the speed range (docs/cases.md)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .validate import Table


@dataclass(frozen=True)
class FlightConditions:
    """Densities and the speed range of a flutter analysis.

    Attributes
    ----------
    densities_kg_m3 : tuple of float
        Air densities [kg/m^3], each > 0.
    speed_range_m_s : (float, float)
        First and last airspeed [m/s], 0 < start < stop (U = 0 has no reduced frequency).
    n_speeds : int
        Number of equally spaced speeds, >= 2.
    """

    densities_kg_m3: tuple
    speed_range_m_s: tuple
    n_speeds: int = 50

    @property
    def speeds_m_s(self) -> np.ndarray:
        """Equally spaced airspeeds [m/s], shape (n_speeds,)."""
        return np.linspace(self.speed_range_m_s[0], self.speed_range_m_s[1], self.n_speeds)


def parse_flight(t: Table, partial: dict) -> FlightConditions:
    """``[flight]``: densities_kg_m3 (list, > 0), speed_range_m_s = [start, stop] (0 < start < stop), n_speeds."""
    densities = t.numbers("densities_kg_m3", low=0, low_open=True)
    speeds = t.numbers("speed_range_m_s", min_len=2, low=0, low_open=True)
    if len(speeds) != 2 or not speeds[1] > speeds[0]:
        raise t.error("speed_range_m_s", f"must be [start, stop] with 0 < start < stop, got {speeds}")
    n = t.integer("n_speeds", 50, low=2)
    t.finish()
    return FlightConditions(densities_kg_m3=tuple(densities), speed_range_m_s=tuple(speeds), n_speeds=n)
