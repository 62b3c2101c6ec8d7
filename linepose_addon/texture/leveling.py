# SPDX-License-Identifier: GPL-3.0-or-later
"""Exposure and colour leveling between photos, from the texels they both see (pure NumPy).

Input: for every photo, what it sees of the texture's texels (``sampling.ViewTexels``: the texels, their linear
colour, whether they are "clean" — full weight, not grazing, away from the frame border and depth edges, not
clipped) and the block of the texture grid each texel lies in. Output (``Leveling``): per photo a per-channel
gain and, optionally, a smooth local correction; ``factor`` gives the multiplier of its colours at any texel.

Method
------
1. **Which photos can be levelled.** A photo whose seen texels are nearly all black (linear luminance below
   ``dark``) or clipped says nothing about its exposure: it is left as it is (status ``dark`` / ``saturated``).
2. **Pairwise ratios on the shared surface.** For two photos, the texels both see cleanly (occlusion is
   already in ``ViewTexels``: a texel hidden from a photo is not in its list) are summed per block of the
   texture grid (``grid`` x ``grid`` blocks): summing first averages out noise, JPEG blocks and small
   misregistrations, which per-texel ratios would not. Per channel, the log ratio of the block sums is robustly
   centred (median, then blocks within 3 · 1.4826 · MAD are kept) and averaged weighted by the shared texels.
   Photos sharing fewer than ``min_blocks`` inlier blocks are not linked.
3. **Global gains.** In linear RGB, ``g_i c_i = g_j c_j`` on shared blocks gives ``log g_i − log g_j =
   −r_ij``: a least-squares problem over the graph of linked photos, per channel (a diagonal "von Kries" gain:
   exposure and white balance, no cross-talk that could skew colours), with the reference photo's gain fixed to
   1 so the texture keeps its natural exposure (the user's choice; by default the first photo). A group of photos
   not linked to the reference is levelled to its own member that sees the most; a photo linked to nothing is
   left as it is (status ``alone``).
4. **Local (seam) leveling.** What a per-photo gain cannot remove (vignetting, phone tone mapping, light that
   changed between shots) shows where the dominant photo changes. Per photo, a log-gain correction ``f_i`` on the
   same block grid is fitted so that overlapping photos agree block by block, ``f_i − f_j ≈ −(residual)``,
   with a membrane (smoothness ``smooth`` between neighbouring blocks) and a weak pull to 0 (``ridge``) so
   the correction fades away from the overlaps instead of drifting across a large scene; the fit is
   iteratively reweighted (Cauchy) so blocks that disagree for other reasons (an occluder not in the model,
   a reflection) do not pull. Both sides of a seam move half-way, as in mvs-texturing's seam leveling, but the
   correction is a bilinear field over blocks of many texels: it cannot make thin lines along a seam (the
   artifact of per-texel Poisson leveling, whose boundary values come from single noisy texel pairs).

Everything is solved on blocks, not texels: a few thousand unknowns whatever the texture size; the texels
only enter through ``np.bincount`` sums and the final bilinear evaluation.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

LUMA = np.array([0.2126, 0.7152, 0.0722])  # Rec. 709 luminance of linear RGB


@dataclass
class LevelOptions:
    """Options of the leveling (see the module docstring)."""

    enabled: bool = True
    reference: str | None = None   # photo whose exposure is kept; None: the first one that can be levelled
    local: bool = True             # also fit the smooth local (seam) correction
    grid: int = 64                 # blocks per side of the texture
    min_blocks: int = 6            # inlier blocks two photos must share to be linked
    min_texels: int = 8            # shared clean texels a block needs to count
    dark: float = 0.002            # linear luminance under which a texel is black
    bad_share: float = 0.95        # a photo is too dark / saturated when this share of its texels is
    max_gain: float = 64.0         # gains outside [1/max_gain, max_gain] are refused (photo left as it is)
    smooth: float = 1.0            # membrane weight between neighbouring blocks (per unit of block data)
    ridge: float = 0.01            # pull of the local correction towards 0
    iterations: int = 3            # reweighting rounds of the local fit


@dataclass
class PhotoLevel:
    """How one photo was levelled."""

    name: str
    status: str                    # reference | levelled | anchor | alone | dark | saturated | unseen | refused | off
    gain: tuple = (1.0, 1.0, 1.0)  # per-channel linear gain applied to the photo
    level_to: str | None = None    # the photo whose exposure it was brought to
    shared_blocks: int = 0         # inlier blocks shared with the photos it is linked to
    local: float = 0.0             # largest local correction where the photo is seen, as |factor − 1|

    @property
    def levelled(self) -> bool:
        return self.status in ("reference", "levelled", "anchor")

    def describe(self) -> str:
        """One line for a report."""
        g = "×(" + ", ".join(f"{x:.3f}" for x in self.gain) + ")"
        if self.status == "reference":
            return f"{self.name}: reference {g}"
        if self.status == "levelled":
            extra = f", local ±{100 * self.local:.1f} %" if self.local >= 0.001 else ""
            return f"{self.name}: {g} to {self.level_to}{extra}"
        if self.status == "anchor":
            return f"{self.name}: {g}, kept (its photos share nothing with the reference)"
        return f"{self.name}: {g} left as it is ({_REASONS[self.status]})"


_REASONS = {
    "alone": "shares no surface with another usable photo",
    "dark": "too dark: nearly all black where it sees the model",
    "saturated": "saturated: nearly all clipped where it sees the model",
    "unseen": "sees none of the model",
    "refused": "the gain it would need is out of range",
    "off": "leveling off",
}


@dataclass
class Leveling:
    """Gains and local corrections of every photo (index order of the views)."""

    photos: list
    log_gain: np.ndarray                          # (N, 3) natural log of the global gains
    fields: list = field(default_factory=list)    # per photo (grid, grid, 3) log correction or None
    grid: int = 64

    def factor(self, i: int, rows: np.ndarray, cols: np.ndarray, size: int) -> np.ndarray | None:
        """(3, K) float32 multiplier of photo i's colours at the texels (rows, cols) of a size² texture, the
        gain times the local correction (interpolated bilinearly between block centres); None when the photo is
        not changed."""
        f = self.fields[i] if i < len(self.fields) else None
        a = self.log_gain[i]
        if f is None:
            if not np.any(a):
                return None
            return np.broadcast_to(np.exp(a).astype(np.float32)[:, None], (3, len(rows)))
        return field_at(np.exp(f + a), rows, cols, size)

    def summary(self) -> str:
        return "; ".join(p.describe() for p in self.photos)


def unlevelled(names, status: str = "off") -> Leveling:
    """Every photo left as it is."""
    return Leveling(photos=[PhotoLevel(name=n, status=status) for n in names], log_gain=np.zeros((len(names), 3)),
                    fields=[None] * len(names))


def block_of(rows: np.ndarray, cols: np.ndarray, size: int, grid: int) -> np.ndarray:
    """Block index (row-major, ``grid`` x ``grid`` blocks) of the texels (rows, cols) of a size² texture."""
    return (rows * grid // size) * grid + cols * grid // size


def field_at(f: np.ndarray, rows: np.ndarray, cols: np.ndarray, size: int) -> np.ndarray:
    """Bilinear value (3, K) float32 of a block field f (G, G, 3) at texels (rows, cols) of a size² texture;
    the block centres are the nodes, constant beyond the outer ones."""
    G = f.shape[0]
    if G == 1:
        return np.broadcast_to(f.reshape(3, 1).astype(np.float32), (3, len(rows))).copy()
    flat = np.ascontiguousarray(f.reshape(-1, 3).T, dtype=np.float32)   # (3, G·G)
    # node below / left of each texel row / column (<= G - 2, so the next one is +1 / +G) and the weight of the
    # next node: tables of ``size``
    t = np.clip((np.arange(size) + 0.5) * (G / size) - 0.5, 0.0, G - 1.0)
    n0 = np.minimum(t.astype(np.int32), G - 2)
    frac = (t - n0).astype(np.float32)
    base = np.take(n0 * G, rows) + np.take(n0, cols)
    ty, tx = np.take(frac, rows), np.take(frac, cols)
    out = np.empty((3, len(rows)), dtype=np.float32)
    for k in range(3):
        fk = flat[k]
        top = np.take(fk, base)
        top += (np.take(fk[1:], base) - top) * tx
        bottom = np.take(fk[G:], base)
        bottom += (np.take(fk[G + 1:], base) - bottom) * tx
        out[k] = top + (bottom - top) * ty
    return out


# --- 1. photo states ---------------------------------------------------------------------------------------

def _photo_state(view, opt: LevelOptions) -> tuple[str, np.ndarray]:
    """(status, usable (K,) bool) of one photo: 'ok' or why it cannot be levelled."""
    n = len(view.index)
    if n == 0:
        return "unseen", np.zeros(0, dtype=bool)
    lum = LUMA @ view.colour
    if np.mean(lum <= opt.dark) >= opt.bad_share:
        return "dark", np.zeros(n, dtype=bool)
    if np.mean(view.clipped) >= opt.bad_share:
        return "saturated", np.zeros(n, dtype=bool)
    return "ok", view.clean & (lum > opt.dark)


# --- 2. pairwise ratios ------------------------------------------------------------------------------------

@dataclass
class _Pair:
    i: int
    j: int
    blocks: np.ndarray   # (B,) inlier blocks
    log_i: np.ndarray    # (B, 3) log of photo i's mean colour in the block (NaN where too dark)
    log_j: np.ndarray
    count: np.ndarray    # (B,) shared clean texels
    ratio: np.ndarray    # (3,) robust mean of log(c_i / c_j)


def _robust_mean(x: np.ndarray, w: np.ndarray) -> tuple[float, np.ndarray]:
    """(weighted mean of the inliers, inlier mask) of samples x (n,): median ± 3 robust sigmas."""
    med = np.median(x)
    mad = 1.4826 * np.median(np.abs(x - med))
    keep = np.abs(x - med) <= max(3.0 * mad, 0.01)
    return float(np.sum(w[keep] * x[keep]) / np.sum(w[keep])), keep


def _block_means(view, usable, ia, block, n_blocks):
    """(count (n_blocks,), sums (n_blocks, 3)) of photo colours over the shared texels ``ia``."""
    sel = np.nonzero(usable)[0][ia]
    b = block[view.index[sel]]
    cnt = np.bincount(b, minlength=n_blocks).astype(np.float64)
    sums = np.stack([np.bincount(b, weights=view.colour[c, sel], minlength=n_blocks) for c in range(3)], -1)
    return cnt, sums


def _pair(i, j, views, usable, block, n_blocks, opt: LevelOptions) -> _Pair | None:
    """Robust log colour ratio of photos i and j over their shared clean blocks; None if they share too few."""
    a = views[i].index[usable[i]]
    b = views[j].index[usable[j]]
    ia = np.minimum(np.searchsorted(a, b), max(len(a) - 1, 0))  # both ascending: where b's texels are in a
    shared = (a[ia] == b) if len(a) else np.zeros(len(b), dtype=bool)
    ia, ib = ia[shared], np.nonzero(shared)[0]
    if len(ia) < opt.min_texels * opt.min_blocks:
        return None
    cnt, si = _block_means(views[i], usable[i], ia, block, n_blocks)
    _, sj = _block_means(views[j], usable[j], ib, block, n_blocks)
    keep = np.nonzero(cnt >= opt.min_texels)[0]
    if len(keep) < opt.min_blocks:
        return None
    cnt, si, sj = cnt[keep], si[keep], sj[keep]
    floor = opt.dark * cnt[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        li = np.where(si > floor, np.log(si / cnt[:, None]), np.nan)
        lj = np.where(sj > floor, np.log(sj / cnt[:, None]), np.nan)
        lum = np.log(np.maximum(si @ LUMA, 1e-30)) - np.log(np.maximum(sj @ LUMA, 1e-30))
    inlier = np.ones(len(keep), dtype=bool)
    ratio = np.zeros(3)
    lum_r, lum_keep = _robust_mean(lum, cnt)
    for c in range(3):
        ok = np.isfinite(li[:, c]) & np.isfinite(lj[:, c])
        if ok.sum() < opt.min_blocks:  # a channel (nearly) absent from the overlap: follow the luminance
            ratio[c] = lum_r
            continue
        ratio[c], k = _robust_mean((li[:, c] - lj[:, c])[ok], cnt[ok])
        inlier[np.nonzero(ok)[0][~k]] = False
    inlier &= lum_keep
    if inlier.sum() < opt.min_blocks:
        return None
    return _Pair(i=i, j=j, blocks=keep[inlier], log_i=li[inlier], log_j=lj[inlier], count=cnt[inlier],
                 ratio=ratio)


# --- 3. global gains ---------------------------------------------------------------------------------------

def _components(n: int, pairs: list[_Pair]) -> list[list[int]]:
    parent = list(range(n))

    def find(k):
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    for p in pairs:
        parent[find(p.i)] = find(p.j)
    groups: dict[int, list[int]] = {}
    for k in range(n):
        groups.setdefault(find(k), []).append(k)
    return list(groups.values())


def _solve_group(members: list[int], anchor: int, pairs: list[_Pair]) -> dict[int, np.ndarray]:
    """Log gains (3,) of the group's photos, anchor fixed at 0: weighted least squares over its pairs."""
    free = [m for m in members if m != anchor]
    slot = {m: k for k, m in enumerate(free)}
    L = np.zeros((len(free), len(free)))
    rhs = np.zeros((len(free), 3))
    for p in pairs:
        if p.i not in members:
            continue
        w = float(len(p.blocks))
        # residual a_i - a_j + r_ij
        for k, sign in ((p.i, 1.0), (p.j, -1.0)):
            if k in slot:
                rhs[slot[k]] -= sign * w * p.ratio
                for m, s2 in ((p.i, 1.0), (p.j, -1.0)):
                    if m in slot:
                        L[slot[k], slot[m]] += sign * s2 * w
    out = {anchor: np.zeros(3)}
    if free:
        sol = np.linalg.solve(L, rhs)
        out.update({m: sol[slot[m]] for m in free})
    return out


