# SPDX-License-Identifier: GPL-3.0-or-later
"""Benchmark of LinePose's projection + bake on the shipped sample (whose true texture and cameras are known).

Run with the bpy wheel (Python 3.11)::

    python examples/bench_texture.py [--size 1024] [--speed-size 2048] [--trials 5] [--noise 1.0]

Prints, with every baseline measured in the same run:

1. accuracy: PSNR (vs the true texture, on the texels the photo covers) of the bake from the camera SOLVED from
   lines with ``--noise`` px of noise (``--trials`` noise draws, pairs re-drawn from the model's edges as in
   examples/make_sample.py) and of the bake from the TRUE camera; target: within 1 dB;
2. occlusion: share of the texels hidden from the camera (by other geometry / facing away; truth by ray casting
   from the true camera centre to each texel's Cycles-baked world position) that the bake paints; target
   <= 0.5 %; the same figure for Blender's UV Project modifier (the baseline);
3. two photos: coverage of the blended bake vs the union of the single-photo coverages, PSNR on the seam band
   (texels within ``--seam-px`` of a single-photo coverage boundary inside the other photo's coverage) next to
   the PSNR of the whole bake;
4. speed: projection + bake of one photo at ``--speed-size``² vs a plain Cycles EMIT bake of the same object at
   the same size (median of ``--repeat``); target <= 1.5x;
5. several photos, one texture: the two photos with the second one darkened and its white balance shifted by
   ``--gains`` (linear RGB, saved as an 8-bit PNG), baked by today's blend (the Cycles bake of the live projection
   material: plain weighted blend, no leveling), by LinePose's bake with leveling off and with leveling on (the
   default), and the equal-exposure bakes. Per bake: seam ΔE — the mean CIELAB ΔE (1976) between 4-neighbour
   texels whose dominant photo differs (largest blending weight; for today's blend the node group's Weight),
   minus the same on the true texture ("excess"); PSNR against the true texture after one global per-channel
   gain fitted by least squares in linear RGB (the overall exposure and white balance are the reference
   photo's, arbitrary); coverage; the gains found. Targets: seam ΔE excess <= 25 % of today's blend's on the
   altered photos; PSNR within 0.5 dB of the equal-exposure bake; with equal exposures PSNR within 0.1 dB of
   today's blend and the coverage identical; speed of projection + leveling + bake of the two photos at
   ``--speed-size``² <= 2x a plain EMIT bake.
"""

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from typing import NamedTuple

import addon_session  # (run with the wheel: this script's folder is on sys.path)

HERE = os.path.dirname(os.path.abspath(__file__))
SAMPLE = os.path.join(HERE, "sample")


def _args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--size", type=int, default=1024, help="bake size for the accuracy figures")
    p.add_argument("--speed-size", type=int, default=2048)
    p.add_argument("--trials", type=int, default=20)
    p.add_argument("--noise", type=float, default=1.0)
    p.add_argument("--seam-px", type=int, default=6)
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--seed", type=int, default=11)
    p.add_argument("--world", default="edge", choices=("edge", "visible"),
                   help="world line of a pair: the whole mesh edge or only its visible piece")
    p.add_argument("--ml-reference", action="store_true",
                   help="also bake from the pose refined on the ML line cost (needs SciPy; reference only)")
    p.add_argument("--sections", default="12345", help="which figures to measure, e.g. 14")
    p.add_argument("--gains", default="0.55,0.5,0.42", help="linear RGB gains of the altered second photo (5.)")
    p.add_argument("--sample", default=SAMPLE, help="sample folder (made by make_sample.py)")
    p.add_argument("--out", default=None, help="folder for the baked PNGs (default: a temporary folder)")
    return p.parse_args(argv[1:])


def main(argv):
    global SAMPLE
    a = _args(argv)
    SAMPLE = os.path.abspath(a.sample)
    addon_session.isolated_user_dirs()
    with addon_session.AddonSession() as session:
        bench = Bench(a, session.module)
        r_true, B_true, visible, hidden = bench.accuracy()
        bench.occlusion(r_true, visible, hidden)
        bench.two_photos(r_true, B_true)
        bench.speed()
        if "5" in a.sections:
            bench.several_photos()
        print(f"\noutputs in {bench.out}", flush=True)
    return 0


class Trial(NamedTuple):
    """One noise draw of figure 1 (psnr_ml: nan without --ml-reference)."""

    trial: int
    pairs: int
    rms_px: float
    centre_err_m: float
    psnr_true: float
    psnr_solved: float
    psnr_ml: float


