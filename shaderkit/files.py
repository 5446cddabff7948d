"""Writing a file so that a reader sees the old one or the whole new one, never half of it.

The CLI's outputs, the variant and render caches, the dataclass cache and rendered pictures all
go through `write_atomically`. No `tempfile` import: it pulls in shutil, bz2, lzma and random,
which a cold `shaderkit compile` would pay for.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO


def write_atomically(path: Path | str, data: bytes | str | Callable[[BinaryIO], object], *,
                     public: bool = False) -> None:
    """Write `data` (bytes, text as UTF-8, or a function writing to the open binary file) to a
    new temporary next to `path`, then rename it over `path`; on any failure the temporary is
    removed and the error raised. The file is private (0600, as `tempfile.mkstemp` makes it)
    unless `public`, which gives it the permissions an ordinary new file would have."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = _temporary_next_to(path)
    try:
        with os.fdopen(fd, "wb") as f:
            if callable(data):
                data(f)
            else:
                f.write(data.encode("utf-8") if isinstance(data, str) else data)
        if public:
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _temporary_next_to(path: Path) -> tuple[int, str]:
    """A new file `.<name>.<pid>.<n>.tmp` beside `path`, created exclusively with mode 0600."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0)
    for n in range(10_000):
        tmp = str(path.parent / f".{path.name}.{os.getpid()}.{n}.tmp")
        try:
            return os.open(tmp, flags, 0o600), tmp
        except FileExistsError:
            continue
    raise FileExistsError(f"no free temporary name next to {path}")
