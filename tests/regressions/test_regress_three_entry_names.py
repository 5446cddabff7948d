"""issue 22 item 2: createMaterial's `{vertex, fragment}` took entry names without saying so,
defaulted silently to the first of each, and an unknown name was not refused with the list."""

from __future__ import annotations

from pkg_helpers import build, node_three


def test_entries_are_names_default_first_and_unknown_ones_are_refused(tmp_path):
    build(tmp_path, "crt")
    got = node_three("""
import * as crt from './crt.three.js';
const err = (f) => { try { f(); return null; } catch (e) { return e.message; } };
const d = crt.createMaterial();
const m = crt.createMaterial({}, { vertex: 'monitor_vs' });
console.log(JSON.stringify({
  defaults: d.userData.entries, chosen: m.userData.entries,
  differ: d.vertexShader !== m.vertexShader,
  unknown: err(() => crt.createMaterial({}, { vertex: 'monitor' })),
  badFragment: err(() => crt.createMaterial({}, { fragment: 'crt' })),
  badKey: err(() => crt.createMaterial({}, { vertx: 'monitor_vs' })),
}));
""", tmp_path)
    assert got["defaults"] == {"vertex": "fullscreen_vs", "fragment": "crt_fs"}
    assert got["chosen"] == {"vertex": "monitor_vs", "fragment": "crt_fs"} and got["differ"]
    assert got["unknown"] == "crt: no vertex entry point monitor (entry points: fullscreen_vs, monitor_vs)"
    assert got["badFragment"] == "crt: no fragment entry point crt (entry points: crt_fs)"
    assert got["badKey"] == "crt: createMaterial entries take vertex and fragment, not vertx"
