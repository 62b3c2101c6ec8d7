"""Levenberg–Marquardt over a generic least-squares Problem: the one non-linear optimiser of the solver.

The Problem interface (:class:`solver.problem.CameraProblem` is the one the solver uses)::

    problem.residuals(x) -> r (m,)                   # residuals at the parameter state x
    problem.linearize(x) -> (r (m,), JT (p, m))      # residuals and the TRANSPOSED Jacobian ∂r/∂δ at x
    problem.step(x, delta (p,)) -> x' | None         # x ⊞ δ, or None when it leaves the domain (f ≤ 0 …)

The state x is opaque here: only the problem reads it and moves it by an increment δ, whose size p is that of
JT's first axis (6 pose parameters, + a focal length, + distortion coefficients …).

Each iteration solves the damped normal equations (JᵀJ + λ diag JᵀJ) δ = −Jᵀr through the inverse of the
matrix: undamped, it is (JᵀJ)⁻¹, which the result carries for the covariance. A step is accepted when it does
not increase the cost ½ ‖r‖². λ starts at 0 (Gauss–Newton steps while they succeed); a rejected step raises it
to ``min_lambda``, then tenfold per rejection; an accepted one lowers it tenfold, back to 0 below
``min_lambda``. Stop rules, named by :attr:`LMResult.stop`:

- ``"gradient"``: the step would move the residuals by ‖J δ‖ ≤ ``gradient_tol`` · ‖r‖. For a Gauss–Newton
  step ‖J δ‖² = rᵀJ (JᵀJ)⁻¹ Jᵀr: r is orthogonal to the range of J, x is a stationary point.
- ``"step"``: the step would move the residuals by ‖J δ‖ ≤ ``step_tol`` (in the residuals' units).
- ``"decrease"``: after an accepted step, the decrease still to come, estimated as this step's decrease times
  the contraction θ of the error per step, is ≤ ``decrease_tol`` × cost. θ = max(|actual / predicted − 1|,
  actual / cost): near its fixed point Gauss–Newton's error shrinks per step by about the relative error of its
  quadratic model; the second term keeps a large step that matched its model by chance from stopping early.
- ``"no_decrease"``: no step decreases the cost, even damped by ``max_lambda`` (also when JᵀJ is singular, e.g.
  a parameter that no residual depends on).
- ``"max_iterations"``: the iteration cap (one iteration = one linearisation, ≥ 1).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np


class LMOptions(NamedTuple):
    max_iterations: int = 50      #: ≥ 1
    gradient_tol: float = 1e-12   #: on ‖J δ‖ / ‖r‖
    step_tol: float = 1e-10       #: on ‖J δ‖, in the residuals' units
    decrease_tol: float = 1e-6    #: on the estimated decrease still to come, relative to the cost
    min_lambda: float = 1e-6      #: the damping after a rejected Gauss–Newton step (relative to diag JᵀJ)
    max_lambda: float = 1e6


class LMResult(NamedTuple):
    x: Any                 #: the final state (never worse than the start)
    cost: float            #: ½ ‖r‖² at x
    r: np.ndarray          #: (m,) residuals at x
    H: np.ndarray          #: (p, p) JᵀJ of the last linearisation (at x, or at the state before the last step)
    H_inv: np.ndarray | None   #: (p, p) its inverse, when its step was undamped (else None)
    iterations: int
    stop: str              #: which stop rule ended the iteration (see the module docstring)


def levenberg_marquardt(problem, x, options: LMOptions | None = None) -> LMResult:
    """Minimise ½ ‖problem.residuals(x)‖² from the state ``x``."""
    o = options or LMOptions()
    r, JT = problem.linearize(x)
    cost = 0.5 * float(r @ r)
    lam, it, stop = 0.0, 0, "max_iterations"
    while it < o.max_iterations:
        it += 1
        g, H = JT @ r, JT @ JT.T
        trial = _damped_step(problem, x, g, H, cost, lam, o)
        lam, H_inv = trial.lam, trial.H_inv
        if trial.stop:
            stop = trial.stop
            break
        decrease = cost - trial.cost
        x, r, cost = trial.x, trial.r, trial.cost
        lam = lam / 10.0 if lam > o.min_lambda else 0.0
        # the decrease still to come ≈ this step's decrease × the contraction of the error per step
        contraction = max(abs(decrease - trial.predicted) / max(abs(trial.predicted), 1e-300),
                          decrease / max(cost, 1e-300))
        if decrease * contraction <= o.decrease_tol * cost:
            stop = "decrease"
            break
        if it < o.max_iterations:
            r, JT = problem.linearize(x)
    return LMResult(x, cost, r, H, H_inv, it, stop)


class _Trial(NamedTuple):
    stop: str | None          #: "gradient", "step" or "no_decrease" when no step was taken
    lam: float                #: the damping of the step
    H_inv: np.ndarray | None  #: H⁻¹ when the step was undamped
    x: Any = None             #: the state after the step, its residuals and cost
    r: np.ndarray | None = None
    cost: float = np.inf
    predicted: float = 0.0    #: the decrease the quadratic model predicted


def _damped_step(problem, x, g: np.ndarray, H: np.ndarray, cost: float, lam: float, o: LMOptions) -> _Trial:
    """The first step of damping λ, then 10 λ, 100 λ, … that does not increase the cost."""
    H_inv = None
    while lam <= o.max_lambda:
        try:
            A_inv = np.linalg.inv(H + np.diag(lam * H.diagonal()) if lam else H)
        except np.linalg.LinAlgError:
            lam = max(10.0 * lam, o.min_lambda)
            continue
        H_inv = None if lam else A_inv
        delta = -(A_inv @ g)
        moved = float(delta @ H @ delta)                      # ‖J δ‖² (NaN or inf: no usable step)
        if moved <= o.gradient_tol ** 2 * 2.0 * cost:
            return _Trial("gradient", lam, H_inv)
        if moved <= o.step_tol ** 2:
            return _Trial("step", lam, H_inv)
        x_new = problem.step(x, delta) if math.isfinite(moved) else None
        if x_new is not None:
            r = problem.residuals(x_new)
            cost_new = 0.5 * float(r @ r)
            if cost_new <= cost:                              # False for NaN
                return _Trial(None, lam, H_inv, x_new, r, cost_new, -float(g @ delta) - 0.5 * moved)
        lam = max(10.0 * lam, o.min_lambda)
    return _Trial("no_decrease", lam, H_inv)
