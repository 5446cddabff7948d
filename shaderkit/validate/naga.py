"""Validate emitted WGSL with naga, through wgpu-py's `device.create_shader_module`.

naga checks the module when it is created (wgpu-py raises `GPUValidationError` right there;
`get_compilation_info` is not implemented by wgpu-native and is never needed). What naga does
not see is the pipeline level: vertex input formats and counts, vertex outputs
against fragment inputs, workgroup sizes against device limits. So, by default, one pipeline
per entry point is also created: compute entries get a compute pipeline; a fragment entry is
paired with the module's vertex entry that produces its input struct (else with a generated
vertex stage that produces exactly its inputs); a vertex entry with no fragment partner gets a
trivial fragment stage. Each pipeline gets an explicit layout built from the module's
`@group @binding` declarations, as the runtimes bind them (not `layout="auto"`, which refuses a
texture the two stages use differently: see `_explicit_layout`; a pipeline that fails with it
is tried once more with "auto", so a layout this file gets wrong cannot fail a valid module).
The device asks for WebGPU's default limits, so a pass here means the module is portable, not
just accepted by this adapter.

Errors come back as `Diagnostic(code="E901", message="naga: ...")` at the DSL span that the
emitted line maps to (`Emitted.source_map`).

One adapter/device per process. `configure_backends()` must run before the first validation
when moderngl shares the process (wgpu's GL adapter makes its own EGL context current); the
environment variable SHADERKIT_WGPU_BACKENDS (e.g. "GL" or "Vulkan") does the same.
"""

from __future__ import annotations

import os
import re
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from shaderkit.backends.common import Emitted
from shaderkit.diagnostics import NO_SPAN, Diagnostic, Span

__all__ = [
    "NagaUnavailable",
    "ValidationStats",
    "adapter_summary",
    "clear_cache",
    "configure_backends",
    "get_device",
    "parse_naga_error",
    "stats",
    "unavailable_reason",
    "validate_wgsl",
]

CODE = "E901"
LABEL = "wgsl"

# WebGPU's default limits for what shaders can reach; min()-ed with the adapter's.
_PORTABLE_LIMITS = {
    "max-compute-invocations-per-workgroup": 256,
    "max-compute-workgroup-size-x": 256,
    "max-compute-workgroup-size-y": 256,
    "max-compute-workgroup-size-z": 64,
    "max-compute-workgroup-storage-size": 16384,
    "max-inter-stage-shader-variables": 16,
    "max-vertex-attributes": 16,
    "max-vertex-buffers": 8,
    "max-bind-groups": 4,
    "max-bindings-per-bind-group": 1000,
    "max-sampled-textures-per-shader-stage": 16,
    "max-samplers-per-shader-stage": 16,
    "max-storage-buffers-per-shader-stage": 8,
    "max-uniform-buffers-per-shader-stage": 12,
    "max-uniform-buffer-binding-size": 65536,
    "max-color-attachments": 8,
}


class NagaUnavailable(RuntimeError):
    """wgpu is missing or finds no adapter; the message says why."""


@dataclass
class ValidationStats:
    """Wall-clock seconds spent, for keeping validation cheap (see `stats()`)."""

    device_init_s: float = 0.0
    modules: int = 0
    module_s: float = 0.0
    pipelines: int = 0
    pipeline_s: float = 0.0
    cache_hits: int = 0
    last_s: float = 0.0


@dataclass
class _State:
    backends: tuple[str, ...] | None = None
    configured: bool = False
    device: Any = None
    adapter: Any = None
    error: str | None = None
    stats: ValidationStats = field(default_factory=ValidationStats)


_STATE = _State()

_BACKEND_NAMES = {
    "vulkan": "Vulkan",
    "gl": "GL",
    "opengl": "GL",
    "gles": "GL",
    "metal": "Metal",
    "dx12": "DX12",
}


