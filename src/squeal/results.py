"""Result summaries in the statsmodels manner: one object for the terminal, the notebook and JSON.

Every result of the library (a fit of eq 16, a site analysis, a per-day table, a recovery study)
has a ``summary()`` that returns a :class:`Summary`:

- ``str(summary)`` is the text report ``squeal`` prints;
- ``summary._repr_html_()`` is what a chapter shows (Jupyter calls it);
- ``summary.to_frame()`` is its main table as a :class:`pandas.DataFrame`, and
  ``summary.tables`` all of its tables.

The fields a result reports are listed once, as a tuple of :class:`Field` (key, label, format,
unit); :func:`field_values` turns a result into the plain dict behind ``as_dict()`` and
``to_json()`` and :func:`field_table` into the labelled table of the text and HTML report, so
the command line, the JSON and the chapters cannot list different things.

>>> fields = (Field("n_days", "days", ",d"), Field("kappa", "kappa", ".4f", "-"))
>>> class R:
...     n_days, kappa = 1095, 1.83946
>>> field_values(R(), fields)
{'n_days': 1095, 'kappa': 1.83946}
>>> print(Summary("Example", [field_table(R(), fields)]))
Example
=======
<BLANKLINE>
days         1,095
kappa [-]   1.8395
"""

from __future__ import annotations

import html
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd


@dataclass(frozen=True)
class Field:
    """One reported quantity of a result.

    Attributes
    ----------
    key : str
        Its name in ``as_dict()``/JSON (and the attribute read, unless ``get`` is given).
    label : str
        Its label in the text and HTML report.
    fmt : str
        Format specification of the value in the report (``format(value, fmt)``).
    unit : str
        Unit, shown in brackets after the label ("" for none).
    get : callable, optional
        ``get(result) -> value`` when the value is not the attribute ``key``.
    empty : str
        What the report shows where the value is undefined (None or NaN).
    """

    key: str
    label: str
    fmt: str = ""
    unit: str = ""
    get: Callable | None = None
    empty: str = "-"

    def value(self, result):
        """The field's value of ``result`` as a plain Python value (None where undefined)."""
        raw = self.get(result) if self.get is not None else getattr(result, self.key)
        return plain(raw)

    def text(self, result) -> str:
        """The formatted value (:attr:`empty` where undefined)."""
        value = self.value(result)
        return self.empty if value is None else format_value(value, self.fmt)

    @property
    def heading(self) -> str:
        """The label with its unit."""
        return f"{self.label} [{self.unit}]" if self.unit else self.label


def plain(value):
    """A JSON-ready version of ``value``: numpy scalars to Python, non-finite floats to None,
    tuples and arrays to lists (recursively).

    >>> plain(np.float64(float("nan"))) is None, plain((np.int64(2), 0.5)), plain(np.bool_(True))
    (True, [2, 0.5], True)
    """
    if value is None or isinstance(value, (str, bool)):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [plain(v) for v in value]
    return value


def format_value(value, fmt: str = "") -> str:
    """``format(value, fmt)``; "-" for None or NaN; a pair as "[lo, hi]"; a dict as
    "key = value, ...".

    >>> format_value(None), format_value(0.123456, ".3f"), format_value([1.0, 2.0], ".1f")
    ('-', '0.123', '[1.0, 2.0]')
    >>> format_value({"alpha": 1.19, "beta": -1.2}, ".3f")
    'alpha = 1.190, beta = -1.200'
    """
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(format_value(v, fmt) for v in value) + "]"
    if isinstance(value, dict):
        return ", ".join(f"{k} = {format_value(v, fmt)}" for k, v in value.items())
    try:
        return format(value, fmt)
    except (TypeError, ValueError):
        return str(value)


def delegated(fields: Sequence[Field], part: str) -> tuple[Field, ...]:
    """``fields`` read from the attribute ``part`` of a result: the declaration of a result
    that reports another result's fields as its own.

    >>> class Outer:
    ...     inner = type("Inner", (), {"n_days": 7})()
    >>> [f.value(Outer()) for f in delegated((Field("n_days", "days", "d"),), "inner")]
    [7]
    """
    return tuple(replace(f, get=lambda r, f=f: f.value(getattr(r, part))) for f in fields)


def field_values(result, fields: Sequence[Field]) -> dict:
    """``{key: value}`` of every field of ``result`` (plain Python values, None where undefined)."""
    return {f.key: f.value(result) for f in fields}


