"""A network of wayside sites: the dataset layout, its sites table, and a SYNTHETIC network.

The paper fits one 300 m curve. A rail operator has detectors at many curves, in several time
zones, for years. This module defines how such a network's files are laid out (also in
``data/README.md``) and writes a seeded synthetic stand-in in that layout
(``squeal simulate --sites N``):

- ``DIR/sites.csv``: ``site,tz`` (more columns allowed, e.g. ``name``); one row per site, its
  IANA time zone (local days are local to each site, daylight saving included);
- ``DIR/passes/site=<id>/year=<yyyy>/part-*.parquet``: ``timestamp`` (zone-aware),
  ``speed_kmh``, ``squeal`` and the optional columns of one site's passes;
- ``DIR/weather.csv``: ``site,date,rh_percent`` (or ``site,timestamp,rh_percent``, sub-daily);
- ``DIR/truth.json``: for a synthetic network, each site's generating values, the values a fit
  of its data converges to (``targets``, :func:`squeal.recovery.closed_form_targets`) and a
  manifest of the files written.

A site id is a non-empty string of letters, digits, ``-`` and ``_`` (:data:`SITE_ID`).

Everything :func:`simulate_network` writes is **synthetic**: each site is a
:func:`squeal.synthetic.simulate_campaign` with its own seed, zone, traffic and its own
alpha and beta of eq (16) (the site geometry differs; the humidity physics, eq (14), is shared).
The spreads of alpha, beta and traffic between sites are assumptions of this stand-in
(:class:`NetworkDesign`), not measurements.
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from squeal import memo
from squeal.errors import InputError, SquealError

if TYPE_CHECKING:
    from squeal import synthetic

#: What a site id may be: letters, digits, ``-`` and ``_``, at least one character.
SITE_ID = re.compile(r"^[A-Za-z0-9_-]+$")


def check_site_id(site: str) -> str | None:
    """None if ``site`` is a valid site id, else the reason it is not."""
    if not isinstance(site, str) or site == "":
        return "site id is empty"
    if not SITE_ID.match(site):
        return f"site id {site!r} may hold only letters, digits, '-' and '_'"
    return None


def read_sites(path) -> dict[str, str]:
    """The ``site -> tz`` map of a sites table (CSV or Parquet with columns ``site`` and ``tz``).

    Read by the one located-table core (:func:`squeal.tables.open_table`: BOM, LF/CRLF/CR line
    ends, quoted fields, physical line numbers) and checked row by row: a missing, bad or
    repeated site id, or a zone unknown to zoneinfo, pandas or pyarrow
    (:func:`squeal.passes.zone_problem`), stops with one line naming the file, line and column
    (:class:`squeal.errors.InputError`).
    """
    from squeal import passes, tables

    source = tables.open_table(Path(path), ("site", "tz"), "sites", lenient=False,
                               parquet_columns=("site", "tz"))
    site, tz = (np.asarray(tables.trimmed_text(tables.as_array(source.table[c]).cast(
        pa.string()))[0].to_numpy(zero_copy_only=False), dtype=object) for c in ("site", "tz"))
    site_problem = [check_site_id(str(s)) if s is not None else "site id is empty"
                    for s in site]
    repeated = pd.Series(site).duplicated().to_numpy() & np.array(
        [p is None for p in site_problem], dtype=bool)
    zone_problem = [passes.zone_problem(str(z)) if z else "time zone is missing" for z in tz]
    shown = tables.text_at(tables.as_array(source.table["site"]))
    shown_tz = tables.text_at(tables.as_array(source.table["tz"]))
    tables.apply_checks(source, [
        tables.Check("site", np.array([p is not None for p in site_problem], dtype=bool),
                     lambda i: str(site_problem[i]), shown),
        tables.Check("site", repeated, lambda i: f"site {site[i]!r} appears twice", shown),
        tables.Check("tz", np.array([p is not None for p in zone_problem], dtype=bool),
                     lambda i: f"{zone_problem[i]} {tz[i]!r} (use an IANA name such as "
                     "Australia/Adelaide)" if tz[i] else str(zone_problem[i]), shown_tz),
    ], lenient=False)
    return dict(zip((str(s) for s in site), (str(z) for z in tz), strict=True))


# --------------------------------------------------------------------------------------------
# Finding the passes files of a network
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class PassesFile:
    """One passes file of a network and the site its path names (``site=<id>``); ``site``
    None: the file's ``site`` column names the site of each row. ``site_column``: the file
    has a ``site`` column (with a ``site``: each row's must be that site)."""

    path: Path
    site: str | None
    site_column: bool = False


def has_site_column(path) -> bool:
    """True when the passes file at ``path`` (Parquet or CSV) has a ``site`` column."""
    from squeal import tables

    path = Path(path)
    try:
        head = tables.sniff(path, "passes")
        if tables.is_parquet(head):
            return "site" in pq.read_schema(path).names
        return "site" in tables.header_fields(path, head)
    except (InputError, pa.ArrowException, OSError):
        return False  # the reader says what is wrong


def site_of_path(path: Path, root: Path) -> str | None:
    """The site named by the last ``site=<id>`` component of ``path`` below ``root``."""
    site = None
    for part in path.relative_to(root).parts[:-1]:
        if part.startswith("site="):
            site = part[len("site="):]
    return site


def _walk_parquet(root: Path) -> list[Path]:
    """Every ``*.parquet`` file below ``root`` in sorted path order, symbolic links to folders
    followed; hidden names (``.``/``_``) skipped. A folder or file reached twice (a link back
    into the tree, a loop, a hard link) is an error: its passes would count twice."""
    seen: dict[tuple[int, int], Path] = {}

    def identity(path: Path, kind: str) -> None:
        try:
            st = path.stat()
        except OSError as err:
            raise InputError(path, f"cannot read: {err.strerror or err}") from None
        key = (st.st_dev, st.st_ino)
        if key in seen:
            raise InputError(path, f"the same {kind} as {seen[key]} (reached twice through a "
                             "link): its passes would count twice; remove the link")
        seen[key] = path

    found = []

    def walk(folder: Path) -> None:
        identity(folder, "folder")
        try:
            entries = sorted(os.scandir(folder), key=lambda e: e.name)
        except OSError as err:
            raise InputError(folder, f"cannot read the folder: {err.strerror or err}") from None
        for entry in entries:
            if entry.name.startswith((".", "_")):
                continue
            path = folder / entry.name
            if entry.is_dir():  # follows a symbolic link
                walk(path)
            elif entry.name.endswith(".parquet") and entry.is_file():
                identity(path, "file")
                found.append(path)

    walk(root)
    return found


def find_passes_files(root) -> list[PassesFile]:
    """Every ``*.parquet`` file below ``root`` (recursively, in sorted path order, links to
    folders followed) with its site.

    Each file sits below a ``site=<id>`` folder with a valid id, or has a ``site`` column
    naming the site of each row (or both: then each row's must be the folder's); hidden files
    and folders (names starting with ``.`` or ``_``, e.g. ``_SUCCESS``) are skipped. A file or
    folder reached twice is an error (:func:`_walk_parquet`).
    """
    root = Path(root)
    if not root.is_dir():
        raise InputError(root, "passes folder not found" if not root.exists()
                         else "not a folder")
    found = []
    for path in _walk_parquet(root):
        site = site_of_path(path, root)
        column = has_site_column(path)
        if site is None:
            if column:
                found.append(PassesFile(path, None, True))
                continue
            raise InputError(path, "no site=<id> folder in its path below "
                             f"{root} and no site column (the network layout is "
                             "passes/site=<id>/...)")
        problem = check_site_id(site)
        if problem:
            raise InputError(path, f"folder site={site}: {problem}")
        found.append(PassesFile(path, site, column))
    if not found:
        raise InputError(root, "no .parquet passes file in this folder or below it")
    return found


# --------------------------------------------------------------------------------------------
# The synthetic network
# --------------------------------------------------------------------------------------------

#: Zones of the synthetic network: with daylight saving (Adelaide, half-hour offset) and
#: without (Brisbane, Perth).
NETWORK_ZONES = ("Australia/Adelaide", "Australia/Brisbane", "Australia/Perth")


@dataclass(frozen=True)
class NetworkDesign:
    """How the synthetic sites differ. All spreads are ASSUMPTIONS of the stand-in.

    Site k gets zone ``zones[k % len(zones)]``, alpha = paper alpha + U(-a, a) with
    a = ``alpha_halfwidth``, beta = paper beta x (1 + U(-b, b)) with b = ``beta_rel_halfwidth``,
    and U(``traffic_range``) axle passes a day; everything else is
    :class:`squeal.synthetic.CampaignDesign`'s.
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
    from squeal import synthetic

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


#: What a network folder written by :func:`simulate_network` holds.
NETWORK_FILES = ("sites.csv", "passes", "weather.csv", "truth.json")


def simulate_network_check(out: Path, force: bool) -> None:
    """Refuse a non-empty ``out`` unless ``force`` -- and even then one holding anything but an
    earlier synthetic network (so --force never deletes a user's files)."""
    from squeal import manifest

    manifest.check_replaceable_folder(
        out, force, NETWORK_FILES,
        lambda truth: truth is not None and truth.get("generator") == "squeal.network",
        "network", "squeal simulate --sites")


def simulate_network(out_dir, n_sites: int = 3, seed: int = 0, years: float = 3.0,
                     network: NetworkDesign | None = None, n_days: int | None = None,
                     progress: bool | None = None, force: bool = False) -> dict[str, Path]:
    """Write a SYNTHETIC network in the layout of the module docstring.

    Each site is simulated pass by pass (:func:`squeal.synthetic.simulate_campaign`) with its
    own seed, zone, traffic, alpha and beta (:func:`network_sites`), and written one Parquet
    file per site and local calendar year. The same arguments give byte-identical files. The
    folder is whole or absent (built in a sibling temporary folder,
    :func:`squeal.safeio.atomic_directory`); ``truth.json`` holds each site's truth and a
    ``manifest`` (seed, sites, package version, each file's rows and SHA-256) that
    ``squeal days`` and ``squeal fit`` check (:func:`verify_network`).

    Returns
    -------
    dict
        ``sites``, ``passes`` (the folder), ``weather`` and ``truth`` paths.
    """
    from squeal import __version__, manifest, recovery, safeio, synthetic

    out = Path(out_dir)
    simulate_network_check(Path(os.path.realpath(out)), force)
    network = network or NetworkDesign()
    sites = network_sites(n_sites, seed, network)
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
                             "squeal.recovery.closed_form_target",
                             "squeal.recovery.pooled_closed_form_target")}
        truth = {
            "synthetic": True, "generator": "squeal.network", "n_passes": total,
            "pooled_target": pooled_target,
            "seed": int(seed), "n_sites": int(n_sites), "years": years, "n_days": n_days,
            "network_design": asdict(network), "sites": truths,
            "manifest": {"seed": int(seed), "n_sites": int(n_sites), "years": years,
                         "n_days": n_days, "package_version": __version__, "files": files},
        }
        (tmp / manifest.TRUTH_NAME).write_text(
            json.dumps(truth, indent=2, sort_keys=True, allow_nan=False) + "\n")
    return {"sites": out / "sites.csv", "passes": out / "passes",
            "weather": out / "weather.csv", "truth": out / manifest.TRUTH_NAME}


