"""Helpers shared by the flutter methods: MAC, branch names and labels, divergence, humps, crossings."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import scipy.linalg

from flutter.sweep.result import Crossing, Hump

__all__ = ["mac_matrix", "participation", "coordinate_shares", "energy_fractions", "natural_fractions",
           "coordinates_are_natural",
           "branch_label", "branch_name", "describe", "name_roots", "natural_frequencies", "divergence_points",
           "real_root_near_zero", "find_humps", "sign_changes", "check_speeds", "check_densities",
           "divergence_crossings", "bracketed_newton_step"]


def mac_matrix(Va, Vb):
    """MAC_ij = |va_i^H vb_j|^2 / (|va_i|^2 |vb_j|^2); Va (n, a), Vb (n, b) -> (a, b)."""
    num = np.abs(Va.conj().T @ Vb) ** 2
    den = np.outer(np.sum(np.abs(Va) ** 2, axis=0), np.sum(np.abs(Vb) ** 2, axis=0))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)


def participation(V, M):
    """Kinetic-energy share of each coordinate, |v_j|^2 M_jj / sum; V (n, m) -> (n, m)."""
    e = np.abs(V) ** 2 * np.abs(np.diag(M))[:, None]
    return e / np.maximum(e.sum(axis=0, keepdims=True), 1e-300)


def coordinate_shares(v, M):
    """Shares of the eigenvector v in the generalized coordinates: |v_j|^2 M_jj / sum_k |v_k|^2 M_kk.

    The kinetic energy each coordinate would have alone (the diagonal of v^H M v), normalized:
    >= 0 and summing to 1 by construction, also when M couples coordinates (the exact split
    ``energy_fractions`` then has negative entries and entries above 1: "145 % bending_1"). This is
    the share every branch label, point and output uses (docs/flutter.md §7).
    v (n,) complex, M (n, n) -> (n,) float.
    """
    e = np.abs(np.asarray(v, dtype=complex)) ** 2 * np.abs(np.diag(np.asarray(M)))
    total = e.sum()
    return e / total if total > 0 else np.full(e.shape, np.nan)


def energy_fractions(v, M):
    """Fractions of the kinetic energy of the eigenvector v in each generalized coordinate.

    e_j = Re(conj(v_j) (M v)_j) / (v^H M v): the split of v^H M v into the rows of M v
    (docs/flutter.md §7). They sum to 1; with a mass matrix that couples coordinates an entry
    can be negative (cross kinetic energy), so the outputs use ``coordinate_shares`` instead.
    For a diagonal M it is |v_j|^2 M_jj / sum.
    v (n,) complex, M (n, n) -> (n,) float.
    """
    v = np.asarray(v, dtype=complex)
    e = np.real(np.conj(v) * (M @ v))
    total = e.sum()
    return e / total if total > 0 else np.full(e.shape, np.nan)


def natural_fractions(v, M, Phi):
    """Fractions of the kinetic energy of v in each mass-normalized natural mode (Phi^T M Phi = I).

    v = Phi eta with eta = Phi^T M v, and v^H M v = |eta|^2, so the fractions |eta_r|^2/|eta|^2
    are >= 0 and sum to 1 (docs/flutter.md §7). v (n,), M (n, n), Phi (n, n) -> (n,).
    """
    eta = Phi.T @ (M @ np.asarray(v, dtype=complex))
    e = np.abs(eta) ** 2
    return e / e.sum() if e.sum() > 0 else np.full(e.shape, np.nan)


def coordinates_are_natural(M, K, rtol: float = 1e-9) -> bool:
    """True when M and K are both diagonal (to ``rtol`` of their largest entry): the generalized
    coordinates are then the natural modes themselves."""
    def diagonal(A):
        off = A - np.diag(np.diag(A))
        return np.max(np.abs(off)) <= rtol * max(np.max(np.abs(A)), 1e-300)

    return diagonal(np.asarray(M)) and diagonal(np.asarray(K))


def _shares(fractions: dict, limit: int = 3, smallest: float = 0.05) -> str:
    items = sorted(fractions.items(), key=lambda kv: -kv[1])
    shown = [f"{100 * f:.0f} % {name}" for name, f in items[:limit] if f >= smallest] or \
            [f"{100 * f:.0f} % {name}" for name, f in items[:1]]
    return ", ".join(shown)


def branch_label(index: int, frequency_hz: float, speed_m_s: float, fractions: dict, natural: dict | None = None,
                 real: bool = False) -> str:
    """ "mode 3 (14.9 Hz at 5 m/s): 62 % pitch, 30 % bending" (coordinate shares >= 5 %, at most three),
    followed by "; 94 % natural mode 2 (10.8 Hz)" where the coordinates are not natural modes."""
    what = "real root" if real else f"{frequency_hz:.3g} Hz"
    text = f"mode {index} ({what} at {speed_m_s:.4g} m/s)"
    if fractions:
        text += ": " + _shares(fractions)
    if natural:
        text += "; " + _shares(natural, limit=2)
    return text


def _natural_basis(problem):
    """(Phi (n, n), names "natural mode r (f Hz)") of the problem's structure, or (None, None)."""
    w2, Phi = scipy.linalg.eigh(0.5 * (problem.K + problem.K.T), 0.5 * (problem.M + problem.M.T))
    f = np.sqrt(np.clip(w2, 0.0, None)) / (2.0 * np.pi)
    return Phi, [f"natural mode {r + 1} ({fr:.3g} Hz)" for r, fr in enumerate(f)]


