"""The ``[structure]`` table of a case file (docs/cases.md).

``[structure]`` describes where the generalized mass, stiffness and damping come from; its
``kind`` picks one of ``STRUCTURE_KINDS``, a registry of ``StructureSpec`` (the parser of the
table, the modal-model builder, the cost estimate of ``flutter.app.budget``, the report's prose;
``register_structure(spec)`` adds a kind):

* ``typical_section``: 2-D pitch-plunge(-flap) section (``structures.typical_section``);
* ``plate``: Rayleigh-Ritz Kirchhoff plate over the planform for the case's ``[[modes]]``;
* ``beam``: cantilever beam finite elements whose natural modes are the aero shapes;
* ``matrices``: M, K (and C) given for the case's ``[[modes]]``;
* ``fe_modes``: the modes of a neutral modal file (``structures.fe_modes``), splined onto the grid.

"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from structures.beam import BeamWing
from structures.modal import DAMPING_BASES, ModalModel, StructureError
from structures.plate import HingeSpring, Plate, Support
from structures.typical_section import Flap, TypicalSection

from aero.registry import Registry, Spec

from .aero import TWO_D_MODELS
from .flight import FlightConditions, parse_flight  # noqa: F401  (re-exported for the deprecated flutter.case_structure)
from .validate import MAX_DAMPING, CaseError, Table


# Measured constants of the structure cost estimates (benchmarks/budget.py, docs/limits.md).
BEAM_DENSE_COPIES = 8.0          # K, M and the eigensolver's work arrays, in 8 n^2 bytes
BEAM_CUBIC_S = 2e-10             # dense symmetric-definite eigenproblem [s / n^3]
SHAPE_BYTES = 200.0              # per station and mode of the beam shapes [bytes]
QUADRATURE_BYTES = 120.0         # per Gauss point and mode of the plate integrals [bytes]
QUADRATURE_S = 2e-8              # per Gauss point and mode pair [s]
SPLINE_DENSE_COPIES = 6.0        # the N + 3 system, its LU and the solve's work arrays, in 8 (N + 3)^2 bytes
SPLINE_CUBIC_S = 2e-10           # LU of the N + 3 system [s / N^3]
SPLINE_KERNEL_BYTES = 80.0       # per node and point: the cached kernels and their temporaries [bytes]
SPLINE_KERNEL_S = 1e-6           # per node and point: value and slope kernels of every point set used [s]
SPLINE_CHEAP_NODES = 3000        # splines this small (and N x points <= 2e7) are fitted while the case is read


@dataclass(frozen=True)
class StructureSpec(Spec):
    """A structural model kind (``aero.registry.Spec``; ``func`` parses the table:
    ``func(t, partial, damping) -> model``).

    Attributes
    ----------
    build : callable
        ``build(model, modes) -> ModalModel`` (the case's ``[[modes]]`` when ``uses_modes``).
    cost : callable
        ``cost(model, case) -> [(field, value, memory_bytes, seconds)]`` of building it (the
        resource estimate, ``flutter.app.budget.structure_parts``); default none.
    cheap : callable
        ``cheap(model) -> bool``: cheap enough to build while the case is read; default True.
    prose : str
        How the report names it ("a Rayleigh-Ritz plate").
    uses_modes : bool
        Needs the case's ``[[modes]]`` (else they must not be given).
    needs_planform : bool
    two_dimensional : bool
        The 2-D typical section (with the 2-D aerodynamic models only); its reference length is
        its semichord.
    stiffness_field : str
        The field named when the structure has no stiffness at all.
    """

    build: object = None
    cost: object = None
    cheap: object = None
    prose: str = ""
    uses_modes: bool = False
    needs_planform: bool = False
    two_dimensional: bool = False
    stiffness_field: str = "kind"


#: kind -> ``StructureSpec`` (filled below, after the parsers).
STRUCTURE_KINDS = Registry("structure kind", StructureSpec, ValueError, field="`structure.kind`")


def register_structure(spec: StructureSpec, replace: bool = False) -> StructureSpec:
    """Add a structural model kind at run time; returns the spec."""
    return STRUCTURE_KINDS.register(spec, replace=replace)


@dataclass(frozen=True)
class Damping:
    """Per-mode damping of a ``[structure.damping]`` table (``ModalModel.with_damping``)."""

    key: str            # "structural_damping" (g) or "damping_ratios" (zeta)
    values: tuple
    basis: str = "natural"

    def apply(self, model: ModalModel) -> ModalModel:
        return model.with_damping(**{self.key: list(self.values)}, basis=self.basis)


@dataclass(frozen=True, eq=False)
class StructureSection:
    """A validated ``[structure]`` table.

    Attributes
    ----------
    kind : str
        A key of ``STRUCTURE_KINDS`` (``spec`` is its StructureSpec).
    model : TypicalSection, Plate, BeamWing or ModalModel
        The physical model (a ModalModel for ``matrices``).
    modes : tuple
        The case's explicit ``[[modes]]`` (plate, matrices), else ().
    damping : Damping or None
    file : str
    """

    kind: str
    model: object
    modes: tuple = ()
    damping: Damping | None = None
    file: str = "<case>"

    @property
    def spec(self) -> StructureSpec:
        return STRUCTURE_KINDS[self.kind]

    @property
    def cheap(self) -> bool:
        """Whether the modal model is cheap enough to build while the case is read (to check
        it at once); a large beam or quadrature is built later, after the resource estimate."""
        return True if self.spec.cheap is None else bool(self.spec.cheap(self.model))

    @property
    def reference_length_m(self) -> float:
        """L [m] of the shapes: b for a typical section, the planform's L otherwise."""
        if self.spec.two_dimensional:
            return self.model.semichord_m
        return self.model.reference_length_m

    def modal_model(self, case=None) -> ModalModel:
        """Generalized M, K, C and the mode shapes (``ModalModel.shapes``) of the structure.

        ``case`` is accepted for a uniform call ``section.modal_model(case)``; the section
        already holds everything it needs.

        Raises
        ------
        CaseError
            When the matrices break a rule (e.g. M not positive definite).
        """
        try:
            model = self.spec.build(self.model, self.modes)
            return self.damping.apply(model) if self.damping else model
        except StructureError as exc:
            raise CaseError(self.file, str(exc)) from None


# ---------------------------------------------------------------------------------- [structure]


def parse_structure(t: Table, partial: dict) -> StructureSection:
    """``[structure]`` -> StructureSection, validated and its modal model built once."""
    file = partial["file"]
    kind = t.string("kind", choices=tuple(STRUCTURE_KINDS))
    t.context = f'with `structure.kind` = "{kind}"'
    aero_model = partial["aero"].model
    modes = tuple(partial["modes"])
    _check_combination(t, kind, aero_model, modes, partial)
    damping = _damping(t.table("damping")) if t.has("damping") else None
    try:
        model = STRUCTURE_KINDS[kind].func(t, partial, damping)
    except StructureError as exc:
        raise CaseError(file, str(exc)) from None
    t.finish()
    section = StructureSection(kind=kind, model=model, modes=modes if STRUCTURE_KINDS[kind].uses_modes else (),
                               damping=damping, file=file)
    if section.cheap:  # validate M, K, C and the damping now, so bad input fails at load
        _check_frequencies(t, section.modal_model())
    return section





def _check_nodes_on_wing(t: Table, modal, origin, L: float, planform) -> None:
    """Some FE node must lie on the wing (within 0.1 L of it) once placed by ``origin_m``: else
    every spline extrapolates its shapes onto the wing from afar (an origin 100 m off was taken)."""
    rel = (np.asarray(modal.node_xyz, float) - np.asarray(origin, float)) / L
    x, y, pad = rel[:, 0], rel[:, 1], 0.1
    near = (y >= -pad) & (y <= planform.semispan + pad) & (x >= planform.x_le(np.clip(y, 0, None)) - pad) & (x <= 2.0 + pad)
    if not np.any(near):
        raise t.error("origin_m", f"= {list(origin)} puts no FE node of {modal.file} on the wing: the nodes lie at "
                                  f"x = {x.min():.3g} .. {x.max():.3g} L, y = {y.min():.3g} .. {y.max():.3g} L from the "
                                  f"root leading edge, the wing at x = 0 .. 2 L, y = 0 .. {planform.semispan:.3g} L")


def _check_frequencies(t: Table, model: ModalModel) -> None:
    """A flutter analysis needs a natural frequency above zero (the search band is built on them)."""
    freqs = np.asarray(model.natural_frequencies_hz, float)
    if not np.any(freqs > 1e-9 * max(1.0, float(np.max(np.abs(freqs))))):
        kind = t.data.get("kind")
        field = STRUCTURE_KINDS[kind].stiffness_field if kind in STRUCTURE_KINDS else "kind"
        if kind == "typical_section" and "mass_ratio" in t.data:
            field = "pitch_frequency_rad_s"
        raise t.error(field, "leaves the structure without a nonzero natural frequency "
                             "(every stiffness is zero); give a stiffness > 0")


def _check_curvatures(modes, file) -> None:
    """The plate's strain energy needs the second derivatives of every shape: a tabulated mode with
    two stations in x or eta is linear there (degree 1), and scipy's spline raised "Error code
    returned by pardeu: 10" from the structure (a traceback)."""
    for i, m in enumerate(modes):
        for key in ("x", "eta"):
            n = np.size(getattr(m, key, np.zeros(3)))
            if n < 3:
                raise CaseError(file, f"`modes[{i}].{key}` must hold at least 3 stations with `structure.kind` = "
                                      f"\"plate\" (its strain energy needs the second derivatives of the shape), "
                                      f"got {n}")


def _check_combination(t: Table, kind, aero_model, modes, partial):
    two_d = aero_model in TWO_D_MODELS
    spec = STRUCTURE_KINDS[kind]
    if spec.two_dimensional and not two_d:
        raise t.error("kind", f"{kind!r} needs `aero.model` = one of {', '.join(map(repr, TWO_D_MODELS))}, "
                              f"got {aero_model!r}")
    if two_d and not spec.two_dimensional:
        flat = [n for n, sp in STRUCTURE_KINDS.items() if sp.two_dimensional]
        raise t.error("kind", f"must be {' or '.join(map(repr, flat))} with `aero.model` = {aero_model!r}, got {kind!r}")
    if spec.uses_modes and not modes:
        raise t.error("kind", f"{kind!r} needs the mode shapes as [[modes]]")
    if kind == "plate":
        _check_curvatures(modes, partial["file"])
    if not spec.uses_modes and modes:
        raise CaseError(partial["file"], f"`modes` must not be given with `structure.kind` = {kind!r} "
                                         f"(the structure supplies the mode shapes)")
    if spec.needs_planform and partial["planform"] is None:
        raise t.error("kind", f"{kind!r} needs a [planform]")


def _damping(t: Table) -> Damping:
    keys = [k for k in ("structural_damping", "damping_ratios") if t.has(k)]
    if len(keys) != 1:
        raise t.error("structural_damping", "or `damping_ratios` must be given (one of them)")
    raw = t.raw(keys[0])
    values = raw if isinstance(raw, list) else [raw]
    if not values or any(isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v) or v < 0
                         or v > MAX_DAMPING for v in values):
        raise t.error(keys[0], f"must be a number >= 0 and <= {MAX_DAMPING:g} or a list of them (one per mode), "
                               f"got {raw!r}")
    basis = t.string("basis", "natural", choices=tuple(DAMPING_BASES))
    t.finish()
    return Damping(key=keys[0], values=tuple(float(v) for v in values), basis=basis)


