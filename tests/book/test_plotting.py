"""The figure rules of the book: the text-size record every figure carries, the legibility rule
computed from it, and the SYNTHETIC mark of figures drawn from the stand-in."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from PIL import Image  # noqa: E402

from squeal import plotting  # noqa: E402


@pytest.fixture(autouse=True)
def book_style():
    plotting.use_book_style()
    yield
    plt.close("all")


def one_panel(fontsize: float, figsize=(6.4, 4.0)):
    fig, ax = plt.subplots(figsize=figsize)
    ax.plot([0, 1], [0, 1])
    ax.set_title("title", fontsize=fontsize)
    return fig


def test_record_is_stored_in_the_png_and_matches_the_image():
    png, record = plotting.figure_png(one_panel(7.0))
    assert plotting.png_text_record(png) == record
    image = Image.open(__import__("io").BytesIO(png))
    image.load()  # the added chunk keeps the PNG valid
    assert record["width_px"] == image.size[0]
    assert record["min_font_pt"] == 7.0 and record["smallest_text"] == "title"
    assert record["dpi"] == plt.rcParams["figure.dpi"]
    assert plotting.figure_png(one_panel(7.0))[0] == png  # deterministic


def test_rendered_size_scales_with_the_width_shown():
    _, record = plotting.figure_png(one_panel(10.0, figsize=(12.0, 4.0)))
    assert record["width_px"] > plotting.BOOK_COLUMN_PX  # so the book scales it down
    full = plotting.rendered_text_px(record, record["width_px"])
    assert full == pytest.approx(10.0 / 72 * record["dpi"])
    shown = plotting.rendered_text_px(record, plotting.shown_width_px(record))
    assert shown == pytest.approx(full * plotting.BOOK_COLUMN_PX / record["width_px"])


def test_rule_fails_small_text_in_a_wide_figure_and_passes_the_book_default():
    wide_small, _ = plotting.figure_png(one_panel(7.0, figsize=(12.0, 4.0)))
    default, _ = plotting.figure_png(one_panel(plt.rcParams["font.size"]))
    problems = plotting.legibility_problems([default, wide_small])
    assert len(problems) == 1 and problems[0].startswith("figure 2: 'title' at ")
    buffer = __import__("io").BytesIO()
    one_panel(10.0).savefig(buffer, format="png")  # drawn outside the book's formatter
    assert "no text-size record" in plotting.legibility_problems([buffer.getvalue()])[0]


def test_invisible_and_empty_texts_do_not_count():
    fig = one_panel(10.0)
    fig.axes[0].text(0.5, 0.5, "hidden", fontsize=4, visible=False)
    fig.axes[0].text(0.5, 0.5, "   ", fontsize=4)
    assert plotting.figure_png(fig)[1]["min_font_pt"] == 10.0


def days_table(n=60):
    rng = np.random.default_rng(0)
    return pd.DataFrame({"date": pd.date_range("2020-01-01", periods=n),
                         "rh_percent": rng.uniform(20, 90, n),
                         "n_squeal": rng.integers(0, 50, n)})


def test_stand_in_figures_carry_the_synthetic_mark_in_every_panel():
    days = days_table()
    fig, (ax_rh, ax_sq, ax_sc) = plt.subplots(3, 1)
    plotting.plot_humidity_and_squeal_over_time(days, axes=(ax_rh, ax_sq), synthetic=True)
    plotting.plot_squeal_events_vs_humidity(days, ax=ax_sc, synthetic=True)
    assert plotting.is_marked_synthetic(fig)
    assert plotting.figure_png(fig)[1]["synthetic"] is True
    words = {t.get_text() for ax in fig.axes for t in ax.texts}
    assert "SYNTHETIC" in words and "SYNTHETIC DATA" in words


def test_figures_of_other_data_are_not_marked():
    days = days_table()
    fig, axes = plt.subplots(2, 1)
    plotting.plot_humidity_and_squeal_over_time(days, axes=axes)
    assert not plotting.is_marked_synthetic(fig)
    fig, (ax_a, ax_b) = plt.subplots(1, 2)
    plotting.plot_squeal_events_vs_humidity(days, ax=ax_a, synthetic=True)
    plotting.plot_squeal_events_vs_humidity(days, ax=ax_b)
    assert not plotting.is_marked_synthetic(fig)  # one data panel unmarked


def test_book_table_is_narrow_headers_wrap_numbers_rounded_no_row_numbers():
    frame = pd.concat({"long reference": pd.DataFrame({"standard_error": [0.0123456, -2.5e-5],
                                                       "n_days": [3, 4]})},
                      names=["reference", None])
    html = plotting.book_table(frame, index=True).to_html()
    assert "standard error" in html and "standard_error" not in html
    assert ">0.01235<" in html and ">\u22122.5e\u221205<" in html  # 4 significant digits
    assert ">3<" in html  # integers as they are
    assert 'class="row_heading' not in html  # no index column
    assert ">reference<" in html and ">long reference<" in html  # the index as a column
    fixed = plotting.book_table(frame, decimals=3, rename={"n_days": "days"}).to_html()
    assert ">0.012<" in fixed and ">\u22120.000<" in fixed and ">days<" in fixed
    assert html == plotting.book_table(frame, index=True).to_html()  # same ids every build
