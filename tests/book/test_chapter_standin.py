"""The note on the synthetic stand-in, as the book executes it: the numbers it quotes are the
generator's own design, which takes the paper's values where the paper gives them."""

from __future__ import annotations

import pytest
from chapter_runner import run_chapter

from squeal.paper import paper_value
from squeal.studies import synthetic


@pytest.mark.chapter
def test_the_note_quotes_the_generators_design():
    glued = run_chapter("standin")
    design = synthetic.CampaignDesign()
    assert glued["design_axle_passes_per_day"] == paper_value("axle_passes_per_day")
    assert (glued["design_mean_speed_kmh"], glued["design_sd_speed_kmh"]) == (
        paper_value("mean_speed_kmh"), paper_value("sd_speed_kmh"))
    assert (glued["design_alpha"], glued["design_beta"]) == (paper_value("alpha"),
                                                             paper_value("beta"))
    assert glued["design_mu_slope"] == -paper_value("mu_slope_per_rh_percent")
    assert glued["design_contamination_ar1"] == design.contamination_ar1
    assert glued["design_tz"] == design.tz
    assert glued["scatter_sd"] == synthetic.truth_parameters(design)[
        "friction_scatter_sd_approx"]
