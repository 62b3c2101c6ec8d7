# SPDX-License-Identifier: GPL-3.0-or-later
"""From a camera and a few pairs to many: project, match, solve robustly, and again (pure NumPy).

One round (:func:`suggest`): the candidate 3D lines' seen pieces at the current pose (depth test), the
predicted position error of each projected line from the pose's covariance (:func:`pose_covariance`, from the
pairs the pose was solved from, or a prior for a camera placed by hand), and the matches within those gates
(:mod:`.matching`). The loop (:func:`grow`): solve with the given pairs and the round's matches (RANSAC keeps a
wrong match from spoiling the pose; the matches it rejects are dropped), then match again from the new pose,
whose tighter covariance narrows the gates, until a round adds nothing or ``rounds`` is reached.

On a photo with a known lens, the detections and intrinsics given are the pinhole ones (:mod:`.lens`) and
``lens`` (:class:`.lens.LensLines`) holds what the solves measure instead: the samples in photo pixels and the
intrinsics with their distortion.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ...solver import Intrinsics, SolverError, solve_pose
from .lens import LensLines
from .matching import Matches, MatchOptions, match_lines
from .segments import Detections
from .visibility import VisibleLines, depth_map, visible_pieces

__all__ = ("GrowOptions", "GrowResult", "Round", "grow", "line_sigma", "lines_under", "pose_covariance",
           "prior_covariance", "suggest")


@dataclass(frozen=True)
class GrowOptions:
    """Tuning of :func:`suggest` and :func:`grow`."""

    match: MatchOptions = field(default_factory=MatchOptions)
    rounds: int = 4                 #: most rounds of :func:`grow`
    sigma_px: float = 1.0           #: assumed error of a hand-drawn line (px) when there are too few pairs
    min_sigma_px: float = 0.3       #: floor on the estimated line error (px)
    threshold_px: float = 2.0       #: inlier threshold of the robust solve, px
    min_threshold_px: float = 0.75  #: the threshold fitted to the inliers' spread is at least this, px
    min_piece_px: float = 15.0      #: shortest seen piece of a 3D line, px


# --- uncertainty ------------------------------------------------------------------------------------------

def _projection_jacobian(R, t, K: Intrinsics, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(pixels (M, 2), d pixel / d (δω, δt) (M, 2, 6)) for the camera-frame perturbation
    x_c' = exp([δω]×) x_c + δt of x_c = R X + t."""
    Xc = np.asarray(X, dtype=float).reshape(-1, 3) @ R.T + t
    x, y, z = Xc[:, 0], Xc[:, 1], np.where(np.abs(Xc[:, 2]) > 1e-9, Xc[:, 2], 1e-9)
    Jp = np.zeros((len(Xc), 2, 3))
    Jp[:, 0, 0] = K.fx / z
    Jp[:, 0, 2] = -K.fx * x / (z * z)
    Jp[:, 1, 1] = K.fy / z
    Jp[:, 1, 2] = -K.fy * y / (z * z)
    skew = np.zeros((len(Xc), 3, 3))          # d x_c / d δω = −[x_c]×
    skew[:, 0, 1], skew[:, 0, 2] = Xc[:, 2], -Xc[:, 1]
    skew[:, 1, 0], skew[:, 1, 2] = -Xc[:, 2], Xc[:, 0]
    skew[:, 2, 0], skew[:, 2, 1] = Xc[:, 1], -Xc[:, 0]
    J = np.concatenate([Jp @ skew, Jp], axis=2)
    uv = np.stack([K.fx * x / z + K.cx, K.fy * y / z + K.cy], axis=1)
    return uv, J


