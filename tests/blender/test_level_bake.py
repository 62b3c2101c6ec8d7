# SPDX-License-Identifier: GPL-3.0-or-later
"""Several photos, one texture, through the installed extension (linepose_addon/bake.py with leveling):

- the sample's second photo with known gains (linear RGB, saved as an 8-bit PNG): the bake finds those gains
  within 2 % and the texture matches the equal-exposure bake;
- equal exposures: gains of 1 and nothing measurable changes against the bake without leveling;
- bad input — a photo that shares no surface with the other, an all-black and an all-white (clipped) photo: the
  report says why, the photo is left as it is, and the texture is exactly the one without leveling; an unknown
  reference photo is refused before anything is written;
- the NumPy bake and the Cycles bake of the live projection material agree (colours, coverage);
- the Bake Texture operator reports each photo's gains in the status bar and honours Level Colours / Reference.
"""

import importlib
import os

import bench_texture  # examples/bench_texture.py: the true cameras, the Cycles bake of the projection material
import bpy
import numpy as np
import pytest
from lp_helpers import load_json
from mathutils import Matrix


@pytest.fixture
def mods(linepose):
    pkg = linepose.__name__
    return {n: importlib.import_module(f"{pkg}.linepose_addon.{n}") for n in ("projection", "bake", "headless")}


@pytest.fixture
def views(mods, sample):
    """The sample's two photos with their true cameras: {name: PhotoView}."""
    return bench_texture.true_views(mods["projection"], sample, load_json(os.path.join(sample, "truth.json")))


def _photo_file(bake, view, path, gains=None, value=None):
    """The view's photo times ``gains`` in linear RGB (or every pixel = ``value``), as an 8-bit PNG, loaded."""
    return bench_texture.altered_photo(bpy, np, bake, view, gains, path, value=value)


def _bake(mods, views, path, level=True, reference=None, size=256):
    bake = mods["bake"]
    opt = bake.BakeOptions(size=size, leveling=bake.LevelOptions(enabled=level, reference=reference))
    return bake.bake_photos(bpy.context.scene, bpy.data.objects["Building"], views, path, opt)


def _codes(res):
    return np.round(np.clip(res.linear, 0, 1) ** (1 / 2.2) * 255)  # (a monotone code scale for comparisons)


def test_known_gains_come_back_within_two_percent(mods, views, tmp_path):
    bake, proj = mods["bake"], mods["projection"]
    g = np.array([0.6, 0.5, 0.4])
    v1, v2 = views["photo"], views["photo2"]
    dark = proj.PhotoView(name="photo2", image=_photo_file(bake, v2, str(tmp_path / "dark.png"), g),
                          camera=v2.camera)
    res = _bake(mods, [v1, dark], str(tmp_path / "lev.png"), reference="photo")
    p1, p2 = res.leveling.photos
    print(f"\n[leveling] {res.leveling.summary()}")
    assert p1.status == "reference" and p1.gain == (1.0, 1.0, 1.0)
    assert p2.status == "levelled" and p2.level_to == "photo"
    assert np.allclose(p2.gain, 1 / g, rtol=0.02), p2.gain
    # the levelled texture is the equal-exposure one; without leveling it is not
    ref = _bake(mods, [v1, v2], str(tmp_path / "eq.png"), reference="photo")
    off = _bake(mods, [v1, dark], str(tmp_path / "off.png"), level=False)
    both = res.covered & ref.covered
    assert np.array_equal(res.covered, ref.covered) and np.array_equal(res.covered, off.covered)
    d_lev = np.abs(_codes(res) - _codes(ref))[both].mean()
    d_off = np.abs(_codes(off) - _codes(ref))[both].mean()
    print(f"[leveling] mean code difference to the equal-exposure bake: levelled {d_lev:.2f}, not levelled "
          f"{d_off:.2f}")
    assert d_lev < 1.0 < 10 * d_lev < d_off
    # the dominant photo of every covered texel is one that sees it
    assert set(np.unique(res.dominant[res.covered])) == {0, 1} and np.all(res.dominant[~res.covered] == -1)


