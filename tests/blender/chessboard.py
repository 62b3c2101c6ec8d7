# SPDX-License-Identifier: GPL-3.0-or-later
"""A webcam-like photo of a printed chessboard on a table, through a lens with known barrel distortion.

Pure NumPy (the GUI scripts and the Blender tests save it as a JPEG through bpy). The camera follows the
project's conventions (pixels top-left origin, y down, pixel centres at +0.5; world->camera x_c = R X + t, camera
x right, y down, z forward) and the lens is Blender's POLYNOMIAL model of issue 10's contract: a pinhole pixel
p_u maps to the photo pixel p_d = c + f·x_n·(1 + k1 r² + k2 r⁴) with x_n = (p_u - c) / f, r = |x_n|.

The board lies in the world plane z = 0, its squares of ``SQUARE`` metres from (0, 0) to (COLS·SQUARE,
ROWS·SQUARE), on a white sheet with a margin, on a wooden table. :func:`render` inverts the lens per
supersample (Newton), intersects the ray with the plane and shades; then blur, noise and (by the caller)
JPEG compression.
"""

import numpy as np

COLS, ROWS = 9, 7          # squares
SQUARE = 0.025             # m
MARGIN = 0.018             # white paper around the pattern, m
PAPER, INK, TABLE = 0.92, 0.07, np.array([0.50, 0.36, 0.22])

WIDTH, HEIGHT = 640, 480
FOCAL = 540.0              # px
K1, K2 = -0.28, 0.06       # barrel


def look_at(eye, target):
    """(R, t) world->camera for a camera at ``eye`` looking at ``target`` (world z up; image y down)."""
    eye, target = np.asarray(eye, float), np.asarray(target, float)
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.stack([x, y, z])
    return R, -R @ eye


CENTRE = np.array([COLS * SQUARE / 2, ROWS * SQUARE / 2, 0.0])
POSE = look_at(CENTRE + np.array([0.05, -0.19, 0.205]), CENTRE + np.array([0.0, 0.006, 0.0]))


def distort(xn, k1=K1, k2=K2):
    """Normalised pinhole coordinates (..., 2) -> distorted normalised coordinates."""
    r2 = np.sum(xn * xn, axis=-1, keepdims=True)
    return xn * (1.0 + k1 * r2 + k2 * r2 * r2)


def undistort(xd, k1=K1, k2=K2, iterations=12):
    """Distorted normalised coordinates (..., 2) -> pinhole ones (Newton on the radius)."""
    rd = np.linalg.norm(xd, axis=-1, keepdims=True)
    r = rd.copy()
    for _ in range(iterations):
        f = r * (1 + k1 * r ** 2 + k2 * r ** 4) - rd
        df = 1 + 3 * k1 * r ** 2 + 5 * k2 * r ** 4
        r = r - f / df
    scale = np.where(rd > 1e-12, r / np.maximum(rd, 1e-12), 1.0)
    return xd * scale


def project(X, pose=POSE, f=FOCAL, size=(WIDTH, HEIGHT), k=(K1, K2)):
    """World points (N, 3) -> photo pixels (N, 2) through the distorting lens."""
    R, t = pose
    Xc = np.asarray(X, float) @ R.T + t
    xn = Xc[:, :2] / Xc[:, 2:3]
    c = np.array([size[0] / 2, size[1] / 2])
    return c + f * distort(xn, *k)


def _shade(X, Y, rng_field):
    """Colour (..., 3) of the world plane at (X, Y)."""
    inside = (X >= 0) & (X < COLS * SQUARE) & (Y >= 0) & (Y < ROWS * SQUARE)
    i = np.floor(X / SQUARE).astype(int)
    j = np.floor(Y / SQUARE).astype(int)
    black = inside & ((i + j) % 2 == 0)
    paper = (X >= -MARGIN) & (X < COLS * SQUARE + MARGIN) & (Y >= -MARGIN) & (Y < ROWS * SQUARE + MARGIN)
    grain = 0.85 + 0.15 * np.sin(40.0 * X + 3.0 * np.sin(9.0 * Y)) * rng_field
    out = TABLE * grain[..., None]
    out = np.where(paper[..., None], PAPER, out)
    return np.where(black[..., None], INK, out)


