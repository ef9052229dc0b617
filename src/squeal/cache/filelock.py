"""One writer at a time per cache entry, across processes, leaving no lock files behind.

The book's caches under :data:`squeal.paths.GENERATED` (the stand-in campaign,
:mod:`squeal.book.standin`; the result cache, :mod:`squeal.cache.memo`) are filled by chapters
running in
parallel processes. Each entry is guarded by an exclusive ``flock`` on a lock file beside it:
the first process makes the entry, the others wait and then read it.

:func:`entry_lock` removes its lock file when it is released, so a finished build leaves only
the entries. Removing a lock file that other processes may be waiting on is safe with one check
on taking it: the holder unlinks the file *while it still holds the lock*; a process that was
waiting on the old file gets that (now nameless) file's lock, sees that the path names another
file or none, and takes the lock again on the current one. So at any moment at most one
process holds the lock of a path. A lock file left by a killed process is simply taken and
removed by the next user; :func:`remove_unused_locks` removes those no process holds.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
from collections.abc import Iterable, Iterator
from pathlib import Path


def _names_this_file(path: Path, fd: int) -> bool:
    """True when ``path`` is the open file ``fd`` (same device and inode)."""
    try:
        here = os.stat(path)
    except FileNotFoundError:
        return False
    there = os.fstat(fd)
    return (here.st_dev, here.st_ino) == (there.st_dev, there.st_ino)


@contextlib.contextmanager
def entry_lock(path) -> Iterator[None]:
    """Hold the exclusive lock of ``path`` (created if absent) for the ``with`` block; the file
    is removed when the block is left (module docstring).

    >>> import tempfile
    >>> lock = Path(tempfile.mkdtemp()) / ".entry.lock"
    >>> with entry_lock(lock):
    ...     lock.exists()
    True
    >>> lock.exists()
    False
    """
    path = Path(path)
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)
            if _names_this_file(path, fd):
                break
        except BaseException:
            os.close(fd)
            raise
        os.close(fd)  # the file was removed while we waited: lock the current one
    try:
        yield
    finally:
        try:
            with contextlib.suppress(FileNotFoundError):
                path.unlink()  # still holding the lock
        finally:
            os.close(fd)  # releases it


def remove_unused_locks(paths: Iterable) -> list[Path]:
    """Remove each lock file of ``paths`` that no process holds (one left by a killed process,
    or by an older version of this module); returns those removed."""
    removed = []
    for p in map(Path, paths):
        try:
            fd = os.open(p, os.O_RDWR | os.O_CLOEXEC)
        except FileNotFoundError:
            continue
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                continue  # in use
            if _names_this_file(p, fd):
                p.unlink()
                removed.append(p)
        finally:
            os.close(fd)
    return removed
