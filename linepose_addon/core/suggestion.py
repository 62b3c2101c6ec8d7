# SPDX-License-Identifier: GPL-3.0-or-later
"""Suggest Pairs: the model edges the photo's camera sees, matched with the detected segments.

Where the camera comes from: the photo's last solve (the pose and, from its enabled pairs, how uncertain it is),
or a camera object placed by hand (``photo.camera``; it is first aligned to the photo, see
``detect/align.py``). What is projected: the candidate edges (``detect/lines3d.py``) of the paired objects (the
sources of the photo's 3D lines), or of the selected ones; what hides them: every mesh the render sees (depth
test). The suggestions go to ``photo.suggestions``; accepting one adds its 2D line, its 3D line (the piece of
the model edge under the segment) and their pair. Rejected suggestions are remembered and not suggested again.

On a photo with lens distortion (``lens_intrinsics``) the matching runs in its undistorted pixels
(``detect/lens.py``): detections and the user's 2D lines undistorted, model edges projected pinhole with the
same intrinsics; the solves measure the detections' samples (photo px) through the lens, and every pair made
from a detection carries those samples. Stored detections are used when they were made for the photo's kind
of lens (samples on a distorted photo, none on a pinhole one), else the lines are detected again.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import bpy
import numpy as np

from ...solver import Intrinsics
from ..camera import blender_matrix_world_to_pose
from ..detect import align as _align
from ..detect import grow as _grow
from ..detect.lens import LensLines, pinhole, pinhole_detections, pinhole_frame, pinhole_lines, undistort_or_keep
from ..detect.lines3d import CandidateOptions, MeshEdges, candidate_lines
from ..detect.segments import Detections
from ..detect.visibility import depth_map, visible_pieces
from ..properties import LinePoseError, lens_intrinsics, new_uid
from ..texture.views import scene_triangles
from .detection import detect_lines, sample_lists, store_detections, stored_detections
from .pairs import enabled_line_samples, enabled_pairs, pair_lines, set_line_samples
from .solving import solve_photo


def candidate_options(settings) -> CandidateOptions:
    """``CandidateOptions`` from a ``LinePoseDetectSettings`` (defaults when None)."""
    if settings is None:
        return CandidateOptions()
    return CandidateOptions(angle_deg=float(np.degrees(settings.edge_angle)), use_sharp=settings.use_sharp,
                            use_seam=settings.use_seam, use_materials=settings.use_materials,
                            all_edges=settings.all_edges)


def _edge_flags(me, name: str, n: int) -> np.ndarray:
    attr = me.attributes.get(name)
    out = np.zeros(n, dtype=bool)
    if attr is not None and attr.domain == 'EDGE' and attr.data_type == 'BOOLEAN':
        attr.data.foreach_get("value", out)
    return out


def mesh_edges(obj, depsgraph) -> MeshEdges:
    """The evaluated mesh of ``obj`` (modifiers applied) in world coordinates, as the candidate test needs it."""
    ev = obj.evaluated_get(depsgraph)
    me = ev.to_mesh()
    try:
        M = np.array(ev.matrix_world, dtype=float)
        nv, ne, nl, nf = len(me.vertices), len(me.edges), len(me.loops), len(me.polygons)
        co = np.empty(nv * 3)
        me.vertices.foreach_get("co", co)
        edges = np.empty(ne * 2, dtype=np.int64)
        me.edges.foreach_get("vertices", edges)
        loop_edge = np.empty(nl, dtype=np.int64)
        me.loops.foreach_get("edge_index", loop_edge)
        total = np.empty(nf, dtype=np.int64)
        me.polygons.foreach_get("loop_total", total)
        normals = np.empty(nf * 3)
        me.polygons.foreach_get("normal", normals)
        mat = np.empty(nf, dtype=np.int64)
        me.polygons.foreach_get("material_index", mat)
        seam = _edge_flags(me, ".uv_seam", ne)
        if not seam.any() and hasattr(me.edges, "foreach_get") and ne and hasattr(me.edges[0], "use_seam"):
            me.edges.foreach_get("use_seam", seam)
        sharp = _edge_flags(me, "sharp_edge", ne)
        nrm = normals.reshape(-1, 3) @ np.linalg.inv(M[:3, :3])      # normals transform by the inverse transpose
        nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)
        return MeshEdges(name=obj.name, positions=co.reshape(-1, 3) @ M[:3, :3].T + M[:3, 3],
                         edges=edges.reshape(-1, 2), loop_edge=loop_edge,
                         loop_face=np.repeat(np.arange(nf), total), face_normals=nrm, face_material=mat,
                         sharp=sharp, seam=seam)
    finally:
        ev.to_mesh_clear()


def model_objects(context_or_scene, photo, objects=None) -> list:
    """The mesh objects to suggest from: ``objects`` (objects or names), else the photo's paired objects (the
    sources of its 3D lines), else the selected mesh objects, else the active one. LinePoseError if none."""
    scene = getattr(context_or_scene, "scene", context_or_scene)
    if objects is not None:
        found = [bpy.data.objects.get(o) if isinstance(o, str) else o for o in objects]
        bad = [str(o) for o, f in zip(objects, found) if f is None or f.type != 'MESH']
        if bad:
            raise LinePoseError(f"Not mesh objects: {', '.join(bad)}")
        return found
    use_selected = getattr(getattr(scene.linepose, "detect", None), "use_selected", False)
    names = [] if use_selected else sorted({ln.source for ln in photo.lines_3d if ln.source})
    found = [o for o in (bpy.data.objects.get(n) for n in names) if o is not None and o.type == 'MESH']
    if not found:
        layer = bpy.context.view_layer
        found = [o for o in scene.objects if o.type == 'MESH' and o.select_get(view_layer=layer)]
        if not found and layer.objects.active is not None and layer.objects.active.type == 'MESH':
            found = [layer.objects.active]
    if not found:
        raise LinePoseError("No model to suggest from: pair a few lines first, or select the mesh objects")
    return found


@dataclass
class Start:
    """Where a suggestion round starts: pose, its covariance, the user's pairs, whether it was aligned."""

    R: np.ndarray
    t: np.ndarray
    cov: np.ndarray
    fixed_2d: np.ndarray
    fixed_3d: np.ndarray
    aligned: bool = False
    seconds: float = 0.0
    cpu_seconds: float = 0.0


