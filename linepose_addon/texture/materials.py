# SPDX-License-Identifier: GPL-3.0-or-later
"""The projection material on an object, and the bookkeeping of the materials it replaces.

``project_photos`` gives every material slot of the object a copy of its material (or a fill-colour material)
that shows the blended photos where they cover the surface. The names of the original materials are kept on
the object (``PROP_ORIGINALS``) and the originals get a fake user (``PROP_FAKE`` lists those we gave one), so
``remove_projection`` can put them back, also after save / reload.

Materials always use nodes from Blender 5.0 on (``Material.use_nodes`` is deprecated there, to be removed in
6.0); ``new_node_material`` and ``renders_with_nodes`` hide that difference from 4.2 LTS.
"""

from __future__ import annotations

import bpy

from ..jobs import Progress, run_inline
from .common import PROP_FAKE, PROP_ORIGINALS, PROP_PROJECTED, ProjectionError, ProjectionOptions
from .nodes import blend_nodes, iter_build_views, remove_unused_groups

_ALWAYS_NODES = bpy.app.version >= (5, 0, 0)


def new_node_material(name: str) -> bpy.types.Material:
    """A new material with an empty node tree."""
    mat = bpy.data.materials.new(name)
    if not _ALWAYS_NODES:
        mat.use_nodes = True  # before 5.0 this creates the node tree
    mat.node_tree.nodes.clear()
    return mat


def renders_with_nodes(mat) -> bool:
    """True if ``mat`` is rendered through its node tree (before 5.0 only when "Use Nodes" is on)."""
    if mat is None or mat.node_tree is None:
        return False
    return _ALWAYS_NODES or mat.use_nodes


def _check_mesh(obj):
    if obj is None or obj.type != 'MESH':
        raise ProjectionError("Select a mesh object to project the photo onto")


def _surface_link(mat):
    """(the active Material Output node, the socket feeding its Surface) of ``mat``; None for what is missing."""
    if not renders_with_nodes(mat):
        return None, None
    nt = mat.node_tree
    outs = [n for n in nt.nodes if n.bl_idname == "ShaderNodeOutputMaterial"]
    active = [n for n in outs if n.is_active_output] or outs
    if not active:
        return None, None
    out = active[0]
    sock = out.inputs["Surface"]
    return out, (sock.links[0].from_socket if sock.links else None)


def _projection_material(base, groups, fill_color, name):
    """A copy of ``base`` (or a new fill-colour material) showing the blended photos where they cover."""
    mat = base.copy() if renders_with_nodes(base) else new_node_material(name)
    mat.name = name
    nt = mat.node_tree
    out, under = _surface_link(mat)
    if out is None:
        out = nt.nodes.new("ShaderNodeOutputMaterial")
    if under is None or base is None:
        fill = nt.nodes.new("ShaderNodeEmission")
        fill.inputs["Color"].default_value = tuple(fill_color[:3]) + (1.0,)
        fill.location = (out.location.x - 400, out.location.y - 200)
        under = fill.outputs[0]
    color, uncovered = blend_nodes(nt, groups, x=out.location.x - 900, y=out.location.y - 300)
    em = nt.nodes.new("ShaderNodeEmission")
    em.location = (out.location.x - 400, out.location.y - 350)
    nt.links.new(color, em.inputs["Color"])
    mix = nt.nodes.new("ShaderNodeMixShader")
    mix.location = (out.location.x - 200, out.location.y)
    nt.links.new(uncovered, mix.inputs["Fac"])
    nt.links.new(em.outputs[0], mix.inputs[1])
    nt.links.new(under, mix.inputs[2])
    nt.links.new(mix.outputs[0], out.inputs["Surface"])
    mat[PROP_PROJECTED] = True
    return mat


def remove_projection(obj) -> bool:
    """Give ``obj`` its original materials back (True if it had a projection)."""
    names = obj.get(PROP_ORIGINALS)
    if names is None:
        return False
    names = list(names)
    slots = obj.material_slots
    for i, slot in enumerate(slots):
        old = slot.material
        orig = bpy.data.materials.get(names[i]) if i < len(names) and names[i] else None
        slot.material = orig
        if old is not None and old.get(PROP_PROJECTED) and old.users == 0:
            bpy.data.materials.remove(old)
    while len(obj.data.materials) > len(names):  # a slot added for a mesh without materials
        obj.data.materials.pop()
    for name in obj.get(PROP_FAKE, []):
        mat = bpy.data.materials.get(name)
        if mat is not None:
            mat.use_fake_user = False
    for key in (PROP_ORIGINALS, PROP_FAKE):
        if key in obj:
            del obj[key]
    return True


def _keep_originals(obj) -> None:
    """Remember the slots' materials on ``obj`` and give each a fake user (so the .blend keeps them)."""
    originals = [slot.material.name if slot.material is not None else "" for slot in obj.material_slots]
    if not obj.material_slots:
        obj.data.materials.append(None)
    obj[PROP_ORIGINALS] = originals
    kept = []
    for name in originals:
        mat = bpy.data.materials.get(name) if name else None
        if mat is not None and not mat.use_fake_user:
            mat.use_fake_user = True  # the slot no longer uses it: keep it in the .blend for Remove Projection
            kept.append(name)
    obj[PROP_FAKE] = kept


def project_steps(scene, obj, views, *, keep_material: bool = True,  # noqa: ARG001 (scene: see project_photos)
                  fill_color=(0.5, 0.5, 0.5, 1.0), opts: ProjectionOptions | None = None):
    """:func:`project_photos` as a job (:mod:`linepose_addon.jobs`): a Progress before each photo's depth map
    (the long part), then the materials; returns them. Cancelled or failing before the materials are made, it
    leaves nothing behind."""
    _check_mesh(obj)
    if not views:
        raise ProjectionError("No photo to project")
    groups = []
    building = iter_build_views(views, opts)
    try:
        for i, view in enumerate(views):
            yield Progress(0.9 * i / len(views), f"depth map {i + 1}/{len(views)} ({view.name})")
            groups.append(next(building))
    except BaseException:
        remove_unused_groups(groups)
        raise
    if obj.get(PROP_ORIGINALS) is not None:
        remove_projection(obj)
    _keep_originals(obj)
    mats = []
    for slot in obj.material_slots:
        base = slot.material if keep_material else None
        label = base.name if base is not None else "Fill"
        mat = _projection_material(base, groups, fill_color, f"{label} [LinePose {obj.name}]")
        slot.material = mat
        mats.append(mat)
    return mats


def project_photos(scene, obj, views, *, keep_material: bool = True,
                   fill_color=(0.5, 0.5, 0.5, 1.0), opts: ProjectionOptions | None = None) -> list[bpy.types.Material]:
    """Show the photos of ``views`` on ``obj`` (see projection.py's docstring); returns the projection materials.

    ``keep_material``: where no photo sees the surface it keeps its original material; otherwise it shows
    ``fill_color``. Re-running replaces the previous projection. ProjectionError for bad input (nothing changed).
    ``scene`` is not read (the views carry their cameras and the depth maps use the current depsgraph); it stays
    first, as CONTRACTS.md and the scripts call ``project_photos(scene, obj, views)``.
    """
    return run_inline(project_steps(scene, obj, views, keep_material=keep_material, fill_color=fill_color,
                                    opts=opts))
