"""What the subcommands print or write besides the library's result objects: the note on
synthetic input, one report as text or JSON, the account on standard error, the rejects file
and the Figure-7 plot of ``squeal fit --plot``.

Results go to standard output, everything else (the account, notes) to standard error through
:func:`say`: a closed standard error drops those lines, never sends them into the result.
"""

from __future__ import annotations

import json
import sys

from squeal.errors import SquealError

SYNTHETIC_NOTE = ("note: these passes were made by 'squeal simulate' (truth.json beside them): "
                  "SYNTHETIC data, not field data")


def print_report(as_json: bool, record: dict, lines, synthetic: bool,
                 note: str = SYNTHETIC_NOTE) -> None:
    """Print one result on stdout: ``record`` as one strict JSON object (``--json``), else the
    note on synthetic input (when ``synthetic``) and then each of ``lines``."""
    if as_json:
        print(json.dumps(record, allow_nan=False))
        return
    if synthetic:
        print(note)
    for line in lines:
        print(line)


def say(text) -> None:
    """Print ``text`` (a line, or an object's text) on standard error; nothing if it is closed
    (``2>&-``: Python's ``print`` would otherwise write it to standard output)."""
    if sys.stderr is not None:
        print(text, file=sys.stderr)


def is_simulated(passes) -> bool:
    """A ``squeal simulate`` campaign's truth.json beside the passes (a path, or the list
    ``--passes`` gives: beside any of them), read without importing the generator, which is
    slow to import."""
    from squeal.io import manifest

    paths = [passes] if isinstance(passes, (str, bytes)) or not hasattr(passes, "__iter__") \
        else list(passes)
    return any(manifest.truth_beside(p) is not None for p in paths)


def site_name(passes) -> str:
    """The name a one-site figure or report gives a site read from files: the passes path as
    given (the first of several, with how many more)."""
    from squeal.io.inputs import specs_of

    paths = list(specs_of(passes))  # an InputPaths is text, the paths joined: not one path
    first = str(paths[0]) if paths else "?"
    return first if len(paths) <= 1 else f"{first} and {len(paths) - 1} more"


def write_fit_plot(site_fit, path: str, site: str, synthetic: bool = False) -> None:
    """``squeal fit --plot``: the Figure 7 analogue of one site (a
    :class:`squeal.analysis.site.SiteFit`, :func:`squeal.plotting.plot_site_fit`), titled
    ``site``; with held-out days, beside it the calibration of those days
    (:func:`squeal.plotting.plot_holdout_calibration`)."""
    plt, plotting = _pyplot()
    if site_fit.holdout is None:
        ax = plotting.plot_site_fit(site_fit, site=site, synthetic=synthetic)
    else:
        score = site_fit.holdout
        fig, (ax, ax_cal) = plt.subplots(1, 2, figsize=(12, 4.6))
        plotting.plot_site_fit(site_fit, ax=ax, synthetic=synthetic)
        ax.set_title(f"{site}: fit of the days before {score.holdout_from}")
        plotting.plot_holdout_calibration(site_fit, ax=ax_cal, synthetic=synthetic)
        ax_cal.set_title(f"{site}: calibration, days from {score.holdout_from} on")
    save_figure(ax.figure, path)


def write_network_plot(network_fit, path: str, synthetic: bool = False) -> None:
    """``squeal fit --by site --plot``: one panel per site and the pooled beta
    (:func:`squeal.plotting.plot_network_fit`)."""
    _, plotting = _pyplot()
    save_figure(plotting.plot_network_fit(network_fit, synthetic=synthetic), path)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from squeal import plotting

    plotting.use_book_style()
    return plt, plotting


def save_figure(fig, path: str) -> None:
    """Write ``fig`` to ``path`` atomically, in the format its suffix names (a PNG with the
    book's text-size record), and close it."""
    import matplotlib.pyplot as plt

    from squeal import plotting
    from squeal.io import safeio

    try:
        with safeio.atomic_output(path, "wb") as f:
            if plot_format(path) == "png":  # with the figure's text-size record
                f.write(plotting.figure_png(fig, dpi=plt.rcParams["savefig.dpi"])[0])
            else:
                fig.savefig(f, format=plot_format(path), bbox_inches="tight")
    except ValueError as err:
        raise SquealError(f"{path}: cannot write the plot: {err}") from None
    finally:
        plt.close(fig)


#: The image formats ``--plot`` writes, by the file name's suffix: those matplotlib writes by
#: itself (no LaTeX, which pgf needs to measure text, and no other program).
PLOT_FORMATS = ("eps", "jpeg", "jpg", "pdf", "png", "ps", "svg", "svgz", "tif", "tiff", "webp")


def plot_format(path: str) -> str:
    """The image format named by the plot file's suffix (:data:`PLOT_FORMATS`, any case), else
    a one-line error."""
    name = str(path).rsplit("/", 1)[-1]
    suffix = name.rsplit(".", 1)[-1].lower() if "." in name else ""
    if suffix not in PLOT_FORMATS:
        why = f"{suffix} is not an image format squeal writes; " if suffix else ""
        raise SquealError(f"--plot {path}: {why}name the file with an image suffix "
                          f"({', '.join(PLOT_FORMATS)})")
    return suffix
