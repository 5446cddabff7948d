"""The `shaderkit` command line."""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path

from shaderkit import __version__
from shaderkit.diagnostics import Diagnostic, ShaderkitError, Span, render
from shaderkit.files import OutputError

EXAMPLES = """\
examples:
  shaderkit compile library/crt.py --target all -o out/
  shaderkit compile effect.py --target glsl330,wgsl -o out/ --option CURVED=false --json
  shaderkit check library/*.py
  shaderkit compile effect.py --target numpy -o out/     # the NumPy reference module

targets: glsl330 (desktop GL 3.3 core), glsl450 (Vulkan-style, SPIR-V), gles300 (WebGL2),
         wgsl (WebGPU), numpy (reference module); `all` = the four text targets
"""


class UsageError(Exception):
    pass


def _options(pairs: list[str] | None) -> dict[str, object]:
    out: dict[str, object] = {}
    for p in pairs or []:
        if "=" not in p:
            raise UsageError(f"--option expects NAME=VALUE, got {p!r}")
        k, v = p.split("=", 1)
        out[k.strip()] = v
    return out


def _print_diags(diags: list[Diagnostic], stream=None) -> None:
    stream = stream or sys.stderr
    for d in diags:
        print(render(d), file=stream)
        print(file=stream)
    errors = sum(1 for d in diags if d.severity == "error")
    if errors:
        print(f"error: {errors} error{'s' if errors != 1 else ''} found", file=stream)


def write_atomically(files: dict[Path, str]) -> None:
    """Write every file or none (`shaderkit.files.write_all`: temporaries, then renames); public
    permissions, as these are outputs other users and tools read. An unwritable place raises
    `OutputError`."""
    from shaderkit.files import write_all

    write_all(files, public=True)


def _waiting(folder: Path) -> Callable[[], None]:
    return lambda: print(f"shaderkit: waiting for another build into {folder} to finish", file=sys.stderr)


def _name_clash(name: str, first: str, second: str) -> Diagnostic:
    """E712 (as `variants` reports it): outputs are named after the effect, so two FILEs with one
    stem would overwrite each other's."""
    return Diagnostic("E712", f"two effects are named `{name}`: {first} and {second}", Span(second, 0, 0, 0, 0),
                      "compile them into separate output folders (-o), or rename one")


# ---- compile --------------------------------------------------------------------------------


def cmd_compile(args) -> int:
    from shaderkit.api import load
    from shaderkit.emit import parse_targets

    try:
        targets = parse_targets(args.target)
    except ValueError as e:
        raise UsageError(str(e)) from None
    options = _options(args.option)
    out_dir = Path(args.output)
    files: dict[Path, str] = {}
    summary: list[dict] = []
    diags: list[Diagnostic] = []
    named: dict[str, str] = {}  # effect name -> the file it came from
    for path in args.files:
        try:
            effect = load(path, options, args.include)
            first = named.get(effect.name)
            if first is not None:
                if os.path.realpath(first) != os.path.realpath(path):
                    diags.append(_name_clash(effect.name, first, path))
                continue  # (the same file twice: its outputs once)
            named[effect.name] = path
            for t in targets:
                for o in effect.outputs(t):
                    files[out_dir / o.filename] = o.emitted.text
                    summary.append(o.to_json() | {"effect": effect.name, "path": str(out_dir / o.filename)})
            reflect_name = f"{effect.name}.reflect.json"
            files[out_dir / reflect_name] = json.dumps(effect.reflection, indent=2) + "\n"
            summary.append({"effect": effect.name, "target": "reflection", "file": reflect_name, "entry": None,
                            "stage": None, "path": str(out_dir / reflect_name)})
        except ShaderkitError as e:
            diags.extend(e.diagnostics)
    if diags:
        files = {}  # nothing is written when any effect fails
    else:
        from shaderkit.files import locked_folder

        try:
            with locked_folder(out_dir, _waiting(out_dir)):  # one build at a time into a folder
                write_atomically(files)
        except OutputError as e:
            if not args.json:
                raise  # main: one line, exit 1
            diags.append(Diagnostic("E710", f"{e}; nothing written", Span(e.path, 0, 0, 0, 0)))
    if args.json:
        print(json.dumps({"ok": not diags, "files": [] if diags else summary,
                          "diagnostics": [d.to_json() for d in diags]}, indent=2))
    else:
        _print_diags(diags)
        if not diags:
            for s in summary:
                print(f"wrote {s['path']}")
    return 1 if any(d.severity == "error" for d in diags) else 0


