"""Figures of a ResponseResult: time histories and the s-plane of the inversion (never shows)."""
from __future__ import annotations

import numpy as np

from aero.plots import axes

__all__ = ["plot_response", "plot_splane", "plot_overlay", "draws_branch_cut"]


def draws_branch_cut(result) -> bool:
    """The s-plane figure draws the negative real axis as a branch cut when the result's
    aerodynamic model has one (``ResponseResult.branch_cut``: not rational), whatever its poles."""
    return bool(result.branch_cut)


def plot_response(result, ax=None, coordinates=None):
    """q(t) of the unknowns (or the named ``coordinates``); returns (fig, ax)."""
    fig, ax = axes(ax, (7.0, 4.2))
    names = result.names if coordinates is None else tuple(coordinates)
    for nm in names:
        ax.plot(result.times, result.coordinate(nm), label=nm)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("q [-] (rotations in rad)")
    ax.set_title(f"{result.excitation.kind} response, {result.method}, U = {result.speed_m_s:g} m/s")
    ax.legend(loc="best")
    return fig, ax


def plot_overlay(results, coordinate, ax=None, labels=None):
    """One coordinate of several responses (e.g. phi, exact, each rational fit); (fig, ax)."""
    fig, ax = axes(ax, (7.0, 4.2))
    for i, r in enumerate(results):
        lab = labels[i] if labels is not None else f"{r.model} ({r.method})"
        ax.plot(r.times, r.coordinate(coordinate), lw=1.2, ls=("-", "--", ":", "-.")[i % 4], label=lab)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(f"{coordinate} [-]")
    ax.legend(loc="best")
    return fig, ax


def plot_splane(result, ax=None, others=()):
    """The s-plane: contour(s) or Bromwich line, enclosed roots, other roots, lag poles, the cut.

    ``others``: further results (e.g. rational fits) whose lag poles are drawn too."""
    fig, ax = axes(ax, (6.4, 5.4))
    lag = [(result.model, result.lag_poles)] + [(r.model, r.lag_poles) for r in others if r.lag_poles.size]
    extent = max([1.0, *np.abs(result.all_roots), *(abs(z) for _m, zs in lag for z in zs)]) * 1.6
    if draws_branch_cut(result):
        ax.plot([-extent, 0.0], [0.0, 0.0], color="0.3", lw=3, alpha=0.5, label="branch cut")
    for k, c in enumerate(result.contours):
        z = c.curve(4000)
        off = " (off scale)" if np.min(np.abs(z)) > extent else ""
        ax.plot(z.real, z.imag, lw=0.9, color=f"C{k % 10}",
                label=f"{getattr(c, 'shape', 'bromwich')} t in [{c.t_window[0]:.3g}, {c.t_window[1]:.3g}] s{off}"
                if hasattr(c, "t_window") else f"Re s = {c.c:.3g}")
    used = result.roots
    other = np.array([z for z in result.all_roots if not np.any(np.isclose(z, used))])
    if used.size:
        ax.plot(used.real, used.imag, "o", color="k", label="roots (residues summed)")
    if other.size:
        ax.plot(other.real, other.imag, "o", mfc="none", color="k", label="other roots")
    for k, (model, zs) in enumerate(lag):
        if len(zs):
            ax.plot(np.real(zs), np.imag(zs) + 0.02 * extent * k, "x", color=f"C{(3 + k) % 10}",
                    label=f"{model} lag poles" + (" (offset up)" if k else ""))
    ax.set_xlim(-extent, 0.5 * extent)
    ax.set_ylim(-extent, extent)
    ax.set_xlabel("Re s [rad/s]")
    ax.set_ylabel("Im s [rad/s]")
    ax.set_title(f"{result.method}: inversion path and roots")
    ax.legend(loc="center left", bbox_to_anchor=(1.02, 0.5), fontsize=9)
    return fig, ax
