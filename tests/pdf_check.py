"""Check the book's PDF (``make pdf`` -> ``_build/pdf/book.pdf``) the way a reader holds it.

Fails (one line per problem, exit status 1) when

* it has fewer pages than chapters, or no title page with the build stamp, or no contents;
* a figure of the book is missing: every "Figure N.M" caption of the single-page build that
  was printed must be in the PDF's text, and the PDF must hold at least as many images;
* the headline numbers are not in its text as the book prints them: kappa (eq 15) and
  P(squeal per axle pass) at 0 % and 100 % RH, glued by the chapter "The paper at a glance"
  (and equal to the library's ``squeal.models`` from the paper's constants);
* raw TeX reached the page text (``$$``, ``\\(``, ``\\frac``, ``\\begin{``, ...): a formula
  MathJax did not typeset;
* a cross-reference ("Figure 2.1", "eq (14)") is not a link inside the PDF;
* the execution report of the build is missing;
* an entry of the contents has no page number, or not the page its link goes to, or a formula
  of a heading lost in the entry's text ("R 2" for R²);
* a page is blank (no text but its page number, no image, nothing drawn);
* a heading of the contents ends its page: nothing of its section follows it there (the
  heading is split from its text, or across two pages);
* an embedded image prints at less than :data:`MIN_PPI` pixels per inch (its pixels over the
  size it is placed at);
* a display equation is drawn beyond the text column. The print colours display equations
  :data:`EQUATION_RGB` (``_ext/book_pdf.py``; indistinguishable from black) and lets them
  overflow their box instead of clipping them, so their glyphs can be found here.

Usage: ``python tests/pdf_check.py _build/pdf/book.pdf``.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXECUTED = ROOT / "_build" / "jupyter_execute" / "chapters"
SINGLE_PAGE = ROOT / "_build" / "pdf" / "src" / "_build" / "singlehtml"
RAW_TEX = ("$$", "\\(", "\\[", "\\frac", "\\begin{", "\\end{", "\\mathrm", "\\sqrt", "\\mu")
#: Least pixels per inch of an image as printed.
MIN_PPI = 200.0
#: Fill colour of display equations in the print (``_ext/book_pdf.py`` sets it as #010203).
EQUATION_RGB = (1 / 255, 2 / 255, 3 / 255)
#: Text at least this large [pt] is a heading's (body text prints at 12 pt, headings at 14 or more).
HEADING_MIN_PT = 13.5
#: Below this height [pt] from the foot of the page: the page number.
FOOTER_PT = 40.0
# A lone letter followed by a digit in an entry of the contents: a formula's superscript or
# subscript lost in its text ("the real R 2").
LOST_SCRIPT = re.compile(r"(?<![\w.])[^\W\d_] \d")
# (glue name of "The paper at a glance", format the prose uses, what it is)
HEADLINE = (("kappa", ".4f", "kappa (eq 15)"),
            ("p_dry", ".4f", "P(squeal per axle pass) at 0 % RH"),
            ("p_humid", ".4f", "P(squeal per axle pass) at 100 % RH"))


def pdf_text(pdf: Path) -> tuple[list[str], object]:
    from pypdf import PdfReader

    reader = PdfReader(str(pdf))
    return [page.extract_text() or "" for page in reader.pages], reader


def glued(chapter: str, executed: Path = EXECUTED) -> dict:
    data = json.loads((executed / f"{chapter}.glue.json").read_text())
    return {name: output["data"].get("text/plain") for name, output in data.items()}


def figure_captions(single_page: Path) -> list[str]:
    book = single_page / "book.html"
    html = book.read_text() if book.is_file() else ""
    return sorted(set(re.findall(r'class="caption-number">(Figure \d+\.\d+)', html)))


def _is_internal_link(annot) -> bool:
    """A link annotation that jumps inside the document (not to a URL)."""
    if annot.get("/Subtype") != "/Link":
        return False
    action = annot.get("/A")
    return "/Dest" in annot or (action is not None and action.get("/S") == "/GoTo")


@dataclass
class PageLayout:
    """What a page shows: text fragments (x, y, size [pt], text), images (name, pixel width,
    placed width [pt], top [pt]) and filled or stroked shapes (x0, y0, x1, y1 [pt], fill
    colour); y from the foot of the page."""

    texts: list[tuple[float, float, float, str]] = field(default_factory=list)
    images: list[tuple[str, int, float, float]] = field(default_factory=list)
    shapes: list[tuple[float, float, float, float, tuple]] = field(default_factory=list)


def _mult(m, n):
    """The product of two PDF matrices [a b c d e f]: ``m`` applied first, then ``n``."""
    return [m[0] * n[0] + m[1] * n[2], m[0] * n[1] + m[1] * n[3],
            m[2] * n[0] + m[3] * n[2], m[2] * n[1] + m[3] * n[3],
            m[4] * n[0] + m[5] * n[2] + n[4], m[4] * n[1] + m[5] * n[3] + n[5]]


def _point(m, x, y):
    return m[0] * x + m[2] * y + m[4], m[1] * x + m[3] * y + m[5]


_PAINT = {b"f", b"F", b"f*", b"S", b"s", b"B", b"B*", b"b", b"b*"}
_FILL_ONLY = {b"f", b"F", b"f*"}


def _walk(reader, content, resources, ctm, layout: PageLayout) -> None:
    """Images and painted shapes of a content stream (and of the forms it draws)."""
    from pypdf.generic import ContentStream

    stack, points, fill = [], [], (0.0, 0.0, 0.0)
    xobjects = (resources or {}).get("/XObject", {})
    for operands, op in ContentStream(content, reader).operations:
        if op == b"q":
            stack.append((ctm, fill))
        elif op == b"Q" and stack:
            ctm, fill = stack.pop()
        elif op == b"cm":
            ctm = _mult([float(v) for v in operands], ctm)
        elif op == b"rg":
            fill = tuple(float(v) for v in operands)
        elif op == b"g":
            fill = (float(operands[0]),) * 3
        elif op in (b"m", b"l", b"c", b"v", b"y"):
            values = [float(v) for v in operands]
            points += [_point(ctm, values[i], values[i + 1]) for i in range(0, len(values), 2)]
        elif op == b"re":
            x, y, w, h = (float(v) for v in operands)
            points += [_point(ctm, x, y), _point(ctm, x + w, y + h),
                       _point(ctm, x + w, y), _point(ctm, x, y + h)]
        elif op in _PAINT:
            if points and not (op in _FILL_ONLY and fill == (1.0, 1.0, 1.0)):  # not white
                xs, ys = [p[0] for p in points], [p[1] for p in points]
                layout.shapes.append((min(xs), min(ys), max(xs), max(ys), fill))
            points = []
        elif op == b"n":  # a clipping path: nothing drawn
            points = []
        elif op == b"Do" and operands[0] in xobjects:
            xobject = xobjects[operands[0]].get_object()
            if xobject.get("/Subtype") == "/Image":
                corners = [_point(ctm, x, y) for x, y in ((0, 0), (1, 0), (0, 1), (1, 1))]
                layout.images.append((str(operands[0]), int(xobject["/Width"]),
                                      math.hypot(ctm[0], ctm[1]),
                                      max(y for _, y in corners)))
            elif xobject.get("/Subtype") == "/Form":
                matrix = [float(v) for v in xobject.get("/Matrix", [1, 0, 0, 1, 0, 0])]
                _walk(reader, xobject, xobject.get("/Resources", resources),
                      _mult(matrix, ctm), layout)


def page_layout(reader, page) -> PageLayout:
    """The :class:`PageLayout` of one page of ``reader``."""
    layout = PageLayout()

    def visit(text, cm, tm, font, size):
        if text.strip():
            m = _mult(tm, cm)
            layout.texts.append((m[4], m[5], size * math.hypot(m[2], m[3]), text.strip()))

    page.extract_text(visitor_text=visit)
    if page.get_contents() is not None:
        _walk(reader, page.get_contents(), page.get("/Resources"), [1, 0, 0, 1, 0, 0], layout)
    return layout


def _destination_pages(reader) -> dict[str, tuple[int, float]]:
    """Named destination (an element's id, with its slash) -> (page number, top [pt])."""
    return {str(name): (reader.get_destination_page_number(dest) + 1,
                        float(dest.get("/Top") or 0.0))
            for name, dest in reader.named_destinations.items()}


def contents_entries(reader, texts: list[str], layouts: list[PageLayout]) -> list[dict]:
    """The entries of the contents: each link on the contents pages (from the page that says
    "Contents" to the one before the first entry's target), with its text, the page number
    printed after it (None if none) and the page it goes to."""
    start = next((i for i, t in enumerate(texts[:3]) if "Contents" in t), None)
    if start is None:
        return []
    targets = _destination_pages(reader)
    entries = []
    for index in range(start, len(reader.pages)):
        if entries and index + 1 >= entries[0]["target"]:
            break
        for annot in reader.pages[index].get("/Annots") or []:
            annot = annot.get_object()
            dest = annot.get("/Dest")
            if annot.get("/Subtype") != "/Link" or not isinstance(dest, str) \
                    or dest not in targets:
                continue
            x0, y0, x1, y1 = (float(v) for v in annot["/Rect"])
            line = [t for t in layouts[index].texts if y0 - 2 <= t[1] <= y1 + 2]
            words = [t[3] for t in sorted(line) if x0 - 2 <= t[0] <= x1 + 2]
            after = [t[3] for t in sorted(line) if t[0] > x1 + 2]
            number = after[-1] if after and after[-1].isdigit() else None
            entries.append({"text": " ".join(words), "page": int(number) if number else None,
                            "target": targets[dest][0], "top": targets[dest][1],
                            "contents_page": index + 1})
    return entries


def _close(a, b) -> bool:
    return all(abs(x - y) < 2e-3 for x, y in zip(a, b, strict=True))


def layout_problems(reader, texts: list[str]) -> tuple[list[str], dict]:
    """Problems of the page layout (contents, blank pages, headings, images, equations) and
    what was measured."""
    layouts = [page_layout(reader, page) for page in reader.pages]
    width = float(reader.pages[0].mediabox.width)
    body = [t for lay in layouts for t in lay.texts if t[1] > FOOTER_PT]
    left = min((t[0] for t in body), default=0.0)
    column = (left - 1.0, width - left + 1.0)  # the text column, margins alike
    problems, info = [], {}

    entries = contents_entries(reader, texts, layouts)
    info["contents_entries"] = len(entries)
    unnumbered = [e["text"] for e in entries if e["page"] is None]
    wrong = [f"{e['text']!r} says {e['page']}, goes to {e['target']}" for e in entries
             if e["page"] is not None and e["page"] != e["target"]]
    if not entries:
        problems.append("the contents has no entries that link to their pages")
    if unnumbered:
        problems.append(f"{len(unnumbered)} of {len(entries)} entries of the contents have "
                        f"no page number, e.g. {unnumbered[0]!r}")
    if wrong:
        problems.append(f"{len(wrong)} entries of the contents give a wrong page: {wrong[0]}")
    for e in entries:
        if LOST_SCRIPT.search(e["text"]):
            problems.append(f"contents entry {e['text']!r}: a formula's script lost")

    blank = [i + 1 for i, lay in enumerate(layouts)
             if not any(t[1] > FOOTER_PT for t in lay.texts) and not lay.images
             and not any(s[3] > FOOTER_PT for s in lay.shapes)]
    info["blank_pages"] = len(blank)
    if blank:
        problems.append(f"blank pages: {blank}")

    for e in entries:
        page = layouts[e["target"] - 1]
        # The heading's last line on its page: the lowest large text below the target's top
        # (the top of its section) before any body text.
        lines = sorted((t for t in page.texts if FOOTER_PT < t[1] <= e["top"] + 1),
                       key=lambda t: -t[1])
        heading = []
        for t in lines:
            if t[2] < HEADING_MIN_PT:
                if heading:
                    break
                continue
            heading.append(t)
        if not heading:
            continue  # no heading text (a formula), nothing to measure
        foot = min(t[1] for t in heading)
        below = [t for t in page.texts if FOOTER_PT < t[1] < foot - 1]
        if not below and not any(top < foot for _, _, _, top in page.images):
            problems.append(f"heading {e['text']!r} ends page {e['target']}: what follows "
                            "it starts on the next page")

    ppi = [(px / (placed / 72.0), i + 1, name) for i, lay in enumerate(layouts)
           for name, px, placed, _ in lay.images if placed > 0]
    if ppi:
        info["min_ppi"] = round(min(ppi)[0])
    for value, page_no, name in sorted(ppi):
        if value < MIN_PPI:
            problems.append(f"image {name} on page {page_no} prints at {value:.0f} px per "
                            f"inch (< {MIN_PPI:g})")

    maths = [(i + 1, s) for i, lay in enumerate(layouts) for s in lay.shapes
             if _close(s[4], EQUATION_RGB)]
    info["equation_pages"] = len({page_no for page_no, _ in maths})
    beyond = sorted({page_no for page_no, s in maths
                     if s[0] < column[0] or s[2] > column[1]})
    if beyond:
        problems.append(f"display equations wider than the text column on pages {beyond}")
    return problems, info


def check_pdf(pdf: Path, single_page: Path = SINGLE_PAGE, executed: Path = EXECUTED,
              min_pages: int | None = None) -> tuple[list[str], dict]:
    """Problems with the PDF, and what was measured (pages, images, figures).

    ``single_page`` is the single-page HTML build it was printed from, ``executed`` the
    executed chapters (their ``.glue.json``); ``min_pages`` defaults to the number of
    chapters."""
    from squeal import models
    from squeal.paper import paper_value

    problems = []
    if not pdf.is_file():
        return [f"{pdf}: no PDF (run `make pdf`)"], {}
    texts, reader = pdf_text(pdf)
    text = "\n".join(texts)
    flat = re.sub(r"\s+", " ", text)
    n_images = sum(len(page.images) for page in reader.pages)
    if min_pages is None:
        min_pages = len(list((ROOT / "chapters").glob("*.md")))
    info = {"pages": len(texts), "images": n_images}
    if len(texts) < min_pages:
        problems.append(f"{len(texts)} pages, fewer than {min_pages}")
    if not re.search(r"commit \S+, built \d{4}-\d\d-\d\d \d\d:\d\d UTC, squeal", texts[0]):
        problems.append("the title page has no build stamp")
    if not any("Contents" in t for t in texts[:3]):
        problems.append("no table of contents on the first pages")
    captions = figure_captions(single_page)
    info["figures"] = len(captions)
    if not captions:
        problems.append(f"no figure captions found in the single-page build {single_page}")
    for caption in captions:
        if caption not in flat:
            problems.append(f"{caption} is missing from the PDF")
    if n_images < len(captions):
        problems.append(f"{n_images} images in the PDF for {len(captions)} figures")
    values = glued("at-a-glance", executed)
    library = {"kappa": float(models.speed_ratio_kappa(paper_value("mean_speed_kmh"),
                                                       paper_value("sd_speed_kmh"))),
               "p_dry": float(models.squeal_probability_vs_humidity(0.0)),
               "p_humid": float(models.squeal_probability_vs_humidity(100.0))}
    for name, spec, what in HEADLINE:
        value = float(values[name])
        if abs(value - library[name]) > 1e-12 * max(1.0, abs(value)):
            problems.append(f"{what}: glued {value!r} is not the library's {library[name]!r}")
        shown = format(value, spec)
        if shown not in flat:
            problems.append(f"{what} = {shown} is not in the PDF's text")
    if "Execution report" not in flat or "Run Time" not in flat:
        problems.append("no execution report (the how-to-reproduce page's table of runs)")
    for tex in RAW_TEX:
        if tex in text:
            at = text.index(tex)
            problems.append(f"raw TeX {tex!r} in the PDF's text: "
                            f"{text[max(0, at - 40):at + 40]!r}")
    n_links = sum(1 for page in reader.pages for annot in (page.get("/Annots") or [])
                  if _is_internal_link(annot.get_object()))
    info["internal_links"] = n_links
    if n_links < len(captions):
        problems.append(f"only {n_links} links inside the PDF (cross-references lost)")
    more, measured = layout_problems(reader, texts)
    return problems + more, info | measured


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("pdf", type=Path)
    args = parser.parse_args(argv)
    problems, info = check_pdf(args.pdf)
    print("pdf check: " + ", ".join(f"{v} {k}" for k, v in info.items()))
    for problem in problems:
        print(f"  FAIL {problem}")
    print(f"pdf check: {'FAILED' if problems else 'passed'}, {len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