@dataclass
class Model:
    """The candidate 3D lines (with their objects' names) and the scene's triangles for the depth test."""

    lines: np.ndarray
    names: list
    triangles: np.ndarray


def load_model(scene, photo, objects=None) -> Model:
    depsgraph = bpy.context.evaluated_depsgraph_get()
    objs = model_objects(scene, photo, objects)
    opts = candidate_options(getattr(scene.linepose, "detect", None))
    L3, names = candidate_lines([mesh_edges(o, depsgraph) for o in objs], opts)
    if not len(L3):
        raise LinePoseError(f"No candidate edges on {', '.join(o.name for o in objs)}: widen to All Edges")
    return Model(L3, names, scene_triangles(depsgraph))


def start_pose(photo, D, model: Model, K, *, from_camera: bool = False, lens: Intrinsics | None = None) -> Start:
    """The pose a round starts from (see the module docstring). LinePoseError without a camera. ``D``, ``K``:
    pinhole (on a distorted photo, ``lens`` is its lens and the user's 2D lines are undistorted with it)."""
    _, F2, F3 = enabled_pairs(photo)
    if lens is not None:
        F2 = pinhole_lines(lens, F2)
    if photo.solved and not from_camera:
        R = np.array(photo.rotation, dtype=float).reshape(3, 3)
        t = np.array(photo.translation, dtype=float)
        if len(F2):
            return Start(R, t, _grow.pose_covariance(R, t, K, F2, F3), F2, F3)
    if photo.camera is None:
        raise LinePoseError("No camera: solve the photo from a few pairs, or give it a camera placed by hand")
    t0, c0 = time.perf_counter(), time.process_time()
    R, t = blender_matrix_world_to_pose(photo.camera.matrix_world)
    R, t = np.asarray(R, dtype=float), np.asarray(t, dtype=float)
    V = visible_pieces(model.lines, R, t, K, depth_map(model.triangles, R, t, K))
    if not len(V):
        raise LinePoseError("No model edge is in view of the camera: look through it and aim it at the model")
    A = _align.align_pose(D, model.lines, V, K, R, t)
    if len(A.line) < 3:
        raise LinePoseError("The camera is too far off to match the model's edges: move it closer to the photo's view")
    L2 = np.stack([D.p1[A.segment], D.p2[A.segment]], axis=1)
    L3 = _grow.lines_under(model.lines[A.line], D.p1[A.segment], D.p2[A.segment], A.rotation, A.translation, K)
    return Start(A.rotation, A.translation, _grow.pose_covariance(A.rotation, A.translation, K, L2, L3), F2, F3,
                 aligned=True, seconds=time.perf_counter() - t0, cpu_seconds=time.process_time() - c0)


