# SPDX-License-Identifier: GPL-3.0-or-later
"""Issue 14 in a real Blender 4.3 window: tests/gui/gui_ux.py (see its docstring for every click).

Only with LINEPOSE_GUI_TESTS=1 and the blender-gui environment; skipped otherwise. Screenshots and ux.json go to
tests/artifacts/gui/ux/ (not committed). Asserts on what the window showed and the reports in the Info editor.
"""

import os

from test_gui_workflow import gui_inputs, pytestmark, run_scenario  # noqa: F401 (fixture, skip mark)


def _said(reports, text):
    return any(text in r for r in reports)


def test_first_hour_flow_in_real_window(gui_inputs):  # noqa: F811 (the fixture)
    out_dir, r, _out = run_scenario(gui_inputs, "gui_ux.py", "ux", "ux.json")
    st = r["state"]
    # 2: Add Photo shows the photo, the whole of it beside the sidebar and filling the free part; choosing a
    # photo in the list shows it, fitted again
    a = st["added"]
    assert a["shown"] and a["fit"]["inside"] and a["fit"]["fill"] > 0.85, a
    assert _said(a["reports"], "Added photo 'chessboard.jpg' (640x480)"), a["reports"]
    assert st["second"]["shown"] == "photo.jpg" and st["second"]["fit"]["inside"], st["second"]
    c = st["chosen"]
    assert c["index"] == 0 and c["shown"] == "chessboard.jpg" and c["fit"]["inside"] and c["fit"]["fill"] > 0.85, c
    # 4, 5: the tool runs with its keys in the status bar; its button stopped it
    assert st["tool"] == {"running": True, "status_bar_is_tool": True}
    assert st["stopped_by_button"] is True
    # 6: the lines snapped; the curved ones say they bow, also as warnings in the reports
    snaps = st["snaps"]
    assert all(s["made"] for s in snaps.values()), snaps
    bowed = [n for n, s in snaps.items() if "bows" in s["message"]]
    assert len(bowed) >= 3, snaps
    assert _said(st["reports_drawing"], "the edge bows"), st["reports_drawing"]
    # 4, 6: Solve clicked while the tool ran: its report arrived, and it warns about the bowing lines
    s = st["solve"]
    assert s["tool_running"] and s["n_pairs"] == len(snaps)
    assert _said(s["reports"], "Solved: RMS") and _said(s["reports"], "bow up to"), s
    # 1: Look Through from the Image Editor: the 3D Viewport (Top Orthographic before) looks through the
    # camera, the frame beside the sidebar and filling the free part
    lk = st["look"]
    assert st["before_look"] == 'ORTHO' and lk["perspective"] == 'CAMERA', lk
    assert lk["inside"] and lk["fill"] > 0.8, lk
    assert _said(lk["reports"], "Looking through 'LinePose chessboard.jpg' in the 3D Viewport"), lk["reports"]
    # 5: the Bake file browser opens beside the photo (unsaved .blend), named after the object
    assert os.path.basename(st["browser"]["directory"].rstrip("/")) == "photos", st["browser"]
    assert st["browser"]["filename"] == "Board_photo.png"
    # 3: the bake ran as a job: the UI kept running while it baked (timer ticks, no long gap: each step is short),
    # the steps were shown, and LinePose's report is the last one (no Cycles bake, so no "Baking map saved ...")
    b = st["bake"]
    # (the UI ticks every ~0.5 s on the virtual screen's software GL)
    assert b["exists"] and b["ticks_during_job"] >= 5 and b["median_gap_during_job"] < 1.0, b
    # (no absolute bound on the longest step: it scales with the machine's load; what matters is that the UI ran
    # many times between the job's steps)
    assert b["max_gap_during_job"] < 0.5 * b["job_seconds"], b
    assert {"texels", "photo 1/1 (chessboard.jpg)", "leveling", "blending", "writing images"} <= set(b["steps"]), \
        b["steps"]
    assert b["shot_at"] == "photo 1/1 (chessboard.jpg)", b["shot_at"]
    assert b["last_report"] and b["last_report"][0].startswith("Baked 1 photo(s) into"), b["reports"]
    assert not _said(b["reports"], "Baking map saved"), b["reports"]
    # 3: Esc while the photo was evaluated: cancelled, nothing written or changed
    k = st["cancel"]
    assert k["at"] == "photo 1/1 (chessboard.jpg)" and not k["exists"] and k["unchanged"], k
    assert _said(k["reports"], "Bake Texture cancelled: nothing was changed"), k["reports"]
    shots = sorted(f for f in os.listdir(out_dir) if f.endswith(".png") and f[:2].isdigit())
    assert len(shots) >= 10, shots
    print(f"\nGUI ux: photo fill {a['fit']['fill']:.2f}, camera frame fill {lk['fill']:.2f}, bake {b['seconds']} s "
          f"with {b['ticks_during_job']} UI ticks during {b['job_seconds']:.1f} s of the job (median gap "
          f"{b['median_gap_during_job']:.2f} s, max {b['max_gap_during_job']:.2f} s); "
          f"bowed lines {bowed}")
