"""Time ``make book``: a cold build (no stand-in cache) and a second build, per chapter.

    .venv/bin/python benchmarks/bench_book.py [--repeat 3] [--json out.json] [--results CSV]

Each repeat runs, from the repository root, ``make book`` once after ``make clean`` and with
``data/generated/`` removed (cold: no build output, no chapter-time
history, no stand-in campaign, no memoized results -- as on a fresh clone with the environment
ready) and once more straight after (second: the stand-in, the memoized results of
:mod:`squeal.cache.memo` and the chapter-time history are reused). Every build re-executes every
chapter (``--all``, ``execute_notebooks: force``).

Per build it records the wall time and the CPU time of the whole build (every process ``make``
started and waited for: Sphinx, its reading processes and the chapters' kernels), and per
chapter myst-nb's own execution time ("Executed notebook in X seconds", wall) and the CPU time
of the chapter's kernel (``_build/.chapter_cpu.json``, written by ``_ext/parallel_read.py``).
On a shared machine the wall times include waiting for a CPU, so they are upper bounds; the
CPU times hardly depend on the load, and whole-build CPU / number of CPUs is roughly what the
wall time of a quiet machine would be (the chapters run one per CPU) when no single chapter is
longer than that. The load average is printed with every build.

It prints one line per build, then a table per chapter (minimum over the builds of the
execution time and of the kernel CPU time) and the cold and second totals against the
targets, and appends one row per build and per chapter to ``--results`` (default
``benchmarks/results/book.csv``; ``--results ''`` writes nothing).

Targets: cold <= 30 s, second <= 20 s on the project's 2-core machine.
"""

from __future__ import annotations

import argparse
import csv
import datetime as dt
import json
import os
import re
import resource
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from squeal import paths  # noqa: E402

EXECUTED = re.compile(r"(?:^|/)chapters/([\w-]+)\.md: Executed notebook in ([\d.]+) seconds")
TARGETS_S = {"cold": 30.0, "second": 20.0}
CPU_FILE = ROOT / "_build" / ".chapter_cpu.json"
RESULTS = ROOT / "benchmarks" / "results" / "book.csv"
COLUMNS = ("when_utc", "commit", "kind", "repeat", "chapter", "wall_s", "cpu_s", "load_1min",
           "cpus")


def remove_caches() -> None:
    """The cold state of a fresh clone with the environment ready: ``make clean`` (build output,
    chapter-time history, caches) and no ``data/generated/`` (stand-in campaign, memoized
    results, the rail-humidity chapter's station file)."""
    subprocess.run(["make", "clean"], cwd=ROOT, check=True, capture_output=True)
    shutil.rmtree(paths.GENERATED, ignore_errors=True)
    assert not paths.GENERATED.exists() and not (ROOT / "_build").exists()


def children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def build() -> dict:
    """One ``make book``: wall and CPU time [s], per-chapter execution and kernel CPU [s]."""
    CPU_FILE.unlink(missing_ok=True)
    load = os.getloadavg()[0]
    cpu0, start = children_cpu_s(), time.perf_counter()
    result = subprocess.run(["make", "book"], cwd=ROOT, capture_output=True, text=True)
    wall, cpu = time.perf_counter() - start, children_cpu_s() - cpu0
    output = result.stdout + result.stderr
    if result.returncode != 0:
        log = ROOT / "_build" / "bench_book_failure.log"
        log.write_text(output)
        sys.exit(f"make book failed (exit {result.returncode}; whole output in {log}):\n"
                 f"{output[-3000:]}")
    chapters = {m[1]: float(m[2]) for m in EXECUTED.finditer(output)}
    try:
        kernel_cpu = {name.removeprefix("chapters/"): float(v)
                      for name, v in json.loads(CPU_FILE.read_text()).items()}
    except (OSError, ValueError):
        kernel_cpu = {}
    return {"wall_s": wall, "cpu_s": cpu, "load_1min": load, "chapters_s": chapters,
            "chapters_cpu_s": kernel_cpu}


