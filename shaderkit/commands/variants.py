"""`shaderkit variants`: build every reachable variant of effects, for engines.

    shaderkit variants FILE... --target glsl330,wgsl -o DIR [--option NAME=v1,v2] [--where EXPR]
                       [-j N] [--cache DIR | --no-cache] [--package threejs,webgpu] [--json] [-I DIR]

Exit status: 0 built, 1 any error (nothing is written then), 2 a malformed command line.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any  # argparse's subparsers type is private (argparse._SubParsersAction)

from shaderkit.diagnostics import Diagnostic, ShaderkitError, Span, render

__all__ = ["cmd_variants", "register"]

CLI_FILE = "<command line>"

EPILOG = """\
examples:
  shaderkit variants library/parallax.py -t glsl330,wgsl -o build/parallax
  shaderkit variants fx.py -t gles300 --option MODE=2,3 --where "STEPS <= 32" -o out --package threejs
  shaderkit variants fx.py -t all -o out -j 8 --cache /tmp/skcache --json

output: DIR/manifest.json (every variant: options, files per target with sha256, reflection),
        DIR/files/<name>.<sha256[:16]>.<ext> (each distinct text once),
        DIR/<effect>.three.js, DIR/<effect>.webgpu.json|.js with --package.
constraints: module-level `requires(EXPR)` / `requires(CONDITION, REQUIREMENT)` in the effect,
        plus --where EXPR; only reachable combinations are built. See docs/variants.md.
