# SPDX-License-Identifier: GPL-3.0-or-later
"""The pure-NumPy parts of Detect Lines and Suggest Pairs (linepose_addon/detect/), loaded through the installed
extension like Blender loads them.

- the detector against synthetic photos with known edges (anti-aliased, noisy, blurred, JPEG, cluttered):
  ≤ 0.3 px RMS from the true edges, most of their length found; a speed figure (printed, not asserted);
- connected components against a breadth-first search; the candidate model edges of simple meshes;
- visibility (depth test) of lines behind an occluder; matching with parallel distractors;
- the rough-camera alignment (rotation from vanishing points, translation from three lines) on exact data;
- the modules import nothing but NumPy (and each other, the solver, the rasteriser and edge chaining).

Run with -s to see the figures.
"""

import ast
import importlib
import inspect
import time

import detect_synthetic
import numpy as np
import pytest

_MODULES = ("edges", "components", "segments", "records", "linking", "fitting", "splitting", "merging", "ranking",
            "samples", "lines3d", "visibility", "matching", "grow", "align", "align_options", "nelder_mead",
            "vanishing", "translation", "lens")


@pytest.fixture(scope="module")
def det(linepose):
    name = linepose.__name__ + ".linepose_addon.detect."
    return {m: importlib.import_module(name + m)
            for m in _MODULES}


def _errors(D, edges, min_len=20.0):
    """(perpendicular errors of the detections' ends on the true edges they lie along, covered share of the
    true edges' length)."""
    errs, covered, total = [], 0.0, 0.0
    for a, b in edges:
        L = float(np.hypot(*(b - a)))
        if L < min_len:
            continue
        d = (b - a) / L
        n = np.array([-d[1], d[0]])
        total += L
        e1, e2 = (D.p1 - a) @ n, (D.p2 - a) @ n
        t1, t2 = (D.p1 - a) @ d, (D.p2 - a) @ d
        ok = (np.abs(e1) < 1.5) & (np.abs(e2) < 1.5) & (np.minimum(t1, t2) > -2) & (np.maximum(t1, t2) < L + 2)
        cov = np.zeros(int(L) + 1, dtype=bool)
        for k in np.nonzero(ok)[0]:
            errs += [e1[k], e2[k]]
            lo, hi = sorted((t1[k], t2[k]))
            cov[max(0, int(lo)):max(0, int(hi))] = True
        covered += cov.sum()
    return np.array(errs), covered / max(total, 1e-9)


CASES = {
    "clean": {},
    "noise": {"noise": 0.02},
    "blur": {"blur_px": 1.0, "noise": 0.01},
    "jpeg": {"quality": 75},
    "cluttered": {"clutter": 0.25, "blur_px": 0.8, "noise": 0.02, "quality": 80},
}


@pytest.mark.parametrize("case", list(CASES))
def test_detector_accuracy(det, case):
    errs, cov = [], []
    for seed in range(4):
        img, edges = detect_synthetic.scene(seed, **CASES[case])
        e, c = _errors(det["segments"].detect_segments(img), edges)
        errs.append(e)
        cov.append(c)
    e = np.concatenate(errs)
    rms = float(np.sqrt(np.mean(e ** 2)))
    print(f"\ndetector, {case}: RMS {rms:.3f} px over {len(e)} ends, {100 * np.mean(cov):.0f} % of the true edges' "
          f"length found")
    assert rms <= 0.3
    assert np.mean(cov) >= (0.5 if case == "cluttered" else 0.75)


def test_detector_speed_figure(det):
    img, _ = detect_synthetic.scene(3, w=1280, h=960, n_polys=30, ss=2, clutter=0.2, noise=0.01)
    det["segments"].detect_segments(img)
    t0 = time.perf_counter()
    D = det["segments"].detect_segments(img)
    print(f"\ndetector: 1280x960 in {time.perf_counter() - t0:.3f} s ({len(D)} segments)")
    assert len(D) > 50


def _run(steps):
    fractions = []
    while True:
        try:
            fractions.append(next(steps))
        except StopIteration as stop:
            return stop.value, fractions


