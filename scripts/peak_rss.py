"""Peak summed resident memory (RSS, and PSS) of a command and all its descendants, sampled
every 20 ms through /proc (Linux). Used for the `-j` figures in docs/variants.md:

    python scripts/peak_rss.py shaderkit variants library/fade.py -t glsl330,wgsl -o /tmp/o --no-cache -j 64
"""

from __future__ import annotations

import os
import subprocess
import sys
import time


def tree(root: int) -> list[int]:
    kids: dict[int, list[int]] = {}
    for p in os.listdir("/proc"):
        if p.isdigit():
            try:
                with open(f"/proc/{p}/stat") as f:
                    kids.setdefault(int(f.read().rsplit(")", 1)[1].split()[1]), []).append(int(p))
            except (OSError, ValueError, IndexError):
                pass
    out, todo = [], [root]
    while todo:
        q = todo.pop()
        out.append(q)
        todo.extend(kids.get(q, []))
    return out


def memory(pid: int) -> tuple[int, int]:
    """(RSS, PSS) in kB."""
    try:
        with open(f"/proc/{pid}/smaps_rollup") as f:
            d = {line.split(":")[0]: int(line.split()[1]) for line in f if line.split(":")[0] in ("Rss", "Pss")}
        return d.get("Rss", 0), d.get("Pss", 0)
    except (OSError, ValueError, IndexError):
        return 0, 0


def main() -> int:
    p = subprocess.Popen(sys.argv[1:], stdout=subprocess.DEVNULL)
    peak_rss = peak_pss = peak_n = 0
    while p.poll() is None:
        pids = tree(p.pid)
        m = [memory(q) for q in pids]
        peak_rss = max(peak_rss, sum(r for r, _ in m))
        peak_pss = max(peak_pss, sum(s for _, s in m))
        peak_n = max(peak_n, len(pids))
        time.sleep(0.02)
    print(f"rc={p.returncode} peak processes={peak_n} peak RSS sum={peak_rss / 1024:.0f} MB "
          f"peak PSS sum={peak_pss / 1024:.0f} MB")
    return p.returncode


if __name__ == "__main__":
    sys.exit(main())
