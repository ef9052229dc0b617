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
- **Signals.** :func:`handle_signals` turns SIGINT, SIGTERM and SIGHUP (:data:`SIGNALS`: Ctrl-C,
  ``kill``, a closed terminal) into :class:`Interrupted`, which unwinds the stack (removing
  temporaries) and which the command line reports as one line, ``squeal: interrupted``, with
  exit status 128 + signal number (130, 143, 129).

Two more that a command's outputs rely on together:

- **Outputs commit together.** Within :func:`commit_together` (``squeal`` runs every command
  in one), :func:`atomic_output` leaves each complete temporary in place and the block's end
  renames them all, with the signals held back for those few renames; a block that fails in
  any way (an error, a signal, standard output that cannot be written) removes them all. So a
  failed run changes no earlier output, the rejects file included, and a successful one
  replaces all of its outputs.
- **The name says the format.** :func:`table_format` reads a table output's format from its
  name, any case: ``.csv``, ``.csv.gz`` (gzip, reproducible: no time stamp or name in its
  header) or ``.parquet``; any other name is refused before anything is read, and
  :func:`write_table` writes exactly that format.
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

#: The signals that end a run as :class:`Interrupted`: Ctrl-C, ``kill``, a closed terminal.
SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class Interrupted(BaseException):
    """SIGINT, SIGTERM or SIGHUP arrived; unwinds like KeyboardInterrupt, ``signum`` says
    which."""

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

            while True:
                try:
                    threading.Timer(0.01, os.kill,
                                    (os.getpid(), unraisable.exc_value.signum)).start()
                    return
                except Interrupted:  # it came back before the hook was left (a busy machine
                    continue         # ran the timer first): sent again
        default(unraisable)
    return hook


@contextlib.contextmanager
def handle_signals() -> Iterator[None]:
    """Within the block, the :data:`SIGNALS` raise :class:`Interrupted` (main thread only; also
    when first raised in a finalizer, :func:`unraisable_hook`)."""
    import sys

    previous = {}
    RECEIVED.clear()
    previous_hook = sys.unraisablehook
    sys.unraisablehook = unraisable_hook(previous_hook)
    try:
        for sig in SIGNALS:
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
    target = _STAGED.get(str(target), target)  # written for another process to commit
    pending, folder = _PENDING, None
    try:
        if create_parents:
            target.parent.mkdir(parents=True, exist_ok=True)
        if pending is None:
            fd, tmp = tempfile.mkstemp(**_temporary_name(target))
            tmp = Path(tmp)
        else:  # the target's own name, in a hidden folder: readable as what it is until then
            folder = Path(tempfile.mkdtemp(**_temporary_name(target, "staged.")))
            tmp = folder / target.name
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except OSError as err:
        if folder is not None:
            _remove(folder)
        raise _write_error(path, err) from None
    with _removed_on_failure(folder or tmp, path):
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
        if pending is not None:  # inside commit_together: renamed at its end
            pending.append((tmp, target, path, folder))
            return
        os.replace(tmp, target)
        _fsync_directory(target.parent)


#: The (temporary, target, path as given, staging folder or None) renames that
#: :func:`atomic_output` and :func:`staged_path` left to the innermost :func:`commit_together`
#: block; None outside one.
_PENDING: list | None = None


@contextlib.contextmanager
def commit_together() -> Iterator[None]:
    """Within the block, :func:`atomic_output` writes each output to its temporary and leaves
    it there; when the block ends normally every temporary is renamed onto its target (with
    :data:`SIGNALS` held back until all are in place), and when it fails in any way every
    temporary is removed and no target has changed. Blocks nest: an inner block commits into
    the outer one's set."""
    global _PENDING
    outer, pending = _PENDING, []
    _PENDING = pending
    try:
        yield
    except BaseException:
        _PENDING = outer
        for tmp, _, _, folder in pending:
            _remove_temporary(tmp, folder)
        raise
    _PENDING = outer
    if outer is not None:
        outer.extend(pending)
        return
    _commit(pending)


def staged_path(path) -> Path:
    """Where another process (a notebook's kernel) should write the output ``path``: inside a
    :func:`commit_together` block, a file of the same name in a hidden temporary folder beside
    ``path``, renamed onto ``path`` when the block ends (if it was written) and removed if the
    block fails; outside one, ``path`` itself."""
    path = Path(path)
    if _PENDING is None:
        return path
    target = Path(os.path.realpath(path))
    try:
        folder = Path(tempfile.mkdtemp(**_temporary_name(target, "staged.")))
    except OSError as err:
        raise _write_error(path, err) from None
    staged = folder / target.name
    _PENDING.append((staged, target, path, folder))
    return staged


#: Output (real path) -> where this process writes it instead (:func:`stage_outputs`).
_STAGED: dict[str, Path] = {}


