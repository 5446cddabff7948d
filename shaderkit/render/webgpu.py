"""The WebGPU renderer: the same frame plan as `shaderkit.render.gl`, through wgpu-py and WGSL.

Each effect is compiled to one WGSL module (naga checks it when the module is created);
pipelines follow the effect's render state with `front_face = "cw"` (the WGSL vertex wrapper
flips y, which mirrors the winding: docs/conventions.md), bind groups follow the reflection
(group 0: uniform blocks at their binding, each texture and its sampler at theirs). Targets
are `rgba8unorm` / `rgba16float` / `rgba32float` textures; WebGPU has no generateMipmap, so a
small blit pipeline halves each level when a target needs its chain. The frame is one command
buffer; reading the screen back waits for it.

wgpu is restricted to Vulkan (lavapipe here) unless SHADERKIT_WGPU_BACKENDS says otherwise:
its OpenGL adapter would make its own EGL context current and break moderngl in the same
process (ARCHITECTURE.md, "Known traps").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from shaderkit.diagnostics import ShaderkitError
from shaderkit.render.frame import Draw, PassPlan, PingPong, plan_frame
from shaderkit.render.geometry import mesh_data, vertex_inputs
from shaderkit.render.images import check_device_size, rgba8_levels, rgba16f_levels
from shaderkit.render.model import SCREEN, EffectUse, Target, TextureSource
from shaderkit.render.procedural import procedural
from shaderkit.render.renderer import RendererBase
from shaderkit.runtime.uniforms import pack_block
from shaderkit.runtime.webgpu import WebGpuUnavailable, open_device

__all__ = ["WgpuRenderer", "get_render_device"]

_FORMAT = {"rgba8": "rgba8unorm", "rgba16f": "rgba16float", "rgba32f": "rgba32float"}
_WRAP = {"repeat": "repeat", "clamp": "clamp-to-edge", "mirror": "mirror-repeat"}
_DEPTH = "depth24plus"
_WANTED_FEATURES = ("float32-filterable", "float32-blendable")

_BLEND = {
    "alpha": {"color": {"src_factor": "src-alpha", "dst_factor": "one-minus-src-alpha", "operation": "add"},
              "alpha": {"src_factor": "one", "dst_factor": "one-minus-src-alpha", "operation": "add"}},
    "additive": {"color": {"src_factor": "src-alpha", "dst_factor": "one", "operation": "add"},
                 "alpha": {"src_factor": "zero", "dst_factor": "one", "operation": "add"}},
    "premultiplied": {"color": {"src_factor": "one", "dst_factor": "one-minus-src-alpha", "operation": "add"},
                      "alpha": {"src_factor": "one", "dst_factor": "one-minus-src-alpha", "operation": "add"}},
}

_MIP_WGSL = """
@group(0) @binding(0) var src: texture_2d<f32>;
@group(0) @binding(1) var smp: sampler;
struct V { @builtin(position) pos: vec4<f32>, @location(0) uv: vec2<f32> };
@vertex fn vs(@builtin(vertex_index) i: u32) -> V {
    let p = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return V(vec4<f32>(p * 2.0 - 1.0, 0.0, 1.0), vec2<f32>(p.x, 1.0 - p.y));
}
@fragment fn fs(v: V) -> @location(0) vec4<f32> { return textureSampleLevel(src, smp, v.uv, 0.0); }
"""

_DEVICE: dict[str, Any] = {}


def get_render_device() -> tuple[Any, set[str]]:
    """A wgpu device for rendering (one per process) and the features it has.

    Not the validator's device (`shaderkit.validate.naga.get_device`): that one asks for
    WebGPU's portable limits and no features, and rendering float targets wants
    `float32-filterable` / `float32-blendable` where the adapter offers them.
    """
    if "device" in _DEVICE:
        return _DEVICE["device"], _DEVICE["features"]
    if "error" in _DEVICE:
        raise WebGpuUnavailable(_DEVICE["error"])
    try:
        adapter, device, features = open_device(_WANTED_FEATURES, "shaderkit-render")
    except WebGpuUnavailable as exc:
        _DEVICE["error"] = str(exc)
        raise
    _DEVICE.update(device=device, features=features, adapter=adapter)
    return device, features


@dataclass
class _Pipeline:
    pipeline: Any
    layout: Any  # bind group layout of group 0
    inputs: list[tuple[int, str, int]]


class _Surface:
    """Colour texture(s) (two for feedback), a depth texture, with MSAA a multisampled colour
    texture resolved into the slot by the pass itself."""

    def __init__(self, device: Any, size: tuple[int, int], fmt: str, samples: int, copies: int, mipmaps: bool):
        import wgpu

        w, h = size
        self.size, self.format, self.samples, self.mipmaps = size, fmt, samples, mipmaps
        self.levels = int(max(w, h)).bit_length() if mipmaps else 1
        usage = (wgpu.TextureUsage.RENDER_ATTACHMENT | wgpu.TextureUsage.TEXTURE_BINDING
                 | wgpu.TextureUsage.COPY_SRC)
        self.textures = [device.create_texture(size=(w, h, 1), format=fmt, usage=usage, mip_level_count=self.levels)
                         for _ in range(copies)]
        self.views = [t.create_view() for t in self.textures]  # every level, for sampling
        self.level0 = [t.create_view(base_mip_level=0, mip_level_count=1) for t in self.textures]
        att = wgpu.TextureUsage.RENDER_ATTACHMENT
        self.msaa = device.create_texture(size=(w, h, 1), format=fmt, usage=att, sample_count=samples).create_view() \
            if samples > 1 else None
        self.depth = device.create_texture(size=(w, h, 1), format=_DEPTH, usage=att,
                                           sample_count=max(samples, 1)).create_view()

    def attachments(self, slot: int, clear: tuple[float, float, float, float]) -> dict:
        color: dict[str, Any] = {"load_op": "clear", "store_op": "store", "clear_value": clear}
        if self.msaa is not None:
            color.update(view=self.msaa, resolve_target=self.level0[slot], store_op="discard")
        else:
            color["view"] = self.level0[slot]
        return {"color_attachments": [color],
                "depth_stencil_attachment": {"view": self.depth, "depth_clear_value": 1.0, "depth_load_op": "clear",
                                             "depth_store_op": "discard"}}


class WgpuRenderer(RendererBase):
    """Render frames of `scene` at `size` through WebGPU; the API and lifecycle of `GlRenderer`
    (`RendererBase`)."""

    backend = "wgsl"
    title = "WebGPU"

    def start(self, msaa: int) -> None:
        self.device, self.features = get_render_device()
        self.msaa = 4 if msaa > 1 else 0  # WebGPU guarantees 1 and 4 samples only
        self.modules: dict[int, Any] = {}
        self.pipelines: dict[tuple, _Pipeline] = {}
        self.meshes: dict[int, tuple[dict[str, Any], Any, int]] = {}
        self.images: dict[str, Any] = {}
        self.samplers: dict[tuple[str, str, bool], Any] = {}
        self.ubos: dict[tuple, Any] = {}
        self.mip_pipelines: dict[str, tuple[Any, Any]] = {}
        self.targets: dict[str, _Surface] = {}

    def prepare(self) -> None:
        scene = self.scene
        self.screen = _Surface(self.device, self.size, "rgba8unorm", self.msaa, 1, False)
        self.targets = {n: self._target(t) for n, t in scene.targets.items()}
        self.pingpong = PingPong(list(scene.targets), scene.feedback)
        for o in scene.objects:
            surfaces = {self._surface_of(p.target) for p in scene.passes if o in scene.members(p)}
            for s in surfaces:
                self._pipeline(o.use, s.format, s.samples)
            self._mesh(o.mesh)
            for src in o.textures.values():
                if src.kind == "image":
                    self._image(src)

    def _surface_of(self, target: str) -> _Surface:
        return self.screen if target == SCREEN else self.targets[target]

    def _target(self, t: Target) -> _Surface:
        fmt = _FORMAT[t.format]
        if fmt == "rgba32float" and not {"float32-filterable", "float32-blendable"} <= self.features:
            fmt = "rgba16float"  # filterable and blendable everywhere
        copies = 2 if t.name in self.scene.feedback else 1
        s = _Surface(self.device, (t.width, t.height), fmt, 4 if t.msaa > 1 else 0, copies, t.mipmaps)
        enc = self.device.create_command_encoder()
        for k in range(copies):  # a feedback target starts black, not undefined
            enc.begin_render_pass(**s.attachments(k, (0.0, 0.0, 0.0, 1.0))).end()
        self.device.queue.submit([enc.finish()])
        return s

    def close(self) -> None:
        """wgpu-py releases an object when its last reference goes: drop every one (the
        device is the process's, shared by renderers)."""
        for d in (self.ubos, self.images, self.meshes, self.pipelines, self.modules, self.samplers,
                  self.mip_pipelines, self.targets):
            d.clear()
        self.screen = None

    def device_line(self) -> str:
        info = _DEVICE["adapter"].info
        return f"WebGPU: {info['device']} ({info['adapter_type']}) via {info['backend_type']}"

    # -- resources

    def _module(self, use: EffectUse) -> Any:
        key = id(use.effect)
        mod = self.modules.get(key)
        if mod is None:
            import wgpu

            from shaderkit.validate.naga import parse_naga_error

            emitted = use.effect.outputs("wgsl")[0].emitted
            try:
                mod = self.device.create_shader_module(code=emitted.text, label=use.name)
            except wgpu.GPUError as exc:
                raise ShaderkitError([parse_naga_error(str(getattr(exc, "message", None) or exc), emitted)]) from None
            self.modules[key] = mod
        return mod

    def _pipeline(self, use: EffectUse, fmt: str, samples: int) -> _Pipeline:
        key = (id(use.effect), use.vertex, use.fragment, fmt, samples)
        hit = self.pipelines.get(key)
        if hit is not None:
            return hit
        import wgpu

        program = use.effect.program
        vis = wgpu.ShaderStage.VERTEX | wgpu.ShaderStage.FRAGMENT
        entries: list[dict] = [{"binding": b.binding, "visibility": vis, "buffer": {"type": "uniform"}}
                               for b in program.uniforms]
        for t in program.textures:
            entries.append({"binding": t.wgsl_texture_binding, "visibility": vis,
                            "texture": {"sample_type": "float", "view_dimension": "2d"}})
            entries.append({"binding": t.wgsl_sampler_binding, "visibility": vis, "sampler": {"type": "filtering"}})
        layout = self.device.create_bind_group_layout(entries=entries)
        inputs = vertex_inputs(program, use.vertex)
        buffers = [{"array_stride": 4 * n, "step_mode": "vertex",
                    "attributes": [{"format": f"float32x{n}" if n > 1 else "float32", "offset": 0,
                                    "shader_location": loc}]} for loc, _, n in inputs]
        rs = program.render_state
        target: dict[str, Any] = {"format": fmt}
        if rs.blend != "opaque":
            target["blend"] = _BLEND[rs.blend]
        mod = self._module(use)
        pipe = self.device.create_render_pipeline(
            layout=self.device.create_pipeline_layout(bind_group_layouts=[layout]),
            vertex={"module": mod, "entry_point": use.vertex, "buffers": buffers},
            primitive={"topology": "triangle-list", "front_face": "cw", "cull_mode": rs.cull},
            depth_stencil={"format": _DEPTH, "depth_write_enabled": rs.depth_write,
                           "depth_compare": "less" if rs.depth_test else "always"},
            multisample={"count": max(samples, 1)},
            fragment={"module": mod, "entry_point": use.fragment, "targets": [target]},
        )
        hit = self.pipelines[key] = _Pipeline(pipe, layout, inputs)
        return hit

    def _mesh(self, spec: Any) -> tuple[dict[str, Any], Any, int]:
        import wgpu

        m = mesh_data(spec)
        hit = self.meshes.get(id(m))
        if hit is None:
            usage = wgpu.BufferUsage.VERTEX | wgpu.BufferUsage.COPY_DST
            vbos = {k: self.device.create_buffer_with_data(data=np.ascontiguousarray(m[k], np.float32).tobytes(),
                                                           usage=usage)
                    for k in ("position", "normal", "uv", "tangent")}
            ibo = self.device.create_buffer_with_data(data=m["indices"].astype(np.uint32).tobytes(),
                                                      usage=wgpu.BufferUsage.INDEX | wgpu.BufferUsage.COPY_DST)
            hit = self.meshes[id(m)] = (vbos, ibo, len(m["indices"]))
        return hit

    def _image(self, src: TextureSource) -> Any:
        view = self.images.get(src.name)
        if view is None:
            import wgpu

            img = src.image if src.image is not None else procedural(src.name.split(":", 1)[1])
            h, w = img.shape[:2]
            check_device_size(src.name, w, h, int(self.device.limits["max-texture-dimension-2d"]), "WebGPU")
            wide = src.bits == 16  # a 16-bit file keeps (most of) its precision: half floats
            levels = rgba16f_levels(img) if wide else rgba8_levels(img)  # (8-bit: the GL renderer's bytes exactly)
            texel = 8 if wide else 4
            tex = self.device.create_texture(size=(w, h, 1), format="rgba16float" if wide else "rgba8unorm",
                                             mip_level_count=len(levels),
                                             usage=wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_DST)
            for k, lvl in enumerate(levels):
                lh, lw = lvl.shape[:2]
                self.device.queue.write_texture({"texture": tex, "mip_level": k, "origin": (0, 0, 0)}, lvl.tobytes(),
                                                {"offset": 0, "bytes_per_row": lw * texel, "rows_per_image": lh},
                                                (lw, lh, 1))
            view = self.images[src.name] = tex.create_view()
        return view

    def _sampler(self, filt: str, wrap: str, mips: bool) -> Any:
        key = (filt, wrap, mips)
        s = self.samplers.get(key)
        if s is None:
            mode = "linear" if filt == "linear" else "nearest"
            s = self.samplers[key] = self.device.create_sampler(
                address_mode_u=_WRAP[wrap], address_mode_v=_WRAP[wrap], mag_filter=mode, min_filter=mode,
                mipmap_filter=mode, lod_max_clamp=32.0 if mips else 0.0)
        return s

    def _mip_pipeline(self, fmt: str) -> tuple[Any, Any]:
        hit = self.mip_pipelines.get(fmt)
        if hit is None:
            mod = self.device.create_shader_module(code=_MIP_WGSL, label="mip-blit")
            pipe = self.device.create_render_pipeline(
                layout="auto", vertex={"module": mod, "entry_point": "vs"},
                primitive={"topology": "triangle-list"},
                fragment={"module": mod, "entry_point": "fs", "targets": [{"format": fmt}]})
            smp = self.device.create_sampler(mag_filter="linear", min_filter="linear")
            hit = self.mip_pipelines[fmt] = (pipe, smp)
        return hit

    def _build_mips(self, enc: Any, s: _Surface, slot: int) -> None:
        """Each level a bilinear half of the one above (a 2x2 box at even sizes)."""
        pipe, smp = self._mip_pipeline(s.format)
        tex = s.textures[slot]
        for k in range(1, s.levels):
            src = tex.create_view(base_mip_level=k - 1, mip_level_count=1)
            dst = tex.create_view(base_mip_level=k, mip_level_count=1)
            bg = self.device.create_bind_group(layout=pipe.get_bind_group_layout(0), entries=[
                {"binding": 0, "resource": src}, {"binding": 1, "resource": smp}])
            rp = enc.begin_render_pass(color_attachments=[{"view": dst, "load_op": "clear", "store_op": "store",
                                                            "clear_value": (0, 0, 0, 0)}])
            rp.set_pipeline(pipe)
            rp.set_bind_group(0, bg)
            rp.draw(3)
            rp.end()

    # -- drawing

    def draw_frame(self, t: float) -> np.ndarray:
        enc = self.device.create_command_encoder()
        for plan in plan_frame(self.scene, t, self.size):
            for it in range(plan.pass_.iterations):
                self._pass(enc, plan, it)
        self.device.queue.submit([enc.finish()])
        return self.draw_frame_read()

    def draw_frame_read(self) -> np.ndarray:
        """The screen as drawn so far (waits for the submitted work)."""
        w, h = self.size
        raw = self.device.queue.read_texture({"texture": self.screen.textures[0], "mip_level": 0, "origin": (0, 0, 0)},
                                             {"offset": 0, "bytes_per_row": w * 4, "rows_per_image": h}, (w, h, 1))
        return np.frombuffer(raw, np.uint8).reshape(h, w, 4).copy()

    def profile(self, t: float) -> dict[str, float]:
        """Seconds per pass of one frame (each pass its own submission, waited for), and the
        read back: slower than `frame` (one submission), but it says what costs what. Per
        draw is GL's alone (a WebGPU render pass can't be split without changing its clears)."""
        import time

        out: dict[str, float] = {}
        with self._using():
            for plan in plan_frame(self.scene, t, self.size):
                start = time.perf_counter()
                enc = self.device.create_command_encoder()
                for it in range(plan.pass_.iterations):
                    self._pass(enc, plan, it)
                self.device.queue.submit([enc.finish()])
                self._wait()
                out[plan.pass_.name] = out.get(plan.pass_.name, 0.0) + time.perf_counter() - start
            start = time.perf_counter()
            self.draw_frame_read()
            out["read back"] = time.perf_counter() - start
        return out

    def _wait(self) -> None:
        """Wait for the submitted work: a 1-texel read maps a copy queued after it."""
        self.device.queue.read_texture({"texture": self.screen.textures[0], "mip_level": 0, "origin": (0, 0, 0)},
                                       {"offset": 0, "bytes_per_row": 4, "rows_per_image": 1}, (1, 1, 1))

    def read(self, name: str) -> np.ndarray:
        s = self.targets[name]
        w, h = s.size
        bpp = {"rgba8unorm": 4, "rgba16float": 8, "rgba32float": 16}[s.format]
        raw = self.device.queue.read_texture(
            {"texture": s.textures[self.pingpong.read(name)], "mip_level": 0, "origin": (0, 0, 0)},
            {"offset": 0, "bytes_per_row": w * bpp, "rows_per_image": h}, (w, h, 1))
        dtype = {4: np.uint8, 8: np.float16, 16: np.float32}[bpp]
        a = np.frombuffer(raw, dtype).reshape(h, w, 4).astype(np.float32)
        return a / 255.0 if bpp == 4 else a

    def _pass(self, enc: Any, plan: PassPlan, iteration: int) -> None:
        name = plan.pass_.target
        surface = self._surface_of(name)
        slot = 0 if name == SCREEN else self.pingpong.write(name)
        # bind groups first: they name the views this pass reads (before any swap)
        binds = [self._bind_group(d, plan.pass_.index, surface) for d in plan.draws]
        rp = enc.begin_render_pass(**surface.attachments(slot, plan.pass_.clear))
        for d, (pipe, bg) in zip(plan.draws, binds, strict=True):
            rp.set_pipeline(pipe.pipeline)
            rp.set_bind_group(0, bg)
            vbos, ibo, count = self._mesh(d.obj.mesh)
            for k, (_, attr, _) in enumerate(pipe.inputs):
                rp.set_vertex_buffer(k, vbos[attr])
            rp.set_index_buffer(ibo, "uint32")
            rp.draw_indexed(count)
        rp.end()
        if surface.mipmaps:
            self._build_mips(enc, surface, slot)
        if name != SCREEN:
            self.pingpong.finish(name)

    def _bind_group(self, d: Draw, pass_index: int, surface: _Surface) -> tuple[_Pipeline, Any]:
        import wgpu

        use = d.obj.use
        program = use.effect.program
        pipe = self._pipeline(use, surface.format, surface.samples)
        entries: list[dict] = []
        for b in program.uniforms:
            data = pack_block(b, d.values[b.name], "wgsl")
            key = (pass_index, d.obj.index, b.name)
            buf = self.ubos.get(key)
            if buf is None:
                buf = self.ubos[key] = self.device.create_buffer(
                    size=max(16, len(data)), usage=wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST)
            self.device.queue.write_buffer(buf, 0, data)  # lands before the frame's one submit
            entries.append({"binding": b.binding, "resource": {"buffer": buf, "offset": 0, "size": b.wgsl_size}})
        for t in program.textures:
            src = d.textures[t.name]
            if src.kind == "target":
                s = self.targets[src.name]
                view, mips = s.views[self.pingpong.read(src.name)], s.mipmaps
            else:
                view, mips = self._image(src), True
            entries.append({"binding": t.wgsl_texture_binding, "resource": view})
            entries.append({"binding": t.wgsl_sampler_binding, "resource": self._sampler(t.filter, t.wrap, mips)})
        return pipe, self.device.create_bind_group(layout=pipe.layout, entries=entries)
