"""A network of wayside sites on disk: the dataset layout, its sites table and its truth.

The paper fits one 300 m curve. A rail operator has detectors at many curves, in several time
zones, for years. This module defines how such a network's files are laid out (also in
``data/README.md``), for field data and for the synthetic networks of
:mod:`squeal.studies.network` alike:

- ``DIR/sites.csv``: ``site,tz`` (more columns allowed, e.g. ``name``); one row per site, its
  IANA time zone (local days are local to each site, daylight saving included);
- ``DIR/passes/site=<id>/year=<yyyy>/part-*.parquet``: ``timestamp`` (zone-aware),
  ``speed_kmh``, ``squeal`` and the optional columns of one site's passes;
- ``DIR/weather.csv``: ``site,date,rh_percent`` (or ``site,timestamp,rh_percent``, sub-daily);
- ``DIR/truth.json``: for a synthetic network only, each site's generating values, the values a
  fit of its data converges to (``targets``) and a manifest of the files written.

A site id is a non-empty string of letters, digits, ``-`` and ``_`` (:data:`SITE_ID`).
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from squeal.errors import InputError, SquealError

#: What a site id may be: letters, digits, ``-`` and ``_``, at least one character.
#: The ``generator`` tag of a synthetic network's ``truth.json``.
NETWORK_GENERATOR = "squeal.studies.network"
#: What a network folder holds (``truth.json`` only when synthetic).
NETWORK_FILES = ("sites.csv", "passes", "weather.csv", "truth.json")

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

    Read by the one located-table core (:func:`squeal.io.tables.open_table`: BOM, LF/CRLF/CR line
    ends, quoted fields, physical line numbers) and checked row by row: a missing, bad or
    repeated site id, or a zone unknown to zoneinfo, pandas or pyarrow
    (:func:`squeal.io.passes.zone_problem`), stops with one line naming the file, line and column
    (:class:`squeal.errors.InputError`).
    """
    from squeal.io import tables, timestamps

    source = tables.open_table(Path(path), ("site", "tz"), "sites", lenient=False,
                               parquet_columns=("site", "tz"))
    site, tz = (np.asarray(tables.trimmed_text(tables.as_array(source.table[c]).cast(
        pa.string()))[0].to_numpy(zero_copy_only=False), dtype=object) for c in ("site", "tz"))
    site_problem = [check_site_id(str(s)) if s is not None else "site id is empty"
                    for s in site]
    repeated = pd.Series(site).duplicated().to_numpy() & np.array(
        [p is None for p in site_problem], dtype=bool)
    zone_problem = [timestamps.zone_problem(str(z)) if z else "time zone is missing" for z in tz]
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
    from squeal.io import tables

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


def verify_network(passes_dir, files: list[PassesFile], other_inputs=()) -> None:
    """Check a synthetic network's files against the manifest of the ``truth.json`` beside the
    passes folder (when there is one saying ``"synthetic": true``): every passes file listed,
    with the manifest's row count (read from the Parquet footer; hashing 10^9 rows would cost
    more than reading them), and every other input in that folder (weather, sites) with the
    manifest's SHA-256. A file edited, cut short or foreign to the network is refused with one
    line."""
    from squeal.io import manifest

    root = Path(passes_dir).resolve().parent
    truth = manifest.read_truth_beside(root / manifest.TRUTH_NAME)
    if truth is None or truth.get("generator") != NETWORK_GENERATOR:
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
    """Site -> generating values (:data:`squeal.io.manifest.TRUTH_KEYS`) when ``passes_dir`` is the
    passes folder of :func:`simulate_network` (its ``truth.json`` beside it), else ``{}``."""
    from squeal.io import manifest

    truth = manifest.truth_beside(Path(passes_dir).resolve())
    if truth is None or truth.get("generator") != NETWORK_GENERATOR:
        return {}
    return {s["site"]: {**{k: s.get(k) for k in manifest.TRUTH_KEYS}, "targets": s.get("targets")}
            for s in truth.get("sites", [])}


def pooled_truth(passes_dir) -> dict | None:
    """The pooled model's target (common beta, alpha per site: what
    :func:`squeal.stats.pooled.fit_pooled` converges to on the generator) recorded in the
    ``truth.json`` of :func:`simulate_network` beside ``passes_dir``, else None."""
    from squeal.io import manifest

    truth = manifest.truth_beside(Path(passes_dir).resolve())
    if truth is None or truth.get("generator") != NETWORK_GENERATOR:
        return None
    return truth.get("pooled_target")


def read_truth(path) -> dict:
    """``truth.json`` of a synthetic network, with ``sites`` keyed by site id."""
    truth = json.loads(Path(path).read_text())
    truth["sites"] = {s["site"]: s for s in truth["sites"]}
    return truth
