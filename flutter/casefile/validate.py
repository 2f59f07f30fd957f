"""Reading and validating TOML tables at the boundary, with errors that name file, field and rule.

A ``Table`` wraps one TOML table and its dotted path. Each accessor checks one key's type and
rule and remembers that the key was read; ``finish()`` rejects any key that was not read, so a
misspelt key is an error rather than a silently ignored setting, reported with the closest valid
name. When a key the parser asks for is absent ("is required", "give one of"), a key that was
not read, is not a key of the table (``KNOWN_KEYS``) and resembles it is reported instead
("`flight.altitudes` is not a key of [flight]; did you mean `altitudes_m`?"), so a misspelling
is not hidden behind "is required"; a valid key that the parser has not reached yet is never
taken for a misspelling: the absent key is then reported as required.

``PHYSICAL_RANGES`` bounds fields by their dotted name (list indices dropped) wherever they are
read, for every section: the documented range in which the analyses are meaningful
(docs/limits.md).
"""
from __future__ import annotations

import difflib
import math
import re

_REQUIRED = object()

#: Physical or numerical range of a field, by dotted name without list indices:
#: name -> (low, high), both inclusive (docs/limits.md says why each bound is there).
PHYSICAL_RANGES = {
    "aero.phi_exponent": (1, 15),
    "aero.T": (1e-3, 1e3),
    "planform.aspect_ratio": (0.05, 50.0),
    "planform.reference_length_m": (1e-3, 1e3),
    "planform.semispan_m": (1e-3, 1e4),
    "planform.root_chord_m": (1e-3, 1e4),
    "grid.i_s": (2, 100_000),
    "grid.j_s": (1, 100_000),
    "grid.steps": (2, 100_000_000),
    "grid.aero_i_s": (2, 100_000),
    "grid.aero_j_s": (1, 100_000),
    # a relative error of the flutter speed: below 1e-4 no grid within the caps gets there, above
    # 0.5 it is no bound at all
    "grid.target_error": (1e-4, 0.5),
    "flight.densities_kg_m3": (1e-6, 2000.0),
    "flight.speed_range_m_s": (0.01, 1e4),
    "flight.n_speeds": (2, 100_000_000),
    "flight.speeds_m_s": (0.01, 1e4),
    "flight.dive_speed_eas_m_s": (0.01, 1e4),
    # the subsonic solver's range: 0 (incompressible) to 0.9
    "flight.mach": (0.0, 0.9),
    "flight.mach_numbers": (0.0, 0.9),
    # an ISA deviation [K]: the hottest and coldest days flown lie within +-60 K of the standard
    "flight.temperature_offset_k": (-100.0, 100.0),
    "response.speed_m_s": (0.01, 1e4),
    "response.density_kg_m3": (1e-6, 2000.0),
    "approximations.n_k": (4, 100_000),
    "approximations.n_lags": (0, 100),
    "structure.reference_density_kg_m3": (1e-6, 2000.0),
    "structure.semichord_m": (1e-3, 1e3),
    "structure.pitch_frequency_rad_s": (1e-3, 1e6),
    "structure.elements": (1, 10_000_000),
    "structure.n_modes": (1, 1000),
    "structure.stations_per_element": (1, 10_000_000),
    "structure.quadrature_points": (1, 100_000),
    # fe_modes: positions in the aircraft frame [m] (10 km covers any airframe)
    "structure.origin_m": (-1e4, 1e4),
    "structure.splines.box": (-1e4, 1e4),
    "structure.splines.flexibility": (0.0, 1e6),
    "structure.frequency_range_hz": (0.0, 1e6),
    "flutter.n_nodes": (16, 100_000_000),
    "flutter.n_k": (10, 1_000_000_000),
    "flutter.sweep_every": (0, 1_000_000),
    "flutter.maxit": (2, 10_000),
    # Newton's relative residual: double precision reaches 1e-16 (measured on the bundled cases),
    # not below: a smaller tol is never met and every root runs all `maxit` steps
    "flutter.tol": (1e-16, 1e-10),
    "flutter.pk_maxit": (2, 10_000),
    # the search band tops out at band_high x the highest natural frequency: 100 x already lies far
    # above every root the modes give; 1e300 overflows |s| and no contour can be placed
    "flutter.band_high": (1.0, 100.0),
    "flutter.stretch": (1.0, 100.0),
    "flutter.hump_g": (-100.0, 0.0),
    "flutter.k_min": (1e-6, 1e3),
    "flutter.k_max": (1e-6, 1e3),
    "approximations.k_min": (1e-6, 1e3),
    "approximations.k_max": (1e-6, 1e3),
    # lags beta [U/L] (poles -beta) lie among the reduced frequencies of the fit, as k_min, k_max
    "approximations.lags": (1e-6, 1e3),
    "response.duration_s": (1e-9, 1e5),
    "response.pulse_s": (1e-9, 1e5),
    "response.frequency_hz": (1e-6, 1e6),
    "response.mu_rad_s": (1e-6, 1e8),
    "response.theta_max": (1e-6, 1e3),
    "response.shift_rad_s": (-1e8, 1e8),
    "response.root_g_min": (-100.0, 0.0),
    "structure.supports.x": (-10.0, 10.0),   # [L]: the wing lies in 0 <= x <= a few L (as modes.x_shift)
    "structure.mass_ratio": (1e-3, 1e6),
    # offsets [semichords] and r^2 [semichords^2] of a section: the section is 2 semichords long
    "structure.cg_offset": (-10.0, 10.0),
    "structure.radius_of_gyration_squared": (0.0, 100.0),
    "structure.flap.cg_offset": (-10.0, 10.0),
    "structure.flap.radius_of_gyration_squared": (0.0, 100.0),
    "structure.frequency_ratio": (0.0, 100.0),
    "structure.flap.frequency_rad_s": (0.0, 1e6),
    # masses [kg/m, kg/m^2], moments [kg m/m], inertias [kg m^2/m]; stiffnesses in their SI units:
    # far above any wing (a steel girder's EI is ~1e12 N m^2), far below where M, K overflow
    **{f"structure.{k}": (0.0, 1e9) for k in ("mass_kg_m", "mass_per_length_kg_m", "areal_density_kg_m2",
                                              "inertia_kg_m", "flap.inertia_kg_m")},
    **{f"structure.{k}": (-1e9, 1e9) for k in ("static_moment_kg", "flap.static_moment_kg")},
    **{f"structure.{k}": (0.0, 1e15) for k in (
        "plunge_stiffness_n_m2", "pitch_stiffness_n", "flexural_rigidity_n_m", "bending_stiffness_n_m2",
        "torsion_stiffness_n_m2", "flap.hinge_stiffness_n", "supports.plunge_stiffness_n_m",
        "supports.pitch_stiffness_n_m_rad", "hinges.rotation_stiffness_n_m_rad", "hinges.translation_stiffness_n_m")},
    # generalized matrices of `kind = "matrices"`, entry by entry, as the stiffnesses above (1e300 was
    # taken, its natural frequencies near 1e150 rad/s)
    **{f"structure.{k}": (-1e15, 1e15) for k in ("mass_matrix", "stiffness_matrix", "damping_matrix")},
    # mode numbers of a modal file (a NASTRAN mode id is a positive integer)
    "structure.mode_numbers": (1, 1e9),
}