def verify_network(passes_dir, files: list[PassesFile], other_inputs=()) -> None:
    """Check a synthetic network's files against the manifest of the ``truth.json`` beside the
    passes folder (when there is one saying ``"synthetic": true``): every passes file listed,
    with the manifest's row count (read from the Parquet footer; hashing 10^9 rows would cost
    more than reading them), and every other input in that folder (weather, sites) with the
    manifest's SHA-256. A file edited, cut short or foreign to the network is refused with one
    line."""
    from squeal import manifest

    root = Path(passes_dir).resolve().parent
    truth = manifest.truth_beside(root / manifest.TRUTH_NAME)
    if truth is None or truth.get("generator") != "squeal.network":
        return
    listed = truth.get("manifest", {}).get("files")
    where = root / manifest.TRUTH_NAME
    if not isinstance(listed, dict):
        raise SquealError(f"{where}: a synthetic network without a manifest: simulate it again")
    for f in files:
        rel = os.path.relpath(f.path.resolve(), root)
        entry = listed.get(rel)
        if not isinstance(entry, dict):
            raise SquealError(f"{f.path}: not a file of the synthetic network in {root} "
                              f"(not in {where})")
        try:
            with pq.ParquetFile(f.path) as parquet:  # the footer only; closed again
                rows = parquet.metadata.num_rows
        except (pa.ArrowException, OSError):
            continue  # the reader says what is wrong
        if rows != entry.get("rows"):
            raise SquealError(f"{f.path}: {rows} rows, the manifest in {where} says "
                              f"{entry.get('rows')} (cut short or changed): simulate it again")
    for p in other_inputs:
        if p is None:
            continue
        p = Path(p)
        if not p.is_file() or p.resolve().parent != root:
            continue
        entry = listed.get(p.name)
        if isinstance(entry, dict) and manifest.sha256_of(p) != entry.get("sha256"):
            raise SquealError(f"{p}: does not match the manifest in {where} (changed since "
                              "'squeal simulate --sites' wrote it): simulate it again")


