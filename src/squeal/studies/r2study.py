"""What R^2 campaigns of the paper's size give: its distribution and what moves it.

The paper reports R^2 = 0.87 between its Figure 7's bin means and the fitted model (the squared
Pearson correlation of the bins' mean daily squeal fraction and the model at their mean
humidity, the bins fit). On SYNTHETIC campaigns of the stand-in (:mod:`squeal.studies.synthetic`,
its fast day-level version) whose constants are known, this module draws the distribution of
that R^2 and how it changes with the generator's assumptions -- the day-to-day friction scatter
(:func:`r2_scatter_sensitivity`), the number of trains a day that carry the axle passes and the
spread of speeds within a train (:func:`r2_sensitivity` of :func:`trains_per_day_design`,
``within_train_sd_kmh``) -- each against a reference such as the paper's 0.87 (the share of
campaigns at or above it). Nothing here is fitted to 0.87: the numbers say which assumptions
make the paper's value common and which make it rare.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from functools import partial

import numpy as np
import pandas as pd

from squeal.cache import memo
from squeal.studies import recovery, synthetic


def r2_of_campaigns(design: synthetic.CampaignDesign, n_campaigns: int, n_days: int,
                    kappa: float, seed: int) -> np.ndarray:
    """R^2 (Pearson, bins fit) of ``n_campaigns`` synthetic campaigns of ``design`` of
    ``n_days`` (seeds ``seed``, ...; without dates, as only R^2 is wanted; through
    :func:`squeal.studies.recovery.parameter_recovery`, memoised)."""
    runs = recovery.parameter_recovery(
        partial(recovery.campaign_days, n_days=int(n_days), design=design, dates=False),
        int(n_campaigns), float(kappa), seed=int(seed), methods=("bins",))
    return runs["r2_pearson"].to_numpy(float)


def trains_per_day_design(design: synthetic.CampaignDesign,
                          trains_per_day: float) -> synthetic.CampaignDesign:
    """``design`` with freight trains of w to 2w wagons, w (>= 1, whole) chosen so that about
    ``trains_per_day`` freight trains carry its axle passes a day (the locomotives and the
    passenger trains as they are); the design's ``freight_trains_per_day`` is what results.

    >>> d = trains_per_day_design(synthetic.CampaignDesign(), 22)
    >>> d.wagons_per_train, round(d.freight_trains_per_day, 1)
    ((13, 26), 22.5)
    """
    l0, l1 = design.locomotives_per_train
    locomotive_axles = 0.5 * (l0 + l1) * design.axles_per_locomotive
    passenger_axles = design.passenger_trains_per_week / 7.0 * design.axles_per_passenger_train
    per_train = (design.axle_passes_per_day - passenger_axles) / float(trains_per_day)
    w = max(1, int(round((per_train - locomotive_axles) / (1.5 * design.axles_per_wagon))))
    return dataclasses.replace(design, wagons_per_train=(w, 2 * w))


@memo.memoize
def r2_sensitivity(designs: Sequence[synthetic.CampaignDesign], values: Sequence[float],
                   n_campaigns: int, n_days: int, kappa: float, seed: int,
                   reference: float | None = None, quantiles=(0.05, 0.95)) -> pd.DataFrame:
    """R^2 of ``n_campaigns`` campaigns of ``n_days`` of each of ``designs`` (the same seeds
    for each: ``seed``, ``seed + 1``, ...), one row per design: ``value`` (its entry of
    ``values``, what the design changes), ``median``, ``p05``, ``p95`` (the ``quantiles``),
    and with ``reference`` the share of campaigns with R^2 at or above it
    (``share_at_least``)."""
    rows = []
    for design, value in zip(designs, values, strict=True):
        r2 = r2_of_campaigns(design, n_campaigns, n_days, kappa, seed)
        row = {"value": float(value), "median": float(np.median(r2)),
               "p05": float(np.quantile(r2, quantiles[0])),
               "p95": float(np.quantile(r2, quantiles[1]))}
        if reference is not None:
            row["share_at_least"] = float(np.mean(r2 >= reference))
        rows.append(row)
    return pd.DataFrame(rows)


def r2_scatter_sensitivity(design: synthetic.CampaignDesign, scales: Sequence[float],
                           n_campaigns: int, n_days: int, kappa: float, seed: int,
                           reference: float | None = None) -> pd.DataFrame:
    """:func:`r2_sensitivity` as the day-to-day friction scatter of ``design`` is multiplied
    by each of ``scales`` (:func:`squeal.studies.recovery.scaled_scatter_design`); the column
    ``value`` is also given as ``scale``."""
    table = r2_sensitivity(tuple(recovery.scaled_scatter_design(design, s) for s in scales),
                           tuple(float(s) for s in scales), n_campaigns, n_days, kappa, seed,
                           reference)
    return table.assign(scale=table["value"])


def scale_where_median_falls_to(sensitivity: pd.DataFrame, r2: float) -> float | None:
    """The scatter multiple at which the median R^2 of :func:`r2_scatter_sensitivity` first
    falls to ``r2`` (linear interpolation between the scales tried); None if it does not.

    >>> table = pd.DataFrame({"scale": [1.0, 2.0, 3.0], "median": [0.99, 0.95, 0.85]})
    >>> scale_where_median_falls_to(table, 0.87)
    2.8
    """
    medians = sensitivity["median"].to_numpy(float)
    scales = sensitivity["scale"].to_numpy(float)
    crossing = np.flatnonzero((medians[:-1] > r2) & (medians[1:] <= r2))
    if not len(crossing):
        return None
    i = crossing[0]
    return float(np.interp(r2, medians[[i + 1, i]], scales[[i + 1, i]]))


def share_at_least(r2, reference: float) -> float:
    """The share of campaigns whose R^2 is at least ``reference`` [-]."""
    return float(np.mean(np.asarray(r2, dtype=float) >= reference))
