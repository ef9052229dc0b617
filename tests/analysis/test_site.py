"""squeal.analysis.site: a site's files are read once and fitted by every requested method."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from squeal.analysis import site
from squeal.errors import SquealError
from squeal.io import daytable
from squeal.stats import fitting
from squeal.studies import campaign_files, synthetic


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    folder = tmp_path_factory.mktemp("site")
    return campaign_files.write_campaign(synthetic.simulate_campaign(seed=3, years=0.6,
                                                                progress=False),
                                    folder, progress=False)


@pytest.fixture
def load_days_calls(monkeypatch):
    """The arguments of every call of ``daytable.load_days`` (the one read of passes and
    weather) made during the test, in order."""
    calls = []
    real = daytable.load_days

    def counting(*args, **kwargs):
        calls.append(args)
        return real(*args, **kwargs)

    monkeypatch.setattr(daytable, "load_days", counting)
    return calls


def test_reads_once_and_fits_every_method(campaign, load_days_calls):
    calls = load_days_calls
    analysis = site.analyse_site(campaign["passes"], campaign["weather"],
                                 tz="Australia/Adelaide")
    assert len(calls) == 1
    assert analysis.methods == fitting.METHODS
    kappa = fitting.kappa_of_used_passes(analysis.table.mean_speed_kmh,
                                         analysis.table.sd_speed_kmh)
    for m in fitting.METHODS:
        direct = fitting.fit_squeal_model(analysis.table.days, kappa, method=m)
        assert (analysis[m].fit.alpha, analysis[m].fit.beta) == (direct.alpha, direct.beta)
    assert set(analysis.estimates().index) == set(fitting.METHODS)
    with pytest.raises(KeyError, match="no 'x' fit"):
        analysis["x"]


def test_one_list_of_fields_for_json_and_text(campaign):
    result = site.analyse_site(campaign["passes"], campaign["weather"], methods=("bins",),
                               tz="Australia/Adelaide")["bins"]
    out = json.loads(result.to_json())
    keys = ([f.key for f in fitting.FIT_FIELDS] + [f.key for f in site.SITE_FIELDS]
            + list(daytable.DAY_TABLE_PARTS) + ["synthetic_input", "truth", "target", "bins"])
    assert list(out) == keys
    text = str(result.summary())
    for f in site.SITE_FIELDS + fitting.FIT_SUMMARY_FIELDS:
        assert f.heading in text
    assert out["truth"]["alpha"] == 1.19 and "generating value" in text
    # truth.json records what the fit converges to; the report shows it and its coverage
    targets = json.loads((Path(campaign["passes"]).parent / "truth.json").read_text())["targets"]
    assert out["target"]["beta"] == targets["bins"]["beta"] < out["truth"]["beta"]
    assert out["target"]["beta_covered"] == (out["beta_ci"][0] <= targets["bins"]["beta"]
                                             <= out["beta_ci"][1])
    assert "target" in text
    assert "SYNTHETIC" in text.splitlines()[2]
    assert result._repr_html_().count("<table") == 4


def test_no_truth_for_field_data_and_partial_truth_is_shown_as_missing(campaign, tmp_path):
    for key in ("passes", "weather"):
        shutil.copy(campaign[key], tmp_path / campaign[key].name)
    passes, weather = tmp_path / campaign["passes"].name, tmp_path / campaign["weather"].name
    plain = site.analyse_site(passes, weather, methods=("bins",))
    assert plain.truth is None and plain["bins"].as_dict()["synthetic_input"] is False
    (tmp_path / "truth.json").write_text(json.dumps({"synthetic": True, "alpha": 1.0}))
    # (squeal fit would now refuse the files: a campaign's truth.json carries a manifest)
    assert site.generating_values(passes) == {"alpha": 1.0, "beta": None, "kappa": None,
                                              "mean_speed_kmh": None, "sd_speed_kmh": None,
                                              "targets": None}
    analysis = site.fit_day_table(plain.table, "here", methods=("bins",),
                                  truth=site.generating_values(passes))
    text = str(analysis["bins"].summary())
    assert "SYNTHETIC" in text and "generating value" in text


def test_unknown_method_is_a_user_error_before_reading(tmp_path):
    with pytest.raises(SquealError, match="unknown fit method 'lsq'"):
        site.analyse_site(tmp_path / "absent.csv", tmp_path / "absent.csv", methods=("lsq",))


def test_speed_check_of_a_site_fits_alpha_beta_as_the_mle_fit_does(campaign):
    """check_site_speed with alpha, beta None fits them to the daily counts exactly as the
    site's mle fit does (same passes, same days), and with them given uses them."""
    fitted = site.check_site_speed(campaign["passes"], campaign["weather"],
                                   tz="Australia/Adelaide")
    mle = site.analyse_site(campaign["passes"], campaign["weather"], methods=("mle",),
                            tz="Australia/Adelaide")["mle"]
    assert fitted.alpha_beta == "fitted to the daily counts (mle)"
    assert fitted.check.alpha == pytest.approx(mle.fit.alpha, rel=1e-9)
    assert fitted.check.beta == pytest.approx(mle.fit.beta, rel=1e-9)
    assert fitted.n_passes_read == mle.table.n_passes_read
    assert fitted.n_passes_without_weather == mle.table.n_passes_without_weather
    given = site.check_site_speed(campaign["passes"], campaign["weather"],
                                  tz="Australia/Adelaide", alpha=1.0, beta=-1.0)
    assert (given.alpha_beta, given.check.alpha, given.check.beta) == ("given", 1.0, -1.0)
    with pytest.raises(SquealError, match="both alpha and beta"):
        site.check_site_speed(campaign["passes"], campaign["weather"], alpha=1.0)


def test_chapters_share_one_analysis_of_a_campaign_and_any_change_misses(
        campaign, tmp_path, load_days_calls, monkeypatch):
    import shutil

    from squeal.cache import memo

    monkeypatch.setenv(memo.ENV_SWITCH, "on")
    monkeypatch.setattr(memo.paths, "GENERATED", tmp_path / "generated")
    folder = tmp_path / "campaign"
    shutil.copytree(campaign["passes"].parent, folder)
    files = {k: folder / Path(v).name for k, v in campaign.items()
             if k in ("passes", "weather", "truth")}
    calls = load_days_calls
    tz = synthetic.CampaignDesign().tz
    first = site.analyse_campaign(files, tz=tz)
    second = site.analyse_campaign(files, tz=tz, bin_width_percent=10.0)  # the default, spelt out
    assert len(calls) == 1  # one read: the second chapter's call is a hit
    assert second.fits["bins"].alpha == first.fits["bins"].alpha
    assert second.fits["mle"].beta_ci == first.fits["mle"].beta_ci
    plain = site.analyse_site(files["passes"], files["weather"], tz=tz)  # no cache: a read
    assert plain.fits["mle"].as_dict() == second.fits["mle"].as_dict()
    assert len(calls) == 2
    site.analyse_campaign(files, tz=tz, bin_width_percent=20.0)  # another option
    assert len(calls) == 3
    truth = files["truth"].read_text()
    files["truth"].write_text(truth.replace('"synthetic"', '"synthetic" ', 1))  # same meaning
    site.analyse_campaign(files, tz=tz)  # but another file: computed again
    assert len(calls) == 4
