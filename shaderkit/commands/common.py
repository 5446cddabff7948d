"""What every subcommand shares: the usage error (exit 2), `--option NAME=VALUE` parsing, the
FILE/-I/--option/--json arguments, and printing diagnostics."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TextIO

from shaderkit.diagnostics import Diagnostic, render

__all__ = ["UsageError", "add_common", "parse_options", "print_diags", "waiting"]


class UsageError(Exception):
    """A malformed command line: `main` prints it in one line and exits 2."""


def parse_options(pairs: list[str] | None) -> dict[str, object]:
    """`--option NAME=VALUE` pairs as a dict (values stay text: the checker converts them)."""
    out: dict[str, object] = {}
    for p in pairs or []:
        if "=" not in p:
            raise UsageError(f"--option expects NAME=VALUE, got {p!r}")
        k, v = p.split("=", 1)
        out[k.strip()] = v
    return out


def print_diags(diags: list[Diagnostic], stream: TextIO | None = None) -> None:
    stream = stream or sys.stderr
    for d in diags:
        print(render(d), file=stream)
        print(file=stream)
    errors = sum(1 for d in diags if d.severity == "error")
    if errors:
        print(f"error: {errors} error{'s' if errors != 1 else ''} found", file=stream)


def add_common(sp: argparse.ArgumentParser) -> None:
    """FILE..., -I DIR, --option NAME=VALUE and --json, as compile, check, variants and crossval take them."""
    sp.add_argument("files", nargs="+", metavar="FILE", help="effect files (.py)")
    sp.add_argument("-I", dest="include", action="append", default=[], metavar="DIR",
                    help="another folder to search for imported effect modules")
    sp.add_argument("--option", action="append", metavar="NAME=VALUE", help="set a compile-time option")
    sp.add_argument("--json", action="store_true", help="print a machine-readable summary")


def waiting(folder: Path | str) -> Callable[[], None]:
    """The message for `files.locked_folder` while another build holds `folder`."""
    return lambda: print(f"shaderkit: waiting for another build into {folder} to finish", file=sys.stderr)


def check_constraints(effect) -> None:
    """A malformed `requires(...)` is a mistake in the effect, so `compile` and `check` report
    it too (with its line and column), not only `variants`, which enumerates with it."""
    if effect.modules.root.requires:
        from shaderkit.variants.space import space_of

        space_of(effect.modules)  # raises ShaderkitError with every constraint's diagnostics