def _fractions(v, problem, Phi, natural_names):
    if v is None or not np.all(np.isfinite(v)):
        return {}, None
    coord = dict(zip(problem.names, map(float, coordinate_shares(v, problem.M))))
    nat = None if natural_names is None else dict(zip(natural_names, map(float, natural_fractions(v, problem.M, Phi))))
    return coord, nat


def _frequency_at(branch, U):
    """The branch's frequency [Hz] interpolated at speed U (NaN outside its samples)."""
    ok = branch.present & np.isfinite(branch.speeds_m_s)
    if np.count_nonzero(ok) < 2:
        return np.nan
    x, y = branch.speeds_m_s[ok], branch.frequency_hz[ok]
    order = np.argsort(x)
    x, y = x[order], y[order]
    return float(np.interp(U, x, y)) if x[0] <= U <= x[-1] else np.nan


def _label_sample(branch, lowest_speed):
    """The sample a branch is labelled at: its lowest speed within the analysis' range (the k-method's
    U(k) can lie below the flight speeds: 14.6 Hz "at 0.6201 m/s"), else its lowest sample."""
    ok = np.flatnonzero(branch.present & (branch.speeds_m_s >= lowest_speed * (1 - 1e-12)))
    if ok.size:
        return int(ok[np.argmin(branch.speeds_m_s[ok])])
    return branch.lowest


def branch_name(index: int) -> str:
    """The one name of a structural branch in every output (console, JSON, CSV, legends, report):
    "mode 3", its index (docs/flutter.md §7)."""
    return f"mode {index}"


def _is_lag(name: str) -> bool:
    return name.startswith("lag:")


