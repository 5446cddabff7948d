"""The naga validator wrapper: real naga through wgpu-py (no mocks), and its error mapping."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from shaderkit.backends.common import Emitted
from shaderkit.backends.wgsl import emit_wgsl
from shaderkit.diagnostics import NO_SPAN, Span
from shaderkit.ir.nodes import (
    Binary,
    BinaryOp,
    Construct,
    Declare,
    EntryPoint,
    Function,
    Literal,
    Local,
    Param,
    Program,
    RenderState,
    Return,
    Stage,
)
from shaderkit.ir.types import FLOAT, INT, Kind, Vector
from shaderkit.validate import naga

ROOT = Path(__file__).resolve().parent.parent
V4 = Vector(Kind.FLOAT, 4)


@pytest.fixture(scope="module", autouse=True)
def device() -> None:
    reason = naga.unavailable_reason()
    if reason is not None:
        pytest.skip(f"naga unavailable: {reason}")


def sp(line: int) -> Span:
    return Span("broken.py", line, 5, line, 20)


def mapped(text: str) -> Emitted:
    """Hand-written WGSL whose line n maps to DSL line 100 + n."""
    text = textwrap.dedent(text).lstrip("\n")
    return Emitted(text, [sp(101 + i) for i in range(len(text.splitlines()))])


def broken_program() -> Program:
    """Line 7 of the 'effect' adds an int to a float (the checker would never let this through)."""
    x = Local("x", FLOAT)
    helper = Function(
        "twice",
        [Param("x", FLOAT, sp(5))],
        FLOAT,
        [
            Declare("y", FLOAT, Binary(BinaryOp.MUL, x, Literal(2.0, FLOAT), FLOAT), sp(6)),
            Return(Binary(BinaryOp.ADD, Local("y", FLOAT), Literal(1, INT), FLOAT), sp(7)),
        ],
        sp(5),
    )
    frag = EntryPoint(
        "main",
        Stage.FRAGMENT,
        None,
        V4,
        [Return(Construct(V4, (Literal(1.0, FLOAT),)), sp(10))],
        [],
        [],
        ["twice"],
        span=sp(9),
    )
    return Program("broken", "broken.py", {}, [], [], [], [helper], [frag], RenderState(), {})


def test_valid_module_has_no_diagnostics() -> None:
    e = mapped("""
        @fragment
        fn main() -> @location(0) vec4<f32> {
            return vec4<f32>(1.0);
        }
    """)
    assert naga.validate_wgsl(e) == []


def test_broken_ir_maps_to_the_dsl_line() -> None:
    e = emit_wgsl(broken_program())
    diags = naga.validate_wgsl(e)
    assert len(diags) == 1
    d = diags[0]
    assert d.code == "E901"
    assert d.message.startswith("naga: ")
    assert "twice" in d.message
    assert d.span == sp(7), d
    assert any("return y + 1i;" in n for n in d.notes), d.notes
    assert any("Add" in n for n in d.notes), d.notes


def test_parse_error_maps_to_the_dsl_line() -> None:
    e = mapped("""
        fn f(x: f32) -> f32 {
            let y: f32 = x +;
            return y;
        }
    """)
    (d,) = naga.validate_wgsl(e)
    assert d.span.line == 102
    assert "expected expression" in d.message


def test_error_on_a_generated_line_falls_back_to_the_line_above() -> None:
    text = "fn f(x: f32) -> f32 {\n    return x;\n}\nfn g() -> f32 { return 1u; }\n"
    e = Emitted(text, [sp(1), sp(2), sp(3), None])
    (d,) = naga.validate_wgsl(e)
    assert d.span == sp(3)


def test_pipeline_catches_entry_point_limits() -> None:
    # naga accepts the module; the device limit (WebGPU's default 256 invocations) does not
    e = mapped("""
        @group(0) @binding(0) var<storage, read_write> out_data: array<f32>;
        @compute @workgroup_size(512, 1, 1)
        fn k(@builtin(global_invocation_id) g: vec3<u32>) {
            out_data[g.x] = 1.0;
        }
    """)
    assert naga.validate_wgsl(e, pipelines=False) == []
    (d,) = naga.validate_wgsl(e)
    assert d.span.line == 103  # the `fn k` line
    assert "workgroup size [512, 1, 1]" in d.message
    assert "compute pipeline for entry point 'k'" in d.notes[0]


def test_pipeline_catches_too_many_varyings() -> None:
    members = "\n".join(f"    @location({i}) v{i}: vec4<f32>," for i in range(20))
    e = mapped(f"""
