"""Writing outputs without ever damaging an input or an earlier output.

Three guarantees every ``squeal`` command relies on:

- **No clash.** :func:`check_outputs` is called before anything is read: every output path is
  resolved (:func:`os.path.realpath`, and device + inode for hard links) and compared with every
  input and with the other outputs; a clash, an output that is a directory, a missing or
  non-directory parent and an over-long name are refused with one line.
- **Atomic replacement.** :func:`atomic_output` writes to a temporary file in the target's own
  directory (so the final :func:`os.replace` is a rename on one file system), flushes and fsyncs
  it, then replaces the target and fsyncs the directory. On any error or signal the temporary
  is removed and an earlier output stays exactly as it was. The temporary's name starts with a
  dot and ends in ``.tmp``, so even a run killed with SIGKILL leaves nothing a later run takes
  for an output.
- **Signals.** :func:`handle_signals` turns SIGINT and SIGTERM into :class:`Interrupted`, which
  unwinds the stack (removing temporaries) and which the command line reports as one line,
  ``squeal: interrupted``, with exit status 128 + signal number (130, 143).
"""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
import signal
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path

from squeal.errors import SquealError

#: Suffix of every temporary file or folder (never a name squeal reads by itself).
TEMP_SUFFIX = ".tmp"


class Interrupted(BaseException):
    """SIGINT or SIGTERM arrived; unwinds like KeyboardInterrupt, ``signum`` says which."""

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(f"signal {signum}")

    @property
    def exit_status(self) -> int:
        return 128 + self.signum


#: The signals :func:`raise_interrupted` turned into :class:`Interrupted`, in order (emptied
#: by :func:`handle_signals`). A native library that runs Python's signal handlers may catch
#: the exception and raise its own (DuckDB: "Query interrupted"); :func:`reraise_signal` then
#: restores it.
RECEIVED: list[int] = []


def raise_interrupted(signum, frame):  # noqa: ARG001 (signal handler signature)
    """Signal handler: raise :class:`Interrupted`."""
    RECEIVED.append(signum)
    raise Interrupted(signum)


def reraise_signal() -> None:
    """Raise :class:`Interrupted` again if a signal arrived that a native library caught and
    turned into its own error; else return (the caller re-raises that error)."""
    if RECEIVED:
        raise Interrupted(RECEIVED[-1])


def unraisable_hook(default):
    """A ``sys.unraisablehook`` for :class:`Interrupted`: a signal whose exception was raised
    where Python can only print and ignore it (in a ``__del__`` or a weakref callback run by
    the garbage collector) is raised again, at the next point the main thread can take it,
    instead of the run going on after a printed traceback; anything else goes to ``default``."""
    def hook(unraisable) -> None:
        if isinstance(unraisable.exc_value, Interrupted):  # sent again once the hook is left
            import threading

            threading.Timer(0.01, os.kill, (os.getpid(), unraisable.exc_value.signum)).start()
            return
        default(unraisable)
    return hook


@contextlib.contextmanager
def handle_signals() -> Iterator[None]:
    """Within the block, SIGINT and SIGTERM raise :class:`Interrupted` (main thread only; also
    when first raised in a finalizer, :func:`unraisable_hook`)."""
    import sys

    previous = {}
    RECEIVED.clear()
    previous_hook = sys.unraisablehook
    sys.unraisablehook = unraisable_hook(previous_hook)
    try:
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, raise_interrupted)
    except ValueError:  # not the main thread: leave signals alone
        pass
    try:
        yield
    finally:
        sys.unraisablehook = previous_hook
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _identity(path: Path) -> tuple[str, tuple[int, int] | None]:
    real = os.path.realpath(path)
    try:
        st = os.stat(real)
        return real, (st.st_dev, st.st_ino)
    except OSError:
        return real, None


def _name_max(directory: str) -> int:
    try:
        return os.pathconf(directory, "PC_NAME_MAX")
    except (OSError, ValueError):
        return 255


def check_output_path(path, what: str = "output", create_parents: bool = False) -> Path:
    """Refuse an output path that cannot be written as a file (before any work is done).

    Its folder must exist, unless ``create_parents`` (then the nearest existing ancestor must
    be a folder).
    """
    path = Path(path)
    if str(path) == "":
        raise SquealError(f"empty {what} path")
    try:
        real = Path(os.path.realpath(path))
        ancestor = real.parent
        while not ancestor.exists() and ancestor != ancestor.parent:
            ancestor = ancestor.parent
        if len(os.fsencode(real.name)) > _name_max(str(ancestor)):
            raise SquealError(f"{path}: cannot write {what}: file name too long "
                              f"({len(real.name)} characters)")
        if real.is_dir():
            raise SquealError(f"{path}: {what} is a directory (give a file name)")
        if real.exists() and not real.is_file():
            raise SquealError(f"{path}: {what} exists and is not a regular file")
        if not create_parents and not real.parent.exists():
            raise SquealError(f"{path}: cannot write {what}: folder {real.parent} does not "
                              "exist")
        if not ancestor.is_dir():
            raise SquealError(f"{path}: cannot write {what}: {ancestor} is not a folder")
    except OSError as err:
        raise _write_error(path, err, f"cannot write {what}") from None
    return path


