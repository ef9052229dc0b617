"""Sphinx extension: long names and paths in running text break at their dots and slashes.

An inline literal such as ``squeal.studies.recovery.normal_speed_law`` or
``passes/site=<id>/year=<yyyy>/part-*.parquet`` has no space to break at, so on a phone it runs
past the right edge and makes the whole page scroll sideways. After every ``.``, ``/`` and
``_`` between two characters of such a literal this extension adds ``<wbr>`` (a line-break
opportunity that adds no character: copied text is unchanged), to the HTML of every page as
Sphinx writes it (``html-page-context``, the page's ``body``). Code blocks are left alone: they
scroll inside their own box (``_static/book.css``).
"""

from __future__ import annotations

import re

from sphinx.application import Sphinx

# An inline literal as Sphinx writes it: <code class="docutils literal ..."> ... </code>.
_LITERAL = re.compile(r'(<code class="docutils literal[^"]*">)(.*?)(</code>)', re.DOTALL)
_TAG_OR_TEXT = re.compile(r"(<[^>]*>)|([^<]+)")
_BREAK_AFTER = re.compile(r"(?<=[^\s./_])([./_])(?=[^\s./_<])")


def _breakable(text: str) -> str:
    """``text`` (HTML) with ``<wbr>`` after each ``.``, ``/`` or ``_`` inside a word, tags and
    entities untouched."""
    out = []
    for tag, chunk in _TAG_OR_TEXT.findall(text):
        if tag:
            out.append(tag)
        else:  # entities (&lt;) hold none of . / _
            out.append(_BREAK_AFTER.sub(r"\1<wbr>", chunk))
    return "".join(out)


def add_breaks(html: str) -> str:
    """Every inline literal of the page ``html`` with its break opportunities."""
    return _LITERAL.sub(lambda m: m.group(1) + _breakable(m.group(2)) + m.group(3), html)


def on_page_context(app: Sphinx, pagename, templatename, context, doctree) -> None:
    if "body" in context:
        context["body"] = add_breaks(context["body"])


def setup(app: Sphinx) -> dict:
    app.connect("html-page-context", on_page_context)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
