"""The command line: `shaderkit compile | check | variants | crossval | render`.

`main` (in `main.py`) builds the parser and maps errors to exit codes; each subcommand is a
module here that parses and checks its arguments and calls the library below it
(`shaderkit.api`, `variants`, `crossval`, `render`). Nothing below this package imports it.
"""

from __future__ import annotations

from shaderkit.commands.main import main

__all__ = ["main"]
