"""Time responses (flutter.response): Laplace inversion on the Bromwich line and on contours around
the cut, residue sums of rational models, python-control simulation and time marching, all on
the same problems (docs/response.md). Tolerances are the acceptance limits of docs/response.md."""
import numpy as np
import pytest

from aero.rational import jones
from aero.transfer import typical_section_model
from flutter.problem import problem_from_models, reference_area_m2
from flutter.response import (METHODS, Excitation, ResponseError, find_roots, response, response_system)
from flutter.response.contours import CONTOURS, ContourChoiceError, InversionContour, closed_contour
from flutter.response.inputs import ResponseInputError
from flutter.nep import NEPProblem, winding_number

from conftest import ROOT

U_SECTION, RHO = 150.0, 1.225
PITCH_IMPULSE = Excitation("impulse", "pitch", 1.0)       # 1 N m s per metre of span


@pytest.fixture(scope="session")
def section():
    from flutter.app import pipeline
    from flutter.casefile import load_case

    case = load_case(ROOT / "cases" / "typical_section.toml")
    modal = pipeline.modal_model(case)
    x_ea = case.sections["structure"].model.x_ea

    def make(theory="theodorsen", U=U_SECTION):
        exact = typical_section_model(x_ea, theory="theodorsen")
        aero = {"theodorsen": exact, "phi": typical_section_model(x_ea, theory="phi"),
                "jones": jones(exact, coefficients="rt_jones")}[theory]
        return problem_from_models(modal, aero, reference_area_m2(case, modal), RHO, U)

    return make


@pytest.fixture(scope="session")
def exact_responses(section):
    """Theodorsen, U = 150 m/s: bromwich and residues_contour on each contour shape."""
    P = section("theodorsen")
    roots = find_roots(response_system(P, PITCH_IMPULSE))
    out = {"bromwich": response(P, PITCH_IMPULSE, 0.5, 501, "bromwich", roots=roots, tol=1e-9)}
    for shape in CONTOURS:
        out[shape] = response(P, PITCH_IMPULSE, 0.5, 501, "residues_contour", contour=shape, roots=roots)
    return out


@pytest.fixture(scope="session")
def jones_responses(section):
    P = section("jones")
    return {m: response(P, PITCH_IMPULSE, 0.5, 501, m, **({"tol": 1e-11} if m == "bromwich" else {}))
            for m in ("residues", "state_space", "bromwich", "residues_contour")}


@pytest.fixture(scope="session")
def delta_problem(cropped_delta_case, cropped_delta_indicial):
    """Stark's phi model of the paper's indicial run (Eq. 34), the case's [flutter] coordinates."""
    from aero.transfer import AeroModel
    from flutter.app import pipeline

    phi = AeroModel.from_indicial(cropped_delta_indicial)
    P = pipeline.flutter_problem(cropped_delta_case, aero=phi)
    return P.at(U=0.8 * 97.39, rho=1.225)          # README: flutter at 97.39 m/s


FLAP_PULSE = Excitation("control_surface", "flap_rotation", 0.01, pulse_s=0.05)


def rel(a, b):
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


# ----------------------------------------------------------------------------- acceptance, 2-D


@pytest.mark.parametrize("shape", sorted(CONTOURS))
def test_contour_agrees_with_bromwich_exact_theodorsen(exact_responses, shape):
    # acceptance: 1e-6 of max|theta| on 0 < t <= 0.5 s (measured ~4e-12)
    ref = exact_responses["bromwich"].coordinate("pitch")
    got = exact_responses[shape].coordinate("pitch")
    assert rel(got, ref) < 1e-6
    assert exact_responses[shape].roots.size == 4      # both structural pairs enclosed in some window
    assert all(c["winding_count"] == c["roots_enclosed"] for c in exact_responses[shape].checks)


def test_contour_error_estimate_is_honest(exact_responses):
    r, ref = exact_responses["hyperbola"], exact_responses["bromwich"]
    assert r.max_error_estimate < 1e-9 * np.max(np.abs(r.q))
    assert np.max(np.abs(r.q - ref.q)) < 1e-6 * np.max(np.abs(r.q))


