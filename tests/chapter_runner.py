"""Execute a MyST chapter as a notebook (jupytext + papermill) and read its glued values.

Used by the per-chapter tests. Executed notebooks are written under ``_build/papermill/``.
Every chapter a test runs is also held to the book's figure rules: legible text, one
panel-letter style and no axis offsets (``squeal.plotting.figure_problems``), and the SYNTHETIC
mark on exactly the panels of glued figures drawn from the synthetic stand-in
(:data:`FIGURE_SOURCES`).
"""

from __future__ import annotations

import ast
import base64
from pathlib import Path

import jupytext
import nbformat
import papermill

from squeal.paths import BUILD, CHAPTERS
from squeal.plotting import figure_problems, png_text_record

OUTPUT = BUILD / "papermill"
SCRAPBOOK_KEY = "scrapbook"

#: What each glued figure of the book is drawn from, panel by panel: "synthetic" (the synthetic
#: stand-in: simulated campaigns, days, passes, networks, rail weather), whose panels must carry
#: the SYNTHETIC mark (``squeal.plotting.mark_synthetic``), or "other" (the paper's equations
#: and constants, the model's own Monte Carlo, measured benchmark runs), whose panels must not.
#: One word for every panel, or a tuple with one per panel (in the order of
#: ``squeal.plotting.panels``). A figure not listed fails the chapter's test.
FIGURE_SOURCES = {
    # Part I
    "fig_intro": ("synthetic", "other", "other"),
    "fig_at_a_glance": "other",
    "fig_stability_maps": "other", "fig_traction_creepage": "other", "fig_curving": "other",
    "fig_creep_force_law": "other",
    "fig_damping_distributions": "other", "fig_monte_carlo_check": "other",
    "fig_speed_laws": "other", "fig_x_distribution": "other",
    "fig_simple_model": "other", "fig_eq16_family": "other", "fig_sensitivity": "other",
    "fig_field_fit": "synthetic", "fig_friction_humidity": "other",
    "fig_field_days": "synthetic", "fig_r2_distribution": "synthetic",
    "fig_r2_trains": "synthetic",
    "fig_significance": "synthetic",
    # Part II
    "fig_rivals": "synthetic", "fig_calibration": "synthetic",
    "fig_time_histories": "other", "fig_growth_check": "other", "fig_finite_kicks": "other",
    "fig_limit_cycle": "other",
    "fig_speed_threshold": "synthetic", "fig_rail_rh": "synthetic",
    "fig_network_forest": "synthetic", "fig_network_simultaneous": "synthetic",
    # Part III
    "fig_scaling": "other", "fig_ci_phases": "other",
}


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


def synthetic_mark_problems(records: dict[str, dict | None],
                            sources: dict | None = None) -> list[str]:
    """One line per glued figure (glue name -> text record) whose SYNTHETIC marks do not match
    what its panels are drawn from (:data:`FIGURE_SOURCES`, or ``sources``): a panel of the
    synthetic stand-in unmarked, another panel marked, or a figure not listed."""
    sources = FIGURE_SOURCES if sources is None else sources
    problems = []
    for name, record in sorted(records.items()):
        if name not in sources:
            problems.append(f"{name}: a new figure: say what its panels are drawn from in "
                            "FIGURE_SOURCES of tests/chapter_runner.py")
            continue
        marked = list((record or {}).get("marked_panels", []))
        source = sources[name]
        wanted = [source] * len(marked) if isinstance(source, str) else list(source)
        if len(wanted) != len(marked):
            problems.append(f"{name}: {len(marked)} panels, FIGURE_SOURCES names {len(wanted)}")
            continue
        for i, (what, mark) in enumerate(zip(wanted, marked, strict=True)):
            panel = f"panel {'abcdefghijklmnopqrstuvwxyz'[i]}" if len(marked) > 1 else "the panel"
            if what == "synthetic" and not mark:
                problems.append(f"{name}: {panel} is drawn from the synthetic stand-in, but has "
                                "no SYNTHETIC mark (squeal.plotting.mark_synthetic)")
            elif what != "synthetic" and mark:
                problems.append(f"{name}: {panel} is not drawn from the stand-in, but is "
                                "marked SYNTHETIC")
    return problems


def run_chapter(name: str, parameters: dict | None = None) -> dict:
    """Execute the chapter, check that every figure it draws keeps the book's figure rules
    (``squeal.plotting.figure_problems``: legible at the book's column width, panel letters,
    no axis offsets) and that its glued figures carry the SYNTHETIC mark exactly when drawn
    from the stand-in (:func:`synthetic_mark_problems`), and return its glued values."""
    notebook = execute_chapter(name, parameters)
    problems = figure_problems(figures(notebook))
    assert not problems, f"{name}: figures breaking the figure rules:\n" + "\n".join(problems)
    records = {glue_name: png_text_record(base64.b64decode(png))
               for glue_name, png in _glued(notebook, "image/png")}
    problems = synthetic_mark_problems(records)
    assert not problems, f"{name}: SYNTHETIC marks:\n" + "\n".join(problems)
    return glued_values(notebook)
