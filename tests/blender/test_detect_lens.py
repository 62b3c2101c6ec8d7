# SPDX-License-Identifier: GPL-3.0-or-later
"""Detect Lines and Auto Pairs on a photo with lens distortion, through the installed add-on (bpy wheel).

The photo is the sample's (a pinhole render, ``examples/sample/photo.jpg``) seen through a known lens (k1 = −0.15,
k2 = 0.02: barrel, 74 px at the corners): each output pixel takes the pinhole photo at its undistorted position
(``solver.distortion.undistort``, bilinear), then noise and a JPEG round trip. The hand pairs are 4 of the
shipped pairs mapped onto it (points along each shipped segment, distorted), in a ``linepose-pairs/2`` file
that carries the lens. Checked against the truth (the sample's camera, through the same lens):

- Detect Lines: the long curved edges come out as single detections whose samples lie on the true curve;
- Auto Pairs from the 4 pairs: at least 40 pairs, ≥ 97 % of them on their model edges, the camera close to the
  truth, every pair carrying its samples; the same run with the lens ignored is clearly worse; with the lens
  unknown and Estimate Distortion k1, auto pairs pins k1 down;
- a 2D line made from a detection (a click, a drag along it, Accept) carries its samples;
- the pinhole detector's output is unchanged by the lens path (no distortion: the same record bit for bit).
"""

import json
import os

import bpy
import detect_synthetic as syn
import numpy as np
import pytest

K1, K2 = -0.15, 0.02
KEEP = (64, 12, 7, 63)                                               # the 4 hand pairs of test_detect_workflow


@pytest.fixture(scope="module")
def hl(linepose):
    import importlib

    return importlib.import_module(linepose.__name__ + ".linepose_addon.headless")


@pytest.fixture(scope="module")
def lens(linepose):
    """The sample camera's intrinsics with the test's lens, and the solver's distortion module."""
    import importlib

    truth = json.load(open(os.path.join(os.path.dirname(__file__), "..", "..", "examples", "sample", "truth.json")))
    k = truth["cameras"]["photo"]["intrinsics"]
    K = linepose.solver.Intrinsics(k["width"], k["height"], k["fx"], k["fy"], k["cx"], k["cy"]).with_distortion(
        (K1, K2, 0.0))
    return K, importlib.import_module(linepose.__name__ + ".solver.distortion")


@pytest.fixture(scope="module")
def distorted_jpg(linepose, lens, tmp_path_factory):
    """Path of the sample photo through the lens (PNG of the degraded image: noise, JPEG round trip)."""
    from importlib import import_module

    colour = import_module(linepose.__name__ + ".linepose_addon.texture.colour")
    K, dist = lens
    src = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "sample", "photo.jpg")
    img = bpy.data.images.load(os.path.abspath(src))
    w, h = img.size
    a = np.empty(w * h * 4, dtype=np.float32)
    img.pixels.foreach_get(a)
    rgb = a.reshape(h, w, 4)[::-1, :, :3]                            # row 0 = top
    lin = syn.through_lens(colour.srgb_decode(rgb), lambda uv: dist.undistort(K, uv))
    out = colour.srgb_encode(np.clip(lin, 0.0, 1.0))
    out = out + np.random.default_rng(3).normal(0.0, 0.01, out.shape)
    out = syn.jpeg(np.clip(out, 0.0, 1.0), quality=85)
    path = str(tmp_path_factory.mktemp("lens") / "photo_lens.png")
    im = bpy.data.images.new("photo_lens", w, h)
    px = np.concatenate([out[::-1], np.ones((h, w, 1))], axis=2).astype(np.float32)
    im.pixels.foreach_set(px.ravel())
    im.filepath_raw = path
    im.file_format = 'PNG'
    im.save()
    bpy.data.images.remove(im)
    bpy.data.images.remove(img)
    return path


def _pairs_file(sample, K, dist, out, keep=KEEP, lens_known=True):
    """A pairs file of the distorted photo with the shipped pairs ``keep``: each 2D line as 3 points along the
    shipped segment, distorted (``lens_known``: the file's intrinsics carry the lens; otherwise the lens is
    ignored: the lines are the chords between the distorted ends, the intrinsics pinhole)."""
    d = json.load(open(os.path.join(sample, "photo_pairs.json")))
    pairs = []
    for i in keep:
        a, b = np.array(d["pairs"][i]["image"], dtype=float)
        s = np.linspace(0.0, 1.0, 3)[:, None]
        pts = dist.distort(K, a + s * (b - a))
        pairs.append({"image": (pts if lens_known else pts[[0, -1]]).tolist(), "world": d["pairs"][i]["world"]})
    intr = dict(d["intrinsics"])
    if lens_known:
        intr["distortion"] = {"model": "polynomial", "k1": K1, "k2": K2, "k3": 0.0}
    doc = {"format": "linepose-pairs/2", "image": {"width": 1280, "height": 960, "path": os.path.basename(out)},
           "intrinsics": intr, "pairs": pairs}
    path = os.path.join(sample, "lens_pairs.json")
    json.dump(doc, open(path, "w"))
    return path


