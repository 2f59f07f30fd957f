"""Time responses by Laplace inversion (docs/response.md).

* ``inversion``: ``response``, the inversion methods (Bromwich line, residues + contour, rational
  residues, state space, time marching), ``ResponseResult``;
* ``contours``: the inversion contours (parabola, hyperbola, Talbot) and their parameters;
* ``inputs``: excitations (gusts, flap motions, initial conditions);
* ``march``: time marching with the indicial or rational aerodynamics.

The public names are those of the modules' ``__all__``, loaded on first use (``flutter._exports``).
"""
from flutter._exports import lazy_package

__getattr__, __dir__ = lazy_package(__name__, ("contours", "inputs", "inversion", "march"))
