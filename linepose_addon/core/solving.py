# SPDX-License-Identifier: GPL-3.0-or-later
"""Solve a photo's camera from its enabled line and point pairs, and write the ``PoseResult`` into the photo."""

from __future__ import annotations

import math

import numpy as np

from ...solver import SolveOptions, solve_pose
from ...solver.geometry import project_points
from ..properties import LinePoseError, photo_intrinsics
from .pairs import enabled_line_samples
from .points import enabled_points


def _finite(x, default=0.0):
    try:
        x = float(x)
    except (TypeError, ValueError):
        return default
    return x if math.isfinite(x) else default


def _point_fit(res, P2: np.ndarray, P3: np.ndarray, threshold_px: float | None) -> tuple[np.ndarray, np.ndarray]:
    """(residuals (M,) px, inliers (M,) bool) of the M enabled point pairs under the solved pose: the solver's
    own when it used the points, else (a method that ignores points, e.g. "seed") measured here against the
    threshold the solver would have used."""
    p_res = np.asarray(res.point_residuals_px, dtype=float).ravel()
    p_in = np.asarray(res.point_inliers, dtype=bool).ravel()
    if len(p_res) == len(P2) and len(p_in) == len(P2):
        return p_res, p_in
    if not len(P2):
        return np.zeros(0), np.zeros(0, dtype=bool)
    p_res = np.linalg.norm(project_points(res.rotation, res.translation, res.intrinsics, P3) - P2, axis=1)
    thr = SolveOptions().threshold_px if threshold_px is None else float(threshold_px)
    return p_res, p_res <= thr


def _write_std(photo, std: dict | None) -> None:
    std = std or {}
    pos = std.get("position_m")
    ang = std.get("angles_deg")
    dist = std.get("distortion")
    photo.std_position = [_finite(v) for v in pos] if pos is not None else (0.0, 0.0, 0.0)
    photo.std_angles = [_finite(v) for v in ang] if ang is not None else (0.0, 0.0, 0.0)
    photo.std_focal = _finite(std.get("focal_px"))
    photo.std_k1, photo.std_k2, photo.std_k3 = [_finite(v) for v in dist] if dist is not None else (0.0, 0.0, 0.0)


#: Estimate Distortion (LinePosePhoto.estimate_distortion) -> solve_pose's estimate_distortion
ESTIMATE = {'NONE': None, 'K1': "k1", 'K1K2': "k1k2"}


def _write_flags(items, indices: list[int], residuals, inliers) -> None:
    """Residual and inlier flag of each item used (``indices``); the others get 0 / False."""
    for item in items:
        item.residual_px, item.inlier = 0.0, False
    for k, i in enumerate(indices):
        items[i].residual_px = _finite(residuals[k])
        items[i].inlier = bool(inliers[k])


def write_result(photo, res, pair_indices: list[int], point_indices: list[int], p_res, p_in) -> None:
    """Store a ``PoseResult`` in the photo: pose, intrinsics, RMS, inliers (lines + points), σ, and the residual /
    inlier flag of each pair and point pair (``p_res`` / ``p_in`` for the points, see :func:`_point_fit`)."""
    photo.solved = True
    photo.rms_px = _finite(res.rms_px)
    photo.n_inliers = int(np.count_nonzero(res.inliers)) + int(np.count_nonzero(p_in))
    photo.iterations = int(res.iterations)
    photo.method = str(res.method)
    photo.rotation = [float(v) for v in np.asarray(res.rotation, dtype=float).ravel()]
    photo.translation = [float(v) for v in np.asarray(res.translation, dtype=float).ravel()]
    Ki = res.intrinsics
    photo.solved_fx, photo.solved_fy, photo.solved_cx, photo.solved_cy = Ki.fx, Ki.fy, Ki.cx, Ki.cy
    photo.solved_k1, photo.solved_k2, photo.solved_k3 = (float(v) for v in Ki.distortion)
    _write_std(photo, res.std)
    _write_flags(photo.pairs, pair_indices, res.residuals_px, res.inliers)
    _write_flags(photo.points, point_indices, p_res, p_in)


def solve_photo(scene, photo, *, use_last_pose: bool = False,  # noqa: ARG001 (scene: see below)
                threshold_px: float | None = None, method: str = "auto"):
    """Solve the photo's camera from its enabled line and point pairs with ``solver.solve_pose``; returns the
    PoseResult (points count toward the minimum number of pairs, e.g. 3 lines + 1 point).

    Each 2D line is measured by its samples when it has them (``core.pairs.line_samples``), else by its ends;
    the photo's lens distortion (k1, k2, k3) is applied, and estimated as Estimate Distortion says. Writes the
    pose, intrinsics (with the distortion: ``solved_k1..3``, σ ``std_k1..3``), RMS, inliers (lines + points), σ
    and per-pair / per-point residual and inlier flag into the photo (the camera object is updated separately,
    see :func:`create_or_update_camera`).
    ``use_last_pose`` starts from the previous solution. On any error (PhotoError, LinePoseError, SolverError)
    nothing is changed.

    ``scene`` is not read (everything the solve needs is in the photo); it stays first, like in the other
    scene-level calls (``import_pairs``, ``create_or_update_camera``), because scripts and operators call
    ``solve_photo(scene, photo)`` positionally.
    """
    if photo is None:
        raise LinePoseError("No photo: add a photo first")
    K = photo_intrinsics(photo)
    idx, S2, L3 = enabled_line_samples(photo)
    pidx, P2, P3 = enabled_points(photo)
    initial = None
    if use_last_pose and photo.solved:
        initial = (np.array(photo.rotation, dtype=float).reshape(3, 3), np.array(photo.translation, dtype=float))
    # lines with samples go as a list of (M_i, 2) arrays; without any, as the (N, 2, 2) ends (the pinhole solve)
    L2 = S2 if any(len(s) > 2 for s in S2) else np.array(S2, dtype=float).reshape(-1, 2, 2)
    est = ESTIMATE[photo.estimate_distortion]
    res = solve_pose(L2, L3, K, initial=initial, robust=True, estimate_focal=bool(photo.estimate_focal),
                     method=method, threshold_px=threshold_px,
                     points_2d=P2 if len(pidx) else None, points_3d=P3 if len(pidx) else None,
                     **({"estimate_distortion": est} if est else {}))
    p_res, p_in = _point_fit(res, P2, P3, threshold_px)
    write_result(photo, res, idx, pidx, p_res, p_in)
    return res
