# SPDX-License-Identifier: GPL-3.0-or-later
"""The photo's lens in the projection (pure NumPy, no bpy): where a pinhole image point lies in the DISTORTED
photo, in the projection's image space.

The model is the solver's (:mod:`solver.distortion`, Blender's POLYNOMIAL, issue 10): a pinhole pixel ``p_u``
with normalised coordinates ``x_n = (p_u − c) / f`` lies in the photo at ``c + f·x_n·L``,
``L = 1 + k1 r² + k2 r⁴ + k3 r⁶``, ``r² = |x_n|²``. In the projection's image space (``u = ax·X/Z + bx``,
``v = ay·Y/Z + by`` of a camera-local point, see ``raster.perspective_coefficients``) the principal point is
``(bx, by)`` and the normalised coordinates are ``(−X/Z, Y/Z)`` (Blender camera: y up, looking down −z), so with
``q = (X/Z, Y/Z)``::

    r² = qx² + qy²,   L = 1 + r²·(k1 + r²·(k2 + r²·k3)),   u_d = (qx·L)·ax + bx,   v_d = (qy·L)·ay + by

— the focal length and principal point are the camera's own (those of the solve it was made from), so the
photo is sampled exactly where the solver's ``project_points`` puts a world point. The shader evaluates the same
expression in math nodes (``nodes.projection_group``), the bake with NumPy (``sampling.view_texels``).

A point gets colour from the photo only where its pinhole point lies inside the (pinhole) frame, where the
depth map is, its distorted point inside the photo, and ``r² < fold_r2``, the square of the radius where the
lens folds over (:func:`solver.distortion.max_monotonic_radius`; beyond it the polynomial turns back and
would sample the photo a second time). :func:`fold_message` refuses a lens that folds inside the frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...solver.distortion import max_monotonic_radius


@dataclass(frozen=True)
class Lens:
    """A photo's radial distortion as the projection applies it."""

    k: tuple[float, float, float]     # (k1, k2, k3), POLYNOMIAL
    fold_r2: float                    # squared normalised (pinhole) radius where the lens folds over; inf: never

    @property
    def distorts(self) -> bool:
        return any(v != 0.0 for v in self.k)


def lens_of(k) -> Lens | None:
    """The ``Lens`` of coefficients k = (k1, k2, k3), or None for a pinhole lens (all zero)."""
    k = tuple(float(v) for v in k)
    if len(k) != 3 or not all(math.isfinite(v) for v in k):
        raise ValueError(f"distortion must be three finite numbers (k1, k2, k3), got {k}")
    if not any(k):
        return None
    rho = max_monotonic_radius(k)
    return Lens(k=k, fold_r2=rho * rho if math.isfinite(rho) else math.inf)


def frame_radius(coefficients) -> float:
    """Normalised radius of the farthest corner of the pinhole frame (u, v in [0, 1]) of a camera whose
    image-space coefficients are ``(ax, bx, ay, by)``."""
    ax, bx, ay, by = coefficients
    qx = max(abs(bx), abs(1.0 - bx)) / abs(ax)
    qy = max(abs(by), abs(1.0 - by)) / abs(ay)
    return math.hypot(qx, qy)


def fold_message(lens: Lens | None, coefficients) -> str | None:
    """Why ``lens`` cannot be used with that camera (it folds the image over inside the frame), or None."""
    if lens is None or lens.fold_r2 == math.inf:
        return None
    r_c = frame_radius(coefficients)
    if r_c * r_c < lens.fold_r2:
        return None
    k1, k2, k3 = lens.k
    return (f"its lens distortion (k1, k2, k3) = ({k1:g}, {k2:g}, {k3:g}) folds the image over at the normalised "
            f"radius {math.sqrt(lens.fold_r2):.4g}, inside the camera's frame (its farthest corner is at {r_c:.4g}): "
            "correct k1..k3 (Intrinsics) or the camera's focal length, then solve and update the camera")


def distort_image_space(qx: np.ndarray, qy: np.ndarray, coefficients, lens: Lens):
    """(u_d, v_d, r²) of points with ``q = (X/Z, Y/Z)`` (K,): where they lie in the distorted photo, in image
    space (see the module docstring), and their squared normalised radius."""
    ax, bx, ay, by = coefficients
    k1, k2, k3 = lens.k
    r2 = qx * qx + qy * qy
    L = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    return (qx * L) * ax + bx, (qy * L) * ay + by, r2
