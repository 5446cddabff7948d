"""glslang's library in this process (`validate/glslang_lib.py`, what `validate_glsl_batch` uses
where the wheel has it) against glslangValidator (`validate_glsl`): the same verdicts and the
same diagnostics, at each shader's own DSL line, for shaders good and bad (real tools)."""

from __future__ import annotations

import subprocess

import pytest

from shaderkit.backends.common import Emitted
from shaderkit.diagnostics import Span
from shaderkit.ir.nodes import Stage
from shaderkit.validate import glslang, glslang_lib
from shaderkit.validate.glslang import GlslJob, validate_glsl, validate_glsl_batch


@pytest.fixture(autouse=True)
def _library(require_tool, monkeypatch: pytest.MonkeyPatch) -> str:
    require_tool("glslangValidator")
    require_tool("spirv-val")
    monkeypatch.delenv("SHADERKIT_GLSLANG", raising=False)
    folder = glslang_lib.library_folder(glslang._tool("glslangValidator")[0])
    if folder is None:
        pytest.skip("no glslang library beside glslangValidator")
    return folder


def mapped(text: str, file: str) -> Emitted:
    """`text` with each line k mapped to `file`:k+100 (so a wrong mapping shows)."""
    lines = text.splitlines()
    return Emitted(text, [Span(file, k + 100, 1, k + 100, 10) for k in range(1, len(lines) + 1)])


FRAG450 = "#version 450\nlayout(location = 0) out vec4 o;\nvoid main() {\n    o = vec4(1.0);\n}\n"
VERT450 = "#version 450\nlayout(location = 0) out vec2 uv;\nvoid main() {\n    uv = vec2(0.5);\n" \
          "    gl_Position = vec4(uv, 0.0, 1.0);\n}\n"
# (profile, stage, text): errors of each phase (parse, types, Vulkan-only rules, link), a warning,
# and good shaders, so that every kind of message is compared with glslangValidator's
CASES = [
    ("glsl450", Stage.FRAGMENT, FRAG450),
    ("glsl450", Stage.VERTEX, VERT450),
    ("glsl450", Stage.FRAGMENT, FRAG450.replace("vec4(1.0)", "vec4(1.0) + foo")),
    ("glsl450", Stage.VERTEX, VERT450.replace("uv = vec2(0.5);", "int n = 1.5;")),
    ("glsl450", Stage.FRAGMENT, "#version 450\nuniform float u;\nlayout(location = 0) out vec4 o;\n"
                                "void main() { o = vec4(u); }\n"),  # default uniform: Vulkan refuses
    ("glsl450", Stage.FRAGMENT, "#version 450\nlayout(location = 0) out vec4 o;\nvoid shade() { o = vec4(0.0); }\n"),
    ("glsl450", Stage.COMPUTE, "#version 450\nlayout(local_size_x = 8) in;\n"
                               "layout(std430, set = 0, binding = 0) buffer B { float d[]; } b;\n"
                               "void main() { b.d[gl_GlobalInvocationID.x] = 2.0; }\n"),
    ("glsl450", Stage.FRAGMENT, FRAG450.replace("void main", "float a__b;\nvoid main")),  # a warning
    ("glsl330", Stage.FRAGMENT, "#version 330 core\nout vec4 o;\nvoid main() { o = vec4(1.0); }\n"),
    ("glsl330", Stage.FRAGMENT, "#version 330 core\nout vec4 o;\nvoid main() { o = texture(s, vec2(0.0)); }\n"),
    ("glsl330", Stage.VERTEX, "#version 330 core\nvoid f() { gl_Position = vec4(0.0); }\n"),  # link: no main
    ("gles300", Stage.FRAGMENT, "#version 300 es\nprecision highp float;\nout vec4 o;\n"
                                "void main() { o = vec4(1.0); }\n"),
    ("gles300", Stage.FRAGMENT, "#version 300 es\nout vec4 o;\nvoid main() { o = vec4(1.0); }\n"),  # no precision
    ("gles300", Stage.VERTEX, "#version 300 es\nvoid main() { gl_Position = vec4(0.0) }\n"),  # syntax
]


def as_tuples(diags):
    return [(d.code, d.severity, d.message, d.span, d.notes) for d in diags]


def test_library_and_glslangvalidator_give_the_same_diagnostics() -> None:
    jobs = [GlslJob(mapped(text, f"fx{k}.py"), stage, profile, Span(f"fx{k}.py", 1, 1, 1, 4))
            for k, (profile, stage, text) in enumerate(CASES)]
    found = validate_glsl_batch(jobs)
    verdicts = []
    for job, got in zip(jobs, found, strict=True):
        alone = validate_glsl(job.emitted, job.stage, job.profile, entry_span=job.entry_span)
        assert as_tuples(got) == as_tuples(alone), job.emitted.text
        verdicts.append(any(d.severity == "error" for d in got))
    # the cases do what they say: good ones pass, bad ones fail, the warning is only a warning
    assert verdicts == [False, False, True, True, True, True, False, False, False, True, True, False, True, True]
    assert [d.code for d in found[7]] == ["W900"]