class Bench:
    """The open sample with its truth (texture, true cameras, per-texel world positions and visibility) and the
    add-on's modules; one method per figure."""

    def __init__(self, a, addon):
        import bpy  # (after isolated_user_dirs)
        import make_sample
        import numpy as np

        self.a, self.bpy, self.np, self.make_sample = a, bpy, np, make_sample
        mod = addon.__name__ + ".linepose_addon."
        self.headless = __import__(mod + "headless", fromlist=["x"])
        self.projection = __import__(mod + "projection", fromlist=["x"])
        self.bake = __import__(mod + "bake", fromlist=["x"])
        self.out = a.out or tempfile.mkdtemp(prefix="linepose-bench-")
        os.makedirs(self.out, exist_ok=True)
        self.truth = truth = json.load(open(os.path.join(SAMPLE, "truth.json")))
        self.rng = np.random.default_rng(a.seed)

        bpy.ops.wm.open_mainfile(filepath=os.path.join(SAMPLE, "building.blend"))
        self.scene = scene = bpy.context.scene
        self.obj = obj = bpy.data.objects[truth["object"]]
        occluders = [o for o in scene.objects if o.type == 'MESH']
        self.N = N = a.size
        self.T = self.load_rgb(os.path.join(SAMPLE, truth["texture"]), N)

        self.true_views = true_views(self.projection, SAMPLE, truth, prefix="true ")

        # --- per-texel world positions (Cycles POSITION bake) and the true visibility by ray casting
        self.bvh = make_sample.scene_bvh(occluders)
        self.islands = self.bake.uv_island_mask(obj, "UVMap", N)
        self.Pw = make_sample.texel_positions(scene, obj, N)
        print(f"sample: {obj.name}, {len(obj.data.polygons)} faces, bake {N}x{N}, "
              f"{int(self.islands.sum())} texels in UV islands; photos {', '.join(truth['cameras'])}", flush=True)

    def load_rgb(self, path, size=None):
        bpy, np = self.bpy, self.np
        img = bpy.data.images.load(path)
        if size is not None and tuple(img.size) != (size, size):
            img.scale(size, size)
        w, h = img.size
        px = np.empty(w * h * 4, np.float32)
        img.pixels.foreach_get(px)
        bpy.data.images.remove(img)
        return px.reshape(h, w, 4)[..., :3].astype(np.float64)

    def psnr(self, B, mask):
        if not mask.any():
            return float("nan")
        mse = float(self.np.mean((B[mask] - self.T[mask]) ** 2))
        return 10 * self.np.log10(1.0 / max(mse, 1e-12))

    def srgb(self, res):
        return self.np.round(self.bake.srgb_encode(res.linear.astype(self.np.float64)) * 255) / 255

    def do_bake(self, views, size, path, samples=1):
        opt = self.bake.BakeOptions(size=size, samples=samples)
        return self.bake.bake_photos(self.scene, self.obj, views, path, opt)

    # === 1. accuracy: solved vs true camera (photo 1) =====================================================
    def accuracy(self):
        """Section 1; returns the true camera's bake of photo 1, its sRGB texels and the true visibility
        (visible, hidden) of photo 1's texels, which the other sections use."""
        a, out = self.a, self.out
        tv = self.true_views["photo"]
        r_true = self.do_bake([tv], self.N, os.path.join(out, "true_camera.png"))
        B_true = self.srgb(r_true)
        V1, H1 = self.make_sample.texel_visibility(self.bvh, self.truth["cameras"]["photo"], self.Pw, self.islands)
        rows = [self.accuracy_trial(trial, r_true, B_true) for trial in range(a.trials if "1" in a.sections else 0)]
        diffs = [r.psnr_true - r.psnr_solved for r in rows] or [float("nan")]
        ml_diffs = [r.psnr_true - r.psnr_ml for r in rows] if a.ml_reference else []
        print("\n1. PSNR vs true texture, photo 1, texels covered by both bakes "
              f"(solve from {a.noise:g} px line noise):")
        print("   trial  pairs  rms_px  centre_err_m  PSNR_true_cam  PSNR_solved_cam  diff_dB"
              + ("  PSNR_ML_ref  diff_dB" if a.ml_reference else ""))
        for t, n, rms, pe, pt, ps, pm in rows:
            extra = f"  {pm:11.2f}  {pt - pm:7.3f}" if a.ml_reference else ""
            print(f"   {t:5d}  {n:5d}  {rms:6.3f}  {pe:12.4f}  {pt:13.2f}  {ps:15.2f}  {pt - ps:7.3f}{extra}")
        print(f"   PSNR on all covered texels: true camera {self.psnr(B_true, r_true.covered):.2f} dB "
              f"(coverage {100 * r_true.coverage:.1f} %)")
        mean_d = statistics.mean(diffs)
        print(f"   PSNR loss solved vs true camera: mean {mean_d:.3f} dB, median {statistics.median(diffs):.3f} dB, "
              f"max {max(diffs):.3f} dB (target: within 1 dB) -> {'PASS' if mean_d <= 1.0 else 'FAIL'}", flush=True)
        if ml_diffs:
            print(f"   reference, same pairs refined on the ML line cost: mean loss {statistics.mean(ml_diffs):.3f} "
                  f"dB, median {statistics.median(ml_diffs):.3f} dB, max {max(ml_diffs):.3f} dB", flush=True)
        return r_true, B_true, V1, H1

    def accuracy_trial(self, trial, r_true, B_true):
        """Pairs drawn from the model's edges with noise, solved, baked; a :class:`Trial`."""
        from mathutils import Matrix

        a, bpy, np, out, scene, headless = self.a, self.bpy, self.np, self.out, self.scene, self.headless
        c1 = self.truth["cameras"]["photo"]
        K = {k: c1["intrinsics"][k] for k in ("fx", "fy", "cx", "cy")}
        W, Hh = c1["intrinsics"]["width"], c1["intrinsics"]["height"]
        pairs = self.make_sample.make_pairs(self.obj, [self.obj, bpy.data.objects["GardenWall"]],
                                            Matrix(c1["matrix_world"]), K, W, Hh, self.rng, a.noise,
                                            world=a.world)
        doc = {"format": "linepose-pairs/1", "image": {"width": W, "height": Hh, "path": c1["photo"]},
               "intrinsics": K, "pairs": pairs}
        pj = os.path.join(out, f"pairs_noise_{trial}.json")
        with open(pj, "w") as f:
            json.dump(doc, f)
        scene.linepose.photos.clear()
        photo = headless.add_photo(scene, os.path.join(SAMPLE, c1["photo"]))
        headless.import_pairs(scene, photo, pj)
        res = headless.solve_photo(scene, photo)
        headless.create_or_update_camera(scene, photo)
        bpy.context.view_layer.update()
        pos_err = float(np.linalg.norm(np.array(res.camera_center) - np.array(c1["camera_center"])))
        r_s = self.do_bake([self.projection.view_from_photo(photo)], self.N, os.path.join(out, f"solved_{trial}.png"))
        B_s = self.srgb(r_s)
        both = r_s.covered & r_true.covered
        p_true, p_s = self.psnr(B_true, both), self.psnr(B_s, both)
        p_ml = float("nan")
        if a.ml_reference:
            # reference only: the same pairs refined on the ML cost of line pairs (distance of the drawn 2D
            # endpoints to the projected 3D line), to tell solver accuracy from projection accuracy
            Rm, tm = ml_refine(np, res.rotation, res.translation, res.intrinsics, doc["pairs"])
            photo.rotation = [float(v) for v in Rm.ravel()]
            photo.translation = [float(v) for v in tm]
            headless.create_or_update_camera(scene, photo)
            bpy.context.view_layer.update()
            r_m = self.do_bake([self.projection.view_from_photo(photo)], self.N, os.path.join(out, f"ml_{trial}.png"))
            p_ml = self.psnr(self.srgb(r_m), both)
        bpy.data.objects.remove(photo.camera)
        return Trial(trial, len(pairs), res.rms_px, pos_err, p_true, p_s, p_ml)

    # === 2. occlusion ===================================================================================
    def occlusion(self, r_true, V1, H1):
        facing_hidden = H1            # in frame but hidden by geometry or facing away
        painted = r_true.covered
        occl_share = float((painted & facing_hidden).sum()) / max(int(facing_hidden.sum()), 1)
        vis_share = float((painted & V1).sum()) / max(int(V1.sum()), 1)
        # baseline: UV Project modifier through the true camera, baked the same way
        base_share, base_cov = float("nan"), float("nan")
        if "2" in self.a.sections:
            base_share, base_cov = uv_project_baseline(self.bpy, self.np, self.scene, self.obj,
                                                       self.true_views["photo"], self.N, facing_hidden,
                                                       self.islands)
        print("\n2. occluded texels painted (photo 1, true camera; truth by ray casting):")
        print(f"   hidden texels: {int(facing_hidden.sum())} of {int(self.islands.sum())} in islands, "
              f"visible {int(V1.sum())}")
        print(f"   LinePose: {100 * occl_share:.3f} % of hidden texels painted (target <= 0.5 %) -> "
              f"{'PASS' if occl_share <= 0.005 else 'FAIL'}; {100 * vis_share:.2f} % of visible texels painted")
        print(f"   UV Project modifier (baseline): {100 * base_share:.2f} % of hidden texels painted, "
              f"coverage {100 * base_cov:.1f} %", flush=True)

    # === 3. two photos ==================================================================================
    def two_photos(self, r_true, B_true):
        a, out, psnr = self.a, self.out, self.psnr
        tv, tv2 = self.true_views["photo"], self.true_views["photo2"]
        r2 = self.do_bake([tv2], self.N, os.path.join(out, "photo2_true.png"))
        r12 = self.do_bake([tv, tv2], self.N, os.path.join(out, "both_true.png"))
        union = r_true.covered | r2.covered
        cov_equal = int((r12.covered ^ union).sum())
        seam = seam_band(self.np, r_true.covered, r2.covered, a.seam_px) & r12.covered
        B12 = self.srgb(r12)
        B2 = self.srgb(r2)
        print("\n3. two photos (true cameras):")
        print(f"   coverage: photo1 {100 * r_true.coverage:.2f} %, photo2 {100 * r2.coverage:.2f} %, union "
              f"{100 * union.sum() / self.islands.sum():.2f} %, blended {100 * r12.coverage:.2f} %; texels differing "
              f"from the union: {cov_equal} -> {'PASS' if cov_equal == 0 else 'FAIL'}")
        print(f"   PSNR: blended bake on all covered {psnr(B12, r12.covered):.2f} dB, on the seam band "
              f"({int(seam.sum())} texels, {a.seam_px} px) {psnr(B12, seam):.2f} dB; single photos on the same "
              f"band: photo1 {psnr(B_true, seam & r_true.covered):.2f} dB, photo2 {psnr(B2, seam & r2.covered):.2f} "
              "dB", flush=True)

    # === 4. speed =======================================================================================
    def speed(self):
        a, out = self.a, self.out
        S = a.speed_size
        t_lp, t_base, t_bake = [], [], []
        for _k in range(a.repeat if "4" in a.sections else 0):
            t = time.perf_counter()
            self.do_bake([self.true_views["photo"]], S, os.path.join(out, "speed.png"))
            t_lp.append(time.perf_counter() - t)
            total, bake_only = plain_emit_bake(self.bpy, self.scene, self.obj, S, os.path.join(out, "plain.png"))
            t_base.append(total)
            t_bake.append(bake_only)
        m_lp, m_base = (statistics.median(t_lp), statistics.median(t_base)) if t_lp else (float("nan"), 1.0)
        print(f"\n4. speed at {S}x{S}, one photo (median of {a.repeat}):")
        print(f"   LinePose projection + bake (depth map, texels, PNG): {m_lp:.2f} s "
              f"(runs: {', '.join(f'{x:.2f}' for x in t_lp)})")
        print(f"   plain Cycles EMIT bake of the same object + 8-bit PNG save: {m_base:.2f} s "
              f"(runs: {', '.join(f'{x:.2f}' for x in t_base)}); the bake operator alone: "
              f"{statistics.median(t_bake) if t_bake else float('nan'):.2f} s")
        best = min(t_lp) / min(t_base) if t_lp else float("nan")
        print(f"   ratio {m_lp / m_base:.2f}x of the medians, {best:.2f}x of the fastest runs (the CPU is shared: "
              f"the fastest run is the least disturbed) (target <= 1.5x) -> "
              f"{'PASS' if m_lp / m_base <= 1.5 else 'FAIL'}")

    # === 5. several photos =============================================================================
    def several_photos(self):
        """Section 5: today's blend, LinePose without and with leveling, on equal and altered exposures."""
        a, bake = self.a, self.bake
        gains = tuple(float(v) for v in a.gains.split(","))
        v1, v2 = self.true_views["photo"], self.true_views["photo2"]
        altered = self.projection.PhotoView(
            name=v2.name, camera=v2.camera,
            image=altered_photo(self.bpy, self.np, bake, v2, gains, os.path.join(self.out, "photo2_altered.png")))
        L_true = lab(self.np, bake.srgb_decode(self.T))
        rows = {}
        for which, views in (("equal", [v1, v2]), ("altered", [v1, altered])):
            for label, bake_fn in ((TODAY, self.today_blend), (OFF, self.linepose_bake), (NEW, self.linepose_bake)):
                rows[(label, which)] = bake_fn(views, label, which)
        print(f"\n5. several photos, one texture (true cameras, {self.N}x{self.N}; 'altered': photo2 "
              f"x({', '.join(map(str, gains))}) in linear RGB, saved as an 8-bit PNG):")
        print("   bake                            photos   seam_dE  truth  excess  pairs  PSNR_1gain  coverage_%"
              "  gains")
        res = {}
        for (label, which), (lin, covered, dom, lev) in rows.items():
            de_b, de_t, n_pairs = seam_delta_e(self.np, lab(self.np, lin), L_true, dom, covered & self.islands)
            p, _g = psnr_one_gain(self.np, bake, lin, self.T, covered)
            res[(label, which)] = (de_b - de_t, p, covered)
            g = lev.summary() if lev is not None and lev.photos[0].status != "off" else "-"
            print(f"   {label:31s} {which:8s} {de_b:7.3f} {de_t:6.3f} {de_b - de_t:7.3f} {n_pairs:6d}  {p:9.2f}  "
                  f"{100 * covered.sum() / self.islands.sum():9.2f}   {g}")
        self.several_verdicts(res)
        self.speed_several([v1, altered])

    def today_blend(self, views, _label, _which):
        """Today's blend: the Cycles bake of the live projection material, its dominant photo the one with the
        largest node-group Weight."""
        lin = cycles_blend(self.bpy, self.np, self.projection, self.scene, self.obj, views, self.N)
        w = cycles_blend(self.bpy, self.np, self.projection, self.scene, self.obj, views, self.N, with_weights=True)
        covered = self.islands & (lin[..., 0] < SENTINEL * 0.5)
        return lin, covered, self.np.where(covered, self.np.argmax(w, axis=0), -1), None

    def linepose_bake(self, views, label, which):
        bake = self.bake
        if label == OFF:
            plain = self.projection.ProjectionOptions(sharpness=1.0, handover=0.0)  # the live material's blend
            opt = bake.BakeOptions(size=self.N, projection=plain, leveling=bake.LevelOptions(enabled=False))
        else:
            opt = bake.BakeOptions(size=self.N, leveling=bake.LevelOptions(reference=views[0].name))
        r = bake.bake_photos(self.scene, self.obj, views, os.path.join(self.out, f"five_{which}_{label[:8]}.png"),
                             opt)
        return r.linear, r.covered, r.dominant, r.leveling

    def several_verdicts(self, res):
        ex_t, ex_n = res[(TODAY, "altered")][0], res[(NEW, "altered")][0]
        print(f"   seam dE excess, altered photos: {ex_n:.3f} vs today's blend {ex_t:.3f} "
              f"({100 * ex_n / ex_t:.0f} %; target <= 25 %) -> {'PASS' if ex_n <= 0.25 * ex_t else 'FAIL'}")
        p_alt, p_eq, p_eq_t = res[(NEW, "altered")][1], res[(NEW, "equal")][1], res[(TODAY, "equal")][1]
        print(f"   PSNR altered {p_alt:.2f} dB vs the equal-exposure bake {p_eq:.2f} dB: {p_alt - p_eq:+.2f} dB "
              f"(target within 0.5 dB) -> {'PASS' if p_alt >= p_eq - 0.5 else 'FAIL'}")
        cov_n, cov_t, cov_o = (res[(k, "equal")][2] for k in (NEW, TODAY, OFF))
        print(f"   equal exposures: PSNR {p_eq:.2f} dB vs today's blend {p_eq_t:.2f} dB ({p_eq - p_eq_t:+.2f} dB, "
              f"target >= -0.1) -> {'PASS' if p_eq >= p_eq_t - 0.1 else 'FAIL'}; coverage vs leveling off: "
              f"{int((cov_n ^ cov_o).sum())} texels differ -> {'PASS' if not (cov_n ^ cov_o).any() else 'FAIL'}; "
              f"vs the Cycles bake: {int((cov_n ^ cov_t).sum())} of {int(cov_t.sum())} differ (ties of the float32 "
              "shader at the depth / view-angle thresholds)", flush=True)

    def speed_several(self, views):
        a, S = self.a, self.a.speed_size
        t_new, t_base, t_today = [], [], []
        for _ in range(a.repeat):
            t = time.perf_counter()
            self.bake.bake_photos(self.scene, self.obj, views, os.path.join(self.out, "speed5.png"),
                                  self.bake.BakeOptions(size=S))
            t_new.append(time.perf_counter() - t)
            t_base.append(plain_emit_bake(self.bpy, self.scene, self.obj, S, os.path.join(self.out, "plain5.png"))[0])
            if len(t_today) < 2:
                t = time.perf_counter()
                cycles_blend(self.bpy, self.np, self.projection, self.scene, self.obj, views, S)
                t_today.append(time.perf_counter() - t)
        m_new, m_base = statistics.median(t_new), statistics.median(t_base)
        print(f"   speed at {S}x{S}, two photos (median of {a.repeat}): projection + leveling + bake + PNG "
              f"{m_new:.2f} s (runs: {', '.join(f'{x:.2f}' for x in t_new)}); plain EMIT bake + PNG {m_base:.2f} s "
              f"(runs: {', '.join(f'{x:.2f}' for x in t_base)}); today's Cycles blend of the two (bake only, "
              f"{len(t_today)} runs) {statistics.median(t_today):.2f} s")
        print(f"   ratio {m_new / m_base:.2f}x of the medians, {min(t_new) / min(t_base):.2f}x of the fastest runs "
              f"(target <= 2x) -> {'PASS' if m_new / m_base <= 2.0 else 'FAIL'}", flush=True)


