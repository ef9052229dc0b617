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


# pytest-xdist (``make test`` runs ``pytest -n auto --dist loadgroup``): tests are spread over
# the workers one by one, except that all the tests of a module that use a module-scoped fixture
# go to one worker together, so that the fixture (a chapter read, a simulated campaign, a fit)
# is made once per run, not once per worker.
@pytest.hookimpl(specname="pytest_collection_modifyitems", tryfirst=True)
def pytest_collection_modifyitems_xdist_groups(items):
    for item in items:
        info = getattr(item, "_fixtureinfo", None)
        if info is None:
            continue
        if any(d.scope == "module" for name in item.fixturenames
               for d in info.name2fixturedefs.get(name, ())):
            item.add_marker(pytest.mark.xdist_group(item.nodeid.split("::")[0]))
