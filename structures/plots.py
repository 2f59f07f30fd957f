"""Figures of structural models (matplotlib is imported lazily).

Every function takes an optional ``ax`` and returns ``(fig, ax)``; none calls ``plt.show()``.
"""
from __future__ import annotations

import numpy as np


def _axes(ax=None):
    """Return ``(fig, ax)``, creating a new figure when ``ax`` is None."""
    if ax is None:
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6.4, 4.4))
        return fig, ax
    return ax.figure, ax


def plot_mode_shapes(model, ax=None, x=(0.0, 2.0), control_surfaces=()):
    """Mode shapes of a ModalModel.

    For a two-dimensional model (typical section) h_n(x) along the chord x [semichords];
    otherwise h_n(x, eta) along the span at the chordwise stations ``x`` [L] (solid at the
    first, dashed at the others), zero off each mode's region when ``control_surfaces`` are
    given. Legends carry the natural-coordinate names and the frequencies are in the title.
    """
    fig, ax = _axes(ax)
    if model.shapes is None:
        ax.text(0.5, 0.5, "no mode shapes", ha="center", va="center", transform=ax.transAxes)
        return fig, ax
    if model.two_dimensional:
        xs = np.linspace(0.0, 2.0, 201)
        for mode in model.shapes:
            mask = _mask(mode, xs, np.full_like(xs, 0.5), control_surfaces)
            ax.plot(xs, np.where(mask, mode.value(xs, np.zeros_like(xs)), np.nan), label=mode.name)
        ax.set_xlabel("x [semichords from the leading edge]")
    else:
        eta = np.linspace(0.0, 1.0, 201)
        for mode in model.shapes:
            line = None
            for k, xk in enumerate(x):
                xx = np.full_like(eta, xk)
                mask = _mask(mode, xx, eta, control_surfaces)
                h = np.where(mask, mode.value(xx, eta), np.nan)
                kw = {"color": line.get_color()} if line is not None else {}
                (ln,) = ax.plot(eta, h, "-" if k == 0 else "--", label=mode.name if k == 0 else None, **kw)
                line = line or ln
        ax.set_xlabel("eta = y / b" + "   (" + ", ".join(f"x = {v:g}" for v in x) + ": solid, dashed)")
    ax.set_ylabel("h [L]")
    f = ", ".join(f"{v:.3g}" for v in model.natural_frequencies_hz)
    ax.set_title(f"mode shapes; natural frequencies [Hz]: {f}", fontsize=9)
    ax.axhline(0.0, color="0.7", lw=0.6)
    ax.legend(fontsize=8)
    return fig, ax


def _mask(mode, x, eta, control_surfaces):
    """Region mask where the region is known (a given control surface), else all True."""
    for cs in control_surfaces:
        if cs.name == mode.region:
            return cs.contains(x, eta)
    return np.ones(np.shape(x), dtype=bool)


def plot_beam_modes(modes, ax=None):
    """Beam modes: w(y) (solid) and theta(y) (dashed), each scaled by the mode's largest |w|, |theta|."""
    fig, ax = _axes(ax)
    y = np.linspace(0.0, modes.beam.length_m, 201)
    w, theta = modes.deflection(y)
    for n, name in enumerate(modes.names):
        ww = w[:, n] / max(np.max(np.abs(w[:, n])), 1e-300)
        tt = theta[:, n] / max(np.max(np.abs(theta[:, n])), 1e-300)
        (ln,) = ax.plot(y, ww, label=f"{name} ({modes.frequencies_hz[n]:.3g} Hz)")
        ax.plot(y, tt, "--", color=ln.get_color())
    ax.set_xlabel("y [m]")
    ax.set_ylabel("w / max|w| (solid), theta / max|theta| (dashed)")
    ax.axhline(0.0, color="0.7", lw=0.6)
    ax.legend(fontsize=8)
    return fig, ax
