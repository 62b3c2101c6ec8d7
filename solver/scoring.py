"""MSAC scores of many pose hypotheses at once: how far each line pair is from fitting each hypothesis.

Two measures of a line pair, both in pixels of a pinhole camera: the RMS distance of its two projected 3D
endpoints to its image line (:func:`score_hypotheses`, two-point lines), or the RMS distance of its image samples
to the line through its projected 3D endpoints (:func:`score_samples`, lines with samples along the edge). A pair
with an endpoint behind the camera never fits. Conventions as in :mod:`solver.types`.
"""

from __future__ import annotations

import numpy as np

from .samples import LineSamples
from .types import Intrinsics


def score_hypotheses(R: np.ndarray, t: np.ndarray, K: Intrinsics, lines_px: np.ndarray, lines_3d: np.ndarray,
                     thr: float, f: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """MSAC scores (H,) (lower is better) and inlier masks (H, N) of hypotheses R (H, 3, 3), t (H, 3).

    ``f`` (H,) overrides fx per hypothesis (fy scaled by the same factor).
    """
    u, v, z = _project(R, t, K, lines_3d, f)
    a = np.repeat(lines_px[:, 0], 2)
    b = np.repeat(lines_px[:, 1], 2)
    c = np.repeat(lines_px[:, 2], 2)
    d = (u * a + v * b + c).reshape(len(R), -1, 2)
    rms2 = 0.5 * (d[..., 0] ** 2 + d[..., 1] ** 2)
    front = (z.reshape(len(R), -1, 2) > 0).all(axis=2)
    rms2 = np.where(front, rms2, np.inf)
    inl = rms2 <= thr * thr
    cap = thr * thr if np.isfinite(thr) else 1e12
    score = np.minimum(rms2, cap).sum(axis=1)
    return score, inl


def _project(R: np.ndarray, t: np.ndarray, K: Intrinsics, lines_3d: np.ndarray, f: np.ndarray | None):
    """Pinhole pixels u, v (H, 2N) of the endpoints and their depths z (H, 2N)."""
    XT = lines_3d.reshape(-1, 3).T
    Xc = np.matmul(R, XT) + t[:, :, None]                          # (H, 3, 2N)
    z = Xc[:, 2]
    zs = np.where(np.abs(z) < 1e-12, 1e-12, z)
    fx = K.fx if f is None else f[:, None]
    fy = K.fy if f is None else f[:, None] * (K.fy / K.fx)
    return fx * Xc[:, 0] / zs + K.cx, fy * Xc[:, 1] / zs + K.cy, z


def score_samples(R: np.ndarray, t: np.ndarray, K: Intrinsics, samples: LineSamples, lines_3d: np.ndarray,
                  thr: float, f: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """MSAC scores (H,) and inlier masks (H, N) of hypotheses R (H, 3, 3), t (H, 3) by the RMS distance of each
    line's samples (pinhole pixels of K) to the line through its projected endpoints. ``f`` (H,) overrides fx."""
    u, v, z = _project(R, t, K, lines_3d, f)
    u1, u2, v1, v2 = u[:, 0::2], u[:, 1::2], v[:, 0::2], v[:, 1::2]           # (H, N)
    a, b = v1 - v2, u2 - u1
    norm = np.hypot(a, b)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(norm > 1e-12, 1.0 / norm, np.nan)
        li = samples.line
        d = ((a * inv)[:, li] * samples.uv[:, 0] + (b * inv)[:, li] * samples.uv[:, 1]
             + ((u1 * v2 - u2 * v1) * inv)[:, li])
        rms2 = np.add.reduceat(d * d, samples.first, axis=1) / samples.counts
    front = (z.reshape(len(R), -1, 2) > 0).all(axis=2)
    rms2 = np.where(front & np.isfinite(rms2), rms2, np.inf)
    inl = rms2 <= thr * thr
    cap = thr * thr if np.isfinite(thr) else 1e12
    return np.minimum(rms2, cap).sum(axis=1), inl
