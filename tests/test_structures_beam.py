"""Cantilever beam elements, Goland wing modes and their aero shapes (docs/structures.md §4)."""
import numpy as np
import pytest
from scipy.special import hankel2

from aero.grid import Planform, make_grid
from aero.indicial import solve_indicial
from structures.beam import Beam, BeamWing, closed_form_frequencies, element_matrices
from structures.modal import StructureError

# Goland wing (Goland 1945, in SI units): semispan 6.096 m, chord 1.8288 m, elastic axis
# at 33 % chord, centre of gravity at 43 % chord.
CHORD = 1.8288
GOLAND = dict(length_m=6.096, mass_per_length_kg_m=35.71, inertia_kg_m=8.64, bending_stiffness_n_m2=9.77e6,
              torsion_stiffness_n_m2=0.987e6, cg_offset_m=0.10 * CHORD)
PLANFORM, L = Planform.from_chords(6.096, CHORD, CHORD, "rectangular")


def goland(n, **kw):
    return Beam(**{**GOLAND, "n_elements": n, **kw})


def first(modes, kind):
    return modes.omega[modes.names.index(f"{kind}_1")]


def test_element_matrices_are_the_integrals_of_the_shape_functions():
    le, m, S, I, EI, GJ = 0.7, 3.0, 0.4, 0.9, 5e4, 2e4
    K, M = element_matrices(le, m, S, I, EI, GJ)
    xi, wq = np.polynomial.legendre.leggauss(6)
    s, wq = (xi + 1) / 2, wq / 2 * le
    Nw = np.stack([1 - 3 * s**2 + 2 * s**3, le * (s - 2 * s**2 + s**3), 0 * s,
                   3 * s**2 - 2 * s**3, le * (-s**2 + s**3), 0 * s])
    Nt = np.stack([0 * s, 0 * s, 1 - s, 0 * s, 0 * s, s])
    Nw2 = np.stack([(-6 + 12 * s), le * (-4 + 6 * s), 0 * s, (6 - 12 * s), le * (-2 + 6 * s), 0 * s]) / le**2
    Nt1 = np.stack([0 * s, 0 * s, -1 + 0 * s, 0 * s, 0 * s, 1 + 0 * s]) / le
    # kinetic energy (1/2) int (m w_t^2 - 2 S w_t theta_t + I theta_t^2), strain (1/2) int (EI w''^2 + GJ theta'^2)
    M_q = (m * Nw * wq) @ Nw.T - S * ((Nw * wq) @ Nt.T + (Nt * wq) @ Nw.T) + (I * Nt * wq) @ Nt.T
    K_q = (EI * Nw2 * wq) @ Nw2.T + (GJ * Nt1 * wq) @ Nt1.T
    np.testing.assert_allclose(M, M_q, rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(K, K_q, rtol=1e-13, atol=1e-9)


def test_goland_frequencies_converge_with_elements():
    """First bending and torsion with 10, 20, 40 elements: change 20 -> 40 below 0.1 %."""
    w = {n: goland(n).solve(4) for n in (10, 20, 40)}
    for kind in ("bending", "torsion"):
        f20, f40 = first(w[20], kind), first(w[40], kind)
        assert abs(f20 / f40 - 1) < 1e-3, kind
        assert abs(first(w[10], kind) - f40) >= abs(f20 - f40)   # monotone approach


@pytest.mark.parametrize("n", [20, 40])
def test_centre_of_gravity_on_the_axis_matches_the_closed_form(n):
    """beta_1 l = 1.8751: w_b = 1.8751^2 sqrt(EI/(m l^4)); w_t = (pi/2l) sqrt(GJ/I_alpha); within 0.1 %."""
    beam = goland(n, cg_offset_m=0.0)
    modes = beam.solve(4)
    exact = closed_form_frequencies(beam)
    assert first(modes, "bending") == pytest.approx(exact["bending_1"], rel=1e-3)
    assert first(modes, "torsion") == pytest.approx(exact["torsion_1"], rel=1e-3)
    # Ritz bounds from above (up to the eigensolver's round-off, ~1e-8 for this pencil)
    assert first(modes, "bending") >= exact["bending_1"] * (1 - 1e-7)
    assert first(modes, "torsion") >= exact["torsion_1"] * (1 - 1e-7)


def test_closed_form_numbers_of_the_goland_beam():
    """1.8751^2 sqrt(9.77e6 / (35.71 * 6.096^4)) = 49.49 rad/s; (pi/12.192) sqrt(0.987e6/8.64) = 87.09 rad/s."""
    exact = closed_form_frequencies(goland(10))
    assert exact["bending_1"] == pytest.approx(49.4895, rel=1e-5)
    assert exact["torsion_1"] == pytest.approx(87.0917, rel=1e-5)


def test_goland_coupled_frequencies_regression():
    # Regression pin (this implementation, 20 elements, 2025): 7.6638, 15.2352, 38.858, 55.387 Hz;
    # consistent with the 7.66 / 15.24 / 38.8 / 55.3 Hz usually quoted for the Goland wing.
    f = goland(20).solve(4).frequencies_hz
    np.testing.assert_allclose(f, [7.6638, 15.2352, 38.858, 55.387], rtol=2e-4)


def test_goland_strip_theory_flutter_matches_goland():
    """Literature check of the beam modes and their signs: with Theodorsen strip theory at sea level
    (rho = 1.225 kg/m^3, Goland's 0.002378 slug/ft^3) the k-method gives Goland's flutter point,
    450 ft/s = 137 m/s at 70.7 rad/s (Goland, J. Appl. Mech. 12, 1945), within 2 %."""
    rho, b, a = 1.225, CHORD / 2, 2 * 0.33 - 1
    beam = goland(20)
    modes = beam.solve(4)
    K_fe, M_fe = beam.matrices()
    phi = modes.dofs[3:]
    M, K = phi.T @ M_fe @ phi, phi.T @ K_fe @ phi
    y = np.linspace(0.0, beam.length_m, 401)
    w, th = modes.deflection(y)
    wy = np.full(y.size, y[1] - y[0])
    wy[[0, -1]] /= 2

    def branch(k):
        """k-method eigenvalues (omega, g) at reduced frequency k (h = -w down, alpha = theta nose up)."""
        H1, H0 = hankel2(1, k), hankel2(0, k)
        C, r = H1 / (H1 + 1j * H0), b / k                      # r = U / omega
        h, al = -w, th
        circ = 2 * np.pi * rho * r * C * (1j * h + r * al + b * (0.5 - a) * 1j * al)
        lift = np.pi * rho * b**2 * (-h + 1j * r * al + b * a * al) + b * circ
        mom = np.pi * rho * b**2 * (-b * a * h - 1j * r * b * (0.5 - a) * al + b**2 * (1 / 8 + a**2) * al) \
            + b**2 * (a + 0.5) * circ
        Q = (wy[:, None] * w).T @ lift + (wy[:, None] * th).T @ mom   # per omega^2
        lam = np.linalg.eigvals(np.linalg.solve(K, M + Q))
        return 1 / np.sqrt(lam.real), lam.imag / lam.real

    omega_prev, g_prev, found = modes.omega[1], None, None
    for k in np.linspace(1.0, 0.2, 400):                       # follow the torsion branch down in k
        om, g = branch(k)
        j = np.argmin(abs(om - omega_prev))
        if g_prev is not None and g_prev < 0 <= g[j]:
            found = (b * om[j] / k, om[j])
            break
        omega_prev, g_prev = om[j], g[j]
    assert found is not None
    assert found[0] == pytest.approx(137.2, rel=0.02)
    assert found[1] == pytest.approx(70.7, rel=0.02)


def test_natural_modes_diagonalize_the_generalized_matrices():
    bw = BeamWing.on_planform(PLANFORM, L, 35.71, 8.64, 9.77e6, 0.987e6, 0.33, 0.43, n_elements=20, n_modes=4)
    model = bw.modal_model()
    for A in (model.M, model.K):
        off = A - np.diag(np.diag(A))
        assert np.abs(off).max() < 1e-10 * np.abs(A).max()
    np.testing.assert_allclose(np.sqrt(np.diag(model.K) / np.diag(model.M)), bw.modes().omega, rtol=1e-8)
    np.testing.assert_allclose(model.natural_frequencies, bw.modes().omega, rtol=1e-8)
    assert model.names == ("bending_1", "torsion_1", "torsion_2", "bending_2")


def test_generalized_mass_is_the_kinetic_energy_of_the_shapes():
    """M_nn = int [m (L h)^2 ...] computed from the aero shape h(x, eta) = [w - (X - X_ea) theta]/L:
    int (m w^2 - 2 S w theta + I theta^2) dy of the scaled fields, by Simpson's rule on the spline."""
    from scipy.integrate import simpson

    bw = BeamWing.on_planform(PLANFORM, L, 35.71, 8.64, 9.77e6, 0.987e6, 0.33, 0.43, n_elements=20, n_modes=3,
                              stations_per_element=4)
    model = bw.modal_model()
    eta = np.linspace(0.0, 1.0, 2001)
    y = eta * bw.beam.length_m
    S, I, m = bw.beam.static_moment_kg, bw.beam.inertia_kg_m, bw.beam.mass_per_length_kg_m
    for n, shape in enumerate(model.shapes):
        h_ea = shape.value(np.full_like(eta, bw.x_ea), eta)            # w / L
        theta = -shape.slope(np.full_like(eta, bw.x_ea), eta)          # dh/dx = -theta
        w = L * h_ea
        mass = simpson(m * w**2 - 2 * S * w * theta + I * theta**2, x=y)
        assert mass == pytest.approx(model.M[n, n], rel=1e-3)   # measured 4e-4 (theta kinks at the nodes)


def test_shapes_follow_the_nose_up_convention():
    """z = w - (X - X_ea) theta: the torsion mode has h(LE) - h(TE) = 2 theta (chord 2 L)."""
    bw = BeamWing.on_planform(PLANFORM, L, 35.71, 8.64, 9.77e6, 0.987e6, 0.33, 0.43, n_elements=20, n_modes=2)
    modes = bw.modes()
    shapes, = [bw.modal_model().shapes]
    eta = np.array([0.3, 0.7, 1.0])
    w, theta = modes.deflection(eta * bw.beam.length_m)
    for n, shape in enumerate(shapes):
        h_le, h_te = shape.value(0.0 * eta, eta), shape.value(2.0 + 0 * eta, eta)
        scale = h_le[-1] / (w[-1, n] / L + bw.x_ea * theta[-1, n])
        np.testing.assert_allclose(h_le - h_te, 2.0 * theta[:, n] * scale, rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose(shape.value(bw.x_ea + 0 * eta, eta), w[:, n] / L * scale, rtol=1e-6, atol=1e-9)
        assert np.max(np.abs(shape.values)) == pytest.approx(1.0)


def test_tabulation_refinement_changes_the_indicial_coefficients_little():
    """Beam modes (20 elements) tabulated with 2 and 4 stations per element through the indicial
    solver (i_s = 8, j_s = 10, 40 steps): every coefficient matrix changes by < 0.5 % of its largest entry."""
    grid = make_grid(PLANFORM, 8, 10)
    out = {}
    for spe in (2, 4):
        bw = BeamWing.on_planform(PLANFORM, L, 35.71, 8.64, 9.77e6, 0.987e6, 0.33, 0.43, n_elements=20, n_modes=4,
                                  stations_per_element=spe)
        r = solve_indicial(grid, bw.modal_model().shapes, n_steps=40)
        out[spe] = np.stack([r.K_inf[0], r.K_inf[1], r.D[0], r.D[1], r.C0[0], r.C0[1]])
    change = np.abs(out[4] - out[2]).max(axis=(1, 2)) / np.abs(out[4]).max(axis=(1, 2))
    assert np.all(change < 5e-3), change


@pytest.mark.parametrize("kwargs, match", [
    (dict(mass_per_length_kg_m=-3.0), r"`structure.mass_per_length_kg_m` must be > 0, got -3"),
    (dict(bending_stiffness_n_m2=0.0), r"`structure.bending_stiffness_n_m2` must be > 0"),
    (dict(n_elements=0), r"`structure.elements` must be an integer >= 1"),
    (dict(cg_offset_m=0.6), r"`structure.inertia_kg_m` must exceed"),
])
def test_bad_beam_input_names_the_field(kwargs, match):
    with pytest.raises(StructureError, match=match):
        goland(10, **kwargs)


@pytest.mark.parametrize("ea, cg, match", [
    (1.3, 0.43, r"`structure.elastic_axis_chord_fraction` must be in \(0, 1\)"),
    (0.33, -0.1, r"`structure.cg_chord_fraction` must be in \(0, 1\)"),
])
def test_axes_off_the_chord_are_rejected(ea, cg, match):
    with pytest.raises(StructureError, match=match):
        BeamWing.on_planform(PLANFORM, L, 35.71, 8.64, 9.77e6, 0.987e6, ea, cg)


def test_elastic_axis_ahead_of_a_swept_tip_is_off_the_chord():
    delta = Planform.from_aspect_ratio(2.0, 0.2, "cropped_delta")   # tip leading edge at x = 1.6
    with pytest.raises(StructureError, match=r"ahead of the tip leading edge"):
        BeamWing.on_planform(delta, 1.0, 10.0, 1.0, 1e5, 1e5, 0.5, 0.9)


def test_too_many_modes_is_rejected():
    with pytest.raises(StructureError, match=r"`structure.n_modes` must be an integer in \[1, 6\]"):
        goland(2).solve(7)
