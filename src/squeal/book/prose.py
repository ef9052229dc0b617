"""Numbers as the book's prose writes them: no E-notation ("2.2e-04"), powers of ten as
superscripts, and differences at the level of rounding error said as a bound.

>>> times_ten(0.000224)
'2.2 × 10⁻⁴'
>>> times_ten(-31500.0, digits=3)
'−3.15 × 10⁴'
>>> below_power_of_ten(3.1e-13)
'below 10⁻¹²'
>>> below_power_of_ten(0.0)
'exactly 0'
"""

from __future__ import annotations

import math

_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def power_of_ten(exponent: int) -> str:
    """``10`` with ``exponent`` as a superscript, e.g. ``'10⁻⁶'``.

    >>> power_of_ten(-6)
    '10⁻⁶'
    """
    return "10" + str(int(exponent)).translate(_SUPERSCRIPT)


def times_ten(value: float, digits: int = 2) -> str:
    """``value`` as ``m × 10ⁿ`` with ``digits`` significant digits (the minus sign as U+2212).

    Parameters
    ----------
    value : float
        A finite, non-zero number.
    digits : int
        Significant digits of the mantissa.
    """
    value = float(value)
    if not math.isfinite(value) or value == 0.0:
        raise ValueError(f"times_ten needs a finite non-zero number, got {value!r}")
    mantissa, exponent = f"{value:.{digits - 1}e}".split("e")
    return f"{mantissa.replace('-', '−')} × {power_of_ten(int(exponent))}"


def below_power_of_ten(value: float) -> str:
    """A bound for a difference at the level of rounding: ``'below 10ⁿ'`` with the smallest
    power of ten above ``|value|``, or ``'exactly 0'``."""
    size = abs(float(value))
    if size == 0.0:
        return "exactly 0"
    if not math.isfinite(size):
        raise ValueError(f"below_power_of_ten needs a finite number, got {value!r}")
    return f"below {power_of_ten(math.floor(math.log10(size)) + 1)}"
