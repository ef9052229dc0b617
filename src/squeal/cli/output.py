"""What the subcommands print or write besides the library's result objects: the note on
synthetic input, one report as text or JSON, and the Figure-7 plot of ``squeal fit --plot``."""

from __future__ import annotations

import json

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


def is_simulated(passes_path) -> bool:
    """A ``squeal simulate`` campaign's truth.json beside the passes (read without importing
    the generator, which is slow to import)."""
    from squeal.io import manifest

    return manifest.truth_beside(passes_path) is not None


def write_fit_plot(fit, path: str, holdout=None, synthetic: bool = False) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from squeal import plotting

    plotting.use_book_style()
    if holdout is None:
        ax = plotting.plot_field_fit(fit, synthetic=synthetic)
    else:
        from squeal.stats import diagnostics

        score, test = holdout
        fig, (ax, ax_cal) = plt.subplots(1, 2, figsize=(11, 4.2))
        plotting.plot_field_fit(fit, ax=ax, synthetic=synthetic)
        ax.set_title(f"fit: days before {score.holdout_from}")
        table = diagnostics.calibration_table(test, diagnostics.fit_probability(fit, test))
        plotting.plot_calibration(table, ax=ax_cal,
                                  label=f"{score.n_days} held-out days, groups of similar P")
        ax_cal.set_title(f"calibration: days from {score.holdout_from} on")
        if synthetic:
            plotting.mark_synthetic(ax_cal)
    from squeal.io import safeio

    try:
        with safeio.atomic_output(path, "wb") as f:
            if plot_format(path) == "png":  # with the figure's text-size record
                f.write(plotting.figure_png(ax.figure, dpi=plt.rcParams["savefig.dpi"])[0])
            else:
                ax.figure.savefig(f, format=plot_format(path), bbox_inches="tight")
    except ValueError as err:
        raise SquealError(f"{path}: cannot write the plot: {err}") from None
    finally:
        plt.close(ax.figure)


def plot_format(path: str) -> str:
    """The image format named by the plot file's suffix (png, pdf, svg, ...), else an error."""
    import matplotlib
    from matplotlib.backend_bases import FigureCanvasBase

    matplotlib.use("Agg")
    suffix = path.rsplit(".", 1)[-1].lower() if "." in path.rsplit("/", 1)[-1] else ""
    formats = FigureCanvasBase.get_supported_filetypes()
    if suffix not in formats:
        raise SquealError(f"--plot {path}: name the file with an image suffix "
                          f"({', '.join(sorted(formats))})")
    return suffix
