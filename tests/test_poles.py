"""Poles in the flutter.nep problem contract, the 1 x 1 residual, and lag poles/roots by name."""
import importlib
import inspect
import json
import pkgutil
from types import SimpleNamespace

import numpy as np
import pytest

import flutter
from flutter.nep import (Circle, MatrixFunctionProblem, NEPProblem, newton, poles_inside, relative_residual, solve,
                         winding_number)
from tests.conftest import ROOT, run_cli, write_case


def _problem_classes():
    out = []
    for info in pkgutil.walk_packages(flutter.__path__, "flutter."):
        if info.name.endswith("__main__"):
            continue
        mod = importlib.import_module(info.name)
        for _name, cls in inspect.getmembers(mod, inspect.isclass):
            if cls.__module__ == mod.__name__ and callable(getattr(cls, "T", None)) and "dT" in dir(cls):
                out.append(cls)
    return out


def test_every_problem_class_of_flutter_derives_from_nep_problem():
    classes = _problem_classes()
    names = {c.__name__ for c in classes}
    assert {"FlutterProblem", "MatrixFunctionProblem", "PolynomialProblem", "MappedProblem", "ResponseSystem",
            "_OverS2"} <= names
    assert [c.__name__ for c in classes if not issubclass(c, NEPProblem)] == []


def test_a_problem_without_poles_is_refused():
    class Bare:
        n = 1

        def T(self, s):
            return np.asarray(s, complex)[..., None, None] - 1.0

        def dT(self, s):
            return np.ones(np.shape(s) + (1, 1), complex)

    with pytest.raises(ValueError, match="NEPProblem"):
        solve(Bare(), Circle(0, 2))
    with pytest.raises(AttributeError):
        winding_number(Bare(), Circle(0, 2))


@pytest.fixture(scope="module")
def section():
    """The bundled typical section at 150 m/s with R. T. Jones's model."""
    from aero.rational import jones
    from aero.transfer import typical_section_model
    from flutter.app import pipeline
    from flutter.casefile import load_case
    from flutter.problem import problem_from_models, reference_area_m2

    case = load_case(ROOT / "cases" / "typical_section.toml")
    modal = pipeline.modal_model(case)
    x_ea = case.sections["structure"].model.x_ea
    fit = jones(typical_section_model(x_ea, theory="theodorsen"), coefficients="rt_jones")
    return problem_from_models(modal, fit, reference_area_m2(case, modal), 1.225, 150.0)


def test_wrappers_pass_the_poles_on(section):
    from flutter.options import FlutterOptions
    from flutter.response import Excitation, response_system
    from flutter.response.inversion import _OverS2
    from flutter.sweep.tracking import default_region

    P = section
    s, r = P.poles()
    U, L = P.U, P.L
    assert np.allclose(np.sort(s.real), np.sort(np.linalg.eigvals(P.aero.R).real * U / L))
    assert np.all(r == 1)
    sys_free = response_system(P, Excitation("impulse", "pitch", 1.0))
    assert np.array_equal(sys_free.poles()[0], s) and np.array_equal(sys_free.poles()[1], r)
    over = _OverS2(sys_free, 7.0)
    so, ro = over.poles()
    assert np.array_equal(so[:-1], s) and so[-1] == -7.0 and ro[-1] == 2 * P.n
    reg = default_region(P, FlutterOptions())
    zs, zr = reg.mapped(P).poles()
    assert np.allclose(reg.s(zs), np.tile(s, 3)) and np.array_equal(zr, np.tile(r, 3))
    # flap-reduced T_uu: the ranks restricted to the unknown coordinate (here still 1 each)
    sys_flap = response_system(P, Excitation("control_surface", "pitch", 0.01, pulse_s=0.05))
    sf, rf = sys_flap.poles()
    assert sys_flap.n == 1 and sf.size == rf.size and np.all((rf >= 1) & (rf <= 1))


def test_find_roots_of_a_one_by_one_system_without_padding(section):
    from flutter.response import Excitation, find_roots, response_system

    system = response_system(section, Excitation("control_surface", "pitch", 0.01, pulse_s=0.05))
    roots = find_roots(system)
    assert system.n == 1 and roots.V.shape[0] == 1
    assert roots.found == roots.count == 1 and roots.s.size == 2    # the plunge pair of T_uu (upper one counted)
    assert np.max(roots.residuals) < 1e-13
    assert np.allclose(np.abs(system.T(roots.s)[:, 0, 0]) / np.abs(roots.s * system.dT(roots.s)[:, 0, 0]), 0,
                       atol=1e-13)


def _rank_r_pole(r, n=4, p=-1.0):
    c = 0.3 * (1.0 + np.arange(r))            # zeros at p - c_k, one per rank
    d = np.zeros(n)
    d[:r] = c

    def T(s):
        s = np.asarray(s, complex)
        return np.eye(n) + (d / (s - p)[..., None])[..., None] * np.eye(n)

    def dT(s):
        s = np.asarray(s, complex)
        return (-d / ((s - p) ** 2)[..., None])[..., None] * np.eye(n)

    return T, dT, p - c


