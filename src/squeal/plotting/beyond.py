"""Figures of Part II, beyond the paper: calibration of held-out days (squeal.stats.diagnostics),
RH at the rail against the air's (squeal.analysis.railhumidity)."""

from __future__ import annotations

import numpy as np

from squeal.plotting.style import book_axes, label_panels, mark_synthetic


def plot_calibration(table, ax=None, label="held-out days", synthetic: bool = False):
    """Observed against predicted daily squeal rate, one point per group of days of similar
    predicted P (:func:`squeal.stats.diagnostics.calibration_table`), with the table's intervals
    (binomial Wilson, or quasi-binomial at a dispersion) and the diagonal of perfect
    calibration. ``synthetic=True``: the days are synthetic, the panel is marked "SYNTHETIC"
    (:func:`mark_synthetic`)."""
    ax = book_axes(ax)
    if synthetic:
        mark_synthetic(ax)
    x = table["p_predicted"].to_numpy(float)
    y = table["p_observed"].to_numpy(float)
    err = np.vstack([y - table["ci_lo"].to_numpy(float), table["ci_hi"].to_numpy(float) - y])
    ax.errorbar(x, y, yerr=err, fmt="o", capsize=3, label=label)
    top = 1.1 * max(np.max(x), np.max(table["ci_hi"].to_numpy(float)))
    low = 0.9 * min(np.min(x), np.min(table["ci_lo"].to_numpy(float)))
    ax.plot([low, top], [low, top], "--", color="0.5", label="observed = predicted")
    ax.set_xlabel("predicted P(squeal per axle pass) [-]")
    ax.set_ylabel("observed squeal fraction Σk/Σn [-]")
    # An opaque legend: the diagonal must not run through its text.
    ax.legend(loc="upper left", frameon=True, framealpha=0.9, edgecolor="none")
    return ax


def plot_rail_humidity(study, first_day, n_days: int = 4, axes=None, synthetic: bool = False):
    """Four panels of a :class:`squeal.analysis.railhumidity.RailHumidityStudy`, on ``axes`` (a
    2 x 2 array; a new figure if None), lettered (:func:`label_panels`): (a) half-hourly RH of
    the air and at the rail over ``n_days`` from ``first_day``, (b) the distribution of rail
    minus air RH over every observation, (c) the daily means of both, (d) the fitted daily
    P(squeal) at each.

    ``synthetic=True`` marks every panel "SYNTHETIC" (:func:`mark_synthetic`).
    Returns the axes.
    """
    import matplotlib.pyplot as plt
    import pandas as pd

    if axes is None:
        _, axes = plt.subplots(2, 2, figsize=(9, 7.5), layout="constrained")
    (ax_t, ax_h), (ax_d, ax_p) = axes
    obs = study.observations
    start = pd.Timestamp(first_day)
    shown = obs[(obs["time"] >= start) & (obs["time"] < start + pd.Timedelta(days=n_days))]
    ax_t.plot(shown["time"], shown["air_rh_percent"], label="air (station)")
    ax_t.plot(shown["time"], shown["rh_percent"], label="rail surface")
    ax_t.set_ylabel("relative humidity [%]")
    ax_t.set_xlabel("local time")
    ax_t.tick_params(axis="x", labelrotation=30)
    ax_t.legend(loc="lower left", framealpha=0.9)
    ax_t.set_title(f"{n_days} days, every half hour")
    ax_h.hist(obs["rail_minus_air_rh_percent"], bins=60, color="0.35")
    ax_h.axvline(0.0, color="0.6", ls=":")
    ax_h.set_xlabel("rail minus air relative humidity [% RH]")
    ax_h.set_ylabel("observations")
    ax_h.set_title("every observation")
    days = study.days
    ax_d.plot(days["date"], days["air_rh_percent"], label="air")
    ax_d.plot(days["date"], days["rail_rh_percent"], label="rail surface")
    ax_d.set_ylabel("daily mean relative humidity [%]")
    ax_d.tick_params(axis="x", labelrotation=30)
    ax_d.legend(loc="lower left", framealpha=0.9)
    ax_d.set_title("daily means (what the model uses)")
    ax_p.plot(days["date"], days["p_air"], label="at the air's RH")
    ax_p.plot(days["date"], days["p_rail"], label="at the rail's RH")
    ax_p.set_ylabel("fitted P(squeal per axle pass) [-]")
    ax_p.tick_params(axis="x", labelrotation=30)
    ax_p.legend(loc="upper left")
    ax_p.set_title("daily P(squeal), fitted model")
    label_panels([ax_t, ax_h, ax_d, ax_p])
    if synthetic:
        for ax in (ax_t, ax_h, ax_d, ax_p):
            mark_synthetic(ax)
    return axes
