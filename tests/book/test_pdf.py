"""The PDF check (tests/pdf_check.py) passes on a good PDF and fails on a broken one.

Small PDFs are printed by Chromium from a hand-made page that has, or lacks, what the book's
PDF must have; ``make check-pdf`` runs the same check on the real book's PDF.
"""

from __future__ import annotations

import base64
import json

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402
from html_check import CHROMIUM  # noqa: E402
from pdf_check import check_pdf  # noqa: E402

from squeal import models, plotting  # noqa: E402
from squeal.paper import paper_value  # noqa: E402

KAPPA = float(models.speed_ratio_kappa(paper_value("mean_speed_kmh"),
                                       paper_value("sd_speed_kmh")))
P_DRY, P_HUMID = (float(models.squeal_probability_vs_humidity(h))
                  for h in (0.0, 100.0))


def figure() -> tuple[str, int]:
    """A figure of the book as a data URI, and the width [CSS px] the book shows it at."""
    plotting.use_book_style()
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot([0, 1], [0, 1])
    png, record = plotting.figure_png(fig)
    plt.close(fig)
    return "data:image/png;base64," + base64.b64encode(png).decode(), record["display_width_px"]


def contents(entries=(("1. The chapter", "2"),)) -> str:
    return "<h2>Contents</h2><ol>" + "".join(
        f'<li><a href="#s{i}">{text}</a> <span>{number}</span></li>'
        for i, (text, number) in enumerate(entries)) + "</ol>"


def page(kappa=f"{KAPPA:.4f}", extra="", toc=None, image_width=None, body_extra="") -> str:
    uri, width = figure()
    width = width if image_width is None else image_width
    return f"""<html><body>
<p>commit 0123abcd, built 2026-12-16 15:04 UTC, squeal 0.1.0</p>
{contents() if toc is None else toc}
<h2 id="s0" style="break-before: page">1. The chapter</h2>
<p>The speed ratio is {kappa}; P is {P_DRY:.4f} in dry air and
{P_HUMID:.4f} at saturation, see <a href="#fig">Figure 1.1</a>. {extra}</p>
<h2>Execution report</h2><table><tr><th>Run Time (s)</th></tr><tr><td>1.0</td></tr></table>
<figure id="fig"><img src="{uri}"{f' width="{width}"' if width else ''}>
<figcaption>Figure 1.1 A line.</figcaption></figure>
{body_extra}
</body></html>"""


@pytest.fixture
def make_pdf(tmp_path):
    from playwright.sync_api import sync_playwright

    (tmp_path / "executed").mkdir()
    (tmp_path / "single").mkdir()
    glue = {name: {"data": {"text/plain": repr(value)}}
            for name, value in (("kappa", KAPPA), ("p_dry", P_DRY), ("p_humid", P_HUMID))}
    (tmp_path / "executed" / "at-a-glance.glue.json").write_text(json.dumps(glue))
    (tmp_path / "single" / "book.html").write_text(
        '<span class="caption-number">Figure 1.1 </span>')

    def make(html: str):
        pdf = tmp_path / "book.pdf"
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=CHROMIUM,
                                                 args=["--no-sandbox", "--headless"])
            tab = browser.new_page()
            tab.set_content(html)
            pdf.write_bytes(tab.pdf(format="A4"))
            browser.close()
        return check_pdf(pdf, tmp_path / "single", tmp_path / "executed", min_pages=2)

    return make


def test_good_pdf_passes(make_pdf):
    problems, info = make_pdf(page())
    assert problems == []
    assert info == {"pages": 2, "images": 1, "figures": 1, "internal_links": 2,
                    "contents_entries": 1, "blank_pages": 0, "min_ppi": 209,
                    "equation_pages": 0}


