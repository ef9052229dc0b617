"""The figure rules of the book: the text record every figure carries, the legibility rule
computed from it, the resolution a figure is rendered at and the size it is shown at, one
panel-letter style, no offset or exponent on an axis, and the SYNTHETIC mark of figures drawn
from the stand-in."""

from __future__ import annotations

import re

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from chapter_runner import FIGURE_SOURCES, synthetic_mark_problems  # noqa: E402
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
    assert record["dpi"] == plt.rcParams["savefig.dpi"]
    assert record["display_dpi"] == plt.rcParams["figure.dpi"]
    assert plotting.figure_png(one_panel(7.0))[0] == png  # deterministic


def test_png_is_sharper_than_shown_and_shown_at_the_figure_dpi():
    """Rendered at 240 px per inch (more than 200 when printed at its shown size, 1 CSS px =
    1/96 in), shown at 110 CSS px per inch: the displayed size and text px are those of a PNG
    at figure.dpi."""
    png, record = plotting.figure_png(one_panel(10.0, figsize=(6.0, 4.0)))
    assert record["dpi"] >= 200.0 * record["display_dpi"] / 96.0
    assert record["display_width_px"] == pytest.approx(
        record["width_px"] * record["display_dpi"] / record["dpi"], abs=0.5)
    low_png, low = plotting.figure_png(one_panel(10.0, figsize=(6.0, 4.0)),
                                       dpi=plt.rcParams["figure.dpi"])
    assert abs(record["display_width_px"] - low["width_px"]) <= 1  # same size on the page
    shown = plotting.rendered_text_px(record, plotting.shown_width_px(record))
    assert shown == pytest.approx(10.0 / 72 * record["display_dpi"], rel=0.01)
    assert Image.open(__import__("io").BytesIO(png)).size[0] > 2 * low["width_px"]


def test_notebook_figure_carries_its_display_width():
    """In a notebook the PNG's output metadata holds the width to show it at (myst-nb and the
    report write it as the image's width)."""
    from IPython.core.formatters import format_display_data
    from IPython.core.interactiveshell import InteractiveShell

    InteractiveShell.instance()
    try:
        plotting.use_book_style()
        fig = one_panel(10.0)
        data, metadata = format_display_data(fig)
        png = data["image/png"]  # bytes here; base64 once the kernel sends it
        record = plotting.png_text_record(png)
        assert metadata["image/png"] == {"width": record["display_width_px"]}
    finally:
        InteractiveShell.clear_instance()


def test_rendered_size_scales_with_the_width_shown():
    _, record = plotting.figure_png(one_panel(10.0, figsize=(12.0, 4.0)))
    assert record["display_width_px"] > plotting.BOOK_COLUMN_PX  # so the book scales it down
    full = plotting.rendered_text_px(record, record["display_width_px"])
    assert full == pytest.approx(10.0 / 72 * record["display_dpi"], rel=0.01)
    shown = plotting.rendered_text_px(record, plotting.shown_width_px(record))
    assert shown == pytest.approx(full * plotting.BOOK_COLUMN_PX / record["display_width_px"])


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
    assert ">0.01235<" in html and ">\u22122.5 \u00d7 10\u207b\u2075<" in html  # 4 digits, no E
    assert ">3<" in html  # integers as they are
    assert 'class="row_heading' not in html  # no index column
    assert ">reference<" in html and ">long reference<" in html  # the index as a column
    fixed = plotting.book_table(frame, decimals=3, rename={"n_days": "days"}).to_html()
    assert ">0.012<" in fixed and ">\u22120.000<" in fixed and ">days<" in fixed
    assert html == plotting.book_table(frame, index=True).to_html()  # same ids every build


@pytest.mark.parametrize("value", [2.5e-5, -3.1e-9, 9.99996e-5, 1e-4, 0.5, 9999.7, 123456.7,
                                   -2.2e11, 0.0, 1.0])
@pytest.mark.parametrize("digits", [1, 2, 4, 6])
def test_table_numbers_are_never_in_e_notation(value, digits):
    text = plotting.table_number(value, digits)
    assert not re.search(r"\d[eE][+\-\u2212]?\d", text), text
    if abs(value) >= 1e-4:  # plain digits: the rounded value reads back
        shown = float(text.replace("\u2212", "-").replace(",", ""))
        assert shown == pytest.approx(value, rel=10.0 ** (1 - digits), abs=0.5)


