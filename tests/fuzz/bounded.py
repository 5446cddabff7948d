"""Run one compile in a forked child with a time bound, a memory cap and an audit log.

    bounded(fn, *args, seconds=10, megabytes=256, audit=False) -> Result

The child is killed at its time bound (a hang never stops the suite), its address space is
capped with RLIMIT_AS (a runaway allocation ends in MemoryError), its peak RSS growth is
measured (/proc/self/clear_refs + VmHWM), and with `audit=True` a `sys.addaudithook` hook
records every file it opens and anything it executes, spawns, imports, writes or deletes.
The hook lives only in the child: the test process is unaffected. Linux only (fork, /proc).
"""

from __future__ import annotations

import resource
import sys
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from shaderkit.diagnostics import ShaderkitError

SECONDS = 10.0
MEGABYTES = 256




@dataclass
class Result:
    kind: str  # ok | error (ShaderkitError) | crash | timeout | memory
    diagnostics: list[tuple[str, int, int, str]] = field(default_factory=list)  # code, line, col, message
    seconds: float = 0.0
    peak_mb: float = 0.0
    detail: str = ""
    events: list[tuple[str, str]] = field(default_factory=list)  # audit events (kind, first argument)
    value: Any = None

    @property
    def codes(self) -> list[str]:
        return [d[0] for d in self.diagnostics]

    def __str__(self) -> str:
        shown = "; ".join(f"{c} {ln}:{col} {m[:100]}" for c, ln, col, m in self.diagnostics[:4])
        return f"{self.kind} in {self.seconds:.2f} s, +{self.peak_mb:.0f} MB: {shown} {self.detail[-1500:]}"


def _status(field_name: str) -> float:
    """A /proc/self/status field in MB (Linux)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field_name + ":"):
                return int(line.split()[1]) / 1024.0
    return 0.0


AUDITED = ("open", "exec", "os.system", "subprocess.Popen", "os.posix_spawn", "os.exec", "os.fork", "os.forkpty",
           "os.spawn", "import", "os.remove", "os.rename", "os.mkdir", "shutil.rmtree", "socket.connect")


def _child(conn: Any, fn: Callable[..., Any], args: tuple, megabytes: float, audit: bool) -> None:
    events: list[tuple[str, str]] = []
    recording = [False]
    if audit:
        def hook(event: str, hargs: tuple) -> None:
            if recording[0] and event in AUDITED:
                events.append((event, str(hargs[0]) if hargs else ""))

        sys.addaudithook(hook)
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")  # reset the peak-RSS mark to the current RSS
    except OSError:
        pass
    rss0 = _status("VmRSS")
    limit = int((_status("VmSize") + 4 * megabytes) * 2**20)
    resource.setrlimit(resource.RLIMIT_AS, (limit, resource.RLIM_INFINITY))
    t0 = time.perf_counter()
    out: Result
    try:
        recording[0] = True
        value = fn(*args)
        recording[0] = False
        out = Result("ok", value=value)
    except ShaderkitError as exc:
        recording[0] = False
        out = Result("error", [(d.code, d.span.line, d.span.col, d.message) for d in exc.diagnostics])
    except MemoryError:
        recording[0] = False
        out = Result("memory", detail="MemoryError")
    except BaseException as exc:
        recording[0] = False
        out = Result("crash", detail="".join(traceback.format_exception(exc)))
    out.seconds = time.perf_counter() - t0
    out.peak_mb = max(0.0, _status("VmHWM") - rss0)
    out.events = events
    conn.send(out)
    conn.close()


def bounded(fn: Callable[..., Any], *args: Any, seconds: float = SECONDS, megabytes: float = MEGABYTES,
            audit: bool = False) -> Result:
    """Run `fn(*args)` in a forked child: killed after `seconds`, its address space capped."""
    import multiprocessing

    ctx = multiprocessing.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    p = ctx.Process(target=_child, args=(child, fn, args, megabytes, audit))
    t0 = time.perf_counter()
    p.start()
    child.close()
    if parent.poll(seconds):
        result = parent.recv()
    else:
        result = Result("timeout", seconds=time.perf_counter() - t0, detail=f"killed after {seconds:g} s")
    p.join(1)
    if p.is_alive():
        p.kill()
        p.join()
    return result
