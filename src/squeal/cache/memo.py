"""Content-keyed results of the book's slow, deterministic computations, under ``data/generated/``.

The chapters' Monte Carlo studies (hundreds of synthetic campaigns, each fitted) and nonlinear
simulations are pure functions of their arguments and of the code: the same seed, the same
arguments and the same ``squeal`` source give the same numbers, bit for bit. A function
decorated with :func:`memoize` keeps its result, when the cache is on, in
``data/generated/memo/`` (git-ignored) under a key that is the SHA-256 of

- the function's module and name,
- every argument, defaults included, written out exactly (:func:`canonical`: floats by
  ``repr``, arrays and tables by the hash of their bytes, files by their path and the SHA-256
  of their contents, dataclasses field by field, ``functools.partial`` of a ``squeal`` function
  by its name and arguments; anything else -- a lambda, an open file -- cannot be keyed
  exactly, and a call with such an argument is computed and not kept),
- any file the function reads that is not an argument (``depends_on`` of :func:`cached`),
- the SHA-256 of every source file of the installed ``squeal`` package (:func:`source_hash`),
- the versions of Python, numpy, scipy, pandas, pyarrow and statsmodels.

So a later build that asks for the same thing gets the same result without recomputing it,
and any change of code, data, option or library version is a different key: recomputed, never
served stale. Every chapter is still executed on every build; only repeated arithmetic is
skipped.

The cache is off unless ``SQUEAL_MEMO=on`` is in the environment: ``make book`` sets it; the
library, the command line and the tests compute everything (a decorated function is then just
the function). A result is written to a temporary file beside its final name and renamed into
place, one process per key at a time (a second one asking for the same entry waits and reads
it); an unreadable entry is recomputed; entries of other source hashes are removed when a new
one is written. A memoized function called while another is being computed just computes.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import inspect
import json
import os
import pickle
import shutil
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

from squeal import paths
from squeal.cache import filelock

#: Folder of the cache under :data:`squeal.paths.GENERATED`.
FOLDER_NAME = "memo"
#: Environment variable; ``on`` (or ``1``, ``yes``, ``true``) turns the cache on.
ENV_SWITCH = "SQUEAL_MEMO"
#: Libraries whose versions are part of every key (their numerics decide the numbers).
LIBRARIES = ("numpy", "scipy", "pandas", "pyarrow", "statsmodels")


def enabled() -> bool:
    """True when ``SQUEAL_MEMO`` is ``on``, ``1``, ``yes`` or ``true``."""
    return os.environ.get(ENV_SWITCH, "").strip().lower() in ("on", "1", "yes", "true")


@functools.lru_cache(maxsize=1)
def source_hash() -> str:
    """SHA-256 (hex) of the relative path and contents of every ``.py`` file of the installed
    ``squeal`` package, subpackages included, in sorted order."""
    digest = hashlib.sha256()
    package = Path(__file__).resolve().parents[1]  # squeal/, not squeal/cache/
    for path in sorted(package.rglob("*.py")):
        digest.update(path.relative_to(package).as_posix().encode())
        digest.update(b"\0")
        digest.update(path.read_bytes())
        digest.update(b"\0")
    return digest.hexdigest()


def library_versions() -> dict:
    """``{name: version}`` of Python and :data:`LIBRARIES` (``None`` for one not installed)."""
    from importlib import metadata

    versions = {"python": sys.version.split()[0]}
    for name in LIBRARIES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return versions


def _file_sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def canonical(value):
    """A JSON-able description of ``value`` that changes whenever the value does.

    >>> canonical({"b": 0.1, "a": (1, None)})
    {'a': [1, None], 'b': {'float': '0.1'}}
    """
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return {"float": repr(float(value))}  # exact; NaN and inf included
    if isinstance(value, (list, tuple)):
        return [canonical(v) for v in value]
    if isinstance(value, dict):
        if not all(isinstance(k, str) for k in value):
            raise TypeError("memo: dictionary keys must be strings")
        return {k: canonical(value[k]) for k in sorted(value)}
    if isinstance(value, Path):
        return {"path": str(value), "sha256": _file_sha256(value)}
    if isinstance(value, np.ndarray):
        array = np.ascontiguousarray(value)
        if array.dtype == object:
            raise TypeError("memo: object arrays cannot be keyed")
        return {"array": str(array.dtype), "shape": list(array.shape),
                "sha256": hashlib.sha256(array.tobytes()).hexdigest()}
    if isinstance(value, (pd.DataFrame, pd.Series)):
        frame = value.to_frame() if isinstance(value, pd.Series) else value
        rows = pd.util.hash_pandas_object(frame, index=True).to_numpy()
        return {"frame": [str(c) for c in frame.columns],
                "dtypes": [str(t) for t in frame.dtypes],
                "sha256": hashlib.sha256(rows.tobytes()).hexdigest()}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {"dataclass": f"{type(value).__module__}.{type(value).__qualname__}",
                "fields": {f.name: canonical(getattr(value, f.name))
                           for f in dataclasses.fields(value)}}
    if isinstance(value, functools.partial):
        return {"partial": _function_name(value.func), "args": canonical(list(value.args)),
                "keywords": canonical(dict(value.keywords))}
    if callable(value):
        return {"function": _function_name(value)}
    raise TypeError(f"memo: cannot key an argument of type {type(value).__name__}")


def _function_name(function) -> str:
    """Name of a module-level function of ``squeal`` (whose code the source hash covers)."""
    name = f"{getattr(function, '__module__', '?')}.{getattr(function, '__qualname__', '?')}"
    if not name.startswith("squeal.") or "<" in name:
        raise TypeError(f"memo: only module-level squeal functions can be keyed, not {name}")
    return name


def key(function: Callable, arguments: dict, depends_on=()) -> str:
    """SHA-256 (hex) of the function's name, its arguments (:func:`canonical`), the files it
    depends on, the source hash and the library versions."""
    description = {"function": _function_name(function), "arguments": canonical(arguments),
                   "depends_on": canonical([Path(p) for p in depends_on]),
                   "source": source_hash(), "libraries": library_versions()}
    text = json.dumps(description, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def folder(root: Path | None = None) -> Path:
    """Where the entries of the current source hash live."""
    base = Path(paths.GENERATED if root is None else root) / FOLDER_NAME
    return base / source_hash()[:16]


_computing = 0  # memoized calls under way in this process (an inner one just computes)


def _lookup_or_compute(function: Callable, arguments: dict, compute: Callable[[], object],
                       root: Path | None, depends_on) -> object:
    global _computing
    if _computing or not enabled():
        return compute()
    try:
        entry = folder(root) / f"{key(function, arguments, depends_on)}.pickle"
    except TypeError:  # an argument that cannot be keyed exactly (canonical): just compute
        return compute()
    value = _read(entry)
    if value is not _MISSING:
        return value
    entry.parent.mkdir(parents=True, exist_ok=True)
    with filelock.entry_lock(entry.with_suffix(".lock")):
        # One computer per key: a second process asking for the same entry (two chapters
        # analysing the same campaign at once) waits for the first and reads its result;
        # the lock file is removed with the lock (squeal.cache.filelock).
        value = _read(entry)
        if value is not _MISSING:
            return value
        _computing += 1
        try:
            value = compute()
        finally:
            _computing -= 1
        _write(entry, value)
    return value


_MISSING = object()


def _read(entry: Path):
    try:
        return pickle.loads(entry.read_bytes())
    except (OSError, EOFError, pickle.UnpicklingError, AttributeError, ImportError,
            IndexError, TypeError, ValueError):
        return _MISSING  # absent or unreadable: to be computed


def cached(function: Callable, /, *, root: Path | None = None, depends_on=(), **arguments):
    """``function(**arguments)``, read back from the cache when the cache is on and holds it.

    ``function`` must be a module-level function of ``squeal`` whose result is a pure,
    deterministic function of its arguments and of the files named in ``depends_on`` (files it
    reads that are not among its arguments); ``root`` is the cache's parent folder (default
    :data:`squeal.paths.GENERATED`). The key holds the arguments bound to the function's
    signature, defaults included.
    """
    bound = inspect.signature(function).bind(**arguments)
    bound.apply_defaults()  # a call that spells out a default is the same call
    return _lookup_or_compute(function, dict(bound.arguments), lambda: function(**arguments),
                              root, depends_on)


def memoize(function: Callable) -> Callable:
    """Decorator: the function, its result kept by :func:`cached` when the cache is on.

    The key holds every argument as bound to the function's signature, defaults included.
    """
    signature = inspect.signature(function)

    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        if _computing or not enabled():
            return function(*args, **kwargs)
        bound = signature.bind(*args, **kwargs)
        bound.apply_defaults()
        return _lookup_or_compute(function, dict(bound.arguments),
                                  lambda: function(*bound.args, **bound.kwargs), None, ())

    return wrapper


def _write(entry: Path, value) -> None:
    entry.parent.mkdir(parents=True, exist_ok=True)
    for other in entry.parent.parent.iterdir():  # entries made by other versions of the code
        if other.is_dir() and other != entry.parent:
            shutil.rmtree(other, ignore_errors=True)
    handle, temporary = tempfile.mkstemp(dir=entry.parent, prefix=".", suffix=".tmp")
    try:
        with os.fdopen(handle, "wb") as f:
            pickle.dump(value, f, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(temporary, entry)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def clear(root: Path | None = None) -> None:
    """Remove every entry (the cold state of a fresh clone)."""
    shutil.rmtree(Path(paths.GENERATED if root is None else root) / FOLDER_NAME,
                  ignore_errors=True)