def describe(result, problem):
    """The result with every branch indexed, named and labelled and every point described (docs/flutter.md §7).

    Per density, branches are numbered 1, 2, ... by (lowest speed where they exist, frequency
    there), aerodynamic-lag roots last; each structural branch is renamed ``branch_name(index)``
    ("mode 3": the name the console, JSON, CSV, figures and report all use; lag roots keep their
    "lag:" names) and gets the shares of its eigenvector at that speed in the generalized
    coordinates (``coordinate_shares``) and, where the coordinates are not natural modes, in the
    natural modes (``natural_fractions``), and a label (``branch_label``). A flutter point gets its
    eigenvector's shares, k = omega L/U and the branches that coalesce: its own and the other complex
    branch of its density whose frequency at the flutter speed is nearest. A divergence point is the
    real-root branch through s = 0: the tracked one where the method follows real roots (nonlinear),
    else the next index after the density's branches (k, p-k, state space), so that the rule is one
    for every method; its label gives the divergence speed.
    """
    Phi, nat_names = (None, None) if coordinates_are_natural(problem.M, problem.K) else _natural_basis(problem)
    L = problem.L
    branches, rename, real_of = [], {}, {}
    lowest_speed = float(np.min(result.speeds_m_s))
    for rho in result.densities_kg_m3:
        mine = [b for b in result.branches if b.density_kg_m3 == rho]

        def key(b):  # aerodynamic-lag branches of rational models ("lag:1", ...) after the structural ones
            j = b.lowest
            lag = _is_lag(b.name)
            return (lag, np.inf, np.inf) if j is None else (lag, b.speeds_m_s[j], abs(b.s[j]))

        rank = {id(b): i + 1 for i, b in enumerate(sorted(mine, key=key))}
        diverging = {c.branch: c.speed_m_s for c in result.divergence if c.density_kg_m3 == rho}
        for b in mine:
            j = _label_sample(b, lowest_speed)
            v = None if j is None or b.vectors is None else b.vectors[:, j]
            coord, nat = _fractions(v, problem, Phi, nat_names)
            U_label = b.speeds_m_s[j] if j is not None else np.nan
            real = b.is_real          # once per branch: it scans the branch's samples
            if real and b.name.startswith("real:") and b.name[5:] in diverging:
                U_label = diverging[b.name[5:]]      # through s = 0 at U_D (tracked once it enters the band)
            label = "" if j is None else branch_label(rank[id(b)], b.frequency_hz[j], U_label, coord, nat, real)
            name = b.name if _is_lag(b.name) else branch_name(rank[id(b)])
            rename[(b.name, rho)] = name
            branches.append(replace(b, name=name, index=rank[id(b)], label=label, participation=coord,
                                    natural_participation=nat, reference_length_m=L))
            real_of[id(branches[-1])] = real
    by_name = {(b.name, b.density_kg_m3): b for b in branches}
    next_index = {rho: 1 + max([b.index for b in branches if b.density_kg_m3 == rho and not _is_lag(b.name)] or [0])
                  for rho in result.densities_kg_m3}

    def new_name(old, rho):
        return rename.get((old, rho), old)

    def point(c):
        coord, nat = _fractions(c.vector, problem, Phi, nat_names)
        # a divergence point is the real root through s = 0: its branch, if tracked
        old = f"real:{c.branch}" if c.kind == "divergence" else c.branch
        b = by_name.get((new_name(old, c.density_kg_m3), c.density_kg_m3))
        extra = {}
        if c.kind == "flutter":
            others = [(abs(_frequency_at(o, c.speed_m_s) - c.frequency_hz), o) for o in branches
                      if o.density_kg_m3 == c.density_kg_m3 and o is not b and not real_of[id(o)]]
            others = [t for t in others if np.isfinite(t[0])]
            name = new_name(c.branch, c.density_kg_m3)
            if others:
                _, o = min(others, key=lambda t: t[0])
                extra = dict(coalescing=(name, o.name), partner_frequency_hz=_frequency_at(o, c.speed_m_s))
            else:
                extra = dict(coalescing=(name,))
        if b is not None:
            index, label, name = b.index, b.label, b.name
        elif c.kind == "divergence":      # not tracked (k, p-k, state space): the next index of its density
            index = next_index[c.density_kg_m3]
            next_index[c.density_kg_m3] += 1
            name, label = branch_name(index), branch_label(index, 0.0, c.speed_m_s, coord, nat, real=True)
        else:
            index, label, name = 0, "", new_name(c.branch, c.density_kg_m3)
        return replace(c, branch=name, reduced_frequency=2 * np.pi * c.frequency_hz * L / c.speed_m_s,
                       branch_label=label, branch_index=index, participation=coord, natural_participation=nat,
                       **extra)

    humps = tuple(replace(h, branch=new_name(h.branch, h.density_kg_m3)) for h in result.humps)
    flags = tuple(_renamed_flag(f, rename, result.densities_kg_m3) for f in result.flags)
    unstable = tuple({**u, "branch": new_name(u["branch"], u["density_kg_m3"])} for u in result.unstable_at_start)
    return replace(result, branches=tuple(branches), flutter=tuple(point(c) for c in result.flutter),
                   divergence=tuple(point(c) for c in result.divergence), humps=humps,
                   unstable_at_start=unstable, flags=flags, reference_length_m=L)


def _renamed_flag(flag: str, rename: dict, densities) -> str:
    """A flag with the branch it names ("rho = 1.225, pitch: ..." or "pitch: ...") under its new name."""
    import re

    m = re.match(r"(rho = (\S+), )?([^\s:,][^:,]*): ", flag)
    if not m:
        return flag
    old = m.group(3)
    if m.group(2) is not None:
        rhos = [r for r in densities if f"{r:g}" == m.group(2)]
    else:
        rhos = list(densities)
    new = {rename[(old, r)] for r in rhos if (old, r) in rename}
    if len(new) != 1:
        return flag
    return flag[:m.start(3)] + new.pop() + flag[m.end(3):]


