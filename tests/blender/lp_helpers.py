# SPDX-License-Identifier: GPL-3.0-or-later
"""Helpers shared by the Blender tests (a plain module: pytest puts tests/blender, the folder of its conftest.py,
on sys.path)."""

import importlib
import json
import os
import shutil
from dataclasses import dataclass

import bpy
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SAMPLE = os.path.join(ROOT, "examples", "sample")


def copy_sample(tmp_path) -> str:
    """Copy examples/sample into tmp_path/sample (tests never write into the repository); returns the dir."""
    dst = os.path.join(str(tmp_path), "sample")
    shutil.copytree(SAMPLE, dst)
    return dst


def load_json(path):
    with open(path, encoding="utf-8") as fh:
        return json.load(fh)


def rna_snapshot(struct, depth=0):
    """Plain nested data of every RNA property of ``struct`` (PropertyGroups, collections, pointers by name)."""
    out = {}
    for prop in struct.bl_rna.properties:
        k = prop.identifier
        if k == "rna_type":
            continue
        v = getattr(struct, k)
        if prop.type == 'COLLECTION':
            out[k] = [rna_snapshot(item, depth + 1) for item in v]
        elif prop.type == 'POINTER':
            if isinstance(v, bpy.types.PropertyGroup):
                out[k] = rna_snapshot(v, depth + 1)
            else:
                out[k] = None if v is None else v.name
        elif getattr(prop, "is_array", False) or (prop.type in {'FLOAT', 'INT', 'BOOLEAN'} and prop.array_length):
            out[k] = [round(float(x), 6) for x in v]
        elif prop.type == 'FLOAT':
            out[k] = round(float(v), 6)
        else:
            out[k] = v
    return out


def state(scene):
    """Everything a failed operator must leave untouched: the add-on data and the datablock counts."""
    return {
        "linepose": rna_snapshot(scene.linepose),
        "objects": sorted(o.name for o in bpy.data.objects),
        "cameras": len(bpy.data.cameras),
        "images": sorted(i.name for i in bpy.data.images),
        "scene_camera": scene.camera.name if scene.camera else None,
    }


def blender_pixels(scene, cam, X):
    """World points (N, 3) -> project pixels (N, 2) where the Blender camera ``cam`` sees them
    (``world_to_camera_view``: x = u W, y = (1 - v) H)."""
    from bpy_extras.object_utils import world_to_camera_view
    from mathutils import Vector

    W, H = scene.render.resolution_x, scene.render.resolution_y
    out = []
    for p in X:
        u, v, _z = world_to_camera_view(scene, cam, Vector(p))
        out.append((u * W, (1.0 - v) * H))
    return np.array(out)


def add_paired_lines(photo, lines_2d, lines_3d):
    """Add each (2D, 3D) line to ``photo`` (uids 1, 2, …) and pair them through the real operator."""
    for i, (a, b) in enumerate(zip(lines_2d, lines_3d, strict=True)):
        l2, l3 = photo.lines_2d.add(), photo.lines_3d.add()
        l2.uid, l2.p1, l2.p2 = i + 1, a[0].tolist(), a[1].tolist()
        l3.uid, l3.p1, l3.p2 = i + 1, b[0].tolist(), b[1].tolist()
        photo.active_line_2d_index = photo.active_line_3d_index = i
        assert bpy.ops.linepose.pair() == {'FINISHED'}


@dataclass(frozen=True)
class SyntheticPhoto:
    """A photo made from a ``solver.synthetic`` problem.

    photo: the LinePose photo (a generated image of the problem's size, focal length in pixels);
    problem: the ``solver.synthetic.Problem`` with the truth (``R``, ``t``, ``K``, ``lines_2d`` (N, 2, 2),
    ``lines_3d`` (N, 2, 3), ``points_2d`` (M, 2), ``points_3d`` (M, 3)).
    """

    photo: object
    problem: object


def synthetic_photo(linepose, scene, width, height, fx, *, cx=None, cy=None, n_lines=0, n_points=0, seed=0,
                    min_px=60.0, add_lines=True, name="synthetic"):
    """Add a photo of an exact (noise-free) ``solver.synthetic.random_problem`` through the operators.

    The problem has ``n_lines`` line pairs and ``n_points`` point pairs (``seed`` for its random generator,
    ``min_px`` the shortest projected edge). The photo is a new ``width`` × ``height`` image added with
    ``linepose.add_photo_from_image``; its focal length is ``fx`` px, its principal point (cx, cy) when given
    (default: the image centre). With ``add_lines`` the problem's lines are added and paired with
    ``linepose.pair`` (:func:`add_paired_lines`); point pairs are never added (tests add them themselves).
    The solver and its types are the installed add-on's (``linepose.solver``). Returns a :class:`SyntheticPhoto`.
    """
    solver = linepose.solver
    synthetic = importlib.import_module(solver.__name__ + ".synthetic")
    K = solver.Intrinsics(width=width, height=height, fx=fx, cx=cx, cy=cy)
    problem = synthetic.random_problem(np.random.default_rng(seed), n_lines, sigma=0.0, K=K, n_points=n_points,
                                       min_px=min_px)
    img = bpy.data.images.new(name, width, height)
    assert bpy.ops.linepose.add_photo_from_image(image=img.name) == {'FINISHED'}
    photo = scene.linepose.photos[scene.linepose.active_photo_index]
    photo.focal_unit, photo.focal_px = 'PX', fx
    if cx is not None or cy is not None:
        photo.use_custom_principal_point = True
        photo.cx, photo.cy = K.cx, K.cy
    if add_lines:
        add_paired_lines(photo, problem.lines_2d, problem.lines_3d)
    return SyntheticPhoto(photo, problem)


def select_edges_on_segments(obj, segments, tol=1e-4):
    """In Edit Mode of ``obj``: select exactly the edges lying on the given world segments (K, 2, 3)."""
    import bmesh

    bm = bmesh.from_edit_mesh(obj.data)
    mw = np.array(obj.matrix_world)
    for v in bm.verts:
        v.select = False
    for e in bm.edges:
        e.select = False
    for f in bm.faces:
        f.select = False
    count = 0
    for A, B in np.asarray(segments, dtype=float):
        d = B - A
        L = np.linalg.norm(d)
        u = d / L
        for e in bm.edges:
            P = np.array([mw[:3, :3] @ np.array(v.co) + mw[:3, 3] for v in e.verts])
            s = (P - A) @ u
            off = np.linalg.norm(P - A - np.outer(s, u), axis=1)
            if np.all(off < tol) and np.all(s > -tol) and np.all(s < L + tol):
                e.select = True
                for v in e.verts:
                    v.select = True
                count += 1
    bm.select_flush(True)
    bmesh.update_edit_mesh(obj.data)
    return count


def enter_edit_mode(obj):
    for o in bpy.context.view_layer.objects:
        o.select_set(False)
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    bpy.ops.object.mode_set(mode='EDIT')
    bpy.ops.mesh.select_mode(type='EDGE')
