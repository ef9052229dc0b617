"""The chapter "The paper at a glance", as the book executes it; its glued numbers checked."""

from __future__ import annotations

import math

import pytest
from chapter_runner import run_chapter

from squeal import models


@pytest.mark.chapter
def test_at_a_glance_chapter():
    glued = run_chapter("at-a-glance")
    kappa = models.speed_ratio_kappa(37.2, 14.3)
    assert math.isclose(glued["kappa"], kappa, rel_tol=1e-12)
    assert round(glued["kappa"], 2) == glued["kappa_paper"] == 1.84
    assert math.isclose(glued["p_dry"], models.squeal_probability_vs_humidity(0.0), rel_tol=1e-12)
    assert math.isclose(glued["p_humid"], models.squeal_probability_vs_humidity(100.0),
                        rel_tol=1e-12)
    assert glued["p_humid"] > glued["p_dry"]
    assert math.isclose(glued["mu_dry"], 0.6) and math.isclose(glued["mu_humid"], 0.38)
    assert "Figure" in glued["fig_at_a_glance"]
    # eq (16) is shown as printed; the prose quotes its right side from the paper's table
    assert (glued["alpha_paper"], glued["beta_paper"]) == (1.19, -1.20)


@pytest.mark.chapter
def test_at_a_glance_parameters_can_be_overridden():
    glued = run_chapter("at-a-glance", {"mean_speed_kmh": 50.0, "sd_speed_kmh": 10.0})
    assert math.isclose(glued["kappa"], 50.0 / (10.0 * math.sqrt(2.0)))
    assert math.isclose(
        glued["p_dry"],
        models.squeal_probability_vs_humidity(
            0.0, models.PAPER_MODEL.replace(mean_speed_kmh=50.0, sd_speed_kmh=10.0)),
    )
