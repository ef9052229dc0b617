"""A site's passes and weather read for the pass-level fit (``squeal fit --method passes``).

:func:`fit_site_passes` reads the files through the one read path of a site
(:func:`squeal.io.daytable.load_site`: the same checks and one-line errors naming file, line and
column as ``squeal days``), keeps the passes on days with humidity, takes each pass's train
from a ``train_id`` column when every file has one for every pass, and fits
:func:`squeal.stats.passfit.fit_passes`. A campaign of ``squeal simulate`` (its ``truth.json``
beside the passes) is reported with its generating values and the fit's target: SYNTHETIC data.
"""

from __future__ import annotations

import numpy as np

from squeal.errors import SquealError
from squeal.io import daytable, manifest
from squeal.models import PAPER_MODEL
from squeal.stats import speedthreshold
from squeal.stats.passfit import INTERVALS, PassFit, fit_passes


def train_keys(sources, good: np.ndarray):
    """Each good pass's train (``train_id`` as text, prefixed by its file's position so that
    two files' ids never merge), or None when a file has no such column or a good pass has
    none (then each pass counts on its own day)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from squeal.io import tables

    parts = []
    for k, source in enumerate(sources):
        if "train_id" not in source.columns:
            return None
        if "train_id" in source.table.column_names:
            column = tables.as_array(source.table["train_id"])
        else:  # a Parquet file read for the required columns only
            column = tables.as_array(pq.read_table(source.path, columns=["train_id"])["train_id"])
        parts.append(pa.compute.binary_join_element_wise(
            pa.array([f"{k}:"] * len(column)), column.cast(pa.string()), ""))
    keys = pa.concat_arrays(parts) if parts else pa.array([], pa.string())
    if len(keys) != len(good):
        return None
    values = keys.filter(pa.array(good))
    if values.null_count:
        return None
    out = np.asarray(values.to_numpy(zero_copy_only=False), dtype=object)
    return None if np.any(np.char.endswith(out.astype(str), ":")) else out


def fit_site_passes(passes_path, weather_path, tz: str | None = None, lenient: bool = False,
                    rejects_path=None, max_speed_kmh: float | None = None,
                    mu_intercept: float = PAPER_MODEL.mu_intercept,
                    mu_slope_per_rh_percent: float = PAPER_MODEL.mu_slope_per_rh_percent,
                    interval: str = "block", reading=None) -> tuple[PassFit, dict]:
    """Read a site's passes and weather and fit alpha and beta from the passes on days with
    humidity (:func:`squeal.stats.passfit.fit_passes`). Returns the fit and the account
    ``{"n_passes_read", "n_passes_without_weather"}``. ``tz``, ``lenient``, ``rejects_path``,
    ``max_speed_kmh`` and ``reading`` are as for :func:`squeal.io.daytable.load_site`."""
    if interval not in INTERVALS:  # before reading: a typo costs no read
        raise SquealError(f"unknown interval {interval!r}; choose one of {', '.join(INTERVALS)}")
    options = {} if max_speed_kmh is None else {"max_speed_kmh": max_speed_kmh}
    site = daytable.load_site(passes_path, weather_path, tz, lenient, rejects_path,
                              reading=reading, **options)
    arrays = site.passes
    rh = speedthreshold.rh_of_each_pass(arrays.day, site.table.days)
    has = np.isfinite(rh)
    if not has.any():
        raise SquealError(f"{passes_path}: no pass falls on a day with weather")
    keys = train_keys(arrays.sources or [arrays.source], arrays.good)
    fit = fit_passes(arrays.speed_kmh[has], arrays.squeal[has], arrays.day[has], rh[has],
                     None if keys is None else keys[has], mu_intercept,
                     mu_slope_per_rh_percent, interval,
                     truth=_truth_values(manifest.truth_beside(passes_path)))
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
