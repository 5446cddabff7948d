"""The OpenGL renderer: a scene's frames through moderngl (standalone EGL context).

On a machine without a GPU this is Mesa's llvmpipe; where there is a GPU, the GPU. Each
object's effect is compiled to glsl330 (one vertex and one fragment shader per entry pair),
meshes are drawn indexed, with a depth buffer and optional MSAA. Render targets are RGBA8 /
RGBA16F / RGBA32F textures; a target sampled at a level other than 0 gets its mip chain
regenerated after every pass that draws into it; feedback targets have two copies (see
`frame.PingPong`). The frame plan (`frame.plan_frame`) decides what is drawn in which order.

The context is this renderer's own and is made current around each call, on the calling thread;
whatever EGL context that thread had current before (a user's own moderngl context) is current
again afterwards (`shaderkit.runtime.gl.preserve_current_context`), also after creating it.
"""

from __future__ import annotations

import contextlib
import ctypes
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from shaderkit.backends.glsl_harness import glsl_resource_names
from shaderkit.diagnostics import ShaderkitError
from shaderkit.ir import nodes as ir
from shaderkit.render.frame import Draw, PassPlan, PingPong, plan_frame
from shaderkit.render.geometry import mesh_data, vertex_inputs
from shaderkit.render.images import check_device_size, rgba8_levels, rgba16_levels
from shaderkit.render.model import SCREEN, EffectUse, Target, TextureSource
from shaderkit.render.procedural import procedural
from shaderkit.render.renderer import RendererBase
from shaderkit.runtime.gl import GlUnavailable, driver_diagnostics, gl_proc, preserve_current_context
from shaderkit.runtime.uniforms import pack_block

__all__ = ["GlRenderer"]

_DTYPE = {"rgba8": "f1", "rgba16f": "f2", "rgba32f": "f4"}
_GL_TEXTURE_WRAP_S, _GL_TEXTURE_WRAP_T, _GL_MIRRORED_REPEAT = 0x2802, 0x2803, 0x8370
_GL_TEXTURE_2D, _GL_RGBA8, _GL_RGBA, _GL_UNSIGNED_BYTE = 0x0DE1, 0x8058, 0x1908, 0x1401
_GL_RGBA16, _GL_UNSIGNED_SHORT = 0x805B, 0x1403
_SAMPLER_PARAMETERI = ctypes.CFUNCTYPE(None, ctypes.c_uint, ctypes.c_uint, ctypes.c_int)
_TEX_IMAGE_2D = ctypes.CFUNCTYPE(None, ctypes.c_uint, ctypes.c_int, ctypes.c_int, ctypes.c_int, ctypes.c_int,
                                 ctypes.c_int, ctypes.c_uint, ctypes.c_uint, ctypes.c_void_p)


@dataclass
class _Program:
    prog: Any
    blocks: dict[str, str]  # uniform block -> GLSL block name
    samplers: dict[str, str]  # texture -> sampler uniform name
    inputs: list[tuple[int, str, int]]


class _Surface:
    """Something a pass draws into: 1 or 2 colour textures (2 for feedback), a depth buffer,
    and with MSAA a multisampled framebuffer resolved into the texture after the pass."""

    def __init__(self, ctx: Any, size: tuple[int, int], fmt: str, samples: int, copies: int, mipmaps: bool):
        self.ctx, self.size, self.mipmaps = ctx, size, mipmaps
        self.textures = [ctx.texture(size, 4, dtype=_DTYPE[fmt]) for _ in range(copies)]
        if mipmaps:
            for t in self.textures:
                t.build_mipmaps()
        self.plain = [ctx.framebuffer(color_attachments=[t]) for t in self.textures]
        self.samples = samples
        if samples > 1:
            color = ctx.renderbuffer(size, 4, samples=samples, dtype=_DTYPE[fmt])
            depth = ctx.depth_renderbuffer(size, samples=samples)
            self.msaa = ctx.framebuffer(color_attachments=[color], depth_attachment=depth)
        else:
            depth = ctx.depth_renderbuffer(size)
            self.drawn = [ctx.framebuffer(color_attachments=[t], depth_attachment=depth) for t in self.textures]

    def begin(self, slot: int, clear: tuple[float, float, float, float]) -> Any:
        fbo = self.msaa if self.samples > 1 else self.drawn[slot]
        fbo.use()
        fbo.depth_mask = True  # glClear honours the depth mask a transparent draw left off
        fbo.clear(*clear, depth=1.0)
        return fbo

    def end(self, slot: int) -> None:
        if self.samples > 1:
            self.ctx.copy_framebuffer(self.plain[slot], self.msaa)
        if self.mipmaps:
            self.textures[slot].build_mipmaps()