def _photo(hl, sample, distorted_jpg, lens, keep=KEEP, lens_known=True):
    K, dist = lens
    scene = bpy.context.scene
    photo = hl.add_photo(scene, distorted_jpg)
    hl.import_pairs(scene, photo, _pairs_file(sample, K, dist, distorted_jpg, keep, lens_known))
    for ln in photo.lines_3d:
        ln.source = "Building"
    return scene, photo


class Truth:
    """The sample's true camera through the test's lens: the distance of photo points from a 3D line's curve."""

    def __init__(self, sample, linepose, K):
        from importlib import import_module

        cam = json.load(open(os.path.join(sample, "truth.json")))["cameras"]["photo"]
        self.R, self.t = np.array(cam["rotation"]), np.array(cam["translation"])
        self.C = np.array(cam["camera_center"])
        self.K = K
        self.project = import_module(linepose.__name__ + ".solver.geometry").project_points

    def curve(self, w1, w2, n=600, extend=0.05) -> np.ndarray:
        s = np.linspace(-extend, 1.0 + extend, n)[:, None]
        A, B = np.asarray(w1, dtype=float), np.asarray(w2, dtype=float)
        return self.project(self.R, self.t, self.K, A + s * (B - A))

    def distances(self, pts, w1, w2) -> np.ndarray:
        """(M,) distance (px) of the photo points (M, 2) from the true curve of the 3D line w1-w2."""
        return _curve_distance(self.curve(w1, w2), pts)

    def sagitta(self, w1, w2) -> float:
        """How far (px) the true curve bows from its chord."""
        c = self.curve(w1, w2, extend=0.0)
        u = (c[-1] - c[0]) / np.linalg.norm(c[-1] - c[0])
        return float(np.abs((c - c[0]) @ np.array([-u[1], u[0]])).max())


def _pair_lines(photo):
    l2 = {ln.uid: ln for ln in photo.lines_2d}
    l3 = {ln.uid: ln for ln in photo.lines_3d}
    return [(l2[p.line_2d_uid], l3[p.line_3d_uid]) for p in photo.pairs]


def _samples(linepose, line):
    from importlib import import_module

    return import_module(linepose.__name__ + ".linepose_addon.core.pairs").line_samples(line)


def _seen_model_edges(linepose, scene, photo, truth):
    """The pieces (P, 2, 3) world of the model's candidate edges that the true camera sees (depth test)."""
    from importlib import import_module

    sug = import_module(linepose.__name__ + ".linepose_addon.core.suggestion")
    vis = import_module(linepose.__name__ + ".linepose_addon.detect.visibility")
    model = sug.load_model(scene, photo, ["Building"])
    Kp = truth.K.with_distortion((0.0, 0.0, 0.0))
    V = vis.visible_pieces(model.lines, truth.R, truth.t, Kp, vis.depth_map(model.triangles, truth.R, truth.t, Kp))
    A, B = model.lines[V.line, 0], model.lines[V.line, 1]
    return np.stack([A + V.s0[:, None] * (B - A), A + V.s1[:, None] * (B - A)], axis=1)


