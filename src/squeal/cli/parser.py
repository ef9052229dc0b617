"""The command line's parser: argparse, with three changes that every subcommand inherits.

- **Errors are one line** (:class:`~squeal.errors.SquealError`, exit status 2), like every other
  user error.
- **What was typed is recorded.** Each option's action notes, in the namespace's
  :data:`GIVEN` dictionary, the option string under which it was given, once per occurrence;
  argparse's defaults never pass through an action, so ``given(args)`` holds exactly the options
  the user typed (an explicit ``--rail-sun-hours 6 18`` is told apart from the default 6 18).
  An option given a second time is refused there and then ("given twice"), unless its action
  accumulates (``append``/``extend``, or an action class with ``accumulates = True``:
  ``--passes``, ``--weather``, ``--rh``), whose values are then one list.
- **Negative numbers in every notation are values.** argparse takes ``-2`` and ``-0.5`` for
  numbers but ``-2.2e-3`` (or ``-1e3``, ``-inf``) for an unknown option, so ``--mu1 -2.2e-3``
  was refused although the paper's own slope is negative. :data:`NEGATIVE_NUMBER` is the
  pattern this parser uses instead (no squeal option looks like a number).
"""

from __future__ import annotations

import argparse
import re

from squeal.errors import SquealError

#: Attribute of the parsed namespace: option dest -> the option strings typed, in order.
GIVEN = "_given"

#: A negative number as a command-line value: integer, decimal, scientific notation, inf, nan.
NEGATIVE_NUMBER = re.compile(r"^-(?:(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|inf(?:inity)?|nan)$",
                             re.IGNORECASE)

#: argparse actions whose repeated use accumulates values instead of replacing them.
ACCUMULATING_ACTIONS = ("append", "extend")


def given(args) -> dict[str, list[str]]:
    """The options typed on the command line: dest -> option strings, in order."""
    return getattr(args, GIVEN, {})


def typed(args, dest: str) -> str | None:
    """The option string under which ``dest`` was first typed (None if it was not)."""
    strings = given(args).get(dest)
    return strings[0] if strings else None


_COUNTING: dict[type, type] = {}


def _counting(action_class: type) -> type:
    """A subclass of ``action_class`` that records each use in :data:`GIVEN` and refuses a
    second use of an option that does not accumulate (``accumulates``)."""
    if action_class not in _COUNTING:
        def __call__(self, parser, namespace, values, option_string=None):
            record = namespace.__dict__.setdefault(GIVEN, {})
            uses = record.setdefault(self.dest, [])
            uses.append(option_string or self.dest)
            if len(uses) > 1 and not self.accumulates:
                typed_as = " and ".join(dict.fromkeys(uses))
                raise argparse.ArgumentError(self, f"given twice (as {typed_as}): give it once")
            action_class.__call__(self, parser, namespace, values, option_string)

        _COUNTING[action_class] = type(f"Counting{action_class.__name__}", (action_class,),
                                       {"__call__": __call__})
    return _COUNTING[action_class]


class ArgumentParser(argparse.ArgumentParser):
    """argparse's parser with one-line errors, a record of what was typed and negative numbers
    in scientific notation (module docstring)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE_NUMBER

    def add_argument(self, *args, **kwargs):
        action = super().add_argument(*args, **kwargs)
        if action.option_strings and kwargs.get("action") not in ("help", "version"):
            accumulates = (kwargs.get("action") in ACCUMULATING_ACTIONS
                           or getattr(type(action), "accumulates", False))
            action.__class__ = _counting(type(action))
            action.accumulates = accumulates
        return action

    def parse_args(self, args=None, namespace=None):
        """As argparse's, with words argparse cannot place named by the subcommand."""
        parsed, extras = self.parse_known_args(args, namespace)
        if extras:
            command = getattr(parsed, "command", None)
            where = f"{command}: " if command else ""
            self.error(f"{where}unrecognized arguments: {' '.join(extras)} (see 'squeal "
                       f"{command + ' ' if command else ''}--help')")
        return parsed

    def error(self, message):  # one line, exit 2, like every other user error
        prog = self.prog.removeprefix("squeal").strip()
        raise SquealError(f"{prog}: {message}" if prog else message)
