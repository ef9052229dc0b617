"""A hostile user's inputs through the network paths (``--by site``, every engine): each class
that failed in ``benchmarks/hostile_network.py`` before its fix, as a regression test.

Every engine must give the same table, the same accounting and the same message; a refused run
stops with one line and changes no file.
"""

from __future__ import annotations

import os
import shutil
import socket
from pathlib import Path

import pyarrow as pa
import pyarrow.compute  # noqa: F401 (pa.compute)
import pyarrow.parquet as pq
import pytest
from cli_runner import squeal

from squeal.errors import InputError, SquealError
from squeal.io import engines, network
from squeal.io.engines import dask_engine
from squeal.studies import network as synthetic_network

ENGINES = ("pandas", "duckdb", "dask")


@pytest.fixture(scope="module")
def base(tmp_path_factory) -> Path:
    """A user's network (no truth.json): 3 sites in 3 zones, 20 days."""
    out = tmp_path_factory.mktemp("hostile") / "N"
    synthetic_network.simulate_network(out, n_sites=3, seed=5, n_days=20)
    (out / "truth.json").unlink()
    return out


@pytest.fixture
def net(base, tmp_path) -> Path:
    root = tmp_path / "N"
    shutil.copytree(base, root)
    return root


@pytest.fixture(scope="module")
def cluster():
    """One in-process Dask cluster for the module's dask runs (its address, as --scheduler)."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                      dashboard_address=":0") as c:
        yield c.scheduler_address


def load(root: Path, engine: str, cluster: str, **kw) -> engines.NetworkDays:
    return engines.load_network_days(
        root / "passes", [root / "weather.csv"], root / "sites.csv", engine=engine,
        scheduler=cluster if engine == "dask" else None, **kw)


def part(root: Path, site: str) -> Path:
    (path,) = (root / "passes" / f"site={site}").rglob("*.parquet")
    return path


def with_site_column(path: Path, sites: list) -> None:
    table = pq.read_table(path)
    if "site" in table.column_names:
        table = table.drop(["site"])
    pq.write_table(table.append_column("site", pa.array(sites, pa.string())), path)


def same_days(a, b) -> None:
    """Counts exactly, means to 1e-9 relative (the engines' promise)."""
    import pandas as pd

    pd.testing.assert_frame_equal(a, b, check_exact=False, rtol=1e-9, atol=0)
    assert (a["n_passes"] == b["n_passes"]).all() and (a["n_squeal"] == b["n_squeal"]).all()


def snapshot(root: Path) -> dict:
    return {p: p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


# --- sites.csv: read by the one located-table core ---------------------------------------------

@pytest.mark.parametrize(("text", "zones"), [
    ("site,tz\rS01,Australia/Adelaide\rS02,Australia/Perth\r",  # lone CR: was a traceback
     {"S01": "Australia/Adelaide", "S02": "Australia/Perth"}),
    ('site,tz,name\nS01,Australia/Adelaide,"West\ncurve"\nS02,Australia/Perth,x\n',
     {"S01": "Australia/Adelaide", "S02": "Australia/Perth"}),  # was "line 3: 1 field"
    ("\ufeffsite , tz\r\n S01 , Australia/Perth \r\n", {"S01": "Australia/Perth"}),
])
def test_sites_file_line_ends_quotes_bom(tmp_path, text, zones):
    path = tmp_path / "sites.csv"
    path.write_bytes(text.encode())
    assert network.read_sites(path) == zones


@pytest.mark.parametrize(("text", "message"), [
    ("site,tz\nS01,posix/Australia/Adelaide\n",  # zoneinfo knows it, pyarrow does not
     r"sites.csv:2: column tz: a time zone name the date libraries .* 'posix/"),
    ("site,tz\nS01,\n", r"sites.csv:2: column tz: time zone is missing"),
    ("site,tz\nS01,Australia/Perth\nS 2,Australia/Perth\n", r"sites.csv:3: column site: "),
    ("site,tz\nA,Australia/Perth\nA,Australia/Perth\n", r":3: column site: site 'A' appears"),
])
def test_sites_file_bad_rows_are_one_line(tmp_path, text, message):
    path = tmp_path / "sites.csv"
    path.write_text(text)
    with pytest.raises(InputError, match=message):
        network.read_sites(path)


# --- the passes folder -----------------------------------------------------------------------

@pytest.mark.parametrize("engine", ENGINES)
def test_site_column_must_agree_with_its_folder(net, cluster, tmp_path, engine):
    """A site=S01 file whose site column says S02 was counted as S01 silently."""
    rows = pq.read_metadata(part(net, "S01")).num_rows
    sites = ["S01"] * rows
    sites[4] = sites[9] = "S02"
    with_site_column(part(net, "S01"), sites)
    with pytest.raises(SquealError) as err:
        load(net, engine, cluster)
    assert str(err.value) == (f"{part(net, 'S01')}: row 5: column site: site 'S02' differs "
                              "from its folder site=S01")
    rejects = tmp_path / "rejects.csv"
    result = load(net, engine, cluster, lenient=True, rejects_path=rejects)
    assert result.accounting_holds()
    assert result.sites["S01"].n_passes_read == rows - 2
    assert result.total("n_passes_rejected") == 2
    assert rejects.read_text().count("differs from its folder site=S01") == 2
    with_site_column(part(net, "S01"), ["S01"] * rows)  # agreeing: read as before
    assert load(net, engine, cluster).sites["S01"].n_passes_used == rows


@pytest.mark.parametrize("engine", ENGINES)
def test_links_and_empty_partitions(net, base, cluster, engine):
    """A symlinked site folder was skipped silently; a folder or file reached twice (a loop,
    a link back into the tree, a hard link) counts once or is refused; a zero-row partition
    (as Spark or Dask write) holds no pass instead of stopping the run."""
    expected = load(base, "pandas", cluster).days
    elsewhere = net.parent / "disk2"
    shutil.move(net / "passes" / "site=S02", elsewhere)
    os.symlink(elsewhere, net / "passes" / "site=S02")
    empty = part(net, "S03").with_name("part-9.parquet")
    pq.write_table(pq.read_table(part(net, "S03")).slice(0, 0), empty)
    assert load(net, engine, cluster).days.equals(expected)
    os.symlink("..", net / "passes" / "site=S01" / "loop")
    with pytest.raises(InputError, match=r"site=S01/loop: the same folder as .*passes "
                       r"\(reached twice through a link\)"):
        load(net, engine, cluster)
    (net / "passes" / "site=S01" / "loop").unlink()
    os.link(part(net, "S01"), part(net, "S01").with_name("part-1.parquet"))
    with pytest.raises(InputError, match=r"part-1.parquet: the same file as .*part-0.parquet"):
        load(net, engine, cluster)


@pytest.mark.parametrize("engine", ENGINES)
def test_the_same_passes_in_two_files_of_a_site(net, base, cluster, engine):
    """A copy under another name, or two files cut with an overlap, counted twice in every
    engine; files that merely overlap in time (a site split by direction) are read as one."""
    expected = load(base, "pandas", cluster).days
    table = pq.read_table(part(net, "S03"))
    up = pa.compute.equal(table["direction"], "up")
    pq.write_table(table.filter(up), part(net, "S03"))
    pq.write_table(table.filter(pa.compute.invert(up)),
                   part(net, "S03").with_name("part-down.parquet"))
    same_days(load(net, engine, cluster).days, expected)  # means: another summation order
    first = part(net, "S02")
    second = first.with_name("part-1.parquet")
    s02 = pq.read_table(first)
    half = s02.num_rows // 2
    pq.write_table(s02.slice(0, half + 3), first)
    pq.write_table(s02.slice(half), second)
    with pytest.raises(SquealError) as err:
        load(net, engine, cluster, lenient=True, rejects_path=net.parent / "r.csv")
    assert str(err.value) == (
        f"{second}: row 1: equal in every field to {first} row {half + 1}: the same pass in "
        "two files of one site (remove one copy)")


# --- weather -----------------------------------------------------------------------------------

@pytest.mark.parametrize("engine", ENGINES)
def test_several_weather_tables_with_a_site_column(net, base, cluster, engine):
    """Two site,date,rh_percent tables (one per half of the period) were refused with 'no
    site column'; now they read as one, and a day they disagree about is a conflict."""
    import pandas as pd

    w = pd.read_csv(net / "weather.csv")
    w.iloc[: len(w) // 2 + 5].to_csv(net / "w1.csv", index=False)  # 5 rows in both
    w.iloc[len(w) // 2:].to_csv(net / "w2.csv", index=False)
    expected = load(base, "pandas", cluster).days
    got = engines.load_network_days(
        net / "passes", [net / "w1.csv", net / "w2.csv"], net / "sites.csv", engine=engine,
        scheduler=cluster if engine == "dask" else None)
    assert got.days.equals(expected) and got.accounting_holds()
    w.loc[len(w) // 2 + 2, "rh_percent"] += 1.0
    w.iloc[len(w) // 2:].to_csv(net / "w2.csv", index=False)
    with pytest.raises(SquealError, match=r"^site S\d+: weather files disagree about "):
        engines.load_network_days(net / "passes", [net / "w1.csv", net / "w2.csv"],
                                  net / "sites.csv", engine=engine,
                                  scheduler=cluster if engine == "dask" else None)


# --- outputs ---------------------------------------------------------------------------------

def _weather_folder(root: Path) -> Path:
    import pandas as pd

    w = pd.read_csv(root / "weather.csv")
    for site, rows in w.groupby("site"):
        (root / "W" / f"site={site}").mkdir(parents=True)
        rows[["date", "rh_percent"]].to_csv(root / "W" / f"site={site}" / "w.csv", index=False)
    return root / "W"


@pytest.mark.parametrize("clash", ["out in weather folder", "rejects in weather folder",
                                   "out hard link to a passes file"])
def test_outputs_that_a_later_run_would_read_are_refused(net, tmp_path, clash):
    weather = _weather_folder(net)
    args = ["days", "--passes", net / "passes", "--weather", weather, "--sites",
            net / "sites.csv", "--by", "site", "--engine", "duckdb"]
    if clash == "out in weather folder":
        args += ["--out", weather / "site=S01" / "days.csv"]
    elif clash == "rejects in weather folder":
        args += ["--out", tmp_path / "d.csv", "--lenient", "--rejects",
                 weather / "site=S02" / "r.csv"]
    else:
        os.link(part(net, "S02"), tmp_path / "hard.parquet")
        args += ["--out", tmp_path / "hard.parquet"]
    before = snapshot(net)
    status, _, err = squeal(*args)
    assert status == 2 and len(err.strip().splitlines()) == 1, err
    assert ("inside the weather folder" in err) or ("a hard link into the passes" in err)
    assert snapshot(net) == before
    assert not (tmp_path / "d.csv").exists()


def test_simulate_refuses_a_folder_inside_a_network(net):
    status, _, err = squeal("simulate", "--sites", "2", "--years", "0.01", "--out",
                            net / "passes" / "more")
    assert status == 2 and "a folder of site=<id> folders" in err
    assert not (net / "passes" / "more").exists()


# --- the Dask engine's options -----------------------------------------------------------------

def test_workers_beyond_four_per_cpu_are_refused_up_front(net):
    status, _, err = squeal("days", "--passes", net / "passes", "--weather",
                            net / "weather.csv", "--by", "site", "--engine", "dask",
                            "--workers", "1000000000")
    assert status == 2 and "4 per CPU" in err and len(err.splitlines()) == 1


def test_ctrl_c_during_a_local_dask_run_is_one_line_and_leaves_no_worker(net, tmp_path):
    """SIGINT while the local cluster's workers run: the cancelled tasks' log (a warning with a
    traceback, from the worker processes) reached stderr; now one line, exit 130, the earlier
    output intact and no worker process left."""
    import signal
    import subprocess
    import sys
    import time

    import psutil

    out = tmp_path / "days.csv"
    out.write_text("earlier\n")
    proc = subprocess.Popen(
        [str(Path(sys.executable).with_name("squeal")), "days", "--passes", net / "passes",
         "--weather", net / "weather.csv", "--sites", net / "sites.csv", "--by", "site",
         "--engine", "dask", "--workers", "1", "--out", out],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    children: list = []
    while time.monotonic() < deadline and proc.poll() is None:
        children = psutil.Process(proc.pid).children(recursive=True)
        if any("distributed" in " ".join(c.cmdline()) or "multiprocessing" in
               " ".join(c.cmdline()) for c in children if c.is_running()):
            break
        time.sleep(0.1)
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    if proc.returncode == 0:
        pytest.skip("the run ended before the signal")
    assert proc.returncode == 130 and err.strip().splitlines() == ["squeal: interrupted"], err
    assert out.read_text() == "earlier\n"
    _, alive = psutil.wait_procs(children, timeout=10)
    assert not alive


@pytest.mark.parametrize("kind", ["silent listener", "no workers", "tls", "ucx"])
def test_schedulers_that_cannot_serve_are_one_line(net, monkeypatch, kind):
    """A listener that never answers hung for ever; a scheduler without workers too; tls://
    without a context and ucx:// were tracebacks."""
    from distributed import LocalCluster

    monkeypatch.setattr(dask_engine, "CONNECT_TIMEOUT_S", 1)
    listener = socket.socket()
    cluster = None
    try:
        if kind == "silent listener":
            listener.bind(("127.0.0.1", 0))
            listener.listen(1)
            address = f"tcp://127.0.0.1:{listener.getsockname()[1]}"
        elif kind == "no workers":
            cluster = LocalCluster(n_workers=0, processes=False, dashboard_address=":0")
            address = cluster.scheduler_address
        else:
            address = f"{kind}://127.0.0.1:1"
        with pytest.raises(SquealError, match=rf"^--scheduler {address}: "):
            load(net, "dask", address)
    finally:
        listener.close()
        if cluster is not None:
            cluster.close()


def test_a_signal_during_a_duckdb_query_ends_the_run_as_interrupted():
    """DuckDB runs Python's signal handlers while it works and turned squeal's Interrupted
    into its own "Query interrupted" error: a Ctrl-C or SIGTERM during the network query was a
    traceback (exit 1). Now it is the signal (exit 130/143 at the command line)."""
    import signal
    import threading

    import duckdb

    from squeal.io import safeio
    from squeal.io.engines import aggregates

    con = duckdb.connect(":memory:")
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGTERM))
    with safeio.handle_signals():
        timer.start()
        with pytest.raises(safeio.Interrupted) as err:
            aggregates.run_duckdb(con, "SELECT sum(i * i) FROM range(20000000000) t(i)",
                                  fetch="rows")
    timer.join()
    con.close()
    assert err.value.signum == signal.SIGTERM


def test_simulate_sites_has_a_ceiling():
    status, _, err = squeal("simulate", "--sites", "1000000000", "--out", "/nonexistent/x")
    assert status == 2 and "more than 1000 synthetic sites" in err


def test_a_signal_raised_in_a_finalizer_is_not_lost():
    """A signal whose Interrupted was raised inside a __del__ was printed as 'Exception
    ignored in ...' with a traceback, and the run went on (exit 0): it is raised again."""
    import gc
    import signal

    from squeal.io import safeio

    class Finalized:
        def __del__(self):
            raise safeio.Interrupted(signal.SIGTERM)

    with safeio.handle_signals(), pytest.raises(safeio.Interrupted) as err:
        obj = Finalized()
        del obj
        gc.collect()
        import time

        time.sleep(2)  # the signal comes back within 0.01 s and ends the sleep
    assert err.value.signum == signal.SIGTERM
