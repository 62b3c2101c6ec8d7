"""The camera problem that :func:`solver.lm.levenberg_marquardt` minimises: state, parameters, residual blocks.

State
    :class:`CameraState` (P = [R | t] (3, 4) world→camera, K :class:`~solver.types.Intrinsics`).

Parameters (the increment δ of size p = 6 + len(free))
    δ[0:3] = ω and δ[3:6] = δt move the camera frame: x_c ← exp([ω]×) x_c + δt (R ← exp([ω]×) R,
    t ← exp([ω]×) t + δt: ω turns the camera about its own centre). Then one entry per name in ``free``, the
    intrinsics estimated with the pose, in that order: ``"f"`` (fx = f, fy = f · fy/fx of the start) and the
    distortion coefficients ``"k1"``, ``"k2"``, ``"k3"`` (:mod:`solver.distortion`), moved together by
    :func:`step_intrinsics` (a step that makes the lens fold the frame over leaves the domain); the blocks give
    their Jacobian rows; :mod:`solver.covariance` reads their σ by name.

Residual blocks
    A block has ``residuals(x) -> (m_b,)`` and ``linearize(x, free) -> (r (m_b,), JT (p, m_b))``, its rows in
    the order of δ; it raises ValueError for a free parameter it does not model. :class:`CameraProblem` stacks
    its blocks (one block costs no stacking), so residuals of different kinds combine in one problem:

    - :class:`PinholeRows` (pinhole camera): every line endpoint against its image line (two rows per two-point
      line) and every point against the lines u = u_p, v = v_p (its reprojection error, two rows per point);
    - :class:`solver.sample_rows.SampleRows` (through K's distortion): every image sample of a line against the
      projection of its 3D line (one row per sample), and :class:`solver.sample_rows.PointRows`: every point's
      distorted reprojection error (two rows per point). They model "f", "k1", "k2" and "k3".

Conventions as in :mod:`solver.types`.
"""

from __future__ import annotations

from dataclasses import replace
from typing import NamedTuple

import numpy as np

from .geometry import so3_exp
from .types import Intrinsics, InvalidInputError


class CameraState(NamedTuple):
    """The LM's state: the pose P = [R | t] (3, 4), world→camera, and the intrinsics."""

    P: np.ndarray
    K: Intrinsics

    @property
    def R(self) -> np.ndarray:
        return self.P[:, :3]

    @property
    def t(self) -> np.ndarray:
        return self.P[:, 3]

    @classmethod
    def of(cls, R: np.ndarray, t: np.ndarray, K: Intrinsics) -> CameraState:
        return cls(np.concatenate((R, t[:, None]), axis=1), K)


#: the intrinsic parameters an increment can move: the focal length and the distortion coefficients
#: (their index in ``Intrinsics.distortion``)
INTRINSICS = {"f": None, "k1": 0, "k2": 1, "k3": 2}


def step_intrinsics(K: Intrinsics, free: tuple[str, ...], d: list[float]) -> Intrinsics | None:
    """K moved by the increments d of the parameters ``free`` (all at once), or None when that leaves the domain:
    a focal length ≤ 0, or a lens that folds the frame over (:mod:`solver.distortion`)."""
    f, k = K.fx, None
    for name, di in zip(free, d):
        j = INTRINSICS[name]
        if j is None:
            f += di
        else:
            k = list(K.distortion) if k is None else k
            k[j] += di
    if not f > 0.0:
        return None
    try:
        if k is None:
            return K.with_focal(f)
        return replace(K, fx=f, fy=f * (K.fy / K.fx), distortion=tuple(k))
    except InvalidInputError:      # the lens folds the frame over (at this focal length)
        return None


