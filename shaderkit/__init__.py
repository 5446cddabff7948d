"""shaderkit: write a shader effect once in Python syntax, get GLSL, WGSL and a NumPy reference."""

from shaderkit.api import Effect, load, load_source
from shaderkit.diagnostics import Diagnostic, ShaderkitError
from shaderkit.version import __version__

__all__ = ["Effect", "load", "load_source", "ShaderkitError", "Diagnostic", "__version__"]
