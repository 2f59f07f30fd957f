"""Stability facts and design margins of a flutter result (docs/results.md §6).

* ``least_damping(result)``: per density and structural branch, the largest damping g (the least
  damped point) within the analysed speed range, where it is and from which speed the branch is
  unstable (g > 0);
* ``hump_facts(result)``: the humps (``Hump``: a local maximum of g below 0 that comes within
  ``flutter.hump_g`` of 0) with that threshold;
* ``design_margins(result)``: with dive speeds V_D (EAS, ``[flight] dive_speed_eas_m_s``) the
  flutter margin against 1.15 V_D in equivalent airspeed at each density (the aeroelastic stability
  envelope of CS 25.629(b)(1)) and the damping margin g_required - g_max up to 1.15 V_D (the
  structural damping g_required assumed in the analysis, AC 25.629-1B; 0 without it).

All three are lists of plain dicts (JSON-ready); ``flutter.sweep.summary`` prints them.
"""
from __future__ import annotations

import numpy as np

from flutter.atmosphere import equivalent_airspeed, true_airspeed

__all__ = ["ENVELOPE_FACTOR", "design_margins", "hump_facts", "least_damping"]

#: CS 25.629(b)(1): the aeroplane is free from aeroelastic instability up to 1.15 V_D (V_D in EAS).
ENVELOPE_FACTOR = 1.15


def _structural(result, rho):
    return [b for b in result.branches if b.density_kg_m3 == rho and not b.is_real and not b.name.startswith("lag:")]


def _in_range(result, b):
    U = b.speeds_m_s
    lo, hi = float(np.min(result.speeds_m_s)), float(np.max(result.speeds_m_s))
    return b.present & np.isfinite(b.damping_g) & (U >= lo * (1 - 1e-12)) & (U <= hi * (1 + 1e-12))


def least_damping(result) -> list:
    """Per density and structural branch: {branch, density_kg_m3, damping_g_max, speed_m_s (where),
    frequency_hz (there), unstable_from_m_s (the lowest flutter onset of the branch, or None)}."""
    out = []
    for rho in result.densities_kg_m3:
        for b in sorted(_structural(result, rho), key=lambda b: b.index):
            ok = _in_range(result, b)
            if not np.any(ok):
                continue
            j = np.flatnonzero(ok)[int(np.argmax(b.damping_g[ok]))]
            onsets = [c.speed_m_s for c in result.flutter if c.onset and c.branch == b.name and c.density_kg_m3 == rho]
            out.append({"branch": b.name, "density_kg_m3": rho, "damping_g_max": float(b.damping_g[j]),
                        "speed_m_s": float(b.speeds_m_s[j]), "frequency_hz": float(b.frequency_hz[j]),
                        "unstable_from_m_s": min(onsets) if onsets else None})
    return out


def hump_facts(result) -> list:
    """The result's humps as dicts with the threshold they were found with (``flutter.hump_g``)."""
    threshold = float(result.options.get("hump_g", -0.05)) if isinstance(result.options, dict) else -0.05
    return [{**h.to_dict(), "threshold_g": threshold} for h in result.humps]


def design_margins(result) -> list:
    """Per density with a dive speed: the flutter and damping margins (module docstring).

    Returns dicts {density_kg_m3, dive_speed_eas_m_s, envelope_eas_m_s (1.15 V_D), envelope_tas_m_s,
    flutter_eas_m_s (lowest onset or None), flutter_margin (V_F/(1.15 V_D) - 1, EAS; None without
    flutter), analysed_to_eas_m_s (the top of the speed range), covered (the range reaches 1.15 V_D),
    g_reference (g_required or 0), damping_g_max (largest g of a structural branch up to 1.15 V_D),
    damping_margin (g_reference - damping_g_max), branch (where g is largest), cleared (no flutter up to
    1.15 V_D shown by a range that reaches it)}.
    """
    dive = getattr(result, "dive_speeds_eas_m_s", None)
    if dive is None:
        return []
    out = []
    g_ref = 0.0 if result.g_required is None else float(result.g_required)
    for rho, vd in zip(result.densities_kg_m3, dive):
        env_eas = ENVELOPE_FACTOR * vd
        env_tas = float(true_airspeed(env_eas, rho))
        first = result.first_flutter(rho)
        f_eas = None if first is None else float(equivalent_airspeed(first.speed_m_s, rho))
        top = float(equivalent_airspeed(float(np.max(result.speeds_m_s)), rho))
        covered = top >= env_eas * (1 - 1e-9)
        g_max, where = -np.inf, None
        for b in _structural(result, rho):
            ok = _in_range(result, b) & (b.speeds_m_s <= env_tas * (1 + 1e-12))
            if np.any(ok) and np.max(b.damping_g[ok]) > g_max:
                g_max, where = float(np.max(b.damping_g[ok])), b.name
        g_max = None if where is None else g_max
        flutter_margin = None if f_eas is None else f_eas / env_eas - 1.0
        cleared = covered and (f_eas is None or f_eas > env_eas)
        out.append({"density_kg_m3": rho, "dive_speed_eas_m_s": float(vd), "envelope_eas_m_s": env_eas,
                    "envelope_tas_m_s": env_tas, "flutter_eas_m_s": f_eas, "flutter_margin": flutter_margin,
                    "analysed_to_eas_m_s": top, "covered": bool(covered), "g_reference": g_ref,
                    "damping_g_max": g_max, "damping_margin": None if g_max is None else g_ref - g_max,
                    "branch": where, "cleared": bool(cleared)})
    return out
