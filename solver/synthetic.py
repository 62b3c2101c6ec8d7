"""Synthetic line-pair problems with known truth, shared by the tests and the benchmark.

Protocol (after the seed paper's simulation): a 1280×960 px camera with f = 967.74 px, a random camera pose,
3D segments 8–25 m in front of it whose endpoints project inside the image, Gaussian noise on the 2D endpoints.
The drawn 2D segment is a random sub-segment of the projected edge (a photo often shows only part of an edge),
so the 2D and 3D endpoints do not correspond.

With ``distortion`` the camera has that lens (:mod:`solver.distortion`): the scene is drawn in the photo's
(distorted) frame and every image point goes through the lens. With ``samples=(lo, hi)`` each line's image is
lo–hi points (uniformly many) spread evenly along the visible part of its edge, through the lens, each with its
own noise (``lines_2d`` is then their first and last, ``samples_2d`` all of them).

Scene kinds: ``"general"`` (random segments), ``"coplanar"`` (random segments on one plane),
``"coplanar-grid"`` (two families of parallel lines on a plane, a facade), ``"parallel3"`` (three orthogonal
families of parallel lines, not coplanar, a building), ``"parallel2"`` (two families, not coplanar).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .distortion import distort, max_monotonic_radius, undistort
from .geometry import project_points
from .types import Intrinsics

PAPER_INTRINSICS = Intrinsics(width=1280, height=960, fx=967.74)
KINDS = ("general", "coplanar", "coplanar-grid", "parallel3", "parallel2")


@dataclass(frozen=True)
class Problem:
    """One synthetic problem.

    lines_2d (N, 2, 2) noisy pixel endpoints; lines_3d (N, 2, 3) world endpoints; R (3, 3), t (3,) the true
    world→camera pose; K intrinsics (with the lens); inliers (N,) False for the wrong pairs; points_2d (M, 2),
    points_3d (M, 3); samples_2d: N arrays (M_i, 2) of noisy points along each edge, or None.
    """

    lines_2d: np.ndarray
    lines_3d: np.ndarray
    K: Intrinsics
    R: np.ndarray
    t: np.ndarray
    inliers: np.ndarray
    kind: str
    sigma: float
    points_2d: np.ndarray
    points_3d: np.ndarray
    samples_2d: list | None = None

    @property
    def lines(self):
        """What the solver is given as ``lines_2d``: the samples when there are any, else the endpoints."""
        return self.lines_2d if self.samples_2d is None else self.samples_2d


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """Uniformly distributed rotation (3, 3)."""
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def _backproject(K: Intrinsics, uv: np.ndarray, depth: float) -> np.ndarray:
    """The camera-frame point at ``depth`` seen at the photo pixel uv."""
    if K.has_distortion:
        uv = undistort(K, uv)
    return np.array([(uv[0] - K.cx) / K.fx, (uv[1] - K.cy) / K.fy, 1.0]) * depth


def _visible(K: Intrinsics, Xc: np.ndarray, margin: float = 2.0) -> bool:
    if not (8.0 <= Xc[2] <= 25.0):
        return False
    u, v = _proj_c(K, Xc)
    return margin <= u <= K.width - margin and margin <= v <= K.height - margin


def _proj_c(K: Intrinsics, Xc: np.ndarray) -> np.ndarray:
    """The photo pixel (through the lens) of the camera-frame point Xc (3,) (or points (..., 3)); NaN where the
    lens folds (beyond its monotonic radius no real lens shows the point)."""
    uv = np.array([K.fx * Xc[..., 0] / Xc[..., 2] + K.cx, K.fy * Xc[..., 1] / Xc[..., 2] + K.cy])
    if not K.has_distortion:
        return uv
    rho = np.hypot((uv[0] - K.cx) / K.fx, (uv[1] - K.cy) / K.fy)
    return np.where(rho < max_monotonic_radius(K.distortion), distort(K, uv.T).T, np.nan)


def _random_pixel(rng: np.random.Generator, K: Intrinsics) -> np.ndarray:
    """A random pixel of the photo (one that the lens shows: with strong barrel distortion the extreme corners
    of the photo have no pinhole point)."""
    while True:
        uv = rng.uniform([10.0, 10.0], [K.width - 10.0, K.height - 10.0])
        if not K.has_distortion or np.isfinite(undistort(K, uv)).all():
            return uv


def _segment_general(rng, K, min_px):
    while True:
        A = _backproject(K, _random_pixel(rng, K), rng.uniform(8, 25))
        B = _backproject(K, _random_pixel(rng, K), rng.uniform(8, 25))
        if np.linalg.norm(_proj_c(K, A) - _proj_c(K, B)) >= min_px:
            return A, B


def _segment_along(rng, K, min_px, direction, plane=None):
    """A segment with the given camera-frame direction, starting on the plane (n, d) if given."""
    for _ in range(1000):
        uv = _random_pixel(rng, K)
        ray = _backproject(K, uv, 1.0)
        if plane is None:
            A = ray * rng.uniform(8, 25)
        else:
            n, d = plane
            denom = n @ ray
            if abs(denom) < 1e-9:
                continue
            A = ray * (d / denom)
            if not _visible(K, A):
                continue
        s = rng.uniform(-30.0, 30.0)
        B = A + s * direction
        if _visible(K, B) and np.linalg.norm(_proj_c(K, A) - _proj_c(K, B)) >= min_px:
            return A, B
    raise RuntimeError("could not place a segment")


def _unit(v):
    return v / np.linalg.norm(v)


def random_problem(rng: np.random.Generator, n: int, sigma: float = 1.0, kind: str = "general",
                   outlier_ratio: float = 0.0, K: Intrinsics = PAPER_INTRINSICS, n_points: int = 0,
                   partial: bool = True, min_px: float = 60.0, distortion=None,
                   samples: tuple[int, int] | None = None) -> Problem:
    """A random problem of ``n`` line pairs (``round(outlier_ratio * n)`` of them wrong) and ``n_points`` points,
    seen through the lens ``distortion`` (k1, k2, k3) (default K's), with ``samples`` = (lo, hi) points per line."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}")
    if distortion is not None:
        K = K.with_distortion(distortion)
    R = random_rotation(rng)
    C = rng.uniform(-10.0, 10.0, size=3)
    t = -R @ C
    segs_c = _segments(rng, K, n, kind, min_px)  # (n, 2, 3) camera frame

    lines_3d = (segs_c.reshape(-1, 3) - t) @ R  # X = Rᵀ (x_c - t)
    lines_3d = lines_3d.reshape(n, 2, 3)
    if samples is None:
        lines_2d = np.empty((n, 2, 2))
        for i, (A, B) in enumerate(segs_c):
            s0, s1 = (rng.uniform(0.0, 0.3), rng.uniform(0.7, 1.0)) if partial else (0.0, 1.0)
            lines_2d[i, 0] = _proj_c(K, A + s0 * (B - A))
            lines_2d[i, 1] = _proj_c(K, A + s1 * (B - A))
        lines_2d += rng.normal(scale=sigma, size=lines_2d.shape)
        samples_2d = None
    else:
        samples_2d = [_edge_samples(rng, K, A, B, samples, sigma, partial) for A, B in segs_c]
        lines_2d = np.array([[a[0], a[-1]] for a in samples_2d]).reshape(n, 2, 2)
    inliers = _make_wrong_pairs(rng, K, R, t, lines_2d, lines_3d, outlier_ratio, sigma, min_px, samples_2d, samples)

    pts_c = np.array([_backproject(K, _random_pixel(rng, K), rng.uniform(8, 25)) for _ in range(n_points)])
    points_3d = ((pts_c - t) @ R) if n_points else np.zeros((0, 3))
    points_2d = (project_points(R, t, K, points_3d) + rng.normal(scale=sigma, size=(n_points, 2))
                 if n_points else np.zeros((0, 2)))
    return Problem(lines_2d, lines_3d, K, R, t, inliers, kind, sigma, points_2d, points_3d, samples_2d)


def _edge_samples(rng: np.random.Generator, K: Intrinsics, A: np.ndarray, B: np.ndarray, count: tuple[int, int],
                  sigma: float, partial: bool) -> np.ndarray:
    """count = (lo, hi): lo–hi noisy photo points (M, 2) evenly along the (visible part of the) edge A–B."""
    s0, s1 = (rng.uniform(0.0, 0.3), rng.uniform(0.7, 1.0)) if partial else (0.0, 1.0)
    m = int(rng.integers(count[0], count[1] + 1))
    s = np.linspace(s0, s1, m)[:, None]
    return _proj_c(K, A + s * (B - A)).T + rng.normal(scale=sigma, size=(m, 2))


def _segments(rng: np.random.Generator, K: Intrinsics, n: int, kind: str, min_px: float) -> np.ndarray:
    """n camera-frame segments (n, 2, 3) with the structure of ``kind``."""
    plane = families = None
    if kind.startswith("coplanar"):
        # a plane crossing the optical axis at 12–20 m, tilted up to 60° away from facing the camera
        tilt = np.radians(rng.uniform(0.0, 60.0))
        az = rng.uniform(0.0, 2 * np.pi)
        nrm = np.array([np.sin(tilt) * np.cos(az), np.sin(tilt) * np.sin(az), -np.cos(tilt)])
        P0 = np.array([0.0, 0.0, rng.uniform(12.0, 20.0)])
        plane = (nrm, nrm @ P0)
        e1 = _unit(np.cross(nrm, rng.normal(size=3)))
        e2 = np.cross(nrm, e1)
        families = [e1, e2] if kind == "coplanar-grid" else None
    elif kind in ("parallel3", "parallel2"):
        Rw = random_rotation(rng)
        families = [Rw[:, i] for i in range(3 if kind == "parallel3" else 2)]
    segs = []
    for i in range(n):
        if kind == "general":
            segs.append(_segment_general(rng, K, min_px))
        elif kind == "coplanar":
            ang = rng.uniform(0, np.pi)
            segs.append(_segment_along(rng, K, min_px, np.cos(ang) * e1 + np.sin(ang) * e2, plane))
        else:
            segs.append(_segment_along(rng, K, min_px, families[i % len(families)], plane))
    return np.array(segs)


def _make_wrong_pairs(rng: np.random.Generator, K: Intrinsics, R: np.ndarray, t: np.ndarray, lines_2d: np.ndarray,
                      lines_3d: np.ndarray, outlier_ratio: float, sigma: float, min_px: float,
                      samples_2d: list | None = None, count: tuple[int, int] | None = None) -> np.ndarray:
    """Replace ``round(outlier_ratio · n)`` image lines (in place: lines_2d, and samples_2d when given) by other
    edges of the scene; the inlier mask."""
    n = len(lines_2d)
    inliers = np.ones(n, dtype=bool)
    n_out = int(round(outlier_ratio * n))
    if not n_out:
        return inliers
    for i in rng.choice(n, size=n_out, replace=False):
        # a wrong pair: the image line belongs to some other edge of the scene
        while True:
            A, B = _segment_general(rng, K, min_px)
            if samples_2d is None:
                uv = np.array([_proj_c(K, A), _proj_c(K, B)]) + rng.normal(scale=sigma, size=(2, 2))
            else:
                pts = _edge_samples(rng, K, A, B, count, sigma, False)
                uv = pts[[0, -1]]
            proj = project_points(R, t, K, lines_3d[i])
            l = np.cross(np.append(uv[0], 1.0), np.append(uv[1], 1.0))
            l /= np.linalg.norm(l[:2])
            if np.min(np.abs(proj @ l[:2] + l[2])) > 20.0:
                lines_2d[i] = uv
                if samples_2d is not None:
                    samples_2d[i] = pts
                break
        inliers[i] = False
    return inliers