_CLASSICAL = ("mass_ratio", "reference_density_kg_m3", "cg_offset", "radius_of_gyration_squared",
              "frequency_ratio", "pitch_frequency_rad_s")
_DIMENSIONAL = ("mass_kg_m", "static_moment_kg", "inertia_kg_m", "plunge_stiffness_n_m2", "pitch_stiffness_n")


def _typical_section(t: Table, partial, damping) -> TypicalSection:
    classical = any(t.has(k) for k in _CLASSICAL)
    dimensional = any(t.has(k) for k in _DIMENSIONAL)
    if classical == dimensional:
        raise t.error("mass_ratio", "(classical parameters) or `mass_kg_m` (dimensional) must be given, "
                                    "one way, not both")
    b = t.number("semichord_m", low=0, low_open=True)
    a = t.number("elastic_axis", low=-1, high=1, low_open=True, high_open=True)
    ft = t.table("flap") if t.has("flap") else None
    if classical:
        flap = {}
        if ft is not None:
            flap = dict(flap_hinge=ft.number("hinge", low=-1, high=1, low_open=True, high_open=True),
                        flap_cg_offset=ft.number("cg_offset", 0.0),
                        flap_radius_of_gyration_squared=ft.number("radius_of_gyration_squared", low=0, low_open=True),
                        flap_frequency_rad_s=ft.number("frequency_rad_s", low=0))
            ft.finish()
        return TypicalSection.from_classical(
            mass_ratio=t.number("mass_ratio", low=0, low_open=True), elastic_axis=a,
            cg_offset=t.number("cg_offset"),
            radius_of_gyration_squared=t.number("radius_of_gyration_squared", low=0, low_open=True),
            frequency_ratio=t.number("frequency_ratio", low=0),
            pitch_frequency_rad_s=t.number("pitch_frequency_rad_s", low=0, low_open=True), semichord_m=b,
            density_kg_m3=t.number("reference_density_kg_m3", low=0, low_open=True), **flap)
    flap = None
    if ft is not None:
        flap = Flap(hinge=ft.number("hinge", low=-1, high=1, low_open=True, high_open=True),
                    static_moment_kg=ft.number("static_moment_kg"),
                    inertia_kg_m=ft.number("inertia_kg_m", low=0, low_open=True),
                    hinge_stiffness_n=ft.number("hinge_stiffness_n", low=0))
        ft.finish()
    return TypicalSection(semichord_m=b, elastic_axis=a, mass_kg_m=t.number("mass_kg_m", low=0, low_open=True),
                          static_moment_kg=t.number("static_moment_kg"),
                          inertia_kg_m=t.number("inertia_kg_m", low=0, low_open=True),
                          plunge_stiffness_n_m2=t.number("plunge_stiffness_n_m2", low=0),
                          pitch_stiffness_n=t.number("pitch_stiffness_n", low=0), flap=flap)


