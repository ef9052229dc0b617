"""Outputs never damage inputs or earlier outputs (squeal.io.safeio, squeal.io.manifest, the
CLI)."""

from __future__ import annotations

import errno
import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from squeal import __version__ as squeal_version
from squeal import cli
from squeal.errors import SquealError
from squeal.io import manifest, safeio
from squeal.studies import campaign_files, synthetic

SQUEAL = Path(sys.executable).with_name("squeal")
PASSES = ("timestamp,speed_kmh,squeal\n"
          "2019-03-01T09:00:00+10:30,30,0\n2019-03-01T10:00:00+10:30,20,1\n"
          "2019-03-02T09:00:00+10:30,40,0\n2019-03-02T11:00:00+10:30,-10,1\n")
WEATHER = "date,rh_percent\n2019-03-01,50\n2019-03-02,60\n"


def squeal(*args, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([str(SQUEAL), *map(str, args)], capture_output=True, text=True,
                          timeout=300, cwd=cwd)


def one_line(result, status=2) -> str:
    assert result.returncode == status, (result.stdout, result.stderr)
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    return lines[0]


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(safeio.TEMP_SUFFIX))


@pytest.fixture
def site(tmp_path):
    (tmp_path / "passes.csv").write_text(PASSES)
    (tmp_path / "weather.csv").write_text(WEATHER)
    return tmp_path


DAYS = ["days", "--passes", "passes.csv", "--weather", "weather.csv"]


@pytest.mark.parametrize("extra, link", [
    (["--out", "passes.csv"], None),
    (["--out", "weather.csv"], None),
    (["--lenient", "--rejects", "passes.csv"], None),
    (["--out", "link.csv"], "symlink"),
    (["--out", "hard.csv"], "hardlink"),
    (["--out", "./sub/../passes.csv"], "subdir"),
    (["--lenient", "--rejects", "x.csv", "--out", "x.csv"], None),
])
def test_an_output_that_is_an_input_or_another_output_is_refused(site, extra, link):
    if link == "symlink":
        os.symlink("passes.csv", site / "link.csv")
    elif link == "hardlink":
        os.link(site / "passes.csv", site / "hard.csv")
    elif link == "subdir":
        (site / "sub").mkdir()
    before = {p.name: digest(p) for p in site.iterdir() if p.is_file()}
    line = one_line(squeal(*DAYS, *extra, cwd=site))
    assert "refusing to overwrite" in line
    assert {p.name: digest(p) for p in site.iterdir() if p.is_file()} == before
    assert not (site / "x.csv").exists()


def test_fit_plot_and_rejects_cannot_overwrite_inputs(site):
    os.symlink("passes.csv", site / "plot.png")  # a plot's name that is an input
    for extra in (["--plot", "plot.png"], ["--lenient", "--rejects", "weather.csv"],
                  ["--lenient", "--rejects", "r.png", "--plot", "r.png"]):
        line = one_line(squeal("fit", "--passes", "passes.csv", "--weather", "weather.csv",
                               *extra, cwd=site))
        assert "refusing to overwrite" in line
    assert (site / "passes.csv").read_text() == PASSES
    assert (site / "weather.csv").read_text() == WEATHER


def test_a_campaign_manifest_is_an_input(tmp_path):
    squeal("simulate", "--out", tmp_path / "c", "--years", "0.02", "--seed", "1")
    truth = (tmp_path / "c" / "truth.json").read_text()
    line = one_line(squeal("days", "--passes", tmp_path / "c/passes.parquet", "--weather",
                           tmp_path / "c/weather.csv", "--out", tmp_path / "c/truth.json"))
    assert "refusing to overwrite" in line and "manifest" in line
    assert (tmp_path / "c" / "truth.json").read_text() == truth


