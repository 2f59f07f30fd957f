"""Roots against speed of several aerodynamic models of one flutter problem, compared branch by
branch (docs/statespace.md, "Root loci of phi against the fits").

Each model is solved by the method that suits it: a rational model (``aero.rational.RationalModel``)
by its state space (``flutter.sweep.state_space.state_space_sweep``: all roots, lag roots included),
a model with a branch cut (Stark's phi, exact Theodorsen, ``phi_frequency``) by the nonlinear
eigenvalue solver (``flutter.sweep.tracking.nonlinear``): the flutter method of
``flutter.sweep.methods.solver_for``, dispatched on the method specs. Structural branches carry the names of the
structural mode they start from, so the same branch of two models is found by name.

Against a reference model (exact Theodorsen in 2-D) every structural branch of every other model
gets, per speed, the relative eigenvalue distance |s - s_ref|/|s_ref| and the reference root's
damping g = 2 Re s/Im s and angle from the imaginary axis theta = atan2(-Re s, Im s) (pi/2 on the
negative real axis, where the branch cut of phi and Theodorsen lies and the rational models put
their poles).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flutter.options import FlutterOptions
from flutter.statespace.model import root_kind
from flutter.sweep.methods import METHODS as FLUTTER_METHODS, solver_for

__all__ = ["ModelRoots", "Comparison", "compare_models", "branch_distance", "ANGLE_BINS", "AxisModel"]

#: Angle bins [deg] of the reference root from the imaginary axis for ``Comparison.by_angle``.
ANGLE_BINS = (0.0, 2.0, 5.0, 10.0, 20.0, 40.0, 90.0)


@dataclass(frozen=True, eq=False)
class AxisModel:
    """A(p) known on the imaginary axis only (e.g. ``aero.rational.OscillatingSource``), for the k-method.

    The k-method needs A(ik) alone; ``dA`` exists for the FlutterProblem contract and refuses:
    Newton's method and the continuation of the nonlinear solver are not for this model.
    """

    source: object
    _memo: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    @property
    def names(self):
        return tuple(self.source.names)

    @property
    def n(self) -> int:
        return len(self.names)

    def prefetch(self, p) -> "AxisModel":
        """Evaluate the source at all ``p`` in one (vectorized) call and remember the values."""
        p = np.unique(np.asarray(p, dtype=complex).ravel())
        new = np.array([z for z in p if complex(z) not in self._memo])
        if new.size:
            for z, a in zip(new, self.source.A(new)):
                self._memo[complex(z)] = a
        return self

    def A(self, p, side=None):
        """A(p) of the source, from the remembered values where available; p (...) -> (..., n, n)."""
        p = np.asarray(p, dtype=complex)
        self.prefetch(p)
        flat = [self._memo[complex(z)] for z in p.ravel()]
        return np.array(flat).reshape(p.shape + (self.n, self.n))

    def dA(self, p, side=None):
        raise NotImplementedError("AxisModel has A(ik) only: use the k-method (flutter.sweep.classical.k_method)")


@dataclass(frozen=True, eq=False)
class ModelRoots:
    """One model's roots against speed.

    label : str, e.g. "phi", "theodorsen", "jones (rt_jones)", "roger"
    model : the aerodynamic model (TransferModel)
    solver : "state_space" (rational models) or "nonlinear"
    result : FlutterResult
    """

    label: str
    model: object
    solver: str
    result: object

    @property
    def rational(self) -> bool:
        return self.solver == "state_space"

    def structural(self):
        return [b for b in self.result.branches if root_kind(b.name) == "structural"]

    def lag(self):
        return [b for b in self.result.branches if root_kind(b.name) == "lag"]


def branch_distance(branch, ref):
    """|s - s_ref|/|s_ref| per speed of two branches on the same speeds (NaN where either is absent)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.abs(branch.s - ref.s) / np.abs(ref.s)


def _angle_deg(s):
    return np.degrees(np.arctan2(-s.real, s.imag))


