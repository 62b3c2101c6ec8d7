# SPDX-License-Identifier: GPL-3.0-or-later
"""The pure NumPy parts of the several-photo bake, directly (linepose_addon/texture/leveling.py, composite.py,
texels.py, sampling.py):

- leveling: known per-channel gains come back (with noise, with outliers, over a chain of three photos), the
  reference keeps its colours, photos that share nothing / are black / are clipped are left as they are and
  named so; a smooth exposure ramp across one photo is taken out by the local correction, which stays smooth;
  equal photos give gains of 1 and no correction;
- composite: sharpness 1 is the plain weighted blend, higher sharpness lets the better photo dominate, the
  coverage is the union and never depends on the weights; the smoothing turns a one-texel hand-over into a
  ramp that ends where the better photo's coverage ends;
- texels: the rasteriser gives the texels ``raster_mask`` gives, the surface points are the barycentric
  interpolation of the corners, the margin is the mean of the filled neighbours ring by ring;
- sampling: bilinear samples against a direct formula (sRGB codes interpolated, then decoded);
- the modules import nothing but NumPy.

Imported through the installed extension (the ``linepose`` fixture), as Blender loads it.
"""

import ast
import importlib
import inspect
from types import SimpleNamespace

import numpy as np
import pytest

PURE = ("leveling", "composite", "texels", "sampling")


@pytest.fixture(scope="module")
def tx(linepose):
    return SimpleNamespace(**{m: importlib.import_module(f"{linepose.__name__}.linepose_addon.texture.{m}")
                              for m in PURE + ("raster",)})


@pytest.mark.parametrize("name", PURE)
def test_pure_modules_import_only_numpy(tx, name):
    tree = ast.parse(inspect.getsource(getattr(tx, name)))
    imported = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            imported |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            imported.add(node.module.split(".")[0])
    assert imported <= {"numpy", "__future__", "dataclasses"}, imported


# --- synthetic photos of one texture -------------------------------------------------------------------------

SIZE, GRID = 256, 32


