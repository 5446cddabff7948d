"""`shaderkit render`: draw a scene file to a PNG, a numbered PNG sequence or an animated GIF.

    shaderkit render SCENE -o OUT.png [--size WxH] [--time T] [--frames N --fps F]
                     [--backend gl|wgsl] [--msaa N] [--quiet]

Exit status: 0 written, 1 a bad scene (every mistake is reported at its key and line, nothing
is written) or a driver that can't render, 2 a malformed command line.
"""

from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path
from typing import Any

from shaderkit.commands.common import UsageError
from shaderkit.diagnostics import Diagnostic, ShaderkitError, Span

__all__ = ["cmd_render", "frame_paths", "frame_pattern", "parse_size", "register"]

EPILOG = """\
examples:
  shaderkit render library/lab.toml -o lab.png
  shaderkit render library/lab.toml -o lab.png --size 640x360 --time 4.5
  shaderkit render library/lab.toml -o lab.gif --frames 48 --fps 12 --size 480x270
  shaderkit render library/lab.toml -o frames/lab.png --frames 24     # frames/lab_0000.png ...
  shaderkit render library/lab.toml -o lab_wgsl.png --backend wgsl    # through WebGPU

A sequence name may hold a printf pattern (`frame_%03d.png`); otherwise `_NNNN` is added.
The scene format is in docs/render.md.
"""

MAX_TIME = 1e9  # seconds: far past any animation, still finite (and distinct frames) in float32



def register(subparsers: Any, common: Any = None, name: str = "render") -> None:
    p = subparsers.add_parser(name, help="render a scene file (TOML) to PNG / GIF on OpenGL or WebGPU",
                              formatter_class=argparse.RawDescriptionHelpFormatter, epilog=EPILOG)
    p.add_argument("scene", metavar="SCENE", help="scene file (.toml)")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="OUT.png, or OUT.gif for an animation")
    p.add_argument("--size", metavar="WxH", default=None, help="picture size (default: the scene's [render] size)")
    p.add_argument("--time", type=float, default=None, metavar="T",
                   help="seconds: the time of the (first) frame (default: the scene's [render] time)")
    p.add_argument("--frames", type=int, default=1, metavar="N", help="number of frames (default 1)")
    p.add_argument("--fps", type=float, default=24.0, metavar="F", help="frames per second (default 24)")
    p.add_argument("--backend", default="gl", metavar="NAME",
                   help="gl (moderngl, glsl330; default) or wgsl (wgpu, WGSL)")
    p.add_argument("--msaa", type=int, default=None, metavar="N", help="samples per pixel (0 = off; default: scene)")
    p.add_argument("--quiet", "-q", action="store_true", help="print nothing on success")
    p.add_argument("--allow-outside-paths", action="store_true",
                   help="let the scene name files outside its own folder (absolute paths, `..`): only for "
                        "scenes you trust")
    p.set_defaults(run=cmd_render)


def _usage(message: str) -> None:
    raise UsageError(message)


def parse_size(text: str) -> tuple[int, int]:
    from shaderkit.render.schema import MAX_PICTURE_PIXELS, MAX_PICTURE_SIDE

    m = re.fullmatch(r"\s*(\d{1,9})\s*[xX]\s*(\d{1,9})\s*", text)
    if not m or not (0 < int(m.group(1)) and 0 < int(m.group(2))):
        raise ValueError(f"--size expects WIDTHxHEIGHT, e.g. 1280x720; got {text!r}")
    w, h = int(m.group(1)), int(m.group(2))
    if w > MAX_PICTURE_SIDE or h > MAX_PICTURE_SIDE or w * h > MAX_PICTURE_PIXELS:
        raise ValueError(f"--size {w}x{h} is too large: at most {MAX_PICTURE_SIDE} on a side and "
                         f"{MAX_PICTURE_PIXELS} pixels (e.g. 8192x4096)")
    return w, h


# `%d`, `%4d`, `%04d`: the frame number; `%%`: a percent sign
_FRAME_FIELD = re.compile(r"%(0?\d{0,2})d")


