"""The report's HTML page printed to PDF by Chromium, the route of the book's PDF
(``_ext/book_pdf.py``): Debian's ``/usr/bin/chromium`` driven by Playwright (which never
downloads a browser here), every request to anything but the page itself blocked, A4 pages
numbered at the foot."""

from __future__ import annotations

import tempfile
from pathlib import Path

from squeal.errors import SquealError

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update"]
LOCAL_SCHEMES = ("file:", "data:", "blob:", "about:")
FOOTER = ('<div style="font-size:8pt;width:100%;text-align:center;color:#555">'
          '<span class="pageNumber"></span> / <span class="totalPages"></span></div>')


def check_printer() -> None:
    """Refuse ``--pdf`` before anything is done when Chromium or Playwright is missing."""
    if not Path(CHROMIUM).is_file():
        raise SquealError(f"report: --pdf prints with Chromium, and {CHROMIUM} is missing "
                          "(Debian: apt-get install chromium)")
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        raise SquealError("report: --pdf prints with Chromium through Playwright, which is "
                          "not installed (pip install 'squeal[pdf]'; no browser download is "
                          "needed)") from None


def print_pdf(html_path, pdf_path) -> None:
    """Print the page ``html_path`` to ``pdf_path`` (atomically)."""
    from playwright.sync_api import Error as PlaywrightError
    from playwright.sync_api import sync_playwright

    from squeal.io import safeio

    try:
        with sync_playwright() as playwright, tempfile.TemporaryDirectory() as profile:
            context = playwright.chromium.launch_persistent_context(
                profile, executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS,
                viewport={"width": 1100, "height": 1400})
            try:
                context.route("**/*", lambda route, request: route.continue_()
                              if request.url.startswith(LOCAL_SCHEMES)
                              else route.abort("blockedbyclient"))
                tab = context.new_page()
                page = safeio.pending_path(html_path)  # written, not yet committed
                tab.goto(Path(page).resolve().as_uri(), wait_until="load")
                # on paper every part is shown: the parts a reader opens on screen open
                tab.evaluate("document.querySelectorAll('details').forEach(d => d.open = true)")
                pdf = tab.pdf(format="A4", print_background=True, outline=True, tagged=True,
                              display_header_footer=True, header_template="<span></span>",
                              footer_template=FOOTER,
                              margin={"top": "14mm", "bottom": "16mm", "left": "13mm",
                                      "right": "13mm"})
            finally:
                context.close()
    except PlaywrightError as err:
        raise SquealError(f"report: Chromium could not print {html_path}: "
                          f"{str(err).splitlines()[0]}") from None
    with safeio.atomic_output(pdf_path, "wb") as f:
        f.write(pdf)
