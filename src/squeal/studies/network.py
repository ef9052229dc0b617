"""SYNTHETIC networks of sites, in the layout of :mod:`squeal.io.network`
(``squeal simulate --sites N``).

Everything here is **synthetic**: each site is a :func:`squeal.studies.synthetic.simulate_campaign`
with its own seed, zone, traffic and its own alpha and beta of eq (16) (the site geometry
differs; the humidity physics, eq (14), is shared). The spreads of alpha, beta and traffic
between sites are assumptions of this stand-in (:class:`NetworkDesign`), not measurements.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from squeal.cache import memo
from squeal.errors import SquealError
from squeal.io.network import NETWORK_FILES, NETWORK_GENERATOR
from squeal.studies import synthetic

#: Zones of the synthetic network: with daylight saving (Adelaide, half-hour offset) and
#: without (Brisbane, Perth).
NETWORK_ZONES = ("Australia/Adelaide", "Australia/Brisbane", "Australia/Perth")


@dataclass(frozen=True)
class NetworkDesign:
    """How the synthetic sites differ. All spreads are ASSUMPTIONS of the stand-in.

    Site k gets zone ``zones[k % len(zones)]``, alpha = paper alpha + U(-a, a) with
    a = ``alpha_halfwidth``, beta = paper beta x (1 + U(-b, b)) with b = ``beta_rel_halfwidth``,
    and U(``traffic_range``) axle passes a day; everything else is
    :class:`squeal.studies.synthetic.CampaignDesign`'s.
    """

    zones: tuple[str, ...] = NETWORK_ZONES
    alpha_halfwidth: float = 0.15
    beta_rel_halfwidth: float = 0.10
    traffic_range: tuple[float, float] = (800.0, 2400.0)


def site_ids(n_sites: int) -> list[str]:
    """``S01``, ``S02``, ... (as many digits as needed)."""
    width = max(2, len(str(n_sites)))
    return [f"S{k + 1:0{width}d}" for k in range(n_sites)]


def network_sites(n_sites: int, seed: int = 0, network: NetworkDesign | None = None,
                  base: synthetic.CampaignDesign | None = None
                  ) -> list[tuple[str, int, synthetic.CampaignDesign]]:
    """(site id, campaign seed, design) of each synthetic site; deterministic in ``seed``."""
    if n_sites < 1:
        raise SquealError(f"the network needs at least one site, got {n_sites}")
    network = network or NetworkDesign()
    base = base or synthetic.CampaignDesign()
    root = np.random.SeedSequence([seed, 14])
    params_seq, *site_seqs = root.spawn(n_sites + 1)
    rng = np.random.default_rng(params_seq)
    da = rng.uniform(-network.alpha_halfwidth, network.alpha_halfwidth, n_sites)
    db = rng.uniform(-network.beta_rel_halfwidth, network.beta_rel_halfwidth, n_sites)
    traffic = rng.uniform(*network.traffic_range, n_sites)
    out = []
    for k, site in enumerate(site_ids(n_sites)):
        design = replace(base, tz=network.zones[k % len(network.zones)],
                         alpha=float(np.round(base.alpha + da[k], 4)),
                         beta=float(np.round(base.beta * (1 + db[k]), 4)),
                         axle_passes_per_day=float(np.round(traffic[k], 0)))
        out.append((site, int(site_seqs[k].generate_state(1)[0]), design))
    return out


def _passes_table(passes: pd.DataFrame, tz: str) -> pa.Table:
    ms = (passes["timestamp"].dt.tz_convert("UTC").dt.tz_localize(None)
          .astype("datetime64[ms]").to_numpy().astype(np.int64))
    return pa.table({
        "timestamp": pa.array(ms, pa.timestamp("ms", tz)),
        "speed_kmh": pa.array(passes["speed_kmh"].to_numpy(), pa.float64()),
        "squeal": pa.array(passes["squeal"].to_numpy(), pa.bool_()),
        "level_db": pa.array(passes["level_db"].to_numpy(), pa.float64(), from_pandas=True),
        "train_id": pa.array(passes["train_id"].to_numpy(), pa.int32()),
        "axle_id": pa.array(passes["axle_id"].to_numpy(), pa.int32()),
        "direction": pa.array(passes["direction"].to_numpy(dtype=object), pa.string()),
    })


def simulate_network_check(out: Path, force: bool) -> None:
    """Refuse a non-empty ``out`` unless ``force`` -- and even then one holding anything but an
    earlier synthetic network (so --force never deletes a user's files)."""
    from squeal.io import manifest

    manifest.check_replaceable_folder(
        out, force, NETWORK_FILES,
        lambda truth: truth is not None and truth.get("generator") == NETWORK_GENERATOR,
        "network", "squeal simulate --sites")


def simulate_network(out_dir, n_sites: int = 3, seed: int = 0, years: float = 3.0,
                     network: NetworkDesign | None = None, n_days: int | None = None,
                     progress: bool | None = None, force: bool = False,
                     base: synthetic.CampaignDesign | None = None) -> dict[str, Path]:
    """Write a SYNTHETIC network in the layout of the module docstring.

    Each site is simulated pass by pass (:func:`squeal.studies.synthetic.simulate_campaign`) with
    its
    own seed, zone, traffic, alpha and beta (:func:`network_sites`; everything else, the speed
    mode included, from ``base``), and written one Parquet file per site and local calendar
    year. The same arguments give byte-identical files. The
    folder is whole or absent (built in a sibling temporary folder,
    :func:`squeal.io.safeio.atomic_directory`); ``truth.json`` holds each site's truth and a
    ``manifest`` (seed, sites, package version, each file's rows and SHA-256) that
    ``squeal days`` and ``squeal fit`` check (:func:`verify_network`).

    Returns
    -------
    dict
        ``sites``, ``passes`` (the folder), ``weather`` and ``truth`` paths.
    """
    from squeal import __version__
    from squeal.io import manifest, safeio
    from squeal.studies import recovery

    out = Path(out_dir)
    simulate_network_check(Path(os.path.realpath(out)), force)
    network = network or NetworkDesign()
    sites = network_sites(n_sites, seed, network, base)
    with safeio.atomic_directory(out) as tmp:
        passes_dir = tmp / "passes"
        sites_rows, weather_parts, truths, files = [], [], [], {}
        total = 0
        for site, site_seed, design in sites:
            campaign = synthetic.simulate_campaign(seed=site_seed, years=years, design=design,
                                                   n_days=n_days, progress=progress)
            p = campaign.passes
            local_year = p["timestamp"].dt.year.to_numpy()
            for year in np.unique(local_year):
                rows = np.flatnonzero(local_year == year)
                folder = passes_dir / f"site={site}" / f"year={int(year)}"
                folder.mkdir(parents=True, exist_ok=True)
                path = folder / "part-0.parquet"
                pq.write_table(_passes_table(p.iloc[rows], design.tz), path,
                               compression="zstd")
                safeio.fsync_file(path)
                files[str(path.relative_to(tmp))] = manifest.file_entry(path, rows.size)
            total += len(p)
            w = campaign.weather.copy()
            w.insert(0, "site", site)
            weather_parts.append(w)
            sites_rows.append({"site": site, "tz": design.tz})
            truths.append({"site": site, "tz": design.tz, "seed": site_seed,
                           "n_passes": int(len(p)), "n_squeal": int(p["squeal"].sum()),
                           "n_days": int(len(campaign.weather)),
                           "axle_passes_per_day": design.axle_passes_per_day,
                           **campaign.truth,
                           "targets": recovery.closed_form_targets(
                               design, len(campaign.weather))})
        pd.DataFrame(sites_rows).to_csv(tmp / "sites.csv", index=False, lineterminator="\n")
        weather = pd.concat(weather_parts, ignore_index=True)
        weather["date"] = pd.DatetimeIndex(weather["date"]).strftime("%Y-%m-%d")
        weather.to_csv(tmp / "weather.csv", index=False, lineterminator="\n",
                       float_format="%.1f")
        files["sites.csv"] = manifest.file_entry(tmp / "sites.csv", len(sites_rows))
        files["weather.csv"] = manifest.file_entry(tmp / "weather.csv", len(weather))
        beta, alphas = recovery.pooled_closed_form_target(
            {s: d for s, _, d in sites}, {t["site"]: t["n_days"] for t in truths})
        pooled_target = {"beta": round(beta, 6),
                         "alpha": {s: round(a, 6) for s, a in alphas.items()},
                         "mu_intercept": sites[0][2].mu_intercept,
                         "mu_slope_per_rh_percent": sites[0][2].mu_slope_per_rh_percent,
                         "definition": recovery.TARGET_DEFINITION.replace(
                             "squeal.studies.recovery.closed_form_target",
                             "squeal.studies.recovery.pooled_closed_form_target")}
        truth = {
            "synthetic": True, "generator": NETWORK_GENERATOR, "n_passes": total,
            "pooled_target": pooled_target,
            "seed": int(seed), "n_sites": int(n_sites), "years": years, "n_days": n_days,
            "network_design": asdict(network), "sites": truths,
            "manifest": {"seed": int(seed), "n_sites": int(n_sites), "years": years,
                         "n_days": n_days, "package_version": __version__,
                         **synthetic.speed_manifest(sites[0][2]), "files": files},
        }
        (tmp / manifest.TRUTH_NAME).write_text(
            json.dumps(truth, indent=2, sort_keys=True, allow_nan=False) + "\n")
    return {"sites": out / "sites.csv", "passes": out / "passes",
            "weather": out / "weather.csv", "truth": out / manifest.TRUTH_NAME}


@memo.memoize
def simulate_network_days(n_sites: int = 12, seed: int = 0, years: float = 3.0,
                          network: NetworkDesign | None = None) -> dict[str, dict]:
    """The per-day tables of the SYNTHETIC network of :func:`simulate_network` (same seed, sites,
    zones, weather, friction and passes per day), without simulating each pass: squeal counts
    are drawn per day, ``n_squeal ~ Binomial(n_passes, P)``
    (:func:`squeal.studies.synthetic.simulate_days`), fast enough for a chapter.

    Returns
    -------
    dict
        Site -> ``{"days": per-day table, "truth": generating values (as in truth.json)}``.
    """
    from squeal.studies import recovery

    out = {}
    for site, site_seed, design in network_sites(n_sites, seed, network):
        n_days = synthetic.n_days_of_years(years, design)
        days = synthetic.simulate_days(seed=site_seed, n_days=n_days, design=design)
        out[site] = {"days": days, "truth": {"site": site, "tz": design.tz, "seed": site_seed,
                                             "axle_passes_per_day": design.axle_passes_per_day,
                                             **synthetic.truth_parameters(design),
                                             "targets": recovery.closed_form_targets(
                                                 design, n_days)}}
    return out
