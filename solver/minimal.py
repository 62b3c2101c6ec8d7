"""Minimal solver: camera pose from three line pairs (P3L), vectorised over a batch of samples.

For line i with camera-frame plane normal nᵢ, world direction dᵢ and a world point Pᵢ, the pose satisfies
``nᵢᵀ R dᵢ = 0`` and ``nᵢᵀ (R Pᵢ + t) = 0``. Rotating the camera frame so that n₁ = e_z (Q_c) and the world
frame so that d₁ = e_x (Q_w), the first condition says R' = Q_c R Q_wᵀ maps e_x into the xy-plane, so
R' = Rz(α)·Rx(β). The conditions of lines 2 and 3 are then linear in (cos α, sin α):
``P(β) cos α + Q(β) sin α + S(β) = 0``, with P, Q, S linear in (1, cos β, sin β). Eliminating α with
cos²α + sin²α = 1 and substituting tan(β/2) gives an octic; each real root yields R, and t follows linearly
from the three plane conditions. Up to 8 poses per sample; the caller picks with more pairs.
"""

from __future__ import annotations

import numpy as np


def _basis_rows(v: np.ndarray, rng: np.random.Generator | None) -> np.ndarray:
    """Rotation matrices (B, 3, 3) whose LAST row is the unit vector v (B, 3)."""
    B = len(v)
    a = rng.normal(size=(B, 3)) if rng is not None else np.tile([0.3, -0.7, 0.64], (B, 1))
    x = np.cross(v, a)
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    y = np.cross(v, x)
    return np.stack([x, y, v], axis=1)


def _polymul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Batched product of polynomials (B, p) × (B, q) -> (B, p + q − 1), highest power first."""
    p, q = a.shape[1], b.shape[1]
    out = np.zeros((a.shape[0], p + q - 1))
    for i in range(p):
        out[:, i:i + q] += a[:, i:i + 1] * b
    return out


def p3l(normals: np.ndarray, dirs: np.ndarray, points: np.ndarray, rng: np.random.Generator | None = None
        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Solve a batch of P3L problems.

    normals (B, 3, 3) unit camera-frame plane normals; dirs (B, 3, 3) unit world directions; points (B, 3, 3)
    one world point on each line. Returns (R (H, 3, 3), t (H, 3), sample index (H,)) for all real solutions.
    """
    Bn = len(normals)
    Qc = _basis_rows(normals[:, 0], rng)                # Qc n1 = e_z
    Qw3 = _basis_rows(dirs[:, 0], rng)                  # rows: x, y, d1
    Qw = Qw3[:, [2, 0, 1]]                              # rows: d1, x, y  -> Qw d1 = e_x, right-handed
    n2 = np.matmul(normals[:, 1:], Qc.transpose(0, 2, 1))  # (B, 2, 3): rows Qc n_k
    d2 = np.matmul(dirs[:, 1:], Qw.transpose(0, 2, 1))
    nx, ny, nz = n2[..., 0], n2[..., 1], n2[..., 2]
    dx, dy, dz = d2[..., 0], d2[..., 1], d2[..., 2]
    # coefficients of (1, cos β, sin β)
    P = np.stack([nx * dx, ny * dy, -ny * dz], axis=-1)
    Q = np.stack([ny * dx, -nx * dy, nx * dz], axis=-1)
    S = np.stack([np.zeros_like(nz), nz * dz, nz * dy], axis=-1)

    def tilde(X):  # × (1 + t²), as a quadratic in t = tan(β/2), highest power first
        return np.stack([X[..., 0] - X[..., 1], 2 * X[..., 2], X[..., 0] + X[..., 1]], axis=-1)

    Pt, Qt, St = tilde(P), tilde(Q), tilde(S)  # (B, 2, 3)
    c_num = _polymul(St[:, 1], Qt[:, 0]) - _polymul(St[:, 0], Qt[:, 1])   # cos α · D
    s_num = _polymul(Pt[:, 1], St[:, 0]) - _polymul(Pt[:, 0], St[:, 1])   # sin α · D
    den = _polymul(Pt[:, 0], Qt[:, 1]) - _polymul(Pt[:, 1], Qt[:, 0])     # D
    poly = _polymul(c_num, c_num) + _polymul(s_num, s_num) - _polymul(den, den)  # (B, 9)

    scale = np.max(np.abs(poly), axis=1, keepdims=True)
    scale[scale == 0] = 1.0
    poly = poly / scale
    lead = poly[:, 0]
    ok = np.abs(lead) > 1e-10
    roots = np.full((Bn, 8), np.nan + 0j)
    if np.any(ok):
        pk = poly[ok]
        comp = np.zeros((len(pk), 8, 8))
        comp[:, 0, :] = -pk[:, 1:] / pk[:, :1]
        comp[:, np.arange(1, 8), np.arange(0, 7)] = 1.0
        roots[ok] = np.linalg.eigvals(comp)
    real = np.isfinite(roots) & (np.abs(roots.imag) <= 1e-6 * (1.0 + np.abs(roots.real)))
    bi, ri = np.nonzero(real)
    if len(bi) == 0:
        return np.zeros((0, 3, 3)), np.zeros((0, 3)), np.zeros(0, dtype=int)
    tr = roots[bi, ri].real
    cb, sb = (1 - tr * tr) / (1 + tr * tr), 2 * tr / (1 + tr * tr)
    basis = np.stack([np.ones_like(cb), cb, sb], axis=-1)  # (H, 3)
    Pv = np.einsum("hkj,hj->hk", P[bi], basis)
    Qv = np.einsum("hkj,hj->hk", Q[bi], basis)
    Sv = np.einsum("hkj,hj->hk", S[bi], basis)
    D = Pv[:, 0] * Qv[:, 1] - Pv[:, 1] * Qv[:, 0]
    ca = (-Sv[:, 0] * Qv[:, 1] + Sv[:, 1] * Qv[:, 0])
    sa = (-Pv[:, 0] * Sv[:, 1] + Pv[:, 1] * Sv[:, 0])
    sgn = np.where(D < 0, -1.0, 1.0)
    ca, sa = ca * sgn, sa * sgn
    nrm = np.hypot(ca, sa)
    good = nrm > 1e-12
    bi, ca, sa, cb, sb, nrm = bi[good], ca[good], sa[good], cb[good], sb[good], nrm[good]
    ca, sa = ca / nrm, sa / nrm
    H = len(bi)
    Rz = np.zeros((H, 3, 3))
    Rz[:, 0, 0], Rz[:, 0, 1], Rz[:, 1, 0], Rz[:, 1, 1], Rz[:, 2, 2] = ca, -sa, sa, ca, 1.0
    Rx = np.zeros((H, 3, 3))
    Rx[:, 0, 0], Rx[:, 1, 1], Rx[:, 1, 2], Rx[:, 2, 1], Rx[:, 2, 2] = 1.0, cb, -sb, sb, cb
    R = np.matmul(np.matmul(np.matmul(Qc[bi].transpose(0, 2, 1), Rz), Rx), Qw[bi])  # Qcᵀ Rz Rx Qw
    # translation: n_iᵀ t = −n_iᵀ R P_i
    N = normals[bi]
    RP = np.matmul(points[bi], R.transpose(0, 2, 1))             # rows R P_i
    rhs = -np.sum(N * RP, axis=2)
    det = np.linalg.det(N)
    keep = np.abs(det) > 1e-12
    t = np.zeros((H, 3))
    if np.any(keep):
        t[keep] = np.linalg.solve(N[keep], rhs[keep][..., None])[..., 0]
    return R[keep], t[keep], bi[keep]
