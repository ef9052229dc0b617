"""``squeal fit`` on ``squeal simulate`` campaigns with known parameters, and on small
hand-written files for the accounting, the bins and the errors. Commands run in-process through
``squeal.cli.main`` (fast); one test runs the installed script as a subprocess."""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from cli_runner import squeal
from scipy import stats

from squeal.plotting import png_text_record

SQUEAL = Path(sys.executable).with_name("squeal")
CORE_KEYS = {"alpha", "beta", "alpha_ci", "beta_ci", "kappa", "mean_speed_kmh", "sd_speed_kmh",
              "r2_pearson", "r2_determination", "method", "n_passes_read", "n_passes_used",
              "n_passes_rejected", "n_passes_without_weather", "n_days", "n_squeal", "bins"}
BIN_KEYS = {"rh_lo", "rh_hi", "n_days", "rh_mean", "p_mean", "ci_lo", "ci_hi", "p_model"}
SEEDS = (0, 1, 2)


def fit_json(*args) -> dict:
    result = squeal("fit", *args, "--json")
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


@pytest.fixture(scope="module")
def campaigns(tmp_path_factory):
    """One-year synthetic campaigns (squeal simulate), one per seed."""
    out = {}
    for seed in SEEDS:
        folder = tmp_path_factory.mktemp(f"campaign{seed}")
        result = squeal("simulate", "--out", folder, "--seed", seed, "--years", 1)
        assert result.returncode == 0, result.stderr
        out[seed] = folder
    return out


def site(folder: Path) -> tuple[str, str]:
    return "--passes", folder / "passes.parquet", "--weather", folder / "weather.csv"


@pytest.mark.parametrize("method", ["bins", "mle"])
@pytest.mark.parametrize("seed", SEEDS)
def test_fit_recovers_the_generating_parameters_within_its_intervals(campaigns, seed, method):
    folder = campaigns[seed]
    truth = json.loads((folder / "truth.json").read_text())
    out = fit_json(*site(folder), "--method", method)
    assert out["method"] == method
    assert out["alpha_ci"][0] < truth["alpha"] < out["alpha_ci"][1]
    assert out["beta_ci"][0] < truth["beta"] < out["beta_ci"][1]
    # intervals that are informative, not just wide: over 500 one-year campaigns (fewer
    # passes a day than here) the block jackknife's median se of alpha is 0.08-0.12
    # (benchmarks/results/coverage.csv), a median width of about 2 x t_8 x 0.1 = 0.46
    assert out["alpha_ci"][1] - out["alpha_ci"][0] < 0.75
    assert out["beta_ci"][1] - out["beta_ci"][0] < 1.5
    assert out["interval"] == "block" and 0 < out["block_days"] <= 365 // 8
    assert f"jackknife over {out['n_blocks']} blocks of {out['block_days']} days" in (
        out["se_method"])
    assert out["n_blocks"] == math.ceil(365 / out["block_days"])
    assert out["last_block_days"] == 365 - (out["n_blocks"] - 1) * out["block_days"]
    if out["last_block_days"] < out["block_days"]:
        assert f"the last of {out['last_block_days']} " in out["se_method"]


def test_json_has_the_core_keys_and_its_accounting_adds_up(campaigns):
    folder = campaigns[0]
    out = fit_json(*site(folder))
    assert CORE_KEYS <= set(out)
    assert out["synthetic_input"] is True  # squeal simulate wrote truth.json beside them
    passes = pq.read_table(folder / "passes.parquet", columns=["speed_kmh", "squeal"])
    speed = passes["speed_kmh"].to_numpy()
    assert out["n_passes_read"] == len(speed)
    assert out["n_passes_read"] == (out["n_passes_used"] + out["n_passes_rejected"]
                                    + out["n_passes_without_weather"])
    assert out["n_squeal"] == int(np.sum(passes["squeal"].to_numpy()))
    assert out["n_days"] == sum(b["n_days"] for b in out["bins"]) == 365
    assert math.isclose(out["mean_speed_kmh"], speed.mean(), rel_tol=1e-9)
    assert math.isclose(out["sd_speed_kmh"], speed.std(ddof=1), rel_tol=1e-9)
    assert math.isclose(out["kappa"], speed.mean() / (math.sqrt(2) * speed.std(ddof=1)),
                        rel_tol=1e-9)
    assert all(set(b) == BIN_KEYS for b in out["bins"])
    assert [b["rh_lo"] for b in out["bins"]] == [10.0 * k for k in range(10)]


