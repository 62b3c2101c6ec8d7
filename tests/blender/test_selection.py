# SPDX-License-Identifier: GPL-3.0-or-later
"""The one Edit Mode selection reader (linepose_addon/core/selection.py), used by 3D lines, point pairs and
"Pair with Selected Edge": world coordinates, hidden elements left out, several objects, objects in Object
Mode ignored, and the three users agreeing on one selection."""

import importlib

import bpy
import numpy as np
import pytest
from mathutils import Euler, Matrix, Vector

POINTS = [(0, 0, 0), (1, 0, 0), (2, 0, 0), (2, 1, 0), (0, 1, 0)]
EDGES = [(0, 1), (1, 2), (2, 3), (3, 4)]


@pytest.fixture
def selection(linepose):
    return importlib.import_module(linepose.__name__ + ".linepose_addon.core.selection")


def _mesh_object(name, matrix):
    me = bpy.data.meshes.new(name)
    me.from_pydata(POINTS, EDGES, [])
    ob = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(ob)
    ob.matrix_world = matrix
    return ob


def _edit(objs):
    vl = bpy.context.view_layer
    vl.update()
    for o in vl.objects:
        o.select_set(o in objs)
    vl.objects.active = objs[0]
    bpy.ops.object.mode_set(mode='EDIT')


def _set(ob, verts=(), edges=(), hidden=()):
    """Select exactly ``verts`` and ``edges`` (with their vertices) of ``ob`` and hide ``hidden`` vertices."""
    import bmesh  # (importable once bpy is)

    bm = bmesh.from_edit_mesh(ob.data)
    bm.verts.ensure_lookup_table()
    bm.edges.ensure_lookup_table()
    for e in bm.edges:
        e.select = False
    for v in bm.verts:
        v.select = False
    for i in edges:
        bm.edges[i].select = True
        for v in bm.edges[i].verts:
            v.select = True
    for i in verts:
        bm.verts[i].select = True
    for i in hidden:
        bm.verts[i].hide = True
        for e in bm.verts[i].link_edges:
            e.hide = True
    bmesh.update_edit_mesh(ob.data)


def _world(ob, i):
    return np.array(ob.matrix_world @ Vector(POINTS[i]))


@pytest.mark.usefixtures("scene")
def test_world_coordinates_hidden_left_out_several_objects(selection):
    a = _mesh_object("A", Matrix.LocRotScale(Vector((1, 2, 3)), Euler((0.3, -0.2, 1.1)), Vector((2, 2, 2))))
    b = _mesh_object("B", Matrix.Translation((0, 0, 5)))
    c = _mesh_object("C", Matrix.Identity(4))            # stays in Object Mode: not read
    _edit([a, b])
    _set(a, verts=[4], edges=[0, 1], hidden=[])
    _set(b, verts=[0, 3], edges=[2], hidden=[3])          # vertex 3 and its edges 2, 3 hidden, vertex 2 not
    assert [o.name for o in selection.edit_mesh_objects(bpy.context)] == ["A", "B"]
    sa, sb = selection.read_selection(bpy.context)
    assert (sa.name, sb.name) == ("A", "B") and c.mode == 'OBJECT'
    assert np.allclose(sa.points, [_world(a, i) for i in (0, 1, 2, 4)], atol=1e-6)
    ends = sa.positions[sa.edges]
    assert np.allclose(ends, [[_world(a, 0), _world(a, 1)], [_world(a, 1), _world(a, 2)]], atol=1e-6)
    assert np.allclose(sb.points, [_world(b, 0), _world(b, 2)], atol=1e-6) and sb.edges.shape == (0, 2)
    allp = selection.selected_points(bpy.context)
    assert allp.shape == (6, 3) and np.allclose(allp[4:], sb.points)


@pytest.mark.usefixtures("scene")
def test_no_mesh_in_edit_mode_reads_nothing(selection):
    _mesh_object("A", Matrix.Identity(4))
    assert selection.read_selection(bpy.context) == []
    assert selection.selected_points(bpy.context).shape == (0, 3)


def test_the_three_users_agree(linepose, scene, selection):
    headless = linepose.linepose_addon.headless
    a = _mesh_object("A", Matrix.LocRotScale(Vector((0.5, -1, 2)), Euler((0.1, 0.7, -0.4)), Vector((1, 3, 1))))
    img = bpy.data.images.new("img", 64, 48)
    photo = headless.add_photo(scene, image=img)
    _edit([a])
    _set(a, verts=[3])
    X, name = headless.selected_vertex(bpy.context)
    assert name == "A" and np.allclose(X, selection.selected_points(bpy.context)[0]) \
        and np.allclose(X, _world(a, 3), atol=1e-6)
    _set(a, edges=[0, 1])                                 # a straight chain: one 3D line, its two ends
    uids = headless.add_lines_3d_from_edit_mesh(bpy.context, photo)
    ln = photo.lines_3d[0]
    ends, want = np.array([ln.p1, ln.p2]), np.array([_world(a, 0), _world(a, 2)])
    assert len(uids) == 1
    assert np.allclose(ends, want, atol=1e-5) or np.allclose(ends, want[::-1], atol=1e-5)
    with pytest.raises(headless.LinePoseError, match="more than one vertex"):
        headless.selected_vertex(bpy.context)