def test_panels_get_one_letter_style_in_reading_order():
    fig, axes = plt.subplots(2, 2)
    for ax in axes.flat:
        ax.plot([0, 1], [0, 1])
    axes[0, 0].set_title("centred title")
    fig.colorbar(axes[1, 1].pcolormesh(np.ones((2, 2))), ax=axes[1, 1])  # not a panel
    axes[0, 1].twinx().plot([0, 1], [1, 0])  # drawn over (b): the same panel
    _, record = plotting.figure_png(fig)
    assert record["panel_letters"] == ["a", "b", "c", "d"]
    letters = [t for ax in fig.axes for t in ax.texts if t.get_gid() == plotting.PANEL_LETTER_GID]
    assert [t.get_text() for t in letters] == ["(a)", "(b)", "(c)", "(d)"]
    assert all(t.get_fontweight() == "bold" for t in letters)
    fig.canvas.draw()
    for ax, text in zip(axes.flat, letters, strict=True):  # at the panel's top left corner
        box, frame = text.get_window_extent(), ax.get_window_extent()
        assert box.x1 <= frame.x0 + 1 and frame.y1 < box.y0 < frame.y1 + 20
    assert plotting.figure_rule_problems(record) == []


def test_a_single_panel_is_not_lettered_and_explicit_letters_are_kept():
    _, record = plotting.figure_png(one_panel(10.0))
    assert record["panel_letters"] == []
    fig, (ax_a, ax_b, ax_c) = plt.subplots(1, 3)
    for ax in (ax_a, ax_b, ax_c):
        ax.plot([0, 1], [0, 1])
    plotting.label_panels([ax_a, ax_c])  # a figure whose caption names two of three panels
    assert plotting.figure_png(fig)[1]["panel_letters"] == ["a", "b"]


def test_hand_made_letters_and_axis_exponents_break_the_rules():
    fig, ax = plt.subplots()
    ax.plot([0, 1], [1e7, 1.1e7])  # ticks 1.00 ... 1.10 and "1e7" above the axis
    ax.set_title("a) a hand-made letter")
    ax.annotate("region b, full sliding", (0.5, 1.05e7))  # a region named b: not a letter
    png, record = plotting.figure_png(fig)
    assert record["stray_letters"] == ["a) a hand-made letter"]
    assert record["offset_texts"] == ["1e7"]
    problems = plotting.figure_rule_problems(record)
    assert len(problems) == 2 and "hand-made panel letter" in problems[0]
    assert "'1e7' on an axis" in problems[1]
    fig, ax = plt.subplots()
    ax.plot([0, 1], [30000.0, 30010.0])  # the style has no offset ("+3e4")
    assert plotting.figure_png(fig)[1]["offset_texts"] == []
    good, _ = plotting.figure_png(one_panel(10.0))
    assert plotting.figure_problems([good]) == []
    assert plotting.figure_problems([good, png]) == [f"figure 2: {p}" for p in problems]


def test_histogram_of_x_draws_kilonewton_seconds_without_exponent():
    x = np.random.default_rng(1).normal(-32_000.0, 1_500.0, 20_000)  # N s/m
    ax = plotting.plot_histogram_with_normal(x)
    _, record = plotting.figure_png(ax.figure)
    assert record["offset_texts"] == []
    assert "[kN s/m]" in ax.get_xlabel()
    assert -40 < ax.get_xlim()[0] < ax.get_xlim()[1] < -20


def test_each_glued_panel_is_marked_synthetic_exactly_when_drawn_from_the_stand_in():
    assert all(s in ("synthetic", "other") for v in FIGURE_SOURCES.values()
               for s in ((v,) if isinstance(v, str) else v))
    fig, (ax_a, ax_b) = plt.subplots(1, 2)
    plotting.plot_squeal_events_vs_humidity(days_table(), ax=ax_a, synthetic=True)
    ax_b.plot([0, 1], [0, 1])
    mixed = plotting.figure_png(fig)[1]
    assert mixed["marked_panels"] == [True, False] and mixed["synthetic"] is False
    one = {"marked_panels": [True]}
    sources = {"fig_a": "synthetic", "fig_b": "other", "fig_mixed": ("synthetic", "other")}
    assert synthetic_mark_problems({"fig_a": one, "fig_mixed": mixed}, sources) == []
    problems = synthetic_mark_problems(
        {"fig_a": {"marked_panels": [False]}, "fig_b": one, "fig_new": one,
         "fig_mixed": {"marked_panels": [True, True]}}, sources)
    assert problems == [
        "fig_a: the panel is drawn from the synthetic stand-in, but has no SYNTHETIC mark "
        "(squeal.plotting.mark_synthetic)",
        "fig_b: the panel is not drawn from the stand-in, but is marked SYNTHETIC",
        "fig_mixed: panel b is not drawn from the stand-in, but is marked SYNTHETIC",
        "fig_new: a new figure: say what its panels are drawn from in FIGURE_SOURCES of "
        "tests/chapter_runner.py"]


def test_calibration_of_stand_in_days_is_marked():
    table = pd.DataFrame({"p_predicted": [0.03, 0.05], "p_observed": [0.031, 0.049],
                          "ci_lo": [0.02, 0.04], "ci_hi": [0.04, 0.06]})
    assert plotting.is_marked_synthetic(plotting.plot_calibration(table, synthetic=True).figure)
    assert not plotting.is_marked_synthetic(plotting.plot_calibration(table).figure)