TODAY, OFF, NEW = "today's blend (Cycles)", "LinePose, leveling off", "LinePose (leveling, selection)"


def true_views(projection, sample_dir, truth, prefix=""):
    """{camera name: PhotoView} of the sample's photos with their true cameras (added to the open scene)."""
    import bpy
    from mathutils import Matrix

    views = {}
    for name, c in truth["cameras"].items():
        cd = bpy.data.cameras.new(prefix + name)
        cd.lens, cd.sensor_width, cd.sensor_fit = c["lens_mm"], c["sensor_width_mm"], 'HORIZONTAL'
        cam = bpy.data.objects.new(prefix + name, cd)
        bpy.context.scene.collection.objects.link(cam)
        cam.matrix_world = Matrix(c["matrix_world"])
        img = bpy.data.images.load(os.path.join(sample_dir, c["photo"]))
        views[name] = projection.PhotoView(name=prefix + name, image=img, camera=cam)
    bpy.context.view_layer.update()
    return views


SENTINEL = 1000.0  # emitted by the Cycles bakes below where nothing is painted (colours are <= 1)


def altered_photo(bpy, np, bake, view, gains, path, value=None):
    """The view's photo times ``gains`` in linear RGB (or every pixel = the sRGB ``value``), written as an 8-bit
    sRGB PNG at ``path`` and loaded."""
    img = view.image
    w, h = img.size
    px = np.empty(w * h * 4, np.float32)
    img.pixels.foreach_get(px)
    px = px.reshape(h, w, 4)
    if value is None:
        px[..., :3] = bake.srgb_bytes(bake.srgb_decode(px[..., :3].astype(np.float64)) * np.asarray(gains)) / 255.0
    else:
        px[..., :3] = value
    px[..., 3] = 1.0
    out = bpy.data.images.new("altered " + view.name, w, h, alpha=False)
    out.pixels.foreach_set(px.ravel())
    out.filepath_raw = path
    out.file_format = 'PNG'
    out.save()
    bpy.data.images.remove(out)
    return bpy.data.images.load(path)


