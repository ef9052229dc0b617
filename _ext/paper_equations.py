"""Sphinx extension: give the paper's equations the paper's own numbers.

Sphinx numbers labelled display equations 1, 2, 3, ... in order on each page, which would not
match the paper's (1)-(16). This extension renumbers them from their labels:

* a label ``eq-<N>`` or ``eq-<N><letter>``, optionally followed by ``-<suffix>``
  (``eq-14``, ``eq-12a``, ``eq-8-restated``), shows the paper's number ``(N)``; the same number
  appears wherever ``{eq}`eq-14``` refers to it, on any page;
* any other label (the book's own equations, e.g. ``eq-kappa-closed-form``) is numbered with
  its chapter's number and lower-case roman numerals, (3.i), (3.ii), ..., in order on its page,
  so it never looks like one of the paper's equations and no two pages share a number. Pages
  outside the numbered parts take a letter instead of a number, in the order of the table of
  contents (A.i, B.i, ...); the root page takes none.

A label can be defined once in the whole book (Sphinx warns on a duplicate, and the book is
built with ``-W``); a page that restates an equation owned by another page labels it with a
suffix, ``eq-14-restated``. ``math_numfig`` must be off (set in ``_config.yml``) so that the
numbers set here are the ones written into the HTML.
"""

from __future__ import annotations

import re

from docutils import nodes
from sphinx.application import Sphinx
from sphinx.util import logging

LOGGER = logging.getLogger(__name__)

# The paper numbers its equations (1) to (16).
PAPER_EQUATIONS = range(1, 17)
PAPER_LABEL = re.compile(r"eq-(?P<number>\d+)(?P<letter>[a-z]?)(?:-[A-Za-z0-9-]+)?")


def roman(n: int) -> str:
    """Lower-case roman numeral of a positive integer, e.g. ``roman(4) == 'iv'``."""
    numerals = [(1000, "m"), (900, "cm"), (500, "d"), (400, "cd"), (100, "c"), (90, "xc"),
                (50, "l"), (40, "xl"), (10, "x"), (9, "ix"), (5, "v"), (4, "iv"), (1, "i")]
    out = []
    for value, numeral in numerals:
        count, n = divmod(n, value)
        out.append(numeral * count)
    return "".join(out)


def equation_number(label: str, own_index: int, prefix: str = "") -> tuple[str, bool]:
    """The displayed number for ``label`` and whether it is one of the paper's equations.

    >>> equation_number("eq-14-restated", 1, "3")
    ('14', True)
    >>> equation_number("eq-kappa", 2, "3")
    ('3.ii', False)
    >>> equation_number("eq-kappa", 1)
    ('i', False)
    """
    match = PAPER_LABEL.fullmatch(label)
    if match:
        return match["number"] + match["letter"], True
    return (f"{prefix}." if prefix else "") + roman(own_index), False


def page_prefixes(site_map) -> dict[str, str]:
    """Docname -> prefix of the book's own equation numbers: the chapter number of each page of
    a numbered part (counting on across parts, as the book's chapters are numbered), a letter
    for each other page below the root, in table-of-contents order."""
    prefixes: dict[str, str] = {}
    if site_map is None:
        return prefixes
    number, letter = 0, 0
    for subtree in site_map[site_map.root.docname].subtrees:
        for docname in subtree.items:
            if not isinstance(docname, str):
                continue  # a URL entry
            if subtree.numbered:
                number += 1
                prefixes[docname] = str(number)
            else:
                prefixes[docname] = chr(ord("A") + letter)
                letter += 1
    return prefixes


def renumber(app: Sphinx, doctree: nodes.document) -> None:
    domain = app.env.get_domain("math")
    docname = app.env.docname
    site_map = (getattr(app.env, "external_site_map", None)
                or getattr(app.config, "external_site_map", None))
    prefix = page_prefixes(site_map).get(docname, "")
    own = 0
    for node in doctree.findall(nodes.math_block):
        label = node.get("label")
        if not label:
            continue
        match = PAPER_LABEL.fullmatch(label)
        if match and int(match["number"]) not in PAPER_EQUATIONS:
            LOGGER.warning("equation label %r: the paper has no equation (%s); "
                           "label the book's own equations without a number",
                           label, match["number"], location=node)
        if not match:
            own += 1
        number, _ = equation_number(label, own, prefix)
        node["number"] = number
        if label in domain.equations:
            domain.equations[label] = (docname, number)


def check_config(app: Sphinx, config) -> None:
    if config.math_numfig:
        LOGGER.warning("paper_equations: set math_numfig to false, otherwise Sphinx's own "
                       "sequential numbers replace the paper's equation numbers")


def setup(app: Sphinx) -> dict:
    app.connect("config-inited", check_config)
    app.connect("doctree-read", renumber)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