@pytest.mark.parametrize("region", [None, (37.5, 21.2, 411.0, 300.7)])
def test_detection_in_bands_is_the_detection_in_one(det, region):
    """Detect Lines runs band after band (a job step each, and a fraction of the memory); the bands' edge points
    joined are those of the whole image, so the detections are identical."""
    img, _ = detect_synthetic.scene(2, w=640, h=480, n_polys=20, ss=2, clutter=0.2, noise=0.01)
    seg = det["segments"]
    whole, one = _run(seg.detect_steps(img, region=region, band_pixels=10**9))
    banded, many = _run(seg.detect_steps(img, region=region, band_pixels=5000))   # bands of 32 rows
    assert len(one) == 2 and len(many) > 8 and many == sorted(many) and many[-1] < 1.0
    assert len(whole) > 20 and len(banded) == len(whole)
    for name in ("p1", "p2", "strength", "contrast", "points", "offsets"):
        assert np.array_equal(getattr(banded, name), getattr(whole, name)), name


def test_detections_record(det):
    img, _ = detect_synthetic.scene(1)
    D = det["segments"].detect_segments(img)
    assert np.all(np.diff(D.strength) <= 0)                       # strongest first
    assert D.offsets[-1] == len(D.points) and len(D.offsets) == len(D) + 1
    for i in range(min(len(D), 20)):
        pts = D.samples(i)
        d = (D.p2[i] - D.p1[i]) / D.length[i]
        n = np.array([-d[1], d[0]])
        assert np.abs((pts - D.p1[i]) @ n).max() <= 1.0 + 1e-9      # straight within straight_px
        t = (pts - D.p1[i]) @ d
        assert np.all(np.diff(t) >= -1e-9) and t[0] > -1e-6 and t[-1] < D.length[i] + 1e-6
    sub = D.take([2, 0])
    assert np.allclose(sub.p1, D.p1[[2, 0]]) and np.allclose(sub.samples(1), D.samples(0))
    s = det["segments"].line_samples(D.samples(0), max_samples=8)
    assert 2 <= len(s) <= 8
    region = det["segments"].detect_segments(img, region=(0, 0, 160, 120))
    assert len(region) and region.p1.max(axis=0)[0] <= 161 and region.p2.max(axis=0)[1] <= 121


def test_components_match_bfs(det):
    rng = np.random.default_rng(3)
    n = 400
    a, b = rng.integers(0, n, 300), rng.integers(0, n, 300)
    lab = det["components"].components(n, a, b)
    adj = [[] for _ in range(n)]
    for x, y in zip(a, b):
        adj[x].append(y)
        adj[y].append(x)
    seen = np.full(n, -1)
    k = 0
    for s in range(n):
        if seen[s] >= 0:
            continue
        stack = [s]
        seen[s] = k
        while stack:
            v = stack.pop()
            for w in adj[v]:
                if seen[w] < 0:
                    seen[w] = k
                    stack.append(w)
        k += 1
    assert np.array_equal(lab, seen)


def _box_mesh(lines3d, sub=False):
    """A unit cube (or, with ``sub``, a flat 2 x 1 grid of quads) as MeshEdges."""
    if sub:
        V = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0], [1, 1, 0], [2, 1, 0]], float)
        faces = [(0, 1, 4, 3), (1, 2, 5, 4)]
    else:
        V = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], float)
        faces = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    edges, le, lf = {}, [], []
    for f, face in enumerate(faces):
        for i in range(len(face)):
            key = tuple(sorted((face[i], face[(i + 1) % len(face)])))
            edges.setdefault(key, len(edges))
            le.append(edges[key])
            lf.append(f)
    E = np.array(sorted(edges, key=edges.get))
    N = []
    for face in faces:
        p = V[list(face)]
        nrm = np.cross(p[1] - p[0], p[2] - p[0])
        N.append(nrm / np.linalg.norm(nrm))
    z = np.zeros(len(E), bool)
    return lines3d.MeshEdges("m", V, E, np.array(le), np.array(lf), np.array(N), np.zeros(len(faces), int), z, z)