def cycles_blend(bpy, np, projection, scene, obj, views, size, with_weights=False):
    """Today's blend: a Cycles EMIT bake of the live projection material (SENTINEL where no photo sees the
    texel). Returns (size, size, 3) linear colours, or with ``with_weights`` (n, size, size) node-group weights."""
    import make_sample

    groups = projection.build_views(views)
    outs = []
    for k in (range(len(views)) if with_weights else [None]):
        def build(nt, sock, k=k):
            if k is None:
                color, unc = projection.blend_nodes(nt, groups)
                add = nt.nodes.new("ShaderNodeVectorMath")
                add.operation = 'MULTIPLY_ADD'
                nt.links.new(unc, add.inputs[0])
                add.inputs[1].default_value = (SENTINEL,) * 3
                nt.links.new(color, add.inputs[2])
                nt.links.new(add.outputs[0], sock)
            else:
                g = nt.nodes.new("ShaderNodeGroup")
                g.node_tree = groups[k]
                comb = nt.nodes.new("ShaderNodeCombineXYZ")
                nt.links.new(g.outputs["Weight"], comb.inputs[0])
                nt.links.new(comb.outputs[0], sock)
        mat = make_sample.emission_material("bench blend", build)
        img = bpy.data.images.new("bench blend", size, size, alpha=True, float_buffer=True)
        img.colorspace_settings.is_data = True
        img.generated_color = (SENTINEL, SENTINEL, SENTINEL, 0.0)
        make_sample.bake_into(scene, obj, mat, img, "EMIT", 16, "UVMap")
        px = np.empty(size * size * 4, np.float32)
        img.pixels.foreach_get(px)
        outs.append(px.reshape(size, size, 4)[..., :3].copy() if k is None else px.reshape(size, size, 4)[..., 0])
        bpy.data.materials.remove(mat)
        bpy.data.images.remove(img)
    for ng in groups:
        for n in ng.nodes:
            if getattr(n, "image", None) is not None and n.image.name.startswith(projection.DEPTH_PREFIX):
                bpy.data.images.remove(n.image)
        bpy.data.node_groups.remove(ng)
    return np.stack(outs) if with_weights else outs[0]


