"""The case-file loader: TOML in, a frozen ``Case`` out, every field validated at the boundary.

The loader composes the section parsers explicitly, in the order in which later sections
depend on earlier ones (``SECTIONS``): [aero], the geometry tables, then [structure] (which may
supply the mode shapes), [flight], [flutter] (whose mode subset is checked against the
structure) and [response] (whose coordinates are checked against both). The keys are
documented in ``docs/cases.md``. Errors are ``CaseError`` (a
ValueError) whose one-line message names the file, the field and the rule.
"""
from __future__ import annotations

import os
import stat
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from aero.grid import GridError, Planform, make_grid

from .aero import TABULATED, TWO_D_MODELS, AeroOptions, parse_aero, resolve_correlation_T
from .approximations import parse_approximations
from .flight import parse_flight
from .flutter import parse_flutter
from .geometry import GridSpec, parse_control_surface, parse_grid, parse_mode, parse_planform
from .response import parse_response
from .structure import parse_structure
from .validate import CaseError, Table


#: The optional top-level sections after the geometry, in the order they are parsed: each
#: parser is ``f(Table, partial) -> object`` and sees the sections parsed before it in
#: ``partial["sections"]``.
SECTIONS = (("structure", parse_structure), ("flight", parse_flight), ("flutter", parse_flutter),
            ("approximations", parse_approximations), ("response", parse_response))


@dataclass(frozen=True)
class Case:
    """A validated case file."""

    path: str
    name: str
    source: str
    description: str
    planform: Planform | None
    reference_length_m: float
    control_surfaces: tuple
    grid: GridSpec
    aero: AeroOptions
    modes: tuple
    sections: dict = field(default_factory=dict)
    data: dict = field(default=None, compare=False, repr=False)   # the parsed TOML it was read from

    def replace(self, key: str, value) -> "Case":
        """The case with one key changed and validated again, e.g.
        ``case.replace("structure.pitch_frequency_rad_s", 110.0)`` or ``case.replace("flight.n_speeds", 40)``.

        ``key`` is dotted: table names, then the key; an index selects an entry of an array of
        tables (``"modes.0.name"``). A new key of an existing table is allowed (it is checked like
        any other); ``value`` None removes the key. Raises CaseError as reading the file would.
        It starts from the TOML data the case was read from: changes made with
        ``dataclasses.replace`` are not part of that data and are not carried over.
        """
        import copy

        if self.data is None:
            raise CaseError(self.path, "`replace` needs a case read by load_case or parse_case")
        data = copy.deepcopy(self.data)
        *path, last = key.split(".")
        node = data
        for part in path:
            try:
                node = node[int(part)] if isinstance(node, list) else node.setdefault(part, {})
            except (ValueError, IndexError, AttributeError):
                raise CaseError(self.path, f"`{key}`: no table or array entry {part!r}") from None
        if not isinstance(node, dict):
            raise CaseError(self.path, f"`{key}`: {'.'.join(path)} is not a table")
        if value is None:
            node.pop(last, None)
        else:
            node[last] = value
        return parse_case(data, self.path)

    @property
    def mode_names(self) -> tuple:
        return tuple(m.name for m in self.modes)

    def make_grid(self):
        """The element grid of the case (validated when the case was loaded)."""
        if self.planform is None:
            raise CaseError(self.path, f"`planform` is required for a 3-D element grid "
                                       f"(`aero.model` = {self.aero.model!r} has none)")
        return make_grid(self.planform, self.grid.i_s, self.grid.j_s, self.control_surfaces, self.grid.rule)

    def make_aero_grid(self, counts=None):
        """The grid of the oscillating solver's A(p) (``grid.kind``): conforming quadrilaterals of
        ``grid.aero_i_s`` x ``grid.aero_j_s`` (or ``counts`` = (i_s, j_s)), or Stark's grid."""
        if self.grid.kind == "stark":
            return self.make_grid()
        from aero.conforming import make_conforming_grid

        if self.planform is None:
            self.make_grid()                       # the same error
        i_s, j_s = counts or self.grid.aero_counts
        # A(p) referred to the Stark grid's element area, the reference_area_m2 of every 3-D model
        return make_conforming_grid(self.planform, i_s, j_s, self.control_surfaces,
                                    reference_area=self.make_grid().area)


