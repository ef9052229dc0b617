import sys
from pathlib import Path

import pytest
from hypothesis import settings

# The chapter runner helper lives beside the tests.
sys.path.insert(0, str(Path(__file__).parent))

from html_check import CHROMIUM  # noqa: E402

# Every hypothesis test runs the same examples on every run (derandomized, no example database)
# and without a per-example deadline: CI must not pass or fail by the machine's load or by luck.
# A test's own @settings still sets its example count.
settings.register_profile("squeal", derandomize=True, deadline=None, database=None)
settings.load_profile("squeal")

# Tests that drive Debian's Chromium (the browser check and the PDF print).
NEEDS_CHROMIUM = ("test_html.py", "test_pdf.py", "test_report.py")


def pytest_collection_modifyitems(config, items):
    """Stop with one line, not a traceback per test, when a collected test needs a missing
    Chromium (``make test`` installs it first, see .ci/system-needs)."""
    if Path(CHROMIUM).is_file():
        return
    if any(Path(str(item.fspath)).name in NEEDS_CHROMIUM for item in items):
        pytest.exit(f"{CHROMIUM} missing: run `make system` (as root) or "
                    "`sudo apt-get install -y chromium`", returncode=4)