def lab(np, linear):
    """CIELAB (D65) of linear sRGB / Rec. 709 colours (..., 3)."""
    M = np.array([[0.4124564, 0.3575761, 0.1804375], [0.2126729, 0.7151522, 0.0721750],
                  [0.0193339, 0.1191920, 0.9503041]])
    xyz = np.asarray(linear, dtype=np.float64) @ M.T / np.array([0.95047, 1.0, 1.08883])
    f = np.where(xyz > (6 / 29) ** 3, np.cbrt(np.maximum(xyz, 0)), xyz / (3 * (6 / 29) ** 2) + 4 / 29)
    return np.stack([116 * f[..., 1] - 16, 500 * (f[..., 0] - f[..., 1]), 200 * (f[..., 1] - f[..., 2])], -1)


def seam_delta_e(np, L_bake, L_true, dominant, covered):
    """(mean ΔE76 of the bake, of the truth) over 4-neighbour texel pairs, both covered, whose dominant photos
    differ; and the number of pairs."""
    d_b, d_t = [], []
    for axis in (0, 1):
        a = [slice(None), slice(None)]
        b = [slice(None), slice(None)]
        a[axis], b[axis] = slice(0, -1), slice(1, None)
        a, b = tuple(a), tuple(b)
        m = covered[a] & covered[b] & (dominant[a] != dominant[b]) & (dominant[a] >= 0) & (dominant[b] >= 0)
        d_b.append(np.linalg.norm(L_bake[a][m] - L_bake[b][m], axis=-1))
        d_t.append(np.linalg.norm(L_true[a][m] - L_true[b][m], axis=-1))
    d_b, d_t = np.concatenate(d_b), np.concatenate(d_t)
    return float(d_b.mean()), float(d_t.mean()), len(d_b)


