"""``python -m solver.bench``: accuracy and speed targets, every baseline measured in the same run.

Rows (synthetic protocol of :mod:`solver.synthetic`, ≥ 200 scenes per row by default):

- general scenes n = 4 (σ 0.5 px), 6, 12, 30 (σ 1 px): median rotation / centre error vs the "ML optimum" (the same
  cost refined from the TRUE pose), success = rotation error < 1°;
- coplanar scenes (random lines, and two families of parallel lines) and non-coplanar scenes of three / two
  families of parallel lines, n = 6, 12: success, mirrored/behind poses, success where the ML optimum itself
  succeeds, and (coplanar) the ML optimum's failures by plane tilt;
- n = 20 with 30 % wrong pairs: success, error vs the ML optimum on the true inliers;
- ``estimate_focal`` n = 12: median focal error vs the ML optimum with the focal free (also with 25 % wrong
  pairs, general and facade scenes: how often the answer is the ML optimum of the true inliers);
- the seed paper's Table 2 starts: default method and ``method="seed"`` (success, iterations, time);
- lens distortion (:mod:`solver.bench_lens`): k1 and k1 k2 known, estimated, estimated with the focal length, and
  ignored, against the ML optimum of the same scenes;
- the real chessboard photos (:mod:`solver.bench_real`): rotation error against OpenCV's pose per photo;
- speed vs PoseLib's ``estimate_absolute_pose_pnpl`` (if installed; lines only, ``max_epipolar_error`` 4 px):
  each method solves all scenes in its own loop, in 5 rounds of rotated order; its figure is the median over the
  scenes of its best round.

PoseLib and the benchmark itself are not runtime dependencies of LinePose.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from . import SolveOptions, solve_pose
from .bench_lens import lens_rows
from .bench_real import real_rows
from .geometry import (
    camera_center,
    image_lines,
    opk_from_rotation,
    project_points,
    rotation_angle_deg,
    rotation_from_opk,
)
from .problem import Problem
from .refine import refine
from .synthetic import random_problem

#: the seed method is "converged" when its Gauss-Newton step max |Δ| < 1e-6 (m / rad); at the default 1e-10 it
#: never stops before the paper's 20,000 iterations (F = cos θ − 1 has zero slope at its optimum)
SEED_OPTS = SolveOptions(seed_tolerance=1e-6)

TABLE2 = [  # the paper's Table 2: initial error (position m, ω φ κ degrees) added to the truth
    ("Test 1", (-11.9117, 5.2837, 2.6052), (-100.48, -182.46, 93.94)),
    ("Test 2", (-2.2, -1.2, 3.5), (60.5, -10.9, -50.2)),
    ("Test 3", (2.2, 1.2, -3.5), (-60.5, 10.9, 50.2)),
]


def _errors(R, t, pb):
    return rotation_angle_deg(R, pb.R), float(np.linalg.norm(camera_center(R, t) - camera_center(pb.R, pb.t)))


def _ml(pb, mask=None, estimate_focal=False, K0=None):
    m = slice(None) if mask is None else mask
    prob = Problem(image_lines(pb.lines_2d[m]), pb.lines_3d[m])
    return refine(prob, pb.R, pb.t, pb.K if K0 is None else K0, estimate_focal=estimate_focal, max_iterations=100,
                  tol=1e-15)


def _fmt_row(name, ours, ml, extra=""):
    return f"{name:<34} {ours:>10.4f} {ml:>10.4f} {ours / ml if ml > 0 else float('nan'):>7.3f}  {extra}"


def accuracy_rows(scenes: int, rng, out):
    out("\n## Accuracy: median errors, ours vs ML optimum (refined from the true pose)")
    out(f"{'case':<34} {'ours':>10} {'ML':>10} {'ratio':>7}  success ours / ML (rot err < 1°)")
    for n, sigma in ((4, 0.5), (6, 1.0), (12, 1.0), (30, 1.0)):
        er, ec, mr, mc, ok, okm = [], [], [], [], 0, 0
        for _ in range(scenes):
            pb = random_problem(rng, n, sigma, "general", partial=False)
            res = solve_pose(pb.lines_2d, pb.lines_3d, pb.K)
            a, c = _errors(res.rotation, res.translation, pb)
            ml = _ml(pb)
            am, cm = _errors(ml.R, ml.t, pb)
            er.append(a), ec.append(c), mr.append(am), mc.append(cm)
            ok += a < 1.0
            okm += am < 1.0
        succ = f"{100 * ok / scenes:.1f} % / {100 * okm / scenes:.1f} %"
        out(_fmt_row(f"n={n} σ={sigma} rotation (deg)", np.median(er), np.median(mr), succ))
        out(_fmt_row(f"n={n} σ={sigma} centre (m)", np.median(ec), np.median(mc)))
    # partial edges (2D segment a random part of the projected edge), not in the paper's protocol
    er, mr, ok = [], [], 0
    for _ in range(scenes):
        pb = random_problem(rng, 12, 1.0, "general", partial=True)
        res = solve_pose(pb.lines_2d, pb.lines_3d, pb.K)
        a, _ = _errors(res.rotation, res.translation, pb)
        ml = _ml(pb)
        er.append(a), mr.append(_errors(ml.R, ml.t, pb)[0])
        ok += a < 1.0
    out(_fmt_row("n=12 σ=1 partial edges rot (deg)", np.median(er), np.median(mr), f"{100 * ok / scenes:.1f} %"))


def _plane_tilt_deg(pb) -> float:
    """Angle (deg) between a coplanar scene's plane normal and the line of sight to its points' centroid."""
    Xc = pb.lines_3d.reshape(-1, 3) @ pb.R.T + pb.t
    c = Xc.mean(axis=0)
    nrm = np.linalg.svd(Xc - c)[2][2]
    return float(np.degrees(np.arccos(min(1.0, abs(nrm @ c) / np.linalg.norm(c)))))


def _crb_success(pb, mc, samples: int = 4000) -> float:
    """P(rotation error < 1°) for an efficient estimator: the Cramér–Rao covariance σ² (JᵀJ)⁻¹ of the rotation at
    the true pose (J from the noise-free image lines), sampled."""
    clean = project_points(pb.R, pb.t, pb.K, pb.lines_3d).reshape(-1, 2, 2)
    _, JT = Problem(image_lines(clean), pb.lines_3d).linearize(pb.R, pb.t, pb.K, False)
    S = pb.sigma ** 2 * np.linalg.inv(JT @ JT.T)[:3, :3]
    z = mc.multivariate_normal(np.zeros(3), S, size=samples)
    return float(np.mean(np.degrees(np.sqrt(np.einsum("ij,ij->i", z, z))) < 1.0))


def coplanar_rows(scenes: int, rng, out):
    out("\n## Coplanar and parallel-family scenes (σ 1 px): success = rotation error < 1° ; 'at ML' = same minimum as"
        " from the truth")
    out("   'CRB' = the success an efficient estimator would have: P(error < 1°) under the Cramér–Rao covariance at")
    out("   the true pose; 'where ML ok' = our success over the scenes whose ML optimum itself is < 1° off;")
    out("   'ML fails by tilt' = the ML optimum's failures among scenes whose plane faces the camera within 30° / more")
    out("   obliquely")
    out(f"{'case':<22} {'success':>8} {'ML succ.':>9} {'CRB':>7} {'where ML ok':>12} {'at ML':>7} {'behind':>7} "
        f"{'med ratio':>9}  ML fails by tilt <30° / ≥30°")
    mc = np.random.default_rng(7)   # the CRB's samples: not drawn from the scene generator's stream
    for kind in ("coplanar", "coplanar-grid", "parallel3", "parallel2"):
        for n in (6, 12):
            ok = okm = ok_where = at = behind = 0
            er, mr, crb = [], [], []
            fail_by_tilt = {True: [0, 0], False: [0, 0]}   # tilt < 30°: [ML failures, scenes]
            for _ in range(scenes):
                pb = random_problem(rng, n, 1.0, kind, partial=False)
                res = solve_pose(pb.lines_2d, pb.lines_3d, pb.K)
                a, _ = _errors(res.rotation, res.translation, pb)
                ml = _ml(pb)
                am, _ = _errors(ml.R, ml.t, pb)
                X = pb.lines_3d.reshape(-1, 3)
                behind += bool(np.any(X @ res.rotation[2] + res.translation[2] <= 0))
                ok += a < 1.0
                okm += am < 1.0
                ok_where += am < 1.0 and a < 1.0
                at += rotation_angle_deg(res.rotation, ml.R) < 1e-3
                er.append(a), mr.append(am)
                crb.append(_crb_success(pb, mc))
                if kind.startswith("coplanar"):
                    bucket = fail_by_tilt[_plane_tilt_deg(pb) < 30.0]
                    bucket[0] += am >= 1.0
                    bucket[1] += 1
            lo, hi = fail_by_tilt[True], fail_by_tilt[False]
            tilt = f"{lo[0]}/{lo[1]} / {hi[0]}/{hi[1]}" if kind.startswith("coplanar") else "(not planar)"
            out(f"{kind + f' n={n}':<22} {100 * ok / scenes:>7.1f}% {100 * okm / scenes:>8.1f}% "
                f"{100 * np.mean(crb):>6.1f}% {100 * ok_where / max(okm, 1):>11.1f}% {100 * at / scenes:>6.1f}% "
                f"{behind:>7d} "
                f"{np.median(er) / np.median(mr):>9.3f}  {tilt}")


def outlier_rows(scenes: int, rng, out):
    out("\n## n = 20, 30 % wrong pairs (σ 1 px)")
    er, ec, mr, mc, ok, tp, fp = [], [], [], [], 0, 0, 0
    for _ in range(scenes):
        pb = random_problem(rng, 20, 1.0, "general", outlier_ratio=0.3, partial=False)
        res = solve_pose(pb.lines_2d, pb.lines_3d, pb.K)
        a, c = _errors(res.rotation, res.translation, pb)
        ml = _ml(pb, pb.inliers)
        am, cm = _errors(ml.R, ml.t, pb)
        er.append(a), ec.append(c), mr.append(am), mc.append(cm)
        ok += a < 1.0
        tp += int(np.sum(res.inliers & pb.inliers))
        fp += int(np.sum(res.inliers & ~pb.inliers))
    n_in = scenes * 14
    out(f"{'case':<34} {'ours':>10} {'ML':>10} {'ratio':>7}")
    out(_fmt_row("rotation (deg)", np.median(er), np.median(mr), f"success {100 * ok / scenes:.1f} %"))
    out(_fmt_row("centre (m)", np.median(ec), np.median(mc),
                 f"inlier recall {100 * tp / n_in:.1f} %, wrong pairs kept {fp}"))


def focal_rows(scenes: int, rng, out):
    out("\n## estimate_focal, n = 12, σ 1 px (start: focal off by up to ±30 %)")
    ef, mf, ok = [], [], 0
    for _ in range(scenes):
        pb = random_problem(rng, 12, 1.0, "general", partial=False)
        K0 = pb.K.with_focal(pb.K.fx * rng.uniform(0.7, 1.3))
        res = solve_pose(pb.lines_2d, pb.lines_3d, K0, estimate_focal=True)
        ml = _ml(pb, estimate_focal=True)
        ef.append(abs(res.intrinsics.fx - pb.K.fx))
        mf.append(abs(ml.K.fx - pb.K.fx))
        ok += rotation_angle_deg(res.rotation, pb.R) < 1.0
    out(f"{'case':<34} {'ours':>10} {'ML':>10} {'ratio':>7}")
    out(_fmt_row("focal error (px)", np.median(ef), np.median(mf), f"success {100 * ok / scenes:.1f} %"))
    # with wrong pairs (not a target of the issue: what a user estimating the focal length on a facade meets)
    for kind in ("general", "coplanar-grid"):
        ef, mf, same, kept = [], [], 0, 0
        for _ in range(scenes):
            pb = random_problem(rng, 12, 1.0, kind, outlier_ratio=0.25, partial=False)
            K0 = pb.K.with_focal(pb.K.fx * rng.uniform(0.8, 1.2))
            res = solve_pose(pb.lines_2d, pb.lines_3d, K0, estimate_focal=True)
            ml = _ml(pb, pb.inliers, estimate_focal=True)
            ef.append(abs(res.intrinsics.fx - pb.K.fx))
            mf.append(abs(ml.K.fx - pb.K.fx))
            kept += int(np.sum(res.inliers & ~pb.inliers))
            same += bool(np.array_equal(res.inliers, pb.inliers) and rotation_angle_deg(res.rotation, ml.R) < 0.01)
        label = f"{'grid' if kind != 'general' else kind}, 25 % wrong: focal err (px)"
        out(_fmt_row(label, np.median(ef), np.median(mf),
                     f"same as the inliers' ML {100 * same / scenes:.1f} %, wrong pairs kept {kept}"))


def table2_rows(scenes: int, seed_scenes: int, rng, out):
    out(f"\n## The seed paper's Table 2 starts (n = 12, σ 1 px); default: {scenes} scenes, seed: {seed_scenes} scenes")
    out("   seed: Gauss-Newton until max|Δ| < 1e-6 or 20,000 iterations ('conv.' = stopped before the cap); "
        "speed-up = median seed time / median default time")
    out(f"{'start':<8} {'default succ.':>13} {'default ms':>10} {'seed succ.':>10} {'seed iters':>10} "
        f"{'seed conv.':>10} {'seed s':>8} {'seed rot°':>9} {'seed pos m':>10} {'speed-up':>9}")
    rows = []
    for name, dpos, dang in TABLE2:
        okd, td, oks, its, conv, ts, rs, ps = 0, [], 0, [], 0, [], [], []
        for k in range(scenes):
            pb = random_problem(rng, 12, 1.0, "general", partial=False)
            C = camera_center(pb.R, pb.t)
            Rcw = rotation_from_opk(*(opk_from_rotation(pb.R.T) + np.radians(dang)))
            C0 = C + np.array(dpos)
            init = (Rcw.T, -Rcw.T @ C0)
            t0 = time.perf_counter()
            res = solve_pose(pb.lines_2d, pb.lines_3d, pb.K, initial=init)
            td.append(time.perf_counter() - t0)
            okd += rotation_angle_deg(res.rotation, pb.R) < 1.0
            if k < seed_scenes:
                t0 = time.perf_counter()
                rs_ = solve_pose(pb.lines_2d, pb.lines_3d, pb.K, initial=init, method="seed", options=SEED_OPTS)
                ts.append(time.perf_counter() - t0)
                a, c = _errors(rs_.rotation, rs_.translation, pb)
                oks += a < 1.0
                its.append(rs_.iterations)
                conv += rs_.iterations < 20000
                rs.append(a), ps.append(c)
        sp = np.median(ts) / np.median(td)
        rows.append(sp)
        out(f"{name:<8} {100 * okd / scenes:>12.1f}% {1e3 * np.median(td):>10.3f} {100 * oks / seed_scenes:>9.1f}% "
            f"{int(np.median(its)):>10d} {100 * conv / seed_scenes:>9.0f}% {np.median(ts):>8.3f} "
            f"{np.median(rs):>9.3f} {np.median(ps):>10.3g} {sp:>8.0f}×")
    return rows


def speed_rows(scenes: int, rng, out):
    try:
        import poselib
    except ImportError:
        out("\n## Speed: poselib not installed (pip install poselib) — skipped")
        return
    out("\n## Speed: median time per solve (ms), same scenes")

    def pl(pb, opts):
        cam = {"model": "PINHOLE", "width": pb.K.width, "height": pb.K.height,
               "params": [pb.K.fx, pb.K.fy, pb.K.cx, pb.K.cy]}
        return poselib.estimate_absolute_pose_pnpl(np.zeros((0, 2)), np.zeros((0, 3)), pb.lines_2d[:, 0],
                                                   pb.lines_2d[:, 1], pb.lines_3d[:, 0], pb.lines_3d[:, 1],
                                                   cam, opts, {})

    def timed(fn, *args):
        t0 = time.perf_counter()
        r = fn(*args)
        return time.perf_counter() - t0, r

    methods = (
        ("ours", lambda pb: solve_pose(pb.lines_2d, pb.lines_3d, pb.K).rotation),
        ("default", lambda pb: pl(pb, {"max_epipolar_error": 4.0})[0].R),
        ("fast", lambda pb: pl(pb, {"max_epipolar_error": 4.0, "min_iterations": 10})[0].R),
    )
    for label, outl in (("n=12, no wrong pairs", 0.0), ("n=20, 30 % wrong pairs", 0.3)):
        n = 12 if outl == 0 else 20
        probs = [random_problem(rng, n, 1.0, "general", outlier_ratio=outl, partial=False) for _ in range(scenes)]
        times = {name: [] for name, _ in methods}
        ok = {name: 0 for name, _ in methods}
        # each method solves every scene in its own loop (a 4 ms PoseLib-default call between two of ours would
        # evict the interpreter's caches and time that instead), in rounds of rotated order; a method's figure
        # is its median time over the scenes in its best round (a burst of load on this shared machine spoils a
        # round, not the figure)
        for rnd in range(ROUNDS):
            for name, fn in methods[rnd % 3:] + methods[:rnd % 3]:
                ts = []
                for pb in probs:
                    dt, R = timed(fn, pb)
                    ts.append(dt)
                    if rnd == 0:
                        ok[name] += rotation_angle_deg(R, pb.R) < 1.0
                times[name].append(np.median(ts))
        mo, md, mf = (1e3 * min(times[k]) for k in ("ours", "default", "fast"))
        out(f"{label}: LinePose {mo:.3f} ms ({100 * ok['ours'] / scenes:.0f} % ok) | PoseLib default {md:.3f} ms "
            f"({100 * ok['default'] / scenes:.0f} % ok) -> ratio {mo / md:.3f} | PoseLib min_iterations=10 "
            f"{mf:.3f} ms ({100 * ok['fast'] / scenes:.0f} % ok) -> ratio {mo / mf:.3f}")


#: timing rounds per method in the speed rows
ROUNDS = 5


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m solver.bench", description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=200, help="scenes per row (default 200)")
    ap.add_argument("--seed-scenes", type=int, default=10, help="scenes per Table 2 row for method='seed' "
                    "(each runs up to 20,000 Gauss-Newton iterations, ~3 s)")
    ap.add_argument("--only", default="accuracy,coplanar,outliers,focal,table2,speed,lens,real")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(2024)
    only = set(args.only.split(","))
    out = print
    out(f"LinePose solver benchmark — {args.scenes} scenes per row, 1280×960 px, f = 967.74 px")
    if "accuracy" in only:
        accuracy_rows(args.scenes, rng, out)
    if "coplanar" in only:
        coplanar_rows(args.scenes, rng, out)
    if "outliers" in only:
        outlier_rows(args.scenes, rng, out)
    if "focal" in only:
        focal_rows(args.scenes, rng, out)
    if "table2" in only:
        table2_rows(args.scenes, min(args.seed_scenes, args.scenes), rng, out)
    if "speed" in only:
        speed_rows(args.scenes, rng, out)
    if "lens" in only:
        lens_rows(args.scenes, np.random.default_rng(2025), out)
    if "real" in only:
        real_rows(out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
