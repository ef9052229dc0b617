"""Time the mechanics chapter under papermill (target: under 20 s).

Run from the repository root: ``.venv/bin/python benchmarks/bench_mechanics_chapter.py``.
Exits with status 1 when the chapter takes longer than the target.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from chapter_runner import execute_chapter  # noqa: E402

TARGET_S = 20.0


def main() -> int:
    start = time.perf_counter()
    execute_chapter("mechanics")
    elapsed = time.perf_counter() - start
    print(f"mechanics chapter: {elapsed:.1f} s (target < {TARGET_S:.0f} s)")
    return 0 if elapsed < TARGET_S else 1


if __name__ == "__main__":
    raise SystemExit(main())
