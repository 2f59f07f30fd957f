"""Planforms and Stark's element grid (Eqs. 12-13 and the placement rules of the paper)."""
import numpy as np
import pytest

from aero.grid import ControlSurface, GridError, Planform, make_grid


def cropped_delta():
    return Planform.from_aspect_ratio(2.4, 0.17, kind="cropped_delta")


def test_cropped_delta_grid_matches_the_paper():
    # Stark: A = 2.4, tau = 0.17 -> b = 1.404; i_s = 24, j_s = 20; 290 elements (docs/methods.md §2).
    pf = cropped_delta()
    assert pf.semispan == pytest.approx(1.404, rel=1e-12)
    g = make_grid(pf, 24, 20)
    assert g.n_elements == 290
    assert g.dy == pytest.approx(pf.semispan / 40.5, rel=1e-12)
    # The paper's dx = 2/49; our general leading-edge rule differs by 1e-4 relative.
    assert g.dx == pytest.approx(2 / 49, rel=2e-4)
    # Staircase: strip j (1-based) holds columns j ... i_s.
    np.testing.assert_array_equal(g.first_col, np.arange(20))


def test_placement_rules_hold_for_swept_and_unswept_planforms():
    for pf, i_s, j_s in [(cropped_delta(), 24, 20), (Planform.from_aspect_ratio(3.0, 1.0), 10, 12),
                         (Planform.from_aspect_ratio(4.0, 0.5), 16, 10), (Planform.from_aspect_ratio(2.0, 0.0, "delta"), 20, 10)]:
        g = make_grid(pf, i_s, j_s)
        assert g.x_edges[-1] == pytest.approx(2 + g.dx / 2, rel=1e-13)          # trailing-edge line dx/2 behind x = 2
        assert g.y_edges[-1] == pytest.approx(pf.semispan - g.dy / 2, rel=1e-13)  # tip line dy/2 inboard
        Y = g.y_edges[:-1] + g.dy
        offset = g.x_edges[g.first_col] - pf.x_le(Y)                          # upstream edge of LE element
        assert offset[0] == pytest.approx(g.dx / 2, rel=1e-12)
        assert np.all(np.abs(offset - g.dx / 2) <= g.dx + 1e-12)               # nearest column to the rule
        assert np.all(pf.contains(g.X, g.Y))


def test_rectangular_grid_has_dx_one_over_is():
    # docs/methods.md §2: unswept leading edge at x = 0 gives dx = 1/i_s and x_i = (2i - 3/2) dx.
    g = make_grid(Planform.from_aspect_ratio(3.0, 1.0), 12, 6)
    assert g.dx == pytest.approx(1 / 12, rel=1e-13)
    i = np.arange(1, 14)
    np.testing.assert_allclose(g.x_edges, (2 * i - 1.5) * g.dx, rtol=1e-13)
    assert g.n_elements == 12 * 6


def test_flap_elements_are_the_three_the_paper_names():
    cs = ControlSurface("flap", 20 / 81, 52 / 81, 1.75)
    g = make_grid(cropped_delta(), 24, 20, [cs])
    flap = g.surfaces["flap"]
    assert set(g.col[flap] + 1) == {22, 23, 24}          # 1-based columns i = 22 ... 24
    assert set(g.strip[flap] + 1) == set(range(6, 14))    # strips j = 6 ... 13
    assert flap.sum() == 24


def test_from_chords_gives_reference_length_and_taper():
    pf, L = Planform.from_chords(semispan=6.096, root_chord=1.8288, tip_chord=1.8288)
    assert L == pytest.approx(0.9144)
    assert pf.kind == "rectangular" and pf.semispan == pytest.approx(6.096 / 0.9144)


@pytest.mark.parametrize("kwargs, match", [
    (dict(semispan=1.0, taper=1.7), r"`planform.taper` must be in \(0, 1\], got 1.7"),
    (dict(semispan=-1.0, taper=0.5), r"`planform.semispan` must be > 0"),
    (dict(semispan=1.0, taper=0.5, kind="rectangular"), r"must be 1 for a rectangular wing"),
    (dict(semispan=1.0, taper=0.5, kind="ogive"), r"`planform.kind` must be one of"),
])
def test_bad_planforms_are_rejected(kwargs, match):
    with pytest.raises(GridError, match=match):
        Planform(**kwargs)


