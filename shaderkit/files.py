"""Writing a file so that a reader sees the old one or the whole new one, never half of it.

The CLI's outputs, the variant and render caches, the dataclass cache and rendered pictures all
go through `write_atomically`. No `tempfile` import: it pulls in shutil, bz2, lzma and random,
which a cold `shaderkit compile` would pay for.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import BinaryIO


def _fill(fd: int, tmp: str, data: bytes | str | Callable[[BinaryIO], object], public: bool) -> None:
    """Write `data` (bytes, str as UTF-8, or a callable given the open file) into the temporary
    `fd` / `tmp`; `public`: the permissions an ordinary new file would have, not 0600."""
    with os.fdopen(fd, "wb") as f:
        if callable(data):
            data(f)
        else:
            f.write(data.encode("utf-8") if isinstance(data, str) else data)
    if public:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)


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
        _fill(fd, tmp, data, public)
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


# ---- all-or-nothing output, and one build at a time into a folder ---------------------------


class OutputError(Exception):
    """A path the user named can't be written (not a folder, no permission, a full disk ...):
    the user's environment, not a shaderkit bug. The message names the path and the OS's reason;
    nothing of the output was left behind."""

    def __init__(self, path: Path | str, reason: str):
        super().__init__(f"cannot write {path}: {reason}")
        self.path = str(path)
        self.reason = reason


def os_reason(e: OSError) -> str:
    """`No space left on device`, `Not a directory` ...: the OS's words, without Python's."""
    return e.strerror or str(e) or type(e).__name__


def write_all(files: Mapping[Path, bytes | str | Callable[[BinaryIO], object]], *, public: bool = True) -> None:
    """Write every file or none: each to a temporary next to it first, then all renamed into
    place; on any failure every temporary (and every folder this call created) is removed and an
    `OutputError` naming the path is raised. (A rename that fails after others succeeded can't
    be undone; renames within a folder don't run out of space or permissions midway.)"""
    made_dirs: list[Path] = []
    temporaries: list[tuple[str, Path]] = []
    current: Path | None = None  # the file being written; None while making folders
    try:
        for path, data in files.items():
            path = Path(path)
            current = None
            made_dirs.extend(_make_folders(path.parent))
            current = path
            fd, tmp = _temporary_next_to(path)
            temporaries.append((tmp, path))
            _fill(fd, tmp, data, public)
        for _, path in temporaries:  # (a rename onto a folder fails: find it before renaming any)
            current = path
            _replaceable(path)
        for tmp, path in temporaries:
            current = path
            os.replace(tmp, path)
        temporaries = []
    except BaseException as e:
        for tmp, _ in temporaries:
            try:
                os.unlink(tmp)
            except OSError:
                pass
        for d in reversed(made_dirs):
            try:
                d.rmdir()
            except OSError:
                pass
        if isinstance(e, OSError):
            raise OutputError(current or e.filename or "the output", os_reason(e)) from None
        raise


def _replaceable(path: Path) -> None:
    """Raise the OSError a rename onto `path` would give when `path` is a folder."""
    if path.is_dir() and not path.is_symlink():
        raise IsADirectoryError(21, "Is a directory", str(path))


def _make_folders(folder: Path) -> list[Path]:
    """Create `folder` and its missing parents; the ones created, outermost first. A path
    through a regular file, or an existing non-folder, raises the OSError naming it."""
    missing: list[Path] = []
    p = folder
    while not p.is_dir():
        if p.exists() or p.is_symlink():
            why = "it exists and is not a folder" if p == folder else f"{p} is not a folder"
            raise NotADirectoryError(20, why, str(folder))
        missing.append(p)
        if p.parent == p:
            break
        p = p.parent
    made: list[Path] = []
    for d in reversed(missing):
        try:
            d.mkdir()
            made.append(d)
        except FileExistsError:
            if not d.is_dir():
                raise
    return made


def output_folder_error(folder: Path | str) -> OutputError | None:
    """Why `folder` can't take output, found before any work: it (or a parent) is not a
    folder, or it can't be created or written. None when it can."""
    p = Path(folder)
    probe = p
    try:
        while not probe.exists() and not probe.is_symlink() and probe.parent != probe:
            probe = probe.parent
    except OSError as e:  # a name too long, a loop of links ...
        return OutputError(folder, os_reason(e))
    if probe.exists() and not probe.is_dir():
        return OutputError(folder, "it exists and is not a folder" if probe == p else f"{probe} is not a folder")
    if not os.access(probe, os.W_OK | os.X_OK):
        return OutputError(folder, "Permission denied" if probe == p else f"Permission denied ({probe})")
    return None


@contextmanager
def locked_folder(folder: Path | str, waiting: Callable[[], object] | None = None) -> Iterator[Path]:
    """Hold an exclusive OS lock on the output folder `folder` (created if missing) while
    writing into it, so that concurrent builds into one folder (processes or threads) take
    turns instead of mixing their files. `waiting` is called once if another build holds it.

    POSIX: `flock` on the folder itself (no lock file is left in the output). Windows:
    `msvcrt.locking` on `folder/.shaderkit.lock`. The folder is removed again if this call
    created it and nothing was written into it.
    """
    p = Path(folder)
    try:
        made = _make_folders(p)
    except OSError as e:
        raise OutputError(e.filename or p, os_reason(e)) from None
    try:
        with _lock(p, waiting):
            yield p
    finally:
        for d in reversed(made):
            try:
                d.rmdir()  # (fails, as wanted, once anything is inside)
            except OSError:
                pass


def _flock(fcntl, folder: Path, waiting: Callable[[], object] | None) -> int:
    """An open descriptor of `folder` holding its exclusive `flock`."""
    while True:
        try:
            fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | getattr(os, "O_CLOEXEC", 0))
        except OSError as e:
            raise OutputError(folder, os_reason(e)) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            if waiting is not None:
                waiting()
                waiting = None
            fcntl.flock(fd, fcntl.LOCK_EX)
        try:  # the folder locked may have been removed (and made again) while this one waited
            if os.path.samestat(os.fstat(fd), os.stat(folder)):
                return fd
        except FileNotFoundError:
            pass
        os.close(fd)
        _make_folders(folder)


