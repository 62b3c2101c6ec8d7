#!/usr/bin/env python3
"""Recompute the reference of the real chessboard photos (examples/real/chessboard/) with OpenCV — dev-only.

    /path/to/venv-with-opencv/bin/python tools/chessboard_reference.py

Needs ``opencv-python-headless`` (never a dependency of LinePose or its tests). Writes, next to the photos:

- ``reference.json``: OpenCV's calibration from all six photos (``findChessboardCorners`` + ``cornerSubPix``,
  ``calibrateCamera`` with ZERO_TANGENT_DIST | FIX_ASPECT_RATIO; also with FIX_K3; a second pass without the
  corners the first fits worse than 1.5 px), each photo's pose from it
  (world→camera R, t: OpenCV's camera axes are LinePose's) and its 54 inner corners, all converted to LinePose
  pixels (OpenCV puts pixel centres at integer coordinates, LinePose at +0.5). OpenCV's radial model is Blender's
  POLYNOMIAL one (the same polynomial on the same normalised coordinates).
- ``leftNN_pairs.json`` per photo (``linepose-pairs/2``): the board's 15 grid lines through the inner corners
  (9 along the rows, 6 along the columns; world unit = one square of the board, whose printed size is not known —
  rotations do not depend on it), each with its image points taken from the photo: the inner corners it passes
  through, sub-pixel edge points between them and on to the board's border (a black/white boundary of
  alternating polarity), found by :func:`edge_point`. The intrinsics in these files are OpenCV's focal length and
  principal point, without distortion: the solver is to find the lens from the lines.

Nothing here uses the calibration to place the image points: they are measurements of the photo alone.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from solver import Intrinsics  # noqa: E402
from solver.pairs_json import PairsFile, dump_pairs  # noqa: E402

DIR = ROOT / "examples" / "real" / "chessboard"
PATTERN = (9, 6)
#: along each segment between two neighbouring corners: edge points at these fractions
BETWEEN = (0.2, 0.35, 0.5, 0.65, 0.8)
#: beyond the end corners, toward the board's border: edge points at these fractions of a square
BEYOND = (0.25, 0.5)
#: the perpendicular search: ± this many px around the curve through the corners, in steps of STEP px
HALF_WIDTH, STEP = 6.0, 0.1
#: an edge point is kept when the grey levels 2–3 px to either side differ by at least this, the right way round
MIN_CONTRAST = 50.0
#: corners the first calibration fits worse than this (px) are left out of the second
OUTLIER_PX = 1.5
#: points farther than this (px) from the smooth curve through a line's edge points are dropped (corners too)
MAX_OFF_CURVE = 0.6


def bilinear(img: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Grey values at pixel positions (x, y) in OpenCV's convention (pixel centres at integers)."""
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    ax, ay = x - x0, y - y0
    h, w = img.shape
    x0c, x1c = np.clip(x0, 0, w - 1), np.clip(x0 + 1, 0, w - 1)
    y0c, y1c = np.clip(y0, 0, h - 1), np.clip(y0 + 1, 0, h - 1)
    f = img.astype(float)
    return ((1 - ax) * (1 - ay) * f[y0c, x0c] + ax * (1 - ay) * f[y0c, x1c] + (1 - ax) * ay * f[y1c, x0c]
            + ax * ay * f[y1c, x1c])


def edge_point(img: np.ndarray, p: np.ndarray, normal: np.ndarray, polarity: float) -> np.ndarray | None:
    """The sub-pixel edge point near p (OpenCV px) along the unit normal where the grey level rises in the
    direction ``polarity`` · normal (the boundary of a black and a white square): the extremum of the smoothed
    derivative, refined by a parabola. None when no such edge with enough contrast is within the search."""
    s = np.arange(-HALF_WIDTH, HALF_WIDTH + STEP / 2, STEP)
    prof = bilinear(img, p[0] + s * normal[0], p[1] + s * normal[1])
    k = np.exp(-0.5 * (np.arange(-10, 11) * STEP / 0.7) ** 2)          # Gaussian, σ 0.7 px
    prof = np.convolve(prof, k / k.sum(), mode="same")
    d = polarity * np.gradient(prof, STEP)
    i = 36 + int(np.argmax(d[36:-36]))                                  # the contrast check needs 3 px each side
    lo, hi = prof[i - 30:i - 19].mean(), prof[i + 20:i + 31].mean()
    if polarity * (hi - lo) < MIN_CONTRAST:
        return None
    y0, y1, y2 = d[i - 1], d[i], d[i + 1]
    den = y0 - 2 * y1 + y2
    off = 0.5 * (y0 - y2) / den if den < 0 else 0.0
    return p + (s[i] + off * STEP) * normal


