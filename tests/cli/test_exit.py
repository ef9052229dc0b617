"""The installed ``squeal`` ends with 0 or 2 (130/143 on signals), never a native crash at exit.

Under heavy load ``tests/cli/test_property_cli.py`` once saw ``squeal days`` print its correct
one-line error and then die with status -6 (SIGABRT), ``terminate called without an active
exception``: C++ ``std::terminate`` from native thread pools (pyarrow's, DuckDB's) torn down
while the interpreter finalizes (apache/arrow#34314). The console entry point
(:mod:`squeal.__main__`) now flushes, runs the ``atexit`` handlers and leaves with
:func:`os._exit`, so that teardown never runs.

What was measured (``python -m squeal days`` strict on the malformed file below, 400 runs one
after another on the shared 2-core machine at load average 6-10, no extra busy loop): before the
change 399 exits 2 and 1 exit -6 with ``terminate called without an active exception`` after the
correct error line; after it 400 exits 2, none with ``terminate``. At about 1 in 400, 1 against
0 is no statistical proof; the case for the fix is that the abort happens in the teardown that
``os._exit`` skips. These 40 runs cannot prove the race absent either; they make a regression
likely to show over CI runs. Native threads alive when :func:`squeal.cli.main` returns in that
case: 8 before, 5 after (one-block CSV files are now read without Arrow's CPU pool). The other
tests check what ``os._exit`` could otherwise lose: buffered stdout, ``--help``'s status,
``atexit`` handlers, temporaries.
"""

from __future__ import annotations

import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

SQUEAL = Path(sys.executable).with_name("squeal")
BAD_PASSES = ("timestamp,speed_kmh,squeal\n"
              "2019-01-01T09:00:00+10,50.0,1\n"
              "2019-01-01T10:00:00+10,fast,0\n"
              "2019-01-02T09:00:00+10,60.0\n"
              "2019-01-02T11:00:00+10,70,1\n")
GOOD_PASSES = ("timestamp,speed_kmh,squeal\n"
               "2019-01-01T09:00:00+10,50.0,1\n"
               "2019-01-01T10:00:00+10,40.5,0\n"
               "2019-01-02T11:00:00+10,70,1\n")
WEATHER = "date,rh_percent\n2019-01-01,50\n2019-01-02,60\n"
RUNS = 40


def _folder(tmp_path: Path, passes: str) -> Path:
    (tmp_path / "p.csv").write_text(passes)
    (tmp_path / "w.csv").write_text(WEATHER)
    return tmp_path


