# SPDX-License-Identifier: GPL-3.0-or-later
"""Benchmark of Detect Lines and Suggest Pairs on the shipped sample (issue 12's targets), printed as a table.

With the ``bpy`` wheel (Python 3.11)::

    python examples/bench_pairs.py [--seeds 6] [--from-repo]

For each sample photo (examples/sample/photo.jpg, photo2.jpg), through the add-on's headless functions:

- **detect**: ``headless.detect_lines`` on the 1280×960 photo (seconds, segments found);
- **reference**: the camera solved from all the shipped pairs (65 / 70) and its σ;
- **hand 4**: the camera from 4 of the shipped pairs only (a baseline: what the user's clicks alone give);
- **naive**: from the hand-4 camera, every seen model edge takes the nearest parallel segment (no gates from the
  pose's uncertainty, no ambiguity test, one segment per edge), then one robust solve (a baseline);
- **auto 4**: ``headless.auto_pairs`` from the 4 hand pairs;
- **rough**: ``headless.auto_pairs`` from a camera object placed 5° (random axis) and 10 % of the distance to the
  building (random direction) off the truth, no pairs at all, ``--seeds`` cameras per photo;
- **lens 4** / **lens off**: the photo seen through a known lens (k1 = −0.15, k2 = 0.02: each pixel takes the
  photo at its undistorted position, bilinear, then noise and a JPEG round trip; ``tests/blender/
  detect_synthetic.py``), its 4 hand pairs mapped onto it (3 points along each, distorted), then Detect and
  ``headless.auto_pairs``: with the lens known (in the pairs file), and with it ignored (pinhole intrinsics,
  the hand lines the chords between the distorted ends; a baseline). A pair is correct when all its points lie
  within 1.5 px of the true curve of its 3D line (the truth's camera through the lens).

For each: accepted pairs, the share that is correct (a pair is correct when its 2D segment lies on the true
projection of its 3D line: both ends within 1.5 px, overlapping it), rounds, seconds per round, and the camera
against the reference (largest |Δ| over position and ω φ κ, in units of the reference's σ) and against the
truth (same units). The 4 hand pairs are chosen from the shipped pairs (the longest, then the farthest from the
chosen ones in position and direction).
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import os
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SAMPLE = os.path.join(HERE, "sample")
_spec = importlib.util.spec_from_file_location("addon_session", os.path.join(HERE, "addon_session.py"))
addon_session = sys.modules[_spec.name] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(addon_session)

PHOTOS = ("photo", "photo2")
TOL_PX = 1.5
LENS = (-0.15, 0.02, 0.0)
_syn_spec = importlib.util.spec_from_file_location(
    "detect_synthetic", os.path.join(HERE, "..", "tests", "blender", "detect_synthetic.py"))


def pick_hand_pairs(L2: np.ndarray, k: int = 4) -> list[int]:
    """k well-spread pairs: the longest 2D line, then each time the one farthest from the chosen ones
    (midpoint distance times (0.3 + |sin| of the angle to the nearest chosen direction) times √length)."""
    mid = L2.mean(axis=1)
    d = L2[:, 1] - L2[:, 0]
    ang = np.arctan2(d[:, 1], d[:, 0])
    ln = np.hypot(d[:, 0], d[:, 1])
    chosen = [int(np.argmax(ln))]
    while len(chosen) < k:
        dm = np.min([np.hypot(*(mid - mid[c]).T) for c in chosen], axis=0)
        da = np.min([np.abs(np.sin(ang - ang[c])) for c in chosen], axis=0)
        score = dm * (0.3 + da) * np.sqrt(ln)
        score[chosen] = -1.0
        chosen.append(int(np.argmax(score)))
    return chosen


class Truth:
    """The sample's true camera of one photo, and the correctness test of a pair."""

    def __init__(self, cam: dict, Intrinsics, project):
        self.R = np.array(cam["rotation"], dtype=float)
        self.t = np.array(cam["translation"], dtype=float)
        self.C = np.array(cam["camera_center"], dtype=float)
        k = cam["intrinsics"]
        self.K = Intrinsics(k["width"], k["height"], k["fx"], k["fy"], k["cx"], k["cy"])
        self.project = project

    def correct(self, p1, p2, w1, w2) -> bool:
        (a, b), _ = self.project(self.R, self.t, self.K, np.array([w1, w2], dtype=float))
        d = b - a
        L = float(np.hypot(*d))
        if L < 1e-9:
            return False
        u = d / L
        n = np.array([-u[1], u[0]])
        seg = np.array([p1, p2], dtype=float)
        if np.abs((seg - a) @ n).max() > TOL_PX:
            return False
        s = np.sort((seg - a) @ u)
        # the 3D line of a pair may be the piece under the segment: compare with the line, allow its extent
        return s[1] - s[0] > 0 and (min(s[1], L + 2) - max(s[0], -2)) >= 0.5 * (s[1] - s[0])


