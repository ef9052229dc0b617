"""What R^2 synthetic campaigns give (squeal.studies.r2study)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest

from squeal import models
from squeal.studies import r2study, synthetic

DESIGN = synthetic.CampaignDesign(speed_per="axle")
TRAIN = synthetic.CampaignDesign(speed_per="train")
KAPPA = float(models.speed_ratio_kappa(37.2, 14.3))


def test_r2_falls_as_the_friction_scatter_grows():
    table = r2study.r2_scatter_sensitivity(DESIGN, [1, 8], n_campaigns=4, n_days=365,
                                           kappa=KAPPA, seed=50, reference=0.87)
    assert list(table.columns) == ["value", "median", "p05", "p95", "share_at_least", "scale"]
    assert table["median"].iloc[1] < table["median"].iloc[0]
    assert np.all(table["p05"] <= table["median"]) and np.all(table["median"] <= table["p95"])
    assert np.all((0 <= table["share_at_least"]) & (table["share_at_least"] <= 1))


def test_scale_where_median_falls_to():
    table = pd.DataFrame({"scale": [1.0, 2.0, 4.0], "median": [0.95, 0.9, 0.5]})
    assert r2study.scale_where_median_falls_to(table, 0.7) == pytest.approx(3.0)
    assert r2study.scale_where_median_falls_to(table, 0.2) is None


@pytest.mark.parametrize("trains", [3, 11, 22, 60])
def test_trains_per_day_carry_the_same_axle_passes(trains):
    d = r2study.trains_per_day_design(DESIGN, trains)
    assert d.freight_trains_per_day == pytest.approx(trains, rel=0.15)
    axles = (d.freight_trains_per_day * d.mean_axles_per_freight_train
             + d.passenger_trains_per_week / 7 * d.axles_per_passenger_train)
    assert axles == pytest.approx(DESIGN.axle_passes_per_day)
    assert d.wagons_per_train[1] == 2 * d.wagons_per_train[0]


def test_fewer_longer_trains_scatter_the_bins_more():
    """With the same axle passes in fewer trains, each day's count rests on fewer speeds."""
    few = r2study.trains_per_day_design(TRAIN, 4)
    many = r2study.trains_per_day_design(TRAIN, 60)
    table = r2study.r2_sensitivity((few, many, DESIGN), (4.0, 60.0, np.inf), 12, 365, KAPPA,
                                   seed=3)
    medians = table["median"].to_numpy()
    assert medians[0] < medians[1] < medians[2]


def test_the_same_seeds_for_each_design():
    a = r2study.r2_of_campaigns(TRAIN, 3, 200, KAPPA, seed=9)
    b = r2study.r2_of_campaigns(dataclasses.replace(TRAIN), 3, 200, KAPPA, seed=9)
    assert np.array_equal(a, b) and r2study.share_at_least(a, 2.0) == 0.0
