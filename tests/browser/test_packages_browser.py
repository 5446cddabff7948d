"""The engine packages in a real browser (issue 22): headless Debian Chromium through Playwright.

For every library effect that packages (a vertex and a fragment entry) and every variant, the
three.js package driven by docs/variants.md's `drawThree` and the WebGPU package by its
`drawWebGPU` — both blocks copied out of the docs as written, so the docs cannot drift — render a
frame that must agree with NumPy within the crossval tolerances, at the default uniforms and at
another set. The NumPy reference is the effect's vertex entry (`Effect.run(backend="numpy")`) on
the same geometry, rasterised here (perspective-correct, depth-tested, culled like the
RenderState), then its fragment entry on the covered pixels, blended like the RenderState.
Pixels on or next to a silhouette (coverage and derivative quads differ there) are left out.

One browser and one page per session; three.js comes from the npm registry (tests/browser/
package.json, installed by scripts/setup.sh with `npm ci`).
"""

from __future__ import annotations

import base64
import functools
import http.server
import os
import re
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import missing

import shaderkit
from shaderkit.crossval import TOLERANCES, Tolerance, family_of, procedural_texture
from shaderkit.meshes import uv_sphere
from shaderkit.render.transforms import look_at, perspective, trs
from shaderkit.runtime.textures import mip_chain

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
DOCS = ROOT / "docs" / "variants.md"
CHROMIUM = os.environ.get("SHADERKIT_CHROMIUM", "/usr/bin/chromium")
SIZE = 64
SUBPIXEL = 16
# SwiftShader filters textures and picks LODs like hardware (coarser than llvmpipe): the crossval
# tolerances scaled as docs/runtime.md says for such drivers (`--tolerance-scale 4`)
TOLERANCE_SCALE = 4.0
# Unlike crossval, whose inputs are bit-identical on every backend, the fragment inputs here come
# from two rasterisers' interpolation: where an effect is discontinuous in them (parallax's layer
# search, a shadow step) a pixel may take the other side. At most this fraction of the compared
# pixels may have a channel outside the tolerance (seen: at most 4 of 1915, only parallax with
# METHOD=1, whose linear search has no refinement step to make it continuous).
OUTLIERS = 5e-3
LAUNCH_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
               "--disable-background-networking", "--disable-component-update", "--disable-sync",
               "--enable-unsafe-webgpu", "--enable-features=Vulkan", "--use-angle=swiftshader",
               "--use-webgpu-adapter=swiftshader"]

# library effects with a vertex and a fragment entry (lighting.py and noise.py are fragment-only
# function libraries: the packagers refuse them, see test_fragment_only_effects_are_refused)
EFFECTS = ["common", "crt", "fade", "jelly", "jelly_shell", "melt", "outline", "parallax", "standard", "toon"]


def docs_block(name: str) -> str:
    """The ```js block of docs/variants.md whose first line is `// file: NAME`, as written."""
    for block in re.findall(r"```js\n(.*?)```", DOCS.read_text(), re.S):
        if block.startswith(f"// file: {name}\n"):
            return block
    raise AssertionError(f"docs/variants.md has no ```js block starting `// file: {name}`")


# ---- session fixtures: packages, server, browser ----------------------------------------------


@pytest.fixture(scope="session")
def site(tmp_path_factory) -> Path:
    three = HERE / "node_modules" / "three" / "build" / "three.module.js"
    if not three.exists():
        missing("three.js is not installed in tests/browser/node_modules (scripts/setup.sh runs npm ci there)")
    root = tmp_path_factory.mktemp("site")
    t0 = time.perf_counter()
    # the packages exactly as a user makes them (no --target: --package builds what it needs)
    cmd = [sys.executable, "-m", "shaderkit", "variants", *(f"library/{e}.py" for e in EFFECTS),
           "--package", "threejs,webgpu", "-o", str(root / "pkg"), "--no-cache", "--no-validate", "--json"]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr + proc.stdout
    print(f"\npackaged {len(EFFECTS)} effects in {time.perf_counter() - t0:.1f} s")
    (root / "node_modules").symlink_to(HERE / "node_modules")
    for f in ("index.html", "harness.js"):
        shutil.copy(HERE / f, root / f)
    for f in ("draw-three.js", "draw-webgpu.js"):
        (root / f).write_text(docs_block(f))
    return root


