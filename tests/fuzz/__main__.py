"""The long fuzzing campaign: `python -m tests.fuzz --examples 100000`.

Generates programs (tests/fuzz/generator.py), runs each through compile, validation and the
three runtimes (tests/fuzz/differential.py), and mutates library effects through the front end
(tests/fuzz/mutate.py). Prints, at the end and every --report seconds:

    programs generated, compiled, validated, compared; mutants checked; failures found

A finding with a signature not seen before is minimised by hypothesis (the shrinker keeps only
examples that still show *that* signature), printed, and written to --out as an effect file
plus a draft regression test; then the campaign goes on with fresh seeds. Known signatures are
counted, not re-minimised.

    python -m tests.fuzz --examples 2000 --seed 1 --out /tmp/fuzz
    python -m tests.fuzz --examples 100000 --no-run          # compile + validate only (faster)
    python -m tests.fuzz --mutants 20000 --examples 0        # the front end only
    python -m tests.fuzz --all-features ...                  # include features of KNOWN_BUGS
"""

from __future__ import annotations

import argparse
import json
import re
import signal
import sys
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import seed as hypothesis_seed

from shaderkit.check.builtins import BUILTINS

from .differential import RUNTIMES, Finding, Runtimes, check_frontend, check_source
from .generator import KNOWN_BUGS, Generated, programs
from .mutate import Mutant, mutants
from .reduce import reduce_source

_BUILTIN_NAMES = frozenset(BUILTINS)
_CALL = re.compile(r"\b([a-z_0-9]+)\(")


class _Found(Exception):
    """Raised inside a hypothesis run to make it shrink the example toward a minimal one."""


