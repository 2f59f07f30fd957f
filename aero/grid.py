"""Planforms with an unswept trailing edge, control surfaces, and Stark's element grid.

All lengths are dimensionless, referred to the root semichord L (Stark 1984, Nomenclature):
the root chord runs from the leading edge x = 0 to the trailing edge x = 2, the half wing
covers 0 <= y <= b, and the leading edge is straight from (0, 0) to the tip.

The element grid follows Stark's Eqs. 12-13 and the three placement rules of the paper
(docs/methods.md §2):

* the trailing-edge grid line lies ``dx/2`` downstream of the trailing edge ``x = 2``;
* the tip grid line lies ``dy/2`` inboard of the tip ``y = b``;
* the centre of the upstream edge of each strip's leading-edge element lies ``dx/2``
  downstream of the leading edge at the strip centre.

With ``dy = b / (2 j_s + 1/2)`` and the root strip holding ``i_s`` elements, the last two
rules fix ``dx = (2 - x_le(Y_1)) / (2 i_s)``. For an unswept leading edge this is
``dx = 1/i_s`` and ``x_i = (2i - 3/2) dx``; for the paper's cropped delta it gives
``dx = 0.0408126`` against the paper's ``2/49 = 0.0408163`` (the paper rounds the root strip's
leading-edge offset ``dy tan(Lambda) = 0.04099`` to ``dx``), a difference of 1e-4 relative.
Each further strip starts at the column whose upstream edge is nearest to
``x_le(Y_j) + dx/2``, which gives Stark's staircase (strip j holds columns j ... i_s for the
cropped delta).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

PLANFORM_KINDS = ("rectangular", "tapered", "cropped_delta", "delta")


class GridError(ValueError):
    """A planform, control surface or grid that breaks a stated rule."""


@dataclass(frozen=True)
class Planform:
    """A half wing with a straight leading edge and an unswept trailing edge at x = 2.

    Parameters
    ----------
    semispan : float
        Semispan b [L], > 0.
    taper : float
        Taper ratio tau = tip chord / root chord; in (0, 1], or 0 for ``kind="delta"``.
    kind : str
        One of ``PLANFORM_KINDS``; ``"rectangular"`` requires taper 1, ``"delta"`` taper 0.
    """

    semispan: float
    taper: float
    kind: str = "tapered"

    def __post_init__(self):
        if self.kind not in PLANFORM_KINDS:
            raise GridError(f"`planform.kind` must be one of {', '.join(PLANFORM_KINDS)}, got {self.kind!r}")
        if not (np.isfinite(self.semispan) and self.semispan > 0):
            raise GridError(f"`planform.semispan` must be > 0, got {self.semispan}")
        if self.kind == "delta":
            if self.taper != 0:
                raise GridError(f"`planform.taper` must be 0 for a delta wing, got {self.taper}")
        elif not (0 < self.taper <= 1):
            raise GridError(f"`planform.taper` must be in (0, 1], got {self.taper}")
        if self.kind == "rectangular" and self.taper != 1:
            raise GridError(f"`planform.taper` must be 1 for a rectangular wing, got {self.taper}")

    @classmethod
    def from_aspect_ratio(cls, aspect_ratio: float, taper: float, kind: str | None = None) -> "Planform":
        """Planform from aspect ratio A and taper ratio tau, with ``A = 2b/(1 + tau)``."""
        if not (np.isfinite(aspect_ratio) and aspect_ratio > 0):
            raise GridError(f"`planform.aspect_ratio` must be > 0, got {aspect_ratio}")
        kind = kind or _default_kind(taper)
        return cls(semispan=aspect_ratio * (1.0 + taper) / 2.0, taper=taper, kind=kind)

    @classmethod
    def from_chords(cls, semispan: float, root_chord: float, tip_chord: float,
                    kind: str | None = None) -> tuple["Planform", float]:
        """Planform from dimensional semispan and chords [m].

        Returns
        -------
        planform : Planform
            Dimensionless planform (lengths divided by L).
        L : float
            Reference length, the root semichord [m].
        """
        for name, value in (("semispan", semispan), ("root_chord", root_chord)):
            if not (np.isfinite(value) and value > 0):
                raise GridError(f"`planform.{name}` must be > 0, got {value}")
        if not (np.isfinite(tip_chord) and 0 <= tip_chord <= root_chord):
            raise GridError(f"`planform.tip_chord` must be in [0, root_chord], got {tip_chord}")
        L = root_chord / 2.0
        taper = tip_chord / root_chord
        return cls(semispan=semispan / L, taper=taper, kind=kind or _default_kind(taper)), L

    @property
    def aspect_ratio(self) -> float:
        """A = (2b)^2 / S_full = 2b/(1 + tau)."""
        return 2.0 * self.semispan / (1.0 + self.taper)

    @property
    def area(self) -> float:
        """Half-wing area [L^2], b (1 + tau)."""
        return self.semispan * (1.0 + self.taper)

    @property
    def tan_sweep_le(self) -> float:
        """Tangent of the leading-edge sweep angle."""
        return 2.0 * (1.0 - self.taper) / self.semispan

    def x_le(self, y):
        """Leading-edge x [L] at spanwise station y [L]."""
        return self.tan_sweep_le * np.asarray(y, dtype=float)

    def chord(self, y):
        """Local chord [L] at y [L]."""
        return 2.0 - self.x_le(y)

    def contains(self, x, y):
        """True where (x, y) lies on the half wing (edges included)."""
        x, y = np.asarray(x, float), np.asarray(y, float)
        return (y >= 0) & (y <= self.semispan) & (x >= self.x_le(y)) & (x <= 2.0)


def _default_kind(taper: float) -> str:
    if taper == 1:
        return "rectangular"
    if taper == 0:
        return "delta"
    return "tapered"


@dataclass(frozen=True)
class ControlSurface:
    """A trailing-edge control surface between two spanwise stations, behind a hinge line.

    Parameters
    ----------
    name : str
        Name used by modes restricted to this surface.
    eta_inner, eta_outer : float
        Spanwise bounds as fractions of the semispan, 0 <= eta_inner < eta_outer <= 1.
    x_hinge : float
        Hinge line x = x_h [L] (unswept, like the trailing edge), x_h < 2.
    """

    name: str
    eta_inner: float
    eta_outer: float
    x_hinge: float

    def __post_init__(self):
        label = f"control_surfaces.{self.name}"
        if not self.name or not isinstance(self.name, str):
            raise GridError("`control_surfaces.name` must be a non-empty string")
        if not (0 <= self.eta_inner < self.eta_outer <= 1):
            raise GridError(f"`{label}.eta_inner`/`eta_outer` must satisfy 0 <= eta_inner < eta_outer <= 1, "
                            f"got {self.eta_inner}, {self.eta_outer}")
        if not (np.isfinite(self.x_hinge) and self.x_hinge < 2):
            raise GridError(f"`{label}.x_hinge` must be < 2 (the trailing edge), got {self.x_hinge}")

    def contains(self, x, eta) -> np.ndarray:
        """True where (x [L], eta) lies on the surface: x > x_hinge, eta_inner < eta < eta_outer."""
        x, eta = np.broadcast_arrays(np.asarray(x, float), np.asarray(eta, float))
        return (x > self.x_hinge) & (eta > self.eta_inner) & (eta < self.eta_outer)

    def check_inside(self, planform: Planform) -> None:
        """Raise GridError unless the hinge lies behind the leading edge over the whole span."""
        x_le_out = float(planform.x_le(self.eta_outer * planform.semispan))
        if self.x_hinge <= x_le_out:
            raise GridError(f"`control_surfaces.{self.name}.x_hinge` = {self.x_hinge} lies on or ahead of the "
                            f"leading edge (x = {x_le_out:.4g} at eta = {self.eta_outer}): the control surface "
                            f"is outside the wing")


@dataclass(frozen=True, eq=False)
class Grid:
    """Stark's doublet-element grid on the half wing (Eqs. 12-13).

    Elements are numbered strip by strip from the root, each strip from its leading-edge
    element to the trailing edge. Column index ``col`` counts from the root strip's
    leading-edge element (0-based), so every strip ends at column ``n_cols - 1``.

    Attributes
    ----------
    planform : Planform
    i_s, j_s : int
        Elements in the root strip; number of strips.
    dx, dy : float
        Half the element length and width [L].
    col, strip : ndarray of int, shape (N,)
        Column and strip of each element.
    x_edges : ndarray, shape (n_cols + 1,)
        Chordwise grid lines x_i [L] (x_edges[i] is the upstream edge of column i).
    y_edges : ndarray, shape (j_s + 1,)
        Spanwise grid lines y_j [L].
    surfaces : dict[str, ndarray of bool]
        Element membership of each control surface (by element centre).
    control_surfaces : tuple of ControlSurface
    rule : str
        The placement rule that fixed dx (``make_grid``).
    """

    planform: Planform
    i_s: int
    j_s: int
    dx: float
    dy: float
    col: np.ndarray
    strip: np.ndarray
    x_edges: np.ndarray
    y_edges: np.ndarray
    control_surfaces: tuple = ()
    surfaces: dict = field(default_factory=dict)
    rule: str = "trailing_edge"

    @property
    def n_elements(self) -> int:
        return int(self.col.size)

    @property
    def n_cols(self) -> int:
        return self.i_s

    @property
    def X(self) -> np.ndarray:
        """Element centres x [L], shape (N,) (collocation points, Eq. 14)."""
        return self.x_edges[self.col] + self.dx

    @property
    def Y(self) -> np.ndarray:
        """Element centres y [L], shape (N,)."""
        return self.y_edges[self.strip] + self.dy

    @property
    def x_upstream(self) -> np.ndarray:
        """Upstream-edge x_i [L] of each element, where the pressure sits (Eqs. 24, 26)."""
        return self.x_edges[self.col]

    @property
    def element_area(self) -> float:
        """Delta S = 4 dx dy [L^2]."""
        return 4.0 * self.dx * self.dy

    @property
    def area(self) -> float:
        """S, the area of the half wing's elements, N * Delta S [L^2]."""
        return self.n_elements * self.element_area

    @property
    def first_col(self) -> np.ndarray:
        """Leading-edge column of each strip, shape (j_s,)."""
        first = np.full(self.j_s, self.n_cols, dtype=int)
        np.minimum.at(first, self.strip, self.col)
        return first

    @property
    def trailing_edge(self) -> np.ndarray:
        """Element index of each strip's trailing-edge element, shape (j_s,)."""
        idx = np.empty(self.j_s, dtype=int)
        te = np.flatnonzero(self.col == self.n_cols - 1)
        idx[self.strip[te]] = te
        return idx

    @property
    def downstream(self) -> np.ndarray:
        """Index of the element downstream of each element, -1 at the trailing edge, shape (N,)."""
        down = np.arange(1, self.n_elements + 1)
        down[self.col == self.n_cols - 1] = -1
        return down

    def surface(self, name: str) -> np.ndarray:
        """Membership mask of a named region ("wing" or a control surface)."""
        return region_mask(self.surfaces, self.n_elements, name)


