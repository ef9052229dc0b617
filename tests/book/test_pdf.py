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


def png_uri() -> str:
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot([0, 1], [0, 1])
    png, _ = plotting.figure_png(fig)
    plt.close(fig)
    return "data:image/png;base64," + base64.b64encode(png).decode()


def page(kappa=f"{KAPPA:.4f}", extra="") -> str:
    return f"""<html><body>
<p>commit 0123abcd, built 2026-12-16 15:04 UTC, squeal 0.1.0</p>
<h2>Contents</h2><p><a href="#fig">Figure 1.1</a></p>
<p style="break-before: page">The speed ratio is {kappa}; P is {P_DRY:.4f} in dry air and
{P_HUMID:.4f} at saturation. {extra}</p>
<h2>Execution report</h2><table><tr><th>Run Time (s)</th></tr><tr><td>1.0</td></tr></table>
<figure id="fig"><img src="{png_uri()}"><figcaption>Figure 1.1 A line.</figcaption></figure>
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
    assert info == {"pages": 2, "images": 1, "figures": 1, "internal_links": 1}


def test_fails_on_a_missing_headline_number_and_raw_tex(make_pdf):
    problems, _ = make_pdf(page(kappa="1.84", extra="$$\\frac{1}{2}$$"))
    assert f"kappa (eq 15) = {KAPPA:.4f} is not in the PDF's text" in problems
    assert any(p.startswith("raw TeX '$$'") for p in problems)
    assert any(p.startswith("raw TeX '\\\\frac'") for p in problems)


def test_fails_on_a_missing_figure_and_lost_links(make_pdf):
    html = page().replace('<a href="#fig">Figure 1.1</a>', "").replace(
        "<figcaption>Figure 1.1 A line.</figcaption>", "")
    problems, _ = make_pdf(html.replace("<img", "<span").replace('src="data', 'title="x'))
    assert "Figure 1.1 is missing from the PDF" in problems
    assert "0 images in the PDF for 1 figures" in problems
    assert "only 0 links inside the PDF (cross-references lost)" in problems


def test_fails_without_a_build_stamp_or_execution_report(make_pdf):
    problems, _ = make_pdf(page().replace("commit 0123abcd", "commit").replace("Run Time", ""))
    assert "the title page has no build stamp" in problems
    assert "no execution report (the how-to-reproduce page's table of runs)" in problems