"""


def register(subparsers: Any, common: Callable[[argparse.ArgumentParser], None],
             name: str = "variants") -> None:
    """Add the `variants` subcommand (called by `shaderkit.commands.main.build_parser`)."""
    p = subparsers.add_parser(name, help="build every reachable variant (manifest, cache, engine packages)",
                              formatter_class=argparse.RawDescriptionHelpFormatter, epilog=EPILOG)
    common(p)  # FILE..., -I, --option (here NAME=v1,v2: restrict to those values), --json
    p.add_argument("--where", action="append", default=[], metavar="EXPR",
                   help="an extra constraint over option names, e.g. \"MODE >= 2 and not SHADOW\"")
    p.add_argument("--target", "-t", default=None,
                   help="comma-separated targets, `gpu` (the four shader languages) or `all` (those and numpy); "
                        "default: gpu; with --package, only what the packages need")
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="output folder")
    p.add_argument("-j", "--jobs", type=int, default=None, metavar="N",
                   help="validation worker processes (default: the number of CPUs; 1 = in this process)")
    cache = p.add_mutually_exclusive_group()
    cache.add_argument("--cache", metavar="DIR", default=None,
                       help="cache folder (default: $XDG_CACHE_HOME/shaderkit or ~/.cache/shaderkit)")
    cache.add_argument("--no-cache", action="store_true", help="neither read nor write the cache")
    p.add_argument("--package", default="", metavar="KINDS",
                   help="also write engine packages: threejs (needs gles300), webgpu (needs wgsl); "
                        "their targets are added automatically")
    p.add_argument("--no-validate", action="store_true", help="skip glslang/naga validation")
    p.set_defaults(run=cmd_variants)


class _Cli:
    """The command-line pieces diagnostics point into: one line per --option / --where."""

    def __init__(self) -> None:
        self.lines: list[str] = []

    def add(self, text: str) -> int:
        self.lines.append(text)
        return len(self.lines)

    @property
    def sources(self) -> dict[str, str]:
        return {CLI_FILE: "\n".join(self.lines) + "\n"}


def _fail(message: str, hint: str | None = None, code: str = "E711") -> ShaderkitError:
    return ShaderkitError([Diagnostic(code, message, Span(CLI_FILE, 0, 0, 0, 0), hint)])


def _unwritable(e: Exception) -> Diagnostic:
    return _fail(str(e), "choose another output folder (-o), or free space / fix its permissions",
                 "E710").diagnostics[0]


def _parse_option_args(pairs: list[str] | None, cli: _Cli) -> list[tuple[str, list[str], Span, list[Span]]]:
    out = []
    for raw in pairs or []:
        line = cli.add(raw)
        if "=" not in raw:
            raise ShaderkitError([Diagnostic("E706", f"--option expects NAME=v1,v2, got `{raw}`",
                                             Span(CLI_FILE, line, 1, line, len(raw) + 1))])
        name, values = raw.split("=", 1)
        vals, spans = [], []
        col = len(name) + 2  # the first value starts after `NAME=`
        for part in values.split(","):
            lead = len(part) - len(part.lstrip())
            vals.append(part.strip())
            spans.append(Span(CLI_FILE, line, col + lead, line, col + lead + max(1, len(part.strip()))))
            col += len(part) + 1
        if not name.strip() or any(not v for v in vals):
            raise ShaderkitError([Diagnostic("E706", f"--option expects NAME=v1,v2, got `{raw}`",
                                             Span(CLI_FILE, line, 1, line, len(raw) + 1))])
        out.append((name.strip(), vals, Span(CLI_FILE, line, 1, line, len(name) + 1), spans))
    return out


def _render(d: Diagnostic, sources: dict[str, str]) -> str:
    if d.span.file == CLI_FILE and d.span.line == 0:  # about the command line as a whole: no caret
        text = f"shaderkit variants: {d.severity}[{d.code}]: {d.message}"
        return text + (f"\n  = help: {d.hint}" if d.hint else "")
    return render(d, sources)


def _print(diags: list[Diagnostic], sources: dict[str, str]) -> None:
    for d in diags:
        print(_render(d, sources), file=sys.stderr)
        print(file=sys.stderr)
    errors = sum(1 for d in diags if d.severity == "error")
    if errors:
        print(f"error: {errors} error{'s' if errors != 1 else ''} found; nothing written", file=sys.stderr)


def cmd_variants(args: argparse.Namespace) -> int:
    from shaderkit.emit import parse_targets
    from shaderkit.variants.build import EffectSource, build_many, write_build
    from shaderkit.variants.cache import VariantCache
    from shaderkit.variants.package import PACKAGES, package_files
    from shaderkit.variants.progress import Progress
    from shaderkit.variants.space import parse_expression

    cli = _Cli()
    diags: list[Diagnostic] = []

    def finish(code: int, summary: dict | None = None) -> int:
        if args.json:
            report = {"ok": code == 0, **(summary or {}), "diagnostics": [d.to_json() for d in diags]}
            print(json.dumps(report, indent=2))
        else:
            _print(diags, cli.sources)
        return code

    try:
        kinds = [k.strip() for k in args.package.split(",") if k.strip()]
        # --package alone builds only the targets the packages are made from (issue 22 item 5)
        target_arg = args.target if args.target is not None else ("" if kinds else "gpu")
        try:
            targets = parse_targets(target_arg) if target_arg else []
        except ValueError as e:
            raise _fail(str(e)) from None
        for k in kinds:
            if k not in PACKAGES:
                raise _fail(f"unknown package `{k}`", f"packages: {', '.join(PACKAGES)}")
            if PACKAGES[k] not in targets:
                targets.append(PACKAGES[k])  # the package is made from this target's text
        if args.jobs is not None and args.jobs < 1:
            raise _fail("-j needs at least 1 worker")
        narrow = _parse_option_args(args.option, cli)
        wheres = []
        for text in args.where:
            line = cli.add(text)
            wheres.append((text, parse_expression(text, CLI_FILE, line)))
    except ShaderkitError as e:
        diags.extend(e.diagnostics)
        return finish(1)

    # each effect: its space, narrowed; every name on the command line must mean something somewhere
    jobs = []
    used_options: set[str] = set()
    used_wheres: set[int] = set()
    where_errors: dict[int, Diagnostic] = {}
    for path in args.files:
        try:
            src = EffectSource.from_file(path, args.include)
            space = src.space()
            for name, values, span, value_spans in narrow:
                if name in space.options:
                    space = space.narrow(name, values, span, value_spans)
                    used_options.add(name)
            for i, (text, expr) in enumerate(wheres):
                try:
                    space = space.where(expr, text)
                    used_wheres.add(i)
                except ShaderkitError as e:
                    if e.diagnostics[0].code != "E701":
                        raise
                    where_errors.setdefault(i, e.diagnostics[0])  # fine if another effect has the name
            jobs.append((src, space))
        except ShaderkitError as e:
            diags.extend(e.diagnostics)
    seen: dict[str, str] = {}
    for src, _ in jobs:
        if src.name in seen:  # manifests and packages are keyed by effect name
            diags.append(_fail(f"two effects are named `{src.name}`: {seen[src.name]} and {src.path}",
                               "build them into separate output folders", "E712").diagnostics[0])
        seen.setdefault(src.name, src.path)
    if not diags:
        from shaderkit.variants.space import option_hint

        all_options = {n: None for _, sp in jobs for n in sp.options}
        for name, _, span, _ in narrow:
            if name not in used_options:
                hint = option_hint(name, all_options)
                diags.append(Diagnostic("E707", f"unknown option `{name}`", span, hint))
        for i in range(len(wheres)):
            if i not in used_wheres and i in where_errors:
                diags.append(where_errors[i])
    if diags:
        return finish(1)

    # an output folder that can't be written is reported before minutes of building
    from shaderkit.files import OutputError, output_folder_error

    unwritable = output_folder_error(args.output)
    if unwritable is not None:
        diags.append(_unwritable(unwritable))
        return finish(1)

    # enumerate (pruning) and only then build: an empty space is an error before any work
    planned = []
    for src, space in jobs:
        try:
            planned.append((src, space.enumerate(), space))
        except ShaderkitError as e:
            diags.extend(e.diagnostics)
    if diags:
        return finish(1)

    cache = None if args.no_cache else VariantCache(args.cache)
    progress = Progress(enabled=None if not args.json else False)
    result = build_many(planned, targets, jobs=args.jobs, cache=cache, progress=progress,
                        validate=not args.no_validate)
    diags.extend(result.diagnostics)
    summary = {
        "output": str(args.output),
        "effects": [{"effect": src.name, "variants": len(chosen), "combinations": space.size}
                    for src, chosen, space in planned],
        "targets": targets,
        "stats": result.stats.to_json(),
    }
    if not result.ok:
        return finish(1, summary)
    try:
        files, index = package_files(kinds, result.variants, result.spaces)
        manifest = write_build(result, args.output, files, index,
                               warn=lambda m: print(f"shaderkit: warning: {m}", file=sys.stderr),
                               waiting=lambda: print(f"shaderkit: waiting for another build into {args.output} "
                                                     "to finish", file=sys.stderr))
    except ShaderkitError as e:
        diags.extend(e.diagnostics)
        return finish(1, summary)
    except OutputError as e:  # a full disk, permissions ...: nothing of this build was left behind
        diags.append(_unwritable(e))
        return finish(1, summary)
    summary["manifest"] = str(manifest)
    summary["packages"] = index
    if not args.json:
        _print(diags, cli.sources)  # warnings
        st = result.stats
        for src, chosen, space in planned:
            print(f"{src.name}: {len(chosen)} variant{'s' if len(chosen) != 1 else ''} "
                  f"(of {space.size} combination{'s' if space.size != 1 else ''}) for {', '.join(targets)}")
        cached = f"cache {st.cache_hits} hit{'s' if st.cache_hits != 1 else ''}, {st.cache_misses} missed"
        print(f"{st.outputs} outputs, {st.distinct_files} distinct files; compiled {st.compiled}, validated "
              f"{st.validated}; {cached if cache is not None else 'no cache'}; {st.seconds:.2f} s")
        for pk in index.values():
            for path in pk.values():
                print(f"wrote {Path(args.output) / path}")
        print(f"wrote {manifest}")
        return 0
    return finish(0, summary)