def stage_outputs(staged: dict) -> None:
    """In a process that writes an output another process commits (the report notebook's
    kernel): :func:`atomic_output` writes each ``path`` of ``staged`` (path -> staged path,
    from the other process's :func:`staged_path`) to its staged path instead."""
    for path, to in staged.items():
        _STAGED[os.path.realpath(path)] = Path(to)


def pending_path(path) -> Path:
    """Where the complete content of the output ``path`` is now: its staged file, of the same
    name, while a :func:`commit_together` block has not yet renamed it; else ``path``. (For a
    run that reads back what it has written, such as a page it prints to PDF.)"""
    target = Path(os.path.realpath(path))
    for tmp, pending_target, _, _ in reversed(_PENDING or []):
        if pending_target == target and tmp.is_file():
            return tmp
    return Path(path)


def _remove_temporary(tmp: Path, folder: Path | None) -> None:
    """Remove a pending temporary, and its staging folder if it has one."""
    _remove(folder if folder is not None else tmp)


def _commit(pending: list) -> None:
    """Rename each pending temporary onto its target, signals held back meanwhile (a staged
    output its writer never wrote is skipped)."""
    held = _hold_signals()
    try:
        for k, (tmp, target, path, folder) in enumerate(pending):
            try:
                if folder is None or tmp.is_file():
                    os.replace(tmp, target)
            except OSError as err:
                for rest, _, _, rest_folder in pending[k:]:
                    _remove_temporary(rest, rest_folder)
                raise _write_error(path, err) from None
            if folder is not None:
                _remove(folder)
        for parent in dict.fromkeys(target.parent for _, target, _, _ in pending):
            _fsync_directory(parent)
    finally:
        if held:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, SIGNALS)


def _hold_signals() -> bool:
    """Block :data:`SIGNALS` in this thread (delivered when unblocked); False where that
    cannot be done."""
    try:
        signal.pthread_sigmask(signal.SIG_BLOCK, SIGNALS)
    except (AttributeError, OSError, ValueError):
        return False
    return True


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
    global _PENDING
    path = Path(path)
    target = Path(os.path.realpath(path))
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(**_temporary_name(target)))
        os.chmod(tmp, 0o777 & ~_umask())
    except OSError as err:
        raise _write_error(path, err) from None
    outer, _PENDING = _PENDING, None  # the files inside must be in place before the rename
    try:
        with _removed_on_failure(tmp, path):
            yield tmp
    finally:
        _PENDING = outer
    with _removed_on_failure(tmp, path):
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


#: Table formats by the end of an output's name (compared in lower case; the longest first).
TABLE_FORMATS = {".csv.gz": "csv.gz", ".parquet": "parquet", ".csv": "csv"}


def table_format(path, what: str = "output") -> str:
    """The format a table output's name asks for: ``"csv"``, ``"csv.gz"`` or ``"parquet"``
    (:data:`TABLE_FORMATS`, any case); any other name is a one-line error.

    >>> table_format("days.CSV.GZ")
    'csv.gz'
    """
    name = Path(path).name.lower()
    for suffix, kind in TABLE_FORMATS.items():
        if name.endswith(suffix) and len(name) > len(suffix):
            return kind
    raise SquealError(f"{what} {path}: name the file .csv, .csv.gz or .parquet (the format "
                      "follows the name)")


def write_table(frame, path, what: str = "output", float_format: str | None = None,
                date_columns: Iterable[str] = ()) -> None:
    """Write a pandas DataFrame to ``path`` atomically, in the format its name asks for
    (:func:`table_format`). CSV (plain or gzip): no index, LF line ends, ``float_format``,
    ``date_columns`` as ``YYYY-MM-DD``; gzip without a time stamp or file name, so the same
    table gives the same bytes. Parquet: full precision, ``date_columns`` as dates, text
    columns as strings."""
    kind = table_format(path, what)
    dates = [c for c in date_columns if c in frame.columns]
    if kind == "parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq

        columns = {}
        for name in frame.columns:
            values = frame[name]
            if name in dates:
                columns[name] = pa.array(values.dt.date, pa.date32())
            elif values.dtype == object:
                columns[name] = pa.array([None if v is None or v != v else str(v)
                                          for v in values], pa.string())
            else:  # numbers (nullable ones too: a missing value stays missing)
                columns[name] = pa.Array.from_pandas(values)
        with atomic_output(path, "wb", create_parents=True) as f:
            pq.write_table(pa.table(columns), f)
        return
    out = frame.copy()
    for name in dates:
        out[name] = out[name].dt.strftime("%Y-%m-%d")
    options = {"index": False, "lineterminator": "\n", "float_format": float_format}
    if kind == "csv":
        with atomic_output(path, "w", create_parents=True) as f:
            out.to_csv(f, **options)
        return
    import gzip
    import io

    with atomic_output(path, "wb", create_parents=True) as f:
        with gzip.GzipFile(filename="", mode="wb", fileobj=f, mtime=0) as gz, \
                io.TextIOWrapper(gz, encoding="utf-8", newline="") as text:
            out.to_csv(text, **options)
