"""Check the built HTML book the way a reader sees it: in a real browser, with no network.

Every ``*.html`` page under the book folder is opened in headless Chromium (Debian's
``/usr/bin/chromium``, driven by Playwright; Playwright never downloads a browser here), once
served from ``http://127.0.0.1:<port>/`` and once opened as ``file://``. A page fails on:

* a console error or an uncaught page error;
* a request that failed (HTTP status >= 400, or not answered) or that went to any other host
  (such requests are blocked and reported, so the check never touches the network);
* an image that did not load (``naturalWidth == 0``);
* math left untypeset: MathJax missing or not finished, a ``.math`` element without MathJax
  output, or a raw ``$$``, ``\\(`` or ``\\[`` left in the page text;
* a link to a page or an anchor of the book that does not exist;
* (with a search word) the book's own search finding nothing for it;
* at the 1280 px window: an element of the article (``article.bd-article``) that scrolls
  sideways (its content wider than its box, with ``overflow-x`` auto or scroll: a display
  equation, a table or code that does not fit the column), or content sticking out of the
  article;
* at a 390 px phone width: the page scrolling sideways, or content sticking out of the article
  (a table, code or equation scrolling inside its own box is what a phone should do: counted,
  not failed);
* a code block whose style lets a line break inside a word (``overflow-wrap`` other than
  ``normal``, or ``word-break: break-all``), or a figure caption lighter than weight 400;
* a figure whose smallest text renders below 9 CSS px at the width it is shown (read from the
  text record that ``squeal.plotting.figure_png`` stores in every figure the book draws), a
  figure of the book without that record, or one that breaks the figure rules
  (``squeal.plotting.figure_rule_problems``: hand-made panel letters, offsets on an axis);
* a chapter of the book's first part (the root page and the first part of ``_toc.yml``) with no
  figure starting within the first 900 px of the page at 1280 x 900, unless it is one of
  :data:`FIRST_SCREEN_PENDING` (reported as a warning).

Screenshots of every page (served mode) are written to ``--screenshots`` (the light theme, and
for pages with figures also the dark theme as ``<page>.dark.png``).

Usage: ``python tests/html_check.py _build/html --screenshots _build/screenshots``; exit status 1
and one line per problem when anything fails.
"""

from __future__ import annotations

import argparse
import functools
import html.parser
import http.server
import re
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import unquote, urldefrag, urljoin, urlsplit

# Playwright is imported by the functions that drive the browser, not here: the test suite's
# conftest and other tests read this module's constants without needing Playwright.
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
]
# Schemes a page may load from besides the book itself.
LOCAL_SCHEMES = {"data", "blob", "about"}
RAW_MATH_DELIMITERS = ("$$", "\\(", "\\[")
MATHJAX_WAIT_S = 10.0
WIDE_VIEWPORT = {"width": 1280, "height": 900}
PHONE_VIEWPORT = {"width": 390, "height": 844}
#: Chapters of the first part whose first figure is not yet on their first screen at
#: 1280 x 900 (a warning each); every other chapter of the first part fails without one. Add a
#: chapter here only while it is being rewritten; the check says when it passes again.
FIRST_SCREEN_PENDING: frozenset[str] = frozenset()
# Jupyter Book's top-level index.html only redirects to the root chapter.
META_REFRESH = re.compile(r'<meta[^>]+http-equiv="refresh"[^>]+url=([^"]+)"', re.IGNORECASE)

# Runs in the page: has the page asked for MathJax, and has MathJax started?
MATHJAX_STATE_JS = """() => {
  const script = document.querySelector('script[src*="mathjax"], script[src*="MathJax"]');
  if (!script) return 'not-requested';
  const mj = window.MathJax;
  return (mj && mj.startup && mj.startup.promise) ? 'started' : 'not-loaded';
}"""

