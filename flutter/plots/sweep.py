"""Figures of a FlutterResult: V-g, V-f and the root locus (never calls plt.show()).

Legends name each branch by its index, its frequency at the lowest speed and its largest
participations (``Branch.label``), with the density where there are several; they sit outside
the axes, and the flutter/divergence labels (speed and frequency) above them, so that neither
hides a curve. The V-g and V-f plots take ``x = "speed"`` (default), ``"k"`` (reduced frequency
k = omega b_ref/U) or ``"1/k"`` for the horizontal axis; the V-g plot draws g = 0 beneath the
branches and the required damping ``g_required`` (argument, default the result's) as a dashed
line. The k-method's g is the structural damping required for neutral stability and is
labelled so.
"""
from __future__ import annotations

import numpy as np

from aero.plots import axes

__all__ = ["plot_vg", "plot_vf", "plot_locus", "g_limits", "PLOTS", "LEGEND_FONT_PT", "G_LIMIT"]

_STYLES = ("-", "--", ":", "-.")


def _axes(ax=None, figsize=(10.0, 4.8)):
    return axes(ax, figsize)


def _colors(result):
    import matplotlib.pyplot as plt

    names = []
    for b in result.branches:
        if b.name not in names:
            names.append(b.name)
    cycle = plt.rcParams["axes.prop_cycle"].by_key().get("color", ["C0"])
    return {nm: cycle[i % len(cycle)] for i, nm in enumerate(names)}


#: Font size [pt] of legends and point labels: 9 pt at 120 dpi is 15 px in the PNG, >= 10 px in the
#: report as long as a figure is shown at >= 2/3 of its pixel width (tests/test_report_browser.py).
LEGEND_FONT_PT = 9.0

#: Default V-g range: every crossing and hump is inside, but g is shown within +-0.5 at most
#: (strongly damped aerodynamic roots below -1 crush the curves that matter); ``g_range="all"`` widens it.
G_LIMIT = 0.5


def _label(result, b, altitudes_m=None):
    text = b.label or b.name
    if b.label:   # the short form for a legend: "mode 3 (14.6 Hz at 5 m/s): 36 % pitch, 22 % plunge"
        text = text.split(";")[0]
    if len(result.densities_kg_m3) > 1 or altitudes_m is not None:
        return f"{text}, {_condition(result, b.density_kg_m3, altitudes_m)}"
    return text


def _condition(result, rho, altitudes_m=None):
    """"rho = 1.225 kg/m^3" (4 significant digits), with "altitude 3000 m" where the case gives altitudes."""
    text = rf"$\rho$ = {rho:.4g} kg/m$^3$"
    alt = None if altitudes_m is None else dict(zip(result.densities_kg_m3, altitudes_m)).get(rho)
    return text if alt is None else f"altitude {alt:g} m, {text}"


def _style(result, b):
    return _STYLES[list(result.densities_kg_m3).index(b.density_kg_m3) % len(_STYLES)]


AXES = {"speed": r"airspeed $U$ [m/s]", "k": r"reduced frequency $k = \omega b_\mathrm{ref}/U$",
        "1/k": r"inverse reduced frequency $1/k = U/(\omega b_\mathrm{ref})$"}


def _abscissa(b, x):
    """Horizontal coordinate of a branch's samples for the axis ``x`` (see AXES)."""
    if x == "speed":
        return b.speeds_m_s
    k = b.reduced_frequency
    with np.errstate(divide="ignore", invalid="ignore"):
        return k if x == "k" else np.where(k > 0, 1.0 / k, np.nan)


def _point_abscissa(c, x):
    if x == "speed":
        return c.speed_m_s
    k = c.reduced_frequency
    return k if x == "k" else (1.0 / k if k > 0 else np.nan)


def _check_axis(x):
    if x not in AXES:
        raise ValueError(f"`x` must be one of {sorted(AXES)}, got {x!r}")


def _speed_axis(ax, result, x="speed"):
    if x == "speed":
        ax.set_xlim(result.speeds_m_s[0], result.speeds_m_s[-1])
    else:   # k spans decades (0.03 ... 30 on the typical section): a linear axis crushes every branch below k = 1
        ax.set_xscale("log")
    label = AXES[x]
    if x != "speed":
        label += f" ($b_\\mathrm{{ref}}$ = {result.reference_length_name}, {result.reference_length_m:.4g} m)"
    ax.set_xlabel(label)
    ax.grid(True, alpha=0.3)


