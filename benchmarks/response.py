"""Response accuracy and timings (docs/response.md, docs/validation.md): prints what it measured.

    PYTHONPATH=. python benchmarks/response.py
"""
import time

import numpy as np

from aero.rational import jones
from aero.transfer import typical_section_model
from flutter.app import pipeline
from flutter.casefile import load_case
from flutter.problem import problem_from_models, reference_area_m2
from flutter.response import Excitation, find_roots, response, response_system
from flutter.response.contours import CONTOURS


def rel(a, b):
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def section(theory):
    case = load_case("cases/typical_section.toml")
    modal = pipeline.modal_model(case)
    x = case.sections["structure"].model.x_ea
    exact = typical_section_model(x, theory="theodorsen")
    aero = {"theodorsen": exact, "phi": typical_section_model(x, theory="phi"),
            "jones": jones(exact, coefficients="rt_jones")}[theory]
    return problem_from_models(modal, aero, reference_area_m2(case, modal), 1.225, 150.0)


def main():
    ex = Excitation("impulse", "pitch", 1.0)
    P = section("theodorsen")
    t0 = time.perf_counter()
    b = response(P, ex, 0.5, 501, "bromwich", tol=1e-10)
    print(f"2-D exact Theodorsen, U = 150 m/s, pitch impulse: bromwich {time.perf_counter() - t0:.2f} s "
          f"(c = {b.contours[0].c:.3g}, h = {b.contours[0].h:.3g}, omega_max = {b.contours[0].omega_max:.3g} rad/s)")
    ref = b.coordinate("pitch")
    for shape in sorted(CONTOURS):
        t0 = time.perf_counter()
        r = response(P, ex, 0.5, 501, "residues_contour", contour=shape)
        print(f"  residues_contour {shape:9s}: {time.perf_counter() - t0:.3f} s, max|theta - bromwich|/max|theta| = "
              f"{rel(r.coordinate('pitch'), ref):.2e}, windows {len(r.contours)}, nodes "
              f"{[c.n_nodes for c in r.contours]}")
    exact = response(P, ex, 0.5, 501, "residues_contour")
    t0 = time.perf_counter()
    m = response(P, ex, 0.5, 501, "time_marching", levels=3)
    conv = m.checks[0]
    print(f"  time_marching: {time.perf_counter() - t0:.2f} s, error {rel(m.coordinate('pitch'), ref):.2e}, steps "
          f"{['%.3g' % h for h in conv['steps_s']]}, changes {['%.2e' % d for d in conv['max_change']]}, "
          f"observed order {conv['observed_order'][0]:.3f}")
    PJ = section("jones")
    rj = {mth: response(PJ, ex, 0.5, 501, mth, **({"tol": 1e-11} if mth == "bromwich" else {}))
          for mth in ("residues", "state_space", "bromwich", "residues_contour", "time_marching")}
    for mth, r in rj.items():
        print(f"R. T. Jones: {mth:16s} vs residues {rel(r.coordinate('pitch'), rj['residues'].coordinate('pitch')):.2e}")
    print("Against exact Theodorsen (U = 150 m/s, pitch impulse, 0 < t <= 0.5 s):")
    ex_roots = np.sort_complex(exact.roots[exact.roots.imag > 0])
    for name in ("phi", "jones"):
        Pm = section(name)
        r = response(Pm, ex, 0.5, 501, "residues" if name == "jones" else "residues_contour")
        roots = np.sort_complex(find_roots(response_system(Pm, ex)).s)
        roots = roots[roots.imag > 0]
        err = np.abs(roots - ex_roots) / np.abs(ex_roots)
        print(f"  {name:5s}: response error {rel(r.coordinate('pitch'), exact.coordinate('pitch')):.4f}; root errors "
              + ", ".join(f"{z:.4f} ({e:.2e})" for z, e in zip(roots, err)))
    print("  exact roots: " + ", ".join(f"{z:.4f}" for z in ex_roots))
    print("The same against airspeed (response error; root errors of the lower and upper structural branch):")
    for U in (50.0, 100.0, 150.0, 200.0):
        e = response(P.at(U=U), ex, 0.5, 501, "residues_contour")
        er = np.sort_complex(e.roots[e.roots.imag > 0])
        cells = []
        for name in ("phi", "jones"):
            Pm = section(name).at(U=U)
            r = response(Pm, ex, 0.5, 501, "residues_contour")
            rr = np.sort_complex(find_roots(response_system(Pm, ex)).s)
            rr = rr[rr.imag > 0]
            cells.append(f"{name} {rel(r.coordinate('pitch'), e.coordinate('pitch')):.4f} ("
                         + ", ".join(f"{x:.1e}" for x in np.abs(rr - er) / np.abs(er)) + ")")
        print(f"  U = {U:5.1f} m/s: " + "; ".join(cells))
    case = load_case("cases/cropped_delta.toml")
    ind = pipeline.indicial(case)
    from aero.transfer import AeroModel

    # Stark's phi model of the paper's indicial run (the case's default 3-D A(p) is phi_frequency)
    Pd = pipeline.flutter_problem(case, aero=AeroModel.from_indicial(ind)).at(U=0.8 * 97.39, rho=1.225)
    flap = Excitation("control_surface", "flap_rotation", 0.01, pulse_s=0.05)
    t0 = time.perf_counter()
    rc = response(Pd, flap, 1.0, 1001, "residues_contour")
    t_rc = time.perf_counter() - t0
    t0 = time.perf_counter()
    rm = response(Pd, flap, 1.0, 1001, "time_marching", indicial=ind)
    t_m = time.perf_counter() - t0
    scale = np.max(np.abs(rc.q), axis=0)
    raw = rm.checks[-1]
    print(f"Cropped delta, 0.8 U_F = {0.8 * 97.39:.1f} m/s, 1 - cos flap 0.01 rad / 0.05 s, 1000 output times:")
    print(f"  residues_contour {t_rc:.3f} s (roots included; docs/validation.md claims < 1 s: {t_rc:.2f} of it), "
          f"{rc.roots.size} roots, estimate {rc.max_error_estimate:.1e}")
    print(f"  time_marching {t_m:.2f} s; max |q_march - q_contour| / max |q| per coordinate: "
          f"{np.max(np.abs(rm.q - rc.q) / scale):.2e}")
    print(f"  raw indicial functions vs phi model over t <= {raw['t_end_s']:.3f} s: relative difference "
          f"{raw['relative_difference']:.2e}")
    Pu = section("phi").at(U=240.0)
    r = response(Pu, ex, 2.0, 4001, "residues_contour")
    g = r.roots[r.roots.real > 0][0]
    th, t = np.abs(r.coordinate("pitch")), r.times
    late = t > 1.0
    x, y = t[late], th[late]
    pk = (y[1:-1] > y[:-2]) & (y[1:-1] > y[2:])
    slope = np.polyfit(x[1:-1][pk], np.log(y[1:-1][pk]), 1)[0]
    print(f"Above flutter (phi model, 240 m/s): growing root {g:.4f}, envelope rate {slope:.4f} 1/s "
          f"({abs(slope - g.real) / g.real:.2e} relative)")


if __name__ == "__main__":
    main()