def test_equal_exposures_change_nothing_measurable(mods, views, tmp_path):
    vs = [views["photo"], views["photo2"]]
    lev = _bake(mods, vs, str(tmp_path / "lev.png"))
    off = _bake(mods, vs, str(tmp_path / "off.png"), level=False)
    print(f"\n[equal exposures] {lev.leveling.summary()}")
    for p in lev.leveling.photos:
        assert np.allclose(p.gain, 1.0, atol=0.01), p
        assert p.local < 0.05
    assert np.array_equal(lev.covered, off.covered)
    d = np.abs(_codes(lev) - _codes(off))[lev.covered]
    assert d.mean() < 0.5, d.mean()


def test_samples_average_points_over_each_texel(mods, views, tmp_path):
    bake = mods["bake"]
    vs = [views["photo"], views["photo2"]]
    obj = bpy.data.objects["Building"]
    one = bake.bake_photos(bpy.context.scene, obj, vs, str(tmp_path / "1.png"), bake.BakeOptions(size=128))
    four = bake.bake_photos(bpy.context.scene, obj, vs, str(tmp_path / "4.png"), bake.BakeOptions(size=128, samples=4))
    assert np.array_equal(one.covered, four.covered)        # visibility and weights are the texel centre's
    # at 128² a texel spans several photo pixels: averaging over its footprint comes closer to the texture
    truth = load_json(os.path.join(os.path.dirname(bpy.data.filepath), "truth.json"))
    img = bpy.data.images.load(os.path.join(os.path.dirname(bpy.data.filepath), truth["texture"]))
    img.scale(128, 128)
    T = np.empty(128 * 128 * 4, np.float32)
    img.pixels.foreach_get(T)
    T = T.reshape(128, 128, 4)[..., :3]

    def psnr(res):
        B = bake.srgb_encode(res.linear.astype(np.float64))
        return 10 * np.log10(1 / np.mean((B[res.covered] - T[res.covered]) ** 2))

    print(f"\n[samples 128] PSNR 1 sample {psnr(one):.2f} dB, 4 samples {psnr(four):.2f} dB")
    assert psnr(four) > psnr(one) + 0.3


def _back_camera(view):
    """A camera like the view's, turned half-way round the building: it sees the other side."""
    cam = view.camera.copy()
    cam.data = view.camera.data.copy()
    bpy.context.scene.collection.objects.link(cam)
    centre = Matrix.Translation(bpy.data.objects["Building"].matrix_world.translation)
    cam.matrix_world = centre @ Matrix.Rotation(np.pi, 4, "Z") @ centre.inverted() @ view.camera.matrix_world
    bpy.context.view_layer.update()
    return cam


def test_bad_input_is_left_as_it_is(mods, views, tmp_path):
    bake, proj = mods["bake"], mods["projection"]
    v1, v2 = views["photo"], views["photo2"]
    back = proj.PhotoView(name="back", image=v2.image, camera=_back_camera(v1))
    black = proj.PhotoView(name="black", image=_photo_file(bake, v2, str(tmp_path / "k.png"), value=0.0),
                           camera=v2.camera)
    white = proj.PhotoView(name="white", image=_photo_file(bake, v2, str(tmp_path / "w.png"), value=1.0),
                           camera=v2.camera)
    for other, status, words in ((back, "alone", "shares no surface"), (black, "dark", "too dark"),
                                 (white, "saturated", "saturated")):
        lev = _bake(mods, [v1, other], str(tmp_path / f"{other.name}.png"))
        off = _bake(mods, [v1, other], str(tmp_path / f"{other.name}_off.png"), level=False)
        summary = lev.leveling.summary()
        print(f"\n[bad input] {summary}")
        assert lev.leveling.photos[1].status == status and words in summary and "another usable photo" in summary
        assert all(p.gain == (1.0, 1.0, 1.0) for p in lev.leveling.photos)
        assert np.array_equal(lev.linear, off.linear) and np.array_equal(lev.covered, off.covered)
    # an unknown reference: refused before anything is written
    path = str(tmp_path / "never.png")
    with pytest.raises(bake.BakeError, match="Reference photo 'nope'"):
        _bake(mods, [v1, v2], path, reference="nope")
    assert not os.path.exists(path)


