"""``python -m solver solve PAIRS.json [--estimate-focal] [--no-robust] [--threshold PX]``.

Prints one JSON object with the pose. Bad input of any kind exits with status 2 and one line on stderr.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from .pairs_json import load_pairs
from .types import Intrinsics, SolverError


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
                "focal_px": None if std.get("focal_px") is None else float(std["focal_px"])},
        "opk_deg": _json_list(np.degrees(res.opk)),
        "method": res.method,
    }


def main(argv=None) -> int:
    from . import solve_pose

    ap = _Parser(prog="python -m solver", description="LinePose camera pose from line pairs")
    sub = ap.add_subparsers(dest="cmd", required=True, parser_class=_Parser)
    s = sub.add_parser("solve", help="solve a linepose-pairs/1 file and print the pose as JSON")
    s.add_argument("pairs", help="linepose-pairs/1 JSON file")
    s.add_argument("--estimate-focal", action="store_true", help="estimate the focal length too (≥ 6 pairs)")
    s.add_argument("--no-robust", action="store_true", help="do not search for wrong pairs")
    s.add_argument("--threshold", type=float, default=None, metavar="PX", help="inlier threshold in pixels")
    args = ap.parse_args(argv)
    try:
        pf = load_pairs(args.pairs)
        K = pf.intrinsics
        estimate = args.estimate_focal
        if K is None:  # no intrinsics: estimate the focal length from a 50 mm-equivalent start
            K = Intrinsics(width=pf.width, height=pf.height, fx=1.4 * max(pf.width, pf.height))
            estimate = True
        res = solve_pose(pf.lines_2d, pf.lines_3d, K, robust=not args.no_robust, estimate_focal=estimate,
                         threshold_px=args.threshold, points_2d=pf.points_2d if len(pf.points_2d) else None,
                         points_3d=pf.points_3d if len(pf.points_3d) else None)
    except SolverError as exc:
        sys.stderr.write(f"linepose-solver: error: {exc}\n")
        return 2
    json.dump(result_to_dict(res), sys.stdout, allow_nan=True)
    sys.stdout.write("\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