def name_roots(V, M, names, taken=(), real=None) -> list:
    """Names of roots by their largest modal participation, unique among ``taken`` and each other.

    The first min(m, n) roots get distinct coordinate names by an optimal assignment on the
    participation; further roots take their dominant coordinate with a suffix "#2", "#3" ...
    Real roots are prefixed "real:".
    """
    m = V.shape[1]
    if m == 0:
        return []
    P = participation(V, M)
    base = [names[int(np.argmax(P[:, j]))] for j in range(m)]
    from scipy.optimize import linear_sum_assignment
    rows, cols = linear_sum_assignment(-P.T)
    for r, c in zip(rows, cols):
        base[r] = names[c]
    used = set(taken)
    out = []
    for j in range(m):
        stem = ("real:" if real is not None and real[j] else "") + base[j]
        name, k = stem, 1
        while name in used:
            k += 1
            name = f"{stem}#{k}"
        used.add(name)
        out.append(name)
    return out


def natural_frequencies(M, K):
    """Undamped natural frequencies [rad/s] of (K, M), ascending (negative round-off set to 0)."""
    lam = scipy.linalg.eigh(0.5 * (K + K.T), 0.5 * (M + M.T), eigvals_only=True)
    return np.sqrt(np.clip(lam, 0.0, None))


def divergence_points(problem, density, names=None):
    """Divergence speeds from det(K + q S L A(0)) = 0, a generalized eigenproblem in q.

    (K + q B) x = 0 with B = S L A(0) real: q are the eigenvalues of K x = q (-B) x. Real
    positive finite q give U_D = sqrt(2 q / rho). A(0) is finite (p L{phi} -> 0 as p -> 0), so
    the branch point s = 0 of T(s) is never evaluated off its limit.

    Returns
    -------
    list of (U_D [m/s], q_D [Pa], x (n,) real eigenvector, branch name)
    """
    B = problem.static_aero_stiffness()
    q, X = scipy.linalg.eig(problem.K, -B)
    out = []
    for j in range(q.size):
        qj = q[j]
        if not np.isfinite(qj) or qj.real <= 0 or abs(qj.imag) > 1e-8 * abs(qj):
            continue
        x = X[:, j].real if np.linalg.norm(X[:, j].real) > 0 else X[:, j].imag
        nm = names or problem.names
        name = nm[int(np.argmax(participation(x[:, None], problem.M)[:, 0]))]
        out.append((float(np.sqrt(2.0 * qj.real / density)), float(qj.real), x / np.linalg.norm(x), name))
    return sorted(out, key=lambda t: t[0])


def real_root_near_zero(problem, x_max, n_grid: int = 400):
    """Smallest positive real root of det T(x) in (0, x_max], or None.

    T is real on the positive real axis (analytic there), so det T(x) is a real function;
    from scipy.optimize import brentq, linear_sum_assignment
    a log-spaced scan from 1e-12 x_max finds the first sign change, refined by brentq. The scan
    is one stacked evaluation of T and of det (the same values as point by point; 24x faster than
    the former Python loop on the typical section: benchmarks/divergence.py).
    """
    x = np.geomspace(1e-12 * x_max, x_max, n_grid)
    f = np.linalg.det(problem.T(x + 0j).real)
    sc = np.flatnonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0)
    if sc.size == 0:
        return None
    j = sc[0]

    def g(t):
        return np.linalg.det(problem.T(np.array([t + 0j]))[0].real)

    from scipy.optimize import brentq
    return float(brentq(g, x[j], x[j + 1], xtol=1e-300, rtol=1e-15, maxiter=200))