@pytest.fixture(scope="session")
def server(site):
    handler = functools.partial(_QuietHandler, directory=str(site))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}"
    httpd.shutdown()
    httpd.server_close()


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    extensions_map = {**http.server.SimpleHTTPRequestHandler.extensions_map, ".js": "text/javascript"}

    def log_message(self, format: str, *args: Any) -> None:
        pass


@pytest.fixture(scope="session")
def browser():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        missing("playwright is not installed (pip install -e '.[test]')")
    if not os.path.exists(CHROMIUM):
        missing(f"{CHROMIUM} is not installed (scripts/setup.sh: apt-get install chromium)")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=LAUNCH_ARGS)
        yield b
        b.close()


@pytest.fixture(scope="session")
def page(browser, server):
    pg = browser.new_page()
    errors: list[str] = []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    pg.goto(f"{server}/index.html")
    pg.wait_for_function("window.harnessReady === true", timeout=30_000)
    assert not errors, errors
    return pg


# ---- inputs and the NumPy reference -----------------------------------------------------------


def _b64(a: np.ndarray, dtype: Any = np.float32) -> str:
    return base64.b64encode(np.ascontiguousarray(a, dtype).tobytes()).decode()


def _quad() -> dict[str, np.ndarray]:
    return {"pos": np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], np.float32),
            "indices": np.array([0, 1, 2, 0, 2, 3], np.uint32)}


def _camera(alt: bool) -> dict[str, np.ndarray]:
    eye = np.array([0.4, 1.2, 3.2]) if not alt else np.array([-1.0, 0.6, 3.0])
    model = trs([0, 0, 0], [20, 35, 0] if not alt else [-15, 110, 10], [1.1, 1.1, 1.1])
    return {"model": model, "view": look_at(eye, [0, 0, 0], [0, 1, 0]),
            "proj": perspective(45.0, 1.0, 0.5, 20.0), "camera_pos": eye}


def _perturb(value: Any, t: str) -> Any:
    """Another set of uniforms: every float scalar/vector field moved off its default."""
    if t == "float":
        return float(value) * 1.15 + 0.05
    if t in ("vec2", "vec3", "vec4"):
        return [float(x) * 0.85 + 0.05 * (i + 1) for i, x in enumerate(value)]
    return None


def uniform_sets(refl: dict, alt: bool) -> dict[str, dict[str, Any]]:
    """Block -> field -> value (math matrices m[row, col]) for one of the two sets."""
    cam = _camera(alt)
    out: dict[str, dict[str, Any]] = {}
    for b in refl["uniform_blocks"]:
        fields: dict[str, Any] = {}
        for f in b["fields"]:
            if f["name"] in cam and f["type"] in ("mat4", "vec3"):
                fields[f["name"]] = cam[f["name"]]
            elif f["name"] == "time":
                fields[f["name"]] = 0.7 if alt else 0.0
            elif alt:
                v = _perturb(f["default"], f["type"])
                if v is not None:
                    fields[f["name"]] = v
        out[b["name"]] = fields
    return out


