"""squeal.book.standin: the book's stand-in is generated once, atomically, and reused."""

from __future__ import annotations

import multiprocessing

import pytest

from squeal.book import standin
from squeal.io import manifest
from squeal.studies import campaign_files, synthetic


def _files(root):
    return {k: str(v) for k, v in standin.standin_files(seed=5, years=0.05, root=root).items()}


def test_generated_once_then_reused_byte_identical(tmp_path):
    first = standin.standin_files(seed=5, years=0.05, root=tmp_path)
    assert set(first) == {"passes", "weather", "truth"}
    assert manifest.truth_beside(first["passes"])["synthetic"] is True
    stamp = first["passes"].stat().st_mtime_ns
    again = standin.standin_files(seed=5, years=0.05, root=tmp_path)
    assert again == first and again["passes"].stat().st_mtime_ns == stamp  # not rewritten
    # the same seed gives the same bytes as a fresh simulation
    fresh = campaign_files.write_campaign(synthetic.simulate_campaign(seed=5, years=0.05,
                                                                 progress=False),
                                     tmp_path / "fresh", progress=False)
    for key in ("passes", "weather"):
        assert fresh[key].read_bytes() == first[key].read_bytes()
    # nothing half-written and no lock file is left beside it: the cache holds the campaign
    # (and the fresh copy this test made), nothing else
    folder = standin.standin_folder(seed=5, years=0.05, root=tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([folder.name, "fresh"])


def test_key_names_seed_years_version_and_source(tmp_path):
    folder = standin.standin_folder(seed=3, years=1, root=tmp_path)
    assert folder.name.startswith("standin-seed3-years1-v")
    assert folder.name.endswith(standin.source_hash())
    assert standin.standin_folder(seed=4, years=1, root=tmp_path) != folder


def test_parallel_callers_get_one_complete_campaign(tmp_path):
    with multiprocessing.get_context("fork").Pool(2) as pool:
        a, b = pool.map(_files, [tmp_path, tmp_path])
    assert a == b
    # one campaign and nothing else: the lock both waited on is gone
    assert [p.name for p in tmp_path.iterdir()] == [
        standin.standin_folder(seed=5, years=0.05, root=tmp_path).name]
    assert manifest.truth_beside(a["passes"]) is not None


def test_older_versions_of_the_same_campaign_are_removed(tmp_path):
    stale = tmp_path / "standin-seed5-years0.05-v0.0.1-000000000000"
    stale.mkdir()
    other = tmp_path / "standin-seed6-years0.05-v0.0.1-000000000000"
    other.mkdir()
    # lock files that earlier code left behind, one per version it made
    old_locks = [tmp_path / f".standin-seed5-years0.05-v0.0.1-{h}.lock"
                 for h in ("0" * 12, "1" * 12)]
    for lock in old_locks:
        lock.touch()
    other_lock = tmp_path / ".standin-seed6-years0.05-v0.0.1-000000000000.lock"
    other_lock.touch()
    standin.standin_files(seed=5, years=0.05, root=tmp_path)
    assert not stale.exists() and other.exists()
    assert not any(lock.exists() for lock in old_locks)
    assert other_lock.exists()  # another campaign's: left to its own next generation


def test_key_numbers_are_the_analysis_and_are_then_read_back(tmp_path, monkeypatch):
    from squeal.analysis import site

    numbers = standin.standin_key_numbers(seed=5, years=0.05, root=tmp_path)
    files = standin.standin_files(seed=5, years=0.05, root=tmp_path)
    analysis = site.analyse_site(files["passes"], files["weather"],
                                 tz=synthetic.CampaignDesign().tz, methods=("bins",))
    assert numbers == {"passes_per_day": float(analysis.table.days["n_passes"].mean()),
                       "mean_speed_kmh": analysis.table.mean_speed_kmh,
                       "sd_speed_kmh": analysis.table.sd_speed_kmh,
                       "r2_bins": analysis.fits["bins"].r2_pearson}
    assert tuple(numbers) == standin.KEY_NUMBERS

    def no_second_analysis(*args, **kwargs):
        raise AssertionError("the stand-in was analysed again")

    monkeypatch.setattr(site, "analyse_site", no_second_analysis)
    assert standin.standin_key_numbers(seed=5, years=0.05, root=tmp_path) == numbers
    # another bin width is another analysis
    with pytest.raises(AssertionError, match="analysed again"):
        standin.standin_key_numbers(seed=5, years=0.05, bin_width_percent=5, root=tmp_path)


def test_key_numbers_go_with_their_campaign(tmp_path):
    standin.standin_key_numbers(seed=5, years=0.05, root=tmp_path)
    folder = standin.standin_folder(seed=5, years=0.05, root=tmp_path)
    assert (folder / "key-numbers-bins10.json").is_file()
    # the campaign's own files are untouched: the manifest still verifies them
    files = standin.standin_files(seed=5, years=0.05, root=tmp_path)
    assert manifest.verify_inputs(files["passes"], [files["weather"]]) is not None
    assert [p.name for p in folder.iterdir() if p.name.startswith(".")] == []


def test_recorded_key_numbers_are_read_back_without_analysing(tmp_path, monkeypatch):
    from squeal.analysis import site

    files = standin.standin_files(seed=5, years=0.05, root=tmp_path)
    analysis = site.analyse_site(files["passes"], files["weather"],
                                 tz=synthetic.CampaignDesign().tz)  # bins and mle, as field-fit
    recorded = standin.record_key_numbers(analysis, seed=5, years=0.05, root=tmp_path)
    assert recorded["r2_bins"] == analysis.fits["bins"].r2_pearson

    def no_second_analysis(*args, **kwargs):
        raise AssertionError("the stand-in was analysed again")

    monkeypatch.setattr(site, "analyse_site", no_second_analysis)
    assert standin.standin_key_numbers(seed=5, years=0.05, root=tmp_path) == recorded
