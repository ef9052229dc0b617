"""The build stamp of the book: which commit of this repository, when, which package version.

Shown on the book's first page and on the PDF's title page, so a printed or cited copy says
exactly what it was built from.
"""

from __future__ import annotations

import datetime as _dt
import subprocess

from squeal import __version__
from squeal.paths import ROOT


def git_commit(root=ROOT) -> str:
    """Short hash of the checked-out commit, with ``+changes`` when the work tree differs from
    it; ``"unknown"`` outside a git checkout or without git."""
    try:
        commit = subprocess.run(["git", "-C", str(root), "rev-parse", "--short=12", "HEAD"],
                                capture_output=True, text=True, timeout=10, check=True)
        status = subprocess.run(["git", "-C", str(root), "status", "--porcelain",
                                 "--untracked-files=no"],
                                capture_output=True, text=True, timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return commit.stdout.strip() + ("+changes" if status.stdout.strip() else "")


def build_stamp(now: _dt.datetime | None = None, commit: str | None = None) -> str:
    """One line: commit, UTC date and time, package version.

    >>> when = _dt.datetime(2026, 12, 16, 15, 4, tzinfo=_dt.UTC)
    >>> build_stamp(when, commit="0123abcd")  # doctest: +ELLIPSIS
    'commit 0123abcd, built 2026-12-16 15:04 UTC, squeal ...'
    """
    now = (now or _dt.datetime.now(_dt.UTC)).astimezone(_dt.UTC)
    commit = git_commit() if commit is None else commit
    return f"commit {commit}, built {now:%Y-%m-%d %H:%M} UTC, squeal {__version__}"