def test_time_marching_converges_to_the_inversion(section, exact_responses):
    P = section("theodorsen")
    r = response(P, PITCH_IMPULSE, 0.5, 251, "time_marching", levels=3, omega_h=0.04)
    ref = exact_responses["hyperbola"]
    assert rel(r.coordinate("pitch"), ref.coordinate("pitch")[::2]) < 1e-3
    conv = r.checks[0]
    assert conv["max_change"][1] < conv["max_change"][0] / 3.5      # second order: ratio 4
    assert abs(conv["observed_order"][0] - 2.0) < 0.1


def test_jones_residues_state_space_bromwich_agree(jones_responses):
    # acceptance 1e-8 (measured ~3e-15 and ~4e-12 for the contour)
    ref = jones_responses["residues"].coordinate("pitch")
    for m in ("state_space", "bromwich"):
        assert rel(jones_responses[m].coordinate("pitch"), ref) < 1e-8, m
    assert rel(jones_responses["residues_contour"].coordinate("pitch"), ref) < 1e-8
    r = jones_responses["residues"]
    assert r.roots.size == 6                      # 2 structural pairs + 2 lag roots (rank-1 lags)
    assert np.sum(np.abs(r.roots.imag) < 1e-9) == 2


def test_jones_against_exact_regression(jones_responses, exact_responses, section):
    # regression pin (benchmarks/response.py): Jones's theta response differs from exact
    # Theodorsen by 2.6 % of max|theta|, its structural roots by < 1 %
    err = rel(jones_responses["residues"].coordinate("pitch"), exact_responses["hyperbola"].coordinate("pitch"))
    assert 0.02 < err < 0.035
    ex = np.sort_complex(exact_responses["hyperbola"].roots)
    jr = jones_responses["residues"].roots
    jr = np.sort_complex(jr[np.abs(jr.imag) > 1e-6])
    assert np.max(np.abs(jr - ex) / np.abs(ex)) < 0.01


# ----------------------------------------------------------------------------- acceptance, 3-D


def test_cropped_delta_flap_pulse_contour_and_marching(delta_problem, cropped_delta_indicial):
    rc = response(delta_problem, FLAP_PULSE, 1.0, 1001, "residues_contour")
    rm = response(delta_problem, FLAP_PULSE, 1.0, 1001, "time_marching", omega_h=0.04,
                  indicial=cropped_delta_indicial)
    assert rc.names == ("plunge", "bending", "pitch", "pitch_bending")       # flap left the unknowns
    scale = np.max(np.abs(rc.q), axis=0)
    assert np.max(np.abs(rm.q - rc.q) / scale) < 1e-3                        # acceptance (measured 3e-4)
    raw = rm.checks[-1]
    assert raw["check"] == "raw_indicial" and 0.0 < raw["relative_difference"] < 0.05
    assert raw["t_end_s"] == pytest.approx(cropped_delta_indicial.t[-1] / (0.8 * 97.39), rel=0.02)


def test_above_flutter_growing_root_enclosed_and_envelope_rate(section):
    P = section("phi", U=240.0)                  # README: typical_section flutters at 218.59 m/s
    r = response(P, PITCH_IMPULSE, 2.0, 4001, "residues_contour")
    grow = r.roots[r.roots.real > 0]
    assert grow.size == 2                         # the pair, enclosed and summed
    sigma = grow[0].real
    th = r.coordinate("pitch")
    late = r.times > 1.0
    x, y = r.times[late], np.abs(th[late])
    peak = (y[1:-1] > y[:-2]) & (y[1:-1] > y[2:])
    slope = np.polyfit(x[1:-1][peak], np.log(y[1:-1][peak]), 1)[0]
    assert abs(slope - sigma) < 0.01 * abs(sigma)


# ----------------------------------------------------------------------------- contract and inputs


@pytest.mark.parametrize("method", sorted(METHODS))
def test_every_method_same_contract(section, method):
    P = section("jones")
    ex = Excitation("step", ("plunge", "pitch"), (10.0, 1.0))
    r = response(P, ex, 0.2, 41, method)
    assert r.method == method and r.q.shape == r.qdot.shape == (41, 2) and r.names == ("plunge", "pitch")
    assert np.all(r.q[0] == 0.0) and np.all(np.isfinite(r.q))
    d = r.to_dict()
    assert set(d["q"]) == {"plunge", "pitch"} and len(d["times_s"]) == 41
    ref = response(P, ex, 0.2, 41, "residues")
    assert rel(r.q, ref.q) < 1e-3


