"""The library's shape: no module of ``squeal`` grows past 700 lines.

A module that long has usually taken on a second idea; split it by idea rather than raise
the limit.
"""

from pathlib import Path

import squeal

LIMIT_LINES = 700


def test_no_module_over_700_lines():
    package = Path(squeal.__file__).resolve().parent
    sizes = {str(path.relative_to(package)): len(path.read_text().splitlines())
             for path in package.rglob("*.py")}
    assert len(sizes) > 20
    too_long = {name: n for name, n in sizes.items() if n > LIMIT_LINES}
    assert not too_long, f"modules over {LIMIT_LINES} lines: {too_long}"
