"""The indicial solver's linear algebra and fits: T fitted only
on the significant pairs, the Woodbury steady solve, the row-block wing matrix."""
import numpy as np
import pytest

from aero import indicial, kernel
from aero.grid import ControlSurface, Planform, make_grid
from aero.indicial import (_significant, _steady, fit_amplitude_and_time, fit_characteristic_time,
                           solve_indicial_schemes)
from aero.modes import mode_arrays, stark_modes


def small_grid(i_s=12, j_s=10, rule="leading_edge"):
    pf = Planform.from_aspect_ratio(2.4, 0.17, "cropped_delta")
    return make_grid(pf, i_s, j_s, [ControlSurface("flap", 20 / 81, 52 / 81, 1.75)], rule=rule)


@pytest.fixture(scope="module", params=[1, -1], ids=["symmetric", "antisymmetric"])
def schemes(request):
    grid = small_grid()
    return grid, request.param, solve_indicial_schemes(grid, stark_modes(), 40, request.param)


def test_T_fitted_on_the_significant_pairs_equals_the_full_fit(schemes):
    """The fit on all (2, nm, nm) pairs, masked afterwards (the former code), gives the same T on the
    significant pairs; the others are NaN. Some pairs are insignificant (the Eq. 29 zeros)."""
    _, _, results = schemes
    r = results["stark"]
    c0 = r.K_inf - r.K[..., 0]
    sig = _significant(c0)
    assert sig.any() and not sig.all()
    norm = np.where(sig[..., None], (r.K_inf[..., None] - r.K) / np.where(sig, c0, 1.0)[..., None], 1.0)
    full = np.where(sig, fit_characteristic_time(r.t - r.t[0], norm, r.exponent), np.nan)
    np.testing.assert_array_equal(r.T_pairs, full)
    assert np.array_equal(np.isnan(r.T_pairs), ~sig)

    c = results["continuous"]
    C = c.K_inf[..., None] - c.K
    sig = _significant(C[..., 0])
    _, T_all = fit_amplitude_and_time(c.t, C, c.exponent, on_failure="nan")
    full = np.where(sig, T_all, np.nan)
    np.testing.assert_array_equal(c.T_pairs, full)
    np.testing.assert_array_equal(c.T_failed, sig & np.isnan(T_all))


def test_woodbury_steady_solve_equals_the_dense_solve(schemes):
    """K(inf) from the LU of W and the rank-j_s update equals a dense solve with the steady matrix
    W_s = W + S E^T to 1e-12, and the reported residual is the true one of W_s."""
    grid, symmetry, results = schemes
    modes = stark_modes()
    w, g, g_up = mode_arrays(grid, modes)
    W = kernel.wing_matrix(grid, symmetry)
    W_s = W.copy()
    W_s[:, grid.trailing_edge] += kernel.steady_wake_matrix(grid, symmetry)
    dense = -((g - g_up).T @ np.linalg.solve(W_s, w)) / grid.dx
    K_inf, residual = _steady(grid, W, w, g - g_up, symmetry)
    assert np.max(np.abs(K_inf - dense)) <= 1e-12 * np.max(np.abs(dense))
    nm = len(modes)
    np.testing.assert_allclose(results["stark"].K_inf, np.stack([K_inf[:, :nm], K_inf[:, nm:]]), rtol=0, atol=1e-14)

    # the reported residual is W_s's (formed here), at round-off level like the dense solve's
    x = np.linalg.solve(W_s, w)
    dense_residual = indicial._relative_residual(W_s, x, w)
    assert 0 < residual < max(1e-14, 20 * dense_residual)
    for r in results.values():
        assert r.residuals["steady_solve"] == residual
    # ... computed without W_s: the same number as with it, for any x
    rng = np.random.default_rng(1)
    x = x + 1e-3 * rng.standard_normal(x.shape)
    S = kernel.steady_wake_matrix(grid, symmetry)
    assert indicial._low_rank_residual(W, S, grid.trailing_edge, x, w) == pytest.approx(
        indicial._relative_residual(W_s, x, w), rel=1e-12)


def test_woodbury_residual_sees_a_wrong_solution():
    """The steady residual measures W_s, not W: the initial solution W^-1 w has a large one."""
    grid = small_grid(8, 6, rule="trailing_edge")
    w, _, _ = mode_arrays(grid, stark_modes())
    W = kernel.wing_matrix(grid)
    W_s = W.copy()
    W_s[:, grid.trailing_edge] += kernel.steady_wake_matrix(grid)
    x0 = np.linalg.solve(W, w)
    assert indicial._relative_residual(W, x0, w) < 1e-14
    assert indicial._relative_residual(W_s, x0, w) > 1e-6


@pytest.mark.parametrize("symmetry", [1, -1])
@pytest.mark.parametrize("block_rows", [1, 7, 30, 10_000])
def test_row_block_wing_matrix_equals_the_one_shot_assembly(symmetry, block_rows):
    grid = small_grid(16, 12, rule="trailing_edge")
    table = kernel.kernel_table(grid.n_cols - 1, 2 * grid.j_s, grid.dx, grid.dy)
    di = np.abs(grid.col[None, :] - grid.col[:, None])
    dj = np.abs(grid.strip[None, :] - grid.strip[:, None])
    one_shot = table[di, dj] + symmetry * table[di, grid.strip[None, :] + grid.strip[:, None] + 1]
    assert grid.n_elements > 2 * 30                      # several blocks for every block size below N
    W = kernel.wing_matrix(grid, symmetry, block_rows=block_rows)
    assert W.shape == one_shot.shape
    assert np.max(np.abs(W - one_shot)) <= 1e-13 * np.max(np.abs(one_shot))
    np.testing.assert_array_equal(W, W.T)


def test_row_block_default_and_bad_block_size():
    grid = small_grid(6, 5, rule="trailing_edge")
    np.testing.assert_array_equal(kernel.wing_matrix(grid), kernel.wing_matrix(grid, block_rows=3))
    for bad in (0, -2, 2.5, True):
        with pytest.raises(ValueError, match="block_rows"):
            kernel.wing_matrix(grid, block_rows=bad)


def test_norm1_in_blocks_is_numpys():
    A = np.random.default_rng(0).standard_normal((300, 200))
    assert indicial._norm1(A) == pytest.approx(np.linalg.norm(A, 1), rel=1e-14)
    assert indicial._column_abs_sums(A, block_bytes=8 * 200 * 7) == pytest.approx(np.abs(A).sum(axis=0), rel=1e-14)
