"""Format files: how a vendor's passes or weather export names its columns and writes its times.

A format file is TOML (read by :mod:`tomllib`), given as ``--passes-format FILE.toml`` or
``--weather-format FILE.toml`` (also in ``data/README.md``, with a vendor example). Every key is
optional; a key not listed here is an error naming it.

Passes (:class:`PassesFormat`):

- ``timestamp``: the time column, or a list of columns joined with one space
  (``["Date", "Time"]``);
- ``timestamp_format``: a strptime layout (``"%d/%m/%Y %H:%M:%S"``, ``%f`` for fractions of a
  second); absent: ISO 8601;
- ``tz``: the zone the times are written in, an IANA name or a fixed offset (``"+10:00"``);
  absent: ``--tz``;
- ``speed_kmh``: the speed column [km/h];
- squeal as one of: ``squeal`` (a column of 0/1/true/false, or of the values listed in
  ``squeal_true`` and ``squeal_false``, e.g. ``["Yes"]`` and ``["No"]``, matched after trimming
  and in any case; any other value is a bad row), or ``squeal_level_db`` (a level column [dB])
  with ``squeal_threshold_db`` (a pass squeals when its level >= the threshold);
- ``axle_id``, ``train_id``, ``site``: optional columns.

Weather (:class:`WeatherFormat`): ``timestamp`` (or a list, as above) or ``date``,
``timestamp_format`` (the strptime layout of whichever of the two is given), ``tz`` (absent:
``--weather-tz``, else ``--tz``) and ``rh_percent``.
"""

from __future__ import annotations

import math
import os
import stat
import tomllib
from dataclasses import dataclass
from pathlib import Path

from squeal.errors import SquealError

PASSES_KEYS = ("timestamp", "timestamp_format", "tz", "speed_kmh", "squeal", "squeal_true",
               "squeal_false", "squeal_level_db", "squeal_threshold_db", "axle_id", "train_id",
               "site")
WEATHER_KEYS = ("timestamp", "date", "timestamp_format", "tz", "rh_percent")
_MAX_FORMAT_BYTES = 1 << 20


@dataclass(frozen=True)
class PassesFormat:
    """Where a passes file keeps each field (the defaults are the plain layout's names)."""

    timestamp: tuple[str, ...] = ("timestamp",)
    timestamp_format: str | None = None
    tz: str | None = None
    speed_kmh: str = "speed_kmh"
    squeal: str | None = "squeal"
    squeal_true: tuple[str, ...] | None = None
    squeal_false: tuple[str, ...] | None = None
    squeal_level_db: str | None = None
    squeal_threshold_db: float | None = None
    axle_id: str | None = None
    train_id: str | None = None
    site: str | None = None
    path: Path | None = None

    @property
    def timestamp_name(self) -> str:
        """The time column as messages name it (several joined with ``+``)."""
        return "+".join(self.timestamp)

    @property
    def squeal_column(self) -> str:
        return self.squeal_level_db if self.squeal_level_db is not None else self.squeal

    def required(self) -> tuple[str, ...]:
        """The columns a passes file must have."""
        return (*self.timestamp, self.speed_kmh, self.squeal_column)


@dataclass(frozen=True)
class WeatherFormat:
    """Where a plain weather table keeps its time and its humidity."""

    timestamp: tuple[str, ...] | None = None
    date: str | None = None
    timestamp_format: str | None = None
    tz: str | None = None
    rh_percent: str = "rh_percent"
    path: Path | None = None


def _load(path, what: str) -> tuple[Path, dict]:
    """The table of a TOML format file; never opens a FIFO or a device (which could block)."""
    path = where = Path(path)
    try:
        st = os.stat(path)
    except OSError as err:
        raise SquealError(f"{where}: cannot read the {what} format file: "
                          f"{err.strerror or err}") from None
    if not stat.S_ISREG(st.st_mode):
        raise SquealError(f"{where}: the {what} format file is not a regular file")
    if st.st_size > _MAX_FORMAT_BYTES:
        raise SquealError(f"{where}: the {what} format file is larger than 1 MiB (a data "
                          "file given as the format?)")
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except OSError as err:
        raise SquealError(f"{where}: cannot read the {what} format file: "
                          f"{err.strerror or err}") from None
    except UnicodeDecodeError:
        raise SquealError(f"{where}: the {what} format file is not UTF-8 text") from None
    except tomllib.TOMLDecodeError as err:
        raise SquealError(f"{where}: not a TOML format file: {err}") from None
    return path, data


def _unknown(where, data: dict, known) -> None:
    for key in data:
        if key not in known:
            raise SquealError(f"{where}: unknown key {key!r} (known: {', '.join(known)})")