def test_detections_follow_the_curved_edges(hl, sample, distorted_jpg, lens, linepose):
    """On the distorted sample: every seen model edge's longest detection has samples on the true curve (RMS),
    the detections are stored with their samples, and the long edges the lens bends are found in longer pieces
    than with the lens ignored (where the straightness test cuts them)."""
    from importlib import import_module

    seg = import_module(linepose.__name__ + ".linepose_addon.detect.segments")
    scene, photo = _photo(hl, sample, distorted_jpg, lens)
    truth = Truth(sample, linepose, lens[0])
    D = hl.detect_lines(photo)
    assert D.lens is not None and len(photo.detections) == len(D)
    assert all(len(d.samples) >= 3 for d in photo.detections)
    stored = [np.array([tuple(q.co) for q in d.samples]) for d in photo.detections]
    assert all(np.allclose(S, seg.detection_samples(D, i), atol=1e-3) for i, S in enumerate(stored))
    edges = _seen_model_edges(linepose, scene, photo, truth)
    curves = [truth.curve(w1, w2, extend=0.0) for w1, w2 in edges]
    hl.set_lens(photo, (0.0,))
    Dn = hl.detect_lines(photo, store=False)
    rms, bent = [], []
    for c in curves:
        span = float(np.hypot(*(c[-1] - c[0])))
        if span < 60:
            continue
        length, S = _longest_on(D, lambda i: seg.detection_samples(D, i), c)
        if S is not None:
            rms.append(float(np.sqrt(np.mean(_curve_distance(c, S) ** 2))))
        u = (c[-1] - c[0]) / span
        if span >= 250 and np.abs((c - c[0]) @ np.array([-u[1], u[0]])).max() >= 1.5:
            bent.append((length, _longest_on(Dn, lambda i: seg.detection_samples(Dn, i), c)[0]))
    bent = np.array(bent)
    print(f"\nlens detect: {len(D)} segments in {D.seconds:.2f} s; on {len(rms)} seen model edges the longest "
          f"detection's samples lie {np.median(rms):.3f} px RMS (median; 90th percentile {np.percentile(rms, 90):.3f})"
          f" from the true curve; the {len(bent)} long edges the lens bends are found in pieces of "
          f"{bent[:, 0].sum():.0f} px in all with the lens known, {bent[:, 1].sum():.0f} px with it ignored")
    assert len(rms) >= 25 and np.median(rms) <= 0.3
    assert len(bent) >= 4 and bent[:, 0].sum() >= 1.2 * bent[:, 1].sum()


def _auto(hl, sample, distorted_jpg, lens, linepose, lens_known):
    scene, photo = _photo(hl, sample, distorted_jpg, lens, lens_known=lens_known)
    hl.solve_photo(scene, photo)
    out = hl.auto_pairs(scene, photo, rounds=4)
    truth = Truth(sample, linepose, lens[0])
    pairs = _pair_lines(photo)[4:]
    off = np.array([truth.distances(_samples(linepose, l2), l3.p1, l3.p2).max() for l2, l3 in pairs])
    dC = float(np.linalg.norm(out.result.camera_center - truth.C))
    print(f"\nauto_pairs, lens {'known' if lens_known else 'ignored'}: {out.added} pairs added in {out.rounds} rounds "
          f"({', '.join(f'{s:.2f}' for s in out.seconds)} s), {np.mean(off <= 1.5):.1%} on their model edges "
          f"(within 1.5 px of the true curve), camera {dC * 1000:.1f} mm off, RMS {out.result.rms_px:.3f} px")
    return photo, out, off, dC


def test_auto_pairs_on_the_distorted_photo(hl, sample, distorted_jpg, lens, linepose):
    photo, out, off, dC = _auto(hl, sample, distorted_jpg, lens, linepose, True)
    assert out.added >= 40
    assert np.mean(off <= 1.5) >= 0.97
    assert dC < 0.02
    lines = [l2 for l2, _l3 in _pair_lines(photo)[4:]]
    assert all(len(_samples(linepose, ln)) >= 3 for ln in lines)   # every pair measured along its curve
    assert tuple(out.result.intrinsics.distortion) == pytest.approx((K1, K2, 0.0))


def test_auto_pairs_with_the_lens_ignored_is_worse(hl, sample, distorted_jpg, lens, linepose):
    _photo_, out, off, dC = _auto(hl, sample, distorted_jpg, lens, linepose, False)
    good = out.added >= 40 and np.mean(off <= 1.5) >= 0.97 and dC < 0.02
    assert not good
    assert dC > 0.05 or np.mean(off <= 1.5) < 0.9


def test_estimate_distortion_with_auto_pairs(hl, sample, distorted_jpg, lens, linepose):
    """The lens unknown (k = 0) and Estimate Distortion k1: the 4 hand pairs give a first k1, the detections
    follow it, and auto pairs' final solve pins k1 down (the truth's k2 = 0.02 is left out of a k1 fit)."""
    scene, photo = _photo(hl, sample, distorted_jpg, lens)
    truth = Truth(sample, linepose, lens[0])
    hl.set_lens(photo, (0.0,), estimate="k1")
    first = hl.solve_photo(scene, photo).intrinsics.distortion[0]
    out = hl.auto_pairs(scene, photo, rounds=4)
    pairs = _pair_lines(photo)[4:]
    off = np.array([truth.distances(_samples(linepose, l2), l3.p1, l3.p2).max() for l2, l3 in pairs])
    k1, sk1 = out.result.intrinsics.distortion[0], out.result.std["distortion"][0]
    dC = float(np.linalg.norm(out.result.camera_center - truth.C))
    print(f"\nestimate k1: {first:.4f} from the 4 hand pairs; after auto_pairs ({out.added} pairs, "
          f"{np.mean(off <= 1.5):.1%} on their model edges) k1 = {k1:.4f} ± {sk1:.4f} (truth {K1}, with k2 = {K2}), "
          f"camera {dC * 1000:.1f} mm off")
    assert out.added >= 40 and np.mean(off <= 1.5) >= 0.97
    assert abs(k1 - K1) < 0.01 and dC < 0.03