def configure_backends(backends: Sequence[str] = ("Vulkan",)) -> None:
    """Restrict the wgpu instance to `backends` ("Vulkan", "GL", ...) before it is created.

    Call it before the first validation (or any other wgpu use) in a process that also runs
    moderngl. Calling it again with the same list is a no-op; changing it after the device
    exists raises, since wgpu-native cannot rebuild its instance.
    """
    names = tuple(_BACKEND_NAMES.get(b.lower(), b) for b in backends)
    if _STATE.device is not None or _STATE.configured:
        if _STATE.backends == names:
            return
        raise RuntimeError(f"wgpu's instance already exists (backends={_STATE.backends}); configure it first")
    from wgpu.backends.wgpu_native import extras

    extras.set_instance_extras(backends=list(names))
    _STATE.backends = names
    _STATE.configured = True


_VULKAN_ICD_DIRS = ("/usr/share/vulkan/icd.d", "/etc/vulkan/icd.d", "/usr/local/share/vulkan/icd.d")


def _prepare_instance() -> None:
    """Before wgpu makes its one instance: pick its backends and quiet the drivers.

    Backends: SHADERKIT_WGPU_BACKENDS (e.g. "GL") if set, else Vulkan where a Vulkan driver is
    installed (wgpu's GL adapter would share EGL with moderngl in the same process and break it),
    else whatever wgpu finds. Mesa's Wayland probe prints "error: XDG_RUNTIME_DIR is invalid"
    on stderr when that is unset: give it a private empty folder (there is no display anyway).
    """
    if not os.environ.get("XDG_RUNTIME_DIR"):
        import tempfile

        os.environ["XDG_RUNTIME_DIR"] = tempfile.mkdtemp(prefix="shaderkit-xdg-")
    if _STATE.configured or _STATE.device is not None:
        return
    env = os.environ.get("SHADERKIT_WGPU_BACKENDS")
    if env:
        configure_backends([b.strip() for b in env.split(",") if b.strip()])
    elif os.environ.get("VK_ICD_FILENAMES") or any(
        os.path.isdir(d) and any(f.endswith(".json") for f in os.listdir(d)) for d in _VULKAN_ICD_DIRS
    ):
        configure_backends(["Vulkan"])


def request_adapter(power_preference: str) -> Any:
    """wgpu's adapter for this process's instance (see `_prepare_instance`); raises
    `NagaUnavailable` saying why there is none. The validator, the runtime and the renderer
    all come through here, so they share one instance and one choice of backends."""
    _prepare_instance()
    try:
        import wgpu
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise NagaUnavailable(f"wgpu is not installed ({exc})") from exc
    try:
        adapter = wgpu.gpu.request_adapter_sync(power_preference=power_preference)
        if adapter is None:
            found = wgpu.gpu.enumerate_adapters_sync()
            adapter = found[0] if found else None
    except Exception as exc:  # wgpu raises plain RuntimeErrors when no backend works
        detail = str(exc).strip() or "(no message)"
        raise NagaUnavailable(f"no usable wgpu adapter for backends {_STATE.backends or 'any'}: "
                              f"{type(exc).__name__}: {detail}") from exc
    if adapter is None:
        raise NagaUnavailable(f"wgpu found no adapter for backends {_STATE.backends or 'any'} "
                              "(Vulkan: install mesa-vulkan-drivers for lavapipe)")
    return adapter


def get_device() -> Any:
    """The process-wide validation device (created on first use). Raises `NagaUnavailable`."""
    if _STATE.device is not None:
        return _STATE.device
    if _STATE.error is not None:
        raise NagaUnavailable(_STATE.error)
    t0 = time.perf_counter()
    try:
        adapter = request_adapter("low-power")
        limits = {k: min(v, adapter.limits[k]) for k, v in _PORTABLE_LIMITS.items() if k in adapter.limits}
        _STATE.device = adapter.request_device_sync(required_limits=limits, label="shaderkit-naga")
        _STATE.adapter = adapter
    except NagaUnavailable as exc:
        _STATE.error = str(exc)
        raise
    except Exception as exc:  # wgpu raises plain RuntimeErrors when no backend works
        _STATE.error = f"wgpu could not create a device: {exc}"
        raise NagaUnavailable(_STATE.error) from exc
    _STATE.stats.device_init_s = time.perf_counter() - t0
    return _STATE.device


