"""shaderkit: write a shader effect once in Python syntax, get GLSL, WGSL and a NumPy reference."""

__version__ = "0.1.0"

from shaderkit.api import Effect, load, load_source  # noqa: E402
from shaderkit.diagnostics import Diagnostic, ShaderkitError  # noqa: E402

__all__ = ["Effect", "load", "load_source", "ShaderkitError", "Diagnostic", "__version__"]
