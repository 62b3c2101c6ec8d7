# SPDX-License-Identifier: GPL-3.0-or-later
"""The projection's rasteriser (linepose_addon/texture/raster.py, pure NumPy) against brute-force references.

- ``raster_depth`` / ``raster_mask``: per pixel centre and per triangle, point-in-triangle by solving for the
  barycentric coordinates, and the nearest perspective-correct depth — on random triangles, small and large
  (both drawing paths), partly or wholly outside the image, and degenerate ones;
- ``clip_near`` and ``depth_buffer``: triangles crossing or behind the near plane against a ray cast from a
  pinhole camera (nearest hit with depth >= near);
- ``min_filter3``, ``depth_edge_distance``: against per-pixel definitions;
- ``project_points`` / ``perspective_coefficients`` agree (the shader's u, v and the depth map's pixels);
- the module imports nothing but NumPy.

Imported through the installed extension (the ``linepose`` fixture), as Blender loads it.
"""

import ast
import importlib
import inspect

import numpy as np
import pytest


@pytest.fixture(scope="module")
def raster(linepose):
    return importlib.import_module(linepose.__name__ + ".linepose_addon.texture.raster")


@pytest.fixture(scope="module")
def options(linepose):
    return importlib.import_module(linepose.__name__ + ".linepose_addon.texture.common").ProjectionOptions


def _barycentric(sx, sy, qx, qy):
    """(T, Q, 3) barycentric coordinates of the points (qx, qy) (Q,) in each triangle (T, 3), by solving the
    2 x 2 system per triangle (NaN for a degenerate triangle)."""
    M = np.stack([np.stack([sx[:, 1] - sx[:, 0], sx[:, 2] - sx[:, 0]], -1),
                  np.stack([sy[:, 1] - sy[:, 0], sy[:, 2] - sy[:, 0]], -1)], 1)  # (T, 2, 2)
    out = np.full((len(sx), len(qx), 3), np.nan)
    ok = np.abs(np.linalg.det(M)) > 1e-12
    rhs = np.stack([qx[None] - sx[ok, 0, None], qy[None] - sy[ok, 0, None]], 1)  # (T', 2, Q)
    l12 = np.linalg.solve(M[ok], rhs)
    out[ok, :, 1], out[ok, :, 2] = l12[:, 0], l12[:, 1]
    out[ok, :, 0] = 1.0 - l12[:, 0] - l12[:, 1]
    return out


def _reference(sx, sy, iw, H, W, margin=1e-6):
    """(covered (H, W), depth (H, W) inf where uncovered, ambiguous (H, W)): brute force over every pixel
    centre and triangle. ``ambiguous`` marks centres within ``margin`` (barycentric) of some triangle's edge."""
    rr, cc = np.mgrid[0:H, 0:W]
    qx, qy = (cc + 0.5).ravel(), (rr + 0.5).ravel()
    lam = _barycentric(sx, sy, qx, qy)
    lo = np.nanmin(lam, axis=2) if len(sx) else np.zeros((0, len(qx)))
    lo = np.where(np.isnan(lo), -np.inf, lo)
    inside = lo >= 0
    depth = 1.0 / np.einsum("tqk,tk->tq", np.nan_to_num(lam), iw)
    depth = np.where(inside, depth, np.inf).min(axis=0) if len(sx) else np.full(len(qx), np.inf)
    ambiguous = (np.abs(lo) < margin).any(axis=0) if len(sx) else np.zeros(len(qx), bool)
    return inside.any(axis=0).reshape(H, W), depth.reshape(H, W), ambiguous.reshape(H, W)


def _random_triangles(rng, n, W, H, scale):
    """n triangles with vertices around random centres spread over (and beyond) the image, 1/depth in (0.1, 1)."""
    c = rng.uniform([-0.3 * W, -0.3 * H], [1.3 * W, 1.3 * H], size=(n, 1, 2))
    v = c + rng.normal(scale=scale, size=(n, 3, 2))
    return v[..., 0], v[..., 1], rng.uniform(0.1, 1.0, size=(n, 3))