def unavailable_reason() -> str | None:
    """None when validation can run, else why not (for `pytest.skip`)."""
    try:
        get_device()
    except NagaUnavailable as exc:
        return str(exc)
    return None


def adapter_summary() -> str:
    """e.g. 'llvmpipe (LLVM 15.0.6, 256 bits) (CPU) via Vulkan'."""
    get_device()
    return str(_STATE.adapter.summary)


def stats() -> ValidationStats:
    return _STATE.stats


def _backend_type() -> str:
    try:
        return str(_STATE.adapter.info["backend_type"])
    except Exception:  # pragma: no cover - info layout differs between wgpu versions
        return ""


# ---------------------------------------------------------------------------------------------
# Validation


def validate_wgsl(emitted: Emitted, *, pipelines: bool = True) -> list[Diagnostic]:
    """naga's verdict on `emitted.text`; empty when the module (and its pipelines) are valid.

    Verdicts are cached per text within the process (a test suite validates the same module
    many times; lavapipe spends ~100 ms compiling a big pipeline), then mapped through
    `emitted`'s own source map each time.
    """
    t0 = time.perf_counter()
    key = (emitted.text, pipelines)
    failures = _VERDICTS.get(key)
    if failures is None:
        failures = _run(emitted.text, pipelines)
        if len(_VERDICTS) >= 512:
            _VERDICTS.clear()
        _VERDICTS[key] = failures
    else:
        _STATE.stats.cache_hits += 1
    diags = [_diagnostic(f, emitted) for f in failures]
    _STATE.stats.last_s = time.perf_counter() - t0
    return diags


@dataclass(frozen=True)
class _Failure:
    message: str  # wgpu's error text
    entry: _Entry | None = None  # set for pipeline errors


_VERDICTS: dict[tuple[str, bool], list[_Failure]] = {}


def clear_cache() -> None:
    """Forget cached verdicts (for timing, or after `configure_backends` in a fresh process)."""
    _VERDICTS.clear()


def _run(text: str, pipelines: bool) -> list[_Failure]:
    device = get_device()
    import wgpu

    st = _STATE.stats
    t0 = time.perf_counter()
    try:
        module = device.create_shader_module(code=text, label=LABEL)
    except wgpu.GPUError as exc:
        return [_Failure(_message(exc))]
    finally:
        st.modules += 1
        st.module_s += time.perf_counter() - t0
    if not pipelines:
        return []
    t1 = time.perf_counter()
    try:
        return _check_pipelines(device, module, text)
    finally:
        st.pipeline_s += time.perf_counter() - t1


def _diagnostic(f: _Failure, emitted: Emitted) -> Diagnostic:
    d = parse_naga_error(f.message, emitted)
    if f.entry is not None and (d.span is NO_SPAN or not _HEAD.search(f.message)):
        # pipeline errors carry no WGSL location: blame the entry point
        d.span = _span_for_line(emitted, f.entry.line)
        d.notes.insert(0, f"while creating a {f.entry.stage} pipeline for entry point {f.entry.name!r}")
    return d


def _message(exc: BaseException) -> str:
    return str(getattr(exc, "message", None) or exc)


# `┌─ wgsl:3:12`  (the label may be empty: `┌─ :3:12`)
_HEAD = re.compile(r"┌─\s*[^:\s]*:(\d+):(\d+)")
# `3 │ ...` a numbered source line of the snippet
_SRC = re.compile(r"^\s*(\d+)\s*│")
# `  │ │     ^^^^ label` a single-line primary marker (multi-line markers draw `╰─^`)
_MARK = re.compile(r"^\s*│[\s│]*?(?<!─)\^+\s*(.*)$")