@dataclass(frozen=True)
class Table:
    """One table of a :class:`Summary`.

    ``frame`` holds the values; ``formats`` maps a column to its format specification (a
    column not named is written with ``str``); a table with ``header=False`` is a list of
    labelled values (the index is the label, one column of already formatted text).
    """

    frame: pd.DataFrame
    caption: str = ""
    formats: dict = field(default_factory=dict)
    header: bool = True

    def cells(self) -> list[list[str]]:
        """The formatted cells, row by row, index first."""
        columns = [[format_value(plain(v), self.formats.get(c, "")) for v in self.frame[c]]
                   for c in self.frame.columns]  # column by column, keeping each one's type
        return [[str(label)] + [col[i] for col in columns]
                for i, label in enumerate(self.frame.index)]

    def text(self) -> str:
        """The table as aligned plain text (labels left, values right)."""
        rows = self.cells()
        head = [str(self.frame.index.name or "")] + [str(c) for c in self.frame.columns]
        grid = ([head] if self.header else []) + rows
        widths = [max(len(r[i]) for r in grid) for i in range(len(head))]
        lines = [self.caption] if self.caption else []
        for r in grid:
            cells = [r[0].ljust(widths[0])] + [c.rjust(w) for c, w in zip(r[1:], widths[1:],
                                                                        strict=True)]
            lines.append("   ".join(cells).rstrip())
        if self.header:
            lines.insert(len(lines) - len(rows), "-" * len(lines[-len(rows) - 1]))
        return "\n".join(lines)

    def _repr_html_(self) -> str:
        return self.html()

    def __str__(self) -> str:
        return self.text()

    def html(self) -> str:
        """The table as an HTML ``<table>``."""
        esc = html.escape
        out = ['<table class="squeal-summary">']
        if self.caption:
            out.append(f"<caption>{esc(self.caption)}</caption>")
        if self.header:
            out.append("<thead><tr>" + "".join(
                f"<th>{esc(str(c))}</th>"
                for c in [self.frame.index.name or ""] + list(self.frame.columns))
                + "</tr></thead>")
        out.append("<tbody>")
        for r in self.cells():
            out.append(f"<tr><th>{esc(r[0])}</th>"
                       + "".join(f"<td>{esc(c)}</td>" for c in r[1:]) + "</tr>")
        out.append("</tbody></table>")
        return "".join(out)


def field_table(result, fields: Sequence[Field], caption: str = "") -> Table:
    """A labelled-values :class:`Table` of ``fields`` of ``result``."""
    frame = pd.DataFrame({"value": [f.text(result) for f in fields]},
                         index=pd.Index([f.heading for f in fields]))
    return Table(frame, caption=caption, header=False)


class Summary:
    """A result's report: a title, tables and notes (statsmodels' ``Summary``, in small).

    Parameters
    ----------
    title : str
        First line of the report.
    tables : sequence of Table or pandas.DataFrame
        The tables, main one first (a DataFrame is wrapped in a :class:`Table`).
    notes : sequence of str
        Lines printed after the tables (how a number was made).
    warnings : sequence of str
        Lines printed right under the title (e.g. that the input is synthetic).
    """

    def __init__(self, title: str, tables: Sequence, notes: Sequence[str] = (),
                 warnings: Sequence[str] = ()):
        self.title = title
        self.tables = [t if isinstance(t, Table) else Table(t) for t in tables]
        self.notes = list(notes)
        self.warnings = list(warnings)

    def to_frame(self) -> pd.DataFrame:
        """The main (first) table as a DataFrame (a copy)."""
        return self.tables[0].frame.copy()

    def __str__(self) -> str:
        parts = ["\n".join([self.title, "=" * len(self.title), *self.warnings])]
        parts += [t.text() for t in self.tables]
        if self.notes:
            parts.append("\n".join(self.notes))
        return "\n\n".join(parts)

    def __repr__(self) -> str:
        return str(self)

    def _repr_html_(self) -> str:
        esc = html.escape
        notes = "".join(f"<p>{esc(n)}</p>" for n in self.notes)
        warnings = "".join(f"<p><strong>{esc(w)}</strong></p>" for w in self.warnings)
        return (f'<div class="squeal-summary"><p><strong>{esc(self.title)}</strong></p>'
                + warnings + "".join(t.html() for t in self.tables) + notes + "</div>")

    as_html = _repr_html_


class Reported:
    """What a result with ``as_dict()`` and ``summary()`` gets from them: ``to_json()`` (strict
    JSON of ``as_dict()``), ``str()`` (the text report) and ``_repr_html_`` (what a chapter
    shows).

    Each subclass declares what its ``as_dict()`` holds, so no output can carry a key the
    others do not (``tests/core/test_reported.py`` checks every subclass):

    - :attr:`FIELDS`, one :class:`Field` per single value (a number, a text, an interval), in
      the order of ``as_dict()``; each is shown in the report as its field formats it;
    - :attr:`PARTS`, the names of the other keys: tables of records, lists, nested objects
      and flags, each reported by a table or note of its own.
    """

    #: The single values of ``as_dict()``, in its order (each key is a JSON key).
    FIELDS: tuple[Field, ...] = ()
    #: The other keys of ``as_dict()`` (tables of records, lists, nested objects, flags).
    PARTS: tuple[str, ...] = ()

    @classmethod
    def json_keys(cls) -> tuple[str, ...]:
        """Every key ``as_dict()`` may hold, in its order: :attr:`FIELDS`, then :attr:`PARTS`."""
        return tuple(f.key for f in cls.FIELDS) + tuple(cls.PARTS)

    def to_json(self, **kwargs) -> str:
        """:meth:`as_dict` as strict JSON (undefined values null, never NaN)."""
        return to_json(self.as_dict(), **kwargs)

    def __str__(self) -> str:
        return str(self.summary())

    def _repr_html_(self) -> str:
        return self.summary()._repr_html_()


def to_json(values: dict, **kwargs) -> str:
    """Strict JSON of a result's ``as_dict()`` (no NaN or Infinity: undefined values are null).

    >>> to_json({"a": 1.5, "b": None})
    '{"a": 1.5, "b": null}'
    """
    return json.dumps(plain(values), allow_nan=False, **kwargs)
