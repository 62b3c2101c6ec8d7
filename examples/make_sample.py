# SPDX-License-Identifier: GPL-3.0-or-later
"""Build the shipped sample: a textured building, "photos" of it rendered by Cycles, and their line pairs.

Run under Blender, or with the bpy wheel (Python 3.11)::

    blender --background --factory-startup --python examples/make_sample.py -- [--out DIR]
    python examples/make_sample.py [--out examples/sample] [--samples 16] [--seed 7]

The shipped files were made with Blender 4.3: a .blend written by Blender 5.x cannot be opened by Blender 4.x,
and the extension supports Blender 4.2+, so regenerate the sample with a 4.x Blender.

What it writes into ``--out``:

- ``building.blend``  the model the user starts from: object ``Building`` (house body, gable roof, a porch that
  hides part of the facade, a chimney; a UV map ``UVMap``; a plain material; a non-identity world transform),
  object ``GardenWall`` (a separate occluder in front of the facade) and ``Ground``. No photo camera in it.
- ``texture.png``  the true texture of ``Building`` in its UV layout (what a perfect bake would recover).
- ``photo.jpg``, ``photo2.jpg``  Cycles renders of the textured building from two cameras the runtime code
  never sees (emission-only materials, "Standard" view transform: photo pixel = texture colour).
- ``photo_pairs.json``, ``photo2_pairs.json``  ``linepose-pairs/1``: image line <-> world line pairs, the 2D lines
  taken from the model's edges projected through the true camera, then cut to a visible, partial piece (as a
  user would draw it) and perturbed by Gaussian noise (``--noise`` px, default 0.7); intrinsics included.
- ``truth.json``  the true cameras (for tests and benchmarks only; the add-on never reads it).

Pixel convention: origin at the image's top-left corner, x right, y down (DEVELOPERS.md).
"""

import argparse
import json
import math
import os
import sys

import bpy
import numpy as np
from mathutils import Matrix, Vector
from mathutils.bvhtree import BVHTree

WIDTH, HEIGHT = 1280, 960
LENS_MM, SENSOR_MM = 967.74 * 36.0 / 1280.0, 36.0  # fx = 967.74 px, the seed paper's camera
TEX_SIZE = 1024

# Building placement (object -> world): rotated about Z, moved off the origin.
OBJ_LOCATION = (2.0, 1.0, 0.0)
OBJ_ROTATION_Z_DEG = 25.0

# The two photo cameras, in the building's local frame: (position, look-at target, roll in degrees).
CAMERAS = {
    "photo": ((-5.0, -12.0, 3.8), (0.3, -1.5, 3.0), 2.0),
    "photo2": ((9.5, -9.5, 6.0), (0.5, -1.0, 3.2), -3.0),
}


def _args(argv):
    if "--" in argv:
        argv = argv[argv.index("--") + 1:]
    else:
        argv = argv[1:]
    here = os.path.dirname(os.path.abspath(__file__))
    p = argparse.ArgumentParser(description="Build the LinePose sample scene, photos and pairs.")
    p.add_argument("--out", default=os.path.join(here, "sample"))
    p.add_argument("--samples", type=int, default=16, help="Cycles samples per pixel of the photos")
    p.add_argument("--noise", type=float, default=0.7, help="std of the 2D endpoint noise, px")
    p.add_argument("--seed", type=int, default=7)
    p.add_argument("--width", type=int, default=WIDTH)
    p.add_argument("--height", type=int, default=HEIGHT)
    p.add_argument("--tex-size", type=int, default=TEX_SIZE)
    p.add_argument("--camera", action="append", default=[], metavar="NAME=X,Y,Z",
                   help="move a photo camera (building frame), e.g. photo=-6,-14,4")
    return p.parse_args(argv)


# ----------------------------------------------------------------------------------------------------------
# geometry


def _box(x0, x1, y0, y1, z0, z1, skip=()):
    """Vertices and outward faces of an axis-aligned box; ``skip`` names faces to leave out."""
    v = [(x0, y0, z0), (x1, y0, z0), (x1, y1, z0), (x0, y1, z0),
         (x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)]
    faces = {
        "bottom": (0, 3, 2, 1), "top": (4, 5, 6, 7),
        "front": (0, 1, 5, 4), "back": (2, 3, 7, 6),
        "left": (3, 0, 4, 7), "right": (1, 2, 6, 5),
    }
    return v, [f for name, f in faces.items() if name not in skip]


