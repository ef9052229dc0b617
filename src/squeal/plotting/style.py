"""The book's figure conventions: one matplotlib style (``book.mplstyle``) for every figure,
the text-size record each figure carries in its PNG and the legibility rule computed from it,
and the SYNTHETIC mark of figures drawn from the stand-in.

Every drawing function of :mod:`squeal.plotting` draws onto an ``Axes`` it is given (or a new
one, :func:`book_axes`) and returns it.
"""

from __future__ import annotations

import io
import json
from pathlib import Path

import matplotlib.pyplot as plt

STYLE = Path(__file__).parent.parent / "book.mplstyle"


#: The legibility rule of the book: every text of a figure, at the width the figure is shown,
#: renders at least this many CSS pixels high (its font size).
MIN_TEXT_PX = 9.0


#: Width [CSS px] of the article column of a book page in a 1280 px window (sphinx-book-theme,
#: measured by tests/html_check.py): a figure wider than this is scaled down to it.
BOOK_COLUMN_PX = 688.0


#: Key of the PNG text chunk in which :func:`figure_png` records a figure's text sizes.
PNG_TEXT_KEY = "squeal:text"


def use_book_style() -> None:
    """Apply the book's matplotlib style (colour-blind safe palette, white background) and, in
    a notebook, show figures through :func:`figure_png` (so every figure the book shows carries
    its own text sizes, checked by the tests and the browser check)."""
    plt.style.use(STYLE)
    _install_png_formatter()


def _install_png_formatter() -> None:
    try:
        from IPython import get_ipython
    except ImportError:  # pragma: no cover - IPython ships with the notebook stack
        return
    shell = get_ipython()
    if shell is None:
        return
    import matplotlib
    from matplotlib.figure import Figure

    # Load the notebook's backend now: matplotlib_inline sets its own formatter when it loads.
    plt.switch_backend(matplotlib.get_backend())
    shell.display_formatter.formatters["image/png"].for_type(
        Figure, lambda fig: figure_png(fig)[0])


def _drawn_texts(fig):
    """Every non-empty visible text artist of a drawn figure, with its font size [pt]."""
    from matplotlib.text import Text

    texts = []
    for t in fig.findobj(Text):
        if not t.get_visible() or not t.get_text().strip():
            continue
        if any(not parent.get_visible() for parent in (t.axes,) if parent is not None):
            continue
        texts.append((t.get_text().strip().replace("\n", " ")[:40], float(t.get_fontsize())))
    return texts


def figure_png(fig, dpi: float | None = None) -> tuple[bytes, dict]:
    """The figure as the book shows it (PNG, tight bounding box, at ``figure.dpi``), with a
    record of its text sizes stored in the PNG itself (text chunk ``squeal:text``).

    The record holds ``dpi``, ``width_px`` (of the PNG), ``min_font_pt`` and ``smallest_text``
    (the smallest text and its size), ``n_panels`` and ``synthetic`` (every data panel marked by
    :func:`mark_synthetic`). :func:`rendered_text_px` turns it into the CSS pixel height of the
    smallest text at a displayed width.
    """
    import struct
    import zlib

    dpi = float(dpi or fig.dpi)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, bbox_inches="tight",
                facecolor=fig.get_facecolor(), edgecolor=fig.get_edgecolor())
    png = buffer.getvalue()
    texts = _drawn_texts(fig)  # after the draw: tick labels are final
    width_px = struct.unpack(">I", png[16:20])[0]  # IHDR, the first chunk, starts at byte 8
    smallest = min(texts, key=lambda t: t[1]) if texts else ("", float("nan"))
    record = {"dpi": dpi, "width_px": width_px, "min_font_pt": smallest[1],
              "smallest_text": smallest[0],
              "n_panels": sum(1 for ax in fig.axes if ax.has_data()),
              "synthetic": is_marked_synthetic(fig)}
    # A tEXt chunk right after IHDR (8 bytes signature + 25 bytes IHDR chunk).
    data = PNG_TEXT_KEY.encode("latin-1") + b"\0" + json.dumps(
        record, sort_keys=True, ensure_ascii=True).encode("latin-1")
    chunk = (struct.pack(">I", len(data)) + b"tEXt" + data
             + struct.pack(">I", zlib.crc32(b"tEXt" + data)))
    return png[:33] + chunk + png[33:], record


