"""The browser check (tests/html_check.py) passes on a good book and fails on a broken one.

A three-page book is built once with the project's own ``_config.yml``, ``_ext/`` and
``references.bib`` (so offline MathJax, the paper's equation numbers and the bibliography are the
real ones); each test then breaks a copy of its HTML the way a real book can break -- a figure
file deleted, MathJax pointed back at a CDN, a dead link, a script error, raw TeX -- and asserts
that the check reports exactly that. ``make check-html`` runs the same check on the real book.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402
from html_check import check_book  # noqa: E402

from squeal import plotting  # noqa: E402
from squeal.cache import filelock  # noqa: E402
from squeal.paths import ROOT  # noqa: E402

JB = Path(sys.executable).with_name("jupyter-book")
CDN_MATHJAX = "https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-svg.js"

PAGES = {
    "index.md": """# A small book

```{figure} start.png
A start.
```

Squeal goes back to {cite:t}`rudd1976`. The model is in {ref}`sec-model`; its friction law is
eq {eq}`eq-14` and its figure is {numref}`fig-line`.
""",
    "model.md": """(sec-model)=
# The model

Friction falls with humidity $H$,

$$
\\mu(H) = -0.0022\\,H + 0.6 ,
$$ (eq-14)

and the book's own ratio is

$$
\\kappa = \\frac{\\langle V \\rangle}{\\sqrt 2\\,\\sigma_V} .
$$ (eq-kappa)

```{figure} line.png
:name: fig-line

A straight line.
```
""",
    "refs.md": "# References\n\n```{bibliography}\n```\n",
}


@pytest.fixture(scope="session")
def mini_book(tmp_path_factory) -> Path:
    """Build the small book once per test run; return its ``_build/html``.

    Under pytest-xdist the workers share it: it is built in the run's temporary folder (the one
    above each worker's own), by the first worker that asks, under a lock; the others wait for
    the lock and use it. A build that failed leaves no ``.built`` mark and is redone."""
    shared = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        shared = shared.parent
    src = shared / "mini_book"
    with filelock.entry_lock(shared / ".mini_book.lock"):
        if not (src / ".built").is_file():
            shutil.rmtree(src, ignore_errors=True)
            _build_mini_book(src)
            (src / ".built").touch()
    return src / "_build" / "html"


def _build_mini_book(src: Path) -> None:
    src.mkdir(parents=True)
    shutil.copy(ROOT / "_config.yml", src / "_config.yml")
    shutil.copy(ROOT / "references.bib", src / "references.bib")
    shutil.copytree(ROOT / "_ext", src / "_ext")
    shutil.copytree(ROOT / "_static", src / "_static")  # the book's own style sheet
    (src / "_toc.yml").write_text(
        "format: jb-book\nroot: index\nparts:\n  - caption: Chapters\n    numbered: true\n"
        "    chapters:\n      - file: model\n  - caption: Back matter\n    chapters:\n"
        "      - file: refs\n")
    for name, text in PAGES.items():
        (src / name).write_text(text)
    plotting.use_book_style()
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot([0, 1], [0, 1])
    (src / "line.png").write_bytes(plotting.figure_png(fig)[0])  # with its text-size record
    ax.set_title("start")
    (src / "start.png").write_bytes(plotting.figure_png(fig)[0])
    plt.close(fig)
    result = subprocess.run([str(JB), "build", str(src), "-W", "--keep-going"],
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]


@pytest.fixture
def book_copy(mini_book, tmp_path) -> Path:
    copy = tmp_path / "html"
    shutil.copytree(mini_book, copy)
    return copy


def edit_pages(html_dir: Path, old: str | re.Pattern, new: str) -> int:
    """Replace ``old`` by ``new`` in every page; return how many pages changed."""
    changed = 0
    for page in html_dir.rglob("*.html"):
        text = page.read_text()
        edited = re.sub(old, new, text) if isinstance(old, re.Pattern) else text.replace(old, new)
        if edited != text:
            page.write_text(edited)
            changed += 1
    return changed


def problems_of(html_dir: Path, modes=("http",)) -> list[str]:
    problems, _ = check_book(html_dir, modes=modes)
    return [str(p) for p in problems]


def test_good_book_passes_served_and_from_disk(mini_book, tmp_path):
    problems, reports = check_book(mini_book, screenshots=tmp_path / "shots",
                                   search_word="humidity")
    assert problems == []
    model = {r.mode: r for r in reports if r.page == "model.html"}
    assert set(model) == {"http", "file"}
    for report in model.values():
        assert report.n_images == 1
        assert report.n_math >= 3 and report.n_typeset >= report.n_math
    for report in model.values():
        assert report.overflow_wide == []
    (name, px, _), = model["http"].figure_text_px
    assert name.startswith("line") and px >= plotting.MIN_TEXT_PX
    assert model["http"].phone_page_width == 390
    assert model["http"].n_display_math == 2 and 0 < model["http"].widest_math_ratio < 1
    assert model["http"].first_figure_top < 900
    assert (tmp_path / "shots" / "model.png").stat().st_size > 10_000
    assert (tmp_path / "shots" / "model.dark.png").exists()


def test_built_book_is_self_contained(mini_book):
    """No page names another host in a script, stylesheet or image; MathJax is the book's own."""
    for page in mini_book.rglob("*.html"):
        if "mathjax" in page.relative_to(mini_book).parts:
            continue
        text = page.read_text()
        assert not re.search(r'<(script|link|img)[^>]+(src|href)="(https?:)?//', text), page.name
    model = (mini_book / "model.html").read_text()
    assert 'src="_static/../mathjax/tex-svg.js' in model
    assert (mini_book / "mathjax" / "tex-svg.js").stat().st_size > 1_000_000


