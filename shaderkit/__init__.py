"""shaderkit: write a shader effect once in Python syntax, get GLSL, WGSL and a NumPy reference."""

__version__ = "0.1.0"
