"""Branches named by what they are: kinetic-energy participation, indices, labels, coalescence, k."""
import tomllib

import numpy as np
import pytest
import scipy.linalg

from flutter.casefile import parse_case
from flutter.sweep.roots import (branch_label, coordinate_shares, coordinates_are_natural, energy_fractions,
                                 natural_fractions)
from tests.conftest import ROOT

SECTION = (ROOT / "cases" / "typical_section.toml").read_text()

rng = np.random.default_rng(12)


def spd(n):
    A = rng.standard_normal((n, n))
    return A @ A.T + n * np.eye(n)


def test_energy_fractions_split_the_kinetic_energy_exactly():
    M = spd(4)
    v = rng.standard_normal(4) + 1j * rng.standard_normal(4)
    e = energy_fractions(v, M)
    assert e.sum() == pytest.approx(1.0, abs=1e-14)
    # e_j is the j-th row's share of v^H M v
    assert e * np.real(v.conj() @ M @ v) == pytest.approx(np.real(v.conj() * (M @ v)), rel=1e-12)
    # diagonal M: |v_j|^2 M_jj / sum, all >= 0
    D = np.diag([1.0, 2.0, 3.0, 4.0])
    ed = energy_fractions(v, D)
    assert ed == pytest.approx(np.abs(v) ** 2 * np.diag(D) / np.sum(np.abs(v) ** 2 * np.diag(D)), rel=1e-12)
    # scaling the eigenvector by any complex number changes nothing
    assert energy_fractions((2 - 3j) * v, M) == pytest.approx(e, rel=1e-12)


def test_natural_fractions_are_nonnegative_and_pick_a_natural_mode():
    M, K = spd(3), spd(3)
    w2, Phi = scipy.linalg.eigh(K, M)
    v = Phi @ np.array([0.0, 1.0, 0.0])
    assert natural_fractions(v, M, Phi) == pytest.approx([0.0, 1.0, 0.0], abs=1e-12)
    u = rng.standard_normal(3) + 1j * rng.standard_normal(3)
    f = natural_fractions(u, M, Phi)
    assert np.all(f >= 0) and f.sum() == pytest.approx(1.0)
    assert not coordinates_are_natural(M, K)
    assert coordinates_are_natural(np.diag([1.0, 2.0]), np.diag([3.0, 5.0]))


def test_label_reads_like_the_documented_example():
    text = branch_label(3, 14.94, 5.0, {"pitch": 0.62, "bending": 0.30, "plunge": 0.08, "flap": 0.001})
    assert text == "mode 3 (14.9 Hz at 5 m/s): 62 % pitch, 30 % bending, 8 % plunge"
    assert branch_label(2, 0.0, 315.0, {"plunge": 1.0}, real=True) == "mode 2 (real root at 315 m/s): 100 % plunge"
    assert branch_label(1, 4.0, 5.0, {"a": 0.9}, {"natural mode 1 (4.12 Hz)": 0.97}) == \
        "mode 1 (4 Hz at 5 m/s): 90 % a; 97 % natural mode 1 (4.12 Hz)"


def test_coordinate_shares_are_nonnegative_with_a_coupled_mass_matrix():
    # a strongly coupled M (a Ritz plate's, a beam's bending-torsion coupling): the exact split of
    # v^H M v has entries < 0 and > 1 for some v, the diagonal shares never
    M = np.array([[1.0, 0.9], [0.9, 1.0]])
    v = np.array([1.0, -0.5])
    # exact split: (1 - 0.45, 0.25 - 0.45) / 0.35 = 157 %, -57 %, what the console used to print
    assert energy_fractions(v, M) == pytest.approx([0.55 / 0.35, -0.2 / 0.35], rel=1e-12)
    shares = coordinate_shares(v, M)
    assert np.all(shares >= 0) and shares.sum() == pytest.approx(1.0, abs=1e-14)
    assert shares == pytest.approx([1.0 / 1.25, 0.25 / 1.25], rel=1e-14)
    for _ in range(20):
        A = spd(5)
        u = rng.standard_normal(5) + 1j * rng.standard_normal(5)
        sh = coordinate_shares(u, A)
        assert np.all(sh >= 0) and sh.sum() == pytest.approx(1.0, abs=1e-12)
        assert coordinate_shares((1 - 2j) * u, A) == pytest.approx(sh, rel=1e-12)


@pytest.fixture(scope="module")
def section_result():
    from flutter.app import pipeline

    case = parse_case(tomllib.loads(SECTION.replace("n_speeds = 80", "n_speeds = 40")), "x.toml")
    return pipeline.flutter(case)