def render(seed=0, ss=3, noise=0.012, blur=0.7, pose=POSE, f=FOCAL, k=(K1, K2)):
    """(HEIGHT, WIDTH, 3) float photo, row 0 = top, values 0..1 (sRGB-like display values)."""
    R, t = pose
    C = -R.T @ t
    h, w = HEIGHT, WIDTH
    ys = (np.arange(h * ss) + 0.5) / ss
    xs = (np.arange(w * ss) + 0.5) / ss
    px = np.stack(np.meshgrid(xs, ys), axis=-1)
    c = np.array([w / 2, h / 2])
    xn = undistort((px - c) / f, *k)
    rays = np.concatenate([xn, np.ones(xn.shape[:-1] + (1,))], axis=-1) @ R      # camera -> world directions
    s = -C[2] / rays[..., 2]
    X = C[0] + s * rays[..., 0]
    Y = C[1] + s * rays[..., 1]
    field = np.random.default_rng(seed + 1).uniform(0.7, 1.0)
    img = _shade(X, Y, field).reshape(h, ss, w, ss, 3).mean(axis=(1, 3))
    # lens vignetting, a little blur, sensor noise
    rr = np.sum(((px[::ss, ::ss] - c) / (0.75 * w)) ** 2, axis=-1)
    img = img * (1.0 - 0.25 * rr)[..., None]
    if blur > 0:
        img = _blur(img, blur)
    img = img + np.random.default_rng(seed).normal(0.0, noise, img.shape)
    return np.clip(img, 0.0, 1.0)


def _blur(img, sigma):
    """Separable Gaussian blur of (H, W, C) with edge replication."""
    r = int(np.ceil(3 * sigma))
    g = np.exp(-0.5 * (np.arange(-r, r + 1) / sigma) ** 2)
    g /= g.sum()
    for axis in (0, 1):
        pad = [(0, 0)] * img.ndim
        pad[axis] = (r, r)
        p = np.pad(img, pad, mode="edge")
        n = img.shape[axis]
        img = sum(gk * np.take(p, np.arange(k, k + n), axis=axis) for k, gk in enumerate(g))
    return img


def grid_lines():
    """The world lines of the pattern: [(name, (2, 3) ends)] — the ROWS + 1 lines along x, COLS + 1 along y."""
    out = []
    for j in range(ROWS + 1):
        out.append((f"row {j}", np.array([[0.0, j * SQUARE, 0.0], [COLS * SQUARE, j * SQUARE, 0.0]])))
    for i in range(COLS + 1):
        out.append((f"col {i}", np.array([[i * SQUARE, 0.0, 0.0], [i * SQUARE, ROWS * SQUARE, 0.0]])))
    return out


def photo_line(world, inset=0.08, n=60):
    """Photo pixels (n, 2) along the image of a world line (a curve, through the lens), leaving out ``inset``
    of its length at each end; [0] and [-1] are where a user would start and end a drag."""
    a, b = np.asarray(world, float)
    s = np.linspace(inset, 1.0 - inset, n)
    return project(a + s[:, None] * (b - a))


def save_jpeg(bpy, img, path, quality=80):
    """Save (H, W, 3) display values as a JPEG through a bpy image (removed afterwards)."""
    h, w = img.shape[:2]
    im = bpy.data.images.new("chessboard (temporary)", w, h, alpha=False)
    px = np.ones((h, w, 4), np.float32)
    px[..., :3] = img[::-1]
    im.pixels.foreach_set(px.ravel())
    im.filepath_raw = path
    im.file_format = 'JPEG'
    scene = bpy.context.scene
    old = scene.render.image_settings.quality
    scene.render.image_settings.quality = quality
    try:
        im.save(quality=quality) if bpy.app.version >= (4, 0, 0) and _save_takes_quality(im) else im.save()
    finally:
        scene.render.image_settings.quality = old
        bpy.data.images.remove(im)
    return path


def _save_takes_quality(im):
    try:
        params = im.bl_rna.functions["save"].parameters
    except (KeyError, AttributeError):
        return False
    return "quality" in params.keys()