class Problem:
    """The pinhole residual rows of one pose problem, independent of the intrinsics.

    lines_px (N, 3) unit image lines (a² + b² = 1, see :func:`solver.geometry.image_lines`), lines_3d (N, 2, 3)
    world endpoints, points_2d (M, 2) pixels, points_3d (M, 3) world. Row k has a world point X_k and a pixel line
    (a_k, b_k, c_k); its residual is a_k u_k + b_k v_k + c_k for the projection (u_k, v_k) of X_k: for a line pair
    its two endpoints against its image line, for a point pair the point against the lines u = u_p and v = v_p.
    """

    def __init__(self, lines_px: np.ndarray, lines_3d: np.ndarray, points_2d: np.ndarray | None = None,
                 points_3d: np.ndarray | None = None) -> None:
        self.n_lines = len(lines_px)
        self.n_points = 0 if points_3d is None else len(points_3d)
        self.m = 2 * self.n_lines + 2 * self.n_points
        self.X = lines_3d.reshape(-1, 3)                            #: (2N, 3) line endpoints
        self.lines = np.repeat(lines_px, 2, axis=0)                 #: (m, 3) the pixel line of each row
        X_rows = self.X
        self.Xp = np.zeros((0, 3))                                  #: (M, 3) points
        if self.n_points:
            self.Xp = np.asarray(points_3d, float).reshape(-1, 3)
            axis_lines = np.zeros((2 * self.n_points, 3))           # u − u_p = 0, v − v_p = 0
            axis_lines[0::2, 0] = axis_lines[1::2, 1] = 1.0
            axis_lines[:, 2] = -np.asarray(points_2d, float).ravel()
            self.lines = np.concatenate([self.lines, axis_lines])
            X_rows = np.concatenate([self.X, np.repeat(self.Xp, 2, axis=0)])
        self.XhT = np.ones((4, self.m))                             #: (4, m) homogeneous world points
        self.XhT[:3] = X_rows.T

    def block(self, K: Intrinsics) -> PinholeRows:
        """The rows as an LM residual block for intrinsics with K's principal point and aspect ratio."""
        return PinholeRows(self, K)

    def residuals(self, R: np.ndarray, t: np.ndarray, K: Intrinsics) -> np.ndarray:
        """Residuals (m,) at the pose (R, t), px."""
        return self.block(K).residuals(CameraState.of(R, t, K))

    def linearize(self, R: np.ndarray, t: np.ndarray, K: Intrinsics, estimate_focal: bool
                  ) -> tuple[np.ndarray, np.ndarray]:
        """Residuals (m,) and the TRANSPOSED Jacobian (6 or 7, m) w.r.t. (ω, δt[, f]) at the pose (R, t)."""
        return self.block(K).linearize(CameraState.of(R, t, K), ("f",) if estimate_focal else ())


class PinholeRows:
    """The rows of a :class:`Problem` prepared for the intrinsics K (a residual block of :class:`CameraProblem`).

    With x_c = P X̃_k and (x, y) = x_c[:2] / z: ``r_k = α_k x + β_k y + γ_k``, α = fx a, β = fy b and
    γ = a cx + b cy + c (the image line through the projection of X_k). A state whose focal length f differs
    from K's (the focal length estimated) scales α and β by f / K.fx: the aspect fy / fx stays K's.
    """

    def __init__(self, problem: Problem, K: Intrinsics) -> None:
        a, b, c = problem.lines.T
        self.XhT, self.f = problem.XhT, K.fx
        self.alpha, self.beta = K.fx * a, K.fy * b
        self.gamma = a * K.cx + b * K.cy + c

    def _coefficients(self, K: Intrinsics) -> tuple[np.ndarray, np.ndarray]:
        """α, β at the focal length of K."""
        if K.fx == self.f:
            return self.alpha, self.beta
        s = K.fx / self.f
        return s * self.alpha, s * self.beta

    def residuals(self, x: CameraState) -> np.ndarray:
        alpha, beta = self._coefficients(x.K)
        xc = x.P @ self.XhT
        return (alpha * xc[0] + beta * xc[1]) / xc[2] + self.gamma

    def linearize(self, x: CameraState, free: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
        """Residuals (m,) and JT (6 + len(free), m). The rotation rows depend on the normalised image point only:
        J_ω = x_c × ∂r/∂x_c, for the increment of :class:`CameraProblem`."""
        fa, fb = self._coefficients(x.K)
        xc = x.P @ self.XhT
        iz = 1.0 / xc[2]
        xn, yn = xc[0] * iz, xc[1] * iz
        fs = fa * xn + fb * yn                 # α x + β y
        rows = [-fb - yn * fs, fa + xn * fs, fb * xn - fa * yn,     # x_c × (α, β, −α x − β y) / z
                fa * iz, fb * iz, -fs * iz]
        for name in free:
            if name != "f":
                raise ValueError(f"the pinhole rows have no parameter {name!r}")
            rows.append(fs / x.K.fx)
        return fs + self.gamma, np.array(rows)


class CameraProblem:
    """The LM Problem (see :mod:`solver.lm`) of residual blocks over a :class:`CameraState`, with the intrinsics
    named in ``free`` estimated too."""

    def __init__(self, blocks: list, free: tuple[str, ...] = ()) -> None:
        self.blocks, self.free = blocks, free
        self.n_params = 6 + len(free)     #: the size of an increment

    def residuals(self, x: CameraState) -> np.ndarray:
        if len(self.blocks) == 1:
            return self.blocks[0].residuals(x)
        return np.concatenate([b.residuals(x) for b in self.blocks])

    def linearize(self, x: CameraState) -> tuple[np.ndarray, np.ndarray]:
        if len(self.blocks) == 1:
            return self.blocks[0].linearize(x, self.free)
        parts = [b.linearize(x, self.free) for b in self.blocks]
        return np.concatenate([r for r, _ in parts]), np.concatenate([JT for _, JT in parts], axis=1)

    def step(self, x: CameraState, delta: np.ndarray) -> CameraState | None:
        P = so3_exp(delta[:3]) @ x.P
        P[:, 3] += delta[3:6]
        K = x.K
        if self.free:
            K = step_intrinsics(K, self.free, delta[6:].tolist())
            if K is None:
                return None
        return CameraState(P, K)
