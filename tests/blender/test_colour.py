# SPDX-License-Identifier: GPL-3.0-or-later
"""sRGB transfer functions of the baked PNG (linepose_addon/texture/colour.py, pure NumPy)."""

import importlib

import numpy as np
import pytest


@pytest.fixture(scope="module")
def colour(linepose):
    return importlib.import_module(linepose.__name__ + ".linepose_addon.texture.colour")


def test_known_values_and_round_trip(colour):
    x = np.array([0.0, 0.0031308, 0.18, 0.5, 1.0])
    assert np.allclose(colour.srgb_encode(x), [0.0, 0.0031308 * 12.92, 0.46135612, 0.73535698, 1.0], atol=1e-7)
    assert np.allclose(colour.srgb_encode(np.array([-1.0, 2.0])), [0.0, 1.0])     # clipped
    g = np.linspace(0, 1, 1001)
    assert np.allclose(colour.srgb_decode(colour.srgb_encode(g)), g, atol=1e-12)
    # the two pieces meet (no jump at the breakpoint)
    lo, hi = colour.srgb_encode(np.array([0.0031308 - 1e-9, 0.0031308 + 1e-9]))
    assert abs(hi - lo) < 1e-6


def test_float32_stays_float32(colour):
    assert colour.srgb_encode(np.zeros(3, np.float32)).dtype == np.float32
    assert colour.srgb_encode(np.zeros(3)).dtype == np.float64


def test_bytes_within_one_code_of_exact_rounding(colour):
    x = np.concatenate([np.linspace(0, 1, 200001), np.random.default_rng(0).uniform(0, 1, 10000), [-0.5, 3.0]])
    codes = colour.srgb_bytes(x.astype(np.float32))
    exact = np.round(colour.srgb_encode(np.clip(x, 0, 1)) * 255)
    assert codes.dtype == np.uint8
    assert np.abs(codes.astype(int) - exact).max() <= 1
    assert codes[-2] == 0 and codes[-1] == 255
    assert np.mean(codes == exact) > 0.999