# Runs in the page: the elements of the article that scroll sideways, and those sticking out of
# it (wider than the article without a scroll box of their own).
OVERFLOW_JS = """() => {
  const article = document.querySelector('article.bd-article') || document.body;
  const right = article.getBoundingClientRect().right;
  const describe = (e) => {
    const what = e.tagName.toLowerCase() + (e.className && typeof e.className === 'string'
        ? '.' + e.className.trim().split(/\\s+/).slice(0, 2).join('.') : '');
    const text = (e.innerText || e.textContent || '').trim().replace(/\\s+/g, ' ');
    return what + ' "' + text.slice(0, 50) + '" (' + e.scrollWidth + ' px in '
        + e.clientWidth + ' px)';
  };
  const found = [];
  for (const e of article.querySelectorAll('*')) {
    const style = getComputedStyle(e);
    if (style.display === 'none' || style.visibility === 'hidden') continue;
    const scrolls = ['auto', 'scroll'].includes(style.overflowX);
    if (scrolls && e.scrollWidth > e.clientWidth + 1) {
      found.push('scrolls sideways: ' + describe(e));
    } else if (!scrolls && e.getClientRects().length
               && e.getBoundingClientRect().right > right + 1) {
      // Inside a box that clips or scrolls, the box is what counts (reported above).
      let clipped = false;
      for (let a = e.parentElement; a && a !== article; a = a.parentElement) {
        if (getComputedStyle(a).overflowX !== 'visible') { clipped = true; break; }
      }
      const parent = e.parentElement;
      if (clipped || (parent && parent !== article
                      && parent.getBoundingClientRect().right > right + 1)) continue;
      found.push('sticks out of the article: ' + describe(e));
    }
  }
  return found;
}"""

# Runs in the page: how wide the page is against the window, code blocks whose style breaks
# words, captions lighter than normal, the top of the first figure (an image in a cell output
# or a figure) from the top of the page, and the widest display equation against its box.
LAYOUT_JS = """() => {
  const article = document.querySelector('article.bd-article') || document.body;
  const describe = (e) => (e.innerText || '').trim().replace(/\\s+/g, ' ').slice(0, 50);
  const breaking = [];
  for (const pre of article.querySelectorAll('pre')) {
    const style = getComputedStyle(pre);
    if (style.overflowWrap !== 'normal' || ['break-all', 'break-word'].includes(style.wordBreak))
      breaking.push('"' + describe(pre) + '" (overflow-wrap: ' + style.overflowWrap
                    + ', word-break: ' + style.wordBreak + ')');
  }
  const light = Array.from(article.querySelectorAll('figcaption'))
      .filter((c) => parseInt(getComputedStyle(c).fontWeight, 10) < 400)
      .map((c) => '"' + describe(c) + '" (weight ' + getComputedStyle(c).fontWeight + ')');
  const figures = Array.from(article.querySelectorAll('div.cell_output img, figure img'))
      .map((i) => i.getBoundingClientRect().top + window.scrollY);
  let widest = null;
  for (const m of article.querySelectorAll('mjx-container[display="true"]')) {
    const svg = m.querySelector('svg');
    if (!svg || !m.clientWidth) continue;
    const ratio = svg.getBoundingClientRect().width / m.clientWidth;
    if (!widest || ratio > widest.ratio)
      widest = {ratio: ratio, text: (m.getAttribute('aria-label') || '').slice(0, 40)};
  }
  return {pageWidth: document.documentElement.scrollWidth,
          windowWidth: document.documentElement.clientWidth,
          breakingCode: breaking, lightCaptions: light,
          firstFigureTop: figures.length ? Math.min(...figures) : null,
          nDisplayMath: article.querySelectorAll('mjx-container[display="true"]').length,
          widestMath: widest};
}"""

