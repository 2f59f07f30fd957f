"""Assembly time of the conforming-grid oscillating solver: the fast path against the previous code.

Usage: python benchmarks/conforming.py [--repeat R] [--i-s 40] [--j-s 32] [--n-p 20]

The case is cases/cropped_delta.toml on a 40 x 32 conforming grid (1280 panels, the flutter
run's finest grid). The baseline is a copy of the previous functions kept here (four Biot-Savart
segments per ring and copied mirror corners in ``_influence_matrix``; the sheet tail's complex
``_strip_k`` node by node; the transfer loop's complex products and ||W||_1 per p; the wake
ring sum ``_wake_columns`` is the current one in both), measured in the same run. Prints the best
wall time of R runs of

* W, the influence matrix (both the direct rings and their mirror images, symmetry +1);
* the sheet tail at one p on the imaginary axis (per p of A(p));
* set-up plus A(p) at n_p values of p (the whole ``conforming_operator(...).transfer(p)``);

each as old, new and the ratio old/new (also the grid build: one PCHIP mapping per strip edge
before, one for all edges now), and the largest difference of W and A(p) relative to
their largest entry (the fast path must give the same numbers to rounding).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import aero.conforming as conf
from flutter.casefile import load_case

CASE = Path(__file__).resolve().parents[1] / "cases" / "cropped_delta.toml"


# ---- the previous code (baseline) --------------------------------------------------------------

def old_segment(px, py, ax, ay, bx, by):
    r1x, r1y = px - ax, py - ay
    r2x, r2y = px - bx, py - by
    cross = r1x * r2y - r1y * r2x
    n1, n2 = np.hypot(r1x, r1y), np.hypot(r2x, r2y)
    dot = (bx - ax) * (r1x / n1 - r2x / n2) + (by - ay) * (r1y / n1 - r2y / n2)
    tiny = 1e-14 * np.maximum(n1, n2) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(np.abs(cross) > tiny, dot / np.where(np.abs(cross) > tiny, cross, 1.0), 0.0) / (4.0 * np.pi)


def old_quad_influence(px, py, corners):
    out = 0.0
    for k in range(4):
        a, b = corners[k], corners[(k + 1) % 4]
        out = out - old_segment(px, py, a[0], a[1], b[0], b[1])
    return out


def old_influence_matrix(grid, symmetry, corners, block=256):
    X, Y = grid.X, grid.Y
    mirror = corners[::-1].copy()
    mirror[:, 1] *= -1.0
    n = X.size
    W = np.empty((n, n))
    for start in range(0, n, block):
        sl = slice(start, start + block)
        px, py = X[sl, None], Y[sl, None]
        W[sl] = old_quad_influence(px, py, corners) + symmetry * old_quad_influence(px, py, mirror)
    return W


def old_sheet_tail(p, wake, nodes=conf.SHEET_NODES):
    A = wake.A
    if p == 0:
        return (conf._strip_S(A, wake.b[0], wake.b[1])
                + wake.symmetry * conf._strip_S(A, wake.b[2], wake.b[3])).astype(complex)
    s, w = np.polynomial.legendre.leggauss(nodes)
    s, w = 0.5 * (s + 1.0), 0.5 * w
    rot = np.exp(-1j * np.angle(p))
    L = 1.0 / (abs(p) + 1.0 / A)
    out = np.zeros(A.shape, complex)
    for sq, wq in zip(s, w):
        u = L * sq / (1.0 - sq)
        du = L / (1.0 - sq) ** 2
        a = A + u * rot
        k = conf._strip_k(a, wake.b[0], wake.b[1]) + wake.symmetry * conf._strip_k(a, wake.b[2], wake.b[3])
        out += wq * du * np.exp(-abs(p) * u) * k * rot
    return out


def old_transfer(op, p):
    """The previous ``ConformingOperator.transfer`` loop (Woodbury), returning A (n_p, nm, nm):
    complex W @ phi and g.T @ phi (W cast to complex per p), two real LU solves, ||W||_1 per p."""
    from scipy.linalg import lu_solve

    nm = len(op.modes)
    te = op.grid.trailing_edge
    phi0 = lu_solve(op.lu, op.w)
    A = np.empty((p.size, nm, nm), complex)
    for k, pk in enumerate(p):
        U = conf._wake_columns(complex(pk), op.wake)
        cap = np.eye(te.size) + op.P_E @ U
        c = np.linalg.solve(cap, phi0[te])
        Uc = U @ c
        phi = phi0 - (lu_solve(op.lu, Uc.real) + 1j * lu_solve(op.lu, Uc.imag))
        r = op.W @ phi + U @ phi[te] - op.w
        np.linalg.norm(r) / (np.abs(op.W).sum(axis=0).max() * max(np.linalg.norm(phi), 1e-300))
        Ar = (-2.0 * op.g_line.T @ phi - 2.0 * pk * op.g_area.T @ phi) / op.grid.S_ref
        A[k] = Ar[:, :nm] + pk * Ar[:, nm:]
    return A


def old_chord_lines(planform, knots, ys, n):
    """The previous chordwise lines: one PCHIP mapping per strip edge (in the shape of the new one)."""
    from scipy.interpolate import PchipInterpolator

    rows = []
    for y in ys:
        x_le = float(planform.x_le(y))
        c = 2.0 - x_le
        if not knots:
            rows.append(x_le + c * np.arange(n + 1) / n)
            continue
        t = np.array([k[2](y) for k in knots])
        m = np.clip(np.floor(n * np.asarray([k[1] for k in knots]) + 0.5).astype(int), 1, n - 1)
        F = PchipInterpolator(np.concatenate([[0.0], m / n, [1.0]]),
                              np.concatenate([[0.0], t, [1.0]]))(np.arange(n + 1) / n)
        F[m] = t
        F[[0, -1]] = 0.0, 1.0
        x = x_le + c * F
        for k in knots:
            if abs(k[2](y) - conf._hinge_fraction(planform, k[3].x_hinge, y)) < 1e-14:
                x[k[0]] = k[3].x_hinge
        rows.append(x)
    return np.array(rows)


# ----------------------------------------------------------------------------------------------

def best_time(fn, repeat):
    best, out = np.inf, None
    for _ in range(repeat):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return best, out


def row(label, t_old, t_new):
    print(f"  {label:38s} old {1e3 * t_old:9.1f} ms   new {1e3 * t_new:9.1f} ms   old/new {t_old / t_new:5.2f}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--i-s", type=int, default=40)
    ap.add_argument("--j-s", type=int, default=32)
    ap.add_argument("--n-p", type=int, default=20)
    args = ap.parse_args(argv)
    case = load_case(CASE)
    def build():
        return conf.make_conforming_grid(case.planform, args.i_s, args.j_s, case.control_surfaces)

    def old_build():
        fast = conf._chord_lines
        conf._chord_lines = old_chord_lines
        try:
            return build()
        finally:
            conf._chord_lines = fast

    t_old, g_old = best_time(old_build, args.repeat)
    t_new, g = best_time(build, args.repeat)
    same_grid = np.array_equal(g.xl, g_old.xl) and np.array_equal(g.xt, g_old.xt)
    corners, _, _, h = conf._rings(g)
    print(f"cropped delta, conforming grid {args.i_s} x {args.j_s} ({g.n_elements} panels), "
          f"{len(case.modes)} modes, best of {args.repeat}")

    row("grid (make_conforming_grid)", t_old, t_new)
    t_old, W_old = best_time(lambda: old_influence_matrix(g, 1, corners), args.repeat)
    t_new, W_new = best_time(lambda: conf._influence_matrix(g, 1, corners), args.repeat)
    row("W (direct + mirror rings)", t_old, t_new)
    dW = np.abs(W_new - W_old).max() / np.abs(W_old).max()

    wake = conf._wake_tables(g, 1, h, conf.WAKE_RINGS)
    t_old, T_old = best_time(lambda: old_sheet_tail(0.8j, wake), args.repeat)
    t_new, T_new = best_time(lambda: conf._sheet_tail(0.8j, wake), args.repeat)
    row("sheet tail, one p", t_old, t_new)
    dT = np.abs(T_new - T_old).max() / np.abs(T_old).max()

    p = 1j * np.linspace(0.0, 2.0, args.n_p)
    p[1::3] += 0.2

    def new_run():
        return conf.conforming_operator(g, case.modes).transfer(p).A

    def old_run():
        fast = conf._influence_matrix, conf._sheet_tail
        conf._influence_matrix, conf._sheet_tail = old_influence_matrix, old_sheet_tail
        try:
            return old_transfer(conf.conforming_operator(g, case.modes), p)
        finally:
            conf._influence_matrix, conf._sheet_tail = fast

    t_old, A_old = best_time(old_run, args.repeat)
    t_new, A_new = best_time(new_run, args.repeat)
    row(f"set-up + A(p) at {p.size} p", t_old, t_new)
    dA = np.abs(A_new - A_old).max() / np.abs(A_old).max()
    print(f"  max difference / max entry: W {dW:.1e}, sheet tail {dT:.1e}, A(p) {dA:.1e}; "
          f"grid lines {'identical' if same_grid else 'DIFFERENT'}")


if __name__ == "__main__":
    main()
