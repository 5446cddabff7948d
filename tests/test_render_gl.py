"""The OpenGL renderer on the real driver (llvmpipe here, a GPU where there is one): the lab
against its golden picture, the self-filming monitor, transparency, the output files, and the
command line's behaviour on bad scenes (exit 1, no traceback, nothing written).

Golden pictures: tests/golden/images/. Rebuild them with SHADERKIT_UPDATE_GOLDEN=1 after a
deliberate change, and look at them before committing.
"""

from __future__ import annotations

import os
import textwrap
from pathlib import Path

import numpy as np
import pytest
from conftest import missing

from shaderkit.commands import main
from shaderkit.render.compare import diff_stats, heat_map
from shaderkit.render.images import to_rgb8, write_png
from shaderkit.render.scene import load_scene, parse_scene

ROOT = Path(__file__).resolve().parent.parent
LAB = ROOT / "library" / "lab.toml"
GOLDEN = Path(__file__).resolve().parent / "golden" / "images"
UPDATE = os.environ.get("SHADERKIT_UPDATE_GOLDEN") == "1"

# A monitor filming itself: the camera sees the screen, which shows what the camera saw one
# step earlier. A float target, so "bounded" is a real check (RGBA8 would clamp anyway).
MIRROR = """\
[render]
size = [64, 48]
msaa = 0
background = [0.1, 0.1, 0.1]

[camera]
position = [0, 0, 3]
target = [0, 0, 0]

[cameras.monitor]
position = [0.15, 0.1, 1.6]
target = [0, 0, 0]
up = [0.1, 1, 0]

[[lights]]
position = [1, 2, 3]

[[targets]]
name = "feed"
width = 96
height = 72
format = "rgba16f"

[[passes]]
name = "film"
target = "feed"
camera = "monitor"
clear = [0.2, 0.25, 0.3, 1]

[[passes]]
name = "main"
target = "screen"

[[objects]]
name = "ball"
mesh = "sphere"
translate = [0.55, 0.35, 0.2]
scale = 0.15
effect = "library/toon.py"

[[objects]]
name = "screen"
mesh = "plane"
size = 1
rotate = [90, 0, 0]
scale = [1.2, 1, 0.9]
effect = "library/crt.py"
entry = ["monitor_vs", "crt_fs"]
options = { MASK = 0 }
textures = { screen = "target:feed" }
uniforms = { resolution = [96, 72], brightness = 1.0, vignette = 0.0 }
"""


@pytest.fixture(scope="module")
def gl() -> None:
    from shaderkit.runtime import gl as runtime_gl

    reason = runtime_gl.unavailable_reason()
    if reason is not None:
        missing(f"no OpenGL: {reason}")


def renderer(scene, size):
    from shaderkit.render.gl import GlRenderer

    return GlRenderer(scene, size)


def compare_golden(name: str, picture: np.ndarray, tmp_path: Path, mean_max: float, over_16_max: float) -> None:
    """`picture` against tests/golden/images/NAME within tolerances; on failure the actual
    picture and a heat map of the difference are written next to the test's tmp_path."""
    path = GOLDEN / name
    if UPDATE or not path.exists():
        if not UPDATE:
            pytest.fail(f"no golden picture {path}: run with SHADERKIT_UPDATE_GOLDEN=1 to create it")
        write_png(path, picture, 9)
        return
    from PIL import Image

    want = np.asarray(Image.open(path).convert("RGB"))
    st = diff_stats(picture, want)
    if st["mean"] > mean_max or st["over_16"] > over_16_max:
        write_png(tmp_path / f"actual_{name}", picture)
        write_png(tmp_path / f"heat_{name}", heat_map(picture, want))
        pytest.fail(f"{name} differs from its golden picture: {st} (allowed mean <= {mean_max}, "
                    f"share of pixels off by > 16 <= {over_16_max}); actual and heat map in {tmp_path}")


def test_the_lab_matches_its_golden_picture(gl, tmp_path: Path):
    scene = load_scene(LAB)
    with renderer(scene, (160, 90)) as r:
        picture = to_rgb8(r.frame(scene.settings.time))
    # llvmpipe against itself is exact; a GPU rasterises and filters a little differently
    compare_golden("lab_160x90.png", picture, tmp_path, mean_max=3.0, over_16_max=0.03)


def test_the_lab_is_not_a_blank_picture(gl):
    scene = load_scene(LAB)
    with renderer(scene, (96, 54)) as r:
        picture = to_rgb8(r.frame(scene.settings.time)).astype(float)
    assert picture.std() > 20  # lit objects, a floor, monitors: plenty of contrast


def test_every_monitor_target_of_the_lab_gets_a_picture(gl):
    scene = load_scene(LAB)
    with renderer(scene, (64, 36)) as r:
        r.frame(scene.settings.time)
        for name in scene.targets:
            img = r.read_target(name)
            assert img[..., :3].std() > 0.02, name


def test_the_self_filming_monitor_changes_between_frames_and_stays_bounded(gl):
    scene = parse_scene(MIRROR, Path("/nonexistent/mirror.toml"))
    assert scene.feedback == {"feed"}
    with renderer(scene, (64, 48)) as r:
        feeds = []
        for _ in range(10):
            r.frame(0.0)  # the same time: only the feedback loop changes anything
            feeds.append(r.read_target("feed"))
    first_step = np.abs(feeds[1] - feeds[0]).max()
    last_step = np.abs(feeds[9] - feeds[8]).max()
    assert first_step > 0.1  # frame 2 shows frame 1's picture inside the screen
    assert last_step < first_step  # each step is one level deeper and smaller: it settles
    # bounded: the CRT clamps what it shows to [0, 1], so no frame gets brighter than the
    # first one, which has no feedback in it yet (the toon highlight may exceed 1 on its own)
    ceiling = max(1.0, float(feeds[0][..., :3].max())) + 1e-3
    for f in feeds:
        assert np.isfinite(f).all() and f.min() >= 0.0 and f[..., :3].max() <= ceiling