def _plate(t: Table, partial, damping) -> Plate:
    surfaces = partial["control_surfaces"]
    supports = []
    for s in t.tables("supports", []):
        supports.append(Support(x=s.number("x"), eta=s.number("eta", 0.0, low=0, high=1),
                                plunge_stiffness_n_m=s.number("plunge_stiffness_n_m", 0.0, low=0),
                                pitch_stiffness_n_m_rad=s.number("pitch_stiffness_n_m_rad", 0.0, low=0)))
        s.finish()
    hinges = []
    names = tuple(cs.name for cs in surfaces)
    for h in t.tables("hinges", []):
        if not names:
            raise h.error("surface", "needs a [[control_surfaces]] entry; none is defined")
        hinges.append(HingeSpring(surface=h.string("surface", choices=names),
                                  rotation_stiffness_n_m_rad=h.number("rotation_stiffness_n_m_rad", low=0),
                                  translation_stiffness_n_m=h.number("translation_stiffness_n_m", 0.0, low=0)))
        h.finish()
    # two springs on one flap: a copied table
    t.check_distinct("hinges", [h.surface for h in hinges], "a surface",
                     " (one hinge spring per control surface: give the total stiffness)")
    q = t.integer("quadrature_points", None, low=1)
    return Plate(planform=partial["planform"], reference_length_m=partial["reference_length_m"],
                 areal_density_kg_m2=t.number("areal_density_kg_m2", low=0, low_open=True),
                 flexural_rigidity_n_m=t.number("flexural_rigidity_n_m", low=0),
                 poisson_ratio=t.number("poisson_ratio", 0.3, low=-1, high=0.5, low_open=True),
                 control_surfaces=surfaces, supports=tuple(supports), hinges=tuple(hinges), quadrature_points=q)


