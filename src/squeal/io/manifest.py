"""The manifest of a synthetic campaign folder, and its check before the files are read.

``squeal simulate`` (:func:`squeal.studies.campaign_files.write_campaign`) writes, in
``truth.json`` beside
the data, a ``manifest``: seed, years, passes format, weather kind, the package version and,
for each data file, its row count and SHA-256. ``squeal days`` and ``squeal fit``, seeing a
``truth.json`` that says ``"synthetic": true`` beside an input, call :func:`verify_inputs`
before reading: a file that does not match its manifest (cut short, edited, copied from another
campaign) or inputs from campaigns of different seeds are refused with one line.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Iterable
from pathlib import Path

from squeal.errors import SquealError

TRUTH_NAME = "truth.json"
#: The generating values a synthetic campaign's or site's ``truth.json`` records.
TRUTH_KEYS = ("alpha", "beta", "kappa", "mean_speed_kmh", "sd_speed_kmh")
_CHUNK = 1 << 20


def sha256_of(path) -> str:
    """Hex SHA-256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        while chunk := f.read(_CHUNK):
            digest.update(chunk)
    return digest.hexdigest()


def file_entry(path, rows: int) -> dict:
    """``{"rows": rows, "sha256": ...}`` of one data file."""
    return {"rows": int(rows), "sha256": sha256_of(path)}


def truth_beside(path) -> dict | None:
    """The parsed ``truth.json`` of a synthetic campaign in the folder of ``path``, or None.

    A ``truth.json`` that is not this generator's (unreadable, not JSON, or without
    ``"synthetic": true``) is not a campaign's and gives None.
    """
    truth = Path(path).resolve().parent / TRUTH_NAME
    try:
        data = json.loads(truth.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or data.get("synthetic") is not True:
        return None
    return data


def _manifest_files(truth: dict) -> tuple[dict | None, object]:
    """(file name -> entry, seed) of a campaign's manifest; a network's (a list of entries with
    ``path``, :mod:`squeal.io.network`) too. None when there is no manifest."""
    manifest = truth.get("manifest")
    if isinstance(manifest, dict) and isinstance(manifest.get("files"), dict):
        return manifest["files"], manifest.get("seed")
    if isinstance(manifest, list):
        files = {str(e["path"]): e for e in manifest if isinstance(e, dict) and "path" in e}
        return files, truth.get("seed")
    return None, None


def verify_inputs(passes_path, weather_paths) -> int | None:
    """Check every input that sits in a synthetic campaign folder against its manifest.

    Returns the manifest's row count of the passes file (for the caller to compare with the
    rows it reads), or None when the passes are not in a campaign folder.

    Raises
    ------
    SquealError
        A campaign ``truth.json`` without a manifest, an input the manifest lists whose SHA-256
        differs from the manifest's, or inputs from campaigns with different seeds. (A file
        the manifest does not list is not the campaign's, and is not checked.)
    """
    seeds = {}
    expected_rows = None
    for label, p in [("--passes", passes_path)] + [("--weather", w) for w in weather_paths]:
        truth = truth_beside(p)
        if truth is None:
            continue
        path = Path(p)
        folder = path.resolve().parent
        where = folder / TRUTH_NAME
        files, seed = _manifest_files(truth)
        if files is None:
            raise SquealError(f"{where}: a synthetic campaign without a manifest (written by an "
                              "older 'squeal simulate'?): simulate it again")
        entry = files.get(path.resolve().name)
        if not isinstance(entry, dict) or not path.is_file():
            continue  # a file the campaign did not write (or none: the reader says so)
        if sha256_of(path) != entry.get("sha256"):
            raise SquealError(f"{path}: does not match the manifest in {where} (cut short or "
                              "changed since 'squeal simulate' wrote it): simulate it again")
        seeds[label] = seed
        if label == "--passes":
            expected_rows = entry.get("rows")
    if len(set(map(str, seeds.values()))) > 1:
        shown = ", ".join(f"{k} seed {v}" for k, v in seeds.items())
        raise SquealError(f"inputs come from different synthetic campaigns ({shown})")
    return expected_rows


def check_replaceable_folder(out: Path, force: bool, known_names: Iterable[str],
                             is_earlier: Callable[[dict | None], bool], what: str,
                             made_by: str) -> None:
    """Refuse a non-empty folder ``out`` unless ``force`` -- and even then one that holds any
    name outside ``known_names`` or whose ``truth.json`` does not pass ``is_earlier`` (an earlier
    ``what``, written by ``made_by``), so ``--force`` never deletes a user's files.
    """
    if not out.exists():
        return
    if not out.is_dir():
        raise SquealError(f"{out}: exists and is not a folder")
    names = sorted(x.name for x in out.iterdir())
    if not names:
        return
    if not force:
        raise SquealError(f"{out}: folder is not empty (give --force to replace an earlier "
                          f"{what}, or a new folder)")
    known = set(known_names)
    strangers = [n for n in names if n not in known]
    if strangers or not is_earlier(truth_beside(out / TRUTH_NAME)):
        shown = ", ".join(strangers[:3]) or f"no truth.json of '{made_by}'"
        raise SquealError(f"{out}: --force replaces only an earlier {what}, and this folder "
                          f"holds other things ({shown})")
