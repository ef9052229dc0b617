"""Every chapter opens the same way, before its first section: one question (an italic line under
the title), its key figure (a glued figure whose cell is tagged ``hide-input``), a box of at most
three findings and, if it uses synthetic data, one line linking to the single note on the
synthetic stand-in, in place of caveat boxes. Parameters cells are collapsed."""

from __future__ import annotations

import re

import jupytext
import pytest
import yaml
from chapter_runner import chapter_path

from squeal.paths import ROOT

#: Pages that are not chapters with a finding: the note itself and the bibliography.
NOT_CHAPTERS = {"standin", "references"}
_TOC = yaml.safe_load((ROOT / "_toc.yml").read_text())
CHAPTERS = [f.removeprefix("chapters/") for f in
            [_TOC["root"]] + [c["file"] for part in _TOC["parts"] for c in part["chapters"]]
            if f.removeprefix("chapters/") not in NOT_CHAPTERS]
#: A chapter uses synthetic data when it imports the generators or the stand-in.
SYNTHETIC = re.compile(r"from squeal(\.studies| import .*\bstudies\b|\.book import .*standin)")


def opening(name: str) -> str:
    """The chapter's text from its title to its first section heading."""
    text = chapter_path(name).read_text()
    start = text.index("\n# ")
    end = text.find("\n## ", start)
    return text[start:end if end != -1 else len(text)]


@pytest.mark.parametrize("name", CHAPTERS)
def test_a_chapter_opens_with_a_question_a_figure_and_three_findings(name):
    head = opening(name)
    lines = [line for line in head.splitlines() if line.strip()]  # the title, then the question
    assert lines[1].startswith("*") and head.split("\n\n")[1].rstrip().endswith("?*"), (
        f"{name}: no question under the title")
    assert "```{glue:figure}" in head, f"{name}: no figure before the first section"
    box = head[head.index("```{admonition}"):]
    box = box[:box.index("\n```\n")]
    items = re.findall(r"^(?:-|\d\.) ", box, re.M)
    assert 1 <= len(items) <= 3, f"{name}: {len(items)} findings"
    assert head.index("```{glue:figure}") < head.index("```{admonition}")


@pytest.mark.parametrize("name", CHAPTERS)
def test_the_synthetic_stand_in_is_a_link_not_a_caveat_box(name):
    text = chapter_path(name).read_text()
    assert ":::{important}" not in text and "{admonition} Key results" not in text
    if SYNTHETIC.search(text):
        assert "{ref}`sec-standin`" in opening(name), f"{name}: no link to the stand-in note"


@pytest.mark.parametrize("name", CHAPTERS)
def test_the_figure_cell_is_shown_folded_and_parameters_collapsed(name):
    notebook = jupytext.read(chapter_path(name))
    code = [c for c in notebook.cells if c.cell_type == "code"]
    parameters = [c for c in code if "parameters" in c.metadata.get("tags", [])]
    for cell in parameters:
        assert {"hide-cell", "remove-cell"} & set(cell.metadata["tags"]), name
    first_figure = next(c for c in code if re.search(r"""glue\(f?["']fig_""", c.source))
    assert "hide-input" in first_figure.metadata.get("tags", []), name


def test_the_rule_sees_every_chapter():
    assert len(CHAPTERS) >= 13 and "intro" in CHAPTERS and "user-guide" in CHAPTERS