def test_paper_equation_keeps_paper_number(mini_book):
    model = (mini_book / "model.html").read_text()
    assert '<span class="eqno">(14)' in model
    assert '<span class="eqno">(1.i)' in model  # the book's own equation, with its chapter
    index = (mini_book / "index.html").read_text()
    assert re.search(r'href="model.html#equation-eq-14"[^>]*>\(14\)<', index)
    assert re.search(r'href="model.html#fig-line"[^>]*><span class="std std-numref">'
                     r"Figure 1.1</span>", index)


def test_citation_is_author_year_in_round_brackets(mini_book):
    index = (mini_book / "index.html").read_text()
    text = re.sub(r"<[^>]+>", "", index)
    assert "Squeal goes back to Rudd (1976)." in text
    refs = re.sub(r"<[^>]+>", "", (mini_book / "refs.html").read_text())
    assert "[Rudd, 1976]" in refs  # the list's label matches the citation


def test_fails_when_a_figure_file_is_deleted(book_copy):
    images = list((book_copy / "_images").glob("line*.png"))
    assert images
    for image in images:
        image.unlink()
    problems = problems_of(book_copy, modes=("http", "file"))
    assert any("model.html [http]: image did not load" in p for p in problems), problems
    assert any("model.html [file]: image did not load" in p for p in problems), problems
    assert any("HTTP 404" in p for p in problems), problems


def test_fails_when_mathjax_points_to_a_cdn(book_copy):
    assert edit_pages(book_copy, re.compile(r'src="[^"]*mathjax/tex-svg\.js[^"]*"'),
                      f'src="{CDN_MATHJAX}"') >= 1
    problems = problems_of(book_copy)
    assert any(f"request to outside host blocked: {CDN_MATHJAX}" in p for p in problems)
    assert any("model.html [http]: page has" in p and "MathJax is not-loaded" in p
               for p in problems), problems
    assert any("model.html [http]: math not typeset" in p for p in problems), problems


def test_fails_on_a_broken_internal_link(book_copy):
    (book_copy / "refs.html").unlink()
    assert edit_pages(book_copy, 'href="model.html#equation-eq-14"',
                      'href="model.html#equation-eq-99"') == 1
    problems = problems_of(book_copy)
    assert any("broken link:" in p and p.rstrip().endswith("/refs.html") for p in problems)
    assert any("index.html [http]: broken anchor:" in p and "eq-99" in p for p in problems)


def test_fails_when_search_finds_nothing(book_copy):
    (book_copy / "searchindex.js").unlink()
    problems, _ = check_book(book_copy, modes=("http",), search_word="humidity")
    problems = [str(p) for p in problems]
    assert "search.html?q=humidity [http]: the book's search found nothing for 'humidity'" \
        in problems
    assert any("HTTP 404" in p and "searchindex.js" in p for p in problems), problems


