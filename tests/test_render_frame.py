"""The frame plan both renderers execute: draw order (opaque front to back, transparent back
to front, ties in file order), the uniform values of a draw (defaults < built-ins < the
object's own values < timelines), the nearest light, and the ping-pong of feedback targets.
No graphics driver is needed here."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pytest

from shaderkit.render.frame import PingPong, plan_frame
from shaderkit.render.scene import parse_scene
from shaderkit.render.transforms import look_at, perspective, rotation, to_uniform, trs


def scene(text: str):
    return parse_scene(textwrap.dedent(text), Path("/nonexistent/scene.toml"))


def obj(name: str, effect: str, z: float, extra: str = "") -> str:
    return (f'[[objects]]\nname = "{name}"\nmesh = "sphere"\neffect = "library/{effect}.py"\n'
            f"translate = [0, 0, {z}]\n{extra}\n")


ORDERING = "[camera]\nposition = [0, 0, 10]\n\n" + "".join([
    obj("glass_near", "fade", 5.0),
    obj("wall_far", "toon", -5.0),
    obj("glass_far", "fade", -3.0),
    obj("shell", "jelly_shell", 0.0),
    obj("rim", "outline", 0.0),  # same distance as the shell, listed after it
    obj("body_near", "jelly", 4.0),
])


def order(text: str, t: float = 0.0) -> list[str]:
    (plan,) = plan_frame(scene(text), t, (64, 64))
    return [d.obj.name for d in plan.draws]


def test_opaque_draws_first_front_to_back_then_transparent_back_to_front():
    assert order(ORDERING) == ["body_near", "wall_far", "glass_far", "shell", "rim", "glass_near"]


def test_transparent_order_follows_the_camera():
    behind = ORDERING.replace("position = [0, 0, 10]", "position = [0, 0, -10]")
    assert order(behind) == ["wall_far", "body_near", "glass_near", "shell", "rim", "glass_far"]


def test_transparent_order_follows_a_timeline():
    moving = ORDERING + textwrap.dedent("""\
        [[timelines]]
        object = "glass_near"
        channel = "transform.translate"
        keys = [[0, [0, 0, 5]], [1, [0, 0, -8]]]
        """)
    assert order(moving, 0.0)[-1] == "glass_near"
    assert order(moving, 1.0)[2] == "glass_near"  # now the farthest: drawn first of the transparent ones


BUILTINS = """\
[render]
ambient = [0.2, 0.2, 0.2]

[camera]
position = [0, 1, 5]
target = [0, 0, 0]

[[lights]]
name = "far"
position = [10, 0, 0]
color = [1, 0, 0]

[[lights]]
name = "near"
position = [1, 1, 0]
color = [0, 1, 0]
falloff = 0.5

[[objects]]
name = "ball"
mesh = "sphere"
translate = [0, 0.5, 0]
scale = 2
effect = "library/melt.py"
uniforms = { shininess = 7, ambient = [0.5, 0.5, 0.5] }

[[timelines]]
object = "ball"
channel = "uniform.melt_form"
keys = [[0, 0.1], [2, 0.3]]
"""


def test_a_draw_gets_defaults_builtins_its_own_values_and_timelines():
    (plan,) = plan_frame(scene(BUILTINS), 1.0, (200, 100))
    v = plan.draws[0].values["Params"]
    model = trs((0, 0.5, 0), (0, 0, 0), (2, 2, 2))
    assert np.allclose(v["model"], to_uniform(model))
    assert np.allclose(v["view"], to_uniform(look_at((0, 1, 5), (0, 0, 0), (0, 1, 0))))
    assert np.allclose(v["proj"], to_uniform(perspective(50.0, 2.0, 0.05, 100.0)))  # aspect of the target
    assert v["camera_pos"].tolist() == [0, 1, 5] and float(v["time"]) == 1.0
    assert v["light_pos"].tolist() == [1, 1, 0]  # the nearest light
    assert v["light_color"].tolist() == [0, 1, 0] and float(v["light_falloff"]) == 0.5
    assert v["ambient"].tolist() == [0.5, 0.5, 0.5]  # the object's own value beats [render] ambient
    assert float(v["shininess"]) == 7.0
    assert float(v["melt_form"]) == pytest.approx(0.2)  # the timeline, halfway
    assert float(v["rate"]) == 1.0  # untouched: the effect's default


def test_an_object_can_name_its_light():
    s = scene(BUILTINS.replace('effect = "library/melt.py"', 'effect = "library/melt.py"\nlight = "far"'))
    (plan,) = plan_frame(s, 0.0, (64, 64))
    assert plan.draws[0].values["Params"]["light_pos"].tolist() == [10, 0, 0]
    assert float(plan.draws[0].values["Params"]["light_falloff"]) == pytest.approx(0.02)  # "far" has none


def test_matrices_are_column_major_for_the_packer():
    m = trs((1, 2, 3), (0, 90, 0), (1, 1, 1))
    assert to_uniform(m)[3].tolist() == [1, 2, 3, 1]  # column 3 is the translation
    assert np.allclose(rotation((0, 90, 0)) @ [1, 0, 0], [0, 0, -1])  # +x turns to -z about +y


def test_ping_pong_reads_the_last_finished_copy_while_writing_the_other():
    pp = PingPong(["hall", "plain"], feedback={"hall"})
    assert (pp.read("hall"), pp.write("hall")) == (0, 1)
    pp.finish("hall")
    assert (pp.read("hall"), pp.write("hall")) == (1, 0)
    assert (pp.read("plain"), pp.write("plain")) == (0, 0)  # no feedback: one copy
    pp.finish("plain")
    assert pp.read("plain") == 0
