"""Time what CI runs, ``bash .ci/run``, on a fresh clone of the current commit, phase by phase.

    .venv/bin/python benchmarks/bench_ci.py [--keep]

The working tree must be clean (the commit is what is measured). The commit is cloned into a
temporary folder (no ``.venv``, no ``data/generated``, no ``_build``: a fresh clone; the pip
download cache of the machine is used, as on any developer's machine), and ``bash .ci/run``
runs there. Each line it prints is time-stamped as it arrives, and the phases are found by the
command lines ``make`` echoes:

- ``setup``: from the start to ruff (creating ``.venv`` from ``requirements.lock``);
- ``lint``: ruff over the code and the chapters;
- ``book``: ``jupyter-book build`` of the whole book (every chapter executed);
- ``pytest``: the whole test suite on every CPU (library, doctests, the chapter tests on the
  chapters the book build executed, the small test books and their browser checks);
- ``browser check``: ``tests/html_check.py`` over every page in Chromium;
- ``pdf``: printing the PDF and checking it.

One row is appended to ``benchmarks/results/ci.csv``: the UTC time the run started, the commit,
the seconds of each phase and of the whole run, the number of tests pytest passed, the CPUs and
the 1-minute load average at the start and at the end (the machine is shared: a loaded machine
gives longer times). The page *How to reproduce this book* quotes the last row.
"""

from __future__ import annotations

import argparse
import csv
import datetime as dt
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results" / "ci.csv"
# The first output line of each phase, in the order make runs them (the commands it echoes).
PHASES = (
    ("setup", re.compile(r"")),
    ("lint", re.compile(r"/ruff check src tests")),
    ("book", re.compile(r"/jupyter-book build \.")),
    ("pytest", re.compile(r"/python -m pytest .*src/squeal tests")),
    ("browser_check", re.compile(r"tests/html_check\.py _build/html")),
    ("pdf", re.compile(r"_ext/book_pdf\.py")),
)
PASSED = re.compile(r"^=+ (\d+) passed")  # pytest's summary line
# The columns of ci.csv (in the order of its first rows, when pytest ran before the book).
COLUMNS = ("started_utc", "commit", "total_s", "setup_s", "lint_s", "pytest_s", "book_s",
           "browser_check_s", "pdf_s", "tests_passed", "cpus", "load_start", "load_end")


def git(*args: str) -> str:
    return subprocess.run(["git", *args], cwd=ROOT, check=True, capture_output=True,
                          text=True).stdout.strip()


def phase_seconds(stamped: list[tuple[float, str]], end: float) -> dict[str, float]:
    """Seconds of each phase from (time, line) pairs: a phase lasts from its first line to the
    next phase's first line (the last one to ``end``).

    >>> lines = [(0.0, "pip"), (40.0, ".venv/bin/ruff check src tests _ext"),
    ...          (50.0, ".venv/bin/jupyter-book build . --all -W --keep-going"),
    ...          (130.0, ".venv/bin/python -m pytest -n auto src/squeal tests"),
    ...          (380.0, ".venv/bin/python tests/html_check.py _build/html --screenshots x"),
    ...          (400.0, ".venv/bin/python _ext/book_pdf.py")]
    >>> phase_seconds(lines, end=430.0)
    {'setup': 40.0, 'lint': 10.0, 'book': 80.0, 'pytest': 250.0, 'browser_check': 20.0, 'pdf': 30.0}
    """
    starts = {"setup": 0.0}
    for name, pattern in PHASES[1:]:
        start = next((t for t, line in stamped if pattern.search(line)), None)
        if start is None:
            raise ValueError(f"phase {name!r} not found in the output")
        starts[name] = start
    names = [name for name, _ in PHASES]
    bounds = [starts[n] for n in names] + [end]
    if bounds != sorted(bounds):
        raise ValueError(f"phases out of order: {starts}")
    return {n: round(bounds[i + 1] - bounds[i], 1) for i, n in enumerate(names)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--keep", action="store_true", help="keep the clone (its _build)")
    args = parser.parse_args(argv)
    if git("status", "--porcelain", "--untracked-files=no"):
        sys.exit("bench_ci: the working tree has uncommitted changes; commit them first")
    commit = git("rev-parse", "--short=12", "HEAD")
    folder = Path(tempfile.mkdtemp(prefix="squeal-ci-"))
    clone = folder / "clone"
    subprocess.run(["git", "clone", "--quiet", "--no-checkout", str(ROOT), str(clone)],
                   check=True)
    subprocess.run(["git", "-C", str(clone), "checkout", "--quiet", commit], check=True)
    started = dt.datetime.now(dt.UTC)
    load_start = os.getloadavg()[0]
    t0 = time.perf_counter()
    env = {k: v for k, v in os.environ.items() if not k.startswith(("VIRTUAL_ENV", "PYTHON"))}
    env["PYTHONUNBUFFERED"] = "1"  # each line as it is printed (the phases are timed by lines)
    process = subprocess.Popen(["bash", ".ci/run"], cwd=clone, env=env, text=True,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, bufsize=1)
    stamped, log = [], folder / "ci.log"
    with open(log, "w") as out:
        for line in process.stdout:
            stamped.append((time.perf_counter() - t0, line))
            out.write(line)
            out.flush()  # so the run can be followed (tail -f) while it goes
    code = process.wait()
    total = time.perf_counter() - t0
    if code != 0:
        sys.exit(f"bench_ci: bash .ci/run failed (exit {code}); output in {log}")
    seconds = phase_seconds(stamped, total)
    passed = [int(m[1]) for _, line in stamped for m in [PASSED.search(line)] if m]
    row = {"started_utc": started.strftime("%Y-%m-%d %H:%M"), "commit": commit,
           "total_s": round(total, 1), **{f"{k}_s": v for k, v in seconds.items()},
           "tests_passed": max(passed) if passed else "",
           "cpus": os.cpu_count(), "load_start": round(load_start, 1),
           "load_end": round(os.getloadavg()[0], 1)}
    new = not RESULTS.exists()
    with open(RESULTS, "a", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        if new:
            writer.writeheader()
        writer.writerow(row)
    print(", ".join(f"{k} {v}" for k, v in row.items()))
    if args.keep:
        print(f"clone kept in {clone}")
    else:
        shutil.rmtree(folder, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
