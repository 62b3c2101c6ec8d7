"""Edge snapping (linepose_addon/snapping/): accuracy on anti-aliased renders with known edges.

The pure modules are loaded from their files (they import no bpy); the bpy Image reader (image_pixels.py) is
checked with the bpy wheel (pixel rows bottom-first in Blender -> top-first here).
Run with -s to see the measured RMS figure.
"""

import importlib
import pathlib
import sys
import types

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _load_pure(module):
    """``linepose_addon.<module>`` and the pure modules it imports (the snapping package, bow.py, image_pixels.py),
    from their files, under a package of their own whose __init__ never runs (so no bpy)."""
    name = "linepose_pure_under_test"
    if name not in sys.modules:
        pkg = types.ModuleType(name)
        pkg.__path__ = [str(ROOT / "linepose_addon")]
        sys.modules[name] = pkg
    return importlib.import_module(f"{name}.{module}")


snapping = _load_pure("snapping")
image_pixels = _load_pure("image_pixels")


def render_polygons(w, h, polys, ss=8, bg=0.15, noise=0.01, seed=0):
    """Anti-aliased render of filled convex polygons (ss x ss supersampling, box filter) + Gaussian noise.

    polys: list of (verts (K, 2) pixel coords, top-left origin / y down, value 0..1). Returns (h, w), row 0 = top.
    """
    ys = (np.arange(h * ss) + 0.5) / ss
    xs = (np.arange(w * ss) + 0.5) / ss
    X, Y = np.meshgrid(xs, ys)
    img = np.full(X.shape, bg)
    for verts, val in polys:
        v = np.asarray(verts, dtype=float)
        k = len(v)
        area = 0.5 * sum(v[i, 0] * v[(i + 1) % k, 1] - v[(i + 1) % k, 0] * v[i, 1] for i in range(k))
        inside = np.ones(X.shape, bool)
        for i in range(k):
            a, b = v[i], v[(i + 1) % k]
            cr = (b[0] - a[0]) * (Y - a[1]) - (b[1] - a[1]) * (X - a[0])
            inside &= (cr >= 0) if area > 0 else (cr <= 0)
        img[inside] = val
    img = img.reshape(h, ss, w, ss).mean(axis=(1, 3))
    return img + np.random.default_rng(seed).normal(0.0, noise, img.shape)


def _scene(seed=1):
    rng = np.random.default_rng(seed)
    polys = []
    for k in range(3):
        c = np.array([110.0 + 210.0 * k, 240.0]) + rng.normal(0, 8, 2)
        nv = 5 + k
        ang = rng.uniform(0, 2 * np.pi) + np.arange(nv) * 2 * np.pi / nv + rng.uniform(-0.15, 0.15, nv)
        rad = rng.uniform(70, 90, nv)
        polys.append((c + np.stack([np.cos(ang) * rad, np.sin(ang) * rad], 1), rng.uniform(0.45, 0.9)))
    return render_polygons(640, 480, polys, seed=seed), polys


def _snap_errors(img, polys, rng, max_off=4.0, trials=8):
    errs, n_total, n_snapped = [], 0, 0
    for verts, _ in polys:
        k = len(verts)
        for i in range(k):
            a, b = verts[i], verts[(i + 1) % k]
            length = np.hypot(*(b - a))
            d = (b - a) / length
            n = np.array([-d[1], d[0]])
            for _ in range(trials):
                e = rng.uniform(-max_off, max_off, 2)
                q1 = a + 0.15 * (b - a) + e[0] * n
                q2 = a + 0.85 * (b - a) + e[1] * n
                r = snapping.refine_segment(img, q1, q2)
                n_total += 1
                if r.snapped:
                    n_snapped += 1
                    for p in (r.p1, r.p2, 0.5 * (r.p1 + r.p2)):
                        errs.append((p - a) @ n)
    return np.array(errs), n_snapped, n_total


def test_snap_accuracy_within_03px_rms():
    img, polys = _scene(seed=1)
    errs, n_snapped, n_total = _snap_errors(img, polys, np.random.default_rng(7))
    rms = float(np.sqrt(np.mean(errs ** 2)))
    print(f"\nsnapping: {n_snapped}/{n_total} segments snapped (drawn up to 4 px off), "
          f"RMS distance from the true edge {rms:.3f} px, max {np.abs(errs).max():.3f} px")
    assert n_snapped >= 0.9 * n_total
    assert rms <= 0.3


def test_drawn_error_is_actually_reduced():
    img, polys = _scene(seed=2)
    verts = polys[0][0]
    a, b = verts[0], verts[1]
    d = (b - a) / np.hypot(*(b - a))
    n = np.array([-d[1], d[0]])
    q1, q2 = a + 0.2 * (b - a) + 3.5 * n, a + 0.8 * (b - a) - 2.5 * n
    r = snapping.refine_segment(img, q1, q2)
    assert r.snapped, r.reason
    assert abs((r.p1 - a) @ n) < 0.3 and abs((r.p2 - a) @ n) < 0.3
    # the user's extent is kept: endpoints move only perpendicular (within the drawn tilt)
    assert abs((r.p1 - q1) @ d) < 0.5 and abs((r.p2 - q2) @ d) < 0.5


