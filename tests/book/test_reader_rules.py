"""What a reader of the book can resolve and read, checked on the chapters' MyST text:

- ``{numref}`` points only at figures and tables: a chapter or a section is linked with
  ``{ref}`` (a numbered reference to a chapter prints "Section 7");
- the paper's own reference numbers ("[21]"), which the reader cannot look up, always stand as
  "the paper's ref. [21]";
- nothing is cited "n.d.": every entry of ``references.bib`` has its authors, year and venue,
  and a work that cannot be sourced is not an entry (the paper is named by its title);
- the text says what is measured, not what changed ("now prints", "at commit 79f1c4e");
- the book's own equations carry numbers no other page shows (3.i, 7.i, not "(i)" in three
  chapters), as ``_ext/paper_equations.py`` numbers them from the table of contents.

No E-notation and no result's report as plain text in what a reader sees are checked where the
chapters run (``chapter_runner.e_notation_problems``, ``summary_text_problems``); their rules
are tested here.
"""

from __future__ import annotations

import re
import sys

import nbformat
import pytest
from chapter_runner import e_notation_problems, prose_lines, summary_text_problems
from sphinx_external_toc.parsing import parse_toc_yaml

from squeal.paths import CHAPTERS, ROOT

CHAPTER_NAMES = sorted(p.stem for p in CHAPTERS.glob("*.md"))

sys.path.insert(0, str(ROOT / "_ext"))
try:
    import paper_equations
finally:
    sys.path.pop(0)

NUMREF = re.compile(r"\{numref\}`(?:[^`<]*<)?([\w-]+)>?`")
#: Targets {numref} may number: figures and tables (equations have {eq}).
NUMBERED = ("fig-", "tbl-")
PAPER_REF = re.compile(r"\[\d+(?:\s*[,–-]\s*\d+)*\]")
#: Phrases that narrate the making of the book instead of stating what it measures.
NARRATION = re.compile(
    r"\bnow (?:prints|measures|shows|gives|reports)\b|\bcould not read\b|"
    r"\bregenerates the paper|\bat commit\b|\bcommit [0-9a-f]{7,40}\b|\bn\.\s?d\.", re.IGNORECASE)


def chapter_text(name: str) -> str:
    return (CHAPTERS / f"{name}.md").read_text()


def numref_targets(text: str) -> list[str]:
    """The labels of every ``{numref}`` role of ``text`` (with or without a title).

    >>> numref_targets("see {numref}`fig-a` and {numref}`Table %s <tbl-b>`")
    ['fig-a', 'tbl-b']
    """
    return NUMREF.findall(text)


def bare_paper_references(text: str) -> list[tuple[int, str]]:
    """(line, text) of each reference number of the paper in the prose of ``text`` not written
    as "the paper's ref. [N]" ("refs." for several)."""
    found = []
    for number, line in prose_lines(text):
        for match in PAPER_REF.finditer(line):
            if not re.search(r"paper's refs?\.\s*$", line[:match.start()]):
                found.append((number, match.group(0)))
    return found


def narration(text: str) -> list[tuple[int, str]]:
    return [(number, m.group(0)) for number, line in prose_lines(text)
            for m in NARRATION.finditer(line)]


def bib_entries(text: str) -> dict[str, dict[str, str]]:
    """Key -> {field: value} of each entry of a BibTeX file (fields as written, one per line)."""
    entries = {}
    for match in re.finditer(r"^@(\w+)\{([^,]+),(.*?)^\}", text, re.M | re.S):
        fields = dict(re.findall(r"^\s*(\w+)\s*=\s*\{(.*)\},?\s*$", match.group(3), re.M))
        entries[match.group(2).strip()] = {"type": match.group(1).lower(), **fields}
    return entries


@pytest.mark.parametrize("name", CHAPTER_NAMES)
def test_numref_numbers_only_figures_and_tables(name):
    wrong = [t for t in numref_targets(chapter_text(name)) if not t.startswith(NUMBERED)]
    assert not wrong, f"chapters/{name}.md: {{numref}} to {wrong}: link them with {{ref}}"


@pytest.mark.parametrize("name", CHAPTER_NAMES)
def test_the_papers_reference_numbers_say_whose_they_are(name):
    bare = bare_paper_references(chapter_text(name))
    assert not bare, f"chapters/{name}.md: write \"the paper's ref. [N]\": {bare}"


@pytest.mark.parametrize("name", CHAPTER_NAMES)
def test_the_text_states_results_not_changes(name):
    found = narration(chapter_text(name))
    assert not found, f"chapters/{name}.md: {found}"