def _compressible_default(aero, data):
    """A compressible case (``flight.mach`` > 0 or ``flight.matched_point = true``) whose [aero] does
    not name a transfer takes ``aero.transfer`` = "tabulated" (and then ``flutter.method`` = "pk" by
    default): the fits' flutter speeds stray by 0.3-5 % from the k-method on the same A(ik) at
    M >= 0.5, the tabulated A(ik) with p-k to 2e-5 (docs/validation.md §13). The [flight] values are
    validated later; here a non-number counts as incompressible."""
    from dataclasses import replace

    table = data.get("aero") if isinstance(data.get("aero"), dict) else {}
    flight = data.get("flight") if isinstance(data.get("flight"), dict) else {}
    mach = flight.get("mach", 0)
    compressible = (isinstance(mach, (int, float)) and not isinstance(mach, bool) and mach > 0) \
        or flight.get("matched_point") is True
    if not compressible or "transfer" in table or aero.model in TWO_D_MODELS:
        return aero
    return replace(aero, transfer=TABULATED)


def load_case(path) -> Case:
    """Read and validate a case file.

    Raises
    ------
    CaseError
        For a missing, unreadable or non-UTF-8 file, bad TOML, nesting deeper than Python's
        parser can follow, unknown keys, wrong types or values.
    """
    file = str(path)
    data = read_toml(path)
    try:
        return parse_case(data, file)
    except RecursionError:
        raise CaseError(file, "nests arrays or tables too deeply to be read") from None


def read_toml(path) -> dict:
    """The TOML table of a case or study file (``read_case_text``'s size and encoding checks).

    Raises
    ------
    CaseError
        For a missing, unreadable or non-UTF-8 file, bad TOML or nesting deeper than Python's
        parser can follow.
    """
    file = str(path)
    text = read_case_text(path)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(file, f"is not valid TOML: {exc}") from None
    except RecursionError:
        raise CaseError(file, "nests arrays or tables too deeply to be read") from None


#: The largest case file read [bytes]: case files are a few kB; anything this big is not one.
MAX_CASE_BYTES = 16 * 2**20


def read_case_text(path) -> str:
    """The text of a case file: a readable regular file of at most ``MAX_CASE_BYTES``, UTF-8
    (TOML's encoding; a leading byte-order mark is allowed).

    Raises
    ------
    CaseError
        Naming the file and what is wrong with it (missing, a directory or device, no read
        permission, too large, not UTF-8).
    """
    file = str(path)
    try:
        if stat.S_ISDIR(os.stat(path).st_mode):
            raise IsADirectoryError(path)
        # O_NONBLOCK: a FIFO given as the case must not block the open
        with os.fdopen(os.open(path, os.O_RDONLY | os.O_NONBLOCK), "rb") as fh:
            info = os.fstat(fh.fileno())
            if not stat.S_ISREG(info.st_mode):
                raise CaseError(file, "is not a regular file (a case file is a TOML text file)")
            if info.st_size > MAX_CASE_BYTES:
                raise CaseError(file, f"is {info.st_size} bytes; a case file is at most {MAX_CASE_BYTES} bytes")
            raw = fh.read(MAX_CASE_BYTES + 1)
    except FileNotFoundError:
        raise CaseError(file, "file not found") from None
    except IsADirectoryError:
        raise CaseError(file, "is a directory, not a case file") from None
    except PermissionError:
        raise CaseError(file, "cannot be read: permission denied") from None
    except OSError as exc:
        raise CaseError(file, f"cannot be read: {exc.strerror or exc}") from None
    return decode_case_bytes(raw, file)


def decode_case_bytes(raw: bytes, file: str) -> str:
    """UTF-8 text of a case file (TOML is UTF-8); a UTF-8 byte-order mark is dropped."""
    if raw.startswith(b"\xef\xbb\xbf"):
        raw = raw[3:]
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise CaseError(file, "is UTF-16 encoded; TOML case files must be UTF-8 (save it as UTF-8)")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise CaseError(file, f"is not UTF-8 text (byte 0x{raw[exc.start]:02x} on line {line}); "
                              f"TOML case files must be UTF-8") from None


