"""Residual blocks through the lens distortion (for :class:`solver.problem.CameraProblem`): every image sample of a
line against the projection of its 3D line, and every point pair's distorted reprojection error.

Conventions as in :mod:`solver.types` and :mod:`solver.distortion`. Notation, for one sample of a line:

- the camera-frame endpoints A, B of the 3D segment and the normal n = (A × B) / |A × B| of their plane through
  the camera centre: the pinhole image of the line is n · (x, y, 1) = 0 in normalised coordinates;
- the sample's distorted normalised point x_d = F⁻¹ (p − c), F = diag(fx, fy), and its undistorted point x
  (x L(|x|²) = x_d, :func:`solver.distortion.undistort_normalised`);
- e = n · (x, y, 1): how far the undistorted sample is off the line.

**Residual (Sampson).** e is a function of the sample's pixel p with gradient g = F⁻¹ J⁻¹ (n1, n2), J = ∂x_d/∂x
= L I + 2 L′ x xᵀ the distortion's Jacobian (symmetric; L′ = dL/ds, s = |x|²). The residual is

    r = e / |g|,

the first-order distance, in the photo's pixels, of the observed sample to the curve the 3D line projects to.
Without distortion (J = I) it is the exact pixel distance to the projected line.

**Jacobian.** J⁻¹ = (I − β x xᵀ) / L with β = 2L′ / (L + 2sL′). With m = J⁻¹ (n1, n2) and h = ∂r/∂n =
(x̃ − (e / |g|²) (J⁻¹ F⁻¹ g, 0)) / |g| (x̃ = (x, y, 1)), the pose increment of CameraProblem (A ← A + ω × A + δt)
moves the unnormalised normal by ω × (A × B) + δt × (B − A), so, r being scale-free in n,

    ∂r/∂ω = n × h,    ∂r/∂δt = (B − A) × h / |A × B|.

The intrinsics move x radially (implicit-function theorem on x L(s) = x_d: dx = J⁻¹ (dx_d − x ∂L)): dx = μ x with

    μ_f = −L / (f (L + 2sL′))    (x_d = F⁻¹ (p − c) scales by −1/f; fy / fx fixed),
    μ_kj = −s^j / (L + 2sL′),

and then, with ds = 2sμ, dL = L′ ds + ∂L/∂θ, dL′ = L″ ds + ∂L′/∂θ (∂L/∂k_j = s^j, ∂L′/∂k_j = j s^(j−1)):
de = μ (n1, n2) · x; dJ m = dL m + (2 dL′ + 4 L′ μ)(x · m) x; dm = −J⁻¹ dJ m; dg = F⁻¹ dm (− g / f for f), and

    dr = de / |g| − e (g · dg) / |g|³.

tests/solver/test_sample_rows.py checks every column against finite differences.

**Points.** The reprojection error p̂ − p with p̂ = c + F x L(s), x = x_c[:2] / z: ∂p̂/∂x = F J, ∂p̂/∂f = (p̂ − c) / f,
∂p̂/∂k_j = F x s^j.
"""

from __future__ import annotations

import numpy as np

from .distortion import undistort_normalised
from .geometry import cross
from .samples import LineSamples
from .types import Intrinsics

#: the distortion coefficients a block can estimate, and their index in Intrinsics.distortion
K_INDEX = {"k1": 0, "k2": 1, "k3": 2}


def _check_free(free: tuple[str, ...], what: str) -> None:
    for name in free:
        if name != "f" and name not in K_INDEX:
            raise ValueError(f"the {what} have no parameter {name!r}")


class _Lens:
    """The radial factor and its derivatives at undistorted normalised points x (2, S)."""

    def __init__(self, x: np.ndarray, k) -> None:
        k1, k2, k3 = k
        s = x[0] * x[0] + x[1] * x[1]
        self.s = s
        self.L = 1.0 + s * (k1 + s * (k2 + s * k3))
        self.L1 = k1 + s * (2.0 * k2 + s * 3.0 * k3)          # dL/ds
        self.L2 = 2.0 * k2 + s * 6.0 * k3                      # d²L/ds²
        self.den = self.L + 2.0 * s * self.L1                  # d(ρ L(ρ²))/dρ: J's radial eigenvalue

    def d_coefficient(self, j: int) -> tuple[np.ndarray, np.ndarray]:
        """∂L/∂k_j, ∂L′/∂k_j (j = 1, 2, 3)."""
        s = self.s
        if j == 1:
            return s, np.ones_like(s)
        if j == 2:
            return s * s, 2.0 * s
        return s * s * s, 3.0 * s * s