def test_step_tends_to_the_static_solution(section):
    P = section("jones")
    ex = Excitation("step", "pitch", 100.0)
    r = response(P, ex, 8.0, 801, "residues")
    static = np.linalg.solve(P.T(np.array([0j]))[0].real, [0.0, 100.0])
    assert np.allclose(r.q[-1], static, rtol=1e-6)


def test_sine_reaches_the_harmonic_steady_state(section):
    P = section("theodorsen")
    f = 5.0
    ex = Excitation("sine", "pitch", 100.0, frequency_hz=f)
    r = response(P, ex, 3.0, 3001, "residues_contour")
    w = 2 * np.pi * f
    H = np.linalg.solve(P.T(np.array([1j * w]))[0], [0.0, 100.0])
    steady = np.imag(np.exp(1j * w * r.times)[:, None] * H[None, :])
    late = r.times > 2.5
    # what remains at t > 2.5 s is the decaying transient and the cut's algebraic tail (4e-5)
    assert np.max(np.abs(r.q[late] - steady[late])) < 1e-4 * np.max(np.abs(steady))


def test_force_pulse_and_smoothed_flap_step(section):
    P = section("theodorsen")
    pulse = Excitation("one_minus_cosine", "plunge", 200.0, pulse_s=0.03)
    a = response(P, pulse, 0.3, 301, "residues_contour")
    b = response(P, pulse, 0.3, 301, "time_marching")
    assert rel(b.q, a.q) < 1e-3
    flap = Excitation("control_surface", "pitch", 0.01, pulse_s=0.02, shape="smoothed_step")
    c = response(P, flap, 0.3, 301, "residues_contour")
    d = response(P, flap, 0.3, 301, "time_marching")
    assert c.names == ("plunge",) and rel(d.q, c.q) < 1e-3
    static = -np.linalg.solve(P.T(np.array([0j]))[0][:1, :1].real, P.T(np.array([0j]))[0][:1, 1:].real * 0.01)
    assert np.sign(c.q[-1, 0]) == np.sign(static[0, 0])


def test_rational_method_rejects_phi_model(section):
    with pytest.raises(ResponseError, match="`method` = 'residues' needs a rational"):
        response(section("phi"), PITCH_IMPULSE, 0.1, 11, "residues")


@pytest.mark.parametrize("kwargs, match", [
    (dict(duration_s=0.0), "`duration_s` must be a finite number > 0"),
    (dict(duration_s=-1.0), "`duration_s` must be a finite number > 0"),
    (dict(n_times=1), "`n_times` must be an integer >= 2"),
    (dict(method="laplace"), "`method` must be one of bromwich, residues_contour"),
])
def test_bad_requests(section, kwargs, match):
    args = dict(duration_s=0.1, n_times=11, method="residues_contour") | kwargs
    with pytest.raises(ResponseError, match=match):
        response(section("phi"), PITCH_IMPULSE, **args)


def test_unknown_coordinate_and_bad_inputs(section):
    with pytest.raises(ResponseInputError, match="`coordinate` 'flap' is not a coordinate"):
        response(section("phi"), Excitation("impulse", "flap"), 0.1, 11)
    with pytest.raises(ResponseInputError, match="`input` must be one of"):
        Excitation("ramp", "pitch")
    with pytest.raises(ResponseInputError, match="`pulse_s` must be a finite number > 0"):
        Excitation("one_minus_cosine", "pitch", pulse_s=0.0)


def test_contour_crossing_a_root_is_rejected(section):
    P = section("theodorsen")
    roots = find_roots(response_system(P, PITCH_IMPULSE))
    lam = roots.s[np.argmax(roots.s.imag)]
    # the parabola mu (0.1309 - 0.1194 th^2 + 0.25 i th) through the root x + iy:
    # th = y/(0.25 mu) and 0.1309 mu - 0.1194 y^2/(0.0625 mu) = x
    x, y = lam.real, lam.imag
    mu = (x + np.sqrt(x * x + 4 * 0.1309 * 0.1194 * y * y / 0.0625)) / (2 * 0.1309)
    assert abs(InversionContour("parabola", float(mu), 8.0, 64).distance(lam)[0]) < 1e-9
    with pytest.raises(ContourChoiceError, match="crosses the root"):
        response(P, PITCH_IMPULSE, 0.5, 51, "residues_contour", contour="parabola", roots=roots,
                 contour_parameters={"mu_rad_s": float(mu)})
    with pytest.raises(ContourChoiceError, match="`contour` must be one of"):
        response(P, PITCH_IMPULSE, 0.5, 51, "residues_contour", contour="circle", roots=roots)