def _beam(t: Table, partial, damping) -> BeamWing:
    return BeamWing.on_planform(
        partial["planform"], partial["reference_length_m"],
        mass_per_length_kg_m=t.number("mass_per_length_kg_m", low=0, low_open=True),
        inertia_kg_m=t.number("inertia_kg_m", low=0, low_open=True),
        bending_stiffness_n_m2=t.number("bending_stiffness_n_m2", low=0, low_open=True),
        torsion_stiffness_n_m2=t.number("torsion_stiffness_n_m2", low=0, low_open=True),
        elastic_axis_chord_fraction=t.number("elastic_axis_chord_fraction", low=0, high=1, low_open=True,
                                             high_open=True),
        cg_chord_fraction=t.number("cg_chord_fraction", low=0, high=1, low_open=True, high_open=True),
        n_elements=t.integer("elements", 20, low=1), n_modes=t.integer("n_modes", 4, low=1),
        stations_per_element=t.integer("stations_per_element", 2, low=1))


def _matrices(t: Table, partial, damping) -> ModalModel:
    modes = partial["modes"]
    C = t.matrix("damping_matrix") if t.has("damping_matrix") else None
    if C is not None and damping is not None:
        raise t.error("damping_matrix", "and [structure.damping] must not both be given")
    return ModalModel(M=t.matrix("mass_matrix"), K=t.matrix("stiffness_matrix"), C=C,
                      names=tuple(m.name for m in modes), shapes=modes,
                      reference_length_m=partial["reference_length_m"] or 1.0)


