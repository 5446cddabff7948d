"""Building many variants: compile, deduplicate, validate in parallel, cache, and write a manifest.

The main process compiles (cheap: modules are parsed once, `Effect.variant` re-checks only) and
ships validation to an executor. Validation is the expensive part — a glslangValidator process
per GLSL file, naga per WGSL module — so identical texts are validated once: the key is
`(target, stage, sha256(text))`. Each task carries everything it needs (the variant's
`Program` and the emitted outputs, no file paths), so any `concurrent.futures.Executor` works:
a local `ProcessPoolExecutor` (the default), or `dask.distributed.Client(...).get_executor()`
for a cluster.

Written layout (`write_build`):
    DIR/manifest.json
    DIR/files/<output name, its sha256[:16] before the extension>   e.g. relief.shade.glsl330.3f2a…c1.frag
Every distinct text is stored once; variants whose code is identical share the file.
Everything is written to temporaries first and renamed into place only when all of them were
written; `manifest.json` is replaced last, so a reader never sees a manifest naming a file
that is not there, and builds into one folder take turns (an OS lock on the folder).
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, Future, wait
from dataclasses import dataclass, field
from multiprocessing.context import BaseContext
from pathlib import Path

from shaderkit.api import Effect
from shaderkit.backends.text_safety import escape_lone_surrogates
from shaderkit.compiler import include_paths, load_modules, option_decls
from shaderkit.diagnostics import Diagnostic, ShaderkitError, Span
from shaderkit.emit import Output
from shaderkit.files import locked_folder, write_all
from shaderkit.frontend.modules import ModuleSet
from shaderkit.ir.nodes import Program
from shaderkit.variants.cache import VariantCache, cache_key
from shaderkit.variants.progress import Progress
from shaderkit.variants.space import VariantSpace, display_value, format_value, space_of
from shaderkit.version import __version__

__all__ = [
    "MANIFEST_FORMAT",
    "BuildResult",
    "EffectSource",
    "FileRecord",
    "SerialExecutor",
    "VariantBuild",
    "build_many",
    "build_variants",
    "hashed_name",
    "manifest",
    "validate_outputs",
    "variant_id",
    "write_build",
]

MANIFEST_FORMAT = "shaderkit-variants/1"


# ---- the effect being built --------------------------------------------------------------------


class EffectSource:
    """One effect: its modules parsed once, its options, and lazily its compiled variants.

    Nothing is type-checked until a variant is needed, so a fully cached build compiles nothing.
    """

    def __init__(self, modules: ModuleSet, include: Sequence[str] = (), effect: Effect | None = None):
        self.modules = modules
        self.include = list(include)
        self.path = modules.root.path
        self._effect = effect
        self._decls: dict | None = None

    @classmethod
    def from_file(cls, path: str | Path, include: Sequence[str] = ()) -> EffectSource:
        p = Path(path)
        try:
            text = p.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as e:
            diag = Diagnostic("E004", f"cannot read `{p}`: {e}", Span(str(p), 0, 0, 0, 0))
            raise ShaderkitError([diag]) from None
        folders = include_paths(include, str(p))  # (a bare string is one folder, not its letters)
        return cls(load_modules(text, str(p), folders), folders)

    @classmethod
    def from_effect(cls, effect: Effect) -> EffectSource:
        return cls(effect.modules, effect.include, effect)

    @property
    def name(self) -> str:
        return self.modules.root.stem  # what `Program.effect` is

    @property
    def sources(self) -> dict[str, str]:
        return self.modules.sources

    def space(self) -> VariantSpace:
        if self._decls is None:
            self._decls = option_decls(self.modules)
        return space_of(self.modules, self._decls)

    def variant(self, values: Mapping[str, object]) -> Effect:
        if self._effect is None:
            # the first compiled variant becomes the base the others derive from (one more parse,
            # paid only when something missed the cache)
            root = self.modules.root
            self._effect = Effect(root.text, root.path, dict(values), self.include)
            return self._effect
        return self._effect.variant(**values)


# ---- results -----------------------------------------------------------------------------------


def hashed_name(filename: str, sha256: str) -> str:
    """`relief.shade.glsl330.frag` -> `relief.shade.glsl330.<sha256[:16]>.frag`."""
    stem, dot, ext = filename.rpartition(".")
    return f"{stem}.{sha256[:16]}.{ext}" if dot else f"{filename}.{sha256[:16]}"


@dataclass
class FileRecord:
    target: str
    filename: str  # the name `shaderkit compile` gives it
    entry: str | None
    stage: str | None
    sha256: str
    text: str

    @property
    def path(self) -> str:
        """Where it is written, relative to the output folder."""
        return f"files/{hashed_name(self.filename, self.sha256)}"

    def to_json(self) -> dict:
        return {"path": self.path, "entry": self.entry, "stage": self.stage, "sha256": self.sha256}

    def to_cache(self) -> dict:
        return {"filename": self.filename, "entry": self.entry, "stage": self.stage, "sha256": self.sha256,
                "text": self.text}

    @classmethod
    def from_cache(cls, target: str, d: dict) -> FileRecord:
        return cls(target, d["filename"], d["entry"], d["stage"], d["sha256"], d["text"])


def variant_id(options: Mapping[str, object]) -> str:
    """`MODE=3,STEPS=64,SHADOW=true`: stable, readable, and what engines can key materials by."""
    return ",".join(f"{k}={format_value(v)}" for k, v in options.items())


@dataclass
class VariantBuild:
    effect: str
    source: str
    options: dict[str, object]
    files: dict[str, list[FileRecord]] = field(default_factory=dict)  # target -> its files
    reflection: dict | None = None
    from_cache: dict[str, bool] = field(default_factory=dict)
    failed: bool = False

    @property
    def id(self) -> str:
        return variant_id(self.options)


@dataclass
class BuildStats:
    variants: int = 0
    outputs: int = 0
    distinct_files: int = 0
    compiled: int = 0  # variants type-checked and emitted
    validated: int = 0  # distinct outputs validated
    cache_hits: int = 0
    cache_misses: int = 0
    cache_corrupt: int = 0
    workers: int = 0  # worker processes started (0: none, or the caller's executor)
    seconds: float = 0.0

    def to_json(self) -> dict:
        return dict(self.__dict__)


@dataclass
class BuildResult:
    targets: list[str]
    variants: list[VariantBuild]
    diagnostics: list[Diagnostic]
    stats: BuildStats
    spaces: dict[str, VariantSpace] = field(default_factory=dict)  # effect name -> its (narrowed) space

    @property
    def errors(self) -> list[Diagnostic]:
        return [d for d in self.diagnostics if d.severity == "error"]

    @property
    def ok(self) -> bool:
        return not self.errors


# ---- executors ---------------------------------------------------------------------------------


class SerialExecutor(Executor):
    """Runs each task at once in this process (`-j 1`, and tests that want no pool)."""

    def submit(self, fn, /, *args, **kwargs) -> Future:  # type: ignore[override]
        f: Future = Future()
        try:
            f.set_result(fn(*args, **kwargs))
        except BaseException as e:  # the caller sees it through f.result(), as with a pool
            f.set_exception(e)
        return f


# Modules a fresh worker needs; a forkserver imports them once and forks workers from there.
_PRELOAD = ["shaderkit.variants.build", "shaderkit.validate.run", "shaderkit.validate.glslang",
            "shaderkit.validate.naga"]


def _mp_context() -> BaseContext:
    """`fork` when it is safe, else `forkserver`.

    fork is the fast start (workers inherit the imported compiler) and needs no `__main__`
    guard in user scripts, but a wgpu device (or any thread) does not survive a fork: a
    process that already imported wgpu or runs threads gets forkserver workers instead.
    """
    import multiprocessing
    import sys
    import threading

    methods = multiprocessing.get_all_start_methods()
    if "fork" in methods and "wgpu" not in sys.modules and threading.active_count() == 1:
        return multiprocessing.get_context("fork")
    if "forkserver" in methods:
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(_PRELOAD)
        return ctx
    return multiprocessing.get_context("spawn")


# A worker's memory once it has validated both kinds (a forked interpreter with the compiler,
# glslangValidator's pipes, wgpu's naga device): measured ~55 MB resident, ~25 MB of it its own
# (library/parallax.py, -j 4 against -j 1), doubled for larger effects. `-j` is capped so that
# the workers fit in half the memory available when the pool starts (docs/variants.md).
WORKER_MEMORY = 128 * 2**20


def available_memory() -> int | None:
    """Bytes of memory available now (Linux: MemAvailable, and a cgroup v2 limit if lower);
    None where it can't be read, and then nothing is capped."""
    found: list[int] = []
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    found.append(int(line.split()[1]) * 1024)
                    break
    except (OSError, ValueError, IndexError):
        pass
    try:
        with open("/sys/fs/cgroup/memory.max", encoding="ascii") as f:
            limit = f.read().strip()
        if limit != "max":
            with open("/sys/fs/cgroup/memory.current", encoding="ascii") as f:
                found.append(max(0, int(limit) - int(f.read().strip())))
    except (OSError, ValueError):
        pass
    if not found:
        try:
            found.append(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
        except (AttributeError, ValueError, OSError):
            return None
    return min(found)


def memory_cap(requested: int, available: int | None = None) -> int:
    """`requested` workers, at most as many as fit in half of `available` (default: now)."""
    available = available_memory() if available is None else available
    if available is None:
        return requested
    return max(1, min(requested, available // 2 // WORKER_MEMORY))


def _ignore_sigint() -> None:
    """Each worker's initializer: Ctrl-C goes to the whole process group, and it is the main
    process that handles it (cancels what is queued, prints one line, exits 130); a worker
    would only print a KeyboardInterrupt traceback."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _copy_outcome(outer: Future, inner: Future) -> None:
    if inner.cancelled():
        outer.cancel()
    elif inner.exception() is not None:
        outer.set_exception(inner.exception())
    else:
        outer.set_result(inner.result())


class _LazyPool(Executor):
    """A ProcessPoolExecutor of at most `workers` processes that starts no more processes than
    it has tasks: tasks are held until there are `workers` of them (then the pool starts with
    `workers`) or until `start()` (then with one per task held). A fully cached build starts
    none. (`ProcessPoolExecutor` with fork starts all its processes on the first submit.)"""

    def __init__(self, workers: int):
        self.workers = workers
        self.started = 0  # processes the pool was started with
        self._pool: Executor | None = None
        self._held: list[tuple[Future, Callable, tuple, dict]] = []

    def submit(self, fn, /, *args, **kwargs) -> Future:  # type: ignore[override]
        if self._pool is not None:
            return self._pool.submit(fn, *args, **kwargs)
        f: Future = Future()
        self._held.append((f, fn, args, kwargs))
        if len(self._held) >= self.workers:
            self.start()
        return f

    def start(self) -> None:
        """Start the pool for the tasks held (if any) and hand them over."""
        if not self._held:
            return
        if self._pool is None:
            from concurrent.futures import ProcessPoolExecutor

            self.started = min(self.workers, len(self._held))
            self._pool = ProcessPoolExecutor(max_workers=self.started, mp_context=_mp_context(),
                                             initializer=_ignore_sigint)
        held, self._held = self._held, []
        for f, fn, args, kwargs in held:
            if f.set_running_or_notify_cancel():
                inner = self._pool.submit(fn, *args, **kwargs)
                inner.add_done_callback(lambda i, f=f: _copy_outcome(f, i))

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        held, self._held = self._held, []
        for f, *_ in held:
            f.cancel()
        if self._pool is not None:
            self._pool.shutdown(wait=wait, cancel_futures=cancel_futures)


def default_executor(jobs: int | None) -> Executor:
    """`jobs` workers (default: the CPUs), capped by memory (`memory_cap`); 1: this process."""
    n = memory_cap(jobs if jobs is not None else (os.cpu_count() or 1))
    return SerialExecutor() if n <= 1 else _LazyPool(n)


# ---- the worker side ---------------------------------------------------------------------------


def validate_outputs(items: Sequence[tuple[Program, Output]]) -> list[list[Diagnostic]]:
    """Validate each output (with its variant's program); runs in a worker, so it stays a plain
    importable function of picklable arguments. The GLSL outputs share glslangValidator
    processes (one thread: the workers are the parallelism)."""
    from shaderkit.validate import run

    return run.validate_outputs(items, workers=1)


# ---- building ----------------------------------------------------------------------------------


def _sha(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _diag_from_json(d: dict) -> Diagnostic:
    span = Span(d["file"], d["line"], d["col"], d["end_line"], d["end_col"])
    return Diagnostic(d["code"], d["message"], span, d.get("hint"), d.get("severity", "error"),
                      list(d.get("notes", [])))


def _note_variant(d: Diagnostic, effect: str, vid: str, others: int = 0) -> Diagnostic:
    more = f" (and {others} other variant{'s' if others != 1 else ''} with the same code)" if others else ""
    note = f"in variant {effect}[{vid}]{more}"
    return Diagnostic(d.code, d.message, d.span, d.hint, d.severity, [*d.notes, note])


@dataclass
class _Unit:
    """One distinct text to validate and everyone who shares it."""

    key: tuple[str, str | None, str]
    program: Program  # of the first variant that produced it (validation maps spans through it)
    output: Output
    users: list[tuple[int, str]] = field(default_factory=list)  # (variant index, target)
    diagnostics: list[Diagnostic] | None = None


class _Batcher:
    """Groups validation units into executor tasks.

    GLSL: small batches (each output is one glslangValidator process; batching only saves task
    overhead). WGSL: a process's first naga validation pays wgpu's start-up (~1.5 s here: cffi
    parsing wgpu.h, an adapter, a device), so WGSL goes to few tasks — one per two workers —
    instead of waking the validator in every worker.
    """

    GLSL_BATCH = 4

    def __init__(self, executor: Executor, workers: int, variants: int):
        self.executor = executor
        self.wgsl_batch = max(1, -(-variants // max(1, workers // 2)))
        self.open: dict[str, list[_Unit]] = {"wgsl": [], "other": []}
        self.pending: dict[Future, list[_Unit]] = {}

    def add(self, u: _Unit) -> None:
        kind = "wgsl" if u.key[0] == "wgsl" else "other"
        batch = self.open[kind]
        batch.append(u)
        if len(batch) >= (self.wgsl_batch if kind == "wgsl" else self.GLSL_BATCH):
            self._submit(kind)

    def flush(self) -> None:
        for kind in self.open:
            if self.open[kind]:
                self._submit(kind)

    def _submit(self, kind: str) -> None:
        batch, self.open[kind] = self.open[kind], []
        fut = self.executor.submit(validate_outputs, [(u.program, u.output) for u in batch])
        self.pending[fut] = batch


def build_variants(effect: Effect | EffectSource, variants: Sequence[Mapping[str, object]] | None = None,
                   targets: Sequence[str] = ("glsl330", "wgsl"), *, executor: Executor | None = None,
                   jobs: int | None = None, cache: VariantCache | None = None,
                   progress: Progress | None = None, validate: bool = True) -> BuildResult:
    """Compile and validate `variants` of `effect` (default: every reachable one) for `targets`.

    `executor` is any `concurrent.futures.Executor` (it is not shut down); without one, a
    process pool of `jobs` workers (default `os.cpu_count()`) is started if anything needs
    validating. `cache=None` disables caching.
    """
    src = effect if isinstance(effect, EffectSource) else EffectSource.from_effect(effect)
    space = src.space()
    chosen = list(variants) if variants is not None else space.enumerate()
    return build_many([(src, chosen, space)], targets, executor=executor, jobs=jobs, cache=cache,
                      progress=progress, validate=validate)


def build_many(effects: Sequence[tuple[EffectSource, Sequence[Mapping[str, object]], VariantSpace | None]],
               targets: Sequence[str], *, executor: Executor | None = None, jobs: int | None = None,
               cache: VariantCache | None = None, progress: Progress | None = None,
               validate: bool = True) -> BuildResult:
    """`build_variants` for several effects at once: one pool, one progress bar."""
    t0 = time.perf_counter()
    targets = list(targets)
    progress = progress or Progress(enabled=False)
    stats = BuildStats()
    diagnostics: list[Diagnostic] = []
    builds: list[VariantBuild] = []
    owners: list[EffectSource] = []
    keys: dict[tuple[int, str], str] = {}
    spaces: dict[str, VariantSpace] = {}
    cached_warnings: set[tuple] = set()

    # 1. the cache: a hit needs no compiling, no validating
    for src, chosen, space in effects:
        if space is not None:
            spaces[src.name] = space
        for values in chosen:
            vb = VariantBuild(src.name, src.path, dict(values))
            idx = len(builds)
            builds.append(vb)
            owners.append(src)
            for t in targets:
                key = cache_key(src.sources, src.path, vb.options, t)
                keys[(idx, t)] = key
                payload = cache.get(key) if cache is not None else None
                if payload is not None and (payload.get("validated") or not validate):
                    vb.files[t] = [FileRecord.from_cache(t, o) for o in payload["outputs"]]
                    vb.reflection = vb.reflection or payload["reflection"]
                    vb.from_cache[t] = True
                    for dj in payload.get("diagnostics", []):  # warnings (errors are never cached)
                        sig = (dj["code"], dj["message"], dj["file"], dj["line"], dj["col"])
                        if sig not in cached_warnings:
                            cached_warnings.add(sig)
                            diagnostics.append(_diag_from_json(dj))
    stats.variants = len(builds)
    progress.start(len(builds))

    # 2. compile what missed; hand each distinct text to the executor (in batches) as soon as it exists
    own_executor = executor is None
    ex = executor if executor is not None else default_executor(jobs)
    workers = getattr(ex, "workers", None) or jobs or getattr(ex, "_max_workers", None) or os.cpu_count() or 1
    to_compile = sum(1 for vb in builds if not all(vb.from_cache.get(t) for t in targets))
    batcher = _Batcher(ex, workers, to_compile)
    units: dict[tuple[str, str | None, str], _Unit] = {}
    waiting: dict[int, set[tuple]] = {}  # variant -> the texts it still waits for (progress only)
    compile_errors: list[Diagnostic] = []

    def settle(u: _Unit, diags: list[Diagnostic]) -> None:
        u.diagnostics = diags
        for idx in {i for i, _ in u.users}:
            keys = waiting.get(idx)
            if keys is not None:
                keys.discard(u.key)
                if not keys:
                    del waiting[idx]
                    progress.advance()

    try:
        for idx, vb in enumerate(builds):
            missing = [t for t in targets if not vb.from_cache.get(t)]
            if not missing:
                progress.advance()
                continue
            try:
                ev = owners[idx].variant(vb.options)
                vb.reflection = ev.reflection
                fresh: list[_Unit] = []
                for t in missing:
                    recs = []
                    for o in ev.outputs(t):
                        text = o.emitted.text
                        rec = FileRecord(t, o.filename, o.entry, o.stage, _sha(text), text)
                        recs.append(rec)
                        ukey = (t, o.stage, rec.sha256)
                        unit = units.get(ukey)
                        if unit is None:
                            unit = units[ukey] = _Unit(ukey, ev.program, o)
                            fresh.append(unit)
                        unit.users.append((idx, t))
                    vb.files[t] = recs
                    vb.from_cache[t] = False
                stats.compiled += 1
            except ShaderkitError as e:
                vb.failed = True
                compile_errors.extend(_note_variant(d, vb.effect, vb.id) for d in e.diagnostics)
                progress.advance()
                continue
            open_keys = {u.key for t in missing for u in (units[(t, r.stage, r.sha256)] for r in vb.files[t])
                         if u.diagnostics is None}
            if open_keys:
                waiting[idx] = open_keys
            else:
                progress.advance()
            for u in fresh:
                if validate:
                    batcher.add(u)
                else:
                    settle(u, [])
        batcher.flush()
        if isinstance(ex, _LazyPool):
            ex.start()  # the tasks it held back, with no more processes than there are of them
        # 3. collect validation results as they finish
        while batcher.pending:
            done, _ = wait(list(batcher.pending), return_when=FIRST_COMPLETED)
            for fut in done:
                batch = batcher.pending.pop(fut)
                try:
                    found = fut.result()
                except Exception as e:  # a validator that cannot run at all (not installed, no adapter)
                    span = Span(builds[batch[0].users[0][0]].source, 1, 1, 1, 1)
                    err = Diagnostic("E709", f"validation could not run: {type(e).__name__}: {e}", span,
                                     "install the validators (see docs/variants.md) or pass --no-validate")
                    found = [[err] for _ in batch]
                for u, ds in zip(batch, found, strict=True):
                    settle(u, list(ds))
                stats.validated += len(batch)
    finally:
        if own_executor:
            ex.shutdown(wait=True, cancel_futures=True)
        progress.finish()
    stats.workers = getattr(ex, "started", 0) if isinstance(ex, _LazyPool) else 0

    # 4. validation verdicts back to every variant that shares a text; cache what is clean
    diagnostics.extend(compile_errors)
    unit_of: dict[tuple[int, str], list[_Unit]] = {}
    for u in units.values():
        first_idx = u.users[0][0]
        if u.diagnostics:
            variants_sharing = len({i for i, _ in u.users})
            for d in u.diagnostics:
                diagnostics.append(_note_variant(d, builds[first_idx].effect, builds[first_idx].id,
                                                 variants_sharing - 1))
        for user in u.users:
            unit_of.setdefault(user, []).append(u)
    for idx, vb in enumerate(builds):
        if vb.failed:
            continue
        for t in targets:
            if vb.from_cache.get(t):
                continue
            us = unit_of.get((idx, t), [])
            ds = [d for u in us for d in (u.diagnostics or [])]
            if any(d.severity == "error" for d in ds):
                vb.failed = True
                continue
            if cache is not None:
                options = {k: [type(v).__name__, repr(v)] for k, v in vb.options.items()}
                payload = {"target": t, "options": options,
                           "outputs": [r.to_cache() for r in vb.files[t]], "reflection": vb.reflection,
                           "diagnostics": [d.to_json() for d in ds], "validated": validate,
                           "compiler": f"shaderkit {__version__}"}
                cache.put(keys[(idx, t)], payload)

    distinct = {r.path for vb in builds for recs in vb.files.values() for r in recs}
    stats.outputs = sum(len(recs) for vb in builds for recs in vb.files.values())
    stats.distinct_files = len(distinct)
    if cache is not None:
        stats.cache_hits, stats.cache_misses = cache.stats.hits, cache.stats.misses
        stats.cache_corrupt = cache.stats.corrupt
    stats.seconds = time.perf_counter() - t0
    return BuildResult(targets, builds, diagnostics, stats, spaces)


# ---- the manifest ------------------------------------------------------------------------------


def _space_json(space: VariantSpace | None) -> dict:
    if space is None:
        return {}
    return {
        "options": [
            {"name": d.name, "type": d.kind, "default": display_value(d.default),
             "values": [display_value(v) for v in d.values],
             **({"choices": [display_value(v) for v in d.choices]} if d.choices is not None else {})}
            for d in space.options.values()
        ],
        "constraints": [{"expr": c.text, "origin": c.origin,
                         **({"line": c.span.line} if c.origin == "requires" else {})}
                        for c in space.constraints],
        "combinations": space.size,
    }


def manifest(result: BuildResult, packages: Mapping[str, Mapping[str, str]] | None = None) -> dict:
    """The manifest as a dict: deterministic (no timings, no cache state), so a warm rebuild
    writes the very same bytes as the cold one."""
    effects: dict[str, dict] = {}
    for vb in result.variants:
        e = effects.get(vb.effect)
        if e is None:
            e = effects[vb.effect] = {"effect": vb.effect, "source": vb.source,
                                      **_space_json(result.spaces.get(vb.effect)), "variants": []}
            if packages and vb.effect in packages:
                e["packages"] = dict(packages[vb.effect])
        e["variants"].append({
            "id": vb.id,
            "options": {k: display_value(v) for k, v in vb.options.items()},
            "files": {t: [r.to_json() for r in vb.files.get(t, [])] for t in result.targets},
            "reflection": vb.reflection,
        })
    for e in effects.values():
        e["reachable"] = len(e["variants"])
    return {
        "format": MANIFEST_FORMAT,
        "compiler": f"shaderkit {__version__}",
        "targets": list(result.targets),
        "layout": "files/<output name with the first 16 hex digits of its sha256 before the extension>; "
                  "each distinct text is stored once",
        "effects": list(effects.values()),
        "distinct_files": result.stats.distinct_files,
    }


# ---- writing -----------------------------------------------------------------------------------


def _files_of(old_manifest: Path) -> set[str]:
    """What a previous build in this folder wrote (so it can be pruned), or nothing."""
    try:
        m = json.loads(old_manifest.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return set()
    if not isinstance(m, dict) or m.get("format") != MANIFEST_FORMAT:
        return set()
    out: set[str] = set()
    for e in m.get("effects", []):
        out.update(e.get("packages", {}).values())
        for v in e.get("variants", []):
            for recs in v.get("files", {}).values():
                out.update(r["path"] for r in recs if isinstance(r, dict) and "path" in r)
    return out


def write_build(result: BuildResult, out_dir: str | Path,
                extra_files: Mapping[str, str] | None = None,
                packages: Mapping[str, Mapping[str, str]] | None = None,
                warn: Callable[[str], None] | None = None,
                waiting: Callable[[], object] | None = None) -> Path:
    """Write `result` (which must be ok) into `out_dir`; returns the manifest's path.

    Builds into one folder take turns (an OS lock on it, `shaderkit.files.locked_folder`;
    `waiting` is called if another holds it). Every file is written or none: a folder that
    can't be written raises `shaderkit.files.OutputError`.

    `extra_files` are more files (relative path -> text), e.g. the packages; `packages` says which
    package file belongs to which effect, for the manifest.
    """
    if not result.ok:
        raise ValueError("refusing to write a build with errors")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        diag = Diagnostic("E710", f"`{out}` exists and is not a folder", Span(str(out), 0, 0, 0, 0))
        raise ShaderkitError([diag])
    files: dict[str, str] = {}
    for vb in result.variants:
        for recs in vb.files.values():
            for r in recs:
                files[r.path] = r.text
    for rel, text in (extra_files or {}).items():
        files[rel] = text
    files["manifest.json"] = json_text(manifest(result, packages), depth=4)  # one line per variant
    data = {rel: text.encode("utf-8") for rel, text in files.items()}

    # one build at a time into a folder: the lock covers reading the old manifest (what is
    # stale) through the last rename, so concurrent builds can't prune each other's files
    with locked_folder(out, waiting):
        old = _files_of(out / "manifest.json")
        # a rebuild only touches what changed (a warm rebuild writes nothing at all)
        changed = {out / rel: b for rel, b in data.items() if rel != "manifest.json" and not _holds(out / rel, b)}
        if not _holds(out / "manifest.json", data["manifest.json"]):
            changed[out / "manifest.json"] = data["manifest.json"]  # last: it names only present files
        stale = old - set(data)
        if not changed and not stale:
            return out / "manifest.json"
        write_all(changed, public=True)  # every file or none (OutputError: none)
        for rel in stale:
            try:
                (out / rel).unlink()
            except FileNotFoundError:
                pass
            except OSError as e:
                if warn:
                    warn(f"cannot remove stale {out / rel}: {e}")
    return out / "manifest.json"


def _holds(path: Path, data: bytes) -> bool:
    """Whether `path` already has exactly these bytes."""
    try:
        return path.stat().st_size == len(data) and path.read_bytes() == data
    except OSError:
        return False


def json_text(obj: object, depth: int = 2, indent: str = "  ") -> str:
    """JSON indented for its first `depth` levels and compact below.

    The manifest has one line per variant this way: readable, diffable, and written by the C
    encoder (`json.dumps(indent=...)` falls back to the pure-Python one, ~10x slower here).
    """
    def dump(o: object, level: int) -> str:
        if level >= depth or not isinstance(o, dict | list) or not o:
            return json.dumps(o, ensure_ascii=False)
        pad, inner = indent * level, indent * (level + 1)
        if isinstance(o, dict):
            items = [f"{inner}{json.dumps(k, ensure_ascii=False)}: {dump(v, level + 1)}" for k, v in o.items()]
            return "{\n" + ",\n".join(items) + f"\n{pad}}}"
        return "[\n" + ",\n".join(f"{inner}{dump(v, level + 1)}" for v in o) + f"\n{pad}]"
    return escape_lone_surrogates(dump(obj, 0)) + "\n"  # (a file name's undecodable bytes)
