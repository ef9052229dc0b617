"""Tables as the book shows them: narrow enough for the page column, numbers rounded and never
in E-notation."""

from __future__ import annotations

import hashlib
import math

_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")
#: Below this magnitude a number is written m × 10ⁿ (where ``g`` would switch to E-notation).
_SMALLEST_PLAIN = 1e-4


def table_number(value: float, digits: int = 4, decimals: int | None = None) -> str:
    """A number as a book table writes it: ``decimals`` places, or ``digits`` significant
    digits; never in E-notation (``2.5e-05``): below 10⁻⁴ as ``2.5 × 10⁻⁵``, from 10^digits
    up as a whole number with thousands separators. The minus sign is U+2212.

    >>> table_number(0.0123456), table_number(-2.5e-5), table_number(123456.7)
    ('0.01235', '−2.5 × 10⁻⁵', '123,457')
    >>> table_number(1234.5678), table_number(9999.7), table_number(2.0 / 3.0, decimals=2)
    ('1235', '10,000', '0.67')
    """
    value = float(value)
    if decimals is not None:
        text = f"{value:.{decimals}f}"
    elif value == 0.0 or not math.isfinite(value):
        text = f"{value:g}"
    elif abs(value) >= 10.0 ** digits:
        text = f"{value:,.0f}"
    elif abs(value) < _SMALLEST_PLAIN:
        mantissa, exponent = f"{value:.{digits - 1}e}".split("e")
        if "." in mantissa:
            mantissa = mantissa.rstrip("0").rstrip(".")
        text = f"{mantissa} \u00d7 10" + str(int(exponent)).translate(_SUPERSCRIPT)
    else:
        text = f"{value:.{digits}g}"
        if "e" in text:  # rounded up to 10^digits (9999.7 at 4 digits)
            text = f"{value:,.0f}"
    return text.replace("-", "\u2212")


def book_table(frame, digits: int = 4, index: bool = False, rename: dict | None = None,
               decimals: int | None = None):
    """A table as the book shows it: narrow enough for the page column.

    Headers lose their underscores (so they wrap at the spaces), numbers are rounded to
    ``digits`` significant digits (or to ``decimals`` places) by :func:`table_number`, never in
    E-notation, the row numbers are hidden; with
    ``index=True`` the index levels become the first columns (an unnamed level gets an empty
    header).

    Parameters
    ----------
    frame : pandas.DataFrame
    rename : dict, optional
        Column (or index level) name -> header, for headers shorter than the names.

    Returns
    -------
    pandas.io.formats.style.Styler
    """
    import pandas as pd

    rename = rename or {}
    table = frame.copy()
    if index:
        names = [name if name is not None else "" for name in table.index.names]
        table.index = table.index.set_names([f"_level{i}" if n == "" else n
                                             for i, n in enumerate(names)])
        table = table.reset_index()
        table.columns = [("" if str(c).startswith("_level") else c) for c in table.columns]
    headers = [rename.get(c, str(c).replace("_", " ")) for c in table.columns]
    floats = [c for c in table.columns if pd.api.types.is_float_dtype(table[c])]
    table.columns = pd.Index(headers)
    float_headers = [headers[list(table.columns).index(h)] for h in
                     [rename.get(c, str(c).replace("_", " ")) for c in floats]]
    uuid = hashlib.sha1(repr((headers, table.shape)).encode()).hexdigest()[:8]  # same each build
    return (table.style.set_uuid(uuid).hide(axis="index")
            .format(lambda v: "" if pd.isna(v) else table_number(v, digits, decimals),
                    subset=float_headers))