# Runs in the page: everything the checks need, in one round trip.
INSPECT_JS = """async () => {
  const images = Array.from(document.images);
  for (const img of images) img.loading = 'eager';
  await Promise.all(images.map((img) => img.complete ? null :
      new Promise((r) => { img.addEventListener('load', r); img.addEventListener('error', r); })));
  const text = (() => {
    const body = document.body.cloneNode(true);
    body.querySelectorAll('pre, code, script, style, mjx-container, textarea')
        .forEach((e) => e.remove());
    return body.innerText;
  })();
  const maths = Array.from(document.querySelectorAll('.math'));
  return {
    brokenImages: images.filter((i) => i.naturalWidth === 0).map((i) => i.currentSrc || i.src),
    nImages: images.length,
    nMath: maths.length,
    untypesetMath: maths.filter((m) => !m.querySelector('mjx-container'))
        .map((m) => m.textContent.trim().slice(0, 60)),
    nTypeset: document.querySelectorAll('mjx-container').length,
    figures: Array.from(document.querySelectorAll('article.bd-article img')).map((i) => ({
      src: i.currentSrc || i.src, shownWidth: i.getBoundingClientRect().width})),
    text: text,
    links: Array.from(document.querySelectorAll('a[href]')).map((a) => a.href),
  };
}"""


@dataclass(frozen=True)
class Problem:
    page: str
    mode: str
    what: str

    def __str__(self) -> str:
        return f"{self.page} [{self.mode}]: {self.what}"


@dataclass
class PageReport:
    page: str
    mode: str
    n_images: int = 0
    n_math: int = 0
    n_typeset: int = 0
    #: Sideways-scrolling or protruding elements of the article at the 1280 px and 390 px widths.
    overflow_wide: list[str] = field(default_factory=list)
    overflow_phone: list[str] = field(default_factory=list)
    #: (image file name, smallest text [CSS px] as shown, smallest text) per figure (1280 px).
    figure_text_px: list[tuple[str, float, str]] = field(default_factory=list)
    #: Width [px] of the page at the 390 px window (wider: the page scrolls sideways).
    phone_page_width: int = 0
    #: Top [px, from the top of the page] of the first figure at 1280 x 900, None if none.
    first_figure_top: float | None = None
    #: Display equations, and the widest one's width over its box's (1280 px).
    n_display_math: int = 0
    widest_math_ratio: float = 0.0


class _IdCollector(html.parser.HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.ids: set[str] = set()

    def handle_starttag(self, tag, attrs):
        for name, value in attrs:
            if name in ("id", "name") and value:
                self.ids.add(value)


@functools.cache
def anchors_of(path: Path) -> frozenset[str]:
    collector = _IdCollector()
    collector.feed(path.read_text(encoding="utf-8", errors="replace"))
    return frozenset(collector.ids)


def html_pages(root: Path) -> list[Path]:
    """Every HTML page of the book (not the vendored MathJax tree or Sphinx's _static)."""
    skip = {"_static", "mathjax", "_sources", "_images"}
    return sorted(p for p in root.rglob("*.html")
                  if not (set(p.relative_to(root).parts[:-1]) & skip))


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format, *args):  # noqa: A002 - signature of the base class
        pass


class BookServer:
    """``http.server`` on 127.0.0.1 (a free port) serving ``root`` from a background thread."""

    def __init__(self, root: Path) -> None:
        handler = functools.partial(_QuietHandler, directory=str(root))
        self.httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
        self.base = f"http://127.0.0.1:{self.httpd.server_address[1]}/"
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)

    def __enter__(self) -> BookServer:
        self.thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()
        self.thread.join(timeout=5)


def _local_target(url: str, root: Path, base: str) -> tuple[Path, str] | None:
    """The file and fragment an in-book URL points to, or None for a URL outside the book."""
    url, fragment = urldefrag(url)
    if base.startswith("file:"):
        if not url.startswith("file:"):
            return None
        path = Path(unquote(urlsplit(url).path))
    else:
        if not url.startswith(base):
            return None
        path = root / unquote(urlsplit(url).path).lstrip("/")
    if path.is_dir():
        path = path / "index.html"
    return path, unquote(fragment)


def _is_local_request(url: str, base: str) -> bool:
    scheme = urlsplit(url).scheme
    if scheme in LOCAL_SCHEMES:
        return True
    if base.startswith("file:"):
        return scheme == "file"
    return url.startswith(base)


