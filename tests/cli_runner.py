"""``squeal`` run in-process (:func:`squeal.cli.main`) for the tests, and the simulated
campaigns they read."""

from __future__ import annotations

import contextlib
import io
from pathlib import Path
from typing import NamedTuple

from squeal import cli


class Result(NamedTuple):
    returncode: int
    stdout: str
    stderr: str


def squeal(*args) -> Result:
    """Run ``squeal ARGS`` in-process and capture what it prints (unpacks as
    ``status, stdout, stderr``)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = cli.main([str(a) for a in args])
    return Result(status, out.getvalue(), err.getvalue())


def help_text(*command) -> str:
    """What ``squeal COMMAND --help`` prints (argparse leaves by SystemExit, status 0)."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.suppress(SystemExit):
        cli.main([*command, "--help"])
    return out.getvalue()


def simulate_campaign(folder: Path, seed: int, years: float) -> Path:
    """``squeal simulate --out FOLDER --seed SEED --years YEARS``; the folder."""
    status, _, err = squeal("simulate", "--out", folder, "--seed", seed, "--years", years)
    assert status == 0, err
    return folder


def error_line(result) -> str:
    """The one ``squeal: error:`` line of a run that stopped with exit 2 (``run``'s result)."""
    status, out, err = result
    assert status == 2, (out, err)
    assert len(err) == 1, err
    assert err[0].startswith("squeal: error: ")
    return err[0]
