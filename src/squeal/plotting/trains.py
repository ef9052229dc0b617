"""The R^2 of synthetic campaigns that run trains (the field-fit chapter's R^2 figure)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import NullFormatter

from squeal.plotting.style import label_panels, mark_synthetic


def plot_r2_trains(r2_by_campaign: dict, sensitivities: dict, r2_paper: float,
                   r2_standin: float, years: float, synthetic: bool = False):
    """R^2 of synthetic campaigns against the paper's: its distribution (panel a) and what
    moves it (one panel per entry of ``sensitivities``).

    Parameters
    ----------
    r2_by_campaign : dict
        Label -> array of R^2 (bins fit, Pearson) over synthetic campaigns, drawn as
        cumulative distributions against R^2 (panel a).
    sensitivities : dict
        Panel title -> (table, x label, log x axis): a :func:`squeal.studies.r2study.
        r2_sensitivity` table (``value``, ``median``, ``p05``, ``p95``), drawn as the median and
        the 5-95 % band against ``value``.
    r2_paper, r2_standin : float
        The paper's R^2 and the stand-in's, drawn as lines.
    years : float
        Campaign length of the sensitivity panels [years].
    synthetic : bool
        The campaigns are synthetic: mark every panel "SYNTHETIC".

    Returns
    -------
    matplotlib.figure.Figure
    """
    n = 1 + len(sensitivities)
    columns = 2
    rows = (n + 1) // columns
    fig, axes = plt.subplots(rows, columns, figsize=(9.0, 3.6 * rows), squeeze=False)
    axes = axes.ravel()
    ax = axes[0]
    for label, r2 in r2_by_campaign.items():
        values = np.sort(np.asarray(r2, dtype=float))
        ax.step(values, np.arange(1, values.size + 1) / values.size, where="post", label=label)
    ax.axvline(r2_paper, color="0.2", linestyle="--", label=f"paper: R² = {r2_paper:.2f}")
    ax.axvline(r2_standin, color="C3", linestyle=":", label="the stand-in")
    ax.set_xlim(0.0, 1.0)
    ax.set_ylim(0.0, 1.02)
    ax.set_xlabel("R² (squared correlation of bin means and model) [-]")
    ax.set_ylabel("Share of campaigns at or below [-]")
    ax.legend(loc="upper left", fontsize=9, frameon=True, framealpha=0.9, edgecolor="none")
    ax.set_title("R² of synthetic campaigns", loc="left")
    for k, (title, (table, xlabel, log_x)) in enumerate(sensitivities.items()):
        ax = axes[k + 1]
        x = table["value"].to_numpy(float)
        ax.fill_between(x, table["p05"], table["p95"], alpha=0.3, label="5–95 % of campaigns")
        ax.plot(x, table["median"], "o-", label="median")
        ax.axhline(r2_paper, color="0.2", linestyle="--", label=f"paper: R² = {r2_paper:.2f}")
        if log_x:
            ax.set_xscale("log")
            ax.set_xticks(x, [f"{v:g}" for v in x])
            ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_ylim(0.0, 1.0)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(f"R² of {years:g}-year campaigns [-]")
        ax.set_title(title, loc="left")
        if k == 0:
            ax.legend(loc="lower right", fontsize=9)
    for ax in axes[n:]:
        ax.set_visible(False)
    label_panels(axes[:n])
    if synthetic:
        for ax in axes[:n]:
            mark_synthetic(ax)
    fig.tight_layout()
    return fig