# walls of the house body, each seen from outside: (corner at ground level, direction to the right, width,
# windows (s0, s1, z0, z1) in metres along the wall / up, gable apex or None)
Z_BREAKS = (0.0, 1.0, 2.2, 3.2, 4.4, 5.0)
WALLS = (
    ((-4, -3, 0), (1, 0, 0), 8.0, ((0.8, 2.0, 3.2, 4.4), (3.4, 4.6, 3.2, 4.4), (6.0, 7.2, 3.2, 4.4),
                                   (0.8, 2.0, 1.0, 2.2), (6.0, 7.2, 1.0, 2.2)), False),   # front (-Y)
    ((4, -3, 0), (0, 1, 0), 6.0, ((1.2, 2.4, 1.0, 2.2), (3.6, 4.8, 1.0, 2.2), (1.2, 2.4, 3.2, 4.4),
                                  (3.6, 4.8, 3.2, 4.4)), True),                          # right (+X)
    ((4, 3, 0), (-1, 0, 0), 8.0, (), False),                                             # back (+Y)
    ((-4, 3, 0), (0, -1, 0), 6.0, ((1.5, 2.7, 1.0, 2.2), (3.3, 4.5, 3.2, 4.4)), True),    # left (-X)
)
WALL_HEIGHT, RIDGE_HEIGHT, RECESS = 5.0, 7.5, 0.2


def _wall(face, origin, right, width, windows, gable):
    """The faces of one wall of WALLS (through ``face(points, want_normal)``): the wall split around its windows,
    each window recessed by RECESS with its sill, lintel and reveals, the gable up to the ridge; returns the
    wall's eave points."""
    up = Vector((0, 0, 1))
    O, e = Vector(origin), Vector(right)
    n = e.cross(up)

    def at(s, z, depth=0.0):
        return O + e * s + up * z - n * depth

    s_breaks = sorted({0.0, width, *[w[0] for w in windows], *[w[1] for w in windows]})
    eave = [at(s, WALL_HEIGHT) for s in s_breaks]
    for s0, s1 in zip(s_breaks, s_breaks[1:]):
        for z0, z1 in zip(Z_BREAKS, Z_BREAKS[1:]):
            inside = any(w[0] <= s0 and s1 <= w[1] and w[2] <= z0 and z1 <= w[3] for w in windows)
            if not inside:
                face([at(s0, z0), at(s1, z0), at(s1, z1), at(s0, z1)], n)
    for s0, s1, z0, z1 in windows:
        face([at(s0, z0, RECESS), at(s1, z0, RECESS), at(s1, z1, RECESS), at(s0, z1, RECESS)], n)
        face([at(s0, z0), at(s1, z0), at(s1, z0, RECESS), at(s0, z0, RECESS)], up)        # sill
        face([at(s0, z1), at(s1, z1), at(s1, z1, RECESS), at(s0, z1, RECESS)], -up)       # lintel
        face([at(s0, z0), at(s0, z1), at(s0, z1, RECESS), at(s0, z0, RECESS)], e)         # left reveal
        face([at(s1, z0), at(s1, z1), at(s1, z1, RECESS), at(s1, z0, RECESS)], -e)        # right reveal
    if gable:
        face([at(s, WALL_HEIGHT) for s in s_breaks] + [at(width / 2, RIDGE_HEIGHT)], n)
    return eave


