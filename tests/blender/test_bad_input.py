# SPDX-License-Identifier: GPL-3.0-or-later
"""Bad input gives a readable report ({'ERROR'} -> RuntimeError from bpy.ops in scripts) and changes nothing."""

import json
import os
import shutil

import bpy
import pytest
from lp_helpers import enter_edit_mode, state


def _photo_with_pairs(d, n=None):
    bpy.ops.linepose.import_pairs(filepath=os.path.join(d, "photo_pairs.json"))
    photo = bpy.context.scene.linepose.photos[0]
    if n is not None:
        for i in range(n, len(photo.pairs)):
            photo.pairs[i].enabled = False
    return photo


def _fails(op, match, **kw):
    scene = bpy.context.scene
    before = state(scene)
    with pytest.raises(RuntimeError, match=match):
        op(**kw)
    assert state(scene) == before


def test_no_mesh_in_edit_mode(sample):
    _photo_with_pairs(sample)
    _fails(bpy.ops.linepose.add_lines_3d, "Enter Edit Mode")
    # the plain function used by scripts says it too
    from bl_ext.user_default.linepose.linepose_addon import headless

    with pytest.raises(headless.LinePoseError, match="No mesh in Edit Mode"):
        headless.add_lines_3d_from_edit_mesh(bpy.context, bpy.context.scene.linepose.photos[0])


def test_no_edge_selected(sample):
    _photo_with_pairs(sample)
    enter_edit_mode(bpy.data.objects["Building"])
    bpy.ops.mesh.select_all(action='DESELECT')
    _fails(bpy.ops.linepose.add_lines_3d, r"No edge selected.*0 vertices selected")
    bpy.ops.mesh.select_mode(type='VERT')
    bpy.ops.mesh.select_all(action='SELECT')
    bpy.ops.mesh.select_mode(type='EDGE')  # all edges selected -> fine; now only 3 loose vertices
    bpy.ops.mesh.select_all(action='DESELECT')
    import bmesh

    bm = bmesh.from_edit_mesh(bpy.data.objects["Building"].data)
    bm.verts.ensure_lookup_table()
    for v in (bm.verts[0], bm.verts[5], bm.verts[12]):
        v.select = True
    bmesh.update_edit_mesh(bpy.data.objects["Building"].data)
    _fails(bpy.ops.linepose.add_lines_3d, r"3 vertices selected")


def test_too_few_pairs(sample):
    _photo_with_pairs(sample, n=2)
    _fails(bpy.ops.linepose.solve, "too few pairs")


def test_degenerate_pairs_report(sample):
    photo = _photo_with_pairs(sample)
    for p in photo.pairs:  # every pair uses the same 3D line: no pose can be determined
        p.line_3d_uid = photo.pairs[0].line_3d_uid
    scene = bpy.context.scene
    before = state(scene)
    with pytest.raises(RuntimeError) as info:
        bpy.ops.linepose.solve()
    assert "Traceback" not in str(info.value)
    assert state(scene) == before


def test_image_missing_on_disk(sample, tmp_path):
    _fails(bpy.ops.linepose.add_photo, "Image file not found", filepath=os.path.join(sample, "nope.jpg"))
    # not an image at all
    _fails(bpy.ops.linepose.add_photo, "Cannot load image|no pixels", filepath=os.path.join(sample, "truth.json"))
    # a saved file whose photo was deleted afterwards
    moved = os.path.join(str(tmp_path), "photo_copy.jpg")
    shutil.copy(os.path.join(sample, "photo.jpg"), moved)
    bpy.ops.linepose.add_photo(filepath=moved)
    bpy.ops.linepose.import_pairs(filepath=os.path.join(sample, "photo_pairs.json"))
    blend = os.path.join(str(tmp_path), "scene.blend")
    bpy.ops.wm.save_as_mainfile(filepath=blend)
    os.remove(moved)
    bpy.ops.wm.open_mainfile(filepath=blend)
    _fails(bpy.ops.linepose.solve, "missing on disk")
    _fails(bpy.ops.linepose.export_pairs, "missing on disk", filepath=os.path.join(str(tmp_path), "x.json"))


def test_malformed_json(sample, tmp_path):
    bad = os.path.join(str(tmp_path), "bad.json")
    with open(bad, "w") as fh:
        fh.write("{ this is not json")
    _fails(bpy.ops.linepose.import_pairs, "not valid JSON", filepath=bad)
    _photo_with_pairs(sample)  # with a photo holding lines, a failed import must keep them
    _fails(bpy.ops.linepose.import_pairs, "not valid JSON", filepath=bad)
    wrong = os.path.join(str(tmp_path), "wrong.json")
    with open(wrong, "w") as fh:
        json.dump({"format": "linepose-pairs/1", "image": {"width": 10, "height": 10}, "pairs": [{"image": [1]}]}, fh)
    _fails(bpy.ops.linepose.import_pairs, "pair", filepath=wrong)
    _fails(bpy.ops.linepose.import_pairs, "cannot read", filepath=os.path.join(str(tmp_path), "missing.json"))
    # a valid file for another image size
    with open(os.path.join(sample, "photo_pairs.json")) as fh:
        data = json.load(fh)
    data["image"]["width"] = 640
    other = os.path.join(str(tmp_path), "other.json")
    with open(other, "w") as fh:
        json.dump(data, fh)
    _fails(bpy.ops.linepose.import_pairs, f"for a 640x{data['image']['height']} image", filepath=other)
    data["image"]["width"] = bpy.context.scene.linepose.photos[0].image.size[0]
    data["intrinsics"] = {"fx": 900.0, "fy": 950.0}
    with open(other, "w") as fh:
        json.dump(data, fh)
    _fails(bpy.ops.linepose.import_pairs, "needs fx == fy", filepath=other)
