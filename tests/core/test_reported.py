"""The results that get ``str()``, ``_repr_html_`` and ``to_json()`` from
:class:`squeal.results.Reported` (rivals, speed threshold, rail humidity, recovery): each row of
the text report, of the HTML and of ``summary().to_frame()`` shows the value ``to_json()``
gives for it, so none of the four can drift from the others."""

from __future__ import annotations

import html
import json
import math
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from squeal import models, results
from squeal.analysis import railhumidity
from squeal.io import daytable
from squeal.paper import paper_value
from squeal.physics import railtemperature
from squeal.stats import fitting, rivals, speedthreshold
from squeal.studies import recovery, synthetic

#: The paper's eq (16) and sigma_V, written out.
AT_PAPER = models.PAPER_MODEL.replace(alpha=1.19, beta=-1.20, sd_speed_kmh=14.3)
KAPPA = float(models.speed_ratio_kappa(paper_value("mean_speed_kmh"),
                                       paper_value("sd_speed_kmh")))


def assert_row_everywhere(summary: results.Summary, label: str, cells: list[str],
                          table: int = 0) -> None:
    """The row ``label`` of the summary's table ``table`` (default the main one) holds ``cells``
    in the table's formatted cells, in the text report (one line: the label, then the cells)
    and in the HTML."""
    assert [label, *cells] in summary.tables[table].cells()
    lines = [line for line in str(summary).splitlines() if line.startswith(label)]
    assert any(line[len(label):].split() == cells for line in lines), (label, cells, lines)
    row = (f"<tr><th>{html.escape(label)}</th>"
           + "".join(f"<td>{html.escape(c)}</td>" for c in cells) + "</tr>")
    assert row in summary._repr_html_()


def assert_fields_agree(result, fields, json_value, table: int = 0) -> None:
    """A labelled-values report: every field's row shows its JSON value, formatted by the
    field; the table's frame (``summary().to_frame()`` for the main one) holds the same text;
    ``str()`` and ``_repr_html_()`` of the result are its summary's."""
    summary = result.summary()
    assert str(result) == str(summary) and result._repr_html_() == summary._repr_html_()
    frame = summary.tables[table].frame
    if table == 0:
        pd.testing.assert_frame_equal(summary.to_frame(), frame)
    assert list(frame.index) == [f.heading for f in fields]
    shown = 0
    for i, f in enumerate(fields):
        value = json_value(f.key)
        text = f.empty if value is None else results.format_value(value, f.fmt)
        assert frame["value"].iloc[i] == text, f.key
        assert_row_everywhere(summary, f.heading, text.split(), table)
        shown += value is not None
    assert shown == len(fields)  # every value defined: an empty cell would match anything


def test_speed_threshold_check():
    rng = np.random.default_rng(3)
    n = 60_000
    v, h = rng.normal(37.2, 14.3, n), rng.uniform(10, 100, n)
    mu = models.friction_from_humidity(h) + 0.03 * rng.standard_normal(n)
    squeal = v < models.threshold_speed_kmh(mu, AT_PAPER)
    check = speedthreshold.check_speed_threshold(v, squeal, h, 1.19, -1.20, 14.3)
    out = json.loads(check.to_json())
    assert out == json.loads(json.dumps(check.as_dict()))
    assert list(out) == [f.key for f in speedthreshold.SPEED_CHECK_FIELDS]
    assert_fields_agree(check, speedthreshold.SPEED_CHECK_FIELDS, out.__getitem__)
    probit = {"c0": "const", "c_v": "per_kmh", "c_h": "per_rh_percent"}
    for key, name in probit.items():
        assert out[key] == check.probit[name]
        assert out[f"{key}_se"] == check.probit[f"se_{name}"]


def test_rail_humidity_study(tmp_path):
    from squeal.studies import synthetic_station

    dates = pd.date_range("2019-03-30", periods=10, freq="D")
    daily = pd.DataFrame({"date": dates, "rh_percent": np.linspace(55.0, 95.0, len(dates))})
    station = synthetic_station.write_half_hourly_file(
        tmp_path / "HM01X_Data_099999_synthetic.txt", daily, "Australia/Adelaide", seed=1)
    fit = SimpleNamespace(probability=lambda rh: fitting.squeal_probability_fitted(
        rh, 1.19, -1.20, KAPPA, 0.60, -0.0022))  # only probability() is used
    study = railhumidity.rail_humidity_study(
        station, "Australia/Adelaide", railtemperature.RailTemperatureAssumption(15.0, 2.0), fit)
    out = json.loads(study.to_json())
    assert out == study.as_dict()
    assert_fields_agree(study, railhumidity.RAIL_HUMIDITY_FIELDS, out.__getitem__)
    assert all(note in str(study) for note in study.notes)


