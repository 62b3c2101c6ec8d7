"""Seeded fuzz: hostile input to ``solve_pose`` raises only SolverError subclasses, and the CLI exits 0 or 2.

Every call either returns a finite camera or raises a :class:`solver.SolverError`. Inputs: coordinates scaled by
10^±300, NaN / inf in random places, wrong shapes and dtypes, strings, None, object arrays, nested and ragged
lists, huge integers, degenerate geometry (parallel, concurrent, coincident, collinear points), point pairs,
initial poses and options of every kind. A watchdog fails the test if one call hangs.
"""

from __future__ import annotations

import io
import json
import signal
import subprocess
import sys
from contextlib import contextmanager, redirect_stderr, redirect_stdout
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from solver import Intrinsics, SolveOptions, SolverError, solve_pose
from solver.__main__ import main as cli_main
from solver.pairs_json import PairsFile, pairs_to_dict
from solver.synthetic import random_problem

ROOT = Path(__file__).resolve().parents[2]
CALLS = 3000
#: most calls run with smaller sampling and Gauss–Newton budgets (the same code, a bounded time)
LEAN = SolveOptions(ransac_max_samples=64, seed_max_iterations=50)


@contextmanager
def watchdog(seconds: float, what):
    """Fail (instead of hanging CI) when the body runs longer than ``seconds``."""
    def expire(_signum, _frame):
        raise TimeoutError(f"no answer after {seconds} s for {what()}")
    old = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def _junk(rng):
    """A value of a wrong kind."""
    choices = [None, "abc", "12", 5, 2.5, True, [], [[1, 2]], {"a": 1}, (), b"\x00", object(), [None, None],
               [[1, 2], [3]], [[[1, 2], [3, 4]], [[5, 6]]], np.array("x"), np.array([1 + 2j]), np.zeros((0,)),
               np.full((3, 2, 2), 10 ** 30, dtype=object), [[10 ** 400, 1], [2, 3]], iter([1, 2]),
               np.array([[Fraction(1, 3), 2], [3, 4]], dtype=object), np.ones((2, 2, 2, 2)), float("nan")]
    return choices[int(rng.integers(len(choices)))]


def _mutate_array(a: np.ndarray, rng) -> object:
    """``a`` scaled, poisoned, reshaped or retyped (or replaced by junk)."""
    a = np.array(a, dtype=float, copy=True)
    kind = int(rng.integers(12))
    if kind == 0 and a.size:
        a.flat[int(rng.integers(a.size))] = rng.choice([np.nan, np.inf, -np.inf])
    elif kind == 1:
        a = a * 10.0 ** rng.uniform(-300, 300)
    elif kind == 2:
        a = a + 10.0 ** rng.uniform(0, 300) * rng.choice([-1, 1])
    elif kind == 3:
        a = a.reshape(-1)[: max(a.size - int(rng.integers(1, 4)), 0)]
    elif kind == 4:
        a = np.swapaxes(a, 0, -1) if a.ndim > 1 else a[None]
    elif kind == 5:
        a = a.astype(rng.choice([np.float32, np.float16, np.int64, np.int8, bool, object]))
    elif kind == 6:
        a = a.tolist()
    elif kind == 7:
        a = a[: int(rng.integers(0, max(len(a), 1) + 1))]
    elif kind == 8 and len(a):
        a = np.repeat(a[:1], len(a), axis=0)                     # every entry the same
    elif kind == 9:
        a = np.round(a, int(rng.integers(-3, 2)))               # quantised: coincident / zero-length entries
    elif kind == 10:
        return _junk(rng)
    return a


def _intrinsics(rng, pb):
    kind = int(rng.integers(8))
    try:
        if kind == 0:
            return Intrinsics(width=pb.K.width, height=pb.K.height, fx=float(10.0 ** rng.uniform(-300, 300)))
        if kind == 1:
            return Intrinsics(width=int(rng.integers(1, 10 ** 6)), height=int(rng.integers(1, 10 ** 6)),
                              fx=float(rng.uniform(1, 5000)), cx=float(rng.uniform(-1e6, 1e6)))
        if kind == 2:
            return _junk(rng)
        if kind == 3:
            return Intrinsics(width=pb.K.width, height=pb.K.height, fx=pb.K.fx, fy=pb.K.fx * rng.uniform(0.01, 100))
    except SolverError:
        return pb.K
    return pb.K


