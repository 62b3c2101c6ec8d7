# SPDX-License-Identifier: GPL-3.0-or-later
"""A process that registered LinePose by hand exits cleanly (exit status 0, not SIGSEGV 139).

The ``bpy`` wheels of Blender 4.2 and 4.5 shut Blender down only when the ``bpy`` module is freed at interpreter
exit. Anything that keeps ``bpy`` reachable then (a class or draw handler still registered, or a module's
globals kept alive by Blender 4.2's reference to every unregistered PropertyGroup class) skips that shutdown,
and the process crashes freeing Blender's space types after Python has ended. Each test runs in a fresh
interpreter, since the crash happens at its exit.
"""

import os
import subprocess
import sys
import textwrap

import pytest
from lp_helpers import ROOT, copy_sample

REGISTER_UNREGISTER = textwrap.dedent("""
    import importlib.util, os, sys
    import bpy
    spec = importlib.util.spec_from_file_location("linepose_exit_check", os.path.join({root!r}, "__init__.py"),
                                                  submodule_search_locations=[{root!r}])
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    mod.register()
    assert hasattr(bpy.types.Scene, "linepose")
    mod.unregister()
    assert not hasattr(bpy.types.Scene, "linepose")
    print("unregistered", flush=True)
""")


def _env(tmp_path):
    """The environment with Blender's user folders in tmp_path (so nothing touches the real ones)."""
    env = dict(os.environ)
    user = str(tmp_path / "user")
    env["BLENDER_USER_RESOURCES"] = user
    for var, sub in (("BLENDER_USER_CONFIG", "config"), ("BLENDER_USER_SCRIPTS", "scripts"),
                     ("BLENDER_USER_EXTENSIONS", "extensions"), ("BLENDER_USER_DATAFILES", "datafiles")):
        env[var] = os.path.join(user, sub)
    return env


def _run(args, tmp_path):
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=300, check=False,
                          env=_env(tmp_path), cwd=str(tmp_path))


def test_register_then_unregister_exits_cleanly(tmp_path):
    proc = _run(["-c", REGISTER_UNREGISTER.format(root=ROOT)], tmp_path)
    assert proc.returncode == 0, (proc.returncode, proc.stderr[-2000:])
    assert "unregistered" in proc.stdout


@pytest.mark.parametrize("script, bad, message", [
    ("solve_camera.py", ["--pairs", "{tmp}/bad.json"], "not valid JSON"),
    ("texture_from_photo.py", ["--object", "Nope"], "no mesh object 'Nope'"),
])
def test_from_repo_bad_input_exits_2(tmp_path, script, bad, message):
    """--from-repo registers the add-on from the source tree; a user error after that is still exit 2."""
    d = copy_sample(tmp_path)
    (tmp_path / "bad.json").write_text("{oops")
    args = {"--blend": os.path.join(d, "building.blend"), "--photo": os.path.join(d, "photo.jpg"),
            "--pairs": os.path.join(d, "photo_pairs.json"), "--save": str(tmp_path / "out.blend")}
    args.update(dict(zip(bad[::2], (v.format(tmp=tmp_path) for v in bad[1::2]), strict=True)))
    proc = _run([os.path.join(ROOT, "examples", script), "--from-repo", *(x for kv in args.items() for x in kv)],
                tmp_path)
    assert proc.returncode == 2, (proc.returncode, proc.stderr[-2000:])
    assert "registered from the source tree" in proc.stdout
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert lines and message in lines[-1] and "Traceback" not in proc.stderr, proc.stderr
    assert not os.path.exists(args["--save"])


@pytest.mark.usefixtures("scene")
def test_every_property_callback_lives_in_prop_callbacks(linepose):
    """Every ``poll=`` / ``update=`` / ``get=`` / ``set=`` of the add-on's properties is a function of
    prop_callbacks (which imports nothing), so no kept PropertyGroup class reaches ``bpy`` after unregister.
    The exit check above catches a violation only on Blender 4.2 / 4.5; this one on every line."""
    import importlib

    import bpy

    props = importlib.import_module(linepose.__name__ + ".linepose_addon.properties")
    found = []
    for cls in props.CLASSES:
        for name, deferred in cls.__annotations__.items():
            for key in ("poll", "update", "get", "set"):
                fn = getattr(deferred, "keywords", {}).get(key)
                if fn is not None:
                    found.append((cls.__name__, name, key, fn.__module__))
    assert found, "no callbacks found: the scan itself is broken"
    wrong = [f for f in found if not f[3].endswith(".prop_callbacks")]
    assert not wrong, wrong
    assert bpy.types.Scene.linepose  # (the add-on is registered while scanning)
