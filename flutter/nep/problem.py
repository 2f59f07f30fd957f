"""The problem contract of ``flutter.nep``: ``NEPProblem``, the base of every problem.

A problem is T(s), an n x n matrix function, meromorphic inside the contours used:

    n        : int, the matrix size
    T(s)     : s complex, any shape (...) -> ndarray (..., n, n)
    dT(s)    : dT/ds, same shapes
    poles()  : (s_j (J,) complex, ranks (J,) int), the poles of T with the order of the pole of
               det T at each: for a simple pole of T the rank of its residue. Default: none.

The argument principle then reads, for a contour C,

    winding number of det T along C = zeros inside - sum of ranks of the poles inside,

so the solvers and the counts call ``problem.poles()`` (there is no fallback for a problem that
does not declare them: every problem derives from ``NEPProblem``, and every wrapper of a problem
declares the poles of what it returns, mapped and restricted as it maps and restricts T).
"""
from __future__ import annotations

import numpy as np

__all__ = ["NEPProblem", "no_poles", "poles_inside"]


def no_poles():
    """The empty pole declaration: (complex (0,), int (0,))."""
    return np.zeros(0, complex), np.zeros(0, int)


class NEPProblem:
    """Base class of the problems of ``flutter.nep`` (module docstring).

    Subclasses give ``n``, ``T(s)`` and ``dT(s)``; ``poles()`` defaults to none (T analytic).
    """

    def T(self, s):  # pragma: no cover - abstract
        raise NotImplementedError(f"{type(self).__name__} must define T(s)")

    def dT(self, s):  # pragma: no cover - abstract
        raise NotImplementedError(f"{type(self).__name__} must define dT(s)")

    def poles(self):
        """Poles of T and the orders of det T's poles there (rank of the residue): none."""
        return no_poles()


def poles_inside(problem, contour) -> int:
    """Sum of the declared ranks of ``problem.poles()`` strictly inside ``contour``."""
    s, ranks = problem.poles()
    s, ranks = np.asarray(s, complex), np.asarray(ranks, int)
    if s.size == 0:
        return 0
    return int(np.sum(ranks[contour.contains(s)]))