def psnr_one_gain(np, bake, linear, T, mask):
    """PSNR (sRGB codes in [0, 1]) of the bake against the true texture T after the per-channel gain that best
    maps the bake's linear colours onto T's (least squares), and that gain."""
    Tl = bake.srgb_decode(T[mask])
    B = linear[mask].astype(np.float64)
    g = np.sum(B * Tl, axis=0) / np.maximum(np.sum(B * B, axis=0), 1e-30)
    enc = np.round(bake.srgb_encode(B * g) * 255) / 255
    return 10 * np.log10(1.0 / max(float(np.mean((enc - T[mask]) ** 2)), 1e-12)), g


def ml_refine(np, R, t, K, pairs):
    """Pose refined (SciPy least squares) on the distances of the drawn 2D endpoints to the projected 3D line."""
    from scipy.optimize import least_squares
    from scipy.spatial.transform import Rotation

    L2 = np.array([p["image"] for p in pairs], float)
    L3 = np.array([p["world"] for p in pairs], float)

    def residuals(x):
        Rm = Rotation.from_rotvec(x[:3]).as_matrix()
        Xc = L3.reshape(-1, 3) @ Rm.T + x[3:]
        uv = np.stack([K.fx * Xc[:, 0] / Xc[:, 2] + K.cx, K.fy * Xc[:, 1] / Xc[:, 2] + K.cy], -1).reshape(-1, 2, 2)
        d = uv[:, 1] - uv[:, 0]
        n = np.stack([-d[:, 1], d[:, 0]], -1) / np.linalg.norm(d, axis=1)[:, None]
        return np.einsum("nk,nek->ne", n, L2 - uv[:, None, 0]).ravel()

    x0 = np.r_[Rotation.from_matrix(np.asarray(R)).as_rotvec(), np.asarray(t)]
    x = least_squares(residuals, x0, method="lm").x
    return Rotation.from_rotvec(x[:3]).as_matrix(), x[3:]