@dataclass
class Campaign:
    validate: bool = True
    run: tuple[str, ...] = RUNTIMES
    timeout: float = 60.0
    avoid: frozenset[str] = KNOWN_BUGS
    out: Path | None = None
    reduce_seconds: float = 300.0
    counts: Counter = field(default_factory=Counter)
    builtins: Counter = field(default_factory=Counter)  # built-in -> programs that call it
    known: dict[str, int] = field(default_factory=dict)  # signature -> programs that showed it
    minimal: dict[str, str] = field(default_factory=dict)  # signature -> minimised repro text
    started: float = field(default_factory=time.perf_counter)

    # -- one hypothesis run: search; on a new signature, shrink it
    def chunk(self, kind: str, n: int, seed: int) -> None:
        target: list[str] = []  # the signature this run is shrinking, once one is found
        last: list[object] = []
        reported = set(self.minimal)

        @hypothesis_seed(seed)
        @settings(max_examples=n, deadline=None, database=None, derandomize=False, report_multiple_bugs=False,
                  suppress_health_check=list(HealthCheck), phases=[Phase.generate, Phase.shrink])
        @given(programs(avoid=self.avoid) if kind == "program" else mutants("any"))
        def body(example: Generated | Mutant) -> None:
            findings = self.check(kind, example, count=not target)
            sigs = {f.signature() for f in findings}
            if not target:
                for s in sigs:
                    self.known[s] = self.known.get(s, 0) + 1
                new = sorted(s for s in sigs if s not in reported)
                if new:
                    target.append(new[0])  # from now on the run shrinks this one
            if target and target[0] in sigs:
                last[:] = [example, findings]
                raise _Found(target[0])  # one raise site: hypothesis replays must match it

        try:
            body()
        except _Found:
            pass
        except Exception as exc:  # e.g. a flaky replay: say so, keep the smallest example seen
            print(f"fuzz: chunk {kind} seed {seed} stopped: {type(exc).__name__}: {exc}", file=sys.stderr)
        if last:
            example, findings = last
            self.report_minimal(target[0], example, findings)  # type: ignore[arg-type]

    def check(self, kind: str, example: Generated | Mutant, count: bool) -> list[Finding]:
        if kind == "program":
            assert isinstance(example, Generated)
            o = check_source(example.source, example.options, validate=self.validate, run=self.run,
                             timeout=self.timeout)
            if count:
                self.builtins.update(set(_CALL.findall(example.source)) & _BUILTIN_NAMES)
                self.counts["generated"] += 1
                self.counts["compiled"] += o.compiled
                self.counts["validated"] += o.validated
                self.counts["compared"] += o.compared
                self.counts["failing programs"] += bool(o.findings)
            return o.findings
        assert isinstance(example, Mutant)
        found = check_frontend(example.text, example.path, timeout=self.timeout, validate=self.validate)
        if count:
            self.counts["mutants"] += 1
            self.counts["failing mutants"] += bool(found)
        return found

    # -- reporting
    def report_minimal(self, sig: str, example: Generated | Mutant, findings: list[Finding]) -> None:
        detail = "\n".join(str(f) for f in findings if f.signature() == sig)
        errors = detail.count("error[")

        def same_bug(found: list[Finding]) -> bool:
            """Only the one bug, with no more errors than before: a removal that breaks the
            program in a new way is not a smaller repro."""
            return {f.signature() for f in found} == {sig} and sum(str(f).count("error[") for f in found) <= errors

        if isinstance(example, Generated):
            header = f"# options: {json.dumps(example.options)}\n" if example.options else ""
            opts = example.options

            def still_fails(text: str) -> bool:
                o = check_source(text, opts, validate=self.validate, run=self.run, timeout=self.timeout)
                return same_bug(o.findings)
            text = reduce_source(example.source, still_fails, seconds=self.reduce_seconds)
        else:
            header = f"# mutant of {example.path}: {list(example.how)}\n"
            path = example.path

            def still_fails(text: str) -> bool:
                return same_bug(check_frontend(text, path, timeout=self.timeout, validate=self.validate))
            text = reduce_source(example.text, still_fails, seconds=self.reduce_seconds)
        self.minimal[sig] = header + text
        print(f"\n=== new failure: {sig}\n{detail}\n--- minimal example ---\n{header}{text}---", flush=True)
        if self.out is not None:
            self.out.mkdir(parents=True, exist_ok=True)
            slug = re.sub(r"[^a-z0-9]+", "_", sig.lower()).strip("_")[:60]
            k = len(self.minimal)
            (self.out / f"{k:02d}_{slug}.py").write_text(header + text)
            (self.out / f"{k:02d}_{slug}.txt").write_text(f"{sig}\n\n{detail}\n")

    def summary(self) -> str:
        c = self.counts
        dt = time.perf_counter() - self.started
        lines = [
            f"fuzz: {dt:.0f} s",
            f"  programs generated {c['generated']}, compiled {c['compiled']}, validated {c['validated']}, "
            f"compared {c['compared']} (failing {c['failing programs']})",
            f"  mutants checked {c['mutants']} (failing {c['failing mutants']})",
            f"  failures found: {len(self.known)} distinct signatures, {len(self.minimal)} minimised",
        ]
        lines += [f"    {n:5d}x {s}" for s, n in sorted(self.known.items(), key=lambda kv: -kv[1])]
        if c["generated"]:
            never = sorted(_BUILTIN_NAMES - set(self.builtins))
            lines.append(f"  built-ins generated: {len(self.builtins)} of {len(_BUILTIN_NAMES)}"
                         + (f"; never: {', '.join(never)}" if never else ""))
            rare = sorted(self.builtins.items(), key=lambda kv: kv[1])[:8]
            lines.append("  rarest: " + ", ".join(f"{k} {v}" for k, v in rare))
        return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tests.fuzz", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--examples", type=int, default=1000, help="generated programs (default 1000)")
    p.add_argument("--mutants", type=int, default=None, help="front-end mutants (default: examples / 4)")
    p.add_argument("--seed", type=int, default=0, help="first hypothesis seed (each chunk adds 1)")
    p.add_argument("--chunk", type=int, default=200, help="examples per hypothesis run (default 200)")
    p.add_argument("--no-validate", action="store_true", help="skip glslang / spirv-val / naga")
    p.add_argument("--no-run", action="store_true", help="skip the runtimes (NumPy, GL, WebGPU)")
    p.add_argument("--runtimes", default=",".join(RUNTIMES), help="runtimes to compare (default all three)")
    p.add_argument("--all-features", action="store_true", help="don't leave out features with known bugs")
    p.add_argument("--timeout", type=float, default=60.0, help="seconds per example before it is a hang")
    p.add_argument("--out", type=Path, default=None, help="write minimised failures here")
    p.add_argument("--report", type=float, default=300.0, help="print the counts every N seconds")
    args = p.parse_args(argv)

    run = () if args.no_run else tuple(r.strip() for r in args.runtimes.split(",") if r.strip())
    camp = Campaign(validate=not args.no_validate, run=run, timeout=args.timeout,
                    avoid=frozenset() if args.all_features else KNOWN_BUGS, out=args.out)
    if run:
        rt = Runtimes.start()
        for name in RUNTIMES:
            print(f"fuzz: {name}: {rt.driver.get(name) or 'unavailable: ' + str(rt.reason.get(name))}")
    n_mutants = args.examples // 4 if args.mutants is None else args.mutants
    seed, last_report = args.seed, time.perf_counter()

    def stop(signum: int, frame: object) -> None:  # `timeout` / kill: report what was done
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, stop)
    try:
        _loop(camp, args, n_mutants, seed, last_report)
    except KeyboardInterrupt:
        print("fuzz: stopped early", flush=True)
    print(camp.summary(), flush=True)
    return 1 if camp.known else 0


def _loop(camp: Campaign, args: argparse.Namespace, n_mutants: int, seed: int, last_report: float) -> None:
    todo = [("program", args.examples), ("mutant", n_mutants)]
    # interleave the two kinds chunk by chunk, so a long run stopped early has both
    while any(n > 0 for _, n in todo):
        for i, (kind, n) in enumerate(todo):
            if n <= 0:
                continue
            size = min(args.chunk, n)
            before = camp.counts["generated" if kind == "program" else "mutants"]
            camp.chunk(kind, size, seed)
            done = camp.counts["generated" if kind == "program" else "mutants"] - before
            todo[i] = (kind, n - max(done, 1))
            seed += 1
            if time.perf_counter() - last_report > args.report:
                print(camp.summary(), flush=True)
                last_report = time.perf_counter()


if __name__ == "__main__":
    sys.exit(main())