def parse_case(data: dict, file: str = "<case>") -> Case:
    """Validate a parsed case dictionary (see ``load_case``)."""
    top = Table(data, "", file)
    meta = top.table("case", {})
    meta = meta if isinstance(meta, Table) else Table(meta, "case", file)
    name = _plain_name(meta, Path(file).stem)
    source = meta.string("source", "")
    description = meta.string("description", "")
    meta.finish()

    aero = parse_aero(top.table("aero") if top.has("aero") else Table({}, "aero", file))
    if aero.model in TWO_D_MODELS and not top.has("planform"):
        planform, L = None, None  # a 2-D typical section: no planform, L from the structure
        if top.has("control_surfaces"):
            raise CaseError(file, "`control_surfaces` needs a [planform] (the 2-D flap is `structure.flap`)")
    else:
        planform, L = parse_planform(top.table("planform"), file)
    surfaces = tuple(parse_control_surface(t, planform, file) for t in top.tables("control_surfaces", []))
    _check_surface_names([cs.name for cs in surfaces], file)
    grid = parse_grid(top.table("grid", {}) if top.has("grid") else Table({}, "grid", file))
    modes = tuple(parse_mode(t, surfaces, file) for t in top.tables("modes", []))
    names = [m.name for m in modes]
    if len(set(names)) != len(names):
        raise CaseError(file, f"`modes.name` must be unique, got {names}")
    aero = resolve_correlation_T(aero, planform, modes, file, grid, surfaces)   # T = "correlation": a number
    aero = _compressible_default(aero, data)
    partial = dict(file=file, planform=planform, reference_length_m=L, modes=modes,
                   control_surfaces=surfaces, grid=grid, aero=aero)
    sections = {}
    partial["sections"] = sections  # the tables parsed so far (in SECTIONS order)
    for key, parser in SECTIONS:
        if top.has(key):
            sections[key] = parser(top.table(key), partial)
        elif key == "flutter" and aero.transfer == TABULATED and "flight" in sections:
            sections[key] = parser(Table({}, "flutter", file), partial)   # its default method: p-k
    top.finish()
    if not modes and "structure" not in sections:
        raise CaseError(file, "`modes` is required (or a [structure] that supplies the mode shapes)")
    if L is None:
        L = sections["structure"].reference_length_m if "structure" in sections else 1.0
    case = Case(path=file, name=name, source=source, description=description, planform=planform,
                reference_length_m=L, control_surfaces=surfaces, grid=grid, aero=aero, modes=modes,
                sections=sections, data=data)
    if planform is not None:
        _check_grid_size(grid, file)
        try:
            case.make_grid()
        except GridError as exc:
            raise CaseError(file, str(exc)) from None
        if grid.kind == "conforming":
            try:
                case.make_aero_grid()
            except GridError as exc:
                raise CaseError(file, _aero_fields(str(exc), grid)) from None
    return case




def _aero_fields(message: str, grid) -> str:
    """A conforming-grid error names `grid.i_s`/`grid.j_s`; the counts it was built with are
    `grid.aero_i_s`/`grid.aero_j_s` when those are given (`aero_j_s = 1` was reported as
    "`grid.j_s` = 1 is fewer than ...", with j_s = 20 in the file)."""
    for count, given in (("i_s", grid.aero_i_s), ("j_s", grid.aero_j_s)):
        if given is not None:
            message = message.replace(f"`grid.{count}`", f"`grid.aero_{count}`")
    return message


def _check_surface_names(names: list, file: str) -> None:
    """Control-surface names are mode regions beside "wing" (checked before the modes, which
    otherwise reported `modes[4].region` must be one of 'wing', 'wing')."""
    if "wing" in names:
        raise CaseError(file, f"`control_surfaces[{names.index('wing')}].name` must not be 'wing' "
                              "(the region of the wing itself)")
    if len(set(names)) != len(names):
        raise CaseError(file, f"`control_surfaces.name` must not repeat a surface, got {names}")


#: Most elements (i_s x j_s) a grid may ask for: the wing matrix alone takes 8 N^2 bytes, 8 TB at
#: this bound; the resource estimate (docs/limits.md) refuses far smaller grids on most machines.
MAX_GRID_ELEMENTS = 10**6


def _check_grid_size(grid: GridSpec, file: str) -> None:
    if grid.i_s * grid.j_s > MAX_GRID_ELEMENTS:
        raise CaseError(file, f"`grid.i_s` x `grid.j_s` = {grid.i_s * grid.j_s} must be <= {MAX_GRID_ELEMENTS} "
                              f"(the wing matrix alone would need {8e-12 * (grid.i_s * grid.j_s) ** 2:.3g} TB)")
    i_s, j_s = grid.aero_counts
    if i_s * j_s > MAX_GRID_ELEMENTS:
        raise CaseError(file, f"`grid.aero_i_s` x `grid.aero_j_s` = {i_s * j_s} must be <= {MAX_GRID_ELEMENTS} "
                              f"(the wing matrix alone would need {8e-12 * (i_s * j_s) ** 2:.3g} TB)")


def _plain_name(meta: Table, default: str) -> str:
    """``case.name``: a plain file name (it names the output folder out/<name>)."""
    name = meta.string("name", default)
    if (not name or name in (".", "..") or "/" in name or "\\" in name or "\0" in name
            or any(ord(c) < 32 for c in name) or len(name.encode("utf-8", "surrogateescape")) > 200):
        raise meta.error("name", f"must be a plain file name (no '/', '\\', control characters or NUL; "
                                 f"not '.' or '..'; at most 200 bytes), got {name!r}")
    return name