def _legend(ax):
    ax.legend(fontsize=LEGEND_FONT_PT, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
              frameon=False)


def _near(ax, a, b, lo, hi):
    """Two point labels at abscissae a, b would overlap: closer than 12 % of the axis (log axes: in log)."""
    if ax.get_xscale() == "log" and min(a, b, lo) > 0:
        return abs(np.log(a / b)) < 0.12 * np.log(hi / lo)
    return abs(a - b) < 0.12 * (hi - lo)


def _mark_points(ax, result, y_of, with_divergence=True, x="speed"):
    """Markers at the points and, above the axes (where they hide no curve), "F 97.39 m/s, 13.41 Hz"
    labels joined to them by a dotted vertical line; labels of close points are staggered."""
    import matplotlib.transforms as mtransforms

    pts = [(c, "o") for c in result.flutter] + ([(c, "s") for c in result.divergence] if with_divergence else [])
    top = mtransforms.blended_transform_factory(ax.transData, ax.transAxes)
    last, row, rows = None, 0, 0
    lo, hi = ax.get_xlim()
    for c, marker in sorted(pts, key=lambda t: _point_abscissa(t[0], x)):
        xc, y = _point_abscissa(c, x), y_of(c)
        if not np.isfinite(xc):
            continue
        ax.plot([xc], [y], marker=marker, color="k", ms=6, mfc="none", zorder=5)
        ax.axvline(xc, color="k", lw=0.6, ls=":", zorder=1)
        kind = "F" if c.kind == "flutter" else "D"
        text = f"{kind} {c.speed_m_s:.2f} m/s" + (f", {c.frequency_hz:.2f} Hz" if c.kind == "flutter" else "")
        row = row + 1 if last is not None and _near(ax, xc, last, lo, hi) else 0
        last = xc
        # rows in points, the unit of the title's pad (_title): they stay below it whatever the axes' height
        ax.annotate(text, xy=(xc, 1.0), xycoords=top, xytext=(0, 4 + 16 * row), textcoords="offset points",
                    fontsize=LEGEND_FONT_PT, ha="center", va="bottom",
                    bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="0.6", lw=0.5))
        rows = max(rows, row + 1)
    return rows


METHOD_TITLES = {"nonlinear": "nonlinear eigenvalue solution", "k": "k-method", "pk": "p-k method"}


def _title(ax, text, result, n_rows=1):
    ax.set_title(f"{text} ({METHOD_TITLES.get(result.method, result.method)})", pad=6 + 16 * n_rows)


def g_limits(result, g_required=None, g_range="default"):
    """(low, high) of the V-g axis: the range of every branch's g, clipped to +-``G_LIMIT`` (0.5) unless
    ``g_range`` = "all", but always containing g = 0, ``g_required``, every hump's g and the damping
    at every sample next to a crossing of 0 (so that each crossing and hump is drawn); 5 % margins."""
    g_all = np.concatenate([b.damping_g[np.isfinite(b.damping_g)] for b in result.branches] or [np.zeros(0)])
    if g_all.size == 0:
        g_all = np.zeros(1)
    must = [0.0] + ([] if g_required is None else [g_required]) + [h.damping_g for h in result.humps]
    lo, hi = float(g_all.min()), float(g_all.max())
    if g_range != "all":
        lo, hi = max(lo, -G_LIMIT), min(hi, G_LIMIT)
    lo, hi = min([lo] + must), max([hi] + must)
    if hi - lo < 1e-3:
        lo, hi = lo - 0.05, hi + 0.05
    return lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo)