def _polarity(img: np.ndarray, p: np.ndarray, normal: np.ndarray, depth: float) -> float:
    """+1 when the square on the normal's side of p is the brighter one, else −1 (``depth`` px into each)."""
    a = bilinear(img, np.array([p[0] - depth * normal[0]]), np.array([p[1] - depth * normal[1]]))[0]
    b = bilinear(img, np.array([p[0] + depth * normal[0]]), np.array([p[1] + depth * normal[1]]))[0]
    return 1.0 if b > a else -1.0


def line_points(img: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """The image points of one grid line through its corners (K, 2) (OpenCV px), ordered along it: edge points
    beyond the first corner, the corners with the edge points between them, edge points beyond the last.

    Between two corners the line separates a black and a white square; the polarity alternates from one
    segment to the next (and continues beyond the end corners). A smooth curve (the offset from the chord as a
    polynomial of degree 4 along it) through the edge points drops those, and the corners, off it by more than
    MAX_OFF_CURVE px (a corner next to the board's border can be pulled off the line by it).
    """
    K = len(corners)
    found = []                                                          # (parameter along the line, point, corner?)

    def add_edge(u, pol):
        p, t = _on_curve(corners, u)
        t = t / np.linalg.norm(t)
        q = edge_point(img, p, np.array([-t[1], t[0]]), pol)
        if q is not None:
            found.append((u, q, False))

    pols = []
    for i in range(K - 1):
        p, t = _on_curve(corners, i + 0.5)
        t = t / np.linalg.norm(t)
        pols.append(_polarity(img, p, np.array([-t[1], t[0]]), 0.25 * np.linalg.norm(corners[i + 1] - corners[i])))
    for b in reversed(BEYOND):
        add_edge(-b, -pols[0])
    for i in range(K - 1):
        found.append((float(i), corners[i], True))
        for tau in BETWEEN:
            add_edge(i + tau, pols[i])
    found.append((float(K - 1), corners[-1], True))
    for b in BEYOND:
        add_edge(K - 1 + b, -pols[-1])
    return _on_smooth_curve(found)


def _on_smooth_curve(found: list) -> np.ndarray:
    """The points of ``found`` within MAX_OFF_CURVE of the curve fitted to its edge points (in their order)."""
    u = np.array([f[0] for f in found])
    P = np.array([f[1] for f in found])
    edge = ~np.array([f[2] for f in found])
    a, b = P[edge][0], P[edge][-1]
    t = (b - a) / np.linalg.norm(b - a)
    nrm = np.array([-t[1], t[0]])
    along, off = (P - a) @ t, (P - a) @ nrm
    keep = edge.copy()
    for _ in range(3):
        c = np.polyfit(along[keep], off[keep], 4)
        resid = np.abs(np.polyval(c, along) - off)
        keep = edge & (resid <= MAX_OFF_CURVE)
    keep |= ~edge & (resid <= MAX_OFF_CURVE)
    return P[keep][np.argsort(u[keep])]


def _on_curve(c: np.ndarray, u: float) -> tuple[np.ndarray, np.ndarray]:
    """Point and tangent at parameter u (corner i at u = i) of the quadratic through the three corners nearest."""
    j = min(max(int(round(u)) - 1, 0), len(c) - 3)
    v = u - j                                                           # around j, j + 1, j + 2
    L = np.array([(v - 1) * (v - 2) / 2, -v * (v - 2), v * (v - 1) / 2])  # Lagrange through v = 0, 1, 2
    dL = np.array([(2 * v - 3) / 2, -(2 * v - 2), (2 * v - 1) / 2])
    P = c[j:j + 3]
    return L @ P, dL @ P


def calibrate(files, obj, img_pts, size, flags) -> dict:
    """OpenCV's calibration and per-photo poses, in two passes: the corners the first calibration fits worse than
    OUTLIER_PX are left out of the second (a corner next to the board's border can be pulled off the grid by
    it within cornerSubPix's window)."""
    rms0, Km, d, rv, tv = cv2.calibrateCamera(obj, img_pts, size, None, None, flags=flags)
    keep_obj, keep_img, dropped = [], [], {}
    for f, o, c, r, t in zip(files, obj, img_pts, rv, tv):
        proj, _ = cv2.projectPoints(o, r, t, Km, d)
        err = np.linalg.norm(proj.reshape(-1, 2) - c.reshape(-1, 2), axis=1)
        ok = err <= OUTLIER_PX
        keep_obj.append(o[ok])
        keep_img.append(c[ok])
        dropped[f.name] = np.nonzero(~ok)[0].tolist()
    rms, Km, d, rv, tv = cv2.calibrateCamera(keep_obj, keep_img, size, None, None, flags=flags)
    d = d.ravel()
    return {"rms_px": float(rms), "first_pass_rms_px": float(rms0), "dropped_corners": dropped,
            "fx": float(Km[0, 0]), "fy": float(Km[1, 1]), "cx": float(Km[0, 2]) + 0.5, "cy": float(Km[1, 2]) + 0.5,
            "k1": float(d[0]), "k2": float(d[1]), "k3": float(d[4]),
            "poses": {f.name: {"R": cv2.Rodrigues(r)[0].tolist(), "t": t.ravel().tolist()}
                      for f, r, t in zip(files, rv, tv)}}


def main() -> int:
    files = sorted(DIR.glob("left*.jpg"))
    objp = np.zeros((54, 3), np.float32)
    objp[:, :2] = np.mgrid[0:9, 0:6].T.reshape(-1, 2)
    obj, img_pts, grey = [], [], {}
    for f in files:
        g = cv2.imread(str(f), cv2.IMREAD_GRAYSCALE)
        ok, c = cv2.findChessboardCorners(g, PATTERN)
        if not ok:
            raise SystemExit(f"no chessboard found in {f.name}")
        c = cv2.cornerSubPix(g, c, (11, 11), (-1, -1), (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 0.001))
        obj.append(objp)
        img_pts.append(c)
        grey[f.name] = g
    size = grey[files[0].name].shape[::-1]
    flags = cv2.CALIB_ZERO_TANGENT_DIST | cv2.CALIB_FIX_ASPECT_RATIO
    calib = {}
    for name, fl in (("k1k2k3", flags), ("k1k2", flags | cv2.CALIB_FIX_K3)):
        calib[name] = calibrate(files, obj, img_pts, size, fl)
    ref = {"source": "OpenCV sample data (opencv/opencv samples/data/left*.jpg), Apache-2.0",
           "pattern": list(PATTERN), "width": size[0], "height": size[1],
           "pixels": "LinePose: top-left origin, pixel centres at +0.5 (OpenCV's + 0.5)",
           "world": "board coordinates in squares: inner corner (i, j) at (i, j, 0)",
           "opencv": cv2.__version__, "calibration": calib, "photos": {}}
    main_cal = calib["k1k2k3"]
    K = Intrinsics(width=size[0], height=size[1], fx=main_cal["fx"], fy=main_cal["fy"], cx=main_cal["cx"],
                   cy=main_cal["cy"])
    for f, c in zip(files, img_pts):
        corners = c.reshape(6, 9, 2).astype(float)                       # [j, i]
        lines_2d, lines_3d = [], []
        for j in range(6):
            lines_2d.append(line_points(grey[f.name], corners[j]) + 0.5)
            lines_3d.append([[0.0, j, 0.0], [8.0, j, 0.0]])
        for i in range(9):
            lines_2d.append(line_points(grey[f.name], corners[:, i]) + 0.5)
            lines_3d.append([[i, 0.0, 0.0], [i, 5.0, 0.0]])
        ref["photos"][f.name] = {"corners": (corners.reshape(-1, 2) + 0.5).tolist(),
                                 "pairs": f.stem + "_pairs.json",
                                 "points_per_line": [len(a) for a in lines_2d]}
        ends = np.array([[a[0], a[-1]] for a in lines_2d])
        dump_pairs(DIR / (f.stem + "_pairs.json"),
                   PairsFile(size[0], size[1], ends, np.array(lines_3d), K, f.name, samples_2d=lines_2d))
    (DIR / "reference.json").write_text(json.dumps(ref, indent=1) + "\n")
    for name, cal in calib.items():
        print(f"{name}: RMS {cal['rms_px']:.3f} px (first pass {cal['first_pass_rms_px']:.3f}), f {cal['fx']:.2f}, "
              f"c ({cal['cx']:.2f}, {cal['cy']:.2f}), k ({cal['k1']:.4f}, {cal['k2']:.4f}, {cal['k3']:.4f}), "
              f"dropped corners {cal['dropped_corners']}")
    for name, p in ref["photos"].items():
        print(name, "points per line", p["points_per_line"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
