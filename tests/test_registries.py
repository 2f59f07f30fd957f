"""Registries of specs: a fit form and an inversion contour added at run time
by this module only, driven through the `rfa` and `response` commands of a case file, and every
entry of the live registries (built-in and new) through the same contract tests.

Nothing of the project is changed: the new entries are implemented here and registered by the
``new_entries`` fixture, which restores the registries afterwards.
"""
from __future__ import annotations

import inspect
import json
import math
import warnings

import numpy as np
import pytest

from aero import rational as rfa
from aero.registry import Registry, Spec, UnusedOptionWarning, keyword_options
from aero.transfer import check_transfer_model, typical_section_model
from conftest import ROOT, run_cli, write_case

U_SECTION, RHO = 150.0, 1.225


def _section_problem(aero):
    """The typical section's structure with ``aero`` at 150 m/s (as tests/test_response.py)."""
    from flutter.app import pipeline
    from flutter.casefile import load_case
    from flutter.problem import problem_from_models, reference_area_m2

    case = load_case(ROOT / "cases" / "typical_section.toml")
    modal = pipeline.modal_model(case)
    return problem_from_models(modal, aero, reference_area_m2(case, modal), RHO, U_SECTION)


def _x_ea():
    from flutter.casefile import load_case

    return load_case(ROOT / "cases" / "typical_section.toml").sections["structure"].model.x_ea

# ----------------------------------------------------------------------------- a new fit form

BETA = 0.3


def pade(source, *, beta: float = BETA, k_min: float = 0.01, k_max: float = 2.0, n_k: int = 24, k_fit=None):
    """A(p) = A0 + A1 p + A2 p^2 + A3 p/(p + beta), beta fixed, by linear least squares on A(ik)."""
    from aero.rational.sources import entry_errors

    k = np.geomspace(k_min, k_max, n_k) if k_fit is None else np.asarray(k_fit, float)
    A = np.asarray(source.A(1j * k))                       # (n_k, n, n)
    n = A.shape[-1]
    p = 1j * k
    basis = np.stack([np.ones_like(p), p, p * p, p / (p + beta)], axis=1)       # (n_k, 4)
    M = np.vstack([basis.real, basis.imag])
    Y = np.concatenate([A.real, A.imag]).reshape(2 * k.size, n * n)
    X = np.linalg.lstsq(M, Y, rcond=None)[0].reshape(4, n, n)
    A0, A1, A2, A3 = X
    model = rfa.RationalModel(method="pade", names=tuple(getattr(source, "names", None) or
                                                         [f"q{i + 1}" for i in range(n)]),
                              A0=A0, A1=A1, A2=A2, D=A3, R=-beta * np.eye(n), E=np.eye(n),
                              lags=[beta], lag_matrices=[A3], k=k, A_data=A,
                              source="test", options={"beta": beta})
    from dataclasses import replace

    return replace(model, fit_error=entry_errors(model.A(1j * k), A))


PADE = rfa.FitSpec("pade", pade, "one-lag Pade-like form with beta fixed (test module)",
                   returns_rational=True, needs_lags=False, transfer=False)

# ----------------------------------------------------------------------------- a new contour


def _square(th):
    th = np.asarray(th, dtype=complex)
    # 1/2 - theta^2/4 + i theta/2: Re -> -inf, Im increasing; the branch point s = 0 (theta = i +- 1)
    # is not the critical point theta = i of the map
    return (1.0 + 1j * th) ** 2 / 4.0 + 0.25


def _dsquare(th):
    th = np.asarray(th, dtype=complex)
    return 1j * (1.0 + 1j * th) / 2.0


def _square_theta(im):
    return 2.0 * np.asarray(im, float)


def _square_preimages(z):
    r = np.sqrt(4.0 * np.asarray(z, complex) - 1.0)
    return np.stack([1j * (1.0 - r), 1j * (1.0 + r)])


def _contour_spec():
    from flutter.response.contours import ContourSpec

    return ContourSpec("square_parabola", _square, "shifted parabola (1 + i theta)^2/4 + 1/4 (test module)", options=(),
                       dzeta=_dsquare, theta_of_imag=_square_theta, preimages=_square_preimages)


@pytest.fixture
def new_entries():
    """Register the new fit and contour; restore every registry afterwards."""
    from flutter.response import METHODS
    from flutter.response.contours import CONTOURS, register_contour

    saved = [(r, r.snapshot()) for r in (rfa.FITS, METHODS, CONTOURS)]
    rfa.register(PADE)
    register_contour(_contour_spec())
    try:
        yield
    finally:
        for r, snap in saved:
            r.restore(snap)


def test_fixture_restores_the_registries(new_entries):
    from flutter.response.contours import CONTOURS

    assert "pade" in rfa.FITS and "square_parabola" in CONTOURS


