"""Read and write ``linepose-pairs`` files (the CLI's input and the add-on's import/export format).

::

    {"format": "linepose-pairs/2",
     "image": {"width": 1280, "height": 960, "path": "optional/photo.jpg"},
     "intrinsics": {"fx": 967.74, "fy": 967.74, "cx": 640.0, "cy": 480.0,                  # optional
                    "distortion": {"model": "polynomial", "k1": -0.1, "k2": 0.01, "k3": 0.0}},  # optional
     "pairs":  [{"image": [[u1, v1], [u2, v2], ...], "world": [[x1, y1, z1], [x2, y2, z2]]}],
     "points": [{"image": [u, v], "world": [x, y, z]}]}                                      # optional

A pair's ``"image"`` holds 2 or more points along the edge, ordered along it (the first and last are its
ends). Pixels as in :mod:`solver` (top-left origin, y down, pixel centres at +0.5; the photo's, distorted by
the lens); world in metres; the distortion is Blender's POLYNOMIAL model (:mod:`solver.distortion`).

Versions: a file with a line of more than two image points or with a nonzero distortion is written as
``linepose-pairs/2``; any other as ``linepose-pairs/1`` (what older readers understand). Both load. Any problem
raises :class:`~solver.types.PairsFileError` with a message that names the file and the offending entry.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .types import MAX_MAGNITUDE, Intrinsics, InvalidInputError, PairsFileError

FORMAT = "linepose-pairs/1"          #: two-point lines, no distortion (what readers of version 1 understand)
FORMAT_2 = "linepose-pairs/2"        #: lines with more image points, or a lens with distortion
FORMATS = (FORMAT, FORMAT_2)


@dataclass(frozen=True)
class PairsFile:
    """Contents of a pairs file. lines_2d (N, 2, 2) (each line's first and last image point), lines_3d (N, 2, 3),
    points_2d (M, 2), points_3d (M, 3); samples_2d: the N lines' image points (M_i, 2) when a line has more than
    two (else None)."""

    width: int
    height: int
    lines_2d: np.ndarray
    lines_3d: np.ndarray
    intrinsics: Intrinsics | None = None
    image_path: str | None = None
    points_2d: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    points_3d: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    samples_2d: list[np.ndarray] | None = None

    @property
    def lines(self):
        """What ``solve_pose`` takes as ``lines_2d``: the samples when there are any, else the endpoints."""
        return self.lines_2d if self.samples_2d is None else self.samples_2d


def _num_array(value, shape, where: str) -> np.ndarray:
    """``value`` as a float array of ``shape``: JSON numbers (not strings or booleans), finite, within range."""
    try:
        raw = np.array(value)
    except (TypeError, ValueError, OverflowError, RecursionError):
        raw = np.array(None)
    if raw.dtype.kind not in "iuf":      # strings, booleans, nulls, objects, integers beyond 64 bits
        raise PairsFileError(f"{where}: expected numbers of shape {shape}")
    if raw.shape != shape:
        raise PairsFileError(f"{where}: expected shape {shape}, got {raw.shape}")
    a = raw.astype(float)
    if not np.all(np.isfinite(a)):
        raise PairsFileError(f"{where}: NaN or infinite value")
    if np.abs(a).max() > MAX_MAGNITUDE:
        raise PairsFileError(f"{where}: values beyond ±{MAX_MAGNITUDE:g} are not supported")
    return a


def pairs_from_dict(d, source: str = "pairs file") -> PairsFile:
    """Validate a parsed JSON object and return a :class:`PairsFile`."""
    if not isinstance(d, dict):
        raise PairsFileError(f"{source}: the top level must be a JSON object")
    if d.get("format") not in FORMATS:
        raise PairsFileError(f"{source}: 'format' must be {FORMAT!r} or {FORMAT_2!r}, got {d.get('format')!r:.60}")
    w, h, path = _image(d.get("image"), source)
    K = _intrinsics(d.get("intrinsics"), w, h, source)
    samples, l3 = _pairs(d.get("pairs"), None, (2, 3), "pairs", "pair", source)
    l2 = np.array([[a[0], a[-1]] for a in samples]).reshape(-1, 2, 2)
    points = d.get("points")
    p2, p3 = _pairs([] if points is None else points, (2,), (3,), "points", "point", source)
    curved = any(len(a) > 2 for a in samples)
    return PairsFile(w, h, l2, l3, K, path, p2, p3, samples if curved else None)


def _image(img, source: str) -> tuple[int, int, str | None]:
    """(width, height, path) of the file's ``"image"`` object."""
    if not isinstance(img, dict):
        raise PairsFileError(f"{source}: missing 'image' object with width and height")
    try:
        w, h = img["width"], img["height"]
        if isinstance(w, bool) or isinstance(h, bool) or int(w) != w or int(h) != h or not (
                0 < w <= MAX_MAGNITUDE and 0 < h <= MAX_MAGNITUDE):
            raise ValueError
        w, h = int(w), int(h)
    except (KeyError, TypeError, ValueError, OverflowError):
        raise PairsFileError(f"{source}: image width and height must be positive integers "
                             f"(at most {MAX_MAGNITUDE:g})") from None
    path = img.get("path")
    if path is not None and not isinstance(path, str):
        raise PairsFileError(f"{source}: image path must be a string")
    return w, h, path


def _intrinsics(k, w: int, h: int, source: str) -> Intrinsics | None:
    """The file's ``"intrinsics"`` (None when absent)."""
    if k is None:
        return None
    if not isinstance(k, dict) or "fx" not in k:
        raise PairsFileError(f"{source}: 'intrinsics' must be an object with at least 'fx'")
    try:
        vals = {key: (None if k.get(key) is None else _number(k[key])) for key in ("fx", "fy", "cx", "cy")}
        dist = _distortion(k.get("distortion"), source)
        return Intrinsics(width=w, height=h, **vals, **({"distortion": dist} if dist else {}))
    except (TypeError, ValueError, OverflowError, InvalidInputError) as exc:
        raise PairsFileError(f"{source}: bad intrinsics: {exc}") from None


def _distortion(d, source: str) -> tuple[float, float, float] | None:
    """The ``"distortion"`` object of the intrinsics as (k1, k2, k3) (missing coefficients 0), or None."""
    if d is None:
        return None
    if not isinstance(d, dict) or d.get("model", "polynomial") != "polynomial":
        raise PairsFileError(f"{source}: 'distortion' must be an object {{\"model\": \"polynomial\", \"k1\": .., "
                             f"\"k2\": .., \"k3\": ..}}")
    return tuple(_number(d.get(key, 0.0)) for key in ("k1", "k2", "k3"))


def _number(v) -> float:
    """A JSON number (not a string or a boolean) as a float."""
    if isinstance(v, (bool, str)):
        raise TypeError(f"{v!r} is not a number")
    return float(v)


def _pairs(items, shape_2d: tuple | None, shape_3d: tuple, key: str, what: str, source: str):
    """The ``"image"`` and ``"world"`` arrays of the list under ``key``: (N, *shape_2d) (or, for shape_2d None, a
    list of N arrays (M_i ≥ 2, 2)) and (N, *shape_3d)."""
    if not isinstance(items, list):
        raise PairsFileError(f"{source}: '{key}' must be a list")
    a2 = [] if shape_2d is None else np.zeros((len(items), *shape_2d))
    a3 = np.zeros((len(items), *shape_3d))
    for i, p in enumerate(items):
        if not isinstance(p, dict) or "image" not in p or "world" not in p:
            raise PairsFileError(f"{source}: {what} {i} must have 'image' and 'world'")
        where = f"{source}: {what} {i} 'image'"
        if shape_2d is None:
            n = len(p["image"]) if isinstance(p["image"], list) else -1
            if n < 2:
                raise PairsFileError(f"{where}: expected a list of 2 or more [x, y] points")
            a2.append(_num_array(p["image"], (n, 2), where))
        else:
            a2[i] = _num_array(p["image"], shape_2d, where)
        a3[i] = _num_array(p["world"], shape_3d, f"{source}: {what} {i} 'world'")
    return a2, a3


def load_pairs(path) -> PairsFile:
    """Read and validate a pairs file; PairsFileError on any problem (missing, unreadable, malformed)."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise PairsFileError(f"cannot read pairs file {str(p)!r}: {exc.strerror if isinstance(exc, OSError) else exc}"
                             ) from None
    try:
        d = json.loads(text, parse_constant=lambda c: (_ for _ in ()).throw(ValueError(f"{c} is not allowed")))
    except ValueError as exc:
        raise PairsFileError(f"{p.name}: not valid JSON ({exc})") from None
    except RecursionError:
        raise PairsFileError(f"{p.name}: not valid JSON (nested too deeply)") from None
    return pairs_from_dict(d, p.name)


def pairs_to_dict(pf: PairsFile) -> dict:
    """The JSON object of a :class:`PairsFile` (``linepose-pairs/2`` when it needs version 2, see the module)."""
    img = {"width": int(pf.width), "height": int(pf.height)}
    if pf.image_path:
        img["path"] = pf.image_path
    lines = pf.lines_2d if pf.samples_2d is None else pf.samples_2d
    curved = pf.samples_2d is not None and any(len(a) > 2 for a in pf.samples_2d)
    K = pf.intrinsics
    d = {"format": FORMAT_2 if curved or (K is not None and K.has_distortion) else FORMAT, "image": img}
    if K is not None:
        d["intrinsics"] = {"fx": K.fx, "fy": K.fy, "cx": K.cx, "cy": K.cy}
        if K.has_distortion:
            d["intrinsics"]["distortion"] = K.distortion_dict()
    d["pairs"] = [{"image": np.asarray(a, float).tolist(), "world": np.asarray(b, float).tolist()}
                  for a, b in zip(lines, pf.lines_3d)]
    if len(pf.points_2d):
        d["points"] = [{"image": np.asarray(a, float).tolist(), "world": np.asarray(b, float).tolist()}
                       for a, b in zip(pf.points_2d, pf.points_3d)]
    for v in (x for pair in d["pairs"] for arr in pair.values() for row in arr for x in row):
        if not math.isfinite(v):
            raise PairsFileError("cannot write NaN or infinite coordinates")
    return d


def dump_pairs(path, pf: PairsFile) -> None:
    """Write a pairs file (UTF-8 JSON, indented)."""
    text = json.dumps(pairs_to_dict(pf), indent=1)
    Path(path).write_text(text + "\n", encoding="utf-8")