@pytest.mark.parametrize("shape", sorted(CONTOURS))
def test_closed_contour_count_matches_right_of(shape):
    # invariant: the argument principle on Gamma + arc counts exactly the points right_of says inside
    g = InversionContour(shape, 20.0, 4.0 if shape == "talbot" else 6.0, 64)
    pts = np.array([5.0 + 30j, -3.0 + 10j, 1.0 - 2j, -60.0 + 1j, 40.0 + 0j])

    class P(NEPProblem):
        n = 1

        @staticmethod
        def T(s):
            s = np.asarray(s, complex)
            return np.prod([s - p for p in pts], axis=0)[..., None, None]

    wc = winding_number(P(), closed_contour(g), 128)
    assert wc.resolved and wc.count == int(np.count_nonzero(g.right_of(pts)))
    s = g.curve(50)
    assert np.all(np.diff(s.imag) > 0)            # upwards


def test_plots(exact_responses):
    fig, ax = exact_responses["talbot"].plot()
    assert len(ax.lines) == 2
    fig, ax = exact_responses["talbot"].plot_contour()
    assert len(ax.lines) >= len(exact_responses["talbot"].contours) + 2


@pytest.fixture(scope="session")
def flap_section(section):
    """The typical section with a flap (hinge 1.6 semichords from the leading edge) and an
    illustrative flap inertia 0.5 kg m^2 and hinge stiffness for 300 rad/s (not from a source)."""
    from flutter.problem import FlutterProblem

    from flutter.casefile import load_case

    P = section("theodorsen")
    x_ea = load_case(ROOT / "cases" / "typical_section.toml").sections["structure"].model.x_ea
    M, K = np.zeros((3, 3)), np.zeros((3, 3))
    M[:2, :2], K[:2, :2] = P.M, P.K
    M[2, 2], K[2, 2] = 0.5, 0.5 * 300.0 ** 2
    exact = typical_section_model(x_ea, 1.6, theory="theodorsen")

    def make(theory):
        aero = exact if theory == "theodorsen" else jones(exact, coefficients="rt_jones")
        return FlutterProblem(M, None, K, aero, P.L, P.S, RHO, U_SECTION, names=("plunge", "pitch", "flap"))

    return make


@pytest.mark.parametrize("theory", ["theodorsen", "jones"])
def test_flap_pulse_every_method_agrees(flap_section, theory):
    P = flap_section(theory)
    ex = Excitation("control_surface", "flap", 0.01, pulse_s=0.02)
    methods = ["bromwich", "time_marching"] + (["residues", "state_space"] if theory == "jones" else [])
    ref = response(P, ex, 0.3, 601, "residues_contour")
    assert ref.names == ("plunge", "pitch")
    for m in methods:
        r = response(P, ex, 0.3, 601, m)
        # measured: bromwich 2e-11, residues 2e-12, time_marching 2e-8; state_space (the exact generator of
        # the 1 - cos input, inputs delta and delta' after the change of state) 1.7e-12; it was 1.5e-3 with
        # python-control's piecewise-linear delta, delta', delta'' (required: 1e-5)
        assert rel(r.q, ref.q) < (1e-9 if m == "state_space" else 1e-6), m


def test_state_space_flap_response_does_not_depend_on_the_output_grid(flap_section):
    """The exact generator of the 1 - cos flap input: 301 and 2401 output times give the residue sum
    to rounding (measured 5e-15, 1e-14; with sampled inputs 6.2e-3 and 9.7e-5)."""
    P = flap_section("jones")
    ex = Excitation("control_surface", "flap", 0.01, pulse_s=0.02)
    for n in (301, 2401):
        assert rel(response(P, ex, 0.3, n, "state_space").q, response(P, ex, 0.3, n, "residues").q) < 1e-10, n


def test_contour_crossing_the_cut_is_rejected(section):
    with pytest.raises(ContourChoiceError, match="crosses the negative real axis"):
        response(section("theodorsen"), PITCH_IMPULSE, 0.5, 51, "residues_contour", contour="talbot",
                 contour_parameters={"mu_rad_s": 10.0, "shift_rad_s": -5.0})