def find_humps(branch, threshold: float, speed_range=None) -> list:
    """Interior maxima of the damping g below zero and above ``threshold`` (hump modes),
    optionally only those within ``speed_range`` = (U_min, U_max)."""
    g = branch.damping_g
    U = branch.speeds_m_s
    f = branch.frequency_hz
    out = []
    ok = np.isfinite(g)
    # the candidates j (three finite neighbours, a local maximum within (threshold, 0)) at once
    a, m, b = g[:-2], g[1:-1], g[2:]
    with np.errstate(invalid="ignore"):
        cand = ok[:-2] & ok[1:-1] & ok[2:] & (m >= a) & (m > b) & (threshold < m) & (m < 0)
    for j in np.flatnonzero(cand) + 1:
        Uj, gj = _parabola(U[j - 1:j + 2], g[j - 1:j + 2])
        if gj >= 0 or (speed_range is not None and not speed_range[0] <= Uj <= speed_range[1]):
            continue
        out.append(Hump(branch=branch.name, density_kg_m3=branch.density_kg_m3, speed_m_s=Uj,
                        damping_g=gj, frequency_hz=float(np.interp(Uj, U[j - 1:j + 2], f[j - 1:j + 2]))))
    return out


def _parabola(x, y):
    """Vertex of the parabola through three points (the middle one if degenerate)."""
    A = np.vander(x - x[1], 3)
    try:
        c = np.linalg.solve(A, y)
    except np.linalg.LinAlgError:
        return float(x[1]), float(y[1])
    if c[0] >= 0:
        return float(x[1]), float(y[1])
    xv = -c[1] / (2 * c[0])
    if not (x[0] - x[1] <= xv <= x[2] - x[1]):
        return float(x[1]), float(y[1])
    return float(x[1] + xv), float(c[2] - c[1] ** 2 / (4 * c[0]))


def sign_changes(values):
    """Indices j with values[j] and values[j+1] finite and of opposite sign (or a zero at j+1)."""
    v = np.asarray(values, dtype=float)
    ok = np.isfinite(v[:-1]) & np.isfinite(v[1:])
    return np.flatnonzero(ok & (((v[:-1] < 0) & (v[1:] >= 0)) | ((v[:-1] >= 0) & (v[1:] < 0))))


def divergence_crossings(problem, density, speeds, names=None, offsets=(1e-2, 1e-3, 1e-4)):
    """Crossing objects for the divergence speeds inside [speeds[0], speeds[-1]].

    Each carries ``check``: the smallest positive real root of det T at U_D (1 + e) for the
    ``offsets`` e (or at U_D (1 - e) when the real root lies below U_D), which goes to 0 with e.
    """
    out = []
    w = natural_frequencies(problem.M, problem.K)
    x_max = float(np.max(w)) if np.any(w > 0) else 1.0
    for U, q, x, name in divergence_points(problem, density, names):
        if not speeds[0] <= U <= speeds[-1]:
            continue
        check = []
        for sign in (1.0, -1.0):
            check = [(U * (1 + sign * e), real_root_near_zero(problem.at(U=U * (1 + sign * e), rho=density), x_max))
                     for e in offsets]
            if all(c[1] is not None for c in check):
                break
        out.append(Crossing(kind="divergence", speed_m_s=U, frequency_hz=0.0, branch=name,
                            density_kg_m3=float(density), s=0j, onset=True, dynamic_pressure_pa=q,
                            check=tuple(check), vector=x))
    return out


def check_speeds(speeds):
    U = np.asarray(speeds, dtype=float).ravel()
    if U.size < 2:
        raise ValueError(f"`flight.speed_range_m_s` must give at least 2 speeds, got {U.size}")
    if not np.all(np.isfinite(U)) or np.any(U <= 0):
        raise ValueError("`flight.speed_range_m_s` must hold finite speeds > 0")
    if np.any(np.diff(U) <= 0):
        raise ValueError("`flight.speed_range_m_s` must be increasing")
    return U


def check_densities(dens):
    d = [float(x) for x in np.atleast_1d(np.asarray(dens, dtype=float))]
    if not d:
        raise ValueError("`flight.densities_kg_m3` must hold at least one density")
    if any(not np.isfinite(x) or x <= 0 for x in d):
        raise ValueError(f"`flight.densities_kg_m3` must be > 0, got {d}")
    return d


def bracketed_newton_step(U, f, df, lo, hi, flo):
    """One step of Newton on f(U) = Re lambda(U) kept inside the bracket [lo, hi] (bisection when the
    step leaves it): the bracket updated with (U, f) and the next U. Returns (U_next, lo, hi, f(lo))."""
    if np.sign(f) == np.sign(flo):
        lo, flo = U, f
    else:
        hi = U
    Un = U - f / df if df != 0 else 0.5 * (lo + hi)
    if not (min(lo, hi) < Un < max(lo, hi)):
        Un = 0.5 * (lo + hi)
    return Un, lo, hi, flo
