"""Shader variants for engines: constraints, pruned enumeration, parallel build, cache, packages.

    from shaderkit.variants import build_variants, VariantCache
    result = build_variants(shaderkit.load("fx.py"), targets=["glsl330", "wgsl"], cache=VariantCache())

The names below are imported lazily. The command line is `shaderkit.commands.variants`.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "build_variants": "build", "build_many": "build", "write_build": "build", "manifest": "build",
    "EffectSource": "build", "BuildResult": "build", "SerialExecutor": "build",
    "VariantCache": "cache", "cache_key": "cache", "default_cache_dir": "cache",
    "VariantSpace": "space", "space_of": "space", "parse_expression": "space",
    "package_files": "package", "Progress": "progress",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'shaderkit.variants' has no attribute {name!r}")
    return getattr(importlib.import_module(f"shaderkit.variants.{module}"), name)