def test_time_domain_kernels_match_their_closed_forms():
    # invariants of the marcher's exponential sums: phi' of Stark's phi (k = 1, 3) to 1e-12 (measured), and
    # Wagner's rate against central differences of aero.theodorsen.wagner (cut integral, ~1e-13)
    from aero.theodorsen import wagner
    from flutter.response.march import _phi_rate_exponentials, _wagner_rate_exponentials, wagner_rate

    tau = np.linspace(0.0, 60.0, 301)
    for T, k in ((4.0, 1), (2.6, 3)):
        lam, alpha = _phi_rate_exponentials(T, k)
        approx = np.exp(np.outer(tau, lam)) @ alpha
        exact = -(k / T) * (1.0 + tau / T) ** (-k - 1)
        assert np.max(np.abs(approx - exact) / np.abs(exact)) < 1e-11
    t = np.linspace(0.5, 40.0, 80)
    h = 1e-4
    fd = (wagner(t + h) - wagner(t - h)) / (2 * h)
    assert np.max(np.abs(wagner_rate(t) - fd)) < 1e-7
    lam, alpha = _wagner_rate_exponentials()
    assert np.max(np.abs(np.exp(np.outer(t, lam)) @ alpha + 2.0 * wagner_rate(t))) < 1e-9
    fd0 = (wagner(np.array([2e-4])) - wagner(np.array([1e-4])))[0] / 1e-4
    assert wagner_rate(np.array([0.0]))[0] == pytest.approx(fd0, rel=1e-3)     # Phi(s) ~ 1/2 + s/8


@pytest.mark.parametrize("name", ["roger", "minimum_state"])
def test_cropped_delta_rational_fits_every_method(cropped_delta_case, cropped_delta_indicial, name):
    # 3-D rational fits of aero.rational (lag poles with residues of rank up to 5): residues, contour,
    # state space agree (measured <= 7e-11), for a force and for a flap input
    from aero.rational import fit
    from flutter.app import pipeline

    A = fit(name, cropped_delta_indicial)
    P = pipeline.flutter_problem(cropped_delta_case, aero=A).at(U=0.8 * 97.39, rho=1.225)
    for ex, methods in ((PITCH_IMPULSE, ("residues_contour", "state_space")),
                        (FLAP_PULSE, ("residues_contour", "state_space"))):
        ref = response(P, ex, 0.3, 301, "residues")
        assert ref.checks[0]["max_root_residual"] < 1e-4                # every eigenvalue a root of det T_uu
        scale = np.max(np.abs(ref.q), axis=0)
        for m in methods:
            assert np.max(np.abs(response(P, ex, 0.3, 301, m).q - ref.q) / scale) < 1e-8, (name, ex.kind, m)


@pytest.fixture(scope="module")
def one_window(section):
    """Theodorsen at 150 m/s, 51 output times on [0.01, 0.5] s in one window (window_ratio 100):
    the Bromwich reference, the automatic parabola and its scale."""
    P = section("theodorsen")
    roots = find_roots(response_system(P, PITCH_IMPULSE))
    ref = response(P, PITCH_IMPULSE, 0.5, 51, "bromwich", roots=roots, tol=1e-11)
    auto = response(P, PITCH_IMPULSE, 0.5, 51, "residues_contour", contour="parabola", roots=roots,
                    window_ratio=100.0)
    (g,) = auto.contours
    return P, roots, ref, g.mu


@pytest.mark.parametrize("factor", [0.5, 1.0, 2.0, 4.0])
def test_a_given_contour_scale_gives_the_automatic_result(one_window, factor):
    """A user's mu_rad_s gets its own truncation, nodes and (when too large for the window) shift,
    so 0.5 to 4 times the automatic scale agrees with the Bromwich line; before, the automatic
    truncation was reused (mu = 320 rad/s on the bundled case: 4.5 % off with an estimate of 9e-9)."""
    P, roots, ref, mu = one_window
    r = response(P, PITCH_IMPULSE, 0.5, 51, "residues_contour", contour="parabola", roots=roots,
                 window_ratio=100.0, contour_parameters={"mu_rad_s": factor * mu})
    assert r.message == "ok"
    assert r.contours[0].mu == pytest.approx(factor * mu)
    assert rel(r.q, ref.q) < 1e-9
    assert r.max_error_estimate < 1e-8


