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
from flutter._exports import lazy_names

#: Public names -> the module that defines them, imported on first access (PEP 562): ``CaseError``
#: and ``Table`` (``validate``) load no aerodynamics, structures or scipy (benchmarks/imports.py).
_API = {**dict.fromkeys(("AERO_MODELS", "TWO_D_MODELS", "AeroOptions"), "flutter.casefile.aero"),
        "ApproximationOptions": "flutter.casefile.approximations",
        "FlightConditions": "flutter.casefile.flight",
        "GridSpec": "flutter.casefile.geometry",
        **dict.fromkeys(("SECTIONS", "Case", "load_case", "parse_case"), "flutter.casefile.loader"),
        **dict.fromkeys(("STRUCTURE_KINDS", "StructureSection"), "flutter.casefile.structure"),
        **dict.fromkeys(("CaseError", "Table"), "flutter.casefile.validate")}

__all__ = ["load_case", "parse_case", "Case", "CaseError", "Table", "AeroOptions", "GridSpec",
           "FlightConditions", "StructureSection", "ApproximationOptions", "AERO_MODELS", "TWO_D_MODELS", "STRUCTURE_KINDS", "SECTIONS"]

__getattr__, __dir__ = lazy_names(__name__, _API)