def numpy_vs_cycles(mods, vs, N, path):
    """The NumPy bake of the views ``vs`` onto the sample's building (plain blend, no leveling) against the Cycles
    bake of their live projection material: (NumPy BakeResult, Cycles coverage, texels whose coverage differs,
    colour differences (K, 3) on the texels both cover)."""
    proj, bake = mods["projection"], mods["bake"]
    obj = bpy.data.objects["Building"]
    cyc = bench_texture.cycles_blend(bpy, np, proj, bpy.context.scene, obj, vs, N)
    opt = bake.BakeOptions(size=N, projection=proj.ProjectionOptions(sharpness=1.0, handover=0.0),
                           leveling=bake.LevelOptions(enabled=False))
    res = bake.bake_photos(bpy.context.scene, obj, vs, path, opt)
    cyc_cov = res.islands & (cyc[..., 0] < bench_texture.SENTINEL / 2)
    both = cyc_cov & res.covered
    return res, cyc_cov, int((cyc_cov ^ res.covered).sum()), np.abs(cyc[both] - res.linear[both])


def test_numpy_bake_matches_the_cycles_bake_of_the_projection_material(mods, views, tmp_path):
    N = 256
    res, cyc_cov, differ, d = numpy_vs_cycles(mods, [views["photo"], views["photo2"]], N, str(tmp_path / "np.png"))
    print(f"\n[numpy vs cycles {N}] coverage differs at {differ} of {cyc_cov.sum()} texels; colour difference "
          f"max {d.max():.4f}, mean {d.mean():.5f} (linear)")
    assert differ <= 2e-4 * cyc_cov.sum()      # ties of the float32 shader at the visibility thresholds only
    assert d.mean() < 5e-4 and np.quantile(d, 0.999) < 0.01


def test_operator_reports_the_gains(mods, sample, tmp_path, capfd):
    bake, headless = mods["bake"], mods["headless"]
    scene = bpy.context.scene
    obj = bpy.data.objects["Building"]
    photos = []
    for name, gains in (("photo", None), ("photo2", (0.6, 0.5, 0.4))):
        path = os.path.join(sample, name + ".jpg")
        if gains is not None:
            tmp = bpy.data.images.load(path)
            view = mods["projection"].PhotoView(name=name, image=tmp, camera=None)
            path = str(tmp_path / "photo2_dark.png")
            _photo_file(bake, view, path, gains)
            bpy.data.images.remove(tmp)
        photo = headless.add_photo(scene, path)
        headless.import_pairs(scene, photo, os.path.join(sample, name + "_pairs.json"))
        headless.solve_photo(scene, photo)
        headless.create_or_update_camera(scene, photo)
        photos.append(photo)
    for o in bpy.context.view_layer.objects:
        o.select_set(o == obj)
    bpy.context.view_layer.objects.active = obj
    scene.linepose.active_photo_index = 0
    capfd.readouterr()
    out = str(tmp_path / "op.png")
    assert bpy.ops.linepose.bake_texture(filepath=out, size=128) == {'FINISHED'}
    text = capfd.readouterr().out
    print(text)
    line = [t for t in text.splitlines() if "Baked 2 photo(s)" in t][-1]
    assert f"{photos[0].name}: reference ×(1.000, 1.000, 1.000)" in line
    gains = [float(x) for x in line.split(f"{photos[1].name}: ×(")[1].split(")")[0].split(",")]
    assert np.allclose(gains, (1 / 0.6, 2.0, 2.5), rtol=0.05), gains  # solved cameras: a little looser
    # the other photo as the reference, then no leveling
    assert bpy.ops.linepose.bake_texture(filepath=out, size=128, reference=photos[1].name) == {'FINISHED'}
    assert f"{photos[1].name}: reference" in capfd.readouterr().out
    assert bpy.ops.linepose.bake_texture(filepath=out, size=128, level=False) == {'FINISHED'}
    text = capfd.readouterr().out
    assert "Colours not levelled" in text and "reference" not in text