@pytest.mark.parametrize("out, fragment", [
    ("outdir", "is a directory"),
    ("x" * 300 + ".csv", "file name too long"),
    ("passes.csv/days.csv", "is not a folder"),
    ("missing/days.csv", "does not exist"),
])
def test_an_output_that_cannot_be_a_file_is_refused_before_reading(site, out, fragment):
    (site / "outdir").mkdir()
    assert fragment in one_line(squeal(*DAYS, "--out", out, cwd=site))
    assert (site / "passes.csv").read_text() == PASSES


def test_a_failed_write_leaves_the_earlier_output_and_no_temporary(site, monkeypatch, capsys):
    (site / "days.csv").write_text("earlier output\n")
    (site / "passes.csv").write_text(PASSES.replace("-10", "10"))

    def disk_full(self, f, **kw):
        f.write("date,n_passes\n2019-03-01,")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.chdir(site)
    monkeypatch.setattr(pd.DataFrame, "to_csv", disk_full)
    assert cli.main(DAYS + ["--out", "days.csv"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["squeal: error: days.csv: cannot write: no space left on the device"]
    assert (site / "days.csv").read_text() == "earlier output\n"
    assert leftovers(site) == []


def test_an_interrupt_during_a_write_removes_the_temporary(site, monkeypatch, capsys):
    (site / "days.csv").write_text("earlier output\n")
    (site / "passes.csv").write_text(PASSES.replace("-10", "10"))

    def interrupted(self, f, **kw):
        f.write("date,n_passes\n")
        raise safeio.Interrupted(signal.SIGTERM)

    monkeypatch.chdir(site)
    monkeypatch.setattr(pd.DataFrame, "to_csv", interrupted)
    assert cli.main(DAYS + ["--out", "days.csv"]) == 143
    assert capsys.readouterr().err.strip() == "squeal: interrupted"
    assert (site / "days.csv").read_text() == "earlier output\n"
    assert leftovers(site) == []


def test_disk_full_on_a_real_small_file_system(site, tmp_path_factory):
    """A 64 kB tmpfs (needs root; elsewhere the monkeypatched test above covers it)."""
    full = tmp_path_factory.mktemp("full")
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(full)],
                      capture_output=True).returncode != 0:
        pytest.skip("cannot mount a tmpfs here")
    try:
        (full / "days.csv").write_text("earlier output\n")
        with open(full / "filler", "wb") as f, pytest.raises(OSError):
            f.write(b"x" * 100_000)
            f.flush()
        lines = ["timestamp,speed_kmh,squeal"] + [
            f"2019-03-{1 + i // 1440:02d}T{i // 60 % 24:02d}:{i % 60:02d}:00+10:30,30,0"
            for i in range(3000)]
        (site / "passes.csv").write_text("\n".join(lines) + "\n")
        (site / "weather.csv").write_text("date,rh_percent\n" + "".join(
            f"2019-03-{d:02d},50\n" for d in range(1, 29)))
        line = one_line(squeal(*DAYS, "--out", full / "days.csv", cwd=site))
        assert "no space left on the device" in line
        assert (full / "days.csv").read_text() == "earlier output\n"
        assert leftovers(full) == []
    finally:
        subprocess.run(["umount", str(full)], check=False)


def test_atomic_output_replaces_only_when_complete(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError), safeio.atomic_output(target) as f:
        f.write("half")
        raise RuntimeError
    assert target.read_text() == "old" and leftovers(tmp_path) == []
    safeio.write_text(target, "new")
    assert target.read_text() == "new" and leftovers(tmp_path) == []


# ------------------------------------------------------------------------------------------
# Campaigns: whole or absent, with a manifest
# ------------------------------------------------------------------------------------------