def test_branches_are_indexed_by_frequency_at_the_lowest_speed(section_result):
    r = section_result
    complex_ = sorted((b for b in r.branches if not b.is_real), key=lambda b: b.index)
    assert [b.index for b in complex_] == [1, 2]
    assert complex_[0].frequency_hz[0] < complex_[1].frequency_hz[0]
    assert sorted(b.index for b in r.branches) == list(range(1, len(r.branches) + 1))
    # the 2-D section's coordinates are not its natural modes: both participations are given
    for b in r.branches:
        assert sum(b.participation.values()) == pytest.approx(1.0)
        assert set(b.participation) == {"plunge", "pitch"}
        assert b.natural_participation is not None and sum(b.natural_participation.values()) == pytest.approx(1.0)
    pitch = r.branch("mode 2")
    # diagonal shares |v_j|^2 M_jj / sum (coordinate_shares): the exact split read "99 % pitch"
    assert pitch.label.startswith("mode 2 (16.1 Hz at 5 m/s): 94 % pitch, 6 % plunge; 100 % natural mode 2 (16.3 Hz)")


def test_flutter_point_says_what_coalesces_and_its_reduced_frequency(section_result):
    (f,) = section_result.flutter
    assert f.coalescing == ("mode 2", "mode 1") and f.branch == "mode 2"
    assert f.branch_index == 2 and f.branch_label == section_result.branch("mode 2").label
    # k = omega b / U, b = 1 m (the section's semichord)
    assert section_result.reference_length_m == 1.0
    assert f.reduced_frequency == pytest.approx(2 * np.pi * f.frequency_hz * 1.0 / f.speed_m_s, rel=1e-14)
    # the eigenvector at flutter is a plunge-pitch mixture: the two natural modes both take part
    assert min(f.natural_participation.values()) > 0.05
    # its partner's frequency at the flutter speed lies between the two natural frequencies
    assert 6.3 < f.partner_frequency_hz < f.frequency_hz
    b = section_result.branch("mode 2")
    k = b.reduced_frequency
    assert k == pytest.approx(np.abs(b.s.imag) * 1.0 / b.speeds_m_s, rel=1e-14)


def test_required_damping_crossings_at_zero_are_the_flutter_points(section_result):
    (f,) = section_result.flutter
    (c,) = [d for d in section_result.required_damping_crossings(0.0) if d["rising"]]
    # linear interpolation on the 10 m/s grid against the Newton-refined point
    assert c["branch"] == f.branch and c["speed_m_s"] == pytest.approx(f.speed_m_s, rel=2e-3)
    assert section_result.required_damping_crossings() == []   # no g_required in this case


def test_reduced_frequency_axes_of_the_plots(section_result):
    import matplotlib.pyplot as plt

    fig, ax = section_result.plot("vg", x="k")
    b = section_result.branch("mode 1")
    lines = [ln for ln in ax.get_lines() if ln.get_label() == b.label.split(";")[0]]
    assert lines and np.allclose(lines[0].get_xdata(), b.reduced_frequency, equal_nan=True)
    assert "reduced frequency" in ax.get_xlabel()
    plt.close(fig)
    fig, ax = section_result.plot("vf", x="1/k")
    assert "1/k" in ax.get_xlabel()
    plt.close(fig)
    with pytest.raises(ValueError, match="`x` must be one of"):
        section_result.plot("vg", x="mach")


def test_divergence_has_one_name_and_its_speed_for_every_method():
    """The typical section's divergence U_D = 282.84 m/s (bω_θ √(μr²/(2(1/2 + a))), docs/flutter.md §8):
    "mode 3" with the nonlinear method (the tracked real root), the k and the p-k method (not tracked:
    the next index), and the label gives U_D, not the 315 m/s where the tracker first sees the root."""
    case = parse_case(tomllib.loads(SECTION.replace("n_speeds = 80", "n_speeds = 40")), "x.toml")
    from flutter.app import pipeline

    for method in ("nonlinear", "k", "pk"):
        r = pipeline.flutter(case, method=method)
        (d,) = r.divergence
        assert d.speed_m_s == pytest.approx(282.8427124746, rel=1e-9)
        assert d.branch == "mode 3" and d.branch_index == 3, method
        assert d.branch_label.startswith("mode 3 (real root at 282.8 m/s)"), (method, d.branch_label)
        assert min(d.participation.values()) >= 0 and sum(d.participation.values()) == pytest.approx(1.0)


def test_flags_name_branches_by_their_new_names():
    from flutter.sweep.roots import _renamed_flag

    rename = {("pitch", 1.225): "mode 2", ("pitch", 1.02): "mode 3", ("plunge", 1.225): "mode 1"}
    assert _renamed_flag("rho = 1.225, pitch: p-k iteration lost the root at U = 3 m/s", rename, [1.225, 1.02]) == \
        "rho = 1.225, mode 2: p-k iteration lost the root at U = 3 m/s"
    assert _renamed_flag("rho = 1.02, pitch: lost", rename, [1.225, 1.02]) == "rho = 1.02, mode 3: lost"
    # without a density the name is changed only where it is the same at every density
    assert _renamed_flag("pitch: flutter point did not converge", rename, [1.225, 1.02]) == \
        "pitch: flutter point did not converge"
    assert _renamed_flag("plunge: flutter point did not converge", rename, [1.225]) == \
        "mode 1: flutter point did not converge"
    assert _renamed_flag("rho = 1.225, U = 3 m/s: 2 roots tracked", rename, [1.225]) == \
        "rho = 1.225, U = 3 m/s: 2 roots tracked"