def test_iterations_run_the_loop_several_times_per_frame(gl):
    once = parse_scene(MIRROR, Path("/nonexistent/mirror.toml"))
    thrice = parse_scene(MIRROR.replace('camera = "monitor"', 'camera = "monitor"\niterations = 3'),
                         Path("/nonexistent/mirror.toml"))
    with renderer(once, (64, 48)) as r:
        for _ in range(3):
            r.frame(0.0)
        three_frames = r.read_target("feed")
    with renderer(thrice, (64, 48)) as r:
        r.frame(0.0)
        one_frame = r.read_target("feed")
    assert np.abs(three_frames - one_frame).max() < 1e-3


def test_a_transparent_object_blends_over_what_is_behind_it(gl):
    text = textwrap.dedent("""\
        [render]
        msaa = 0
        background = [0, 0, 0]
        [camera]
        position = [0, 0, 4]
        [[lights]]
        position = [0, 0, 4]
        [[objects]]
        name = "glass"
        mesh = "sphere"
        translate = [0, 0, 1]
        scale = 0.6
        effect = "library/fade.py"
        uniforms = { alpha_near = 0.5, alpha_far = 0.5, base_color = [0, 0, 1], spec_color = [0, 0, 0] }
        [[objects]]
        name = "wall"
        mesh = "cube"
        scale = [3, 3, 0.1]
        effect = "library/standard.py"
        options = { TEXTURED = false }
        uniforms = { base_color = [1, 0, 0], spec_color = [0, 0, 0] }
        """)
    scene = parse_scene(text, Path("/nonexistent/glass.toml"))
    with renderer(scene, (32, 32)) as r:
        px = to_rgb8(r.frame(0.0))[16, 16].astype(int)
    assert px[0] > 40 and px[2] > 40  # red wall through half-transparent blue glass


def test_msaa_smooths_edges_without_moving_them(gl):
    scene = load_scene(LAB)
    from shaderkit.render.gl import GlRenderer

    with GlRenderer(scene, (96, 54), msaa=0) as r:
        hard = to_rgb8(r.frame(3.0)).astype(float)
    with GlRenderer(scene, (96, 54), msaa=4) as r:
        soft = to_rgb8(r.frame(3.0)).astype(float)
    assert 0.0 < np.abs(hard - soft).mean() < 8.0


# ---- the command line ---------------------------------------------------------------------


def test_render_writes_a_png(gl, tmp_path: Path, capsys):
    out = tmp_path / "lab.png"
    assert main(["render", str(LAB), "-o", str(out), "--size", "64x36", "--time", "1.5"]) == 0
    from PIL import Image

    with Image.open(out) as im:
        assert im.size == (64, 36)
    assert "wrote" in capsys.readouterr().out


def test_a_gif_has_one_frame_per_requested_frame(gl, tmp_path: Path):
    out = tmp_path / "lab.gif"
    assert main(["render", str(LAB), "-o", str(out), "--frames", "4", "--fps", "4", "--size", "48x27", "-q"]) == 0
    from PIL import Image

    with Image.open(out) as im:
        assert im.n_frames == 4  # the jelly wobbles and the melt sinks: no two frames alike
        assert im.info.get("loop") == 0


def test_a_png_sequence_is_numbered(gl, tmp_path: Path):
    out = tmp_path / "seq" / "lab.png"
    assert main(["render", str(LAB), "-o", str(out), "--frames", "3", "--size", "32x18", "-q"]) == 0
    assert sorted(p.name for p in out.parent.iterdir()) == ["lab_0000.png", "lab_0001.png", "lab_0002.png"]
    pattern = tmp_path / "pat" / "f%02d.png"
    assert main(["render", str(LAB), "-o", str(pattern), "--frames", "2", "--size", "32x18", "-q"]) == 0
    assert sorted(p.name for p in pattern.parent.iterdir()) == ["f00.png", "f01.png"]


def test_a_bad_scene_exits_1_names_the_key_and_line_and_writes_nothing(tmp_path: Path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[[objects]]\nmesh = "sphere"\neffect = "library/melt.py"\nuniforms = { melt_frm = 0.3 }\n')
    out = tmp_path / "out.png"
    assert main(["render", str(bad), "-o", str(out)]) == 1
    err = capsys.readouterr().err
    assert f"{bad}:4:14: error[E807]: `objects[0].uniforms.melt_frm`" in err
    assert "did you mean `melt_form`?" in err and "Traceback" not in err
    assert not out.exists() and list(tmp_path.iterdir()) == [bad]


@pytest.mark.parametrize("argv", [
    ["--size", "640by360"], ["--frames", "0"], ["--backend", "vulkan"], ["--msaa", "3"], ["-o", "x.jpg"],
])
def test_a_malformed_command_line_exits_2(tmp_path: Path, argv, capsys):
    args = ["render", str(LAB), "-o", str(tmp_path / "o.png"), *argv]
    if argv[0] == "-o":
        args = ["render", str(LAB), *argv]
    assert main(args) == 2
    assert "shaderkit: error:" in capsys.readouterr().err