def test_a_scale_too_large_for_its_window_is_shifted_and_a_given_shift_refused(one_window):
    """mu = 16 x the automatic scale crosses the real axis beyond 12/t1: the contour is moved left
    (x0 = 12/t1) and stays accurate; the same scale with shift 0 given is refused with the reason."""
    P, roots, ref, mu = one_window
    r = response(P, PITCH_IMPULSE, 0.5, 51, "residues_contour", contour="parabola", roots=roots,
                 window_ratio=100.0, contour_parameters={"mu_rad_s": 16 * mu})
    (g,) = r.contours
    assert g.shift < 0 and g.shift + g.mu * 0.1309 == pytest.approx(12.0 / 0.5)
    assert rel(r.q, ref.q) < 1e-9
    with pytest.raises(ContourChoiceError, match=r"amplifies rounding by e\^.* give shift_rad_s <= -"):
        response(P, PITCH_IMPULSE, 0.5, 51, "residues_contour", contour="parabola", roots=roots,
                 window_ratio=100.0, contour_parameters={"mu_rad_s": 16 * mu, "shift_rad_s": 0.0})


def test_the_error_estimate_holds_the_truncation_bound(section):
    """A contour cut short (theta_max given) has ends that are not negligible: the estimate says so."""
    P = section("theodorsen")
    roots = find_roots(response_system(P, PITCH_IMPULSE))
    r = response(P, PITCH_IMPULSE, 0.5, 51, "residues_contour", contour="parabola", roots=roots,
                 window_ratio=100.0, contour_parameters={"mu_rad_s": 35.0, "theta_max": 3.0})
    ref = response(P, PITCH_IMPULSE, 0.5, 51, "bromwich", roots=roots, tol=1e-11)
    err = np.max(np.abs(r.q - ref.q))
    assert err > 1e-6                                   # truncated: really wrong
    assert r.max_error_estimate >= 0.1 * err             # and the estimate is of that size
    assert r.message.startswith("the contour integral did not reach tol")


def test_time_marching_checks_its_order_by_default(section):
    """The Richardson estimate assumes second order: by default three levels show the observed
    order and the message confirms it; two levels say the estimate is unverified; an order off 2
    says the estimate is unreliable."""
    from flutter.response.inversion import _order_message

    P = section("theodorsen")
    r = response(P, PITCH_IMPULSE, 0.25, 126, "time_marching", omega_h=0.04)
    (conv,) = r.checks
    assert len(conv["steps_s"]) == 3 and abs(conv["observed_order"][-1] - 2.0) < 0.5
    assert r.message == "ok"
    two = response(P, PITCH_IMPULSE, 0.25, 126, "time_marching", omega_h=0.04, levels=2)
    assert two.message.startswith("error estimate unverified")
    assert _order_message([2.3, 1.1]).startswith("observed order 1.10 of the time march, not 2")
    assert _order_message([float("nan")]).startswith("observed order nan")


def test_residues_counts_the_minimal_realization_of_the_problem_coordinates(cropped_delta_case, cropped_delta_indicial):
    # five flutter coordinates of six: fit("roger", indicial) has 15 lag states, restricted ranks
    # 3, 4, 4, 4 -> 2n + 15 = 25 roots (the unreduced 20-state sum gave 30); a full-rank Roger fit
    # (24 states, ranks 6) restricted to ranks 5, 5, 5, 5 -> 30 (not 34). Every root ||T v||/||T|| small.
    from aero.rational import FrequencyData, fit
    from flutter.app import pipeline

    A = fit("roger", cropped_delta_indicial)
    k = np.concatenate([[0.0], np.geomspace(0.01, 2.0, 24)])
    G = np.random.default_rng(0).standard_normal((2, A.n, A.n))
    Ak = A.A(1j * k)
    kk = 1j * k[:, None, None]
    data = FrequencyData(k, Ak + 0.05 * np.abs(Ak).max() * (G[0] + kk * G[1]) / (1 + kk), A.names, label="generic")
    B = fit("roger", data, n_lags=4, k_min=0.01, k_max=2.0)
    assert B.n_lag == 24
    for model, ranks in ((A, (3, 4, 4, 4)), (B, (5, 5, 5, 5))):
        P = pipeline.flutter_problem(cropped_delta_case, aero=model).at(U=0.8 * 97.39, rho=1.225)
        assert P.n == 5 and P.rational().pole_ranks == ranks and P.rational().n_lag == sum(ranks)
        r = response(P, PITCH_IMPULSE, 0.3, 31, "residues")
        assert r.roots.size == 2 * P.n + sum(ranks)
        check = r.checks[0]
        assert len(check["root_residuals"]) == r.roots.size and check["max_root_residual"] < 1e-6
