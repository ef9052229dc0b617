"""The figures of a site and of a network (``squeal fit --plot``, the report): the site's name,
the paper's eq (16) drawn at the site's own speeds, quasi-binomial intervals of the held-out
days at the fit's dispersion, one panel per site plus the pooled beta, and the SYNTHETIC mark
on synthetic data only."""

from __future__ import annotations

import io
import shutil

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from cli_runner import simulate_campaign, squeal  # noqa: E402
from PIL import Image  # noqa: E402

from squeal import models, plotting  # noqa: E402
from squeal.analysis import site
from squeal.stats import diagnostics

HOLDOUT_FROM = "2017-09-01"


@pytest.fixture(autouse=True)
def book_style():
    plotting.use_book_style()
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    return simulate_campaign(tmp_path_factory.mktemp("campaign"), seed=3, years=1)


@pytest.fixture(scope="module")
def field_like(campaign, tmp_path_factory):
    """The campaign's passes 20 km/h faster, without its manifest: not synthetic as far
    as squeal can tell, and at speeds that are not the paper's."""
    folder = tmp_path_factory.mktemp("field")
    passes = pd.read_parquet(campaign / "passes.parquet")
    passes["speed_kmh"] = passes["speed_kmh"] + 20.0  # kappa (eq 15) grows
    passes.to_parquet(folder / "passes.parquet")
    shutil.copy(campaign / "weather.csv", folder / "weather.csv")
    return folder


@pytest.fixture(scope="module")
def network(tmp_path_factory):
    folder = tmp_path_factory.mktemp("network")
    status, _, err = squeal("simulate", "--out", folder, "--sites", 3, "--seed", 0,
                            "--years", 1)
    assert status == 0, err
    return folder


def inputs(folder):
    return ["--passes", folder / "passes.parquet", "--weather", folder / "weather.csv"]


def line_labelled(ax, start: str):
    (line,) = [ln for ln in ax.get_lines() if ln.get_label().startswith(start)]
    return line


def test_site_figure_has_the_name_and_the_paper_line_at_the_site_speeds(field_like):
    fit = site.analyse_site(field_like / "passes.parquet", field_like / "weather.csv",
                            methods=("bins",))["bins"]
    t = fit.table
    assert t.mean_speed_kmh > 50  # not the paper's 37.2 km/h
    ax = plotting.plot_site_fit(fit, site="Sydney down line")
    assert ax.get_title() == "Sydney down line"
    paper = line_labelled(ax, "paper's eq (16)")
    rh = paper.get_xdata()
    site_speeds = models.PAPER_MODEL.replace(mean_speed_kmh=t.mean_speed_kmh,
                                             sd_speed_kmh=t.sd_speed_kmh)
    np.testing.assert_allclose(paper.get_ydata(),
                               models.squeal_probability_vs_humidity(rh, site_speeds),
                               rtol=1e-12)
    assert (f"at this site's speeds ({t.mean_speed_kmh:.1f} ± {t.sd_speed_kmh:.1f} km/h)"
            in paper.get_label())
    at_paper_speeds = models.squeal_probability_vs_humidity(rh)
    assert np.max(np.abs(paper.get_ydata() - at_paper_speeds)) > 0.01  # a different line
    assert not plotting.is_marked_synthetic(ax.figure)  # no manifest: not marked
    fitted = line_labelled(ax, "fitted model")
    np.testing.assert_allclose(fitted.get_ydata(), fit.fit.probability(rh))


