# SPDX-License-Identifier: GPL-3.0-or-later
"""Straight edge segments of an image: edge points grouped into straight runs, ranked by strength.

The driver of the method; each step is a module of its own, vectorised over all points / segments at once:

1. Edge points (:mod:`.edges`), sub-pixel, with their normals, found band after band (:func:`detect_steps`).
2. Linking (:mod:`.linking`): neighbouring edge points that continue each other's edge are linked; the linked
   points' connected components (:mod:`.components`) are chains.
3. Splitting (:mod:`.splitting`): chains are cut (Douglas–Peucker) until every piece is straight within
   ``straight_px`` of its total-least-squares line (:mod:`.fitting`).
4. Merging (:mod:`.merging`): pieces on one line, overlapping or separated by a short gap, are joined.
5. The record (:mod:`.ranking`): segments shorter than ``min_length_px`` are dropped, the rest ranked by
   strength, in a :class:`~.records.Detections` (:mod:`.records`).

A segment keeps its edge points (``points``, ordered along it): the samples a 2D line takes from a detection
(:mod:`.samples`).

A photo with a known lens (``lens``: an ``Intrinsics`` with distortion) is grouped in UNDISTORTED (pinhole)
pixels: the edge points are linked where they were found (a link spans 2 px, where the lens does not bend an
edge measurably), then undistorted (``solver.distortion.undistort``), and steps 3–5 run on the undistorted
points, so an edge that is straight in the world but curved by the lens comes out as one segment. Its record
stays in photo (distorted) pixels (:mod:`.ranking`). :func:`detection_samples` gives the points a 2D line made
from it carries for the solver.

The names of the parts (``DetectOptions``, ``Detections``, ``line_samples``, ``detection_samples``) are
importable from here too: this module is the front door of line detection.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ...solver import Intrinsics
from ...solver.distortion import undistort
from .components import components
from .edges import EdgePoints, band_regions, edge_points, gray_or_colour
from .linking import link_pairs
from .merging import Pieces, merge_groups, pieces_of
from .ranking import ranked_segments
from .records import Detections, DetectOptions
from .samples import detection_samples, line_samples
from .splitting import split_chains, unbend_chains

__all__ = ("DetectOptions", "Detections", "detect_segments", "detect_steps", "detection_samples",
           "group_edge_points", "line_samples")


def _undistorted(ep: EdgePoints, lens: Intrinsics) -> tuple[EdgePoints, EdgePoints]:
    """(the points as found, the same points undistorted), leaving out the few that have no pinhole point (beyond
    the radius where the lens folds, in the extreme corners of a strongly distorted photo)."""
    xy = undistort(lens, ep.xy)
    ok = np.isfinite(xy).all(axis=1)
    if not ok.all():
        ep, xy = ep.take(ok), xy[ok]
    return ep, EdgePoints(xy, ep.normal, ep.strength, ep.pixel, ep.shape)


def group_edge_points(ep: EdgePoints, opts: DetectOptions | None = None, lens: Intrinsics | None = None
                      ) -> Detections:
    """Straight segments of edge points ``ep`` (steps 2–5 of the module docstring); ``lens``: the photo's
    intrinsics when its lens distortion is known (straight in undistorted pixels; None or no distortion: as
    found)."""
    opts = opts or DetectOptions()
    found = None
    if lens is not None and lens.has_distortion:
        found, ep = _undistorted(ep, lens)
    else:
        lens = None
    if len(ep) < 2:
        return Detections.empty(ep.shape)
    linked = ep if found is None else found
    a, b = link_pairs(linked, opts)
    labels = unbend_chains(ep, linked, split_chains(ep, components(len(ep), a, b), opts), opts)
    # chains too short to matter are left out of the merge
    n = int(labels.max()) + 1
    P = pieces_of(ep.xy, labels, ep.strength, n)
    small = (P.t1 - P.t0) < 3.0
    labels = np.where(small[labels], -1, labels)
    keep_lab = np.nonzero(~small)[0]
    remap = np.full(n, -1)
    remap[keep_lab] = np.arange(len(keep_lab))
    labels = np.where(labels >= 0, remap[np.maximum(labels, 0)], -1)
    if len(keep_lab):
        P = Pieces(P.mom[keep_lab], P.c[keep_lab], P.d[keep_lab], P.t0[keep_lab], P.t1[keep_lab])
        groups = merge_groups(P, opts)
        labels = np.where(labels >= 0, groups[np.maximum(labels, 0)], -1)
    return ranked_segments(ep, labels, opts, lens, None if found is None else found.xy)


def detect_steps(image, opts: DetectOptions | None = None, *, region=None, band_pixels: int = 1_000_000,
                 lens: Intrinsics | None = None):
    """:func:`detect_segments` in steps: a generator that yields the fraction done (0..1) before each band of
    about ``band_pixels`` pixels is searched for edge points and before they are grouped, and returns the
    Detections (the same as in one step: each band's filters see a margin beyond it)."""
    import time

    t0 = time.perf_counter()
    opts = opts or DetectOptions()
    img = gray_or_colour(image)
    bands = band_regions(img.shape, region, band_pixels)
    parts = []
    for i, band in enumerate(bands):
        yield 0.9 * i / len(bands)
        parts.append(edge_points(img, sigma=opts.sigma, min_contrast=opts.min_contrast, region=band))
    yield 0.9
    det = group_edge_points(EdgePoints.concat(parts, img.shape[:2]), opts, lens)
    return dataclasses.replace(det, seconds=time.perf_counter() - t0)


def detect_segments(image, opts: DetectOptions | None = None, *, region=None, lens: Intrinsics | None = None
                    ) -> Detections:
    """Straight edge segments of ``image`` ((H, W) or (H, W, C), row 0 = top), strongest first; ``region``
    (x0, y0, x1, y1) px limits the search to a rectangle; ``lens`` (Intrinsics with distortion): straight in
    undistorted pixels, recorded in the photo's (module docstring)."""
    steps = detect_steps(image, opts, region=region, lens=lens)
    while True:
        try:
            next(steps)
        except StopIteration as stop:
            return stop.value
