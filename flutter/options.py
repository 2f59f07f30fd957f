"""Options of the flutter analyses (the ``[flutter]`` table of a case file, docs/flutter.md)."""
from __future__ import annotations

from dataclasses import asdict, dataclass, field

__all__ = ["FlutterOptions"]


@dataclass(frozen=True)
class FlutterOptions:
    """Options of ``flutter.sweep.methods.METHODS`` (all have defaults).

    Attributes
    ----------
    method : str
        A name of ``flutter.sweep.methods.METHODS``: ``"nonlinear"`` (contour + Newton, tracked),
        ``"k"`` (V-g), ``"pk"``, ``"state_space"`` (rational A(p)), or one registered at run time.
    modes : tuple of str or None
        Subset of the structural modes to use; None for all.
    g_min : float
        Most negative damping g = 2 Re s/Im s inside the search region (at the band ends).
    band_low, band_high : float
        The search band of |s| is [band_low * w_min, band_high * w_max], w the nonzero natural
        frequencies of the structure [rad/s].
    stretch : float
        Semi-axis of the zeta-ellipse over the half-span of the band (flutter.sweep.region).
    n_nodes : int
        Trapezoidal nodes of the contour (Beyn and winding count).
    sweep_every : int
        A full Beyn sweep of the region every this many speeds (besides the first speed and
        every speed where the winding count disagrees with the roots tracked).
    tol : float
        Newton residual tolerance (relative residual).
    maxit : int
        Newton iterations per corrector.
    mac_min : float
        Smallest MAC of an accepted assignment between consecutive speeds; below it the
        step is halved, and flagged at the smallest step.
    max_halvings : int
        Halvings of a speed step before an ambiguous step is accepted with a flag.
    hump_g : float
        Damping maxima below zero but above this value are reported as hump modes.
    k_min, k_max : float or None
        Reduced-frequency range k = w L/U of the k-method (None: from the band and the speeds).
    n_k : int
        Reduced frequencies of the k-method grid (log-spaced).
    pk_tol : float
        Convergence of the p-k iteration on k (relative).
    pk_maxit : int
        Iterations of the p-k method per mode and speed.
    given : frozenset of str
        The keys a case file's ``[flutter]`` table gave (not written out): a run warns of those
        its method does not read (``flutter.sweep.methods.unused_options``).
    """

    method: str = "nonlinear"
    modes: tuple | None = None
    g_min: float = -2.0
    band_low: float = 0.2
    band_high: float = 3.0
    stretch: float = 1.5
    n_nodes: int = 128
    sweep_every: int = 20
    tol: float = 1e-12
    maxit: int = 20
    mac_min: float = 0.8
    max_halvings: int = 12
    hump_g: float = -0.05
    k_min: float | None = None
    k_max: float | None = None
    n_k: int = 400
    pk_tol: float = 1e-11
    pk_maxit: int = 60
    given: frozenset = field(default=frozenset(), compare=False, repr=False)

    def to_dict(self) -> dict:
        d = asdict(self)
        d.pop("given")
        d["modes"] = None if self.modes is None else list(self.modes)
        return d