def test_registries_are_back_to_the_built_in_entries():
    from flutter.response.contours import CONTOURS

    assert "pade" not in rfa.FITS and "square_parabola" not in CONTOURS


# ----------------------------------------------------------------------------- through the commands


def _case_text():
    text = (ROOT / "cases" / "typical_section.toml").read_text()
    lines = []
    for line in text.splitlines():
        if line.startswith("methods = ["):
            line = 'methods = ["pade", "roger"]'
        elif line.startswith("coefficients = "):
            continue
        elif line.startswith("model = \"case\""):
            line = 'model = "pade"'
        elif line.startswith("contour = "):
            line = 'contour = "square_parabola"'
        lines.append(line)
    return "\n".join(lines) + "\n"


def test_new_fit_and_contour_through_rfa_and_response(new_entries, tmp_path, capsys):
    case = write_case(tmp_path, _case_text())
    code, _out, err = run_cli(["rfa", case, "--json", tmp_path / "rfa.json"], capsys)
    assert code == 0, err
    payload = json.loads((tmp_path / "rfa.json").read_text())
    fits = {f["method"]: f for f in payload["fits"]}
    assert set(fits) == {"pade", "roger"}
    assert fits["pade"]["n_lag"] >= 1 and fits["pade"]["fit_error_max"] < 0.05
    assert fits["pade"]["fit_options"] == {"beta": BETA}

    code, _out, err = run_cli(["response", case, "--json", tmp_path / "response.json"], capsys)
    assert code == 0, err
    r = json.loads((tmp_path / "response.json").read_text())
    assert r["method"] == "residues_contour"
    assert r["contour"]["shape"] == "square_parabola"
    assert {w["shape"] for w in r["contour"]["windows"]} == {"square_parabola"}
    assert r["model"] == "pade" and r["message"] == "ok"
    assert all(c["winding_count"] == c["roots_enclosed"] - c["lag_poles_enclosed"]
               for c in r["checks"] if c.get("check") == "enclosed_roots")


def test_the_same_case_is_refused_without_the_registrations(tmp_path, capsys):
    """The choices are read from the live registries when the case is read, not at import."""
    case = write_case(tmp_path, _case_text())
    code, _out, err = run_cli(["rfa", case, "--json", tmp_path / "rfa.json"], capsys)
    assert code == 2
    assert "pade" in err and "valid: jones, roger, minimum_state, phi_frequency" in err


def test_new_response_agrees_with_the_residue_sum(new_entries):
    """The registered fit through the registered contour against the rational residue sum."""
    from flutter.response import Excitation, response

    P = _section_problem(pade(typical_section_model(_x_ea(), theory="theodorsen")))
    exc = Excitation("impulse", "pitch", 1.0)
    ref = response(P, exc, 0.5, 201, "residues")
    got = response(P, exc, 0.5, 201, "residues_contour", contour="square_parabola")
    scale = np.max(np.abs(ref.q))
    assert np.max(np.abs(got.q - ref.q)) < 1e-6 * scale


# ----------------------------------------------------------------------------- contracts, every entry


def _fit_names():
    return [*rfa.FITS, "pade"]


def _fit_spec(name):
    return PADE if name == "pade" else rfa.FITS[name]


@pytest.mark.parametrize("name", _fit_names())
def test_fit_spec_options_match_the_signature(name):
    spec = _fit_spec(name)
    assert spec.options == keyword_options(spec.func)
    assert spec.summary and "\n" not in spec.summary
    assert isinstance(spec.returns_rational, bool) and isinstance(spec.needs_lags, bool)


@pytest.mark.parametrize("name", _fit_names())
def test_fit_options_are_checked(new_entries, name):
    src = typical_section_model(-0.2, theory="theodorsen")
    with pytest.raises(ValueError, match="unknown fit option.*'no_such_option'.*valid: .*n_lags"):
        rfa.fit(name, src, no_such_option=1)
    other = next(o for o in rfa.FITS.all_options() if o not in rfa.FITS[name].options)
    with pytest.warns(UnusedOptionWarning, match=f"'{other}'"):
        try:
            rfa.fit(name, src, **{other: None})
        except Exception:   # the warning comes before the fit; a None value may not suit it
            pass


@pytest.mark.parametrize("name", _fit_names())
def test_every_fit_satisfies_the_transfer_model_contract(new_entries, name):
    src = typical_section_model(-0.2, theory="theodorsen")
    spec = rfa.FITS[name]
    own = rfa.FITS.only_own(name, dict(n_lags=2, k_min=0.05, k_max=2.0, n_k=12, coefficients="rt_jones"))
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnusedOptionWarning)
        model = rfa.fit(name, src, **own)
    p = np.array([0.3 + 0.7j, 1.0 + 0.2j, 0.05 + 1.5j])
    rep = check_transfer_model(model, p)
    assert rep["shape_ok"] and rep["conjugate_error"] < 1e-12 and rep["derivative_error"] < 1e-5
    k = np.geomspace(0.01, 2.0, 9)
    assert np.all(np.isfinite(model.A(1j * k)))
    assert isinstance(model, rfa.RationalModel) == spec.returns_rational


