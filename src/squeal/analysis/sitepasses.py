"""A site's passes and weather read for the pass-level fit (``squeal fit --method passes``).

:func:`fit_site_passes` reads the files with the checks of ``squeal days`` (the same one-line
errors naming file, line and column), keeps the passes on days with humidity, takes each pass's
train from a ``train_id`` column when the file has one for every pass, and fits
:func:`squeal.stats.passfit.fit_passes`. A campaign of ``squeal simulate`` (its ``truth.json``
beside the passes) is reported with its generating values and the fit's target: SYNTHETIC data.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from squeal.errors import SquealError
from squeal.paper import paper_value
from squeal.stats.passfit import INTERVALS, PassFit, fit_passes


def train_keys(source, good: np.ndarray):
    """Each good pass's ``train_id`` (as text) from the passes file, or None when the file has
    no such column or a good pass has none (then each pass counts on its own day)."""
    import pyarrow.parquet as pq

    from squeal.io import tables

    if "train_id" not in source.columns:
        return None
    if "train_id" in source.table.column_names:
        column = tables.as_array(source.table["train_id"])
    else:  # a Parquet file read for the required columns only
        column = tables.as_array(pq.read_table(source.path, columns=["train_id"])["train_id"])
    values = column.filter(good) if not good.all() else column
    if values.null_count:
        return None
    keys = np.asarray(values.cast("string").to_numpy(zero_copy_only=False), dtype=object)
    if np.any(keys == ""):
        return None
    return keys


def fit_site_passes(passes_path, weather_path, tz: str | None = None, lenient: bool = False,
                    rejects_path=None, max_speed_kmh: float | None = None,
                    mu_intercept: float = paper_value("mu_intercept"),
                    mu_slope_per_rh_percent: float = paper_value("mu_slope_per_rh_percent"),
                    interval: str = "block") -> tuple[PassFit, dict]:
    """Read a site's passes and weather (the checks of ``squeal days``) and fit alpha and beta
    from the passes on days with humidity (:func:`fit_passes`). Returns the fit and the
    account ``{"n_passes_read", "n_passes_without_weather"}``. A campaign of ``squeal
    simulate`` (its ``truth.json`` beside the passes) is reported with its generating values
    and target."""
    from squeal.io import daytable, manifest, passes, tables, weather

    options = {} if max_speed_kmh is None else {"max_speed_kmh": max_speed_kmh}
    if interval not in INTERVALS:  # before reading: a typo costs no read
        raise SquealError(f"unknown interval {interval!r}; choose one of {', '.join(INTERVALS)}")
    weather_paths = ([weather_path] if isinstance(weather_path, (str, Path))
                     else list(weather_path))
    expected_rows = manifest.verify_inputs(passes_path, weather_paths)
    arrays = passes.validated_passes(passes_path, tz, lenient, **options)
    if expected_rows is not None and expected_rows != arrays.n_read:
        raise SquealError(f"{passes_path}: {arrays.n_read} rows read but its campaign manifest "
                          f"lists {expected_rows}")
    humid = weather.read_weather(weather_paths, tz, lenient)
    if rejects_path is not None:
        rejected = tables.rejects_table(arrays.rejects)
        daytable.write_rejects(pd.concat([rejected, humid.rejects], ignore_index=True),
                               rejects_path)
    dates = pd.DatetimeIndex(humid.days["date"]).normalize()
    lookup = pd.Series(humid.days["rh_percent"].to_numpy(float),
                       index=(dates - pd.Timestamp("1970-01-01")).days)
    rh = lookup.reindex(np.asarray(arrays.day)).to_numpy(float)
    has = np.isfinite(rh)
    if not has.any():
        raise SquealError(f"{passes_path}: no pass falls on a day with weather")
    keys = train_keys(arrays.source, arrays.good)
    truth = manifest.truth_beside(passes_path)
    fit = fit_passes(arrays.speed_kmh[has], arrays.squeal[has], arrays.day[has], rh[has],
                     None if keys is None else keys[has], mu_intercept,
                     mu_slope_per_rh_percent, interval, truth=_truth_values(truth))
    return fit, {"n_passes_read": int(arrays.n_read),
                 "n_passes_without_weather": int((~has).sum())}


#: The generating values of a simulated campaign reported beside the estimates.
TRUTH_KEYS = ("alpha", "beta", "kappa", "mean_speed_kmh", "sd_speed_kmh", "speed_per",
              "within_train_sd_kmh", "train_propensity_sd")


def _truth_values(truth: dict | None) -> dict | None:
    if truth is None:
        return None
    out = {k: truth.get(k) for k in TRUTH_KEYS}
    out["targets"] = truth.get("targets") if isinstance(truth.get("targets"), dict) else None
    return out
