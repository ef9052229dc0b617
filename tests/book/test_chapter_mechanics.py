"""The chapter "The mechanics of squeal", as the book executes it; its glued numbers checked
against the library."""

from __future__ import annotations

import pytest
from chapter_runner import chapter_parameters, run_chapter

from squeal import models
from squeal.physics import contact, dynamics

# Smaller grids and scans than the book uses, and a different humidity, so the test also shows
# that the parameters cell drives the results.
BOOK = chapter_parameters("mechanics")


@pytest.fixture(scope="module")
def glued():
    return run_chapter("mechanics")


@pytest.fixture(scope="module")
def library():
    mode = dynamics.WheelMode.from_frequency(1000.0, 1e-3, 50.0, 1.0)
    mu = float(models.friction_from_humidity(BOOK["rh_percent"]))
    point = dynamics.OperatingPoint(100e3, 1e-3 * BOOK["angle_of_attack_mrad"],
                                    37.2 / 3.6, mu)
    return mode, point


@pytest.mark.chapter
def test_linear_theory_numbers(glued, library):
    mode, point = library
    s = float(dynamics.system_damping_at(mode, point))
    assert glued["tbl_mu"] == pytest.approx(point.mu)
    assert glued["s_nominal"] == pytest.approx(s, rel=1e-12)
    assert glued["growth_nominal"] == pytest.approx(-s / (2 * mode.modal_mass_kg), rel=1e-12)
    assert glued["s_nominal"] < 0 < glued["s_stable"]
    assert glued["saturation_creep_mrad"] == pytest.approx(
        1e3 * float(contact.saturation_creepage(point.mu, point.normal_load_n)))
    boundary = dynamics.linear_stability_boundary(mode, point, "mu", (0.3, 0.95))
    assert glued["boundary_mu"] == pytest.approx(boundary, rel=1e-9)
    assert float(dynamics.system_damping_at(mode, point, mu=glued["boundary_mu"])) == (
        pytest.approx(0.0, abs=1e-6))
    boundary_aoa = dynamics.linear_stability_boundary(mode, point, "creep", (0.002, 0.015))
    assert glued["boundary_aoa_mrad"] == pytest.approx(1e3 * boundary_aoa, rel=1e-9)
    # deep in full sliding a larger angle of attack weakens the instability (the prose says so)
    assert 0 < glued["growth_scan_last"] < glued["growth_scan_peak"]
    assert glued["n_scan"] == BOOK["n_scan"]


@pytest.mark.chapter
def test_speed_effect_direction(glued, library):
    mode, point = library
    # the friction boundary rises with speed: faster passes are less stable near saturation
    assert glued["boundary_mu_slow"] < glued["boundary_mu_fast"]
    assert glued["s_between_slow"] > 0 > glued["s_between_fast"]
    slope = dynamics.system_parameter_x_speed_slope(100e3, point.creep, point.speed_m_s,
                                                    glued["boundary_mu"])
    assert glued["xv_boundary_per_kmh"] == pytest.approx(slope / 3.6, rel=1e-9) and slope < 0
    assert glued["xv_example_per_kmh"] > 0  # full sliding: X rises with speed
    assert glued["s_example_max_over_speeds"] < 0  # every speed squeals at the example


@pytest.mark.chapter
def test_figures_are_glued(glued):
    for name in ("fig_traction_creepage", "fig_curving", "fig_creep_force_law",
                 "fig_stability_maps"):
        assert "Figure" in glued[name], name
