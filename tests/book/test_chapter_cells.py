"""The code behind every figure is one click away: a cell that draws a figure of the book is
tagged ``hide-input`` (a toggle), never removed. Cells that only glue numbers may stay removed,
and a cell the reader sees glues nothing but figures: the numbers of the prose are glued in
removed cells, so no ``glue("x", value, display=False)`` bookkeeping shows in a visible cell."""

from __future__ import annotations

import re

import jupytext
import pytest

from squeal.paths import CHAPTERS

CHAPTER_FILES = sorted(p for p in CHAPTERS.glob("*.md") if "{code-cell}" in p.read_text())
FIGURE_CELL = re.compile(r"""glue\(f?["']fig_""")
GLUE_CALL = re.compile(r"\bglue\(")
VISIBLE_TAGS_REMOVED = {"remove-cell", "remove-input"}


def glues_other_than_figures(source: str) -> int:
    """How many ``glue(`` calls in ``source`` do not glue a figure (a name starting ``fig_``)."""
    return len(GLUE_CALL.findall(source)) - len(FIGURE_CELL.findall(source))


@pytest.mark.parametrize("path", CHAPTER_FILES, ids=lambda p: p.stem)
def test_figure_cells_are_hidden_not_removed(path):
    notebook = jupytext.read(path)
    figure_cells = [c for c in notebook.cells
                    if c.cell_type == "code" and FIGURE_CELL.search(c.source)]
    for cell in figure_cells:
        tags = set(cell.metadata.get("tags", []))
        assert not tags & {"remove-cell", "remove-input"}, (path.name, cell.source[:80])


def test_the_rule_sees_the_book_figures():
    n = sum(1 for path in CHAPTER_FILES for c in jupytext.read(path).cells
            if c.cell_type == "code" and FIGURE_CELL.search(c.source))
    assert n >= 20  # every figure of the book is glued from a chapter cell


@pytest.mark.parametrize("path", CHAPTER_FILES, ids=lambda p: p.stem)
def test_visible_cells_glue_only_figures(path):
    notebook = jupytext.read(path)
    for cell in notebook.cells:
        shown = not set(cell.metadata.get("tags", [])) & VISIBLE_TAGS_REMOVED
        if cell.cell_type == "code" and shown:
            assert glues_other_than_figures(cell.source) == 0, (path.name, cell.source[:80])


def test_the_visible_glue_rule_can_fail():
    figure_only = 'fig, ax = plt.subplots()\nglue("fig_x", fig, display=False)\n'
    with_number = figure_only + 'for k in ks:\n    glue(f"p_{k}", p[k], display=False)\n'
    assert glues_other_than_figures(figure_only) == 0
    assert glues_other_than_figures(with_number) == 1
