"""The book build fails on a cell error: a book with the project's own _config.yml (and so its
parallel chapter execution, ``_ext/parallel_read.py``, and its forked kernels,
``_ext/fork_kernels.py``) and one broken chapter must make ``jupyter-book build -W --keep-going``
exit non-zero; with enough chapters they are executed in more than one process, each in a
kernel of its own that sees nothing another chapter left, and a book's outputs are the same
with forked kernels and with kernels started the usual way."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from squeal.paths import ROOT

JB = Path(sys.executable).with_name("jupyter-book")

#: The MyST front matter and title of every test chapter.
FRONT_MATTER = """---
jupytext:
  text_representation:
    format_name: myst
kernelspec:
  display_name: Python 3
  language: python
  name: python3
---
# A chapter
"""

NOTEBOOK = FRONT_MATTER + """
```{{code-cell}} ipython3
import os
import sys

import numpy

print(f"left by another chapter: {{getattr(numpy, 'chapter_mark', None)}}")
numpy.chapter_mark = os.getpid()
x = {expr}
print(f"reading process {{os.environ['JPY_PARENT_PID']}} kernel {{os.getpid()}}")
print(f"blas threads {{os.environ.get('OPENBLAS_NUM_THREADS')}}")
print(f"libraries imported before the first cell: {{'scipy.stats' in sys.modules}}")
```
"""
#: Pages of the test book: Sphinx reads in parallel only from 6 pages on.
N_CHAPTERS = 7


def build(tmp_path: Path, expr: str, chapter: str = NOTEBOOK,
          fork_kernels: bool = True) -> subprocess.CompletedProcess:
    # The book's own configuration and every file it refers to.
    for name in ("_config.yml", "references.bib"):
        shutil.copy(ROOT / name, tmp_path / name)
    config = (tmp_path / "_config.yml").read_text()
    assert "book_fork_kernels: true" in config
    (tmp_path / "_config.yml").write_text(config.replace(
        "book_fork_kernels: true", f"book_fork_kernels: {str(fork_kernels).lower()}"))
    shutil.copytree(ROOT / "_ext", tmp_path / "_ext")  # the local Sphinx extensions
    chapters = "".join(f"  - file: ch{i}\n" for i in range(N_CHAPTERS))
    (tmp_path / "_toc.yml").write_text(f"format: jb-book\nroot: index\nchapters:\n{chapters}")
    (tmp_path / "index.md").write_text("# Index\n")
    for i in range(N_CHAPTERS):  # the last chapter carries the expression under test
        (tmp_path / f"ch{i}.md").write_text(chapter.format(
            expr=expr if i == N_CHAPTERS - 1 else "1 + 1"))
    env = {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}
    return subprocess.run([str(JB), "build", str(tmp_path), "-W", "--keep-going"],
                          capture_output=True, text=True, timeout=600, env=env)


@pytest.mark.slow
def test_book_build_succeeds_on_good_cell(tmp_path):
    result = build(tmp_path, "1 + 1")
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]
    html = tmp_path / "_build" / "html"
    readers, kernels = set(), set()
    for i in range(N_CHAPTERS):
        page = (html / f"ch{i}.html").read_text()
        (reader, kernel), = re.findall(r"reading process (\d+) kernel (\d+)", page)
        readers.add(reader)
        kernels.add(kernel)
        # chapters run one per CPU, so each kernel's BLAS gets one thread
        assert "blas threads 1" in page
        # each kernel forked from the zygote, with the libraries already imported ...
        assert "libraries imported before the first cell: True" in page
        # ... and nothing another chapter set on a module reaches it
        assert "left by another chapter: None" in page
    # every chapter executed, each in a kernel of its own, started from more than one reading
    # process
    assert len(kernels) == N_CHAPTERS, kernels
    assert len(readers) > 1, readers
    times = json.loads((tmp_path / "_build" / ".chapter_times.json").read_text())
    assert set(times) == {f"ch{i}" for i in range(N_CHAPTERS)}
    # the CPU time of each chapter's kernel: at least its start-up (about a second)
    cpu = json.loads((tmp_path / "_build" / ".chapter_cpu.json").read_text())
    assert set(cpu) == set(times)
    assert all(0.1 < v < 60 for v in cpu.values()), cpu


@pytest.mark.slow
def test_book_build_fails_on_broken_cell(tmp_path):
    result = build(tmp_path, "1 / 0")
    assert result.returncode != 0
    assert "ZeroDivisionError" in result.stdout + result.stderr


def test_chapters_are_ordered_by_the_longest_of_their_recent_times():
    sys.path.insert(0, str(ROOT / "_ext"))
    try:
        import parallel_read
    finally:
        sys.path.pop(0)
    history = {"slow-when-cold": 2.0}  # the old format: one number
    for cold, warm in ((18.0, 4.0), (17.0, 3.9)):  # a cold build, then a warm one
        history = parallel_read.merged_history(history, {"slow-when-cold": cold, "other": 7.0})
        history = parallel_read.merged_history(history, {"slow-when-cold": warm, "other": 7.0})
    assert history["slow-when-cold"] == [3.9, 17.0, 4.0, 18.0, 2.0]
    # after a warm build the chapter that is slow when cold still comes first
    assert parallel_read._longest(history["slow-when-cold"]) > parallel_read._longest(
        history["other"])
    for _ in range(10):
        history = parallel_read.merged_history(history, {"slow-when-cold": 4.0, "other": 7.0})
    assert len(history["slow-when-cold"]) == parallel_read.HISTORY  # bounded: it can get faster
    assert parallel_read._longest(history["slow-when-cold"]) == 4.0


#: A chapter whose outputs are all deterministic: glued numbers, a table, a figure.
DETERMINISTIC = FRONT_MATTER + """
```{{code-cell}} ipython3
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from myst_nb import glue
from scipy import stats

sample = np.random.default_rng({expr}).normal(size=400)
loc, scale = stats.norm.fit(sample)
glue("loc", float(loc))
glue("scale", float(scale), display=False)
pd.DataFrame({{"x": sample[:4], "cdf": stats.norm.cdf(sample[:4])}})
```

