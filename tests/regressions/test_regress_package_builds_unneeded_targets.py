"""issue 22 item 5: `--package threejs,webgpu` built glsl330 and glsl450 too (the default
`--target all`), although neither package reads them. Now --package alone builds what the
packages are made from; --target still adds more."""

from __future__ import annotations

import json

from pkg_helpers import build


def test_package_alone_builds_only_gles300_and_wgsl(tmp_path):
    summary = build(tmp_path / "out", "crt")
    assert summary["targets"] == ["gles300", "wgsl"]
    manifest = json.loads((tmp_path / "out" / "manifest.json").read_text())
    assert manifest["targets"] == ["gles300", "wgsl"]
    assert not [p for p in (tmp_path / "out" / "files").iterdir() if "glsl330" in p.name or "glsl450" in p.name]


def test_an_explicit_target_is_still_built_beside_the_packages(tmp_path):
    summary = build(tmp_path / "out", "crt", extra=("--target", "glsl330"))
    assert summary["targets"] == ["glsl330", "gles300", "wgsl"]
