"""Root loci of several aerodynamic models in one s-plane figure (never calls plt.show())."""
from __future__ import annotations

import numpy as np

from aero.plots import axes

__all__ = ["plot_root_loci", "draws_branch_cut"]


def draws_branch_cut(comparison) -> bool:
    """The root-locus figure draws the negative real axis as a branch cut when a model of the
    comparison has one (phi, exact Theodorsen: not rational); rational models have poles there."""
    return any(not m.rational for m in comparison.models)

_REF_STYLE = dict(color="k", lw=2.2, ls="-", alpha=0.55)


def _model_colors(comparison):
    import matplotlib.pyplot as plt

    cycle = plt.rcParams["axes.prop_cycle"].by_key().get("color", ["C0"])
    others = [m.label for m in comparison.models if m.label != comparison.reference]
    return {label: cycle[i % len(cycle)] for i, label in enumerate(others)}


def plot_root_loci(comparison, ax=None, density_kg_m3=None, lag=True):
    """Roots against speed of every model of a ``flutter.statespace.comparison.Comparison``; (fig, axes).

    Structural branches are lines (the reference model, exact Theodorsen in 2-D, thick grey;
    state-space solutions solid, nonlinear-solver ones dashed), a dot at the first speed and an
    arrow at the last; aerodynamic-lag roots of the rational models are drawn apart, as small
    crosses at every speed; flutter points are circles on the imaginary axis. The branch cut of
    the phi and Theodorsen models (the negative real axis) is a hatched band, drawn when a model
    has it (``draws_branch_cut``); the rational
    models have their poles there instead. Without ``ax`` the figure has two panels: the whole
    plane with the lag roots, and the structural roots near the imaginary axis (up to 3 times the
    highest flutter frequency).
    """
    rho = comparison.densities_kg_m3[0] if density_kg_m3 is None else density_kg_m3
    if ax is None:
        import matplotlib.pyplot as plt

        fig, (a1, a2) = plt.subplots(1, 2, figsize=(13.0, 6.0))
        _draw(a1, comparison, rho, lag, legend=True)
        _draw(a2, comparison, rho, lag=False, legend=False)
        _zoom(a2, comparison, rho)
        a2.set_title("structural roots near the imaginary axis")
        fig.tight_layout()
        return fig, (a1, a2)
    fig, ax = axes(ax, (7.5, 6.5))
    _draw(ax, comparison, rho, lag, legend=True)
    return fig, ax


def _zoom(ax, comparison, rho):
    s_all, f_max = [], 0.0
    for m in comparison.models:
        f_max = max([f_max] + [c.s.imag for c in m.result.flutter if c.density_kg_m3 == rho])
        for b in m.structural():
            if b.density_kg_m3 == rho:
                s_all.append(b.s[b.present])
    s = np.concatenate(s_all) if s_all else np.zeros(0, complex)
    if s.size == 0:
        return
    cap = 3.0 * f_max if f_max > 0 else np.max(s.imag)
    s = s[s.imag <= 1.02 * cap] if np.any(s.imag <= 1.02 * cap) else s
    lo, hi, top = min(s.real.min(), 0.0), max(s.real.max(), 0.0), max(s.imag.max(), 1.0)
    pad = 0.08 * max(hi - lo, 1e-3 * top)
    ax.set_xlim(lo - pad, hi + pad)
    ax.set_ylim(max(0.0, s.imag.min() - 0.1 * top) if np.all(s.imag > 0) else -0.05 * top, 1.08 * top)


def _draw(ax, comparison, rho, lag, legend):
    colors = _model_colors(comparison)
    lo, hi = 0.0, 0.0
    top = 0.0
    for m in comparison.models:
        is_ref = m.label == comparison.reference
        style = _REF_STYLE if is_ref else dict(color=colors[m.label], lw=1.2,
                                                ls="-" if m.solver == "state_space" else "--")
        first = True
        for b in m.structural():
            if b.density_kg_m3 != rho:
                continue
            s = b.s[b.present]
            if s.size == 0:
                continue
            ax.plot(s.real, s.imag, label=f"{m.label} ({m.solver.replace('_', ' ')})" if first else None, **style)
            ax.plot(s.real[:1], s.imag[:1], "o", ms=3, color=style["color"])
            if s.size > 1:
                ax.annotate("", xy=(s.real[-1], s.imag[-1]), xytext=(s.real[-2], s.imag[-2]),
                            arrowprops=dict(arrowstyle="->", color=style["color"]))
            first = False
            lo, hi, top = min(lo, s.real.min()), max(hi, s.real.max()), max(top, s.imag.max())
        if lag and m.rational:
            pts = np.concatenate([b.s[b.present] for b in m.lag() if b.density_kg_m3 == rho] or [np.zeros(0)])
            if pts.size:
                ax.plot(pts.real, pts.imag, "x", ms=3, mew=0.8, color=style["color"],
                        label=f"{m.label}: aerodynamic-lag roots")
                lo = min(lo, pts.real.min())
        for c in m.result.flutter:
            if c.density_kg_m3 == rho and c.onset:
                ax.plot([0.0], [c.s.imag], "o", mfc="none", ms=7, color=style["color"])
    span = max(hi - lo, top, 1.0)
    left = lo - 0.05 * span
    if draws_branch_cut(comparison):
        ax.fill_between([left, 0.0], -0.012 * span, 0.012 * span, color="0.6", alpha=0.35, hatch="////", lw=0,
                        label="branch cut of phi and Theodorsen (s < 0 real)")
    ax.axvline(0.0, color="k", lw=0.8)
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlim(left, max(hi, 0.0) + 0.05 * span)
    ax.set_ylim(-0.05 * span, 1.08 * max(top, 1.0))
    ax.set_xlabel("Re s [rad/s]")
    ax.set_ylabel("Im s [rad/s]")
    U = comparison.speeds_m_s
    ax.set_title(f"root loci, U = {U[0]:.4g} ... {U[-1]:.4g} m/s, rho = {rho:g} kg/m^3")
    ax.grid(True, alpha=0.3)
    if legend:
        ax.legend(fontsize=9, loc="upper left")
