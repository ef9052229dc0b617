"""The book's SYNTHETIC stand-in campaign, generated once and kept under ``data/generated/``.

The chapters *The field fit* and *Reproduction report* (and their tests) analyse the same
campaign of ``squeal simulate``: :func:`standin_files` writes it once per (seed, years, package
version, package source) into :data:`squeal.paths.GENERATED` (git-ignored) and hands back the
paths of its passes, weather and truth files on every later call. The key includes a hash of
the package's source, so a change to the generator (or anything else in ``squeal``) makes a new
campaign instead of reusing one made by older code; the same seed gives byte-identical files
(:func:`squeal.studies.campaign_files.write_campaign`), so reuse never changes a number.

Generation is safe against parallel chapter executions: the first caller takes the entry's
lock (:func:`squeal.cache.filelock.entry_lock`) and writes the campaign
(:func:`squeal.studies.campaign_files.write_campaign` builds it in a temporary folder beside the
final one
and renames it into place, one atomic step); the others wait for the lock and then reuse it,
so no process sees half a file. The lock file is removed with the lock, so the cache holds
only campaigns once they are made.

:func:`record_key_numbers` keeps the campaign's headline numbers (passes a day, speeds, the
bins fit's R^2) from the field-fit chapter's analysis in a small JSON file in the campaign's
folder (same key), and :func:`standin_key_numbers` reads them back (analysing the campaign
itself only when no chapter has yet), so a page that only quotes them (the introduction's
key-results box) neither reads 2 million passes again nor imports the analysis stack.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from squeal import __version__, paths
from squeal.cache import filelock, memo
from squeal.io import safeio

# squeal.studies.synthetic and squeal.analysis.site (numpy, pandas, scipy) are imported only where
# a campaign
# is made or analysed, so reading the cached key numbers stays cheap.

FILES = ("passes", "weather", "truth")


def source_hash() -> str:
    """First 12 hex digits of :func:`squeal.cache.memo.source_hash` (every module of the installed
    ``squeal`` package, subpackages included, names and contents in sorted order)."""
    return memo.source_hash()[:12]


def standin_folder(seed: int = 0, years: float = 3, root: Path | None = None) -> Path:
    """Where the stand-in of ``seed`` and ``years`` of this version of the package lives."""
    root = Path(paths.GENERATED if root is None else root)
    return root / f"standin-seed{int(seed)}-years{float(years):g}-v{__version__}-{source_hash()}"


def _files(folder: Path) -> dict[str, Path]:
    return {"passes": folder / "passes.parquet", "weather": folder / "weather.csv",
            "truth": folder / "truth.json"}


def standin_files(seed: int = 0, years: float = 3, root: Path | None = None) -> dict[str, Path]:
    """Paths (``passes``, ``weather``, ``truth``) of the stand-in campaign, made on first use.

    Parameters
    ----------
    seed : int
        Seed of :func:`squeal.studies.synthetic.simulate_campaign`.
    years : float
        Length of the campaign [years].
    root : path, optional
        Folder of the cache; default :data:`squeal.paths.GENERATED`.
    """
    folder = standin_folder(seed, years, root)
    if folder.is_dir():
        return _files(folder)
    folder.parent.mkdir(parents=True, exist_ok=True)
    # one writer; the others wait, then reuse its files; the lock file goes with the lock
    with filelock.entry_lock(folder.parent / f".{folder.name}.lock"):
        if not folder.is_dir():
            from squeal.studies import campaign_files, synthetic

            campaign = synthetic.simulate_campaign(seed=seed, years=years, progress=False)
            # write_campaign builds the folder beside its final name and renames it into place
            campaign_files.write_campaign(campaign, folder, format="parquet", progress=False)
            _remove_older(folder)
    return _files(folder)


def _remove_older(current: Path) -> None:
    """Remove the stand-ins of the same seed and years made by other versions of the code,
    and the lock files of theirs that no process holds (left by a killed run, or by earlier
    code that kept its lock files)."""
    prefix = current.name.split("-v")[0] + "-v"
    for other in current.parent.glob(prefix + "*"):
        if other != current and other.is_dir():
            shutil.rmtree(other, ignore_errors=True)
    filelock.remove_unused_locks(current.parent.glob(f".{prefix}*.lock"))


KEY_NUMBERS = ("passes_per_day", "mean_speed_kmh", "sd_speed_kmh", "r2_bins")


def _key_numbers_file(seed, years, bin_width_percent, root) -> Path:
    folder = standin_folder(seed, years, root)
    return folder / f"key-numbers-bins{float(bin_width_percent):g}.json"


def record_key_numbers(analysis, seed: int = 0, years: float = 3,
                       root: Path | None = None) -> dict[str, float]:
    """Keep the headline numbers of an analysis of the stand-in of ``seed`` and ``years`` (a
    :class:`squeal.analysis.site.SiteAnalysis` with a bins fit, as the field-fit chapter makes it),
    so
    that :func:`standin_key_numbers` reads them instead of analysing the campaign again.

    Returns the numbers (see :func:`standin_key_numbers`). The file is written atomically into
    the campaign's folder, which must exist (the analysis read it).
    """
    fit = analysis.fits["bins"]
    numbers = {"passes_per_day": float(analysis.table.days["n_passes"].mean()),
               "mean_speed_kmh": float(analysis.table.mean_speed_kmh),
               "sd_speed_kmh": float(analysis.table.sd_speed_kmh),
               "r2_bins": float(fit.r2_pearson)}
    cache = _key_numbers_file(seed, years, fit.bin_width_percent, root)
    safeio.write_text(cache, json.dumps(numbers, indent=1) + "\n")
    return numbers


def standin_key_numbers(seed: int = 0, years: float = 3, bin_width_percent: float = 10.0,
                        root: Path | None = None) -> dict[str, float]:
    """Headline numbers of the SYNTHETIC stand-in campaign, analysed once and then reused.

    The numbers come from the file :func:`record_key_numbers` wrote when the field-fit chapter
    analysed the campaign; where there is none yet (that chapter has not run on this version of
    the code), the campaign (:func:`standin_files`) is read and fitted with
    :func:`squeal.analysis.site.analyse_campaign`, the field-fit chapter's own call (under ``make
    book``
    the two share one analysis through :mod:`squeal.cache.memo`), and the numbers are recorded. The
    file lies in the campaign's folder, so it shares its key of
    seed, years, package version and source and goes with it; JSON keeps every float exactly,
    so a cached number equals a recomputed one.

    Parameters
    ----------
    seed, years, root
        As :func:`standin_files`.
    bin_width_percent : float
        Width of the humidity bins of the fit [% RH].

    Returns
    -------
    dict
        ``passes_per_day`` (mean axle passes per used day), ``mean_speed_kmh`` and
        ``sd_speed_kmh`` (of the used passes [km/h]), ``r2_bins`` (squared correlation of the
        bin means and the fitted model, the paper's R^2).
    """
    cache = _key_numbers_file(seed, years, bin_width_percent, root)
    if cache.is_file():
        return json.loads(cache.read_text())
    from squeal.analysis import site
    from squeal.studies import synthetic

    files = standin_files(seed, years, root)
    # the field-fit chapter's very call (squeal.cache.memo): under make book one analysis serves
    # both
    analysis = site.analyse_campaign(files, tz=synthetic.CampaignDesign().tz,
                                     bin_width_percent=bin_width_percent)
    return record_key_numbers(analysis, seed, years, root)