def commit() -> str:
    out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                         text=True)
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
                           capture_output=True, text=True).stdout.strip()
    return out.stdout.strip() + ("+dirty" if dirty else "")


def write_results(path: Path, runs: dict) -> None:
    rows = []
    when = dt.datetime.now(dt.UTC).strftime("%Y-%m-%dT%H:%MZ")
    head, cpus = commit(), os.cpu_count()
    for kind, builds in runs.items():
        for i, b in enumerate(builds, 1):
            common = {"when_utc": when, "commit": head, "kind": kind, "repeat": i,
                      "load_1min": f"{b['load_1min']:.1f}", "cpus": cpus}
            rows.append({**common, "chapter": "(whole build)", "wall_s": f"{b['wall_s']:.1f}",
                         "cpu_s": f"{b['cpu_s']:.1f}"})
            for name in sorted(b["chapters_s"]):
                cpu = b["chapters_cpu_s"].get(name)
                rows.append({**common, "chapter": name, "wall_s": f"{b['chapters_s'][name]:.2f}",
                             "cpu_s": "" if cpu is None else f"{cpu:.2f}"})
    path.parent.mkdir(parents=True, exist_ok=True)
    new = not path.exists()
    with open(path, "a", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        if new:
            writer.writeheader()
        writer.writerows(rows)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="cold + second builds per repeat")
    parser.add_argument("--json", metavar="PATH", help="also write the raw times here")
    parser.add_argument("--results", default=str(RESULTS), metavar="CSV",
                        help="append the times to this CSV ('' = do not)")
    args = parser.parse_args(argv)
    runs = {"cold": [], "second": []}
    for i in range(args.repeat):
        for kind in ("cold", "second"):
            if kind == "cold":
                remove_caches()
            b = build()
            runs[kind].append(b)
            print(f"repeat {i + 1} {kind:6s}: wall {b['wall_s']:6.1f} s, CPU {b['cpu_s']:6.1f} s, "
                  f"load {b['load_1min']:.1f}", flush=True)
    names = sorted({c for rows in runs.values() for r in rows for c in r["chapters_s"]},
                   key=lambda c: -min(r["chapters_s"].get(c, 0.0)
                                      for rows in runs.values() for r in rows))
    print("\nper chapter, minimum over all builds [s] (execution: wall time as myst-nb reports "
          "it; kernel CPU: the chapter's kernel)")
    print(f"  {'chapter':26s} {'execution':>10s} {'kernel CPU':>11s}")
    total_wall = total_cpu = 0.0
    for name in names:
        walls = [r["chapters_s"][name] for rows in runs.values() for r in rows
                 if name in r["chapters_s"]]
        cpus = [r["chapters_cpu_s"][name] for rows in runs.values() for r in rows
                if name in r["chapters_cpu_s"]]
        total_wall += min(walls)
        total_cpu += min(cpus) if cpus else 0.0
        print(f"  {name:26s} {min(walls):10.2f} {min(cpus) if cpus else float('nan'):11.2f}")
    print(f"  {'sum':26s} {total_wall:10.2f} {total_cpu:11.2f}")
    print("\nwhole make book [s]:")
    for kind, rows in runs.items():
        walls = [r["wall_s"] for r in rows]
        best = min(rows, key=lambda r: r["wall_s"])
        status = "meets" if best["wall_s"] <= TARGETS_S[kind] else "misses"
        print(f"  {kind:6s} wall min {best['wall_s']:5.1f} (all: "
              f"{', '.join(f'{w:.1f}' for w in walls)}), CPU {best['cpu_s']:.1f} "
              f"(CPU / {os.cpu_count()} CPUs = {best['cpu_s'] / (os.cpu_count() or 1):.1f}), "
              f"load {best['load_1min']:.1f}; target {TARGETS_S[kind]:.0f} s: {status}")
    if args.json:
        Path(args.json).write_text(json.dumps(runs, indent=1))
    if args.results:
        write_results(Path(args.results), runs)
    return 0


if __name__ == "__main__":
    sys.exit(main())