def test_fails_on_a_missing_headline_number_and_raw_tex(make_pdf):
    problems, _ = make_pdf(page(kappa="1.84", extra="$$\\frac{1}{2}$$"))
    assert f"kappa (eq 15) = {KAPPA:.4f} is not in the PDF's text" in problems
    assert any(p.startswith("raw TeX '$$'") for p in problems)
    assert any(p.startswith("raw TeX '\\\\frac'") for p in problems)


def test_fails_on_a_missing_figure_and_lost_links(make_pdf):
    html = page(toc="<h2>Contents</h2>").replace('<a href="#fig">Figure 1.1</a>', "").replace(
        "<figcaption>Figure 1.1 A line.</figcaption>", "")
    problems, _ = make_pdf(html.replace("<img", "<span").replace('src="data', 'title="x'))
    assert "Figure 1.1 is missing from the PDF" in problems
    assert "0 images in the PDF for 1 figures" in problems
    assert "only 0 links inside the PDF (cross-references lost)" in problems


def test_fails_without_a_build_stamp_or_execution_report(make_pdf):
    problems, _ = make_pdf(page().replace("commit 0123abcd", "commit").replace("Run Time", ""))
    assert "the title page has no build stamp" in problems
    assert "no execution report (the how-to-reproduce page's table of runs)" in problems


def test_fails_on_a_figure_printed_at_its_pixel_size(make_pdf):
    """Shown one PNG pixel per CSS px (1/96 in), a figure prints at 96 px per inch."""
    problems, info = make_pdf(page(image_width=0))
    assert info["min_ppi"] == 96
    assert any(p.startswith("image ") and "prints at 96 px per inch (< 200)" in p
               for p in problems), problems


def test_fails_on_contents_without_page_numbers_or_with_wrong_ones(make_pdf):
    problems, _ = make_pdf(page(toc=contents((("1. The chapter", ""),))))
    assert "1 of 1 entries of the contents have no page number, e.g. '1. The chapter'" \
        in problems
    problems, _ = make_pdf(page(toc=contents((("1. The chapter", "7"),))))
    assert "1 entries of the contents give a wrong page: '1. The chapter' says 7, goes to 2" \
        in problems


def test_fails_on_a_formula_lost_in_the_contents(make_pdf):
    html = page(toc=contents((("1. The real R 2", "2"),))).replace(
        '<h2 id="s0" style="break-before: page">1. The chapter',
        '<h2 id="s0" style="break-before: page">1. The real R 2')
    problems, _ = make_pdf(html)
    assert problems == ["contents entry '1. The real R 2': a formula's script lost"]
    good = html.replace("R 2", "R\u00b2")
    assert make_pdf(good)[0] == []


def test_fails_on_a_blank_page(make_pdf):
    blank = "<div style='break-before: page'></div><p style='break-before: page'>after</p>"
    problems, info = make_pdf(page(body_extra=blank))
    assert info["pages"] == 4 and "blank pages: [3]" in problems


def test_fails_on_a_heading_at_the_foot_of_its_page(make_pdf):
    toc = contents((("1. The chapter", "2"), ("1.1. A section", "3")))
    stranded = ("<div style='break-before: page; height: 220mm'></div>"
                "<h3 id='s1'>1.1. A section</h3>"
                "<p style='break-before: page'>Its text, alone on the next page.</p>")
    problems, _ = make_pdf(page(toc=toc, body_extra=stranded))
    assert problems == [
        "heading '1.1. A section' ends page 3: what follows it starts on the next page"]


def test_fails_on_a_display_equation_wider_than_the_text(make_pdf):
    """An equation as the print colours it (#010203), 900 px wide in a column of about 700."""
    wide = ("<div style='color: #010203'><svg width='900' height='20'>"
            "<rect width='900' height='20' fill='currentColor'/></svg></div>")
    problems, info = make_pdf(page(body_extra=wide))
    assert info["equation_pages"] == 1
    assert "display equations wider than the text column on pages [2]" in problems
    narrow = wide.replace("900", "300")
    assert make_pdf(page(body_extra=narrow))[0] == []
