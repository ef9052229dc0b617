"""Figures of the field fit (squeal.stats.fitting, squeal.io.daytable, squeal.studies.recovery):
Figure 5's
days, Figure 6's friction law, Figure 7's bins with the fitted and published curves, and the
R^2 of synthetic campaigns."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from squeal.plotting.style import book_axes, label_panels, mark_synthetic, signed_text


def plot_friction_vs_humidity(rh_percent, mu, ax=None, label="eq (14)", points=None,
                              points_label=None, **line_kwargs):
    """Draw the friction coefficient against relative humidity (the paper's Figure 6).

    Parameters
    ----------
    rh_percent, mu : array_like
        The line: relative humidity [%] and friction coefficient [-].
    points : tuple of array_like, optional
        Measured (rh_percent, mu) points to draw beside the line, e.g. a source's data.
    """
    ax = book_axes(ax)
    ax.plot(np.asarray(rh_percent), np.asarray(mu), label=label, **line_kwargs)
    if points is not None:
        ax.plot(np.asarray(points[0]), np.asarray(points[1]), "o", label=points_label)
    ax.set_xlabel("Relative humidity H [%]")
    ax.set_ylabel("Friction coefficient μ [-]")
    ax.set_xlim(0, 100)
    return ax


def plot_binned_squeal_probability(bins, ax=None, label="binned daily fraction (mean)",
                                   color=None, show_counts: bool = True,
                                   synthetic: bool = False):
    """Draw the bin means of the daily squeal fraction with their confidence intervals.

    Means are drawn at each bin's mean RH; the interval ends are marked with triangles, as in
    the paper's Figure 7. Bins of a single day (no interval) are drawn as open circles, and
    each bin's number of days is written along the bottom of the axes.

    Parameters
    ----------
    bins : pandas.DataFrame
        From :func:`squeal.stats.fitting.humidity_bins` (``rh_mean``, ``p_mean``, ``ci_lo``,
        ``ci_hi``, ``n_days``).
    synthetic : bool
        The bins come from synthetic data: mark the panel "SYNTHETIC" (:func:`mark_synthetic`).
    """
    ax = book_axes(ax)
    if synthetic:
        mark_synthetic(ax)
    color = color or plt.rcParams["axes.prop_cycle"].by_key()["color"][0]
    full = bins[bins["n_days"] >= 2]
    single = bins[bins["n_days"] == 1]
    ax.vlines(full["rh_mean"], full["ci_lo"], full["ci_hi"], color=color, linewidth=1.0)
    ax.plot(full["rh_mean"], full["ci_hi"], "^", color=color, markersize=5,
            label="95 % confidence interval")
    ax.plot(full["rh_mean"], full["ci_lo"], "v", color=color, markersize=5)
    ax.plot(full["rh_mean"], full["p_mean"], "o", color=color, label=label)
    if len(single):
        ax.plot(single["rh_mean"], single["p_mean"], "o", mfc="none", color=color,
                label="bin of one day (no interval)")
    if show_counts:
        filled = bins[bins["n_days"] > 0]
        ax.annotate("days per bin:", (0.0, 0.0), xycoords="axes fraction", xytext=(3, 12),
                    textcoords="offset points", fontsize=9, color="0.35")
        for rh, n in zip(filled["rh_mean"], filled["n_days"], strict=True):
            ax.annotate(f"{n}", (rh, 0.0), xycoords=("data", "axes fraction"),
                        xytext=(0, 3), textcoords="offset points", ha="center",
                        fontsize=9, color="0.35")
    ax.set_xlabel("Relative humidity H [%]")
    ax.set_ylabel("P(squeal per axle pass) [-]")
    ax.set_xlim(0, 100)
    return ax


def plot_field_fit(fit, ax=None, paper_curve: bool = True, n_points: int = 201,
                   synthetic: bool = False, site: str | None = None,
                   paper_speeds_kmh: tuple[float, float] | None = None):
    """A Figure-7-style plot: bin means with 95 % intervals, the fitted model and, for
    reference, the paper's published curve (eqs 14-16).

    The vertical range is set by the curves, the bin means and the intervals narrower than
    their mean; wider intervals (bins of very few days) run off the top.

    Parameters
    ----------
    fit : squeal.stats.fitting.SquealFit
        The fit to draw.
    paper_curve : bool
        Also draw P from the paper's eq (16) (alpha = 1.19, beta = -1.20, the paper's eq 14).
    synthetic : bool
        The fit is of synthetic data: mark the panel "SYNTHETIC" (:func:`mark_synthetic`).
    site : str, optional
        The site's name, the panel's title.
    paper_speeds_kmh : (float, float), optional
        Mean and sd of the speeds [km/h] at which the paper's curve is drawn (kappa of eq 15):
        the site's own passes for a site's figure (:func:`plot_site_fit`); default the
        paper's (37.2 and 14.3 km/h). The legend says which.
    """
    from squeal import models

    ax = plot_binned_squeal_probability(fit.bins, ax=ax, synthetic=synthetic)
    rh = np.linspace(0.0, 100.0, n_points)
    p_fit = fit.probability(rh)
    ax.plot(rh, p_fit, label=f"fitted model ({fit.method}): "
            f"α = {signed_text(fit.alpha)}, β = {signed_text(fit.beta)}")
    tops = [np.max(p_fit), np.nanmax(fit.bins["p_mean"])]
    if paper_curve:
        paper = models.PAPER_MODEL
        if paper_speeds_kmh is None:
            mean, sd = paper.mean_speed_kmh, paper.sd_speed_kmh
            where = "the paper's speeds"
        else:
            mean, sd = (float(v) for v in paper_speeds_kmh)
            where = "this site's speeds"
        p_paper = models.squeal_probability_vs_humidity(
            rh, paper.replace(mean_speed_kmh=mean, sd_speed_kmh=sd))
        ax.plot(rh, p_paper, "--",
                label=f"paper's eq (16): α = {signed_text(paper.alpha)}, "
                      f"β = {signed_text(paper.beta)},\n"
                      f" at {where} ({mean:.1f} ± {sd:.1f} km/h)")
        tops.append(np.max(p_paper))
    b = fit.bins
    narrow = b["ci_hi"] - b["p_mean"] < b["p_mean"]
    if narrow.any():
        tops.append(b.loc[narrow, "ci_hi"].max())
    ax.set_ylim(0.0, 1.4 * max(tops))  # room for the legend above the data
    if site is not None:
        ax.set_title(str(site))
    ax.legend(loc="upper left")
    return ax


def plot_site_fit(site_fit, ax=None, site: str | None = None, synthetic: bool | None = None,
                  paper_curve: bool = True):
    """The Figure 7 analogue of one site (:class:`squeal.analysis.site.SiteFit`): its bins and
    fitted curve, titled with the site's name, and the paper's eq (16) drawn at this site's
    own speeds (mean and sd of its used passes, as its kappa, eq 15; the legend says them).

    ``synthetic`` defaults to the fit's own flag (a ``truth.json`` manifest beside the passes:
    :attr:`squeal.analysis.site.SiteFit.synthetic_input`).
    """
    table = site_fit.table
    speeds = None
    if table.n_passes_used > 1:
        speeds = (table.mean_speed_kmh, table.sd_speed_kmh)
    if synthetic is None:
        synthetic = site_fit.synthetic_input
    return plot_field_fit(site_fit.fit, ax=ax, synthetic=synthetic, site=site,
                          paper_speeds_kmh=speeds, paper_curve=paper_curve)


def plot_holdout_calibration(site_fit, ax=None, synthetic: bool | None = None):
    """Calibration of a site's held-out days (:class:`squeal.analysis.site.SiteFit` fitted with
    ``holdout_from``): observed against predicted rate in groups of days of similar P, with
    quasi-binomial intervals at the fit's own dispersion phi (the binomial standard error
    times sqrt(phi), :func:`squeal.stats.diagnostics.calibration_table`); the legend says phi.

    ``synthetic`` defaults to the fit's own flag (its campaign manifest).
    """
    from squeal.plotting.beyond import plot_calibration
    from squeal.stats import diagnostics

    if site_fit.holdout is None:
        raise ValueError("the fit has no held-out days (fit it with holdout_from)")
    fit, score, test = site_fit.fit, site_fit.holdout, site_fit.holdout_days
    phi = fit.dispersion
    quasi = bool(np.isfinite(phi) and phi > 0.0)
    table = diagnostics.calibration_table(test, diagnostics.fit_probability(fit, test),
                                          confidence=fit.confidence,
                                          dispersion=phi if quasi else 1.0)
    level = f"{100 * fit.confidence:g} %"
    how = (f"quasi-binomial {level} intervals:\n binomial SE × √φ, φ = {phi:.3g} (the fit's "
           "dispersion)" if quasi else f"binomial (Wilson) {level} intervals")
    ax = plot_calibration(table, ax=ax, label=f"{score.n_days} held-out days in groups of "
                          f"similar P;\n{how}")
    if site_fit.synthetic_input if synthetic is None else synthetic:
        mark_synthetic(ax)
    return ax


def plot_humidity_and_squeal_over_time(days, axes=None, synthetic: bool = False):
    """Daily mean RH and daily squeal events against date, in two stacked panels (Figure 5).

    Parameters
    ----------
    days : pandas.DataFrame
        The per-day table of :mod:`squeal.io.daytable` (``date``, ``rh_percent``, ``n_squeal``).
    axes : pair of matplotlib Axes, optional
        Top (RH) and bottom (squeal) panels; default: a new figure with a shared date axis.
    synthetic : bool
        The days are synthetic: mark both panels "SYNTHETIC" (:func:`mark_synthetic`).

    Returns
    -------
    tuple of Axes
    """
    import matplotlib.dates as mdates

    if axes is None:
        _, axes = plt.subplots(2, 1, sharex=True, figsize=(7.0, 4.8))
    ax_rh, ax_sq = axes
    if synthetic:
        mark_synthetic(ax_rh)
        mark_synthetic(ax_sq)
    ax_rh.plot(days["date"], days["rh_percent"], lw=0.8)
    ax_rh.set_ylabel("Daily mean RH [%]")
    ax_rh.set_ylim(0, 100)
    ax_sq.plot(days["date"], days["n_squeal"], lw=0.8, color="C1")
    ax_sq.set_ylabel("Squeal events [1/day]")
    ax_sq.set_ylim(bottom=0)
    ax_sq.set_xlabel("Date (local calendar day)")
    locator = mdates.AutoDateLocator(minticks=3, maxticks=8)
    ax_sq.xaxis.set_major_locator(locator)
    ax_sq.xaxis.set_major_formatter(mdates.ConciseDateFormatter(locator))
    return ax_rh, ax_sq


def plot_squeal_events_vs_humidity(days, ax=None, label="one day", synthetic: bool = False,
                                   **scatter_kwargs):
    """Daily squeal events against the day's mean RH, one point per day (Figure 5, right).

    Parameters
    ----------
    days : pandas.DataFrame
        The per-day table (``rh_percent``, ``n_squeal``).
    synthetic : bool
        The days are synthetic: mark the panel "SYNTHETIC" (:func:`mark_synthetic`).
    """
    ax = book_axes(ax)
    if synthetic:
        mark_synthetic(ax)
    kwargs = {"s": 6, "alpha": 0.5, "linewidths": 0} | scatter_kwargs
    ax.scatter(days["rh_percent"], days["n_squeal"], label=label, **kwargs)
    ax.set_xlabel("Daily mean relative humidity H [%]")
    ax.set_ylabel("Squeal events [1/day]")
    ax.set_xlim(0, 100)
    ax.set_ylim(bottom=0)
    return ax


def plot_r2_distribution(r2_by_campaign: dict, sensitivity, r2_paper: float,
                         r2_standin: float, years: float, synthetic: bool = False):
    """R^2 of synthetic campaigns against the paper's, and against the friction scatter (the
    field-fit chapter's last figure).

    Parameters
    ----------
    r2_by_campaign : dict
        Label -> array of R^2 (bins fit, Pearson) over synthetic campaigns, drawn as histograms
        of 1 - R^2 on a log axis (panel a).
    sensitivity : pandas.DataFrame
        :func:`squeal.studies.r2study.r2_scatter_sensitivity`: ``scale``, ``median``, ``p05``,
        ``p95`` (panel b).
    r2_paper, r2_standin : float
        The paper's R^2 and the stand-in's, drawn as lines.
    years : float
        Campaign length of the sensitivity panel [years].
    synthetic : bool
        The campaigns are synthetic: mark both panels "SYNTHETIC" (:func:`mark_synthetic`).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(9.0, 4.0))
    if synthetic:
        mark_synthetic(ax_a)
        mark_synthetic(ax_b)
    misfit = 1.0 - np.concatenate([np.asarray(r, dtype=float) for r in r2_by_campaign.values()])
    edges = np.geomspace(min(misfit.min(), 1 - r2_paper) / 1.5,
                         max(misfit.max(), 1 - r2_paper) * 1.5, 40)
    for (label, r2), alpha in zip(r2_by_campaign.items(), (0.7, 0.6, 0.5), strict=False):
        ax_a.hist(1 - np.asarray(r2, dtype=float), bins=edges, alpha=alpha, label=label)
    ax_a.axvline(1 - r2_paper, color="0.2", linestyle="--", label=f"paper: R² = {r2_paper:.2f}")
    ax_a.axvline(1 - r2_standin, color="C2", linestyle=":", label="the stand-in")
    ax_a.set_xscale("log")
    ax_a.set_xlabel("1 − R² (R²: squared correlation of bin means and model) [-]")
    ax_a.set_ylabel("Synthetic campaigns [-]")
    # An opaque legend: the paper's line must not run through its text.
    ax_a.legend(loc="upper left", fontsize=9, frameon=True, framealpha=0.9, edgecolor="none")
    ax_a.set_title("R² of synthetic campaigns", loc="left")
    ax_b.fill_between(sensitivity["scale"], sensitivity["p05"], sensitivity["p95"], alpha=0.3,
                      label="5–95 % of campaigns")
    ax_b.plot(sensitivity["scale"], sensitivity["median"], "o-", label="median")
    ax_b.axhline(r2_paper, color="0.2", linestyle="--", label=f"paper: R² = {r2_paper:.2f}")
    ax_b.set_xlabel("Day-to-day friction scatter [× the generator's]")
    ax_b.set_ylabel(f"R² of {years:g}-year campaigns [-]")
    ax_b.legend(loc="lower left", fontsize=9)
    ax_b.set_title("R² against friction scatter", loc="left")
    label_panels([ax_a, ax_b])
    fig.tight_layout()
    return fig
