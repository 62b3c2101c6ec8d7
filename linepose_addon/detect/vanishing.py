# SPDX-License-Identifier: GPL-3.0-or-later
"""Rotation from vanishing points (step 1 of :func:`.align.align_pose`, pure NumPy).

The model's main edge directions (3D, :func:`main_directions`) must meet, in the photo, at their vanishing
points ``K R d``. Every detected segment votes for the direction whose vanishing point it points at — a facade's
texture (courses, joints) is aligned with its edges, so it helps here instead of confusing — and the rotation is
moved (Nelder–Mead over its three angles, :mod:`.nelder_mead`, with a tolerance that narrows from
``vp_tolerances_deg[0]`` to the last) to where the segments point at the vanishing points best. Translation does
not move vanishing points, so this needs no correspondence at all.
"""

from __future__ import annotations

import numpy as np

from ...solver import Intrinsics
from .align_options import AlignOptions
from .nelder_mead import nelder_mead
from .records import Detections

__all__ = ("main_directions", "rotation_from_vanishing_points")


def _rotate(R, p, f: float) -> np.ndarray:
    """exp([δω]×) R with δω = p / f (rad): p (3,) in pixels of image motion."""
    w = np.asarray(p, dtype=float) / f
    th = float(np.linalg.norm(w))
    if th < 1e-12:
        return np.array(R, dtype=float)
    k = w / th
    Kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return (np.eye(3) + np.sin(th) * Kx + (1.0 - np.cos(th)) * (Kx @ Kx)) @ R


def main_directions(lines_3d: np.ndarray, weights: np.ndarray | None = None, max_directions: int = 8,
                    tol_deg: float = 1.0) -> np.ndarray:
    """(k, 3) unit 3D directions shared by the most line length (``weights``: per line, default its length),
    up to sign, lines within ``tol_deg`` counted together."""
    L3 = np.asarray(lines_3d, dtype=float).reshape(-1, 2, 3)
    d = L3[:, 1] - L3[:, 0]
    ln = np.linalg.norm(d, axis=1)
    ok = ln > 1e-9
    d, w = d[ok] / ln[ok, None], (ln if weights is None else np.asarray(weights, dtype=float))[ok]
    cos = np.abs(d @ d.T) >= np.cos(np.radians(tol_deg))
    out = []
    free = np.ones(len(d), dtype=bool)
    while free.any() and len(out) < max_directions:
        mass = (cos & free[None, :]) @ w * free
        i = int(np.argmax(mass))
        if mass[i] <= 0:
            break
        grp = cos[i] & free
        s = np.sign(d[grp] @ d[i])[:, None]
        v = (d[grp] * s * w[grp, None]).sum(axis=0)
        out.append(v / np.linalg.norm(v))
        free &= ~grp
    return np.array(out).reshape(-1, 3)


def _vp_score(R, dirs: np.ndarray, K: Intrinsics, mid: np.ndarray, u: np.ndarray, w: np.ndarray,
              tol: float) -> float:
    """Share of the segments' weight pointing at a vanishing point of ``dirs`` under R (Gaussian in the sine of
    the angle, σ = tol rad)."""
    v = (K.K @ R @ dirs.T).T                                   # (k, 3) homogeneous vanishing points
    to_vp = v[None, :, :2] - mid[:, None, :] * v[None, :, 2:3]  # (n, k, 2)
    nrm = np.maximum(np.linalg.norm(to_vp, axis=2), 1e-12)
    sin = np.abs(u[:, None, 0] * to_vp[..., 1] - u[:, None, 1] * to_vp[..., 0]) / nrm
    return float(np.sum(w * np.exp(-0.5 * (sin / tol) ** 2).max(axis=1)) / max(w.sum(), 1e-12))


def rotation_from_vanishing_points(D: Detections, dirs: np.ndarray, K: Intrinsics, R,
                                   opts: AlignOptions | None = None) -> tuple[np.ndarray, float]:
    """(rotation, score) that makes the segments of ``D`` point at the vanishing points of the 3D directions
    ``dirs`` (k, 3) best, searched near R (see the module docstring)."""
    opts = opts or AlignOptions()
    use = D.length >= opts.min_segment_px
    mid = 0.5 * (D.p1[use] + D.p2[use])
    u = (D.p2[use] - D.p1[use]) / D.length[use, None]
    w = D.length[use] * np.minimum(D.contrast[use], 0.5)
    R = np.asarray(R, dtype=float)
    p = np.zeros(3)
    score = 0.0
    for tol_deg in opts.vp_tolerances_deg:
        tol = np.radians(tol_deg)

        def cost(q, tol=tol):
            return -_vp_score(_rotate(R, q, K.fx), dirs, K, mid, u, w, tol)

        p, v = nelder_mead(cost, p, K.fx * 2.0 * tol, opts.max_evals)
        score = -v
    return _rotate(R, p, K.fx), score
