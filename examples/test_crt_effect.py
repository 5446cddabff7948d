"""Unit tests of library/crt.py, the way a shader author writes them (NumPy backend, no GPU)."""

import numpy as np

import shaderkit
from shaderkit.testing import assert_close, checker, uv_grid, value_noise

N = 63  # odd: the centre pixel (31, 31) sits exactly at uv (0.5, 0.5)
crt = shaderkit.load("library/crt.py", options={"MASK": 0})  # no shadow mask: plain scanlines
grey = np.full((240, 320, 4), 0.5, np.float32)


def render(screen, effect=crt, **uniforms):
    out = effect.run("crt_fs", inputs={"uv": uv_grid(N, N)}, textures={"screen": screen}, uniforms=uniforms)
    return out["color"]


def test_opaque_float32_in_range_and_black_outside_the_curved_screen():
    for picture in (value_noise(240, 320), checker(240, 320)):
        out = render(picture)
        assert out.shape == (N, N, 4) and out.dtype == np.float32
        assert_close(out[..., 3], 1.0)
        assert ((out >= 0.0) & (out <= 1.0)).all()
        assert_close(out[0, 0, :3], np.zeros(3))  # the barrel warp pushes the corners off the screen


def test_centre_pixel_is_the_picture_times_the_scanline_profile():
    # at uv.y = 0.5 the beam is at y = 120 of 240 lines: rows 119, 120, 121 at distances 0.5, 0.5, 1.5,
    # Gaussian weights exp2(hard_scan * d^2) with hard_scan = -8, in linear light (gamma 2.2), times brightness
    scan = 2 * 2.0 ** (-8 * 0.5**2) + 2.0 ** (-8 * 1.5**2)
    assert_close(render(grey)[31, 31, :3], np.full(3, 0.5 * (1.25 * scan) ** (1 / 2.2)))


def test_turning_the_curve_off_brings_the_corners_back():
    curved, flat = render(grey), render(grey, crt.variant(CURVED=False))
    assert_close(curved[0, 0, :3], np.zeros(3))
    assert (flat[0, 0, :3] > 0.05).all()  # dimmed by the vignette, but on screen
    assert_close(flat[31, 31], curved[31, 31])  # the warp leaves the centre where it is
