"""The sRGB transfer function in NumPy against the IEC 61966-2-1 values."""

from __future__ import annotations

import numpy as np

from demoengine.colorspace import srgb_decode, srgb_encode


def test_encode_and_decode_follow_the_piecewise_curve_and_invert_each_other():
    np.testing.assert_allclose(srgb_encode([0.0, 0.0031308, 0.5, 1.0, 2.0, -1.0]),
                               [0.0, 0.0404500, 0.7353570, 1.0, 1.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(srgb_decode([0.0, 0.04045, 0.5, 1.0]), [0.0, 0.0031308, 0.2140411, 1.0], atol=1e-6)
    x = np.linspace(0.0, 1.0, 101)
    np.testing.assert_allclose(srgb_decode(srgb_encode(x)), x, atol=1e-12)
