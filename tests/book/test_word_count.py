"""The book's length, counted in prose words: Part I ("The paper") at most 9,000, the whole book
at most 20,000. A companion to a ten-page paper that a reader finishes is a few times the
paper's length, not six times it.

The counting rule (:func:`prose_words`), for a chapter's MyST Markdown:

- counted: the words of prose lines, headings, list items, admonition titles and bodies, and
  figure captions;
- not counted: the front matter; code cells and their outputs; literal blocks (```` ``` ````
  fences); display maths (``$$ … $$`` and ``{math}``); table rows (lines starting ``|``);
  directives' options (``:name:``, ``:class:``, ``:tags:`` …) and a figure directive's glued
  name; labels (``(sec-x)=``) and MyST comments (lines starting ``%``);
- inside a line: inline maths (``$…$``) counts nothing; a role (``{glue:text}`…```,
  ``{ref}`…```, ``{numref}``, ``{eq}``, ``{cite}`` …) and inline code count one word each, what
  the reader sees in their place being a number, a name or a short title;
- a word is a run of characters that starts with a letter or a digit.
"""

from __future__ import annotations

import re

import pytest
import yaml
from chapter_runner import chapter_path

from squeal.paths import ROOT

PART_I_MAX_WORDS = 9_000
BOOK_MAX_WORDS = 20_000
PART_I = "Part I: The paper"

WORD = re.compile(r"[^\W_][\w'’.,\-–]*")
ROLE = re.compile(r"\{[a-z:-]+\}`[^`]*`")
INLINE_CODE = re.compile(r"`[^`]*`")
INLINE_MATH = re.compile(r"\$[^$]*\$")
FENCE = re.compile(r"^(`{3,}|:{3,})(\{[^}]*\})?(.*)$")
#: Directives whose argument is a name, not words a reader sees.
NAMED = ("{glue:figure}", "{figure}", "{bibliography}", "{nb-exec-table}")


def prose_words(text: str) -> int:
    """The number of prose words of a chapter's MyST Markdown (the rule in the module docstring).

    >>> prose_words("# A title\\n\\nTwo words, $x = 1$ and {glue:text}`n:d` sites.\\n")
    7
    >>> prose_words("| a | b |\\n\\n```{code-cell} ipython3\\nx = 1\\n```\\n\\n$$\\ny = 2\\n$$\\n")
    0
    >>> prose_words("```{admonition} Three short findings\\n:class: tip\\n\\n- one\\n```\\n")
    4
    """
    lines = text.splitlines()
    start = lines.index("---", 1) + 1 if lines and lines[0] == "---" else 0
    in_block, fence, in_math, directives, words = False, "", False, 0, 0
    for line in lines[start:]:
        stripped = line.strip()
        if in_block:
            in_block = not (stripped.startswith(fence) and stripped.strip(fence[0]) == "")
            continue
        opening = FENCE.match(stripped)
        if opening:
            marks, directive, rest = opening.groups()
            if directive in ("{code-cell}", "{math}") or (directive is None and (
                    not directives or stripped != marks)):
                in_block, fence = True, marks
            elif directive:
                directives += 1
                if directive not in NAMED:
                    words += len(WORD.findall(rest))
            else:
                directives -= 1
            continue
        if stripped.startswith("$$"):
            in_math = in_math != (not (stripped.endswith("$$") and len(stripped) > 2))
            continue
        if in_math or stripped.startswith(("|", "%")) or re.match(r"^:[\w-]+:", stripped) \
                or re.fullmatch(r"\([\w-]+\)=", stripped):
            continue
        stripped = ROLE.sub(" W ", stripped)
        stripped = INLINE_CODE.sub(" W ", stripped)
        stripped = INLINE_MATH.sub(" ", stripped)
        words += len(WORD.findall(stripped))
    return words


def toc_parts() -> dict[str, list[str]]:
    """Caption -> chapter names of each part of ``_toc.yml``; the root page under ``""``."""
    toc = yaml.safe_load((ROOT / "_toc.yml").read_text())
    parts = {"": [toc["root"].removeprefix("chapters/")]}
    for part in toc["parts"]:
        parts[part["caption"]] = [c["file"].removeprefix("chapters/") for c in part["chapters"]]
    return parts


def words_of(names) -> dict[str, int]:
    return {name: prose_words(chapter_path(name).read_text()) for name in names}


def test_part_one_is_at_most_nine_thousand_words():
    parts = toc_parts()
    assert PART_I in parts
    # the introduction opens the reading path of Part I
    counts = words_of(parts[""] + parts[PART_I])
    total = sum(counts.values())
    assert total <= PART_I_MAX_WORDS, f"Part I has {total:,} prose words: {counts}"


def test_the_book_is_at_most_twenty_thousand_words():
    counts = words_of(name for names in toc_parts().values() for name in names)
    total = sum(counts.values())
    assert total <= BOOK_MAX_WORDS, f"the book has {total:,} prose words: {counts}"


def test_every_toc_page_is_counted_and_counts_something():
    for names in toc_parts().values():
        for name in names:
            assert prose_words(chapter_path(name).read_text()) > 30, name


@pytest.mark.parametrize("text, expected", [
    ("Plain words here.", 3),
    ("A role {ref}`ch-intro` and `code` count one each.", 8),
    ("Inline maths $S < S_\\text{crit}$ counts nothing.", 4),
    ("(sec-x)=\n% a comment\n:name: fig-x\n", 0),
    ("```{glue:figure} fig_x\n:name: fig-x\n\nA caption of five words.\n```\n", 5),
    ("```bash\nmake book\n```\n", 0),
])
def test_the_counting_rule(text, expected):
    assert prose_words(text) == expected
