"""Regression: spirv-val quotes strings of the module it refuses (an import's name, a debug
name) byte for byte; `validate_spirv` decoded its output as strict UTF-8, so a module with a
non-UTF-8 string raised UnicodeDecodeError (a raw traceback) instead of giving an E900."""

from __future__ import annotations

import subprocess

from shaderkit.diagnostics import Span
from shaderkit.validate import glslang
from shaderkit.validate.glslang import validate_spirv

FRAG = "#version 450\nlayout(location = 0) out vec4 o;\nvoid main() { o = vec4(1.0); }\n"


def test_non_utf8_bytes_in_spirv_val_output_are_an_e900(require_tool, tmp_path) -> None:
    require_tool("glslangValidator")
    require_tool("spirv-val")
    tool, env = glslang._tool("glslangValidator")
    spv = tmp_path / "f.spv"
    subprocess.run([tool, "--stdin", "-S", "frag", "-V", "--target-env", "vulkan1.0", "-o", str(spv)],
                   input=FRAG, text=True, capture_output=True, check=True, env=env)
    data = bytearray(spv.read_bytes())
    assert data[36:44] == b"GLSL.std"  # the extended instruction import's name
    data[40:44] = b"\xff\xff\x00\x00"
    spv.write_bytes(bytes(data))
    span = Span("fx.py", 3, 1, 3, 5)
    found = validate_spirv(spv, span=span)
    assert [d.code for d in found] == ["E900"] and found[0].span == span
    assert "Invalid extended instruction import" in found[0].message