def parse_naga_error(message: str, emitted: Emitted) -> Diagnostic:
    """Turn naga's codespan-style report into an E901 at the DSL span of the blamed line."""
    lines = message.splitlines()
    head_line = head_col = None
    m = _HEAD.search(message)
    if m:
        head_line, head_col = int(m.group(1)), int(m.group(2))
    # Prefer the innermost single-line marker (an expression) over the header (its function).
    blamed: int | None = None
    current: int | None = None
    for text in lines:
        src = _SRC.match(text)
        if src:
            current = int(src.group(1))
            continue
        if current is not None and _MARK.match(text) and "╰" not in text:
            blamed = current
    line = blamed or head_line
    summary = _summary(lines)
    notes = []
    if line is not None:
        wgsl_lines = emitted.text.splitlines()
        where = f"wgsl:{line}" + (f":{head_col}" if line == head_line and head_col else "")
        if 1 <= line <= len(wgsl_lines):
            notes.append(f"at {where} of the emitted WGSL: {wgsl_lines[line - 1].strip()}")
    notes += _details(lines, summary)
    span = _span_for_line(emitted, line)
    return Diagnostic(CODE, f"naga: {summary}", span, notes=notes)


def _summary(lines: list[str]) -> str:
    for text in lines:
        s = text.strip()
        for prefix in ("Shader validation error:", "Shader 'wgsl' parsing error:", "Shader parsing error:"):
            if s.startswith(prefix):
                return s[len(prefix) :].strip()
        if s.startswith("Shader ") and "error:" in s:
            return s.split("error:", 1)[1].strip()
    # a pipeline error: wgpu's cause chain, one indented line per level, the innermost last
    chain = [t.strip() for t in lines if t.strip()]
    chain = [t for t in chain if not t.startswith(("Validation Error", "Caused by", "In wgpu"))]
    return ": ".join(chain) if chain else "invalid WGSL"


def _details(lines: list[str], summary: str) -> list[str]:
    """The `= ...` notes of the report (naga repeats them unindented at the end; keep one copy)."""
    out: list[str] = []
    for text in lines:
        s = text.strip()
        if s.startswith("= "):
            note = s[2:].strip()
            if note and note != summary and note not in out:
                out.append(note)
    return out


def _span_for_line(emitted: Emitted, line: int | None) -> Span:
    if line is None:
        return NO_SPAN
    span = emitted.span_of_line(line)
    if span is not None:
        return span
    # generated lines (wrappers, helpers): blame the nearest user line above
    for n in range(line - 1, 0, -1):
        span = emitted.span_of_line(n)
        if span is not None:
            return span
    return NO_SPAN


# ---------------------------------------------------------------------------------------------
# Pipelines: a light reading of the module's own text (we only need entry-point interfaces)


@dataclass
class _IOVar:
    location: int | None
    builtin: str | None
    type: str
    attrs: str


@dataclass
class _Entry:
    stage: str
    name: str
    line: int
    params: str
    ret: str


_ENTRY = re.compile(r"@(vertex|fragment|compute)\b(?:\s*@workgroup_size\([^)]*\))?\s*fn\s+(\w+)\s*\(")
_STRUCT = re.compile(r"struct\s+(\w+)\s*\{([^}]*)\}", re.S)
_MEMBER = re.compile(r"((?:@\w+(?:\([^)]*\))?\s*)*)(\w+)\s*:\s*([\w<>, ]+?)\s*(?:,|$)", re.M)
_ATTR = re.compile(r"@(\w+)(?:\(([^)]*)\))?")

_VERTEX_FORMATS = {"f32": "float32", "i32": "sint32", "u32": "uint32"}


def _entries(text: str) -> list[_Entry]:
    out = []
    for m in _ENTRY.finditer(text):
        # the parameter list and return type up to the body's brace (attributes have parens)
        depth, i = 1, m.end()
        while i < len(text) and depth:
            depth += {"(": 1, ")": -1}.get(text[i], 0)
            i += 1
        params = text[m.end() : i - 1]
        brace = text.index("{", i)
        ret = text[i:brace].strip()
        ret = ret[2:].strip() if ret.startswith("->") else ""
        line = text.count("\n", 0, text.index("fn", m.start())) + 1
        out.append(_Entry(m.group(1), m.group(2), line, params, ret))
    return out


