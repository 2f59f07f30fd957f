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
from importlib.metadata import PackageNotFoundError, version as _version

from .grid import ControlSurface, GridError, Planform, make_grid
from .indicial import IndicialResult, solve_indicial, solve_steady
from .modes import ModeError, PolynomialMode, TabulatedMode, stark_modes
from .oscillating import oscillating_transfer
from .theodorsen import F, generalized_theodorsen, wagner  # (C(k) is aero.theodorsen.theodorsen)
from .transfer import AeroModel, TheodorsenModel, TransferModel, typical_section_model

try:
    __version__ = _version("flutter-analysis")
except PackageNotFoundError:  # a source tree that is not installed
    __version__ = "0.0.0+unknown"

__all__ = ["Planform", "ControlSurface", "GridError", "make_grid", "PolynomialMode", "TabulatedMode",
           "ModeError", "stark_modes", "solve_indicial", "solve_steady", "IndicialResult",
           "oscillating_transfer", "F", "generalized_theodorsen", "wagner", "AeroModel",
           "TheodorsenModel", "TransferModel", "typical_section_model", "__version__"]
