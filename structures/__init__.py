"""Modal mass, stiffness and damping for the mode shapes the aerodynamics use.

* ``structures.modal``: ``ModalModel`` (M, K, C, names, shapes), checks, natural modes, damping;
* ``structures.typical_section``: 2-D pitch-plunge(-flap) section;
* ``structures.plate``: Rayleigh-Ritz Kirchhoff plate over a planform, support and hinge springs;
* ``structures.beam``: cantilever bending-torsion beam elements and their modes as aero shapes;
* ``structures.fe_modes``, ``structures.splines``: FE modes of a neutral modal file, splined onto the grid;
* ``structures.nastran``: NASTRAN f06 + bdf normal modes (numpy only); ``structures.nastran_op2``: op2
  through pyNastran (the optional extra ``[nastran]``);
* ``structures.plots``: mode-shape figures.

See docs/structures.md for the equations and sign conventions. ``structures`` uses
``aero.grid`` and ``aero.modes`` for the planform and the shapes it integrates, nothing else of
``aero``, and never imports ``flutter``.
"""
from .beam import Beam, BeamWing
from .modal import ModalModel, StructureError
from .plate import HingeSpring, Plate, Support
from .typical_section import Flap, TypicalSection

__all__ = ["ModalModel", "StructureError", "TypicalSection", "Flap", "Plate", "Support", "HingeSpring",
           "Beam", "BeamWing"]
