"""``squeal report``: the paper's analysis of a user's curve (or network) as one HTML file.

The report is a notebook, ``template.md`` beside this module (MyST markdown, converted by
jupytext when the report is made; no ``.ipynb`` is kept), executed by papermill with the
command's options as its parameters (:func:`execute`). Its cells call
:mod:`squeal.report.contents` (the library's own analyses) and display what
:mod:`squeal.report.show` makes of them; :mod:`squeal.report.render` turns the executed notebook
into one self-contained HTML page, and :mod:`squeal.report.pdf` prints that page with Chromium,
as the book's PDF is printed.

An error of the user's input inside the notebook (a :class:`squeal.errors.SquealError`, e.g. a
bad row of the passes) reaches the command as the same one-line error ``squeal fit`` gives.
"""

from __future__ import annotations

import os
from pathlib import Path

from squeal.errors import SquealError

TEMPLATE = Path(__file__).with_name("template.md")

#: The kernel that executes the report notebook (ipykernel's, this same Python), and how long
#: it may take to start [s] (a busy machine: papermill's default of 60 s was not always enough).
KERNEL, KERNEL_START_S = "python3", 300


class ReportFailed(RuntimeError):
    """The report notebook failed for a reason that is not the user's input (a bug)."""


def _user_error_names() -> set[str]:
    names, stack = set(), [SquealError]
    while stack:
        cls = stack.pop()
        names.add(cls.__name__)
        stack += cls.__subclasses__()
    return names


def template_notebook():
    """The report notebook (``template.md`` read by jupytext)."""
    import jupytext

    return jupytext.read(TEMPLATE)


def execute(argv, progress: bool = False, cwd=None, timeout_s: int | None = None,
            staged: dict | None = None):
    """Execute the report notebook for ``squeal report ARGV`` (the words of its command line,
    which the notebook parses again: :func:`squeal.report.contents.parse`); return the
    executed notebook (nothing is written).

    ``progress``: papermill's bar (tqdm, on stderr), one step per cell, named by the cell.
    Paths are read relative to ``cwd`` (default: the current folder), so an error names a file
    as the user wrote it. ``staged``: output path -> where the kernel writes it instead
    (:func:`squeal.io.safeio.stage_outputs`; the command commits it with the report).

    Raises
    ------
    squeal.errors.SquealError
        The input's own one-line error, raised in the notebook.
    ReportFailed
        Any other failure of a cell.
    """
    import papermill
    from jupyter_client.kernelspec import NoSuchKernel
    from papermill.exceptions import PapermillExecutionError

    bar = {"desc": "squeal report", "unit": "step", "leave": False} if progress else False
    try:
        return papermill.execute_notebook(
            template_notebook(), None,
            parameters={"argv": [str(a) for a in argv], "staged": dict(staged or {})},
            kernel_name=KERNEL, progress_bar=bar, cwd=str(cwd or os.getcwd()),
            execution_timeout=timeout_s, start_timeout=KERNEL_START_S, log_output=False,
            # the kernel's own log is not the user's business (that its local sockets are not
            # encrypted; on a busy machine, the interrupt that ends a kernel slow to shut down):
            # a cell's error reaches the command through papermill
            extra_arguments=["--IPKernelApp.log_level=CRITICAL"])
    except NoSuchKernel:
        raise SquealError(f"report: no Jupyter kernel {KERNEL!r} to execute the report "
                          "notebook (pip install ipykernel)") from None
    except PapermillExecutionError as err:
        if err.ename in _user_error_names():
            raise SquealError(err.evalue) from None
        if err.ename == "KeyboardInterrupt":
            raise KeyboardInterrupt from None
        raise ReportFailed(f"the report notebook failed in cell {err.exec_count}: "
                           f"{err.ename}: {err.evalue}") from None


def write_html(notebook, title: str, path) -> None:
    """The executed notebook as one self-contained HTML file at ``path`` (atomically)."""
    from squeal.io import safeio
    from squeal.report import render

    page = render.notebook_html(notebook, title)
    with safeio.atomic_output(path, "w") as f:
        f.write(page)