```{{code-cell}} ipython3
fig, ax = plt.subplots(figsize=(3, 2))
ax.hist(sample, bins=20)
ax.set_title(f"scale {{scale:.3f}}");
```

The scale is {{glue:text}}`scale:.4f`.
"""


def _outputs(book: Path) -> dict[str, list]:
    """Every code cell's outputs (text, HTML, PNG bytes as base64, glued values) per chapter."""
    executed = book / "_build" / "jupyter_execute"
    return {f"ch{i}": [cell["outputs"] for cell in
                       json.loads((executed / f"ch{i}.ipynb").read_text())["cells"]
                       if cell["cell_type"] == "code"]
            for i in range(N_CHAPTERS)}


@pytest.mark.slow
def test_forked_kernels_give_the_same_book_as_kernels_started_the_usual_way(tmp_path):
    forked, usual = tmp_path / "forked", tmp_path / "usual"
    for folder, fork in ((forked, True), (usual, False)):
        folder.mkdir()
        result = build(folder, "7", chapter=DETERMINISTIC, fork_kernels=fork)
        assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]
    outputs = _outputs(forked)
    assert outputs == _outputs(usual)
    # the comparison has something to compare: a glued number, a table and a figure
    kinds = {key for cells in outputs["ch0"] for out in cells for key in out.get("data", {})}
    assert {"text/plain", "text/html", "image/png"} <= kinds, kinds
    for i in range(N_CHAPTERS):
        page = (forked / "_build" / "html" / f"ch{i}.html").read_text()
        assert page == (usual / "_build" / "html" / f"ch{i}.html").read_text()


def test_a_first_build_orders_chapters_by_the_latest_measured_cold_build(tmp_path):
    sys.path.insert(0, str(ROOT / "_ext"))
    try:
        import parallel_read
    finally:
        sys.path.pop(0)
    csv = tmp_path / "book.csv"
    csv.write_text(
        "when_utc,commit,kind,repeat,chapter,wall_s,cpu_s,load_1min,cpus\n"
        "2026-12-16T19:00Z,a,cold,1,(whole build),40.0,50.0,0.1,2\n"
        "2026-12-16T19:00Z,a,cold,1,field-fit,3.0,2.0,0.1,2\n"
        "2026-12-16T19:00Z,a,cold,1,mechanics,9.0,8.0,0.1,2\n"
        "2026-12-16T20:00Z,b,cold,1,field-fit,18.0,10.0,0.1,2\n"
        "2026-12-16T20:00Z,b,cold,1,mechanics,12.0,6.0,0.1,2\n"
        "2026-12-16T20:00Z,b,second,1,mechanics,30.0,4.0,0.1,2\n")
    # the latest cold build only: not an older one, not a second build, not the whole build
    assert parallel_read.measured_cold_times(csv) == {"chapters/field-fit": 18.0,
                                                      "chapters/mechanics": 12.0}
    assert parallel_read.measured_cold_times(tmp_path / "missing.csv") == {}
    # the book's own file times chapters of this book (chapters split since its latest cold
    # build have no time yet and are ordered by their source's size, as on a fresh clone)
    book = parallel_read.measured_cold_times(ROOT / parallel_read.BENCHMARK_RESULTS)
    assert any((ROOT / f"{name}.md").is_file() for name in book)


def test_the_main_process_freezes_its_objects_before_forking_readers_and_only_then():
    import gc

    sys.path.insert(0, str(ROOT / "_ext"))
    try:
        import parallel_read
    finally:
        sys.path.pop(0)

    class App:
        parallel = 1

    app = App()
    assert gc.get_freeze_count() == 0
    parallel_read.freeze_before_forks(app, None, [])  # serial reading: nothing forked
    assert gc.get_freeze_count() == 0
    app.parallel = 2
    try:
        parallel_read.freeze_before_forks(app, None, [])
        assert gc.get_freeze_count() > 0
    finally:
        parallel_read.unfreeze(app, None)
    assert gc.get_freeze_count() == 0