def _pick_anchor(members, seen, reference):
    if reference is not None and reference in members:
        return reference
    return max(members, key=lambda k: (seen[k], -k))


# --- 4. local fields ---------------------------------------------------------------------------------------

def _laplacian(x: np.ndarray) -> np.ndarray:
    """Graph Laplacian of the 4-neighbour block grid applied to x (P, G, G, C)."""
    out = np.zeros_like(x)
    for axis in (1, 2):
        d = np.diff(x, axis=axis)
        lo = [slice(None)] * 4
        hi = [slice(None)] * 4
        lo[axis] = slice(0, -1)
        hi[axis] = slice(1, None)
        out[tuple(lo)] -= d
        out[tuple(hi)] += d
    return out


def _fit_fields(n_fit, eqs, G, opt: LevelOptions) -> np.ndarray:
    """Solve the local log corrections (n_fit, G, G, 3) from the data equations (pi, pj, block, e (E, 3),
    w (E, 3)): ``f[pi, block] − f[pj, block] + e ≈ 0``, plus membrane and ridge; conjugate gradients with a
    Jacobi preconditioner, the three channels at once; Cauchy reweighting between rounds."""
    pi, pj, b, e, w0 = eqs
    S = n_fit * G * G
    gi, gj = pi * G * G + b, pj * G * G + b
    deg = np.zeros((G, G))
    deg[:-1] += 1
    deg[1:] += 1
    deg[:, :-1] += 1
    deg[:, 1:] += 1
    base = opt.ridge + opt.smooth * np.tile(deg.ravel(), n_fit)

    def scatter(vals):  # (E, 3) -> (S, 3): + at gi, - at gj
        return np.stack([np.bincount(gi, weights=vals[:, c], minlength=S)
                         - np.bincount(gj, weights=vals[:, c], minlength=S) for c in range(3)], -1)

    f = np.zeros((S, 3))
    w = w0.copy()
    for _ in range(max(1, opt.iterations)):
        diag = base[:, None] + np.stack([np.bincount(gi, weights=w[:, c], minlength=S)
                                         + np.bincount(gj, weights=w[:, c], minlength=S) for c in range(3)], -1)

        def apply(x, w=w):
            out = opt.ridge * x + opt.smooth * _laplacian(x.reshape(n_fit, G, G, 3)).reshape(S, 3)
            return out + scatter(w * (x[gi] - x[gj]))

        f = _pcg(apply, -scatter(w * e), diag, f)
        res = f[gi] - f[gj] + e
        sigma = np.maximum(1.4826 * np.median(np.abs(res[w0 > 0])), 0.005)
        w = w0 / (1.0 + (res / (2.385 * sigma)) ** 2)
    return f.reshape(n_fit, G, G, 3)