# ---- check ----------------------------------------------------------------------------------


def cmd_check(args) -> int:
    from shaderkit.api import load
    from shaderkit.emit import parse_targets
    from shaderkit.validate.run import validate_outputs

    try:
        targets = parse_targets(args.target)
    except ValueError as e:
        raise UsageError(str(e)) from None
    pinned = _options(args.option)
    diags: list[Diagnostic] = []
    results: list[dict] = []
    start = time.perf_counter()
    for path in args.files:
        try:
            base = load(path, pinned, args.include)
        except ShaderkitError as e:
            diags.extend(e.diagnostics)
            results.append({"effect": path, "ok": False})
            continue
        variants = [v for v in base.option_space() if all(str(v.get(k)) == str(val) or _same(v.get(k), val)
                                                          for k, val in pinned.items())] or [base.options]
        if not base.entry_points and not args.json:
            print(f"{base.name:<14} no entry points (a module of helpers): type-checked, nothing to validate")
        jobs = []
        for values in variants:
            effect = base.variant(**values)
            for t in targets:
                for o in effect.outputs(t):
                    jobs.append((effect, values, o))
        # GLSL: many shaders per glslangValidator process, beside naga (in-process)
        found = validate_outputs([(e.program, o) for e, _, o in jobs])
        for (effect, values, o), ds in zip(jobs, found, strict=True):
            errors = [d for d in ds if d.severity == "error"]
            diags.extend(errors)
            results.append({"effect": effect.name, "options": values, "target": o.target, "entry": o.entry,
                            "file": o.filename, "ok": not errors})
            if not args.json:
                opts = " ".join(f"{k}={v}" for k, v in values.items())
                status = "ok" if not errors else f"FAILED ({len(errors)} error{'s' if len(errors) > 1 else ''})"
                print(f"{effect.name:<14} {opts:<24} {o.target:<8} {o.filename:<44} {status}")
    elapsed = time.perf_counter() - start
    failed = sum(1 for r in results if not r["ok"])
    if args.json:
        print(json.dumps({"ok": not failed and not diags, "results": results,
                          "diagnostics": [d.to_json() for d in diags]}, indent=2))
    else:
        _print_diags(diags)
        print(f"checked {len(results)} outputs in {elapsed:.2f} s: "
              + ("all valid" if not failed and not diags else f"{failed} failed"))
    return 1 if failed or diags else 0


def _same(a: object, b: object) -> bool:
    return str(a).lower() == str(b).lower()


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

    def common(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("files", nargs="+", metavar="FILE", help="effect files (.py)")
        sp.add_argument("-I", dest="include", action="append", default=[], metavar="DIR",
                        help="another folder to search for imported effect modules")
        sp.add_argument("--option", action="append", metavar="NAME=VALUE", help="set a compile-time option")
        sp.add_argument("--json", action="store_true", help="print a machine-readable summary")

    c = sub.add_parser("compile", help="compile effects to target source files",
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       epilog="output: DIR/<effect>.<entry>.<target>.<vert|frag|comp> for GLSL, DIR/<effect>.wgsl,\n"
                              "DIR/<effect>.numpy.py, and DIR/<effect>.reflect.json")
    common(c)
    c.add_argument("--target", "-t", default="all", help="comma-separated targets or `all` (default: all)")
    c.add_argument("-o", "--output", required=True, metavar="DIR", help="output folder")
    c.set_defaults(run=cmd_compile)

    k = sub.add_parser("check", help="compile every variant to every target and validate each output")
    common(k)
    k.add_argument("--target", "-t", default="all", help="comma-separated targets or `all` (default: all)")
    k.set_defaults(run=cmd_check)
    if command not in _BUILT_IN:
        for name, register in _extra_commands():
            register(sub, common, name)
    return p


_BUILT_IN = ("compile", "check")


def _extra_commands() -> list[tuple[str, Callable]]:
    """Commands that live in their own modules (variants, crossval, render)."""
    from shaderkit.crossval_command import register as register_crossval
    from shaderkit.render.command import register as register_render
    from shaderkit.variants.command import register as register_variants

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
        _print_diags(e.diagnostics)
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


__all__ = ["main", "Span"]