def _contour_names():
    from flutter.response.contours import CONTOURS

    return [*CONTOURS, "square_parabola"]


@pytest.mark.parametrize("name", _contour_names())
def test_every_contour_inverts_a_known_transform(new_entries, name):
    """1/(s + 1) -> e^-t on [0.5, 2] s: the trapezoidal rule on Gamma plus the residue at -1 when
    Gamma passes left of it; Gamma crosses the positive real axis (right half plane)."""
    from flutter.response.contours import CONTOURS, choose_contour

    spec = CONTOURS[name]
    assert spec.options == () and spec.summary
    th = np.linspace(-2.0, 2.0, 41)
    assert np.all(np.diff(spec.zeta(th).imag) > 0)                         # Im zeta increasing
    assert abs(spec.zeta(0j).imag) < 1e-15 and spec.zeta(0j).real > 0       # crosses the positive axis
    assert np.allclose(spec.zeta(-th), np.conj(spec.zeta(th)))
    assert np.allclose(spec.theta_of_imag(spec.zeta(th).imag), th)
    t = np.linspace(0.5, 1.0, 5)
    gamma, _d = choose_contour(name, 0.5, 1.0, [-1.0 + 0j], tol=1e-10)
    assert gamma.point(0.0).real > 0
    assert not gamma.right_of(np.array([-1.0 + 0j]))[0]      # -1 lies left of Gamma: no residue

    def invert(n_nodes):
        g = type(gamma)(gamma.shape, gamma.mu, gamma.theta_max, n_nodes, gamma.t_window, gamma.shift)
        s, w = g.nodes()
        return np.real(np.exp(np.outer(t, s)) @ (w / (s + 1.0)))

    n = gamma.n_nodes            # doubled until two node sets agree, as residues_contour does
    f = invert(n)
    while n < 8192:
        n *= 2
        f, prev = invert(n), f
        if np.max(np.abs(f - prev)) < 1e-10:
            break
    assert np.max(np.abs(f - np.exp(-t))) < 1e-8, (name, n)


def _method_names():
    from flutter.response import METHODS

    return list(METHODS)


@pytest.mark.parametrize("name", _method_names())
def test_inversion_method_spec_and_its_options(name):
    from flutter.response import METHODS, Excitation, ResponseError, response

    spec = METHODS[name]
    sig = inspect.signature(spec.func)
    assert spec.options == keyword_options(spec.func)
    assert not any(p.kind == p.VAR_KEYWORD for p in sig.parameters.values()), "no **_ignored"
    assert spec.summary and isinstance(spec.needs_rational, bool)
    P = _section_problem(rfa.jones(typical_section_model(_x_ea(), theory="theodorsen"), coefficients="rt_jones"))
    exc = Excitation("impulse", "pitch", 1.0)
    with pytest.raises(ResponseError, match="unknown inversion method option.*'contuor'.*valid: .*contour"):
        response(P, exc, 0.2, 41, name, contuor="talbot")
    other = next(o for o in METHODS.all_options() if o not in spec.options)
    with pytest.warns(UnusedOptionWarning, match=f"'{other}'"):
        try:
            response(P, exc, 0.2, 41, name, **{other: None})
        except Exception:
            pass


def test_registry_mechanics():
    reg = Registry("thing", Spec, KeyError)

    def f(x, *, a=1, b=2):
        return x + a + b

    spec = reg.register(Spec("f", f, "adds"))
    assert spec.options == ("a", "b") and reg["f"](1, a=0) == 3
    with pytest.raises(ValueError, match="registered already"):
        reg.register(Spec("f", f))
    with pytest.raises(TypeError):
        reg.register("f")
    with pytest.raises(KeyError):
        reg.spec("g")
    reg.register(Spec("g", lambda x, *, c=0: x + c))
    assert reg.options_for("f", {"a": 1}) == {"a": 1}
    with pytest.warns(UnusedOptionWarning, match="'c'"):
        assert reg.options_for("f", {"a": 1, "c": 2}) == {"a": 1}
    with pytest.raises(KeyError, match="unknown thing option"):
        reg.options_for("f", {"d": 1})
    snap = reg.snapshot()
    reg.unregister("g")
    assert list(reg) == ["f"]
    reg.restore(snap)
    assert list(reg) == ["f", "g"] and reg.names() == ("f", "g")
    assert reg.only_own("f", {"a": 1, "c": 2}) == {"a": 1}
    assert math.isfinite(len(reg))


