"""Keyframe tracks: interpolation between keys, each easing's shape, and holding the first and
last values outside the keys (a finished melt stays melted)."""

from __future__ import annotations

import numpy as np
import pytest

from shaderkit.render.timeline import EASINGS, Track


def test_linear_interpolates_between_the_surrounding_keys():
    tr = Track.of([(0.0, 0.0), (2.0, 1.0), (4.0, 5.0)])
    assert float(tr.at(1.0)) == pytest.approx(0.5)
    assert float(tr.at(2.0)) == pytest.approx(1.0)
    assert float(tr.at(3.0)) == pytest.approx(3.0)


@pytest.mark.parametrize("t", [-10.0, -0.001, 0.0])
def test_before_the_first_key_the_first_value_holds(t):
    assert float(Track.of([(0.0, 0.25), (1.0, 1.0)]).at(t)) == 0.25


@pytest.mark.parametrize("t", [1.0, 1.001, 1e6])
def test_after_the_last_key_the_last_value_holds(t):
    assert float(Track.of([(0.0, 0.25), (1.0, 1.0)], "smoothstep").at(t)) == 1.0


def test_a_single_key_is_a_constant():
    assert Track.of([(3.0, [1.0, 2.0, 3.0])]).at(0.0).tolist() == [1.0, 2.0, 3.0]


@pytest.mark.parametrize(("ease", "u", "expected"), [
    ("linear", 0.25, 0.25),
    ("smoothstep", 0.25, 0.15625),  # 3u^2 - 2u^3
    ("smoothstep", 0.5, 0.5),
    ("ease_in_out", 0.25, 0.0625),  # 4u^3: slower out of the key than smoothstep
    ("ease_in_out", 0.5, 0.5),
    ("ease_in_out", 0.75, 0.9375),
    ("step", 0.99, 0.0),
])
def test_easing_shapes_the_segment(ease, u, expected):
    tr = Track.of([(10.0, 0.0), (14.0, 1.0)], ease)
    assert float(tr.at(10.0 + 4.0 * u)) == pytest.approx(expected)


@pytest.mark.parametrize("ease", sorted(EASINGS))
def test_every_easing_starts_and_ends_on_its_keys_and_never_overshoots(ease):
    tr = Track.of([(0.0, 2.0), (1.0, 4.0)], ease)
    ts = np.linspace(0.0, 1.0, 101)
    vals = np.array([float(tr.at(t)) for t in ts])
    assert vals[0] == 2.0 and vals[-1] == 4.0
    assert np.all(np.diff(vals) >= -1e-12) and vals.min() >= 2.0 and vals.max() <= 4.0


def test_vectors_interpolate_component_wise():
    tr = Track.of([(0.0, [0.0, 1.0, 2.0]), (1.0, [1.0, 1.0, 0.0])])
    assert tr.at(0.5).tolist() == pytest.approx([0.5, 1.0, 1.0])


def test_keys_must_be_increasing_and_of_one_shape():
    with pytest.raises(ValueError, match="increase"):
        Track.of([(1.0, 0.0), (1.0, 1.0)])
    with pytest.raises(ValueError, match="shape"):
        Track.of([(0.0, 0.0), (1.0, [1.0, 2.0])])
    with pytest.raises(ValueError, match="easing"):
        Track.of([(0.0, 0.0)], "bounce")
