"""Writing a SYNTHETIC campaign's files: passes, weather and the ``truth.json`` with its manifest
(``squeal simulate``).

The folder is whole or absent (:func:`squeal.io.safeio.atomic_directory`), and its manifest
(:mod:`squeal.io.manifest`) lets every reader tell the files are this generator's, unchanged.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.csv as pacsv
import pyarrow.parquet as pq
from tqdm.auto import tqdm

from squeal import __version__
from squeal.io import manifest, safeio
from squeal.studies import recovery, synthetic


def is_simulated(passes_path) -> bool:
    """True when ``passes_path`` sits beside the ``truth.json`` that :func:`write_campaign`
    writes (``"synthetic": true``): the file is this generator's output, not field data."""
    return manifest.truth_beside(passes_path) is not None


def _timestamp_text(stamps: pd.Series) -> pa.Array:
    """ISO 8601 local time with UTC offset, e.g. ``2017-01-01T10:30:56.324+10:30``."""
    ms = (stamps.dt.tz_convert("UTC").dt.tz_localize(None).astype("datetime64[ms]")
          .to_numpy().astype(np.int64))
    utc = pa.array(ms, type=pa.timestamp("ms", "UTC"))
    tz = stamps.dt.tz.key if hasattr(stamps.dt.tz, "key") else str(stamps.dt.tz)
    local = pc.local_timestamp(utc.cast(pa.timestamp("ms", tz)))
    text = pc.replace_substring(pc.cast(local, pa.string()), " ", "T")
    offset_min = ((np.asarray(local.cast(pa.int64())) - np.asarray(utc.cast(pa.int64())))
                  // 60_000)
    values, index = np.unique(offset_min, return_inverse=True)
    labels = [f"{'+' if v >= 0 else '-'}{abs(v) // 60:02d}:{abs(v) % 60:02d}" for v in values]
    suffix = pa.DictionaryArray.from_arrays(pa.array(index.astype(np.int32)),
                                            pa.array(labels)).cast(pa.string())
    return pc.binary_join_element_wise(text, suffix, "")


def _write_plain_csv(table: pa.Table, path: Path) -> None:
    """CSV with an unquoted header line and no quoting (no field holds a comma)."""
    with path.open("wb") as f:
        f.write((",".join(table.column_names) + "\n").encode())
        pacsv.write_csv(table, f, pacsv.WriteOptions(include_header=False,
                                                     quoting_style="none"))
        f.flush()
        os.fsync(f.fileno())


#: Names of the files a campaign folder may hold (a network's too: sites.csv, passes/).
CAMPAIGN_FILES = ("passes.parquet", "passes.csv", "weather.csv", manifest.TRUTH_NAME,
                  "sites.csv", "passes")


def write_campaign_check(out: Path, force: bool) -> None:
    """Refuse a folder that is not empty unless ``force`` -- and even then one that holds
    anything but an earlier campaign (so --force never deletes a user's files)."""
    manifest.check_replaceable_folder(out, force, CAMPAIGN_FILES,
                                      lambda truth: truth is not None, "campaign",
                                      "squeal simulate")


def write_campaign(campaign: synthetic.Campaign, out_dir, format: str = "parquet",
                   weather: str = "daily", progress: bool | None = None,
                   force: bool = False) -> dict[str, Path]:
    """Write ``passes.parquet`` (or ``passes.csv``), ``weather.csv`` and ``truth.json``.

    The folder is whole or absent: it is built in a sibling temporary folder and renamed into
    place only when every file is written and synced (:func:`squeal.io.safeio.atomic_directory`).
    ``truth.json`` holds :func:`squeal.studies.synthetic.truth_parameters`, the ``targets`` a fit
    of the campaign
    converges to (:func:`squeal.studies.recovery.closed_form_targets`), and a ``manifest`` (seed,
    years,
    format, weather kind, package version, each data file's rows and SHA-256) that
    ``squeal days`` and ``squeal fit`` verify (:mod:`squeal.io.manifest`).

    Parameters
    ----------
    campaign : squeal.studies.synthetic.Campaign
    out_dir : str or Path
        Created; it may exist only as an empty folder, or (``force``) as an earlier campaign.
    format : {"parquet", "csv"}
        Format of the passes file. CSV timestamps are ISO 8601 local time with UTC offset;
        Parquet stores a millisecond timestamp in the site's zone.
    weather : {"daily", "half-hourly"}
        ``date,rh_percent`` daily means, or ``timestamp,rh_percent`` every 30 min (a diurnal
        cycle around the daily mean, :func:`squeal.studies.synthetic.half_hourly_rh_percent`).
    force : bool
        Replace an earlier campaign in ``out_dir`` (never a folder holding other files).

    Returns
    -------
    dict
        Paths written, keyed ``passes``, ``weather``, ``truth``.
    """
    if format not in ("parquet", "csv"):
        raise ValueError("format must be 'parquet' or 'csv'")
    if weather not in ("daily", "half-hourly"):
        raise ValueError("weather must be 'daily' or 'half-hourly'")
    out = Path(out_dir)
    write_campaign_check(Path(os.path.realpath(out)), force)
    passes_name = f"passes.{format}"
    with safeio.atomic_directory(out) as tmp:
        rows = _write_campaign_files(campaign, tmp, passes_name, weather, progress)
        files = {name: manifest.file_entry(tmp / name, n) for name, n in rows.items()}
        truth = dict(campaign.truth)
        truth["targets"] = recovery.closed_form_targets(campaign.design, len(campaign.weather))
        truth["manifest"] = {
            "seed": None if campaign.seed is None else int(campaign.seed),
            "years": campaign.years, "n_days": int(len(campaign.weather)),
            "format": format, "weather": weather, "package_version": __version__,
            **synthetic.speed_manifest(campaign.design), "files": files,
        }
        with (tmp / manifest.TRUTH_NAME).open("w", encoding="utf-8") as f:
            f.write(json.dumps(truth, indent=2, sort_keys=True, allow_nan=False) + "\n")
            f.flush()
            os.fsync(f.fileno())
    return {"passes": out / passes_name, "weather": out / "weather.csv",
            "truth": out / manifest.TRUTH_NAME}


def _write_campaign_files(campaign: synthetic.Campaign, out: Path, passes_name: str, weather: str,
                          progress: bool | None) -> dict[str, int]:
    """Write the passes and weather files into ``out``; their data rows by name."""
    p = campaign.passes
    steps = tqdm(total=2, desc="writing", unit="file", disable=None if progress is None
                 else not progress, leave=False)
    columns = {
        "speed_kmh": pa.array(p["speed_kmh"].to_numpy(), pa.float64()),
        "squeal": pa.array(p["squeal"].to_numpy(), pa.bool_()),
        "level_db": pa.array(p["level_db"].to_numpy(), pa.float64(),
                             from_pandas=True),
        "train_id": pa.array(p["train_id"].to_numpy(), pa.int32()),
        "axle_id": pa.array(p["axle_id"].to_numpy(), pa.int32()),
        # the column's own Arrow strings (the same array as from its Python strings)
        "direction": pa.array(p["direction"].array, pa.string()),
    }
    if passes_name.endswith(".parquet"):
        ms = (p["timestamp"].dt.tz_convert("UTC").dt.tz_localize(None)
              .astype("datetime64[ms]").to_numpy().astype(np.int64))
        stamp = pa.array(ms, pa.timestamp("ms", campaign.design.tz))
        table = pa.table({"timestamp": stamp, **columns})
        pq.write_table(table, out / passes_name, compression="zstd")
        safeio.fsync_file(out / passes_name)
    else:
        columns["squeal"] = pc.cast(columns["squeal"], pa.int8())
        table = pa.table({"timestamp": _timestamp_text(p["timestamp"]), **columns})
        _write_plain_csv(table, out / passes_name)
    steps.update()
    weather_path = out / "weather.csv"
    if weather == "daily":
        w = campaign.weather.copy()
        w["date"] = pd.DatetimeIndex(w["date"]).strftime("%Y-%m-%d")
        w.to_csv(weather_path, index=False, lineterminator="\n", float_format="%.1f")
        safeio.fsync_file(weather_path)
        n_weather = len(w)
    else:
        w = synthetic.half_hourly_rh_percent(campaign.weather, campaign.design.tz,
                                   campaign.design.climate)
        text = _timestamp_text(w["timestamp"])
        _write_plain_csv(pa.table({"timestamp": text,
                                   "rh_percent": pa.array(np.round(w["rh_percent"], 1))}),
                         weather_path)
        n_weather = len(w)
    steps.update()
    steps.close()
    return {passes_name: len(p), "weather.csv": n_weather}
