"""Figures of a network fit (:class:`squeal.analysis.network_analysis.NetworkFit`): one Figure 7
analogue per site and the pooled beta against each site's own."""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np

from squeal.plotting.field_fit import plot_site_fit
from squeal.plotting.style import book_axes, mark_synthetic, signed_text

#: Most sites :func:`plot_network_fit` draws a panel for (a figure of more is no longer read).
MAX_PLOT_SITES = 24


def plot_pooled_beta(network_fit, ax=None, synthetic: bool = False):
    """Each site's beta of eq (16) with its interval, one row per site, beside the pooled
    model's common beta and its interval (a band) and the paper's beta (dotted).

    Sites without a fit are listed with "no fit" and no point.
    """
    from squeal.models import PAPER_MODEL

    ax = book_axes(ax)
    if synthetic:
        mark_synthetic(ax)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    sites = list(network_fit.network.sites)
    y = np.arange(len(sites))[::-1]
    labelled = False
    for yi, s in zip(y, sites, strict=True):
        f = network_fit.site_fits.get(s)
        if f is None:
            ax.annotate("no fit", (0.02, yi), xycoords=("axes fraction", "data"), va="center",
                        fontsize=9, color="0.35")
            continue
        if f.fit.beta_ci is not None:
            ax.hlines(yi, *f.fit.beta_ci, color=colors[0], linewidth=1.4)
        ax.plot(f.fit.beta, yi, "o", color=colors[0], label=None if labelled else
                f"each site alone ({100 * f.fit.confidence:g} % interval)")
        labelled = True
    pool = network_fit.pooled
    if pool is not None:
        if pool.beta_ci is not None:
            ax.axvspan(*pool.beta_ci, color=colors[1], alpha=0.25, linewidth=0)
        ax.axvline(pool.beta, color=colors[1], linewidth=1.4,
                   label=f"pooled β = {signed_text(pool.beta, 3)} ({100 * pool.confidence:g} % "
                         "interval shaded)")
    ax.axvline(PAPER_MODEL.beta, color="0.3", linestyle=":", linewidth=1.2,
               label=f"paper's β = {signed_text(PAPER_MODEL.beta)}")
    ax.set_yticks(y, sites)
    ax.set_ylim(-0.8, len(sites) - 0.2 + 0.9)  # room for the legend above the first row
    ax.set_xlabel("β of eq (16) [-]")
    ax.set_title("pooled β and each site's")
    ax.legend(loc="upper left", fontsize=9, ncols=1, frameon=True, framealpha=0.9,
              edgecolor="none")
    return ax


def plot_network_fit(network_fit, synthetic: bool = False, ncols: int = 3):
    """One panel per site (:func:`squeal.plotting.plot_site_fit`: its bins, fitted curve and
    the paper's curve at its own speeds, titled with its name) and a last panel of the pooled
    beta (:func:`plot_pooled_beta`). At most :data:`MAX_PLOT_SITES` sites.

    Returns
    -------
    matplotlib.figure.Figure
    """
    sites = list(network_fit.network.sites)
    if len(sites) > MAX_PLOT_SITES:
        raise ValueError(f"{len(sites)} sites: a figure draws at most {MAX_PLOT_SITES}")
    n_panels = len(sites) + 1
    ncols = max(1, min(ncols, n_panels))
    nrows = math.ceil(n_panels / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(5.2 * ncols, 4.2 * nrows), squeeze=False,
                             layout="constrained")
    flat = list(axes.ravel())
    for ax, s in zip(flat, sites, strict=False):
        f = network_fit.site_fits.get(s)
        if f is None:
            ax.set_axis_off()
            reason = network_fit.site_errors.get(s, "")
            ax.text(0.5, 0.5, f"{s}: no fit\n{reason[:80]}", ha="center", va="center",
                    transform=ax.transAxes, fontsize=9, wrap=True)
            continue
        plot_site_fit(f, ax=ax, site=s, synthetic=synthetic)
        ax.legend(loc="upper left", fontsize=8)
    plot_pooled_beta(network_fit, ax=flat[len(sites)], synthetic=synthetic)
    for ax in flat[n_panels:]:
        ax.set_axis_off()
    return fig