def _pcg(apply, b, diag, x0, iters: int = 100, tol: float = 1e-4):
    """Preconditioned conjugate gradients for the SPD operator ``apply`` on columns of b (S, C) at once."""
    x = x0.copy()
    r = b - apply(x)
    z = r / diag
    p = z.copy()
    rz = np.sum(r * z, axis=0)
    b_norm = np.maximum(np.linalg.norm(b, axis=0), 1e-30)
    for _ in range(iters):
        if np.all(np.linalg.norm(r, axis=0) <= tol * b_norm):
            break
        Ap = apply(p)
        alpha = rz / np.maximum(np.sum(p * Ap, axis=0), 1e-300)
        x += alpha * p
        r -= alpha * Ap
        z = r / diag
        rz_new = np.sum(r * z, axis=0)
        p = z + (rz_new / np.maximum(rz, 1e-300)) * p
        rz = rz_new
    return x


def _local_equations(pairs, log_gain, slot):
    """The data equations of the local fit (see ``_fit_fields``) from the pairs' inlier blocks."""
    pi, pj, bl, es, ws = [], [], [], [], []
    for p in pairs:
        e = (log_gain[p.i] + p.log_i) - (log_gain[p.j] + p.log_j)
        ok = np.isfinite(e)
        pi.append(np.full(len(p.blocks), slot[p.i]))
        pj.append(np.full(len(p.blocks), slot[p.j]))
        bl.append(p.blocks)
        es.append(np.where(ok, e, 0.0))
        ws.append(np.where(ok, (p.count / p.count.max())[:, None], 0.0))
    if not pi:
        return None
    return (np.concatenate(pi), np.concatenate(pj), np.concatenate(bl), np.concatenate(es), np.concatenate(ws))


