"""The glslang wrapper on hand-written GLSL with hand-made source maps (real tools, no mocks)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from shaderkit.backends.common import Emitted
from shaderkit.diagnostics import NO_SPAN, Span
from shaderkit.ir.nodes import Stage
from shaderkit.validate.glslang import ToolNotFoundError, _tool, find_tool, validate_glsl, validate_spirv


@pytest.fixture(autouse=True)
def _tools(require_tool) -> None:
    """Every test here runs the real tools (skipped locally when missing, a failure in CI)."""
    require_tool("glslangValidator")
    require_tool("spirv-val")


ENTRY = Span("fx.py", 20, 1, 20, 12)


def span(line: int) -> Span:
    return Span("fx.py", line, 5, line, 30)


def emitted(lines: list[tuple[str, Span | None]]) -> Emitted:
    return Emitted("\n".join(t for t, _ in lines) + "\n", [s for _, s in lines])


FRAG_330 = [
    ("#version 330 core", None),
    ("layout(location = 0) out vec4 out_color;", None),
    ("vec4 shade(float x) {", span(20)),
    ("    float y = x * 2.0;", span(21)),
    ("    return vec4(y);", span(22)),
    ("}", span(20)),
    ("void main() {", None),
    ("    out_color = shade(0.5);", None),
    ("}", None),
]


def replace(lines: list[tuple[str, Span | None]], index: int, text: str) -> list[tuple[str, Span | None]]:
    out = list(lines)
    out[index] = (text, out[index][1])
    return out


def test_valid_shader_has_no_diagnostics():
    assert validate_glsl(emitted(FRAG_330), Stage.FRAGMENT, "glsl330", entry_span=ENTRY) == []


def test_error_maps_through_source_map():
    em = emitted(replace(FRAG_330, 3, "    float y = undefined_fn(x);"))
    diags = validate_glsl(em, Stage.FRAGMENT, "glsl330", entry_span=ENTRY)
    assert diags
    d = diags[0]
    assert d.code == "E900" and d.severity == "error"
    assert d.message == "glslang: 'undefined_fn' : no matching overloaded function found"
    assert d.span == span(21)
    assert d.notes == ["generated GLSL line 4: float y = undefined_fn(x);"]
    # the follow-on summaries are dropped, not reported as extra errors
    assert all("compilation errors" not in x.message for x in diags)


def test_error_in_wrapper_reported_at_entry():
    em = emitted(replace(FRAG_330, 7, "    out_color = shade(true);"))
    diags = validate_glsl(em, Stage.FRAGMENT, "glsl330", entry_span=ENTRY)
    assert diags and diags[0].span == ENTRY
    assert any("no user code" in n for n in diags[0].notes)
    assert any("generated GLSL line 8" in n for n in diags[0].notes)


def test_link_error_without_line():
    em = emitted([("#version 330 core", None), ("float f() { return 1.0; }", span(3))])
    diags = validate_glsl(em, Stage.FRAGMENT, "glsl330", entry_span=ENTRY)
    assert [d.span for d in diags] == [ENTRY]
    assert "Missing entry point" in diags[0].message


def test_without_entry_span_falls_back_to_no_span():
    em = emitted(replace(FRAG_330, 7, "    out_color = shade(true);"))
    assert validate_glsl(em, Stage.FRAGMENT, "glsl330")[0].span == NO_SPAN


def test_warning_is_reported_as_warning():
    em = emitted(replace(FRAG_330, 3, "    float a__b = x * 2.0; float y = a__b;"))
    diags = validate_glsl(em, Stage.FRAGMENT, "glsl330", entry_span=ENTRY)
    assert [(d.code, d.severity) for d in diags] == [("W900", "warning")]
    assert "consecutive underscores" in diags[0].message and diags[0].span == span(21)


def test_stage_picks_the_language():
    # gl_Position does not exist in a fragment shader
    em = emitted(
        [
            ("#version 330 core", None),
            ("void main() {", None),
            ("    gl_Position = vec4(0.0);", span(5)),
            ("}", None),
        ]
    )
    assert validate_glsl(em, Stage.VERTEX, "glsl330") == []
    assert validate_glsl(em, Stage.FRAGMENT, "glsl330")[0].span == span(5)


def test_gles300_precision_rules():
    lines = [(t.replace("#version 330 core", "#version 300 es"), s) for t, s in FRAG_330]
    diags = validate_glsl(emitted(lines), Stage.FRAGMENT, "gles300", entry_span=ENTRY)
    assert diags and "precision" in diags[0].message.lower()
    lines.insert(1, ("precision highp float;", None))
    assert validate_glsl(emitted(lines), Stage.FRAGMENT, "gles300", entry_span=ENTRY) == []


def test_glsl450_goes_through_spirv():
    lines = [(t.replace("#version 330 core", "#version 450"), s) for t, s in FRAG_330]
    assert validate_glsl(emitted(lines), Stage.FRAGMENT, "glsl450", entry_span=ENTRY) == []
    # Vulkan requires a location on every user in/out; plain GLSL 4.50 does not.
    lines.insert(2, ("in vec2 v_uv;", span(9)))
    diags = validate_glsl(emitted(lines), Stage.FRAGMENT, "glsl450", entry_span=ENTRY)
    assert diags and diags[0].span == span(9) and "location" in diags[0].message
    # ... and a compute shader
    comp = emitted(
        [
            ("#version 450", None),
            ("layout(local_size_x = 8, local_size_y = 1, local_size_z = 1) in;", ENTRY),
            ("layout(std430, set = 0, binding = 0) buffer OutData {", None),
            ("    float data[];", None),
            ("} out_data;", None),
            ("void main() {", None),
            ("    out_data.data[gl_GlobalInvocationID.x] = 1.0;", span(21)),
            ("}", None),
        ]
    )
    assert validate_glsl(comp, Stage.COMPUTE, "glsl450", entry_span=ENTRY) == []


def test_spirv_val_errors(tmp_path: Path):
    asm = tmp_path / "bad.spvasm"
    asm.write_text(
        """OpCapability Shader