#: Largest damping value of [structure.damping] (g or zeta): ten times critical is already a
#: structure that does not oscillate.
MAX_DAMPING = 10.0

#: Largest magnitude of `response.amplitude` (a generalized force or a flap rotation): the
#: response must stay representable.
MAX_AMPLITUDE = 1e12


#: Every key of every table, by dotted table name without list indices (all kinds together:
#: [structure] lists the keys of each `kind`). A key listed here is never reported as a
#: misspelling of an absent key; tests/test_validate.py checks the list against the parsers
#: and docs/cases.md.
KNOWN_KEYS = {
    "": ("case", "planform", "control_surfaces", "grid", "aero", "modes", "structure", "flight", "flutter",
         "approximations", "response"),
    "case": ("name", "source", "description"),
    "planform": ("kind", "aspect_ratio", "taper", "reference_length_m", "semispan_m", "root_chord_m", "tip_chord_m"),
    "control_surfaces": ("name", "eta_inner", "eta_outer", "x_hinge"),
    "grid": ("i_s", "j_s", "steps", "rule", "kind", "aero_i_s", "aero_j_s", "error_estimate", "target_error"),
    "aero": ("symmetry", "phi_exponent", "model", "T", "pressure", "transfer"),
    "modes": ("name", "type", "region", "terms", "x_shift", "x", "eta", "values"),
    "structure": ("kind", "damping", "flap", "supports", "hinges",
                  # typical_section
                  "semichord_m", "elastic_axis", "mass_ratio", "reference_density_kg_m3", "cg_offset",
                  "radius_of_gyration_squared", "frequency_ratio", "pitch_frequency_rad_s", "mass_kg_m",
                  "static_moment_kg", "inertia_kg_m", "plunge_stiffness_n_m2", "pitch_stiffness_n",
                  # plate
                  "areal_density_kg_m2", "flexural_rigidity_n_m", "poisson_ratio", "quadrature_points",
                  # beam
                  "mass_per_length_kg_m", "bending_stiffness_n_m2", "torsion_stiffness_n_m2",
                  "elastic_axis_chord_fraction", "cg_chord_fraction", "elements", "n_modes", "stations_per_element",
                  # matrices
                  "mass_matrix", "stiffness_matrix", "damping_matrix",
                  # fe_modes
                  "file", "origin_m", "splines", "mode_numbers", "frequency_range_hz"),
    "structure.splines": ("kind", "region", "nodes", "box", "flexibility", "slope"),
    "structure.flap": ("hinge", "cg_offset", "radius_of_gyration_squared", "frequency_rad_s", "static_moment_kg",
                       "inertia_kg_m", "hinge_stiffness_n"),
    "structure.damping": ("structural_damping", "damping_ratios", "basis"),
    "structure.supports": ("x", "eta", "plunge_stiffness_n_m", "pitch_stiffness_n_m_rad"),
    "structure.hinges": ("surface", "rotation_stiffness_n_m_rad", "translation_stiffness_n_m"),
    "flight": ("densities_kg_m3", "altitudes_m", "speed_range_m_s", "n_speeds", "speeds_m_s", "airspeed",
               "g_required", "dive_speed_eas_m_s", "mach", "temperature_offset_k", "matched_point", "mach_numbers"),
    "flutter": ("method", "modes", "g_min", "band_low", "band_high", "stretch", "n_nodes", "sweep_every", "tol",
                "maxit", "mac_min", "max_halvings", "hump_g", "k_min", "k_max", "n_k", "pk_tol", "pk_maxit"),
    "approximations": ("methods", "n_lags", "lags", "k_min", "k_max", "n_k", "source", "coefficients"),
    "response": ("speed_m_s", "density_kg_m3", "input", "coordinate", "amplitude", "duration_s", "n_times",
                 "method", "contour", "model", "frequency_hz", "pulse_s", "shape", "mu_rad_s", "theta_max",
                 "shift_rad_s", "n_nodes", "root_band", "window_ratio", "tol", "compare", "root_g_min"),
}


