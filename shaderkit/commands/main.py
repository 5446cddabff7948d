"""The `shaderkit` command line: the parser and `main`, the one place that turns errors into
exit codes (2 usage, 1 diagnostics or an unwritable output, 3 a shaderkit bug, 130 Ctrl-C)."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable

from shaderkit.commands.check import cmd_check
from shaderkit.commands.common import UsageError, add_common, print_diags
from shaderkit.commands.compile import cmd_compile
from shaderkit.diagnostics import ShaderkitError
from shaderkit.files import OutputError
from shaderkit.version import __version__

__all__ = ["build_parser", "main"]

EXAMPLES = """\
examples:
  shaderkit compile library/crt.py --target all -o out/   # every target, numpy included
  shaderkit compile effect.py --target glsl330,wgsl -o out/ --option CURVED=false --json
  shaderkit check library/*.py
  shaderkit compile effect.py --target numpy -o out/     # the NumPy reference module

targets: glsl330 (desktop GL 3.3 core), glsl450 (Vulkan-style, SPIR-V), gles300 (WebGL2),
         wgsl (WebGPU), numpy (reference module); `gpu` = the four shader languages (the
         default), `all` = every target, numpy included
"""


# ---- entry ----------------------------------------------------------------------------------


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The whole command line; with `command` ("compile", "check"), only what that command needs
    (the other subcommands' modules are not imported: a cold `shaderkit compile` stays fast)."""
    p = argparse.ArgumentParser(
        prog="shaderkit",
        description="Compile Python-syntax shader effects to GLSL, WGSL and NumPy; validate and cross-check them.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=EXAMPLES,
    )
    p.add_argument("--version", action="version", version=f"shaderkit {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    c = sub.add_parser("compile", help="compile effects to target source files",
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       epilog="output: DIR/<effect>.<entry>.<target>.<vert|frag|comp> for GLSL, DIR/<effect>.wgsl,\n"
                              "DIR/<effect>.numpy.py, and DIR/<effect>.reflect.json")
    add_common(c)
    c.add_argument("--target", "-t", default="gpu",
                   help="comma-separated targets, `gpu` (glsl330,glsl450,gles300,wgsl) or `all` (those and numpy); "
                        "default: gpu")
    c.add_argument("-o", "--output", required=True, metavar="DIR", help="output folder")
    c.set_defaults(run=cmd_compile)

    k = sub.add_parser("check", help="compile every variant to every target and validate each output")
    add_common(k)
    k.add_argument("--target", "-t", default="gpu",
                   help="comma-separated targets, `gpu` (glsl330,glsl450,gles300,wgsl) or `all` (those and numpy); "
                        "default: gpu")
    k.set_defaults(run=cmd_check)
    if command not in _BUILT_IN:
        for name, register in _extra_commands():
            register(sub, add_common, name)
    return p


_BUILT_IN = ("compile", "check")


def _extra_commands() -> list[tuple[str, Callable]]:
    """Commands that live in their own modules (variants, crossval, render)."""
    from shaderkit.commands.crossval import register as register_crossval
    from shaderkit.commands.render import register as register_render
    from shaderkit.commands.variants import register as register_variants

    return [("variants", register_variants), ("crossval", register_crossval), ("render", register_render)]


def main(argv: list[str] | None = None) -> int:
    args_in = sys.argv[1:] if argv is None else argv
    try:
        parser = build_parser(args_in[0] if args_in and args_in[0] in _BUILT_IN else None)
        args = parser.parse_args(args_in)
    except KeyboardInterrupt:
        print("shaderkit: interrupted", file=sys.stderr)
        return 130
    if not getattr(args, "command", None):
        parser.print_help()
        return 2
    try:
        return int(args.run(args) or 0)
    except UsageError as e:
        print(f"shaderkit: error: {e}", file=sys.stderr)
        return 2
    except ShaderkitError as e:
        print_diags(e.diagnostics)
        return 1
    except OutputError as e:  # the user's environment (a file in the way, permissions, a full disk)
        print(f"shaderkit: error: {e}; nothing written", file=sys.stderr)
        return 1
    except KeyboardInterrupt:  # Ctrl-C: one line (workers ignore SIGINT: no traceback from them)
        print("shaderkit: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `shaderkit compile --json ... | head`: the reader left, as with any tool
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # (Python would report the pipe again at exit)
        return 141  # 128 + SIGPIPE, what a shell reports for a tool the pipe stopped
    except Exception as e:  # a shaderkit bug: say so, without burying the user in a traceback
        if os.environ.get("SHADERKIT_DEBUG"):
            raise
        print(f"shaderkit: internal error (this is a shaderkit bug, please report it): {type(e).__name__}: {e}\n"
              "rerun with SHADERKIT_DEBUG=1 for the traceback", file=sys.stderr)
        return 3


if __name__ == "__main__":
    sys.exit(main())

