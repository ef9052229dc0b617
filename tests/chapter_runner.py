"""Execute a MyST chapter as a notebook (jupytext + papermill) and read its glued values.

Used by the per-chapter tests. A chapter is executed once per test run, at the book's own
parameters:

- under ``make test`` the book is built first, and :data:`EXECUTED_ENV` names the folder where
  ``jupyter-book build`` kept each executed chapter (``_build/jupyter_execute/chapters``: the
  notebook, and its glued outputs in ``<name>.glue.json``): :func:`run_chapter` reads those, after
  checking that their code cells are the chapter's current ones;
- without it (a chapter's tests run on their own), :func:`run_chapter` executes the chapter
  with papermill, once per process.

A run with other parameters (the tests that a parameters cell drives the results) is always
executed with papermill. Executed notebooks are written under ``_build/papermill/``, one file
per chapter, parameters and test process.

Every chapter a test runs is also held to the book's figure rules: legible text, one
panel-letter style and no axis offsets (``squeal.plotting.figure_problems``), the SYNTHETIC
mark on exactly the panels of glued figures drawn from the synthetic stand-in
(:data:`FIGURE_SOURCES`), no E-notation ("2.2e-04") in what a reader sees: the outputs of
its cells and the numbers glued into its prose (:func:`e_notation_problems`), and no result's
report printed as text (:func:`summary_text_problems`).
"""

from __future__ import annotations

import ast
import base64
import hashlib
import html
import json
import os
import re
from pathlib import Path

import jupytext
import nbformat
import papermill

from squeal.paths import BUILD, CHAPTERS
from squeal.plotting import figure_problems, png_text_record

OUTPUT = BUILD / "papermill"
SCRAPBOOK_KEY = "scrapbook"
#: Environment variable: the folder of the chapters the book build executed (set by
#: ``make test``, which builds the book before the tests).
EXECUTED_ENV = "SQUEAL_EXECUTED_CHAPTERS"
#: Chapters already executed (or read) in this process, at the book's parameters.
_EXECUTED: dict[str, nbformat.NotebookNode] = {}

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
    "fig_speed_threshold": "synthetic", "fig_rail_rh": "synthetic",
    "fig_network_forest": "synthetic", "fig_network_simultaneous": "synthetic",
    # Part III
    "fig_scaling": "other", "fig_ci_phases": "other",
}


def chapter_path(name: str) -> Path:
    return CHAPTERS / f"{name}.md"


def chapter_parameters(name: str) -> dict:
    """The assignments of the chapter's ``parameters`` cell: the book's parameters."""
    cell = next(c for c in jupytext.read(chapter_path(name)).cells
                if "parameters" in c.metadata.get("tags", []))
    values = {}
    for node in ast.parse(cell.source).body:
        if isinstance(node, ast.Assign):
            value = ast.literal_eval(node.value)
            for target in node.targets:
                if isinstance(target, ast.Tuple):  # a, b = 1, 2
                    values.update(zip((t.id for t in target.elts), value, strict=True))
                else:
                    values[target.id] = value
    return values


def execute_chapter(name: str, parameters: dict | None = None, timeout_s: int = 600):
    """Run ``chapters/<name>.md`` top to bottom; return the executed notebook.

    Any cell error raises ``papermill.PapermillExecutionError``.
    """
    return execute_myst(chapter_path(name), parameters, cwd=CHAPTERS, timeout_s=timeout_s)


def execute_myst(path: Path, parameters: dict | None = None, cwd: Path | None = None,
                 timeout_s: int = 600, name: str | None = None):
    """Run a MyST notebook (a chapter, or the report template in the package) top to bottom
    in ``cwd`` (default: its folder), as a chapter is run; return the executed notebook (kept
    as ``_build/papermill/<name>.ipynb``, ``name`` default the file's stem, with a suffix for
    other parameters than the notebook's own and for each pytest-xdist worker, so that two
    runs at once never write the same file)."""
    path = Path(path)
    name = name or path.stem
    if parameters:
        key = json.dumps(parameters, sort_keys=True, default=str).encode()
        name += "-" + hashlib.sha256(key).hexdigest()[:10]
    worker = os.environ.get("PYTEST_XDIST_WORKER")
    if worker:
        name += f"-{worker}"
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


