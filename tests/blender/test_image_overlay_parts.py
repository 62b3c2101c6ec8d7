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
