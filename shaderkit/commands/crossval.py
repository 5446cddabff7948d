"""`shaderkit crossval`: every entry point of every variant on every backend, against NumPy.

    shaderkit crossval FILE... [--size N] [--json] [--images DIR] [--backend numpy,glsl,wgsl]
                       [-I DIR] [--option NAME=VALUE] [--uniform NAME=VALUE] [--texture NAME=FILE]
                       [--tolerance [ENTRY=]ATOL]

Exit status: 0 all pass, 1 any failure (a mismatch, NaN/Inf, a driver error, or a backend that
could not start under SHADERKIT_REQUIRE_ALL=1), 2 a malformed command line. The run itself is
`shaderkit.crossval`, imported only when the command runs (building the parser must not import
NumPy and the runtimes).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from collections.abc import Callable
from typing import Any

from shaderkit.commands.common import UsageError, parse_options
from shaderkit.crossval import BACKENDS
from shaderkit.runtime.inputs import ShaderInputError

__all__ = ["cmd_crossval", "register"]

EPILOG = """\
examples:
  shaderkit crossval library/*.py                      # every variant, entry and backend at 64x64
  shaderkit crossval library/crt.py --size 128 --images out/crt --json
  shaderkit crossval fx.py --backend numpy,wgsl --option MODE=2
  shaderkit crossval dissolve.py --uniform amount=0.4 --uniform tint=1,0.5,0 --texture noise_tex=noise.png
  shaderkit crossval fx.py --tolerance fx_fs=2e-3                 # one entry's absolute tolerance

verdicts: pass, FAIL (outside the tolerance), NaN (NaN/Inf in an output; never compared as a
number), error (the driver rejected the shader), skip (backend or stage unavailable: the reason
is given; SHADERKIT_REQUIRE_ALL=1 makes a backend that can't start a failure). Tolerances per
built-in family are in docs/runtime.md; an effect may set its own with a module constant
`CROSSVAL_TOLERANCE = 2e-3` (every entry) or `CROSSVAL_TOLERANCE_<entry> = 2e-3` (one entry),
and --tolerance overrides both. A FAIL row is followed by why: per output the lanes outside
the tolerance, the worst lane and both values there, and discards that differ.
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
    p.add_argument("--uniform", action="append", default=[], metavar="NAME=VALUE",
                   help="run at this uniform value (vectors and matrices as comma lists, a matrix row by row; "
                        "BLOCK.NAME picks a block); every entry that reads NAME gets it")
    p.add_argument("--texture", action="append", default=[], metavar="NAME=FILE",
                   help="sample this picture (PNG, row 0 at the bottom: the file's last line is v = 0) "
                        "instead of the procedural texture")
    p.add_argument("--tolerance", action="append", default=[], metavar="[ENTRY=]ATOL",
                   help="absolute tolerance for ENTRY (or every entry), instead of its family's and the "
                        "effect's CROSSVAL_TOLERANCE")
    p.set_defaults(run=_run)


def _run(args: argparse.Namespace) -> int:
    if not args.images:
        return cmd_crossval(args)
    from shaderkit.files import staged_folder

    # the images go to a staging folder and move into --images only when the run finished:
    # a folder that can't take them is reported before any run, and a full disk, Ctrl-C or an
    # error midway leaves none of them (OutputError: exit 1 with the path and the reason)
    with staged_folder(args.images) as staging:
        args.images = str(staging)
        return cmd_crossval(args)


def _user_values(args: argparse.Namespace) -> Any:
    from shaderkit.crossval.user import UserValueError, UserValues, read_textures

    uniforms: dict[str, str] = {}
    for pair in getattr(args, "uniform", []) or []:
        name, eq, value = pair.partition("=")
        if not eq or not name.strip() or not value.strip():
            raise UserValueError(f"--uniform expects NAME=VALUE, got {pair!r}")
        uniforms[name.strip()] = value
    tolerances: dict[str, float] = {}
    for item in getattr(args, "tolerance", []) or []:
        entry, _, text = item.rpartition("=")
        try:
            atol = float(text)
        except ValueError:
            atol = float("nan")
        if not atol > 0 or atol == float("inf"):
            raise UserValueError(f"--tolerance expects [ENTRY=]ATOL with ATOL a positive number, got {item!r}")
        tolerances[entry.strip()] = atol
    return UserValues(uniforms, read_textures(getattr(args, "texture", []) or []), tolerances)


def cmd_crossval(args: argparse.Namespace) -> int:
    from shaderkit.crossval.report import HEADER, format_row
    from shaderkit.crossval.run import crossval

    names = [b.strip() for b in args.backend.split(",") if b.strip()]
    unknown = [n for n in names if n not in BACKENDS]
    if unknown or not names:
        raise UsageError(f"--backend takes a comma-separated subset of {', '.join(BACKENDS)}; got {args.backend!r}")
    if args.size < 2:
        raise UsageError("--size must be at least 2")
    require_all = os.environ.get("SHADERKIT_REQUIRE_ALL") == "1"
    if not args.json:
        print(HEADER)
    t0 = time.perf_counter()
    if not args.tolerance_scale > 0:
        raise UsageError("--tolerance-scale must be positive")
    from shaderkit.crossval.user import UserValueError

    try:
        user = _user_values(args)
        rows = crossval(args.files, args.size, names, args.include, parse_options(args.option), args.images,
                        progress=None if args.json else (lambda r: print(format_row(r), flush=True)),
                        tolerance_scale=args.tolerance_scale, user=user)
    except (ShaderInputError, UserValueError) as exc:  # --size over the memory limit, a bad --uniform ...
        raise UsageError(str(exc)) from None
    failed = [r for r in rows if r.failed or (require_all and r.unavailable)]
    if args.json:
        print(json.dumps({"ok": not failed, "size": args.size, "tolerance_scale": args.tolerance_scale,
                          "rows": [r.to_json() for r in rows]}, indent=2))
    else:
        dt = time.perf_counter() - t0
        skipped = sum(r.verdict == "skip" for r in rows)
        print(f"crossval: {len(rows)} rows in {dt:.1f} s, {len(failed)} failed, {skipped} skipped"
              + (" (SHADERKIT_REQUIRE_ALL=1: a backend that can't start fails)" if require_all else ""))
    return 1 if failed else 0
