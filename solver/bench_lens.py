"""The bench rows of lens distortion (``python -m solver.bench --only lens``), each against the ML optimum of the
same scenes in the same run.

Scenes (:mod:`solver.synthetic`): the paper's camera (1280×960 px, f = 967.74 px) with a lens k1 ~ U[−0.35, 0.25]
(and k2 ~ U[−0.1, 0.1] in the k1 k2 rows; coefficients that fold the frame are drawn again), 8–30 general lines
with 5–20 image points each along the visible part of each curved edge, σ ~ U[0.5, 1] px of noise on every
point. The same scenes are solved with the lens known (the focal length known, or estimated from a start off by
up to ±30 %), with its coefficients estimated (the focal length known or estimated too), and with the distortion
ignored (today's pinhole solve of the two-point lines from each edge's first to last point).
The ML optimum is the same cost (every point against its projected line, through the lens) refined from the TRUE
camera, with the same parameters free.
"""

from __future__ import annotations

import time

import numpy as np

from .geometry import rotation_angle_deg
from .lm import LMOptions, levenberg_marquardt
from .problem import CameraProblem, CameraState
from .sample_rows import SampleRows
from .samples import LineSamples
from .solve import solve_pose
from .synthetic import PAPER_INTRINSICS, random_problem
from .types import InvalidInputError


def _scene(rng, with_k2: bool, kind: str = "general"):
    while True:
        k = (rng.uniform(-0.35, 0.25), rng.uniform(-0.1, 0.1) if with_k2 else 0.0, 0.0)
        try:
            PAPER_INTRINSICS.with_distortion(k)
            break
        except InvalidInputError:
            continue
    return random_problem(rng, int(rng.integers(8, 31)), rng.uniform(0.5, 1.0), kind, distortion=k,
                          samples=(5, 20))


def _ml(pb, free: tuple[str, ...]):
    rows = SampleRows(LineSamples.from_arrays(pb.samples_2d), pb.lines_3d, pb.K)
    return levenberg_marquardt(CameraProblem([rows], free), CameraState.of(pb.R, pb.t, pb.K),
                               LMOptions(max_iterations=100, decrease_tol=1e-15)).x


def _focal_start(rng, K):
    """K (with its lens) at a focal length off by up to ±30 %, drawn again where K's lens would fold the frame
    at it (the coefficients are those of the true focal length; a shorter one widens the normalised frame)."""
    while True:
        try:
            return K.with_focal(K.fx * rng.uniform(0.7, 1.3))
        except InvalidInputError:
            continue


def _start(K_true, starts, est, focal: bool):
    """The intrinsics a row hands the solver: a focal start when the focal length is free, the true lens unless
    it is estimated."""
    if not focal:
        return K_true.pinhole if est else K_true
    return starts[0] if est else starts[1]


class _Row:
    """The figures of one row over its scenes."""

    def __init__(self) -> None:
        self.err, self.ml, self.k1, self.k1_ml, self.f, self.f_ml, self.ms = [], [], [], [], [], [], []

    def add(self, pb, res, ml, dt: float) -> None:
        self.err.append(rotation_angle_deg(res.rotation, pb.R))
        self.ml.append(rotation_angle_deg(ml.R, pb.R))
        self.k1.append(abs(res.intrinsics.distortion[0] - pb.K.distortion[0]))
        self.k1_ml.append(abs(ml.K.distortion[0] - pb.K.distortion[0]))
        self.f.append(abs(res.intrinsics.fx - pb.K.fx))
        self.f_ml.append(abs(ml.K.fx - pb.K.fx))
        self.ms.append(1e3 * dt)

    def line(self, label: str, free: tuple[str, ...]) -> str:
        e, m = np.median(self.err), np.median(self.ml)
        ok, okm = np.mean(np.array(self.err) < 1.0), np.mean(np.array(self.ml) < 1.0)
        extra = ""
        if "k1" in free:
            extra += f" | k1 err {np.median(self.k1):.4f} / {np.median(self.k1_ml):.4f}"
        if "f" in free:
            extra += f" | f err {np.median(self.f):.2f} / {np.median(self.f_ml):.2f} px"
        return (f"{label:<30} {e:>9.4f} {m:>9.4f} {e / m:>7.3f}  {100 * ok:5.1f} % / {100 * okm:5.1f} %  "
                f"{np.median(self.ms):>6.1f}{extra}")


#: (label, lens estimated, focal estimated) of the rows on each kind of lens
ROWS = (("known", None, False), ("known, focal estimated", None, True), ("estimated", "est", False),
        ("estimated with the focal", "est", True))


def lens_rows(scenes: int, rng, out) -> None:
    out("\n## Lens distortion: 8–30 lines, 5–20 points each, σ 0.5–1 px, k1 ∈ [−0.35, 0.25] (k2 ∈ [−0.1, 0.1])")
    out("   rotation error (deg) ours vs the ML optimum (the same cost refined from the truth, the same parameters "
        "free); success = error < 1°; 'k1 err' / 'f err': ours / ML; target: ratio ≤ 1.02, success as ML")
    out(f"{'case':<30} {'ours':>9} {'ML':>9} {'ratio':>7}  {'success ours / ML':<19} {'ms':>6}")
    for lens in ("k1", "k1k2"):
        pbs = [_scene(rng, lens == "k1k2") for _ in range(scenes)]
        starts = [(_focal_start(rng, pb.K.pinhole), _focal_start(rng, pb.K)) for pb in pbs]
        for label, est, focal in ROWS:
            free = (("f",) if focal else ()) + ((("k1",) if lens == "k1" else ("k1", "k2")) if est else ())
            row = _Row()
            for pb, K0 in zip(pbs, starts):
                K = _start(pb.K, K0, est, focal)
                t0 = time.perf_counter()
                res = solve_pose(pb.samples_2d, pb.lines_3d, K, estimate_focal=focal,
                                 estimate_distortion=lens if est else None)
                row.add(pb, res, _ml(pb, free), time.perf_counter() - t0)
            out(row.line(f"{lens.replace('k1k2', 'k1 k2')} {label}", free))
        # today's behaviour: a pinhole solve of the two-point lines (each edge's first and last point)
        row = _Row()
        for pb in pbs:
            t0 = time.perf_counter()
            res = solve_pose(pb.lines_2d, pb.lines_3d, pb.K.pinhole)
            row.add(pb, res, _ml(pb, ()), time.perf_counter() - t0)
        out(row.line(f"{lens.replace('k1k2', 'k1 k2')} ignored (pinhole chords)", ()) +
            "   (ML: the lens known)")