def png_text_record(png: bytes) -> dict | None:
    """The text-size record :func:`figure_png` stored in a PNG, or None if it has none."""
    from PIL import Image

    text = Image.open(io.BytesIO(png)).info.get(PNG_TEXT_KEY)
    return None if text is None else json.loads(text)


def shown_width_px(record: dict, column_px: float = BOOK_COLUMN_PX) -> float:
    """Width [CSS px] at which the book shows a figure: its PNG's own width, or the column's if
    the PNG is wider (``max-width: 100%``)."""
    return min(float(record["width_px"]), column_px)


def legibility_problems(png_outputs, column_px: float = BOOK_COLUMN_PX) -> list[str]:
    """One line per figure (PNG bytes) that breaks the rule: no text-size record, or smallest
    text below :data:`MIN_TEXT_PX` CSS px when shown in a column ``column_px`` wide."""
    problems = []
    for i, png in enumerate(png_outputs):
        record = png_text_record(png)
        if record is None:
            problems.append(f"figure {i + 1}: no text-size record (not drawn through "
                            "squeal.plotting.use_book_style)")
            continue
        px = rendered_text_px(record, shown_width_px(record, column_px))
        if not px >= MIN_TEXT_PX:
            problems.append(f"figure {i + 1}: {record['smallest_text']!r} at {px:.1f} px "
                            f"(< {MIN_TEXT_PX:g}; {record['min_font_pt']:g} pt, PNG "
                            f"{record['width_px']} px wide at {record['dpi']:g} dpi)")
    return problems


def rendered_text_px(record: dict, displayed_width_px: float) -> float:
    """CSS pixel height of a figure's smallest text when its PNG is shown
    ``displayed_width_px`` wide: font size [pt] / 72 [pt/in] * dpi [px/in] * displayed / PNG
    width.

    >>> rendered_text_px({"min_font_pt": 9.0, "dpi": 100.0, "width_px": 1000}, 800.0)
    10.0
    """
    scale = displayed_width_px / record["width_px"]
    return record["min_font_pt"] / 72.0 * record["dpi"] * scale


def book_axes(ax=None):
    if ax is None:
        _, ax = plt.subplots()
    return ax


def signed_text(value: float, digits: int = 2) -> str:
    """A number with a typographic minus sign, as matplotlib writes tick labels."""
    return f"{value:.{digits}f}".replace("-", "\u2212")


#: The word drawn inside every panel whose data come from the synthetic stand-in.
SYNTHETIC_MARK = "SYNTHETIC"


def mark_synthetic(ax, text: str = SYNTHETIC_MARK):
    """Write ``text`` ("SYNTHETIC") across the middle of the panel ``ax``, faint and behind the
    data, and once more in its upper right corner: a figure drawn from the synthetic stand-in
    keeps saying so when it is copied or cropped out of the book.

    Returns the two ``Text`` artists (gid ``"synthetic-mark"``).
    """
    watermark = ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center",
                        rotation=25, fontsize=30, fontweight="bold", color="0.55", alpha=0.18,
                        zorder=0, gid="synthetic-mark")
    corner = ax.text(0.99, 0.99, f"{text} DATA", transform=ax.transAxes, ha="right",
                     va="top", fontsize=9, fontweight="bold", color="#b2182b", zorder=5,
                     gid="synthetic-mark",
                     bbox={"boxstyle": "round,pad=0.2", "fc": "white", "alpha": 0.85, "lw": 0})
    return watermark, corner


def is_marked_synthetic(fig) -> bool:
    """True if every panel of ``fig`` that holds data carries :func:`mark_synthetic`."""
    panels = [ax for ax in fig.axes if ax.has_data()]
    return bool(panels) and all(
        any(t.get_gid() == "synthetic-mark" for t in ax.texts) for ax in panels)
