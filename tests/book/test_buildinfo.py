"""The build stamp names the checked-out commit, and says when the work tree differs."""

from __future__ import annotations

import datetime as dt
import subprocess

from squeal.book import buildinfo
from squeal.paths import ROOT


def test_commit_is_the_checked_out_one():
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True,
                          text=True, check=True).stdout.strip()
    commit = buildinfo.git_commit()
    assert head.startswith(commit.removesuffix("+changes"))


def test_outside_a_checkout_the_commit_is_unknown(tmp_path):
    assert buildinfo.git_commit(tmp_path) == "unknown"


def test_stamp_is_in_utc():
    when = dt.datetime(2026, 12, 16, 23, 30, tzinfo=dt.timezone(dt.timedelta(hours=10)))
    assert buildinfo.build_stamp(when, commit="abc").startswith(
        "commit abc, built 2026-12-16 13:30 UTC, squeal ")