def site_truths(passes_dir) -> dict:
    """Site -> generating values (:data:`squeal.site.TRUTH_KEYS`) when ``passes_dir`` is the
    passes folder of :func:`simulate_network` (its ``truth.json`` beside it), else ``{}``."""
    from squeal import manifest
    from squeal.site import TRUTH_KEYS

    truth = manifest.truth_beside(Path(passes_dir).resolve())
    if truth is None or truth.get("generator") != "squeal.network":
        return {}
    return {s["site"]: {**{k: s.get(k) for k in TRUTH_KEYS}, "targets": s.get("targets")}
            for s in truth.get("sites", [])}


def pooled_truth(passes_dir) -> dict | None:
    """The pooled model's target (common beta, alpha per site: what
    :func:`squeal.pooled.fit_pooled` converges to on the generator) recorded in the
    ``truth.json`` of :func:`simulate_network` beside ``passes_dir``, else None."""
    from squeal import manifest

    truth = manifest.truth_beside(Path(passes_dir).resolve())
    if truth is None or truth.get("generator") != "squeal.network":
        return None
    return truth.get("pooled_target")


def read_truth(path) -> dict:
    """``truth.json`` of a synthetic network, with ``sites`` keyed by site id."""
    truth = json.loads(Path(path).read_text())
    truth["sites"] = {s["site"]: s for s in truth["sites"]}
    return truth


@memo.memoize
def simulate_network_days(n_sites: int = 12, seed: int = 0, years: float = 3.0,
                          network: NetworkDesign | None = None) -> dict[str, dict]:
    """The per-day tables of the SYNTHETIC network of :func:`simulate_network` (same seed, sites,
    zones, weather, friction and passes per day), without simulating each pass: squeal counts
    are drawn per day, ``n_squeal ~ Binomial(n_passes, P)``
    (:func:`squeal.synthetic.simulate_days`), fast enough for a chapter.

    Returns
    -------
    dict
        Site -> ``{"days": per-day table, "truth": generating values (as in truth.json)}``.
    """
    from squeal import recovery, synthetic

    out = {}
    for site, site_seed, design in network_sites(n_sites, seed, network):
        n_days = synthetic._n_days(design, years)
        days = synthetic.simulate_days(seed=site_seed, n_days=n_days, design=design)
        out[site] = {"days": days, "truth": {"site": site, "tz": design.tz, "seed": site_seed,
                                             "axle_passes_per_day": design.axle_passes_per_day,
                                             **synthetic.truth_parameters(design),
                                             "targets": recovery.closed_form_targets(
                                                 design, n_days)}}
    return out