def book_executed_chapter(name: str, folder: Path):
    """The chapter as the book build executed it, from ``folder`` (its ``<name>.ipynb``), with
    the outputs it glued (kept apart by myst-nb, in ``<name>.glue.json``) appended as the
    outputs of one last code cell, where :func:`glued_values` and :func:`figures` find them.

    The build must be of the chapter as it is now: its code cells are compared with the
    chapter's source."""
    folder = Path(folder)
    notebook_path = folder / f"{name}.ipynb"
    if not notebook_path.is_file():
        raise FileNotFoundError(f"{notebook_path}: not built ({EXECUTED_ENV}={folder}; "
                                "build the book first: make book)")
    notebook = nbformat.read(notebook_path, as_version=4)
    built = [c.source for c in notebook.cells if c.cell_type == "code"]
    current = [c.source for c in jupytext.read(chapter_path(name)).cells
               if c.cell_type == "code"]
    if built != current:
        raise AssertionError(f"{notebook_path} was executed from other code cells than "
                             f"{chapter_path(name)} has now: build the book again (make book)")
    glue_path = folder / f"{name}.glue.json"
    glued = json.loads(glue_path.read_text()) if glue_path.is_file() else {}
    cell = nbformat.v4.new_code_cell(source=f"# the outputs glued ({glue_path.name})")
    cell.outputs = [nbformat.from_dict(output) for output in glued.values()]
    notebook.cells.append(cell)
    return notebook


def executed_chapter(name: str):
    """The chapter executed at the book's parameters: read from the book build when
    :data:`EXECUTED_ENV` is set (:func:`book_executed_chapter`), else executed with papermill;
    once per process either way."""
    if name not in _EXECUTED:
        folder = os.environ.get(EXECUTED_ENV)
        _EXECUTED[name] = (book_executed_chapter(name, Path(folder)) if folder
                           else execute_chapter(name))
    return _EXECUTED[name]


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
            data = output.get("data", {})
            # papermill keeps the glued data under the prefixed type, myst-nb under the type
            data = data.get(meta.get("mime_prefix", "") + mime, data.get(mime))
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
    the chapter executed at the book's parameters (:func:`executed_chapter`)."""
    return {glue_name: png_text_record(base64.b64decode(png))
            for glue_name, png in _glued(executed_chapter(name), "image/png")}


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


def prose_lines(text: str):
    """(line number, text) of the Markdown prose: no front matter, code cells, literal blocks
    or display math; glued values, roles, inline code and inline math removed. Directives
    (admonitions, glued figures) are prose: their captions and bodies are read."""
    in_block, fence, in_math, directives = False, "", False, 0
    lines = text.splitlines()
    start = lines.index("---", 1) + 1 if lines and lines[0] == "---" else 0
    for number, line in enumerate(lines[start:], start + 1):
        stripped = line.strip()
        if in_block:
            in_block = not (stripped.startswith(fence) and stripped.strip(fence[0]) == "")
            continue
        opening = re.match(r"^(`{3,}|:{3,})(\{[^}]*\})?", stripped)
        if opening:
            marks, directive = opening.groups()
            if directive in ("{code-cell}", "{math}") or (directive is None and (
                    not directives or stripped != marks)):
                in_block, fence = True, marks  # a code cell, display math, a literal block
            elif directive:
                directives += 1
            else:
                directives -= 1  # the end of a directive
            continue
        if stripped.startswith("$$"):
            in_math = in_math != (not (stripped.endswith("$$") and len(stripped) > 2))
            continue
        if in_math:
            continue
        line = re.sub(r"\{[a-z:-]+\}`[^`]*`", " ", line)  # glue, eq, numref, ref, cite ...
        line = re.sub(r"`[^`]*`", " ", line)
        line = re.sub(r"\$[^$]*\$", " ", line)
        yield number, line


#: A number in E-notation: ``2.2e-04``, ``1E5``, ``-3.1e+07`` (not inside a word or a name).
E_NOTATION = re.compile(r"(?<![\w.])[-\u2212]?\d+(?:\.\d*)?[eE][+\-\u2212]?\d+(?![\w.])")
#: A number glued into the prose: {glue:text}`name` or {glue:text}`name:format`.
GLUE_TEXT = re.compile(r"\{glue:text\}`([\w-]+)(?::([^`]*))?`")
HIDDEN_OUTPUT_TAGS = {"remove-cell", "remove-output"}


