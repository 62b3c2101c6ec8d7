"""``python -m solver solve PAIRS.json [--estimate-focal] [--no-robust] [--threshold PX] [--distortion K1,K2,K3]
[--estimate-distortion k1|k1k2]``.

Prints one JSON object with the pose (and the lens). ``--distortion`` replaces the file's distortion (1 to 3
coefficients of Blender's POLYNOMIAL model, missing ones 0); ``--estimate-distortion`` estimates k1 (and k2)
from the lines' image points, starting from the file's (or the given) lens. Bad input of any kind exits with
status 2 and one line on stderr.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from .pairs_json import load_pairs
from .types import Intrinsics, SolverError
from .validate import ESTIMATES


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one readable line, exit 2
        sys.stderr.write(f"linepose-solver: error: {message}\n")
        raise SystemExit(2)


def _json_list(a):
    return np.asarray(a, dtype=float).tolist()


def result_to_dict(res) -> dict:
    """The CLI's JSON object of a :class:`~solver.types.PoseResult`."""
    std = res.std or {}
    return {
        "rotation": _json_list(res.rotation),
        "translation": _json_list(res.translation),
        "camera_center": _json_list(res.camera_center),
        "intrinsics": res.intrinsics.to_dict(),
        "residuals_px": _json_list(res.residuals_px),
        "inliers": [bool(x) for x in res.inliers],
        "rms_px": float(res.rms_px),
        "iterations": int(res.iterations),
        "std": {"position_m": _json_list(std.get("position_m", [np.nan] * 3)),
                "angles_deg": _json_list(std.get("angles_deg", [np.nan] * 3)),
                "focal_px": None if std.get("focal_px") is None else float(std["focal_px"]),
                "distortion": None if std.get("distortion") is None else _json_list(std["distortion"])},
        "distortion": res.intrinsics.distortion_dict(),
        "opk_deg": _json_list(np.degrees(res.opk)),
        "method": res.method,
    }


def _coefficients(text: str) -> tuple[float, ...]:
    """``--distortion K1[,K2[,K3]]``: 1 to 3 finite numbers."""
    try:
        k = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected 1 to 3 numbers K1[,K2[,K3]], got {text!r}") from None
    if not 1 <= len(k) <= 3 or not all(np.isfinite(k)):
        raise argparse.ArgumentTypeError(f"expected 1 to 3 finite numbers K1[,K2[,K3]], got {text!r}")
    return k


def main(argv=None) -> int:
    from . import solve_pose

    ap = _Parser(prog="python -m solver", description="LinePose camera pose from line pairs")
    sub = ap.add_subparsers(dest="cmd", required=True, parser_class=_Parser)
    s = sub.add_parser("solve", help="solve a linepose-pairs file and print the pose as JSON")
    s.add_argument("pairs", help="linepose-pairs/1 or /2 JSON file")
    s.add_argument("--estimate-focal", action="store_true", help="estimate the focal length too (≥ 6 pairs)")
    s.add_argument("--no-robust", action="store_true", help="do not search for wrong pairs")
    s.add_argument("--threshold", type=float, default=None, metavar="PX", help="inlier threshold in pixels")
    s.add_argument("--distortion", type=_coefficients, default=None, metavar="K1,K2,K3",
                   help="the lens' radial distortion (Blender's polynomial model), instead of the file's")
    s.add_argument("--estimate-distortion", choices=[k for k in ESTIMATES if k], default=None,
                   help="estimate k1 (or k1 and k2) from the lines' image points")
    args = ap.parse_args(argv)
    try:
        pf = load_pairs(args.pairs)
        K = pf.intrinsics
        estimate = args.estimate_focal
        if K is None:  # no intrinsics: estimate the focal length from a 50 mm-equivalent start
            K = Intrinsics(width=pf.width, height=pf.height, fx=1.4 * max(pf.width, pf.height))
            estimate = True
        if args.distortion is not None:
            K = K.with_distortion(args.distortion)
        res = solve_pose(pf.lines, pf.lines_3d, K, robust=not args.no_robust, estimate_focal=estimate,
                         threshold_px=args.threshold, points_2d=pf.points_2d if len(pf.points_2d) else None,
                         points_3d=pf.points_3d if len(pf.points_3d) else None,
                         estimate_distortion=args.estimate_distortion)
    except SolverError as exc:
        sys.stderr.write(f"linepose-solver: error: {exc}\n")
        return 2
    json.dump(result_to_dict(res), sys.stdout, allow_nan=True)
    sys.stdout.write("\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
