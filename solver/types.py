"""Plain result, option and error types of the LinePose solver.

Conventions (the same everywhere in solver/):

- Pixels: origin at the top-left corner of the image, x right, y down; the centre of the top-left pixel is
  (0.5, 0.5); the ideal principal point is (width / 2, height / 2).
- Pose: world→camera ``x_c = R @ X + t``; camera axes x right, y down, z forward; centre ``C = -R.T @ t``.
- Projection: ``u = fx * x_n · L + cx``, ``v = fy * y_n · L + cy`` with ``(x_n, y_n) = x_c[:2] / x_c[2]`` and
  the radial factor ``L = 1 + k1 r² + k2 r⁴ + k3 r⁶``, ``r² = x_n² + y_n²`` (Blender's POLYNOMIAL distortion,
  :mod:`solver.distortion`; L = 1 for a pinhole camera). The photo's pixels are the distorted ones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

#: the largest magnitude of a coordinate (px or m), image size, focal length or principal point the solver accepts:
#: every square and sum it forms then stays far inside the range of a double, and no photo or scene needs more
MAX_MAGNITUDE = 1e12


class SolverError(Exception):
    """Base class of every error the solver raises for bad input or an unsolvable configuration."""


class InvalidInputError(SolverError, ValueError):
    """Wrong shapes, NaN/inf, zero-length segments, non-positive focal length, unknown options."""


class TooFewPairsError(SolverError):
    """Fewer pairs than the requested estimate needs."""


class DegenerateConfigurationError(SolverError):
    """The pairs do not determine a pose (all lines parallel, concurrent, in a plane through the camera ...)."""


class CheiralityError(SolverError):
    """No pose puts the 3D segments in front of the camera."""


class PairsFileError(InvalidInputError):
    """A ``linepose-pairs/1`` file that cannot be read or is malformed."""


#: the coefficients of a pinhole camera
NO_DISTORTION = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Intrinsics:
    """Intrinsics in pixels (no skew) and the lens' radial distortion (k1, k2, k3), see :mod:`solver.distortion`.

    ``fy`` defaults to ``fx``; ``cx``, ``cy`` default to the image centre (width / 2, height / 2).
    ``distortion`` (1 to 3 real numbers, stored as a tuple of 3 floats, missing ones 0) must keep the mapping
    monotonic out to the frame's farthest corner, else InvalidInputError names the radius where it folds.
    """

    width: int
    height: int
    fx: float
    fy: float | None = None
    cx: float | None = None
    cy: float | None = None
    distortion: tuple[float, float, float] = NO_DISTORTION

    def __post_init__(self) -> None:
        try:
            w, h, fx = int(self.width), int(self.height), float(self.fx)
            fy = fx if self.fy is None else float(self.fy)
            cx = w / 2.0 if self.cx is None else float(self.cx)
            cy = h / 2.0 if self.cy is None else float(self.cy)
        except (TypeError, ValueError, OverflowError) as exc:
            raise InvalidInputError(f"intrinsics must be numbers: {exc}") from None
        if not (0 < w <= MAX_MAGNITUDE and 0 < h <= MAX_MAGNITUDE):
            raise InvalidInputError(f"image size must be positive (and at most {MAX_MAGNITUDE:g}), got {w}x{h}")
        if not (math.isfinite(fx) and math.isfinite(fy) and fx > 0 and fy > 0):
            raise InvalidInputError(f"focal length must be positive and finite, got fx={fx}, fy={fy}")
        if max(fx, fy) > MAX_MAGNITUDE:
            raise InvalidInputError(f"focal length must be at most {MAX_MAGNITUDE:g} px, got fx={fx}, fy={fy}")
        if not (abs(cx) <= MAX_MAGNITUDE and abs(cy) <= MAX_MAGNITUDE):
            raise InvalidInputError(f"principal point must be finite (within ±{MAX_MAGNITUDE:g} px), got ({cx}, {cy})")
        object.__setattr__(self, "width", w)
        object.__setattr__(self, "height", h)
        object.__setattr__(self, "fx", fx)
        object.__setattr__(self, "fy", fy)
        object.__setattr__(self, "cx", cx)
        object.__setattr__(self, "cy", cy)
        if self.distortion is not NO_DISTORTION:     # (the default: a pinhole camera, nothing to check)
            self._set_distortion()

    def _set_distortion(self) -> None:
        """Validate and store ``distortion`` as 3 floats (InvalidInputError when malformed or folding)."""
        d = self.distortion
        try:
            if isinstance(d, (str, bytes, dict)) or not 1 <= len(d) <= 3 or \
                    any(isinstance(v, (bool, np.bool_, str, bytes)) or np.iscomplexobj(v) for v in d):
                raise TypeError
            k = tuple(float(v) for v in d) + (0.0,) * (3 - len(d))
        except (TypeError, ValueError, OverflowError):
            raise InvalidInputError(f"distortion must be 1 to 3 real numbers (k1, k2, k3), got {d!r:.80}") from None
        if not all(math.isfinite(v) and abs(v) <= MAX_MAGNITUDE for v in k):
            raise InvalidInputError(f"distortion coefficients must be finite (within ±{MAX_MAGNITUDE:g}), got {k}")
        if k == NO_DISTORTION:
            object.__setattr__(self, "distortion", NO_DISTORTION)
            return
        object.__setattr__(self, "distortion", k)
        from .distortion import check_distortion
        check_distortion(self)

    @property
    def has_distortion(self) -> bool:
        """Whether the lens distorts (some coefficient is nonzero)."""
        return self.distortion != NO_DISTORTION

    @property
    def K(self) -> np.ndarray:
        """The 3×3 calibration matrix, shape (3, 3)."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def with_focal(self, f: float) -> Intrinsics:
        """A copy with fx = fy = f (the aspect ratio fy / fx kept)."""
        aspect = self.fy / self.fx
        return replace(self, fx=float(f), fy=float(f) * aspect)

    def with_distortion(self, k) -> Intrinsics:
        """A copy with the distortion coefficients k = (k1[, k2[, k3]]) (validated as in the constructor)."""
        return replace(self, distortion=k)

    @property
    def pinhole(self) -> Intrinsics:
        """The same intrinsics without distortion."""
        return replace(self, distortion=NO_DISTORTION) if self.has_distortion else self

    def distortion_dict(self) -> dict:
        """``{"model": "polynomial", "k1": .., "k2": .., "k3": ..}``."""
        k1, k2, k3 = self.distortion
        return {"model": "polynomial", "k1": k1, "k2": k2, "k3": k3}

    def to_dict(self) -> dict:
        return {"fx": self.fx, "fy": self.fy, "cx": self.cx, "cy": self.cy,
                "width": self.width, "height": self.height, "distortion": self.distortion_dict()}


