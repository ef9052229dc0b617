"""Sphinx extension: long names, paths and code lines break between their parts, never inside
a word.

An inline literal such as ``squeal.studies.recovery.normal_speed_law`` or
``passes/site=<id>/year=<yyyy>/part-*.parquet`` has no space to break at, so on a phone it runs
past the right edge and makes the whole page scroll sideways; a line of code such as
``plotting.book_table(estimates[analysis.estimates().columns].T.rename_axis("quantity"),`` is
wider than the column of a 1280 px window. This extension adds ``<wbr>`` (a line-break
opportunity that adds no character: copied text is unchanged) to the HTML of every page as
Sphinx writes it (``html-page-context``, the page's ``body``):

* in an inline literal, after every ``.``, ``/`` and ``_`` between two of its characters;
* in a code block, after every punctuation or operator token (Pygments' ``p`` and ``o``
  spans: ``.``, ``(``, ``,``, ``=``, ...). On a wide window a code line wraps at its spaces and
  there (``white-space: pre-wrap``); on a phone code does not wrap and scrolls in its own box
  (``_static/book.css``).
"""

from __future__ import annotations

import re

from sphinx.application import Sphinx

# An inline literal as Sphinx writes it: <code class="docutils literal ..."> ... </code>.
_LITERAL = re.compile(r'(<code class="docutils literal[^"]*">)(.*?)(</code>)', re.DOTALL)
_TAG_OR_TEXT = re.compile(r"(<[^>]*>)|([^<]+)")
_BREAK_AFTER = re.compile(r"(?<=[^\s./_])([./_])(?=[^\s./_<])")
# A code block as Pygments writes it, and its punctuation and operator tokens.
_CODE_BLOCK = re.compile(r'(<div class="highlight"><pre>)(.*?)(</pre></div>)', re.DOTALL)
_PUNCTUATION = re.compile(r'(<span class="[op]">[^<\s]+</span>)(?!<wbr>)')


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
    """The page ``html`` with break opportunities in every inline literal and code block."""
    html = _LITERAL.sub(lambda m: m.group(1) + _breakable(m.group(2)) + m.group(3), html)
    return _CODE_BLOCK.sub(
        lambda m: m.group(1) + _PUNCTUATION.sub(r"\1<wbr>", m.group(2)) + m.group(3), html)


def on_page_context(app: Sphinx, pagename, templatename, context, doctree) -> None:
    if "body" in context:
        context["body"] = add_breaks(context["body"])


def setup(app: Sphinx) -> dict:
    app.connect("html-page-context", on_page_context)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
