# SPDX-License-Identifier: GPL-3.0-or-later
"""The pieces of 3D lines a camera sees: projection and the depth test (pure NumPy).

The depth buffer is the projection's own (``texture.raster.depth_buffer``, row 0 = bottom), drawn through the
clip matrix of a computer-vision pose (:func:`clip_matrix`). A point of a line is seen when it is in front of
the camera, inside the frame, and not behind the surface the buffer holds around its pixel: the farthest depth
of the 3 × 3 pixels around it is at least its own depth less ``rel_tol`` of it (an edge lies on the border of
the faces it joins, so one of the pixels around it shows that face or what is behind it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...solver import Intrinsics
from ..texture.raster import depth_buffer

__all__ = ("VisibleLines", "clip_matrix", "depth_map", "max_filter3", "project", "visible_pieces")


def clip_matrix(R: np.ndarray, t: np.ndarray, K: Intrinsics) -> np.ndarray:
    """(4, 4) world -> clip matrix (``texture.raster``'s convention: screen y up, depth = clip w) of the pose
    ``x_c = R X + t`` (camera x right, y down, z forward) with pinhole intrinsics ``K``."""
    W, H = K.width, K.height
    M = np.array([[2.0 * K.fx / W, 0.0, 2.0 * K.cx / W - 1.0],
                  [0.0, -2.0 * K.fy / H, 1.0 - 2.0 * K.cy / H],
                  [0.0, 0.0, 1.0],
                  [0.0, 0.0, 1.0]])
    A = np.zeros((4, 4))
    A[:, :3] = M @ R
    A[:, 3] = M @ t
    return A


def depth_map(triangles: np.ndarray, R: np.ndarray, t: np.ndarray, K: Intrinsics, near: float = 0.05) -> np.ndarray:
    """(H, W) nearest depth (camera z) of the world triangles (T, 3, 3) seen by the pose, row 0 = bottom,
    ``inf`` where nothing is seen."""
    return depth_buffer(np.asarray(triangles, dtype=float).reshape(-1, 3, 3), clip_matrix(R, t, K),
                        K.width, K.height, near)


def max_filter3(a: np.ndarray) -> np.ndarray:
    """(H, W) largest value over each pixel's 3 × 3 neighbourhood (borders repeated)."""
    p = np.pad(a, 1, mode="edge")
    H, W = a.shape
    out = a.copy()
    for dy in (0, 1, 2):
        for dx in (0, 1, 2):
            np.maximum(out, p[dy:dy + H, dx:dx + W], out=out)
    return out


def project(R: np.ndarray, t: np.ndarray, K: Intrinsics, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World points (..., 3) -> (pixels (..., 2), depth z (...)) of the pinhole pose."""
    Xc = np.asarray(X, dtype=float) @ R.T + t
    z = Xc[..., 2]
    zs = np.where(np.abs(z) > 1e-12, z, 1e-12)
    return np.stack([K.fx * Xc[..., 0] / zs + K.cx, K.fy * Xc[..., 1] / zs + K.cy], axis=-1), z


@dataclass(frozen=True)
class VisibleLines:
    """Seen pieces of 3D lines.

    line (P,): index of the 3D line of each piece; s0, s1 (P,): the piece's ends as fractions along the 3D
    line (p1 + s (p2 − p1)); q1, q2 (P, 2): the ends projected, px.
    """

    line: np.ndarray
    s0: np.ndarray
    s1: np.ndarray
    q1: np.ndarray
    q2: np.ndarray

    def __len__(self) -> int:
        return len(self.line)

    @property
    def length(self) -> np.ndarray:
        return np.hypot(*(self.q2 - self.q1).T)


def visible_pieces(lines: np.ndarray, R: np.ndarray, t: np.ndarray, K: Intrinsics, depth: np.ndarray | None, *,
                   samples: int = 160, min_px: float = 15.0, rel_tol: float = 0.005, margin_px: float = 2.0,
                   near: float = 0.05) -> VisibleLines:
    """The seen pieces of ``lines`` (L, 2, 3) world (see the module docstring); ``depth`` (H, W) row 0 = bottom
    from :func:`depth_map` (None: no occlusion test). Pieces shorter than ``min_px`` are left out."""
    L = np.asarray(lines, dtype=float).reshape(-1, 2, 3)
    s = (np.arange(samples) + 0.5) / samples
    X = L[:, :1] + s[None, :, None] * (L[:, 1:] - L[:, :1])          # (L, S, 3)
    uv, z = project(R, t, K, X)
    W, H = K.width, K.height
    seen = (z > near) & (uv[..., 0] >= margin_px) & (uv[..., 0] <= W - margin_px)
    seen &= (uv[..., 1] >= margin_px) & (uv[..., 1] <= H - margin_px)
    if depth is not None and seen.any():
        far = max_filter3(depth)
        col = np.clip(np.floor(uv[..., 0]).astype(np.int64), 0, W - 1)
        row = np.clip(H - 1 - np.floor(uv[..., 1]).astype(np.int64), 0, H - 1)
        seen &= far[row, col] >= z * (1.0 - rel_tol)
    # runs of seen samples along each line
    pad = np.zeros((len(L), 1), dtype=bool)
    edge = np.diff(np.concatenate([pad, seen, pad], axis=1).astype(np.int8), axis=1)
    li, a = np.nonzero(edge == 1)
    lj, b = np.nonzero(edge == -1)
    order_a, order_b = np.lexsort((a, li)), np.lexsort((b, lj))
    li, a, b = li[order_a], a[order_a], b[order_b] - 1
    s0 = np.maximum(s[a] - 0.5 / samples, 0.0)
    s1 = np.minimum(s[b] + 0.5 / samples, 1.0)
    P1 = L[li, 0] + s0[:, None] * (L[li, 1] - L[li, 0])
    P2 = L[li, 0] + s1[:, None] * (L[li, 1] - L[li, 0])
    q1, _ = project(R, t, K, P1)
    q2, _ = project(R, t, K, P2)
    keep = np.hypot(*(q2 - q1).T) >= min_px
    return VisibleLines(li[keep], s0[keep], s1[keep], q1[keep], q2[keep])