def _known(photo, p1, p2, tol_px: float = 2.0, lens: Intrinsics | None = None) -> bool:
    """Whether a 2D line of the photo, or a rejected suggestion, already covers the segment p1-p2 (photo px;
    compared in the undistorted pixels of ``lens``, where both are straight)."""
    seg = undistort_or_keep(lens, [p1, p2])
    for item in list(photo.lines_2d) + list(photo.rejected):
        a, b = undistort_or_keep(lens, [tuple(item.p1), tuple(item.p2)])
        d = b - a
        ln = float(np.hypot(*d))
        if ln < 1e-9:
            continue
        u = d / ln
        n = np.array([-u[1], u[0]])
        if np.abs((seg - a) @ n).max() > tol_px:
            continue
        t = np.sort((seg - a) @ u)
        if min(t[1], ln) - max(t[0], 0.0) >= 0.5 * (t[1] - t[0]):
            return True
    return False


def _detections(photo, curved: bool) -> tuple[Detections, bool]:
    """(detections, fresh): the stored ones when they fit the lens (``curved``: the photo has distortion, and
    they have samples), or (fresh = True) new ones not stored yet (the caller stores them once it succeeds, so
    a failed call changes nothing)."""
    if len(photo.detections) and (len(photo.detections[0].samples) > 0) == curved:
        return stored_detections(photo), False
    return detect_lines(photo, store=False), True


def _check_camera(photo, from_camera: bool) -> None:
    solved = photo.solved and any(p.enabled for p in photo.pairs)
    if photo.camera is None and (from_camera or not solved):
        raise LinePoseError("No camera: solve the photo from a few pairs, or give it a camera placed by hand")


@dataclass
class _Run:
    """A suggestion run's inputs: the intrinsics matched with (``K``, pinhole) and the photo's lens (``lens``:
    with its distortion, None on a pinhole photo), the model, the detections in photo px (``D``) and in the
    pinhole pixels (``Dp``), each detection's samples (photo px), whether they were detected now (``fresh``),
    and the start."""

    K: Intrinsics
    lens: Intrinsics | None
    model: Model
    D: Detections
    Dp: Detections
    samples: list
    fresh: bool
    start: Start

    def lens_lines(self, photo) -> LensLines | None:
        """What the grow's solves measure through the lens (None on a pinhole photo)."""
        if self.lens is None:
            return None
        return LensLines(self.lens, self.samples, enabled_line_samples(photo)[1])


