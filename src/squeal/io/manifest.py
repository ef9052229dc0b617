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
import os
import stat
from collections.abc import Callable, Iterable
from pathlib import Path

from squeal.errors import SquealError

TRUTH_NAME = "truth.json"
#: The generating values a synthetic campaign's or site's ``truth.json`` records.
TRUTH_KEYS = ("alpha", "beta", "kappa", "mean_speed_kmh", "sd_speed_kmh")
_CHUNK = 1 << 20
_MAX_TRUTH_BYTES = 64 << 20


def sha256_of(path) -> str:
    """Hex SHA-256 of a file's bytes (remembered for a file unchanged since: same device,
    inode, size and modification time, so that a run that checks an input twice hashes it
    once)."""
    try:
        st = os.stat(path)
        key = (st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns)
    except OSError:
        key = None
    if key is not None and key in _SHA_SEEN:
        return _SHA_SEEN[key]
    digest = _sha256_now(path)
    if key is not None:
        _SHA_SEEN[key] = digest
    return digest


_SHA_SEEN: dict = {}


def _sha256_now(path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        while chunk := f.read(_CHUNK):
            digest.update(chunk)
    return digest.hexdigest()


def file_entry(path, rows: int) -> dict:
    """``{"rows": rows, "sha256": ...}`` of one data file."""
    return {"rows": int(rows), "sha256": sha256_of(path)}


def _read_truth(truth: Path) -> dict | None:
    """The parsed ``truth.json`` at ``truth`` if it is a synthetic campaign's; None when there
    is no such file, or it is JSON of another kind. Raises :class:`SquealError` (one line) for
    one that cannot be read: not a regular file (a folder; a FIFO is never opened, which could
    block), unreadable, not UTF-8 or not JSON (null bytes, cut short)."""
    try:
        st = os.stat(truth)
    except FileNotFoundError:
        return None
    except OSError as err:
        raise SquealError(f"{truth}: cannot read the campaign manifest beside the inputs: "
                          f"{err.strerror or err}") from None
    if not stat.S_ISREG(st.st_mode):
        raise SquealError(f"{truth}: beside the inputs, and not a regular file (a campaign's "
                          "manifest is a JSON file): remove or rename it")
    try:
        with open(truth, "rb") as f:
            raw = f.read(_MAX_TRUTH_BYTES + 1)
    except OSError as err:
        raise SquealError(f"{truth}: cannot read the campaign manifest beside the inputs: "
                          f"{err.strerror or err}") from None
    try:
        data = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as err:
        why = "not UTF-8" if isinstance(err, UnicodeDecodeError) else (
            "more than 64 MiB" if len(raw) > _MAX_TRUTH_BYTES else f"not JSON ({err})")
        raise SquealError(f"{truth}: the campaign manifest beside the inputs cannot be read: "
                          f"{why}; a campaign cut short? simulate it again, or remove the "
                          "file") from None
    if not isinstance(data, dict) or data.get("synthetic") is not True:
        return None
    return data


def read_truth_beside(path) -> dict | None:
    """The parsed ``truth.json`` of a synthetic campaign in the folder of ``path``, None when
    there is none (or a JSON file of another kind); an unreadable one is an error
    (:func:`_read_truth`)."""
    return _read_truth(Path(path).resolve().parent / TRUTH_NAME)


def truth_beside(path) -> dict | None:
    """As :func:`read_truth_beside`, but an unreadable ``truth.json`` gives None (for what
    only asks whether an input is synthetic; every reader checks with
    :func:`read_truth_beside` first)."""
    try:
        return read_truth_beside(path)
    except SquealError:
        return None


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
    passes = [passes_path] if isinstance(passes_path, (str, os.PathLike)) else list(passes_path)
    for label, p in ([("--passes", p) for p in passes]
                     + [("--weather", w) for w in weather_paths]):
        checked = _check_file(p)
        if checked is None:
            continue
        seed, rows = checked
        seeds.setdefault(label, seed)
        if seeds[label] != seed:
            seeds[label + " (another file)"] = seed
        if label == "--passes" and len(passes) == 1:
            expected_rows = rows
    if len(set(map(str, seeds.values()))) > 1:
        shown = ", ".join(f"{k} seed {v}" for k, v in seeds.items())
        raise SquealError(f"inputs come from different synthetic campaigns ({shown})")
    return expected_rows


def _check_file(p) -> tuple[object, object] | None:
    """(seed, rows) of an input that a synthetic campaign's manifest beside it lists, after
    checking its SHA-256; None for a file no campaign manifest lists."""
    truth = read_truth_beside(p)
    if truth is None:
        return None
    path = Path(p)
    where = path.resolve().parent / TRUTH_NAME
    files, seed = _manifest_files(truth)
    if files is None:
        raise SquealError(f"{where}: a synthetic campaign without a manifest (written by an "
                          "older 'squeal simulate'?): simulate it again")
    entry = files.get(path.resolve().name)
    if not isinstance(entry, dict) or not path.is_file():
        return None  # a file the campaign did not write (or none: the reader says so)
    if sha256_of(path) != entry.get("sha256"):
        raise SquealError(f"{path}: does not match the manifest in {where} (cut short or "
                          "changed since 'squeal simulate' wrote it): simulate it again")
    return seed, entry.get("rows")


def expected_rows(path) -> int | None:
    """The rows the campaign manifest beside ``path`` lists for it (after checking its
    SHA-256), or None for a file no manifest lists: the check every reader makes before
    reading an input."""
    checked = _check_file(path)
    return None if checked is None else checked[1]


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