def test_rival_comparison():
    days = synthetic.simulate_days(seed=5, n_days=300)
    comparison = rivals.compare_rivals(days, KAPPA, names=("complex", "constant", "logistic"))
    summary = comparison.summary()
    assert str(comparison) == str(summary)
    assert comparison._repr_html_() == summary._repr_html_()
    out = json.loads(comparison.to_json())
    assert out == json.loads(json.dumps(comparison.as_dict()))
    assert list(out) == [*(f.key for f in rivals.COMPARISON_FIELDS), "models", "findings"]
    frame = summary.to_frame()
    label, *columns = rivals.RIVAL_FIELDS
    assert frame.index.name == label.heading
    assert list(frame.columns) == [f.heading for f in columns]
    assert [m["label"] for m in out["models"]] == list(frame.index)
    assert [m["model"] for m in out["models"]] == list(comparison.table.index)
    params = summary.tables[1]
    for model in out["models"]:
        # every key of the record is a field of the comparison table or the parameters table
        assert list(model) == ["model", *(f.key for f in rivals.RIVAL_FIELDS), "params"]
        for f in columns:
            value = frame.loc[model["label"], f.heading]
            if model[f.key] is None:
                assert math.isnan(value), (model["model"], f.key)
            else:
                assert value == model[f.key], (model["model"], f.key)
        assert_row_everywhere(summary, model["label"], [
            results.format_value(model[f.key], f.fmt) for f in columns])
        assert model["params"] == comparison.fits[model["model"]].params
        shown = results.format_value(model["params"], rivals.RIVAL_PARAMS_FIELD.fmt)
        assert params.frame.loc[model["label"]].iloc[0] == shown
        assert [model["label"], shown] in params.cells()
        assert any(line.startswith(model["label"]) and line.endswith(f"   {shown}")
                   for line in str(summary).splitlines()), shown
        assert (f"<tr><th>{html.escape(model['label'])}</th><td>{html.escape(shown)}</td></tr>"
                in summary._repr_html_())
    assert out["n_days"] == comparison.n_days and f"{out['n_days']} days;" in str(summary)
    assert f"{out['n_days_holdout']} days from {out['holdout_from']} on" in str(summary)
    assert f"c = {out['c_hat']:.3f}" in str(summary)
    for finding in out["findings"]:
        assert f"- {finding}" in str(summary)
        assert html.escape(f"- {finding}") in summary._repr_html_()


def test_recovery_summary():
    def campaign(seed):
        return synthetic.simulate_days(seed=seed, n_days=150)

    runs = recovery.parameter_recovery(campaign, 3, KAPPA, seed=2)
    result = recovery.recovery_summary(runs, 1.19, -1.20)
    summary = result.summary()
    assert str(result) == str(summary) and result._repr_html_() == summary._repr_html_()
    out = json.loads(result.to_json())
    assert out == result.as_dict()
    assert f"alpha = {out['alpha_ref']:.4g}, beta = {out['beta_ref']:.4g}" in summary.title
    frame = summary.to_frame()
    assert set(frame.index) == set(out["methods"]) == set(fitting.METHODS)
    fmt = summary.tables[0].formats
    for method, values in out["methods"].items():
        assert list(values) == list(frame.columns)
        for column, value in values.items():
            assert frame.loc[method, column] == pytest.approx(value, rel=0, abs=0), column
        assert_row_everywhere(summary, method, [
            results.format_value(values[c], fmt[c]) for c in frame.columns])


def test_squeal_fit():
    days = synthetic.simulate_days(seed=6, n_days=400)
    fit = fitting.fit_squeal_model(days, KAPPA, method="bins")
    summary = fit.summary()
    assert str(fit) == str(summary) and fit._repr_html_() == summary._repr_html_()
    out = json.loads(fit.to_json())
    assert out == json.loads(json.dumps(fit.as_dict()))
    frame = summary.to_frame()
    assert list(frame.index) == ["alpha", "beta"]
    for name in ("alpha", "beta"):
        row = [out[name], out[f"{name}_se"], *out[f"{name}_ci"]]
        assert list(frame.loc[name]) == row, name
        assert_row_everywhere(summary, name, [results.format_value(v, ".4f") for v in row])
    assert_fields_agree(fit, fitting.FIT_SUMMARY_FIELDS, out.__getitem__, table=1)


