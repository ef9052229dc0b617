"""Execute a MyST chapter as a notebook (jupytext + papermill) and read its glued values.

Used by the per-chapter tests. Executed notebooks are written under ``_build/papermill/``.
"""

from __future__ import annotations

import ast
import base64
from pathlib import Path

import jupytext
import nbformat
import papermill

from squeal.paths import BUILD, CHAPTERS
from squeal.plotting import legibility_problems, png_text_record

OUTPUT = BUILD / "papermill"
SCRAPBOOK_KEY = "scrapbook"


def chapter_path(name: str) -> Path:
    return CHAPTERS / f"{name}.md"


def execute_chapter(name: str, parameters: dict | None = None, timeout_s: int = 600):
    """Run ``chapters/<name>.md`` top to bottom; return the executed notebook.

    Any cell error raises ``papermill.PapermillExecutionError``.
    """
    return execute_myst(chapter_path(name), parameters, cwd=CHAPTERS, timeout_s=timeout_s)


def execute_myst(path: Path, parameters: dict | None = None, cwd: Path | None = None,
                 timeout_s: int = 600, name: str | None = None):
    """Run a MyST notebook (a chapter, or the report template in the package) top to bottom
    in ``cwd`` (default: its folder), as a chapter is run; return the executed notebook (kept
    as ``_build/papermill/<name>.ipynb``, ``name`` default the file's stem)."""
    path = Path(path)
    name = name or path.stem
    OUTPUT.mkdir(parents=True, exist_ok=True)
    notebook = jupytext.read(path)
    source = OUTPUT / f"{name}.input.ipynb"
    target = OUTPUT / f"{name}.ipynb"
    nbformat.write(notebook, source)
    papermill.execute_notebook(
        str(source), str(target),
        parameters=parameters or {},
        cwd=str(cwd or path.parent),
        kernel_name="python3",
        progress_bar=False,
        execution_timeout=timeout_s,
    )
    return nbformat.read(target, as_version=4)


def glued_values(notebook) -> dict:
    """Map glue name -> Python value (from the text/plain repr) for every ``glue`` output.

    Figures and other non-literal values are returned as their text/plain repr string.
    """
    values = {}
    for name, text in _glued(notebook, "text/plain"):
        try:
            values[name] = ast.literal_eval(text)
        except (ValueError, SyntaxError):
            values[name] = text
    return values


def _glued(notebook, mime: str):
    """(glue name, data) of every ``glue`` output of the notebook that holds ``mime``."""
    for cell in notebook.cells:
        for output in cell.get("outputs", []):
            meta = output.get("metadata", {}).get(SCRAPBOOK_KEY)
            if not meta:
                continue
            data = output.get("data", {}).get(meta.get("mime_prefix", "") + mime)
            if data is not None:
                yield meta["name"], data


def figures(notebook) -> list[bytes]:
    """Every PNG figure the executed notebook shows or glues."""
    pngs = []
    for cell in notebook.cells:
        for output in cell.get("outputs", []):
            for mime, data in output.get("data", {}).items():
                if mime.endswith("image/png"):
                    pngs.append(base64.b64decode(data))
    return pngs


def glued_figure_records(name: str) -> dict[str, dict | None]:
    """Glue name -> text-size record (``squeal.plotting.figure_png``) of every figure glued by
    the chapter's last execution (``_build/papermill/<name>.ipynb``)."""
    notebook = nbformat.read(OUTPUT / f"{name}.ipynb", as_version=4)
    return {name: png_text_record(base64.b64decode(png))
            for name, png in _glued(notebook, "image/png")}


def run_chapter(name: str, parameters: dict | None = None) -> dict:
    """Execute the chapter, check that every figure it draws is legible at the book's column
    width (``squeal.plotting.legibility_problems``), and return its glued values."""
    notebook = execute_chapter(name, parameters)
    problems = legibility_problems(figures(notebook))
    assert not problems, f"{name}: figures below the legibility rule:\n" + "\n".join(problems)
    return glued_values(notebook)
