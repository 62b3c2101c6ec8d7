# SPDX-License-Identifier: GPL-3.0-or-later
"""GUI acceptance tests in a real Blender 4.3 window (../shared/tools/blender-gui).

Run only with LINEPOSE_GUI_TESTS=1 and the blender-gui environment set up (/var/tmp/blender-gui-root, or
$BLENDER_GUI_ROOT); skipped otherwise. Screenshots and result files go to tests/artifacts/gui/ (not committed).

- test_workflow_in_real_window: tests/gui/gui_workflow.py — draw >= 6 lines by real mouse drags, delete / undo,
  zoom while the tool runs, pick the matching edges by real clicks, pair with Ctrl+Shift+P, solve, create the
  camera and look through it. Asserts on the data and that the console shows no Python traceback.
- test_live_latency_30_pairs: tests/gui/gui_live_latency.py — live re-solve while dragging an endpoint with
  30 pairs; prints the mouse-move -> updated-overlay latency (target <= 50 ms, reported, asserted loosely
  because the virtual screen renders with software OpenGL on a shared CPU).
"""

import json
import os
import shutil
import subprocess
import sys

import addon_session
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
GUI_ROOT = os.environ.get("BLENDER_GUI_ROOT", "/var/tmp/blender-gui-root")
TOOL = os.environ.get("LINEPOSE_BLENDER_GUI", os.path.join(ROOT, "..", "shared", "tools", "blender-gui"))
ART = os.path.join(ROOT, "tests", "artifacts", "gui")

pytestmark = pytest.mark.skipif(
    os.environ.get("LINEPOSE_GUI_TESTS") != "1" or not os.path.isdir(GUI_ROOT) or not os.path.isfile(TOOL),
    reason="GUI tests need LINEPOSE_GUI_TESTS=1 and the blender-gui environment")


def _in_project(path):
    return "/project/" + os.path.relpath(path, ROOT)


@pytest.fixture(scope="module")
def gui_inputs():
    """(zip, model obj) inside the checkout (blender-gui sees the checkout as /project)."""
    os.makedirs(ART, exist_ok=True)
    dist = os.path.join(ART, "dist")
    shutil.rmtree(dist, ignore_errors=True)
    zip_path = addon_session.build_zip(dist)
    obj = os.path.join(ART, "sample_model.obj")
    subprocess.run([sys.executable, os.path.join(ROOT, "tests", "gui", "export_sample_model.py"), obj],
                   check=True, capture_output=True, cwd=ROOT)
    return zip_path, obj


def _wait_for_free_screen(limit=600):
    """blender-gui has one virtual screen and one /project mount: wait while another run is using it."""
    import time

    t0 = time.time()
    while time.time() - t0 < limit:
        ps = subprocess.run(["ps", "-eo", "args"], capture_output=True, text=True).stdout
        # (runs queued behind /work/notes/gui.lock show as "flock ... blender-gui run": they wait, not run)
        if not any("blender-gui run" in line and "flock" not in line for line in ps.splitlines()):
            return
        time.sleep(3)
    pytest.fail("blender-gui is busy with another run")


