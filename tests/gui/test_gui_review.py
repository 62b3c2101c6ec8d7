# SPDX-License-Identifier: GPL-3.0-or-later
"""The sidebar's camera, texture, import / export buttons and bad input, clicked in a real Blender 4.3 window.

Runs tests/gui/gui_review.py with ../shared/tools/blender-gui (see its docstring for what is clicked). Only with
LINEPOSE_GUI_TESTS=1 and the blender-gui environment set up; skipped otherwise. Screenshots and the result go to
tests/artifacts/gui/review/ (not committed). Asserts on the data after each click, on the reports in Blender's
Info editor and that the console shows no Python traceback.
"""

import os
import struct
import zlib

import pytest
from test_gui_workflow import gui_inputs, pytestmark, run_scenario  # noqa: F401 (fixture, skip mark)


def _png_rgb(path):
    """(width, height, rows of RGB(A) bytes) of an 8-bit non-interlaced PNG, decoded with zlib (no PIL here)."""
    with open(path, "rb") as fh:
        data = fh.read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, hdr = 8, b"", None
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        chunk = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            hdr = struct.unpack(">IIBBBBB", chunk)
        elif kind == b"IDAT":
            idat += chunk
        pos += 12 + n
    w, h, depth, ctype, _c, _f, interlace = hdr
    assert depth == 8 and interlace == 0 and ctype in (2, 6), hdr
    bpp = 3 if ctype == 2 else 4
    raw = zlib.decompress(idat)
    stride = w * bpp
    rows, prev = [], bytearray(stride)
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(bytes(line))
        prev = line
    return w, h, bpp, rows


def _errors(lines):
    return [s for s in lines if not s.startswith("bpy.ops.")]


def test_review_buttons_in_real_window(gui_inputs):  # noqa: F811 (the fixture)
    out_dir, r, _out = run_scenario(gui_inputs, "gui_review.py", "review", "review.json")
    st, rep = r["state"], r["reports"]

    # Solve (real click): the sample's 65 pairs, all inliers, sub-pixel fit; the click ran the operator
    s = st["after_solve"]
    assert s["solved"] and s["n_pairs"] == 65 and s["n_inliers"] == 65 and s["rms_px"] < 1.5
    assert "bpy.ops.linepose.solve()" in rep["solve"] and any(x.startswith("Solved: RMS") for x in rep["solve"])
    # Create / Update Camera put the moved camera back; Look Through made it the scene camera, 1280 x 960
    assert st["camera_after_update"] == pytest.approx(st["camera_before_update"], abs=1e-4)
    assert any("updated" in x for x in rep["create_camera"]), rep["create_camera"]
    lt = st["look_through"]
    assert lt["view_perspective"] == 'CAMERA' and lt["scene_camera"] == lt["photo_camera"] is not None
    assert lt["resolution"] == [1280, 960]
    # Project Photo gave the building a projection material
    assert st["materials_projected"] != r["materials_before"]
    assert any("LinePose" in (m or "") or "Projection" in (m or "") for m in st["materials_projected"]), \
        st["materials_projected"]
    assert any(x.startswith("Projected") for x in rep["project_photo"]), rep["project_photo"]
    # Bake Texture (512 px) wrote a PNG with real texels, not only the fill colour
    b = st["bake"]
    assert b["exists"] and b["size"] == [512, 512], b
    assert 0.25 < b["textured_fraction"] < 0.6 and b["std"] > 0.05, b      # the facade: 42.7 % covered
    # ... and the Image Editor still shows the photo (the bake changes no editor)
    assert st["image_editor_before_bake"] == st["image_editor_after_bake"] == "photo.jpg"
    assert st["image_editor_after_export"] == "photo.jpg"
    w, h, bpp, rows = _png_rgb(os.path.join(out_dir, "baked_512.png"))
    assert (w, h) == (512, 512)
    grey = sum(1 for row in rows[::8] for i in range(0, len(row), bpp * 8)
               if all(abs(row[i + c] - 128) <= 3 for c in range(3)))
    total = len(rows[::8]) * len(range(0, w * bpp, bpp * 8))
    assert grey / total < 0.7, (grey, total)
    assert any(x.startswith("Baked 1 photo") for x in rep["bake_texture"]), rep["bake_texture"]
    # Export Pairs wrote all 65 enabled pairs with the intrinsics
    e = st["export"]
    assert e["exists"] and e["format"] == "linepose-pairs/1" and e["n_pairs"] == 65
    assert e["intrinsics"]["fx"] == pytest.approx(967.74, abs=0.01)
    # the pair checkbox: off -> the re-solve leaves it out (no residual, not an inlier); on -> back in
    c = st["checkbox"]
    off, on = c["off"], c["on"]
    assert off["enabled"] is False and on["enabled"] is True
    assert c["residual_before"] > 0 and c["inlier_before"] is True
    assert off["n_enabled"] == 64 and off["n_inliers"] == 64 and "64/64 inliers" in " ".join(off["report"])
    assert off["residual"] == 0.0 and off["inlier"] is False
    assert on["residual"] == pytest.approx(c["residual_before"], abs=1e-3) and on["inlier"] is True
    assert on["n_enabled"] == 65 and on["n_inliers"] == 65
    # right-click leaves the line tool without adding a line
    assert st["tool_running_after_click"] is True and st["tool_running_after_right_click"] is False
    assert st["lines_after_right_click"] == 65
    # bad input: an ERROR report in the status bar / Info editor, nothing changed
    assert st["import_malformed_unchanged"] is True
    assert _errors(rep["import_malformed"]) and "malformed.json" in " ".join(rep["import_malformed"])
    assert st["solve_3_pairs_unchanged"] is True
    assert any("4" in x and "pair" in x.lower() for x in _errors(rep["solve_3_pairs"])), rep["solve_3_pairs"]
    assert st["second_photo"]["solved"] is False and st["project_unsolved_unchanged"] is True
    assert any("camera" in x.lower() for x in _errors(rep["project_unsolved"])), rep["project_unsolved"]
    shots = sorted(f for f in os.listdir(out_dir) if f.endswith(".png") and f[:2].isdigit())
    assert len(shots) >= 10, shots
    print(f"\nGUI review: solve RMS {s['rms_px']:.3f} px, bake {b['textured_fraction']:.0%} textured texels; "
          f"reports: {[_errors(rep[k]) for k in ('import_malformed', 'solve_3_pairs', 'project_unsolved')]}")
