"""The whole book as one PDF (``make pdf`` -> ``_build/pdf/book.pdf``), offline.

Route: Debian's Chromium prints a single-page HTML build of the book. Jupyter Book's LaTeX
builder would need TeX Live (several hundred MB from Debian) and would typeset the figures,
tables and MathJax-only markup of the chapters differently from the HTML book; its ``pdfhtml``
builder downloads its own browser, which cannot work here. Chromium is already what the browser
check uses, MathJax typesets the equations exactly as in the HTML book, and the figures are the
same PNG files.

The PDF is printed from the *same executed chapters* as the HTML book: ``make book`` leaves every
executed notebook in ``_build/jupyter_execute/`` (myst-nb keeps their glued values beside them
in ``<chapter>.glue.json``); this script copies them, with their glued values put back, into a
source tree ``_build/pdf/src`` whose configuration does not execute anything, builds it with
Jupyter Book's ``singlehtml`` builder (a few seconds), and prints that page with Chromium
(Playwright) after MathJax has typeset every formula. Before printing it adds a title page with
the build stamp (the one the executed first chapter glued), a table of contents with page
numbers (each heading's page read from the named destinations of a first print, which Chromium
writes for every linked id; printed again until the numbers no longer move), breaks the page
before every chapter, keeps every heading on one page with the start of its text, prints display
equations within the text width (in colour #010203, by which tests/pdf_check.py finds them),
hides the navigation, the code of the figure cells and the buttons, and shows the execution
report of the HTML build (the single-page build executes nothing, so its own report is empty).

Usage: ``python _ext/book_pdf.py`` (from the repository root, after ``make book``).
"""

from __future__ import annotations

import argparse
import io
import json
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from squeal.report.pdf import CHROMIUM, CHROMIUM_ARGS, LOCAL_SCHEMES  # one printer's settings

ROOT = Path(__file__).resolve().parents[1]
EXECUTED = ROOT / "_build" / "jupyter_execute"
HTML_BOOK = ROOT / "_build" / "html"
OUT = ROOT / "_build" / "pdf"
GLUE_CELL_TAG = "remove-cell"
MATHJAX_WAIT_S = 60.0
LOAD_TIMEOUT_S = 300.0
# Prints until the contents' page numbers are those of the headings (usually two).
MAX_PRINTS = 4