def _line_normals(lines_2d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(unit normals (N, 2), offsets (N,)) of the 2D lines (N, 2, 2): n·p = c on the line."""
    d = lines_2d[:, 1] - lines_2d[:, 0]
    n = np.stack([-d[:, 1], d[:, 0]], axis=1) / np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-12)[:, None]
    return n, np.einsum("ij,ij->i", n, lines_2d[:, 0])


def pose_covariance(R, t, K: Intrinsics, lines_2d, lines_3d, opts: GrowOptions | None = None) -> np.ndarray:
    """(6, 6) covariance of the camera-frame perturbation (δω rad, δt m) of a pose solved from the pairs
    (lines_2d (N, 2, 2) px, lines_3d (N, 2, 3) m): σ² (JᵀJ)⁻¹ over the endpoint-to-line distances, with σ their
    RMS (``sigma_px`` when fewer than 4 residuals are left over the 6 unknowns; at least ``min_sigma_px``)."""
    opts = opts or GrowOptions()
    L2 = np.asarray(lines_2d, dtype=float).reshape(-1, 2, 2)
    L3 = np.asarray(lines_3d, dtype=float).reshape(-1, 2, 3)
    n, c = _line_normals(L2)
    uv, J = _projection_jacobian(R, t, K, L3.reshape(-1, 3))
    nn = np.repeat(n, 2, axis=0)
    r = np.einsum("ij,ij->i", nn, uv) - np.repeat(c, 2)
    A = np.einsum("ij,ijk->ik", nn, J)
    dof = len(r) - 6
    sigma = float(np.sqrt(r @ r / dof)) if dof >= 4 else opts.sigma_px
    sigma = max(sigma, opts.min_sigma_px)
    H = A.T @ A
    scale = np.sqrt(np.maximum(np.diag(H), 1e-30))
    Hn = H / np.outer(scale, scale)
    return sigma * sigma * np.linalg.pinv(Hn, rcond=1e-10) / np.outer(scale, scale)


def prior_covariance(R, t, K: Intrinsics, target: np.ndarray, angle_deg: float = 5.0,
                     distance_frac: float = 0.1) -> np.ndarray:
    """(6, 6) covariance of a camera placed by hand: rotation off by ``angle_deg`` and position by
    ``distance_frac`` of the distance to ``target`` (3,) world, each as a 1-σ spread over the axes."""
    del K
    C = -R.T @ t
    dist = float(np.linalg.norm(np.asarray(target, dtype=float) - C))
    sa = np.radians(angle_deg) / np.sqrt(3.0)
    st = distance_frac * dist / np.sqrt(3.0)
    # δt in the camera frame for a centre error δC: δt = −R δC (plus the rotation's share, left out)
    return np.diag([sa * sa] * 3 + [st * st] * 3)


def line_sigma(R, t, K: Intrinsics, cov: np.ndarray, lines_3d: np.ndarray, V: VisibleLines) -> np.ndarray:
    """(P, 2) predicted 1-σ error (px, across the projected line) at the two ends of each seen piece."""
    L3 = np.asarray(lines_3d, dtype=float).reshape(-1, 2, 3)
    if not len(V):
        return np.zeros((0, 2))
    A, B = L3[V.line, 0], L3[V.line, 1]
    ends = np.stack([A + V.s0[:, None] * (B - A), A + V.s1[:, None] * (B - A)], axis=1)
    _, J = _projection_jacobian(R, t, K, ends.reshape(-1, 3))
    d = V.q2 - V.q1
    n = np.stack([-d[:, 1], d[:, 0]], axis=1) / np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-12)[:, None]
    g = np.einsum("ij,ijk->ik", np.repeat(n, 2, axis=0), J)           # (2P, 6)
    var = np.einsum("ik,kl,il->i", g, cov, g)
    return np.sqrt(np.maximum(var, 0.0)).reshape(-1, 2)


def lines_under(lines_3d: np.ndarray, p1: np.ndarray, p2: np.ndarray, R, t, K: Intrinsics) -> np.ndarray:
    """(N, 2, 3) the pieces of the 3D lines (N, 2, 3) that the image segments p1-p2 (N, 2) show at the pose: the
    points of each 3D line nearest to the viewing rays of the segment's ends. A pair's residual (the distance
    of its projected 3D ends from the 2D line) is then measured where the segment is, not at the far ends of a
    long edge of which it shows a little."""
    L3 = np.asarray(lines_3d, dtype=float).reshape(-1, 2, 3)
    C = -R.T @ t
    Kinv = np.linalg.inv(K.K)
    A, d = L3[:, 0], L3[:, 1] - L3[:, 0]
    out = np.empty_like(L3)
    for k, p in enumerate((p1, p2)):
        ray = np.concatenate([np.asarray(p, dtype=float).reshape(-1, 2), np.ones((len(L3), 1))], axis=1) @ Kinv.T @ R
        w0 = A - C
        a, b, c = np.einsum("ij,ij->i", d, d), np.einsum("ij,ij->i", d, ray), np.einsum("ij,ij->i", ray, ray)
        dd, e = np.einsum("ij,ij->i", d, w0), np.einsum("ij,ij->i", ray, w0)
        den = a * c - b * b
        s = np.where(np.abs(den) > 1e-12 * a * c, (b * e - c * dd) / np.where(den != 0, den, 1.0), 0.0)
        out[:, k] = A + s[:, None] * d
    return out


# --- one round and the loop -------------------------------------------------------------------------------

@dataclass(frozen=True)
class Round:
    """One round: the seen pieces, their predicted error, the matches, and how long it took (s)."""

    visible: VisibleLines
    sigma: np.ndarray
    matches: Matches
    seconds: float


def suggest(D: Detections, lines_3d: np.ndarray, triangles: np.ndarray | None, K: Intrinsics, R, t,
            cov: np.ndarray, opts: GrowOptions | None = None, depth: np.ndarray | None = None,
            exclude_segments=None, frame: tuple | None = None) -> Round:
    """One round of matching at the pose (R, t) with covariance ``cov`` (see the module docstring).

    triangles (T, 3, 3): the scene's world triangles for the depth test (None: no occlusion), or a ready
    ``depth`` (H, W) map of this pose (of ``frame``'s intrinsics when given). ``frame``: (pinhole intrinsics,
    offset (2,) of their pixels from K's) to project and depth-test in instead of K's own frame
    (:func:`.lens.pinhole_frame`); the seen pieces come back in K's pixels.
    """
    opts = opts or GrowOptions()
    t0 = time.perf_counter()
    Kf, off = frame if frame is not None else (K, None)
    if depth is None and triangles is not None and len(triangles):
        depth = depth_map(triangles, R, t, Kf)
    V = visible_pieces(lines_3d, R, t, Kf, depth, min_px=opts.min_piece_px)
    if off is not None and off.any():
        V = VisibleLines(V.line, V.s0, V.s1, V.q1 - off, V.q2 - off)
    sigma = line_sigma(R, t, K, cov, lines_3d, V)
    M = match_lines(V, D, sigma, opts.match, exclude_segments=exclude_segments)
    return Round(V, sigma, M, time.perf_counter() - t0)


@dataclass(frozen=True)
class GrowResult:
    """The outcome of :func:`grow`.

    rotation, translation: the final pose; line (M,), segment (M,): the accepted matches (3D line index,
    detection index), all inliers of the final robust solve; rounds: the :class:`Round` of each round;
    solves: the ``PoseResult`` after each round; seconds (per round, matching + solve).
    """

    rotation: np.ndarray
    translation: np.ndarray
    line: np.ndarray
    segment: np.ndarray
    rounds: list
    solves: list
    seconds: list
    cpu_seconds: list = field(default_factory=list)


def _solve(L2, L3, K, R, t, opts: GrowOptions, lens: LensLines | None = None, segments=None):
    """Robust solve from (R, t) at ``threshold_px``, then again at a threshold fitted to the inliers' own spread
    (2.5 robust σ, at least ``min_threshold_px``): detected edges are accurate, so a match a pixel or two off
    the rest (e.g. a texture edge beside the model edge) stands out once the pose is good. With ``lens``, the 2D
    lines are the fixed pairs' and the detections ``segments``' samples, measured through the lens."""
    if lens is not None:
        L2, K = lens.lines_2d(segments), lens.K
    res = solve_pose(L2, L3, K, initial=(R, t), robust=True, threshold_px=opts.threshold_px)
    r = np.asarray(res.residuals_px, dtype=float)[np.asarray(res.inliers, dtype=bool)]
    if len(r) < 8:
        return res
    thr = max(opts.min_threshold_px, 2.5 * 1.4826 * float(np.median(r)))
    if thr >= opts.threshold_px:
        return res
    return solve_pose(L2, L3, K, initial=(res.rotation, res.translation), robust=True, threshold_px=thr)


def grow(D: Detections, lines_3d: np.ndarray, triangles, K: Intrinsics, R, t, *, lines_2d_fixed=None,
         lines_3d_fixed=None, cov: np.ndarray | None = None, opts: GrowOptions | None = None,
         lens: LensLines | None = None) -> GrowResult:
    """Rounds of :func:`suggest` and robust solves from the pose (R, t) (see the module docstring).

    lines_2d_fixed (N, 2, 2) / lines_3d_fixed (N, 2, 3): the user's own pairs, kept in every solve. ``cov``:
    the starting pose's covariance (default: from the fixed pairs; give :func:`prior_covariance` for a camera
    placed by hand). ``lens``: solve through the photo's lens (``D``, ``K`` and the fixed 2D lines are then
    the pinhole ones, see the module docstring).
    """
    opts = opts or GrowOptions()
    F2 = np.zeros((0, 2, 2)) if lines_2d_fixed is None else np.asarray(lines_2d_fixed, dtype=float).reshape(-1, 2, 2)
    F3 = np.zeros((0, 2, 3)) if lines_3d_fixed is None else np.asarray(lines_3d_fixed, dtype=float).reshape(-1, 2, 3)
    L3 = np.asarray(lines_3d, dtype=float).reshape(-1, 2, 3)
    if cov is None:
        cov = pose_covariance(R, t, K, F2, F3, opts)
    R, t = np.asarray(R, dtype=float), np.asarray(t, dtype=float)
    rounds, solves, secs, cpu = [], [], [], []
    line = seg = np.zeros(0, np.int64)
    prev = set()
    frame = lens.frame if lens is not None else None
    for _ in range(opts.rounds):
        t0, c0 = time.perf_counter(), time.process_time()
        rd = suggest(D, L3, triangles, K, R, t, cov, opts, frame=frame)
        M = rd.matches
        L2 = np.concatenate([F2, np.stack([D.p1[M.segment], D.p2[M.segment]], axis=1)])
        L3all = np.concatenate([F3, lines_under(L3[M.line], D.p1[M.segment], D.p2[M.segment], R, t, K)])
        try:
            res = _solve(L2, L3all, K, R, t, opts, lens, M.segment)
        except SolverError:
            rounds.append(rd)
            secs.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
            break
        inl = np.asarray(res.inliers, dtype=bool)[len(F2):]
        line, seg = M.line[inl], M.segment[inl]
        R, t = res.rotation, res.translation
        used2 = np.concatenate([F2, L2[len(F2):][inl]])
        used3 = np.concatenate([F3, L3all[len(F3):][inl]])
        cov = pose_covariance(R, t, K, used2, used3, opts)
        rounds.append(rd)
        solves.append(res)
        secs.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        now = set(zip(line.tolist(), seg.tolist()))
        if now <= prev:
            break
        prev = now
    return GrowResult(R, t, line, seg, rounds, solves, secs, cpu)
