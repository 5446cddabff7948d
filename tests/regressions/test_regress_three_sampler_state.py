"""issue 22 item 1: the three.js package set no sampler state, so a DataTexture (Nearest, no
mipmaps) gave the CRT 0.452 of error against NumPy. setTexture now applies the effect's
filter/wrap (mipmapped), and drawing checks every texture at bind time."""

from __future__ import annotations

from pkg_helpers import build, node_three


def test_set_texture_applies_filter_and_wrap_and_bind_time_checks_them(tmp_path):
    build(tmp_path, "crt", "parallax")
    got = node_three("""
import * as THREE from 'three';
import * as crt from './crt.three.js';
import * as parallax from './parallax.three.js';
const m = crt.createMaterial();
const t = crt.setTexture(m, 'screen', new THREE.DataTexture(new Float32Array(4), 1, 1));
const p = parallax.createMaterial();
const h = parallax.setTexture(p, 'height_map', new THREE.DataTexture(new Float32Array(4), 1, 1));
const err = (f) => { try { f(); return null; } catch (e) { return e.message; } };
const bare = crt.createMaterial();
const unset = err(() => bare.onBeforeRender());
bare.uniforms.screen.value = new THREE.DataTexture(new Uint8Array(4), 1, 1);  // by hand: Nearest
const byHand = err(() => bare.onBeforeRender());
console.log(JSON.stringify({
  crt: [t.magFilter === THREE.LinearFilter, t.minFilter === THREE.LinearMipmapLinearFilter,
        t.wrapS === THREE.ClampToEdgeWrapping, t.wrapT === THREE.ClampToEdgeWrapping, t.generateMipmaps,
        m.uniforms.screen.value === t],
  parallax: [h.wrapS === THREE.RepeatWrapping, h.wrapT === THREE.RepeatWrapping],
  ok: err(() => m.onBeforeRender()), unset, byHand,
  unknown: err(() => crt.setTexture(m, 'scren', t)),
}));
""", tmp_path)
    assert got["crt"] == [True] * 6
    assert got["parallax"] == [True, True]
    assert got["ok"] is None
    assert got["unset"] == "crt: texture screen is not set (use setTexture(material, 'screen', texture))"
    assert got["byHand"].startswith("crt: texture screen has magFilter")
    assert got["unknown"] == "crt: no texture scren (textures: screen)"
