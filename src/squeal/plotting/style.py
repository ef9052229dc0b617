"""The book's figure conventions: one matplotlib style (``book.mplstyle``) for every figure,
the text-size record each figure carries in its PNG and the rules checked on it (legible text,
one panel-letter style, no offset or exponent text on an axis), the panel letters, and the
SYNTHETIC mark of figures drawn from the stand-in.

A figure is rendered at ``savefig.dpi`` (240 px per inch) and shown at ``figure.dpi`` (110 CSS
px per inch): sharp on a high-density screen and at more than 200 px per inch in the printed
book, at the same displayed size as a PNG of ``figure.dpi``.

Every drawing function of :mod:`squeal.plotting` draws onto an ``Axes`` it is given (or a new
one, :func:`book_axes`) and returns it.
"""

from __future__ import annotations

import io
import json
import re
import string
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
    shell.display_formatter.formatters["image/png"].for_type(Figure, _png_and_metadata)


def _png_and_metadata(fig):
    """The notebook's PNG of ``fig`` and the width [CSS px] to show it at (the page's
    ``<img width>``: myst-nb reads it from the output's metadata)."""
    png, record = figure_png(fig)
    return png, {"width": record["display_width_px"]}


def render_dpi(fig) -> float:
    """Pixels per inch of a figure's PNG: ``savefig.dpi`` of the style (``figure`` means the
    figure's own dpi)."""
    dpi = plt.rcParams["savefig.dpi"]
    return float(fig.dpi if dpi == "figure" else dpi)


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
    """The figure as the book shows it (PNG, tight bounding box, rendered at ``dpi``, default
    :func:`render_dpi`), with a record of its texts stored in the PNG itself (text chunk
    ``squeal:text``).

    A figure of two or more panels without panel letters gets them here, in the order of its
    axes (:func:`label_panels`).

    The record holds ``dpi`` (the PNG's pixels per inch), ``width_px`` (of the PNG),
    ``display_dpi`` (``fig.dpi``: CSS px per inch at which the book shows it) and
    ``display_width_px`` (its width so shown), ``min_font_pt`` and ``smallest_text`` (the
    smallest text and its size), ``n_panels``, ``synthetic`` (every data panel marked by
    :func:`mark_synthetic`), ``marked_panels`` (for each of :func:`panels`, whether it is
    marked), ``panel_letters`` (drawn by :func:`panel_label`),
    ``stray_letters`` (other texts that start like a panel letter, "a)" or "(b) ...") and
    ``offset_texts`` (offset or exponent texts of an axis, "1e5"). :func:`rendered_text_px`
    turns it into the CSS pixel height of the smallest text at a displayed width;
    :func:`figure_rule_problems` reads the rest.
    """
    import struct
    import zlib

    if len(panels(fig)) >= 2 and not _panel_letters(fig):
        label_panels(panels(fig))
    dpi = float(dpi or render_dpi(fig))
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, bbox_inches="tight",
                facecolor=fig.get_facecolor(), edgecolor=fig.get_edgecolor())
    png = buffer.getvalue()
    texts = _drawn_texts(fig)  # after the draw: tick labels are final
    width_px = struct.unpack(">I", png[16:20])[0]  # IHDR, the first chunk, starts at byte 8
    smallest = min(texts, key=lambda t: t[1]) if texts else ("", float("nan"))
    record = {"dpi": dpi, "width_px": width_px, "display_dpi": float(fig.dpi),
              "display_width_px": round(width_px * float(fig.dpi) / dpi),
              "min_font_pt": smallest[1], "smallest_text": smallest[0],
              "n_panels": sum(1 for ax in fig.axes if ax.has_data()),
              "synthetic": is_marked_synthetic(fig), "marked_panels": marked_panels(fig),
              "panel_letters": _panel_letters(fig), "stray_letters": _stray_letters(fig),
              "offset_texts": _offset_texts(fig)}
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
    """Width [CSS px] at which the book shows a figure: its display width (the PNG's width at
    ``figure.dpi``), or the column's if that is wider (``max-width: 100%``)."""
    return min(float(record.get("display_width_px", record["width_px"])), column_px)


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


def figure_rule_problems(record: dict) -> list[str]:
    """What breaks the book's figure rules besides legibility, from a figure's record: texts
    that letter a panel by hand instead of :func:`panel_label` (one style: bold "(a)" at the top
    left), panel letters out of order, and offset or exponent texts on an axis (put the unit's
    scale into the axis label instead)."""
    problems = [f"hand-made panel letter {text!r} (use squeal.plotting.panel_label)"
                for text in record.get("stray_letters", [])]
    letters = record.get("panel_letters", [])
    if letters != sorted(letters) or len(set(letters)) != len(letters):
        problems.append(f"panel letters {letters} out of order")
    problems += [f"offset or exponent {text!r} on an axis (scale the unit in the label)"
                 for text in record.get("offset_texts", [])]
    return problems