def _initial(rng, pb):
    kind = int(rng.integers(10))
    R, t = pb.R, pb.t
    if kind == 0:
        return (R, t)
    if kind == 1:
        return (R, t + rng.normal(size=3) * 10.0 ** rng.uniform(-3, 300))
    if kind == 2:
        return (R * 2.0, t)
    if kind == 3:
        return (R[:2], t)
    if kind == 4:
        return (np.where(rng.random((3, 3)) < 0.2, np.nan, R), t)
    if kind == 5:
        return _junk(rng)
    if kind == 6:
        return {"R": R, "t": t}
    if kind == 7:
        return (R,)
    if kind == 8:
        return (R.tolist(), t.tolist(), "extra")
    return None


def _options(rng):
    fields = {"threshold_px": [-1.0, 0.0, 1e-300, 1e300, np.nan, "4", None],
              "max_lm_iterations": [0, -1, 1, 2, 10 ** 9, 2.5, None, "50"],
              "ransac_confidence": [0.0, 1.0, 1.5, -0.1, 0.5, np.nan],
              "ransac_max_samples": [0, -5, 1, 10 ** 12, None],
              "ransac_batch": [0, -1, 1, 10 ** 9, 3.5],
              "seed": [-1, 2 ** 80, 1.5, "x", None, 7],
              "seed_max_iterations": [0, -3, 1, 10 ** 12],
              "seed_tolerance": [-1.0, np.nan, np.inf, 0.0]}
    if rng.random() < 0.15:
        return _junk(rng)
    name = list(fields)[int(rng.integers(len(fields)))]
    values = fields[name]
    return SolveOptions(**{name: values[int(rng.integers(len(values)))]})


def _degenerate(rng, pb):
    """Line pairs made parallel, concurrent, collinear in 3D, or all in one plane through the camera."""
    l2, l3 = pb.lines_2d.copy(), pb.lines_3d.copy()
    kind = int(rng.integers(4))
    if kind == 0:
        l3[:, 1] = l3[:, 0] + rng.normal(size=3) * rng.uniform(1, 5, (len(l3), 1))
    elif kind == 1:
        l3[:, 0] = rng.normal(size=3)
    elif kind == 2:
        d = rng.normal(size=3)
        l3 = l3[:, :1] + np.arange(2)[None, :, None] * d + 0.0 * l3
    else:
        l2[:, :, 1] = l2[0, 0, 1]
    return l2, l3


def _base_problems(rng, count: int = 80) -> list:
    """Scenes of every kind, noise-free and noisy, some with wrong pairs or points, to be broken by each call."""
    out = []
    for i in range(count):
        kind = ("general", "coplanar", "coplanar-grid", "parallel3", "parallel2")[i % 5]
        out.append(random_problem(rng, 12, float(i % 2), kind, n_points=8 if i % 3 == 0 else 0,
                                  outlier_ratio=0.3 if i % 4 == 0 else 0.0))
    return out


def _hostile_call(rng, bases):
    """One call's (args, kwargs)."""
    pb = bases[int(rng.integers(len(bases)))]
    n = int(rng.integers(0, 13))
    n_points = int(rng.integers(0, 9)) if len(pb.points_2d) and rng.random() < 0.6 else 0
    l2, l3 = pb.lines_2d[:n], pb.lines_3d[:n]
    p2, p3 = (pb.points_2d[:n_points], pb.points_3d[:n_points]) if n_points else (None, None)
    if rng.random() < 0.25:
        l2, l3 = _degenerate(rng, pb)
    args = [l2, l3, pb.K]
    kw = {"options": LEAN} if rng.random() < 0.8 else {}
    _hostile_arrays(rng, pb, args, kw, l3, p2, p3)
    _hostile_options(rng, pb, kw)
    return args, kw