# ----------------------------------------------------------------------------- flutter methods, structures


def test_flutter_methods_registry_holds_state_space():
    from flutter.sweep.methods import METHODS, solver_for
    from flutter.sweep.state_space import state_space_sweep

    assert list(METHODS) == ["nonlinear", "k", "pk", "state_space"]
    assert METHODS["state_space"].func is state_space_sweep and METHODS["state_space"].needs_rational
    assert not any(METHODS[m].needs_rational for m in ("nonlinear", "k", "pk"))
    exact = typical_section_model(-0.2, theory="theodorsen")
    assert solver_for(exact) == "nonlinear" and solver_for(rfa.jones(exact, coefficients="rt_jones")) == "state_space"
    assert all(s.summary and s.title for s in METHODS.values())


def test_state_space_needs_a_rational_transfer(tmp_path, capsys):
    text = (ROOT / "cases" / "typical_section.toml").read_text()
    bad = text + '\n[flutter]\nmethod = "state_space"\n'   
    code, _out, err = run_cli(["flutter", write_case(tmp_path, bad)], capsys)
    assert code == 2 and "`flutter.method` = 'state_space' needs a rational A(p)" in err, err
    case = write_case(tmp_path, text, "ok.toml")
    code, _out, err = run_cli(["flutter", case, "--method", "state_space"], capsys)
    assert code == 2 and "--method = 'state_space' needs a rational A(p)" in err, err
    code, _out, err = run_cli(["flutter", case, "--method", "p-k"], capsys)
    assert code == 2 and "--method must be one of nonlinear, k, pk, state_space" in err, err


def test_structure_kinds_say_what_they_are():
    from flutter.casefile.structure import STRUCTURE_KINDS

    assert list(STRUCTURE_KINDS) == ["typical_section", "plate", "beam", "matrices", "fe_modes"]
    for spec in STRUCTURE_KINDS.values():
        assert callable(spec.func) and callable(spec.build) and spec.prose and spec.summary
    assert [n for n, s in STRUCTURE_KINDS.items() if s.uses_modes] == ["plate", "matrices"]
    assert [n for n, s in STRUCTURE_KINDS.items() if s.cost is not None] == ["plate", "beam", "fe_modes"]


def test_a_registered_transfer_gets_its_reason_in_the_report(new_entries):
    """A fit registered with ``transfer=True`` is a 3-D [aero] transfer whose reason in the report
    comes from its spec (the built-in choices keep their measured reasons)."""
    from types import SimpleNamespace

    from dataclasses import replace
    from flutter.app.report import _aero_model_record

    rfa.register(replace(PADE, transfer=True), replace=True)
    case = SimpleNamespace(aero=SimpleNamespace(model="stark", transfer="pade"))
    record = _aero_model_record(case, object())
    assert record == {"model": "pade", "why": "selected by `aero.transfer` = 'pade': " + PADE.summary}
    case.aero.transfer = "roger"
    assert "4 lags" in _aero_model_record(case, object())["why"]


def test_a_registered_pressure_scheme_runs_from_the_shared_march():
    """A pressure scheme is one spec: a scheme registered at run time (here Stark's, under another
    name and without the shifted origin of the T fit) runs from the same march as the built-in
    ones and is a choice of `[aero] pressure`; the registry is restored afterwards."""
    from dataclasses import replace

    from aero.grid import Planform, make_grid
    from aero.indicial import PRESSURES, solve_indicial_schemes
    from aero.modes import stark_modes

    saved = PRESSURES.snapshot()
    try:
        PRESSURES.register(replace(PRESSURES["stark"], name="stark_unshifted", shifted_origin=False))
        g = make_grid(Planform.from_aspect_ratio(3.0, 1.0), 6, 4)
        out = solve_indicial_schemes(g, stark_modes()[:2], n_steps=20, pressures=("stark", "stark_unshifted"))
        a, b = out["stark"], out["stark_unshifted"]
        np.testing.assert_allclose(b.K, a.K, rtol=0, atol=0)          # the same sums, the same function
        assert b.pressure == "stark_unshifted"
        np.testing.assert_allclose(a.fit_time, b.fit_time - b.fit_time[0], rtol=0, atol=1e-15)
        from flutter.casefile.loader import parse_case

        import tomllib

        case = tomllib.loads((ROOT / "cases" / "rectangular_ar3.toml").read_text())
        case.setdefault("aero", {})["pressure"] = "stark_unshifted"
        assert parse_case(case, "x.toml").aero.pressure == "stark_unshifted"
    finally:
        PRESSURES.restore(saved)
    assert "stark_unshifted" not in PRESSURES
