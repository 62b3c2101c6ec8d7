# SPDX-License-Identifier: GPL-3.0-or-later
"""The shader nodes of the projection: one node group per photo (Color, Weight) and the blend of several.

See projection.py's docstring for what the group computes. ``build_views`` makes the depth image and the
group of every view from ONE world -> clip matrix per view, so the shader and the depth map agree exactly.
"""

from __future__ import annotations

import bpy
import numpy as np

from .common import DEPTH_PREFIX, GROUP_PREFIX, ProjectionOptions
from .lens import Lens
from .views import PhotoView, camera_matrix, check_view, depth_image, view_lens, view_parts


class NodeBuilder:
    """Small helper to wire math nodes: inputs are sockets or numbers."""

    def __init__(self, nt):
        self.nt = nt
        self.x = 0

    def node(self, kind, **attrs):
        n = self.nt.nodes.new(kind)
        for k, v in attrs.items():
            setattr(n, k, v)
        n.location = (self.x, 0)
        self.x += 40
        n.hide = True
        return n

    def feed(self, sock, value):
        """Link ``value`` into ``sock`` if it is a socket, else set it as the socket's default value."""
        if isinstance(value, bpy.types.NodeSocket):
            self.nt.links.new(value, sock)
        else:
            sock.default_value = value

    def math(self, op, a, b=0.0, c=0.0, clamp=False):
        n = self.node("ShaderNodeMath", operation=op, use_clamp=clamp)
        self.feed(n.inputs[0], a)
        self.feed(n.inputs[1], b)
        self.feed(n.inputs[2], c)
        return n.outputs[0]

    def vmath(self, op, a, b=(0.0, 0.0, 0.0), scale=None):
        n = self.node("ShaderNodeVectorMath", operation=op)
        self.feed(n.inputs[0], a)
        self.feed(n.inputs[1], b)
        if scale is not None:
            self.feed(n.inputs["Scale"], scale)
        out = "Value" if op in {"DOT_PRODUCT", "LENGTH", "DISTANCE"} else "Vector"
        return n.outputs[out]


def _group_interface(ng):
    ng.interface.new_socket("Color", in_out='OUTPUT', socket_type='NodeSocketColor')
    ng.interface.new_socket("Weight", in_out='OUTPUT', socket_type='NodeSocketFloat')


def _camera_local(b: NodeBuilder, P, V: np.ndarray):
    """(X, Y, Z) sockets of the shading point ``P`` in camera-local coordinates (one Mapping node)."""
    from mathutils import Matrix

    loc, rot, _scale = Matrix(V.tolist()).decompose()
    mapping = b.node("ShaderNodeMapping", vector_type='POINT')
    b.feed(mapping.inputs["Vector"], P)
    mapping.inputs["Location"].default_value = tuple(loc)
    mapping.inputs["Rotation"].default_value = tuple(rot.to_euler('XYZ'))
    mapping.inputs["Scale"].default_value = (1.0, 1.0, 1.0)
    sep = b.node("ShaderNodeSeparateXYZ")
    b.feed(sep.inputs[0], mapping.outputs[0])
    return sep.outputs[0], sep.outputs[1], sep.outputs[2]


def _combine(b: NodeBuilder, u, v):
    """The vector (u, v, 0) of two float sockets (an image texture's coordinates)."""
    uv = b.node("ShaderNodeCombineXYZ")
    b.feed(uv.inputs[0], u)
    b.feed(uv.inputs[1], v)
    return uv.outputs[0]


def _border(b: NodeBuilder, s):
    """min(s, 1 − s): the distance of an image-space coordinate to the nearer border (< 0 outside)."""
    return b.math("MINIMUM", s, b.math("SUBTRACT", 1.0, s))


def _lens_nodes(b: NodeBuilder, qx, qy, coefficients, lens: Lens):
    """The photo's lens in nodes (lens.py): from ``q = (X/Z, Y/Z)`` to the distorted image-space point
    ``(u_d, v_d)``; also the factor (1 inside the photo and the fold radius, else 0) and the borders of
    ``u_d``, ``v_d`` (:func:`_border`)."""
    ax, bx, ay, by = coefficients
    k1, k2, k3 = lens.k
    r2 = b.math("MULTIPLY_ADD", qx, qx, b.math("MULTIPLY", qy, qy))
    terms = [k1, k2, k3]
    while terms[-1] == 0.0:              # the zero high terms left out (lens_of: not all are zero)
        terms.pop()
    poly = terms.pop()                   # k1 + r²·(k2 + r²·k3), Horner
    while terms:
        poly = b.math("MULTIPLY_ADD", r2, poly, terms.pop())
    L = b.math("MULTIPLY_ADD", r2, poly, 1.0)
    ud = b.math("MULTIPLY_ADD", b.math("MULTIPLY", qx, L), ax, bx)
    vd = b.math("MULTIPLY_ADD", b.math("MULTIPLY", qy, L), ay, by)
    du, dv = _border(b, ud), _border(b, vd)
    inside = b.math("GREATER_THAN", b.math("MINIMUM", du, dv), 0.0)
    if np.isfinite(lens.fold_r2):
        inside = b.math("MULTIPLY", inside, b.math("LESS_THAN", r2, lens.fold_r2))
    return ud, vd, inside, du, dv


