"""A library's warnings during a command, caught and said in squeal's own lines.

statsmodels, scipy and numpy report trouble with :mod:`warnings` (``SingularMatrixWarning``,
``ConvergenceWarning``, ``RuntimeWarning``), which Python prints as two lines each (the message
and the source line that raised it). A failed run must say one line, so the warnings raised
during a command are recorded instead (under the filters in force: what Python would have
shown) and

- folded into the error line of a failed run (:meth:`Caught.folded`), at most
  :data:`MAX_FOLDED` of them, each shortened to :data:`MAX_CHARS` characters;
- given one line each, ``squeal: warning: ...``, after a successful run (:meth:`Caught.report`),
  so that a result reached despite them is not mistaken for a clean one.
"""

from __future__ import annotations

import contextlib
import sys
import warnings
from collections.abc import Iterator

#: Most warnings folded into an error line, and most characters of each.
MAX_FOLDED, MAX_CHARS = 2, 160


def _source(w: warnings.WarningMessage) -> str:
    """The library that warned: the top-level package of the warning's class, or of the file
    that raised it (numpy's RuntimeWarning is a builtin class)."""
    module = getattr(w.category, "__module__", "builtins")
    if module != "builtins":
        return module.split(".")[0]
    parts = str(w.filename).replace("\\", "/").split("/")
    if "site-packages" in parts and parts.index("site-packages") + 1 < len(parts):
        return parts[parts.index("site-packages") + 1].removesuffix(".py")
    return "python"


def _text(w: warnings.WarningMessage) -> str:
    message = " ".join(str(w.message).split())
    if len(message) > MAX_CHARS:
        message = message[:MAX_CHARS - 3].rstrip() + "..."
    return f"{_source(w)} {w.category.__name__}: {message}"


class Caught:
    """The distinct warnings recorded during a command, in order."""

    def __init__(self, records: list):
        self._records = records

    def lines(self) -> list[str]:
        return list(dict.fromkeys(_text(w) for w in self._records))

    def folded(self) -> str:
        """``" (while: ...; ...)"`` to end an error line, or ``""``."""
        lines = self.lines()
        if not lines:
            return ""
        more = len(lines) - MAX_FOLDED
        shown = "; ".join(lines[:MAX_FOLDED]) + (f"; {more} more" if more > 0 else "")
        return f" (the numerical library warned: {shown})"

    def report(self) -> None:
        """One line per distinct warning on standard error (nothing if it is closed)."""
        for line in self.lines():
            if sys.stderr is not None:
                print(f"squeal: warning: {line}", file=sys.stderr)


@contextlib.contextmanager
def caught_warnings() -> Iterator[Caught]:
    """Record the warnings raised within the block (:class:`Caught`), instead of printing."""
    with warnings.catch_warnings(record=True) as records:
        yield Caught(records)
