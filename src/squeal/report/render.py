"""An executed report notebook as ONE self-contained HTML file.

The page holds everything it shows: figures as ``data:image/png;base64`` URIs, the style sheet
inline, no script, no font, no link to any other host; it opens offline in any browser.
Markdown cells are rendered by markdown-it-py (CommonMark and tables); of a code cell only its
outputs are shown, the first of ``text/html``, ``image/png``, ``text/markdown`` and
``text/plain`` each offers (an image with its ``text/plain`` as the text alternative). Values
glued for tests (outputs marked ``scrapbook``) are not shown.
"""

from __future__ import annotations

import html

#: Width [CSS px] of the report's column (figures wider than it are shown scaled to it).
COLUMN_PX = 940

STYLE = """
html { background: #fff; color: #1a1a1a; }
body { font: 15px/1.5 -apple-system, "Segoe UI", "DejaVu Sans", Helvetica, Arial, sans-serif;
       margin: 0; }
main { max-width: @COLUMN@px; margin: 0 auto; padding: 1.5rem 1rem 3rem; }
h1 { font-size: 1.9rem; line-height: 1.25; margin: 0.2rem 0 0.6rem; }
h2 { font-size: 1.45rem; margin: 2.4rem 0 0.6rem; border-bottom: 1px solid #ccc;
     padding-bottom: 0.2rem; }
h3 { font-size: 1.15rem; margin: 1.6rem 0 0.4rem; }
p.lead { color: #444; }
p.synthetic { background: #fbe9e7; border-left: 4px solid #b2182b; padding: 0.5rem 0.8rem;
              font-weight: bold; }
img { max-width: 100%; height: auto; display: block; margin: 0.8rem 0; }
table { border-collapse: collapse; margin: 0.6rem 0 1rem; font-size: 0.86rem;
        font-variant-numeric: tabular-nums; }
caption { caption-side: top; text-align: left; font-weight: bold; padding: 0.2rem 0; }
th, td { border: 1px solid #d0d0d0; padding: 0.15rem 0.45rem; vertical-align: top; }
th { background: #f4f4f4; text-align: left; font-weight: 600; white-space: pre-wrap; }
td { text-align: right; }
.squeal-summary p { margin: 0.3rem 0; font-size: 0.88rem; }
details { margin: 0.5rem 0 1rem; }
summary { cursor: pointer; color: #0b5394; }
pre { background: #f7f7f7; padding: 0.5rem; overflow-x: auto; font-size: 0.82rem; }
code { font-size: 0.9em; }
nav.sites ul { columns: 4; }
.output { overflow-x: auto; }
@media print {
  main { max-width: none; padding: 0; }
  h2[id^="site-"] { break-before: page; }
  h2, h3 { break-after: avoid; }
  img, table { break-inside: avoid; }
  table { font-size: 8pt; }
  .output { overflow: visible; }
}
""".replace("@COLUMN@", str(COLUMN_PX))

MIME_ORDER = ("text/html", "image/png", "text/markdown", "text/plain")


def _markdown():
    from markdown_it import MarkdownIt

    return MarkdownIt("commonmark", {"html": False}).enable("table")


def output_html(output, md) -> str:
    """One output of a code cell as HTML ('' for what the report does not show)."""
    kind = output.get("output_type")
    if kind == "stream":
        text = "".join(output.get("text", ""))
        return f'<pre class="{html.escape(output.get("name", "stdout"))}">' \
               f"{html.escape(text)}</pre>" if text.strip() else ""
    if kind not in ("display_data", "execute_result"):
        return ""
    if output.get("metadata", {}).get("scrapbook"):
        return ""  # a value glued for the tests
    data = output.get("data", {})
    for mime in MIME_ORDER:
        if mime not in data:
            continue
        value = data[mime]
        value = "".join(value) if isinstance(value, list) else value
        if mime == "text/html":
            return value
        if mime == "image/png":
            alt = data.get("text/plain", "figure")
            alt = "".join(alt) if isinstance(alt, list) else alt
            width = output.get("metadata", {}).get("image/png", {}).get("width")
            width_attr = f' width="{int(width)}"' if width else ""
            return (f'<img src="data:image/png;base64,{value.strip()}"{width_attr} '
                    f'alt="{html.escape(alt, quote=True)}">')
        if mime == "text/markdown":
            return md.render(value)
        return f"<pre>{html.escape(value)}</pre>"
    return ""


def notebook_html(notebook, title: str) -> str:
    """The executed notebook as one HTML page titled ``title``."""
    md = _markdown()
    body = []
    for cell in notebook.cells:
        if cell.cell_type == "markdown":
            body.append(md.render(cell.source))
        elif cell.cell_type == "code":
            for output in cell.get("outputs", []):
                shown = output_html(output, md)
                if shown:
                    body.append(f'<div class="output">{shown}</div>')
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
            f"<title>{html.escape(title)}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n"
            "<main>\n" + "\n".join(body) + "\n</main>\n</body>\n</html>\n")
