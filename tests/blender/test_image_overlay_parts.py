# SPDX-License-Identifier: GPL-3.0-or-later
"""The Image Editor overlay's drawing plan without a GPU (installed extension, bpy wheel): the style batches
(one draw call per style, lower layers first) and where a pair number goes."""

import importlib

import pytest


@pytest.fixture
def ov(linepose):
    return importlib.import_module(linepose.__name__ + ".linepose_addon.overlay.image_overlay")


def test_layers_batch_per_style_lowest_layer_first(ov, monkeypatch):
    calls = []
    monkeypatch.setattr(ov, "draw_segments", lambda segs, color, width, alpha=1.0: calls.append(
        (list(segs), color, width, alpha)))
    layers = ov._Layers()
    s1, s2, s3, s4 = (((0, 0), (1, 1)), ((2, 2), (3, 3)), ((4, 4), (5, 5)), ((6, 6), (7, 7)))
    layers.add(3, (1.0, 0.0, 0.0), 2.5, 1.0, s1)
    layers.add(1, (0, 0, 0), 5.0, 0.7, s2)
    layers.add(3, (1.0, 0.0, 0.0, 0.5), 2.5, 1.0, s3)      # the same style (RGB only): the same batch
    layers.add(3, (0.0, 1.0, 0.0), 2.5, 1.0, s4)
    layers.draw()
    assert calls == [([s2], (0, 0, 0), 5.0, 0.7), ([s1, s3], (1.0, 0.0, 0.0), 2.5, 1.0),
                     ([s4], (0.0, 1.0, 0.0), 2.5, 1.0)]


def test_pair_number_sits_beside_the_middle(ov):
    x, y, label, col, size = ov._pair_number((0.0, 0.0), (100.0, 0.0), 4, (1, 0, 0), 1.0)
    assert label == "5" and col == (1, 0, 0) and size == 15
    assert (x, y) == pytest.approx((50.0 - 4.0, 9.0 - 5.0))   # 9 px along the left normal (0, 1), then offset
    x, y, *_ = ov._pair_number((3.0, 3.0), (3.0, 3.0), 0, (1, 1, 1), 2.0)   # degenerate: no division by zero
    assert (x, y) == pytest.approx((3.0 - 8.0, 3.0 - 10.0))


def _luminance(c):
    return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]


def test_unpaired_lines_are_white_on_a_wide_dark_halo(linepose):
    """An unpaired line must show on a bright photo (white paper, sky) as on a dark one: a white core on a dark
    halo at least 2 px wide on each side, opaque enough; a paired line keeps its colour on a narrower rim."""
    common = importlib.import_module(linepose.__name__ + ".linepose_addon.overlay.common")
    (halo_layer, halo, halo_w, halo_a), (core_layer, core, core_w, core_a) = common.line_style(None)
    assert halo_layer < core_layer
    assert _luminance(halo) < 0.1 and _luminance(core) > 0.9 and halo_a >= 0.85 and core_a == 1.0
    assert (halo_w - core_w) / 2 >= 2.0
    styles = common.line_style((0.95, 0.55, 0.10))
    assert styles[-1][1] == (0.95, 0.55, 0.10) and (styles[0][2] - styles[-1][2]) / 2 < (halo_w - core_w) / 2
    assert common.line_style((0.95, 0.55, 0.10), enabled=False)[-1][3] < 0.5      # a disabled pair is dimmed
    # hovered / selected: a wider halo; the active unpaired line: white rim with a dark core (seen on white too)
    assert common.line_style(None, emphasised=True)[0][2] > halo_w
    active = common.line_style(None, active=True)
    assert [_luminance(c) > 0.9 for _l, c, _w, _a in active] == [False, True, False]
    # everything scales with the interface scale
    assert [w for _l, _c, w, _a in common.line_style(None, ui=2.0)] == [2 * halo_w, 2 * core_w]