def _prepare(scene, photo, objects, from_camera: bool) -> _Run:
    """The inputs of a suggestion run (:class:`_Run`); LinePoseError before anything is changed."""
    if photo is None:
        raise LinePoseError("No photo: add a photo first")
    _check_camera(photo, from_camera)
    KL = lens_intrinsics(photo)
    lens = KL if KL.has_distortion else None
    K = pinhole(KL)
    model = load_model(scene, photo, objects)
    D, fresh = _detections(photo, lens is not None)
    Dp = pinhole_detections(D, KL)
    samples = sample_lists(D, stored=not fresh) if lens is not None else []
    st = start_pose(photo, Dp, model, K, from_camera=from_camera, lens=lens)
    return _Run(K, lens, model, D, Dp, samples, fresh, st)


def suggest_pairs(scene, photo, *, objects=None, options: _grow.GrowOptions | None = None,
                  from_camera: bool = False) -> list[int]:
    """Suggest pairs for the photo from its camera (see the module docstring); replaces ``photo.suggestions``
    and returns their indices (best first). Detects the lines first when the photo has none.

    LinePoseError (nothing changed) without a camera, without a model, or when no model edge is in view.
    """
    run = _prepare(scene, photo, objects, from_camera)
    model, D, Dp, st = run.model, run.D, run.Dp, run.start
    frame = pinhole_frame(run.lens) if run.lens is not None else None
    rd = _grow.suggest(Dp, model.lines, model.triangles, run.K, st.R, st.t, st.cov, options, frame=frame)
    if not len(rd.visible):
        raise LinePoseError("No model edge is in view of the camera")
    M = rd.matches
    W = _grow.lines_under(model.lines[M.line], Dp.p1[M.segment], Dp.p2[M.segment], st.R, st.t, run.K)
    if run.fresh:
        store_detections(photo, D)
    photo.suggestions.clear()
    for k in range(len(M)):
        s = int(M.segment[k])
        if _known(photo, D.p1[s], D.p2[s], lens=run.lens):
            continue
        item = photo.suggestions.add()
        item.p1, item.p2 = D.p1[s].tolist(), D.p2[s].tolist()
        item.w1, item.w2 = W[k, 0].tolist(), W[k, 1].tolist()
        item.source = model.names[int(M.line[k])]
        item.score, item.distance_px, item.detection = float(M.score[k]), float(M.distance_px[k]), s
    photo.active_suggestion_index = 0
    return list(range(len(photo.suggestions)))


def _add_pair(photo, p1, p2, w1, w2, source, samples=None) -> int:
    """A new 2D line (with ``samples`` (M, 2) photo px along it, if given), 3D line and their pair."""
    line = photo.lines_2d.add()
    line.uid = new_uid(photo.lines_2d)
    line.p1, line.p2 = list(p1), list(p2)
    if samples is not None:
        set_line_samples(line, samples)
    l3 = photo.lines_3d.add()
    l3.uid = new_uid(photo.lines_3d)
    l3.p1, l3.p2, l3.source = list(w1), list(w2), source
    return pair_lines(photo, line.uid, l3.uid)


def accept_suggestions(photo, indices=None) -> list[int]:
    """Turn suggestions (default: all) into pairs; returns the new pairs' indices. The accepted suggestions
    leave the list. LinePoseError for an index that is not a suggestion (nothing changed)."""
    n = len(photo.suggestions)
    idx = list(range(n)) if indices is None else sorted({int(i) for i in indices})
    bad = [i for i in idx if not 0 <= i < n]
    if bad:
        raise LinePoseError(f"No suggestion at index {bad[0]} ({n} suggestions)")
    out = []
    for i in idx:
        s = photo.suggestions[i]
        out.append(_add_pair(photo, s.p1, s.p2, s.w1, s.w2, s.source, _suggestion_samples(photo, s)))
    for i in reversed(idx):
        photo.suggestions.remove(i)
    photo.active_suggestion_index = min(photo.active_suggestion_index, max(len(photo.suggestions) - 1, 0))
    return out


