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


def _mark(ob, verts=(), edges=(), hidden=()):
    """In Object Mode: select exactly ``verts`` and ``edges`` (with their vertices) of ``ob``'s mesh and hide the
    ``hidden`` vertices with their edges; Edit Mode starts from these flags."""
    me = ob.data
    for i, v in enumerate(me.vertices):
        v.select, v.hide = i in verts, i in hidden
    for i, e in enumerate(me.edges):
        e.select = i in edges
        e.hide = any(k in hidden for k in e.vertices)
        for k in e.vertices if e.select else ():
            me.vertices[k].select = True


def _world(ob, i):
    return np.array(ob.matrix_world @ Vector(POINTS[i]))


@pytest.mark.usefixtures("scene")
def test_world_coordinates_hidden_left_out_several_objects(selection):
    a = _mesh_object("A", Matrix.LocRotScale(Vector((1, 2, 3)), Euler((0.3, -0.2, 1.1)), Vector((2, 2, 2))))
    b = _mesh_object("B", Matrix.Translation((0, 0, 5)))
    c = _mesh_object("C", Matrix.Identity(4))            # stays in Object Mode: not read
    _mark(a, verts=[4], edges=[0, 1])
    _mark(b, verts=[0, 3], edges=[2], hidden=[3])         # vertex 3 and its edges 2, 3 hidden, vertex 2 not
    _edit([a, b])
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
    _mark(a, verts=[3])
    _edit([a])
    X, name = headless.selected_vertex(bpy.context)
    assert name == "A" and np.allclose(X, selection.selected_points(bpy.context)[0]) \
        and np.allclose(X, _world(a, 3), atol=1e-6)
    bpy.ops.object.mode_set(mode='OBJECT')
    _mark(a, edges=[0, 1])                                # a straight chain: one 3D line, its two ends
    bpy.ops.object.mode_set(mode='EDIT')
    uids = headless.add_lines_3d_from_edit_mesh(bpy.context, photo)
    ln = photo.lines_3d[0]
    ends, want = np.array([ln.p1, ln.p2]), np.array([_world(a, 0), _world(a, 2)])
    assert len(uids) == 1
    assert np.allclose(ends, want, atol=1e-5) or np.allclose(ends, want[::-1], atol=1e-5)
    with pytest.raises(headless.LinePoseError, match="more than one vertex"):
        headless.selected_vertex(bpy.context)