def _check_figure_text(figure: dict, root: Path, base: str, report: PageReport, note) -> None:
    """The smallest text of a figure of the book, at the width the page shows it."""
    from squeal.plotting import (  # noqa: PLC0415
        MIN_TEXT_PX,
        figure_rule_problems,
        png_text_record,
        rendered_text_px,
    )

    target = _local_target(figure["src"], root, base)
    if target is None or target[0].suffix != ".png" or "_images" not in target[0].parts:
        return  # not a figure the book drew
    if not target[0].is_file():
        return  # reported as an image that did not load
    record = png_text_record(target[0].read_bytes())
    if record is None:
        note(f"figure {target[0].name} has no text-size record (not drawn through "
             "squeal.plotting.use_book_style)")
        return
    px = rendered_text_px(record, figure["shownWidth"])
    report.figure_text_px.append((target[0].name, px, record["smallest_text"]))
    if px < MIN_TEXT_PX:
        note(f"figure {target[0].name}: text {record['smallest_text']!r} shows at {px:.1f} px "
             f"(< {MIN_TEXT_PX:g} px at {WIDE_VIEWPORT['width']} px)")
    for problem in figure_rule_problems(record):
        note(f"figure {target[0].name}: {problem}")


def check_pages(root: Path, base: str, mode: str, context, screenshots: Path | None,
                reports: list[PageReport], search_word: str | None = None) -> list[Problem]:
    """Visit every page of the book at ``base`` in an open Playwright browser ``context``;
    with ``search_word``, also search the book for it and expect at least one hit."""
    from playwright.sync_api import TimeoutError as PlaywrightTimeout  # noqa: PLC0415

    problems: list[Problem] = []
    current = {"page": "?"}
    failed_urls: list[str] = []

    def note(what: str) -> None:
        problems.append(Problem(current["page"], mode, what))

    def route(route_, request):
        if _is_local_request(request.url, base):
            route_.continue_()
        else:
            note(f"request to outside host blocked: {request.url}")
            failed_urls.append(request.url)
            route_.abort("blockedbyclient")

    def wait_for_mathjax() -> str:
        """'typeset', 'not-requested', or 'not-loaded' (its script failed or never started)."""
        deadline = time.monotonic() + MATHJAX_WAIT_S
        while (state := page.evaluate(MATHJAX_STATE_JS)) == "not-loaded":
            if time.monotonic() > deadline or any("mathjax" in u.lower() for u in failed_urls):
                return state
            page.wait_for_timeout(50)
        if state == "started":
            page.evaluate("() => window.MathJax.startup.promise.then(() => true)")
            return "typeset"
        return state

    context.route("**/*", route)
    page = context.new_page()
    page.on("console", lambda msg: note(f"console {msg.type}: {msg.text}")
            if msg.type == "error" else None)
    page.on("pageerror", lambda error: note(f"page error: {error}"))
    def on_request_failed(request) -> None:
        failed_urls.append(request.url)
        if _is_local_request(request.url, base):
            note(f"request failed: {request.url} ({request.failure})")

    page.on("requestfailed", on_request_failed)
    def on_response(response) -> None:
        if response.status >= 400:
            failed_urls.append(response.url)
            note(f"HTTP {response.status}: {response.url}")

    page.on("response", on_response)

    links: list[tuple[str, str]] = []
    for path in html_pages(root):
        name = path.relative_to(root).as_posix()
        current["page"] = name
        url = (path.resolve().as_uri() if mode == "file" else base + name)
        redirect = META_REFRESH.search(path.read_text(encoding="utf-8", errors="replace"))
        if redirect:  # its target is visited as a page of its own
            links.append((name, urljoin(url, redirect.group(1).strip())))
            continue
        failed_urls.clear()
        page.goto(url, wait_until="load")
        state = wait_for_mathjax()
        info = page.evaluate(INSPECT_JS)
        reports.append(PageReport(name, mode, info["nImages"], info["nMath"], info["nTypeset"]))
        for src in info["brokenImages"]:
            note(f"image did not load: {src}")
        if info["nMath"] and state != "typeset":
            note(f"page has {info['nMath']} math elements but MathJax is {state}")
        for snippet in info["untypesetMath"]:
            note(f"math not typeset: {snippet!r}")
        for delimiter in RAW_MATH_DELIMITERS:
            if delimiter in info["text"]:
                note(f"raw math delimiter {delimiter!r} left in the page text")
        links += [(name, link) for link in info["links"]]
        if mode == "http":
            report = reports[-1]
            report.overflow_wide = page.evaluate(OVERFLOW_JS)
            for what in report.overflow_wide:
                note(f"at {WIDE_VIEWPORT['width']} px: {what}")
            for figure in info["figures"]:
                _check_figure_text(figure, root, base, report, note)
            layout = page.evaluate(LAYOUT_JS)
            report.first_figure_top = layout["firstFigureTop"]
            report.n_display_math = layout["nDisplayMath"]
            if layout["widestMath"]:
                report.widest_math_ratio = layout["widestMath"]["ratio"]
            for what in layout["breakingCode"]:
                note(f"code may break inside a word: {what}")
            for what in layout["lightCaptions"]:
                note(f"caption lighter than normal weight: {what}")
            page.set_viewport_size(PHONE_VIEWPORT)
            report.overflow_phone = page.evaluate(OVERFLOW_JS)
            phone = page.evaluate(LAYOUT_JS)
            report.phone_page_width = phone["pageWidth"]
            if phone["pageWidth"] > phone["windowWidth"] + 1:
                note(f"at {PHONE_VIEWPORT['width']} px: the page scrolls sideways "
                     f"({phone['pageWidth']} px wide)")
            for what in report.overflow_phone:
                if what.startswith("sticks out"):
                    note(f"at {PHONE_VIEWPORT['width']} px: {what}")
            page.set_viewport_size(WIDE_VIEWPORT)
        if screenshots is not None:
            shot = screenshots / (name.replace("/", "__").removesuffix(".html") + ".png")
            page.screenshot(path=str(shot), full_page=True)
            if info["nImages"]:
                page.evaluate("document.documentElement.dataset.theme = 'dark'")
                page.screenshot(path=str(shot.with_suffix(".dark.png")), full_page=True)
    if search_word and (root / "search.html").is_file():
        current["page"] = f"search.html?q={search_word}"
        url = (root / "search.html").resolve().as_uri() if mode == "file" else base + "search.html"
        page.goto(f"{url}?q={search_word}", wait_until="load")
        try:
            page.wait_for_selector("#search-results ul.search li", timeout=5_000)
        except PlaywrightTimeout:
            note(f"the book's search found nothing for {search_word!r}")
    page.close()
    context.unroute("**/*")

    for name, link in sorted(set(links)):
        target = _local_target(link, root, base)
        if target is None:
            continue  # outside the book (e.g. a DOI): not loaded with the page, not checked
        file, fragment = target
        if not file.is_file():
            problems.append(Problem(name, mode, f"broken link: {link}"))
        elif fragment and file.suffix == ".html" and fragment not in anchors_of(file):
            problems.append(Problem(name, mode, f"broken anchor: {link}"))
    return problems


