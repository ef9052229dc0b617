"""Rules for all chapters: every chapter in ``_toc.yml`` has a papermill test file
``tests/book/test_chapter_<name>.py``, a broken cell fails a chapter run, and every figure's
caption has at most 40 words."""

from __future__ import annotations

import re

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


# A caption says what the figure shows in at most this many words; the argument goes in the text.
MAX_CAPTION_WORDS = 40
_ROLE = re.compile(r"\{[\w:-]+\}`[^`]*`")  # {glue:text}`x:.2f`, {numref}`fig-x`: one word each
_MATH = re.compile(r"\$[^$]+\$")  # a formula: one word


def figure_captions(text: str) -> list[tuple[int, str]]:
    """(line number of the directive, caption) of every ``{figure}`` and ``{glue:figure}`` of a
    chapter's MyST source: the directive's body without its ``:option:`` lines."""
    lines, found, i = text.splitlines(), [], 0
    while i < len(lines):
        start = re.match(r"^(`{3,}|:{3,})\{(glue:figure|figure)\}", lines[i])
        i += 1
        if not start:
            continue
        first, body = i, []
        while i < len(lines) and not lines[i].startswith(start.group(1)):
            if not lines[i].startswith(":"):
                body.append(lines[i])
            i += 1
        found.append((first, " ".join(body).strip()))
    return found


def caption_words(caption: str) -> int:
    """Words of a caption (what holds a letter or digit), a role or a formula counting as
    one."""
    return sum(1 for token in _MATH.sub(" x ", _ROLE.sub(" x ", caption)).split()
               if re.search(r"\w", token))


def test_caption_words_are_counted_with_roles_and_formulas_as_one():
    text = ("```{glue:figure} fig_x\n:name: fig-x\n\nThe line $P(H)$ at {glue:text}`k:.2f` "
            "(see {numref}`fig-y`).\n```\n")
    ((line, caption),) = figure_captions(text)
    assert line == 1 and caption_words(caption) == 7  # The line x at x (see x).


def test_every_caption_has_at_most_40_words():
    long = [f"{name}.md line {line}: {caption_words(caption)} words"
            for name in toc_chapters()
            for line, caption in figure_captions(chapter_path(name).read_text())
            if caption_words(caption) > MAX_CAPTION_WORDS]
    assert not long, "captions over 40 words:\n" + "\n".join(long)