def seam_band(np, a, b, px):
    """Texels within ``px`` (chessboard) of the boundary of one coverage that lie inside the other's."""
    def boundary(m):
        p = np.pad(m, 1)
        inner = p[1:-1, 1:-1] & p[:-2, 1:-1] & p[2:, 1:-1] & p[1:-1, :-2] & p[1:-1, 2:]
        return m & ~inner

    def dilate(m, k):
        for _ in range(k):
            p = np.pad(m, 1)
            m = (p[1:-1, 1:-1] | p[:-2, 1:-1] | p[2:, 1:-1] | p[1:-1, :-2] | p[1:-1, 2:]
                 | p[:-2, :-2] | p[:-2, 2:] | p[2:, :-2] | p[2:, 2:])
        return m

    return (dilate(boundary(a) & b, px) | dilate(boundary(b) & a, px)) & a & b


def _emit_material(name, color_from):
    import make_sample

    return make_sample.emission_material(name, color_from)


def _run_emit_bake(scene, obj, mat, img, uv="UVMap", margin=16):
    import make_sample

    make_sample.bake_into(scene, obj, mat, img, "EMIT", margin, uv)


def plain_emit_bake(bpy, scene, obj, size, path):
    """A plain EMIT bake (the photo as emission through the UV map) at size² and saving it as an 8-bit PNG
    (Standard view transform, no dither: the same file LinePose writes). Returns (total s, bake-only s)."""
    img_photo = bpy.data.images.load(os.path.join(SAMPLE, "photo.jpg"), check_existing=True)

    def build(nt, sock):
        t = nt.nodes.new("ShaderNodeTexImage")
        t.image = img_photo
        nt.links.new(t.outputs["Color"], sock)

    mat = _emit_material("bench plain", build)
    vs, r = scene.view_settings, scene.render
    vs.view_transform, vs.look, vs.exposure, vs.gamma = 'Standard', 'None', 0.0, 1.0
    r.dither_intensity = 0.0
    r.image_settings.file_format, r.image_settings.color_mode, r.image_settings.color_depth = 'PNG', 'RGB', '8'
    t0 = time.perf_counter()
    img = bpy.data.images.new("bench plain", size, size, alpha=True, float_buffer=True)
    _run_emit_bake(scene, obj, mat, img)
    t1 = time.perf_counter()
    img.save_render(path, scene=scene)
    dt = time.perf_counter() - t0
    bpy.data.materials.remove(mat)
    bpy.data.images.remove(img)
    return dt, t1 - t0


