"""shaderkit.testing: the helpers effect authors use in their own tests."""

import numpy as np
import pytest

from shaderkit import testing as T


def test_uv_grid_is_pixel_centres_with_row_0_at_the_bottom():
    g = T.uv_grid(2, 4)
    assert g.shape == (2, 4, 2) and g.dtype == np.float32
    assert g[0, 0].tolist() == [0.125, 0.25]
    assert g[1, 3].tolist() == [0.875, 0.75]


def test_textures_are_float32_rgba_and_tileable():
    n = T.value_noise(32, 32, seed=3)
    assert n.shape == (32, 32, 4) and n.dtype == np.float32
    assert 0.0 <= n[..., :3].min() and n[..., :3].max() <= 1.0 and (n[..., 3] == 1).all()
    # tileable: the jump across the wrap is no bigger than neighbouring steps
    inner = np.abs(np.diff(n[..., 0], axis=1)).max()
    assert np.abs(n[:, 0, 0] - n[:, -1, 0]).max() <= inner * 1.5
    assert T.checker(8, 8, 2)[0, 0, 0] == 0.0 and T.checker(8, 8, 2)[0, 4, 0] == 1.0


def test_sphere_normals_are_unit_and_outward():
    s = T.sphere(8, 16)
    assert np.allclose(np.linalg.norm(s["normal"], axis=1), 1.0, atol=1e-6)
    assert np.allclose(s["position"], s["normal"], atol=1e-6)
    assert s["indices"].dtype == np.uint32 and s["indices"].max() < len(s["position"])


def test_assert_close_reports_the_worst_element():
    a = np.zeros((4, 4), np.float32)
    T.assert_close(a, 0.0)
    b = a.copy()
    b[2, 1] = 0.5
    with pytest.raises(AssertionError, match=r"1 of 16 .* max error 0.5 at \(2, 1\)"):
        T.assert_close(b, a)


def test_assert_close_ulp_and_nan_rules():
    x = np.float32(1.0)
    y = np.nextafter(x, np.float32(2.0))
    T.assert_close(np.array([y]), np.array([x]), atol=0.0, ulp=1)
    with pytest.raises(AssertionError):
        T.assert_close(np.array([y]), np.array([x]), atol=0.0, ulp=0)
    with pytest.raises(AssertionError, match="NaN"):
        T.assert_close(np.array([np.nan], np.float32), np.array([0.0], np.float32), atol=1.0)
    T.assert_close(np.array([np.nan], np.float32), np.array([np.nan], np.float32))
    with pytest.raises(AssertionError, match="shape"):
        T.assert_close(np.zeros(3, np.float32), np.zeros(4, np.float32))


def test_ulp_diff_crosses_zero():
    assert T.ulp_diff(np.float32(0.0), np.float32(-0.0)) == 0
    tiny = np.nextafter(np.float32(0), np.float32(1))
    assert T.ulp_diff(tiny, -tiny) == 2
