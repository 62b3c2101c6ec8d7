# SPDX-License-Identifier: GPL-3.0-or-later
"""The lens options shared by solve_camera.py and texture_from_photo.py (loaded by its path, like
addon_session.py).

- ``--distortion K1[,K2[,K3]]``: the photo's radial distortion (Blender's Polynomial model, the camera tracker's;
  missing coefficients are 0; a negative K1 as ``--distortion=-0.2,0.01``). Default: the pairs file's
  ``intrinsics.distortion``, else none.
- ``--estimate-distortion k1|k1k2``: let the solver estimate k1 (or k1 and k2) with the pose, from the curvature
  of the lines' samples (the other coefficients stay as given).
"""

import math


def add_arguments(p) -> None:
    """Add the options to an argparse parser."""
    p.add_argument("--distortion", metavar="K1[,K2[,K3]]",
                   help="the lens' radial distortion (Polynomial model; default: the pairs file's, else none); "
                        "write a negative K1 as --distortion=-0.2")
    p.add_argument("--estimate-distortion", choices=("k1", "k1k2"),
                   help="estimate k1 (or k1 and k2) with the pose from the lines' curvature")


def check(a, fail) -> None:
    """Parse ``a.distortion`` into a tuple of floats in place; a bad value -> ``fail(message)``."""
    if a.distortion is None:
        return
    parts = [s.strip() for s in a.distortion.split(",")]
    try:
        vals = tuple(float(s) for s in parts)
    except ValueError:
        fail(f"--distortion takes K1[,K2[,K3]] (numbers), got {a.distortion!r}")
    if not 1 <= len(vals) <= 3:
        fail(f"--distortion takes 1 to 3 coefficients (K1[,K2[,K3]]), got {len(vals)}")
    if not all(math.isfinite(v) for v in vals):
        fail(f"--distortion coefficients must be finite, got {a.distortion!r}")
    a.distortion = vals


def apply(headless, photo, a, log) -> None:
    """The command line's lens into the photo (after its pairs file): LinePoseError for coefficients that fold
    the photo over."""
    headless.set_lens(photo, a.distortion, a.estimate_distortion)
    k = (photo.k1, photo.k2, photo.k3)
    if any(k) or a.estimate_distortion:
        est = f", estimating {a.estimate_distortion}" if a.estimate_distortion else ""
        log(f"lens: k1 {k[0]:g}, k2 {k[1]:g}, k3 {k[2]:g}{est}")


def report(headless, photo) -> str:
    """The solved lens for the summary line ("" for a pinhole one)."""
    text = headless.lens_summary(photo)
    return f"; lens {text}" if text else ""