@contextmanager
def _lock(folder: Path, waiting: Callable[[], object] | None) -> Iterator[None]:
    try:
        import fcntl
    except ImportError:  # Windows
        fcntl = None  # type: ignore[assignment]
    if fcntl is not None:
        fd = _flock(fcntl, folder, waiting)
        try:
            yield
        finally:
            os.close(fd)  # releases the lock
        return
    import msvcrt  # pragma: no cover - Windows only

    lock_path = folder / ".shaderkit.lock"
    try:
        fd = os.open(lock_path, os.O_RDWR | os.O_CREAT, 0o666)
    except OSError as e:
        raise OutputError(lock_path, os_reason(e)) from None
    try:
        try:
            msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
        except OSError:
            if waiting is not None:
                waiting()
            while True:
                try:
                    msvcrt.locking(fd, msvcrt.LK_LOCK, 1)  # (retries for ~10 s, then raises)
                    break
                except OSError:
                    continue
        try:
            yield
        finally:
            os.lseek(fd, 0, os.SEEK_SET)
            msvcrt.locking(fd, msvcrt.LK_UNLCK, 1)
    finally:
        os.close(fd)


@contextmanager
def staged_folder(folder: Path | str) -> Iterator[Path]:
    """For outputs written one by one as a command goes (crossval's images, render's frames):
    yields an empty staging folder beside `folder` to write into; when the block ends normally
    its files are moved into `folder` (made if missing, under `locked_folder`), and when it
    raises, the staging folder (and any folder made for it) is removed, so nothing is left
    behind. An OSError from the block comes out as `OutputError` naming `folder`."""
    target = Path(folder)
    problem = output_folder_error(target)
    if problem is not None:
        raise problem
    try:
        made = _make_folders(target.parent)
        staging = _new_folder_next_to(target)
    except OSError as e:
        raise OutputError(target, os_reason(e)) from None
    try:
        try:
            yield staging
        except OSError as e:
            rel = _inside(e.filename, staging)
            raise OutputError(target / rel if rel is not None else e.filename or target, os_reason(e)) from None
        with locked_folder(target):
            moves = [(src, target / src.relative_to(staging)) for src in sorted(staging.rglob("*"))
                     if not src.is_dir()]
            for _, dest in moves:  # (as in write_all: a folder in the way is found before any move)
                try:
                    _replaceable(dest)
                except OSError as e:
                    raise OutputError(dest, os_reason(e)) from None
            for src, dest in moves:
                try:
                    _make_folders(dest.parent)
                    os.replace(src, dest)
                except OSError as e:
                    raise OutputError(dest, os_reason(e)) from None
    except BaseException:
        _remove_tree(staging)
        for d in reversed(made):
            try:
                d.rmdir()
            except OSError:
                pass
        raise
    _remove_tree(staging)


def _inside(name: object, folder: Path) -> Path | None:
    """`name` relative to `folder` when it is a path inside it."""
    try:
        return Path(str(name)).relative_to(folder) if name else None
    except ValueError:
        return None


def _new_folder_next_to(path: Path) -> Path:
    for n in range(10_000):
        p = path.parent / f".{path.name}.{os.getpid()}.{n}.staging"
        try:
            p.mkdir(mode=0o700)
            return p
        except FileExistsError:
            continue
    raise FileExistsError(f"no free staging name next to {path}")


def _remove_tree(folder: Path) -> None:
    """Remove a staging folder and what is in it (no shutil: see the module's docstring)."""
    if not folder.exists():
        return
    for p in sorted(folder.rglob("*"), key=lambda q: len(q.parts), reverse=True):
        try:
            p.rmdir() if p.is_dir() and not p.is_symlink() else p.unlink()
        except OSError:
            pass
    try:
        folder.rmdir()
    except OSError:
        pass