# Everything the reader of a printed page has no use for, and the page layout of the print.
PRINT_CSS = """
@page { size: A4; margin: 16mm 15mm 16mm 15mm; }
html, body { background: white !important; }
.bd-header, .bd-sidebar-primary, .bd-sidebar-secondary, .bd-footer, .bd-footer-article,
.prev-next-area, .bd-header-article, .header-article, #jb-print-docs-body, .headerlink,
.bd-search, .search-button, .theme-switch-button, .dropdown-download-buttons,
.copybtn, .tag_hide-input .cell_input, .tag_hide-input details.above-input,
.tag_hide-cell, details.hide.above-input, .bd-sidenav, .skip-link, #pst-back-to-top,
.pst-scrollable-table-container::-webkit-scrollbar { display: none !important; }
.bd-main .bd-content .bd-article-container, .bd-page-width, .bd-container__inner,
.bd-main, .bd-content, .bd-article-container, article.bd-article {
  max-width: 100% !important; width: 100% !important; padding: 0 !important; margin: 0 !important;
}
/* The theme's print style hides each page's first h1 (its own print title replaces it). */
.bd-main .bd-content .bd-article h1:first-of-type { display: block !important; }
.bd-main .bd-content { margin-left: 0 !important; }
figure, .cell_output img, table, mjx-container[display="true"] { break-inside: avoid; }
/* A heading stays on one page, and on the page of what follows it. */
h1, h2, h3, h4 { break-after: avoid; break-inside: avoid; }
h1 + *, h2 + *, h3 + *, h4 + * { break-before: avoid; }
p { orphans: 3; widows: 3; }
/* Display equations: never clipped by a scroll box (a print cannot scroll), scaled down to the
   text width if wider (_ext/book_pdf.py FIT_EQUATIONS_JS), and in the colour the PDF check
   finds them by (tests/pdf_check.py EQUATION_RGB; indistinguishable from black). */
div.math, div.math mjx-container[display="true"], mjx-container[display="true"] {
  overflow: visible !important;
}
mjx-container[display="true"] { color: #010203 !important; }
.book-pdf-chapter { break-before: page; }
/* A part begins a page itself: a break inside its wrapper, before its first chapter, would
   leave the wrapper's top alone on a blank page. */
.toctree-wrapper { break-before: page; }
.toctree-wrapper > section.book-pdf-chapter:first-child { break-before: auto; }
/* A heading and what follows it (KEEP_WITH_NEXT_JS) */
.book-pdf-keep { break-inside: avoid; break-after: avoid; }
.book-pdf-title { height: 240mm; display: flex; flex-direction: column;
  justify-content: center; break-after: page; }
.book-pdf-title h1 { font-size: 26pt; line-height: 1.25; margin-bottom: 8mm; }
.book-pdf-title p { font-size: 12pt; margin: 2mm 0; }
.book-pdf-title .book-pdf-stamp { font-family: monospace; font-size: 10pt; margin-top: 10mm; }
.book-pdf-toc { break-after: page; }
.book-pdf-toc ol { list-style: none; padding-left: 0; }
.book-pdf-toc li { display: flex; margin: 1.2mm 0; }
.book-pdf-toc li.level-3 { padding-left: 8mm; font-size: 0.92em; }
.book-pdf-toc li .dots { flex: 1; border-bottom: 1px dotted #888; margin: 0 2mm 1.2mm 2mm; }
.book-pdf-toc li.part { font-weight: bold; margin-top: 4mm; }
.book-pdf-toc a { color: inherit; text-decoration: none; }
"""

# Runs in the page laid out at the print's text width: every display equation wider than its
# box is scaled down to fit (its SVG's width set, the height follows), at most to MIN_SCALE of
# its size (a wider one stays wider, and the PDF check fails on it). Returns the scales used.
FIT_EQUATIONS_JS = """(minScale) => {
  const scales = [];
  for (const m of document.querySelectorAll('mjx-container[display="true"]')) {
    const svg = m.querySelector('svg');
    if (!svg) continue;
    const room = m.parentElement.getBoundingClientRect().width
        - Array.from(m.parentElement.querySelectorAll(':scope > .eqno'))
              .reduce((w, e) => w + e.getBoundingClientRect().width, 0);
    const width = svg.getBoundingClientRect().width;
    if (width <= room || !width) continue;
    const scale = Math.max(minScale, room / width);
    svg.style.width = (width * scale) + 'px';
    svg.style.height = 'auto';
    scales.push(scale);
  }
  return scales;
}"""
# Runs in the page laid out for print: each heading, with the elements after it that show
# nothing (a cell whose input is hidden and whose figure is glued further on) and the first one
# that does, if it is at most ``maxHeight`` px tall, is put in one block that is not broken
# across pages (break-after: avoid alone does not carry over an element that shows nothing, so
# the heading stayed at the foot of a page with its figure on the next). Before that, the empty
# spans that open a part are moved into its first chapter. Returns how many headings were kept.
KEEP_WITH_NEXT_JS = """(maxHeight) => {
  const article = document.querySelector('article.bd-article');
  // An element shows something: text, or a figure, formula or table that takes room (a cell
  // whose input is hidden and whose output is empty shows nothing, its copy button's icon
  // hidden with it).
  const seen = (e) => e.getBoundingClientRect().height > 0;
  const shows = (e) => seen(e) && !!((e.innerText || '').trim()
      || /^(IMG|SVG|TABLE)$/i.test(e.tagName)
      || Array.from(e.querySelectorAll('img, svg, table, mjx-container')).some(seen));
  // The id-holding empty spans before a part's first chapter go into that chapter: alone
  // they would stay on the page before it, blank but for them.
  for (const w of article.querySelectorAll('.toctree-wrapper')) {
    const first = w.querySelector(':scope > section');
    if (!first) continue;
    for (const child of Array.from(w.children)) {
      if (child === first) break;
      if (!shows(child)) first.prepend(child);
    }
  }
  let kept = 0;
  for (const h of article.querySelectorAll('h1, h2, h3, h4')) {
    if (h.closest('.book-pdf-keep, .book-pdf-title, .book-pdf-toc')) continue;
    const group = [];
    let e = h.nextElementSibling;
    while (e && !shows(e)) { group.push(e); e = e.nextElementSibling; }
    if (e && !/^H[1-6]$/.test(e.tagName) && e.getBoundingClientRect().height <= maxHeight)
      group.push(e);
    if (!group.length) continue;
    const keep = document.createElement('div');
    keep.className = 'book-pdf-keep';
    h.before(keep);
    keep.append(h, ...group);
    kept += 1;
  }
  return kept;
}"""
# What a heading is kept with at most [CSS px]: half the printed page's text height (A4, 297 mm
# less the 16 mm and 18 mm margins).
KEEP_MAX_PX = (297 - 16 - 18) / 25.4 * 96 / 2
# Smallest scale a display equation is printed at to fit the text width.
MIN_EQUATION_SCALE = 0.75
# Width [CSS px] of the print's text column: A4 (210 mm) less the 15 mm margins, at 96 px/in.
PRINT_COLUMN_PX = (210 - 2 * 15) / 25.4 * 96