def plot_vg(result, ax=None, x="speed", g_required=None, g_range="default", altitudes_m=None):
    """Damping against airspeed (or k, 1/k: module docstring), one labelled line per branch; (fig, ax).

    g = 2 Re s/Im s for the nonlinear and p-k methods; for the k-method the structural damping
    required for neutral stability. ``g_required`` (default ``result.g_required``) is drawn as a
    black dashed line of its own, labelled. The vertical range is ``g_limits`` (``g_range="all"``:
    every branch's whole range); ``altitudes_m`` (in the order of the densities) names the altitude
    in the legend.
    """
    _check_axis(x)
    if g_range not in ("default", "all"):
        raise ValueError(f"`g_range` must be 'default' or 'all', got {g_range!r}")
    fig, ax = _axes(ax)
    colors = _colors(result)
    ax.axhline(0.0, color="k", lw=0.8, zorder=1)
    for b in result.branches:
        g = b.damping_g
        if not np.any(np.isfinite(g)):
            continue
        ax.plot(_abscissa(b, x), g, _style(result, b), color=colors[b.name], label=_label(result, b, altitudes_m),
                zorder=2)
    g_req = result.g_required if g_required is None else g_required
    if g_req is not None:
        ax.axhline(g_req, color="k", lw=1.4, ls=(0, (6, 3)), zorder=1.5,
                   label=f"required damping $g_\\mathrm{{req}}$ = {g_req:g}")
    _speed_axis(ax, result, x)
    ax.set_ylim(*g_limits(result, g_req, g_range))
    rows = _mark_points(ax, result, lambda c: 0.0, x=x)
    if result.method == "k":
        ax.set_ylabel(r"required structural damping $g$ (k-method)")
    else:
        ax.set_ylabel(r"damping $g = 2\,\mathrm{Re}\,s\,/\,\mathrm{Im}\,s$")
    _title(ax, "V-g", result, rows)
    _legend(ax)
    return fig, ax


def plot_vf(result, ax=None, x="speed", altitudes_m=None):
    """Frequency Im s/2pi against airspeed (or k, 1/k), one labelled line per branch; (fig, ax)."""
    _check_axis(x)
    fig, ax = _axes(ax)
    colors = _colors(result)
    for b in result.branches:
        f = np.where(b.present, b.frequency_hz, np.nan)
        ax.plot(_abscissa(b, x), f, _style(result, b), color=colors[b.name], label=_label(result, b, altitudes_m),
                zorder=2)
    _speed_axis(ax, result, x)
    rows = _mark_points(ax, result, lambda c: c.frequency_hz, x=x)
    ax.set_ylabel(r"frequency $f = \mathrm{Im}\,s / 2\pi$ [Hz]")
    _title(ax, "V-f", result, rows)
    _legend(ax)
    return fig, ax


def plot_locus(result, ax=None, frequency_hz_max=None, altitudes_m=None):
    """Root locus in the s-plane (Re s, Im s) [rad/s], branches labelled, speed increasing along
    the arrows; the search region's boundary when known; (fig, ax)."""
    fig, ax = _axes(ax, figsize=(10.0, 6.5))
    colors = _colors(result)
    for b in result.branches:
        s = b.s[b.present]
        if s.size == 0:
            continue
        ax.plot(s.real, s.imag, _style(result, b), color=colors[b.name], label=_label(result, b, altitudes_m),
                zorder=2)
        ax.plot(s.real[:1], s.imag[:1], "o", color=colors[b.name], ms=4)
        if s.size > 1:
            ax.annotate("", xy=(s.real[-1], s.imag[-1]), xytext=(s.real[-2], s.imag[-2]),
                        arrowprops=dict(arrowstyle="->", color=colors[b.name]))
    for c in result.flutter:
        ax.plot([0.0], [c.s.imag], "ko", mfc="none", zorder=5)
    ax.axvline(0.0, color="k", lw=0.8, zorder=1)
    ax.axhline(0.0, color="k", lw=0.8, zorder=1)
    if frequency_hz_max is not None:
        ax.set_ylim(-0.05 * 2 * np.pi * frequency_hz_max, 2 * np.pi * frequency_hz_max)
    ax.set_xlabel(r"$\mathrm{Re}\,s$ [rad/s]")
    ax.set_ylabel(r"$\mathrm{Im}\,s$ [rad/s]")
    ax.set_title(f"root locus, U = {result.speeds_m_s[0]:.4g} ... {result.speeds_m_s[-1]:.4g} m/s "
                 f"({METHOD_TITLES.get(result.method, result.method)})")
    ax.grid(True, alpha=0.3)
    _legend(ax)
    return fig, ax


#: ``FlutterResult.plot(kind=...)``: kind -> function(result, ax=None) -> (fig, ax).
PLOTS = {"vg": plot_vg, "vf": plot_vf, "locus": plot_locus}
