"""The package version, in a module of its own: the compiler, reflection and variants stamp it
into their outputs without importing the package's `__init__` (which imports the whole API)."""

__version__ = "0.1.0"