@pytest.mark.parametrize("scale", [2.0, 25.0], ids=["small-triangles", "large-triangles"])
def test_raster_depth_and_mask_match_brute_force(raster, scale):
    rng = np.random.default_rng(7 if scale < 5 else 8)
    H, W = 37, 53
    sx, sy, iw = _random_triangles(rng, 300 if scale < 5 else 40, W, H, scale)
    covered, depth, ambiguous = _reference(sx, sy, iw, H, W)
    assert ambiguous.mean() < 0.01 and covered.mean() > 0.1   # the scene is not trivial
    buf = np.full((H, W), np.inf)
    raster.raster_depth(buf, sx, sy, iw)
    ok = ~ambiguous
    assert np.array_equal(np.isfinite(buf)[ok], covered[ok])
    assert np.allclose(buf[ok & covered], depth[ok & covered], rtol=1e-9, atol=0)
    mask = raster.raster_mask(sx, sy, H, W)
    assert np.array_equal(mask[ok], covered[ok])


def test_raster_depth_keeps_nearer_values_and_draws_nothing_for_degenerate_triangles(raster):
    H, W = 20, 30
    rng = np.random.default_rng(4)
    # zero-area triangles: three collinear points, one point three times, a repeated vertex (off pixel centres)
    p0, d = rng.uniform([1, 1], [10, 8], size=(3, 2)), rng.uniform(1, 8, size=(3, 2))
    t = np.array([[0.0, 0.4, 1.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    sx, sy = p0[:, 0, None] + t * d[:, 0, None], p0[:, 1, None] + t * d[:, 1, None]
    iw = np.full((3, 3), 0.5)
    buf = np.full((H, W), 1.5)
    raster.raster_depth(buf, sx, sy, iw)
    assert np.all(buf == 1.5)
    # (the mask is closed: a segment covers the pixel centres exactly on it, which random ones miss)
    assert not raster.raster_mask(sx, sy, H, W).any()
    # a real triangle over the whole image: depth 2 (1/0.5) is farther than what the buffer holds
    big_x, big_y = np.array([[-100.0, 200.0, -100.0]]), np.array([[-100.0, -100.0, 200.0]])
    raster.raster_depth(buf, big_x, big_y, np.full((1, 3), 0.5))
    assert np.all(buf == 1.5)
    raster.raster_depth(buf, big_x, big_y, np.full((1, 3), 1.0))
    assert np.all(buf == 1.0)


def test_raster_image_borders(raster):
    """A triangle larger than the image covers every pixel, also the last row and column; one that ends
    between pixel centres covers exactly the centres it contains; one outside covers nothing."""
    H, W = 9, 14
    big_x, big_y = np.array([[-100.0, 200.0, -100.0]]), np.array([[-100.0, -100.0, 200.0]])   # holds the image
    assert raster.raster_mask(big_x, big_y, H, W).all()
    buf = np.full((H, W), np.inf)
    raster.raster_depth(buf, big_x, big_y, np.full((1, 3), 0.25))
    assert np.all(buf == 4.0)
    # right triangle with legs on x = W - 1.2 .. W + 5, y = -3 .. 2.7: centres x = W - 0.5, y in {0.5, 1.5, 2.5}
    sx, sy = np.array([[W - 1.2, W + 5.0, W - 1.2]]), np.array([[-3.0, -3.0, 2.7]])
    covered, _depth, ambiguous = _reference(sx, sy, np.ones((1, 3)), H, W)
    mask = raster.raster_mask(sx, sy, H, W)
    assert not ambiguous.any() and np.array_equal(mask, covered) and covered[:, -1].sum() >= 1
    outside_x, outside_y = np.array([[-9.0, -1.0, -5.0]]), np.array([[1.0, 2.0, 8.0]])
    assert not raster.raster_mask(outside_x, outside_y, H, W).any()
    buf = np.full((H, W), np.inf)
    raster.raster_depth(buf, outside_x, outside_y, np.ones((1, 3)))
    assert np.isinf(buf).all()


def test_clip_near_cuts_triangles_on_the_near_plane(raster):
    rng = np.random.default_rng(3)
    near = 0.5
    tri = rng.normal(size=(200, 3, 4))
    tri[..., 3] = rng.uniform(-1.0, 2.0, size=(200, 3))
    n_in = (tri[..., 3] >= near).sum(axis=1)
    out = raster.clip_near(tri, near)
    # wholly in front: kept as they are; wholly behind: dropped; one behind: 2 triangles; two behind: 1
    assert len(out) == (n_in == 3).sum() + 2 * (n_in == 2).sum() + (n_in == 1).sum()
    assert np.all(out[..., 3] >= near - 1e-12)
    assert all(any(np.array_equal(t, f) for t in out) for f in tri[n_in == 3][:5])
    # every new vertex lies on the plane of (and inside) the triangle it came from: with w = near on an edge
    for f in tri[(n_in == 1) | (n_in == 2)][:20]:
        cut = raster.clip_near(f[None], near)
        lam, *_ = np.linalg.lstsq(np.vstack([f.T, np.ones(3)]), np.vstack([cut.reshape(-1, 4).T,
                                                                           np.ones(len(cut) * 3)]), rcond=None)
        assert np.allclose(np.vstack([f.T, np.ones(3)]) @ lam, np.vstack([cut.reshape(-1, 4).T,
                                                                          np.ones(len(cut) * 3)]))
        assert lam.min() > -1e-9


def _perspective(f, cx, cy, W, H, near=0.1, far=100.0):
    """Camera-local -> clip (OpenGL-style, as Blender's calc_matrix_camera): looking down -z, w = -z."""
    return np.array([[2 * f / W, 0, 1 - 2 * cx / W, 0],
                     [0, 2 * f / H, 2 * cy / H - 1, 0],
                     [0, 0, -(far + near) / (far - near), -2 * far * near / (far - near)],
                     [0, 0, -1, 0]])


def _ray_cast(tris_cam, P, W, H, near):
    """(H, W) nearest depth (= -z) with depth >= near of the camera-local triangles along each pixel centre's
    ray (Möller-Trumbore), inf where none; and (H, W) bool: a ray within 1e-6 of a triangle's edge."""
    rr, cc = np.mgrid[0:H, 0:W]
    ndc_x, ndc_y = 2 * (cc.ravel() + 0.5) / W - 1, 2 * (rr.ravel() + 0.5) / H - 1
    d = np.stack([(ndc_x + P[0, 2]) / P[0, 0], (ndc_y + P[1, 2]) / P[1, 1], -np.ones_like(ndc_x)], -1)
    v0, e1, e2 = tris_cam[:, 0], tris_cam[:, 1] - tris_cam[:, 0], tris_cam[:, 2] - tris_cam[:, 0]
    pvec = np.cross(d[None], e2[:, None])                      # (T, Q, 3)
    det = np.einsum("tqk,tk->tq", pvec, e1)
    tvec = -v0[:, None]                                        # ray origin 0
    u = np.einsum("tqk,tqk->tq", tvec, pvec) / det
    qvec = np.cross(tvec, e1[:, None])
    v = np.einsum("tqk,qk->tq", qvec, d) / det
    t = np.einsum("tqk,tk->tq", qvec, e2) / det                # point = t·d, depth = t (d_z = -1)
    lo = np.minimum(np.minimum(u, v), 1 - u - v)
    hit = (lo >= 0) & (t >= near)
    depth = np.where(hit, t, np.inf).min(axis=0)
    # ambiguous: near an edge, or the hit is near the near plane (clipping decides there)
    amb = ((np.abs(lo) < 1e-6) & (t > 0)).any(axis=0) | ((lo >= 0) & (np.abs(t - near) < 1e-6)).any(axis=0)
    return depth.reshape(H, W), amb.reshape(H, W)


def test_depth_buffer_matches_a_ray_cast_also_across_the_near_plane(raster):
    rng = np.random.default_rng(11)
    W, H, near = 48, 36, 0.5
    P = _perspective(40.0, 22.0, 19.5, W, H)
    # a rigid world -> camera transform
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    V = np.eye(4)
    V[:3, :3], V[:3, 3] = q * np.sign(np.linalg.det(q)), rng.normal(size=3)
    # camera-local triangles around the view axis, depth 0.1 .. 6 (many cross w = near, some wholly behind it)
    c = np.stack([rng.uniform(-2, 2, 60), rng.uniform(-1.5, 1.5, 60), -rng.uniform(0.1, 6.0, 60)], -1)
    cam = c[:, None] + rng.normal(scale=0.8, size=(60, 3, 3))
    cam = np.concatenate([cam, [[[-0.1, -0.1, -0.2], [0.1, -0.1, -0.3], [0, 0.1, -0.25]]]])  # behind near
    Vi = np.linalg.inv(V)
    world = cam @ Vi[:3, :3].T + Vi[:3, 3]
    got = raster.depth_buffer(world, P @ V, W, H, near)
    want, amb = _ray_cast(cam, P, W, H, near)
    ok = ~amb
    assert amb.mean() < 0.02 and np.isfinite(want).mean() > 0.3
    assert (np.abs(cam[..., 2]) < near).any(axis=1).sum() > 5    # triangles do cross the near plane
    assert np.array_equal(np.isfinite(got)[ok], np.isfinite(want)[ok])
    both = ok & np.isfinite(want)
    assert np.allclose(got[both], want[both], rtol=1e-9, atol=1e-12)
    assert np.isinf(raster.depth_buffer(np.zeros((0, 3, 3)), P @ V, W, H, near)).all()


def test_min_filter3_is_the_3x3_minimum_with_repeated_borders(raster):
    a = np.random.default_rng(5).normal(size=(7, 9))
    got = raster.min_filter3(a)
    H, W = a.shape
    want = np.array([[a[max(r - 1, 0):r + 2, max(c - 1, 0):c + 2].min() for c in range(W)] for r in range(H)])
    assert np.array_equal(got, want)


def test_depth_edge_distance_is_the_chessboard_distance_to_depth_steps(raster, options):
    rng = np.random.default_rng(9)
    H, W = 30, 40
    depth = np.full((H, W), 5.0) + rng.uniform(-0.01, 0.01, size=(H, W))   # smooth: no edge
    depth[8:15, 10:22] = 2.0                                                # a near box: edges around it
    depth[20:, 30:] = 5.3                                                   # a step just above edge_abs
    opts = options(edge_rel=0.02, edge_abs=0.05, feather_px=6.5)
    got = raster.depth_edge_distance(depth, opts)
    edge = np.zeros((H, W), bool)
    for dr, dc in ((0, 1), (1, 0), (0, -1), (-1, 0)):
        for r in range(H):
            for c in range(W):
                r2, c2 = r + dr, c + dc
                if 0 <= r2 < H and 0 <= c2 < W:
                    d1, d2 = depth[r, c], depth[r2, c2]
                    edge[r, c] |= abs(d1 - d2) > opts.edge_rel * min(d1, d2) + opts.edge_abs
    er, ec = np.nonzero(edge)
    rr, cc = np.mgrid[0:H, 0:W]
    cheb = np.maximum(np.abs(rr[..., None] - er), np.abs(cc[..., None] - ec)).min(axis=-1)
    assert got.dtype == np.float32
    assert np.array_equal(got, np.minimum(cheb, 7).astype(np.float32))   # capped at ceil(6.5)
    assert np.all(raster.depth_edge_distance(np.full((5, 6), 3.0), opts) == 7)


def test_project_points_and_the_shader_coefficients_agree(raster):
    rng = np.random.default_rng(2)
    W, H = 64, 48
    P = _perspective(55.0, 30.0, 26.0, W, H)
    X = np.stack([rng.uniform(-2, 2, 50), rng.uniform(-2, 2, 50), -rng.uniform(1, 9, 50)], -1)
    px, w = raster.project_points(P, W, H, X)
    assert np.allclose(w, -X[:, 2])
    ax, bx, ay, by = raster.perspective_coefficients(P)
    assert np.allclose(px[:, 0] / W, ax * X[:, 0] / X[:, 2] + bx)
    assert np.allclose(1 - px[:, 1] / H, ay * X[:, 1] / X[:, 2] + by)
    # photo pixels: the principal point (top-left origin, y down) is where the viewing axis lands
    c, _ = raster.project_points(P, W, H, np.array([[0.0, 0.0, -3.0]]))
    assert np.allclose(c, [[30.0, 26.0]])
    skew = P.copy()
    skew[0, 1] = 0.1
    with pytest.raises(ValueError):
        raster.perspective_coefficients(skew)
    ortho = P.copy()
    ortho[3] = [0, 0, 0, 1]
    with pytest.raises(ValueError):
        raster.perspective_coefficients(ortho)


PURE = {"__future__", "math", "dataclasses", "numpy"}


@pytest.mark.parametrize("name", ["texture.raster", "texture.colour", "core.chain"])
def test_pure_modules_import_nothing_but_numpy(linepose, name):
    mod = importlib.import_module(f"{linepose.__name__}.linepose_addon.{name}")
    tree = ast.parse(inspect.getsource(mod))
    imported = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            imported |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            assert node.level == 0, f"{name} imports {'.' * node.level}{node.module or ''} (relative)"
            imported.add(node.module.split(".")[0])
    assert imported <= PURE, imported - PURE