def _weight(b: NodeBuilder, view: PhotoView, opts: ProjectionOptions, vis, cos, u, v, Z, edge_dist, fx: float,
            lens_borders=None):
    """The blending weight (see projection.py): visibility × frame-border and depth-edge feathering × view
    angle ramp × (photo pixels per square metre)^power. ``lens_borders``: the distorted point's (du, dv) borders
    when the photo's lens distorts (the nearer border ramps)."""
    w_px, h_px = view.size
    # feathering: frame border (0 at the border) and depth edges (from 1/(F+1) on an edge pixel to 1 at
    # F pixels away; never 0, so the support is the same as without feathering)
    F = max(opts.feather_px, 1e-3)
    du = _border(b, u)
    if lens_borders is not None:
        du = b.math("MINIMUM", du, lens_borders[0])
    bu = b.math("MULTIPLY", du, w_px / F, clamp=True)
    dv = _border(b, v)
    if lens_borders is not None:
        dv = b.math("MINIMUM", dv, lens_borders[1])
    bv = b.math("MULTIPLY", dv, h_px / F, clamp=True)
    be = b.math("MULTIPLY_ADD", edge_dist, 1.0 / (F + 1.0), 1.0 / (F + 1.0), clamp=True)
    # view angle: ramp from min_cos to ramp_cos
    k = 1.0 / (opts.ramp_cos - opts.min_cos)
    ramp = b.math("MULTIPLY_ADD", cos, k, -opts.min_cos * k, clamp=True)
    weight = b.math("MULTIPLY", b.math("MULTIPLY", vis, b.math("MULTIPLY", bu, bv)),
                    b.math("MULTIPLY", be, ramp))
    # photo pixels per square metre of surface (/1e4): cos · (f / w)^2, raised to ``power``
    ppm = b.math("DIVIDE", -fx / 100.0, Z)
    res = b.math("MULTIPLY", b.math("MAXIMUM", cos, 1e-6), b.math("MULTIPLY", ppm, ppm))
    return b.math("MULTIPLY", weight, b.math("POWER", res, opts.power))


