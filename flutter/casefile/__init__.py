"""Case files: TOML in, a frozen ``Case`` out, every field validated at the boundary.

One module per section, composed explicitly by ``loader``:

* ``aero``: ``[aero]`` -> ``AeroOptions``;
* ``geometry``: ``[planform]``, ``[[control_surfaces]]``, ``[grid]``, ``[[modes]]``;
* ``structure``: ``[structure]`` -> ``StructureSection`` (its ``modal_model()``);
* ``flight``: ``[flight]`` -> ``FlightConditions``;
* ``flutter``: ``[flutter]`` -> ``flutter.options.FlutterOptions``;
* ``approximations``: ``[approximations]`` -> ``ApproximationOptions`` (rational fits of A(p));
* ``validate``: ``Table`` (typed access that names the field) and ``CaseError``.

Every key is documented in docs/cases.md. A ``CaseError`` is a ValueError whose one-line message
names the file, the field and the rule.
"""
from .aero import AERO_MODELS, TWO_D_MODELS, AeroOptions
from .approximations import ApproximationOptions
from .flight import FlightConditions
from .geometry import GridSpec
from .loader import SECTIONS, Case, load_case, parse_case
from .structure import STRUCTURE_KINDS, StructureSection
from .validate import CaseError, Table

__all__ = ["load_case", "parse_case", "Case", "CaseError", "Table", "AeroOptions", "GridSpec",
           "FlightConditions", "StructureSection", "ApproximationOptions", "AERO_MODELS", "TWO_D_MODELS", "STRUCTURE_KINDS", "SECTIONS"]