def _building_mesh():
    """House body with recessed windows, gable roof, a porch (hides part of the facade) and a chimney."""
    import bmesh

    bm = bmesh.new()

    def face(points, want_normal):
        pts = [Vector(p) for p in points]
        n = Vector((0.0, 0.0, 0.0))
        for a, b in zip(pts, pts[1:] + pts[:1]):  # Newell's normal
            n += Vector(((a.y - b.y) * (a.z + b.z), (a.z - b.z) * (a.x + b.x), (a.x - b.x) * (a.y + b.y)))
        if n.dot(Vector(want_normal)) < 0:
            pts.reverse()
        bm.faces.new([bm.verts.new(p) for p in pts])

    eaves = {}
    for origin, right, width, windows, gable in WALLS:
        eaves[tuple(origin)] = _wall(face, origin, right, width, windows, gable)
    front_eave = eaves[(-4, -3, 0)]
    face(front_eave + [Vector((4, 0, RIDGE_HEIGHT)), Vector((-4, 0, RIDGE_HEIGHT))], (0, -2.5, 3))
    face(eaves[(4, 3, 0)] + [Vector((-4, 0, RIDGE_HEIGHT)), Vector((4, 0, RIDGE_HEIGHT))], (0, 2.5, 3))
    # porch in front of the door: open at the back (against the wall) and at the bottom
    for vs, fs in (_box(-1.6, 1.4, -5.2, -3.0, 0.0, 2.8, skip=("back", "bottom")),
                   _box(1.8, 2.7, 0.6, 1.5, 5.5, 8.6, skip=("bottom",))):   # and a chimney
        base = [bm.verts.new(v) for v in vs]
        for f in fs:
            bm.faces.new([base[i] for i in f])
    bmesh.ops.remove_doubles(bm, verts=bm.verts, dist=1e-5)
    me = bpy.data.meshes.new("Building")
    bm.to_mesh(me)
    bm.free()
    me.validate()
    me.update()
    return me


def feature_edges(me, min_angle_deg=20.0):
    """Indices of the edges a user could see as lines: boundary edges and edges between faces that meet at
    more than ``min_angle_deg`` (not the edges that merely split a flat wall)."""
    normals = {}
    for p in me.polygons:
        for k in p.edge_keys:
            normals.setdefault(k, []).append(p.normal.copy())
    cos_max = math.cos(math.radians(min_angle_deg))
    out = []
    for e in me.edges:
        ns = normals.get(e.key, [])
        if len(ns) != 2 or ns[0].dot(ns[1]) < cos_max:
            out.append(e.index)
    return out


def _object_matrix():
    return Matrix.Translation(OBJ_LOCATION) @ Matrix.Rotation(math.radians(OBJ_ROTATION_Z_DEG), 4, "Z")


def _smart_uv(obj):
    bpy.context.view_layer.objects.active = obj
    for o in bpy.context.view_layer.objects:
        o.select_set(o == obj)
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.mesh.select_all(action="SELECT")
    bpy.ops.uv.smart_project(angle_limit=math.radians(66.0), island_margin=0.01, area_weight=0.0,
                             correct_aspect=True, scale_to_bounds=False)
    bpy.ops.object.mode_set(mode="OBJECT")


# ----------------------------------------------------------------------------------------------------------
# the true texture


def _srgb_to_linear(c):
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def make_texture(size, rng):
    """(size, size, 3) sRGB texture in [0, 1], row 0 = bottom (Blender image order): blocks with mortar,
    per-block colours and a slow colour drift, so misregistration by a few texels shows in the PSNR."""
    y, x = np.mgrid[0:size, 0:size].astype(np.float64)
    n_rows = 40
    row_h = size / n_rows
    brick_w = size / 16.0
    row = np.floor(y / row_h)
    xs = x + (row % 2) * brick_w * 0.5
    col = np.floor(xs / brick_w)
    n_cols = int(size / brick_w) + 2
    palette = np.array([[0.62, 0.30, 0.22], [0.70, 0.42, 0.28], [0.52, 0.26, 0.20],
                        [0.80, 0.70, 0.52], [0.45, 0.48, 0.55], [0.66, 0.55, 0.36]])
    idx = rng.integers(0, len(palette), size=(n_rows + 1, n_cols + 1))
    jitter = rng.uniform(-0.07, 0.07, size=(n_rows + 1, n_cols + 1, 3))
    ri = row.astype(int).clip(0, n_rows)
    ci = col.astype(int).clip(0, n_cols)
    img = palette[idx[ri, ci]] + jitter[ri, ci]
    drift = 0.08 * np.stack([np.sin(2 * np.pi * x / size * 1.5), np.cos(2 * np.pi * y / size * 2.0),
                             np.sin(2 * np.pi * (x + y) / size)], axis=-1)
    img = img + drift
    fy = (y % row_h) / row_h
    fx = (xs % brick_w) / brick_w
    mortar = (fy < 0.12) | (fx < 0.06)
    img[mortar] = (0.86, 0.84, 0.80)
    return np.clip(img, 0.0, 1.0)


