"""RANSAC over vectorised minimal samples, MSAC scoring of all hypotheses at once, refinement on inliers.

Only reached when the all-pairs solution does not fit every pair (the fast path in :mod:`solver.solve` costs no
sampling). Samples are P3L triples for known intrinsics. When the focal length is estimated: P3L triples at a few
focal lengths around the start, plus a fixed budget of 6-pair DLTs (4-pair homographies on coplanar scenes), and
every candidate is refined with the focal length free. Inliers as in :mod:`solver.consensus`.
"""

from __future__ import annotations

import math

import numpy as np

from .candidate import Candidate, Hypothesis, RobustFit
from .consensus import refine_on_inliers
from .data import SolveData
from .samplers import hyp_dlt6, hyp_p3l, hyp_planar4
from .types import Intrinsics, SolveOptions

#: starting-focal factors at which P3L is also sampled when the focal length is estimated (see :func:`ransac`)
FOCAL_SWEEP = (1.0, 0.8, 1.25, 0.64, 1.56)
#: at most this many focal-free minimal samples (6-pair DLT / 4-pair homography) when the focal length is estimated
FOCAL_FREE_SAMPLES = 128
#: at most this many of the best hypotheses are refined on their inliers (local optimisation)
LO_CANDIDATES = 8
#: each sampler keeps its best hypotheses with this many distinct inlier sets
TOP = 3


def ransac(D: SolveData, K: Intrinsics, thr: float, estimate_focal: bool, opts: SolveOptions,
           prior: Candidate | None = None) -> RobustFit | None:
    """The best fit on the inliers of the best few hypotheses (and of ``prior``, the all-pairs fit), or None.

    Samples are drawn from a generator seeded with ``opts.seed``: the result is deterministic.

    With ``estimate_focal`` the focal-free minimal samples (6-pair DLT, or 4-pair homography on a plane) need
    many pairs and fail on families of parallel lines; P3L is sampled too, at a few focal lengths around the
    start (``FOCAL_SWEEP``), and every candidate is refined with the focal length free.
    """
    rng = np.random.default_rng(opts.seed)
    hyps: list[Hypothesis] = []
    if prior is not None:
        sc, inl = D.score(prior.R[None], prior.t[None], prior.K, thr)
        hyps.append(Hypothesis(float(sc[0]), prior.R, prior.t, prior.K, inl[0], "start"))
    if estimate_focal:
        hyps += _focal_free_hypotheses(D, K, thr, opts, rng)
    elif D.n >= 4:
        found, _ = _sample(D, K, thr, 3, hyp_p3l, opts, rng, opts.ransac_max_samples, 0.0, "p3l")
        hyps = _distinct_best(hyps + found)
    hyps.sort(key=lambda h: h.score)   # with the focal length free: the best few of every sampler, best first
    return _best_refined(D, hyps[:LO_CANDIDATES], thr, estimate_focal, opts)


def _focal_free_hypotheses(D: SolveData, K: Intrinsics, thr: float, opts: SolveOptions, rng) -> list[Hypothesis]:
    """P3L at the focal lengths of ``FOCAL_SWEEP``, then a fixed budget of focal-free minimal samples."""
    hyps: list[Hypothesis] = []
    k, gen, src = (4, hyp_planar4, "planar4") if D.planarity < 1e-6 else (6, hyp_dlt6, "dlt6")
    w = 0.0   # the best inlier ratio seen so far: the estimate that sets how many samples are needed
    if D.n >= 4:
        for factor in FOCAL_SWEEP:
            found, w = _sample(D, K.with_focal(K.fx * factor), thr, 3, hyp_p3l, opts, rng,
                               opts.ransac_max_samples // len(FOCAL_SWEEP), w, "p3l")
            hyps += found
    if D.n >= k + 1:   # a fixed budget: on parallel families these samples are degenerate, and slow
        found, w = _sample(D, K, thr, k, gen, opts, rng, min(opts.ransac_max_samples, FOCAL_FREE_SAMPLES), w, src)
        hyps += found
    return hyps


def _best_refined(D: SolveData, hyps: list[Hypothesis], thr: float, estimate_focal: bool, opts: SolveOptions
                  ) -> RobustFit | None:
    """Local optimisation of the hypotheses: the best MSAC score after refinement on the inliers wins."""
    min_pairs = 6 if estimate_focal else 4
    best, total_it = None, 0
    for h in hyps:
        if best is not None and h.inliers.sum() < best.line_inliers.sum() and not estimate_focal:
            continue  # fewer inliers than the refined best: refining it cannot win (at a known focal length)
        out = refine_on_inliers(D, h.R, h.t, h.K, h.inliers, thr, estimate_focal, opts, min_pairs, h.source)
        if out is None:
            continue
        total_it += out.iterations
        if best is None or out.score < best.score:
            best = out
    return None if best is None else best._replace(iterations=total_it)


def _sample(D: SolveData, K: Intrinsics, thr: float, k: int, gen, opts: SolveOptions, rng, max_samples: int,
            w: float, src: str) -> tuple[list[Hypothesis], float]:
    """Adaptive RANSAC with the minimal solver ``gen`` (samples of k pairs, see :mod:`solver.samplers`) at K.

    Returns its ``TOP`` best distinct hypotheses and the best inlier ratio seen (including ``w``, that of earlier
    samplers of the same data): sampling stops when that ratio makes more samples pointless, or at
    ``max_samples``.
    """
    hyps: list[Hypothesis] = []
    drawn = 0
    needed = max_samples
    log_fail = math.log1p(-opts.ransac_confidence)
    while drawn < min(needed, max_samples):
        B = opts.ransac_batch
        R, t, f = gen(D, K, rng, B)
        drawn += B
        if len(R) == 0:
            continue
        sc, inl = D.score(R, t, K, thr, f)
        for i in np.argsort(sc)[:TOP]:
            hyps.append(Hypothesis(float(sc[i]), R[i], t[i], K if f is None else K.with_focal(float(f[i])),
                                   inl[i], src))
        hyps = _distinct_best(hyps)
        w = max(w, float(hyps[0].inliers.mean()))
        if w >= 1.0:
            break
        if w > 0:   # samples for one all-inlier draw with the confidence: log(1 − confidence) / log(1 − w^k)
            log_miss = math.log1p(-(w ** k))
            needed = min(math.ceil(log_fail / log_miss), max_samples) if log_miss < 0.0 else max_samples
    return hyps, w


def _distinct_best(hyps: list[Hypothesis]) -> list[Hypothesis]:
    """The ``TOP`` best-scoring hypotheses with distinct inlier sets."""
    out, seen = [], set()
    for h in sorted(hyps, key=lambda h: h.score):
        key = h.inliers.tobytes()
        if key in seen:
            continue
        seen.add(key)
        out.append(h)
        if len(out) == TOP:
            break
    return out
