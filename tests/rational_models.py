"""Hand-built rational aerodynamic models for the state-space tests (not aero.rational).

``HandRational`` is the form A(p) = A0 + A1 p + A2 p^2 + D (p I - R)^-1 E p of the agreed
rational-model interface, evaluated directly. ``jones_section`` writes the 2-D typical section
(Theodorsen's matrices of aero.transfer.section_coefficients) with a Jones-type deficiency
Phi(p) = sum_j a_j p/(p + beta_j) in place of 2 (1 - C(-ip)):

    A(p) = K1 + (K2 + D1) p + D2 p^2 - (C1 + p C2) Phi(p)
         = K1 + (K2 + D1 - C2 sum a_j) p + D2 p^2 + sum_j a_j (beta_j C2 - C1) p/(p + beta_j),

using p^2/(p + beta) = p - beta p/(p + beta). The residues a_j (beta_j C2 - C1) are rank 1 in 2-D
(C^r = R Q_r^T / 2), so each pole needs one lag state (D = U_j, E = V_j^T from an SVD).
R. T. Jones's Wagner approximation 1 - 0.165 e^(-0.0455 t) - 0.335 e^(-0.3 t) gives, as a
normalized deficiency 2 (1 - Phi_W), a = (0.33, 0.67), beta = (0.0455, 0.3) [U/b]
(R. T. Jones, NACA Report 681, 1940).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from aero.transfer import _section_matrices

RT_JONES = ((0.33, 0.67), (0.0455, 0.3))
WP_JONES = ((0.33, 0.67), (0.041, 0.32))


@dataclass(frozen=True, eq=False)
class HandRational:
    A0: np.ndarray
    A1: np.ndarray
    A2: np.ndarray
    D: np.ndarray
    R: np.ndarray
    E: np.ndarray
    names: tuple
    method: str = "hand"
    _poles: tuple = field(default=())

    @property
    def n(self):
        return self.A0.shape[0]

    @property
    def n_lag(self):
        return self.R.shape[0]

    @property
    def poles(self):
        return np.array(sorted(set(np.diag(self.R)))) if self.R.size else np.zeros(0)

    def A(self, p, side=None):
        p = np.asarray(p, dtype=complex)
        P = p[..., None, None]
        m = self.R.shape[0]
        X = np.linalg.solve(P * np.eye(m) - self.R, np.broadcast_to(self.E, p.shape + self.E.shape))
        return self.A0 + self.A1 * P + self.A2 * P * P + self.D @ X * P

    def dA(self, p, side=None):
        p = np.asarray(p, dtype=complex)
        P = p[..., None, None]
        m = self.R.shape[0]
        Rinv = np.linalg.inv(P * np.eye(m) - self.R)
        # d/dp [(pI - R)^-1 p] = (pI - R)^-1 - p (pI - R)^-2 = -(pI - R)^-2 R
        return self.A1 + 2 * self.A2 * P - self.D @ (Rinv @ Rinv @ self.R) @ self.E


def jones_section(x_axis, coefficients=RT_JONES, x_hinge=None, full_rank_states=False, raw=False):
    """Typical section with a Jones deficiency as an ``aero.rational.RationalModel`` (which reduces a
    non-minimal realization on construction); ``full_rank_states`` writes n states per pole, ``raw``
    returns the ``HandRational`` of the matrices as written."""
    mats, names = _section_matrices(x_axis, x_hinge)
    a, beta = (np.asarray(c, float) for c in coefficients)
    C1, C2 = mats["C1_0"], mats["C2_0"]
    A0 = mats["K1_inf"]
    A1 = mats["K2_inf"] + mats["D1"] - C2 * a.sum()
    A2 = mats["D2"]
    D, E, R = [], [], []
    n = A0.shape[0]
    for aj, bj in zip(a, beta):
        res = aj * (bj * C2 - C1)
        if full_rank_states:
            D.append(res)
            E.append(np.eye(n))
            R.extend([-bj] * n)
            continue
        U, s, Vh = np.linalg.svd(res)
        D.append(U[:, :1] * s[0])
        E.append(Vh[:1])
        R.append(-bj)
    hand = HandRational(A0, A1, A2, np.hstack(D), np.diag(R), np.vstack(E), tuple(names))
    if raw:
        return hand
    from aero.rational import RationalModel

    return RationalModel(method="hand", names=hand.names, A0=A0, A1=A1, A2=A2, D=hand.D, R=hand.R, E=hand.E)


def with_complex_pole(model, pole, scale=0.05, seed=1):
    """``model`` plus a lag term with the conjugate poles pole, conj(pole) (a minimum-state-like
    real 2 x 2 block [[a, -b], [b, a]]) and a random residue of size ``scale``."""
    rng = np.random.default_rng(seed)
    n = model.n
    a, b = pole.real, pole.imag
    Rb = np.array([[a, -b], [b, a]])
    D = np.hstack([model.D, scale * rng.standard_normal((n, 2))])
    E = np.vstack([model.E, rng.standard_normal((2, n))])
    R = np.block([[model.R, np.zeros((model.R.shape[0], 2))], [np.zeros((2, model.R.shape[0])), Rb]])
    from aero.rational import RationalModel

    return RationalModel(method="hand", names=model.names, A0=model.A0, A1=model.A1, A2=model.A2, D=D, R=R, E=E)