def projection_group(view: PhotoView, depth_img: bpy.types.Image, A: np.ndarray,
                     opts: ProjectionOptions | None = None, *, weighted: bool = True) -> bpy.types.ShaderNodeTree:
    """The node group "LinePose Projection <photo>" with outputs Color (the photo at the shading point) and
    Weight (0 where the photo does not see the point; see projection.py's docstring). Rebuilt on every call.

    ``A`` (4, 4) is the view's world -> clip matrix (``camera_matrix``), the one ``depth_img`` was made with.
    ``weighted=False`` leaves out the resolution-on-surface factor (enough when one photo is shown alone: only
    ``Weight > 0`` matters then), which makes the shader cheaper.
    """
    opts = opts or ProjectionOptions()
    name = f"{GROUP_PREFIX} {view.name}"
    ng = bpy.data.node_groups.get(name)
    if ng is None:
        ng = bpy.data.node_groups.new(name, 'ShaderNodeTree')
        _group_interface(ng)
    ng.nodes.clear()
    b = NodeBuilder(ng)
    V, coefficients = view_parts(view, A)
    ax, bx, ay, by = coefficients
    lens = view_lens(view, A)
    C = np.array(view.camera.matrix_world.translation, dtype=np.float64)

    geo = b.node("ShaderNodeNewGeometry")
    P = geo.outputs["Position"]
    X, Y, Z = _camera_local(b, P, V)
    qx = b.math("DIVIDE", X, Z)
    u = b.math("MULTIPLY_ADD", qx, ax, bx)
    qy = b.math("DIVIDE", Y, Z)
    v = b.math("MULTIPLY_ADD", qy, ay, by)
    uvv = _combine(b, u, v)
    lens_borders = None
    if lens is not None:   # the photo through its lens; the depth map stays pinhole (read at u, v)
        ud, vd, in_photo, *lens_borders = _lens_nodes(b, qx, qy, coefficients, lens)
        photo_uv = _combine(b, ud, vd)
    else:
        photo_uv = uvv

    photo = b.node("ShaderNodeTexImage", image=view.image, interpolation='Linear', extension='EXTEND')
    b.feed(photo.inputs["Vector"], photo_uv)
    # CLIP: outside the frame the depth reads 0, which fails the visibility test below (the in-frame test)
    dtex = b.node("ShaderNodeTexImage", image=depth_img, interpolation='Closest', extension='CLIP')
    b.feed(dtex.inputs["Vector"], uvv)
    # grey colour -> float is the depth itself (R = G = B); alpha is the distance to depth edges
    d_map, edge_dist = dtex.outputs["Color"], dtex.outputs["Alpha"]

    # visibility: depth w = -Z must be in front (w > 0) and not behind the depth map:
    # w < d (1 + rel) + abs  <=>  Z > -d (1 + rel) - abs
    neg_thr = b.math("MULTIPLY_ADD", d_map, -(1.0 + opts.rel_bias), -opts.abs_bias)
    vis = b.math("MULTIPLY", b.math("GREATER_THAN", Z, neg_thr), b.math("LESS_THAN", Z, -1e-4))
    if lens is not None:
        vis = b.math("MULTIPLY", vis, in_photo)
    to_cam = b.vmath("NORMALIZE", b.vmath("SUBTRACT", tuple(C), P))
    cos = b.vmath("DOT_PRODUCT", geo.outputs["True Normal"], to_cam)
    if weighted:
        weight = _weight(b, view, opts, vis, cos, u, v, Z, edge_dist, fx=abs(ax) * 2.0 * view.size[0],
                         lens_borders=lens_borders)
    else:
        # one photo alone: only Weight > 0 matters (same support as the weighted form)
        weight = b.math("MULTIPLY", vis, b.math("GREATER_THAN", cos, opts.min_cos))

    out = b.node("NodeGroupOutput")
    ng.links.new(photo.outputs["Color"], out.inputs["Color"])
    ng.links.new(weight, out.inputs["Weight"])
    return ng


def blend_nodes(nt, groups, x=-600, y=0):
    """Add the groups to ``nt`` and blend them: returns (color socket = Σwc/Σw, uncovered socket = Σw <= 0)."""
    b = NodeBuilder(nt)
    b.x = x
    nodes = []
    for ng in groups:
        g = b.node("ShaderNodeGroup")
        g.node_tree = ng
        g.location = (x, y)
        y -= 60
        nodes.append(g)
    if len(nodes) == 1:
        g = nodes[0]
        return g.outputs["Color"], b.math("LESS_THAN", g.outputs["Weight"], 1e-20)
    total_w, total_c = None, None
    for g in nodes:
        col = b.vmath("SCALE", g.outputs["Color"], scale=g.outputs["Weight"])
        total_c = col if total_c is None else b.vmath("ADD", total_c, col)
        total_w = g.outputs["Weight"] if total_w is None else b.math("ADD", total_w, g.outputs["Weight"])
    inv = b.math("DIVIDE", 1.0, b.math("MAXIMUM", total_w, 1e-20))
    color = b.vmath("SCALE", total_c, scale=inv)
    return color, b.math("LESS_THAN", total_w, 1e-20)


def iter_build_views(views: list[PhotoView], opts: ProjectionOptions | None = None, depsgraph=None):
    """:func:`build_views` one view at a time (for progress): checks them all at the first ``next``, then each
    ``next`` builds the next view's depth image and node group and yields the group."""
    for view in views:
        check_view(view)
    if depsgraph is None:
        bpy.context.view_layer.update()
        depsgraph = bpy.context.evaluated_depsgraph_get()
    for view in views:
        A = camera_matrix(view, depsgraph)
        img = depth_image(view, depsgraph, opts=opts, A=A)
        yield projection_group(view, img, A, opts, weighted=len(views) > 1)


def build_views(views: list[PhotoView], opts: ProjectionOptions | None = None, depsgraph=None) -> list:
    """Depth image + node group for every view (after checking them all); returns the groups. The
    resolution weight is only built when there are several views."""
    return list(iter_build_views(views, opts, depsgraph))


def remove_unused_groups(groups) -> None:
    """Remove the projection groups (and their depth images) nothing else uses any more."""
    for ng in groups:
        if ng.users == 0:
            for n in ng.nodes:
                img = getattr(n, "image", None)
                if img is not None and img.name.startswith(DEPTH_PREFIX) and img.users <= 1:
                    n.image = None
                    bpy.data.images.remove(img)
            bpy.data.node_groups.remove(ng)
