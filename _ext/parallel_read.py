"""Read -- and so execute -- the book's chapters in parallel processes, longest first.

myst-nb executes a notebook while Sphinx reads its page (``execute_notebooks: force``: every
chapter, every build). Sphinx reads pages in parallel processes when it runs with more than one
job and every extension declares itself parallel-read safe, but Jupyter Book 1's ``build``
command has no ``-j`` option, and Sphinx hands each process an equal *number* of pages, so one
slow chapter and three others would share one process while another sits idle.

This extension

- sets the number of parallel jobs from the config value ``book_read_jobs`` (0, the default:
  the machine's CPU count; 1: read serially as before), and declares the two extensions Jupyter
  Book loads without a declaration (:data:`UNDECLARED_BUT_SAFE`) safe, with the reason;
- gives each process one page at a time (Sphinx's ``make_chunks``, which the builder calls for
  its parallel read, returns one page per chunk), and orders the pages longest first by the
  longest of their execution times in the last :data:`HISTORY` builds
  (``_build/.chapter_times.json``, written at the end of each build from myst-nb's own
  execution records; on a first build, the chapters' times in the latest cold build measured
  by ``benchmarks/bench_book.py``, ``benchmarks/results/book.csv``, and without those the
  larger source file first), so that the slowest chapter starts at once and the others fill
  the other processes -- also in a build whose cached results (:mod:`squeal.cache.memo`) are gone,
  where the chapter that was quick last time is slow again. Only the order depends on these
  times, never what is executed.

Per page it also records the CPU time [s] of the processes the page's reading started and
waited for -- the chapter's kernel (``resource.getrusage(RUSAGE_CHILDREN)`` around the read, plus
the CPU of a kernel forked by ``_ext/fork_kernels.py``'s zygote, which reports it) --
in ``_build/.chapter_cpu.json``: unlike the execution times, which include waiting for a CPU
on a busy machine, these hardly depend on the load (``benchmarks/bench_book.py`` reports both).

Each chapter's kernel gets one BLAS/OpenMP thread (:data:`ONE_THREAD`, set in the environment
the kernels inherit, unless already set): the chapters already run one per CPU, so BLAS's own
threads would only compete with the other chapter for the same CPUs. Measured on the 2-core
machine: the network chapter's pooled fit took 1.35 s of CPU (4.8 s wall, under load) with
OpenBLAS's default two threads and 0.49 s (1.7 s) with one.

Nothing is cached: every chapter is still executed on every build, and a failing cell still
fails the build (``nb_execution_raise_on_error``; ``-W``), with the cell's traceback printed
(a reading process's error reaches the main process with only the page's name). Sphinx's
pinned version (7.4) defines the parallel read this relies on
(``sphinx.builders.Builder._read_parallel``).
"""

from __future__ import annotations

import json
import os
import resource
import sys
from pathlib import Path

import sphinx.builders

TIMES_NAME = ".chapter_times.json"
CPU_NAME = ".chapter_cpu.json"
#: Key of the kernel CPU time in ``env.metadata[docname]`` (merged from the reading processes).
CPU_KEY = "parallel_read_kernel_cpu_s"


def _one_page_per_chunk(arguments, nproc, maxbatch=10):
    return [[name] for name in arguments]


#: How many builds' execution times are kept per chapter for the ordering.
HISTORY = 5


def _history(value) -> list[float]:
    if isinstance(value, (int, float)):
        return [float(value)]
    if isinstance(value, list):
        return [float(v) for v in value if isinstance(v, (int, float))]
    return []


def merged_history(previous: dict, latest: dict[str, float]) -> dict[str, list[float]]:
    """Each chapter's latest execution time [s] before its earlier ones, at most
    :data:`HISTORY` (a file of the old format, one number per chapter, is read as a history of
    one)."""
    return {name: [t, *_history(previous.get(name))][:HISTORY] for name, t in latest.items()}


def _longest(value) -> float:
    return max(_history(value), default=0.0)


def _times_path(app) -> Path:
    return Path(app.outdir).parent / TIMES_NAME


#: Extensions that Jupyter Book loads which do not declare their parallel safety although they
#: are safe, and why (Sphinx would otherwise warn, which -W makes an error, and read serially).
UNDECLARED_BUT_SAFE = {
    # It only replaces TocTreeCollector.assign_section_numbers, which Sphinx calls in the main
    # process after the parallel read, on the environment merged from every process.
    "sphinx_multitoc_numbering",
    # It adds node types and per-page transforms that act only for the LaTeX builder; its
    # config-inited and builder-inited handlers run in the main process before any page is
    # read (the two flags it sets on the environment are inherited by the reading processes).
    "sphinx_jupyterbook_latex",
}


#: Thread counts for the kernels when chapters run in parallel (see the module docstring).
ONE_THREAD = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _set_jobs(app, config) -> None:
    jobs = int(config.book_read_jobs) or (os.cpu_count() or 1)
    if jobs > 1:
        app.parallel = jobs
        for name, value in ONE_THREAD.items():
            os.environ.setdefault(name, value)
        for name in UNDECLARED_BUT_SAFE:
            extension = app.extensions.get(name)
            if extension is not None and extension.parallel_read_safe is None:
                extension.parallel_read_safe = True
                extension.parallel_write_safe = True