def test_simulate_writes_a_manifest_that_matches_the_files(tmp_path):
    result = squeal("simulate", "--out", tmp_path / "c", "--years", "0.02", "--seed", "7",
                    "--format", "csv", "--weather", "half-hourly")
    assert result.returncode == 0, result.stderr
    truth = json.loads((tmp_path / "c" / "truth.json").read_text())
    m = truth["manifest"]
    assert (m["seed"], m["years"], m["format"], m["weather"]) == (7, 0.02, "csv", "half-hourly")
    assert m["package_version"] == squeal_version
    assert set(m["files"]) == {"passes.csv", "weather.csv"}
    for name, entry in m["files"].items():
        path = tmp_path / "c" / name
        assert entry["sha256"] == digest(path)
        assert entry["rows"] == len(path.read_text().splitlines()) - 1
    assert sorted(p.name for p in (tmp_path / "c").iterdir()) == [
        "passes.csv", "truth.json", "weather.csv"]
    assert leftovers(tmp_path) == []


def test_simulate_refuses_a_non_empty_folder_and_force_replaces_only_a_campaign(tmp_path):
    out = tmp_path / "c"
    assert squeal("simulate", "--out", out, "--years", "0.02", "--seed", "1").returncode == 0
    first = digest(out / "passes.parquet")
    assert "not empty" in one_line(squeal("simulate", "--out", out, "--years", "0.02",
                                          "--format", "csv"))
    assert digest(out / "passes.parquet") == first
    result = squeal("simulate", "--out", out, "--years", "0.02", "--seed", "2",
                    "--format", "csv", "--force")
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in out.iterdir()) == ["passes.csv", "truth.json", "weather.csv"]
    assert json.loads((out / "truth.json").read_text())["manifest"]["seed"] == 2
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("a user's own file")
    assert "only an earlier campaign" in one_line(
        squeal("simulate", "--out", mine, "--years", "0.02", "--force"))
    assert (mine / "notes.txt").read_text() == "a user's own file"
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize("seed, years, fragment", [
    ("-1", "1", "must be >= 0"), ("1.5", "1", "not an integer"),
    ("1", "0.0001", "less than one day"), ("1", "0", "must be > 0"),
])
def test_simulate_refuses_bad_seeds_and_lengths(tmp_path, seed, years, fragment):
    assert fragment in one_line(squeal("simulate", "--out", tmp_path / "c", "--seed", seed,
                                       "--years", years))
    assert not (tmp_path / "c").exists()


@pytest.fixture(scope="module")
def two_campaigns(tmp_path_factory):
    root = tmp_path_factory.mktemp("campaigns")
    for seed in (1, 2):
        campaign_files.write_campaign(synthetic.simulate_campaign(seed=seed, n_days=20,
                                                             progress=False),
                                 root / f"s{seed}", format="csv", progress=False)
    return root