def test_lines_from_detections_carry_their_samples(hl, sample, distorted_jpg, lens, linepose):
    scene, photo = _photo(hl, sample, distorted_jpg, lens)
    hl.solve_photo(scene, photo)
    hl.detect_lines(photo)
    k = max(range(len(photo.detections)), key=lambda i: np.hypot(*(np.subtract(photo.detections[i].p2,
                                                                              photo.detections[i].p1))))
    d = photo.detections[k]
    S = np.array([tuple(q.co) for q in d.samples])
    # a click on the curve's middle sample (off the chord between the ends) finds it
    mid = S[len(S) // 2]
    assert hl.detection_at(photo, tuple(mid), 2.0) == k
    line = photo.lines_2d.add()
    hl.line_from_detection(photo, k, line=line)
    assert np.allclose(_samples(linepose, line), S, atol=1e-3)
    # a drag along part of it: the drawn extent kept, the ends on the curve, the samples between them
    a, b = S[2], S[-3]
    assert hl.detection_along(photo, tuple(a), tuple(b), 2.0) == k
    part = photo.lines_2d.add()
    hl.line_from_detection(photo, k, tuple(a), tuple(b), line=part)
    P = _samples(linepose, part)
    assert np.allclose(P[0], a, atol=0.3) and np.allclose(P[-1], b, atol=0.3) and len(P) == len(S) - 4
    # Accept: a suggestion becomes a pair whose 2D line carries its detection's samples
    n = len(hl.suggest_pairs(scene, photo))
    assert n > 10
    s = photo.suggestions[0]
    want = np.array([tuple(q.co) for q in photo.detections[s.detection].samples])
    hl.accept_suggestions(photo, [0])
    assert np.allclose(_samples(linepose, photo.lines_2d[-1]), want, atol=1e-3)


def _curve_distance(curve: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """(M,) distance (px) of points (M, 2) from the polyline ``curve`` (C, 2)."""
    a, d = curve[:-1], np.diff(curve, axis=0)
    q = np.asarray(pts, dtype=float)[:, None, :]
    s = np.clip(np.einsum("ijk,jk->ij", q - a, d) / np.maximum(np.einsum("jk,jk->j", d, d), 1e-12), 0, 1)
    return np.hypot(*(a + s[..., None] * d - q).transpose(2, 0, 1)).min(axis=1)


def _longest_on(R, samples, curve) -> tuple[float, np.ndarray | None]:
    """(length, samples) of the longest detection of ``R`` whose samples all lie within 1.5 px of ``curve``."""
    ends = _curve_distance(curve, np.concatenate([R.p1, R.p2])).reshape(2, -1).max(axis=0)
    near = np.nonzero((ends <= 1.5) & (R.length >= 20))[0]
    on = [(float(R.length[i]), samples(i)) for i in near if _curve_distance(curve, samples(i)).max() <= 1.5]
    return max(on, key=lambda x: x[0]) if on else (0.0, None)


def _synthetic_edges(seg, dist, K, seed: int) -> dict:
    """{lens known: [(share of the edge its longest detection covers, RMS of that detection's samples from the
    truth, bow px)] of each edge} of a ``lines_through_lens`` image through ``K`` (noise, JPEG), detected with
    the lens known (True) and ignored (False); only False for a pinhole ``K``."""
    img, lines = syn.lines_through_lens(seed, 640, 480, lambda uv: dist.undistort(K, uv), ss=2)
    img = syn.jpeg(np.clip(img + np.random.default_rng(seed).normal(0.0, 0.01, img.shape), 0, 1), 85)
    return {lk: _edges_found(seg, dist, K, lines, seg.detect_segments(img, lens=K if lk else None))
            for lk in ((True, False) if K.has_distortion else (False,))}


def _edges_found(seg, dist, K, lines, D) -> list:
    out = []
    for a, b in lines:
        c = dist.distort(K, a + np.linspace(0.0, 1.0, 4000)[:, None] * (b - a))
        c = c[(c[:, 0] > 0) & (c[:, 0] < 640) & (c[:, 1] > 0) & (c[:, 1] < 480)]
        span = float(np.hypot(*(c[-1] - c[0])))
        u = (c[-1] - c[0]) / span
        bow = float(np.abs((c - c[0]) @ np.array([-u[1], u[0]])).max())
        length, S = _longest_on(D, lambda i: seg.detection_samples(D, i), c)
        rms = float(np.sqrt(np.mean(_curve_distance(c, S) ** 2))) if S is not None else np.nan
        out.append((length / span, rms, bow))
    return out


def test_long_curved_edges_are_single_detections(linepose, lens):
    """Synthetic: straight world edges across the frame, rendered through the lens (several px of bow), then
    noise and JPEG. With the lens known most come out as one detection whose samples lie on the true curve;
    with the lens ignored they break into pieces. (The same edges on a pinhole image are printed beside: where
    an edge still breaks, it is mostly where another crosses it, with the lens or without.)"""
    from importlib import import_module

    seg = import_module(linepose.__name__ + ".linepose_addon.detect.segments")
    _K, dist = lens
    K = linepose.solver.Intrinsics(640, 480, 480.0).with_distortion((K1, K2, 0.0))
    P = linepose.solver.Intrinsics(640, 480, 480.0)
    runs = [_synthetic_edges(seg, dist, K, seed) for seed in range(4)]
    known, ignored = (np.array([r for run in runs for r in run[lk]]) for lk in (True, False))
    pinhole = np.array([r for seed in range(4) for r in _synthetic_edges(seg, dist, P, seed)[False]])
    print(f"\nlens synthetic: {len(known)} edges across the frame, bowed by up to {known[:, 2].max():.1f} px (median "
          f"{np.median(known[:, 2]):.1f}); its longest detection covers >= 80 % of an edge for "
          f"{np.mean(known[:, 0] >= 0.8):.0%} of them with the lens known, {np.mean(ignored[:, 0] >= 0.8):.0%} with "
          f"it ignored, {np.mean(pinhole[:, 0] >= 0.8):.0%} on the same edges without a lens (median cover "
          f"{np.median(known[:, 0]):.0%} / {np.median(ignored[:, 0]):.0%} / {np.median(pinhole[:, 0]):.0%}); "
          f"samples' RMS from the true curve: median {np.nanmedian(known[:, 1]):.3f} px, largest "
          f"{np.nanmax(known[:, 1]):.3f} px")
    assert np.median(known[:, 0]) >= 0.9 and np.median(ignored[:, 0]) < 0.6
    assert np.mean(known[:, 0] >= 0.8) >= 0.5 and np.mean(ignored[:, 0] >= 0.8) <= 0.1
    assert np.nanmedian(known[:, 1]) <= 0.3 and np.nanmax(known[:, 1]) <= 0.5


def test_pinhole_detection_unchanged_by_the_lens_path(linepose):
    """With no distortion (None or zero coefficients) the detector's record is the pinhole one, bit for bit."""
    from importlib import import_module

    seg = import_module(linepose.__name__ + ".linepose_addon.detect.segments")
    img, _edges = syn.scene(seed=4, w=320, h=240, clutter=0.1, noise=0.01, quality=85)
    a = seg.detect_segments(img)
    b = seg.detect_segments(img, lens=linepose.solver.Intrinsics(320, 240, 300.0))
    for f in ("p1", "p2", "strength", "contrast", "length", "rms_px", "points", "offsets"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
    assert a.lens is None and b.lens is None


def test_pinhole_frame_holds_the_undistorted_photo(linepose, lens):
    """Matching projects the model in a pinhole frame grown to the whole undistorted photo (barrel: it shows more
    than its pinhole frame); a pinhole or pincushion photo keeps its own frame."""
    from importlib import import_module

    L = import_module(linepose.__name__ + ".linepose_addon.detect.lens")
    K, dist = lens
    Kf, off = L.pinhole_frame(K)
    s = np.linspace(0.0, 1.0, 200)[:, None]
    border = np.concatenate([s * [K.width, 0.0], s * [K.width, 0.0] + [0.0, K.height], s * [0.0, K.height],
                             s * [0.0, K.height] + [K.width, 0.0]])
    u = dist.undistort(K, border) + off
    assert (u >= -1e-9).all() and (u <= [Kf.width + 1e-9, Kf.height + 1e-9]).all()
    assert off.min() > 40 and not Kf.has_distortion and (Kf.fx, Kf.cx - off[0]) == (K.fx, K.cx)
    P = K.with_distortion((0.0, 0.0, 0.0))
    assert L.pinhole_frame(P)[0] == P and not L.pinhole_frame(P)[1].any()
    pin = K.with_distortion((0.1, 0.0, 0.0))
    assert L.pinhole_frame(pin)[0] == P and not L.pinhole_frame(pin)[1].any()