def _text(where, data, key, default=None):
    value = data.get(key, default)
    if value is None:
        return None
    if not isinstance(value, str) or not value.strip():
        raise SquealError(f"{where}: {key} must be a column name (text), got {value!r}")
    return value.strip()


def _columns(where, data, key, default=None):
    value = data.get(key, default)
    if value is None:
        return None
    if isinstance(value, str):
        value = [value]
    if (not isinstance(value, list) or not value
            or not all(isinstance(v, str) and v.strip() for v in value)):
        raise SquealError(f"{where}: {key} must be a column name or a list of column names, "
                          f"got {value!r}")
    return tuple(v.strip() for v in value)


def _values(where, data, key):
    value = data.get(key)
    if value is None:
        return None
    if isinstance(value, (str, int, bool)):
        value = [value]
    if not isinstance(value, list) or not value or not all(
            isinstance(v, (str, int, bool)) for v in value):
        raise SquealError(f"{where}: {key} must be a list of values, e.g. [\"Yes\"], "
                          f"got {value!r}")
    return tuple(str(v).lower() if isinstance(v, bool) else str(v).strip() for v in value)


def _zone(where, data):
    from squeal.io.timestamps import check_time_zone

    tz = data.get("tz")
    if tz is None:
        return None
    if not isinstance(tz, str):
        raise SquealError(f"{where}: tz must be a zone name or an offset such as \"+10:00\", "
                          f"got {tz!r}")
    try:
        return check_time_zone(tz.strip())
    except SquealError as err:
        raise SquealError(f"{where}: tz: {err}") from None


def _layout(where, data):
    fmt = data.get("timestamp_format")
    if fmt is None:
        return None
    if not isinstance(fmt, str) or "%" not in fmt:
        raise SquealError(f"{where}: timestamp_format must be a strptime layout such as "
                          f"\"%d/%m/%Y %H:%M:%S\", got {fmt!r}")
    return fmt


def read_passes_format(path) -> PassesFormat:
    """The :class:`PassesFormat` of a TOML file (see the module doc); one-line
    :class:`~squeal.errors.SquealError` naming the file and the key otherwise."""
    path, data = _load(path, "passes")
    where = path
    _unknown(where, data, PASSES_KEYS)
    level = _text(where, data, "squeal_level_db")
    threshold = data.get("squeal_threshold_db")
    if level is not None and "squeal" in data:
        raise SquealError(f"{where}: give squeal or squeal_level_db (with "
                          "squeal_threshold_db), not both")
    if (level is None) != (threshold is None):
        raise SquealError(f"{where}: squeal_level_db and squeal_threshold_db go together")
    if threshold is not None and (isinstance(threshold, bool)
                                  or not isinstance(threshold, (int, float))
                                  or not math.isfinite(threshold)):
        raise SquealError(f"{where}: squeal_threshold_db must be a number of dB, got "
                          f"{threshold!r}")
    true, false = _values(where, data, "squeal_true"), _values(where, data, "squeal_false")
    if (true is None) != (false is None):
        raise SquealError(f"{where}: squeal_true and squeal_false go together (any other "
                          "value is a bad row)")
    if level is not None and true is not None:
        raise SquealError(f"{where}: squeal_true/squeal_false are values of the squeal column, "
                          "not of squeal_level_db")
    if true is not None and {v.lower() for v in true} & {v.lower() for v in false}:
        raise SquealError(f"{where}: a value is in both squeal_true and squeal_false")
    out = PassesFormat(
        timestamp=_columns(where, data, "timestamp", "timestamp"),
        timestamp_format=_layout(where, data), tz=_zone(where, data),
        speed_kmh=_text(where, data, "speed_kmh", "speed_kmh"),
        squeal=None if level is not None else _text(where, data, "squeal", "squeal"),
        squeal_true=true, squeal_false=false, squeal_level_db=level,
        squeal_threshold_db=None if threshold is None else float(threshold),
        axle_id=_text(where, data, "axle_id"), train_id=_text(where, data, "train_id"),
        site=_text(where, data, "site"), path=path)
    names = out.required()
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise SquealError(f"{where}: column {repeated[0]!r} is given for two fields")
    return out


def read_weather_format(path) -> WeatherFormat:
    """The :class:`WeatherFormat` of a TOML file (see the module doc)."""
    path, data = _load(path, "weather")
    where = path
    _unknown(where, data, WEATHER_KEYS)
    if ("timestamp" in data) == ("date" in data):
        raise SquealError(f"{where}: give timestamp (sub-daily readings) or date (one value "
                          "a day), one of the two")
    return WeatherFormat(timestamp=_columns(where, data, "timestamp"),
                         date=_text(where, data, "date"), timestamp_format=_layout(where, data),
                         tz=_zone(where, data),
                         rh_percent=_text(where, data, "rh_percent", "rh_percent"), path=path)