def _hostile_arrays(rng, pb, args, kw, l3, p2, p3):
    """Mutate the pairs in ``args`` and add point pairs to ``kw`` (in place)."""
    for i in range(2):
        if rng.random() < 0.3:
            args[i] = _mutate_array(args[i], rng)
    if rng.random() < 0.2:
        factor = 10.0 ** rng.uniform(-300, 300)      # the whole world at another scale
        args[1] = np.asarray(l3) * factor
        if p3 is not None:
            p3 = p3 * factor
    if rng.random() < 0.2:
        args[2] = _intrinsics(rng, pb)
    if p2 is not None or rng.random() < 0.05:
        kw["points_2d"] = p2 if rng.random() < 0.8 else _mutate_array(p2 if p2 is not None else np.zeros((1, 2)), rng)
        kw["points_3d"] = p3 if rng.random() < 0.8 else _mutate_array(p3 if p3 is not None else np.zeros((1, 3)), rng)


def _hostile_options(rng, pb, kw):
    """Add an initial pose, options, flags, a method and a threshold to ``kw`` (in place)."""
    if rng.random() < 0.2:
        kw["initial"] = _initial(rng, pb)
    if rng.random() < 0.15:
        kw["options"] = _options(rng)
    for flag in ("robust", "estimate_focal"):
        if rng.random() < 0.15:
            kw[flag] = [True, False, None, "yes", np.array([1, 2]), 1, 0, 2][int(rng.integers(8))]
    if rng.random() < 0.1:
        kw["method"] = ["seed", "magic", None, 5, ["auto"], np.array(["auto", "seed"])][int(rng.integers(6))]
        if isinstance(kw["method"], str) and kw["method"] == "seed":
            kw.setdefault("initial", (pb.R, pb.t))
            kw["options"] = LEAN       # the seed method runs its whole iteration budget
    if rng.random() < 0.1:
        kw["threshold_px"] = [-1, 0, np.nan, np.inf, 1e300, 1e-300, "4", [4], np.float32(4), 10 ** 400,
                              None][int(rng.integers(11))]


def _assert_finite(res):
    for name in ("rotation", "translation", "camera_center", "residuals_px", "opk", "point_residuals_px"):
        assert np.all(np.isfinite(getattr(res, name))), name
    assert np.isfinite(res.rms_px) and np.isfinite(res.intrinsics.fx)


def _fuzz_solve_pose(rng, calls: int, make_call, check) -> None:
    """``calls`` calls of solve_pose with the (args, kwargs) of ``make_call(rng)``: each returns a finite camera
    (then ``check(res)``) or raises a SolverError; both kinds happen often."""
    solved = failed = 0
    for i in range(calls):
        try:
            args, kw = make_call(rng)
        except SolverError:       # an invalid SolveOptions / Intrinsics is refused when it is made
            failed += 1
            continue
        try:   # hostile values overflow on purpose: NumPy's warnings about it are not what is tested
            with watchdog(20.0, lambda i=i, args=args, kw=kw: f"call {i}: {args!r:.300} {kw!r:.300}"), \
                    np.errstate(all="ignore"):
                res = solve_pose(*args, **kw)
        except SolverError:
            failed += 1
            continue
        except Exception as exc:  # the point of the test: report which input escaped
            pytest.fail(f"call {i} raised {type(exc).__name__}: {exc}\n args={args!r:.600}\n kw={kw!r:.600}")
        _assert_finite(res)
        check(res)
        solved += 1
    assert solved > calls // 10 and failed > calls // 10, (solved, failed)   # both kinds were exercised


def test_solve_pose_raises_only_solver_errors():
    rng = np.random.default_rng(20240611)
    bases = _base_problems(rng)
    _fuzz_solve_pose(rng, CALLS, lambda r: _hostile_call(r, bases), lambda res: None)


# ---------------------------------------------------------------------------------------------------- the CLI

def _good_file_dict(rng, bases) -> dict:
    pb = bases[int(rng.integers(len(bases)))]
    n, m = int(rng.integers(4, 13)), int(rng.integers(0, 3))
    return pairs_to_dict(PairsFile(pb.K.width, pb.K.height, pb.lines_2d[:n], pb.lines_3d[:n],
                                   pb.K if rng.random() < 0.7 else None, "photo.jpg", pb.points_2d[:m],
                                   pb.points_3d[:m]))


