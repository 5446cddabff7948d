"""Scene files: what a good one turns into, and for every kind of mistake the code, the key
and the line (and column) the error points at. No graphics driver is needed here."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pytest

from shaderkit.diagnostics import Diagnostic, ShaderkitError
from shaderkit.render.model import SCREEN
from shaderkit.render.scene import load_scene, parse_scene

LAB = Path(__file__).resolve().parent.parent / "library" / "lab.toml"

BALL = """\
[[objects]]
name = "ball"
mesh = "sphere"
effect = "library/melt.py"
"""


def scene(text: str, tmp_path: Path | None = None):
    path = (tmp_path or Path("/nonexistent")) / "scene.toml"
    return parse_scene(textwrap.dedent(text), path)


def errors(text: str, tmp_path: Path | None = None) -> list[Diagnostic]:
    with pytest.raises(ShaderkitError) as info:
        scene(text, tmp_path)
    return info.value.diagnostics


def only(text: str, tmp_path: Path | None = None) -> Diagnostic:
    diags = errors(text, tmp_path)
    assert len(diags) == 1, [d.message for d in diags]
    return diags[0]


# ---- good scenes ----------------------------------------------------------------------------


def test_a_minimal_scene_gets_the_defaults():
    s = scene(BALL)
    assert s.settings.size == (1280, 720) and s.settings.msaa == 4
    assert [p.name for p in s.passes] == ["main"] and s.passes[0].target == SCREEN
    ball = s.object("ball")
    assert ball.use.vertex == "melt_vs" and ball.use.fragment == "melt_fs"
    assert ball.textures["noise_tex"].name == "procedural:white"  # unbound textures are white
    assert ball.transform.scale == (1.0, 1.0, 1.0)


def test_the_lab_scene_parses_with_its_targets_passes_and_feedback():
    s = load_scene(LAB)
    assert set(s.targets) == {"melt_view", "jelly_view", "hall"}
    assert [p.name for p in s.passes][-1] == "main"
    assert "hall" in s.feedback  # screen3 is drawn in the pass that renders `hall` and shows `hall`
    screen3 = s.object("screen3")
    assert (screen3.use.vertex, screen3.use.fragment) == ("monitor_vs", "crt_fs")
    melt = s.object("melt")
    assert melt.use.effect.options["ANIMATED"] is True
    assert {t.channel for t in s.timelines} == {"transform.translate", "uniform.melt_var", "uniform.melt_form"}


def test_uniform_values_are_converted_by_field_type():
    s = scene(BALL + 'uniforms = { base_color = [1, 0.5, 0], shininess = 8, model = '
              '[[2, 0, 0, 0], [0, 2, 0, 0], [0, 0, 2, 0], [1, 2, 3, 1]] }\n')
    u = s.object("ball").uniforms
    assert u["base_color"].tolist() == [1.0, 0.5, 0.0]
    assert u["shininess"].shape == () and float(u["shininess"]) == 8.0
    assert u["model"][3].tolist() == [1, 2, 3, 1]  # a mat4 is written as its columns


def test_entry_options_and_mesh_parameters():
    s = scene("""\
        [[targets]]
        name = "feed"
        width = 64
        height = 48

        [[objects]]
        name = "screen"
        mesh = "plane"
        size = 2
        divisions = 4
        effect = "library/crt.py"
        entry = ["monitor_vs", "crt_fs"]
        options = { MASK = 0, CURVED = false }
        textures = { screen = "target:feed" }
        """)
    o = s.object("screen")
    assert dict(o.mesh.params) == {"size": 2.0, "divisions": 4}
    assert o.use.effect.options == {"MASK": 0, "CURVED": False}
    assert o.textures["screen"].kind == "target"
    assert s.feedback == set()  # nothing draws into `feed` while showing it
    assert s.targets["feed"].mipmaps is False  # crt reads it with sample_lod(.., 0.0) only


def test_a_target_sampled_with_implicit_lod_gets_a_mip_chain():
    s = scene("""\
        [[targets]]
        name = "cam"
        width = 64
        height = 64

        [[objects]]
        name = "floor"
        mesh = "plane"
        effect = "library/standard.py"
        textures = { albedo_map = "target:cam" }
        """)
    assert s.targets["cam"].mipmaps is True  # standard_fs uses `sample` (implicit LOD)


def test_passes_are_ordered_and_filter_objects_both_ways():
    s = scene(BALL + """\
        passes = ["main"]

        [[objects]]
        name = "box"
        mesh = "cube"
        effect = "library/toon.py"

        [[targets]]
        name = "cam"
        width = 32
        height = 32

        [[passes]]
        name = "main"
        target = "screen"
        order = 2

        [[passes]]
        name = "side"
        target = "cam"
        order = 1
        camera = { position = [3, 1, 0] }
        """)
    assert [p.name for p in s.passes] == ["side", "main"]
    side, main = s.passes
    assert [o.name for o in s.members(side)] == ["box"]  # the ball only goes to `main`
    assert [o.name for o in s.members(main)] == ["ball", "box"]
    assert side.camera is not None and side.camera.position == (3.0, 1.0, 0.0)
    assert side.camera.fov_y == s.camera.fov_y  # an inline camera starts from the scene camera


def test_effects_resolve_relative_to_the_scene_file(tmp_path: Path):
    (tmp_path / "fx").mkdir()
    (tmp_path / "fx" / "flat.py").write_text(textwrap.dedent('''\
        from shaderkit.lang import *
        from library.common import Mesh

        class P(Uniforms):
            model: mat4 = mat4(1.0)
            view: mat4 = mat4(1.0)
            proj: mat4 = mat4(1.0)
            tint: vec3 = vec3(1.0)

        class V(Varyings):
            position: vec4 = builtin.position

        @vertex
        def vs(p: P, a: Mesh) -> V:
            return V(position=p.proj @ p.view @ p.model @ vec4(a.position, 1.0))

        @fragment
        def fs(p: P, v: V) -> vec4:
            return vec4(p.tint, 1.0)
        '''))
    s = scene('[[objects]]\nmesh = "cube"\neffect = "fx/flat.py"\nuniforms = { tint = [1, 0, 0] }\n', tmp_path)
    assert s.objects[0].use.name == "flat" and s.objects[0].name == "object0"


def test_lights_multiply_intensity_and_keep_falloff():
    s = scene('[[lights]]\nname = "k"\nposition = [0, 2, 0]\ncolor = [1, 0.5, 0.25]\nintensity = 2\nfalloff = 0.1\n'
              + BALL)
    assert s.lights[0].color == (2.0, 1.0, 0.5) and s.lights[0].falloff == 0.1


# ---- bad scenes: code, key, line ------------------------------------------------------------

CASES = [
    # (scene text, code, line, col, key named in the message, a piece of the hint or note)
    ("[render]\nsise = [320, 180]\n" + BALL, "E802", 2, 1, "render.sise", "did you mean `size`?"),
    ("[camra]\nposition = [0, 1, 2]\n" + BALL, "E802", 1, 1, "camra", "did you mean `camera`?"),
    (BALL + "rings = 8\nsize = 3\n", "E802", 6, 1, "objects[0].size", "parameter of mesh cube / plane"),
    (BALL + "translat = [0, 1, 0]\n", "E802", 5, 1, "objects[0].translat", "did you mean `translate`?"),
    (BALL.replace("library/melt.py", "library/mlet.py"), "E805", 4, 1, "objects[0].effect",
     "did you mean `melt.py`?"),
    (BALL.replace("library/melt.py", "shaders/none.py"), "E805", 4, 1, "objects[0].effect", "looked for"),
    (BALL + "uniforms = { melt_frm = 0.3 }\n", "E807", 5, 14, "objects[0].uniforms.melt_frm",
     "did you mean `melt_form`?"),
    (BALL + "uniforms.melt_frm = 0.3\n", "E807", 5, 10, "objects[0].uniforms.melt_frm", "did you mean `melt_form`?"),
    (BALL + "options = { ANIMATD = true }\n", "E807", 5, 13, "objects[0].options.ANIMATD",
     "did you mean `ANIMATED`?"),
    (BALL + "options = { ANIMATED = 3 }\n", "E803", 5, 13, "objects[0].options.ANIMATED", ""),
    (BALL + "textures = { noise = \"procedural:noise\" }\n", "E807", 5, 14, "objects[0].textures.noise",
     "did you mean `noise_tex`?"),
    (BALL + "textures = { noise_tex = \"procedural:nois\" }\n", "E807", 5, 14, "objects[0].textures.noise_tex",
     "did you mean `noise`?"),
    (BALL + "uniforms = { base_color = 0.5 }\n", "E803", 5, 14, "objects[0].uniforms.base_color",
     ""),
    (BALL + "uniforms = { shininess = [1, 2] }\n", "E803", 5, 14, "objects[0].uniforms.shininess", ""),
    (BALL + "uniforms = { model = [[1, 0], [0, 1]] }\n", "E803", 5, 14, "objects[0].uniforms.model", ""),
    (BALL + "uniforms = { shininess = true }\n", "E803", 5, 14, "objects[0].uniforms.shininess", ""),
    ("[camera]\nfov_y = \"wide\"\n" + BALL, "E803", 2, 1, "camera.fov_y", ""),
    ("[camera]\nposition = [0, 1, \"x\"]\n" + BALL, "E803", 2, 1, "camera.position", ""),
    (BALL + "textures = { noise_tex = \"target:nope\" }\n", "E809", 5, 14, "objects[0].textures.noise_tex",
     ""),
    (BALL + "\n[[passes]]\ntarget = \"screan\"\n", "E809", 7, 1, "passes[0].target", "did you mean `screen`?"),
    (BALL + "\n[[passes]]\ncamera = \"closeup\"\n", "E809", 7, 1, "passes[0].camera", ""),
    (BALL + "\n[[passes]]\nobjects = [\"ball\", \"bal\"]\n", "E809", 7, 20, "passes[0].objects[1]",
     "did you mean `ball`?"),
    (BALL + "light = \"sun\"\n", "E809", 5, 1, "objects[0].light", ""),
    (BALL + "passes = [\"main\", \"mian\"]\n", "E809", 5, 19, "objects[0].passes[1]", "did you mean `main`?"),
    ('[[objects]]\nmesh = "plane"\neffect = "library/crt.py"\n', "E808", 1, 1, "objects[0]", "name one with `entry`"),
    ('[[objects]]\nmesh = "plane"\neffect = "library/crt.py"\nentry = ["monitor_vs", "crt"]\n', "E808", 4, 1,
     "objects[0].entry", "did you mean `crt_fs`?"),
    ('[[objects]]\nmesh = "plane"\neffect = "library/crt.py"\nentry = { vertex = "monitor_vs", fragmnt = "crt_fs" }\n',
     "E802", 4, 34, "objects[0].entry.fragmnt", "did you mean `fragment`?"),
    ("[[objects]]\nname = \"ball\"\neffect = \"library/melt.py\"\n", "E804", 1, 1, "objects[0]", ""),
    ("[[objects]]\nmesh = \"sphere\"\n", "E804", 1, 1, "objects[0]", ""),
    (BALL + BALL.replace("sphere", "cube"), "E810", 6, 1, "objects[1].name", ""),
    (BALL + "\n[[targets]]\nname = \"screen\"\nwidth = 8\nheight = 8\n", "E810", 7, 1, "targets[0].name", ""),
    (BALL + "\n[[targets]]\nname = \"t\"\nwidth = 8\nheight = 8\n\n[[passes]]\ntarget = \"t\"\n", "E804", 11, 1,
     "passes", "no pass draws to `screen`"),
    (BALL + '\n[[timelines]]\nobject = "bal"\nchannel = "transform.scale"\nkeys = [[0, 1]]\n', "E809", 7, 1,
     "timelines[0].object", "did you mean `ball`?"),
    (BALL + '\n[[timelines]]\nobject = "ball"\nchannel = "transform.move"\nkeys = [[0, 1]]\n', "E811", 8, 1,
     "timelines[0].channel", ""),
    (BALL + '\n[[timelines]]\nobject = "ball"\nchannel = "uniform.melt_frm"\nkeys = [[0, 1]]\n', "E807", 8, 1,
     "timelines[0].channel", "did you mean `melt_form`?"),
    (BALL + '\n[[timelines]]\nobject = "ball"\nchannel = "uniform.melt_form"\nkeys = [\n  [0, 0.1],\n  [2, 0.3],\n'
     '  [1, 0.5],\n]\n', "E811", 12, 4, "timelines[0].keys[2][0]", "key times must increase"),
    (BALL + '\n[[timelines]]\nobject = "ball"\nchannel = "uniform.base_color"\nkeys = [[0, [1, 0, 0]], [1, 2]]\n',
     "E803", 9, 29, "timelines[0].keys[1][1]", ""),
    (BALL + '\n[[timelines]]\nobject = "ball"\nchannel = "transform.translate"\nkeys = [[0, [0, 0, 0]]]\n'
     'ease = "bounce"\n', "E803", 10, 1, "timelines[0].ease", ""),
    ("[render]\nsize = [320, 180\n", "E801", 2, 0, "", "Unclosed array"),
    ("[render]\nsize = = 3\n" + BALL, "E801", 2, 8, "", "Invalid value"),
]


@pytest.mark.parametrize(("text", "code", "line", "col", "key", "hint"), CASES,
                         ids=[f"{c[1]}-{c[4] or 'syntax'}" for c in CASES])
def test_a_bad_scene_is_reported_at_its_key_and_line(text, code, line, col, key, hint):
    d = only(text)
    assert d.code == code, d.message
    assert d.span.line == line, (d.span, d.message)
    if col:
        assert d.span.col == col, (d.span, d.message)
    if key:
        assert d.message.startswith(f"`{key}`:"), d.message
    if hint:
        assert hint in " ".join([d.hint or "", *d.notes, d.message]), (d.hint, d.notes, d.message)
    assert d.span.file.endswith("scene.toml")


def test_every_independent_mistake_is_reported_at_once():
    diags = errors("""\
        [render]
        sise = [1, 2]

        [[objects]]
        mesh = "sphere"
        effect = "library/melt.py"
        options = { ANIMATD = true }
        uniforms = { melt_frm = 0.3 }

        [[objects]]
        mesh = "cube"
        effect = "library/gone.py"
        """)
    assert [(d.code, d.span.line) for d in diags] == [("E802", 2), ("E807", 7), ("E807", 8), ("E805", 12)]


def test_an_effect_that_does_not_compile_reports_its_own_errors_too(tmp_path: Path):
    (tmp_path / "broken.py").write_text("from shaderkit.lang import *\n\n@fragment\ndef fs() -> vec4:\n"
                                        "    return vec4(nope)\n")
    diags = errors('[[objects]]\nmesh = "cube"\neffect = "broken.py"\n', tmp_path)
    assert diags[0].code == "E806" and diags[0].span.line == 3
    assert any(d.span.file.endswith("broken.py") for d in diags[1:])


def test_a_missing_obj_and_a_missing_image_name_the_file(tmp_path: Path):
    diags = errors('[[objects]]\nobj = "teapot.obj"\neffect = "library/standard.py"\n'
                   'textures = { albedo_map = "wood.png" }\n', tmp_path)
    assert [(d.code, d.span.line) for d in diags] == [("E805", 2), ("E805", 4)]  # both, independently
    diags = errors('[[objects]]\nmesh = "cube"\neffect = "library/standard.py"\n'
                   'textures = { albedo_map = "wood.png" }\n', tmp_path)
    assert [(d.code, d.span.line, d.span.col) for d in diags] == [("E805", 4, 14)]


def test_an_obj_file_and_a_png_texture_load(tmp_path: Path):
    from PIL import Image

    (tmp_path / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    img = np.zeros((2, 2, 3), np.uint8)
    img[0] = 255  # the top row of the picture
    Image.fromarray(img).save(tmp_path / "top.png")
    s = scene('[[objects]]\nobj = "tri.obj"\neffect = "library/standard.py"\n'
              'textures = { albedo_map = "top.png" }\n', tmp_path)
    tex = s.objects[0].textures["albedo_map"].image
    assert tex is not None and tex[1, 0, 0] == 1.0 and tex[0, 0, 0] == 0.0  # row 0 is the picture's bottom


def test_an_unreadable_scene_file_is_an_error_not_a_traceback(tmp_path: Path):
    with pytest.raises(ShaderkitError) as info:
        load_scene(tmp_path / "absent.toml")
    assert info.value.diagnostics[0].code == "E805"


# ---- the compiled-effect cache --------------------------------------------------------------

FLAT = '''\
from shaderkit.lang import *
from library.common import Mesh

class P(Uniforms):
    model: mat4 = mat4(1.0)
    view: mat4 = mat4(1.0)
    proj: mat4 = mat4(1.0)
    {field}: vec3 = vec3(1.0)

class V(Varyings):
    position: vec4 = builtin.position

@vertex
def vs(p: P, a: Mesh) -> V:
    return V(position=p.proj @ p.view @ p.model @ vec4(a.position, 1.0))

@fragment
def fs(p: P, v: V) -> vec4:
    return vec4(p.{field}, 1.0)
'''


@pytest.fixture
def private_cache(tmp_path: Path, monkeypatch):
    from shaderkit.render import compiled

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.setattr(compiled, "_MEMO", {})
    return tmp_path / "cache" / "shaderkit" / "render" / "v2"


def test_an_edited_effect_is_recompiled_not_served_from_the_cache(tmp_path: Path, private_cache: Path):
    from shaderkit.render import compiled

    fx = tmp_path / "flat.py"
    fx.write_text(FLAT.format(field="tint"))
    text = '[[objects]]\nmesh = "cube"\neffect = "flat.py"\n'
    assert "tint" in scene(text, tmp_path).objects[0].use.fields
    assert len(list(private_cache.rglob("*.json"))) == 1
    compiled._MEMO.clear()  # a new process: only the disk cache is left
    fx.write_text(FLAT.format(field="glow"))
    assert "glow" in scene(text, tmp_path).objects[0].use.fields


def test_a_damaged_cache_entry_is_ignored_and_rewritten(tmp_path: Path, private_cache: Path):
    from shaderkit.render import compiled

    (tmp_path / "flat.py").write_text(FLAT.format(field="tint"))
    text = '[[objects]]\nmesh = "cube"\neffect = "flat.py"\n'
    scene(text, tmp_path)
    (entry,) = private_cache.rglob("*.json")
    entry.write_bytes(b"not a pickle")
    compiled._MEMO.clear()
    assert "tint" in scene(text, tmp_path).objects[0].use.fields
    assert entry.read_bytes() != b"not a pickle"


def test_the_cache_can_be_turned_off(tmp_path: Path, private_cache: Path, monkeypatch):
    monkeypatch.setenv("SHADERKIT_RENDER_CACHE", "0")
    (tmp_path / "flat.py").write_text(FLAT.format(field="tint"))
    scene('[[objects]]\nmesh = "cube"\neffect = "flat.py"\n', tmp_path)
    assert not private_cache.exists()


def test_vertex_inputs_no_mesh_provides_are_an_entry_error(tmp_path: Path):
    fx = FLAT.format(field="tint").replace("from library.common import Mesh\n", "").replace(
        "class P(Uniforms):", "class Mesh(Attributes):\n    position: vec3\n    colour: vec4\n\nclass P(Uniforms):")
    (tmp_path / "odd.py").write_text(fx)
    d = only('[[objects]]\nmesh = "cube"\neffect = "odd.py"\n', tmp_path)
    assert d.code == "E808" and d.span.line == 3 and "colour" in d.message


# ---- no input is a traceback ------------------------------------------------------------

WEIRD = ['true', '"x"', "[1]", "[[1, 2], [3]]", "{ a = 1 }", "-1", "1e308", "[]", '"target:"', '"procedural:"']


def _every_key() -> list[tuple[str, str]]:
    """(table header, key) for every key of every table the format has."""
    from shaderkit.render import schema

    out = [("[render]", k) for k in schema.RENDER_KEYS] + [("[camera]", k) for k in schema.CAMERA_KEYS]
    out += [("[cameras.side]", k) for k in schema.CAMERA_KEYS] + [("[[lights]]", k) for k in schema.LIGHT_KEYS]
    out += [("[[targets]]", k) for k in schema.TARGET_KEYS] + [("[[passes]]", k) for k in schema.PASS_KEYS]
    out += [("[[timelines]]", k) for k in schema.TIMELINE_KEYS] + [("[[objects]]", k) for k in schema.OBJECT_KEYS]
    out += [("[[objects]]", k) for ps in schema.MESH_PARAMS.values() for k in ps]
    return out


@pytest.mark.parametrize(("table", "key"), _every_key(), ids=lambda x: x)
def test_any_value_for_any_key_is_a_diagnostic_or_fine_never_a_crash(table, key):
    base = {
        "[render]": "", "[camera]": "", "[cameras.side]": "", "[[lights]]": "position = [0, 1, 0]\n",
        "[[targets]]": 'name = "t"\nwidth = 8\nheight = 8\n', "[[passes]]": "",
        "[[timelines]]": 'object = "ball"\nchannel = "uniform.melt_form"\nkeys = [[0, 0.1]]\n',
        "[[objects]]": 'name = "extra"\nmesh = "cube"\neffect = "library/standard.py"\n',
    }[table]
    for value in WEIRD:
        lines = [ln for ln in base.splitlines() if not ln.startswith(f"{key} =")]
        text = f"{BALL}\n{table}\n" + "\n".join(lines) + f"\n{key} = {value}\n"
        try:
            scene(text)
        except ShaderkitError as e:
            assert e.diagnostics and all(d.span.line >= 0 for d in e.diagnostics)


@pytest.mark.parametrize("table", ["uniforms", "options", "textures", "entry"])
def test_any_value_inside_an_objects_tables_is_a_diagnostic_or_fine(table):
    names = {"uniforms": ["model", "base_color", "shininess", "time"], "options": ["ANIMATED"],
             "textures": ["noise_tex"], "entry": ["vertex", "fragment"]}[table]
    for name in names:
        for value in WEIRD:
            try:
                scene(BALL + f"{table} = {{ {name} = {value} }}\n")
            except ShaderkitError as e:
                assert e.diagnostics
