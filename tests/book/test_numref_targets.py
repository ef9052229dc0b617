"""``_ext/numref_targets.py``: numbered references resolve to the same links and titles as with
Sphinx's own standard domain, and each target page is unpickled once, not once per reference."""

from __future__ import annotations

import sys
from pathlib import Path

from squeal.paths import ROOT

sys.path.insert(0, str(ROOT / "_ext"))
try:
    import numref_targets
finally:
    sys.path.pop(0)

FIGURES = """Figures
=======

.. _fig-a:

.. figure:: dot.png

   The first figure.

.. _fig-b:

.. figure:: dot.png

   The second figure.

.. _tab-c:

.. table:: A table.

   = =
   a b
   = =
"""

REFERS = """Page {i}
=======

See :numref:`fig-b`, :numref:`fig-a`, :numref:`Table {{number}} <tab-c>` and
:numref:`fig-b` again.
"""


def _build(tmp_path: Path, extension: bool) -> tuple[dict[str, str], int]:
    """The HTML of each page and how many doctrees were unpickled while writing."""
    from sphinx.application import Sphinx
    from sphinx.environment import BuildEnvironment

    src = tmp_path / ("with" if extension else "without")
    src.mkdir()
    ext = str(ROOT / "_ext")
    (src / "conf.py").write_text("numfig = True\n" + (
        f"import sys\nsys.path.insert(0, {ext!r})\nextensions = ['numref_targets']\n"
        if extension else ""))
    (src / "dot.png").write_bytes(b"")  # the figures' image: only their numbers matter
    (src / "figures.rst").write_text(FIGURES)
    pages = [f"page{i}" for i in range(3)]
    for i, page in enumerate(pages):
        (src / f"{page}.rst").write_text(REFERS.format(i=i))
    (src / "index.rst").write_text("Index\n=====\n\n.. toctree::\n\n   figures\n"
                                   + "".join(f"   {p}\n" for p in pages))
    loads = []
    real = BuildEnvironment.get_doctree

    def counting(self, docname):
        loads.append(docname)
        return real(self, docname)

    BuildEnvironment.get_doctree = counting
    try:
        app = Sphinx(str(src), str(src), str(src / "_build"), str(src / "_doctrees"), "html",
                     status=None, warning=sys.stderr, freshenv=True)
        app.build()
    finally:
        BuildEnvironment.get_doctree = real
    html = {p: (src / "_build" / f"{p}.html").read_text() for p in pages}
    return html, loads.count("figures")


def test_numrefs_resolve_the_same_with_one_unpickling_per_target_page(tmp_path):
    with_cache, loads_with = _build(tmp_path, extension=True)
    without, loads_without = _build(tmp_path, extension=False)
    for page, html in without.items():
        assert "Fig. 2" in html and "Table 1" in html  # the references were numbered
        assert with_cache[page] == html
    # 3 pages x 4 references: 12 unpicklings of the figures page by Sphinx, 1 with the cache
    # (plus, in both, the page's own doctree when it is written)
    assert loads_without - loads_with == 11, (loads_without, loads_with)
    assert not numref_targets._DOCTREES  # emptied when the build ended