def camera_delta(R, C, ref, opk_from_rotation) -> np.ndarray:
    """(6,) (C − C_ref, opk − opk_ref) in units of the reference's σ."""
    sp, sa = ref.std["position_m"], ref.std["angles_deg"]
    dC = (np.asarray(C) - ref.camera_center) / sp
    da = np.degrees(opk_from_rotation(np.asarray(R).T) - opk_from_rotation(ref.rotation.T)) / sa
    return np.concatenate([dC, da])


class LensTruth:
    """Whether a pair's 2D points all lie within TOL_PX of the true curve of its 3D line (the truth's camera
    through the lens ``K``)."""

    def __init__(self, truth: Truth, K, project_points):
        self.truth, self.K, self.project = truth, K, project_points

    def __call__(self, pts, line_3d) -> bool:
        A, B = np.array(line_3d.p1, dtype=float), np.array(line_3d.p2, dtype=float)
        c = self.project(self.truth.R, self.truth.t, self.K, A + np.linspace(-0.05, 1.05, 600)[:, None] * (B - A))
        a, d = c[:-1], np.diff(c, axis=0)
        q = np.asarray(pts, dtype=float)[:, None, :]
        s = np.clip(np.einsum("ijk,jk->ij", q - a, d) / np.maximum(np.einsum("jk,jk->j", d, d), 1e-12), 0, 1)
        return bool(np.hypot(*(a + s[..., None] * d - q).transpose(2, 0, 1)).min(axis=1).max() <= TOL_PX)


