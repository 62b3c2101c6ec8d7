"""Plain result, option and error types of the LinePose solver.

Conventions (the same everywhere in solver/):

- Pixels: origin at the top-left corner of the image, x right, y down; the centre of the top-left pixel is
  (0.5, 0.5); the ideal principal point is (width / 2, height / 2).
- Pose: world→camera ``x_c = R @ X + t``; camera axes x right, y down, z forward; centre ``C = -R.T @ t``.
- Projection: ``u = fx * x_c[0] / x_c[2] + cx``, ``v = fy * x_c[1] / x_c[2] + cy``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np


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


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics in pixels (no skew, no distortion).

    ``fy`` defaults to ``fx``; ``cx``, ``cy`` default to the image centre (width / 2, height / 2).
    """

    width: int
    height: int
    fx: float
    fy: float | None = None
    cx: float | None = None
    cy: float | None = None

    def __post_init__(self) -> None:
        try:
            w, h, fx = int(self.width), int(self.height), float(self.fx)
            fy = fx if self.fy is None else float(self.fy)
            cx = w / 2.0 if self.cx is None else float(self.cx)
            cy = h / 2.0 if self.cy is None else float(self.cy)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"intrinsics must be numbers: {exc}") from None
        if w <= 0 or h <= 0:
            raise InvalidInputError(f"image size must be positive, got {w}x{h}")
        if not (np.isfinite(fx) and np.isfinite(fy) and fx > 0 and fy > 0):
            raise InvalidInputError(f"focal length must be positive and finite, got fx={fx}, fy={fy}")
        if not (np.isfinite(cx) and np.isfinite(cy)):
            raise InvalidInputError(f"principal point must be finite, got ({cx}, {cy})")
        object.__setattr__(self, "width", w)
        object.__setattr__(self, "height", h)
        object.__setattr__(self, "fx", fx)
        object.__setattr__(self, "fy", fy)
        object.__setattr__(self, "cx", cx)
        object.__setattr__(self, "cy", cy)

    @property
    def K(self) -> np.ndarray:
        """The 3×3 calibration matrix, shape (3, 3)."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def with_focal(self, f: float) -> Intrinsics:
        """A copy with fx = fy = f (the aspect ratio fy / fx kept)."""
        aspect = self.fy / self.fx
        return replace(self, fx=float(f), fy=float(f) * aspect)

    def to_dict(self) -> dict:
        return {"fx": self.fx, "fy": self.fy, "cx": self.cx, "cy": self.cy,
                "width": self.width, "height": self.height}


@dataclass(frozen=True)
class SolveOptions:
    """Tuning of the default method; the defaults are what ``solve_pose`` uses."""

    threshold_px: float = 4.0          #: inlier threshold (RMS endpoint-to-line distance of a pair), px
    max_lm_iterations: int = 50        #: Levenberg–Marquardt iteration cap
    ransac_confidence: float = 0.9999  #: probability of drawing one all-inlier sample
    ransac_max_samples: int = 2000     #: cap on minimal samples
    ransac_batch: int = 32             #: minimal samples solved per vectorised batch
    seed: int = 0                      #: seed of each randomised stage (P3L triples, RANSAC): deterministic results
    seed_max_iterations: int = 20000   #: iteration cap of ``method="seed"`` (the paper's order)
    seed_tolerance: float = 1e-10      #: ``method="seed"`` stops when max |Δ| falls below this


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
