"""One thread that owns a resource bound to a thread (an OpenGL context): `OwnerThread`.

An EGL context is current in one thread at a time, and moderngl's objects are not thread-safe,
so every piece of GL work runs on this one thread, whichever thread asked for it; callers wait
for the result (or the exception) of their own job. A call made on the owner thread itself
(from a job) runs at once. After a `fork()` the child starts its own thread on first use (the
parent's thread does not exist there).
"""

from __future__ import annotations

import atexit
import os
import queue
import threading
from collections.abc import Callable
from concurrent.futures import Future
from typing import Any, TypeVar

__all__ = ["OwnerThread"]

T = TypeVar("T")
_STOP = object()


class OwnerThread:
    def __init__(self, name: str, on_fork: Callable[[], None] | None = None) -> None:
        self.name = name
        self._lock = threading.Lock()
        self._queue: queue.SimpleQueue[Any] = queue.SimpleQueue()
        self._thread: threading.Thread | None = None
        self._on_fork = on_fork
        os.register_at_fork(after_in_child=self._forked)
        atexit.register(self.stop)

    def call(self, fn: Callable[..., T], *args: Any) -> T:
        """`fn(*args)` on the owner thread; its result, or its exception re-raised here."""
        if threading.current_thread() is self._thread:
            return fn(*args)
        fut: Future[T] = Future()
        self._queue.put((fut, fn, args))
        self._ensure()
        return fut.result()

    def post(self, fn: Callable[[], Any]) -> None:
        """Run `fn()` on the owner thread later, without waiting (only if the thread runs).
        `SimpleQueue.put` is safe from a finalizer or a signal handler on any thread."""
        if self._thread is not None:
            self._queue.put((None, fn, ()))

    def _ensure(self) -> None:
        if self._thread is not None:
            return
        with self._lock:
            if self._thread is None:
                t = threading.Thread(target=self._loop, name=self.name, daemon=True)
                t.start()
                self._thread = t

    def _loop(self) -> None:
        while True:
            item = self._queue.get()
            if item is _STOP:
                return
            fut, fn, args = item
            if fut is not None and not fut.set_running_or_notify_cancel():
                continue
            try:
                result = fn(*args)
            except BaseException as exc:  # noqa: BLE001 - handed to the caller, who re-raises it
                if fut is not None:
                    fut.set_exception(exc)
            else:
                if fut is not None:
                    fut.set_result(result)

    def stop(self) -> None:
        """Finish the queued jobs and end the thread (at interpreter exit)."""
        t = self._thread
        if t is not None and t.is_alive() and threading.current_thread() is not t:
            self._queue.put(_STOP)
            t.join(timeout=5.0)

    def _forked(self) -> None:
        self._lock = threading.Lock()
        self._queue = queue.SimpleQueue()
        self._thread = None
        if self._on_fork is not None:
            self._on_fork()
