"""Radial lens distortion: Blender's POLYNOMIAL model (the camera tracker's, libmv's), k1, k2, k3.

The model (the one definition; every module follows it)::

    pinhole (undistorted) pixel p_u = (x, y)  ->  normalised  x_n = (x − cx) / fx,  y_n = (y − cy) / fy
    r² = x_n² + y_n²,  L(r²) = 1 + k1 r² + k2 r⁴ + k3 r⁶
    distorted pixel  p_d = (cx + fx · x_n · L,  cy + fy · y_n · L)

The photo's pixels are the DISTORTED ones. "distort" maps pinhole → photo (a polynomial, exact); "undistort"
maps photo → pinhole (vectorised, safeguarded Newton on the radius). Pixels as in :mod:`solver` (top-left origin,
y down, pixel centres at +0.5).

The radius map ρ → ρ · L(ρ²) must increase out to the frame: its derivative 1 + 3 k1 s + 5 k2 s² + 7 k3 s³
(s = ρ²) is positive up to the first positive root s_f (the fold, :func:`max_monotonic_radius`). Coefficients
are valid for a frame when s_f lies beyond its farthest corner (:func:`corner_radius`, normalised):
:func:`check_distortion`. Distorting is then one-to-one over the frame; undistorting maps every photo pixel up
to the radius the fold reaches (:func:`max_distorted_radius`) back onto the monotonic branch, and gives NaN
beyond it (with strong barrel distortion from k1 alone, the photo's extreme corners can lie there).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from .types import Intrinsics, InvalidInputError

#: Newton iterations of :func:`undistort_normalised` at most (it converges in 3–6 on any valid radius)
MAX_NEWTON = 40


def _poly(k) -> tuple[float, float, float]:
    k1, k2, k3 = (float(v) for v in k)
    return k1, k2, k3


def distort_normalised(xn: np.ndarray, k) -> np.ndarray:
    """Normalised pinhole points (..., 2) -> normalised distorted points (..., 2), coefficients k = (k1, k2, k3)."""
    k1, k2, k3 = _poly(k)
    xn = np.asarray(xn, dtype=float)
    s = xn[..., 0] ** 2 + xn[..., 1] ** 2
    return xn * (1.0 + s * (k1 + s * (k2 + s * k3)))[..., None]


def max_monotonic_radius(k) -> float:
    """The undistorted normalised radius ρ_f where the map ρ → ρ L(ρ²) stops increasing (inf if it never does)."""
    return _fold_radius(*_poly(k))


@lru_cache(maxsize=1024)
def _fold_radius(k1: float, k2: float, k3: float) -> float:
    """√ of the smallest positive root of 1 + 3 k1 s + 5 k2 s² + 7 k3 s³ = d(ρ L(ρ²))/dρ (inf if none)."""
    if k3 == 0.0 and k2 == 0.0:
        return math.sqrt(-1.0 / (3.0 * k1)) if k1 < 0.0 else math.inf
    if k3 == 0.0:               # 5 k2 s² + 3 k1 s + 1: positive roots exist iff k2 < 0, or k1 < 0 and disc ≥ 0
        a, b = 5.0 * k2, 3.0 * k1
        disc = b * b - 4.0 * a
        if disc < 0.0:
            return math.inf
        q = -0.5 * (b + math.copysign(math.sqrt(disc), b))   # the stable pair of roots q / a, 1 / q
        s = [r for r in ((q / a) if q else math.inf, (1.0 / q) if q else math.inf) if 0.0 < r < math.inf]
        return math.sqrt(min(s)) if s else math.inf
    coeffs = [7.0 * k3, 5.0 * k2, 3.0 * k1, 1.0]
    with np.errstate(all="ignore"):
        roots = np.roots(coeffs)
    s = [z.real for z in roots.tolist() if abs(z.imag) <= 1e-9 * max(abs(z.real), 1e-300) and z.real > 0.0]
    return math.sqrt(min(s)) if s else math.inf


def max_distorted_radius(k) -> float:
    """The largest distorted normalised radius the monotonic part of the map reaches (inf if unbounded)."""
    rho = max_monotonic_radius(k)
    if not math.isfinite(rho):
        return math.inf
    return float(distort_normalised(np.array([rho, 0.0]), k)[0])


def undistort_normalised(xd: np.ndarray, k) -> np.ndarray:
    """Normalised distorted points (..., 2) -> normalised pinhole points (..., 2).

    Solves ρ L(ρ²) = |x_d| for ρ on the monotonic branch [0, ρ_f) by Newton's method, bisecting whenever a step
    leaves the bracket; points beyond the fold (no solution) get NaN.
    """
    k1, k2, k3 = _poly(k)
    xd = np.asarray(xd, dtype=float)
    if k1 == 0.0 and k2 == 0.0 and k3 == 0.0:
        return xd.copy()
    rd = np.sqrt(xd[..., 0] ** 2 + xd[..., 1] ** 2)
    rho = undistort_radius(rd, (k1, k2, k3))
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(rd > 0.0, rho / np.where(rd > 0.0, rd, 1.0), 1.0)
    return xd * scale[..., None]


def undistort_radius(rd: np.ndarray, k) -> np.ndarray:
    """Undistorted radii ρ with ρ L(ρ²) = rd on the monotonic branch; NaN beyond the fold.

    ``k`` = (k1, k2, k3): numbers, or arrays that broadcast with ``rd`` (many lenses at once, e.g. (G, 1) against
    radii (S,) -> (G, S)).
    """
    k1, k2, k3 = (np.asarray(v, dtype=float) for v in k)
    rd = np.asarray(rd, dtype=float)
    if k1.ndim == k2.ndim == k3.ndim == 0:
        rho_f = _fold_radius(float(k1), float(k2), float(k3))
        r_max = max_distorted_radius((k1, k2, k3))
    else:
        rho_f = np.vectorize(_fold_radius, otypes=[float])(k1, k2, k3)
        r_max = np.vectorize(lambda a, b, c: max_distorted_radius((a, b, c)), otypes=[float])(k1, k2, k3)
    shape = np.broadcast_shapes(rd.shape, k1.shape, k2.shape, k3.shape)
    lo = np.zeros(shape)
    hi = np.broadcast_to(rho_f, shape).copy()
    beyond = ~(rd < r_max)                                         # also NaN input
    with np.errstate(all="ignore"):
        s = rd * rd
        L = 1.0 + s * (k1 + s * (k2 + s * k3))
        rho = np.where(L > 0.0, rd / L, rd)            # the first-order inverse: 2–3 Newton steps from there
        rho = np.minimum(rho, 0.999 * hi)
        for _ in range(MAX_NEWTON):
            s = rho * rho
            g = rho * (1.0 + s * (k1 + s * (k2 + s * k3))) - rd
            dg = 1.0 + s * (3.0 * k1 + s * (5.0 * k2 + s * 7.0 * k3))
            lo = np.where(g <= 0.0, rho, lo)
            hi = np.where(g > 0.0, rho, hi)
            new = rho - g / dg
            bad = ~((new >= lo) & (new <= hi)) | ~(dg > 0.0)
            if bad.any():
                mid = np.where(np.isfinite(hi), 0.5 * (lo + hi), 2.0 * rho + rd)
                new = np.where(bad, mid, new)
            step = np.abs(new - rho)
            rho = new
            if not (step > 4e-16 * (1.0 + rho)).any():
                break
    rho = np.broadcast_to(rho, shape).copy()
    rho[np.broadcast_to(beyond, shape)] = np.nan
    return rho


def distort(K: Intrinsics, uv: np.ndarray) -> np.ndarray:
    """Pinhole pixels (..., 2) -> the photo's (distorted) pixels (..., 2) through K's distortion."""
    return _in_pixels(K, uv, distort_normalised)


def undistort(K: Intrinsics, uv: np.ndarray) -> np.ndarray:
    """The photo's (distorted) pixels (..., 2) -> pinhole pixels (..., 2); NaN where no pinhole point maps there."""
    return _in_pixels(K, uv, undistort_normalised)


