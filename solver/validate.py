"""Input checks of ``solve_pose``: options, shapes, finiteness, zero-length segments, counts, degeneracy, and the
requests about lens distortion."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .data import SolveData
from .distortion import corner_radius
from .samples import LineSamples
from .types import (
    MAX_MAGNITUDE,
    DegenerateConfigurationError,
    Intrinsics,
    InvalidInputError,
    SolveOptions,
    TooFewPairsError,
)

METHODS = ("auto", "seed")
#: ``estimate_distortion`` -> the coefficients estimated
ESTIMATES = {None: (), "k1": ("k1",), "k1k2": ("k1", "k2")}
_DEFAULT_OPTIONS = SolveOptions()


def as_array(x, shape_tail: tuple[int, ...], name: str) -> np.ndarray:
    """``x`` as a float array of shape (N, *shape_tail), or InvalidInputError naming what is wrong."""
    want = ", ".join(map(str, shape_tail))
    try:
        a = np.asarray(x)
        if a.dtype.kind == "c":
            raise TypeError
        a = a.astype(float, copy=False)
    except (TypeError, ValueError, OverflowError):
        raise InvalidInputError(f"{name} must be real numbers of shape (N, {want})") from None
    if a.size == 0:
        a = a.reshape((0, *shape_tail))
    if a.ndim != 1 + len(shape_tail) or a.shape[1:] != shape_tail:
        raise InvalidInputError(f"{name} must have shape (N, {want}), got {a.shape}")
    if (np.abs(a) <= MAX_MAGNITUDE).all():        # False for NaN and inf too
        return a
    bad = ~np.isfinite(a.reshape(len(a), -1)).all(axis=1)
    if bad.any():
        raise InvalidInputError(f"{name} has NaN or infinite values in {int(bad.sum())} entries "
                                f"(first at index {int(np.argmax(bad))})")
    raise InvalidInputError(f"{name} has values beyond ±{MAX_MAGNITUDE:g}: coordinates that large are not "
                            "supported (express them in a nearer frame or in other units)")


class Checked(NamedTuple):
    """Validated inputs."""

    lines_2d: np.ndarray   #: (N, 2, 2) (the first and last sample of lines given as samples)
    lines_3d: np.ndarray   #: (N, 2, 3)
    points_2d: np.ndarray  #: (M, 2)
    points_3d: np.ndarray  #: (M, 3)
    samples: LineSamples | None = None   #: the lines' samples, when they were given as samples


def check_estimate_distortion(value) -> tuple[str, ...]:
    """The coefficients ``estimate_distortion`` asks for: () for None, ("k1",) or ("k1", "k2")."""
    if value is None or (isinstance(value, str) and value in ESTIMATES):
        return ESTIMATES[value]
    raise InvalidInputError(f"estimate_distortion must be None, 'k1' or 'k1k2', got {value!r:.60}")


def check_method(method) -> None:
    if not (isinstance(method, str) and method in METHODS):
        raise InvalidInputError(f"method must be one of {METHODS}, got {method!r}")


def check_flag(value, name: str) -> bool:
    """A yes/no argument: a bool (or 0 / 1)."""
    if isinstance(value, (bool, np.bool_)) or (isinstance(value, (int, np.integer)) and value in (0, 1)):
        return bool(value)
    raise InvalidInputError(f"{name} must be True or False, got {value!r}")


def check_options(options) -> SolveOptions:
    """``options`` (default: ``SolveOptions()``), which must be a SolveOptions (checked when it was made)."""
    if options is None:
        return _DEFAULT_OPTIONS
    if not isinstance(options, SolveOptions):
        raise InvalidInputError(f"options must be a solver.SolveOptions, got {type(options).__name__}")
    return options


def check_threshold(threshold_px, default: float) -> float:
    """The inlier threshold (px): ``threshold_px``, or ``default`` when it is None."""
    if threshold_px is None:
        return default
    try:
        thr = math.nan if isinstance(threshold_px, (bool, str, bytes)) else float(threshold_px)
    except (TypeError, ValueError, OverflowError):
        raise InvalidInputError(f"threshold_px must be a number, got {threshold_px!r}") from None
    if not 0.0 < thr <= MAX_MAGNITUDE:
        raise InvalidInputError(f"threshold_px must be positive (and at most {MAX_MAGNITUDE:g}), got {threshold_px}")
    return thr


def check_initial(initial) -> tuple[np.ndarray, np.ndarray] | None:
    """``initial`` as (R (3, 3), t (3,)) floats, or None."""
    if initial is None:
        return None
    try:
        R0, t0 = initial
        if np.iscomplexobj(R0) or np.iscomplexobj(t0):
            raise TypeError
        R0 = np.asarray(R0, dtype=float).reshape(3, 3)
        t0 = np.asarray(t0, dtype=float).reshape(3)
    except (TypeError, ValueError, OverflowError):
        raise InvalidInputError("initial must be a pair (R (3, 3), t (3,)) of real numbers") from None
    if not (np.isfinite(R0).all() and np.isfinite(t0).all()):
        raise InvalidInputError("initial pose has NaN or infinite values")
    if abs(np.linalg.det(R0) - 1.0) > 1e-3 or np.max(np.abs(R0 @ R0.T - np.eye(3))) > 1e-3:
        raise InvalidInputError("initial rotation is not a rotation matrix")
    if np.abs(t0).max() > MAX_MAGNITUDE:
        raise InvalidInputError(f"initial translation is beyond ±{MAX_MAGNITUDE:g}")
    return R0, t0


def check_inputs(lines_2d, lines_3d, K, points_2d, points_3d) -> Checked:
    """Validated arrays: (N, 2, 2) (or N sample arrays (M_i, 2)), (N, 2, 3), (M, 2), (M, 3)."""
    if not isinstance(K, Intrinsics):
        raise InvalidInputError(f"K must be a solver.Intrinsics, got {type(K).__name__}")
    l2, samples = check_lines_2d(lines_2d)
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
    _check_lengths(l2, l3)
    return Checked(l2, l3, p2, p3, samples)


def check_lines_2d(lines_2d) -> tuple[np.ndarray, LineSamples | None]:
    """The lines' ends (N, 2, 2), and their samples when they are given as N arrays of M_i ≥ 2 samples (a
    sequence, or an (N, M, 2) array with M ≠ 2)."""
    try:
        return as_array(lines_2d, (2, 2), "lines_2d"), None
    except InvalidInputError as exc:
        first = exc
    arrays = _sample_arrays(lines_2d)
    if arrays is None or _shape(lines_2d)[1:] == (2, 2):     # (N, 2, 2) with bad values: that error is clearer
        raise first
    checked = []
    for i, a in enumerate(arrays):
        try:
            a = as_array(a, (2,), f"lines_2d[{i}]")
        except RecursionError:
            raise InvalidInputError(f"lines_2d[{i}] must be real numbers of shape (M, 2)") from None
        if len(a) < 2:
            raise InvalidInputError(f"lines_2d[{i}] must hold at least 2 image points (the ends), got {len(a)}")
        checked.append(a)
    samples = LineSamples.from_arrays(checked)
    return (samples.ends() if samples.n else np.zeros((0, 2, 2))), samples


def _shape(x) -> tuple:
    try:
        return np.shape(x)
    except (ValueError, TypeError, RecursionError):
        return ()


def _sample_arrays(lines_2d) -> list | None:
    """``lines_2d`` as a list of per-line arrays when it can be one (a list / tuple, an object array, or an
    (N, M, 2) array), else None."""
    if isinstance(lines_2d, (list, tuple)):
        return list(lines_2d)
    if isinstance(lines_2d, np.ndarray) and (lines_2d.dtype == object and lines_2d.ndim == 1 or
                                             lines_2d.ndim == 3 and lines_2d.shape[2] == 2):
        return list(lines_2d)
    return None


def _check_lengths(l2: np.ndarray, l3: np.ndarray) -> None:
    """No zero-length segment (image: 1e-6 px; world: 1e-9 of the largest coordinate)."""
    if not len(l2):
        return
    d2 = l2[:, 1] - l2[:, 0]
    d3 = l3[:, 1] - l3[:, 0]
    sq2 = np.einsum("ij,ij->i", d2, d2)
    sq3 = np.einsum("ij,ij->i", d3, d3)
    if sq2.min() < 1e-12:
        raise InvalidInputError(f"{int(np.sum(sq2 < 1e-12))} image line(s) have zero length "
                                f"(first: pair {int(np.argmax(sq2 < 1e-12))})")
    tiny = (1e-9 * max(1.0, float(np.abs(l3).max()))) ** 2
    if sq3.min() < tiny:
        raise InvalidInputError(f"{int(np.sum(sq3 < tiny))} world line(s) have zero length "
                                f"(first: pair {int(np.argmax(sq3 < tiny))})")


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


def check_degenerate(D: SolveData, scale: float | None = None) -> None:
    """Reject line configurations that cannot fix a pose whatever the camera (DegenerateConfigurationError).

    ``scale`` (m, default ``D.radius``) is the size of the scene that "all lines through one point" is judged
    against. Point pairs fix what lines alone may not: with any, nothing is rejected here.
    """
    if D.m:
        return
    n = D.n
    if D.dir_eig[1] < 1e-12 * n:
        raise DegenerateConfigurationError(f"degenerate configuration: all {n} world lines are parallel")
    tol = 1e-6 * (D.radius if scale is None else scale)
    if _through_one_point(D, tol):
        raise DegenerateConfigurationError(f"degenerate configuration: all {n} world lines pass through one point")
    # all image lines identical (every world line in one plane through the camera centre): every endpoint lies
    # on the first line, to 1e-3 px
    l0 = D.lines_px[0]
    if float(np.abs(D.lines_2d.reshape(-1, 2) @ l0[:2] + l0[2]).max()) < 1e-3:
        raise DegenerateConfigurationError(
            "degenerate configuration: all image lines coincide (the world lines lie in one plane through "
            "the camera centre)")


def _through_one_point(D: SolveData, tol: float) -> bool:
    """Whether one point lies within ``tol`` of every world line (they are not all parallel)."""
    dirs, p0 = D.dirs, D.lines_3d[:, 0]
    if not _may_meet(p0[0], dirs[0], p0[1], dirs[1], 2.0 * tol):
        return False   # the first two lines do not meet: no point is within tol of both
    # the least-squares point p closest to every line solves Σ (I − d dᵀ) p = Σ (I − d dᵀ) p0
    b = p0.sum(axis=0) - dirs.T @ np.einsum("ij,ij->i", dirs, p0)
    p = np.linalg.solve(D.n * np.eye(3) - D.dir_gram, b)   # positive definite: not all parallel
    v = p0 - p
    w = v - np.einsum("ij,ij->i", v, dirs)[:, None] * dirs   # from p to each line, perpendicular to it
    return float(np.einsum("ij,ij->i", w, w).max()) < tol * tol


def _may_meet(p: np.ndarray, d: np.ndarray, q: np.ndarray, e: np.ndarray, tol: float) -> bool:
    """Whether the lines p + s d and q + s e (d, e unit, (3,)) come within ``tol`` of each other; True for
    (nearly) parallel lines."""
    de = float(d @ e)
    nn = 1.0 - de * de                # |d × e|²
    if nn < 1e-12:
        return True
    # the distance is |(q − p) · (d × e)| / |d × e|
    return abs(float(np.linalg.det(np.array([q - p, d, e])))) <= tol * math.sqrt(nn)


def check_lens_request(samples: LineSamples, K: Intrinsics, free_k: tuple[str, ...], undistorted: np.ndarray,
                       undistorted_points: np.ndarray, focal_free: bool = False) -> None:
    """Image points K's lens cannot map back, and distortion requests the samples cannot answer.

    ``undistorted`` (S, 2), ``undistorted_points`` (M, 2): the samples and the point pairs' image points through
    K's lens (NaN where it has no pinhole point). InvalidInputError for one beyond the fold (when the lens and
    the focal length are given: with the focal length free, K's is only the start);
    DegenerateConfigurationError when distortion is estimated from lines that are all two-point chords, or from
    too few samples off the image centre (see :data:`OFF_CENTRE`).
    """
    if not free_k and focal_free:
        return
    if not free_k:
        bad = ~np.isfinite(undistorted).all(axis=1)
        if bad.any():
            j = int(np.argmax(bad))
            raise InvalidInputError(
                f"{int(bad.sum())} image sample(s) lie where the distortion {K.distortion} has no pinhole point "
                f"(beyond the radius where it folds; first: line {int(samples.line[j])}, point "
                f"{tuple(samples.uv[j].tolist())})")
        if not np.isfinite(undistorted_points).all():
            raise InvalidInputError(f"point pairs lie where the distortion {K.distortion} has no pinhole point "
                                    "(beyond the radius where it folds)")
        return
    curved = samples.counts >= 3
    if not curved.any():
        raise DegenerateConfigurationError(
            f"estimating the distortion needs lines with 3 or more image points along the edge (their bow shows "
            f"the lens); all {samples.n} lines are two-point chords")
    uv = samples.uv[curved[samples.line]]
    r = np.hypot((uv[:, 0] - K.cx) / K.fx, (uv[:, 1] - K.cy) / K.fy)
    off = int(np.count_nonzero(r >= OFF_CENTRE * corner_radius(K)))
    need = OFF_CENTRE_SAMPLES * len(free_k)
    if off < need:
        raise DegenerateConfigurationError(
            f"too few samples off the image centre to estimate the distortion ({' and '.join(free_k)}): {off} of the "
            f"samples on lines with 3 or more points lie farther than {OFF_CENTRE:g} of the way to the corners, "
            f"{need} are needed")


#: a sample is "off the centre" beyond this fraction of the distance from the principal point to the corner
OFF_CENTRE = 0.3
#: samples off the centre needed per estimated coefficient
OFF_CENTRE_SAMPLES = 6