def test_candidate_edges(det):
    l3 = det["lines3d"]
    cube = _box_mesh(l3)
    assert l3.candidate_mask(cube).all()                          # every cube edge is a 90° edge
    grid = _box_mesh(l3, sub=True)
    mask = l3.candidate_mask(grid)
    inner = [i for i, e in enumerate(grid.edges) if tuple(e) == (1, 4)]
    assert mask.sum() == len(grid.edges) - 1 and not mask[inner[0]]   # the flat inner edge is left out
    assert l3.candidate_mask(grid, l3.CandidateOptions(all_edges=True)).all()
    mat = l3.MeshEdges(**{**grid.__dict__, "face_material": np.array([0, 1])})
    assert l3.candidate_mask(mat)[inner[0]]                        # a material border is a candidate
    sharp = np.zeros(len(grid.edges), bool)
    sharp[inner[0]] = True
    assert l3.candidate_mask(l3.MeshEdges(**{**grid.__dict__, "sharp": sharp}))[inner[0]]
    assert not l3.candidate_mask(l3.MeshEdges(**{**grid.__dict__, "sharp": sharp}),
                                 l3.CandidateOptions(use_sharp=False))[inner[0]]
    lines, names = l3.candidate_lines([grid])
    assert len(lines) == 4 and names == ["m"] * 4                  # the two long sides are chained


def _camera(linepose):
    K = linepose.solver.Intrinsics(width=640, height=480, fx=600.0)
    R = np.diag([1.0, -1.0, -1.0])                                 # looking down -z (world), camera y down
    C = np.array([0.0, 0.0, 10.0])
    return K, R, -R @ C


def test_visibility_behind_an_occluder(det, linepose):
    vis = det["visibility"]
    K, R, t = _camera(linepose)
    # a wall (z = 1) covering x in [-0.5, 0.5]; a line on the ground (z = 0) across it
    wall = np.array([[[-0.5, -3, 1], [0.5, -3, 1], [0.5, 3, 1]], [[-0.5, -3, 1], [0.5, 3, 1], [-0.5, 3, 1]]])
    line = np.array([[[-2.0, 0.0, 0.0], [2.0, 0.0, 0.0]]])
    V = vis.visible_pieces(line, R, t, K, vis.depth_map(wall, R, t, K))
    assert len(V) == 2                                             # broken by the wall
    q, _ = vis.project(R, t, K, np.array([[-0.5 * 10 / 9, 0, 0], [0.5 * 10 / 9, 0, 0]]))
    assert abs(V.q2[0, 0] - q[0, 0]) < 3 and abs(V.q1[1, 0] - q[1, 0]) < 3
    assert len(vis.visible_pieces(line, R, t, K, None)) == 1       # no depth test: the whole line


def test_matching_picks_the_edge_not_its_parallels(det):
    vis, mt = det["visibility"], det["matching"]
    q1, q2 = np.array([[100.0, 100.0], [100.0, 300.0]]), np.array([[400.0, 120.0], [300.0, 300.0]])
    V = vis.VisibleLines(np.array([0, 1]), np.zeros(2), np.ones(2), q1, q2)
    # detections: each line exactly (two collinear pieces of line 0), and parallel distractors 6 px away
    n0 = np.array([-20.0, 300.0]) / np.hypot(20.0, 300.0)
    p1 = np.array([q1[0] + [10, 1], q1[0] + [180, 13], q1[0] + 6 * n0, q1[1] + [0, 6]])
    p2 = np.array([q1[0] + [150, 10], q1[0] + [290, 19], q2[0] + 6 * n0, q2[1] + [0, 6]])
    d = p2 - p1
    L = np.hypot(d[:, 0], d[:, 1])
    D = det["segments"].Detections(p1, p2, L, np.full(4, 0.5), L, np.zeros(4), np.zeros((0, 2)),
                                   np.zeros(5, dtype=np.int64), (480, 640))
    tight = mt.match_lines(V, D, np.full((2, 2), 0.5))
    got = {(int(a), int(b)) for a, b in zip(tight.line, tight.segment)}
    assert (0, 0) in got and (0, 1) in got and (0, 2) not in got    # both collinear pieces, not the parallel
    assert (1, 3) not in got                                        # 6 px off line 1: outside its tight gate
    wide = mt.match_lines(V, D, np.full((2, 2), 4.0))               # a gate wide enough for both: ambiguous
    assert 0 in set(wide.ambiguous.tolist()) and 0 not in set(wide.line.tolist())


