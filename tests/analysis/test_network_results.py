"""The network's results print themselves like every other result (squeal.results.Summary):
the day table of a network, the pooled fit and the network fit, each from one list of fields
shared by the text report, the HTML, to_frame() and as_dict()/to_json()."""

from __future__ import annotations

import json
import math

import pytest

from squeal import results
from squeal.analysis import network_analysis
from squeal.io import engines, network
from squeal.io.engines.network_days import NETWORK_TOTAL_FIELDS, SITE_ACCOUNT_FIELDS
from squeal.stats import pooled
from squeal.studies import network as synthetic_network


@pytest.fixture(scope="module")
def net(tmp_path_factory):
    out = tmp_path_factory.mktemp("net")
    files = synthetic_network.simulate_network(out, n_sites=3, seed=2, n_days=240)
    days = engines.load_network_days(files["passes"], [files["weather"]],
                                     sites_path=files["sites"], engine="pandas")
    days.truths = network.site_truths(files["passes"])
    return days


@pytest.fixture(scope="module")
def fitted(net):
    return network_analysis.analyse_network(net, processes=1, method="mle", truths=net.truths)


def test_network_day_table_summary(net):
    s = net.summary()
    assert isinstance(s, results.Summary)
    text = str(s)
    assert str(net) == text and "<table" in net._repr_html_()
    for site, table in net.sites.items():
        row = next(line for line in text.splitlines() if line.startswith(site + " "))
        assert f"{table.n_passes_read:,d}" in row and f"{len(table.days):,d}" in row
    total = next(line for line in text.splitlines() if line.startswith("total"))
    assert f"{net.total('n_passes_read'):,d}" in total
    frame = net.to_frame()
    assert list(frame.columns) == ["site", *(f.key for f in SITE_ACCOUNT_FIELDS)]
    assert frame["n_passes_read"].sum() == net.total("n_passes_read")
    d = json.loads(net.to_json())
    assert list(net.totals()) == [f.key for f in NETWORK_TOTAL_FIELDS]
    assert {k: d[k] for k in net.totals()} == net.totals()
    assert [x["site"] for x in d["sites"]] == list(net.sites)
    assert net.accounting_holds() and "DOES NOT HOLD" not in text


def test_pooled_summary_and_dict_share_the_fields(fitted):
    p = fitted.pooled
    s = p.summary()
    assert isinstance(s, results.Summary) and str(p) == str(s)
    coef = s.to_frame()
    assert coef.loc["beta", "estimate"] == p.beta
    assert coef.loc["beta", "95 % from"] == p.beta_ci[0]
    for site in p.sites:
        assert coef.loc[f"alpha[{site}]", "estimate"] == p.alpha[site]
        assert coef.loc[f"alpha[{site}]", "kappa"] == p.kappa[site]
    d = p.as_dict()
    assert list(d) == [f.key for f in pooled.POOLED_FIELDS]
    assert d["beta"] == p.beta and d["beta_ci"] == list(p.beta_ci)
    assert json.loads(p.to_json()) == d
    assert f"{p.beta:.4f}" in str(s) and p.se_method in str(s)


def test_network_fit_summary(fitted, net):
    s = fitted.summary()
    assert isinstance(s, results.Summary) and str(fitted) == str(s)
    assert "<table" in fitted._repr_html_()
    text = str(s)
    site_table = s.tables[0].frame
    assert list(site_table.index) == list(net.sites)
    for site, f in fitted.site_fits.items():
        assert site_table.loc[site, "alpha"] == f"{f.fit.alpha:.3f}"
        assert site_table.loc[site, "95 % CI of beta"] == "[{:.3f}, {:.3f}]".format(
            *f.fit.beta_ci)
    assert "SYNTHETIC sites" in text and "target inside" in text  # truth.json beside them
    assert f"{fitted.pooled.beta:.4f}" in text
    frame = fitted.to_frame()
    assert list(frame["site"]) == list(net.sites)
    assert frame["beta_lo"].tolist() == [f.fit.beta_ci[0] for f in fitted.site_fits.values()]
    d = json.loads(fitted.to_json())
    assert d == json.loads(json.dumps(fitted.as_dict()))
    assert d["pooled"]["gain"] == fitted.gain()
    assert d["n_passes_read"] == net.total("n_passes_read")


def test_a_site_without_a_fit_is_shown_and_said(net):
    broken = engines.NetworkDays(**{k: v for k, v in net.__dict__.items() if k != "truths"})
    first = next(iter(net.sites))
    table = net.sites[first]
    no_squeal = table.days.assign(n_squeal=0)
    broken.sites = {**net.sites, first: type(table)(**{**table.__dict__, "days": no_squeal})}
    fit = network_analysis.analyse_network(broken, processes=1)
    assert first in fit.site_errors and first not in fit.site_fits
    s = fit.summary()
    row = s.tables[0].frame.loc[first]
    assert row["alpha"] == "-" and row["95 % CI of beta"] == "-"
    assert f"{first}: no fit: {fit.site_errors[first]}" in s.notes
    assert math.isnan(fit.to_frame().set_index("site").loc[first, "alpha"])
    assert json.loads(fit.to_json())["sites"][0]["error"] == fit.site_errors[first]
