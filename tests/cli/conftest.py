"""The in-process runner the hostile command-line tests share."""

from __future__ import annotations

import os

import pytest

from squeal import cli


@pytest.fixture
def run(tmp_path, monkeypatch, capsys):
    """``run(*args)`` -> (status, stdout, stderr lines) of ``squeal`` run in ``tmp_path``;
    bytes arguments (file names that are not UTF-8) are passed as the OS would."""
    monkeypatch.chdir(tmp_path)

    def go(*args):
        status = cli.main([os.fsdecode(a) if isinstance(a, bytes) else str(a) for a in args])
        out, err = capsys.readouterr()
        assert "Traceback" not in err
        return status, out, err.strip().splitlines()

    return go