def _fe_modes(t: Table, partial, damping):
    from pathlib import Path

    from structures.fe_modes import SLOPES, SPLINE_KINDS, FEStructure, SplineSpec, read_modal_file, select_modes

    L = partial["reference_length_m"]
    name = t.string("file")
    path = Path(name)
    if not path.is_absolute():
        path = Path(partial["file"]).parent / path
    origin = t.numbers("origin_m", [0.0, 0.0, 0.0])
    if len(origin) != 3:
        raise t.error("origin_m", f"must be [x, y, z] of the root leading edge [m], got {origin}")
    modal = read_modal_file(path, reference_chord_m=2.0 * L)
    _check_nodes_on_wing(t, modal, origin, L, partial["planform"])
    numbers = None
    if t.has("mode_numbers"):
        numbers = t.numbers("mode_numbers")
        if not numbers or any(v != int(v) for v in numbers) or len(set(numbers)) != len(numbers):
            raise t.error("mode_numbers", f"must be a non-empty list of distinct mode numbers (integers), got {numbers}")
    band = None
    if t.has("frequency_range_hz"):
        band = t.numbers("frequency_range_hz")
        if len(band) != 2 or not (0 <= band[0] <= band[1]):
            raise t.error("frequency_range_hz", f"must be [low, high] with 0 <= low <= high [Hz], got {band}")
    if numbers is not None or band is not None:
        modal = select_modes(modal, None if numbers is None else [int(v) for v in numbers], band)
    symmetry = partial["aero"].symmetry
    if modal.symmetry is not None and modal.symmetry != symmetry:
        raise t.error("file", f"holds a half model of symmetry {modal.symmetry:+d} but `aero.symmetry` = {symmetry}")
    names = ("wing", *(cs.name for cs in partial["control_surfaces"]))
    specs = []
    for s in t.tables("splines", []):
        box = s.numbers("box", None) if s.has("box") else None
        if box is not None and (len(box) != 4 or box[0] > box[1] or box[2] > box[3]):
            raise s.error("box", f"must be [x_min, x_max, y_min, y_max] [m] with x_min <= x_max and "
                                 f"y_min <= y_max, got {box}")
        ids = s.numbers("nodes", []) if s.has("nodes") else []
        if any(v != int(v) for v in ids):
            raise s.error("nodes", f"must be node ids (integers), got {ids}")
        nodes = tuple(int(v) for v in ids)
        if nodes and box is not None:
            raise s.error("nodes", "and `box` must not both be given")
        specs.append(SplineSpec(kind=s.string("kind", "surface", choices=SPLINE_KINDS),
                                region=s.string("region", "wing", choices=names), nodes=nodes,
                                box=None if box is None else tuple(box),
                                flexibility=s.number("flexibility", 0.0, low=0),
                                slope=s.string("slope", None, choices=SLOPES) if s.has("slope") else None))
        s.finish()
    specs = specs or [SplineSpec()]
    regions = [sp.region for sp in specs]
    if "wing" not in regions or len(set(regions)) != len(regions):
        raise t.error("splines", f"must hold one spline per region, one of them for region \"wing\"; got {regions}")
    specs.sort(key=lambda sp: sp.region != "wing")
    return FEStructure(modal=modal, splines=tuple(specs), reference_length_m=L, semispan=partial["planform"].semispan,
                       origin_m=tuple(origin))


