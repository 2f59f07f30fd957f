"""Rayleigh-Ritz plate: quadrature, mass, Kirchhoff stiffness and springs (docs/structures.md §3)."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.polynomial import Polynomial as P

from aero.grid import ControlSurface, Planform
from aero.modes import PolynomialMode, TabulatedMode, stark_modes
from structures.beam import BETA1_L
from structures.modal import StructureError
from structures.plate import HingeSpring, Plate, Support, planform_quadrature

PLANFORM = Planform.from_aspect_ratio(2.4, 0.17, "cropped_delta")
FLAP = ControlSurface("flap", 20 / 81, 52 / 81, 1.75)
MODES = stark_modes()


def plate(**kw):
    args = dict(planform=PLANFORM, reference_length_m=1.3, areal_density_kg_m2=12.0, flexural_rigidity_n_m=2e4,
                poisson_ratio=0.3, control_surfaces=(FLAP,))
    return Plate(**{**args, **kw})


def exact_integral(m, n, planform, flap):
    """int int h_m h_n dx dy over the common region, by exact polynomial algebra (numpy Polynomial).

    Whole wing: y in [0, b], x in [t y, 2] (t = tan of the leading-edge sweep); flap: the rectangle
    x in [x_h, 2], eta in [eta_inner, eta_outer].
    """
    b, t = planform.semispan, planform.tan_sweep_le
    on_flap = "flap" in (m.region, n.region)
    total = 0.0
    for am, em, cm in m.terms:
        for an, en, cn in n.terms:
            px = P([-m.x_shift, 1.0]) ** am * P([-n.x_shift, 1.0]) ** an   # polynomial in x
            ix = px.integ()
            if on_flap:
                fx = ix(2.0) - ix(flap.x_hinge)
                y0, y1 = flap.eta_inner * b, flap.eta_outer * b
                py = P([fx])
            else:
                py = P([ix(2.0)]) - ix(P([0.0, t]))               # int_{t y}^{2} px dx, polynomial in y
                y0, y1 = 0.0, b
            py = py * P([0.0, 1.0 / b]) ** (em + en)               # times eta^(e_m + e_n)
            iy = py.integ()
            total += cm * cn * (iy(y1) - iy(y0))
    return total


def test_quadrature_weights_sum_to_the_planform_area():
    q = planform_quadrature(PLANFORM, (FLAP,), 3, 4)
    assert q.weights.sum() == pytest.approx(PLANFORM.area, rel=1e-14)
    assert np.all(PLANFORM.contains(q.x, q.eta * PLANFORM.semispan))


def test_mass_of_the_papers_six_modes_equals_the_exact_integrals():
    p = plate()
    M = p.mass_matrix(MODES)
    exact = np.array([[exact_integral(m, n, PLANFORM, FLAP) for n in MODES] for m in MODES])
    exact *= p.areal_density_kg_m2 * p.reference_length_m**4
    np.testing.assert_allclose(M, exact, rtol=1e-12, atol=1e-12 * np.abs(exact).max())
    assert M[0, 0] == pytest.approx(12.0 * 1.3**4 * PLANFORM.area, rel=1e-13)   # plunge: the wing's mass L^2


def test_stiffness_is_symmetric_semidefinite_with_the_rigid_modes_in_its_null_space():
    K = plate().stiffness_matrix(MODES)
    np.testing.assert_allclose(K, K.T, rtol=0, atol=1e-12 * np.abs(K).max())
    lam = np.linalg.eigvalsh(K)
    assert lam.min() > -1e-12 * lam.max()
    rigid = [0, 2, 4, 5]            # plunge, pitch, flap plunge, flap rotation: no curvature
    assert np.all(K[:, rigid] == 0) and np.all(K[rigid, :] == 0)
    flexible = K[np.ix_([1, 3], [1, 3])]
    assert np.all(np.linalg.eigvalsh(flexible) > 0)


def test_bending_mode_energy_by_hand():
    """h = g(eta) = 1.2 eta^2 - 0.2 eta^4: K = D int int (g''/b^2)^2 dA with g'' = 2.4 (1 - eta^2)."""
    b, t = PLANFORM.semispan, PLANFORM.tan_sweep_le
    chord = P([2.0, -t * b])                                  # chord at eta: 2 - t b eta
    integrand = chord * (P([2.4, 0.0, -2.4]) / b**2) ** 2
    expected = 2e4 * b * (integrand.integ()(1.0) - integrand.integ()(0.0))
    assert plate().plate_stiffness(MODES)[1, 1] == pytest.approx(expected, rel=1e-13)


def test_support_and_hinge_springs_add_the_point_and_line_terms():
    L, kz, kt, kb, ktr, xs = 1.3, 3e3, 5e3, 70.0, 2e5, 0.8
    p0 = plate()
    p1 = plate(supports=(Support(x=xs, eta=0.0, plunge_stiffness_n_m=kz, pitch_stiffness_n_m_rad=kt),),
               hinges=(HingeSpring("flap", rotation_stiffness_n_m_rad=kb, translation_stiffness_n_m=ktr),))
    dK = p1.stiffness_matrix(MODES) - p0.stiffness_matrix(MODES)
    expected = np.zeros((6, 6))
    # plunge spring at (xs, 0): h = (1, 0, xs, 0, 0, 0) (bending modes vanish at the root)
    h = np.array([1.0, 0.0, xs, 0.0, 0.0, 0.0])
    expected += kz * L**2 * np.outer(h, h)
    expected[2, 2] += kt                      # pitch spring: dh/dx = 1 for the pitch mode only
    expected[5, 5] += kb                      # flap rotation h = x - x_h: slope 1 at the hinge
    expected[4, 4] += ktr * L**2              # flap plunge h = 1 at the hinge
    np.testing.assert_allclose(dK, expected, rtol=1e-13, atol=1e-9)


def test_cantilever_strip_matches_the_beam_frequency():
    """A rectangular plate with x-independent modes eta^2..eta^5 is a beam with EI = D c, m = m'' c:
    its first frequency approaches 1.8751^2 sqrt(D / (m'' l^4)) (Ritz: from above)."""
    pf = Planform(semispan=5.0, taper=1.0, kind="rectangular")
    modes = tuple(PolynomialMode(f"eta{k}", ((0, k, 1.0),)) for k in range(2, 6))
    L, D, mu = 0.5, 800.0, 6.0
    model = Plate(pf, L, mu, D, 0.3).modal_model(modes)
    exact = BETA1_L**2 * np.sqrt(D / (mu * (5.0 * L) ** 4))
    w1 = model.natural_frequencies[0]
    assert exact <= w1 < exact * (1 + 1e-4)


def test_tabulated_modes_reproduce_the_polynomial_matrices():
    """The bending and pitch-bending modes tabulated on a fine grid give nearly the polynomial M, K."""
    x = np.linspace(0.0, 2.0, 5)
    eta = np.linspace(0.0, 1.0, 41)
    X, E = np.meshgrid(x, eta, indexing="ij")
    wing = MODES[:4]
    tab = tuple(TabulatedMode(m.name, x, eta, m.value(X, E)) for m in wing)
    p = plate(control_surfaces=(), quadrature_points=12)
    for a, b in ((p.mass_matrix(wing), p.mass_matrix(tab)), (p.stiffness_matrix(wing), p.stiffness_matrix(tab))):
        np.testing.assert_allclose(b, a, rtol=0, atol=2e-4 * np.abs(a).max())


def test_exact_rule_is_chosen_from_the_polynomial_degrees():
    p = plate()
    assert p.points_needed(MODES) == (2, 7)       # x-degree 1, eta-degree 4: (2*1+1)/2, (4+8+2)/2
    assert p.points_needed(MODES[:1]) == (1, 1)


@pytest.mark.parametrize("kwargs, match", [
    (dict(areal_density_kg_m2=-3.0), r"`structure.areal_density_kg_m2` must be > 0, got -3"),
    (dict(flexural_rigidity_n_m=-1.0), r"`structure.flexural_rigidity_n_m` must be >= 0"),
    (dict(poisson_ratio=0.7), r"`structure.poisson_ratio` must be in"),
    (dict(hinges=(HingeSpring("aileron", 1.0),)), r"`structure.hinges.surface` must name a control surface"),
    (dict(quadrature_points=0), r"`structure.quadrature_points` must be an integer >= 1"),
])
def test_bad_plate_input_names_the_field(kwargs, match):
    with pytest.raises(StructureError, match=match):
        plate(**kwargs)


def test_negative_support_stiffness_is_rejected():
    with pytest.raises(StructureError, match=r"`structure.supports.plunge_stiffness_n_m` must be >= 0"):
        Support(x=0.5, plunge_stiffness_n_m=-1.0)


def test_linearly_dependent_modes_give_a_singular_mass_error():
    modes = (MODES[0], PolynomialMode("plunge_again", ((0, 0, 2.0),)))
    with pytest.raises(StructureError, match=r"^`modes` must be independent shapes on the wing: modes "
                                             r"'[a-z_]+', 'plunge_again' combine to zero there"):
        plate().modal_model(modes)


TERM = st.tuples(st.integers(0, 3), st.integers(0, 4),
                 st.floats(-2.0, 2.0, allow_nan=False).filter(lambda c: abs(c) > 1e-3))


@settings(max_examples=25, deadline=None)
@given(aspect=st.floats(1.0, 6.0), taper=st.floats(0.1, 1.0),
       terms=st.lists(st.lists(TERM, min_size=1, max_size=3), min_size=2, max_size=3))
def test_rule_is_exact_for_random_polynomial_modes(aspect, taper, terms):
    """Invariant: for any polynomial modes on any tapered planform the automatic rule gives the exact M."""
    pf = Planform.from_aspect_ratio(aspect, taper, "tapered" if taper < 1 else "rectangular")
    modes = tuple(PolynomialMode(f"m{i}", tuple(t)) for i, t in enumerate(terms))
    p = Plate(pf, 1.0, 1.0, 1.0, 0.3)
    M = p.mass_matrix(modes)
    exact = np.array([[exact_integral(m, n, pf, None) for n in modes] for m in modes])
    np.testing.assert_allclose(M, exact, rtol=1e-11, atol=1e-11 * max(np.abs(exact).max(), 1.0))
