"""Figure of a nonlinear-eigenvalue result (matplotlib imported lazily; never shows)."""
from __future__ import annotations

import numpy as np

def _axes(ax=None, figsize=(5.6, 5.0)):
    """``(fig, ax)``: the given axes and its figure, or a new figure (Agg unless a backend is set)."""
    if ax is not None:
        return ax.figure, ax
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt.subplots(figsize=figsize)

def plot_nep_result(result, ax=None):
    """Eigenvalues (converged: dots, unconverged: crosses) and the contour; returns (fig, ax)."""
    fig, ax = _axes(ax)
    if result.contour is not None:
        z = result.contour.point(np.linspace(0.0, 2.0 * np.pi, 401))
        ax.plot(z.real, z.imag, "k-", lw=0.8, label="contour")
    lam, conv = result.eigenvalues, result.converged
    ax.plot(lam[conv].real, lam[conv].imag, "o", label="converged")
    if np.any(~conv):
        ax.plot(lam[~conv].real, lam[~conv].imag, "x", label="not converged")
    ax.set_xlabel("Re s")
    ax.set_ylabel("Im s")
    ax.set_title(f"{result.method}: {result.n_inside} found, count {result.count}")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best")
    return fig, ax