@dataclass(frozen=True)
class SolveOptions:
    """Tuning of the default method; the defaults are what ``solve_pose`` uses.

    Checked when made: InvalidInputError names a field of the wrong type or out of range.
    """

    threshold_px: float = 4.0          #: inlier threshold (RMS endpoint-to-line distance of a pair), px
    max_lm_iterations: int = 50        #: Levenberg–Marquardt iteration cap
    ransac_confidence: float = 0.9999  #: probability of drawing one all-inlier sample
    ransac_max_samples: int = 2000     #: cap on minimal samples
    ransac_batch: int = 32             #: minimal samples solved per vectorised batch
    seed: int = 0                      #: seed of each randomised stage (P3L triples, RANSAC): deterministic results
    seed_max_iterations: int = 20000   #: iteration cap of ``method="seed"`` (the paper's order)
    seed_tolerance: float = 1e-10      #: ``method="seed"`` stops when max |Δ| falls below this

    def __post_init__(self) -> None:
        _check_real(self, "threshold_px", lambda v: 0.0 < v <= MAX_MAGNITUDE, f"in (0, {MAX_MAGNITUDE:g}]")
        _check_real(self, "ransac_confidence", lambda v: 0.0 < v < 1.0, "in (0, 1)")
        _check_real(self, "seed_tolerance", lambda v: 0.0 <= v < math.inf, "finite and ≥ 0")
        for name, lo, hi in (("max_lm_iterations", 1, 10_000), ("ransac_max_samples", 0, 1_000_000),
                             ("ransac_batch", 1, 10_000), ("seed", 0, None), ("seed_max_iterations", 1, 10_000_000)):
            v = getattr(self, name)
            if not isinstance(v, (int, np.integer)) or isinstance(v, (bool, np.bool_)) or v < lo or \
                    (hi is not None and v > hi):
                raise InvalidInputError(f"SolveOptions.{name} must be an integer in [{lo}, {hi or '∞'}], got {v!r}")
            object.__setattr__(self, name, int(v))


def _check_real(opts: SolveOptions, name: str, ok, want: str) -> None:
    """Set ``opts.name`` to its float value, or InvalidInputError when it is no real number or ``ok`` fails."""
    v = getattr(opts, name)
    try:
        f = float(v) if not isinstance(v, (bool, str, bytes)) else math.nan
    except (TypeError, ValueError, OverflowError):
        f = math.nan
    if not ok(f):      # False for NaN
        raise InvalidInputError(f"SolveOptions.{name} must be a number {want}, got {v!r}")
    object.__setattr__(opts, name, f)


@dataclass(frozen=True)
class PoseResult:
    """The solved camera.

    Attributes
    ----------
    rotation : (3, 3) world→camera rotation R.
    translation : (3,) t, with x_c = R X + t.
    camera_center : (3,) C = −Rᵀ t in world metres.
    intrinsics : the intrinsics used (refined focal length when it was estimated).
    residuals_px : (N,) per line pair, RMS distance of the projected 3D endpoints to the image line, px.
    inliers : (N,) bool.
    rms_px : RMS over the inlier pairs' endpoint distances (and inlier points), px.
    iterations : refinement iterations (Gauss–Newton iterations for ``method="seed"``).
    std : 1-σ from the final Jacobian scaled by the residual variance:
        ``{"position_m": (3,), "angles_deg": (3,), "focal_px": float | None}``.
    opk : (3,) ω, φ, κ in radians of R_cw = Rκ·Rφ·Rω (camera→world, = rotation.T).
    method : what produced the pose (e.g. "dlt+lm", "planar+lm", "p3l+lm", "ransac-p3l+lm" (the winning
        hypothesis of the search for wrong pairs, refined on its inliers), "trimmed+lm" (no sample agreed: the
        worst-fitting pairs were dropped one by one), "seed").
    point_residuals_px : (M,) reprojection error of each point pair, px.
    point_inliers : (M,) bool.
    """

    rotation: np.ndarray
    translation: np.ndarray
    camera_center: np.ndarray
    intrinsics: Intrinsics
    residuals_px: np.ndarray
    inliers: np.ndarray
    rms_px: float
    iterations: int
    std: dict = field(default_factory=dict)
    opk: np.ndarray = field(default_factory=lambda: np.zeros(3))
    method: str = ""
    point_residuals_px: np.ndarray = field(default_factory=lambda: np.zeros(0))
    point_inliers: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
