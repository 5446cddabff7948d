// Test-only glue for tests/browser/test_packages_browser.py: builds the inputs (geometry,
// textures with their mip chains, render targets), calls the docs' drawThree / drawWebGPU
// (copied from docs/variants.md as written, into draw-three.js / draw-webgpu.js) and reads the
// frame back as float32 RGBA, row 0 at the bottom (GL's and, with the WGSL y flip, WebGPU's).
import * as THREE from 'three';
import { drawThree } from './draw-three.js';
import { drawWebGPU } from './draw-webgpu.js';

const b64 = (s) => Float32Array.from(new Float32Array(Uint8Array.from(atob(s), (c) => c.charCodeAt(0)).buffer));
const u32 = (s) => new Uint32Array(Uint8Array.from(atob(s), (c) => c.charCodeAt(0)).buffer);
function toB64(f32) {
  const bytes = new Uint8Array(f32.buffer, f32.byteOffset, f32.byteLength);
  let s = '';
  for (let i = 0; i < bytes.length; i += 0x8000) s += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
  return btoa(s);
}

let renderer = null;
function threeRenderer() {
  if (renderer === null) {
    renderer = new THREE.WebGLRenderer({ canvas: document.getElementById('three'), antialias: false });
    renderer.setPixelRatio(1);
    // a shader that ANGLE rejects must fail the test, not just log
    renderer.debug.onShaderError = (gl, program, vs, fs) => {
      throw new Error(`ANGLE: ${gl.getShaderInfoLog(vs)} ${gl.getShaderInfoLog(fs)} ${gl.getProgramInfoLog(program)}`);
    };
  }
  return renderer;
}

function threeTexture(t) {
  const [w, h] = t.size;
  const levels = t.levels.map(b64);
  const tex = new THREE.DataTexture(levels[0], w, h, THREE.RGBAFormat, THREE.FloatType);
  // the same box-filtered chain NumPy samples (shaderkit.runtime.textures.mip_chain)
  tex.mipmaps = levels.map((data, i) => ({ data, width: Math.max(1, w >> i), height: Math.max(1, h >> i) }));
  tex.needsUpdate = true;
  return tex;
}

export async function runThree(c) {
  const pkg = await import(`./pkg/${c.effect}.three.js`);
  const r = threeRenderer();
  const [w, h] = c.size;
  r.setSize(w, h, false);
  const target = new THREE.WebGLRenderTarget(w, h, { type: THREE.FloatType, depthBuffer: true });
  const geometry = new THREE.BufferGeometry();
  for (const [name, [data, k]] of Object.entries(c.attributes)) {
    geometry.setAttribute(name, new THREE.BufferAttribute(b64(data), k));
  }
  geometry.setIndex(new THREE.BufferAttribute(u32(c.indices), 1));
  const textures = {};
  for (const [name, t] of Object.entries(c.textures)) textures[name] = threeTexture(t);
  r.setRenderTarget(target);
  r.setClearColor(0x000000, 0);
  r.clear();
  try {
    drawThree(pkg, r, { options: c.options, entries: c.entries, geometry, textures, uniforms: c.uniforms });
    const out = new Float32Array(w * h * 4);
    r.readRenderTargetPixels(target, 0, 0, w, h, out);
    return toB64(out);
  } finally {
    r.setRenderTarget(null);
    target.dispose();
    geometry.dispose();
    for (const t of Object.values(textures)) t.dispose();
  }
}

let gpu = null;
async function webgpuDevice() {
  if (gpu === null) {
    const adapter = await navigator.gpu.requestAdapter();
    if (adapter === null) throw new Error('no WebGPU adapter');
    const want = ['float32-filterable', 'float32-blendable'].filter((f) => adapter.features.has(f));
    const device = await adapter.requestDevice({ requiredFeatures: want });
    const info = adapter.info ?? {};
    gpu = { device, features: want, adapter: `${info.vendor} ${info.architecture} ${info.description}` };
  }
  return gpu;
}

export async function webgpuInfo() {
  const g = await webgpuDevice();
  return { features: g.features, adapter: g.adapter };
}

export async function runWebGPU(c) {
  const pkg = await import(`./pkg/${c.effect}.webgpu.js`);
  const { device } = await webgpuDevice();
  const [w, h] = c.size;
  const format = 'rgba32float';
  device.pushErrorScope('validation');
  const target = device.createTexture({ size: [w, h], format,
                                        usage: GPUTextureUsage.RENDER_ATTACHMENT | GPUTextureUsage.COPY_SRC });
  const textures = {};
  for (const [name, t] of Object.entries(c.textures)) {
    const [tw, th] = t.size;
    const tex = device.createTexture({ size: [tw, th], format: 'rgba32float', mipLevelCount: t.levels.length,
                                       usage: GPUTextureUsage.TEXTURE_BINDING | GPUTextureUsage.COPY_DST });
    t.levels.forEach((data, i) => {
      const lw = Math.max(1, tw >> i), lh = Math.max(1, th >> i);
      device.queue.writeTexture({ texture: tex, mipLevel: i }, b64(data), { bytesPerRow: lw * 16 }, [lw, lh]);
    });
    textures[name] = tex;
  }
  const attributes = {};
  for (const [name, [data]] of Object.entries(c.attributes)) attributes[name] = b64(data);
  try {
    drawWebGPU(pkg, device, target.createView(), { options: c.options, entries: c.entries, format, size: [w, h],
                                                   attributes, indices: u32(c.indices), textures,
                                                   uniforms: c.uniforms });
  } finally {
    const err = await device.popErrorScope();
    if (err) throw new Error(`WebGPU: ${err.message}`);
  }
  const bytesPerRow = Math.ceil((w * 16) / 256) * 256;
  const read = device.createBuffer({ size: bytesPerRow * h, usage: GPUBufferUsage.COPY_DST | GPUBufferUsage.MAP_READ });
  const enc = device.createCommandEncoder();
  enc.copyTextureToBuffer({ texture: target }, { buffer: read, bytesPerRow }, [w, h]);
  device.queue.submit([enc.finish()]);
  await read.mapAsync(GPUMapMode.READ);
  const rows = new Float32Array(read.getMappedRange());
  const out = new Float32Array(w * h * 4);
  for (let y = 0; y < h; y++) out.set(rows.subarray((y * bytesPerRow) / 4, (y * bytesPerRow) / 4 + w * 4), y * w * 4);
  read.unmap();
  read.destroy();
  target.destroy();
  for (const t of Object.values(textures)) t.destroy();
  return toB64(out);
}

// Misuse, for the documented errors: returns the message thrown (or null).
export async function misuse(kind, c) {
  try {
    if (kind === 'three') await runThree(c);
    else await runWebGPU(c);
    return null;
  } catch (e) {
    return String(e.message ?? e);
  }
}
