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


def natural_mode_shapes(model, x, eta, grid=None):
    """Shapes of the natural modes h_r = sum_n Phi_nr h_n at points (x [L], eta), each scaled to
    max |h_r| = 1 with its largest entry positive; x, eta (N,) -> (N, n). With ``grid`` the
    values are those on its element centres, zero off each coordinate's region (a flap)."""
    if grid is not None:
        from aero.modes import evaluate

        H = np.stack([evaluate(mode, grid) for mode in model.shapes], axis=1)
    else:
        H = np.stack([mode.value(x, eta) for mode in model.shapes], axis=1)
    H = H @ model.natural_modes
    scale = H[np.argmax(np.abs(H), axis=0), np.arange(H.shape[1])]
    return H / np.where(scale != 0, scale, 1.0)


def plot_natural_modes(model, grid=None, fig=None):
    """The structure's natural modes: for a 3-D wing one planform view per mode (the deflection
    h_r on the element centres of ``grid``, span across, chord down, flow from the top), for a
    2-D section h_r(x) along the chord. Titles carry the mode number and frequency [Hz];
    returns (fig, axes)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    n = model.n_modes
    f = model.natural_frequencies_hz
    if model.two_dimensional or grid is None:
        fig, ax = plt.subplots(figsize=(7.0, 4.0)) if fig is None else (fig, fig.add_subplot())
        xs = np.linspace(0.0, 2.0, 201)
        H = natural_mode_shapes(model, xs, np.full_like(xs, 0.5))
        for r in range(n):
            ax.plot(xs, H[:, r], label=f"natural mode {r + 1} ({f[r]:.3g} Hz)")
        ax.axhline(0.0, color="0.7", lw=0.6, zorder=0)
        ax.set_xlabel(r"chordwise position $x$ [semichords from the leading edge]")
        ax.set_ylabel(r"deflection $h_r / \max|h_r|$")
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0))
        ax.set_title("natural modes of the structure (in vacuo)")
        return fig, np.array([ax])
    b = grid.planform.semispan
    fig, axes = _planform_panels(grid, n, fig)
    H = natural_mode_shapes(model, grid.X, grid.Y / b, grid)
    L = model.reference_length_m
    for r, ax in enumerate(axes.flat):
        if r >= n:
            ax.set_visible(False)
            continue
        art = ax.tripcolor(grid.Y * L, grid.X * L, H[:, r], shading="gouraud", cmap="RdBu_r", vmin=-1, vmax=1)
        ax.set_aspect("equal")
        ax.invert_yaxis()
        ax.set_title(f"natural mode {r + 1}: {f[r]:.3g} Hz", fontsize=9)
        ax.set_xlabel(r"span $y$ [m]", fontsize=8)
        ax.set_ylabel(r"chord $x$ [m]", fontsize=8)
        ax.tick_params(labelsize=7)
    fig.colorbar(art, ax=axes.ravel().tolist(), shrink=0.8, label=r"deflection $h_r / \max|h_r|$")
    fig.suptitle("natural modes of the structure (in vacuo), seen from above, flow from the top", fontsize=10)
    return fig, axes


def plot_fe_modes(fe, model, grid, fig=None):
    """Each FE mode splined onto the aerodynamic grid beside the FE nodes: one planform view per
    mode (h_n on the element centres, span across, chord down, flow from the top) with the nodes
    as markers coloured by their own h_n = z_n / (L s_n) on the same scale, so a node whose colour
    differs from the surface under it shows where the spline departs from the FE model.

    Parameters
    ----------
    fe : structures.fe_modes.FEStructure
    model : ModalModel
        ``fe.modal_model()`` (its shapes are the splined modes, in the file's order).
    grid : aero.grid.Grid
    """
    import matplotlib

    matplotlib.use("Agg", force=False)

    from aero.modes import evaluate

    n = len(model.shapes)
    L = model.reference_length_m
    xn, yn, hn = fe.node_shapes()
    fig, axes = _planform_panels(grid, n, fig)
    f = fe.modal.frequencies_hz
    for r, ax in enumerate(axes.flat):
        if r >= n:
            ax.set_visible(False)
            continue
        h = evaluate(model.shapes[r], grid)
        art = ax.tripcolor(grid.Y * L, grid.X * L, h, shading="gouraud", cmap="RdBu_r", vmin=-1, vmax=1)
        ax.scatter(yn, xn, c=hn[:, r], cmap="RdBu_r", vmin=-1, vmax=1, s=14, edgecolors="k", linewidths=0.4)
        ax.set_aspect("equal")
        ax.invert_yaxis()
        ax.set_title(f"{model.names[r]}: {f[r]:.3g} Hz", fontsize=9)
        ax.set_xlabel(r"span $y$ [m]", fontsize=8)
        ax.set_ylabel(r"chord $x$ [m]", fontsize=8)
        ax.tick_params(labelsize=7)
    fig.colorbar(art, ax=axes.ravel().tolist(), shrink=0.8, label=r"$h_n = z_n / (L s_n)$")
    fig.suptitle(f"FE modes splined onto the grid (surface) and at the {xn.size} FE nodes (markers), "
                 f"seen from above", fontsize=10)
    return fig, axes


def _planform_panels(grid, n: int, fig=None):
    """(figure, axes array) with one panel per mode on the planform: two columns of wide panels for
    a slender wing (semispan over twice the chord extent), else three of squarer ones."""
    import matplotlib.pyplot as plt

    slender = grid.planform.semispan > 2.0 * float(np.ptp(grid.X))
    cols = min(n, 2 if slender else 3)
    rows = -(-n // cols)
    height = (1.6 if slender else 3.0) * rows + 0.6
    if fig is None:
        fig = plt.figure(figsize=(4.2 * cols if slender else 3.6 * cols, height), layout="constrained")
    return fig, fig.subplots(rows, cols, squeeze=False)
