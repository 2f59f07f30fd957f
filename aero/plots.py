"""Figures of the aerodynamic results (matplotlib is imported lazily).

Every function takes an optional ``ax`` and returns ``(fig, ax)``; none calls ``plt.show()``.
"""
from __future__ import annotations


def _tex(name: str) -> str:
    """A mode name inside mathtext (underscores escaped)."""
    return name.replace("_", r"\_")


def axes(ax=None, figsize=(6.4, 4.4)):
    """Return ``(fig, ax)``: the given axes and its figure, or a new figure of ``figsize``."""
    if ax is None:
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=figsize)
        return fig, ax
    return ax.figure, ax


_axes = axes


def plot_deficiency(result, ax=None, r: int = 2, weighting=None):
    """Normalized deficiency functions C^r_mn(t)/C^r_mn(0) against phi (Stark Fig. 2).

    Without ``ax``: one panel per motion mode n, as in the paper, each with the computed values
    for every weighting mode m (markers) and phi(t) = 1/(1 + t/T_mean)^k (line). With ``ax``: all
    pairs on that one axes. Time is that of the fit (``result.fit_time`` [L/U]): t - t_1 for Stark's
    pressure scheme, t for the "continuous" scheme.

    Parameters
    ----------
    result : aero.indicial.IndicialResult
    ax : matplotlib Axes, optional
    r : {1, 2}
        Indicial motion (Eq. 5).
    weighting : str, optional
        Show only this weighting mode.

    Returns
    -------
    (fig, axes)
    """
    import numpy as np

    t = result.fit_time
    norm = result.normalized_deficiency[r - 1]
    rows = list(range(len(result.modes))) if weighting is None else [result.index(weighting)]
    cols = [n for n in range(len(result.modes)) if not np.all(np.isnan(norm[rows, n]))]
    if ax is None:
        import matplotlib.pyplot as plt

        ncol = min(3, max(1, len(cols)))
        nrow = -(-len(cols) // ncol)
        fig, axes = plt.subplots(nrow, ncol, figsize=(4.0 * ncol, 3.2 * nrow), squeeze=False,
                                 sharex=True, sharey=True)
        panels = list(axes.ravel())
        for extra in panels[len(cols):]:
            extra.set_visible(False)
    else:
        fig, ax = _axes(ax)
        panels, axes = [ax] * len(cols), ax
    tt = np.linspace(0, t[-1], 300)
    phi = (1 + tt / result.T_mean) ** -result.exponent
    markers = "osD^v<>p*h"
    for panel, n in zip(panels, cols):
        for m in rows:
            panel.plot(t[::3], norm[m, n, ::3], linestyle="none", marker=markers[m % len(markers)],
                       markersize=3, alpha=0.7, label=f"m = {result.modes[m]}" if panel is panels[0] else None)
        panel.plot(tt, phi, "k-", lw=1.2, label=(f"phi, T = {result.T_mean:.3f}" if panel is panels[0] else None))
        panel.set_title(f"n = {result.modes[n]}" if ax is None else "", fontsize=9)
        panel.set_ylim(0, 1.05)
        panel.grid(True, alpha=0.3)
    panels[0].legend(fontsize=8.5)
    for panel in panels:
        panel.set_xlabel((r"$t - t_1$" if result.pressure == "stark" else r"$t$") + "  [L/U]", fontsize=8)
    panels[0].set_ylabel(rf"$C^{r}_{{mn}}(t)\,/\,C^{r}_{{mn}}(0)$  [–]", fontsize=8)
    fig.suptitle(f"Normalized deficiency functions and phi = 1/(1 + t/T)^{result.exponent} (Stark Fig. 2)",
                 fontsize=10)
    return fig, axes


# ------------------------------------------------------------------------------------------
# Generalized Theodorsen function (Stark 1984, Fig. 3) and Wagner's function
# ------------------------------------------------------------------------------------------
def plot_generalized_theodorsen(T=2.55, k=3, ax=None, omega=None):
    """Stark's Fig. 3: ``1 - ½ pT F_k(pT)`` on the imaginary axis ``p = iω``.

    Real and imaginary parts versus ω [U/L] (p = iω, i.e. ω is the reduced frequency for
    L = semichord), together with the exact Theodorsen function C(ω) and Garrick's
    approximation ``1 - 2p F_1(4p)`` for comparison.  Solid: generalized function (k, T);
    dashed: exact C; dotted: Garrick.  Blue-ish: real part, red-ish: imaginary part.

    Parameters
    ----------
    T : float
        Characteristic time [L/U] (Stark: 2.55 for the cropped delta wing, k = 3).
    k : int
        Exponent of φ(t) = (1 + t/T)^-k.
    ax : matplotlib Axes, optional
        Axes to draw on; a new figure when None.
    omega : array_like, optional
        Frequencies ω >= 0 [U/L]; default 401 points on [0, 2].

    Returns
    -------
    (fig, ax)
    """
    import numpy as np

    from aero.theodorsen import garrick_theodorsen, generalized_theodorsen, theodorsen

    fig, ax = _axes(ax)
    w = np.linspace(0.0, 2.0, 401) if omega is None else np.asarray(omega, dtype=float)
    curves = [
        (generalized_theodorsen(1j * w, T, k), "-", f"1 - ½pTF$_{k}$(pT), T = {T:g}"),
        (theodorsen(w), "--", "exact C(k)"),
        (garrick_theodorsen(1j * w), ":", "Garrick, T = 4, k = 1"),
    ]
    for values, style, label in curves:
        ax.plot(w, values.real, style, color="tab:blue", label=f"Re {label}")
        ax.plot(w, values.imag, style, color="tab:red", label=f"Im {label}")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel("ω  (p = iω)  [U/L]")
    ax.set_ylabel("real and imaginary parts  [-]")
    ax.set_title("Generalized Theodorsen function (Stark Fig. 3)")
    ax.legend(fontsize="small", ncol=2)
    return fig, ax


def plot_generalized_theodorsen_cut(T=2.55, k=3, ax=None, x=None):
    """``1 - ½ pT F_k(pT)`` along the real p axis, both limits on the cut ``p < 0``.

    Shows the discontinuity of Stark's generalized function (and of C(-ip)) across the
    negative real axis: real part (continuous) and imaginary part from above (``p + i0``)
    and below (``p - i0``); the jump is ``-iπ (xT)^k e^{-xT}/(k-1)!`` at ``p = -x``.

    Parameters
    ----------
    T : float
        Characteristic time [L/U].
    k : int
        Exponent of φ.
    ax : matplotlib Axes, optional
        Axes to draw on; a new figure when None.
    x : array_like, optional
        Real values of p [U/L]; default 401 points on [-2, 2].

    Returns
    -------
    (fig, ax)
    """
    import numpy as np

    from aero.theodorsen import generalized_theodorsen

    fig, ax = _axes(ax)
    p = np.linspace(-2.0, 2.0, 401) if x is None else np.asarray(x, dtype=float)
    above = generalized_theodorsen(p, T, k, side="above")
    below = generalized_theodorsen(p, T, k, side="below")
    ax.plot(p, above.real, "-", color="tab:blue", label="Re")
    ax.plot(p, above.imag, "-", color="tab:red", label="Im, p + i0")
    ax.plot(p, below.imag, "--", color="tab:red", label="Im, p - i0")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel("p (real)  [U/L]")
    ax.set_ylabel(f"1 - ½pTF$_{k}$(pT), T = {T:g}  [-]")
    ax.set_title("Generalized Theodorsen function on the real axis")
    ax.legend(fontsize="small")
    return fig, ax


def plot_wagner(ax=None, t=None):
    """Wagner's function Φ(t) with Garrick's and R. T. Jones's approximations.

    Parameters
    ----------
    ax : matplotlib Axes, optional
        Axes to draw on; a new figure when None.
    t : array_like, optional
        Times in semichords travelled; default 401 points on [0, 40].

    Returns
    -------
    (fig, ax)
    """
    import numpy as np

    from aero.theodorsen import garrick_wagner, jones_wagner, wagner

    fig, ax = _axes(ax)
    t = np.linspace(0.0, 40.0, 401) if t is None else np.asarray(t, dtype=float)
    ax.plot(t, wagner(t), "-", color="k", label="exact Φ(t)")
    ax.plot(t, garrick_wagner(t), "--", color="tab:blue", label="Garrick 1 - ½/(1 + t/4)")
    ax.plot(t, jones_wagner(t), ":", color="tab:red", label="R. T. Jones 1938")
    ax.set_xlabel("t  [semichords travelled]")
    ax.set_ylabel("Φ(t)  [-]")
    ax.set_title("Wagner's function")
    ax.legend(fontsize="small")
    return fig, ax


def plot_oscillating(result, ax=None, m=0, n=0):
    """Re and Im of A_mn(i omega) against omega for an oscillating-surface result (Stark Fig. 4).

    Only the values at imaginary p = i omega are shown, in increasing omega.

    Parameters
    ----------
    result : aero.oscillating.OscillatingResult
    ax : matplotlib Axes, optional
    m, n : int or str
        Weighting mode (row) and motion mode (column), by index or name; e.g. m = "plunge",
        n = "flap_rotation" is the lift due to flap rotation of Fig. 4.

    Returns
    -------
    (fig, ax)

    Raises
    ------
    ValueError
        If the result holds no imaginary p or a mode is unknown.
    """
    import numpy as np

    mi, ni = result.index(m), result.index(n)
    on_axis = result.p.real == 0
    if not np.any(on_axis):
        raise ValueError("the result holds no imaginary p = i omega to plot against omega")
    omega = result.p.imag[on_axis]
    order = np.argsort(omega)
    a = result.A[on_axis, mi, ni][order]
    fig, ax = _axes(ax)
    ax.plot(omega[order], a.real, "-o", markersize=3, color="tab:blue", label="Re A")
    ax.plot(omega[order], a.imag, "--s", markersize=3, color="tab:red", label="Im A")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel(r"$\omega$  [U/L]  ($p = i\omega$)")
    ax.set_ylabel(rf"$A_{{\mathrm{{{_tex(result.modes[mi])}}},\,\mathrm{{{_tex(result.modes[ni])}}}}}(i\omega)$  [–]")
    ax.set_title(f"Doublet-element transfer function: weighting {result.modes[mi]}, "
                 f"motion {result.modes[ni]}", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return fig, ax


def plot_transfer_comparison(omega, A_model, A_ref, m, n, labels=("phi model", "oscillating solver"), ax=None,
                             extra=()):
    """Re and Im of one transfer function A_mn(i omega) from two sources (Stark Fig. 4).

    Fig. 4 of the paper is m = plunge (lift), n = flap_rotation: the phi model of Eq. 34 against an
    oscillating-surface program for omega in [0, 2].

    Parameters
    ----------
    omega : array_like, shape (n_w,)
        Reduced frequencies [U/L] (p = i omega).
    A_model, A_ref : array_like, shape (n_w, nm, nm), complex
        A(i omega) of the model (drawn as lines) and of the reference (markers).
    m, n : int
        Weighting mode (row) and motion mode (column).
    labels : (str, str)
        Legend names of the model and of the reference.
    ax : matplotlib Axes, optional
    extra : sequence of (str, array_like of shape (n_w, nm, nm))
        Further models, drawn as dashed lines with their legend names.

    Returns
    -------
    (fig, ax)
    """
    import numpy as np

    omega = np.asarray(omega, dtype=float)
    a_mod = np.asarray(A_model)[:, m, n]
    a_ref = np.asarray(A_ref)[:, m, n]
    if a_mod.shape != omega.shape or a_ref.shape != omega.shape:
        raise ValueError(f"`A_model` and `A_ref` must hold one matrix per omega ({omega.size}), "
                         f"got {np.shape(A_model)} and {np.shape(A_ref)}")
    others = [(label, np.asarray(A)[:, m, n]) for label, A in extra]
    if any(a.shape != omega.shape for _, a in others):
        raise ValueError(f"every model in `extra` must hold one matrix per omega ({omega.size})")
    order = np.argsort(omega)
    w = omega[order]
    fig, ax = _axes(ax)
    ax.plot(w, a_mod[order].real, "-", color="tab:blue", label=f"Re, {labels[0]}")
    ax.plot(w, a_mod[order].imag, "-", color="tab:red", label=f"Im, {labels[0]}")
    for (label, a), style in zip(others, ("--", ":", "-.") * len(others)):
        ax.plot(w, a[order].real, style, color="tab:cyan", label=f"Re, {label}")
        ax.plot(w, a[order].imag, style, color="tab:orange", label=f"Im, {label}")
    ax.plot(w, a_ref[order].real, "o", markersize=4, mfc="none", color="tab:blue", label=f"Re, {labels[1]}")
    ax.plot(w, a_ref[order].imag, "s", markersize=4, mfc="none", color="tab:red", label=f"Im, {labels[1]}")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel(r"$\omega$  [U/L]  ($p = i\omega$)")
    ax.set_ylabel(rf"$A_{{{m + 1},{n + 1}}}(i\omega)$  [–]")
    ax.set_title("Transfer function, model against reference (Stark Fig. 4)", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return fig, ax


def plot_t_correlation(correlation, samples=(), held_out=(), ax=None):
    """T/b against A per taper ratio: the samples (markers), the correlation (lines) and held-out
    planforms (stars); beside it the relative residual T_corr/T - 1 of the samples against A.

    Parameters
    ----------
    correlation : aero.correlation.Correlation
    samples : sequence of aero.correlation.PlanformT
        The training set (one pressure scheme).
    held_out : sequence of (label, A, tau, T [L/U])
        Planforms left out of the fit.
    ax : pair of matplotlib Axes, optional

    Returns
    -------
    (fig, (ax_T, ax_residual))
    """
    import numpy as np

    if ax is None:
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(1, 2, figsize=(10.0, 4.2))
    ax_T, ax_r = ax
    fig = ax_T.figure
    from matplotlib import cm

    (a0, a1), (t0, t1) = correlation.aspect_ratio_range, correlation.taper_range
    A = np.geomspace(a0, a1, 120)
    tapers = sorted({s.taper for s in samples}) or list(np.linspace(t0, t1, 6))
    shown = tapers if len(tapers) <= 6 else [tapers[i] for i in np.linspace(0, len(tapers) - 1, 6).round().astype(int)]
    colour = cm.viridis
    for tau in shown:
        c = colour((tau - t0) / max(t1 - t0, 1e-12))
        b = A * (1 + tau) / 2
        ax_T.plot(A, correlation.T(A, np.full_like(A, tau)) / b, color=c, lw=1.2, label=f"tau = {tau:.2g}")
        pts = [s for s in samples if abs(s.taper - tau) < 1e-12]
        ax_T.plot([s.aspect_ratio for s in pts], [s.T_semispan for s in pts], "o", ms=3, color=c)
    for k, (label, a, tau, T) in enumerate(held_out):
        ax_T.plot([a], [T / (a * (1 + tau) / 2)], "*", ms=11, mec="k", mfc="none")
        ax_T.annotate(label, (a, T / (a * (1 + tau) / 2)), textcoords="offset points",
                      xytext=(8, 6) if k % 2 else (-8, -12), ha="left" if k % 2 else "right", fontsize=8)
    ticks = [v for v in (1, 1.5, 2, 3, 4, 6, 8, 12, 16) if a0 <= v <= a1]
    for axis in (ax_T, ax_r):
        axis.set_xscale("log")
        axis.set_xticks(ticks, [f"{v:g}" for v in ticks])
        axis.minorticks_off()
    ax_T.set_xlabel("aspect ratio A")
    ax_T.set_ylabel("T / b  [semispans]")
    ax_T.set_title(f"T(A, tau), pressure {correlation.pressure!r}: {correlation.target}, "
                   f"{len(correlation.terms)} terms", fontsize=9)
    ax_T.legend(fontsize=7)
    if samples:
        a = np.array([s.aspect_ratio for s in samples])
        tau = np.array([s.taper for s in samples])
        rel = correlation.T(a, tau) / np.array([s.T for s in samples]) - 1.0
        sc = ax_r.scatter(a, 100 * rel, c=tau, cmap=colour, vmin=t0, vmax=t1, s=10)
        fig.colorbar(sc, ax=ax_r, label="taper ratio tau")
    for label, a_h, tau_h, T in held_out:
        ax_r.plot([a_h], [100 * (correlation.T(a_h, tau_h) / T - 1)], "*", ms=11, mec="k", mfc="none")
    ax_r.axhline(0.0, color="0.5", lw=0.8)
    ax_r.set_xlabel("aspect ratio A")
    ax_r.set_ylabel("T_corr / T - 1  [%]")
    ax_r.set_title(f"residual: RMS {100 * correlation.residual.get('rms_rel', np.nan):.2f} %, "
                   f"max {100 * correlation.residual.get('max_rel', np.nan):.2f} %", fontsize=9)
    return fig, (ax_T, ax_r)
