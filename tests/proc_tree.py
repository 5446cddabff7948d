"""How many processes descend from a pid, read from /proc: for the tests that watch a command's
workers and validator processes (interrupts, worker counts)."""

from __future__ import annotations

import os


def descendants(root: int) -> int:
    kids: dict[int, list[int]] = {}
    for p in os.listdir("/proc"):
        if p.isdigit():
            try:
                with open(f"/proc/{p}/stat") as f:
                    ppid = int(f.read().rsplit(")", 1)[1].split()[1])
            except (OSError, ValueError, IndexError):
                continue
            kids.setdefault(ppid, []).append(int(p))
    n, todo = 0, list(kids.get(root, []))
    while todo:
        q = todo.pop()
        n += 1
        todo.extend(kids.get(q, []))
    return n