# --- the whole ---------------------------------------------------------------------------------------------

def level_photos(names: list[str], views: list, block: np.ndarray, opt: LevelOptions | None = None) -> Leveling:
    """Gains (and local corrections) of the photos ``views`` (``ViewTexels``, one per name); ``block`` (M,) is
    the block (``block_of``, ``opt.grid``) of every texel the views index. See the module docstring."""
    opt = opt or LevelOptions()
    n = len(views)
    if not opt.enabled:
        return unlevelled(names)
    G = int(opt.grid)
    states, usable = [], []
    for v in views:
        st, us = _photo_state(v, opt)
        states.append(st)
        usable.append(us)
    ok = [k for k in range(n) if states[k] == "ok"]
    pairs = [p for a_, i in enumerate(ok) for j in ok[a_ + 1:]
             if (p := _pair(i, j, views, usable, block, G * G, opt)) is not None]
    seen = [len(v.index) for v in views]
    ref = names.index(opt.reference) if opt.reference in names else None
    if ref is None and ok:
        ref = ok[0]
    photos = [PhotoLevel(name=names[k], status=states[k] if states[k] != "ok" else "alone") for k in range(n)]
    log_gain = _global_gains(names, photos, pairs, seen, ref, opt)
    fields = _local(pairs, photos, log_gain, G, opt, n) if opt.local else [None] * n
    for k in range(n):
        photos[k].gain = tuple(float(x) for x in np.exp(log_gain[k]))
        if fields[k] is not None:
            seen_blocks = np.unique(block[views[k].index])
            photos[k].local = float(np.max(np.abs(np.expm1(fields[k].reshape(-1, 3)[seen_blocks]))))
    return Leveling(photos=photos, log_gain=log_gain, fields=fields, grid=G)