def test_days_refuses_a_campaign_file_cut_short(two_campaigns, tmp_path):
    import shutil

    c = tmp_path / "c"
    shutil.copytree(two_campaigns / "s1", c)
    lines = (c / "passes.csv").read_bytes().splitlines(keepends=True)
    (c / "passes.csv").write_bytes(b"".join(lines[: len(lines) // 3]))  # at a row boundary
    line = one_line(squeal("days", "--passes", c / "passes.csv", "--weather", c / "weather.csv"))
    assert "does not match the manifest" in line


def test_days_refuses_mixed_campaigns(two_campaigns, tmp_path):
    import shutil

    c = tmp_path / "c"
    shutil.copytree(two_campaigns / "s1", c)
    shutil.copy(two_campaigns / "s2" / "weather.csv", c / "weather.csv")
    assert "does not match the manifest" in one_line(
        squeal("fit", "--passes", c / "passes.csv", "--weather", c / "weather.csv"))
    assert "different synthetic campaigns" in one_line(
        squeal("days", "--passes", two_campaigns / "s1" / "passes.csv",
               "--weather", two_campaigns / "s2" / "weather.csv"))
    good = squeal("days", "--passes", two_campaigns / "s1" / "passes.csv",
                  "--weather", two_campaigns / "s1" / "weather.csv")
    assert good.returncode == 0, good.stderr


def test_verify_inputs_needs_a_manifest(tmp_path):
    (tmp_path / "truth.json").write_text(json.dumps({"synthetic": True}))
    (tmp_path / "passes.csv").write_text(PASSES)
    with pytest.raises(SquealError, match="without a manifest"):
        manifest.verify_inputs(tmp_path / "passes.csv", [])


# ------------------------------------------------------------------------------------------
# Real signals to real runs
# ------------------------------------------------------------------------------------------

def _wait_for(predicate, timeout=60.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if predicate():
            return True
        time.sleep(0.002)
    return False


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_simulate_killed_mid_write_leaves_the_previous_campaign(tmp_path, sig):
    out = tmp_path / "c"
    assert squeal("simulate", "--out", out, "--years", "0.3", "--seed", "1",
                  "--format", "csv").returncode == 0
    before = {p.name: digest(p) for p in out.iterdir()}
    proc = subprocess.Popen([str(SQUEAL), "simulate", "--out", str(out), "--years", "0.3",
                             "--seed", "2", "--format", "csv", "--force"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # the new campaign is being written once its temporary folder holds a file
    assert _wait_for(lambda: any(any(d.iterdir()) for d in tmp_path.iterdir()
                                 if d.name.endswith(safeio.TEMP_SUFFIX) and d.is_dir()))
    proc.send_signal(sig)  # SIGHUP: the terminal closed
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + sig and err.strip().splitlines()[-1] == "squeal: interrupted"
    assert {p.name: digest(p) for p in out.iterdir()} == before
    assert leftovers(tmp_path) == []
    later = squeal("days", "--passes", out / "passes.csv", "--weather", out / "weather.csv")
    assert later.returncode == 0, later.stderr


def test_days_interrupted_at_any_moment_leaves_the_earlier_output(tmp_path):
    campaign = synthetic.simulate_campaign(seed=3, n_days=120, progress=False)
    paths = campaign_files.write_campaign(campaign, tmp_path / "c", format="csv", progress=False)
    out = tmp_path / "days.csv"
    args = [str(SQUEAL), "days", "--passes", str(paths["passes"]), "--weather",
            str(paths["weather"]), "--out", str(out)]
    assert subprocess.run(args, capture_output=True, timeout=120).returncode == 0
    complete = out.read_text()
    assert complete.count("\n") == 1 + 120
    outcomes = set()
    for delay in (0.3, 0.8, 1.5, 2.5):
        out.write_text("earlier output\n")
        proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(delay)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
        assert "Traceback" not in err
        # -SIGINT: the signal came before the interpreter had started (no program can catch a
        # signal before it runs; seen on a loaded machine at 0.3 s) -- then nothing was written
        assert proc.returncode in (0, 130, -signal.SIGINT)
        if proc.returncode == -signal.SIGINT:
            assert out.read_text() == "earlier output\n"
        if proc.returncode == 130:
            assert err.strip().splitlines()[-1] == "squeal: interrupted"
        # the earlier output, or (signal after the replace, or no signal in time) the new, whole
        assert out.read_text() in ("earlier output\n", complete)
        assert leftovers(tmp_path) == []
        outcomes.add((proc.returncode, out.read_text() == complete))
    assert (130, False) in outcomes  # at least one run was stopped before its output replaced


def test_a_network_campaign_is_whole_or_absent_too(tmp_path):
    out = tmp_path / "net"
    first = squeal("simulate", "--sites", "2", "--years", "0.02", "--seed", "1", "--out", out)
    assert first.returncode == 0, first.stderr
    assert first.stdout.split()[0].startswith(str(out))  # paths printed where they now are
    before = {p.relative_to(out): digest(p) for p in out.rglob("*") if p.is_file()}
    assert "not empty" in one_line(squeal("simulate", "--sites", "2", "--years", "0.02",
                                          "--out", out))
    assert {p.relative_to(out): digest(p) for p in out.rglob("*") if p.is_file()} == before
    again = squeal("simulate", "--sites", "2", "--years", "0.02", "--seed", "2", "--out", out,
                   "--force")
    assert again.returncode == 0, again.stderr
    assert json.loads((out / "truth.json").read_text())["seed"] == 2
    assert leftovers(tmp_path) == []
