# SPDX-License-Identifier: GPL-3.0-or-later
"""Issue 10 in a real Blender 4.3 window: tests/gui/gui_lens.py (see its docstring for every step).

Only with LINEPOSE_GUI_TESTS=1 and the blender-gui environment; skipped otherwise. Screenshots and lens.json go
to tests/artifacts/gui/lens/ (not committed).
"""

import os

from test_gui_workflow import gui_inputs, pytestmark, run_scenario  # noqa: F401 (fixture, skip mark)


def test_distorted_photo_in_real_window(gui_inputs):  # noqa: F811 (the fixture)
    out_dir, r, _out = run_scenario(gui_inputs, "gui_lens.py", "lens", "lens.json")
    st = r["state"]
    # 2: every drag along a long curved edge snapped along its whole length: samples from end to end, evenly
    # spread, all on the true curve. (The line spans what the tool saw of the drag: on the virtual screen the
    # last pointer motion before the release sometimes arrives a few px short, hence 0.85 of the intended drag.)
    for name, s in st["snaps"].items():
        assert s["made"] and s["n_samples"] > 2, (name, s)
        assert s["coverage"] > 0.85 and s["largest_gap"] < 0.15 and s["max_off_curve"] < 0.6, (name, s)
    assert max(s["sagitta_px"] for s in st["snaps"].values()) > 4.0, "the lines are visibly curved"
    # 3: Solve with Estimate Distortion k1: k1 and its σ reported; the pose close to the truth (k2 is not
    # estimated, so k1 absorbs some of it); the reprojections are curves on the curved edges
    sv = st["solve"]
    assert any("Solved: RMS" in x for x in sv["reports"]), sv["reports"]
    assert -0.32 < sv["k1"] < -0.2 and sv["std_k1"] > 0, sv
    assert sv["angle_error_deg"] < 0.5, sv
    for name, e in st["reprojections"].items():
        assert e["n_points"] > 10 and e["max_px"] < 1.5, (name, e)
    # 4: Detect Lines through the solved lens: detections carry samples along their curves, long ones among them
    d = st["detect"]
    assert d["result"] == ["FINISHED"] and d["detections"] > 10 and d["with_samples"] == d["detections"], d
    assert d["longest_px"] > 250, d
    # 5: Look Through: the camera's background is the photo as a Movie Clip, shown undistorted
    lk = st["look"]
    assert lk["perspective"] == 'CAMERA' and lk["backgrounds"] == ['MOVIE_CLIP'] and lk["undistorted"] == [True]
    # 6: Blender's own undistortion of the clip puts every dot where the camera sees its 3D point
    u = st["undistortion"]
    assert u["n_dots"] >= 60 and len(u["corners_px"]) == 4, u
    assert u["max_px"] <= 0.05, u
    shots = [f for f in os.listdir(out_dir) if f.endswith(".png")]
    assert any(f.startswith("crop_corner_") for f in shots), shots
    worst = max(e['max_px'] for e in st['reprojections'].values())
    print(f"\nGUI lens: k1 {sv['k1']:.4f} ± {sv['std_k1']:.4f} (true {sv['true_k']}), "
          f"pose {sv['angle_error_deg']:.3f}°, reprojection off the true curves <= {worst:.2f} px; "
          f"Blender's undistortion vs the camera max {u['max_px']:.4f} px (corners {u['corners_px']})")