@pytest.mark.parametrize("r", [1, 2, 3])
def test_count_around_a_pole_of_rank_r(r):
    T, dT, zeros = _rank_r_pole(r)
    P = MatrixFunctionProblem(4, T, dT, pole_s=[-1.0], pole_ranks=[r])
    alone = Circle(-1.0, 0.1)                          # the pole only
    wc = winding_number(P, alone)
    assert (wc.count, wc.poles, wc.zeros) == (-r, r, 0)
    both = Circle(-1.0 - 0.5, 1.2)                     # the pole and its r zeros
    wc = winding_number(P, both)
    assert (wc.count, wc.poles, wc.zeros) == (0, r, r) and poles_inside(P, both) == r
    res = solve(P, both, "beyn")
    assert res.ok and res.count == res.n_inside == r
    assert np.allclose(np.sort(res.eigenvalues.real), np.sort(zeros))
    # a problem that forgets its pole counts nothing: the declaration is what makes the count right
    forgot = MatrixFunctionProblem(4, T, dT)
    assert solve(forgot, both, "beyn").count == 0


def test_one_by_one_residual_is_small_at_a_root_and_large_elsewhere():
    P = MatrixFunctionProblem(1, lambda s: (np.asarray(s, complex) ** 2 + 4.0)[..., None, None],
                              lambda s: (2.0 * np.asarray(s, complex))[..., None, None])
    lam, v, w, res, it, conv = newton(P, 1.9j)
    assert conv and abs(lam - 2j) < 1e-13 and res < 1e-14
    one = np.ones((1, 1), complex)
    at = lambda z: relative_residual(P.T(np.array([z])), P.dT(np.array([z])), np.array([z]), one)[0]
    assert at(2j) < 1e-15
    assert at(3j) > 0.1 and at(1.0) > 0.1
    assert 0.04 < at(2.1j) < 0.06              # ~ |lam - root|/|lam| near a root


# ----------------------------------------------------------------------------- names: lag poles and roots


SECTION = (ROOT / "cases" / "typical_section.toml").read_text().split("[response]")[0]


def _response_json(tmp_path, capsys, model):
    body = ('speed_m_s = 150.0\ndensity_kg_m3 = 1.225\ninput = "impulse"\ncoordinate = "pitch"\namplitude = 1.0\n'
            f'duration_s = 0.2\nn_times = 51\nmethod = "residues_contour"\ncontour = "hyperbola"\nmodel = "{model}"\n')
    path = write_case(tmp_path, SECTION + "\n[response]\n" + body)
    code, _out, err = run_cli(["response", path, "--json", tmp_path / "r.json"], capsys)
    assert code == 0, err
    return path, json.loads((tmp_path / "r.json").read_text())


def test_response_json_lag_poles_and_lag_roots_of_a_rational_model(tmp_path, capsys):
    from flutter.app.responses import response_problem
    from flutter.casefile import load_case

    path, d = _response_json(tmp_path, capsys, "jones")
    P = response_problem(load_case(path))
    poles = np.array([complex(*z) for z in d["lag_poles"]])
    expect = np.linalg.eigvals(np.asarray(P.aero.R, float)) * P.U / P.L
    assert poles.size == expect.size == 2
    assert np.allclose(np.sort_complex(poles), np.sort_complex(expect), rtol=1e-12, atol=0)
    roots = np.array([complex(*z) for z in d["lag_roots"]])
    assert roots.size == 2 and np.all(roots.real < 0)
    assert np.min(np.abs(roots + 36.79)) < 0.01 and np.min(np.abs(poles + 45.0)) < 0.01  # docs' numbers
    for z in roots:                                    # zeros of det T: ||T v|| small, v the null vector
        Tz = P.T(np.array([z]))[0]
        v = np.linalg.svd(Tz)[2][-1].conj()
        assert relative_residual(Tz[None], P.dT(np.array([z])), np.array([z]), v[None])[0] < 1e-10
        assert np.min(np.abs(z - poles)) > 1e-6 * abs(z)   # a zero, not the pole beside it


def test_response_json_of_a_cut_model_has_no_lag_poles(tmp_path, capsys):
    _path, d = _response_json(tmp_path, capsys, "case")
    assert d["lag_poles"] == [] and d["lag_roots"] == [] and "lag_roots" in d


def test_branch_cut_follows_from_the_model():
    from aero.rational import jones
    from aero.transfer import typical_section_model
    from flutter.plots.comparison import draws_branch_cut as comparison_cut
    from flutter.plots.response import draws_branch_cut
    from flutter.response.inversion import has_branch_cut

    phi = typical_section_model(-0.2, theory="phi", T=4.0, k=1)
    theo = typical_section_model(-0.2, theory="theodorsen")
    fit = jones(theo, coefficients="rt_jones")
    assert has_branch_cut(phi) and has_branch_cut(theo) and not has_branch_cut(fit)
    assert draws_branch_cut(SimpleNamespace(branch_cut=True)) and not draws_branch_cut(SimpleNamespace(branch_cut=False))
    rational, cut = SimpleNamespace(rational=True), SimpleNamespace(rational=False)
    assert not comparison_cut(SimpleNamespace(models=(rational,)))
    assert comparison_cut(SimpleNamespace(models=(rational, cut)))