#: Where ``benchmarks/bench_book.py`` keeps its measurements (relative to the book's folder).
BENCHMARK_RESULTS = Path("benchmarks") / "results" / "book.csv"


def measured_cold_times(path: Path) -> dict[str, float]:
    """Each chapter's execution time [s] in the latest cold build ``bench_book.py`` recorded in
    ``path`` (its CSV, committed with the code), by docname; empty without the file."""
    import csv

    try:
        with open(path, newline="") as f:
            rows = [r for r in csv.DictReader(f)
                    if r.get("kind") == "cold" and not r.get("chapter", "(").startswith("(")]
    except (OSError, KeyError, csv.Error):
        return {}
    if not rows:
        return {}
    latest = max(r["when_utc"] for r in rows)
    times = {}
    for r in rows:
        if r["when_utc"] == latest:
            try:
                times[f"chapters/{r['chapter']}"] = float(r["wall_s"])
            except ValueError:
                pass
    return times


def _longest_first(app, env, docnames: list[str]) -> None:
    try:
        times = json.loads(_times_path(app).read_text())
    except (OSError, ValueError):
        times = {}
    if not times:
        # no build here yet (a fresh clone, or after `make clean`): the times of the latest
        # measured cold build, so that the chapter slowest when nothing is cached starts first
        # (by source size it would start fourth)
        times = measured_cold_times(Path(app.srcdir) / BENCHMARK_RESULTS)

    def cost(name: str) -> tuple[float, int]:
        try:
            size = Path(env.doc2path(name)).stat().st_size
        except OSError:
            size = 0
        return (_longest(times.get(name, 0.0)), size)

    docnames.sort(key=cost, reverse=True)


def freeze_before_forks(app, env, docnames) -> None:
    """Before the reading processes are forked: the main process's objects (Sphinx, its
    extensions, the environment) into the garbage collector's permanent generation, Python's
    recipe for fork without exec -- a reading process's collections then neither scan them nor
    copy their memory pages (measured: the reading processes' CPU 3.2-3.3 -> 2.5-2.6 s a
    build). Collected first, so only live objects are frozen; undone when the build ends."""
    import gc

    if app.parallel > 1:
        gc.collect()
        gc.freeze()


def unfreeze(app, exception) -> None:
    import gc

    gc.unfreeze()


def _children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    forked = sys.modules.get("fork_kernels")  # kernels forked by its zygote: not our children
    return usage.ru_utime + usage.ru_stime + (forked.reaped_kernels_cpu_s() if forked else 0.0)


_CPU_AT_START: dict[str, float] = {}


def _start_cpu(app, docname, source) -> None:
    _CPU_AT_START[docname] = _children_cpu_s()


def _record_cpu(app, doctree) -> None:
    docname = app.env.docname
    if docname in _CPU_AT_START:
        cpu = _children_cpu_s() - _CPU_AT_START.pop(docname)
        app.env.metadata[docname][CPU_KEY] = round(cpu, 3)


def _report_parallel_error(exception) -> None:
    """A page that fails in a reading process reaches the main process as a
    SphinxParallelError whose message names only the page; the cause (the failing cell and its
    traceback, which myst-nb logged in that process) is in its ``traceback``: print it."""
    from sphinx.errors import SphinxParallelError

    if isinstance(exception, SphinxParallelError) and exception.traceback:
        sys.stderr.write(f"\nError in a parallel reading process:\n{exception.traceback}\n")


def _save_times(app, exception) -> None:
    if exception is not None:
        _report_parallel_error(exception)
        return
    from myst_nb.sphinx_ import NbMetadataCollector

    try:
        previous = json.loads(_times_path(app).read_text())
    except (OSError, ValueError):
        previous = {}
    times = {}
    for name, metadata in NbMetadataCollector.get_doc_data(app.env).items():
        data = metadata.get("exec_data") or {}
        if data.get("runtime") is not None:
            times[name] = round(float(data["runtime"]), 3)
    if times:
        # the last HISTORY execution times of each chapter, newest first: a chapter is ordered
        # by the longest of them, so one whose results were cached last time (squeal.cache.memo) but
        # are not now (a cold build, changed code) is still started first
        times = merged_history(previous, times)
        _times_path(app).write_text(json.dumps(times, indent=1, sort_keys=True) + "\n")
    cpu = {name: meta[CPU_KEY] for name, meta in app.env.metadata.items()
           if CPU_KEY in meta and name in times}
    if cpu:
        (_times_path(app).parent / CPU_NAME).write_text(
            json.dumps(cpu, indent=1, sort_keys=True) + "\n")


def setup(app):
    app.add_config_value("book_read_jobs", 0, "env", types=[int])
    app.connect("config-inited", _set_jobs)
    app.connect("env-before-read-docs", _longest_first)
    app.connect("env-before-read-docs", freeze_before_forks, priority=900)
    app.connect("source-read", _start_cpu)
    app.connect("doctree-read", _record_cpu)
    app.connect("build-finished", _save_times)
    app.connect("build-finished", unfreeze)
    sphinx.builders.make_chunks = _one_page_per_chunk
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
