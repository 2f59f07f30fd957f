"""Figures of a study result: a quantity against one key, a colour map over two, a histogram."""
from __future__ import annotations

import numpy as np

__all__ = ["LABELS", "QUANTILES", "colour_map", "histogram", "line"]

#: Quantiles marked on the histogram of a Monte Carlo study.
QUANTILES = (0.05, 0.5, 0.95)

LABELS = {"flutter_speed_m_s": "flutter speed [m/s]", "flutter_frequency_hz": "flutter frequency [Hz]",
          "flutter_reduced_frequency": "flutter reduced frequency k", "divergence_speed_m_s": "divergence speed [m/s]"}


def _numeric(values):
    """Numbers as floats; anything else (lists, strings) by position, with the values as labels."""
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return np.array(values, float), None
    labels = list(dict.fromkeys(str(v) for v in values))
    return np.array([labels.index(str(v)) for v in values], float), labels


def _densities(result):
    return sorted({r["density_kg_m3"] for r in result.table if r["density_kg_m3"] is not None})


def _axes(ax, n=1):
    import matplotlib.pyplot as plt

    if ax is not None:
        return ax.figure, ax
    fig, axes = plt.subplots(1, n, figsize=(6.4 * min(n, 2), 4.4), squeeze=False, layout="constrained")
    return fig, axes[0, 0] if n == 1 else axes[0]


def line(result, column, ax=None):
    """``column`` against the first varied key (the variant index for a list of cases)."""
    fig, ax = _axes(ax)
    key = result.keys[0] if result.keys else "variant"
    for rho in _densities(result):
        rows = [r for r in result.table if r["density_kg_m3"] == rho]
        x, labels = _numeric([r[key] for r in rows])
        y = np.array([np.nan if r[column] is None else r[column] for r in rows], float)
        order = np.argsort(x, kind="stable")
        ax.plot(x[order], y[order], "o-", label=f"ρ = {rho:g} kg/m³")
        if labels:
            ax.set_xticks(range(len(labels)), labels, rotation=30, ha="right")
    ax.set_xlabel(key)
    ax.set_ylabel(LABELS.get(column, column))
    ax.set_title(f"{result.study.name}: {LABELS.get(column, column)}")
    ax.grid(True, alpha=0.3)
    ax.legend()
    return fig, ax


def colour_map(result, column, ax=None):
    """``column`` over the grid of the two varied keys, one panel per density (blank: none)."""
    dens = _densities(result)
    if ax is None:
        fig, axes = _axes(None, len(dens))
        axes = [axes] if len(dens) == 1 else list(axes)
    else:
        fig, axes = ax.figure, [ax]
    kx, ky = result.keys
    for axis, rho in zip(axes, dens):
        rows = [r for r in result.table if r["density_kg_m3"] == rho]
        xs, xl = _numeric([r[kx] for r in rows])
        ys, yl = _numeric([r[ky] for r in rows])
        ux, uy = np.unique(xs), np.unique(ys)
        z = np.full((uy.size, ux.size), np.nan)
        for x, y, r in zip(xs, ys, rows):
            z[np.searchsorted(uy, y), np.searchsorted(ux, x)] = np.nan if r[column] is None else r[column]
        mesh = axis.pcolormesh(ux, uy, np.ma.masked_invalid(z), shading="nearest", cmap="viridis")
        fig.colorbar(mesh, ax=axis, label=LABELS.get(column, column))
        axis.set_xlabel(kx)
        axis.set_ylabel(ky)
        if xl:
            axis.set_xticks(range(len(xl)), xl)
        if yl:
            axis.set_yticks(range(len(yl)), yl)
        axis.set_title(f"ρ = {rho:g} kg/m³")
    return fig, axes[0] if len(axes) == 1 else axes


def histogram(result, column, ax=None):
    """The distribution of ``column`` over the samples per density, with the ``QUANTILES``."""
    fig, ax = _axes(ax)
    for i, rho in enumerate(_densities(result)):
        values = np.array([r[column] for r in result.table if r["density_kg_m3"] == rho and r[column] is not None],
                          float)
        if not values.size:
            continue
        colour = f"C{i}"
        ax.hist(values, bins=max(5, min(40, values.size // 4)), alpha=0.5, color=colour,
                label=f"ρ = {rho:g} kg/m³ ({values.size} samples)")
        for q, v in zip(QUANTILES, np.quantile(values, QUANTILES)):
            ax.axvline(v, color=colour, ls="--", lw=1)
            ax.annotate(f"{q:.0%}: {v:.4g}", (v, 0.98), xycoords=("data", "axes fraction"), rotation=90,
                        va="top", ha="right", fontsize=8, color=colour)
    ax.set_xlabel(LABELS.get(column, column))
    ax.set_ylabel("variants")
    ax.set_title(f"{result.study.name}: {LABELS.get(column, column)}")
    ax.legend()
    return fig, ax
