"""Regression: `shaderkit variants` crashed (exit 3) on a path with an undecodable byte.

Found by: issue 19 (security 1), auditing where file names reach generated text.
Bug: Python reads a file name's undecodable bytes as lone surrogates (`\\udcff`); the variant
cache key, the manifest, the WebGPU package JSON and the three.js/WebGPU modules were written
through `json.dumps(ensure_ascii=False)` and then UTF-8, which cannot encode them:
"internal error (this is a shaderkit bug): UnicodeEncodeError".
What must hold: the build succeeds, the surrogate is written as its JSON escape (which reads
back as the same path), and the JS module still parses.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

from shaderkit.commands import main

MAIN = '''class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2


@fragment
def fs(v: V) -> vec4:
    return vec4(v.uv, 0.0, 1.0)
'''


def test_a_path_with_an_undecodable_byte_builds_and_packages(tmp_path: Path, monkeypatch) -> None:
    folder = os.fsencode(tmp_path) + b"/bad\xff"
    try:
        os.mkdir(folder)
    except (OSError, ValueError) as e:  # a file system that insists on UTF-8 names
        pytest.skip(f"cannot make a folder with byte 0xff in its name: {e}")
    effect = Path(os.fsdecode(folder)) / "e.py"
    effect.write_text(MAIN)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    out = tmp_path / "out"
    args = ["variants", str(effect), "-t", "wgsl", "-o", str(out), "--package", "webgpu"]
    assert main(args) == 0
    assert main(args) == 0  # and again, from the cache
    m = json.loads((out / "manifest.json").read_bytes())
    assert m["effects"][0]["source"] == str(effect)
    assert json.loads((out / "e.webgpu.json").read_bytes())["source"] == str(effect)
    node = shutil.which("node")
    if node is not None:
        done = subprocess.run([node, "--check", str(out / "e.webgpu.js")], capture_output=True, text=True,
                              timeout=60)
        assert done.returncode == 0, done.stderr
