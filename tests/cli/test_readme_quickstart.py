"""The README's "your own data" quickstart runs as written: its four commands, from the
fabricated vendor export of ``data/examples/make_vendor_example.py`` (with its format files) to
``squeal report``, each exit status 0, in a fresh folder, in the README's first 60 lines."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from squeal.paths import ROOT

README = ROOT / "README.md"
SECTION = "## Your own data"
#: Where the quickstart must start, and the README's length.
FIRST_LINES, MAX_LINES = 60, 150


def quickstart() -> tuple[int, list[str]]:
    """(line number of the block's opening fence, the commands) of the first ``bash`` block
    below :data:`SECTION`; a command's continuation lines (``\\`` at the end) joined, comments
    and blank lines left out."""
    lines = README.read_text(encoding="utf-8").splitlines()
    start = lines.index(SECTION)
    fence = next(i for i in range(start, len(lines)) if lines[i].strip() == "```bash")
    end = next(i for i in range(fence + 1, len(lines)) if lines[i].strip() == "```")
    text = "\n".join(lines[fence + 1:end])
    commands = [re.sub(r"\s+#.*$", "", c).strip()
                for c in text.replace("\\\n", " ").splitlines()]
    return fence + 1, [c for c in commands if c and not c.startswith("#")]


def test_quickstart_is_four_commands_near_the_top():
    line, commands = quickstart()
    assert line <= FIRST_LINES, f"the quickstart starts at line {line}"
    assert len(README.read_text(encoding="utf-8").splitlines()) <= MAX_LINES
    assert len(commands) == 4, commands
    assert commands[0].startswith("python data/examples/make_vendor_example.py ")
    assert commands[-1].startswith("squeal report ")
    assert all("--passes-format" in c and "--weather-format" in c for c in commands[1:])


@pytest.mark.chapter
def test_quickstart_commands_run(tmp_path):
    _, commands = quickstart()
    (tmp_path / "data").symlink_to(ROOT / "data")  # the example script, as from the repository
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}"
                                f"{os.environ.get('PATH', '')}")
    for command in commands:
        result = subprocess.run(["bash", "-c", command], cwd=tmp_path, env=env,
                                capture_output=True, text=True, timeout=900)
        assert result.returncode == 0, f"{command}\n{result.stderr[-2000:]}"
        assert "Traceback" not in result.stderr
    out = re.search(r"--out (\S+\.html)", commands[-1]).group(1)
    page = (tmp_path / out).read_text(encoding="utf-8")
    assert "<img" in page and "Figure 7 analogue" in page
