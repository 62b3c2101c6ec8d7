"""LinePose solver: camera pose (and focal length) from 2D↔3D line pairs — pure NumPy.

Public API::

    from solver import Intrinsics, solve_pose, PoseResult, SolverError
    K = Intrinsics(width=1280, height=960, fx=967.74)   # fy = fx, (cx, cy) = image centre by default
    res = solve_pose(lines_2d, lines_3d, K)              # lines_2d (N, 2, 2) px, lines_3d (N, 2, 3) m

Conventions (the only place they are defined; every module follows them):

- Pixels: origin at the top-left corner of the image, x right, y down; the centre of the top-left pixel is
  (0.5, 0.5); the ideal principal point is (width / 2, height / 2).
- Pose: world→camera ``x_c = R·X + t``; camera axes x right, y down, z forward (computer vision); centre
  ``C = −Rᵀ·t``.
- Angles ``opk`` = (ω, φ, κ) radians of the seed paper's camera→world rotation ``R_cw = Rκ·Rφ·Rω`` (= Rᵀ).
- World coordinates in metres; a line pair's 2D and 3D endpoints need not correspond (partial edges are fine).

Methods: ``method="auto"`` (default: linear/minimal global start, Levenberg–Marquardt on SO(3) × R³ (× f) over
pixel endpoint-to-line distances, RANSAC for wrong pairs) and ``method="seed"`` (the reproduction of Chon, Ding &
Sastry 2007: Gauss–Newton on F = N_O·N_E/(|N_O||N_E|) − 1 from an initial pose).
"""

from .solve import solve_pose
from .types import (
                    CheiralityError,
                    DegenerateConfigurationError,
                    Intrinsics,
                    InvalidInputError,
                    PairsFileError,
                    PoseResult,
                    SolveOptions,
                    SolverError,
                    TooFewPairsError,
)

__all__ = ["Intrinsics", "PoseResult", "SolveOptions", "solve_pose", "SolverError", "InvalidInputError",
           "TooFewPairsError", "DegenerateConfigurationError", "CheiralityError", "PairsFileError"]
__version__ = "0.1.0"
