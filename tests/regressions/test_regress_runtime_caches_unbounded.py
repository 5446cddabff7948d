"""Regression: the GL and WebGPU runtimes keep every program and every target size forever.

Found by: issue 19 item 15 (+0.8-1.1 MB per distinct size, 1.1-1.6 MB per program even after
its Effect is dropped).
Bug: programs, pipelines and modules were cached by text for the life of the process, render
targets, input textures and transform-feedback buffers by size, with no bound and no release.
What must hold (counted with the runtime's own bookkeeping, and with the drivers' objects:
`glIs*` on the GL thread, `wgpu.diagnostics.object_counts` for wgpu):
- runs at many distinct sizes keep the cache within its byte limit, and the targets that
  were let go are gone from the driver;
- an Effect's programs (GL) and modules / pipelines (WebGPU) are released when the Effect is
  garbage-collected; another live Effect's are kept.
"""

from __future__ import annotations

import gc
import os

import pytest
from conftest import missing

from shaderkit.validate import naga

if not os.environ.get("SHADERKIT_WGPU_BACKENDS"):
    naga.configure_backends(["Vulkan"])

SIZES = [(32 + 16 * i, 34 + 16 * i) for i in range(12)]  # up to 208 x 210: far over the limit in all


def _runtime(name: str):
    from shaderkit.runtime import gl, webgpu

    mod = gl if name == "gl" else webgpu
    reason = mod.unavailable_reason()
    if reason is not None:
        missing(f"no {name}: {reason}")
    return mod


@pytest.fixture
def limit(request):
    """A small cache limit for the test, the old one restored after."""
    mod = _runtime(request.param)
    old = mod.set_cache_limit(4_000_000)  # two programs (1.5 MB each) and some targets
    yield mod
    mod.set_cache_limit(old)


@pytest.mark.parametrize("limit", ["gl", "webgpu"], indirect=True)
def test_distinct_sizes_stay_within_the_limit(limit) -> None:
    from test_runtime_gl import fragment_inputs, probe, textures_of

    mod = limit
    run = getattr(mod, "run_gl", None) or mod.run_webgpu
    e = probe()
    tex = textures_of(e, "fs")
    first_target = None
    for h, w in SIZES:
        run(e, "fs", fragment_inputs(h, w), textures=tex)
        stats = mod.cache_stats()
        assert stats["bytes"] <= stats["limit"], stats
        if first_target is None and mod.__name__.endswith(".gl"):
            first_target = mod._GL.cache.values("target")[0][0].glo
    assert stats["target"] < len(SIZES) // 2, stats  # old sizes were let go
    if first_target is not None:
        assert not mod._gl_object_exists("framebuffer", first_target)


def test_gl_programs_are_released_with_their_effect() -> None:
    from test_runtime_gl import fragment_inputs, probe, textures_of, vertex_inputs

    gl = _runtime("gl")
    keep, drop = probe(), probe()
    gl.run_gl(keep, "deriv", fragment_inputs(8, 8), textures=textures_of(keep, "deriv"))
    gc.collect()  # Effects earlier tests left in reference cycles go now, not in the middle of the count
    before = gl.cache_stats()
    gl.run_gl(drop, "fs", fragment_inputs(8, 8), textures=textures_of(drop, "fs"))
    gl.run_gl(drop, "vs", vertex_inputs(20))
    grown = gl.cache_stats()
    assert grown["program"] == before["program"] + 2 and grown["effects"] == before["effects"] + 1
    names = [p.prog.glo for p in gl._GL.cache.values("program")][-2:]
    assert all(gl._gl_object_exists("program", g) for g in names)
    del drop
    gc.collect()
    after = gl.cache_stats()
    assert after["program"] == before["program"] and after["effects"] == before["effects"], after
    assert after["emitted"] == before["emitted"]
    # the driver's objects: a program still bound is only flagged for deletion, so draw another
    gl.run_gl(keep, "deriv", fragment_inputs(8, 8), textures=textures_of(keep, "deriv"))
    assert not any(gl._gl_object_exists("program", g) for g in names)
    assert gl.cache_stats()["program"] == before["program"]  # the live Effect's program was kept


def test_webgpu_pipelines_are_released_with_their_effect() -> None:
    import wgpu
    from test_runtime_gl import fragment_inputs, probe, textures_of, vertex_inputs

    wg = _runtime("webgpu")

    def objects() -> dict[str, int]:
        gc.collect()
        wg.cache_stats()  # a call: anything queued for release is released
        return {k: v["count"] for k, v in wgpu.diagnostics.object_counts.get_dict().items()}

    keep, drop = probe(), probe()
    wg.run_webgpu(keep, "deriv", fragment_inputs(8, 8), textures=textures_of(keep, "deriv"))
    before, counted = wg.cache_stats(), objects()
    wg.run_webgpu(drop, "fs", fragment_inputs(8, 8), textures=textures_of(drop, "fs"))
    wg.run_webgpu(drop, "vs", vertex_inputs(20))
    grown = objects()
    assert grown["RenderPipeline"] == counted["RenderPipeline"] + 1
    assert grown["ComputePipeline"] == counted["ComputePipeline"] + 1
    assert grown["ShaderModule"] == counted["ShaderModule"] + 2
    del drop
    after = objects()
    for kind in ("RenderPipeline", "ComputePipeline", "ShaderModule"):
        assert after[kind] == counted[kind], (kind, after, counted)
    stats = wg.cache_stats()
    assert (stats["pipeline"], stats["module"], stats["effects"]) == (before["pipeline"], before["module"],
                                                                      before["effects"])
