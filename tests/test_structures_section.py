"""Typical section: M and K from the classical or dimensional parameters (docs/structures.md §2)."""
import math

import numpy as np
import pytest

from structures.modal import StructureError
from structures.typical_section import Flap, TypicalSection

# The parameter set of cases/typical_section.toml (Hodges & Pierce, ch. 5).
CLASSICAL = dict(mass_ratio=20.0, elastic_axis=-0.2, cg_offset=0.1, radius_of_gyration_squared=0.24,
                 frequency_ratio=0.4, pitch_frequency_rad_s=100.0, semichord_m=1.0, density_kg_m3=1.225)


def test_classical_parameters_give_the_documented_matrices():
    s = TypicalSection.from_classical(**CLASSICAL)
    b, m = 1.0, 20.0 * math.pi * 1.225
    M, K = s.matrices()
    np.testing.assert_allclose(M, [[m * b**2, -0.1 * m * b**2], [-0.1 * m * b**2, 0.24 * m * b**2]], rtol=1e-14)
    np.testing.assert_allclose(K, np.diag([m * 40.0**2 * b**2, 0.24 * m * b**2 * 100.0**2]), rtol=1e-14)
    assert s.mass_ratio(1.225) == pytest.approx(20.0, rel=1e-14)
    assert s.plunge_frequency_rad_s == pytest.approx(40.0, rel=1e-14)
    assert s.pitch_frequency_rad_s == pytest.approx(100.0, rel=1e-14)


def test_coupled_frequencies_solve_the_classical_frequency_equation():
    """(r^2 - x^2) W^2 - r^2 (1 + sigma^2) W + r^2 sigma^2 = 0, W = (w / w_theta)^2."""
    model = TypicalSection.from_classical(**CLASSICAL).modal_model()
    r2, x, sig = 0.24, 0.1, 0.4
    W = np.sort(np.roots([r2 - x**2, -r2 * (1 + sig**2), r2 * sig**2]))
    np.testing.assert_allclose(model.natural_frequencies, 100.0 * np.sqrt(W), rtol=1e-12)


def test_uncoupled_section_has_the_spring_frequencies():
    s = TypicalSection.from_classical(**{**CLASSICAL, "cg_offset": 0.0})
    np.testing.assert_allclose(s.modal_model().natural_frequencies, [40.0, 100.0], rtol=1e-13)


def test_mass_matrix_is_the_kinetic_energy_of_the_shapes_with_a_flap():
    """Point masses along the chord: M_ij = sum_k m_k (b h_i(x_k)) (b h_j(x_k)) with the section's shapes."""
    b, a, c = 0.7, -0.3, 0.5
    x_ea, x_h = 1 + a, 1 + c
    xk = np.array([0.1, 0.6, 0.9, 1.2, 1.6, 1.8, 1.95])     # [semichords from the leading edge]
    mk = np.array([3.0, 5.0, 4.0, 2.0, 1.5, 1.0, 0.5])       # [kg/m]
    on = xk > x_h
    S_a = np.sum(mk * (xk - x_ea)) * b
    I_a = np.sum(mk * (xk - x_ea) ** 2) * b**2
    S_b = np.sum(mk[on] * (xk[on] - x_h)) * b
    I_b = np.sum(mk[on] * (xk[on] - x_h) ** 2) * b**2
    s = TypicalSection(semichord_m=b, elastic_axis=a, mass_kg_m=mk.sum(), static_moment_kg=S_a, inertia_kg_m=I_a,
                       plunge_stiffness_n_m2=1.0, pitch_stiffness_n=1.0,
                       flap=Flap(hinge=c, static_moment_kg=S_b, inertia_kg_m=I_b, hinge_stiffness_n=1.0))
    H = np.stack([np.where(on, m.value(xk, 0 * xk), 0.0) if m.region == "flap" else m.value(xk, 0 * xk)
                  for m in s.shapes()])
    expected = (H * mk) @ H.T * b**2
    np.testing.assert_allclose(s.matrices()[0], expected, rtol=1e-13)


def test_shapes_follow_the_sign_convention():
    """Plunge up, pitch nose up (leading edge up), flap trailing edge down."""
    s = TypicalSection.from_classical(**CLASSICAL, flap_hinge=0.6, flap_cg_offset=0.01,
                                      flap_radius_of_gyration_squared=0.005, flap_frequency_rad_s=150.0)
    plunge, pitch, flap = s.shapes()
    assert plunge.value(0.3, 0.0) == 1.0
    assert pitch.value(0.0, 0.0) > 0 > pitch.value(2.0, 0.0) and pitch.value(s.x_ea, 0.0) == 0.0
    assert flap.value(2.0, 0.0) < 0 and flap.region == "flap" and flap.x_shift == 1.6
    assert s.names == ("plunge", "pitch", "flap")
    K = s.matrices()[1]
    assert K[2, 2] == pytest.approx(0.005 * s.mass_kg_m * 150.0**2, rel=1e-14)


@pytest.mark.parametrize("change, match", [
    (dict(elastic_axis=1.2), r"`structure.elastic_axis` must be in \(-1, 1\)"),
    (dict(mass_ratio=-3.0), r"`structure.mass_ratio` must be > 0, got -3"),
    (dict(radius_of_gyration_squared=0.0), r"`structure.radius_of_gyration_squared` must be > 0"),
])
def test_bad_classical_parameters_name_the_field(change, match):
    with pytest.raises(StructureError, match=match):
        TypicalSection.from_classical(**{**CLASSICAL, **change})


def test_a_centre_of_gravity_beyond_the_radius_of_gyration_makes_M_indefinite():
    s = TypicalSection.from_classical(**{**CLASSICAL, "cg_offset": 0.5})   # x^2 = 0.25 > r^2 = 0.24
    with pytest.raises(StructureError, match=r"`structure.mass_matrix` must be positive definite"):
        s.modal_model()


def test_flap_hinge_ahead_of_the_elastic_axis_is_rejected():
    with pytest.raises(StructureError, match=r"`structure.flap.hinge` must lie aft of the elastic axis"):
        TypicalSection.from_classical(**CLASSICAL, flap_hinge=-0.5, flap_radius_of_gyration_squared=0.01,
                                      flap_frequency_rad_s=100.0)