def first_part_pages(root: Path) -> list[str]:
    """Pages (``chapters/intro.html``, ...) of the book's first part: the root page and the
    chapters of the first part of the ``_toc.yml`` beside the build folder (``<book>/_build/
    html``); none if that file is not found."""
    import yaml  # noqa: PLC0415

    toc_file = Path(root).resolve().parent.parent / "_toc.yml"
    if not toc_file.is_file():
        return []
    toc = yaml.safe_load(toc_file.read_text())
    files = [toc["root"]]
    parts = toc.get("parts") or [{"chapters": toc.get("chapters", [])}]
    files += [chapter["file"] for chapter in parts[0].get("chapters", []) if "file" in chapter]
    return [f"{file}.html" for file in files]


def first_screen_problems(root: Path, reports: list[PageReport],
                          pending=FIRST_SCREEN_PENDING) -> tuple[list[Problem], list[str]]:
    """Problems (first-part chapters without a figure starting within the first
    ``WIDE_VIEWPORT['height']`` px) and warnings (the same for :data:`FIRST_SCREEN_PENDING`, and
    pending chapters that pass now)."""
    screen = WIDE_VIEWPORT["height"]
    served = {r.page: r for r in reports if r.mode == "http"}
    problems, warnings = [], []
    for name in first_part_pages(root):
        report = served.get(name)
        if report is None:
            continue
        top = report.first_figure_top
        ok = top is not None and top < screen
        where = "no figure" if top is None else f"first figure at {top:.0f} px"
        if name in pending:
            warnings.append(f"{name}: passes now, remove it from FIRST_SCREEN_PENDING" if ok
                            else f"{name}: {where} (not within the first {screen} px)")
        elif not ok:
            problems.append(Problem(name, "http", f"{where}, not within the first {screen} px "
                                    f"at {WIDE_VIEWPORT['width']} x {screen}"))
    return problems, warnings