def figure_problems(png_outputs, column_px: float = BOOK_COLUMN_PX) -> list[str]:
    """:func:`legibility_problems` and then :func:`figure_rule_problems` of every figure, one
    line per problem."""
    problems = legibility_problems(png_outputs, column_px)
    for i, png in enumerate(png_outputs):
        record = png_text_record(png)
        if record is not None:
            problems += [f"figure {i + 1}: {p}" for p in figure_rule_problems(record)]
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


def panels(fig) -> list:
    """The panels of ``fig``: its visible axes that hold data, colorbars left out, and of axes
    drawn over one another (``twinx``) the first."""
    found, places = [], set()
    for ax in fig.axes:
        if not ax.get_visible() or not ax.has_data() or ax.get_label() == "<colorbar>":
            continue
        place = _place(ax)
        if place not in places:
            places.add(place)
            found.append(ax)
    return found


def _place(ax) -> tuple:
    return tuple(round(float(v), 4) for v in ax.get_position().bounds)


def marked_panels(fig) -> list[bool]:
    """For each of :func:`panels` of ``fig``, whether it carries :func:`mark_synthetic` (on the
    panel or on an axes drawn over it)."""
    marked = {_place(ax) for ax in fig.axes
              if any(t.get_gid() == "synthetic-mark" for t in ax.texts)}
    return [_place(ax) in marked for ax in panels(fig)]


def is_marked_synthetic(fig) -> bool:
    """True if every panel of ``fig`` that holds data carries :func:`mark_synthetic` (on the
    panel or on an axes drawn over it)."""
    marks = marked_panels(fig)
    return bool(marks) and all(marks)


#: gid of the text :func:`panel_label` draws.
PANEL_LETTER_GID = "panel-letter"

# Starts like a letter naming a panel: "a)", "(b)", "c) ..." (not "(16)" or "a.u.").
_LETTER_START = re.compile(r"^\(?[a-hA-H]\)(\s|$)")


def panel_label(ax, letter: str):
    """Letter the panel ``ax`` the book's one way: "(a)" in bold, at the height of the panel's
    title, just left of its top left corner -- or of its centred title, if that is wider than
    the panel (so no title is overdrawn).

    Returns the ``Text`` artist (gid ``"panel-letter"``)."""
    from matplotlib.transforms import Bbox

    def corner(renderer):
        box = ax.get_window_extent(renderer)
        left = box.x0
        if ax.title.get_visible() and ax.title.get_text().strip():
            left = min(left, ax.title.get_window_extent(renderer).x0)
        return Bbox.from_bounds(left, box.y1, 1.0, 1.0)

    return ax.annotate(f"({letter})", xy=(0.0, 0.0), xycoords=corner,
                       xytext=(-3.0, plt.rcParams["axes.titlepad"]),
                       textcoords="offset points", ha="right", va="baseline",
                       fontsize=plt.rcParams["axes.titlesize"], fontweight="bold",
                       annotation_clip=False, gid=PANEL_LETTER_GID)


def label_panels(axes, letters: str = string.ascii_lowercase) -> list:
    """:func:`panel_label` on each of ``axes`` (an Axes, a sequence or an array of them, in
    reading order) with the letters a, b, c, ...; returns the texts."""
    import numpy as np

    flat = [ax for ax in np.ravel(np.asarray(axes, dtype=object)) if ax is not None]
    if len(flat) > len(letters):
        raise ValueError(f"{len(flat)} panels, only {len(letters)} letters")
    return [panel_label(ax, letter) for ax, letter in zip(flat, letters, strict=False)]


def _figure_texts(fig):
    from matplotlib.text import Text

    return [t for t in fig.findobj(Text) if t.get_visible() and t.get_text().strip()]


def _panel_letters(fig) -> list[str]:
    """The letters :func:`panel_label` drew on ``fig``, in the order of its panels."""
    letters = []
    for ax in fig.axes:
        letters += [t.get_text().strip("()") for t in ax.texts
                    if t.get_gid() == PANEL_LETTER_GID and t.get_visible()]
    return letters


def _stray_letters(fig) -> list[str]:
    """Texts of ``fig`` (titles, labels, annotations) that start like a panel letter but are
    not :func:`panel_label`'s."""
    return sorted({t.get_text().strip()[:40] for t in _figure_texts(fig)
                   if t.get_gid() != PANEL_LETTER_GID
                   and _LETTER_START.match(t.get_text().strip())})


def _offset_texts(fig) -> list[str]:
    """The visible offset or exponent texts ("1e5", "+3.2e4") of every axis of a drawn
    figure."""
    found = []
    for ax in fig.axes:
        for child in [ax, *ax.child_axes]:
            for axis in (child.xaxis, child.yaxis):
                text = axis.get_offset_text()
                if axis.get_visible() and text.get_visible() and text.get_text().strip():
                    found.append(text.get_text().strip())
    return found
