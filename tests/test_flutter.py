"""Flutter equation, solvers and tracking on the 2-D typical section (docs/flutter.md).

Tiers: (a) literature (Hodges & Pierce example, classical divergence formula), (b) invariants
(derivatives vs finite differences, conjugate symmetry, nonlinear = k-method = p-k on the
imaginary axis, argument-principle counts, residuals), (d) error paths.
"""
import math
from dataclasses import replace

import numpy as np
import pytest

from aero.transfer import typical_section_model
from flutter.options import FlutterOptions
from flutter.problem import FlutterProblem
from flutter.sweep.region import region_for
from flutter.sweep.result import FlutterResult
from flutter.sweep.roots import divergence_points, real_root_near_zero
from flutter.sweep.methods import METHODS, analyze
from flutter.sweep.tracking import contour_roots, default_region, nonlinear

from flutter_models import hodges_pierce_structure, section_model

B = 1.0          # semichord [m]
W_THETA = 100.0  # pitch frequency [rad/s]
RHO = 1.225
SPEEDS = np.linspace(5.0, 400.0, 80)


def section_problem(theory="phi", a=-0.2, aero=None, **kw):
    """Hodges & Pierce's section (mu = 20, x_theta = 0.1, r^2 = 6/25, sigma = 2/5), b = 1 m."""
    M, K = hodges_pierce_structure(a=a, **kw)
    aero = aero or typical_section_model(1.0 + a, theory=theory)
    return FlutterProblem(M=M, C=None, K=K, aero=aero, L=B, S=2.0 * B, rho=RHO, U=150.0, names=("plunge", "pitch"))


_CACHE = {}


def solved(theory, method, a=-0.2):
    key = (theory, method, a)
    if key not in _CACHE:
        _CACHE[key] = METHODS[method](section_problem(theory, a), SPEEDS, [RHO], FlutterOptions())
    return _CACHE[key]


# ----------------------------------------------------------------------------- the problem


def test_T_is_the_flutter_equation_and_derivatives_match_differences():
    P = section_problem("phi")
    s = np.array([-3.0 + 60.0j, 10.0 + 90.0j, 25.0 + 0.5j])
    p = s * B / P.U
    ref = P.M * s[:, None, None] ** 2 + P.K + 0.5 * RHO * P.U**2 * 2.0 * B * B * P.aero.A(p)
    assert np.allclose(P.T(s), ref, rtol=1e-14, atol=0)
    for h in (1e-4, 1j * 1e-4):
        fd = (P.T(s + h) - P.T(s - h)) / (2 * h)
        assert np.max(np.abs(fd - P.dT(s))) <= 1e-8 * np.max(np.abs(P.dT(s)))
    dU = 1e-4 * P.U
    fd = (P.at(U=P.U + dU).T(s) - P.at(U=P.U - dU).T(s)) / (2 * dU)
    assert np.max(np.abs(fd - P.dT_dU(s))) <= 1e-8 * np.max(np.abs(P.dT_dU(s)))
    T, dT, dTU = P.T_and_derivatives(s)
    assert np.array_equal(T, P.T(s)) and np.array_equal(dT, P.dT(s)) and np.array_equal(dTU, P.dT_dU(s))


def test_conjugate_symmetry_and_project_aero_matches_independent_model():
    # aero.transfer's section against Stark's Eq. 32 transformed (tests/flutter_models.py)
    p = np.array([0.3 + 0.7j, 1.2j, 0.05 + 2j, -0.5 + 0.4j])
    for theory in ("phi", "theodorsen"):
        a, b = typical_section_model(0.8, theory=theory), section_model(0.8, theory)
        assert np.max(np.abs(a.A(p) - b.A(p))) <= 1e-14 * np.max(np.abs(b.A(p)))
    P = section_problem("theodorsen")
    s = np.array([-3.0 + 60.0j, 10.0 + 90.0j])
    assert np.allclose(P.T(np.conj(s)), np.conj(P.T(s)), rtol=1e-14, atol=0)