def _in_pixels(K: Intrinsics, uv: np.ndarray, mapping) -> np.ndarray:
    """``mapping`` (normalised (..., 2), k) -> normalised (..., 2) applied to the pixels uv (..., 2) of K."""
    uv = np.asarray(uv, dtype=float)
    if not K.has_distortion:
        return uv.copy()
    x = np.stack([(uv[..., 0] - K.cx) / K.fx, (uv[..., 1] - K.cy) / K.fy], axis=-1)
    y = mapping(x, K.distortion)
    return np.stack([K.cx + K.fx * y[..., 0], K.cy + K.fy * y[..., 1]], axis=-1)


def corner_radius(K: Intrinsics) -> float:
    """The normalised radius of the frame's farthest corner (the outer corner of the corner pixel), ((x − cx)/fx,
    (y − cy)/fy) of the corner pixel."""
    dx = max(abs(0.0 - K.cx), abs(K.width - K.cx)) / K.fx
    dy = max(abs(0.0 - K.cy), abs(K.height - K.cy)) / K.fy
    return math.hypot(dx, dy)


def fold_message(K: Intrinsics, k=None) -> str | None:
    """Why the coefficients k (default K's) fold the image over inside K's frame, or None when they do not."""
    k = K.distortion if k is None else k
    rho_f = max_monotonic_radius(k)
    r_c = corner_radius(K)
    if r_c < rho_f:
        return None
    f = math.sqrt(K.fx * K.fy)
    return (f"distortion (k1, k2, k3) = ({k[0]:g}, {k[1]:g}, {k[2]:g}) folds the image over at the normalised "
            f"radius {rho_f:.4g} (about {f * rho_f:.1f} px from the principal point), inside the frame, whose "
            f"farthest corner is at {r_c:.4g} ({f * r_c:.1f} px): the mapping must stay monotonic out to the corners")


def check_distortion(K: Intrinsics) -> None:
    """InvalidInputError when K's distortion folds the image over inside its frame."""
    msg = fold_message(K)
    if msg is not None:
        raise InvalidInputError(msg)