class SampleRows:
    """One residual per image sample: its Sampson distance (photo px) to the projection of its 3D line.

    samples: the N lines' samples in the photo's pixels; lines_3d (N, 2, 3) world endpoints; K: the principal
    point (fixed) and the aspect fy / fx (kept when the focal length is free).
    """

    def __init__(self, samples: LineSamples, lines_3d: np.ndarray, K: Intrinsics) -> None:
        self.samples = samples
        self.line = samples.line
        self.m = len(samples.uv)
        X = np.asarray(lines_3d, float).reshape(-1, 3)
        self.XhT = np.ones((4, len(X)))                       #: (4, 2N) homogeneous endpoints
        self.XhT[:3] = X.T
        self.du = samples.uv[:, 0] - K.cx                      #: (S,) offsets from the principal point, px
        self.dv = samples.uv[:, 1] - K.cy

    def _normals(self, x) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Unit plane normals per sample (3, S), B − A per sample (3, S), |A × B| per sample (S,)."""
        Xc = x.P @ self.XhT
        A, B = Xc[:, 0::2], Xc[:, 1::2]
        n = cross(A.T, B.T).T
        nn = np.sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2])
        li = self.line
        return (n / nn)[:, li], (B - A)[:, li], nn[li]

    def _points(self, K: Intrinsics) -> tuple[np.ndarray, np.ndarray]:
        """Distorted and undistorted normalised samples (2, S)."""
        xd = np.stack([self.du / K.fx, self.dv / K.fy])
        if not K.has_distortion:
            return xd, xd
        return xd, undistort_normalised(xd.T, K.distortion).T

    def residuals(self, x) -> np.ndarray:
        n, _, _ = self._normals(x)
        _, xu = self._points(x.K)
        return self._residual(n, xu, x.K)[0]

    def _residual(self, n: np.ndarray, xu: np.ndarray, K: Intrinsics):
        e = n[0] * xu[0] + n[1] * xu[1] + n[2]
        if K.has_distortion:
            lens = _Lens(xu, K.distortion)
            beta = 2.0 * lens.L1 / lens.den
            xm = xu[0] * n[0] + xu[1] * n[1]
            m = (n[:2] - beta * xm * xu) / lens.L
        else:
            lens = beta = None
            m = n[:2]
        g = np.stack([m[0] / K.fx, m[1] / K.fy])
        ig = 1.0 / np.sqrt(g[0] * g[0] + g[1] * g[1])
        return e * ig, e, m, g, ig, lens, beta

    def linearize(self, x, free: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
        """Residuals (S,) and JT (6 + len(free), S), see the module docstring."""
        _check_free(free, "sample rows")
        K = x.K
        n, BA, nn = self._normals(x)
        xd, xu = self._points(K)
        r, e, m, g, ig, lens, beta = self._residual(n, xu, K)
        w = np.stack([g[0] / K.fx, g[1] / K.fy])                            # F⁻¹ g
        if lens is not None:
            w = (w - beta * (xu[0] * w[0] + xu[1] * w[1]) * xu) / lens.L  # J⁻¹ F⁻¹ g
        c = e * ig * ig
        h = np.stack([xu[0] - c * w[0], xu[1] - c * w[1], np.ones_like(e)]) * ig
        rows = [cross(n.T, h.T).T, cross(BA.T, h.T).T / nn]
        for name in free:
            rows.append(self._d_intrinsic(name, K, n, xd, xu, e, m, g, ig, lens, beta)[None])
        return r, np.concatenate(rows)

    def _d_intrinsic(self, name, K, n, xd, xu, e, m, g, ig, lens, beta) -> np.ndarray:
        """∂r/∂θ (S,) for θ = "f" or a distortion coefficient."""
        if lens is None:     # no distortion at this state: J = I (the coefficients still move L)
            lens = _Lens(xu, K.distortion)
            beta = 2.0 * lens.L1 / lens.den
        if name == "f":
            mu = -lens.L / (K.fx * lens.den)
            dL_k = dL1_k = 0.0
        else:
            j = K_INDEX[name] + 1
            dL_k, dL1_k = lens.d_coefficient(j)
            mu = -dL_k / lens.den
        ds = 2.0 * lens.s * mu
        dL = lens.L1 * ds + dL_k
        dL1 = lens.L2 * ds + dL1_k
        de = mu * (n[0] * xu[0] + n[1] * xu[1])
        xm = xu[0] * m[0] + xu[1] * m[1]
        dJm = dL * m + (2.0 * dL1 + 4.0 * lens.L1 * mu) * xm * xu
        dm = -(dJm - beta * (xu[0] * dJm[0] + xu[1] * dJm[1]) * xu) / lens.L
        dg = np.stack([dm[0] / K.fx, dm[1] / K.fy])
        if name == "f":
            dg = dg - g / K.fx
        return de * ig - e * ig ** 3 * (g[0] * dg[0] + g[1] * dg[1])


class PointRows:
    """Two residuals per point pair: its reprojection error (u, v) in the photo's pixels, through the distortion.

    points_2d (M, 2) photo pixels, points_3d (M, 3) world.
    """

    def __init__(self, points_2d: np.ndarray, points_3d: np.ndarray) -> None:
        self.p = np.asarray(points_2d, float).reshape(-1, 2)
        self.m = 2 * len(self.p)
        self.XhT = np.ones((4, len(self.p)))
        self.XhT[:3] = np.asarray(points_3d, float).reshape(-1, 3).T

    def _project(self, x):
        K = x.K
        Xc = x.P @ self.XhT
        iz = 1.0 / Xc[2]
        xn = Xc[:2] * iz
        lens = _Lens(xn, K.distortion)
        xdist = xn * lens.L
        uv = np.stack([K.cx + K.fx * xdist[0], K.cy + K.fy * xdist[1]])
        return Xc, iz, xn, lens, uv

    def residuals(self, x) -> np.ndarray:
        uv = self._project(x)[4]
        return (uv - self.p.T).T.ravel()

    def linearize(self, x, free: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
        """Residuals (2M,) (u, v of each point in turn) and JT (6 + len(free), 2M)."""
        _check_free(free, "point rows")
        K = x.K
        Xc, iz, xn, lens, uv = self._project(x)
        M = len(self.p)
        # ∂p̂/∂x = F J (2, 2, M); ∂x/∂x_c = [I, −x] / z
        J = np.empty((2, 2, M))
        J[0, 0] = lens.L + 2.0 * lens.L1 * xn[0] * xn[0]
        J[1, 1] = lens.L + 2.0 * lens.L1 * xn[1] * xn[1]
        J[0, 1] = J[1, 0] = 2.0 * lens.L1 * xn[0] * xn[1]
        J[0] *= K.fx
        J[1] *= K.fy
        JT = np.empty((6 + len(free), 2, M))
        for row in range(2):
            gam = np.stack([J[row, 0] * iz, J[row, 1] * iz, -(J[row, 0] * xn[0] + J[row, 1] * xn[1]) * iz])
            JT[0:3, row] = cross(Xc.T, gam.T).T
            JT[3:6, row] = gam
        for i, name in enumerate(free):
            if name == "f":
                JT[6 + i, 0] = (uv[0] - K.cx) / K.fx
                JT[6 + i, 1] = (uv[1] - K.cy) / K.fx
            else:
                dL = lens.d_coefficient(K_INDEX[name] + 1)[0]
                JT[6 + i, 0] = K.fx * xn[0] * dL
                JT[6 + i, 1] = K.fy * xn[1] * dL
        r = (uv - self.p.T).T.ravel()
        return r, JT.transpose(0, 2, 1).reshape(6 + len(free), -1)