def test_problem_validation_names_the_field():
    M, K = hodges_pierce_structure()
    aero = typical_section_model(0.8)
    with pytest.raises(ValueError, match="`rho` must be > 0"):
        FlutterProblem(M=M, C=None, K=K, aero=aero, L=1.0, S=2.0, rho=0.0, U=1.0)
    with pytest.raises(ValueError, match="`U` must be > 0"):
        FlutterProblem(M=M, C=None, K=K, aero=aero, L=1.0, S=2.0, rho=1.0, U=-1.0)
    with pytest.raises(ValueError, match="`K` must be 2 x 2"):
        FlutterProblem(M=M, C=None, K=np.eye(3), aero=aero, L=1.0, S=2.0, rho=1.0, U=1.0)


def test_region_maps_frequency_band_and_damping_and_avoids_the_cut():
    reg = region_for(10.0, 1000.0, g_min=-2.0)
    w = np.geomspace(10.0, 1000.0, 9) * (1 + 1e-9)  # the band ...
    for g in (-1.999, -0.5, 0.0, 0.5):  # ... and damping down to g_min (both limits on the boundary)
        s = 1j * w * np.exp(1j * np.arctan(-0.5 * g))  # |s| = w, g = 2 Re s / Im s
        assert np.allclose(2 * s.real / s.imag, g)
        assert np.all(reg.contains(s)), g
    assert np.all(reg.contains(np.geomspace(10.0, 1000.0, 9) + 0j))  # the positive real axis (divergence)
    assert not np.any(reg.contains(-np.geomspace(0.1, 1e5, 50) + 0j))  # never the cut
    assert not reg.contains(0j) and not reg.contains(1e-3 + 1e-3j)
    z = reg.ellipse.point(np.linspace(0, 2 * np.pi, 1000))
    assert np.min(np.abs(np.angle(-1j * reg.s(z)) - np.pi / 2)) >= 0.3 - 1e-12  # cut margin
    with pytest.raises(ValueError, match="g_min"):
        region_for(10.0, 1000.0, g_min=-6.0)


# ----------------------------------------------------------------------------- acceptance


@pytest.mark.parametrize("theory", ["phi", "theodorsen"])
def test_nonlinear_and_k_method_flutter_agree_on_the_imaginary_axis(theory):
    """On Re s = 0 both solve T(i w; U) v = 0: speed and frequency agree to 1e-6 (measured ~1e-13)."""
    nl, km = solved(theory, "nonlinear"), solved(theory, "k")
    f_nl, f_k = nl.first_flutter(), km.first_flutter()
    assert f_nl is not None and f_k is not None and f_nl.branch == f_k.branch == "mode 2"
    assert abs(f_nl.speed_m_s - f_k.speed_m_s) <= 1e-6 * f_k.speed_m_s
    assert abs(f_nl.frequency_hz - f_k.frequency_hz) <= 1e-6 * f_k.frequency_hz
    assert f_nl.residual <= 1e-12 and f_k.residual <= 1e-12


def test_pk_flutter_speed_matches_nonlinear_within_its_tolerance():
    for theory in ("phi", "theodorsen"):
        nl, pk = solved(theory, "nonlinear").first_flutter(), solved(theory, "pk").first_flutter()
        assert abs(nl.speed_m_s - pk.speed_m_s) <= 1e-6 * nl.speed_m_s
        assert abs(nl.frequency_hz - pk.frequency_hz) <= 1e-6 * nl.frequency_hz


def test_hodges_pierce_example_flutter_speed():
    """Hodges & Pierce, Introduction to Structural Dynamics and Aeroelasticity, sec. 5.6 example
    (mu = 20, a = -1/5, x_theta = 0.1, r^2 = 6/25, sigma = 2/5), Theodorsen aerodynamics:
    flutter at V/(b w_theta) ~ 2.17 (the value as commonly quoted from that example, not re-read
    from the book here). Measured: 2.1839 (k-method and nonlinear), w/w_theta = 0.6490. Tolerance 3 %."""
    f = solved("theodorsen", "nonlinear").first_flutter()
    assert abs(f.speed_m_s / (B * W_THETA) - 2.17) <= 0.03 * 2.17
    assert 0.55 < 2 * np.pi * f.frequency_hz / W_THETA < 0.75  # between plunge (0.4) and pitch (1)


def test_count_checks_and_residuals_at_every_speed():
    for theory in ("phi", "theodorsen"):
        r = solved(theory, "nonlinear")
        assert len(r.count_checks) == SPEEDS.size
        assert all(c.ok for c in r.count_checks)
        assert r.max_residual <= 1e-10
        assert r.ok and not r.flags