def test_library_spirv_is_glslangvalidators(tmp_path) -> None:
    folder = glslang_lib.library_folder(glslang._tool("glslangValidator")[0])
    tool, env = glslang._tool("glslangValidator")
    for stage, text in (("frag", FRAG450), ("vert", VERT450)):
        c = glslang_lib.compile_glsl(folder, text, stage, True)
        out = tmp_path / f"{stage}.spv"
        subprocess.run([tool, "--stdin", "-S", stage, "-l", "-V", "--target-env", "vulkan1.0", "-o", str(out)],
                       input=text, text=True, capture_output=True, check=True, env=env)
        assert c.ok and c.spirv == out.read_bytes()


def test_one_bad_glsl450_shader_among_good_ones(monkeypatch: pytest.MonkeyPatch) -> None:
    # twenty glsl450 shaders (vertex and fragment: in processes, ten -V runs), one bad: its error
    # at its own line, every other shader ok, no glslangValidator process, one spirv-val process
    calls = []
    real = glslang.subprocess.run

    def counting(args, *a, **k):
        calls.append([str(x) for x in args])
        return real(args, *a, **k)

    monkeypatch.setattr(glslang.subprocess, "run", counting)
    jobs = []
    for k in range(20):
        stage, text = (Stage.VERTEX, VERT450) if k % 2 else (Stage.FRAGMENT, FRAG450)
        text = text.replace("0.5", f"0.{k + 1}").replace("1.0)", f"1.{k})")  # distinct texts
        if k == 13:
            text = text.replace("uv = vec2", "uv = undefined_fn")
        jobs.append(GlslJob(mapped(text, f"fx{k}.py"), stage, "glsl450", Span(f"fx{k}.py", 1, 1, 1, 4)))
    found = validate_glsl_batch(jobs)
    for k, ds in enumerate(found):
        if k != 13:
            assert ds == [], k
    errors = [d for d in found[13] if d.severity == "error"]
    line = jobs[13].emitted.text.splitlines().index("    uv = undefined_fn(0.14);") + 1
    assert errors and errors[0].span == Span("fx13.py", line + 100, 1, line + 100, 10)
    assert "undefined_fn" in errors[0].message
    assert not any("glslangValidator" in c[0] for c in calls)
    assert len([c for c in calls if "spirv-val" in c[0]]) == 1


def test_spirv_val_of_many_attributes_an_invalid_module_to_its_own_job() -> None:
    folder = glslang_lib.library_folder(glslang._tool("glslangValidator")[0])
    good = glslang_lib.compile_glsl(folder, FRAG450, "frag", True).spirv
    assert good is not None
    bad = bytearray(good)
    bad[40:44] = b"\xff\xff\x00\x00"  # inside the GLSL.std.450 import's name: spirv-val refuses it
    spans = {k: Span(f"fx{k}.py", 1, 1, 1, 4) for k in range(4)}
    found = glslang._validate_spirv_many({0: good, 1: bytes(bad), 2: good, 3: bytes(bad)}, spans)
    assert found[0] == [] and found[2] == []
    for k in (1, 3):
        assert [d.code for d in found[k]] == ["E900"] and found[k][0].message.startswith("spirv-val: ")
        assert found[k][0].span == spans[k]
    assert glslang._validate_spirv_many({0: good, 1: good}, spans) == {0: [], 1: []}


def test_process_mode_switch_turns_the_library_off(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SHADERKIT_GLSLANG", "process")
    assert glslang_lib.library_folder(glslang._tool("glslangValidator")[0]) is None
    assert glslang_lib.library_folder("/nonexistent/bin/glslangValidator") is None


def test_compiles_on_many_threads_match_one_thread() -> None:
    # glslang in parallel threads (its pool allocator is per thread): the same verdicts, job by job
    jobs = []
    for k in range(48):
        profile, stage, text = CASES[k % len(CASES)]
        text = text.replace("1.0", f"{k}.0") if k >= len(CASES) else text  # mostly distinct texts
        jobs.append(GlslJob(mapped(text, f"fx{k}.py"), stage, profile, Span(f"fx{k}.py", 1, 1, 1, 4)))
    one = validate_glsl_batch(jobs, workers=1)
    assert [as_tuples(d) for d in validate_glsl_batch(jobs, workers=8)] == [as_tuples(d) for d in one]
    assert any(one) and not all(one)