def test_every_reference_has_authors_year_and_venue():
    entries = bib_entries((ROOT / "references.bib").read_text())
    assert len(entries) >= 8 and "rudd1976" in entries
    for key, entry in entries.items():
        venue = entry.get("journal") or entry.get("publisher") or entry.get("booktitle")
        assert entry.get("author") and re.fullmatch(r"\d{4}", entry.get("year", "")) and venue, (
            f"references.bib: {key} lacks authors, year or venue (an entry that cannot be "
            "sourced is left out, its claim dropped or labelled an assumption)")


def test_every_cited_key_is_an_entry():
    keys = set(bib_entries((ROOT / "references.bib").read_text()))
    cited = {key.strip() for name in CHAPTER_NAMES
             for group in re.findall(r"\{cite(?::\w+)?\}`([^`]*)`", chapter_text(name))
             for key in group.split(",")}
    assert cited and cited <= keys, cited - keys


def test_the_rules_find_what_they_forbid():
    text = ("A line.\n\nSee {numref}`ch-network` and {numref}`fig-x`; data of [21] and of the "
            "paper's ref. [22], the paper's refs. [2, 3].\nThe fit now prints R², at commit "
            "79f1c4e (Probabilistic Prediction, n.d.).\n")
    assert [t for t in numref_targets(text) if not t.startswith(NUMBERED)] == ["ch-network"]
    assert bare_paper_references(text) == [(3, "[21]")]
    assert [phrase for _, phrase in narration(text)] == ["now prints", "at commit", "n.d."]
    assert bib_entries("@misc{x,\n  title = {T},\n}\n") == {"x": {"type": "misc", "title": "T"}}


def test_the_e_notation_rule_reads_what_is_shown():
    notebook = nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_code_cell("x", outputs=[
            nbformat.v4.new_output("stream", name="stdout", text="p = 2.2e-04 %\n"),
            nbformat.v4.new_output("execute_result", data={
                "text/html": '<style>#T_1e5 {}</style><td id="T_3e4">1.5E+06</td><td>0.25</td>',
                "text/plain": "ignored when there is HTML: 9e9"})]),
        nbformat.v4.new_code_cell("y", metadata={"tags": ["remove-cell"]}, outputs=[
            nbformat.v4.new_output("stream", name="stdout", text="removed: 3e-5\n")]),
        nbformat.v4.new_code_cell("z = 1e-3  # code is not output", outputs=[
            nbformat.v4.new_output("display_data", data={"text/plain": "1e-07"},
                                   metadata={"scrapbook": {"name": "small", "mime_prefix": ""}}),
            nbformat.v4.new_output("display_data", data={"text/plain": "0.5"},
                                   metadata={"scrapbook": {"name": "half", "mime_prefix": ""}})]),
    ])
    source = "Tiny {glue:text}`small:.2g`, as text {glue:text}`small:.8f`, half {glue:text}`half`."
    assert e_notation_problems(notebook, source) == [
        "cell 0 output: '2.2e-04'", "cell 0 output: '1.5E+06'",
        "{glue:text}`small:.2g` shows '1e-07'"]


def test_the_books_own_equation_numbers_are_unique_across_chapters():
    prefixes = paper_equations.page_prefixes(parse_toc_yaml(str(ROOT / "_toc.yml")))
    shown: dict[str, str] = {}
    for name in CHAPTER_NAMES:
        labels = re.findall(r"^\$\$ \(([\w-]+)\)\s*$", chapter_text(name), re.M)
        own = [label for label in labels if not paper_equations.PAPER_LABEL.fullmatch(label)]
        for index, label in enumerate(own, start=1):
            number, _ = paper_equations.equation_number(label, index,
                                                        prefixes.get(f"chapters/{name}", ""))
            assert number not in shown, f"({number}) on {shown.get(number)} and {name}"
            shown[number] = name
    assert len(shown) >= 10 and "2.i" in shown  # the mechanics chapter's creep law


def test_the_summary_text_rule_finds_a_printed_report():
    report = "Per-day table\n=============\n\npasses read   200,474\n"
    notebook = nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_code_cell("print(days)", outputs=[
            nbformat.v4.new_output("stream", name="stdout", text=report)]),
        nbformat.v4.new_code_cell("days", outputs=[nbformat.v4.new_output(
            "execute_result", data={"text/html": "<table></table>", "text/plain": report})]),
        nbformat.v4.new_code_cell("print(days)", metadata={"tags": ["remove-cell"]}, outputs=[
            nbformat.v4.new_output("stream", name="stdout", text=report)]),
        nbformat.v4.new_code_cell("print(x)", outputs=[
            nbformat.v4.new_output("stream", name="stdout", text="a = b\n== not a title\n")]),
    ])
    assert summary_text_problems(notebook) == ["cell 0 output: 'Per-day table'"]