def test_branches_vary_continuously_no_mode_swap():
    r = solved("phi", "nonlinear")
    complex_branches = [b for b in r.branches if not b.is_real]
    assert [b.name for b in complex_branches] == ["mode 1", "mode 2"]
    assert_no_swaps(r)


def assert_no_swaps(r, mac_min=0.8):
    """Continuity of every branch: at each speed its root is clearly the nearest of all roots to
    the linear extrapolation of its two previous points (to its previous point after a start),
    and every assignment with MAC below mac_min carries a flag."""
    for rho in r.densities_kg_m3:
        br = [b for b in r.branches if b.density_kg_m3 == rho]
        S = np.array([b.s for b in br])  # (branches, speeds)
        U = r.speeds_m_s
        for i, b in enumerate(br):
            for j in range(1, S.shape[1]):
                if not (np.isfinite(S[i, j]) and np.isfinite(S[i, j - 1])):
                    continue
                two = j >= 2 and np.isfinite(S[i, j - 2])
                pred = S[i, j - 1] + (S[i, j - 1] - S[i, j - 2]) * (U[j] - U[j - 1]) / (U[j - 1] - U[j - 2]) \
                    if two else S[i, j - 1]
                own = abs(S[i, j] - pred)
                others = [abs(S[k, j] - pred) for k in range(len(br)) if k != i and np.isfinite(S[k, j])]
                assert not others or own < (0.5 if two else 1.0) * min(others), (b.name, U[j])
            low = np.flatnonzero(b.mac < mac_min)
            assert low.size == 0 or any("MAC" in f for f in b.flags), (b.name, low)


def test_derivative_used_by_continuation_matches_difference():
    from flutter.nep import newton
    from flutter.sweep.tracking import _tangents

    P = section_problem("phi")
    lam, v, w, res, it, conv = newton(P, -5.0 + 70.0j)
    assert conv
    dl, dv = _tangents(P, np.array([lam]), v[:, None], w[:, None])
    h = 1e-3
    lp = newton(P.at(U=P.U + h), lam + h * dl[0], v)[0]
    lm = newton(P.at(U=P.U - h), lam - h * dl[0], v)[0]
    assert abs((lp - lm) / (2 * h) - dl[0]) <= 1e-7 * abs(dl[0])


# ----------------------------------------------------------------------------- divergence


def test_divergence_from_static_eigenproblem_matches_formula_and_real_root():
    """Divergence of the typical section (Bisplinghoff/Hodges & Pierce):
    U_D / (b w_theta) = sqrt(mu r^2 / (2 (1/2 + a))) for a pitch axis aft of the quarter chord."""
    for a in (-0.2, 0.1):
        P = section_problem("phi", a=a)
        mu, r2 = 20.0, 0.24
        U_D = divergence_points(P, RHO)[0][0]
        assert abs(U_D - B * W_THETA * math.sqrt(mu * r2 / (2 * (0.5 + a)))) <= 1e-12 * U_D
        # a real root through s = 0: positive just above U_D, tending to 0, absent just below
        roots = [real_root_near_zero(P.at(U=U_D * (1 + e)), 50.0) for e in (1e-2, 1e-3, 1e-4)]
        assert all(x is not None and x > 0 for x in roots)
        assert roots[0] > roots[1] > roots[2] and roots[2] < 1e-2
        assert real_root_near_zero(P.at(U=U_D * (1 - 1e-3)), 50.0) is None


def test_real_root_scan_is_the_point_by_point_scan():
    """The stacked scan of det T on the real axis (one T and one det call) holds the same values as
    T evaluated point by point, so the root it brackets and refines is the same number."""
    P = section_problem("phi", a=-0.2)
    U_D = divergence_points(P, RHO)[0][0]
    Q = P.at(U=U_D * 1.001)
    x = np.geomspace(50e-12, 50.0, 400)
    stacked = np.linalg.det(Q.T(x + 0j).real)
    single = np.array([np.linalg.det(Q.T(np.array([xi + 0j]))[0].real) for xi in x])
    assert np.array_equal(np.sign(stacked), np.sign(single))
    assert np.allclose(stacked, single, rtol=1e-12, atol=0)


