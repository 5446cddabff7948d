"""`validate_glsl_batch` and `validate_outputs`: many shaders per glslangValidator process, or
glslang's library in this process, each message attributed to its own shader and line (real
tools, no mocks). Every test runs both ways (`mode`)."""

from __future__ import annotations

import pytest

from shaderkit.backends.common import Emitted
from shaderkit.diagnostics import NO_SPAN, Span
from shaderkit.ir.nodes import Stage
from shaderkit.validate import glslang, glslang_lib
from shaderkit.validate.glslang import GlslJob, validate_glsl, validate_glsl_batch


@pytest.fixture(autouse=True, params=["library", "process"])
def mode(request, require_tool, monkeypatch: pytest.MonkeyPatch) -> str:
    """"library": glslang in this process (the default where the wheel has it); "process":
    glslangValidator processes (SHADERKIT_GLSLANG=process, the fallback)."""
    require_tool("glslangValidator")
    require_tool("spirv-val")
    if request.param == "process":
        monkeypatch.setenv("SHADERKIT_GLSLANG", "process")
    else:
        monkeypatch.delenv("SHADERKIT_GLSLANG", raising=False)
        if glslang_lib.library_folder(glslang._tool("glslangValidator")[0]) is None:
            pytest.skip("no glslang library beside glslangValidator")
    return request.param


def span(file: str, line: int) -> Span:
    return Span(file, line, 5, line, 30)


def frag(version: str, file: str, body: str = "    float y = x * 2.0;") -> Emitted:
    """A fragment shader whose `body` line is mapped to `file`:21."""
    lines = [
        (version, None),
        ("layout(location = 0) out vec4 out_color;", None),
        ("vec4 shade(float x) {", span(file, 20)),
        (body, span(file, 21)),
        ("    return vec4(y);", span(file, 22)),
        ("}", span(file, 20)),
        ("void main() {", None),
        ("    out_color = shade(0.5);", None),
        ("}", None),
    ]
    if version == "#version 300 es":
        lines.insert(1, ("precision highp float;", None))
    return Emitted("\n".join(t for t, _ in lines) + "\n", [s for _, s in lines])


def vert(version: str, file: str, body: str = "    gl_Position = vec4(0.0);") -> Emitted:
    lines = [(version, None), ("void main() {", None), (body, span(file, 5)), ("}", None)]
    return Emitted("\n".join(t for t, _ in lines) + "\n", [s for _, s in lines])


BAD = "    float y = undefined_fn(x);"
VERSIONS = {"glsl330": "#version 330 core", "gles300": "#version 300 es", "glsl450": "#version 450"}


@pytest.mark.parametrize("profile", sorted(VERSIONS))
def test_an_error_in_the_second_of_three_is_reported_for_the_second(profile: str, mode: str) -> None:
    v = VERSIONS[profile]
    jobs = [GlslJob(frag(v, "a.py"), Stage.FRAGMENT, profile, span("a.py", 1)),
            GlslJob(frag(v, "b.py", BAD), Stage.FRAGMENT, profile, span("b.py", 1)),
            GlslJob(frag(v, "c.py"), Stage.FRAGMENT, profile, span("c.py", 1))]
    first, second, third = validate_glsl_batch(jobs)
    assert first == [] and third == []
    errors = [d for d in second if d.severity == "error"]
    assert errors and errors[0].span == span("b.py", 21)  # its own source map, its own line
    assert "undefined_fn" in errors[0].message
    line = jobs[1].emitted.text.splitlines().index(BAD) + 1
    assert any(f"generated GLSL line {line}: " in n for n in errors[0].notes)
    # the same verdict as one validate_glsl call each (less the link step's follow-up, "Missing
    # entry point" after a failed compile, for the profiles processes batch without -l; the
    # library links each shader, exactly as validate_glsl)
    for job, got in zip(jobs, (first, second, third), strict=True):
        alone = validate_glsl(job.emitted, job.stage, job.profile, entry_span=job.entry_span)
        if profile != "glsl450" and mode == "process":
            alone = [d for d in alone if "Linking" not in d.message]
        assert [(d.code, d.message, d.span, d.notes) for d in got] == \
            [(d.code, d.message, d.span, d.notes) for d in alone]