def check_book(root: Path, screenshots: Path | None = None,
               modes: tuple[str, ...] = ("http", "file"), search_word: str | None = None,
               ) -> tuple[list[Problem], list[PageReport]]:
    """Check every page of the built book at ``root``; return the problems and page reports."""
    from playwright.sync_api import sync_playwright  # noqa: PLC0415 - heavy, only when checking

    root = Path(root).resolve()
    if not (root / "index.html").is_file():
        raise FileNotFoundError(f"no built book at {root} (run `make book`)")
    if not Path(CHROMIUM).is_file():
        raise FileNotFoundError(f"{CHROMIUM} missing: run `make system` (as root) or "
                                "`sudo apt-get install -y chromium`")
    if screenshots is not None:
        screenshots.mkdir(parents=True, exist_ok=True)
    anchors_of.cache_clear()
    problems: list[Problem] = []
    reports: list[PageReport] = []
    with sync_playwright() as playwright, tempfile.TemporaryDirectory() as profile:
        context = playwright.chromium.launch_persistent_context(
            profile, executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True,
            viewport=WIDE_VIEWPORT, service_workers="block")
        try:
            for mode in modes:
                if mode == "http":
                    with BookServer(root) as server:
                        problems += check_pages(root, server.base, mode, context,
                                                screenshots, reports, search_word)
                elif mode == "file":
                    problems += check_pages(root, root.as_uri() + "/", mode, context,
                                            None, reports, search_word)
                else:
                    raise ValueError(f"unknown mode {mode!r}")
        finally:
            context.close()
    if "http" in modes:
        problems += first_screen_problems(root, reports)[0]
    return problems, reports