def _global_gains(names, photos, pairs, seen, ref, opt) -> np.ndarray:
    """(N, 3) log gains per linked group (sets the photos' status, level_to and shared_blocks)."""
    n = len(photos)
    log_gain = np.zeros((n, 3))
    for members in _components(n, pairs):
        if len(members) < 2:
            continue
        anchor = _pick_anchor(members, seen, ref)
        sol = _solve_group(members, anchor, pairs)
        for m in members:
            photos[m].status = "reference" if m == ref else ("anchor" if m == anchor else "levelled")
            photos[m].level_to = None if m == anchor else names[anchor]
            log_gain[m] = sol[m]
    for m in range(n):
        if photos[m].levelled and np.any(np.abs(log_gain[m]) > np.log(opt.max_gain)):
            photos[m].status, photos[m].level_to = "refused", None
            log_gain[m] = 0.0
    for p in pairs:
        for k in (p.i, p.j):
            photos[k].shared_blocks += len(p.blocks)
    return log_gain


def _local(pairs, photos, log_gain, G, opt, n):
    """Per photo (G, G, 3) local corrections (None for photos not levelled)."""
    fit = [k for k in range(n) if photos[k].levelled]
    pairs = [p for p in pairs if photos[p.i].levelled and photos[p.j].levelled]
    slot = {k: s for s, k in enumerate(fit)}
    eqs = _local_equations(pairs, log_gain, slot)
    fields = [None] * n
    if eqs is None:
        return fields
    f = _fit_fields(len(fit), eqs, G, opt)
    for k, s in slot.items():
        fields[k] = f[s]
    return fields