# ---------------------------------------------------------------------------------- the kinds


def _beam_cheap(beam) -> bool:
    return beam.beam.n_elements <= 1000 and beam.beam.n_elements * beam.stations_per_element * beam.n_modes <= 10**6


def _beam_cost(model, case):
    n = 3 * model.beam.n_elements
    stations = model.beam.n_elements * model.stations_per_element + 1
    return [("structure.elements", str(model.beam.n_elements), 8.0 * n * n * BEAM_DENSE_COPIES, BEAM_CUBIC_S * n**3),
            ("structure.stations_per_element", str(model.stations_per_element),
             SHAPE_BYTES * stations * model.n_modes, 2e-7 * stations * model.n_modes)]


def _plate_cost(model, case):
    q = model.quadrature_points or 16
    points = (1 + len(case.control_surfaces) * 4) * q * q
    nm = len(case.modes)
    return [("structure.quadrature_points", str(q), QUADRATURE_BYTES * points * nm, QUADRATURE_S * points * nm * nm)]


def _fe_sizes(model, n_points):
    sizes = [int(idx.size) for idx in model.node_sets()]
    return sizes, sum(sizes) * n_points


def _fe_points(case) -> int:
    return int(case.make_grid().n_elements) if case is not None and case.planform is not None else 0


def _fe_cheap(model) -> bool:
    try:
        sizes, _ = _fe_sizes(model, 0)
    except StructureError:          # a spline's nodes are wrong: build now, which reports it in one line
        return True
    return max(sizes) <= SPLINE_CHEAP_NODES and sum(sizes) * 10_000 <= 2e7


def _fe_cost(model, case):
    """The surface splines' N + 3 systems (dense LU) and their kernels on the grid's elements."""
    points = _fe_points(case)
    sizes, products = _fe_sizes(model, points)
    big = max(sizes)
    return [("structure.file", f"{big} nodes in the largest spline, {len(sizes)} spline(s)",
             8.0 * (big + 3) ** 2 * SPLINE_DENSE_COPIES, SPLINE_CUBIC_S * sum(n**3 for n in sizes)),
            ("grid.i_s", f"{sum(sizes)} nodes x {points} elements", SPLINE_KERNEL_BYTES * products,
             SPLINE_KERNEL_S * products)]


for _spec in (
        StructureSpec("typical_section", _typical_section, "2-D pitch-plunge(-flap) section",
                      build=lambda model, modes: model.modal_model(), prose="a two-dimensional typical section",
                      two_dimensional=True, stiffness_field="pitch_stiffness_n"),
        StructureSpec("plate", _plate, "Rayleigh-Ritz Kirchhoff plate over the planform for the case's [[modes]]",
                      build=lambda model, modes: model.modal_model(modes), cost=_plate_cost,
                      cheap=lambda model: (model.quadrature_points or 0) <= 64, prose="a Rayleigh-Ritz plate",
                      uses_modes=True, needs_planform=True, stiffness_field="flexural_rigidity_n_m"),
        StructureSpec("beam", _beam, "cantilever beam finite elements whose natural modes are the aero shapes",
                      build=lambda model, modes: model.modal_model(), cost=_beam_cost, cheap=_beam_cheap,
                      prose="beam finite elements", needs_planform=True, stiffness_field="bending_stiffness_n_m2"),
        StructureSpec("matrices", _matrices, "M, K (and C) given for the case's [[modes]]",
                      build=lambda model, modes: model, prose="given mass and stiffness matrices",
                      uses_modes=True, stiffness_field="stiffness_matrix"),
        StructureSpec("fe_modes", _fe_modes, "the modes of a neutral modal file (.npz, .json, .csv), splined onto the grid",
                      build=lambda model, modes: model.modal_model(), prose="finite-element modes splined onto the grid",
                      cost=_fe_cost, cheap=_fe_cheap, needs_planform=True, stiffness_field="file")):
    STRUCTURE_KINDS.register(_spec)
