"""The chapter "Using squeal on your own data", as the book executes it: the
engines' numbers follow from the same synthetic network, the scaling numbers are the committed
benchmark's and the printed commands make the chapter's network."""

from __future__ import annotations

import math

import pandas as pd
import pytest
from chapter_runner import chapter_parameters, run_chapter

from squeal import paths
from squeal.io import network
from squeal.studies import network as synthetic_network

BOOK = chapter_parameters("user-guide")


@pytest.fixture(scope="module")
def glued():
    return run_chapter("user-guide")


@pytest.mark.chapter
def test_pipeline_numbers_follow_from_the_synthetic_network(glued, tmp_path):
    files = synthetic_network.simulate_network(tmp_path / "N", n_sites=BOOK["n_sites"],
                                               seed=BOOK["network_seed"],
                                               n_days=BOOK["pipeline_days"])
    truth = network.read_truth(files["truth"])
    assert glued["pipeline_passes"] == truth["n_passes"]
    assert glued["pipeline_files"] == len(network.find_passes_files(files["passes"]))
    assert glued["engines_same_counts"] == "identical"
    assert glued["engines_speed_rel"] < 1e-9
    assert glued["engines_speed_rel_text"].startswith(("below 10⁻", "exactly 0"))
    assert glued["accounting_holds"] == "holds"
    assert glued["pipeline_site_days"] == BOOK["n_sites"] * BOOK["pipeline_days"]


@pytest.mark.chapter
def test_benchmark_numbers_are_the_committed_results(glued):
    bench = pd.read_csv(paths.ROOT / "benchmarks" / "results" / "network.csv")
    at = bench[bench["rows"] == glued["bench_rows_1e8"]].set_index("pipeline")
    assert math.isclose(glued["bench_ratio_1e8"],
                        at.loc["squeal days --engine duckdb", "seconds"]
                        / at.loc["bare DuckDB SQL", "seconds"])
    assert glued["bench_peak_1e8"] == at.loc["squeal days --engine duckdb", "peak_mb"]
    small = bench[bench["rows"] == bench["rows"].min()].set_index("pipeline")
    assert glued["bench_rows_1e7"] == small["rows"].iloc[0]
    assert math.isclose(glued["bench_ratio_1e7"], small.loc["squeal days --engine duckdb",
                                                            "seconds"]
                        / small.loc["bare DuckDB SQL", "seconds"])
    # the prose's "N sites in Z zones" on a machine of C cores: the generated networks' (the
    # largest run copies one under new ids), zones by the generator's rule, site k in zone
    # k mod (number of zones)
    generated = bench[bench["rows"] < 5e8]
    assert (generated["sites"] == glued["bench_sites"]).all()
    zones = len(synthetic_network.NETWORK_ZONES)
    assert glued["bench_zones"] == min(glued["bench_sites"], zones) == 3
    assert (bench["cpus"] == glued["bench_cpus"]).all()
    # "measured the table once": one commit and one run measured every row
    assert bench["commit"].nunique() == 1
    assert glued["bench_load_max"] == bench[["load_before", "load_after"]].max().max()
    # "memory grows far more slowly than the rows"
    largest = bench[bench["rows"] == bench["rows"].max()].set_index("pipeline")
    assert glued["bench_peak_largest"] == largest.loc["squeal days --engine duckdb", "peak_mb"]
    assert glued["bench_peak_largest"] < 2 * glued["bench_peak_1e8"]
    assert glued["bench_rows_1e8_text"] == "about 10⁸"


@pytest.mark.chapter
def test_command_line_follows_the_parameters(glued):
    """The commands the chapter prints make its network: its sites, seed and years, and its
    per-site method."""
    simulate, fit = glued["cli_commands"].splitlines()
    assert simulate.split() == ["squeal", "simulate", "--sites", str(BOOK["n_sites"]),
                                "--seed", "0", "--years", str(BOOK["fit_years"]), "--out", "N"]
    assert fit.split()[-4:] == ["site", "--method", "mle", "--json"]


@pytest.mark.chapter
def test_the_scaling_figure_is_glued(glued):
    assert "Figure" in glued["fig_scaling"]
