"""The product speaks of the product: no development-process words in what a reader or user sees.

The chapters, the READMEs, the library's and the tests' code and docstrings, the book's
configuration, the benchmark scripts and every ``squeal ... --help`` text are scanned for the
words of how the work was organised (listed in :data:`PROCESS_WORDS`), as whole words and as
parts of identifiers (``test_x_values`` is split at its underscores). What is measured is
written instead: a target is a target, a check is named for what it measures, a dated run is a
row of ``benchmarks/results/``.

Uses of these words that are not about the process are allowed only as the exact phrases in
:data:`ALLOWED`, each with the reason it cannot be reworded.
"""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import pytest

from squeal import cli
from squeal.paths import ROOT

#: The words, singular and plural, any case.
PROCESS_WORDS = ("issue", "session", "ticket", "goal")
WORD = re.compile(r"(?<![A-Za-z])(" + "|".join(PROCESS_WORDS) + r")s?(?![A-Za-z])",
                  re.IGNORECASE)

#: Exact phrases that use a word in another sense, and why they stay.
ALLOWED = {
    'scope="session"': "pytest's fixture scope: an API value, not the process",
    ".DEFAULT_GOAL": "GNU make's variable naming the default target",
    "use_issues_button": "sphinx-book-theme's option (off: the book shows no such button)",
}

#: What is scanned, as glob patterns below the repository root.
SCANNED = ("README.md", "CONTRIBUTING.md", "CITATION.cff", "LICENSE", "Makefile",
           "pyproject.toml", "_config.yml", "_toc.yml", "chapters/*.md", "data/README.md",
           "benchmarks/README.md", "benchmarks/**/*.py", "src/**/*.py", "src/**/*.md",
           "_ext/**/*.py", "tests/**/*.py", ".ci/*")

#: This file names the words in order to find them.
THIS_FILE = Path(__file__).resolve()


def scanned_files() -> list[Path]:
    files = {p.resolve() for pattern in SCANNED for p in ROOT.glob(pattern) if p.is_file()}
    return sorted(files - {THIS_FILE})


def process_words(text: str) -> list[tuple[int, str]]:
    """(line number, line) of each line of ``text`` that holds a process word outside
    :data:`ALLOWED`.

    >>> process_words("a target of 3 s\\nthe issue's check\\n")
    [(2, "the issue's check")]
    >>> process_words('@pytest.fixture(scope="session")')
    []
    """
    hits = []
    for number, line in enumerate(text.splitlines(), start=1):
        kept = line
        for phrase in ALLOWED:
            kept = kept.replace(phrase, "")
        if WORD.search(kept):
            hits.append((number, line.strip()))
    return hits


def test_the_word_pattern_finds_words_and_identifier_parts():
    found = ["The Issue", "issues", "ISSUE_KEYS", "test_json_has_the_issue_keys", "a session",
             "the goal", "Goals", "ticket 4", "see issue 10."]
    missed = ["tissue", "reissued", "goalkeeper", "sessional", "the target", "misgoal"]
    assert all(WORD.search(s) for s in found)
    assert not any(WORD.search(s) for s in missed)


def test_the_scan_covers_the_product():
    files = {p.relative_to(ROOT).as_posix() for p in scanned_files()}
    for expected in ("README.md", "CONTRIBUTING.md", "data/README.md", "benchmarks/README.md",
                     "chapters/user-guide.md", "src/squeal/cli/__init__.py",
                     "src/squeal/report/template.md", "tests/conftest.py"):
        assert expected in files
    assert sum(f.startswith("src/squeal/") for f in files) > 40
    assert sum(f.startswith("chapters/") for f in files) > 8


def test_no_process_words_in_the_files():
    hits = [f"{path.relative_to(ROOT)}:{number}: {line}"
            for path in scanned_files()
            for number, line in process_words(path.read_text(encoding="utf-8", errors="replace"))]
    assert not hits, "process words (write what is measured instead):\n" + "\n".join(hits)


def help_text(*args: str) -> str:
    """What ``squeal ARGS --help`` prints."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out), pytest.raises(SystemExit) as stop:
        cli.build_parser().parse_args([*args, "--help"])
    assert stop.value.code == 0
    return out.getvalue()


def subcommands() -> list[str]:
    """The subcommands ``squeal --help`` lists (``{predict,fit,...}``)."""
    names = re.search(r"\{([a-z,-]+)\}", help_text()).group(1).split(",")
    assert {"predict", "days", "fit", "simulate"} <= set(names)
    return names


@pytest.mark.parametrize("command", [None, *subcommands()])
def test_no_process_words_in_the_command_line_help(command):
    text = help_text(*([command] if command else []))
    assert "usage: squeal" in text
    assert not process_words(text), process_words(text)
