"""What the user named as input: several paths, shell-style patterns and folders, in order.

``--passes`` takes several paths, each a file (CSV or Parquet), a folder of such files (the
files directly in it, by name; hidden names starting with ``.`` or ``_`` skipped) or a
shell-style pattern (``exports/2019-*.csv``, for shells that did not expand it, or quoted).
:func:`expand_paths` turns them into the files to read, in the order given (a pattern's and a
folder's files sorted by name); a pattern that matches nothing, a folder with no such file and
a file named twice are errors. :class:`InputPaths` carries what the user wrote, and prints as
it (so a message names the input as given).
"""

from __future__ import annotations

import glob
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from squeal.errors import InputError

#: Endings of the files a passes folder is read for (any case).
PASSES_SUFFIXES = (".csv", ".parquet")
_PATTERN_CHARS = frozenset("*?[")


class InputPaths(str):
    """Input paths as the user gave them (one or more paths, patterns, folders); the text is
    the paths joined with a space, so that one path is just that path."""

    specs: tuple[str, ...]

    def __new__(cls, specs: Sequence):
        specs = tuple(os.fspath(s) for s in specs)
        obj = super().__new__(cls, " ".join(specs))
        obj.specs = specs
        return obj

    def __getnewargs__(self):
        """A copy or a pickle is made from the paths, not from the joined text (which
        :meth:`__new__` would read as a sequence of one-character paths)."""
        return (self.specs,)


def specs_of(paths) -> tuple[str, ...]:
    """The paths in ``paths``: an :class:`InputPaths`, one path, or a sequence of paths."""
    if isinstance(paths, InputPaths):
        return paths.specs
    if isinstance(paths, (str, os.PathLike)):
        return (os.fspath(paths),)
    return tuple(os.fspath(p) for p in paths)


def _is_pattern(spec: str) -> bool:
    return any(c in _PATTERN_CHARS for c in spec) and not os.path.lexists(spec)


def _folder_files(folder: Path, suffixes) -> list[Path]:
    try:
        entries = sorted(os.scandir(folder), key=lambda e: e.name)
    except OSError as err:
        raise InputError(folder, f"cannot read the folder: {err.strerror or err}") from None
    return [folder / e.name for e in entries
            if not e.name.startswith((".", "_")) and e.name.lower().endswith(suffixes)
            and e.is_file()]


def expand_paths(paths, what: str = "passes",
                 suffixes: tuple[str, ...] | None = PASSES_SUFFIXES) -> list[Path]:
    """The files named by ``paths`` (see the module doc), in order; each file once. With
    ``suffixes`` None a folder is not searched but given to the reader as it is (one site's
    weather: the reader says it is not a file)."""
    out: list[Path] = []
    for spec in specs_of(paths):
        if _is_pattern(spec):
            found = sorted(glob.glob(spec))
            files = [Path(p) for p in found if not Path(p).is_dir()]
            if not files:
                raise InputError(spec, f"no {what} file matches this pattern")
        elif suffixes is not None and os.path.isdir(spec):
            files = _folder_files(Path(spec), suffixes)
            if not files:
                raise InputError(spec, f"no {what} file ({', '.join(suffixes)}) in this folder")
        else:
            files = [Path(spec)]
        out.extend(files)
    seen: dict = {}
    for p in out:
        try:
            st = os.stat(p)
            key = (st.st_dev, st.st_ino)
        except OSError:
            key = os.path.abspath(p)  # the reader says what is wrong with it
        if key in seen:
            raise InputError(p, f"the same {what} file as {seen[key]} (named twice): its rows "
                             "would count twice")
        seen[key] = p
    return out


#: Fewest readings of a local day for a daily mean of sub-daily weather (``--min-readings``).
DEFAULT_MIN_READINGS = 4


@dataclass(frozen=True)
class ReadOptions:
    """How a site's files are read beyond the plain layouts (``--passes-format``,
    ``--weather-format``, ``--weather-tz``, ``--min-readings``, ``--drop-repeats``).

    ``weather_tz``: the zone naive weather times are written in (a station on standard time
    all year: a fixed offset such as ``+10:00``); the weather format's ``tz`` wins over it, and
    without either the site's ``tz``. ``min_readings``: the fewest readings of a day for its
    daily mean of sub-daily weather; from 4 on, the readings must also fall in each quarter of
    the day (:mod:`squeal.io.humidity`).
    """

    passes_format: object = None
    weather_format: object = None
    weather_tz: str | None = None
    min_readings: int = DEFAULT_MIN_READINGS
    drop_repeats: bool = False


def read_options(options: dict) -> ReadOptions:
    """The :class:`ReadOptions` of a command's options (``passes_format`` and
    ``weather_format`` as paths of format files, read here; ``weather_tz``, ``min_readings``,
    ``drop_repeats``); absent keys take the defaults."""
    from squeal.io.formats import read_passes_format, read_weather_format

    passes, weather = options.get("passes_format"), options.get("weather_format")
    return ReadOptions(
        passes_format=None if passes is None else read_passes_format(passes),
        weather_format=None if weather is None else read_weather_format(weather),
        weather_tz=options.get("weather_tz"),
        min_readings=int(options.get("min_readings") or DEFAULT_MIN_READINGS),
        drop_repeats=bool(options.get("drop_repeats")))