def test_axis_aligned_edges_subpixel():
    img = render_polygons(200, 200, [(np.array([[50.3, 40.0], [150.3, 40.0], [150.3, 160.7], [50.3, 160.7]]),
                                      0.8)])
    r = snapping.refine_segment(img, (54.0, 60.0), (46.0, 140.0))
    assert r.snapped, r.reason
    assert abs(r.p1[0] - 50.3) < 0.15 and abs(r.p2[0] - 50.3) < 0.15
    r = snapping.refine_segment(img, (80.0, 163.9), (120.0, 157.0))
    assert r.snapped, r.reason
    assert abs(r.p1[1] - 160.7) < 0.15 and abs(r.p2[1] - 160.7) < 0.15


def test_no_edge_keeps_segment_as_drawn():
    flat = np.full((100, 100), 0.5) + np.random.default_rng(3).normal(0, 0.01, (100, 100))
    r = snapping.refine_segment(flat, (10.0, 10.0), (90.0, 80.0))
    assert not r.snapped
    assert np.allclose(r.p1, (10, 10)) and np.allclose(r.p2, (90, 80))
    assert "edge" in r.reason


def test_edge_beyond_search_band_is_not_taken():
    img = render_polygons(120, 120, [(np.array([[60.0, 0.0], [120.0, 0.0], [120.0, 120.0], [60.0, 120.0]]), 0.9)])
    r = snapping.refine_segment(img, (48.0, 20.0), (48.0, 100.0), search_px=6.0)   # 12 px away
    assert not r.snapped
    assert np.allclose(r.p1, (48, 20))


def test_strongest_of_two_parallel_edges():
    # a faint step at x=40 and a strong one at x=44: a segment drawn at 42 goes to the strong one
    w = h = 100
    x = np.arange(w) + 0.5
    row = 0.1 + 0.1 * (x > 40.0) + 0.6 * (x > 44.0)
    img = np.tile(row, (h, 1))
    r = snapping.refine_segment(img, (42.0, 10.0), (42.0, 90.0))
    assert r.snapped, r.reason
    assert abs(r.p1[0] - 44.0) < 0.2


def test_near_edge_preferred_and_ambiguous_kept():
    # two equally strong steps at x = 40 and x = 46
    w = h = 100
    x = np.arange(w) + 0.5
    row = 0.1 + 0.4 * (x > 40.0) + 0.4 * (x > 46.0)
    img = np.tile(row, (h, 1))
    r = snapping.refine_segment(img, (41.2, 10.0), (41.0, 90.0))
    assert r.snapped, r.reason
    assert abs(r.p1[0] - 40.0) < 0.2 and abs(r.p2[0] - 40.0) < 0.2
    r = snapping.refine_segment(img, (44.8, 10.0), (45.0, 90.0))
    assert r.snapped and abs(r.p1[0] - 46.0) < 0.2
    r = snapping.refine_segment(img, (43.0, 10.0), (43.0, 90.0))     # half-way: cannot tell which one
    assert not r.snapped and "ambiguous" in r.reason
    assert np.allclose(r.p1, (43.0, 10.0))


def test_short_or_outside_segment_unchanged():
    img, _ = _scene(seed=1)
    assert not snapping.refine_segment(img, (10, 10), (12, 11)).snapped
    assert not snapping.refine_segment(img, (-50, -50), (-20, -60)).snapped
    with pytest.raises(ValueError):
        snapping.refine_segment(np.zeros(16), (0, 0), (3, 3))


def test_blender_pixels_rows_are_flipped():
    w, h = 6, 4
    top_first = np.zeros((h, w, 4), np.float32)
    top_first[0, :, :3] = (1.0, 0.5, 0.25)        # the top row is coloured
    top_first[..., 3] = 1.0
    blender_order = top_first[::-1].ravel()       # Blender stores the bottom row first
    a = image_pixels.array_from_pixels(blender_order, w, h, 4)
    assert a.shape == (h, w, 3)
    assert np.allclose(a[0], (1.0, 0.5, 0.25)) and np.allclose(a[1:], 0.0)


