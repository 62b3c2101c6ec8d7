"""``method="seed"``: the normal-vector formulation of Chon, Ding & Sastry (2007), reproduced.

For pair i, with camera centre P_C and camera→world rotation R = Rκ·Rφ·Rω (the paper's eq. 2):

    N_O = (P_O1 − P_C) × (P_O2 − P_C)                  plane of the centre and the 3D line   (eq. 1)
    N_E = (P_E1 − P_C) × (P_E2 − P_C) = R (m₁ × m₂)     plane of the centre and the image line, with
          m = (x − x₀, y − y₀, f) the image point in the camera frame (P_E − P_C = λ R m)
    F_i = N_O·N_E / (|N_O| |N_E|) − 1                                                          (eq. 4–5)

State [X_C, Y_C, Z_C, ω, φ, κ]; Gauss–Newton Δ = (JᵀJ)⁻¹ Jᵀ B with B = −F (eq. 7–8), from the given initial
pose, until max |Δ| < tolerance or the iteration cap (the paper reports ~20,000 iterations).

Notes on the reproduction: the Jacobian is the exact derivative of F (the appendix lists ∂N_E/∂P_C as if the
image points were fixed in the world; since P_E − P_C = λ R m does not depend on P_C, that term is zero here).
F = 0 needs N_O and N_E parallel, so the 2D endpoints must be given in the same order as the 3D endpoints, as in
the paper's simulation. Points are not part of the formulation.
"""

from __future__ import annotations

import numpy as np

from .covariance import pose_std
from .geometry import _rx, _ry, _rz, cross, image_lines, opk_from_rotation, pair_rms, rotation_from_opk
from .problem import Problem
from .types import Intrinsics, InvalidInputError, PoseResult, SolveOptions, TooFewPairsError


def _drx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[0.0, 0.0, 0.0], [0.0, -s, -c], [0.0, c, -s]])


def _dry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[-s, 0.0, c], [0.0, 0.0, 0.0], [-c, 0.0, -s]])


def _drz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[-s, -c, 0.0], [c, -s, 0.0], [0.0, 0.0, 0.0]])


def seed_residuals(x: np.ndarray, PO: np.ndarray, ne: np.ndarray, with_jacobian: bool = True):
    """F (N,) and ∂F/∂x (N, 6) at state x = [X_C, Y_C, Z_C, ω, φ, κ].

    PO (N, 2, 3) world endpoints; ne (N, 3) = m₁ × m₂ of each image line in the camera frame.
    """
    C, (om, ph, ka) = x[:3], x[3:]
    Rw, Rp, Rk = _rx(om), _ry(ph), _rz(ka)
    R = Rk @ Rp @ Rw
    a, b = PO[:, 0] - C, PO[:, 1] - C
    NO = cross(a, b)
    NE = ne @ R.T
    LO = np.linalg.norm(NO, axis=1)
    LE = np.linalg.norm(NE, axis=1)
    dot = np.sum(NO * NE, axis=1)
    F = dot / (LO * LE) - 1.0
    if not with_jacobian:
        return F, None
    # ∂F/∂N_O and ∂F/∂N_E
    gO = NE / (LO * LE)[:, None] - ((F + 1.0) / LO ** 2)[:, None] * NO
    gE = NO / (LO * LE)[:, None] - ((F + 1.0) / LE ** 2)[:, None] * NE
    # N_O(C + δ) = N_O + (b − a) × δ  ->  ∂F/∂C = gOᵀ [b − a]×  = (b − a)... as  gO × (b − a)
    dC = cross(gO, b - a)
    dR = [Rk @ Rp @ _drx(om), Rk @ _dry(ph) @ Rw, _drz(ka) @ Rp @ Rw]
    dA = np.stack([np.sum(gE * (ne @ D.T), axis=1) for D in dR], axis=1)
    return F, np.concatenate([dC, dA], axis=1)


def solve_seed(l2: np.ndarray, l3: np.ndarray, K: Intrinsics, initial, opts: SolveOptions) -> PoseResult:
    """Gauss–Newton on the paper's F from ``initial`` = (R, t) world→camera. Needs ≥ 6 pairs."""
    if initial is None:
        raise InvalidInputError('method="seed" needs an initial pose (R, t): the paper\'s Gauss-Newton starts '
                                "from a given exterior orientation")
    n = len(l2)
    if n < 6:
        raise TooFewPairsError(f'too few pairs: method="seed" needs at least 6 line pairs (6 unknowns), got {n}')
    R0, t0 = initial
    x = np.concatenate([-R0.T @ t0, opk_from_rotation(R0.T)])
    m1 = np.stack([l2[:, 0, 0] - K.cx, (l2[:, 0, 1] - K.cy) * (K.fx / K.fy), np.full(n, K.fx)], axis=1)
    m2 = np.stack([l2[:, 1, 0] - K.cx, (l2[:, 1, 1] - K.cy) * (K.fx / K.fy), np.full(n, K.fx)], axis=1)
    ne = cross(m1, m2)
    it = 0
    for it in range(1, opts.seed_max_iterations + 1):
        F, J = seed_residuals(x, l3, ne)
        if not (np.isfinite(F).all() and np.isfinite(J).all()):
            break      # the centre on a 3D line or a degenerate image line: F is undefined there
        delta = np.linalg.lstsq(J, -F, rcond=None)[0]
        if not np.all(np.isfinite(delta)):
            break
        x = x + delta
        if float(np.max(np.abs(delta))) < opts.seed_tolerance:
            break
    if not np.isfinite(x).all():
        raise InvalidInputError('method="seed" diverged from the initial pose (the camera position overflowed); '
                                "try a closer initial pose or the default method")
    Rcw = rotation_from_opk(*x[3:])
    R = Rcw.T
    t = -R @ x[:3]
    prob = Problem(image_lines(l2), l3)
    r, JT = prob.linearize(R, t, K, False)  # r: the endpoint-to-line distances, (2N,)
    d = r.reshape(n, 2)
    std = pose_std(R, JT @ JT.T, float(r @ r), len(r), False)
    return PoseResult(rotation=R, translation=t, camera_center=x[:3].copy(), intrinsics=K,
                      residuals_px=pair_rms(d), inliers=np.ones(n, dtype=bool),
                      rms_px=float(np.sqrt(np.mean(d ** 2))), iterations=it, std=std, opk=opk_from_rotation(Rcw),
                      method="seed")
