"""Rules for all chapters: every chapter in ``_toc.yml`` has a papermill test file
``tests/book/test_chapter_<name>.py``, and a broken cell fails a chapter run."""

from __future__ import annotations

import papermill
import pytest
import yaml
from chapter_runner import chapter_path, execute_chapter

from squeal.paths import ROOT

# Chapters made only of prose (no code cells) have nothing to execute.
PROSE_ONLY = {"references"}


def toc_chapters() -> list[str]:
    toc = yaml.safe_load((ROOT / "_toc.yml").read_text())
    files = [toc["root"]]
    for part in toc.get("parts", []):
        files += [entry["file"] for entry in part["chapters"]]
    return [f.removeprefix("chapters/") for f in files]


def chapter_test_file(name: str):
    return ROOT / "tests" / "book" / f"test_chapter_{name.replace('-', '_')}.py"


def test_every_chapter_has_a_test():
    """Each executable chapter has tests/book/test_chapter_<name>.py that runs it with papermill."""
    for name in set(toc_chapters()) - PROSE_ONLY:
        path = chapter_test_file(name)
        assert path.exists(), f"chapter {name!r} has no papermill test file {path.name}"
        text = path.read_text()
        assert f'run_chapter("{name}"' in text, f"{path.name} does not run chapter {name!r}"


def test_prose_only_chapters_have_no_code():
    for name in PROSE_ONLY:
        assert "{code-cell}" not in chapter_path(name).read_text(), name


@pytest.mark.chapter
def test_a_broken_cell_fails_the_chapter_test(tmp_path, monkeypatch):
    broken = tmp_path / "broken.md"
    text = chapter_path("at-a-glance").read_text()
    broken.write_text(text.replace("kappa = float(", "kappa = float(1 / 0 + ", 1))
    import chapter_runner

    monkeypatch.setattr(chapter_runner, "CHAPTERS", tmp_path)
    with pytest.raises(papermill.PapermillExecutionError, match="ZeroDivisionError"):
        execute_chapter("broken")


def test_no_prose_line_starts_with_a_percent_sign():
    """In MyST a line starting with % is a comment: a wrapped "... 10\n% of ..." silently loses
    the rest of its line from the book."""
    for name in toc_chapters():
        in_code = False
        for number, line in enumerate(chapter_path(name).read_text().splitlines(), start=1):
            if line.startswith("```"):
                in_code = not in_code
                continue
            assert in_code or not line.startswith("%"), f"{name}.md line {number}: {line!r}"
