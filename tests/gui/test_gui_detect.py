# SPDX-License-Identifier: GPL-3.0-or-later
"""Detect Lines and Suggest Pairs in a real Blender 4.3 window: runs tests/gui/gui_detect.py with
../shared/tools/blender-gui (see its docstring for the steps). Only with LINEPOSE_GUI_TESTS=1 and the blender-gui
environment set up; skipped otherwise. Screenshots and the result go to tests/artifacts/gui/detect/ (not
committed). Asserts on the data after each step and that the console shows no Python traceback."""

import json
import os
import shutil

from test_gui_workflow import ART, _in_project, _run_gui, gui_inputs, pytestmark  # noqa: F401 (fixture, skip mark)


def test_detect_and_suggest_in_real_window(gui_inputs):  # noqa: F811 (the imported fixture)
    zip_path, _obj = gui_inputs
    out_dir = os.path.join(ART, "detect")
    shutil.rmtree(out_dir, ignore_errors=True)
    rc, out = _run_gui("tests/gui/gui_detect.py", _in_project(zip_path), _in_project(out_dir), timeout=600)
    assert "GUI-DETECT-DONE" in out, out[-3000:]
    assert "Traceback" not in out, out[-3000:]
    with open(os.path.join(out_dir, "result.json")) as fh:
        r = json.load(fh)
    assert not r["errors"], r["errors"]
    assert r["n_before"] == [0, 1, 2, 3]                      # 4 lines drawn by real drags
    assert r["solves"][0]["pairs"] == 4
    # Detect Lines ran as a job: nothing at the click, the detections once the job ended
    assert r["detections_at_start"] == 0 and not r["detect_job_running"]
    assert r["detections"] > 300 and r["suggestions"] >= 30
    assert r["after_reject"] == r["suggestions"] - 1
    assert r["pairs_after_accept"] == 4 + r["after_reject"]
    assert r["solves"][1]["pairs"] == r["pairs_after_accept"] and r["solves"][1]["rms_px"] < 1.0
    assert r["pairs_after_undo"] == 4 and r["suggestions_after_undo"] == r["after_reject"]
    assert r["pairs_after_redo"] == r["pairs_after_accept"]
    assert r["n_lines_after_click"] == r["n_lines_before_click"] + 1   # a real click on a detected edge