class CaseError(ValueError):
    """Bad input in a case file: ``str(err)`` is one line naming the file, the field and the rule."""

    def __init__(self, file, message: str):
        self.file = str(file)
        super().__init__(f"{self.file}: {message}")


class Table:
    """A TOML table being validated.

    Parameters
    ----------
    data : dict
        The parsed table.
    path : str
        Dotted name of the table ("" for the top level).
    file : str
        Case-file name for error messages.
    """

    def __init__(self, data, path: str, file: str):
        if not isinstance(data, dict):
            raise CaseError(file, f"`{path}` must be a table, got {type(data).__name__}")
        self.data, self.path, self.file = data, path, file
        #: what the table's keys depend on, said in its "is required" messages
        #: (e.g. 'with `structure.kind` = "beam"'); set by the parser once it is known
        self.context = ""
        self._seen: set[str] = set()      # keys read
        self._asked: set[str] = set()     # keys read or tested with has()
        self._children: list[Table] = []

    def field(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def error(self, key: str, rule: str) -> CaseError:
        """The error for ``key`` breaking ``rule``; when ``key`` is absent (a "required" or "give
        one of" rule), a misspelt key of this table or of a table read from it that explains it
        is reported instead (``misspelling``)."""
        found = self.misspelling() if key not in self.data else None
        return found or CaseError(self.file, f"`{self.field(key)}` {rule}")

    def has(self, key: str) -> bool:
        self._asked.add(key)
        return key in self.data

    def _get(self, key, default):
        self._seen.add(key)
        self._asked.add(key)
        if key not in self.data:
            if default is _REQUIRED:
                raise self.error(key, f"is required{self._context()}")
            return default
        return self.data[key]

    def number(self, key, default=_REQUIRED, *, low=None, high=None, low_open=False, high_open=False):
        """A finite real number within optional bounds."""
        value = self._get(key, default)
        if value is default and key not in self.data:
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(key, f"must be a number, got {_show(value)}")
        if not math.isfinite(value):
            raise self.error(key, f"must be finite, got {value}")
        _check_bounds(self, key, float(value), low, high, low_open, high_open)
        _check_range(self, key, float(value))
        return float(value)

    def integer(self, key, default=_REQUIRED, *, low=None, high=None):
        value = self._get(key, default)
        if value is default and key not in self.data:
            return value
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(key, f"must be an integer, got {_show(value)}")
        _check_bounds(self, key, value, low, high, False, False)
        _check_range(self, key, value)
        return value

    def string(self, key, default=_REQUIRED, *, choices=None):
        value = self._get(key, default)
        if value is default and key not in self.data:
            return value
        if not isinstance(value, str):
            raise self.error(key, f"must be a string, got {_show(value)}")
        if choices is not None and value not in choices:
            raise self.error(key, f"must be one of {', '.join(map(repr, choices))}, got {value!r}")
        return value

    def boolean(self, key, default=_REQUIRED):
        value = self._get(key, default)
        if value is default and key not in self.data:
            return value
        if not isinstance(value, bool):
            raise self.error(key, f"must be true or false, got {_show(value)}")
        return value

    def numbers(self, key, default=_REQUIRED, *, min_len=1, low=None, low_open=False):
        """A list of finite numbers."""
        value = self._get(key, default)
        if value is default and key not in self.data:
            return value
        if not isinstance(value, list) or len(value) < min_len:
            raise self.error(key, f"must be a list of at least {min_len} numbers, got {_show(value)}")
        out = []
        for v in value:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise self.error(key, f"must hold finite numbers only, got {_show(v)}")
            _check_bounds(self, key, float(v), low, None, low_open, False)
            _check_range(self, key, float(v))
            out.append(float(v))
        return out

    def matrix(self, key, default=_REQUIRED):
        """A list of equal-length lists of finite numbers."""
        value = self._get(key, default)
        if value is default and key not in self.data:
            return value
        if not isinstance(value, list) or not value or not all(isinstance(r, list) for r in value):
            raise self.error(key, "must be a list of rows (lists of numbers)")
        width = len(value[0])
        for row in value:
            if len(row) != width or not row:
                raise self.error(key, "must have rows of equal, non-zero length")
            for v in row:
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                    raise self.error(key, f"must hold finite numbers only, got {_show(v)}")
                _check_range(self, key, float(v))
        return [[float(v) for v in row] for row in value]

    def check_range(self, key, value: float) -> None:
        """The ``PHYSICAL_RANGES`` entry of ``key`` for a value the caller read with ``raw``."""
        _check_range(self, key, value)

    def check_distinct(self, key, values, what: str, note: str = "") -> None:
        """``values`` (read from ``key``) hold no entry twice, else "must not repeat <what><note>, got [...]"."""
        if len(set(values)) != len(values):
            raise self.error(key, f"must not repeat {what}{note}, got {list(values)}")

    def raw(self, key, default=_REQUIRED):
        return self._get(key, default)

    def table(self, key, default=_REQUIRED):
        value = self._get(key, default)
        if value is default and key not in self.data:
            return value
        return self._child(Table(value, self.field(key), self.file))

    def _child(self, table):
        self._children.append(table)
        return table

    def tables(self, key, default=_REQUIRED):
        """An array of tables ([[key]] in TOML)."""
        value = self._get(key, default)
        if value is default and key not in self.data:
            return value
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise self.error(key, "must be an array of tables ([[...]])")
        return [self._child(Table(v, f"{self.field(key)}[{i}]", self.file)) for i, v in enumerate(value)]

    def finish(self) -> None:
        """Reject keys that were never read, naming the closest valid key."""
        unknown = sorted(set(self.data) - self._seen)
        if unknown:
            raise self._unknown(unknown[0], len(unknown) - 1)

    def _context(self) -> str:
        return f" {self.context}" if self.context else ""

    def misspelling(self):
        """A CaseError for a key of this table (or of the tables read from it) that was not read,
        is not a key of the table (``KNOWN_KEYS``) and resembles a key the parser asked for but
        did not find, else None."""
        known = set(KNOWN_KEYS.get(_unindexed(self.path), ()))
        for key in sorted(set(self.data) - self._asked - known):
            if _closest(key, [k for k in self._asked if k not in self.data]):
                return self._unknown(key, 0)
        for child in self._children:
            found = child.misspelling()
            if found is not None:
                return found
        return None

    def _unknown(self, key, more: int) -> CaseError:
        where = f"[{_unindexed(self.path)}]" if self.path else "the top level"
        valid = sorted(self._asked)
        close = _closest(key, valid)
        hint = (f"; did you mean `{close}`?" if close else
                f"; valid keys: {', '.join(valid)}" if valid else "")
        extra = f" (and {more} more unknown)" if more else ""
        return CaseError(self.file, f"`{self.field(key)}` is not a key of {where}{hint}{extra}")


def _closest(key: str, candidates) -> str | None:
    """The candidate most like ``key`` (difflib ratio >= 0.6, or one a prefix of the other)."""
    candidates = sorted(candidates)
    match = difflib.get_close_matches(key, candidates, n=1, cutoff=0.6)
    if match:
        return match[0]
    prefixed = [c for c in candidates if len(key) >= 3 and (c.startswith(key) or key.startswith(c))]
    return prefixed[0] if prefixed else None


def _unindexed(path: str) -> str:
    return re.sub(r"\[\d+\]", "", path)


def _check_range(table, key, value):
    """The field's ``PHYSICAL_RANGES`` entry, if any."""
    bounds = PHYSICAL_RANGES.get(_unindexed(table.field(key)))
    if bounds is None:
        return
    low, high = bounds
    if not low <= value <= high:
        raise table.error(key, f"must be in [{_number(low)}, {_number(high)}] (the range the analyses are "
                               f"meant for, docs/limits.md), got {_number(value)}")


def _number(value) -> str:
    return str(value) if isinstance(value, int) else f"{value:g}"


def _check_bounds(table, key, value, low, high, low_open, high_open):
    if low is not None and (value < low or (low_open and value == low)):
        raise table.error(key, f"must be {'>' if low_open else '>='} {low}, got {value}")
    if high is not None and (value > high or (high_open and value == high)):
        raise table.error(key, f"must be {'<' if high_open else '<='} {high}, got {value}")


def _show(value) -> str:
    text = repr(value)
    return f"{text[:40]}... ({type(value).__name__})" if len(text) > 40 else f"{text} ({type(value).__name__})"
