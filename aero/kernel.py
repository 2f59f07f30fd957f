"""Doublet-element influence coefficients in closed form (Stark Eqs. 16-21).

For a unit potential jump on the rectangle [a1, a2] x [b1, b2] (coordinates relative to the
collocation point), the finite part of Eq. 17 is

    K = -(1/4 pi) [[ R/(x y) ]],   R = sqrt(x^2 + y^2),
    [[f]] = f(a2, b2) - f(a1, b2) - f(a2, b1) + f(a1, b1),

obtained with Laplace's equation, d^2/dz^2 (1/R) = -(d^2/dx^2 + d^2/dy^2)(1/R), and two
integrations. A strip running to x = +inf replaces f(a2, y) by its limit 1/y. The self term is
-(1/pi) sqrt(dx^2 + dy^2)/(dx dy).

Everything depends only on integer index offsets: K(i, j) with a_{2,1} = (2i +- 1) dx and
b_{2,1} = (2j +- 1) dy (Eqs. 19-20). K(i, j) = K(-i, j) = K(i, -j), which makes the wing matrix
W (Eq. 16) symmetric. Units: K is a normal velocity [U] per unit potential jump [U L] per [L].
"""
from __future__ import annotations

import numpy as np


def _corner(x, y):
    """R/(x y) at rectangle corners; x = +inf gives 1/y."""
    with np.errstate(invalid="ignore"):
        finite = np.sqrt(x * x + y * y) / (x * y)
    return np.where(np.isposinf(x), 1.0 / y, finite)


def rectangle_influence(a1, a2, b1, b2):
    """Normal velocity at the origin induced by a unit doublet on [a1, a2] x [b1, b2] (Eq. 17).

    Parameters
    ----------
    a1, a2, b1, b2 : array_like
        Rectangle bounds [L] relative to the collocation point; a2 may be +inf. No corner may
        lie on the axes x = 0 or y = 0 (Stark's grid never puts one there).

    Returns
    -------
    ndarray
        K, broadcast shape of the inputs.
    """
    a1, a2, b1, b2 = (np.asarray(v, float) for v in (a1, a2, b1, b2))
    box = _corner(a2, b2) - _corner(a1, b2) - _corner(a2, b1) + _corner(a1, b1)
    return -box / (4.0 * np.pi)


def offset_kernel(di, dj, dx: float, dy: float):
    """K(i, j) of Eqs. 17-20 for integer offsets (element minus collocation point).

    Parameters
    ----------
    di, dj : array_like of int
        Column and strip offsets.
    dx, dy : float
        Element half length and half width [L].

    Returns
    -------
    ndarray, broadcast shape of di, dj.
    """
    di = np.asarray(di, float)
    dj = np.asarray(dj, float)
    return rectangle_influence((2 * di - 1) * dx, (2 * di + 1) * dx, (2 * dj - 1) * dy, (2 * dj + 1) * dy)


def semi_infinite_kernel(di, dj, dx: float, dy: float):
    """Influence of a strip from the upstream edge of column offset ``di`` to x = +inf."""
    di = np.asarray(di, float)
    dj = np.asarray(dj, float)
    return rectangle_influence((2 * di - 1) * dx, np.inf, (2 * dj - 1) * dy, (2 * dj + 1) * dy)


def kernel_table(max_di: int, max_dj: int, dx: float, dy: float) -> np.ndarray:
    """K(i, j) for 0 <= i <= max_di, 0 <= j <= max_dj (use |offsets|: K is even in both).

    Returns
    -------
    ndarray, shape (max_di + 1, max_dj + 1)
    """
    i = np.arange(max_di + 1)[:, None]
    j = np.arange(max_dj + 1)[None, :]
    return offset_kernel(i, j, dx, dy)


#: Bytes of the index and gather temporaries per row block of ``wing_matrix`` (about 6 arrays of
#: block x N words each): the assembly's peak is the N x N result plus about this much.
WING_BLOCK_BYTES = 8 * 2**20


def wing_matrix(grid, symmetry: int = 1, block_rows: int | None = None) -> np.ndarray:
    """The wing matrix W of Eq. 16, rows = collocation elements, columns = doublet elements.

    W[e, e'] = K(col' - col, strip' - strip) + s K(col' - col, strip' + strip + 1) with
    0-based strips (Stark's nu + j - 1 with 1-based ones) and s = ``symmetry`` (Eq. 21).

    The matrix is assembled in blocks of ``block_rows`` rows (default: as many as fit in
    ``WING_BLOCK_BYTES`` of temporaries), so the peak memory is one N x N float64 array plus a
    block's index arrays instead of several N x N temporaries; every entry is the same
    elementwise expression as a one-shot assembly.

    Returns
    -------
    ndarray, shape (N, N), symmetric.
    """
    _check_symmetry(symmetry)
    table = kernel_table(grid.n_cols - 1, 2 * grid.j_s, grid.dx, grid.dy)
    col, strip = np.asarray(grid.col), np.asarray(grid.strip)
    n = col.size
    if block_rows is None:
        block_rows = max(1, WING_BLOCK_BYTES // (6 * 8 * max(n, 1)))
    if isinstance(block_rows, bool) or not isinstance(block_rows, (int, np.integer)) or block_rows < 1:
        raise ValueError(f"`block_rows` must be a positive integer, got {block_rows!r}")
    W = np.empty((n, n))
    for start in range(0, n, block_rows):
        rows = slice(start, min(start + block_rows, n))
        di = np.abs(col[None, :] - col[rows, None])
        dj = np.abs(strip[None, :] - strip[rows, None])
        dj_image = strip[None, :] + strip[rows, None] + 1
        np.add(table[di, dj], symmetry * table[di, dj_image], out=W[rows])
    return W


def wake_kernels(grid, n_offsets: int, symmetry: int = 1) -> np.ndarray:
    """Influence of one wake element on the collocation points, by column offset.

    H[d, j, nu] is the normal velocity at a point of strip j induced by a unit doublet in wake
    strip nu, d columns downstream of the point (d >= 0; only d >= 1 is used by the wake).

    Returns
    -------
    ndarray, shape (n_offsets, j_s, j_s)
    """
    _check_symmetry(symmetry)
    table = kernel_table(n_offsets - 1, 2 * grid.j_s, grid.dx, grid.dy)   # K is even in the strip offset
    j = np.arange(grid.j_s)[:, None]
    nu = np.arange(grid.j_s)[None, :]
    return table[:, np.abs(nu - j)] + symmetry * table[:, nu + j + 1]


def steady_wake_matrix(grid, symmetry: int = 1) -> np.ndarray:
    """Influence of the semi-infinite steady wake strips on the collocation points.

    Strip nu carries its trailing-edge value from x_{i_s + 1} to +inf.

    Returns
    -------
    ndarray, shape (N, j_s): column nu multiplies the trailing-edge value of strip nu.
    """
    _check_symmetry(symmetry)
    d = (grid.n_cols - grid.col)[:, None]
    nu = np.arange(grid.j_s)[None, :]
    j = grid.strip[:, None]
    return (semi_infinite_kernel(d, nu - j, grid.dx, grid.dy)
            + symmetry * semi_infinite_kernel(d, nu + j + 1, grid.dx, grid.dy))


def _check_symmetry(symmetry):
    if symmetry not in (1, -1):
        raise ValueError(f"`symmetry` must be +1 (symmetric) or -1 (antisymmetric), got {symmetry!r}")