def _malformed_text(rng, bases) -> str | bytes:
    """A pairs file broken in one random way (text or bytes)."""
    d = _good_file_dict(rng, bases)
    if rng.random() < 0.5:
        _break_dict(rng, d)
        return json.dumps(d, allow_nan=True)
    text = json.dumps(d)
    kind = int(rng.integers(7))
    if kind == 0:
        return text[: int(rng.integers(0, 200))]                              # truncated
    if kind == 1:
        return "[" * 100000 + "]" * 100000                                     # deeply nested
    if kind == 2:
        return bytes(rng.integers(0, 256, size=int(rng.integers(0, 64)), dtype=np.uint8))
    if kind == 3:
        return text.replace("1", "1e999", 3)                                   # overflows to inf
    if kind == 4:
        return text.replace("0.", "NaN*", 1)
    if kind == 5:
        return "\ufeff" + text
    return text.replace("[", "[" + str(10 ** 400) + ", ", 1)


def _break_dict(rng, d: dict) -> None:
    """Break one entry of a parsed pairs file (in place)."""
    junk = [None, "x", -1, 0, 1.5, 10 ** 400, 1e308, True, [], {}, [[1]], [[1, 2], [3, 4], [5, 6]], "NaN", [None]]
    pick = junk[int(rng.integers(len(junk)))]
    kind = int(rng.integers(9))
    if kind == 0:
        d.pop(str(rng.choice(["format", "image", "pairs"])))
    elif kind == 1:
        d["image"][str(rng.choice(["width", "height"]))] = pick
    elif kind == 2:
        d.setdefault("intrinsics", {})[str(rng.choice(["fx", "fy", "cx", "cy"]))] = pick
    elif kind == 3 and d["pairs"]:
        d["pairs"][0][str(rng.choice(["image", "world"]))] = pick
    elif kind == 4:
        d["pairs"] = pick
    elif kind == 5:
        d["points"] = [{"image": pick, "world": [1, 2, 3]}]
    elif kind == 6:
        d["image"]["width"] = d["image"]["height"] = int(10 ** rng.uniform(6, 30))
    elif kind == 7:
        d["pairs"] = d["pairs"][:int(rng.integers(0, 4))]                      # too few pairs
    else:
        for p in d["pairs"]:
            p["world"] = [[0, 0, 10], [0, 1, 10]]                             # all the same line


def _run_cli(argv) -> tuple[int, str]:
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        try:
            code = cli_main(argv)
        except SystemExit as exc:
            code = exc.code
    return code, err.getvalue()


def _assert_clean_exit(code, err, what):
    assert code in (0, 2), (code, err, what)
    if code == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in err and lines[0].startswith("linepose-solver: error:"), \
            (err, what)


def test_cli_on_malformed_files_exits_0_or_2_with_one_line(tmp_path):
    rng = np.random.default_rng(7)
    bases = _base_problems(rng, 20)
    for i in range(300):
        content = _malformed_text(rng, bases)
        p = tmp_path / f"f{i}.json"
        (p.write_bytes if isinstance(content, bytes) else p.write_text)(content)
        args = [["solve", str(p)], ["solve", str(p), "--estimate-focal"], ["solve", str(p), "--no-robust"],
                ["solve", str(p), "--threshold", str(rng.choice(["nan", "-1", "0", "1e999", "x", "3"]))]]
        argv = args[int(rng.integers(len(args)))]
        with watchdog(20.0, lambda argv=argv, content=content: f"{argv}: {str(content)[:300]}"):
            code, err = _run_cli(argv)
        _assert_clean_exit(code, err, (argv, str(content)[:300]))
    for argv in ([], ["solve"], ["--bogus"], ["solve", str(tmp_path)], ["solve", str(tmp_path / "missing.json")],
                 ["solve", "a.json", "b.json"], ["frobnicate", "x"]):
        code, err = _run_cli(argv)
        _assert_clean_exit(code, err, argv)
        assert code == 2, argv