def test_fails_on_a_console_error(book_copy):
    edit_pages(book_copy, "</body>", "<script>console.error('boom')</script></body>")
    problems = problems_of(book_copy)
    assert any("model.html [http]: console error: boom" in p for p in problems), problems


def test_fails_on_raw_tex_left_in_the_text(book_copy):
    """TeX that reached a page MathJax does not process (e.g. math syntax not enabled)."""
    refs = book_copy / "refs.html"
    assert "tex-svg.js" not in refs.read_text()
    refs.write_text(refs.read_text().replace("<h1>References", "<p>$$x^2$$</p><h1>References"))
    problems = problems_of(book_copy)
    assert problems == ["refs.html [http]: raw math delimiter '$$' left in the page text"]


ARTICLE_TEXT = "<p>Friction falls with humidity"  # a paragraph in the article of model.html
WIDE_CODE = "<pre style='overflow-x: auto'>" + "x = 1  # " + "a long comment " * 30 + "</pre>"


def test_fails_on_code_that_scrolls_sideways_at_1280_px(book_copy):
    assert edit_pages(book_copy, ARTICLE_TEXT, WIDE_CODE + ARTICLE_TEXT) == 1
    problems = problems_of(book_copy)
    assert len(problems) == 1, problems
    assert problems[0].startswith("model.html [http]: at 1280 px: scrolls sideways: pre ")


def test_fails_on_content_sticking_out_of_the_article(book_copy):
    wide = "<div style='width: 2000px'>a table too wide for the page</div>"
    assert edit_pages(book_copy, ARTICLE_TEXT, wide + ARTICLE_TEXT) == 1
    problems = problems_of(book_copy)
    assert any("at 1280 px: sticks out of the article: div" in p for p in problems), problems


def test_reports_but_does_not_fail_overflow_at_phone_width(book_copy):
    """A 500 px wide table fits the 1280 px page but not a 390 px phone."""
    table = "<div style='overflow-x: auto'><table><tr><td style='min-width: 500px'>x</td>" \
            "</tr></table></div>"
    assert edit_pages(book_copy, ARTICLE_TEXT, table + ARTICLE_TEXT) == 1
    problems, reports = check_book(book_copy, modes=("http",))
    assert problems == []
    model = next(r for r in reports if r.page == "model.html")
    assert len(model.overflow_phone) == 1 and "scrolls sideways: div" in model.overflow_phone[0]


def test_fails_on_a_figure_with_text_too_small_or_without_its_record(book_copy):
    plotting.use_book_style()
    fig, ax = plt.subplots(figsize=(14, 3))  # scaled down into the column: 10 pt text < 9 px
    ax.plot([0, 1], [0, 1])
    small = plotting.figure_png(fig)[0]
    plain = __import__("io").BytesIO()
    fig.savefig(plain, format="png")
    plt.close(fig)
    (image,) = (book_copy / "_images").glob("line*.png")
    image.write_bytes(small)
    problems = problems_of(book_copy)
    assert len(problems) == 1 and f"figure {image.name}: text " in problems[0], problems
    assert "(< 9 px at 1280 px)" in problems[0]
    image.write_bytes(plain.getvalue())
    problems = problems_of(book_copy)
    assert problems == [f"model.html [http]: figure {image.name} has no text-size record (not "
                        "drawn through squeal.plotting.use_book_style)"]


def test_fails_when_the_phone_page_scrolls_sideways(book_copy):
    """500 px of text fit the 1280 px column but stick out of a phone's page."""
    wide = "<p style='width: 500px'>a line of prose set too wide for a phone</p>"
    assert edit_pages(book_copy, ARTICLE_TEXT, wide + ARTICLE_TEXT) == 1
    problems = problems_of(book_copy)
    assert any("model.html [http]: at 390 px: the page scrolls sideways" in p
               for p in problems), problems
    assert any("at 390 px: sticks out of the article: p" in p for p in problems), problems
    assert not any("at 1280 px" in p for p in problems), problems


def test_fails_on_code_that_breaks_words_and_on_light_captions(book_copy):
    code = "<div class='highlight'><pre style='overflow-wrap: anywhere'>x = 1</pre></div>"
    assert edit_pages(book_copy, ARTICLE_TEXT, code + ARTICLE_TEXT) == 1
    assert edit_pages(book_copy, "<figcaption>", "<figcaption style='font-weight: 300'>") == 2
    problems = problems_of(book_copy)
    assert any('model.html [http]: code may break inside a word: "x = 1" (overflow-wrap: '
               "anywhere" in p for p in problems), problems
    assert any("caption lighter than normal weight" in p and "(weight 300)" in p
               for p in problems), problems