def test_colour_edge_of_equal_brightness():
    # red | green of (nearly) the same luminance: no gray edge, but a colour edge at x = 50.4
    w = h = 100
    x = np.arange(w) + 0.5
    left = np.clip(50.4 - (x - 0.5), 0.0, 1.0)          # area coverage of the left colour per pixel
    red, green = np.array([0.7152, 0.0, 0.0]), np.array([0.0, 0.2126, 0.0])
    row = left[:, None] * red + (1 - left[:, None]) * green
    img = np.tile(row, (h, 1, 1))
    r = snapping.refine_segment(img, (53.0, 10.0), (48.0, 90.0))
    assert r.snapped, r.reason
    assert abs(r.p1[0] - 50.4) < 0.1 and abs(r.p2[0] - 50.4) < 0.1


def _render_cube(bpy, path, w=480, h=360):
    """Cycles render (16 spp, emission colours, default 1.5 px Blackman-Harris filter) of a rotated cube;
    returns the visible edges projected through the camera: list of (2, 2) pixel arrays."""
    from mathutils import Vector

    bpy.ops.wm.read_homefile(use_empty=True)
    sc = bpy.context.scene
    sc.render.engine = 'CYCLES'
    sc.cycles.device = 'CPU'
    sc.cycles.samples = 16
    sc.cycles.use_denoising = False
    sc.render.resolution_x, sc.render.resolution_y, sc.render.resolution_percentage = w, h, 100
    sc.view_settings.view_transform = 'Standard'
    world = bpy.data.worlds.new("W")
    sc.world = world
    if bpy.app.version < (5, 0, 0):
        world.use_nodes = True
    world.node_tree.nodes["Background"].inputs[0].default_value = (0.5, 0.55, 0.6, 1)
    me = bpy.data.meshes.new("cube")
    v = [(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    me.from_pydata(v, [], faces)
    me.update()
    ob = bpy.data.objects.new("cube", me)
    sc.collection.objects.link(ob)
    ob.rotation_euler = (0.3, 0.2, 0.7)
    ob.location = (0.1, -0.2, 0.0)
    cols = [(0.9, 0.2, 0.1), (0.1, 0.7, 0.2), (0.15, 0.25, 0.9), (0.9, 0.8, 0.1), (0.8, 0.2, 0.8), (0.1, 0.8, 0.8)]
    for i, c in enumerate(cols):
        m = bpy.data.materials.new(f"m{i}")
        if bpy.app.version < (5, 0, 0):
            m.use_nodes = True
        nt = m.node_tree
        nt.nodes.clear()
        e = nt.nodes.new("ShaderNodeEmission")
        o = nt.nodes.new("ShaderNodeOutputMaterial")
        e.inputs[0].default_value = (*c, 1)
        nt.links.new(e.outputs[0], o.inputs[0])
        me.materials.append(m)
    for i, poly in enumerate(me.polygons):
        poly.material_index = i
    cam_d = bpy.data.cameras.new("cam")
    cam_d.lens, cam_d.sensor_width, cam_d.sensor_fit = 35.0, 36.0, 'HORIZONTAL'
    cam = bpy.data.objects.new("cam", cam_d)
    sc.collection.objects.link(cam)
    sc.camera = cam
    cam.location = (4.5, -4.0, 3.0)
    cam.rotation_euler = (Vector((0, 0, 0)) - cam.location).to_track_quat('-Z', 'Y').to_euler()
    bpy.context.view_layer.update()
    sc.render.filepath = path
    sc.render.image_settings.file_format = 'PNG'
    bpy.ops.render.render(write_still=True)

    f = cam_d.lens / cam_d.sensor_width * w
    m_wc = np.array(cam.matrix_world.inverted())
    flip = np.diag([1.0, -1.0, -1.0])              # Blender camera (-Z forward, Y up) -> CV (z forward, y down)
    R, t = flip @ m_wc[:3, :3], flip @ m_wc[:3, 3]
    P = np.array([ob.matrix_world @ Vector(x) for x in v])
    C = -R.T @ t
    edges = {}
    for fi, fc in enumerate(faces):
        nrm = np.array(ob.matrix_world.to_3x3() @ me.polygons[fi].normal)
        visible = nrm @ (C - P[list(fc)].mean(0)) > 0
        for k in range(4):
            edges.setdefault(tuple(sorted((fc[k], fc[(k + 1) % 4]))), []).append(visible)

    def proj(X):
        Xc = X @ R.T + t
        return np.stack([f * Xc[:, 0] / Xc[:, 2] + w / 2, f * Xc[:, 1] / Xc[:, 2] + h / 2], 1)

    return [proj(P[[a, b]]) for (a, b), vis in edges.items() if any(vis)]


def test_snap_accuracy_on_cycles_render(tmp_path):
    bpy = pytest.importorskip("bpy")
    path = str(tmp_path / "cube.png")
    segs = _render_cube(bpy, path)
    assert len(segs) >= 6
    im = bpy.data.images.load(path)
    try:
        image_pixels.clear_cache()
        img = image_pixels.image_array(im)
        rng = np.random.default_rng(3)
        errs, n_snapped, n_total = [], 0, 0
        for a, b in segs:
            d = (b - a) / np.hypot(*(b - a))
            n = np.array([-d[1], d[0]])
            for _ in range(20):
                e = rng.uniform(-4.0, 4.0, 2)
                r = snapping.refine_segment(img, a + 0.15 * (b - a) + e[0] * n, a + 0.85 * (b - a) + e[1] * n)
                n_total += 1
                if r.snapped:
                    n_snapped += 1
                    errs += [(p - a) @ n for p in (r.p1, r.p2, 0.5 * (r.p1 + r.p2))]
        errs = np.array(errs)
        rms = float(np.sqrt(np.mean(errs ** 2)))
        print(f"\nsnapping on a Cycles render: {n_snapped}/{n_total} segments drawn up to 4 px off snapped, "
              f"RMS distance from the true edge {rms:.3f} px, max {np.abs(errs).max():.3f} px")
        assert n_snapped >= 0.9 * n_total
        assert rms <= 0.3
    finally:
        bpy.data.images.remove(im)
        image_pixels.clear_cache()
        bpy.ops.wm.read_homefile(use_empty=True)


def test_bpy_image_wrapper_orientation():
    bpy = pytest.importorskip("bpy")
    w, h = 160, 120
    img = render_polygons(w, h, [(np.array([[0.0, 0.0], [160.0, 0.0], [160.0, 30.4], [0.0, 30.4]]), 0.9)])
    rgba = np.ones((h, w, 4), np.float32)
    rgba[..., :3] = img[..., None]
    im = bpy.data.images.new("snap_test", w, h, alpha=True, float_buffer=True)
    try:
        im.pixels.foreach_set(rgba[::-1].ravel())
        image_pixels.clear_cache()
        a = image_pixels.image_array(im)
        assert a.shape == (h, w, 3)
        assert np.allclose(a[..., 1], img, atol=1e-4)
        assert image_pixels.image_array(im) is a           # cached
        r = snapping.snap_on_image(im, (20.0, 33.0), (140.0, 28.0))
        assert r.snapped, r.reason
        assert abs(r.p1[1] - 30.4) < 0.15 and abs(r.p2[1] - 30.4) < 0.15
    finally:
        bpy.data.images.remove(im)
        image_pixels.clear_cache()


def test_snapping_on_the_sample_photos():
    """On the shipped sample photos (Cycles renders of a textured building, examples/sample/), segments drawn
    around the true edges (the visible pieces of the pairs files, true camera from truth.json) end up closer
    to the true edges after snapping than as drawn. The brick and window texture has many edges parallel to
    the model's, so not every segment snaps, and some snap to a neighbour: the figure is printed."""
    bpy = pytest.importorskip("bpy")
    import json

    from solver import Intrinsics
    from solver.geometry import project_points

    sample = ROOT / "examples" / "sample"
    truth = json.loads((sample / "truth.json").read_text())["cameras"]
    report = []
    for name in ("photo", "photo2"):
        cam = truth[name]
        ki = cam["intrinsics"]
        K = Intrinsics(width=ki["width"], height=ki["height"], fx=ki["fx"], fy=ki["fy"], cx=ki["cx"], cy=ki["cy"])
        R, t = np.array(cam["rotation"]), np.array(cam["translation"])
        pairs = json.loads((sample / cam["pairs"]).read_text())["pairs"]
        im = bpy.data.images.load(str(sample / cam["photo"]))
        try:
            image_pixels.clear_cache()
            img = image_pixels.image_array(im)
            for off in (1.5, 4.0):
                rng = np.random.default_rng(11)
                drawn, final, n_snapped = [], [], 0
                for pr in pairs:
                    a, b = project_points(R, t, K, np.array(pr["world"], dtype=float))
                    d = (b - a) / np.hypot(*(b - a))
                    n = np.array([-d[1], d[0]])
                    i1, i2 = np.array(pr["image"], dtype=float)
                    A, B = a + ((i1 - a) @ d) * d, a + ((i2 - a) @ d) * d
                    for _ in range(5):
                        e = rng.uniform(-off, off, 2)
                        r = snapping.refine_segment(img, A + e[0] * n, B + e[1] * n)
                        n_snapped += r.snapped
                        drawn += list(e)
                        final += [(p - a) @ n for p in (r.p1, r.p2)]
                rms_d = float(np.sqrt(np.mean(np.square(drawn))))
                rms_f = float(np.sqrt(np.mean(np.square(final))))
                report.append(f"{name} drawn ±{off:g} px: RMS {rms_d:.2f} -> {rms_f:.2f} px "
                              f"({n_snapped}/{len(final) // 2} snapped)")
                assert rms_f < rms_d, report[-1]
        finally:
            bpy.data.images.remove(im)
            image_pixels.clear_cache()
    print("\nsnapping on the sample photos: " + "; ".join(report))
