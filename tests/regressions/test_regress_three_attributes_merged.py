"""issue 22 item 3: ATTRIBUTES(opts) merged every vertex entry's attributes (the CRT's quad `pos`
with the monitor's mesh fields); they are now given per vertex entry."""

from __future__ import annotations

from pkg_helpers import build, node_three


def test_attributes_are_per_vertex_entry(tmp_path):
    build(tmp_path, "crt")
    got = node_three("""
import * as crt from './crt.three.js';
console.log(JSON.stringify({ all: crt.ATTRIBUTES(),
  chosen: crt.createMaterial({}, { vertex: 'monitor_vs' }).userData.attributes }));
""", tmp_path)
    assert got["all"] == {"fullscreen_vs": {"pos": "vec2"},
                          "monitor_vs": {"position": "vec3", "normal": "vec3", "uv": "vec2"}}
    assert got["chosen"] == got["all"]["monitor_vs"]