def test_cli_process_exits_2_with_one_line(tmp_path):
    """The same through a real process: exit status 2, one line on stderr, no traceback."""
    (tmp_path / "deep.json").write_text("[" * 100000 + "]" * 100000)
    (tmp_path / "big.json").write_text(json.dumps({"format": "linepose-pairs/1",
                                                   "image": {"width": 10 ** 400, "height": 10}, "pairs": []}))
    d = _good_file_dict(np.random.default_rng(3), _base_problems(np.random.default_rng(3), 1))
    for p in d["pairs"]:
        p["world"] = (np.array(p["world"]) * 1e200).tolist()        # the scene ×1e200 (an OverflowError once)
    (tmp_path / "huge.json").write_text(json.dumps(d))
    for name in ("deep.json", "big.json", "huge.json"):
        r = subprocess.run([sys.executable, "-m", "solver", "solve", str(tmp_path / name)], cwd=ROOT,
                           capture_output=True, text=True, timeout=120)
        _assert_clean_exit(r.returncode, r.stderr, name)
        assert r.returncode == 2, r.stderr


# ------------------------------------------------------------------------------- lens distortion and samples

LENS_CALLS = 600


def _lens_bases(rng, count: int = 12) -> list:
    """Scenes seen through a lens, with 3–12 image points per line, some with point pairs or wrong pairs."""
    out = []
    for i in range(count):
        k = ((-0.3, 0.0, 0.0), (0.2, 0.0, 0.0), (-0.25, 0.05, 0.0), (-0.1, 0.0, 0.01))[i % 4]
        out.append(random_problem(rng, 8, float(i % 2), ("general", "coplanar")[i % 2], distortion=k,
                                  samples=(3, 12), n_points=4 if i % 3 == 0 else 0,
                                  outlier_ratio=0.25 if i % 5 == 0 else 0.0))
    return out


def _hostile_samples(rng, samples: list) -> object:
    """The per-line image points broken in one random way: one line's points mutated, emptied, cut to one,
    ragged, junk, or the whole list replaced."""
    s = [np.array(a, copy=True) for a in samples]
    kind = int(rng.integers(9))
    i = int(rng.integers(len(s)))
    if kind == 0:
        s[i] = _mutate_array(s[i], rng)
    elif kind == 1:
        s[i] = s[i][: int(rng.integers(0, 2))]                     # no point, or a single one
    elif kind == 2:
        s[i] = s[i].tolist() + [[1.0]]                             # ragged
    elif kind == 3:
        s[i] = _junk(rng)
    elif kind == 4:
        s = s[: int(rng.integers(0, len(s)))]                      # fewer lines than world lines
    elif kind == 5:
        s[i] = np.repeat(s[i][:1], len(s[i]), axis=0)              # every point the same
    elif kind == 6:
        return tuple(a.tolist() for a in s)                        # nested lists (valid)
    elif kind == 7:
        return _mutate_array(np.concatenate(s), rng)               # one flat array of every point
    else:
        s[i] = s[i] * 10.0 ** rng.uniform(-300, 300)
    return s


def _hostile_lens(rng, pb):
    """K with hostile distortion coefficients (or K's own lens, or none)."""
    junk = [(np.nan,), (0.0, np.inf), (1, 2, 3, 4), "k1", (-0.6,), (0.1, -0.8), (1e300,), (-1e-300,), None, (),
            np.array([0.1, 0.0, 0.0]), ({"k1": 0.1},), (True,), (-0.34, 0.0, 0.0), (0.0, 0.0, -0.05)]
    try:
        return pb.K.with_distortion(junk[int(rng.integers(len(junk)))])
    except SolverError:
        return pb.K.pinhole


