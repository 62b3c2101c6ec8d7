# SPDX-License-Identifier: GPL-3.0-or-later
"""3D lines from Edit Mode selections: world coordinates, collinear chains -> one line, two vertices."""

import bmesh
import bpy
import numpy as np
import pytest
from lp_helpers import enter_edit_mode, state
from mathutils import Euler, Matrix, Vector


def _polyline_object(name, points, edges):
    me = bpy.data.meshes.new(name)
    me.from_pydata([tuple(p) for p in points], edges, [])
    ob = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(ob)
    return ob


def _select(ob, edge_ids=(), vert_ids=()):
    bm = bmesh.from_edit_mesh(ob.data)
    bm.verts.ensure_lookup_table()
    bm.edges.ensure_lookup_table()
    for e in bm.edges:
        e.select = False
    for v in bm.verts:
        v.select = False
    for i in edge_ids:
        bm.edges[i].select = True
        for v in bm.edges[i].verts:
            v.select = True
    for i in vert_ids:
        bm.verts[i].select = True
    bm.select_history.clear()
    bmesh.update_edit_mesh(ob.data)


@pytest.fixture
def photo(scene):
    img = bpy.data.images.new("img", 64, 48)
    bpy.ops.linepose.add_photo_from_image(image=img.name)
    return scene.linepose.photos[0]


# vertices 0-3 on a straight line (3 edges), 4 bends away, 5-6 cross vertex 1 in another direction
POINTS = [(0, 0, 0), (1, 0, 0), (2, 0, 0), (3.5, 0, 0), (4, 1, 0), (1, -1, 0), (1, 1, 0)]
EDGES = [(0, 1), (1, 2), (2, 3), (3, 4), (5, 1), (1, 6)]


def _world(ob, i):
    return np.array(ob.matrix_world @ Vector(POINTS[i]))


def test_collinear_chain_is_one_line_in_world_coordinates(photo):
    ob = _polyline_object("poly", POINTS, EDGES)
    ob.matrix_world = Matrix.LocRotScale(Vector((1, 2, 3)), Euler((0.3, -0.2, 1.1)), Vector((2, 2, 2)))
    enter_edit_mode(ob)
    _select(ob, edge_ids=[0, 1, 2])
    assert bpy.ops.linepose.add_lines_3d() == {'FINISHED'}
    assert len(photo.lines_3d) == 1
    ln = photo.lines_3d[0]
    ends = np.array([ln.p1, ln.p2])
    want = np.array([_world(ob, 0), _world(ob, 3)])
    assert np.allclose(ends, want, atol=1e-5) or np.allclose(ends[::-1], want, atol=1e-5)
    assert ln.source == "poly" and ln.uid == 1


def test_bend_and_cross_split_lines(photo):
    ob = _polyline_object("poly", POINTS, EDGES)
    enter_edit_mode(ob)
    _select(ob, edge_ids=[0, 1, 2, 3, 4, 5])  # chain 0-3, bent edge 3-4, crossing chain 5-1-6
    assert bpy.ops.linepose.add_lines_3d() == {'FINISHED'}
    got = sorted(tuple(sorted([tuple(np.round(ln.p1, 4)), tuple(np.round(ln.p2, 4))])) for ln in photo.lines_3d)
    want = sorted(tuple(sorted([tuple(map(float, POINTS[a])), tuple(map(float, POINTS[b]))]))
                  for a, b in [(0, 3), (3, 4), (5, 6)])
    assert got == want
    assert sorted(ln.uid for ln in photo.lines_3d) == [1, 2, 3]
    # the same selection again adds nothing (and says so)
    before = state(bpy.context.scene)
    assert bpy.ops.linepose.add_lines_3d() == {'CANCELLED'}
    assert state(bpy.context.scene) == before


def test_two_selected_vertices_make_a_line(photo):
    ob = _polyline_object("poly", POINTS, EDGES)
    enter_edit_mode(ob)
    bpy.ops.mesh.select_mode(type='VERT')
    _select(ob, vert_ids=[0, 4])  # not connected by an edge
    assert bpy.ops.linepose.add_lines_3d() == {'FINISHED'}
    ln = photo.lines_3d[0]
    assert np.allclose([ln.p1, ln.p2], [POINTS[0], POINTS[4]], atol=1e-6)


def test_lines_from_several_objects_in_edit_mode(photo):
    a = _polyline_object("a", POINTS, EDGES)
    b = _polyline_object("b", POINTS, EDGES)
    b.location = (0, 0, 5)
    bpy.context.view_layer.update()
    for o in (a, b):
        o.select_set(True)
    bpy.context.view_layer.objects.active = a
    bpy.ops.object.mode_set(mode='EDIT')
    _select(a, edge_ids=[3])
    _select(b, edge_ids=[3])
    assert bpy.ops.linepose.add_lines_3d() == {'FINISHED'}
    assert sorted(ln.source for ln in photo.lines_3d) == ["a", "b"]
    zs = sorted(round(ln.p1[2], 6) for ln in photo.lines_3d)
    assert zs == [0.0, 5.0]


def test_remove_line_removes_its_pairs(photo):
    ob = _polyline_object("poly", POINTS, EDGES)
    enter_edit_mode(ob)
    _select(ob, edge_ids=[3])
    bpy.ops.linepose.add_lines_3d()
    l2 = photo.lines_2d.add()
    l2.uid, l2.p1, l2.p2 = 1, (1, 2), (30, 40)
    assert bpy.ops.linepose.pair() == {'FINISHED'} and len(photo.pairs) == 1
    assert bpy.ops.linepose.remove_line_3d() == {'FINISHED'}
    assert len(photo.lines_3d) == 0 and len(photo.pairs) == 0 and len(photo.lines_2d) == 1