# Runs in the page: light theme, a page break before every chapter, the title page and the
# table of contents (page numbers from ``pages``: heading id -> page), returns the headings.
PREPARE_JS = """([title, subtitle, lines, pages]) => {
  document.documentElement.dataset.theme = 'light';
  document.documentElement.dataset.mode = 'light';
  const article = document.querySelector('article.bd-article');
  for (const old of article.querySelectorAll('.book-pdf-title, .book-pdf-toc')) old.remove();
  // A section's own heading (possibly kept with what follows it, KEEP_WITH_NEXT_JS).
  const own = (s, tags) => s.querySelector(tags.map(
      (t) => `:scope > ${t}, :scope > .book-pdf-keep > ${t}`).join(', '));
  const chapters = Array.from(article.querySelectorAll('section.tex2jax_ignore'))
      .filter((s) => own(s, ['h1', 'h2']));
  chapters.slice(1).forEach((s) => s.classList.add('book-pdf-chapter'));
  // A heading's text with its formulas written as text (R², κ): MathJax's MathML of each
  // formula read as plain characters, superscript and subscript digits as such.
  const supChars = {'0': '⁰', '1': '¹', '2': '²', '3': '³', '4': '⁴', '5': '⁵', '6': '⁶', '7': '⁷',
               '8': '⁸', '9': '⁹', '+': '⁺', '-': '⁻', '−': '⁻', 'n': 'ⁿ', 'i': 'ⁱ'};
  const subChars = {'0': '₀', '1': '₁', '2': '₂', '3': '₃', '4': '₄', '5': '₅', '6': '₆', '7': '₇',
               '8': '₈', '9': '₉', '+': '₊', '-': '₋', '−': '₋'};
  const script = (text, table, mark) => Array.from(text).every((c) => c in table)
      ? Array.from(text).map((c) => table[c]).join('') : mark + text;
  const up = (node) => script(mathText(node), supChars, '^');
  const down = (node) => script(mathText(node), subChars, '_');
  const mathText = (node) => {
    const kids = Array.from(node.children);
    const name = node.localName;
    if (name === 'msup' && kids.length === 2) return mathText(kids[0]) + up(kids[1]);
    if (name === 'msub' && kids.length === 2) return mathText(kids[0]) + down(kids[1]);
    if (name === 'msubsup' && kids.length === 3)
      return mathText(kids[0]) + down(kids[1]) + up(kids[2]);
    if (!kids.length) return (node.textContent || '').normalize('NFKC');
    return kids.map(mathText).join('');
  };
  const headingText = (h) => {
    const copy = h.cloneNode(true);
    copy.querySelectorAll('.headerlink').forEach((e) => e.remove());
    for (const m of copy.querySelectorAll('mjx-container')) {
      const math = m.querySelector('mjx-assistive-mml math, math');
      m.replaceWith(document.createTextNode(math ? mathText(math) : ''));
    }
    return copy.textContent.replace(/\\s+/g, ' ').replace('#', '').trim();
  };
  const entries = [];
  for (const s of chapters) {
    const h = own(s, ['h1', 'h2']);
    entries.push({id: s.id, text: headingText(h), level: 2});
    for (const sub of s.querySelectorAll(':scope > section')) {
      const h3 = own(sub, ['h3']);
      if (h3) entries.push({id: sub.id, text: headingText(h3), level: 3});
    }
  }
  const titlePage = document.createElement('div');
  titlePage.className = 'book-pdf-title';
  const h = document.createElement('h1');
  h.textContent = title;
  titlePage.appendChild(h);
  for (const [i, text] of [subtitle, ...lines].entries()) {
    const p = document.createElement('p');
    p.textContent = text;
    if (i === lines.length) p.className = 'book-pdf-stamp';
    titlePage.appendChild(p);
  }
  const toc = document.createElement('nav');
  toc.className = 'book-pdf-toc';
  toc.innerHTML = '<h2>Contents</h2>';
  const list = document.createElement('ol');
  for (const e of entries) {
    const li = document.createElement('li');
    li.className = 'level-' + e.level;
    const a = document.createElement('a');
    a.href = '#' + e.id;
    a.textContent = e.text;
    const dots = document.createElement('span');
    dots.className = 'dots';
    const page = document.createElement('span');
    page.textContent = pages[e.id] || '';
    li.append(a, dots, page);
    list.appendChild(li);
  }
  toc.appendChild(list);
  article.prepend(titlePage, toc);
  return entries;
}"""