def check_outputs(inputs: Iterable[tuple[str, object]],
                  outputs: Iterable[tuple[str, object]]) -> None:
    """Refuse any output that is an input, or another output, or cannot be a file.

    ``inputs`` and ``outputs`` are ``(label, path)`` pairs (``label`` as the user typed it, e.g.
    ``"--passes"``); ``None`` paths are skipped. Symbolic links are followed and hard links are
    recognised by device and inode.
    """
    seen_in = [(label, Path(p), *_identity(Path(p))) for label, p in inputs if p is not None]
    seen_out: list = []
    for label, p in outputs:
        if p is None:
            continue
        path = check_output_path(p, label)
        real, ident = _identity(path)
        for other_label, other, other_real, other_ident in seen_in + seen_out:
            if real == other_real or (ident is not None and ident == other_ident):
                kind = "the input" if any(other is x[1] for x in seen_in) else "the output"
                raise SquealError(f"{label} {path} is {kind} {other_label} {other}: refusing "
                                  "to overwrite it (choose another file name)")
        seen_out.append((label, path, real, ident))


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _fsync_directory(directory: Path) -> None:
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _write_error(path, err: OSError, what: str = "cannot write") -> SquealError:
    reason = err.strerror or str(err)
    if err.errno == errno.ENOSPC:
        reason = "no space left on the device"
    return SquealError(f"{path}: {what}: {reason}")


def _temporary_name(target: Path, tag: str = "") -> dict:
    """``tempfile.mkstemp``/``mkdtemp`` arguments of a hidden temporary beside ``target``
    (``.<name>.<tag>XXXX.tmp``, in its folder, so that the final rename stays on one device)."""
    return {"dir": target.parent, "prefix": "." + target.name[:40] + "." + tag,
            "suffix": TEMP_SUFFIX}


@contextlib.contextmanager
def _removed_on_failure(tmp: Path, path):
    """Remove the temporary ``tmp`` if the block fails in any way (error, signal); an
    :class:`OSError` becomes the one-line error about ``path``."""
    try:
        yield
    except OSError as err:
        _remove(tmp)
        raise _write_error(path, err) from None
    except BaseException:
        _remove(tmp)
        raise


@contextlib.contextmanager
def atomic_output(path, mode: str = "w", create_parents: bool = False, **open_kw) -> Iterator:
    """Open a temporary file beside ``path`` for writing; on success it replaces ``path``.

    ``mode`` is ``"w"`` (text, ``newline=""`` unless given) or ``"wb"``. Any exception (an
    :class:`OSError` becomes a one-line :class:`~squeal.errors.SquealError`) or signal inside
    the block removes the temporary and leaves ``path`` as it was. ``create_parents``: make
    missing folders first.
    """
    if mode not in ("w", "wb"):
        raise ValueError("mode must be 'w' or 'wb'")
    path = Path(path)
    target = Path(os.path.realpath(path))
    try:
        if create_parents:
            target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(**_temporary_name(target))
    except OSError as err:
        raise _write_error(path, err) from None
    tmp = Path(tmp)
    with _removed_on_failure(tmp, path):
        try:
            os.fchmod(fd, 0o666 & ~_umask())
            if mode == "w":
                open_kw.setdefault("newline", "")
                open_kw.setdefault("encoding", "utf-8")
            f = os.fdopen(fd, mode, **open_kw)
        except BaseException:
            os.close(fd)
            raise
        with f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, target)
        _fsync_directory(target.parent)


def _remove(path: Path) -> None:
    with contextlib.suppress(OSError):
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        else:
            path.unlink()


def write_text(path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    with atomic_output(path, "w") as f:
        f.write(text)


def write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_output(path, "wb") as f:
        f.write(data)


def fsync_file(path) -> None:
    """Flush a file written by another library to disk."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_directory(path) -> Iterator[Path]:
    """Build a folder in a sibling temporary folder; on success it takes the place of ``path``.

    ``path`` must not exist or be an empty folder or one the caller has agreed to replace.
    The old folder is moved aside, the new one renamed into place, then the old one removed:
    at every moment ``path`` is the old folder, absent, or the new one -- never a mixture.
    On any error or signal the temporary folder is removed and ``path`` is untouched.
    """
    path = Path(path)
    target = Path(os.path.realpath(path))
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(**_temporary_name(target)))
        os.chmod(tmp, 0o777 & ~_umask())
    except OSError as err:
        raise _write_error(path, err) from None
    with _removed_on_failure(tmp, path):
        yield tmp
        _fsync_directory(tmp)
        old = None
        if target.exists():
            old = Path(tempfile.mkdtemp(**_temporary_name(target, "old.")))
            os.rmdir(old)
            os.rename(target, old)
        try:
            os.rename(tmp, target)
        except BaseException:
            if old is not None:
                os.rename(old, target)
            raise
        _fsync_directory(target.parent)
        if old is not None:
            _remove(old)