def _shown_text(output) -> str:
    """The text a reader sees of one cell output: a stream, an error, the HTML's text (tags,
    styles and scripts removed) or else the plain text; nothing of images."""
    if output.get("output_type") == "stream":
        return output.get("text", "")
    if output.get("output_type") == "error":
        return "\n".join(output.get("traceback", []))
    data = output.get("data", {})
    if "text/html" in data:
        page = re.sub(r"<(style|script)\b.*?</\1>", " ", data["text/html"], flags=re.S)
        return html.unescape(re.sub(r"<[^>]+>", " ", page))
    return data.get("text/plain", "")


def e_notation_problems(notebook, source: str) -> list[str]:
    """One line per number in E-notation that a reader of the chapter would see: in the shown
    output of a code cell (not a glue, not a cell whose output is removed) or in a glued number
    of the prose (``source``, the chapter's MyST text), formatted as its role asks."""
    problems = []
    for number, cell in enumerate(notebook.cells):
        if cell.cell_type != "code" or HIDDEN_OUTPUT_TAGS & set(cell.metadata.get("tags", [])):
            continue
        for output in cell.get("outputs", []):
            if output.get("metadata", {}).get(SCRAPBOOK_KEY):
                continue  # a glue: checked where the prose shows it
            for match in E_NOTATION.finditer(_shown_text(output)):
                problems.append(f"cell {number} output: {match.group(0)!r}")
    values = glued_values(notebook)
    for match in GLUE_TEXT.finditer(source):
        name, spec = match.groups()
        if name not in values:
            continue
        value = values[name]
        try:
            text = format(value, spec) if spec else str(value)
        except (TypeError, ValueError):
            text = str(value)
        if E_NOTATION.search(text):
            problems.append(f"{match.group(0)} shows {text!r}")
    return problems


#: The text form of a result's report (``squeal.results.Summary``): a title underlined by "=".
SUMMARY_TEXT = re.compile(r"^\S[^\n]*\n=+\s*$", re.M)


def summary_text_problems(notebook) -> list[str]:
    """One line per shown cell output that is a result's report as plain text (``print(r)``,
    ``r.summary()``): a chapter shows a result by its ``_repr_html_`` or ``to_frame()``."""
    problems = []
    for number, cell in enumerate(notebook.cells):
        if cell.cell_type != "code" or HIDDEN_OUTPUT_TAGS & set(cell.metadata.get("tags", [])):
            continue
        for output in cell.get("outputs", []):
            text = (output.get("text", "") if output.get("output_type") == "stream"
                    else "" if "text/html" in output.get("data", {})
                    else output.get("data", {}).get("text/plain", ""))
            match = SUMMARY_TEXT.search(text)
            if match:
                problems.append(f"cell {number} output: {match.group(0).splitlines()[0]!r}")
    return problems


def run_chapter(name: str, parameters: dict | None = None) -> dict:
    """The chapter executed -- at the book's parameters, :func:`executed_chapter`; with other
    ``parameters``, by papermill -- checked that every figure it draws keeps the book's figure
    rules (``squeal.plotting.figure_problems``: legible at the book's column width, panel
    letters, no axis offsets), that its glued figures carry the SYNTHETIC mark exactly when
    drawn from the stand-in (:func:`synthetic_mark_problems`), that no number a reader sees is
    in E-notation (:func:`e_notation_problems`) and that no result is shown as its text report
    (:func:`summary_text_problems`); its glued values."""
    notebook = execute_chapter(name, parameters) if parameters else executed_chapter(name)
    problems = figure_problems(figures(notebook))
    assert not problems, f"{name}: figures breaking the figure rules:\n" + "\n".join(problems)
    records = {glue_name: png_text_record(base64.b64decode(png))
               for glue_name, png in _glued(notebook, "image/png")}
    problems = synthetic_mark_problems(records)
    assert not problems, f"{name}: SYNTHETIC marks:\n" + "\n".join(problems)
    problems = e_notation_problems(notebook, chapter_path(name).read_text())
    assert not problems, f"{name}: E-notation a reader sees:\n" + "\n".join(problems)
    problems = summary_text_problems(notebook)
    assert not problems, f"{name}: a result's report as text:\n" + "\n".join(problems)
    return glued_values(notebook)