class Bench:
    def __init__(self, module, seeds: int):
        name = module.__name__
        self.hl = importlib.import_module(name + ".linepose_addon.headless")
        self.sug = importlib.import_module(name + ".linepose_addon.core.suggestion")
        self.vis = importlib.import_module(name + ".linepose_addon.detect.visibility")
        self.camera = importlib.import_module(name + ".linepose_addon.camera")
        solver = importlib.import_module(name + ".solver")
        self.geometry = importlib.import_module(name + ".solver.geometry")
        self.distortion = importlib.import_module(name + ".solver.distortion")
        self.pairs = importlib.import_module(name + ".linepose_addon.core.pairs")
        self.solve_pose, self.Intrinsics = solver.solve_pose, solver.Intrinsics
        self.truth = json.load(open(os.path.join(SAMPLE, "truth.json")))
        self.seeds = seeds
        self.rows = []

    # --- set-up ---------------------------------------------------------------------------------------

    def fresh(self, name: str, keep=None):
        """Open the sample scene, add the photo, import its pairs (keep: only these pairs' lines)."""
        import bpy

        bpy.ops.wm.open_mainfile(filepath=os.path.join(SAMPLE, "building.blend"))
        scene = bpy.context.scene
        photo = self.hl.add_photo(scene, os.path.join(SAMPLE, name + ".jpg"))
        self.hl.import_pairs(scene, photo, os.path.join(SAMPLE, name + "_pairs.json"))
        for ln in photo.lines_3d:
            ln.source = "Building"
        if keep is not None:
            uids = [(p.line_2d_uid, p.line_3d_uid) for p in photo.pairs]
            for i, (u2, u3) in enumerate(uids):
                if i not in keep:
                    self.hl.remove_line_2d(photo, u2)
                    self.hl.remove_line_3d(photo, u3)
        return scene, photo

    def pairs_of(self, photo):
        l2 = {ln.uid: ln for ln in photo.lines_2d}
        l3 = {ln.uid: ln for ln in photo.lines_3d}
        return [(tuple(l2[p.line_2d_uid].p1), tuple(l2[p.line_2d_uid].p2), tuple(l3[p.line_3d_uid].p1),
                 tuple(l3[p.line_3d_uid].p2)) for p in photo.pairs if p.enabled]

    def row(self, photo_name, what, photo, res, truth, ref, n_hand, rounds="", seconds=(), cpu=(), ok=None):
        pairs = self.pairs_of(photo)[n_hand:]
        ok = [truth.correct(*p) for p in pairs] if ok is None else ok[n_hand:]
        inl = np.asarray(res.inliers, dtype=bool)[n_hand:] if res is not None else np.zeros(0, bool)
        used = [o for o, i in zip(ok, inl) if i] if len(inl) == len(ok) else ok
        d_ref = camera_delta(res.rotation, res.camera_center, ref, self.geometry.opk_from_rotation)
        d_tru = camera_delta(res.rotation, res.camera_center, ref, self.geometry.opk_from_rotation) - \
            camera_delta(truth.R, truth.C, ref, self.geometry.opk_from_rotation)
        self.rows.append(dict(photo=photo_name, what=what, pairs=len(used),
                              correct=float(np.mean(used)) if used else 0.0, rounds=rounds,
                              seconds=max(seconds) if len(seconds) else 0.0, cpu=max(cpu) if len(cpu) else 0.0,
                              ref=float(np.abs(d_ref).max()), truth=float(np.abs(d_tru).max())))

    # --- scenarios ------------------------------------------------------------------------------------

    def reference(self, name):
        scene, photo = self.fresh(name)
        res = self.hl.solve_photo(scene, photo)
        truth = Truth(self.truth["cameras"][name], self.Intrinsics, self.vis.project)
        d = camera_delta(truth.R, truth.C, res, self.geometry.opk_from_rotation)
        print(f"{name}: reference from {len(res.inliers)} shipped pairs, RMS {res.rms_px:.3f} px; the truth is "
              f"{np.abs(d).max():.2f} σ from it (largest of x y z ω φ κ: {np.round(d, 2).tolist()})", flush=True)
        return res, truth

    def detect(self, name):
        scene, photo = self.fresh(name, keep=[])
        t0 = time.perf_counter()
        D = self.hl.detect_lines(photo)
        dt = time.perf_counter() - t0
        print(f"{name}: detect_lines {len(D)} segments in {dt:.3f} s ({D.seconds:.3f} s in the detector), "
              f"{photo.image.size[0]}x{photo.image.size[1]}", flush=True)
        return dt

    def hand(self, name, truth, ref):
        scene, photo0 = self.fresh(name)
        _, L2, _ = self.hl.enabled_pairs(photo0)
        keep = pick_hand_pairs(L2)
        scene, photo = self.fresh(name, keep=keep)
        res = self.hl.solve_photo(scene, photo)
        self.row(name, "hand 4", photo, res, truth, ref, 4)
        return keep

    def naive(self, name, keep, truth, ref):
        """Nearest parallel segment (within 10 px, 4°) for every seen model edge, then one robust solve."""
        scene, photo = self.fresh(name, keep=keep)
        self.hl.solve_photo(scene, photo)
        K = self.hl.photo_intrinsics(photo)
        D = self.hl.detect_lines(photo)
        model = self.sug.load_model(scene, photo)
        R = np.array(photo.rotation, dtype=float).reshape(3, 3)
        t = np.array(photo.translation, dtype=float)
        V = self.vis.visible_pieces(model.lines, R, t, K, self.vis.depth_map(model.triangles, R, t, K))
        t1 = time.perf_counter()
        for k in range(len(V)):
            u = (V.q2[k] - V.q1[k]) / max(V.length[k], 1e-9)
            n = np.array([-u[1], u[0]])
            us = (D.p2 - D.p1) / np.maximum(D.length, 1e-9)[:, None]
            dist = np.maximum(np.abs((D.p1 - V.q1[k]) @ n), np.abs((D.p2 - V.q1[k]) @ n))
            along = ((0.5 * (D.p1 + D.p2) - V.q1[k]) @ u)
            ok = (np.abs(us @ u) >= np.cos(np.radians(4.0))) & (dist <= 10.0) & (along >= 0) & \
                (along <= V.length[k]) & (D.length >= 15)
            if ok.any():
                j = int(np.argmin(np.where(ok, dist, np.inf)))
                A, B = model.lines[V.line[k]]
                self.sug._add_pair(photo, D.p1[j], D.p2[j], A, B, "Building")
        res = self.hl.solve_photo(scene, photo)
        self.row(name, "naive", photo, res, truth, ref, 4, 1, [time.perf_counter() - t1])

    def auto(self, name, keep, truth, ref):
        scene, photo = self.fresh(name, keep=keep)
        self.hl.solve_photo(scene, photo)
        self.hl.detect_lines(photo)
        out = self.hl.auto_pairs(scene, photo, rounds=4)
        self.row(name, "auto 4", photo, out.result, truth, ref, 4, out.rounds, out.seconds, out.cpu_seconds)

    def rough(self, name, truth, ref, seed):
        import bpy
        from mathutils import Matrix

        rng = np.random.default_rng(seed)
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        so3 = self.geometry.so3_exp
        R = so3(np.radians(5.0) * axis) @ truth.R
        target = np.array(self.truth["object_matrix_world"])[:3, 3] + np.array([0.0, 0.0, 3.0])
        d = rng.normal(size=3)
        C = truth.C + 0.1 * np.linalg.norm(target - truth.C) * d / np.linalg.norm(d)
        scene, photo = self.fresh(name, keep=[])
        cam = bpy.data.objects.new("Rough", bpy.data.cameras.new("Rough"))
        scene.collection.objects.link(cam)
        cam.matrix_world = Matrix(self.camera.pose_to_blender_matrix_world(R, -R @ C))
        photo.camera = cam
        self.hl.detect_lines(photo)
        try:
            out = self.hl.auto_pairs(scene, photo, rounds=3, objects=["Building"], from_camera=True)
        except (self.hl.LinePoseError, self.hl.SolverError) as exc:
            print(f"{name}: rough seed {seed}: {exc}", flush=True)
            self.rows.append(dict(photo=name, what=f"rough {seed}", pairs=0, correct=0.0, rounds=0, seconds=0.0,
                                  cpu=0.0, ref=float("inf"), truth=float("inf")))
            return
        self.row(name, f"rough {seed}", photo, out.result, truth, ref, 0, out.rounds, out.seconds,
                 out.cpu_seconds)

    def distorted(self, name, tmp):
        """Path of the photo through the lens ``LENS`` (PNG), and the lens's intrinsics."""
        import bpy

        syn = importlib.util.module_from_spec(_syn_spec)
        _syn_spec.loader.exec_module(syn)
        colour = importlib.import_module(self.hl.__name__.rsplit(".", 1)[0] + ".texture.colour")
        k = self.truth["cameras"][name]["intrinsics"]
        K = self.Intrinsics(k["width"], k["height"], k["fx"], k["fy"], k["cx"], k["cy"]).with_distortion(LENS)
        img = bpy.data.images.load(os.path.join(SAMPLE, name + ".jpg"))
        w, h = img.size
        a = np.empty(w * h * 4, dtype=np.float32)
        img.pixels.foreach_get(a)
        lin = syn.through_lens(colour.srgb_decode(a.reshape(h, w, 4)[::-1, :, :3]),
                               lambda uv: self.distortion.undistort(K, uv))
        out = colour.srgb_encode(np.clip(lin, 0.0, 1.0)) + np.random.default_rng(3).normal(0.0, 0.01, lin.shape)
        out = syn.jpeg(np.clip(out, 0.0, 1.0), quality=85)
        path = os.path.join(tmp, name + "_lens.png")
        im = bpy.data.images.new(name + "_lens", w, h)
        im.pixels.foreach_set(np.concatenate([out[::-1], np.ones((h, w, 1))], axis=2).astype(np.float32).ravel())
        im.filepath_raw, im.file_format = path, 'PNG'
        im.save()
        return path, K

    def lens(self, name, keep, truth, ref, image, K, known: bool):
        """auto_pairs on the distorted photo from the 4 hand pairs mapped onto it (lens known or ignored)."""
        import bpy

        d = json.load(open(os.path.join(SAMPLE, name + "_pairs.json")))
        pairs = []
        for i in keep:
            a, b = np.array(d["pairs"][i]["image"], dtype=float)
            pts = self.distortion.distort(K, a + np.linspace(0.0, 1.0, 3)[:, None] * (b - a))
            pairs.append({"image": (pts if known else pts[[0, -1]]).tolist(), "world": d["pairs"][i]["world"]})
        intr = dict(d["intrinsics"])
        if known:
            intr["distortion"] = {"model": "polynomial", "k1": LENS[0], "k2": LENS[1], "k3": LENS[2]}
        path = os.path.join(os.path.dirname(image), name + "_lens_pairs.json")
        json.dump({"format": "linepose-pairs/2", "image": {"width": K.width, "height": K.height,
                                                           "path": os.path.basename(image)},
                   "intrinsics": intr, "pairs": pairs}, open(path, "w"))
        bpy.ops.wm.open_mainfile(filepath=os.path.join(SAMPLE, "building.blend"))
        scene = bpy.context.scene
        photo = self.hl.add_photo(scene, image)
        self.hl.import_pairs(scene, photo, path)
        for ln in photo.lines_3d:
            ln.source = "Building"
        self.hl.solve_photo(scene, photo)
        t0 = time.perf_counter()
        D = self.hl.detect_lines(photo)
        dt = time.perf_counter() - t0
        out = self.hl.auto_pairs(scene, photo, rounds=4)
        curve_ok = LensTruth(truth, K, self.geometry.project_points)
        l2 = {ln.uid: ln for ln in photo.lines_2d}
        l3 = {ln.uid: ln for ln in photo.lines_3d}
        ok = [curve_ok(self.pairs.line_samples(l2[p.line_2d_uid]), l3[p.line_3d_uid]) for p in photo.pairs
              if p.enabled]
        what = "lens 4" if known else "lens off"
        print(f"{name}: {what}: detect_lines {len(D)} segments in {dt:.3f} s on the distorted photo", flush=True)
        self.row(name, what, photo, out.result, truth, ref, 4, out.rounds, out.seconds, out.cpu_seconds, ok)

    # --- report ---------------------------------------------------------------------------------------

    def report(self):
        print()
        print(f"{'photo':8} {'run':9} {'pairs':>5} {'correct':>8} {'rounds':>6} {'s/round':>8} {'cpu s':>6} "
              f"{'Δ ref (σ)':>10} {'Δ truth (σ)':>12}")
        for r in self.rows:
            print(f"{r['photo']:8} {r['what']:9} {r['pairs']:5d} {100 * r['correct']:7.1f}% {str(r['rounds']):>6} "
                  f"{r['seconds']:8.3f} {r.get('cpu', 0.0):6.3f} {r['ref']:10.2f} {r['truth']:12.2f}")
        print()
        for what in ("auto 4", "rough", "lens 4", "lens off"):
            rs = [r for r in self.rows if r["what"].startswith(what)]
            good = [r for r in rs if r["pairs"] >= 40 and r["correct"] >= 0.97
                    and (r["ref"] <= 1.0 or r["truth"] <= 1.0) and (what != "rough" or r["rounds"] <= 3)]
            slow = max((r["seconds"] for r in rs), default=0.0)
            slow_cpu = max((r.get("cpu", 0.0) for r in rs), default=0.0)
            print(f"{what}: {len(good)}/{len(rs)} runs with >= 40 pairs, >= 97 % correct, camera within 1 σ of the "
                  f"reference (or of the truth){', <= 3 rounds' if what == 'rough' else ''}; slowest round "
                  f"{slow:.3f} s (CPU time {slow_cpu:.3f} s)")


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=6, help="rough cameras per photo")
    p.add_argument("--from-repo", action="store_true", help="register the add-on from this source tree")
    a = p.parse_args(argv[1:])
    addon_session.isolated_user_dirs()
    with addon_session.AddonSession(from_repo=a.from_repo, prog="bench_pairs") as session, \
            tempfile.TemporaryDirectory() as tmp:
        b = Bench(session.module, a.seeds)
        for name in PHOTOS:
            ref, truth = b.reference(name)
            b.detect(name)
            keep = b.hand(name, truth, ref)
            b.naive(name, keep, truth, ref)
            b.auto(name, keep, truth, ref)
            for seed in range(a.seeds):
                b.rough(name, truth, ref, seed)
            image, K = b.distorted(name, tmp)
            for known in (True, False):
                b.lens(name, keep, truth, ref, image, K, known)
        b.report()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
