"""Root loci of several aerodynamic models in one s-plane figure (never calls plt.show())."""
from __future__ import annotations

import numpy as np

from aero.plots import axes

__all__ = ["plot_root_loci", "draws_branch_cut", "DIFFER"]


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

    Without ``ax`` (and with a reference model) the figure shows what the comparison is about, in
    two panels one above the other: (1) each model's relative eigenvalue distance
    |s - s_ref|/|s_ref| from the reference model against speed, per structural branch (log scale:
    at the scale of the whole s-plane the models' structural roots overlap); (2) the s-plane zoomed
    on the region near the negative real axis where they differ (the samples whose distance exceeds
    ``DIFFER`` or whose reference root lies more than 20 deg from the imaginary axis, with the lag roots
    of the rational models), the branch cut of phi and Theodorsen drawn as a thin grey band beneath
    the roots (``draws_branch_cut``). With ``ax``, or without a reference, one s-plane panel.

    In the distance panel each model's lines are narrower than those of the model drawn before it, so
    that models whose distances coincide (fits of the same data) show as nested bands, not one line.
    Structural branches are lines (the reference model thick grey; state-space solutions solid,
    nonlinear-solver ones dashed), a dot at the first speed and an arrow at the last; aerodynamic-lag
    roots small crosses at every speed, drawn above the cut; flutter points circles on the imaginary axis.
    """
    rho = comparison.densities_kg_m3[0] if density_kg_m3 is None else density_kg_m3
    if ax is None and comparison.reference is not None:
        import matplotlib.pyplot as plt

        fig, (a1, a2) = plt.subplots(2, 1, figsize=(10.0, 9.0), height_ratios=(1.0, 1.2))
        _distances(a1, comparison, rho)
        _draw(a2, comparison, rho, lag, legend=True)
        _zoom_where_they_differ(a2, comparison, rho)
        a2.set_title("where the models differ: the s-plane near the negative real axis")
        return fig, (a1, a2)
    fig, ax = axes(ax, (10.0, 6.5))
    _draw(ax, comparison, rho, lag, legend=True)
    return fig, ax


#: Relative eigenvalue distance above which a sample counts as "differing" for the zoomed panel.
DIFFER = 1e-2

_BRANCH_STYLES = ("-", "--", ":", "-.", (0, (6, 1.5, 1, 1.5, 1, 1.5)), (0, (10, 3)), (0, (1, 3)))


def _distances(ax, comparison, rho):
    colors = _model_colors(comparison)
    names = sorted({b.name for m in comparison.models for b in m.structural() if b.density_kg_m3 == rho},
                   key=lambda n: (len(n), n))
    style = {n: _BRANCH_STYLES[i % len(_BRANCH_STYLES)] for i, n in enumerate(names)}
    others = [m for m in comparison.models if m.label != comparison.reference]
    for i, m in enumerate(others):
        width = 1.3 + 1.0 * (len(others) - 1 - i)   # the first drawn widest: models that coincide stay visible
        for name, d in comparison.distances(m.label, rho).items():
            dist = np.where(d["distance"] > 0, d["distance"], np.nan)
            if np.any(np.isfinite(dist)):
                ax.plot(d["speeds"], dist, ls=style[name], color=colors[m.label], lw=width, label=f"{m.label}: {name}")
    ax.axhline(DIFFER, color="0.5", lw=0.8, ls=":", label=f"{DIFFER:g} (zoomed below)")
    ax.set_yscale("log")
    ax.set_xlabel("airspeed U [m/s]")
    ax.set_ylabel(r"$|s - s_\mathrm{ref}| / |s_\mathrm{ref}|$")
    ax.set_title(f"eigenvalue distance from the reference model ({comparison.reference}), rho = {rho:g} kg/m^3")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=9, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, frameon=False)


def _zoom_where_they_differ(ax, comparison, rho):
    """Limits of the s-plane panel: the structural roots of the samples that differ (``plot_root_loci``)
    and the origin, widened towards the negative real axis to hold the lag roots up to 3 times that
    extent (far lag roots, at -beta U/L of the largest pole, would shrink the rest to a line); the
    whole structural locus when nothing differs."""
    pts, lag = [], []
    ref = {b.name: b for b in comparison.model(comparison.reference).structural() if b.density_kg_m3 == rho}
    for m in comparison.models:
        if m.label == comparison.reference:
            continue
        for b in m.structural():
            r = ref.get(b.name)
            if b.density_kg_m3 != rho or r is None:
                continue
            with np.errstate(invalid="ignore", divide="ignore"):
                d = np.abs(b.s - r.s) / np.abs(r.s)
                angle = np.degrees(np.arctan2(-r.s.real, r.s.imag))
            sel = np.isfinite(d) & ((d > DIFFER) | (angle > 20.0))
            pts += [b.s[sel], r.s[sel]]
        if m.rational:
            lag += [b.s[b.present] for b in m.lag() if b.density_kg_m3 == rho]
    s = np.concatenate(pts) if pts else np.zeros(0, complex)
    s = s[np.isfinite(s)]
    if s.size == 0:
        _zoom(ax, comparison, rho)
        return
    lo, hi = min(s.real.min(), 0.0), max(s.real.max(), 0.0)
    top = max(s.imag.max(), 0.0)
    span = max(hi - lo, top, 1e-6)
    x = np.concatenate(lag).real if lag else np.zeros(0)
    x = x[np.isfinite(x) & (x >= lo - 3.0 * span)]
    if x.size:
        lo, hi = min(lo, x.min()), max(hi, x.max())
    span = max(hi - lo, top, 1e-6)
    ax.set_xlim(lo - 0.06 * span, hi + 0.06 * span)
    ax.set_ylim(-0.06 * span, top + 0.08 * span)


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
                ax.plot(pts.real, pts.imag, "x", ms=5, mew=1.0, color=style["color"], zorder=4,
                        label=f"{m.label}: aerodynamic-lag roots")
                lo = min(lo, pts.real.min())
        for c in m.result.flutter:
            if c.density_kg_m3 == rho and c.onset:
                ax.plot([0.0], [c.s.imag], "o", mfc="none", ms=7, color=style["color"])
    span = max(hi - lo, top, 1.0)
    left = lo - 0.05 * span
    if draws_branch_cut(comparison):   # beneath the roots (the lag roots lie on it)
        ax.plot([left, 0.0], [0.0, 0.0], color="0.55", lw=5.0, alpha=0.35, solid_capstyle="butt", zorder=0.5,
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
        ax.legend(fontsize=9, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, frameon=False)