def test_tracked_real_root_beyond_divergence_is_the_static_branch():
    r = solved("phi", "nonlinear")
    (d,) = r.divergence
    assert d.check and d.check[-1][1] < 1e-2
    real = [b for b in r.branches if b.is_real]
    assert len(real) == 1
    b = real[0]
    j = np.flatnonzero(b.present)
    assert r.speeds_m_s[j[0]] > d.speed_m_s  # appears only past divergence, on the positive axis
    assert np.all(b.s[j].real > 0) and np.all(np.diff(b.s[j].real) > 0)
    P = section_problem("phi")
    x = real_root_near_zero(P.at(U=r.speeds_m_s[j[0]]), 100.0)
    assert abs(x - b.s[j[0]].real) <= 1e-10 * x


def test_divergence_moves_with_the_elastic_axis():
    """Elastic axis moved aft (a = 0.1): divergence well below the bundled a = -0.2."""
    lo = divergence_points(section_problem("phi", a=0.1), RHO)[0][0]
    hi = divergence_points(section_problem("phi", a=-0.2), RHO)[0][0]
    assert lo < 0.8 * hi
    r = solved("phi", "nonlinear", a=0.1)
    assert r.divergence and abs(r.divergence[0].speed_m_s - lo) <= 1e-12 * lo
    assert r.ok


# ----------------------------------------------------------------------------- registry, result


@pytest.mark.parametrize("method", sorted(m for m in METHODS if not METHODS[m].needs_rational))
def test_every_method_follows_the_result_contract(method, tmp_path):
    import json

    from flutter.app.output import to_jsonable

    r = solved("theodorsen", method)
    assert isinstance(r, FlutterResult) and r.method == method
    assert {b.name for b in r.branches} >= {"mode 1", "mode 2"}
    for b in r.branches:
        assert b.s.shape == b.speeds_m_s.shape == b.residuals.shape == b.mac.shape
    d = to_jsonable(r.to_dict())
    json.dumps(d, allow_nan=False)
    for key in ("speeds_m_s", "branches", "flutter", "divergence", "count_checks", "methods"):
        assert key in d
    assert set(d["branches"][0]) >= {"name", "s_rad_s", "frequency_hz", "damping_g", "reduced_frequency", "index",
                                     "label", "participation", "eigenvectors"}
    assert set(d["flutter"][0]) >= {"speed_m_s", "frequency_hz", "branch", "density_kg_m3", "reduced_frequency",
                                    "coalescing", "eigenvector"}
    assert sorted(b["index"] for b in d["branches"]) == list(range(1, len(d["branches"]) + 1))
    text = r.csv_text()
    assert text.splitlines()[0].startswith("density_kg_m3,speed_m_s,branch,branch_index,re_s_rad_s,im_s_rad_s")
    r.to_csv(tmp_path / "x.csv")
    assert (tmp_path / "x.csv").read_text() == text
    for kind in ("vg", "vf", "locus"):
        fig, ax = r.plot(kind)
        labels = {t.get_text() for t in ax.get_legend().get_texts()}
        # legends name the branches by index, frequency at the lowest speed and participation
        assert {b.label.split(";")[0] for b in r.branches if not b.is_real} <= labels
        assert any(t.startswith("mode 1 (") and "plunge" in t for t in labels)
        import matplotlib.pyplot as plt

        plt.close(fig)
    with pytest.raises(ValueError, match="`kind` must be one of"):
        r.plot("nyquist")


def test_unknown_method_and_bad_speeds_are_rejected():
    P = section_problem("phi")
    with pytest.raises(ValueError, match=r"`flutter.method` must be one of nonlinear, k, pk, state_space, got 'p'"):
        analyze(P, SPEEDS, [RHO], replace(FlutterOptions(), method="p"))
    with pytest.raises(ValueError, match=r"`flutter.method` = 'state_space' needs a rational A\(p\)"):
        analyze(P, SPEEDS, [RHO], replace(FlutterOptions(), method="state_space"))
    with pytest.raises(ValueError, match="`flight.speed_range_m_s` must be increasing"):
        nonlinear(P, SPEEDS[::-1], [RHO])
    with pytest.raises(ValueError, match="at least 2 speeds"):
        nonlinear(P, SPEEDS[:1], [RHO])
    with pytest.raises(ValueError, match="`flight.densities_kg_m3` must be > 0"):
        nonlinear(P, SPEEDS, [0.0])


