"""The preconditions of every fit of eq (16) (:mod:`squeal.stats.identifiability`), each tested
on both sides of its threshold, and the unidentifiable tables that used to print results."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from squeal.errors import SquealError
from squeal.stats import fitting, identifiability, rivals, speedthreshold

KAPPA = 1.8395


def table(n_squeal, rh, n_passes=1000) -> pd.DataFrame:
    n_squeal = list(n_squeal)
    return pd.DataFrame({"date": pd.date_range("2019-01-01", periods=len(n_squeal)),
                         "n_passes": n_passes, "n_squeal": n_squeal,
                         "rh_percent": list(rh)})


# Three bins of two days each (15-16, 45-46, 85-86 %RH), squeal rising with humidity.
RH = [15, 16, 45, 46, 85, 86]


def squeal_counts(total: int) -> list[int]:
    """``total`` squeal events over the six days, more on the humid ones, every day some."""
    weights = np.array([1, 1, 2, 2, 4, 4], float)
    counts = np.maximum(1, np.floor(total * weights / weights.sum())).astype(int)
    counts[-1] += total - counts.sum()
    return counts.tolist()


@pytest.mark.parametrize("method", fitting.METHODS)
def test_ten_squeal_events_fit_and_nine_do_not(method):
    assert identifiability.min_events() == 10
    fit = fitting.fit_squeal_model(table(squeal_counts(10), RH), KAPPA, method=method)
    assert fit.n_squeal == 10
    with pytest.raises(SquealError, match=r"only 9 of the 6,000 passes squealed: fitting alpha "
                                          r"and beta needs at least 10 squealing and 10 quiet"):
        fitting.fit_squeal_model(table(squeal_counts(9), RH), KAPPA, method=method)


@pytest.mark.parametrize("method", fitting.METHODS)
def test_ten_quiet_passes_fit_and_nine_do_not(method):
    quiet = [100 - q for q in squeal_counts(10)[::-1]]  # 10 quiet passes of 600
    fitting.fit_squeal_model(table(quiet, RH, n_passes=100), KAPPA, method=method)
    with pytest.raises(SquealError, match="only 9 of the 600 passes were quiet"):
        fitting.fit_squeal_model(table([100 - q for q in squeal_counts(9)[::-1]], RH,
                                       n_passes=100), KAPPA, method=method)


@pytest.mark.parametrize("method", fitting.METHODS)
def test_three_bins_fit_and_two_do_not(method):
    counts = [20, 22, 30, 33, 50, 52]
    fitting.fit_squeal_model(table(counts, RH), KAPPA, method=method)
    with pytest.raises(SquealError, match=r"only 2 humidity bin\(s\) \(10 %RH wide\) with at "
                                          r"least 2 days; fitting needs 3"):
        fitting.fit_squeal_model(table(counts, [15, 16, 45, 46, 85, 95]), KAPPA, method=method)


@pytest.mark.parametrize("method", fitting.METHODS)
def test_two_bins_with_squeal_fit_and_one_does_not(method):
    fitting.fit_squeal_model(table([0, 0, 5, 6, 20, 22], RH), KAPPA, method=method)
    with pytest.raises(SquealError, match=r"only 1 humidity bin\(s\) \(10 %RH wide\) with both "
                                          r"squealing and quiet passes; fitting needs 2"):
        fitting.fit_squeal_model(table([0, 0, 0, 0, 20, 22], RH), KAPPA, method=method)


def squeal_above_90_only() -> pd.DataFrame:
    """Ten days above 90 %RH with 3 of 40 passes squealing, 50 drier days without squeal: on
    main before the check, the bins fit gave alpha 79.7, beta -199.8, standard errors 0."""
    rng = np.random.default_rng(3)
    rh = np.r_[rng.uniform(20, 89, 50), rng.uniform(91, 99, 10)]
    return table(np.where(rh > 90, 3, 0), rh, n_passes=40)


@pytest.mark.parametrize("method", fitting.METHODS)
def test_squeal_in_one_humid_bin_only_is_refused_not_fitted(method):
    with pytest.raises(SquealError, match="not identified"):
        fitting.fit_squeal_model(squeal_above_90_only(), KAPPA, method=method)


def test_one_squeal_in_twelve_thousand_passes_is_refused():
    days = table([0] * 299 + [1], np.linspace(20, 95, 300), n_passes=40)
    assert days["n_passes"].sum() == 12_000
    for fit in (lambda: fitting.fit_squeal_model(days, KAPPA),
                lambda: fitting.fit_squeal_model(days, KAPPA, method="mle"),
                lambda: rivals.compare_rivals(days, KAPPA)):
        with pytest.raises(SquealError, match="only 1 of the 12,000 passes squealed"):
            fit()


@pytest.mark.parametrize("width, advice", [(99.0, "--bin-width 25 would give enough"),
                                           (50.0, "--bin-width 25 would give enough"),
                                           (10.0, "more days, over a wider range of humidity")])
def test_the_advice_names_a_width_that_works_or_asks_for_more_data(width, advice):
    # Days spread over 20-80 %RH: bins of 25 % give three, bins of 50 or 99 % fewer.
    days = table([5, 6, 9, 10, 14, 15, 20, 21], [20, 24, 40, 45, 55, 60, 75, 80])
    if width == 10.0:
        days = table([5, 6, 20, 21], [20, 21, 80, 81])  # two humidities: no width helps
    with pytest.raises(SquealError) as err:
        fitting.fit_squeal_model(days, KAPPA, bin_width_percent=width)
    message = str(err.value)
    assert advice in message and "wider --bin-width" not in message
    if "would give" in message:  # and the width it names does give a fit
        fitting.fit_squeal_model(days, KAPPA, bin_width_percent=25.0)


def test_rivals_are_checked_before_any_estimate(recwarn):
    # Every day at one humidity: refused before statsmodels' GLM (which warned of a
    # rank-deficient design matrix), so no library warning is raised at all.
    days = table([5, 6, 7, 8, 9, 10], [50] * 6)
    with pytest.raises(SquealError, match="same relative humidity"):
        rivals.compare_rivals(days, KAPPA)
    assert not [w for w in recwarn if "statsmodels" in str(w.category.__module__)]


def test_the_speed_check_needs_twenty_events_for_its_two_predictors():
    rng = np.random.default_rng(0)
    speed = rng.uniform(20, 60, 2000)
    rh = rng.uniform(20, 90, 2000)
    for n_squeal, ok in ((20, True), (19, False)):
        squeal = np.zeros(2000, bool)
        squeal[np.argsort(speed)[:n_squeal]] = True  # the slowest squeal
        args = (speed, squeal, rh, 1.19, -1.20, float(speed.std(ddof=1)))
        if ok:
            assert speedthreshold.check_speed_threshold(*args).n_squeal == 20
        else:
            with pytest.raises(SquealError, match="only 19 of the 2,000 passes squealed"):
                speedthreshold.check_speed_threshold(*args)


def test_an_interval_of_zero_width_is_reported_as_none():
    # Noise-free bins: the point estimate is exact, the bin means have no scatter.
    assert fitting.normal_interval(1.0, 0.0, 1.96) is None
    assert fitting.normal_interval(1.0, 0.04, 1.96) == pytest.approx((1.0 - 0.392, 1.0 + 0.392))
