"""Input checks of ``solve_pose``: shapes, finiteness, zero-length segments, counts, degeneracy."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .geometry import eigvalsh3
from .types import DegenerateConfigurationError, Intrinsics, InvalidInputError, TooFewPairsError


def as_array(x, shape_tail: tuple[int, ...], name: str) -> np.ndarray:
    """``x`` as a float array of shape (N, *shape_tail), or InvalidInputError naming what is wrong."""
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} must be numeric, shape (N, {', '.join(map(str, shape_tail))})") from None
    if a.size == 0:
        a = a.reshape((0, *shape_tail))
    if a.ndim != 1 + len(shape_tail) or a.shape[1:] != shape_tail:
        want = ", ".join(map(str, shape_tail))
        raise InvalidInputError(f"{name} must have shape (N, {want}), got {a.shape}")
    if np.isfinite(a).all():
        return a
    bad = ~np.isfinite(a.reshape(len(a), int(np.prod(shape_tail)))).all(axis=1)
    if np.any(bad):
        raise InvalidInputError(f"{name} has NaN or infinite values in {int(bad.sum())} entries "
                                f"(first at index {int(np.argmax(bad))})")
    return a


class Checked(NamedTuple):
    """Validated inputs, and the segment vectors the checks computed (reused by the solver)."""

    lines_2d: np.ndarray   #: (N, 2, 2)
    lines_3d: np.ndarray   #: (N, 2, 3)
    points_2d: np.ndarray  #: (M, 2)
    points_3d: np.ndarray  #: (M, 3)
    d2: np.ndarray         #: (N, 2) image segment vectors (end − start), px
    sq2: np.ndarray        #: (N,) their squared lengths
    d3: np.ndarray         #: (N, 3) world segment vectors, m
    sq3: np.ndarray        #: (N,) their squared lengths


def check_inputs(lines_2d, lines_3d, K, points_2d, points_3d) -> Checked:
    """Validated arrays: (N, 2, 2), (N, 2, 3), (M, 2), (M, 3) (and the segment vectors, see :class:`Checked`)."""
    if not isinstance(K, Intrinsics):
        raise InvalidInputError(f"K must be a solver.Intrinsics, got {type(K).__name__}")
    l2 = as_array(lines_2d, (2, 2), "lines_2d")
    l3 = as_array(lines_3d, (2, 3), "lines_3d")
    if len(l2) != len(l3):
        raise InvalidInputError(f"lines_2d has {len(l2)} lines but lines_3d has {len(l3)}")
    if (points_2d is None) != (points_3d is None):
        raise InvalidInputError("points_2d and points_3d must be given together")
    if points_2d is None:
        p2, p3 = np.zeros((0, 2)), np.zeros((0, 3))
    else:
        p2 = as_array(points_2d, (2,), "points_2d")
        p3 = as_array(points_3d, (3,), "points_3d")
    if len(p2) != len(p3):
        raise InvalidInputError(f"points_2d has {len(p2)} points but points_3d has {len(p3)}")
    d2 = l2[:, 1] - l2[:, 0]
    d3 = l3[:, 1] - l3[:, 0]
    sq2 = np.einsum("ij,ij->i", d2, d2)
    sq3 = np.einsum("ij,ij->i", d3, d3)
    if len(l2):
        if sq2.min() < 1e-12:
            raise InvalidInputError(f"{int(np.sum(sq2 < 1e-12))} image line(s) have zero length "
                                    f"(first: pair {int(np.argmax(sq2 < 1e-12))})")
        tiny = (1e-9 * max(1.0, float(np.abs(l3).max()))) ** 2
        if sq3.min() < tiny:
            raise InvalidInputError(f"{int(np.sum(sq3 < tiny))} world line(s) have zero length "
                                    f"(first: pair {int(np.argmax(sq3 < tiny))})")
    return Checked(l2, l3, p2, p3, d2, sq2, d3, sq3)


def check_counts(n_lines: int, n_points: int, estimate_focal: bool) -> None:
    n = n_lines + n_points
    if estimate_focal and n < 6:
        raise TooFewPairsError(f"too few pairs: estimating the focal length needs at least 6 pairs, got {n}")
    if n < 4:
        raise TooFewPairsError(f"too few pairs: a camera pose needs at least 4 pairs "
                               f"(3 leave up to 8 equally good poses), got {n}")
    if n_lines < 3 and n < 6:
        raise TooFewPairsError(f"too few pairs: with fewer than 3 line pairs at least 6 pairs are needed, got "
                               f"{n_lines} lines and {n_points} points")


def check_degenerate(lines_3d: np.ndarray, points_3d: np.ndarray, lines_2d: np.ndarray, lines_px: np.ndarray, *,
                     dirs: np.ndarray | None = None, gram: np.ndarray | None = None,
                     gram_eig: tuple[float, float, float] | None = None, scale: float | None = None) -> None:
    """Reject configurations that cannot fix a pose whatever the camera (DegenerateConfigurationError).

    lines_3d (N, 2, 3), points_3d (M, 3), lines_2d (N, 2, 2) pixel endpoints, lines_px (N, 3) their unit lines;
    optional (when already computed): dirs (N, 3) unit world directions, gram = dirsᵀ dirs (3, 3) and its
    eigenvalues (ascending), scale = the size of the world points (m).
    """
    if len(points_3d):
        return
    if dirs is None:
        d = lines_3d[:, 1] - lines_3d[:, 0]
        dirs = d / np.linalg.norm(d, axis=1, keepdims=True)
    n = len(dirs)
    S = dirs.T @ dirs if gram is None else gram
    ev = eigvalsh3(S) if gram_eig is None else gram_eig
    if ev[1] < 1e-12 * n:
        raise DegenerateConfigurationError(f"degenerate configuration: all {n} world lines are parallel")
    # all lines through one point: the least-squares point p closest to every line solves Σ (I − d dᵀ) p = b
    p0 = lines_3d[:, 0]
    b = (p0.sum(axis=0) - dirs.T @ np.einsum("ij,ij->i", dirs, p0)).tolist()
    (s00, s01, s02), (_, s11, s12), (_, _, s22) = S.tolist()
    a00, a11, a22, a01, a02, a12 = n - s00, n - s11, n - s22, -s01, -s02, -s12   # A = n I − S, symmetric
    c00, c01, c02 = a11 * a22 - a12 * a12, a02 * a12 - a01 * a22, a01 * a12 - a02 * a11
    det = a00 * c00 + a01 * c01 + a02 * c02  # = Π (n − λ_i) ≥ n (n − λ_max) (n − λ_mid) > 0 here
    c11, c12, c22 = a00 * a22 - a02 * a02, a01 * a02 - a00 * a12, a00 * a11 - a01 * a01
    p = np.array([c00 * b[0] + c01 * b[1] + c02 * b[2], c01 * b[0] + c11 * b[1] + c12 * b[2],
                  c02 * b[0] + c12 * b[1] + c22 * b[2]]) / det
    v = p0 - p
    w = v - np.einsum("ij,ij->i", v, dirs)[:, None] * dirs
    if scale is None:
        X = lines_3d.reshape(-1, 3)
        scale = float(np.abs(X - X[0]).max()) or 1.0
    if float(np.einsum("ij,ij->i", w, w).max()) < (1e-6 * scale) ** 2:
        raise DegenerateConfigurationError(f"degenerate configuration: all {n} world lines pass through one point")
    # all image lines identical (every world line in one plane through the camera centre): every endpoint lies
    # on the first line, to 1e-3 px
    l0 = lines_px[0]
    if float(np.abs(lines_2d.reshape(-1, 2) @ l0[:2] + l0[2]).max()) < 1e-3:
        raise DegenerateConfigurationError(
            "degenerate configuration: all image lines coincide (the world lines lie in one plane through "
            "the camera centre)")