def test_initial_contour_finds_all_roots_and_counts_them():
    P = section_problem("theodorsen")
    reg = default_region(P, FlutterOptions())
    for U in (5.0, 150.0, 250.0):
        roots, (count, resolved, _), _ = contour_roots(P.at(U=U), reg, FlutterOptions())
        found = np.count_nonzero(reg.contains(roots["s"])) + np.count_nonzero(
            ~roots["real"] & reg.contains(np.conj(roots["s"])))
        assert resolved and found == count
        assert np.all(roots["residuals"] <= 1e-10)


# ----------------------------------------------------------------------------- robustness


@pytest.mark.parametrize("eps", [0.0, 1e-4, 1e-2])
def test_crossing_frequencies_keep_their_identity_or_veer_continuously(eps):
    """Two modes (40 and 60 rad/s) whose frequencies cross as the speed grows (A0_11 > 0 stiffens
    mode a). Uncoupled or weakly coupled (eps <= 1e-4) they pass through each other and keep their
    names (MAC ~ 1); coupled (eps = 1e-2) the eigenvalue paths veer and every step is continuous."""
    from flutter_models import StarkForm

    Z = np.zeros((2, 2))
    aero = StarkForm(A0=np.array([[3.0, eps], [eps, 0.0]]), A1=np.diag([0.2, 0.2]), A2=np.diag([0.01, 0.01]),
                     B0=Z, B1=np.diag([0.05, 0.05]), T=3.0, k=3, names=("a", "b"))
    P = FlutterProblem(M=np.eye(2), C=None, K=np.diag([40.0**2, 60.0**2]), aero=aero, L=1.0, S=1.0, rho=1.0,
                       U=10.0, names=("a", "b"))
    r = nonlinear(P, np.linspace(5.0, 60.0, 40), [1.0])
    fine = nonlinear(P, np.linspace(5.0, 60.0, 40 * 8 - 7), [1.0])  # every 8th speed is a coarse one
    assert r.ok and not r.flags and fine.ok and not fine.flags
    a, b = r.branch("mode 1"), r.branch("mode 2")     # they start at 40 and 60 rad/s: mode 1 is a
    assert max(a.participation, key=a.participation.get) == "a" and max(b.participation, key=b.participation.get) == "b"
    for name in ("mode 1", "mode 2"):  # the same assignment whatever the speed grid: no swap
        coarse, ref = r.branch(name).s, fine.branch(name).s[::8]
        assert np.max(np.abs(coarse - ref) / np.abs(ref)) <= 1e-10
    if eps <= 1e-4:
        assert_no_swaps(r)
        assert a.frequency_hz[-1] > b.frequency_hz[-1] + 3.0  # a went through b
        assert np.nanmin(a.mac) > 0.999
    else:
        assert a.frequency_hz[-1] < b.frequency_hz[-1]  # veering: the paths do not cross
        assert np.nanmin(a.mac) >= 0.8


@pytest.mark.parametrize("a,x_theta,sigma", [(-0.4, 0.2, 1.2), (0.0, 0.05, 0.8), (0.0, 0.2, 0.2), (-0.2, 0.2, 1.2)])
def test_other_sections_nonlinear_matches_k_method(a, x_theta, sigma):
    """A spread of sections, including one whose unstable pitch root reaches the positive real
    axis and splits into two real roots (a = 0, x_theta = 0.2, sigma = 0.2): counts hold at every
    speed and the first flutter point is the k-method's."""
    M, K = hodges_pierce_structure(a=a, x_theta=x_theta, sigma=sigma)
    P = FlutterProblem(M=M, C=None, K=K, aero=typical_section_model(1.0 + a), L=B, S=2 * B, rho=RHO, U=100.0,
                       names=("plunge", "pitch"))
    speeds = np.linspace(5.0, 400.0, 60)
    nl, km = nonlinear(P, speeds, [RHO]), METHODS["k"](P, speeds, [RHO])
    assert nl.counts_ok and nl.max_residual <= 1e-10
    f, g = nl.first_flutter(), km.first_flutter()
    assert abs(f.speed_m_s - g.speed_m_s) <= 1e-6 * g.speed_m_s
    assert abs(f.frequency_hz - g.frequency_hz) <= 1e-6 * g.frequency_hz
    assert_no_swaps(nl)