def _run_gui(script, *args, timeout=400):
    _wait_for_free_screen()
    env = dict(os.environ, BLENDER_GUI_TIMEOUT=str(timeout - 60))
    proc = subprocess.run([TOOL, "run", script, *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=timeout, env=env)
    out = proc.stdout + proc.stderr
    with open(os.path.join(ART, os.path.basename(script) + ".log"), "w") as fh:
        fh.write(out)
    return proc.returncode, out


def run_scenario(gui_inputs, script, name, result, timeout=900):
    """Run tests/gui/<script> with the built zip into tests/artifacts/gui/<name>/ and check its console (done
    marker, no traceback); returns (output directory, the parsed <result> JSON it wrote, the console)."""
    zip_path, _obj = gui_inputs
    out_dir = os.path.join(ART, name)
    shutil.rmtree(out_dir, ignore_errors=True)
    rc, out = _run_gui(f"tests/gui/{script}", _in_project(zip_path), _in_project(out_dir), timeout=timeout)
    marker = "GUI-" + name.upper() + "-DONE"
    assert marker in out, out[-3000:]
    assert "Traceback" not in out, out[-3000:]
    with open(os.path.join(out_dir, result)) as fh:
        r = json.load(fh)
    assert not r["errors"], r["errors"]
    return out_dir, r, out


def test_workflow_in_real_window(gui_inputs):
    zip_path, obj = gui_inputs
    out_dir = os.path.join(ART, "workflow")
    shutil.rmtree(out_dir, ignore_errors=True)
    rc, out = _run_gui("tests/gui/gui_workflow.py", _in_project(zip_path), _in_project(out_dir), _in_project(obj))
    assert "GUI-WORKFLOW-DONE" in out, out[-3000:]
    assert "Traceback" not in out, out[-3000:]
    assert "Error:" not in out, out[-3000:]
    with open(os.path.join(out_dir, "result.json")) as fh:
        r = json.load(fh)
    assert not r["errors"], r["errors"]
    st = r["state"]
    # >= 6 lines drawn by real drags, one extra deleted with X, brought back by Ctrl+Z, deleted again
    assert r["n_lines_2d"] >= 6
    assert st["n_with_extra"] == st["n_before_extra"] + 1
    assert st["n_after_delete"] == st["n_before_extra"]
    assert st["n_after_undo"] == st["n_with_extra"]
    assert st["n_final_lines"] == st["n_before_extra"] == r["n_lines_2d"]
    assert st["zoomed"], "mouse wheel did not zoom while the line tool was running"
    # dragging an endpoint moves it (no new line); Ctrl+Z / Ctrl+Shift+Z undo and redo the move
    assert st["n_after_move"] == st["n_before_move"]
    assert st["end_moved"] != pytest.approx(st["end_before"], abs=2.0)
    assert st["end_after_undo"] == pytest.approx(st["end_before"], abs=1e-3)
    assert st["end_after_redo"] == pytest.approx(st["end_moved"], abs=1e-3)
    assert st["end_final"] == pytest.approx(st["end_before"], abs=1e-3)
    # Esc during a drag abandons the new line and keeps the tool running; Esc otherwise leaves the tool
    assert st["n_after_cancel"] == st["n_before_cancel"] and st["running_after_cancel"] is True
    assert st["tool_running_after_esc"] is False
    # lines are stored in photo pixels inside the 1280 x 960 photo
    for _uid, p1, p2 in r["lines_2d"]:
        for x, y in (p1, p2):
            assert 0 <= x <= 1280 and 0 <= y <= 960
    # every line was picked and paired with the edge that was clicked
    assert all(st["active_ok"])
    assert r["n_pairs"] >= 6 and r["n_lines_3d"] == r["n_pairs"]
    uids2 = {u for u, _a, _b in r["lines_2d"]}
    uids3 = {u for u, _a, _b in r["lines_3d"]}
    assert {p[0] for p in r["pairs"]} <= uids2 and {p[1] for p in r["pairs"]} <= uids3
    assert len({p[0] for p in r["pairs"]}) == r["n_pairs"]
    # solved, camera created and looked through
    assert r["solved"] and r["rms_px"] < 5.0 and r["n_inliers"] >= 6
    assert r["camera"] and r["scene_camera"] == r["camera"]
    assert r["view_perspective"] == 'CAMERA'
    # the saved file opened again: the data is there and the overlays keep drawing without error
    assert "GUI-RELOAD-DONE" in out, out[-3000:]
    with open(os.path.join(out_dir, "reload.json")) as fh:
        rl = json.load(fh)
    assert rl == {"n_lines_2d": r["n_lines_2d"], "n_pairs": r["n_pairs"], "solved": True,
                  "image_editor_shows_photo": True}, rl
    shots = sorted(f for f in os.listdir(out_dir) if f.endswith(".png"))
    assert len(shots) >= 5, shots
    print(f"\nGUI workflow: {r['n_lines_2d']} lines, {r['n_pairs']} pairs, RMS {r['rms_px']:.2f} px; "
          f"screenshots in {out_dir}")


def test_live_latency_30_pairs(gui_inputs):
    zip_path, _obj = gui_inputs
    out_dir = os.path.join(ART, "live")
    shutil.rmtree(out_dir, ignore_errors=True)
    rc, out = _run_gui("tests/gui/gui_live_latency.py", _in_project(zip_path), _in_project(out_dir), "30",
                       timeout=240)
    assert "GUI-LATENCY-DONE" in out, out[-3000:]
    assert "Traceback" not in out, out[-3000:]
    with open(os.path.join(out_dir, "latency.json")) as fh:
        r = json.load(fh)
    assert not r["errors"], r["errors"]
    lat = r["latency"]
    print(f"\nlive mode, {r['n_pairs']} pairs: mouse move -> updated overlay mean {lat['mean_ms']:.1f} ms, "
          f"p95 {lat['p95_ms']:.1f} ms, max {lat['max_ms']:.1f} ms over {lat['n']} moves; one solve "
          f"{r['solve_ms']:.2f} ms; overlay draw callback {lat.get('draw_mean_ms', float('nan')):.2f} ms")
    assert r["n_pairs"] == 30
    assert lat["n"] >= 10                                   # the drag re-solved on many moves
    assert r["rotation_after"] != r["rotation_before"]      # ... and the solution followed the line
    assert r["drag_to_px"] != r["drag_from_px"]
    assert lat["mean_ms"] <= 100.0                          # target 50 ms; software GL on a shared CPU
