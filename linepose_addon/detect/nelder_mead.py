# SPDX-License-Identifier: GPL-3.0-or-later
"""Nelder–Mead minimisation of a function of a few variables without derivatives (the classic reflection,
expansion, contraction and shrink coefficients 1, 2, ½, ½), stopped after a number of evaluations or when the
simplex has shrunk to a thousandth of its first size."""

from __future__ import annotations

import numpy as np

__all__ = ("nelder_mead",)


def nelder_mead(fun, x0: np.ndarray, step: float, max_evals: int) -> tuple[np.ndarray, float]:
    """Minimise ``fun`` from x0 (n,) with an initial simplex of size ``step`` (the classic coefficients)."""
    n = len(x0)
    pts = np.vstack([x0, x0 + step * np.eye(n)])
    vals = np.array([fun(p) for p in pts])
    evals = n + 1
    while evals < max_evals and np.ptp(pts, axis=0).max() > 1e-3 * step:
        order = np.argsort(vals)
        pts, vals = pts[order], vals[order]
        c = pts[:-1].mean(axis=0)
        xr = 2.0 * c - pts[-1]
        fr = fun(xr)
        evals += 1
        if fr < vals[0]:
            xe = 3.0 * c - 2.0 * pts[-1]
            fe = fun(xe)
            evals += 1
            pts[-1], vals[-1] = (xe, fe) if fe < fr else (xr, fr)
        elif fr < vals[-2]:
            pts[-1], vals[-1] = xr, fr
        else:
            xc = 0.5 * (c + pts[-1])
            fc = fun(xc)
            evals += 1
            if fc < vals[-1]:
                pts[-1], vals[-1] = xc, fc
            else:
                pts[1:] = 0.5 * (pts[0] + pts[1:])
                vals[1:] = [fun(p) for p in pts[1:]]
                evals += n
    i = int(np.argmin(vals))
    return pts[i], float(vals[i])