def test_bad_aspect_ratio_and_grids_are_rejected():
    with pytest.raises(GridError, match=r"`planform.aspect_ratio` must be > 0"):
        Planform.from_aspect_ratio(0.0, 0.5)
    with pytest.raises(GridError, match=r"`grid.i_s` must be an integer >= 2"):
        make_grid(cropped_delta(), 1, 20)
    with pytest.raises(GridError, match=r"`grid.j_s` .* tip strip without elements"):
        make_grid(Planform.from_aspect_ratio(2.0, 0.0, "delta"), 4, 40)


def test_control_surface_outside_the_wing_or_too_small_for_the_grid():
    pf = cropped_delta()
    with pytest.raises(GridError, match=r"eta_inner`/`eta_outer` must satisfy"):
        ControlSurface("flap", 0.5, 1.2, 1.75)
    with pytest.raises(GridError, match=r"x_hinge` must be < 2"):
        ControlSurface("flap", 0.2, 0.6, 2.1)
    with pytest.raises(GridError, match=r"outside the wing"):
        make_grid(pf, 24, 20, [ControlSurface("flap", 0.2, 0.9, 0.9)])
    with pytest.raises(GridError, match=r"too coarse to hold the control surface"):
        make_grid(pf, 24, 20, [ControlSurface("flap", 0.30, 0.32, 1.75)])


def test_tabulated_mode_linear_in_x_has_exact_slope():
    # Beam-type shapes h = w(eta) + (x - x_ea) theta(eta) need only two x stations.
    from aero.modes import TabulatedMode

    eta = np.linspace(0, 1, 9)
    x = np.array([0.0, 2.0])
    w, theta = eta**2, 0.3 * eta
    mode = TabulatedMode("beam", x, eta, np.vstack([w + (0 - 0.66) * theta, w + (2 - 0.66) * theta]))
    xs, es = np.array([0.1, 1.2, 1.9]), np.array([0.05, 0.5, 0.93])
    np.testing.assert_allclose(mode.slope(xs, es), 0.3 * es, rtol=1e-12)
    np.testing.assert_allclose(mode.value(xs, es), es**2 + (xs - 0.66) * 0.3 * es, rtol=1e-3)


def test_leading_edge_rule_follows_the_swept_edge_exactly():
    # Stark's staircase: dx = dy tan(Lambda), one column per strip, every strip's leading-edge element
    # starting dx/2 behind the leading edge; the trailing edge lands at (2 i_s + 1) dx = 2.0084.
    pf = cropped_delta()
    g = make_grid(pf, 24, 20, [ControlSurface("flap", 20 / 81, 52 / 81, 1.75)], rule="leading_edge")
    assert g.rule == "leading_edge" and g.n_elements == 290
    assert g.dx == pytest.approx(g.dy * pf.tan_sweep_le, rel=1e-14)
    Y = g.y_edges[:-1] + g.dy
    np.testing.assert_allclose(g.x_edges[g.first_col] - pf.x_le(Y), g.dx / 2, rtol=1e-12)
    assert (2 * 24 + 1) * g.dx == pytest.approx(2.0084, abs=1e-4)
    assert set(g.col[g.surfaces["flap"]] + 1) == {22, 23, 24}


def test_leading_edge_rule_needs_a_sweep_and_a_consistent_i_s():
    with pytest.raises(GridError, match=r"needs a swept leading edge"):
        make_grid(Planform.from_aspect_ratio(3.0, 1.0), 12, 10, rule="leading_edge")
    with pytest.raises(GridError, match=r"`grid.i_s` = 30 .* use i_s = 24"):
        make_grid(cropped_delta(), 30, 20, rule="leading_edge")
    with pytest.raises(GridError, match=r"`grid.rule` must be one of"):
        make_grid(cropped_delta(), 24, 20, rule="nearest")