def _hostile_lens_call(rng, bases):
    pb = bases[int(rng.integers(len(bases)))]
    lines = pb.samples_2d if rng.random() < 0.5 else _hostile_samples(rng, pb.samples_2d)
    K = pb.K if rng.random() < 0.4 else (pb.K.pinhole if rng.random() < 0.5 else _hostile_lens(rng, pb))
    if rng.random() < 0.15:
        K = pb.K.with_focal(pb.K.fx * rng.uniform(0.5, 2.0)) if rng.random() < 0.5 else _junk(rng)
    kw = {"options": LEAN}
    if rng.random() < 0.7:
        choices = ["k1", "k1k2", None, np.str_("k1")] if rng.random() < 0.85 else ["k2", "K1", 1, ("k1",), "", b"k1"]
        kw["estimate_distortion"] = choices[int(rng.integers(len(choices)))]
    for flag in ("robust", "estimate_focal"):
        if rng.random() < 0.3:
            kw[flag] = bool(rng.random() < 0.5)
    if len(pb.points_2d) and rng.random() < 0.5:
        kw["points_2d"] = pb.points_2d if rng.random() < 0.7 else _mutate_array(pb.points_2d, rng)
        kw["points_3d"] = pb.points_3d
    if rng.random() < 0.1:
        kw["method"] = "seed"
        kw["initial"] = (pb.R, pb.t)
    l3 = pb.lines_3d if rng.random() < 0.85 else _mutate_array(pb.lines_3d, rng)
    return [lines, l3, K], kw


def _check_lens_result(res) -> None:
    assert all(np.isfinite(res.intrinsics.distortion))
    if res.std["distortion"] is not None:
        assert res.std["distortion"].shape == (3,)


def test_lens_requests_raise_only_solver_errors():
    rng = np.random.default_rng(20261215)
    bases = _lens_bases(rng)
    _fuzz_solve_pose(rng, LENS_CALLS, lambda r: _hostile_lens_call(r, bases), _check_lens_result)


def _break_lens_entries(rng, d: dict) -> None:
    """Break the distortion or one pair's image points of a linepose-pairs/2 dict (in place)."""
    junk = [None, "x", -1, 1.5, 10 ** 400, 1e308, True, [], {}, [[1]], "NaN", [None], -0.9]
    pick = junk[int(rng.integers(len(junk)))]
    kind = int(rng.integers(6))
    dist = d.setdefault("intrinsics", {"fx": 967.74}).setdefault("distortion", {"model": "polynomial", "k1": -0.1})
    if kind == 0:
        dist[str(rng.choice(["model", "k1", "k2", "k3", "k4"]))] = pick
    elif kind == 1:
        d["intrinsics"]["distortion"] = pick
    elif kind == 2:
        dist.update({"k1": -0.6, "k2": 0.0, "k3": 0.0})                       # folds the frame
    elif kind == 3 and d["pairs"]:
        d["pairs"][int(rng.integers(len(d["pairs"])))]["image"] = [[1.0, 2.0]] * int(rng.integers(0, 2))
    elif kind == 4 and d["pairs"]:
        d["pairs"][0]["image"] = d["pairs"][0]["image"] + [pick]
    else:
        d["format"] = str(rng.choice(["linepose-pairs/1", "linepose-pairs/3", "linepose-pairs/2 "]))


def test_cli_on_malformed_lens_files_exits_0_or_2_with_one_line(tmp_path):
    rng = np.random.default_rng(8)
    bases = _lens_bases(rng, 4)
    for i in range(120):
        pb = bases[i % len(bases)]
        d = pairs_to_dict(PairsFile(pb.K.width, pb.K.height, pb.lines_2d, pb.lines_3d,
                                    pb.K if rng.random() < 0.7 else pb.K.pinhole, "photo.jpg",
                                    samples_2d=pb.samples_2d))
        if rng.random() < 0.8:
            _break_lens_entries(rng, d)
        p = tmp_path / f"lens{i}.json"
        p.write_text(json.dumps(d, allow_nan=True))
        flags = [[], ["--estimate-distortion", str(rng.choice(["k1", "k1k2", "k9", "", "K1"]))],
                 ["--distortion", str(rng.choice(["-0.2", "abc", "-0.6", "0.1,0.2,0.3,0.4", "nan", "1e999", ",",
                                                  "-0.1,0.01", "0x1"]))],
                 ["--estimate-focal", "--estimate-distortion", "k1"]][int(rng.integers(4))]
        argv = ["solve", str(p), *flags]
        with watchdog(20.0, lambda argv=argv: f"{argv}"):
            code, err = _run_cli(argv)
        _assert_clean_exit(code, err, argv)