def _executed_notebooks() -> dict[str, Path]:
    return {p.stem: p for p in (EXECUTED / "chapters").glob("*.ipynb")}


def prepare_source(src: Path) -> None:
    """The book's sources with every executed chapter as its executed notebook (glued values
    put back), configured not to execute anything."""
    import nbformat
    import yaml

    if src.exists():
        shutil.rmtree(src)
    src.mkdir(parents=True)
    for name in ("_toc.yml", "references.bib"):
        shutil.copy(ROOT / name, src / name)
    for folder in ("_ext", "_static"):
        if (ROOT / folder).is_dir():
            shutil.copytree(ROOT / folder, src / folder)
    config = yaml.safe_load((ROOT / "_config.yml").read_text())
    config["execute"]["execute_notebooks"] = "off"
    (src / "_config.yml").write_text(yaml.safe_dump(config, sort_keys=False, allow_unicode=True))
    executed = _executed_notebooks()
    (src / "chapters").mkdir()
    missing = []
    for chapter in sorted((ROOT / "chapters").glob("*.md")):
        if chapter.stem not in executed:
            if "{code-cell}" in chapter.read_text():
                missing.append(chapter.name)
            shutil.copy(chapter, src / "chapters" / chapter.name)
            continue
        notebook = nbformat.read(executed[chapter.stem], as_version=4)
        glue_file = executed[chapter.stem].with_suffix(".glue.json")
        if glue_file.is_file():
            outputs = []
            for output in json.loads(glue_file.read_text()).values():
                prefix = output["metadata"]["scrapbook"]["mime_prefix"]
                output["data"] = {key if key.startswith(prefix) else prefix + key: value
                                  for key, value in output["data"].items()}
                outputs.append(nbformat.from_dict(output))
            cell = nbformat.v4.new_code_cell("# the values the executed chapter glued",
                                             metadata={"tags": [GLUE_CELL_TAG]})
            cell.outputs = outputs
            notebook.cells.insert(0, cell)
            notebook.metadata.pop("source_map", None)  # its line map no longer fits
        nbformat.write(notebook, src / "chapters" / f"{chapter.stem}.ipynb")
    if missing:
        raise SystemExit(f"book_pdf: no executed notebook for {', '.join(missing)} in "
                         f"{EXECUTED}: run `make book` first")