def _suggestion_samples(photo, s):
    """The samples of the detection a suggestion was made from (None when it has none, or when the photo's
    detections changed since and that detection is no longer the suggestion's segment)."""
    if not 0 <= s.detection < len(photo.detections):
        return None
    det = photo.detections[s.detection]
    if len(det.samples) < 3 or tuple(det.p1) != tuple(s.p1) or tuple(det.p2) != tuple(s.p2):
        return None
    return [tuple(q.co) for q in det.samples]


def reject_suggestion(photo, index: int) -> None:
    """Drop a suggestion and remember it, so it is not suggested again."""
    n = len(photo.suggestions)
    if not 0 <= index < n:
        raise LinePoseError(f"No suggestion at index {index} ({n} suggestions)")
    s = photo.suggestions[index]
    r = photo.rejected.add()
    r.p1, r.p2, r.w1, r.w2 = s.p1, s.p2, s.w1, s.w2
    photo.suggestions.remove(index)
    photo.active_suggestion_index = min(photo.active_suggestion_index, max(len(photo.suggestions) - 1, 0))


@dataclass
class AutoResult:
    """What :func:`auto_pairs` did: pairs added, rounds run, seconds per round (the first includes aligning
    a hand-placed camera; wall clock, and ``cpu_seconds`` in this process's CPU time), whether the start was
    aligned, and the final solve's ``PoseResult``."""

    added: int
    rounds: int
    seconds: list = field(default_factory=list)
    aligned: bool = False
    result: object = None
    cpu_seconds: list = field(default_factory=list)


def auto_pairs(scene, photo, *, rounds: int = 3, objects=None, options: _grow.GrowOptions | None = None,
               from_camera: bool = False) -> AutoResult:
    """Suggest, accept and solve in rounds (robust solves drop wrong matches) until nothing new is found or
    ``rounds`` ran, then add the final solve's inlier matches as pairs and solve the photo with every enabled
    pair. LinePoseError / SolverError (nothing changed) as :func:`suggest_pairs` and ``solve_photo``."""
    run = _prepare(scene, photo, objects, from_camera)
    model, D, Dp, st = run.model, run.D, run.Dp, run.start
    opts = options or _grow.GrowOptions(rounds=rounds)
    if opts.rounds != rounds:
        opts = _grow.GrowOptions(**{**opts.__dict__, "rounds": rounds})
    G = _grow.grow(Dp, model.lines, model.triangles, run.K, st.R, st.t, lines_2d_fixed=st.fixed_2d,
                   lines_3d_fixed=st.fixed_3d, cov=st.cov, opts=opts, lens=run.lens_lines(photo))
    if not len(G.line):
        raise LinePoseError("No detected segment matches a model edge: check the camera and the photo")
    W = _grow.lines_under(model.lines[G.line], Dp.p1[G.segment], Dp.p2[G.segment], G.rotation, G.translation,
                          run.K)
    counts = (len(photo.lines_2d), len(photo.lines_3d), len(photo.pairs))
    added = 0
    for k in range(len(G.line)):
        s = int(G.segment[k])
        if _known(photo, D.p1[s], D.p2[s], lens=run.lens):
            continue
        _add_pair(photo, D.p1[s], D.p2[s], W[k, 0], W[k, 1], model.names[int(G.line[k])],
                  run.samples[s] if run.lens is not None else None)
        added += 1
    try:
        res = solve_photo(scene, photo, use_last_pose=False)
    except Exception:
        for coll, n in zip((photo.lines_2d, photo.lines_3d, photo.pairs), counts):
            while len(coll) > n:
                coll.remove(len(coll) - 1)
        raise
    if run.fresh:
        store_detections(photo, D)
    photo.suggestions.clear()
    secs, cpu = list(G.seconds), list(G.cpu_seconds)
    if secs:
        secs[0] += st.seconds
        cpu[0] += st.cpu_seconds
    return AutoResult(added, len(G.rounds), secs, st.aligned, res, cpu)