def test_day_table(tmp_path):
    passes = tmp_path / "passes.csv"
    stamps = [f"2019-04-{d:02d}T{h:02d}:00:00+09:30" for d in range(8, 12) for h in (8, 16)]
    passes.write_text("timestamp,speed_kmh,squeal\n" + "".join(
        f"{s},{20 + 3 * i},{i % 2}\n" for i, s in enumerate(stamps)) + "bad,1,0\n")
    weather = tmp_path / "weather.csv"
    weather.write_text("date,rh_percent\n2019-04-08,40\n2019-04-09,55\n2019-04-10,70\n"
                       "2019-04-12,\n2019-04-13,x\n")
    table = daytable.load_days(passes, weather, tz="Australia/Adelaide", lenient=True)
    out = json.loads(table.to_json())
    assert out == table.as_dict()
    assert_fields_agree(table, daytable.DAY_TABLE_FIELDS, out.__getitem__)


# --- Every Reported subclass: no key of as_dict() that its declaration does not name ---------

def reported_classes() -> list[type]:
    """Every subclass of :class:`squeal.results.Reported` in the package (all its modules
    imported, the console entry point aside)."""
    import importlib
    import pkgutil

    import squeal

    for module in pkgutil.walk_packages(squeal.__path__, "squeal."):
        if not module.name.endswith("__main__"):
            importlib.import_module(module.name)
    found, todo = [], [results.Reported]
    while todo:
        for sub in todo.pop().__subclasses__():
            if sub.__module__.startswith("squeal.") and sub not in found:
                found.append(sub)
            todo.append(sub)
    return found


def _leaves(value) -> list:
    """The single values of a (nested) JSON value."""
    if isinstance(value, dict):
        value = list(value.values())
    if isinstance(value, list):
        return [leaf for v in value for leaf in _leaves(v)]
    return [value]


def assert_declared(result) -> None:
    """``as_dict()`` holds only the keys ``FIELDS`` and ``PARTS`` declare, every field's key
    among them; each field's value is ``Field.value`` of the result, and its formatted text is
    in the text report and the HTML; a part is a table, list, object, flag or null, never a
    single number or text (that is a field)."""
    out = json.loads(result.to_json())
    cls = type(result)
    undeclared = [k for k in out if k not in cls.json_keys()]
    assert not undeclared, f"{cls.__name__}: as_dict() keys not declared: {undeclared}"
    text, page = str(result.summary()), result._repr_html_()
    for f in cls.FIELDS:
        assert f.key in out, f"{cls.__name__}: field {f.key} not in as_dict()"
        assert out[f.key] == json.loads(results.to_json({"v": f.value(result)}))["v"], f.key
        # an interval or a per-site dict may be shown one value to a cell
        for v in _leaves(out[f.key]):
            if v is not None:
                shown = results.format_value(v, f.fmt)
                assert shown in text and html.escape(shown) in page, (cls.__name__, f.key, shown)
    for key in cls.PARTS:
        value = out.get(key)
        assert value is None or isinstance(value, (bool, list, dict)), (cls.__name__, key)


@pytest.fixture(scope="module")
def small_network(tmp_path_factory):
    from squeal.io import engines
    from squeal.studies import network

    root = tmp_path_factory.mktemp("net") / "N"
    network.simulate_network(root, n_sites=2, seed=5, n_days=100)
    return engines.load_network_days(root / "passes", [root / "weather.csv"],
                                     root / "sites.csv", engine="pandas")


def _speed_check(request):
    rng = np.random.default_rng(3)
    v, h = rng.normal(37.2, 14.3, 20_000), rng.uniform(10, 100, 20_000)
    squeal = v < models.threshold_speed_kmh(models.friction_from_humidity(h),
                                            AT_PAPER) + rng.normal(0, 2, v.size)
    return speedthreshold.check_speed_threshold(v, squeal, h, 1.19, -1.20, 14.3)


def _pass_fit(request):
    from squeal.stats import passfit

    design = synthetic.CampaignDesign(speed_per="train")
    c = synthetic.simulate_campaign(seed=8, n_days=200, design=design, progress=False)
    day = speedthreshold.local_day_of_timestamps(c.passes["timestamp"])
    truth = {**c.truth, "targets": recovery.closed_form_targets(design, 200)}
    return passfit.fit_passes(c.passes["speed_kmh"].to_numpy(), c.passes["squeal"].to_numpy(),
                              day, speedthreshold.rh_of_each_pass(day, c.weather),
                              c.passes["train_id"].to_numpy(), interval="month", truth=truth)


def test_pass_fit(request):
    from squeal.stats import passfit

    fit = _pass_fit(request)
    out = json.loads(fit.to_json())
    assert list(out) == list(passfit.PassFit.json_keys())
    table = fit.summary().tables[1].frame
    assert list(table.index) == [f.heading for f in passfit.PASS_FIT_SUMMARY_FIELDS]
    for i, f in enumerate(passfit.PASS_FIT_SUMMARY_FIELDS):
        value = out[f.key]
        assert table["value"].iloc[i] == results.format_value(value, f.fmt), f.key
        assert value is not None or f.key in ("persistence_c", "persistence_phi"), f.key
    frame = fit.summary().to_frame()
    pd.testing.assert_frame_equal(frame, fit.to_frame())
    assert frame.loc["beta", "estimate"] == out["beta"]
    assert frame.loc["beta", "target"] == out["target"]["beta"]
    assert out["synthetic_input"] and out["truth"]["speed_per"] == "train"