struct V {{
    @builtin(position) p: vec4<f32>,
{members}
}}
@vertex
fn vs() -> V {{
    var o: V;
    return o;
}}
@fragment
fn fs(v: V) -> @location(0) vec4<f32> {{
    return v.v0;
}}
""")
    diags = naga.validate_wgsl(e)
    assert diags, "20 varyings exceed max_inter_stage_shader_variables"


def test_vertex_inputs_get_a_matching_vertex_layout() -> None:
    # every location is fed with its own format, builtins are left alone
    e = mapped("""
        struct A {
            @location(0) p: vec3<f32>,
            @location(1) k: i32,
            @location(2) u: vec2<u32>,
            @builtin(vertex_index) vi: u32,
        }
        @vertex
        fn v(a: A, @location(3) extra: vec4<f32>) -> @builtin(position) vec4<f32> {
            return vec4<f32>(a.p, f32(a.k) + f32(a.u.x) + extra.x);
        }
    """)
    assert naga.validate_wgsl(e) == []


def test_fragment_without_a_vertex_partner_gets_a_stub() -> None:
    e = mapped("""
        struct F {
            @builtin(position) p: vec4<f32>,
            @location(0) x: vec3<f32>,
            @location(1) @interpolate(flat) k: i32,
        }
        @fragment
        fn f(i: F) -> @location(0) vec4<f32> {
            return vec4<f32>(i.x, f32(i.k));
        }
    """)
    assert naga.validate_wgsl(e) == []


def test_verdicts_are_cached_per_text_and_remapped() -> None:
    text = "fn g() -> f32 {\n    return 1u;\n}\n"
    first = naga.validate_wgsl(Emitted(text, [sp(1), sp(2), sp(3)]))
    before = naga.stats().modules, naga.stats().cache_hits
    again = naga.validate_wgsl(Emitted(text, [sp(7), sp(8), sp(9)]))  # same text, another source map
    assert (naga.stats().modules, naga.stats().cache_hits) == (before[0], before[1] + 1)
    assert first[0].span == sp(2) and again[0].span == sp(8)
    assert first[0].message == again[0].message


def test_parse_naga_error_prefers_the_expression_marker() -> None:
    message = textwrap.dedent("""\
        Validation Error

        Caused by:
          In wgpuDeviceCreateShaderModule, label = 'wgsl'

        Shader validation error: Function [0] 'f' is invalid
          ┌─ wgsl:2:1
          │
        2 │ ╭ fn f(x: f32) -> f32 {
        3 │ │     return x + 1u;
          │ │            ^^^^^^ naga::ir::Expression [2]
        4 │ │ }
          │ ╰─^ naga::ir::Function [0]
          │
          = Expression [2] is invalid
          = Operation Add can't work with [0] and [1]


              Expression [2] is invalid
                Operation Add can't work with [0] and [1]
    """)
    text = "\n".join(["// header", "fn f(x: f32) -> f32 {", "    return x + 1u;", "}"]) + "\n"
    e = Emitted(text, [None, sp(20), sp(21), sp(20)])
    d = naga.parse_naga_error(message, e)
    assert d.span == sp(21)
    assert d.message == "naga: Function [0] 'f' is invalid"
    assert d.notes == [
        "at wgsl:3 of the emitted WGSL: return x + 1u;",
        "Expression [2] is invalid",
        "Operation Add can't work with [0] and [1]",
    ]


def test_parse_naga_error_without_a_location() -> None:
    d = naga.parse_naga_error(
        "Validation Error\n\nCaused by:\n  In wgpuX\n    Something broke\n", Emitted("", [])
    )
    assert d.span is NO_SPAN
    assert d.message == "naga: Something broke"


def test_configure_backends_after_the_device_exists() -> None:
    naga.get_device()
    backends = naga._STATE.backends
    if backends is not None:
        naga.configure_backends(list(backends))  # same list: a no-op
    with pytest.raises(RuntimeError):
        naga.configure_backends(["Metal"])


def _kitchen() -> Emitted:
    """The backend tests' biggest module (every node kind and built-in)."""
    sys.path.insert(0, str(Path(__file__).parent))
    try:
        import test_wgsl_backend as t
    finally:
        sys.path.pop(0)
    return emit_wgsl(t.kitchen_program())


def test_validation_cost() -> None:
    """After the one-off device start, a module and its pipelines take milliseconds."""
    e = _kitchen()
    naga.validate_wgsl(e)  # warm (the first pipeline of a process is slow)
    timings = {}
    for pipelines in (False, True):
        naga.clear_cache()
        t0 = time.perf_counter()
        assert naga.validate_wgsl(e, pipelines=pipelines) == []
        timings[pipelines] = time.perf_counter() - t0
    t0 = time.perf_counter()
    naga.validate_wgsl(e)
    cached = time.perf_counter() - t0
    print(
        f"\nnaga, {len(e.text.splitlines())}-line module on {naga.adapter_summary()}: "
        f"module {timings[False] * 1000:.1f} ms, with pipelines {timings[True] * 1000:.1f} ms, "
        f"cached {cached * 1000:.2f} ms"
    )
    assert timings[False] < 0.5 and timings[True] < 5.0 and cached < 0.05


@pytest.mark.skipif(os.environ.get("SHADERKIT_SKIP_GL") == "1", reason="SHADERKIT_SKIP_GL=1")
def test_gl_adapter_in_its_own_process() -> None:
    """The GL adapter (wgpu's EGL path) validates too; it gets its own process, as moderngl would."""
    code = textwrap.dedent("""
        import sys
        from shaderkit.validate import naga
        from shaderkit.backends.common import Emitted
        naga.configure_backends(["GL"])
        reason = naga.unavailable_reason()
        if reason:
            print("SKIP", reason)
            sys.exit(0)
        ok = Emitted("@fragment fn f() -> @location(0) vec4<f32> { return vec4<f32>(1.0); }\\n", [None])
        bad = Emitted("fn f() -> f32 { return 1u; }\\n", [None])
        assert naga.validate_wgsl(ok) == [], naga.validate_wgsl(ok)
        assert len(naga.validate_wgsl(bad)) == 1
        print("OK", naga.adapter_summary())
    """)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert out.returncode == 0, out.stderr
    if out.stdout.startswith("SKIP"):
        pytest.skip(out.stdout.strip())
    assert out.stdout.startswith("OK") and "OpenGL" in out.stdout, out.stdout
