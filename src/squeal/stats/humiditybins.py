"""Steps 1 and 2 of the fit of eq (16) (:mod:`squeal.stats.fitting`): each day's squeal fraction
and its bins of relative humidity (the paper's Figure 7).

1. **Per day** d: p_d = n_squeal_d / n_passes_d next to the day's mean relative humidity H_d [%]
   (:func:`daily_squeal_fraction`).
2. **Bins** with edges 0, w, 2w, ..., 100 % (w = 10 % in the paper; 100 % falls in the last bin;
   a width that does not divide 100 leaves a narrower last bin): per bin its days n, their mean
   RH, the mean of p_d and its 95 % t interval (:func:`humidity_bins`). Pure functions of a
   per-day table, imported from here by the fits and the studies.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy import special

from squeal.errors import SquealError
from squeal.stats.jackknife import CONFIDENCE

#: Columns of the binned table, in order.
BIN_COLUMNS = ("rh_lo", "rh_hi", "n_days", "rh_mean", "p_mean", "p_sd", "ci_lo", "ci_hi")


def humidity_bin_edges(bin_width_percent: float = 10.0) -> np.ndarray:
    """Edges of the relative-humidity bins: 0, w, 2w, ... and a last edge at 100 [%].

    >>> humidity_bin_edges(25.0).tolist()
    [0.0, 25.0, 50.0, 75.0, 100.0]
    >>> humidity_bin_edges(30.0).tolist()
    [0.0, 30.0, 60.0, 90.0, 100.0]
    """
    w = float(bin_width_percent)
    if not (math.isfinite(w) and 0.0 < w <= 100.0):
        raise SquealError(f"bin width must be within (0, 100] %RH, got {bin_width_percent}")
    n_bins = math.ceil(100.0 / w - 1e-9)
    return np.minimum(np.arange(n_bins + 1) * w, 100.0)


def humidity_bin_index(rh_percent, edges) -> np.ndarray:
    """Index of the bin each relative humidity [%] falls in; 100 % falls in the last bin.

    >>> humidity_bin_index([0.0, 9.99, 10.0, 99.9, 100.0], humidity_bin_edges(10.0)).tolist()
    [0, 0, 1, 9, 9]
    """
    rh = np.asarray(rh_percent, dtype=float)
    if np.any(~np.isfinite(rh)) or np.any((rh < 0.0) | (rh > 100.0)):
        raise SquealError("relative humidity must be finite and within 0-100 %")
    index = np.searchsorted(edges, rh, side="right") - 1
    return np.minimum(index, len(edges) - 2)


def daily_squeal_fraction(days: pd.DataFrame) -> np.ndarray:
    """p_d = n_squeal / n_passes of each day [-] (the per-day table of ``squeal.io.daytable``)."""
    return days["n_squeal"].to_numpy(float) / days["n_passes"].to_numpy(float)


def humidity_bins(days: pd.DataFrame, bin_width_percent: float = 10.0,
                  confidence: float = CONFIDENCE) -> pd.DataFrame:
    """Bin the daily squeal fractions by the day's mean relative humidity.

    Parameters
    ----------
    days : pandas.DataFrame
        Per-day table with ``n_passes`` (> 0), ``n_squeal`` and ``rh_percent`` [%].
    bin_width_percent : float
        Bin width w [%RH]; edges 0, w, ..., 100 (the paper: 10).
    confidence : float
        Level of the t interval of each bin mean (the paper: 0.95).

    Returns
    -------
    pandas.DataFrame
        One row per bin, empty bins included, with ``rh_lo``, ``rh_hi`` [%], ``n_days``,
        ``rh_mean`` [%] (mean RH of the bin's days), ``p_mean`` and ``p_sd`` (mean and sample
        sd of p_d) and ``ci_lo``, ``ci_hi`` (the t interval; NaN where n_days < 2).

    >>> days = pd.DataFrame({"n_passes": [100, 100, 100], "n_squeal": [2, 4, 9],
    ...                      "rh_percent": [12.0, 18.0, 55.0]})
    >>> humidity_bins(days)[["rh_lo", "n_days", "rh_mean", "p_mean"]].iloc[1].tolist()
    [10.0, 2.0, 15.0, 0.03]
    """
    edges = humidity_bin_edges(bin_width_percent)
    n_bins = len(edges) - 1
    p_day = daily_squeal_fraction(days)
    rh = days["rh_percent"].to_numpy(float)
    index = humidity_bin_index(rh, edges)
    n = np.bincount(index, minlength=n_bins)
    with np.errstate(invalid="ignore", divide="ignore"):
        rh_mean = np.bincount(index, rh, minlength=n_bins) / n
        p_mean = np.bincount(index, p_day, minlength=n_bins) / n
        deviation = p_day - p_mean[index]  # two passes, for an accurate sd
        p_sd = np.sqrt(np.bincount(index, deviation**2, minlength=n_bins) / (n - 1))
        p_sd[n < 2] = np.nan
        # Student's t quantile: scipy.special.stdtrit, the function stats.t.ppf evaluates
        # (bit for bit, tested), without its per-call argument handling (0.2 ms a call)
        half = special.stdtrit(np.maximum(n - 1, 1), 0.5 + confidence / 2.0) * p_sd / np.sqrt(n)
    return pd.DataFrame({
        "rh_lo": edges[:-1], "rh_hi": edges[1:], "n_days": n,
        "rh_mean": rh_mean, "p_mean": p_mean, "p_sd": p_sd,
        "ci_lo": p_mean - half, "ci_hi": p_mean + half,
    })