def _image_from_array(name, rgb, colorspace="sRGB"):
    h, w, _ = rgb.shape
    img = bpy.data.images.new(name, width=w, height=h, alpha=False, float_buffer=False)
    img.colorspace_settings.name = colorspace
    px = np.ones((h, w, 4), dtype=np.float32)
    px[..., :3] = rgb
    img.pixels.foreach_set(px.ravel())
    img.update()
    return img


# ----------------------------------------------------------------------------------------------------------
# materials


def _use_nodes(idblock):
    """Give a material or world its node tree (``use_nodes`` is deprecated from Blender 5.0, where it always has
    one; the demo runs on 4.2 too)."""
    if bpy.app.version < (5, 0, 0):
        idblock.use_nodes = True


def emission_material(name, build):
    """A material emitting (strength 1) the colour that ``build(node_tree, color_socket)`` wires in."""
    mat = bpy.data.materials.new(name)
    _use_nodes(mat)
    nt = mat.node_tree
    nt.nodes.clear()
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    em = nt.nodes.new("ShaderNodeEmission")
    em.inputs["Strength"].default_value = 1.0
    nt.links.new(em.outputs["Emission"], out.inputs["Surface"])
    build(nt, em.inputs["Color"])
    return mat


def _plain_material(name, rgb):
    mat = bpy.data.materials.new(name)
    _use_nodes(mat)
    bsdf = mat.node_tree.nodes.get("Principled BSDF")
    if bsdf is not None:
        bsdf.inputs["Base Color"].default_value = (*rgb, 1.0)
        bsdf.inputs["Roughness"].default_value = 0.8
    mat.diffuse_color = (*rgb, 1.0)
    return mat


# ----------------------------------------------------------------------------------------------------------
# cameras and pairs


def _look_at_matrix(pos, target, roll_deg):
    pos, target = Vector(pos), Vector(target)
    q = (target - pos).to_track_quat("-Z", "Y")
    M = q.to_matrix().to_4x4() @ Matrix.Rotation(math.radians(roll_deg), 4, "Z")
    M.translation = pos
    return M


def intrinsics_of(width, height):
    fx = LENS_MM / SENSOR_MM * max(width, height)
    return {"fx": fx, "fy": fx, "cx": width / 2.0, "cy": height / 2.0}


def pose_of(M):
    """CV pose (R world->camera, t) of a Blender camera matrix_world (same algebra as camera.py)."""
    D = np.diag([1.0, -1.0, -1.0])
    M = np.array(M, dtype=np.float64)
    R = (M[:3, :3] @ D).T
    C = M[:3, 3]
    return R, -R @ C


def project(R, t, K, X):
    Xc = (R @ np.asarray(X, dtype=np.float64).T).T + t
    return np.stack([K["fx"] * Xc[:, 0] / Xc[:, 2] + K["cx"], K["fy"] * Xc[:, 1] / Xc[:, 2] + K["cy"]],
                    axis=-1), Xc[:, 2]


def scene_bvh(objects):
    """BVH of the world-space faces of ``objects`` (for ray casting the truth)."""
    verts, polys = [], []
    for obj in objects:
        M = obj.matrix_world
        base = len(verts)
        verts.extend(M @ v.co for v in obj.data.vertices)
        polys.extend([base + i for i in p.vertices] for p in obj.data.polygons)
    return BVHTree.FromPolygons(verts, polys, epsilon=0.0)


