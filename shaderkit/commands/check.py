"""`shaderkit check`: every variant of each effect to every target, each output validated
(glslangValidator, naga)."""

from __future__ import annotations

import argparse
import json
import time

from shaderkit.commands.common import UsageError, check_constraints, parse_options, print_diags
from shaderkit.diagnostics import Diagnostic, ShaderkitError

__all__ = ["cmd_check"]


def cmd_check(args: argparse.Namespace) -> int:
    from shaderkit.api import load
    from shaderkit.emit import parse_targets
    from shaderkit.validate.run import validate_outputs

    try:
        targets = parse_targets(args.target)
    except ValueError as e:
        raise UsageError(str(e)) from None
    pinned = parse_options(args.option)
    diags: list[Diagnostic] = []
    results: list[dict] = []
    start = time.perf_counter()
    for path in args.files:
        try:
            base = load(path, pinned, args.include)
            check_constraints(base)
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
        print_diags(diags)
        print(f"checked {len(results)} outputs in {elapsed:.2f} s: "
              + ("all valid" if not failed and not diags else f"{failed} failed"))
    return 1 if failed or diags else 0


def _same(a: object, b: object) -> bool:
    return str(a).lower() == str(b).lower()