def _js_uniforms(sets: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Matrices flat column-major (THREE.Matrix*.fromArray, packUniforms), vectors as lists."""
    out: dict[str, dict[str, Any]] = {}
    for block, fields in sets.items():
        out[block] = {}
        for k, v in fields.items():
            a = np.asarray(v, np.float64)
            out[block][k] = [float(x) for x in a.T.reshape(-1)] if a.ndim == 2 else (
                [float(x) for x in a] if a.ndim == 1 else float(a))
    return out


def _screen(clip: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    ndc = clip[:, :3] / clip[:, 3:4]
    sx, sy = (ndc[:, 0] * 0.5 + 0.5) * size, (ndc[:, 1] * 0.5 + 0.5) * size
    # rasterisers snap window positions to a subpixel grid (SwiftShader: 1/16 pixel)
    return np.round(sx * SUBPIXEL) / SUBPIXEL, np.round(sy * SUBPIXEL) / SUBPIXEL, ndc[:, 2]


def rasterize(clip: np.ndarray, tris: np.ndarray, cull: str, size: int) -> np.ndarray:
    """The triangle drawn at each pixel centre (-1: none), depth-tested (less) and culled like
    the RenderState (counter-clockwise front faces); row 0 is the bottom row (GL's window y),
    as both browser paths read back."""
    h = w = size
    sx, sy, sz = _screen(clip, size)
    ys, xs = np.mgrid[0:h, 0:w] + 0.5
    owner = np.full((h, w), -1, np.int64)
    depth = np.full((h, w), np.inf)
    for t, (i0, i1, i2) in enumerate(tris):
        if (clip[[i0, i1, i2], 3] <= 0).any():
            continue  # behind the eye: no camera here does that
        x0, x1, x2, y0, y1, y2 = sx[i0], sx[i1], sx[i2], sy[i0], sy[i1], sy[i2]
        area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
        if area == 0 or (cull == "back" and area < 0) or (cull == "front" and area > 0):
            continue
        lo_x, hi_x = int(max(0, np.floor(min(x0, x1, x2)))), int(min(w, np.ceil(max(x0, x1, x2))))
        lo_y, hi_y = int(max(0, np.floor(min(y0, y1, y2)))), int(min(h, np.ceil(max(y0, y1, y2))))
        if lo_x >= hi_x or lo_y >= hi_y:
            continue
        px, py = xs[lo_y:hi_y, lo_x:hi_x], ys[lo_y:hi_y, lo_x:hi_x]
        l0 = ((x1 - px) * (y2 - py) - (x2 - px) * (y1 - py)) / area
        l1 = ((x2 - px) * (y0 - py) - (x0 - px) * (y2 - py)) / area
        l2 = 1.0 - l0 - l1
        z = l0 * sz[i0] + l1 * sz[i1] + l2 * sz[i2]
        closer = (l0 >= 0) & (l1 >= 0) & (l2 >= 0) & (z < depth[lo_y:hi_y, lo_x:hi_x])
        depth[lo_y:hi_y, lo_x:hi_x][closer] = z[closer]
        owner[lo_y:hi_y, lo_x:hi_x][closer] = t
    return owner


def barycentrics(clip: np.ndarray, tri: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Perspective-correct barycentrics (H, W, 3), window z and 1/w at every pixel centre of the
    plane of triangle `tri[y, x]` (vertex ids (H, W, 3)), extrapolated outside it as GPUs do for
    a quad's helper pixels."""
    sx, sy, sz = _screen(clip, size)
    ys, xs = np.mgrid[0:size, 0:size] + 0.5
    x0, x1, x2 = (sx[tri[..., i]] for i in range(3))
    y0, y1, y2 = (sy[tri[..., i]] for i in range(3))
    area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
    area = np.where(area == 0, 1.0, area)
    l0 = ((x1 - xs) * (y2 - ys) - (x2 - xs) * (y1 - ys)) / area
    l1 = ((x2 - xs) * (y0 - ys) - (x0 - xs) * (y2 - ys)) / area
    l2 = 1.0 - l0 - l1
    z = l0 * sz[tri[..., 0]] + l1 * sz[tri[..., 1]] + l2 * sz[tri[..., 2]]
    iw = 1.0 / clip[:, 3][tri]
    p = np.stack([l0, l1, l2], -1) * iw
    inv_w = p.sum(-1)
    return p / inv_w[..., None], z * 0.5 + 0.5, inv_w


def _erode(mask: np.ndarray, n: int) -> np.ndarray:
    m = mask.copy()
    for _ in range(n):
        p = np.pad(m, 1, constant_values=False)
        m = m & p[:-2, 1:-1] & p[2:, 1:-1] & p[1:-1, :-2] & p[1:-1, 2:]
        m = m & p[:-2, :-2] & p[:-2, 2:] & p[2:, :-2] & p[2:, 2:]
    return m


class Case:
    """One draw: effect, variant, entries, inputs; `reference()` is NumPy's frame."""

    def __init__(self, effect: shaderkit.Effect, options: dict, vertex: str, fragment: str, alt: bool):
        self.effect, self.options, self.vertex, self.fragment, self.alt = effect, options, vertex, fragment, alt
        refl = effect.reflection
        ep = {e["name"]: e for e in refl["entry_points"]}
        self.attr_types = {a["name"]: a["type"] for a in ep[vertex]["inputs"] if "builtin" not in a}
        if set(self.attr_types) == {"pos"}:
            geo = _quad()
        else:
            geo = uv_sphere(16, 32)
        self.attributes = {n: geo[n] for n in self.attr_types}
        self.indices = geo["indices"]
        self.uniforms = uniform_sets(refl, alt)
        self.textures = {t["name"]: procedural_texture(t["name"]) for t in refl["textures"]}
        self.state = refl["render_state"]

    def to_js(self) -> dict[str, Any]:
        return {"effect": self.effect.name, "options": {k: _jsval(v) for k, v in self.options.items()},
                "entries": {"vertex": self.vertex, "fragment": self.fragment}, "size": [SIZE, SIZE],
                "attributes": {n: [_b64(a), a.shape[1]] for n, a in self.attributes.items()},
                "indices": _b64(self.indices, np.uint32),
                "textures": {n: {"size": [t.shape[1], t.shape[0]], "levels": [_b64(lv) for lv in mip_chain(t)]}
                             for n, t in self.textures.items()},
                "uniforms": _js_uniforms(self.uniforms)}

    def tolerance(self) -> Tolerance:
        order = list(TOLERANCES)
        fams = [family_of(self.effect.program, self.vertex), family_of(self.effect.program, self.fragment)]
        return max(fams, key=lambda t: order.index(t.family)).scaled(TOLERANCE_SCALE)

    def reference(self) -> tuple[np.ndarray, np.ndarray]:
        """(NumPy's RGBA frame (H, W, 4), the mask of pixels to compare)."""
        eps = {e["name"]: e for e in self.effect.reflection["entry_points"]}

        def reads(entry: str) -> dict[str, Any]:
            return {b: self.uniforms[b] for b in eps[entry]["uniform_blocks"]}

        def textures(entry: str) -> dict[str, np.ndarray]:
            return {t: self.textures[t] for t in eps[entry]["textures"]}

        vs = self.effect.run(self.vertex, inputs=self.attributes, uniforms=reads(self.vertex),
                             textures=textures(self.vertex))
        clip = np.asarray(vs["position"], np.float64)
        tris = self.indices.reshape(-1, 3)
        owner = rasterize(clip, tris, self.state["cull"], SIZE)
        covered = owner >= 0
        ep = next(e for e in self.effect.reflection["entry_points"] if e["name"] == self.fragment)
        ys, xs = np.mgrid[0:SIZE, 0:SIZE] + 0.5
        # the fragment entry once per position in the 2x2 quad: each pass fills every quad from the
        # plane of the triangle at that position (a GPU's helper pixels), so derivatives match
        color = np.zeros((SIZE, SIZE, 4), np.float32)
        discarded = np.zeros((SIZE, SIZE), bool)
        for dy in (0, 1):
            for dx in (0, 1):
                own = np.repeat(np.repeat(owner[dy::2, dx::2], 2, 0), 2, 1)[:SIZE, :SIZE]
                tri = tris[np.maximum(own, 0)]
                bary, z, inv_w = barycentrics(clip, tri, SIZE)
                fs_inputs: dict[str, np.ndarray] = {}
                for f in ep["inputs"]:
                    if "builtin" not in f:
                        vals = np.asarray(vs[f["name"]], np.float64)  # (N, k)
                        fs_inputs[f["name"]] = np.einsum("hwi,hwik->hwk", bary, vals[tri]).astype(np.float32)
                fs_inputs["position"] = np.stack([xs, ys, z, inv_w], -1).astype(np.float32)
                out = self.effect.run(self.fragment, inputs=fs_inputs, uniforms=reads(self.fragment),
                                      textures=textures(self.fragment))
                color[dy::2, dx::2] = np.asarray(out["color"], np.float32)[dy::2, dx::2]
                if "discarded" in out:
                    discarded[dy::2, dx::2] = np.asarray(out["discarded"])[dy::2, dx::2]
        keep = covered & ~discarded
        blend = self.state["blend"]
        if blend == "alpha":
            a = color[..., 3:4]
            color = np.concatenate([color[..., :3] * a, a], -1)  # over a cleared (0, 0, 0, 0) target
        elif blend != "opaque":
            raise AssertionError(f"no reference for blend {blend}")
        frame = np.where(keep[..., None], color, 0.0).astype(np.float32)
        return frame, _erode(covered, 1) & keep


def _jsval(v: Any) -> Any:
    return v.item() if isinstance(v, np.generic) else v


def _decode(s: str) -> np.ndarray:
    return np.frombuffer(base64.b64decode(s), np.float32).reshape(SIZE, SIZE, 4)


_REFERENCES: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}


def check(case: Case, got: np.ndarray, backend: str) -> dict[str, Any]:
    key = (case.effect.name, tuple(sorted(case.options.items())), case.vertex, case.fragment, case.alt)
    if key not in _REFERENCES:  # both packages compare with the same NumPy frame
        _REFERENCES[key] = case.reference()
    ref, mask = _REFERENCES[key]
    tol = case.tolerance()
    assert mask.sum() > SIZE * SIZE // 10, f"{case.effect.name}: the draw covers too few pixels to compare"
    a, e = got[mask], ref[mask]
    ok = tol.ok(a, e).all(-1)  # per pixel
    err = np.abs(a.astype(np.float64) - e)
    where = f"{backend} {case.effect.name}[{case.options}] {case.vertex}/{case.fragment} " \
            f"{'alt' if case.alt else 'default'} uniforms"
    assert np.isfinite(a).all(), f"{where}: NaN/Inf in the frame"
    assert ok.mean() >= 1.0 - OUTLIERS, (f"{where}: {int((~ok).sum())} of {ok.size} pixels outside {tol.family} "
                                f"(max {err.max():.3g})")
    return {"effect": case.effect.name, "max_abs": float(err.max()), "p99": float(np.percentile(err, 99)),
            "outside": int((~ok).sum())}


# ---- the cases ---------------------------------------------------------------------------------


def _cases() -> list[tuple[str, dict, str, str]]:
    """(effect, options, vertex entry, fragment entry) for every variant of every effect: the
    default entries (the first of each stage, as the packages pick) and, for the CRT, its monitor."""
    from shaderkit.variants.space import space_of

    out = []
    for name in EFFECTS:
        src = ROOT / "library" / f"{name}.py"
        base = shaderkit.load(src)
        space = space_of(base.modules)
        for opts in space.enumerate():
            eps = base.reflection["entry_points"]
            vs = [e["name"] for e in eps if e["stage"] == "vertex"]
            fs = [e["name"] for e in eps if e["stage"] == "fragment"]
            out.append((name, dict(opts), vs[0], fs[0]))
            if name == "crt":
                out.append((name, dict(opts), "monitor_vs", fs[0]))
    return out


@functools.cache
def _effect(name: str, key: tuple) -> shaderkit.Effect:
    return shaderkit.load(ROOT / "library" / f"{name}.py", options=dict(key))


CASES = None


def _all_cases() -> list[tuple[str, dict, str, str]]:
    global CASES
    if CASES is None:
        CASES = _cases()
    return CASES


def _ids() -> list[str]:
    return [f"{n}[{','.join(f'{k}={v}' for k, v in o.items())}]-{v}" for n, o, v, _ in _all_cases()]


@pytest.mark.parametrize("backend", ["three", "webgpu"])
@pytest.mark.parametrize("alt", [False, True], ids=["defaults", "other-uniforms"])
def test_every_library_variant_renders_like_numpy(page, backend, alt):
    """Every variant of every packaged library effect, one page, both packages, two uniform sets."""
    t0 = time.perf_counter()
    results = []
    failures = []
    for name, opts, vs, fs in _all_cases():
        case = Case(_effect(name, tuple(sorted(opts.items()))), opts, vs, fs, alt)
        fn = "runThree" if backend == "three" else "runWebGPU"
        got = _decode(page.evaluate(f"(c) => window.harness.{fn}(c)", case.to_js()))
        try:
            results.append(check(case, got, backend))
        except AssertionError as e:  # report every failing variant, not only the first
            failures.append(str(e).split("\n")[0])
    assert not failures, "\n".join(failures)
    print(f"\n{backend} {'alt' if alt else 'default'}: {len(results)} draws in {time.perf_counter() - t0:.1f} s")
    for name in EFFECTS:
        rs = [r for r in results if r["effect"] == name]
        print(f"  {name:<12} {len(rs):>2} draws  max {max(r['max_abs'] for r in rs):.2g}  "
              f"p99 {max(r['p99'] for r in rs):.2g}  pixels outside {sum(r['outside'] for r in rs)}")


@pytest.mark.parametrize("backend", ["three", "webgpu"])
def test_the_docs_examples_render_crt_parallax_and_jelly(page, backend):
    """issue 22's "done when": the docs' blocks, as written, draw these three equal to NumPy."""
    for name in ("crt", "parallax", "jelly"):
        eff = _effect(name, ())
        eps = eff.reflection["entry_points"]
        vs = next(e["name"] for e in eps if e["stage"] == "vertex")
        fs = next(e["name"] for e in eps if e["stage"] == "fragment")
        case = Case(eff, {}, vs, fs, False)
        fn = "runThree" if backend == "three" else "runWebGPU"
        got = _decode(page.evaluate(f"(c) => window.harness.{fn}(c)", case.to_js()))
        check(case, got, backend)


@pytest.mark.parametrize("backend", ["three", "webgpu"])
def test_a_wrong_entry_name_gets_the_documented_error(page, backend):
    case = Case(_effect("crt", ()), {}, "fullscreen_vs", "crt_fs", False).to_js()
    case["entries"] = {"vertex": "monitor", "fragment": "crt_fs"}
    msg = page.evaluate(f"(c) => window.harness.misuse('{backend}', c)", case)
    assert msg == "crt: no vertex entry point monitor (entry points: fullscreen_vs, monitor_vs)"


@pytest.mark.parametrize("backend", ["three", "webgpu"])
def test_a_missing_texture_gets_the_documented_error(page, backend):
    case = Case(_effect("crt", ()), {}, "fullscreen_vs", "crt_fs", False).to_js()
    case["textures"] = {}
    msg = page.evaluate(f"(c) => window.harness.misuse('{backend}', c)", case)
    expected = ("crt: texture screen is not set (use setTexture(material, 'screen', texture))"
                if backend == "three" else "crt: texture screen is not given (textures: screen)")
    assert msg == expected


def test_a_texture_with_three_default_sampler_state_is_refused_at_bind_time(page):
    """A DataTexture bound by hand (Nearest, no setTexture) is what gave the CRT 0.452 of error."""
    msg = page.evaluate("""async () => {
      const THREE = await import('three');
      const pkg = await import('./pkg/crt.three.js');
      const m = pkg.createMaterial();
      m.uniforms.screen.value = new THREE.DataTexture(new Uint8Array(4), 1, 1);
      try { m.onBeforeRender(); return null; } catch (e) { return e.message; }
    }""")
    assert msg is not None and msg.startswith("crt: texture screen has magFilter")
    assert "filter=\"linear\", wrap=\"clamp\"" in msg


def test_the_webgpu_adapter_is_swiftshader(page):
    info = page.evaluate("() => window.harness.webgpuInfo()")
    print(f"\nWebGPU adapter: {info['adapter']}; features {info['features']}")
    assert "float32-filterable" in info["features"]