OpMemoryModel Logical GLSL450
OpEntryPoint GLCompute %main "main"
OpExecutionMode %main LocalSize 1 1 1
%void = OpTypeVoid
%float = OpTypeFloat 32
%int = OpTypeInt 32 1
%fn = OpTypeFunction %void
%f1 = OpConstant %float 1
%i1 = OpConstant %int 1
%main = OpFunction %void None %fn
%label = OpLabel
%sum = OpFAdd %float %f1 %i1
OpReturn
OpFunctionEnd
"""
    )
    spv = tmp_path / "bad.spv"
    spirv_as = shutil.which("spirv-as")
    if spirv_as is None:
        pytest.skip("spirv-as not on PATH")
    subprocess.run([spirv_as, "--target-env", "vulkan1.0", str(asm), "-o", str(spv)], check=True)
    diags = validate_spirv(spv, span=ENTRY)
    assert len(diags) == 1
    assert diags[0].code == "E900" and diags[0].message.startswith("spirv-val: ")
    assert "FAdd" in diags[0].message and diags[0].span == ENTRY


def test_text_must_match_profile():
    with pytest.raises(ValueError, match="not glsl450"):
        validate_glsl(emitted(FRAG_330), Stage.FRAGMENT, "glsl450")
    with pytest.raises(ValueError, match="unknown GLSL profile"):
        validate_glsl(emitted(FRAG_330), Stage.FRAGMENT, "glsl110")


def test_missing_tools_are_named(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    # the tools are looked up on PATH and beside the running Python (the venv's bin folder)
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.setattr(sys, "executable", str(tmp_path / "python"))
    _tool.cache_clear()
    with pytest.raises(ToolNotFoundError, match="glslangValidator"):
        validate_glsl(emitted(FRAG_330), Stage.FRAGMENT, "glsl330")
    # glslang alone is enough for glsl330, not for glsl450
    monkeypatch.undo()
    glslang = find_tool("glslangValidator")
    (tmp_path / "glslangValidator").symlink_to(glslang)
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.setattr(sys, "executable", str(tmp_path / "python"))
    _tool.cache_clear()
    assert validate_glsl(emitted(FRAG_330), Stage.FRAGMENT, "glsl330") == []
    lines = [(t.replace("#version 330 core", "#version 450"), s) for t, s in FRAG_330]
    with pytest.raises(ToolNotFoundError, match="spirv-val"):
        validate_glsl(emitted(lines), Stage.FRAGMENT, "glsl450")
    _tool.cache_clear()