def test_holdout_error_bars_are_quasi_binomial_at_the_fit_dispersion(campaign):
    fit = site.analyse_site(*inputs(campaign)[1::2], methods=("mle",),
                            holdout_from=HOLDOUT_FROM)["mle"]
    phi = fit.fit.dispersion
    assert phi > 1.5  # the stand-in's days scatter more than binomially
    ax = plotting.plot_holdout_calibration(fit)
    (bars,) = ax.containers
    segments = bars.lines[2][0].get_segments()
    drawn = np.array([s[1, 1] - s[0, 1] for s in segments])
    test = fit.holdout_days
    p = diagnostics.fit_probability(fit.fit, test)
    quasi = diagnostics.calibration_table(test, p, dispersion=phi)
    binomial = diagnostics.calibration_table(test, p)
    np.testing.assert_allclose(drawn, quasi["ci_hi"] - quasi["ci_lo"], rtol=1e-9)
    ratio = drawn / (binomial["ci_hi"] - binomial["ci_lo"]).to_numpy()
    np.testing.assert_allclose(ratio, np.sqrt(phi), rtol=0.03)  # binomial SE x sqrt(phi)
    labels = ax.get_legend_handles_labels()[1]
    assert any(f"φ = {phi:.3g}" in label and "quasi-binomial" in label for label in labels)
    assert plotting.is_marked_synthetic(ax.figure)  # the campaign's manifest says synthetic


def test_fit_plot_of_a_site_with_holdout(campaign, tmp_path):
    figure = tmp_path / "fit.png"
    status, _, err = squeal("fit", *inputs(campaign), "--holdout-from", HOLDOUT_FROM,
                            "--plot", figure)
    assert status == 0, err
    record = plotting.png_text_record(figure.read_bytes())
    assert record["n_panels"] == 2 and record["synthetic"] is True


def test_fit_plot_of_field_like_data_is_not_marked(field_like, tmp_path):
    figure = tmp_path / "fit.png"
    status, _, err = squeal("fit", *inputs(field_like), "--plot", figure)
    assert status == 0, err
    assert plotting.png_text_record(figure.read_bytes())["synthetic"] is False


def test_network_plot_has_a_panel_per_site_and_the_pooled_beta(network, tmp_path):
    figure = tmp_path / "network.png"
    args = ["--passes", network / "passes", "--weather", network / "weather.csv", "--by",
            "site"]
    status, stdout, err = squeal("fit", *args, "--plot", figure, "--json")
    assert status == 0, err
    record = plotting.png_text_record(figure.read_bytes())
    assert record["n_panels"] == 4 and record["synthetic"] is True
    Image.open(io.BytesIO(figure.read_bytes())).load()
    # the same drawing, its panels read: each site's name, then the pooled panel
    from squeal.analysis import network_analysis
    from squeal.io import engines

    net = engines.load_network_days(network / "passes", [network / "weather.csv"])
    result = network_analysis.analyse_network(net, processes=1)
    fig = plotting.plot_network_fit(result, synthetic=True)
    titles = [ax.get_title() for ax in fig.axes if ax.has_data()]
    assert titles == ["S01", "S02", "S03", "pooled β and each site's"]
    pooled_ax = fig.axes[3]
    pooled_line = line_labelled(pooled_ax, "pooled β")
    assert pooled_line.get_xdata()[0] == pytest.approx(result.pooled.beta)
    sites_json = {s["site"]: s for s in __import__("json").loads(stdout)["sites"]}
    points = [ln for ln in pooled_ax.get_lines() if ln.get_marker() == "o"]
    assert sorted(p.get_xdata()[0] for p in points) == pytest.approx(
        sorted(s["beta"] for s in sites_json.values()))


def test_network_plot_of_too_many_sites_is_refused_before_fitting(network, tmp_path,
                                                                 monkeypatch):
    from squeal.plotting import network as network_plots

    monkeypatch.setattr(network_plots, "MAX_PLOT_SITES", 2)
    figure = tmp_path / "network.png"
    status, stdout, err = squeal("fit", "--passes", network / "passes", "--weather",
                                 network / "weather.csv", "--by", "site", "--plot", figure)
    assert status == 2 and stdout == "" and err.count("\n") == 1
    assert "at most 2" in err and "3 sites" in err
    assert not figure.exists()


def test_plot_suffix_is_checked_before_a_network_is_read(network, tmp_path):
    status, _, err = squeal("fit", "--passes", network / "passes", "--weather",
                            network / "weather.csv", "--by", "site", "--plot",
                            tmp_path / "fig.nosuchformat")
    assert status == 2 and "name the file with an image suffix" in err