def test_bins_in_the_json_match_a_recomputation_from_the_per_day_table(campaigns, tmp_path):
    folder = campaigns[1]
    days_csv = tmp_path / "days.csv"
    result = squeal("days", *site(folder), "--out", days_csv)
    assert result.returncode == 0, result.stderr
    days = pd.read_csv(days_csv)
    out = fit_json(*site(folder), "--bin-width", 20)
    p = days["n_squeal"] / days["n_passes"]
    group = np.minimum(days["rh_percent"] // 20, 4).astype(int)
    assert len(out["bins"]) == 5
    for k, b in enumerate(out["bins"]):
        sel = p[group == k]
        assert b["n_days"] == len(sel)
        if len(sel) == 0:
            assert b["p_mean"] is None and b["p_model"] is None
            continue
        assert math.isclose(b["rh_mean"], days["rh_percent"][group == k].mean(), rel_tol=1e-6)
        assert math.isclose(b["p_mean"], sel.mean(), rel_tol=1e-6)
        if len(sel) >= 2:
            half = stats.t.ppf(0.975, len(sel) - 1) * sel.std(ddof=1) / math.sqrt(len(sel))
            assert math.isclose(b["ci_hi"] - b["p_mean"], half, rel_tol=1e-5)
        # p_model is the fitted model at the bin's mean RH
        mu = 0.6 - 0.0022 * b["rh_mean"]
        expected = stats.norm.cdf(math.sqrt(2) * (out["alpha"] + out["beta"] * mu
                                                  - out["kappa"]))
        assert math.isclose(b["p_model"], expected, rel_tol=1e-9)


def test_human_output_and_plot(campaigns, tmp_path):
    figure = tmp_path / "fig7.png"
    result = squeal("fit", *site(campaigns[2]), "--method", "mle", "--plot", figure)
    assert result.returncode == 0, result.stderr
    out = fit_json(*site(campaigns[2]), "--method", "mle")
    lines = result.stdout.splitlines()
    assert lines[0].startswith("Fit of eq (16)") and "method mle" in lines[0]
    assert "SYNTHETIC data, not field data" in lines[2]  # squeal simulate's files say so
    header = next(line for line in lines if line.startswith("coefficient"))
    assert header.split() == ["coefficient", "estimate", "std", "err", "95", "%", "from", "to",
                              "generating", "value", "target"]
    truth = json.loads((campaigns[2] / "truth.json").read_text())
    for name in ("alpha", "beta"):
        row = next(line for line in lines if line.startswith(name + " ")).split()
        assert [float(x) for x in row[1:]] == pytest.approx(
            [out[name], out[f"{name}_se"], *out[f"{name}_ci"], truth[name],
             truth["targets"]["mle"][name]], abs=6e-5)
    assert any(line.startswith("target: what this fit converges to") for line in lines)
    inside = [line for line in lines if line.startswith("target inside the 95 % intervals:")]
    assert len(inside) == 1 and inside[0].endswith("(block intervals)")
    assert re.search(r"alpha (yes|NO), beta (yes|NO), joint (yes|NO)", inside[0])
    assert any(line.startswith("correlation of alpha and beta")
               and line.split()[-1] == f"{out['corr_alpha_beta']:.4f}" for line in lines)
    assert any(line.startswith("dispersion of daily counts") for line in lines)
    assert any("delete-one-block jackknife over" in line for line in lines)
    assert any("joint 95 % region of (alpha, beta)" in line for line in lines)
    assert sum(re.match(r"^\d+-\d+ ", line) is not None for line in lines) == 10  # bins
    assert any(line.startswith("mean speed of used passes [km/h]") for line in lines)
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    record = png_text_record(figure.read_bytes())
    assert record["synthetic"] is True  # simulated passes: the figure itself says SYNTHETIC


def test_json_has_standard_errors_correlation_dispersion_and_the_truth(campaigns):
    folder = campaigns[0]
    out = fit_json(*site(folder), "--method", "mle")
    truth = json.loads((folder / "truth.json").read_text())
    assert {"alpha_se", "beta_se", "corr_alpha_beta", "dispersion", "n_blocks"} <= set(out)
    assert out["interval_df"] == out["n_blocks"] - 1
    t = stats.t.ppf(0.975, out["interval_df"])
    assert out["beta_ci"] == pytest.approx([out["beta"] - t * out["beta_se"],
                                            out["beta"] + t * out["beta_se"]])
    assert -1.0 <= out["corr_alpha_beta"] < -0.9
    assert out["dispersion"] > 1.0  # the generator's day-to-day friction scatter
    assert out["truth"] == {**{k: truth[k] for k in ("alpha", "beta", "kappa", "mean_speed_kmh",
                                                      "sd_speed_kmh")},
                            "targets": truth["targets"]}
    assert out["target"]["alpha"] == truth["targets"]["mle"]["alpha"]
    # the joint region: four corners around the estimate; it covers the target iff the
    # target's lambda and beta are each within q standard errors
    corners = out["joint_region"]
    assert len(corners) == 4
    assert [sum(c[i] for c in corners) / 4 for i in (0, 1)] == pytest.approx(
        [out["alpha"], out["beta"]])
    ta, tb = out["target"]["alpha"], out["target"]["beta"]
    inside = (abs(ta + tb * out["mu_bar"] - out["level"]) <= out["joint_quantile"]
              * out["level_se"] and abs(tb - out["beta"]) <= out["joint_quantile"]
              * out["beta_se"])
    assert out["target"]["joint_covered"] is inside
    assert out["target"]["interval"] == "block"


def test_field_data_have_no_truth(campaigns, tmp_path):
    import shutil

    for name in ("passes.parquet", "weather.csv"):
        shutil.copy(campaigns[0] / name, tmp_path / name)
    out = fit_json(*site(tmp_path))
    assert out["synthetic_input"] is False and out["truth"] is None
    text = squeal("fit", *site(tmp_path)).stdout
    assert "SYNTHETIC" not in text and "generating value" not in text


def test_bare_squeal_prints_usage_and_version_prints_the_version():
    result = squeal()
    assert result.returncode == 2
    assert result.stderr.startswith("usage: squeal") and "predict" in result.stderr
    assert "fit" in result.stderr and "simulate" in result.stderr
    from importlib.metadata import version

    with pytest.raises(SystemExit) as stop:
        squeal("--version")
    assert stop.value.code == 0
    proc = subprocess.run([str(SQUEAL), "--version"], capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stdout.strip() == f"squeal {version('squeal')}"


def test_mu_line_options_change_beta_but_not_the_fitted_curve(campaigns):
    folder = campaigns[0]
    base = fit_json(*site(folder), "--method", "mle")
    other = fit_json(*site(folder), "--method", "mle", "--mu0", 0.5, "--mu1", -0.004)
    assert other["beta"] != pytest.approx(base["beta"], rel=0.1)
    for a, b in zip(base["bins"], other["bins"], strict=True):
        assert (a["p_model"] is None) == (b["p_model"] is None)
        if a["p_model"] is not None:
            assert a["p_model"] == pytest.approx(b["p_model"], rel=1e-6)


# ---------------------------------------------------------------- small hand-written sites

def small_site(tmp_path: Path, rh_by_day, squeal_by_day, passes_per_day: int = 50,
               extra_rows: str = "") -> tuple[Path, Path]:
    rows, weather = ["timestamp,speed_kmh,squeal"], ["date,rh_percent"]
    for d, (rh, n_sq) in enumerate(zip(rh_by_day, squeal_by_day, strict=True)):
        date = pd.Timestamp("2020-03-01") + pd.Timedelta(days=d)
        weather.append(f"{date:%Y-%m-%d},{rh}")
        for i in range(passes_per_day):
            rows.append(f"{date:%Y-%m-%d}T{8 + i // 60:02d}:{i % 60:02d}:00+10:30,"
                        f"{20 + i % 40},{int(i < n_sq)}")
    passes, weather_path = tmp_path / "passes.csv", tmp_path / "weather.csv"
    passes.write_text("\n".join(rows) + "\n" + extra_rows)
    weather_path.write_text("\n".join(weather) + "\n")
    return passes, weather_path


def test_small_site_accounting_with_lenient_rejects(tmp_path):
    passes, weather = small_site(tmp_path, [15, 16, 55, 56, 85, 86], [1, 2, 3, 2, 5, 6],
                                 extra_rows="2020-03-02T12:00:00+10:30,-3,0\n"
                                            "2020-04-30T12:00:00+10:30,30,0\n")
    rejects = tmp_path / "rejects.csv"
    out = fit_json("--passes", passes, "--weather", weather, "--lenient", "--rejects", rejects)
    assert out["n_passes_read"] == 6 * 50 + 2
    assert out["n_passes_rejected"] == 1 and out["n_passes_without_weather"] == 1
    assert out["n_passes_used"] == 300 and out["n_days"] == 6
    assert out["n_squeal"] == 19
    assert out["se_method"] == "independent days"  # one month of data
    assert out["synthetic_input"] is False  # a user's own files
    assert "must be > 0" in rejects.read_text()


def one_line_error(result) -> str:
    assert result.returncode == 2, (result.stdout, result.stderr)
    assert result.stdout == ""
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("squeal: error: ")
    return lines[0]


@pytest.mark.parametrize("rh, n_squeal, fragment", [
    ([15, 16, 55, 56], [0, 0, 0, 0], "no squeal events"),
    ([50, 50, 50, 50], [1, 2, 3, 4], "same relative humidity"),
    ([15, 16, 35, 55], [3, 4, 5, 6], "only 1 humidity bin(s) (10 %RH wide) with at least 2 days"),
    ([15, 16, 55, 56], [1, 2, 3, 4], "only 2 humidity bin(s) (10 %RH wide) with at least 2 days"),
    ([15, 16, 55, 56, 85, 86], [1, 1, 1, 1, 1, 4], "only 9 of the 300 passes squealed"),
])
def test_unfittable_data_is_one_line_and_status_2(tmp_path, rh, n_squeal, fragment):
    passes, weather = small_site(tmp_path, rh, n_squeal)
    line = one_line_error(squeal("fit", "--passes", passes, "--weather", weather))
    assert fragment in line


def test_unfittable_when_every_pass_squeals_or_no_day_has_weather(tmp_path):
    passes, weather = small_site(tmp_path, [15, 16, 55, 56], [50, 50, 50, 50])
    assert "every one of the 200 passes squealed" in one_line_error(
        squeal("fit", "--passes", passes, "--weather", weather))
    other = tmp_path / "other.csv"
    other.write_text("date,rh_percent\n2021-01-01,50\n")
    assert "no pass falls on a day with weather" in one_line_error(
        squeal("fit", "--passes", passes, "--weather", other))


def test_unfittable_when_every_pass_has_the_same_speed(tmp_path):
    passes, weather = small_site(tmp_path, [15, 16, 55, 56], [1, 2, 3, 4])
    lines = passes.read_text().splitlines()
    passes.write_text("\n".join([lines[0]] + [",".join([r.split(",")[0], "30", r.split(",")[2]])
                                              for r in lines[1:]]) + "\n")
    assert "kappa (eq 15) is undefined" in one_line_error(
        squeal("fit", "--passes", passes, "--weather", weather))


@pytest.mark.parametrize("args, fragment", [
    (["--bin-width", "0"], "must be > 0"),
    (["--bin-width", "150"], "at most 100"),
    (["--mu1", "0"], "--mu1 must not be 0"),
    (["--method", "ols"], "invalid choice"),
    (["--lenient"], "--lenient needs --rejects"),
    (["--plot", "/nonexistent-folder/fig.png"], "cannot write --plot: folder"),
])
def test_bad_arguments_are_one_line_and_status_2(tmp_path, args, fragment):
    passes, weather = small_site(tmp_path, [15, 16, 55, 56], [1, 2, 3, 4])
    line = one_line_error(squeal("fit", "--passes", passes, "--weather", weather, *args))
    assert fragment in line


@pytest.mark.parametrize("bad_row", [
    "2020-03-02T12:00:00+10:30,fast,0\n",
    "2020-03-02T12:00:00+10:30,30,maybe\n",
    "not a time,30,0\n",
])
def test_input_errors_are_those_of_squeal_days(tmp_path, bad_row):
    passes, weather = small_site(tmp_path, [15, 16, 55, 56], [1, 2, 3, 4], extra_rows=bad_row)
    fit_line = one_line_error(squeal("fit", "--passes", passes, "--weather", weather))
    days_line = one_line_error(squeal("days", "--passes", passes, "--weather", weather))
    assert fit_line == days_line
    assert f"{passes}:{4 * 50 + 2}" in fit_line  # file and line of the bad row


def test_missing_file_is_the_days_error(tmp_path):
    _, weather = small_site(tmp_path, [15, 16, 55, 56], [1, 2, 3, 4])
    missing = tmp_path / "nope.parquet"
    fit_line = one_line_error(squeal("fit", "--passes", missing, "--weather", weather))
    assert fit_line == one_line_error(squeal("days", "--passes", missing, "--weather", weather))


def test_the_installed_script_exits_2_with_one_line(tmp_path):
    passes, weather = small_site(tmp_path, [15, 16, 55, 56], [0, 0, 0, 0])
    result = subprocess.run([str(SQUEAL), "fit", "--passes", str(passes), "--weather",
                             str(weather), "--json"], capture_output=True, text=True, timeout=120)
    assert "no squeal events" in one_line_error(result)
