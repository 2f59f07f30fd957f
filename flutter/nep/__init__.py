"""Generic nonlinear eigenvalue problems T(s) v = 0: contour integrals, counts, Newton.

This package knows nothing of aerodynamics, structures or flutter; it is usable on its own.

The problem contract
--------------------
A *problem* is any object with

    n       : int, the matrix size
    T(s)    : s complex, any shape (...) -> ndarray (..., n, n), analytic inside the contours used
    dT(s)   : dT/ds, same shapes

(``MatrixFunctionProblem`` wraps two callables; ``PolynomialProblem`` holds the coefficients of
a matrix polynomial.)  A *contour* is a closed curve with ``point(theta)``, ``nodes(N)``,
``inside(z)`` and ``distance_ratio(z)`` (``Circle``, ``Ellipse``).

What it gives
-------------
* ``solve(problem, contour, method=...)`` with ``SOLVERS`` = ``"beyn"`` (Beyn's contour method
  with higher moments and an SVD rank test, refined by bordered Newton), ``"newton"`` (Newton
  from start points), ``"linearize"`` (companion linearization of a polynomial problem): each
  returns an ``NEPResult`` with the eigenvalues inside, right and left vectors, residuals,
  convergence flags, the argument-principle count and ``ok``;
* ``winding_number``: the change of arg det T(s) along a contour (zeros minus poles inside);
* ``newton``/``newton_many``: bordered Newton on one or a batch of eigenpairs;
  ``eigenvalue_derivative``: dλ/dp = -wᴴ(∂T/∂p)v / (wᴴ T'(λ) v).

The equations are in docs/nep.md.
"""
from .bordered import (NewtonBatch, NewtonResult, eigenvalue_derivative, left_vectors, newton, newton_many,
                       relative_residual)
from .contours import Circle, ContourError, Ellipse, WindingCount, winding_number
from .core import (DEFAULT_TOL, SOLVERS, MatrixFunctionProblem, NEPResult, PolynomialProblem, beyn,
                   default_starts, linearize, newton_solver, solve)

__all__ = ["MatrixFunctionProblem", "PolynomialProblem", "NEPResult", "SOLVERS", "solve",
           "beyn", "newton_solver", "linearize", "default_starts", "DEFAULT_TOL", "Circle", "Ellipse",
           "ContourError", "WindingCount", "winding_number", "newton", "newton_many", "NewtonResult",
           "NewtonBatch", "eigenvalue_derivative", "relative_residual", "left_vectors"]