def region_mask(surfaces: dict, n_elements: int, name: str) -> np.ndarray:
    """Membership of a named region among ``n_elements`` elements: "wing" (all) or a control
    surface of ``surfaces`` (name -> mask); any other name is a ``GridError`` listing the valid ones."""
    if name == "wing":
        return np.ones(n_elements, dtype=bool)
    try:
        return surfaces[name]
    except KeyError:
        valid = ", ".join(["wing", *surfaces])
        raise GridError(f"region {name!r} is not defined; valid regions: {valid}") from None


GRID_RULES = ("trailing_edge", "leading_edge")


def make_grid(planform: Planform, i_s: int, j_s: int, control_surfaces=(), rule: str = "trailing_edge") -> Grid:
    """Build Stark's element grid for a planform.

    Parameters
    ----------
    planform : Planform
    i_s : int
        Number of elements in the root strip (>= 2).
    j_s : int
        Number of spanwise strips (>= 1).
    control_surfaces : sequence of ControlSurface
        Each must lie on the wing and hold at least one element.
    rule : {"trailing_edge", "leading_edge"}
        Which of Stark's placement rules fixes dx when they cannot all hold exactly.
        ``"trailing_edge"``: dx = (2 - x_le(Y_1))/(2 i_s), so the trailing-edge grid line lies
        exactly dx/2 behind x = 2 and the root strip's leading-edge rule holds; the other strips
        follow the leading edge to the nearest column. ``"leading_edge"`` (swept leading edges
        only): dx = dy tan(Lambda_LE), so the staircase advances one column per strip and every
        strip's leading-edge element starts exactly dx/2 behind the leading edge; the discretized
        trailing edge then lies at (2 i_s + 1) dx instead of 2 (for the paper's wing 2.0084), and
        i_s must keep it within dx/2 of x = 2. The second is the grid that reproduces Stark's
        Tables 1-3 (docs/validation.md).

    Returns
    -------
    Grid
    """
    for name, value, low in (("grid.i_s", i_s, 2), ("grid.j_s", j_s, 1)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
            raise GridError(f"`{name}` must be an integer >= {low}, got {value!r}")
    if rule not in GRID_RULES:
        raise GridError(f"`grid.rule` must be one of {', '.join(map(repr, GRID_RULES))}, got {rule!r}")
    b = planform.semispan
    dy = b / (2 * j_s + 0.5)
    y_edges = 2.0 * dy * np.arange(j_s + 1)
    Y = y_edges[:-1] + dy
    dx = _dx_of_rule(planform, i_s, dy, rule)
    x_edges = planform.x_le(Y[0]) + 0.5 * dx + 2.0 * dx * np.arange(i_s + 1)
    first = np.rint((planform.x_le(Y) + 0.5 * dx - x_edges[0]) / (2.0 * dx)).astype(int)
    if first[-1] > i_s - 1:
        raise GridError(f"`grid.j_s` = {j_s} leaves the tip strip without elements for i_s = {i_s}; "
                        f"raise `grid.i_s` or lower `grid.j_s`")
    counts = i_s - first
    strip = np.repeat(np.arange(j_s), counts)
    col = np.concatenate([np.arange(f, i_s) for f in first])
    grid = Grid(planform=planform, i_s=int(i_s), j_s=int(j_s), dx=float(dx), dy=float(dy), col=col,
                strip=strip, x_edges=x_edges, y_edges=y_edges, control_surfaces=tuple(control_surfaces),
                rule=rule)
    for cs in control_surfaces:
        cs.check_inside(planform)
        if cs.name in grid.surfaces or cs.name == "wing":
            raise GridError(f"`control_surfaces.{cs.name}` is defined twice (or named 'wing')")
        eta = grid.Y / b
        mask = (grid.X > cs.x_hinge) & (eta > cs.eta_inner) & (eta < cs.eta_outer)
        if not mask.any():
            raise GridError(f"`control_surfaces.{cs.name}`: the grid (i_s = {i_s}, j_s = {j_s}) is too coarse to "
                            f"hold the control surface (no element centre lies on it)")
        grid.surfaces[cs.name] = mask
    return grid


def _dx_of_rule(planform: Planform, i_s: int, dy: float, rule: str) -> float:
    """Half element length dx [L] of a placement rule (see ``make_grid``)."""
    if rule == "trailing_edge":
        return (2.0 - float(planform.x_le(dy))) / (2 * i_s)
    if planform.tan_sweep_le <= 0:
        raise GridError("`grid.rule` = 'leading_edge' needs a swept leading edge (taper < 1); "
                        "use 'trailing_edge'")
    dx = dy * planform.tan_sweep_le
    trailing = (2 * i_s + 1) * dx
    if abs(trailing - 2.0) > 0.5 * dx:
        best = max(2, int(round((2.0 / dx - 1.0) / 2.0)))
        raise GridError(f"`grid.i_s` = {i_s} puts the trailing edge of the 'leading_edge' grid at x = {trailing:.4f}, "
                        f"more than dx/2 from x = 2; use i_s = {best} for j_s with dy = {dy:.5g}")
    return dx
