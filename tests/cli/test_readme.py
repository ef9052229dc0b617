"""What README.md says about ``squeal fit``, checked against ``squeal fit`` itself: the JSON keys
it lists are the keys a run prints, and the MLE's independent-days standard errors are the
quasi-binomial ones it describes (statsmodels' binomial GLM, Pearson-scaled)."""

from __future__ import annotations

import json
import re

import numpy as np
import pandas as pd
import pytest
import statsmodels.api as sm
from cli_runner import simulate_campaign, squeal

from squeal.paths import ROOT

README = ROOT / "README.md"
TZ = "Australia/Adelaide"


def readme_section(title: str) -> str:
    """The text of the README's ``## title`` section."""
    text = README.read_text(encoding="utf-8")
    start = text.index(f"## {title}\n")
    end = text.find("\n## ", start + 1)
    return text[start:end if end > 0 else None]


def listed_json_keys() -> set[str]:
    """The names in backticks from "`--json` prints one object" to the end of its paragraph."""
    section = readme_section("What `squeal fit` reports")
    paragraph = section[section.index("`--json` prints one object"):].split("\n\n")[0]
    return {name for name in re.findall(r"`([^`]+)`", paragraph)
            if re.fullmatch(r"[a-z_][a-z0-9_]*", name)}


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    return simulate_campaign(tmp_path_factory.mktemp("readme"), seed=4, years=1)


def fit_json(campaign, *options) -> dict:
    status, out, err = squeal("fit", "--passes", campaign / "passes.parquet", "--weather",
                              campaign / "weather.csv", "--tz", TZ, "--json", *options)
    assert status == 0, err
    return json.loads(out)


def nested_keys(out: dict) -> set[str]:
    keys = set()
    for value in out.values():
        if isinstance(value, dict):
            keys |= set(value)
        elif isinstance(value, list) and value and isinstance(value[0], dict):
            keys |= set(value[0])
    return keys


def test_the_readme_lists_every_json_key_of_squeal_fit(campaign):
    listed = listed_json_keys()
    assert {"n_passes_fitted", "log_likelihood", "aic", "bins"} <= listed
    for method in ("bins", "mle"):
        out = fit_json(campaign, "--method", method, "--holdout-from", "2017-09-01")
        assert set(out) - listed == set(), "keys squeal fit prints but the README omits"
        assert listed - set(out) - nested_keys(out) == set(), "keys the README lists in vain"


def test_mle_independent_days_errors_are_quasi_binomial_as_the_readme_says(campaign):
    assert "quasi-binomial" in readme_section("What `squeal fit` reports")
    out = fit_json(campaign, "--method", "mle", "--interval", "days")
    status, _, err = squeal("days", "--passes", campaign / "passes.parquet", "--weather",
                            campaign / "weather.csv", "--tz", TZ, "--out",
                            campaign / "days.csv")
    assert status == 0, err
    days = pd.read_csv(campaign / "days.csv")
    mu = out["mu_intercept"] + out["mu_slope_per_rh_percent"] * days["rh_percent"]
    x = np.sqrt(2.0) * np.column_stack([np.ones(len(days)), mu])
    glm = sm.GLM(days["n_squeal"] / days["n_passes"], x, var_weights=days["n_passes"],
                 offset=np.full(len(days), -np.sqrt(2.0) * out["kappa"]),
                 family=sm.families.Binomial(sm.families.links.Probit()))
    binomial, quasi = glm.fit(), glm.fit(scale="X2")
    assert [out["alpha"], out["beta"]] == pytest.approx(list(quasi.params), rel=1e-8)
    assert out["dispersion"] == pytest.approx(quasi.scale, rel=1e-6)
    assert [out["alpha_se"], out["beta_se"]] == pytest.approx(list(quasi.bse), rel=1e-6)
    # the binomial errors scaled by the square root of the Pearson dispersion
    np.testing.assert_allclose(quasi.bse, binomial.bse * np.sqrt(quasi.scale), rtol=1e-6)
    assert out["dispersion"] > 1.2  # so the distinction matters on the stand-in