def check_single_file(page_path: Path, screenshot: Path | None = None) -> tuple[list[str], dict]:
    """Open one self-contained HTML file (``squeal report``'s) from disk in headless Chromium
    with every request but ``file:`` and ``data:`` blocked; return the problems (console or
    page errors, blocked or failed requests, images that did not load, ``<script>`` or
    ``<link>`` elements) and what the page holds (``images``: (natural width, alt) of each
    image, ``text``: its visible text)."""
    from playwright.sync_api import sync_playwright  # noqa: PLC0415 - heavy, only when checking

    problems: list[str] = []
    url = Path(page_path).resolve().as_uri()

    def route(route_, request):
        if urlsplit(request.url).scheme in ("data", "about") or request.url == url:
            route_.continue_()
        else:
            problems.append(f"request blocked: {request.url}")
            route_.abort("blockedbyclient")

    with sync_playwright() as playwright, tempfile.TemporaryDirectory() as profile:
        context = playwright.chromium.launch_persistent_context(
            profile, executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True,
            viewport=WIDE_VIEWPORT, service_workers="block")
        try:
            context.route("**/*", route)
            page = context.new_page()
            page.on("console", lambda msg: problems.append(f"console {msg.type}: {msg.text}")
                    if msg.type == "error" else None)
            page.on("pageerror", lambda error: problems.append(f"page error: {error}"))
            page.on("requestfailed", lambda request: problems.append(
                f"request failed: {request.url}") if request.url == url else None)
            page.goto(url, wait_until="load")
            info = page.evaluate("""() => ({
              images: Array.from(document.images).map((i) => [i.naturalWidth, i.alt]),
              scripts: document.querySelectorAll('script, link, iframe, object, embed').length,
              text: document.body.innerText})""")
            if screenshot is not None:
                page.screenshot(path=str(screenshot), full_page=True)
        finally:
            context.close()
    problems += [f"image did not load: {alt!r}" for width, alt in info["images"] if not width]
    if info["scripts"]:
        problems.append(f"{info['scripts']} script, link, iframe, object or embed elements")
    return problems, info


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("book", type=Path, help="built HTML book, e.g. _build/html")
    parser.add_argument("--screenshots", type=Path, default=None)
    parser.add_argument("--search", default="squeal", metavar="WORD",
                        help="a word the book's search must find (default: squeal)")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    try:
        problems, reports = check_book(args.book, args.screenshots, search_word=args.search)
    except FileNotFoundError as error:  # no book, or no browser: one line, no traceback
        print(f"html check: {error}", file=sys.stderr)
        return 2
    n_pages = len({r.page for r in reports})
    n_images = sum(r.n_images for r in reports if r.mode == "http")
    n_math = sum(r.n_typeset for r in reports if r.mode == "http")
    print(f"html check: {n_pages} pages x {len({r.mode for r in reports})} modes, "
          f"{n_images} images, {n_math} typeset formulas, {time.perf_counter() - t0:.1f} s")
    for problem in problems:
        print(f"  FAIL {problem}")
    served = [r for r in reports if r.mode == "http"]
    wide = sum(len(r.overflow_wide) for r in served)
    boxes = sum(1 for r in served for o in r.overflow_phone if o.startswith("scrolls"))
    out = sum(1 for r in served for o in r.overflow_phone if not o.startswith("scrolls"))
    sideways = [r.page for r in served if r.phone_page_width > PHONE_VIEWPORT["width"]]
    print(f"html check: at {WIDE_VIEWPORT['width']} px {wide} elements scroll sideways or stick "
          f"out (must be 0); at {PHONE_VIEWPORT['width']} px {len(sideways)} pages scroll "
          f"sideways and {out} elements stick out (must be 0), {boxes} tables, code blocks and "
          "equations scroll in their own box")
    n_math = sum(r.n_display_math for r in served)
    if n_math:
        widest = max(served, key=lambda r: r.widest_math_ratio)
        print(f"html check: {n_math} display equations at {WIDE_VIEWPORT['width']} px, the "
              f"widest {100 * widest.widest_math_ratio:.0f} % of its column ({widest.page})")
    first_problems, warnings = first_screen_problems(args.book, reports)
    part = first_part_pages(args.book)
    shown = [r.page for r in served if r.page in part and r.first_figure_top is not None
             and r.first_figure_top < WIDE_VIEWPORT["height"]]
    tops = ", ".join(f"{r.page.removeprefix('chapters/').removesuffix('.html')} "
                     + ("none" if r.first_figure_top is None else f"{r.first_figure_top:.0f}")
                     for r in served if r.page in part)
    print(f"html check: a figure on the first screen ({WIDE_VIEWPORT['width']} x "
          f"{WIDE_VIEWPORT['height']}) of {len(shown)} of {len(part)} first-part chapters "
          f"(first figure's top [px]: {tops})")
    for warning in warnings:
        print(f"  WARN {warning}")
    sizes = sorted((px, name, page.page) for page in served
                   for name, px, _ in page.figure_text_px)
    if sizes:
        print(f"html check: {len(sizes)} figures, smallest text {sizes[0][0]:.1f} px "
              f"({sizes[0][2]}), median figure's smallest {sizes[len(sizes) // 2][0]:.1f} px")
    print(f"html check: {'FAILED' if problems else 'passed'}, {len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
