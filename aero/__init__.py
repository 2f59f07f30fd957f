"""Dimensionless unsteady aerodynamics of thin wings in incompressible flow (Stark 1984).

Units are Stark's: lengths by the root semichord L, time by L/U, the Laplace variable p by U/L,
pressures by the dynamic pressure. Modules (equations in docs/methods.md, docs/transfer.md,
docs/theodorsen.md, docs/oscillating.md):

* ``grid``: planforms with an unswept trailing edge, control surfaces, Stark's element grid;
* ``modes``: mode shapes h_n(x, eta) and their values on a grid;
* ``kernel``: doublet-element influence coefficients in closed form;
* ``indicial``: the time-marching solver -> ``IndicialResult`` (K(t), K(inf), C(0), D, T);
* ``oscillating``: the frequency-domain solver on the same grid;
* ``theodorsen``: F_k = e^z E_k(z), the generalized Theodorsen function, C(k), Wagner;
* ``transfer``: A(p) of Eq. 34 (``AeroModel``), exact 2-D models, the ``TransferModel`` contract;
* ``correlation``: T of one planform, and the shipped correlation T(A, tau) (``aero/data``);
* ``plots``: the paper's figures.

``aero`` never imports ``structures`` or ``flutter``.
"""
import importlib
from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("flutter-analysis")
except PackageNotFoundError:  # a source tree that is not installed
    __version__ = "0.0.0+unknown"

#: Public names -> the module that defines them, imported on first access (PEP 562): ``import
#: aero`` (the CLI reads ``aero.__version__``) loads no solver and no scipy (benchmarks/imports.py).
_API = {**dict.fromkeys(("ControlSurface", "GridError", "Planform", "make_grid"), "aero.grid"),
        **dict.fromkeys(("IndicialResult", "solve_indicial", "solve_steady"), "aero.indicial"),
        **dict.fromkeys(("ModeError", "PolynomialMode", "TabulatedMode", "stark_modes"), "aero.modes"),
        "oscillating_transfer": "aero.oscillating",
        **dict.fromkeys(("F", "generalized_theodorsen", "wagner"), "aero.theodorsen"),  # C(k): aero.theodorsen.theodorsen
        **dict.fromkeys(("AeroModel", "TheodorsenModel", "TransferModel", "typical_section_model"), "aero.transfer")}

__all__ = ["Planform", "ControlSurface", "GridError", "make_grid", "PolynomialMode", "TabulatedMode",
           "ModeError", "stark_modes", "solve_indicial", "solve_steady", "IndicialResult",
           "oscillating_transfer", "F", "generalized_theodorsen", "wagner", "AeroModel",
           "TheodorsenModel", "TransferModel", "typical_section_model", "__version__"]


def __getattr__(name):
    if name in _API:
        return getattr(importlib.import_module(_API[name]), name)
    if not name.startswith("__"):  # a sub-module (``aero.indicial`` after ``import aero``)
        try:
            return importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":
                raise
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted([*globals(), *_API])
