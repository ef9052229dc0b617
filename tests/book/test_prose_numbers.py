"""Counts in the book's prose are glued, not typed: a number before a counted noun ("12 sites",
"three-year campaigns") outside the code cells, the glued values and the equations must be one
of the listed quotations of the paper or counts fixed by the text itself.

A typed count drifts the moment a chapter's parameter or a benchmark changes; the glued value
cannot. The check reads every chapter's Markdown; it does not execute anything."""

from __future__ import annotations

import re

import pytest
from chapter_runner import prose_lines

from squeal.paths import CHAPTERS

NUMBER = (r"(?:\d(?:[\d,.]*\d)?|two|three|four|five|six|seven|eight|nine|ten|eleven|twelve|"
          r"twenty|thirty|hundred|thousand)")
COUNTED = (r"(?:sites?|zones?|campaigns?|years?|days?|months?|passes|runs?|seeds?|bins?|"
           r"engines?|levels?|stations?|workers?|processes|cores?|chapters?|pages|figures|rows|"
           r"files|samples|draws|kicks)")
COUNT = re.compile(rf"\b{NUMBER}(?:[- ](?:million|thousand|hundred))?[- ]{COUNTED}\b",
                   re.IGNORECASE)

#: Counts that may be typed, each with why: (chapter, phrase as it stands).
ALLOWED = {
    # the paper's own numbers, quoted and labelled as the paper's
    ("reproduction", "three years"): "the abstract's campaign length, quoted",
    ("reproduction", "3 years"): "the abstract, quoted",
    ("reproduction", "1 year"): "the field section, quoted",
    ("reproduction", "two figures"): "the paper numbers two figures 4",
    # counts the text itself fixes, not results or parameters
    ("user-guide", "two files"): "the passes and the weather, named beside the count",
    ("user-guide", "three engines"): "pandas, DuckDB and Dask, named where they are described",
    ("field-fit", "two days"): "a t interval needs two days",
}


def typed_counts(name: str, folder=CHAPTERS) -> list[tuple[int, str]]:
    """(line, phrase) of each count typed in the prose of chapter ``name``."""
    text = (folder / f"{name}.md").read_text()
    return [(number, m.group(0)) for number, line in prose_lines(text)
            for m in COUNT.finditer(line)]


CHAPTER_NAMES = sorted(p.stem for p in CHAPTERS.glob("*.md"))


@pytest.mark.parametrize("name", CHAPTER_NAMES)
def test_no_typed_counts_in_the_prose(name):
    typed = [(number, phrase) for number, phrase in typed_counts(name)
             if (name, phrase.lower()) not in ALLOWED]
    assert not typed, f"chapters/{name}.md: counts typed by hand, glue them: {typed}"


def test_every_allowed_count_is_still_there():
    """An allowance whose phrase has gone (glued, or reworded) is removed from the list."""
    found = {(name, phrase.lower()) for name in CHAPTER_NAMES
             for _, phrase in typed_counts(name)}
    assert set(ALLOWED) <= found, set(ALLOWED) - found


def test_the_check_finds_typed_counts(tmp_path):
    (tmp_path / "x.md").write_text(
        "---\nfront: 12 sites\n---\n"
        "Benchmarks of 12 sites in 3 zones over three-year campaigns.\n"
        "Glued: {glue:text}`n_sites:d` sites, $n = 4$ days, `--sites 5` files.\n"
        "```{code-cell} ipython3\nn_sites = 12  # 12 sites\n```\n"
        "```\nsqueal simulate --sites 12  # 12 sites\n```\n"
        "$$\n2 days\n$$\n"
        ":::{important}\nAn admonition of 4 days.\n:::\n"
        "```{glue:figure} fig\nA caption of two years.\n```\nAfter it, 5 runs.\n")
    assert typed_counts("x", tmp_path) == [(4, "12 sites"), (4, "3 zones"), (4, "three-year"),
                                 (16, "4 days"), (19, "two years"), (21, "5 runs")]


def test_how_to_reproduce_states_the_browser_checks_limits():
    """The page describes the browser check by its own constants: the window width and the
    legibility rule."""
    from html_check import WIDE_VIEWPORT

    from squeal.plotting import MIN_TEXT_PX

    text = " ".join((CHAPTERS / "how-to-reproduce.md").read_text().split())
    assert f"at a {WIDE_VIEWPORT['width']} px window" in text
    assert f"below {MIN_TEXT_PX:g} CSS px" in text


# --- confidence levels ------------------------------------------------------------------------

#: A level typed in prose ("95 %", "90 %", "99 %"), with the word after it.
LEVEL = re.compile(r"\b(?:90|95|99)(?:\.\d+)?\s?%(?:\s+\w+)?")

#: Levels that may be typed, each with why: (chapter, phrase as it stands).
ALLOWED_LEVELS = {
    ("reproduction", "95 % confidence"): "the paper's conclusion, quoted",
    ("reproduction", "95 % intervals"): "what the paper's Figure 7 shows, as the paper says",
    ("field-fit", "95 % range"): "the quantiles drawn in a figure (5-95 %), not an interval level",
}


def typed_levels(name: str, folder=CHAPTERS) -> list[tuple[int, str]]:
    """(line, phrase) of each confidence level typed in the prose of chapter ``name``."""
    text = (folder / f"{name}.md").read_text()
    return [(number, m.group(0)) for number, line in prose_lines(text)
            for m in LEVEL.finditer(line)]


@pytest.mark.parametrize("name", CHAPTER_NAMES)
def test_no_typed_confidence_levels_in_the_prose(name):
    """The intervals' level is glued from ``squeal.stats.jackknife.CONFIDENCE`` (the fits' default),
    so the prose cannot drift from the computation."""
    typed = [(number, phrase) for number, phrase in typed_levels(name)
             if (name, phrase.lower()) not in ALLOWED_LEVELS]
    assert not typed, f"chapters/{name}.md: confidence levels typed by hand, glue them: {typed}"


def test_every_allowed_level_is_still_there():
    found = {(name, phrase.lower()) for name in CHAPTER_NAMES
             for _, phrase in typed_levels(name)}
    assert set(ALLOWED_LEVELS) <= found, set(ALLOWED_LEVELS) - found


def test_the_check_finds_typed_levels(tmp_path):
    (tmp_path / "x.md").write_text(
        "---\nfront: 95 % intervals\n---\n"
        "The 95 % interval and a 90% region.\n"
        "Glued: {glue:text}`ci_level:.0f` % intervals, $\\sqrt{0.95}$, `95 %`.\n"
        "```{code-cell} ipython3\nlevel = 0.95  # 95 % intervals\n```\n")
    assert typed_levels("x", tmp_path) == [(4, "95 % interval"), (4, "90% region")]