def uv_project_baseline(bpy, np, scene, obj, view, size, hidden, islands):
    """Bake the photo through a UV Project modifier (true camera); returns (share of hidden texels painted,
    coverage of island texels)."""
    me = obj.data
    uvp = me.uv_layers.new(name="ProjUV")
    me.uv_layers.active = me.uv_layers["UVMap"]
    mod = obj.modifiers.new("bench UV project", 'UV_PROJECT')
    mod.uv_layer = "ProjUV"
    mod.projector_count = 1
    mod.projectors[0].object = view.camera
    w, h = view.size
    mod.aspect_x, mod.aspect_y = w / h, 1.0
    S = SENTINEL

    def build(nt, sock):
        uvn = nt.nodes.new("ShaderNodeUVMap")
        uvn.uv_map = "ProjUV"
        t = nt.nodes.new("ShaderNodeTexImage")
        t.image = view.image
        nt.links.new(uvn.outputs[0], t.inputs["Vector"])
        sep = nt.nodes.new("ShaderNodeSeparateXYZ")
        nt.links.new(uvn.outputs[0], sep.inputs[0])
        inside = None
        for i in range(2):
            for op, v in (("GREATER_THAN", 0.0), ("LESS_THAN", 1.0)):
                m = nt.nodes.new("ShaderNodeMath")
                m.operation = op
                nt.links.new(sep.outputs[i], m.inputs[0])
                m.inputs[1].default_value = v
                if inside is None:
                    inside = m.outputs[0]
                else:
                    mm = nt.nodes.new("ShaderNodeMath")
                    mm.operation = 'MULTIPLY'
                    nt.links.new(inside, mm.inputs[0])
                    nt.links.new(m.outputs[0], mm.inputs[1])
                    inside = mm.outputs[0]
        # colour = (photo - S) * inside + S
        sub = nt.nodes.new("ShaderNodeVectorMath")
        sub.operation = 'SUBTRACT'
        nt.links.new(t.outputs["Color"], sub.inputs[0])
        sub.inputs[1].default_value = (S, S, S)
        sc = nt.nodes.new("ShaderNodeVectorMath")
        sc.operation = 'SCALE'
        nt.links.new(sub.outputs[0], sc.inputs[0])
        nt.links.new(inside, sc.inputs["Scale"])
        add = nt.nodes.new("ShaderNodeVectorMath")
        add.operation = 'ADD'
        nt.links.new(sc.outputs[0], add.inputs[0])
        add.inputs[1].default_value = (S, S, S)
        nt.links.new(add.outputs[0], sock)

    mat = _emit_material("bench uvproject", build)
    img = bpy.data.images.new("bench uvproject", size, size, alpha=True, float_buffer=True)
    _run_emit_bake(scene, obj, mat, img, margin=0)
    px = np.empty(size * size * 4, np.float32)
    img.pixels.foreach_get(px)
    px = px.reshape(size, size, 4)
    painted = islands & (px[..., :3].max(-1) < S * 0.5)
    obj.modifiers.remove(mod)
    me.uv_layers.remove(uvp)
    bpy.data.materials.remove(mat)
    bpy.data.images.remove(img)
    share = float((painted & hidden).sum()) / max(int(hidden.sum()), 1)
    return share, float(painted.sum()) / max(int(islands.sum()), 1)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
