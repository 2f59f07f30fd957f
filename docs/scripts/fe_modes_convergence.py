"""The cropped delta's Ritz plate modes as scattered FE nodes, surface-splined: the error of the
generalized aerodynamic matrix A(ik) (and, with --flutter, of the flutter speed) against the number
of nodes, printed as markdown (docs/validation.md, "FE modes through splines").

The plate's natural modes of the flutter coordinates (plunge, bending, pitch, pitch_bending,
flap_rotation; flap_plunge held, as in cases/cropped_delta.toml) are sampled at n_wing random
points of the planform off the flap and n_flap points on the flap (seeded), written to a neutral
modal file, and read back through a case with `kind = "fe_modes"`, one surface spline for the wing
and one for the flap. A(ik) is compared with T^T A_plate(ik) T, T the natural modes per unit of the
file's coordinates; the error is max |dA| / max |A|.
Run: python docs/scripts/fe_modes_convergence.py [--flutter]
"""
from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np
import scipy.linalg

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from aero.oscillating import oscillating_transfer  # noqa: E402
from flutter.casefile.loader import load_case  # noqa: E402
from structures.fe_modes import write_modal_file  # noqa: E402

DELTA = ROOT / "cases" / "cropped_delta.toml"
KEEP = ("plunge", "bending", "pitch", "pitch_bending", "flap_rotation")
K_VALUES = (0.1, 0.5, 1.0)


def delta_modes():
    """(case, the five polynomial shapes, natural modes Phi (5 x 5, mass-normalized), omega [rad/s])."""
    case = load_case(DELTA)
    model = case.sections["structure"].modal_model(case)
    idx = [model.names.index(n) for n in KEEP]
    M, K = model.M[np.ix_(idx, idx)], model.K[np.ix_(idx, idx)]
    lam, phi = scipy.linalg.eigh(K, M)
    return case, tuple(model.shapes[i] for i in idx), phi, np.sqrt(lam)


def write_delta_file(path, n_wing, n_flap, seed=0):
    """Sample the natural modes at n_wing random nodes off the flap, n_flap on it, and the edge
    nodes (``edge_nodes``); returns (path, T) with h_fe = sum_n T_nr h_n."""
    case, shapes, phi, omega = delta_modes()
    pf, L, flap = case.planform, case.reference_length_m, case.control_surfaces[0]
    rng = np.random.default_rng(seed)

    def on_flap(x, eta):
        return (eta >= flap.eta_inner) & (eta <= flap.eta_outer) & (x >= flap.x_hinge)

    pts = []
    for want, inside in ((n_wing, False), (n_flap, True)):
        got = []
        while len(got) < want:
            eta = rng.uniform(0, 1, 4 * want + 8)
            x = rng.uniform(0, 2, eta.size)
            ok = pf.contains(x, eta * pf.semispan) & (on_flap(x, eta) == inside)
            got.extend(zip(x[ok], eta[ok]))
        pts.extend(got[:want])
    # an FE mesh has nodes on its edges: the wing's perimeter (root, leading and trailing edges, tip)
    # and the flap's corners, so that the splines interpolate rather than extrapolate there
    m = max(4, int(round(np.sqrt(n_wing))))
    e = np.linspace(0, 1, m)
    edge = [(pf.x_le(v * pf.semispan), v) for v in e] + [(2.0, v) for v in e]
    edge += [(xx, 0.0) for xx in np.linspace(0, 2, m)[1:-1]]
    edge += [(xx, 1.0) for xx in np.linspace(pf.x_le(pf.semispan), 2, 4)[1:-1]]
    edge += [(xx, v) for xx in (flap.x_hinge, 2.0) for v in (flap.eta_inner, flap.eta_outer)]
    pts.extend(edge)
    x, eta = np.array(pts).T
    keep = np.ones(x.size, bool)
    keep[n_wing + n_flap:] = [not any(np.hypot(xx - a, vv - c) < 1e-9 for a, c in edge[:k])
                              for k, (xx, vv) in enumerate(edge)]
    x, eta = x[keep], eta[keep]
    fl = on_flap(x, eta)
    H = np.column_stack([s.value(x, eta) * (fl if s.region != "wing" else 1.0) for s in shapes])   # (nodes, 5)
    mask = [fl if s.region != "wing" else np.ones_like(fl) for s in shapes]
    Hx = np.column_stack([s.slope(x, eta) * m for s, m in zip(shapes, mask)])                  # dh/dx
    d = 1e-6
    Hy = np.column_stack([(s.value(x, eta + d) - s.value(x, eta - d)) / (2 * d * pf.semispan) * m
                          for s, m in zip(shapes, mask)])                                     # dh/dy
    scale = np.array([0.01, 0.03, -0.002, 0.5, 0.07])          # any units per modal coordinate
    Z = (H @ phi) * L * scale                                   # z [m] per unit q_fe
    RX, RY = (Hy @ phi) * scale, -(Hx @ phi) * scale            # R_x = dz/dy, R_y = -dz/dx [rad]
    zero = np.zeros_like(Z.T)
    xyz = np.column_stack([x * L, eta * pf.semispan * L, np.zeros_like(x)])
    write_modal_file(path, units="SI", node_ids=np.arange(x.size) + 1, node_xyz=xyz,
                     shapes=np.stack([zero, zero, Z.T, RX.T, RY.T, zero], axis=2),
                     frequencies_hz=omega / (2 * np.pi), generalized_mass=scale**2, symmetry="symmetric")
    big = (Z / L)[np.argmax(np.abs(Z), axis=0), np.arange(Z.shape[1])]
    return path, phi * (L * scale / big / L)[None, :]