def _structs(text: str) -> dict[str, list[_IOVar]]:
    out: dict[str, list[_IOVar]] = {}
    for m in _STRUCT.finditer(text):
        body = re.sub(r"//[^\n]*", "", m.group(2))
        out[m.group(1)] = [_io_var(a, t) for a, _, t in _MEMBER.findall(body)]
    return out


def _io_var(attrs: str, type_: str) -> _IOVar:
    loc = builtin = None
    for name, arg in _ATTR.findall(attrs):
        if name == "location":
            loc = int(arg)
        elif name == "builtin":
            builtin = arg.strip()
    return _IOVar(loc, builtin, type_.strip(), attrs.strip())


def _split_params(params: str) -> list[tuple[str, str]]:
    """`(attrs, type)` for each parameter, splitting on top-level commas."""
    out, depth, cur = [], 0, ""
    for ch in params + ",":
        if ch in "(<":
            depth += 1
        elif ch in ")>":
            depth -= 1
        if ch == "," and depth == 0:
            if cur.strip():
                attrs = " ".join(a for a in re.findall(r"@\w+(?:\([^)]*\))?", cur))
                type_ = cur.rsplit(":", 1)[1].strip() if ":" in cur else ""
                out.append((attrs, type_))
            cur = ""
        else:
            cur += ch
    return out


def _interface(decl_params: list[tuple[str, str]], structs: dict[str, list[_IOVar]]) -> list[_IOVar]:
    out: list[_IOVar] = []
    for attrs, type_ in decl_params:
        if type_ in structs:
            out += structs[type_]
        else:
            out.append(_io_var(attrs, type_))
    return out


def _vertex_format(type_: str) -> str | None:
    m = re.fullmatch(r"(?:vec([234])<(\w+)>|(\w+))", type_.replace(" ", ""))
    if not m:
        return None
    n, scalar = (m.group(1), m.group(2)) if m.group(1) else (None, m.group(3))
    base = _VERTEX_FORMATS.get(scalar)
    if base is None:
        return None
    return f"{base}x{n}" if n else base


# `@group(0) @binding(1) var<uniform> name: Type;` (the address space is absent for handles)
_GLOBAL = re.compile(r"@group\((\d+)\)\s*@binding\((\d+)\)\s*var\s*(?:<([^>]*)>)?\s*(\w+)\s*:\s*([^;]+);")
_FN = re.compile(r"\bfn\s+(\w+)\s*\(")
_IDENT = re.compile(r"\b[A-Za-z_]\w*\b")
_VIEW_DIMENSIONS = {
    "texture_1d": "1d", "texture_2d": "2d", "texture_2d_array": "2d-array", "texture_3d": "3d",
    "texture_cube": "cube", "texture_cube_array": "cube-array", "texture_multisampled_2d": "2d",
}
_SAMPLE_TYPES = {"f32": "float", "i32": "sint", "u32": "uint"}


@dataclass(frozen=True)
class _Global:
    group: int
    binding: int
    name: str
    layout: dict  # the bind group layout entry, less binding and visibility


