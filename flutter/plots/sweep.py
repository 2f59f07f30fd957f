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

__all__ = ["plot_vg", "plot_vf", "plot_locus", "PLOTS"]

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


def _label(result, b):
    text = b.label or b.name
    if b.label:   # the short form for a legend: "mode 3 (14.6 Hz at 5 m/s): 36 % pitch, 22 % plunge"
        text = text.split(";")[0]
    if len(result.densities_kg_m3) > 1:
        return rf"{text}, $\rho$ = {b.density_kg_m3:g} kg/m$^3$"
    return text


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
    label = AXES[x]
    if x != "speed":
        label += f" ($b_\\mathrm{{ref}}$ = {result.reference_length_name}, {result.reference_length_m:.4g} m)"
    ax.set_xlabel(label)
    ax.grid(True, alpha=0.3)


def _legend(ax):
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, frameon=False)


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
        row = row + 1 if last is not None and abs(xc - last) < 0.12 * (hi - lo) else 0
        last = xc
        # rows in points, the unit of the title's pad (_title): they stay below it whatever the axes' height
        ax.annotate(text, xy=(xc, 1.0), xycoords=top, xytext=(0, 4 + 14 * row), textcoords="offset points",
                    fontsize=7, ha="center", va="bottom",
                    bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="0.6", lw=0.5))
        rows = max(rows, row + 1)
    return rows


METHOD_TITLES = {"nonlinear": "nonlinear eigenvalue solution", "k": "k-method", "pk": "p-k method"}


def _title(ax, text, result, n_rows=1):
    ax.set_title(f"{text} ({METHOD_TITLES.get(result.method, result.method)})", pad=6 + 14 * n_rows)


def plot_vg(result, ax=None, x="speed", g_required=None):
    """Damping against airspeed (or k, 1/k: module docstring), one labelled line per branch; (fig, ax).

    g = 2 Re s/Im s for the nonlinear and p-k methods; for the k-method the structural damping
    required for neutral stability. ``g_required`` (default ``result.g_required``) is drawn as a
    dashed line.
    """
    _check_axis(x)
    fig, ax = _axes(ax)
    colors = _colors(result)
    ax.axhline(0.0, color="k", lw=0.8, zorder=1)
    for b in result.branches:
        g = b.damping_g
        if not np.any(np.isfinite(g)):
            continue
        ax.plot(_abscissa(b, x), g, _style(result, b), color=colors[b.name], label=_label(result, b), zorder=2)
    g_req = result.g_required if g_required is None else g_required
    if g_req is not None:
        ax.axhline(g_req, color="tab:red", lw=1.0, ls="--", zorder=1.5, label=f"required damping $g$ = {g_req:g}")
    _speed_axis(ax, result, x)
    g_all = np.concatenate([b.damping_g[np.isfinite(b.damping_g)] for b in result.branches] or [np.zeros(1)])
    if g_all.size:
        lo = max(np.percentile(g_all, 2), -2.0)
        hi = min(max(np.percentile(g_all, 98), 0.1, (g_req or 0.0) * 1.5), 2.0)
        ax.set_ylim(lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo))
    rows = _mark_points(ax, result, lambda c: 0.0, x=x)
    if result.method == "k":
        ax.set_ylabel(r"required structural damping $g$ (k-method)")
    else:
        ax.set_ylabel(r"damping $g = 2\,\mathrm{Re}\,s\,/\,\mathrm{Im}\,s$")
    _title(ax, "V-g", result, rows)
    _legend(ax)
    return fig, ax


def plot_vf(result, ax=None, x="speed"):
    """Frequency Im s/2pi against airspeed (or k, 1/k), one labelled line per branch; (fig, ax)."""
    _check_axis(x)
    fig, ax = _axes(ax)
    colors = _colors(result)
    for b in result.branches:
        f = np.where(b.present, b.frequency_hz, np.nan)
        ax.plot(_abscissa(b, x), f, _style(result, b), color=colors[b.name], label=_label(result, b), zorder=2)
    _speed_axis(ax, result, x)
    rows = _mark_points(ax, result, lambda c: c.frequency_hz, x=x)
    ax.set_ylabel(r"frequency $f = \mathrm{Im}\,s / 2\pi$ [Hz]")
    _title(ax, "V-f", result, rows)
    _legend(ax)
    return fig, ax


def plot_locus(result, ax=None, frequency_hz_max=None):
    """Root locus in the s-plane (Re s, Im s) [rad/s], branches labelled, speed increasing along
    the arrows; the search region's boundary when known; (fig, ax)."""
    fig, ax = _axes(ax, figsize=(10.0, 6.5))
    colors = _colors(result)
    for b in result.branches:
        s = b.s[b.present]
        if s.size == 0:
            continue
        ax.plot(s.real, s.imag, _style(result, b), color=colors[b.name], label=_label(result, b), zorder=2)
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