def test_many_files_mixed_profiles_stages_and_errors_in_few_processes(monkeypatch: pytest.MonkeyPatch,
                                                                      mode: str) -> None:
    calls = []
    real = glslang.subprocess.run

    def counting(args, *a, **k):
        calls.append(args)
        return real(args, *a, **k)

    monkeypatch.setattr(glslang.subprocess, "run", counting)
    jobs, expect = [], []
    for k in range(30):
        profile = ("glsl330", "gles300")[k % 2]
        bad = k % 7 == 3
        file = f"fx{k}.py"
        if k % 3 == 0:
            body = "    gl_FragColor_x = 1.0;" if bad else "    gl_Position = vec4(0.0);"
            jobs.append(GlslJob(vert(VERSIONS[profile], file, body), Stage.VERTEX, profile, span(file, 1)))
            expect.append(span(file, 5) if bad else None)
        else:
            jobs.append(GlslJob(frag(VERSIONS[profile], file, BAD if bad else "    float y = x;"),
                                Stage.FRAGMENT, profile, span(file, 1)))
            expect.append(span(file, 21) if bad else None)
    found = validate_glsl_batch(jobs, workers=1)
    assert len(calls) == (1 if mode == "process" else 0)  # one glslangValidator process for all 30, or none
    for got, want in zip(found, expect, strict=True):
        errors = [d for d in got if d.severity == "error"]
        if want is None:
            assert errors == []
        else:
            assert errors and errors[0].span == want


def test_stage_comes_from_the_job() -> None:
    # gl_Position does not exist in a fragment shader: the same text, two stages
    em = vert("#version 330 core", "s.py")
    ok, bad = validate_glsl_batch([GlslJob(em, Stage.VERTEX, "glsl330"), GlslJob(em, Stage.FRAGMENT, "glsl330")])
    assert ok == [] and bad and bad[0].span == span("s.py", 5)


def test_warnings_stay_with_their_file() -> None:
    v = VERSIONS["glsl330"]
    found = validate_glsl_batch([GlslJob(frag(v, "a.py"), Stage.FRAGMENT, "glsl330"),
                                 GlslJob(frag(v, "w.py", "    float a__b = x; float y = a__b;"), Stage.FRAGMENT,
                                         "glsl330")])
    assert found[0] == []
    assert [(d.code, d.severity, d.span) for d in found[1]] == [("W900", "warning", span("w.py", 21))]


def test_glsl450_groups_stages_and_runs_spirv_val_on_each(monkeypatch: pytest.MonkeyPatch, mode: str) -> None:
    calls = []
    real = glslang.subprocess.run

    def counting(args, *a, **k):
        calls.append([str(x) for x in args])
        return real(args, *a, **k)

    monkeypatch.setattr(glslang.subprocess, "run", counting)
    v = VERSIONS["glsl450"]
    comp = Emitted("#version 450\nlayout(local_size_x = 8) in;\n"
                   "layout(std430, set = 0, binding = 0) buffer O { float d[]; } o;\n"
                   "void main() { o.d[gl_GlobalInvocationID.x] = 1.0; }\n", [None] * 4)
    jobs = [GlslJob(frag(v, "a.py"), Stage.FRAGMENT, "glsl450"), GlslJob(vert(v, "b.py"), Stage.VERTEX, "glsl450"),
            GlslJob(comp, Stage.COMPUTE, "glsl450"), GlslJob(frag(v, "d.py"), Stage.FRAGMENT, "glsl450")]
    assert validate_glsl_batch(jobs, workers=1) == [[], [], [], []]
    glslang_calls = [c for c in calls if "glslangValidator" in c[0]]
    spirv_val = [c for c in calls if "spirv-val" in c[0]]
    if mode == "process":
        assert len(glslang_calls) == 2  # {frag, vert, comp} and {frag}
        assert len(spirv_val) == 4 and len({c[-1] for c in spirv_val}) >= 3  # one .spv file per stage
    else:
        assert glslang_calls == []
        assert len(spirv_val) == 1  # one process, given the folder of all four modules