def _rail_humidity(request):
    from squeal.studies import synthetic_station

    tmp = request.getfixturevalue("tmp_path")
    daily = pd.DataFrame({"date": pd.date_range("2019-03-30", periods=6, freq="D"),
                          "rh_percent": np.linspace(55.0, 95.0, 6)})
    station = synthetic_station.write_half_hourly_file(tmp / "HM01X_Data_099999_synthetic.txt",
                                                       daily, "Australia/Adelaide", seed=1)
    fit = SimpleNamespace(probability=lambda rh: fitting.squeal_probability_fitted(
        rh, 1.19, -1.20, KAPPA, 0.60, -0.0022))
    return railhumidity.rail_humidity_study(
        station, "Australia/Adelaide", railtemperature.RailTemperatureAssumption(15.0, 2.0), fit)


def _simultaneous_coverage(request):
    from squeal.studies import simultaneous_coverage

    rows = [{"seed": k, "site": site, "method": "mle", "target_alpha": 1.2, "target_beta": -1.2,
             "alpha": 1.2, "beta": -1.2 + 0.1 * k, "alpha_se": 0.05, "beta_se": 0.1,
             "alpha_covers": True, "beta_covers": k != 2, "joint_covers": k != 2, "error": ""}
            for k in range(3) for site in ("S01", "S02")]
    pooled = pd.DataFrame({"seed": range(3), "method": "mle", "beta_covers": True})
    return simultaneous_coverage.simultaneous_coverage_summary(pd.DataFrame(rows), pooled)


def _network_fit(request):
    from squeal.analysis import network_analysis

    return network_analysis.analyse_network(request.getfixturevalue("small_network"),
                                            processes=1)


#: One small result of every Reported subclass, by class name: a new subclass fails
#: test_every_reported_class_is_checked until it has one here.
BUILDERS = {
    "SquealFit": lambda r: fitting.fit_squeal_model(synthetic.simulate_days(seed=6, n_days=200),
                                                    KAPPA, method="mle"),
    "Comparison": lambda r: rivals.compare_rivals(synthetic.simulate_days(seed=5, n_days=200),
                                                  KAPPA, names=("complex", "constant")),
    "SpeedThresholdCheck": _speed_check,
    "PassFit": _pass_fit,
    "RailHumidityStudy": _rail_humidity,
    "RecoverySummary": lambda r: recovery.recovery_summary(recovery.parameter_recovery(
        lambda seed: synthetic.simulate_days(seed=seed, n_days=120), 2, KAPPA, seed=2),
        1.19, -1.20),
    "NetworkDays": lambda r: r.getfixturevalue("small_network"),
    "NetworkFit": _network_fit,
    "PooledFit": lambda r: _network_fit(r).pooled,
    "SiteFit": lambda r: next(iter(_network_fit(r).site_fits.values())),
    "SimultaneousCoverage": _simultaneous_coverage,
    "DayTable": lambda r: next(iter(r.getfixturevalue("small_network").sites.values())),
}


def test_every_reported_class_is_checked():
    assert sorted(c.__name__ for c in reported_classes()) == sorted(BUILDERS)


@pytest.mark.parametrize("name", sorted(BUILDERS))
def test_as_dict_holds_only_declared_keys(name, request):
    result = BUILDERS[name](request)
    assert type(result).__name__ == name
    assert_declared(result)


def test_an_undeclared_key_is_caught():
    """The check above fails for a result whose JSON has a key its declaration lacks, or whose
    field the report does not show."""
    class Extra(results.Reported):
        FIELDS = (results.Field("n_days", "days", "d"),)
        n_days = 12

        def as_dict(self):
            return {"n_days": self.n_days, "n_hidden": 3}

        def summary(self):
            return results.Summary("t", [results.field_table(self, self.FIELDS)])

    with pytest.raises(AssertionError, match="n_hidden"):
        assert_declared(Extra())
    Extra.PARTS = ("n_hidden",)
    with pytest.raises(AssertionError, match="n_hidden"):  # a number is a field, not a part
        assert_declared(Extra())

    class Hidden(Extra):
        FIELDS = (*Extra.FIELDS, results.Field("n_hidden", "hidden", "d"))

        def summary(self):
            return results.Summary("t", [results.field_table(self, Extra.FIELDS)])

    Hidden.n_hidden = 31
    with pytest.raises(AssertionError, match="n_hidden"):
        assert_declared(Hidden())
