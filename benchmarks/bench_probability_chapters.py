"""Time the probabilistic-criterion and simple-vs-complex chapters under papermill at their book
sample sizes (target: each under 20 s).

Run from the repository root: ``.venv/bin/python benchmarks/bench_probability_chapters.py``.
Exits with status 1 when a chapter takes longer than the target.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from chapter_runner import execute_chapter  # noqa: E402

TARGET_S = 20.0
CHAPTERS = ("probabilistic-criterion", "simple-vs-complex")


def main() -> int:
    status = 0
    for name in CHAPTERS:
        start = time.perf_counter()
        execute_chapter(name)
        elapsed = time.perf_counter() - start
        print(f"{name} chapter: {elapsed:.1f} s (target < {TARGET_S:.0f} s)")
        status |= elapsed >= TARGET_S
    return int(status)


if __name__ == "__main__":
    raise SystemExit(main())