def make_pairs(obj, occluders, M_cam, K, width, height, rng, noise_px, n_samples=80, world="edge"):
    """Image/world line pairs from the object's edges seen by the camera (see module docstring).

    ``world="edge"``: the world line is the whole mesh edge (what picking the edge in Edit Mode gives);
    ``"visible"``: only the piece of it the camera sees (as picking two points on it would give).
    """
    R, t = pose_of(M_cam)
    C = np.array(M_cam.translation)
    bvh = scene_bvh(occluders)
    Mw = obj.matrix_world
    pairs = []
    for ei in feature_edges(obj.data):
        e = obj.data.edges[ei]
        A = np.array(Mw @ obj.data.vertices[e.vertices[0]].co)
        B = np.array(Mw @ obj.data.vertices[e.vertices[1]].co)
        s = np.linspace(0.02, 0.98, n_samples)
        P = A[None] + s[:, None] * (B - A)[None]
        uv, z = project(R, t, K, P)
        ok = (z > 0.1) & (uv[:, 0] > 8) & (uv[:, 0] < width - 8) & (uv[:, 1] > 8) & (uv[:, 1] < height - 8)
        for i in np.nonzero(ok)[0]:
            d = P[i] - C
            dist = float(np.linalg.norm(d))
            hit = bvh.ray_cast(Vector(C), Vector(d / dist), dist * (1.0 - 1e-3))
            if hit[0] is not None:
                ok[i] = False
        # longest run of visible samples
        best, cur, start, best_start = 0, 0, 0, 0
        for i, v in enumerate(ok):
            if v:
                if cur == 0:
                    start = i
                cur += 1
                if cur > best:
                    best, best_start = cur, start
            else:
                cur = 0
        if best < 2:
            continue
        s0, s1 = s[best_start], s[best_start + best - 1]
        length_px = float(np.linalg.norm(uv[best_start + best - 1] - uv[best_start]))
        if length_px < 60.0:
            continue
        # a user draws a part of the visible piece
        frac = rng.uniform(0.55, 0.9)
        a = rng.uniform(0.0, 1.0 - frac)
        u0 = s0 + (s1 - s0) * a
        u1 = s0 + (s1 - s0) * (a + frac)
        ends = np.stack([A + u0 * (B - A), A + u1 * (B - A)])
        img, _ = project(R, t, K, ends)
        img = img + rng.normal(0.0, noise_px, size=img.shape)
        if world == "visible":
            A, B = A + s0 * (B - A), A + s1 * (B - A)
        pairs.append({"image": img.round(3).tolist(), "world": [A.round(6).tolist(), B.round(6).tolist()]})
    return pairs


def bake_into(scene, obj, mat, img, bake_type="EMIT", margin=0, uv_map="UVMap"):
    """Cycles-bake ``obj`` (every slot showing ``mat``) into ``img``; the object's materials are put back."""
    tex = mat.node_tree.nodes.new("ShaderNodeTexImage")
    tex.image = img
    mat.node_tree.nodes.active = tex
    saved = [s.material for s in obj.material_slots]
    for s in obj.material_slots:
        s.material = mat
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = 1
    for o in bpy.context.view_layer.objects:
        o.select_set(o == obj)
    bpy.context.view_layer.objects.active = obj
    try:
        bpy.ops.object.bake(type=bake_type, margin=margin, use_clear=True, target="IMAGE_TEXTURES", uv_layer=uv_map)
    finally:
        for s, m in zip(obj.material_slots, saved):
            s.material = m


def texel_positions(scene, obj, size, uv_map="UVMap"):
    """(size, size, 3) world position of every texel of ``obj``'s UV layout (Cycles POSITION bake, row 0 =
    bottom)."""
    img = bpy.data.images.new("truth positions", size, size, alpha=True, float_buffer=True)
    img.colorspace_settings.is_data = True
    mat = bpy.data.materials.new("truth positions")
    _use_nodes(mat)
    bake_into(scene, obj, mat, img, "POSITION", 0, uv_map)
    px = np.empty(size * size * 4, np.float32)
    img.pixels.foreach_get(px)
    bpy.data.materials.remove(mat)
    bpy.data.images.remove(img)
    return px.reshape(size, size, 4)[..., :3].astype(np.float64)


def texel_visibility(bvh, camera, P, islands):
    """Truth by ray casting from the camera centre to each island texel's world position ``P`` (N, N, 3).

    ``camera``: a truth.json camera entry. Returns (visible, hidden) (N, N) bool: in the frame and seen (the
    first hit is the texel's own surface, facing the camera) / in the frame but hidden by geometry or facing
    away."""
    R, t = np.array(camera["rotation"]), np.array(camera["translation"])
    K = camera["intrinsics"]
    C = np.array(camera["camera_center"])
    idx = np.argwhere(islands)
    X = P[idx[:, 0], idx[:, 1]]
    uv, z = project(R, t, K, X)
    inframe = (z > 0) & (uv[:, 0] >= 0) & (uv[:, 0] < K["width"]) & (uv[:, 1] >= 0) & (uv[:, 1] < K["height"])
    vis = np.zeros(len(X), bool)
    hid = np.zeros(len(X), bool)
    Cv = Vector(C)
    for k in np.nonzero(inframe)[0]:
        d = X[k] - C
        dist = float(np.linalg.norm(d))
        dv = Vector(d / dist)
        loc, nrm, _i, hd = bvh.ray_cast(Cv, dv, dist + 0.05)
        if loc is None:
            continue
        if hd >= dist - (0.01 + 0.002 * dist) and nrm.dot(dv) < 0:
            vis[k] = True
        else:
            hid[k] = True
    visible = np.zeros(islands.shape, bool)
    hidden = np.zeros(islands.shape, bool)
    visible[idx[:, 0], idx[:, 1]] = vis
    hidden[idx[:, 0], idx[:, 1]] = hid
    return visible, hidden


