"""`shaderkit compile`: effects to target source files, NumPy modules and reflection, written
all together or not at all."""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

from shaderkit.commands.common import UsageError, check_constraints, parse_options, print_diags, waiting
from shaderkit.diagnostics import Diagnostic, ShaderkitError, Span
from shaderkit.files import OutputError

__all__ = ["cmd_compile", "write_atomically"]


def write_atomically(files: dict[Path, str]) -> None:
    """Write every file or none (`shaderkit.files.write_all`: temporaries, then renames); public
    permissions, as these are outputs other users and tools read. An unwritable place raises
    `OutputError`."""
    from shaderkit.files import write_all

    write_all(files, public=True)


def _name_clash(name: str, first: str, second: str) -> Diagnostic:
    """E712 (as `variants` reports it): outputs are named after the effect, so two FILEs with one
    stem would overwrite each other's."""
    return Diagnostic("E712", f"two effects are named `{name}`: {first} and {second}", Span(second, 0, 0, 0, 0),
                      "compile them into separate output folders (-o), or rename one")


def cmd_compile(args: argparse.Namespace) -> int:
    from shaderkit.api import load
    from shaderkit.emit import parse_targets

    try:
        targets = parse_targets(args.target)
    except ValueError as e:
        raise UsageError(str(e)) from None
    options = parse_options(args.option)
    out_dir = Path(args.output)
    files: dict[Path, str] = {}
    summary: list[dict] = []
    diags: list[Diagnostic] = []
    named: dict[str, str] = {}  # effect name -> the file it came from
    for path in args.files:
        try:
            effect = load(path, options, args.include)
            check_constraints(effect)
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
            with locked_folder(out_dir, waiting(out_dir)):  # one build at a time into a folder
                write_atomically(files)
        except OutputError as e:
            if not args.json:
                raise  # main: one line, exit 1
            diags.append(Diagnostic("E710", f"{e}; nothing written", Span(e.path, 0, 0, 0, 0)))
    if args.json:
        print(json.dumps({"ok": not diags, "files": [] if diags else summary,
                          "diagnostics": [d.to_json() for d in diags]}, indent=2))
    else:
        print_diags(diags)
        if not diags:
            for s in summary:
                print(f"wrote {s['path']}")
    return 1 if any(d.severity == "error" for d in diags) else 0