def frame_pattern(name: str) -> bool | None:
    """True: `name` holds one frame-number field (`%04d`); False: no `%` at all; None: a `%`
    that is neither (`100%.png`), which is ambiguous for a sequence."""
    if "%" not in name:
        return False
    rest = name.replace("%%", "")
    fields = _FRAME_FIELD.findall(rest)
    return True if len(fields) == 1 and "%" not in _FRAME_FIELD.sub("", rest) else None


def frame_paths(out: Path, n: int) -> list[Path]:
    """Where the frames of a PNG sequence go: a `%0Nd` pattern, or `_NNNN` before the suffix."""
    if n == 1:
        return [out]
    if frame_pattern(out.name):
        return [out.with_name(out.name % i) for i in range(n)]
    return [out.with_name(f"{out.stem}_{i:04d}{out.suffix or '.png'}") for i in range(n)]


def _unavailable(message: str) -> ShaderkitError:
    return ShaderkitError([Diagnostic("E820", message, Span("<renderer>", 0, 0, 0, 0))])


def cmd_render(args: argparse.Namespace) -> int:
    from shaderkit.files import output_folder_error, staged_folder
    from shaderkit.render.frames import render_frames
    from shaderkit.render.images import write_gif, write_png
    from shaderkit.render.renderer import ALIASES
    from shaderkit.render.scene import load_scene

    backend = ALIASES.get(args.backend.lower())
    if backend is None:
        _usage(f"--backend expects gl or wgsl, got {args.backend!r}")
    if args.frames < 1:
        _usage(f"--frames expects a positive number, got {args.frames}")
    if not 0.01 <= args.fps <= 1000:  # (NaN fails too) a GIF frame lasts at most 655 s
        _usage(f"--fps expects a number from 0.01 to 1000, got {args.fps}")
    if args.time is not None and not abs(args.time) <= MAX_TIME:  # float32 uniforms: finite, and a frame
        _usage(f"--time expects a number from -{MAX_TIME:g} to {MAX_TIME:g}, got {args.time}")
    if args.msaa is not None and args.msaa not in (0, 1, 2, 4, 8):
        _usage(f"--msaa expects 0, 1, 2, 4 or 8, got {args.msaa}")
    try:
        size = parse_size(args.size) if args.size else None
    except ValueError as e:
        _usage(str(e))
    out = Path(args.output)
    gif = out.suffix.lower() == ".gif"
    if not gif and out.suffix.lower() not in (".png", ""):
        _usage(f"-o expects a .png or .gif file, got {args.output!r}")
    if not gif and args.frames > 1 and frame_pattern(out.name) is None:
        _usage(f"-o {args.output!r}: a `%` in a sequence's name must be one frame-number field such as "
               "`%04d` (write `%%` for a percent sign)")
    problem = output_folder_error(out.parent)  # before the scene is loaded and drawn
    if problem is not None:
        raise problem
    t0 = time.perf_counter()
    # a ShaderkitError is reported by the CLI: exit 1, nothing written
    scene = load_scene(args.scene, allow_outside=args.allow_outside_paths)
    size = size or scene.settings.size
    start = scene.settings.time if args.time is None else args.time
    times = [start + i / args.fps for i in range(args.frames)]
    try:
        frames = render_frames(scene, size, times, backend, args.msaa)
    except ShaderkitError:
        raise
    except RuntimeError as e:  # GlUnavailable / WebGpuUnavailable: no driver here
        raise _unavailable(f"cannot render with backend {backend}: {e}") from None
    written = [out] if gif else frame_paths(out, len(frames))
    # every frame or none: written into a staging folder beside them, moved there at the end
    # (a file in the way, permissions, a full disk: OutputError, exit 1, nothing left behind)
    with staged_folder(out.parent) as staging:
        if gif:
            write_gif(staging / out.name, frames, args.fps)
        else:
            for path, f in zip(written, frames, strict=True):
                write_png(staging / path.relative_to(out.parent), f)
    if not args.quiet:
        what = f"{len(frames)} frames" if len(frames) > 1 else "1 frame"
        where = written[0] if len(written) == 1 else f"{written[0]} ... {written[-1]}"
        print(f"wrote {where} ({what}, {size[0]}x{size[1]}, {backend}) in {time.perf_counter() - t0:.2f} s",
              file=sys.stdout)
    return 0