class GlRenderer(RendererBase):
    """Render frames of `scene` at `size` (width, height). Use as a context manager or call
    `release()`; `frame(t)` returns `(H, W, 4)` uint8 with row 0 at the bottom. The lifecycle
    (start, prepare, frame, release, cleanup on failure) is `RendererBase`'s."""

    backend = "gl"
    title = "OpenGL"

    def start(self, msaa: int) -> None:
        try:
            import moderngl

            with preserve_current_context():  # creating a context makes it current
                self.ctx = moderngl.create_context(standalone=True, backend="egl")
        except Exception as exc:  # ImportError, or moderngl.Error when EGL finds no display
            raise GlUnavailable(f"no OpenGL context through EGL: {type(exc).__name__}: {exc}") from exc
        self.msaa = min(msaa, self.ctx.max_samples) if msaa > 1 else 0
        self.programs: dict[tuple[int, str, str], _Program] = {}
        self.vaos: dict[tuple[int, int], Any] = {}
        self.meshes: dict[int, tuple[dict[str, Any], Any, int]] = {}
        self.images: dict[str, Any] = {}
        self.samplers: dict[tuple[str, str, bool], Any] = {}
        self.ubos: dict[tuple, Any] = {}
        self._procs: dict[str, Any] = {}

    def prepare(self) -> None:
        scene = self.scene
        self.screen = _Surface(self.ctx, self.size, "rgba8", self.msaa, 1, False)
        self.targets = {n: self._target(t) for n, t in scene.targets.items()}
        self.pingpong = PingPong(list(scene.targets), scene.feedback)
        for o in scene.objects:  # compile and upload everything up front: frame() only draws
            self._vao(self._program(o.use), o.mesh)
            for src in o.textures.values():
                if src.kind == "image":
                    self._image(src)

    def _target(self, t: Target) -> _Surface:
        copies = 2 if t.name in self.scene.feedback else 1
        s = _Surface(self.ctx, (t.width, t.height), t.format, min(t.msaa, self.ctx.max_samples), copies, t.mipmaps)
        for k in range(copies):  # a feedback target starts black, not undefined
            s.begin(k, (0.0, 0.0, 0.0, 1.0))
            s.end(k)
        return s

    @contextlib.contextmanager
    def current(self) -> Iterator[None]:
        """This renderer's context current for the block; the caller's current again after
        (moderngl's `with ctx:` alone leaves none current)."""
        with preserve_current_context(), self.ctx:
            yield

    def close(self) -> None:
        with preserve_current_context():
            self.ctx.release()  # every object made on it goes with it
        self.ctx = None

    def device_line(self) -> str:
        info = self.ctx.info
        return f"OpenGL: {info['GL_RENDERER']} / {info['GL_VERSION']}"

    # -- resources

    def _program(self, use: EffectUse) -> _Program:
        key = (id(use.effect), use.vertex, use.fragment)
        hit = self.programs.get(key)
        if hit is not None:
            return hit
        import moderngl

        outs = {o.entry: o for o in use.effect.outputs("glsl330")}
        vs, fs = outs[use.vertex].emitted, outs[use.fragment].emitted
        try:
            prog = self.ctx.program(vertex_shader=vs.text, fragment_shader=fs.text)
        except moderngl.Error as exc:
            msg = str(exc)
            bad = fs if "fragment" in msg.lower() else vs
            raise ShaderkitError(driver_diagnostics(msg, bad, f"{use.name} ({use.vertex} + {use.fragment})")) from None
        program = use.effect.program
        blocks, samplers = {}, {}
        for entry in (use.vertex, use.fragment):
            b, s = glsl_resource_names(program, entry)
            blocks.update(b)
            samplers.update(s)
        for b in program.uniforms:
            member = prog.get(blocks.get(b.name, b.name), None)
            if member is not None:
                member.binding = b.binding
        for t in program.textures:
            member = prog.get(samplers.get(t.name, t.name), None)
            if member is not None:
                member.value = t.unit
        hit = self.programs[key] = _Program(prog, blocks, samplers, vertex_inputs(program, use.vertex))
        return hit

    def _mesh(self, spec: Any) -> tuple[dict[str, Any], Any, int]:
        m = mesh_data(spec)
        key = id(m)
        hit = self.meshes.get(key)
        if hit is None:
            vbos = {k: self.ctx.buffer(np.ascontiguousarray(m[k], np.float32).tobytes())
                    for k in ("position", "normal", "uv", "tangent")}
            ibo = self.ctx.buffer(m["indices"].astype(np.uint32).tobytes())
            hit = self.meshes[key] = (vbos, ibo, len(m["indices"]))
        return hit

    def _vao(self, p: _Program, spec: Any) -> tuple[Any, int]:
        vbos, ibo, count = self._mesh(spec)
        key = (id(p.prog), id(vbos))
        vao = self.vaos.get(key)
        if vao is None:
            content = [(vbos[name], f"{n}f", name) for _, name, n in p.inputs if p.prog.get(name, None) is not None]
            vao = self.vaos[key] = self.ctx.vertex_array(p.prog, content, index_buffer=ibo, index_element_size=4)
        return vao, count

    def _image(self, src: TextureSource) -> Any:
        tex = self.images.get(src.name)
        if tex is None:
            img = src.image if src.image is not None else procedural(src.name.split(":", 1)[1])
            h, w = img.shape[:2]
            check_device_size(src.name, w, h, int(self.ctx.info["GL_MAX_TEXTURE_SIZE"]), "OpenGL")
            wide = src.bits == 16  # a 16-bit file keeps its precision: RGBA16 unorm
            levels = rgba16_levels(img) if wide else rgba8_levels(img)
            tex = self.ctx.texture((w, h), 4, levels[0].tobytes(), dtype="nu2" if wide else "f1")
            tex.use(location=0)
            internal, kind = (_GL_RGBA16, _GL_UNSIGNED_SHORT) if wide else (_GL_RGBA8, _GL_UNSIGNED_BYTE)
            for k, lvl in enumerate(levels[1:], start=1):
                # glTexImage2D per level: moderngl can only allocate levels by generating them,
                # and llvmpipe's generateMipmap costs ~60 ms a texture; the levels are ours anyway
                lh, lw = lvl.shape[:2]
                self._gl("glTexImage2D", _TEX_IMAGE_2D)(_GL_TEXTURE_2D, k, internal, lw, lh, 0, _GL_RGBA,
                                                      kind, lvl.ctypes.data)
            self.images[src.name] = tex
        return tex

    def _sampler(self, filt: str, wrap: str, mips: bool) -> Any:
        key = (filt, wrap, mips)
        s = self.samplers.get(key)
        if s is None:
            import moderngl

            if filt == "linear":
                f = (moderngl.LINEAR_MIPMAP_LINEAR if mips else moderngl.LINEAR, moderngl.LINEAR)
            else:
                f = (moderngl.NEAREST_MIPMAP_NEAREST if mips else moderngl.NEAREST, moderngl.NEAREST)
            s = self.samplers[key] = self.ctx.sampler(filter=f, repeat_x=wrap == "repeat", repeat_y=wrap == "repeat")
            if wrap == "mirror":
                for pname in (_GL_TEXTURE_WRAP_S, _GL_TEXTURE_WRAP_T):
                    self._sampler_parameteri(s.glo, pname, _GL_MIRRORED_REPEAT)
        return s

    def _sampler_parameteri(self, glo: int, pname: int, value: int) -> None:
        """moderngl has no mirrored-repeat wrap: one raw GL call."""
        self._gl("glSamplerParameteri", _SAMPLER_PARAMETERI)(glo, pname, value)

    def _gl(self, name: str, proto: Any) -> Any:
        fn = self._procs.get(name)
        if fn is None:
            fn = self._procs[name] = gl_proc(name, proto)
        return fn

    # -- drawing

    def draw_frame(self, t: float) -> np.ndarray:
        for plan in plan_frame(self.scene, t, self.size):
            for _ in range(plan.pass_.iterations):
                self._pass(plan)
        raw = self.screen.plain[0].read(components=4, dtype="f1")
        w, h = self.size
        return np.frombuffer(raw, np.uint8).reshape(h, w, 4).copy()

    def profile(self, t: float) -> dict[str, float]:
        """Seconds per pass, and per draw inside each pass ("pass/object"), of one frame. The
        driver finishes every draw before the clock stops, so the sum is slower than
        `frame`, but it says what costs what."""
        import time

        out: dict[str, float] = {}
        with self._using():
            for plan in plan_frame(self.scene, t, self.size):
                start = time.perf_counter()
                for _ in range(plan.pass_.iterations):
                    self._pass(plan, out)
                out[plan.pass_.name] = time.perf_counter() - start
            start = time.perf_counter()
            self.screen.plain[0].read(components=4, dtype="f1")
            out["read back"] = time.perf_counter() - start
        return out

    def read(self, name: str) -> np.ndarray:
        surface = self.targets[name]
        raw = surface.plain[self.pingpong.read(name)].read(components=4, dtype="f4")
        w, h = surface.size
        return np.frombuffer(raw, np.float32).reshape(h, w, 4).copy()

    def _pass(self, plan: PassPlan, timing: dict[str, float] | None = None) -> None:
        name = plan.pass_.target
        surface = self.screen if name == SCREEN else self.targets[name]
        slot = 0 if name == SCREEN else self.pingpong.write(name)
        fbo = surface.begin(slot, plan.pass_.clear)
        for d in plan.draws:
            if timing is None:
                self._draw(d, fbo, plan.pass_.index)
                continue
            import time

            self.ctx.finish()
            start = time.perf_counter()
            self._draw(d, fbo, plan.pass_.index)
            self.ctx.finish()
            key = f"{plan.pass_.name}/{d.obj.name}"
            timing[key] = timing.get(key, 0.0) + time.perf_counter() - start
        surface.end(slot)
        if name != SCREEN:
            self.pingpong.finish(name)

    def _draw(self, d: Draw, fbo: Any, pass_index: int) -> None:
        import moderngl

        use = d.obj.use
        program: ir.Program = use.effect.program
        p = self._program(use)
        for b in program.uniforms:
            data = pack_block(b, d.values[b.name], "std140")
            key = (pass_index, d.obj.index, b.name)
            buf = self.ubos.get(key)
            if buf is None:
                buf = self.ubos[key] = self.ctx.buffer(data)
            else:
                buf.write(data)
            buf.bind_to_uniform_block(b.binding)
        for t in program.textures:
            src = d.textures[t.name]
            if src.kind == "target":
                surface = self.targets[src.name]
                tex, mips = surface.textures[self.pingpong.read(src.name)], surface.mipmaps
            else:
                tex, mips = self._image(src), True
            tex.use(location=t.unit)
            self._sampler(t.filter, t.wrap, mips).use(location=t.unit)
        rs = program.render_state
        flags = moderngl.NOTHING
        if rs.depth_test:
            flags |= moderngl.DEPTH_TEST
        if rs.cull != "none":
            flags |= moderngl.CULL_FACE
            self.ctx.cull_face = rs.cull
        if rs.blend != "opaque":
            flags |= moderngl.BLEND
            self.ctx.blend_func = _BLEND[rs.blend]
        self.ctx.enable_only(flags)
        fbo.depth_mask = rs.depth_write
        vao, count = self._vao(p, d.obj.mesh)
        vao.render(moderngl.TRIANGLES, vertices=count)


# GL enums (moderngl's constants are these numbers)
_ZERO, _ONE, _SRC_ALPHA, _ONE_MINUS_SRC_ALPHA = 0, 1, 0x0302, 0x0303
# (src rgb, dst rgb, src alpha, dst alpha): alpha accumulates as coverage in every mode
_BLEND: dict[str, tuple[int, int, int, int]] = {
    "alpha": (_SRC_ALPHA, _ONE_MINUS_SRC_ALPHA, _ONE, _ONE_MINUS_SRC_ALPHA),
    "additive": (_SRC_ALPHA, _ONE, _ZERO, _ONE),
    "premultiplied": (_ONE, _ONE_MINUS_SRC_ALPHA, _ONE, _ONE_MINUS_SRC_ALPHA),
}
