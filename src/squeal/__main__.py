"""``squeal`` / ``python -m squeal``: make the standard streams safe and catch SIGINT, SIGTERM and
SIGHUP before anything heavy is imported, and end the process without the interpreter's native
teardown.

**Closed standard streams.** A standard descriptor (0, 1, 2) closed by the caller (``>&-``,
``2>&-``) is first opened on /dev/null: otherwise the first file squeal opens would get that
number, and anything a native library writes to "standard error" would land in an output.
Python has already set ``sys.stdout``/``sys.stderr`` to None for a stream closed at start;
a None standard error becomes a writer to /dev/null (``print(file=None)`` would write to
standard output: the account inside the CSV), and a None standard output is left as it is, so
that :mod:`squeal.cli.validate` refuses a run whose result would go nowhere.

Importing the command (numpy, scipy, pandas) takes a noticeable fraction of a second; a Ctrl-C in
that time must end the run with the same one line and exit status as later on
(:mod:`squeal.io.safeio`), never a traceback.

**Why** :func:`os._exit`. pyarrow's CSV and Parquet readers, its ``to_pandas`` and DuckDB start
native thread pools that live until the process ends. When the interpreter finalizes, those
pools are torn down by C++ static destructors while their idle workers may still be running;
under heavy machine load this was seen to abort a finished run with ``terminate called without
an active exception`` and status -6 (SIGABRT) *after* its correct one-line error (the known
Arrow teardown race, apache/arrow#34314). Once :func:`squeal.cli.main` has returned, every
output is complete: every file squeal writes is written inside
:func:`squeal.io.safeio.atomic_output` or :func:`~squeal.io.safeio.atomic_directory`, whose
temporaries are renamed or removed before the block is left, and worker processes (DuckDB,
Dask, process pools) are closed by their ``with`` blocks. So this entry point flushes stdout and
stderr, runs the Python ``atexit`` handlers (library temporaries, logging), and leaves with
:func:`os._exit`, skipping only the native teardown. :func:`squeal.cli.main`, which tests call
in-process, returns normally.
"""

from __future__ import annotations

import atexit
import os
import signal
import sys


def _occupy_closed_descriptors() -> None:
    """Open /dev/null on each of the standard descriptors 0-2 that is closed."""
    for fd in (0, 1, 2):
        try:
            os.fstat(fd)
        except OSError:
            null = os.open(os.devnull, os.O_RDWR)
            if null != fd:
                os.dup2(null, fd)
                os.close(null)
    if sys.stderr is None:
        sys.stderr = open(os.devnull, "w", encoding="utf-8")  # noqa: SIM115 (for the process)


def _run() -> int:
    _occupy_closed_descriptors()
    from squeal.io.safeio import SIGNALS, Interrupted, raise_interrupted, unraisable_hook

    for sig in SIGNALS:
        signal.signal(sig, raise_interrupted)
    sys.unraisablehook = unraisable_hook(sys.unraisablehook)
    try:
        from squeal.cli import main as run

        return run()
    except (Interrupted, KeyboardInterrupt) as err:
        _tell("squeal: interrupted")
        return err.exit_status if isinstance(err, Interrupted) else 130
    except SystemExit as err:  # argparse's --help / --version: status as sys.exit would give
        if err.code is None or isinstance(err.code, int):
            return err.code or 0
        _tell(str(err.code))
        return 1


def _tell(line: str) -> None:
    """One line on standard error, if it can be written (else the exit status says it)."""
    try:
        print(line, file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass


def _flush(status: int) -> int:
    """Flush stdout then stderr (what interpreter shutdown would do); the status to exit with."""
    from squeal.io.safeio import Interrupted

    for stream in (sys.stdout, sys.stderr):
        try:
            if stream is not None:
                stream.flush()
        except BrokenPipeError:  # the reader went away (``squeal days | head``): as in cli.main
            pass
        except (Interrupted, KeyboardInterrupt) as err:
            status = err.exit_status if isinstance(err, Interrupted) else 130
        except (OSError, ValueError) as err:  # e.g. a full disk: one line if it can, status 2
            if stream is sys.stdout:
                _tell(f"squeal: error: cannot write the output: {err}")
            status = 2
    return status


def main() -> int:
    """Console entry point: run the command, flush, run ``atexit`` handlers, ``os._exit``."""
    try:
        status = _run()
    except KeyboardInterrupt:  # Ctrl-C before the handlers were in place: as at any other time
        print("squeal: interrupted", file=sys.stderr)
        status = 130
    except BaseException:  # a bug: the traceback as Python would print it, status 1
        import traceback

        try:
            traceback.print_exc()
        except (OSError, ValueError):
            pass
        status = 1
    status = _flush(status)
    try:
        atexit._run_exitfuncs()
    except BaseException:  # noqa: BLE001 (a failing handler must not turn into a crash)
        pass
    status = _flush(status)
    os._exit(status)


if __name__ == "__main__":
    main()