def test_glsl450_error_is_the_one_validate_glsl_reports() -> None:
    v = VERSIONS["glsl450"]
    jobs = [GlslJob(vert(v, "a.py"), Stage.VERTEX, "glsl450", span("a.py", 1)),
            GlslJob(frag(v, "b.py", BAD), Stage.FRAGMENT, "glsl450", span("b.py", 1)),
            GlslJob(frag(v, "c.py"), Stage.FRAGMENT, "glsl450", span("c.py", 1))]
    a, b, c = validate_glsl_batch(jobs)
    assert a == [] and c == []
    assert b and b[0].span == span("b.py", 21) and "undefined_fn" in b[0].message


def test_unrelated_vertex_and_fragment_interfaces_do_not_clash() -> None:
    # linked together in one -V process, a vertex `out vec3 v` and an unrelated fragment
    # `in vec2 v` mismatch; each alone is valid, so the batch must say so
    vs = Emitted("#version 450\nlayout(location = 0) out vec3 v;\n"
                 "void main() { v = vec3(1.0); gl_Position = vec4(0.0); }\n", [None] * 3)
    fs = Emitted("#version 450\nlayout(location = 0) in vec2 v;\nlayout(location = 0) out vec4 c;\n"
                 "void main() { c = vec4(v, 0.0, 1.0); }\n", [None] * 4)
    assert validate_glsl_batch([GlslJob(vs, Stage.VERTEX, "glsl450"), GlslJob(fs, Stage.FRAGMENT, "glsl450")]) \
        == [[], []]


def test_profile_mismatch_raises_like_validate_glsl() -> None:
    with pytest.raises(ValueError, match="not glsl450"):
        validate_glsl_batch([GlslJob(frag(VERSIONS["glsl330"], "a.py"), Stage.FRAGMENT, "glsl450")])
    assert validate_glsl_batch([]) == []


@pytest.mark.parametrize("mode", ["process"], indirect=True)  # only a process batch has output to attribute
def test_unexplained_failure_falls_back_to_one_process_each(monkeypatch: pytest.MonkeyPatch, mode: str) -> None:
    # a batch whose output can't be attributed is redone job by job: same verdicts
    monkeypatch.setattr(glslang, "_compile_many", lambda jobs: None)
    v = VERSIONS["glsl330"]
    found = validate_glsl_batch([GlslJob(frag(v, "a.py"), Stage.FRAGMENT, "glsl330"),
                                 GlslJob(frag(v, "b.py", BAD), Stage.FRAGMENT, "glsl330")])
    assert found[0] == [] and found[1][0].span == span("b.py", 21)


def test_validate_outputs_matches_validate_output_on_a_library_effect() -> None:
    from fuzz.differential import Runtimes

    from shaderkit.api import load
    from shaderkit.validate import naga
    from shaderkit.validate.run import validate_output, validate_outputs

    Runtimes.start()  # wgpu restricted to Vulkan before the device exists
    effect = load("library/toon.py")
    items = [(effect.program, o) for t in ("glsl330", "gles300", "glsl450", "wgsl", "numpy")
             for o in effect.outputs(t)]
    if naga.unavailable_reason() is not None:
        items = [(p, o) for p, o in items if o.target != "wgsl"]
    assert validate_outputs(items) == [validate_output(p, o) for p, o in items]


def test_missing_glslang_is_e902_for_every_glsl_output(monkeypatch: pytest.MonkeyPatch, tmp_path) -> None:
    import sys

    from shaderkit.api import load
    from shaderkit.validate.run import validate_outputs

    effect = load("library/toon.py")
    items = [(effect.program, o) for t in ("glsl330", "numpy") for o in effect.outputs(t)]
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.setattr(sys, "executable", str(tmp_path / "python"))
    glslang._tool.cache_clear()
    try:
        found = validate_outputs(items)
    finally:
        monkeypatch.undo()
        glslang._tool.cache_clear()
    for (_, o), ds in zip(items, found, strict=True):
        if o.target == "glsl330":
            assert [d.code for d in ds] == ["E902"] and "glslangValidator" in ds[0].message
        else:
            assert ds == []
    assert NO_SPAN is not None
