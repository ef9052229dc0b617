"""squeal.cache.filelock: one holder at a time per path, across processes, although every holder
removes the lock file; and no lock file left behind."""

from __future__ import annotations

import fcntl
import os
import subprocess
import sys
from pathlib import Path

from squeal.cache import filelock

WORKER = """
import os, sys, time
from squeal.cache import filelock
lock, log, rounds = sys.argv[1], sys.argv[2], int(sys.argv[3])
for _ in range(rounds):
    with filelock.entry_lock(lock):
        with open(log, "a") as f:
            f.write(f"in {os.getpid()}\\n")
        time.sleep(0.002)
        with open(log, "a") as f:
            f.write(f"out {os.getpid()}\\n")
"""


def test_one_holder_at_a_time_across_processes(tmp_path):
    """Four processes take and release the same lock 40 times each: every "in" is followed by
    the same process's "out" before anyone else's "in". Without the check on taking the lock,
    a process that waited on a removed file and a newcomer on its successor would both hold
    it, and their lines would interleave."""
    lock, log = tmp_path / ".entry.lock", tmp_path / "log"
    children = [subprocess.Popen([sys.executable, "-c", WORKER, lock, log, "40"])
                for _ in range(4)]
    assert [c.wait(timeout=120) for c in children] == [0] * 4
    lines = log.read_text().splitlines()
    assert len(lines) == 4 * 40 * 2
    for enter, leave in zip(lines[::2], lines[1::2], strict=True):
        assert enter.startswith("in ") and leave == "out " + enter[3:], (enter, leave)
    assert sorted(os.listdir(tmp_path)) == ["log"]  # no lock file left


def test_lock_file_removed_even_when_the_block_fails(tmp_path):
    lock = tmp_path / ".entry.lock"
    try:
        with filelock.entry_lock(lock):
            raise RuntimeError("boom")
    except RuntimeError:
        pass
    assert not lock.exists()
    with filelock.entry_lock(lock):  # and it can be taken again at once
        assert lock.exists()


def test_only_unused_lock_files_are_removed(tmp_path):
    stale, held = tmp_path / ".a.lock", tmp_path / ".b.lock"
    stale.touch()
    held.touch()
    fd = os.open(held, os.O_RDWR)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        removed = filelock.remove_unused_locks([stale, held, tmp_path / ".none.lock"])
        assert removed == [stale]
        assert not stale.exists() and held.exists()
    finally:
        os.close(fd)
    assert filelock.remove_unused_locks([held]) == [held] and not Path(held).exists()
