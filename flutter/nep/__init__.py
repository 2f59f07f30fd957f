"""Generic nonlinear eigenvalue problems T(s) v = 0: contour integrals, counts, Newton.

This package knows nothing of aerodynamics, structures or flutter; it is usable on its own.

The problem contract
--------------------
A *problem* is an instance of a subclass of ``NEPProblem`` with

    n        : int, the matrix size
    T(s)     : s complex, any shape (...) -> ndarray (..., n, n), meromorphic inside the contours used
    dT(s)    : dT/ds, same shapes
    poles()  : (s_j (J,) complex, ranks (J,) int): the poles of T, each with the order of the pole
               of det T there (for a simple pole of T the rank of its residue); ``NEPProblem``'s
               default declares none

The solvers and ``winding_number`` call ``problem.poles()``; a wrapper of a problem (a change of
variable, a sub-block, a scaling) declares the poles of the T it returns. The count rule is

    winding number of det T along a contour = zeros inside - Σ ranks of the poles inside.

(``MatrixFunctionProblem`` wraps two callables and optional poles; ``PolynomialProblem`` holds
the coefficients of a matrix polynomial.)  A *contour* is a closed curve with ``point(theta)``, ``nodes(N)``,
``inside(z)`` and ``distance_ratio(z)`` (``Circle``, ``Ellipse``).

What it gives
-------------
* ``solve(problem, contour, method=...)`` with ``SOLVERS`` = ``"beyn"`` (Beyn's contour method
  with higher moments and an SVD rank test, refined by bordered Newton), ``"newton"`` (Newton
  from start points), ``"linearize"`` (companion linearization of a polynomial problem): each
  returns an ``NEPResult`` with the eigenvalues inside, right and left vectors, residuals,
  convergence flags, the argument-principle count and ``ok``;
* ``winding_number``: the change of arg det T(s) along a contour (zeros minus poles inside),
  ``WindingCount.zeros`` the zeros; ``poles_inside(problem, contour)`` the Σ rank inside;
* ``newton``/``newton_many``: bordered Newton on one or a batch of eigenpairs, residuals
  ``relative_residual`` = ||T(λ)v|| / ((||T(λ)|| + |λ| ||T'(λ)||) ||v||), which does not
  degenerate for n = 1;
  ``eigenvalue_derivative``: dλ/dp = -wᴴ(∂T/∂p)v / (wᴴ T'(λ) v).

The equations are in docs/nep.md.
"""
import importlib

#: Public names -> the module that defines them, imported on first access (PEP 562): the
#: contours and problems do without scipy, which only the solvers of ``core`` load.
_API = {**dict.fromkeys(("NewtonBatch", "NewtonResult", "eigenvalue_derivative", "left_vectors", "newton",
                         "newton_many", "relative_residual"), "flutter.nep.bordered"),
        **dict.fromkeys(("Circle", "ContourError", "Ellipse", "WindingCount", "winding_number"), "flutter.nep.contours"),
        **dict.fromkeys(("NEPProblem", "no_poles", "poles_inside"), "flutter.nep.problem"),
        **dict.fromkeys(("DEFAULT_TOL", "SOLVERS", "MatrixFunctionProblem", "NEPResult", "PolynomialProblem", "beyn",
                         "default_starts", "linearize", "newton_solver", "solve"), "flutter.nep.core")}

__all__ = ["NEPProblem", "no_poles", "poles_inside", "MatrixFunctionProblem", "PolynomialProblem", "NEPResult", "SOLVERS", "solve",
           "beyn", "newton_solver", "linearize", "default_starts", "DEFAULT_TOL", "Circle", "Ellipse",
           "ContourError", "WindingCount", "winding_number", "newton", "newton_many", "NewtonResult",
           "NewtonBatch", "eigenvalue_derivative", "relative_residual", "left_vectors"]


def __getattr__(name):
    if name in _API:
        return getattr(importlib.import_module(_API[name]), name)
    if not name.startswith("__"):  # a sub-module (``flutter.nep.core`` after ``import flutter.nep``)
        try:
            return importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":
                raise
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted([*globals(), *_API])