def fe_case_text(modal_name, slope="spline"):
    text = DELTA.read_text()
    head, rest = text.split("[structure]", 1)
    tail = rest[rest.index("[flutter]"):]
    tail = tail.replace('modes = ["plunge", "bending", "pitch", "pitch_bending", "flap_rotation"]\n', "")
    tail = tail.split("[approximations]")[0]
    f = load_case(DELTA).control_surfaces[0]
    L = 1.0
    b = load_case(DELTA).planform.semispan
    box = [f.x_hinge * L, 2.0 * L, f.eta_inner * b * L, f.eta_outer * b * L]
    splines = (f'[[structure.splines]]\nkind = "surface"\nregion = "wing"\nslope = "{slope}"\n\n'
               f'[[structure.splines]]\nkind = "surface"\nregion = "flap"\nslope = "{slope}"\nbox = {box}\n')
    head = head.replace("[[modes]]", "[[unused_modes]]")
    head = head.split("[[unused_modes]]")[0]
    return head + f'[structure]\nkind = "fe_modes"\nfile = "{modal_name}"\n\n' + splines + "\n" + tail


def a_error(n_wing, n_flap, seed=0, k_values=K_VALUES, workdir=None, slope="spline"):
    """max |A_fe - T^T A_plate T| / max |T^T A_plate T| over k_values, and the two cases."""
    work = Path(workdir or tempfile.mkdtemp())
    _, T = write_delta_file(work / "delta_modes.npz", n_wing, n_flap, seed)
    (work / "delta_fe.toml").write_text(fe_case_text("delta_modes.npz", slope))
    fe_case = load_case(work / "delta_fe.toml")
    case, shapes, _, _ = delta_modes()
    grid = case.make_grid()
    p = 1j * np.asarray(k_values)
    A_ref = oscillating_transfer(grid, shapes, p, symmetry=case.aero.symmetry).A
    A_ref = np.einsum("mr,kmn,ns->krs", T, A_ref, T)
    fe_shapes = fe_case.sections["structure"].modal_model(fe_case).shapes
    A_fe = oscillating_transfer(fe_case.make_grid(), fe_shapes, p, symmetry=case.aero.symmetry).A
    return float(np.max(np.abs(A_fe - A_ref)) / np.max(np.abs(A_ref))), fe_case


def main(argv):
    rows = ["| wing + flap nodes | dA, slope = \"spline\" | dA, slope = \"rotations\" |"
            + (" flutter [m/s] (rotations) | error |" if "--flutter" in argv else ""),
            "|---|---|---|" + ("---|---|" if "--flutter" in argv else "")]
    ref_speed = None
    if "--flutter" in argv:
        from flutter.app.pipeline import flutter

        ref_speed = flutter(load_case(DELTA), method="k" if "--k" in argv else None).flutter[0].speed_m_s
    for n_wing, n_flap in ((20, 6), (40, 10), (100, 20), (200, 40)):
        err, fe_case = a_error(n_wing, n_flap)
        err_r, fe_case = a_error(n_wing, n_flap, slope="rotations")
        n_all = fe_case.sections["structure"].model.modal.node_ids.size
        row = f"| {n_wing} + {n_flap} (+ {n_all - n_wing - n_flap} on the edges) | {100 * err:.3f} % | {100 * err_r:.3f} % |"
        if ref_speed is not None:
            u = flutter(fe_case).flutter[0].speed_m_s
            row += f" {u:.2f} (plate {ref_speed:.2f}) | {100 * (u / ref_speed - 1):+.3f} % |"
        rows.append(row)
        print(rows[-1] if len(rows) > 3 else "\n".join(rows), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