def _globals(text: str) -> list[_Global] | None:
    """The module's resource variables and the explicit layout entry each needs; None when one
    is of a kind this does not describe (the caller falls back to `layout="auto"`).

    Textures are filterable floats and samplers filtering, as the WebGPU runtime binds them
    (`shaderkit/runtime/webgpu.py`): any sampled-texture use is valid against that layout.
    """
    out = []
    for m in _GLOBAL.finditer(re.sub(r"//[^\n]*", "", text)):
        group, binding, space, name, type_ = int(m[1]), int(m[2]), (m[3] or "").replace(" ", ""), m[4], m[5].strip()
        entry: dict
        if space == "uniform":
            entry = {"buffer": {"type": "uniform"}}
        elif space.startswith("storage"):
            entry = {"buffer": {"type": "storage" if space.endswith("read_write") else "read-only-storage"}}
        elif type_ in ("sampler", "sampler_comparison"):
            entry = {"sampler": {"type": "filtering" if type_ == "sampler" else "comparison"}}
        else:
            t = re.fullmatch(r"(texture_\w+?)\s*<\s*(\w+)\s*>", type_)
            if t is None or t[1] not in _VIEW_DIMENSIONS or t[2] not in _SAMPLE_TYPES:
                return None
            sample = _SAMPLE_TYPES[t[2]]
            multi = t[1] == "texture_multisampled_2d"
            if sample == "float" and multi:
                sample = "unfilterable-float"  # multisampled float textures cannot be filterable
            entry = {"texture": {"sample_type": sample, "view_dimension": _VIEW_DIMENSIONS[t[1]],
                                 "multisampled": multi}}
        out.append(_Global(group, binding, name, entry))
    return out


def _function_refs(text: str) -> dict[str, set[str]]:
    """For each function of the module, the identifiers its body mentions."""
    code = re.sub(r"//[^\n]*", "", text)
    out: dict[str, set[str]] = {}
    for m in _FN.finditer(code):
        start = code.find("{", m.end())
        if start < 0:
            continue
        depth, i = 0, start
        while i < len(code):
            depth += {"{": 1, "}": -1}.get(code[i], 0)
            i += 1
            if depth == 0:
                break
        out[m[1]] = set(_IDENT.findall(code, start, i)) | set(_IDENT.findall(code, m.end(), start))
    return out


def _reachable(entry: str, refs: dict[str, set[str]]) -> set[str]:
    """Every identifier `entry` mentions, through the functions it calls (a textual superset of
    the globals it uses: an extra name only widens a binding's visibility)."""
    seen, todo, names = {entry}, [entry], set()
    while todo:
        for name in refs.get(todo.pop(), ()):
            names.add(name)
            if name in refs and name not in seen:
                seen.add(name)
                todo.append(name)
    return names


def _explicit_layout(device: Any, text: str, stages: Sequence[tuple[str, str]]) -> Any:
    """A pipeline layout for entry points `stages` ((stage, name) pairs of this module), or
    "auto" where the module declares something `_globals` does not describe.

    wgpu's `layout="auto"` derives each stage's bind group layout on its own and refuses a
    binding the stages derive differently: a texture only loaded or sized in the vertex stage
    is unfilterable-float there, filterable where the fragment stage samples it ("Derived bind
    group layout type is not consistent between stages"), though the module is valid and runs
    with the layout a host gives it (tests/regressions/test_regress_naga_auto_layout_texture.py).
    So the layout is built here, the way the runtimes build it: each binding a stage reaches is
    visible to that stage (per-stage limits count as with "auto").
    """
    import wgpu

    globals_ = _globals(text)
    if globals_ is None:
        return "auto"
    refs = _function_refs(text)
    flags = {"vertex": wgpu.ShaderStage.VERTEX, "fragment": wgpu.ShaderStage.FRAGMENT,
             "compute": wgpu.ShaderStage.COMPUTE}
    reach = [(flags[stage], _reachable(name, refs)) for stage, name in stages]
    groups: dict[int, list[dict]] = {}
    for g in globals_:
        vis = 0
        for flag, names in reach:
            if g.name in names:
                vis |= flag
        if vis:
            groups.setdefault(g.group, []).append({"binding": g.binding, "visibility": vis, **g.layout})
    layouts = [device.create_bind_group_layout(entries=groups.get(i, []))
               for i in range(max(groups) + 1 if groups else 0)]
    return device.create_pipeline_layout(bind_group_layouts=layouts)