def build_single_page(src: Path) -> Path:
    jupyter_book = Path(sys.executable).with_name("jupyter-book")
    result = subprocess.run([str(jupyter_book), "build", str(src), "--builder", "singlehtml",
                             "-W", "--keep-going"], capture_output=True, text=True)
    if result.returncode != 0:
        sys.stderr.write(result.stdout[-4000:] + result.stderr[-4000:])
        raise SystemExit("book_pdf: the single-page build failed (see above)")
    out = src / "_build" / "singlehtml"
    pages = list(out.rglob("*.html"))
    page = max(pages, key=lambda p: p.stat().st_size)  # the book (index.html only redirects)
    # The builder names the page after the root chapter (chapters/intro.html) but writes its
    # links relative to the output folder: the page belongs there.
    book = out / "book.html"
    shutil.copy(page, book)
    return book


def build_stamp() -> str:
    """The stamp the executed first chapter glued (so title page and book agree)."""
    glue_file = EXECUTED / "chapters" / "intro.glue.json"
    if glue_file.is_file():
        glued = json.loads(glue_file.read_text()).get("build_stamp")
        if glued:
            return glued["data"]["text/plain"].strip("'\"")
    sys.path.insert(0, str(ROOT / "src"))
    from squeal.book.buildinfo import build_stamp as stamp  # noqa: PLC0415

    return stamp()


def execution_report_html() -> str | None:
    """The execution report table of the HTML build's how-to-reproduce page."""
    page = HTML_BOOK / "chapters" / "how-to-reproduce.html"
    if not page.is_file():
        return None
    html = page.read_text()
    start = html.find('id="execution-report"')
    start = html.find("<table", start) if start >= 0 else -1
    end = html.find("</table>", start)
    if start < 0 or end < 0:
        return None
    table = html[start:end + len("</table>")]
    # Its links go to the HTML book's pages; the print has no emoji font for the status mark.
    table = re.sub(r"</?a\b[^>]*>", "", table)
    return table.replace("\u2705", "ok").replace("\u274c", "failed")


def destination_pages(pdf: bytes) -> dict[str, int]:
    """Element id -> page number (1-based) of every named destination of the PDF (Chromium
    writes one for each id a link of the page points to: every entry of the contents)."""
    from pypdf import PdfReader

    reader = PdfReader(io.BytesIO(pdf))
    return {str(name).lstrip("/"): reader.get_destination_page_number(dest) + 1
            for name, dest in reader.named_destinations.items()}


