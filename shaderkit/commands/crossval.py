"""The `shaderkit crossval` command line, kept apart from `crossval.py` so that every
`shaderkit` invocation doesn't import NumPy and the runtimes just to build its parser."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

BACKENDS = ("numpy", "glsl", "wgsl")

EPILOG = """\
examples:
  shaderkit crossval library/*.py                      # every variant, entry and backend at 64x64
  shaderkit crossval library/crt.py --size 128 --images out/crt --json
  shaderkit crossval fx.py --backend numpy,wgsl --option MODE=2

verdicts: pass, FAIL (outside the tolerance), NaN (NaN/Inf in an output; never compared as a
number), error (the driver rejected the shader), skip (backend or stage unavailable: the reason
is given; SHADERKIT_REQUIRE_ALL=1 makes a backend that can't start a failure). Tolerances per
built-in family are in docs/runtime.md.
"""


def register(subparsers: Any, common: Callable[[argparse.ArgumentParser], None], name: str = "crossval") -> None:
    p = subparsers.add_parser(name, help="run every entry point on every backend and compare with NumPy",
                              formatter_class=argparse.RawDescriptionHelpFormatter, epilog=EPILOG)
    common(p)  # FILE..., -I, --option, --json
    p.add_argument("--size", type=int, default=64, metavar="N",
                   help="fragment grid N x N, vertex count N * N, compute grid N x N (default 64)")
    p.add_argument("--backend", default=",".join(BACKENDS), metavar="LIST",
                   help=f"comma-separated backends (default {','.join(BACKENDS)}); numpy is the reference")
    p.add_argument("--images", metavar="DIR", default=None,
                   help="write every output as PNG, and a heat map of the difference for each failure")
    p.add_argument("--tolerance-scale", type=float, default=1.0, metavar="F",
                   help="multiply every absolute tolerance by F (e.g. 4 on GPUs with 8-bit filtering weights)")
    p.set_defaults(run=_run)


def _run(args: argparse.Namespace) -> int:
    from shaderkit.crossval import cmd_crossval

    if not args.images:
        return cmd_crossval(args)
    from shaderkit.files import staged_folder

    # the images go to a staging folder and move into --images only when the run finished:
    # a folder that can't take them is reported before any run, and a full disk, Ctrl-C or an
    # error midway leaves none of them (OutputError: exit 1 with the path and the reason)
    with staged_folder(args.images) as staging:
        args.images = str(staging)
        return cmd_crossval(args)