def _check_pipelines(device: Any, module: Any, text: str) -> list[_Failure]:
    import wgpu

    entries = _entries(text)
    structs = _structs(text)
    target = "rgba16float" if _backend_type() == "OpenGL" else "rgba32float"  # GL cannot render to f32
    failures: list[_Failure] = []
    vertex_by_output = {e.ret: e for e in entries if e.stage == "vertex"}
    paired: set[str] = set()

    def attempt(entry: _Entry, make: Any) -> None:
        st = _STATE.stats
        try:
            st.pipelines += 1
            make(explicit=True)
        except wgpu.GPUError as exc:
            try:  # a layout this file got wrong must not fail a module "auto" accepts
                make(explicit=False)
            except wgpu.GPUError:
                failures.append(_Failure(_message(exc), entry))

    def vertex_state(entry: _Entry) -> dict:
        buffers = []
        for var in _interface(_split_params(entry.params), structs):
            if var.location is None:
                continue
            fmt = _vertex_format(var.type)
            if fmt is None:
                continue
            size = 4 * (int(fmt[-1]) if fmt[-2] == "x" else 1)
            attr = {"format": fmt, "offset": 0, "shader_location": var.location}
            buffers.append({"array_stride": size, "step_mode": "vertex", "attributes": [attr]})
        return {"module": module, "entry_point": entry.name, "buffers": buffers}

    def fragment_state(mod: Any, name: str, outputs: int = 1) -> dict:
        return {"module": mod, "entry_point": name, "targets": [{"format": target}] * max(1, outputs)}

    def layout(explicit: bool, *stages: _Entry) -> Any:
        return _explicit_layout(device, text, [(s.stage, s.name) for s in stages]) if explicit else "auto"

    for e in entries:
        if e.stage == "compute":
            attempt(e, lambda explicit, e=e: device.create_compute_pipeline(
                layout=layout(explicit, e), compute={"module": module, "entry_point": e.name}))  # fmt: skip
        elif e.stage == "fragment":
            partner = vertex_by_output.get(_split_params(e.params)[0][1]) if e.params.strip() else None
            if partner is not None:
                paired.add(partner.name)
                vs = vertex_state(partner)
                stages = (partner, e)
            else:
                stub = _stub_vertex(_interface(_split_params(e.params), structs))
                vs = {"module": device.create_shader_module(code=stub, label="stub"), "entry_point": "v"}
                stages = (e,)
            outputs = _fragment_outputs(e, structs)
            attempt(e, lambda explicit, e=e, vs=vs, n=outputs, stages=stages: device.create_render_pipeline(
                layout=layout(explicit, *stages), vertex=vs, fragment=fragment_state(module, e.name, n)))  # fmt: skip
    for e in entries:
        if e.stage == "vertex" and e.name not in paired:
            fs = device.create_shader_module(code=_STUB_FRAGMENT, label="stub")
            attempt(e, lambda explicit, e=e, fs=fs: device.create_render_pipeline(
                layout=layout(explicit, e), vertex=vertex_state(e), fragment=fragment_state(fs, "f")))  # fmt: skip
    return failures


_STUB_FRAGMENT = "@fragment fn f() -> @location(0) vec4<f32> { return vec4<f32>(0.0); }\n"


def _stub_vertex(inputs: list[_IOVar]) -> str:
    """A vertex stage producing exactly the fragment's inputs (zeros)."""
    members = ["@builtin(position) sk_position: vec4<f32>,"]
    for i, var in enumerate(inputs):
        if var.location is None:
            continue
        attrs = " ".join(
            a for a in re.findall(r"@\w+(?:\([^)]*\))?", var.attrs) if not a.startswith("@builtin")
        )
        members.append(f"{attrs} v{i}: {var.type},")
    body = "\n    ".join(members)
    return f"struct O {{\n    {body}\n}}\n@vertex fn v() -> O {{ var o: O; return o; }}\n"


def _fragment_outputs(e: _Entry, structs: dict[str, list[_IOVar]]) -> int:
    ret = re.sub(r"@\w+(?:\([^)]*\))?", "", e.ret).strip()
    if ret in structs:
        locs = [v.location for v in structs[ret] if v.location is not None]
        return max(locs) + 1 if locs else 1
    return 1