def _exact_scene(linepose, seed=0):
    """A box-shaped building's edges seen by a camera, their exact images as detections."""
    rng = np.random.default_rng(seed)
    K = linepose.solver.Intrinsics(width=1280, height=960, fx=1000.0)
    xs, ys, zs = (0.0, 4.0, 8.0), (0.0, 3.0, 6.0), (0.0, 2.5, 5.0)
    lines = []
    for y in ys:
        for z in zs:
            lines.append([[0.0, y, z], [8.0, y, z]])
    for x in xs:
        for z in zs:
            lines.append([[x, 0.0, z], [x, 6.0, z]])
    for x in xs:
        for y in ys:
            lines.append([[x, y, 0.0], [x, y, 5.0]])
    L3 = np.array(lines)
    C = np.array([-6.0, -9.0, 4.0])
    f = np.array([4.0, 3.0, 2.5]) - C
    f /= np.linalg.norm(f)
    r = np.cross(f, [0, 0, 1.0])
    r /= np.linalg.norm(r)
    R = np.stack([r, np.cross(f, r), f])
    t = -R @ C
    vis = importlib.import_module(linepose.__name__ + ".linepose_addon.detect.visibility")
    q, _ = vis.project(R, t, K, L3)
    p1, p2 = q[:, 0] + rng.normal(0, 0.1, (len(L3), 2)), q[:, 1] + rng.normal(0, 0.1, (len(L3), 2))
    d = p2 - p1
    L = np.hypot(d[:, 0], d[:, 1])
    seg = importlib.import_module(linepose.__name__ + ".linepose_addon.detect.segments")
    D = seg.Detections(p1, p2, L, np.full(len(L), 0.5), L, np.zeros(len(L)), np.zeros((0, 2)),
                       np.zeros(len(L) + 1, dtype=np.int64), (960, 1280))
    return K, R, t, L3, D


def test_align_recovers_a_rough_camera(det, linepose):
    K, R, t, L3, D = _exact_scene(linepose)
    so3 = importlib.import_module(linepose.__name__ + ".solver.geometry").so3_exp
    R0 = so3(np.radians(5.0) * np.array([0.3, -0.8, 0.5]) / np.linalg.norm([0.3, -0.8, 0.5])) @ R
    C = -R.T @ t
    C0 = C + 0.1 * np.linalg.norm(C - [4, 3, 2.5]) * np.array([0.6, 0.0, -0.8])
    t0 = -R0 @ C0
    V = det["visibility"].visible_pieces(L3, R0, t0, K, None)
    A = det["align"].align_pose(D, L3, V, K, R0, t0)
    ang = np.degrees(np.arccos(np.clip((np.trace(A.rotation @ R.T) - 1) / 2, -1, 1)))
    err = np.linalg.norm(-A.rotation.T @ A.translation - C)
    print(f"\nalign: rotation {ang:.3f}° off (from 5°), centre {err:.3f} m off (from {np.linalg.norm(C0 - C):.2f} m)")
    assert ang < 0.1 and err < 0.05
    assert len(A.line) >= 6


def test_grow_from_four_pairs(det, linepose):
    K, R, t, L3, D = _exact_scene(linepose, seed=1)
    gr = det["grow"]
    idx = [0, 12, 20, 25]
    res = linepose.solver.solve_pose(D.segments[idx], L3[idx], K)
    G = gr.grow(D, L3, None, K, res.rotation, res.translation, lines_2d_fixed=D.segments[idx],
                lines_3d_fixed=L3[idx])
    right = np.mean(G.line == G.segment)                           # detection k is the image of line k
    print(f"\ngrow: {len(G.line)} pairs after {len(G.rounds)} rounds, {100 * right:.0f} % right")
    assert len(G.line) >= 20 and right == 1.0
    assert np.linalg.norm(-G.rotation.T @ G.translation + R.T @ t) < 0.01


def test_pure_modules_import_only_numpy(det):
    allowed = {"numpy", "__future__", "dataclasses", "time"}
    for mod in det.values():
        tree = ast.parse(inspect.getsource(mod))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                assert {a.name.split(".")[0] for a in node.names} <= allowed, mod.__name__
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                assert node.module.split(".")[0] in allowed, (mod.__name__, node.module)
            elif isinstance(node, ast.ImportFrom):
                assert node.module is None or node.module.split(".")[0] in {
                    *_MODULES, "solver", "texture", "core"}, (mod.__name__, node.module)