def print_pdf(page: Path, target: Path, stamp: str) -> tuple[int, float]:
    """Print the single-page book to ``target``; return (pages, seconds)."""
    import yaml
    from playwright.sync_api import sync_playwright
    from pypdf import PdfReader

    config = yaml.safe_load((ROOT / "_config.yml").read_text())
    title = "Probabilistic prediction of wheel squeal under field humidity variation"
    subtitle = ("An executable reproduction of the paper “Probabilistic Prediction of Wheel "
                "Squeal under Field Humidity Variation”")
    lines = [config.get("author", ""),
             "The field data in this book are a synthetic stand-in, not field data.",
             "Code: MIT licence. Text and figures: CC BY 4.0 (see LICENSE).",
             stamp]
    report = execution_report_html()
    t0 = time.perf_counter()
    with sync_playwright() as playwright, tempfile.TemporaryDirectory() as profile:
        context = playwright.chromium.launch_persistent_context(
            profile, executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS,
            viewport={"width": 1100, "height": 1400})
        context.route("**/*", lambda route, request: route.continue_()
                      if request.url.startswith(LOCAL_SCHEMES)
                      else route.abort("blockedbyclient"))
        tab = context.new_page()
        # One page holding the whole book: on a loaded machine it takes longer than
        # Playwright's default 30 s to load.
        tab.set_default_timeout(LOAD_TIMEOUT_S * 1000)
        tab.goto(page.resolve().as_uri(), wait_until="load")
        tab.wait_for_function(
            "() => !!(window.MathJax && MathJax.startup && MathJax.startup.promise)",
            timeout=MATHJAX_WAIT_S * 1000)
        tab.evaluate("() => MathJax.startup.promise.then(() => true)")
        tab.evaluate("""() => Promise.all(Array.from(document.images).map((img) => img.complete
            ? null : new Promise((r) => { img.onload = r; img.onerror = r; })))""")
        tab.add_style_tag(content=PRINT_CSS)
        if report:
            tab.evaluate("""(html) => {
              const section = document.getElementById('execution-report');
              if (!section) return;
              section.querySelectorAll('table, .pst-scrollable-table-container')
                  .forEach((t) => t.remove());
              const holder = document.createElement('div');
              holder.innerHTML = html;
              section.appendChild(holder);
            }""", report)
        options = {"format": "A4", "print_background": True, "outline": True, "tagged": True,
                   "display_header_footer": True,
                   "header_template": "<span></span>",
                   "footer_template": '<div style="font-size:8pt;width:100%;text-align:center;'
                                      'color:#555"><span class="pageNumber"></span></div>',
                   "margin": {"top": "16mm", "bottom": "18mm", "left": "15mm",
                              "right": "15mm"}}
        # Equations are fitted at the print's text width (the window only lays them out).
        tab.set_viewport_size({"width": round(PRINT_COLUMN_PX), "height": 1400})
        tab.emulate_media(media="print")
        tab.evaluate(FIT_EQUATIONS_JS, MIN_EQUATION_SCALE)
        entries = tab.evaluate(PREPARE_JS, [title, subtitle, lines, {}])
        tab.evaluate(KEEP_WITH_NEXT_JS, KEEP_MAX_PX)
        pages: dict[str, int] = {}
        for _ in range(MAX_PRINTS):
            pdf = tab.pdf(**options)
            found = destination_pages(pdf)
            now = {e["id"]: found.get(e["id"], "") for e in entries}
            if now == pages:
                break  # the numbers printed are the pages the headings are on
            pages = now
            tab.evaluate(PREPARE_JS, [title, subtitle, lines, pages])
        context.close()
    target.parent.mkdir(parents=True, exist_ok=True)
    partial = target.with_suffix(".pdf.partial")
    partial.write_bytes(pdf)
    partial.replace(target)
    return len(PdfReader(io.BytesIO(pdf)).pages), time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT / "book.pdf")
    args = parser.parse_args(argv)
    if not Path(CHROMIUM).is_file():
        print(f"book_pdf: {CHROMIUM} missing: run `make system` (as root) or "
              "`sudo apt-get install -y chromium`", file=sys.stderr)
        return 2
    if not EXECUTED.is_dir():
        print(f"book_pdf: no executed chapters in {EXECUTED}: run `make book` first",
              file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    src = OUT / "src"
    prepare_source(src)
    page = build_single_page(src)
    t_build = time.perf_counter() - t0
    n_pages, t_print = print_pdf(page, args.out, build_stamp())
    print(f"book_pdf: {args.out.relative_to(ROOT) if args.out.is_relative_to(ROOT) else args.out}"
          f", {n_pages} pages; single-page build {t_build:.1f} s, print {t_print:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