# ----------------------------------------------------------------------------------------------------------


def _clean_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)


def _render_photo(scene, cam_obj, path, width, height, samples):
    scene.camera = cam_obj
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = samples
    scene.cycles.use_denoising = False
    scene.cycles.use_adaptive_sampling = False
    scene.cycles.max_bounces = 0
    scene.render.resolution_x = width
    scene.render.resolution_y = height
    scene.render.resolution_percentage = 100
    scene.render.threads_mode = "FIXED"
    scene.render.threads = 2
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    scene.render.dither_intensity = 0.0
    scene.render.image_settings.file_format = "JPEG"
    scene.render.image_settings.quality = 92
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)


def main(argv):
    args = _args(argv)
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    rng = np.random.default_rng(args.seed)
    W, H = args.width, args.height

    _clean_scene()
    scene = bpy.context.scene
    scene.name = "Scene"
    scene.unit_settings.system = "METRIC"
    world = bpy.data.worlds.new("World")
    scene.world = world
    _use_nodes(world)
    bg = world.node_tree.nodes.get("Background")
    bg.inputs["Color"].default_value = (0.55, 0.70, 0.90, 1.0)
    bg.inputs["Strength"].default_value = 1.0

    Mobj = _object_matrix()
    building = bpy.data.objects.new("Building", _building_mesh())
    scene.collection.objects.link(building)
    building.matrix_world = Mobj
    _smart_uv(building)
    building.data.uv_layers[0].name = "UVMap"

    wall_me = bpy.data.meshes.new("GardenWall")
    wv, wf = _box(-4.6, -1.9, -7.4, -7.0, 0.0, 1.3, skip=("bottom",))
    wall_me.from_pydata(wv, [], wf)
    wall_me.update()
    wall = bpy.data.objects.new("GardenWall", wall_me)
    scene.collection.objects.link(wall)
    wall.matrix_world = Mobj

    ground_me = bpy.data.meshes.new("Ground")
    gv = [(-40, -40, -0.005), (40, -40, -0.005), (40, 40, -0.005), (-40, 40, -0.005)]
    ground_me.from_pydata(gv, [], [(0, 1, 2, 3)])
    ground_me.update()
    ground = bpy.data.objects.new("Ground", ground_me)
    scene.collection.objects.link(ground)

    # the true texture and the photo materials
    tex_rgb = make_texture(args.tex_size, rng)
    tex_path = os.path.join(out, "texture.png")
    tex_img = _image_from_array("texture", tex_rgb)
    tex_img.filepath_raw = tex_path
    tex_img.file_format = "PNG"
    tex_img.save()

    def textured(nt, sock):
        n = nt.nodes.new("ShaderNodeTexImage")
        n.image = tex_img
        n.interpolation = "Linear"
        uv = nt.nodes.new("ShaderNodeUVMap")
        uv.uv_map = "UVMap"
        nt.links.new(uv.outputs["UV"], n.inputs["Vector"])
        nt.links.new(n.outputs["Color"], sock)

    def stone(nt, sock):
        n = nt.nodes.new("ShaderNodeTexNoise")
        n.inputs["Scale"].default_value = 6.0
        ramp = nt.nodes.new("ShaderNodeValToRGB")
        ramp.color_ramp.elements[0].color = (0.25, 0.25, 0.24, 1)
        ramp.color_ramp.elements[1].color = (0.55, 0.53, 0.50, 1)
        nt.links.new(n.outputs["Fac"], ramp.inputs["Fac"])
        nt.links.new(ramp.outputs["Color"], sock)

    def grass(nt, sock):
        n = nt.nodes.new("ShaderNodeTexChecker")
        n.inputs["Scale"].default_value = 40.0
        n.inputs["Color1"].default_value = (0.10, 0.22, 0.06, 1)
        n.inputs["Color2"].default_value = (0.14, 0.28, 0.08, 1)
        nt.links.new(n.outputs["Color"], sock)

    photo_mats = {
        building: emission_material("TrueTexture", textured),
        wall: emission_material("WallPhoto", stone),
        ground: emission_material("GroundPhoto", grass),
    }
    plain_mats = {
        building: _plain_material("Plaster", (0.8, 0.8, 0.78)),
        wall: _plain_material("Stone", (0.45, 0.44, 0.42)),
        ground: _plain_material("Grass", (0.15, 0.3, 0.1)),
    }

    K = intrinsics_of(W, H)
    truth = {"format": "linepose-sample-truth/1", "object": "Building",
             "object_matrix_world": [list(r) for r in Mobj], "texture": "texture.png",
             "uv_map": "UVMap", "cameras": {}}
    for obj, mat in photo_mats.items():
        obj.data.materials.clear()
        obj.data.materials.append(mat)

    cameras = dict(CAMERAS)
    for spec in args.camera:
        name, xyz = spec.split("=")
        cameras[name] = (tuple(float(v) for v in xyz.split(",")),) + cameras[name][1:]
    for name, (pos, target, roll) in cameras.items():
        cam_data = bpy.data.cameras.new(name + "_camera")
        cam_data.lens = LENS_MM
        cam_data.sensor_width = SENSOR_MM
        cam_data.sensor_fit = "HORIZONTAL"
        cam_data.clip_start = 0.1
        cam_data.clip_end = 500.0
        cam = bpy.data.objects.new(name + "_camera", cam_data)
        scene.collection.objects.link(cam)
        cam.matrix_world = Mobj @ _look_at_matrix(pos, target, roll)
        bpy.context.view_layer.update()
        photo_path = os.path.join(out, name + ".jpg")
        print(f"rendering {photo_path} ({W}x{H}, {args.samples} samples)", flush=True)
        _render_photo(scene, cam, photo_path, W, H, args.samples)
        pairs = make_pairs(building, [building, wall], cam.matrix_world, K, W, H, rng, args.noise)
        doc = {"format": "linepose-pairs/1",
               "image": {"width": W, "height": H, "path": name + ".jpg"},
               "intrinsics": K, "pairs": pairs}
        with open(os.path.join(out, name + "_pairs.json"), "w") as f:
            json.dump(doc, f, indent=1)
        R, t = pose_of(cam.matrix_world)
        truth["cameras"][name] = {
            "photo": name + ".jpg", "pairs": name + "_pairs.json",
            "matrix_world": [list(r) for r in cam.matrix_world],
            "rotation": R.tolist(), "translation": t.tolist(), "camera_center": list(cam.matrix_world.translation),
            "intrinsics": {**K, "width": W, "height": H},
            "lens_mm": LENS_MM, "sensor_width_mm": SENSOR_MM, "noise_px": args.noise, "n_pairs": len(pairs)}
        print(f"{name}: {len(pairs)} pairs", flush=True)
        bpy.data.objects.remove(cam)
        bpy.data.cameras.remove(cam_data)

    with open(os.path.join(out, "truth.json"), "w") as f:
        json.dump(truth, f, indent=1)

    # the user's starting file: plain materials, no camera, texture not referenced
    for obj, mat in plain_mats.items():
        obj.data.materials.clear()
        obj.data.materials.append(mat)
    for mat in photo_mats.values():
        bpy.data.materials.remove(mat)
    bpy.data.images.remove(tex_img)
    scene.render.engine = "CYCLES"
    scene.render.resolution_x, scene.render.resolution_y = W, H
    scene.render.image_settings.file_format = "PNG"
    scene.render.filepath = "//render"
    for o in bpy.context.view_layer.objects:
        o.select_set(o == building)
    bpy.context.view_layer.objects.active = building
    blend = os.path.join(out, "building.blend")
    bpy.ops.wm.save_as_mainfile(filepath=blend, compress=True)
    print(f"wrote {out}: building.blend texture.png truth.json "
          + " ".join(f"{n}.jpg {n}_pairs.json" for n in cameras), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