def test_book_style_keeps_code_whole_and_captions_normal(book_copy):
    """The book's style sheet: code wraps at spaces on a wide page and scrolls on a phone,
    never inside a word; captions at weight 400."""
    code = "<div class='highlight'><pre>" + "word " * 200 + "</pre></div>"
    assert edit_pages(book_copy, ARTICLE_TEXT, code + ARTICLE_TEXT) == 1
    problems, reports = check_book(book_copy, modes=("http",))
    assert problems == []
    model = next(r for r in reports if r.page == "model.html")
    assert any("scrolls sideways: pre" in o for o in model.overflow_phone)


def test_fails_on_a_figure_that_breaks_the_figure_rules(book_copy):
    plotting.use_book_style()
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot([0, 1], [1e7, 1.1e7])
    ax.set_title("a) lettered by hand")
    (image,) = (book_copy / "_images").glob("line*.png")
    image.write_bytes(plotting.figure_png(fig)[0])
    plt.close(fig)
    problems = problems_of(book_copy)
    assert any(f"figure {image.name}: hand-made panel letter 'a) lettered by hand'" in p
               for p in problems), problems
    assert any(f"figure {image.name}: offset or exponent '1e7'" in p for p in problems)


def test_first_part_chapter_needs_a_figure_on_its_first_screen(mini_book, tmp_path):
    """The root page and the first part's chapters (the mini book's model page): a figure
    starting below the first 900 px fails, unless the chapter is still pending (a warning)."""
    import html_check

    src = tmp_path / "src"
    shutil.copytree(mini_book.parent.parent, src)
    html = src / "_build" / "html"
    assert html_check.first_part_pages(html) == ["index.html", "model.html"]
    assert edit_pages(html, ARTICLE_TEXT, "<div style='height: 1200px'></div>" + ARTICLE_TEXT) \
        == 1
    problems, reports = check_book(html, modes=("http",))
    assert [str(p) for p in problems] == [
        "model.html [http]: first figure at " + str(round(next(
            r.first_figure_top for r in reports if r.page == "model.html")))
        + " px, not within the first 900 px at 1280 x 900"]
    pending = frozenset({"model.html", "index.html"})
    problems, warnings = html_check.first_screen_problems(html, reports, pending)
    assert problems == []
    assert warnings[0] == "index.html: passes now, remove it from FIRST_SCREEN_PENDING"
    assert warnings[1].startswith("model.html: first figure at ")


def test_names_and_code_lines_get_break_opportunities_between_their_parts():
    sys.path.insert(0, str(ROOT / "_ext"))
    try:
        import line_breaks
    finally:
        sys.path.pop(0)
    html = ('<p><code class="docutils literal notranslate"><span class="pre">'
            'squeal.studies.recovery</span></code> and <code>a.b</code> and '
            '<code class="docutils literal notranslate"><span class="pre">'
            'site=&lt;id&gt;/part-*.parquet</span></code> in a.b.</p>')
    assert line_breaks.add_breaks(html) == (
        '<p><code class="docutils literal notranslate"><span class="pre">'
        'squeal.<wbr>studies.<wbr>recovery</span></code> and <code>a.b</code> and '
        '<code class="docutils literal notranslate"><span class="pre">'
        'site=&lt;id&gt;/<wbr>part-*.<wbr>parquet</span></code> in a.b.</p>')
    code = ('<div class="highlight"><pre><span class="n">np</span><span class="o">.</span>'
            '<span class="n">linspace</span><span class="p">(</span><span class="mi">0</span>'
            '<span class="p">)</span> <span class="c1"># a.b</span></pre></div>')
    broken = line_breaks.add_breaks(code)
    assert broken == code.replace('">.</span>', '">.</span><wbr>').replace(
        '">(</span>', '">(</span><wbr>').replace('">)</span>', '">)</span><wbr>')
    assert line_breaks.add_breaks(broken) == broken  # once only
    assert re.sub(r"<[^>]+>", "", broken) == re.sub(r"<[^>]+>", "", code)  # same text
