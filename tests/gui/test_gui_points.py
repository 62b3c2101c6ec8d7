# SPDX-License-Identifier: GPL-3.0-or-later
"""GUI acceptance test of point pairs in a real Blender 4.3 window (tests/gui/gui_points.py, run by
../shared/tools/blender-gui). Skipped unless LINEPOSE_GUI_TESTS=1 and the blender-gui environment exists, like
test_gui_workflow.py (whose helpers it uses). Screenshots go to tests/artifacts/gui/points/ (not committed).

Real Ctrl+clicks on the photo with one vertex selected add point pairs at the vertex's world position; a
Ctrl+click with no vertex selected adds nothing; dragging a point's marker moves it, Ctrl+Z undoes, X deletes
the clicked point, Ctrl+Z brings it back; the solve with 65 lines + 3 points finds the true camera and gives each
point a small residual; a point moved 47 px becomes an outlier.
"""

import json
import os
import shutil

import addon_session
import numpy as np
import pytest
import test_gui_workflow as twf  # (pytest puts tests/gui, this file's folder, on sys.path)

pytestmark = twf.pytestmark


def test_point_pairs_in_real_window():
    out_dir = os.path.join(twf.ART, "points")
    shutil.rmtree(out_dir, ignore_errors=True)
    dist = os.path.join(twf.ART, "points_dist")
    shutil.rmtree(dist, ignore_errors=True)
    zip_path = addon_session.build_zip(dist)
    rc, out = twf._run_gui("tests/gui/gui_points.py", twf._in_project(zip_path), twf._in_project(out_dir))
    assert "GUI-POINTS-DONE" in out, out[-3000:]
    assert "Traceback" not in out, out[-3000:]
    with open(os.path.join(out_dir, "result.json")) as fh:
        r = json.load(fh)
    assert not r["errors"], r["errors"]
    st = r["state"]
    # Ctrl+click with no vertex selected: nothing added, the tool says what to do
    assert st["n_before_bad"] == st["n_after_bad"] == 0
    assert "Select exactly one mesh vertex" in st["msg_bad"]
    # each real Ctrl+click added one point pair at the selected vertex (world coordinates) and the click
    for k in range(3):
        pts = r["points"][str(k)]
        assert len(pts) == k + 1
        p2d, p3d, source = pts[-1]
        idx, world, true_px = st["corners"][k]
        assert source == "Building"
        assert np.allclose(p3d, world, atol=1e-5)
        assert np.linalg.norm(np.subtract(p2d, true_px)) < 4.0     # the click, within a screen pixel or so
    # Ctrl+Z in Edit Mode over the photo undoes the last point through the tool's own history (Blender's Edit Mode
    # undo restores only the mesh), and Ctrl+Shift+Z redoes it
    assert st["n_before_edit_undo"] == 3 and st["n_after_edit_undo"] == 2
    assert st["n_after_edit_redo"] == 3
    assert st["mode_after_tab"] == "OBJECT" and st["n_after_tab"] == 3
    # drag, undo, click + X, undo (Object Mode)
    assert np.linalg.norm(np.subtract(st["drag_after"], st["drag_before"])) > 20.0
    assert st["n_after_drag"] == 3
    assert st["drag_after_undo"] == pytest.approx(st["drag_before"], abs=1e-3)
    assert st["selected_before_x"] == [False, False, True]
    assert st["n_after_x"] == 2 and st["n_after_x_undo"] == 3
    # the solve with lines + points: the true camera, small point residuals, all inliers
    assert st["solve"] == "{'FINISHED'}"
    assert st["center_error_m"] < 0.05
    assert all(inl and res < 5.0 for res, inl, _on in st["point_res"])
    # a point moved 47 px is an outlier with about that residual, the others stay inliers
    (r0, i0), (r1, i1), (r2, i2) = st["outlier_res"]
    assert i0 and i2 and not i1 and r1 > 30.0
    shots = sorted(f for f in os.listdir(out_dir) if f.endswith(".png"))
    assert len(shots) >= 5, shots
    print(f"\nGUI points: residuals {[round(x[0], 2) for x in st['point_res']]} px, camera centre off by "
          f"{st['center_error_m'] * 100:.1f} cm; screenshots in {out_dir}")
