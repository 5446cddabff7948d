"""Cross-validation: every entry point of every variant on every backend, against NumPy.

    from shaderkit.crossval import crossval
    rows = crossval(["library/crt.py"], size=64)      # Row per (effect, variant, entry, backend)

One module per job: `inputs` (deterministic cases), `backends` (NumPy, OpenGL, WebGPU),
`tolerance` (families per built-in), `comparison` (verdicts and statistics), `report` (rows and
the table), `images` (--images), `run` (the loop). `shaderkit crossval` is
`shaderkit.commands.crossval`.

Only `BACKENDS` is defined here; the rest is imported on first use, so the command line can
read the backend names without importing NumPy and the runtimes.
"""

from __future__ import annotations

import importlib
from typing import Any

BACKENDS = ("numpy", "glsl", "wgsl")  # one list for the command line and the runs

_EXPORTS = {
    "crossval": "run", "Case": "inputs", "make_case": "inputs", "procedural_texture": "inputs",
    "Backend": "backends", "BackendError": "backends", "start_backends": "backends",
    "TOLERANCES": "tolerance", "Tolerance": "tolerance", "family_of": "tolerance",
    "compare": "comparison", "Row": "report", "write_images": "images",
}

__all__ = ["BACKENDS", *sorted(_EXPORTS)]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'shaderkit.crossval' has no attribute {name!r}")
    return getattr(importlib.import_module(f"shaderkit.crossval.{module}"), name)