def _squeal(*args, cwd: Path, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([str(SQUEAL), *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300, **kw)


def test_strict_error_mid_read_exits_2_every_time(tmp_path):
    folder = _folder(tmp_path, BAD_PASSES)
    args = ("days", "--passes", "p.csv", "--weather", "w.csv", "--out", "d.csv")
    with ThreadPoolExecutor(max_workers=4) as pool:  # concurrent runs: more load, more races
        results = list(pool.map(lambda _: _squeal(*args, cwd=folder), range(RUNS)))
    statuses = sorted({r.returncode for r in results})
    crashed = [r.stderr for r in results if r.returncode != 2 or "terminate" in r.stderr]
    assert statuses == [2] and not crashed, (statuses, crashed[:3])
    for r in results:
        assert r.stderr == "squeal: error: p.csv:3: column speed_kmh: not a number: 'fast'\n"
        assert r.stdout == ""
    assert sorted(p.name for p in folder.iterdir()) == ["p.csv", "w.csv"]  # no temporary left


def test_day_table_on_stdout_is_flushed_before_exit(tmp_path):
    folder = _folder(tmp_path, GOOD_PASSES)
    to_file = _squeal("days", "--passes", "p.csv", "--weather", "w.csv", "--out", "d.csv",
                      cwd=folder)
    assert to_file.returncode == 0, to_file.stderr
    to_stdout = _squeal("days", "--passes", "p.csv", "--weather", "w.csv", cwd=folder)
    assert to_stdout.returncode == 0, to_stdout.stderr
    assert to_stdout.stdout == (folder / "d.csv").read_text()
    assert to_stdout.stdout.count("\n") == 3  # header and two days
    assert "passes read" in to_stdout.stderr  # the summary on stderr is flushed too


def test_help_keeps_its_exit_status(tmp_path):
    result = _squeal("--help", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "usage:" in result.stdout and "days" in result.stdout


def test_entry_point_runs_atexit_handlers_before_os_exit(tmp_path):
    code = ("import atexit, sys\n"
            "atexit.register(lambda: print('atexit ran', file=sys.stderr))\n"
            "sys.argv = ['squeal', 'days', '--passes', 'p.csv', '--weather', 'w.csv']\n"
            "from squeal.__main__ import main\n"
            "main()\n"
            "print('not reached', file=sys.stderr)\n")
    folder = _folder(tmp_path, BAD_PASSES)
    result = subprocess.run([sys.executable, "-c", code], cwd=folder, capture_output=True,
                            text=True, timeout=300)
    assert result.returncode == 2
    assert result.stderr.splitlines() == [
        "squeal: error: p.csv:3: column speed_kmh: not a number: 'fast'", "atexit ran"]


# ------------------------------------------------------------------------------------------
# Standard streams closed or full: exit 2, never a result that went nowhere, never the account
# inside the result, and no earlier output changed by a run that failed
# ------------------------------------------------------------------------------------------

SITE = ("--passes", "p.csv", "--weather", "w.csv")


def _digests(folder: Path) -> dict:
    import hashlib

    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in folder.iterdir()}


def _closing(fd: int):
    import os

    return lambda: os.close(fd)


@pytest.mark.parametrize("args", [
    ("days", *SITE), ("fit", *SITE), ("compare", *SITE), ("check-speed", *SITE),
    ("predict", "--rh", "50"), ("days", *SITE, "--lenient", "--rejects", "r.csv")])
def test_a_result_for_a_closed_stdout_is_refused_before_reading(tmp_path, args):
    folder = _folder(tmp_path, GOOD_PASSES)
    (folder / "r.csv").write_text("an earlier rejects file\n")
    before = _digests(folder)
    result = subprocess.run([str(SQUEAL), *args], cwd=folder, stdout=None, stderr=subprocess.PIPE,
                            text=True, timeout=300, preexec_fn=_closing(1))
    assert result.returncode == 2, result.stderr
    assert result.stderr == (f"squeal: error: {args[0]}: standard output is closed, so the "
                             "result would go nowhere"
                             + (" (give --out FILE)" if args[0] == "days" else "") + "\n")
    assert _digests(folder) == before


def test_days_to_a_file_runs_with_stdout_closed(tmp_path):
    folder = _folder(tmp_path, GOOD_PASSES)
    result = subprocess.run([str(SQUEAL), "days", *SITE, "--out", "d.csv"], cwd=folder,
                            stderr=subprocess.PIPE, text=True, timeout=300,
                            preexec_fn=_closing(1))
    assert result.returncode == 0, result.stderr
    assert (folder / "d.csv").read_text().count("\n") == 3


def test_with_stderr_closed_stdout_holds_the_table_and_nothing_else(tmp_path):
    folder = _folder(tmp_path, GOOD_PASSES)
    table = _squeal("days", *SITE, cwd=folder).stdout
    result = subprocess.run([str(SQUEAL), "days", *SITE], cwd=folder, stdout=subprocess.PIPE,
                            text=True, timeout=300, preexec_fn=_closing(2))
    assert result.returncode == 0
    assert result.stdout == table and "passes read" not in result.stdout
    failed = subprocess.run([str(SQUEAL), "days", "--passes", "missing.csv", "--weather",
                             "w.csv"], cwd=folder, stdout=subprocess.PIPE, text=True,
                            timeout=300, preexec_fn=_closing(2))
    assert failed.returncode == 2 and failed.stdout == ""


@pytest.mark.parametrize("passes, status", [(BAD_PASSES, 2), (GOOD_PASSES, 2)])
def test_stderr_on_a_full_device_is_exit_2_and_changes_nothing(tmp_path, passes, status):
    folder = _folder(tmp_path, passes)
    (folder / "d.csv").write_text("an earlier output\n")
    before = _digests(folder)
    with open("/dev/full", "w") as full:
        result = subprocess.run([str(SQUEAL), "days", *SITE, "--out", "d.csv"], cwd=folder,
                                stdout=subprocess.PIPE, stderr=full, text=True, timeout=300)
    # the bad row's error, or the good run's account, cannot be written: either way exit 2,
    # and the run that could not say what it read has replaced nothing
    assert result.returncode == status and result.stdout == ""
    assert _digests(folder) == before


def test_stdout_on_a_full_device_is_one_line_and_no_rejects_file_is_replaced(tmp_path):
    folder = _folder(tmp_path, BAD_PASSES)
    (folder / "r.csv").write_text("an earlier rejects file\n")
    before = _digests(folder)
    with open("/dev/full", "w") as full:
        result = subprocess.run([str(SQUEAL), "days", *SITE, "--lenient", "--rejects", "r.csv"],
                                cwd=folder, stdout=full, stderr=subprocess.PIPE, text=True,
                                timeout=300)
    assert result.returncode == 2
    assert result.stderr == ("squeal: error: cannot write the result to standard output: "
                             "No space left on device\n")
    assert _digests(folder) == before


def test_a_reader_that_goes_away_ends_the_run_as_a_success_with_its_files(tmp_path):
    import pandas as pd

    days = pd.date_range("2001-01-01", periods=2500)  # a table larger than a pipe's buffer
    rows = ["timestamp,speed_kmh,squeal"] + [
        f"{d:%Y-%m-%d}T{9 + k}:00:00+10,{30 + k},{int(k == 0)}" for d in days for k in range(3)]
    rows.append("2001-01-02T09:30:00+10,fast,0")
    (tmp_path / "p.csv").write_text("\n".join(rows) + "\n")
    (tmp_path / "w.csv").write_text("date,rh_percent\n" + "".join(
        f"{d:%Y-%m-%d},{30 + k % 50}\n" for k, d in enumerate(days)))
    (tmp_path / "r.csv").write_text("an earlier rejects file\n")
    proc = subprocess.Popen([str(SQUEAL), "days", *SITE, "--lenient", "--rejects", "r.csv"],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout.read(10) == b"date,n_pas"
    proc.stdout.close()  # as `| head -c 10` does, with most of the table still to come
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=300) == 0, err
    assert "Traceback" not in err and "Exception ignored" not in err
    assert "not a number: 'fast'" in (tmp_path / "r.csv").read_text()
