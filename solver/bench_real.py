"""The real chessboard photos (examples/real/chessboard/): LinePose's camera against OpenCV's, per photo.

Each photo's 15 grid lines with the image points measured along them (``leftNN_pairs.json``) are solved as a
user would, in several ways, and the rotation compared with OpenCV's pose of the photo from its calibration of
all six (``reference.json``, see the folder's README). The distortion-ignored rows are today's pinhole solve;
the focal-estimated rows start from the 50 mm-equivalent guess the CLI makes without intrinsics
(1.4 × the larger side: 896 px, 68 % above OpenCV's 534 px). Used by ``python -m solver.bench --only real`` and
tests/solver/test_real_photos.py; it needs no OpenCV.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .geometry import rotation_angle_deg
from .pairs_json import PairsFile, load_pairs
from .solve import solve_pose
from .types import PoseResult

DIR = Path(__file__).resolve().parents[1] / "examples" / "real" / "chessboard"


class Photo(NamedTuple):
    name: str
    pairs: PairsFile
    R: np.ndarray          #: (3, 3) OpenCV's world→camera rotation of the photo


class Case(NamedTuple):
    label: str
    solve: object          #: (Photo, calibration dict) -> PoseResult


def _guess_focal(p: Photo):
    K = p.pairs.intrinsics
    return K.with_focal(1.4 * max(K.width, K.height))


CASES = [
    Case("distortion ignored: pinhole, two-point lines",
         lambda p, c: solve_pose(p.pairs.lines_2d, p.pairs.lines_3d, p.pairs.intrinsics)),
    Case("distortion ignored: pinhole, all image points",
         lambda p, c: solve_pose(p.pairs.samples_2d, p.pairs.lines_3d, p.pairs.intrinsics)),
    Case("distortion known (OpenCV's k1 k2 k3)",
         lambda p, c: solve_pose(p.pairs.samples_2d, p.pairs.lines_3d,
                                 p.pairs.intrinsics.with_distortion((c["k1"], c["k2"], c["k3"])))),
    Case("k1 estimated, focal known",
         lambda p, c: solve_pose(p.pairs.samples_2d, p.pairs.lines_3d, p.pairs.intrinsics, estimate_distortion="k1")),
    Case("k1 k2 estimated, focal known",
         lambda p, c: solve_pose(p.pairs.samples_2d, p.pairs.lines_3d, p.pairs.intrinsics,
                                 estimate_distortion="k1k2")),
    Case("k1 and focal estimated",
         lambda p, c: solve_pose(p.pairs.samples_2d, p.pairs.lines_3d, _guess_focal(p), estimate_distortion="k1",
                                 estimate_focal=True)),
    Case("k1 k2 and focal estimated",
         lambda p, c: solve_pose(p.pairs.samples_2d, p.pairs.lines_3d, _guess_focal(p), estimate_distortion="k1k2",
                                 estimate_focal=True)),
]


def reference() -> dict:
    return json.loads((DIR / "reference.json").read_text(encoding="utf-8"))


def photos(ref: dict | None = None) -> list[Photo]:
    ref = reference() if ref is None else ref
    cal = ref["calibration"]["k1k2k3"]
    return [Photo(name, load_pairs(DIR / p["pairs"]), np.array(cal["poses"][name]["R"]))
            for name, p in ref["photos"].items()]


class Outcome(NamedTuple):
    errors_deg: np.ndarray     #: (photos,) rotation error against OpenCV's pose
    results: list[PoseResult]


def evaluate(case: Case, ref: dict | None = None) -> Outcome:
    ref = reference() if ref is None else ref
    cal = ref["calibration"]["k1k2k3"]
    ps = photos(ref)
    results = [case.solve(p, cal) for p in ps]
    errors = [rotation_angle_deg(r.rotation, p.R) for r, p in zip(results, ps)]
    return Outcome(np.array(errors), results)


def real_rows(out) -> None:
    ref = reference()
    cal = ref["calibration"]["k1k2k3"]
    names = list(ref["photos"])
    out(f"\n## Real photos: {len(names)} photos of a chessboard through a webcam lens, 15 grid lines each (the "
        "issue's bar: pose + k1 median 0.15°, worst 0.34°)")
    out(f"   rotation error vs OpenCV's pose (its calibration: f {cal['fx']:.1f} px, k1 {cal['k1']:.4f}, "
        f"k2 {cal['k2']:.4f}, k3 {cal['k3']:.4f}, RMS {cal['rms_px']:.2f} px); focal estimated from 1.4 × 640 px")
    out(f"{'case':<46} {'median':>7} {'worst':>7}  per photo ({', '.join(n.split('.')[0] for n in names)}) "
        "| k1 | f px")
    for case in CASES:
        o = evaluate(case, ref)
        per = " ".join(f"{e:.3f}" for e in o.errors_deg)
        k1 = np.median([r.intrinsics.distortion[0] for r in o.results])
        f = np.median([r.intrinsics.fx for r in o.results])
        out(f"{case.label:<46} {np.median(o.errors_deg):>6.3f}° {o.errors_deg.max():>6.3f}°  {per} | "
            f"{k1:+.3f} | {f:.1f}")
