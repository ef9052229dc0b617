"""The pinned environment: requirements.lock and pyproject.toml agree with each other and with the
Python running the tests (3.11, 3.12 or 3.13), and the suite starts without Playwright."""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib
from importlib import metadata

from packaging.markers import default_environment
from packaging.requirements import Requirement
from packaging.specifiers import SpecifierSet

from squeal.paths import ROOT

LOCK = ROOT / "requirements.lock"
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def canonical(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def lock_pins() -> dict[str, tuple[str, Requirement]]:
    """Every pin of the lock that applies to this Python: canonical name -> (version, line)."""
    pins = {}
    for line in LOCK.read_text().splitlines():
        if not line.strip() or line.startswith("#"):
            continue
        req = Requirement(line)
        (spec,) = req.specifier
        assert spec.operator == "==", line
        if req.marker is None or req.marker.evaluate({"extra": ""}):
            assert canonical(req.name) not in pins, f"{req.name} pinned twice for this Python"
            pins[canonical(req.name)] = (spec.version, req)
    return pins


def applies(req: Requirement, extra: str = "") -> bool:
    return req.marker is None or req.marker.evaluate({"extra": extra})


def test_every_pin_for_this_python_is_installed_at_its_version():
    wrong = {name: (pin, version)
             for name, (pin, _) in lock_pins().items()
             if (version := metadata.version(name)) != pin}
    assert not wrong, f"installed versions differ from the lock (run `make setup`): {wrong}"


def test_the_lock_holds_everything_its_pins_require_on_this_python():
    """Papermill, for one, requires aiohttp on Python 3.12 only: the lock must pin what every
    pinned package (with the extras asked for) requires under this interpreter's markers."""
    pins = lock_pins()
    wanted = [Requirement(r) for r in PYPROJECT["project"]["dependencies"]]
    wanted += [Requirement(r) for r in PYPROJECT["project"]["optional-dependencies"]["test"]]
    wanted += [Requirement(f"{name}=={version}") for name, (version, _) in pins.items()]
    seen, missing = set(), []
    while wanted:
        req = wanted.pop()
        name = canonical(req.name)
        if name not in pins or not req.specifier.contains(pins[name][0], prereleases=True):
            missing.append(str(req))
            continue
        for extra in ("", *sorted(req.extras)):
            if (name, extra) in seen:
                continue
            seen.add((name, extra))
            for line in metadata.requires(name) or []:
                dep = Requirement(line)
                if applies(dep, extra) and (extra == "" or not applies(dep, "")):
                    wanted.append(dep)
    python = default_environment()["python_full_version"]
    assert not missing, f"not pinned for Python {python}: {sorted(set(missing))}"


def test_pyproject_admits_3_11_to_3_13_and_the_lock_meets_its_build_requirements():
    supported = SpecifierSet(PYPROJECT["project"]["requires-python"])
    assert [v in supported for v in ("3.10.13", "3.11.0", "3.12.1", "3.13.0", "3.14.0")] == [
        False, True, True, True, False]
    pins = lock_pins()
    for line in PYPROJECT["build-system"]["requires"]:
        req = Requirement(line)
        assert pins[canonical(req.name)][0] in req.specifier, (line, pins[canonical(req.name)])
    assert {canonical(r) for r in PYPROJECT["project"]["optional-dependencies"]["test"]} == {
        "pytest", "hypothesis", "playwright", "pytest-xdist"}


def test_the_suite_starts_without_playwright():
    """Only the browser and PDF checks import Playwright: the conftest and the browser check's
    constants load with Playwright made unimportable."""
    code = ("import sys; sys.modules['playwright'] = None; sys.path.insert(0, 'tests'); "
            "import conftest, html_check; print(html_check.CHROMIUM)")
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "/usr/bin/chromium"