def _texture(rng):
    """(3, SIZE²) linear colours with structure at several scales (blocks, a gradient, noise)."""
    y, x = np.mgrid[0:SIZE, 0:SIZE] / SIZE
    base = np.stack([0.25 + 0.2 * np.sin(7 * x) * np.cos(5 * y), 0.3 + 0.15 * np.cos(9 * y),
                     0.2 + 0.1 * (x + y)], 0).reshape(3, -1)
    blocks = rng.uniform(0.6, 1.4, (3, SIZE // 16, SIZE // 16)).repeat(16, 1).repeat(16, 2).reshape(3, -1)
    return base * blocks


def _view(tex, index, gain=(1.0, 1.0, 1.0), noise=0.0, rng=None, spatial=None):
    """A ViewTexels-like view of ``tex`` at the texels ``index`` (ascending), times per-channel ``gain`` (and
    ``spatial`` (3, K) factors), with relative noise."""
    c = tex[:, index] * np.asarray(gain)[:, None]
    if spatial is not None:
        c = c * spatial
    if noise:
        c = c * (1 + noise * rng.standard_normal(c.shape))
    K = len(index)
    return SimpleNamespace(index=np.asarray(index), colour=c.astype(np.float32), clean=np.ones(K, bool),
                           clipped=np.zeros(K, bool), feather=np.ones(K), quality=np.ones(K))


def _cols(lo, hi):
    """Texel indices of the columns lo..hi-1 (all rows), ascending."""
    r, c = np.mgrid[0:SIZE, lo:hi]
    return np.sort((r * SIZE + c).ravel())


def _block():
    idx = np.arange(SIZE * SIZE)
    return idx, idx // SIZE, idx % SIZE


def _level(tx, views, names=None, **kw):
    _idx, rows, cols = _block()
    block = tx.leveling.block_of(rows, cols, SIZE, GRID)
    names = names or [f"p{k}" for k in range(len(views))]
    return tx.leveling.level_photos(names, views, block, tx.leveling.LevelOptions(grid=GRID, **kw))


def test_known_gains_come_back(tx):
    rng = np.random.default_rng(1)
    tex = _texture(rng)
    g = (0.55, 0.5, 0.42)
    views = [_view(tex, _cols(0, 160), noise=0.03, rng=rng), _view(tex, _cols(96, 256), g, noise=0.03, rng=rng)]
    lev = _level(tx, views, local=False)
    assert lev.photos[0].status == "reference" and lev.photos[0].gain == (1.0, 1.0, 1.0)
    assert lev.photos[1].status == "levelled" and lev.photos[1].level_to == "p0"
    assert np.allclose(lev.photos[1].gain, 1 / np.array(g), rtol=0.005), lev.photos[1].gain
    # the other way round: the reference is the user's choice
    lev = _level(tx, views, names=["a", "b"], reference="b", local=False)
    assert lev.photos[1].status == "reference"
    assert np.allclose(lev.photos[0].gain, g, rtol=0.005)
    assert "reference" in lev.summary() and "×(" in lev.summary()


def test_outliers_do_not_pull_the_gain(tx):
    rng = np.random.default_rng(2)
    tex = _texture(rng)
    v1, v2 = _view(tex, _cols(0, 160)), _view(tex, _cols(96, 256), (2.0, 2.0, 2.0))
    # an occluder the model does not have: a quarter of the shared texels of photo 2 show something else
    shared = np.nonzero(v2.index % SIZE < 128)[0]
    bad = shared[: len(shared) // 4]
    v2.colour[:, bad] = rng.uniform(0.0, 1.0, (3, len(bad))).astype(np.float32)
    lev = _level(tx, [v1, v2], local=False)
    assert np.allclose(lev.photos[1].gain, 0.5, rtol=0.01), lev.photos[1].gain


def test_a_chain_of_three_photos_is_levelled_to_the_reference(tx):
    rng = np.random.default_rng(3)
    tex = _texture(rng)
    g = [(1.0, 1.0, 1.0), (0.7, 0.8, 0.9), (1.5, 1.2, 1.0)]
    views = [_view(tex, _cols(0, 100), g[0]), _view(tex, _cols(80, 180), g[1]), _view(tex, _cols(160, 256), g[2])]
    lev = _level(tx, views, local=False)   # photo 0 and photo 2 share nothing: through photo 1
    for k in (1, 2):
        assert np.allclose(lev.photos[k].gain, 1 / np.array(g[k]), rtol=0.003), (k, lev.photos[k].gain)


def test_photos_that_cannot_be_levelled_are_left_as_they_are(tx):
    rng = np.random.default_rng(4)
    tex = _texture(rng)
    a, b = _view(tex, _cols(0, 128)), _view(tex, _cols(128, 256), (0.5, 0.5, 0.5))  # no shared texel
    lev = _level(tx, [a, b])
    assert [p.status for p in lev.photos] == ["alone", "alone"]
    assert all(p.gain == (1.0, 1.0, 1.0) for p in lev.photos)
    assert all(lev.factor(k, np.zeros(3, int), np.zeros(3, int), SIZE) is None for k in range(2))
    assert "shares no surface with another usable photo" in lev.summary()
    black = _view(tex, _cols(64, 256), (0.0, 0.0, 0.0))
    white = _view(tex, _cols(64, 256))
    white.clipped[:] = True
    white.colour[:] = 1.0
    for bad, status in ((black, "dark"), (white, "saturated")):
        lev = _level(tx, [_view(tex, _cols(0, 192)), bad])
        assert [p.status for p in lev.photos] == ["alone", status]
        assert all(p.gain == (1.0, 1.0, 1.0) for p in lev.photos)
        assert status in lev.summary() or "too dark" in lev.summary()
    # a photo that sees none of the model
    lev = _level(tx, [_view(tex, _cols(0, 192)), _view(tex, np.zeros(0, int))])
    assert lev.photos[1].status == "unseen" and "sees none" in lev.summary()
    assert tx.leveling.unlevelled(["x"]).photos[0].status == "off"


def test_equal_photos_change_nothing(tx):
    rng = np.random.default_rng(5)
    tex = _texture(rng)
    views = [_view(tex, _cols(0, 160)), _view(tex, _cols(96, 256))]
    lev = _level(tx, views)
    _idx, rows, cols = _block()
    for k in range(2):
        assert np.allclose(lev.photos[k].gain, 1.0, atol=1e-9)
        f = lev.factor(k, rows, cols, SIZE)
        assert f is None or np.abs(f - 1).max() < 1e-6


def test_local_correction_takes_out_a_ramp_and_stays_smooth(tx):
    rng = np.random.default_rng(6)
    tex = _texture(rng)
    i1, i2 = _cols(0, 176), _cols(80, 256)
    # photo 2 has a vignetting-like exposure ramp: 30 % darker at its left edge than at its right edge
    ramp = np.broadcast_to(0.7 + 0.3 * ((i2 % SIZE) - 80) / 176.0, (3, len(i2)))
    v1, v2 = _view(tex, i1, noise=0.02, rng=rng), _view(tex, i2, (0.8, 0.8, 0.8), 0.02, rng, spatial=ramp)
    _idx, rows, cols = _block()

    def mismatch(lev):
        """Median |log| colour ratio of the two levelled photos on their shared texels."""
        shared, a, b = np.intersect1d(i1, i2, return_indices=True)
        f = [lev.factor(k, rows[v.index], cols[v.index], SIZE) for k, v in enumerate((v1, v2))]
        c1 = v1.colour[:, a] * (1 if f[0] is None else f[0][:, a])
        c2 = v2.colour[:, b] * (1 if f[1] is None else f[1][:, b])
        blocks = tx.leveling.block_of(rows[shared], cols[shared], SIZE, 16)   # compare 16-texel block means
        s1 = np.stack([np.bincount(blocks, c1[k]) for k in range(3)])
        s2 = np.stack([np.bincount(blocks, c2[k]) for k in range(3)])
        ok = s1[1] > 0
        return float(np.median(np.abs(np.log(s1[:, ok] / s2[:, ok]))))

    glob = _level(tx, [v1, v2], local=False)
    loc = _level(tx, [v1, v2])
    m0, m1 = mismatch(glob), mismatch(loc)
    print(f"\n[local leveling] overlap mismatch: global gain only {100 * m0:.2f} %, with local {100 * m1:.2f} %")
    assert m1 < 0.25 * m0
    assert loc.photos[1].local > 0.02
    # smooth: neighbouring blocks of the correction differ by little (no thin lines along a seam)
    for k in range(2):
        f = loc.fields[k]
        assert f is not None
        step = max(np.abs(np.diff(f, axis=0)).max(), np.abs(np.diff(f, axis=1)).max())
        assert step < 0.05, step


def test_field_at_is_bilinear_between_block_centres(tx):
    rng = np.random.default_rng(7)
    G, size = 8, 64
    f = rng.standard_normal((G, G, 3))
    r, c = np.mgrid[0:size, 0:size]
    r, c = r.ravel(), c.ravel()
    got = tx.leveling.field_at(f, r, c, size)
    # reference: separable linear interpolation with clamping, per channel
    nodes = (np.arange(G) + 0.5) * size / G - 0.5

    def interp(v, coord):
        return np.interp(coord, nodes, v)

    for k in range(3):
        rows_i = np.stack([interp(f[:, j, k], np.arange(size)) for j in range(G)], 1)     # (size, G)
        full = np.stack([interp(rows_i[i], np.arange(size)) for i in range(size)], 0)     # (size, size)
        assert np.allclose(got[k], full[r, c], atol=1e-5)


# --- composite -----------------------------------------------------------------------------------------------

def test_sharpness_one_is_the_weighted_blend_and_higher_selects(tx):
    M = 6
    a = SimpleNamespace(index=np.array([0, 1, 2, 3]), colour=np.full((3, 4), 0.2, np.float32),
                        feather=np.array([1.0, 1.0, 0.5, 1.0]), quality=np.array([1.0, 2.0, 1.0, 1e-30]))
    b = SimpleNamespace(index=np.array([2, 3, 4]), colour=np.full((3, 3), 0.6, np.float32),
                        feather=np.array([1.0, 1.0, 1e-9]), quality=np.array([1.5, 1.0, 3.0]))
    comp = tx.composite

    def blend(sharpness, factors=None):
        return comp.blend_views(M, [a, b], comp.selection_weights(M, [a, b], sharpness), factors)

    plain = blend(1.0)
    w_a, w_b = 0.5 * 1.0, 1.0 * 1.5                      # texel 2: weights = feather · quality
    assert np.allclose(plain.colour[:, 2], (0.2 * w_a + 0.6 * w_b) / (w_a + w_b))
    assert np.allclose(plain.colour[:, 0], 0.2) and np.allclose(plain.colour[:, 4], 0.6)
    assert list(plain.covered) == [True, True, True, True, True, False]
    assert list(plain.dominant) == [0, 0, 1, 1, 1, -1]
    sharp = blend(8.0)
    assert abs(sharp.colour[0, 2] - 0.6) < abs(plain.colour[0, 2] - 0.6)   # the better photo takes over
    assert np.array_equal(sharp.covered, plain.covered)
    # texel 3: photo a's quality is 1e-30 of photo b's; texel 4: photo b's feather is tiny but it is alone
    assert np.allclose(sharp.colour[:, 3], 0.6, atol=1e-6) and np.allclose(sharp.colour[:, 4], 0.6)
    # leveling factors multiply a photo's colours before the blend
    lev = blend(1.0, [np.full((3, 4), 3.0, np.float32), None])
    assert np.allclose(lev.colour[:, 0], 0.6) and np.allclose(lev.colour[:, 2], 0.6)


def test_smoothing_spreads_a_hand_over_and_fades_at_coverage_edges(tx):
    """Two photos on a strip of texels: photo a sees columns 0..39, photo b 20..63, a is much better. Without
    smoothing a keeps everything it sees and b takes over in one texel at column 40; with smoothing the
    hand-over is a ramp that ends where a's coverage ends, and nothing changes far from it."""
    size, r = 64, 6
    rows, cols = np.mgrid[0:size, 0:size]
    texel = (rows * size + cols).ravel()
    ia = np.nonzero((texel % size) < 40)[0]
    ib = np.nonzero((texel % size) >= 20)[0]

    def view(index, q, c):
        return SimpleNamespace(index=index, colour=np.full((3, len(index)), c, np.float32),
                               feather=np.ones(len(index)), quality=np.full(len(index), q))

    a, b = view(ia, 10.0, 0.2), view(ib, 1.0, 0.6)
    comp = tx.composite
    w = comp.selection_weights(len(texel), [a, b], 4.0)
    hard = comp.blend_views(len(texel), [a, b], w).colour[0].reshape(size, size)[32]
    smooth_w = comp.smooth_weights(w, [a, b], texel, size, r)
    soft = comp.blend_views(len(texel), [a, b], smooth_w).colour[0].reshape(size, size)[32]
    assert np.allclose(hard[:40], 0.2, atol=1e-3) and np.allclose(hard[40:], 0.6)   # a one-texel step
    assert np.allclose(soft[:40 - 2 * r], 0.2, atol=1e-3) and np.allclose(soft[40:], 0.6)
    ramp = soft[40 - 2 * r:41]
    assert np.all(np.diff(ramp) >= -1e-6) and np.max(np.diff(ramp)) < 0.5 * 0.4   # no step of half the jump
    assert all(np.all(sw > 0) for sw in smooth_w)                                  # the coverage is kept
    assert comp.smooth_weights(w, [a, b], texel, size, 0) is w


# --- texels --------------------------------------------------------------------------------------------------

def test_texel_geometry_rasterises_like_raster_mask_and_interpolates_the_corners(tx):
    rng = np.random.default_rng(8)
    size = 48
    uv = rng.uniform(-0.1, 1.1, (25, 3, 2))
    uv[3] = [[0.1, 0.1], [0.1, 0.1], [0.2, 0.3]]          # degenerate
    world = rng.uniform(-5, 5, (25, 3, 3))
    geom = tx.texels.texel_geometry(uv, world, size)
    mask = tx.raster.raster_mask(uv[..., 0] * size, uv[..., 1] * size, size, size)
    assert np.array_equal(geom.mask(), mask)
    assert len(np.unique(geom.index)) == len(geom.index)      # a texel on a shared edge is listed once
    # each texel's point: barycentric coordinates of its centre in its UV triangle, applied to the corners
    q = np.stack([geom.cols + 0.5, geom.rows + 0.5], -1)
    t = uv[geom.triangle] * size
    T = np.stack([t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]], -1)          # (M, 2, 2)
    ok = np.abs(np.linalg.det(T)) > 1e-9
    lam = np.linalg.solve(T[ok], (q - t[:, 0])[ok][..., None])[..., 0]
    w = world[geom.triangle][ok]
    P = w[:, 0] + lam[:, 0, None] * (w[:, 1] - w[:, 0]) + lam[:, 1, None] * (w[:, 2] - w[:, 0])
    assert np.allclose(geom.position[:, ok].T, P, atol=1e-9)
    assert np.all(lam >= -1e-6) and np.all(lam.sum(1) <= 1 + 1e-6)   # inside (or on) its triangle
    n = np.cross(world[:, 1] - world[:, 0], world[:, 2] - world[:, 0])
    assert np.allclose(geom.normal[0], n[0] / np.linalg.norm(n[0]))
    assert np.allclose(geom.plane, np.einsum("tk,tk->t", geom.normal, world[:, 1]))


def test_extend_margin_fills_rings_with_the_mean_of_filled_neighbours(tx):
    rng = np.random.default_rng(9)
    H, W = 20, 24
    filled = np.zeros((H, W), bool)
    filled[5:9, 6:12] = True
    filled[14, 20] = True
    img = rng.uniform(0, 1, (H, W, 3)).astype(np.float32)
    ref, ref_filled = img.copy(), filled.copy()
    for _ in range(3):   # the definition, ring by ring, texel by texel
        nxt = ref.copy()
        new = ref_filled.copy()
        for r in range(H):
            for c in range(W):
                if ref_filled[r, c]:
                    continue
                nb = [(r + dy, c + dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if dy or dx]
                nb = [(y, x) for y, x in nb if 0 <= y < H and 0 <= x < W and ref_filled[y, x]]
                if nb:
                    nxt[r, c] = np.mean([ref[y, x] for y, x in nb], axis=0)
                    new[r, c] = True
        ref, ref_filled = nxt, new
    out = tx.texels.extend_margin(img, filled, 3)
    assert np.allclose(out, ref, atol=1e-6)


# --- sampling ------------------------------------------------------------------------------------------------

def test_bilinear_samples_interpolate_the_codes_then_decode(tx, linepose):
    colour = importlib.import_module(f"{linepose.__name__}.linepose_addon.texture.colour")
    rng = np.random.default_rng(10)
    h, w = 7, 9
    codes = rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
    codes[2, 3] = 255
    photo = tx.sampling.PhotoPixels(rgb=codes, srgb=True)
    x = rng.uniform(-1, w + 1, 200)
    y = rng.uniform(-1, h + 1, 200)
    got, clipped = tx.sampling.sample_bilinear(photo, x, y)
    fx, fy = np.clip(x - 0.5, 0, w - 1), np.clip(y - 0.5, 0, h - 1)     # "Extend": clamp to the outer centres
    x0, y0 = np.minimum(np.floor(fx).astype(int), w - 2), np.minimum(np.floor(fy).astype(int), h - 2)
    tx_, ty_ = (fx - x0)[:, None], (fy - y0)[:, None]
    c = codes.astype(float)
    v = (c[y0, x0] * (1 - tx_) * (1 - ty_) + c[y0, x0 + 1] * tx_ * (1 - ty_) + c[y0 + 1, x0] * (1 - tx_) * ty_
         + c[y0 + 1, x0 + 1] * tx_ * ty_)
    assert np.allclose(got.T, colour.srgb_decode(v / 255.0), atol=2e-6)
    near = (np.abs(np.clip(x - 0.5, 0, w - 1) - 3) < 1) & (np.abs(np.clip(y - 0.5, 0, h - 1) - 2) < 1)
    inner = (x > 1) & (x < w - 1) & (y > 1) & (y < h - 1)
    assert np.all(clipped[near & inner])
    linear = tx.sampling.PhotoPixels(rgb=c.astype(np.float32) / 255, srgb=False)
    got_l, clipped_l = tx.sampling.sample_bilinear(linear, x, y)
    assert np.allclose(got_l.T, v / 255.0, atol=1e-5) and not clipped_l.any()
