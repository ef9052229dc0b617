"""A network of sites: layout, synthetic network, every engine against a plain recomputation,
bad rows in some partitions, a site without weather, and a real dask.distributed cluster."""

from __future__ import annotations

import json
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from squeal.errors import InputError, SquealError
from squeal.io import daytable, engines, network
from squeal.studies import network as synthetic_network

SQUEAL = Path(sys.executable).with_name("squeal")
N_DAYS = 100  # 2017-01-01 .. 2017-04-10: Adelaide's clocks go back on 2017-04-02


def squeal(*args) -> subprocess.CompletedProcess:
    return subprocess.run([str(SQUEAL), *map(str, args)], capture_output=True, text=True,
                          timeout=300)


@pytest.fixture(scope="module")
def net(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("net") / "N"
    synthetic_network.simulate_network(out, n_sites=3, seed=5, n_days=N_DAYS)
    return out


def plain_recomputation(root: Path, weather: pd.DataFrame | None = None) -> pd.DataFrame:
    """The (site, local day) table by plain pandas: tz_convert each timestamp to its site's
    zone, group by the local date, join the day's RH."""
    zones = pd.read_csv(root / "sites.csv").set_index("site")["tz"]
    frames = []
    for f in sorted((root / "passes").rglob("*.parquet")):
        site = network.site_of_path(f, root)
        t = pd.read_parquet(f)
        local = t["timestamp"].dt.tz_convert(zones[site]).dt.tz_localize(None)
        frames.append(pd.DataFrame({"site": site, "date": local.dt.normalize(),
                                    "squeal": t["squeal"].astype(int),
                                    "speed": t["speed_kmh"]}))
    passes = pd.concat(frames, ignore_index=True)
    days = passes.groupby(["site", "date"]).agg(
        n_passes=("squeal", "size"), n_squeal=("squeal", "sum"),
        mean_speed_kmh=("speed", "mean")).reset_index()
    if weather is None:
        weather = pd.read_csv(root / "weather.csv")
    weather = weather.assign(date=pd.to_datetime(weather["date"]))
    out = days.merge(weather, on=["site", "date"], how="inner")
    out["date"] = out["date"].astype("datetime64[ns]")
    return out[list(engines.SITE_DAY_COLUMNS)].sort_values(["site", "date"]).reset_index(
        drop=True)


def load(root: Path, engine: str, **kw) -> engines.NetworkDays:
    return engines.load_network_days(root / "passes", [root / "weather.csv"],
                                     root / "sites.csv", engine=engine, **kw)


def assert_same_days(a: pd.DataFrame, b: pd.DataFrame) -> None:
    a = a.reset_index(drop=True)
    b = b.reset_index(drop=True)
    assert list(a["site"]) == list(b["site"])
    assert (a["date"].to_numpy() == b["date"].to_numpy()).all()
    for col in ("n_passes", "n_squeal"):
        assert (a[col].to_numpy() == b[col].to_numpy()).all(), col
    for col in ("rh_percent", "mean_speed_kmh"):
        np.testing.assert_allclose(a[col].to_numpy(float), b[col].to_numpy(float),
                                   rtol=1e-9, atol=0)


# --- layout and synthetic network -----------------------------------------------------------

def test_network_layout_zones_and_truth(net):
    sites = network.read_sites(net / "sites.csv")
    assert list(sites) == ["S01", "S02", "S03"]
    assert set(sites.values()) == set(synthetic_network.NETWORK_ZONES)  # with and without DST
    files = network.find_passes_files(net / "passes")
    assert {f.site for f in files} == set(sites)
    assert all(f.path.parent.name == "year=2017" for f in files)
    truth = network.read_truth(net / "truth.json")
    assert truth["synthetic"] is True
    alphas = [truth["sites"][s]["alpha"] for s in sites]
    betas = [truth["sites"][s]["beta"] for s in sites]
    traffic = [truth["sites"][s]["axle_passes_per_day"] for s in sites]
    assert len(set(alphas)) == len(set(betas)) == len(set(traffic)) == 3
    listed = truth["manifest"]["files"]
    assert set(listed) == {str(f.path.relative_to(net)) for f in files} | {"sites.csv",
                                                                           "weather.csv"}
    for f in files:
        assert pq.ParquetFile(f.path).metadata.num_rows == listed[str(f.path.relative_to(net))][
            "rows"]
    assert sum(listed[str(f.path.relative_to(net))]["rows"] for f in files) == truth["n_passes"]
    weather = pd.read_csv(net / "weather.csv")
    assert list(weather.columns) == ["site", "date", "rh_percent"]
    assert sorted(weather["site"].unique()) == list(sites)


def test_simulate_network_is_deterministic(net, tmp_path):
    again = tmp_path / "again"
    synthetic_network.simulate_network(again, n_sites=3, seed=5, n_days=N_DAYS)
    for path in sorted(p for p in net.rglob("*") if p.is_file()):
        rel = path.relative_to(net)
        assert (again / rel).read_bytes() == path.read_bytes(), rel
    other = tmp_path / "other"
    synthetic_network.simulate_network(other, n_sites=3, seed=6, n_days=N_DAYS)
    assert (other / "weather.csv").read_bytes() != (net / "weather.csv").read_bytes()


def test_simulate_network_refuses_a_full_folder_and_a_changed_file(net, tmp_path):
    out = tmp_path / "N"
    out.mkdir()
    (out / "mine.txt").write_text("a user's file")
    for force in ([], ["--force"]):
        run = squeal("simulate", "--sites", "2", "--years", "0.01", "--out", out, *force)
        assert run.returncode == 2 and "Traceback" not in run.stderr
    assert (out / "mine.txt").read_text() == "a user's file"
    copy = tmp_path / "copy"
    shutil.copytree(net, copy)
    (path,) = (copy / "passes" / "site=S02").rglob("*.parquet")
    pq.write_table(pq.read_table(path).slice(0, 100), path)  # cut short
    with pytest.raises(SquealError, match=r"100 rows, the manifest .* says"):
        load(copy, "duckdb")
    shutil.copytree(net / "passes", copy / "passes", dirs_exist_ok=True)
    (copy / "weather.csv").write_text((net / "weather.csv").read_text().replace(",5", ",6", 1))
    with pytest.raises(SquealError, match=r"weather.csv: does not match the manifest"):
        load(copy, "duckdb")


def test_site_ids_and_sites_file_checks(tmp_path):
    assert network.check_site_id("West_Curve-3") is None
    assert "letters" in network.check_site_id("a b")
    assert network.check_site_id("") == "site id is empty"
    bad = tmp_path / "sites.csv"
    bad.write_text("site,tz\nA,Australia/Perth\nB,Mars/Olympus\n")
    with pytest.raises(InputError, match=r"sites.csv:3: column tz: unknown time zone"):
        network.read_sites(bad)
    bad.write_text("site,tz\nA,Australia/Perth\nA,Australia/Perth\n")
    with pytest.raises(InputError, match=r":3: column site: site 'A' appears twice"):
        network.read_sites(bad)


# --- every engine against a plain recomputation ---------------------------------------------

@pytest.mark.parametrize("engine", ["pandas", "duckdb", "dask"])
def test_every_engine_matches_plain_pandas(net, engine):
    result = load(net, engine, workers=2)
    assert result.engine == engine
    assert_same_days(result.days, plain_recomputation(net))
    assert result.accounting_holds()
    totals = result.totals()
    truth = network.read_truth(net / "truth.json")
    assert totals["n_passes_read"] == truth["n_passes"] == totals["n_passes_used"]


def test_engines_agree_with_the_one_site_reader(net, tmp_path):
    """Each site's table and speed statistics are today's ``load_days`` of that site."""
    result = load(net, "duckdb")
    zones = network.read_sites(net / "sites.csv")
    weather = pd.read_csv(net / "weather.csv")
    for site, table in result.sites.items():
        (path,) = (net / "passes" / f"site={site}").rglob("*.parquet")
        w = tmp_path / f"weather_{site}.csv"
        weather[weather["site"] == site].drop(columns="site").to_csv(w, index=False)
        one = daytable.load_days(path, w, tz=zones[site])
        assert table.tz == zones[site]
        assert_same_days(table.days.assign(site=site), one.days.assign(site=site))
        assert table.mean_speed_kmh == pytest.approx(one.mean_speed_kmh, rel=1e-12)
        assert table.sd_speed_kmh == pytest.approx(one.sd_speed_kmh, rel=1e-9)


def test_local_days_follow_each_zone_across_dst(net):
    """Adelaide's clocks go back on 2017-04-02: a pass at 23:30 local time on 04-01 (daylight
    time, +10:30) is 13:00 UTC; on 04-03 (+09:30) 23:30 local is 14:00 UTC. Both engines put
    them on the local day, and Perth (+08:00, no DST) too."""
    root = net.parent / "dst"
    (root / "passes" / "site=A").mkdir(parents=True)
    (root / "passes" / "site=P").mkdir(parents=True)
    stamps = pd.to_datetime(["2017-04-01T13:00:00Z", "2017-04-01T13:40:00Z",
                             "2017-04-03T14:00:00Z", "2017-04-03T14:40:00Z"])
    for site, tz in (("A", "Australia/Adelaide"), ("P", "Australia/Perth")):
        pq.write_table(pa.table({
            "timestamp": pa.array(stamps.as_unit("ms").asi8, pa.timestamp("ms", tz)),
            "speed_kmh": [30.0, 31.0, 32.0, 33.0], "squeal": [True, False, False, True]}),
            root / "passes" / f"site={site}" / "part-0.parquet")
    (root / "sites.csv").write_text("site,tz\nA,Australia/Adelaide\nP,Australia/Perth\n")
    rows = [f"{s},2017-04-0{d},50" for s in "AP" for d in range(1, 6)]
    (root / "weather.csv").write_text("site,date,rh_percent\n" + "\n".join(rows) + "\n")
    for engine in ("pandas", "duckdb"):
        days = load(root, engine).days
        got = {(r.site, f"{r.date:%m-%d}"): r.n_passes for r in days.itertuples()}
        # Adelaide: 13:00Z = 23:30 (+10:30) on 04-01, 13:40Z = 00:10 on 04-02;
        # 14:00Z = 23:30 (+09:30) on 04-03, 14:40Z = 00:10 on 04-04. Perth: 21:00-22:40.
        assert got == {("A", "04-01"): 1, ("A", "04-02"): 1, ("A", "04-03"): 1,
                       ("A", "04-04"): 1, ("P", "04-01"): 2, ("P", "04-03"): 2}, engine
    assert_same_days(load(root, "duckdb").days, plain_recomputation(root))


# --- bad rows in some partitions; a site without weather ------------------------------------

@pytest.fixture(scope="module")
def dirty(net, tmp_path_factory) -> Path:
    """The network with a negative speed in S01's file (row 7) and a missing timestamp in
    S03's (row 3); S02 is clean."""
    root = tmp_path_factory.mktemp("dirty") / "N"
    shutil.copytree(net, root)
    for site, row, column, value in (("S01", 6, "speed_kmh", -4.0),
                                     ("S03", 2, "timestamp", None)):
        (path,) = (root / "passes" / f"site={site}").rglob("*.parquet")
        table = pq.read_table(path)
        values = table[column].to_pylist()
        values[row] = value
        table = table.set_column(table.schema.get_field_index(column), column,
                                 pa.array(values, table.schema.field(column).type))
        pq.write_table(table, path)
    return root


@pytest.mark.parametrize("engine", ["pandas", "duckdb", "dask"])
def test_strict_mode_names_the_first_bad_row(dirty, engine):
    with pytest.raises(SquealError) as err:
        load(dirty, engine)
    path = next((dirty / "passes" / "site=S01").rglob("*.parquet"))
    assert str(err.value) == f"{path}: row 7: column speed_kmh: speed_kmh must be > 0, got -4.0"


def test_lenient_mode_rejects_the_same_rows_in_every_engine(dirty, tmp_path):
    outputs = {}
    for engine in ("pandas", "duckdb", "dask"):
        rejects = tmp_path / f"rejects_{engine}.csv"
        result = load(dirty, engine, lenient=True, rejects_path=rejects)
        assert result.accounting_holds()
        assert result.sites["S01"].n_passes_rejected == 1
        assert result.sites["S02"].n_passes_rejected == 0
        assert result.sites["S03"].n_passes_rejected == 1
        outputs[engine] = (rejects.read_text(), result.days)
    frame = pd.read_csv(tmp_path / "rejects_duckdb.csv")
    assert list(frame["line"]) == [7, 3]
    assert list(frame["column"]) == ["speed_kmh", "timestamp"]
    assert frame["file"].str.contains("site=S01").iloc[0]
    for engine in ("pandas", "dask"):
        assert outputs[engine][0] == outputs["duckdb"][0]
        assert_same_days(outputs[engine][1], outputs["duckdb"][1])


@pytest.mark.parametrize("value", [float("nan"), float("inf"), 0.0, 300.0])
def test_duckdb_sends_any_doubtful_file_to_the_reader(net, tmp_path, value):
    """NaN, infinite, zero or implausibly fast (> 250 km/h) speeds: the query's checks send
    the file to the reader, whose message is the error."""
    root = tmp_path / "N"
    shutil.copytree(net, root)
    (path,) = (root / "passes" / "site=S02").rglob("*.parquet")
    table = pq.read_table(path)
    speeds = table["speed_kmh"].to_pylist()
    speeds[10] = value
    table = table.set_column(1, "speed_kmh", pa.array(speeds, pa.float64()))
    pq.write_table(table, path)
    with pytest.raises(SquealError, match=rf"{path}: row 11: column speed_kmh: "):
        load(root, "duckdb")
    result = load(root, "duckdb", lenient=True)
    assert result.sites["S02"].n_passes_rejected == 1
    assert result.accounting_holds()


def test_a_repeated_row_is_the_readers_duplicate_in_every_engine(net, tmp_path):
    root = tmp_path / "N"
    shutil.copytree(net, root)
    (root / "truth.json").unlink()  # no longer the simulated network: a user's data
    (path,) = (root / "passes" / "site=S03").rglob("*.parquet")
    table = pq.read_table(path)
    pq.write_table(pa.concat_tables([table.slice(0, 21), table.slice(20)]), path)
    for engine in ("pandas", "duckdb", "dask"):
        with pytest.raises(SquealError, match=rf"{path}: row 22: duplicate row: every field "
                                              r"equals row 21"):
            engines.load_network_days(root / "passes", [root / "weather.csv"],
                                      root / "sites.csv", engine=engine)


def test_a_site_without_weather(net, tmp_path):
    weather = pd.read_csv(net / "weather.csv")
    path = tmp_path / "weather.csv"
    weather[weather["site"] != "S02"].to_csv(path, index=False)
    result = engines.load_network_days(net / "passes", [path], net / "sites.csv",
                                       engine="duckdb")
    s2 = result.sites["S02"]
    assert s2.n_passes_used == 0 and len(s2.days) == 0
    assert s2.n_passes_without_weather == s2.n_passes_read > 0
    assert result.accounting_holds()
    assert_same_days(result.days, plain_recomputation(net, weather[weather["site"] != "S02"]))
    out = squeal("fit", "--passes", net / "passes", "--weather", path, "--sites",
                 net / "sites.csv", "--by", "site", "--json")
    assert out.returncode == 0, out.stderr
    fit = json.loads(out.stdout)
    by_site = {s["site"]: s for s in fit["sites"]}
    assert "no pass falls on a day with weather" in by_site["S02"]["error"]
    assert "alpha" in by_site["S01"] and "alpha" in by_site["S03"]
    assert set(fit["pooled"]["alpha"]) == {"S01", "S03"}
    assert fit["n_passes_read"] == fit["n_passes_used"] + fit["n_passes_without_weather"]


def test_weather_table_rows_are_checked_with_file_and_line(net, tmp_path):
    path = tmp_path / "weather.csv"
    text = (net / "weather.csv").read_text().splitlines()
    text[4] = "S01,2017-01-04,140"
    path.write_text("\n".join(text) + "\n")
    with pytest.raises(InputError, match=r"weather.csv:5: column rh_percent: relative "
                                         r"humidity must be within 0-100 % \(up to 102 % read as "
                                         r"100 %\), got 140"):
        engines.load_network_days(net / "passes", [path], net / "sites.csv")
    text[4] = "S 1,2017-01-04,40"
    path.write_text("\n".join(text) + "\n")
    with pytest.raises(InputError, match=r"weather.csv:5: column site: site id 'S 1'"):
        engines.load_network_days(net / "passes", [path], net / "sites.csv")


def _site_column_file(net: Path, path: Path, row_group_size: int | None = None) -> pa.Table:
    """Every site of ``net`` in one Parquet file with a site column (site by site, each in
    time order), as a user's export might be."""
    frames = []
    for f in network.find_passes_files(net / "passes"):
        t = pq.read_table(f.path)
        frames.append(t.select(["timestamp", "speed_kmh", "squeal"]).append_column(
            "site", pa.array([f.site] * t.num_rows)).cast(pa.schema([
                ("timestamp", pa.timestamp("ms", "UTC")), ("speed_kmh", pa.float64()),
                ("squeal", pa.bool_()), ("site", pa.string())])))
    table = pa.concat_tables(frames)
    pq.write_table(table, path, row_group_size=row_group_size)
    return table


def test_one_file_with_a_site_column_and_bad_site_ids(net, tmp_path):
    """All sites in one Parquet file with a site column: the same table as the layout; a row
    with a bad site id is rejected (file and row named) and counted in the totals only."""
    one = tmp_path / "all.parquet"
    table = _site_column_file(net, one)
    expected = plain_recomputation(net)
    for engine in ("pandas", "duckdb", "dask"):
        result = engines.load_network_days(one, [net / "weather.csv"], net / "sites.csv",
                                           engine=engine)
        assert_same_days(result.days, expected)
        assert result.accounting_holds()
    sites = table["site"].to_pylist()
    sites[4] = "bad site"
    pq.write_table(table.set_column(3, "site", pa.array(sites)), one)
    with pytest.raises(InputError, match=r"all.parquet: row 5: column site: site id 'bad site'"):
        engines.load_network_days(one, [net / "weather.csv"], net / "sites.csv")
    result = engines.load_network_days(one, [net / "weather.csv"], net / "sites.csv",
                                       lenient=True, rejects_path=tmp_path / "r.csv")
    assert result.n_passes_without_site == 1
    assert result.totals()["n_passes_rejected"] == 1
    assert result.accounting_holds()
    assert result.totals()["n_passes_read"] == table.num_rows
    assert pd.read_csv(tmp_path / "r.csv")["line"].tolist() == [5]


def test_weather_folder_of_site_folders(net, tmp_path):
    """--weather as a folder of site=<id>/ folders, each with that site's own file."""
    weather = pd.read_csv(net / "weather.csv")
    for site, rows in weather.groupby("site"):
        folder = tmp_path / "weather" / f"site={site}"
        folder.mkdir(parents=True)
        rows.drop(columns="site").to_csv(folder / "daily.csv", index=False)
    result = engines.load_network_days(net / "passes", [tmp_path / "weather"],
                                       net / "sites.csv", engine="duckdb")
    assert_same_days(result.days, plain_recomputation(net))
    assert result.n_weather_rows_read == len(weather)


# --- the command line -----------------------------------------------------------------------

def test_cli_days_by_site_csv_and_parquet_are_the_same_table(net, tmp_path):
    args = ["days", "--passes", net / "passes", "--weather", net / "weather.csv",
            "--sites", net / "sites.csv", "--by", "site"]
    csv = squeal(*args, "--out", tmp_path / "d.csv")
    assert csv.returncode == 0, csv.stderr
    assert "SYNTHETIC" in csv.stderr and "total" in csv.stderr
    parquet = squeal(*args, "--engine", "pandas", "--out", tmp_path / "d.parquet")
    assert parquet.returncode == 0, parquet.stderr
    a = pd.read_csv(tmp_path / "d.csv")
    assert list(a.columns) == list(engines.SITE_DAY_COLUMNS)
    b = pd.read_parquet(tmp_path / "d.parquet")
    assert list(b.columns) == list(engines.SITE_DAY_COLUMNS)
    assert (a["n_passes"].to_numpy() == b["n_passes"].to_numpy()).all()
    np.testing.assert_allclose(a["mean_speed_kmh"], b["mean_speed_kmh"], rtol=1e-5)
    expected = plain_recomputation(net)
    np.testing.assert_allclose(b["mean_speed_kmh"], expected["mean_speed_kmh"], rtol=1e-9)


def test_cli_folder_of_many_sites_needs_by_site(net):
    out = squeal("days", "--passes", net / "passes", "--weather", net / "weather.csv",
                 "--tz", "Australia/Adelaide")
    assert out.returncode == 2
    assert out.stderr.strip().endswith("give --by site")
    assert "Traceback" not in out.stderr
    # --sites alone (it gives each site's zone) is refused before anything is read
    out = squeal("days", "--passes", net / "passes", "--weather", net / "weather.csv",
                 "--sites", net / "sites.csv")
    assert out.returncode == 2 and out.stderr.count("\n") == 1
    assert "days: --sites needs --by site" in out.stderr


def test_cli_simulate_and_fit_recover_each_site(tmp_path):
    """simulate --sites 3, then fit --by site --json, recovers each
    site's alpha and beta: the 95 % intervals cover what the fit estimates on this generator
    (the target of truth.json, squeal.studies.recovery.closed_form_target), which the report gives
    beside the generating values."""
    out = tmp_path / "N"
    sim = squeal("simulate", "--sites", "3", "--years", "2", "--seed", "3", "--out", out)
    assert sim.returncode == 0, sim.stderr
    fit = squeal("fit", "--passes", out / "passes", "--weather", out / "weather.csv",
                 "--sites", out / "sites.csv", "--by", "site", "--json", "--method", "mle")
    assert fit.returncode == 0, fit.stderr
    result = json.loads(fit.stdout)
    truth = network.read_truth(out / "truth.json")["sites"]
    assert result["synthetic_input"] is True
    assert len(result["sites"]) == 3
    for site in result["sites"]:
        t = truth[site["site"]]
        target = t["targets"]["mle"]
        assert site["alpha_ci"][0] < target["alpha"] < site["alpha_ci"][1], site["site"]
        assert site["beta_ci"][0] < target["beta"] < site["beta_ci"][1], site["site"]
        assert site["target"]["alpha"] == target["alpha"]
        assert site["target"]["beta_covered"] is True and site["target"]["alpha_covered"]
        assert target["beta"] < t["beta"]  # the truncated speed law steepens the closed form
        assert site["tz"] == t["tz"]
        assert site["n_passes_used"] == t["n_passes"]
        assert site["truth"]["alpha"] == t["alpha"] and site["truth"]["beta"] == t["beta"]
    pooled = result["pooled"]
    assert pooled["gain"]["beta_ci_width"] < pooled["gain"]["median_site_beta_ci_width"]
    recorded = network.read_truth(out / "truth.json")["pooled_target"]
    assert pooled["target"]["beta"] == recorded["beta"] and set(recorded["alpha"]) == set(truth)
    assert pooled["beta_ci"][0] < recorded["beta"] < pooled["beta_ci"][1]
    assert pooled["target"]["beta_covered"] is True
    assert result["n_passes_read"] == sum(t["n_passes"] for t in truth.values())


# --- a real dask.distributed cluster --------------------------------------------------------

def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_dask_engine_on_a_real_cluster_reached_by_address(net, tmp_path):
    """A scheduler and 2 worker processes on 127.0.0.1, started and stopped here; squeal days
    reaches them once, by address, and gives duckdb's table."""
    bindir = Path(sys.executable).parent
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    scheduler = subprocess.Popen(
        [str(bindir / "dask"), "scheduler", "--host", "127.0.0.1", "--port", str(port),
         "--dashboard-address", ":0"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    workers = subprocess.Popen(
        [str(bindir / "dask"), "worker", address, "--nworkers", "2", "--nthreads", "1",
         "--no-dashboard", "--host", "127.0.0.1"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        from distributed import Client

        deadline = time.monotonic() + 60
        while True:
            try:
                with Client(address, timeout="5s") as client:
                    if len(client.scheduler_info()["workers"]) >= 2:
                        break
            except OSError:
                pass
            assert time.monotonic() < deadline, "cluster did not start"
            time.sleep(0.5)
        out = squeal("days", "--passes", net / "passes", "--weather", net / "weather.csv",
                     "--sites", net / "sites.csv", "--by", "site", "--engine", "dask",
                     "--scheduler", address, "--out", tmp_path / "dask.parquet")
        assert out.returncode == 0, out.stderr
        assert "engine dask" in out.stderr
    finally:
        for proc in (workers, scheduler):
            proc.terminate()
        for proc in (workers, scheduler):
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
    duck = squeal("days", "--passes", net / "passes", "--weather", net / "weather.csv",
                  "--sites", net / "sites.csv", "--by", "site", "--engine", "duckdb",
                  "--out", tmp_path / "duck.parquet")
    assert duck.returncode == 0, duck.stderr
    a = pd.read_parquet(tmp_path / "dask.parquet")
    b = pd.read_parquet(tmp_path / "duck.parquet")
    assert a["n_passes"].tolist() == b["n_passes"].tolist()
    np.testing.assert_allclose(a["mean_speed_kmh"], b["mean_speed_kmh"], rtol=1e-9)


def test_unreachable_scheduler_is_one_line(net):
    out = squeal("days", "--passes", net / "passes", "--weather", net / "weather.csv",
                 "--sites", net / "sites.csv", "--by", "site", "--engine", "dask",
                 "--scheduler", f"tcp://127.0.0.1:{_free_port()}")
    assert out.returncode == 2
    assert "cannot reach the Dask scheduler" in out.stderr
    assert "Traceback" not in out.stderr


def test_sub_daily_weather_table_is_averaged_per_local_day_of_each_site(tmp_path):
    """site,timestamp,rh_percent: each site's readings averaged per local day of its zone --
    the same instant 14:30 UTC is 00:00 of the next day in Adelaide (+09:30) but 22:30 in
    Perth (+08:00)."""
    root = tmp_path / "N"
    for site, tz in (("A", "Australia/Adelaide"), ("P", "Australia/Perth")):
        (root / "passes" / f"site={site}").mkdir(parents=True)
        stamps = pd.to_datetime(["2017-06-01T02:00:00Z", "2017-06-02T02:00:00Z"])
        pq.write_table(pa.table({
            "timestamp": pa.array(stamps.as_unit("ms").asi8, pa.timestamp("ms", tz)),
            "speed_kmh": [30.0, 31.0], "squeal": [True, False]}),
            root / "passes" / f"site={site}" / "part-0.parquet")
    (root / "sites.csv").write_text("site,tz\nA,Australia/Adelaide\nP,Australia/Perth\n")
    (root / "weather.csv").write_text(
        "site,timestamp,rh_percent\n"
        "A,2017-06-01T03:00:00Z,40\nA,2017-06-01T14:30:00Z,80\nA,2017-06-02T03:00:00Z,60\n"
        "P,2017-06-01T03:00:00Z,40\nP,2017-06-01T14:30:00Z,80\nP,2017-06-02T03:00:00Z,60\n")
    for engine in ("pandas", "duckdb"):
        days = load(root, engine, min_readings=1).days
        rh = {(r.site, f"{r.date:%m-%d}"): r.rh_percent for r in days.itertuples()}
        assert rh == {("A", "06-01"): 40.0, ("A", "06-02"): 70.0,
                      ("P", "06-01"): 60.0, ("P", "06-02"): 60.0}, engine
    # by default, one or two readings are not a day's mean (squeal.io.humidity)
    assert len(load(root, "pandas").days) == 0


# --- files with a site column through DuckDB; BoM weather in site folders; missing engines --

def test_duckdb_aggregates_files_with_a_site_column_itself(net, tmp_path, monkeypatch):
    """A clean file with a site column is aggregated by DuckDB's query (the one-site reader is
    not called: memory bounded by the (site, day) groups), and gives the reader's table; a
    doubtful one still goes to the reader."""
    from squeal.io.engines import duckdb_engine

    folder = tmp_path / "passes"
    folder.mkdir()
    table = _site_column_file(net, folder / "all.parquet", row_group_size=5000)
    expected = plain_recomputation(net)
    calls = []
    real = duckdb_engine.aggregate_one
    monkeypatch.setattr(duckdb_engine, "aggregate_one",
                        lambda f, *a, **k: calls.append(f.path) or real(f, *a, **k))
    result = engines.load_network_days(folder, [net / "weather.csv"], net / "sites.csv",
                                       engine="duckdb")
    assert calls == []
    assert_same_days(result.days, expected)
    assert result.accounting_holds() and result.totals()["n_passes_read"] == table.num_rows
    pandas = engines.load_network_days(folder, [net / "weather.csv"], net / "sites.csv",
                                       engine="pandas")
    for s in pandas.sites:
        assert result.sites[s].mean_speed_kmh == pytest.approx(pandas.sites[s].mean_speed_kmh,
                                                               rel=1e-12)
        assert result.sites[s].sd_speed_kmh == pytest.approx(pandas.sites[s].sd_speed_kmh,
                                                             rel=1e-9)
    # a repeated instant within one site: the reader decides (an exact repeat is kept: two
    # axles of one train can be equal rows; with an axle_id column it is a duplicate)
    rows = table.take(pa.array([0, *range(table.num_rows)]))
    pq.write_table(rows, folder / "all.parquet")
    result = engines.load_network_days(folder, [net / "weather.csv"], net / "sites.csv",
                                       engine="duckdb", lenient=True)
    assert calls == [folder / "all.parquet"]
    assert result.totals()["n_passes_rejected"] == 0 and result.accounting_holds()
    assert result.totals()["n_passes_read"] == table.num_rows + 1
    calls.clear()
    pq.write_table(rows.append_column("axle_id", pa.array(range(-1, table.num_rows))).set_column(
        rows.num_columns, "axle_id", pa.array([0, *range(table.num_rows)])),
        folder / "all.parquet")
    result = engines.load_network_days(folder, [net / "weather.csv"], net / "sites.csv",
                                       engine="duckdb", lenient=True)
    assert result.totals()["n_passes_rejected"] == 1 and result.accounting_holds()
    # a site id with spaces around it: the reader's (which trims it)
    calls.clear()
    sites = table["site"].to_pylist()
    sites[3] = f" {sites[3]} "
    pq.write_table(table.set_column(3, "site", pa.array(sites)), folder / "all.parquet")
    result = engines.load_network_days(folder, [net / "weather.csv"], net / "sites.csv",
                                       engine="duckdb")
    assert calls == [folder / "all.parquet"]
    assert_same_days(result.days, expected)


def test_bom_weather_files_in_site_folders(tmp_path):
    """--weather as site=<id>/ folders holding BoM files (daily observations at one site,
    half-hourly at the other, across the end of daylight saving): each day's RH is the one-site
    reader's, in every engine."""
    from squeal.io import weather as wx

    fixtures = Path(__file__).resolve().parents[1] / "fixtures"
    zone = "Australia/Adelaide"
    spec = {"A": ("bom_dwo_201907.csv", "2019-07-01", 7),
            "B": ("bom_hm01x_half_hourly.txt", "2019-04-06", 2)}
    for site, (name, first, n_days) in spec.items():
        folder = tmp_path / "weather" / f"site={site}"
        folder.mkdir(parents=True)
        shutil.copy(fixtures / name, folder / name)
        local = (pd.date_range(first, periods=n_days, freq="D").repeat(24)
                 + pd.to_timedelta(np.tile(np.arange(24) * 55 + 30, n_days), unit="min"))
        stamps = local.tz_localize(zone, ambiguous=False, nonexistent="shift_forward")
        rng = np.random.default_rng(len(site))
        out = tmp_path / "passes" / f"site={site}"
        out.mkdir(parents=True)
        pq.write_table(pa.table({
            "timestamp": pa.array(stamps.tz_convert("UTC").tz_localize(None).to_numpy()
                                  .astype("datetime64[ms]"), pa.timestamp("ms", zone)),
            "speed_kmh": rng.uniform(10, 60, stamps.size),
            "squeal": rng.random(stamps.size) < 0.2}), out / "part-0.parquet")
    (tmp_path / "sites.csv").write_text(f"site,tz\nA,{zone}\nB,{zone}\n")
    for engine in ("duckdb", "pandas"):
        result = engines.load_network_days(tmp_path / "passes", [tmp_path / "weather"],
                                           tmp_path / "sites.csv", engine=engine)
        assert result.weather_format == "bom-daily-observations+bom-half-hourly"
        assert result.accounting_holds()
        for site, (name, _, _) in spec.items():
            own = wx.read_weather(tmp_path / "weather" / f"site={site}" / name, zone).days
            got = result.days[result.days["site"] == site]
            rh = own.set_index("date")["rh_percent"].reindex(got["date"]).to_numpy(float)
            assert len(got) > 0
            np.testing.assert_allclose(got["rh_percent"].to_numpy(float), rh, rtol=1e-12)
            assert result.sites[site].weather_format == wx.read_weather(
                tmp_path / "weather" / f"site={site}" / name, zone).source_format


@pytest.mark.parametrize(("engine", "module"), [("duckdb", "duckdb"), ("dask", "distributed")])
def test_a_missing_engine_package_is_one_line(net, tmp_path, engine, module):
    """Without the engine's package installed: one line naming engine and package, exit 2."""
    blocker = tmp_path / "block"
    blocker.mkdir()
    (blocker / "sitecustomize.py").write_text(
        "import sys\n"
        "class _Block:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        f"        if name == {module!r} or name.startswith({module + '.'!r}):\n"
        "            raise ModuleNotFoundError(f'No module named {name!r}')\n"
        "sys.meta_path.insert(0, _Block())\n")
    import os

    env = {**os.environ, "PYTHONPATH": str(blocker)}
    run = subprocess.run([str(SQUEAL), "days", "--passes", str(net / "passes"), "--weather",
                          str(net / "weather.csv"), "--sites", str(net / "sites.csv"),
                          "--by", "site", "--engine", engine, "--out", str(tmp_path / "d.csv")],
                         capture_output=True, text=True, timeout=300, env=env)
    assert run.returncode == 2, run.stderr
    assert "Traceback" not in run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and f"engine {engine} (--engine)" in lines[0]
    assert repr(module) in lines[0]
    assert not (tmp_path / "d.csv").exists()