@dataclass(frozen=True, eq=False)
class Comparison:
    """Roots of several models on the same speeds and densities (module docstring).

    models : tuple of ModelRoots
    reference : str or None, label of the reference model (exact Theodorsen in 2-D)
    speeds_m_s : (N,) float
    densities_kg_m3 : tuple
    two_dimensional : bool
    """

    models: tuple
    reference: str | None
    speeds_m_s: np.ndarray
    densities_kg_m3: tuple
    two_dimensional: bool = False
    notes: tuple = field(default=())

    def model(self, label: str) -> ModelRoots:
        for m in self.models:
            if m.label == label:
                return m
        raise KeyError(f"no model {label!r}; models: {[m.label for m in self.models]}")

    def flutter_table(self) -> list:
        """Rows {model, solver, density_kg_m3, branch, speed_m_s, frequency_hz, d_speed, d_frequency} of
        every flutter onset, d_* relative to the reference model's onset of the same branch and density."""
        ref = None if self.reference is None else self.model(self.reference).result
        rows = []
        for m in self.models:
            for c in m.result.flutter:
                if not c.onset:
                    continue
                row = dict(model=m.label, solver=m.solver, density_kg_m3=c.density_kg_m3, branch=c.branch,
                           speed_m_s=c.speed_m_s, frequency_hz=c.frequency_hz, d_speed=np.nan, d_frequency=np.nan)
                r = None if ref is None else [x for x in ref.flutter if x.onset and x.branch == c.branch
                                              and x.density_kg_m3 == c.density_kg_m3]
                if r:
                    row["d_speed"] = c.speed_m_s / r[0].speed_m_s - 1.0
                    row["d_frequency"] = c.frequency_hz / r[0].frequency_hz - 1.0
                rows.append(row)
        return rows

    def distances(self, label: str, density_kg_m3=None) -> dict:
        """Branch name -> dict(distance, g_ref, angle_deg, speeds) of model ``label`` against the reference."""
        if self.reference is None:
            raise ValueError("`reference` is needed for eigenvalue distances (exact Theodorsen in 2-D)")
        rho = self.densities_kg_m3[0] if density_kg_m3 is None else density_kg_m3
        ref = {b.name: b for b in self.model(self.reference).structural() if b.density_kg_m3 == rho}
        out = {}
        for b in self.model(label).structural():
            if b.density_kg_m3 != rho or b.name not in ref:
                continue
            r = ref[b.name]
            out[b.name] = dict(distance=branch_distance(b, r), g_ref=r.damping_g, angle_deg=_angle_deg(r.s),
                               speeds=b.speeds_m_s)
        return out

    def by_angle(self, label: str, bins=ANGLE_BINS, density_kg_m3=None) -> list:
        """Median and max eigenvalue distance to the reference per bin of the reference root's angle
        from the imaginary axis (stable roots only): rows (lo, hi, count, median, max)."""
        d = self.distances(label, density_kg_m3)
        dist = np.concatenate([v["distance"] for v in d.values()]) if d else np.zeros(0)
        ang = np.concatenate([v["angle_deg"] for v in d.values()]) if d else np.zeros(0)
        ok = np.isfinite(dist) & np.isfinite(ang) & (ang > 0)
        rows = []
        for lo, hi in zip(bins[:-1], bins[1:]):
            sel = ok & (ang > lo) & (ang <= hi)
            rows.append((lo, hi, int(sel.sum()), float(np.median(dist[sel])) if sel.any() else np.nan,
                         float(np.max(dist[sel])) if sel.any() else np.nan))
        return rows

    def plot(self, ax=None, **kwargs):
        """Root loci of every model in one s-plane figure (flutter.plots.comparison.plot_root_loci); (fig, ax)."""
        from flutter.plots.comparison import plot_root_loci

        return plot_root_loci(self, ax=ax, **kwargs)


def compare_models(problem, models: dict, speeds_m_s, densities_kg_m3, options: FlutterOptions | None = None,
                   reference: str | None = None, two_dimensional: bool = False, progress=None) -> Comparison:
    """Roots against speed of every model in ``models`` (label -> aerodynamic model) on ``problem``.

    Parameters
    ----------
    problem : FlutterProblem
        Structure, reference length and area; its ``aero`` is replaced by each model (same
        coordinates, same ``index``).
    models : dict
        Label -> TransferModel. Rational models go through the state space, the others through
        the nonlinear solver.
    speeds_m_s, densities_kg_m3 : the sweep
    options : FlutterOptions, optional
    reference : str, optional
        Label of the reference model in ``models`` (distances are measured against it).
    two_dimensional : bool
        A 2-D case (the reference is then exact Theodorsen).
    progress : callable(k, n), optional
        Called after each model's speed loop (k of n models).
    """
    from dataclasses import replace

    options = options or FlutterOptions()
    if reference is not None and reference not in models:
        raise ValueError(f"`reference` must be one of the models {list(models)}, got {reference!r}")
    out = []
    for label, aero in models.items():
        P = replace(problem, aero=aero)
        solver = solver_for(aero)
        res = FLUTTER_METHODS[solver](P, speeds_m_s, densities_kg_m3, options)
        out.append(ModelRoots(label, aero, solver, res))
        if progress is not None:
            progress(len(out), len(models))
    return Comparison(tuple(out), reference, np.asarray(speeds_m_s, float), tuple(densities_kg_m3), two_dimensional)
