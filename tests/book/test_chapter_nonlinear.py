"""The chapter "The nonlinear wheel mode", as the book executes it; its glued numbers checked
against the library."""

from __future__ import annotations

import math

import pytest
from chapter_runner import chapter_parameters, run_chapter

from squeal import models
from squeal.physics import dynamics, nonlinear

# A smaller scan than the book uses, and a different humidity, so the test also shows
# that the parameters cell drives the results.
BOOK = chapter_parameters("nonlinear")


@pytest.fixture(scope="module")
def glued():
    return run_chapter("nonlinear")


@pytest.fixture(scope="module")
def library():
    mode = dynamics.WheelMode.from_frequency(1000.0, 1e-3, 50.0, 1.0)
    mu = float(models.friction_from_humidity(BOOK["rh_percent"]))
    point = dynamics.OperatingPoint(100e3, 1e-3 * BOOK["angle_of_attack_mrad"],
                                    37.2 / 3.6, mu)
    return mode, point


@pytest.mark.chapter
def test_simulation_agrees_with_linear_theory(glued):
    # growth rates within 5 % of eq (5), the simulated boundary within 2 % of S = 0, as the
    # chapter reports them
    assert glued["growth_sim"] == pytest.approx(glued["growth_nominal"], rel=0.05)
    assert glued["growth_sim_stable"] == pytest.approx(glued["growth_stable"], rel=0.05)
    assert glued["growth_sim"] > 0 > glued["growth_sim_stable"]
    assert glued["boundary_mu_sim"] == pytest.approx(glued["boundary_mu"], rel=0.02)
    assert glued["boundary_aoa_sim_mrad"] == pytest.approx(glued["boundary_aoa_mrad"], rel=0.02)
    assert glued["scan_max_err_percent"] < 5.0
    assert glued["n_scan"] == BOOK["n_scan"]


@pytest.mark.chapter
def test_limit_cycle_numbers(glued, library):
    mode, point = library
    cycle = nonlinear.limit_cycle(mode, point, 0.12)
    assert glued["lc_amplitude_um"] == pytest.approx(1e6 * cycle.displacement_amplitude_m,
                                                     rel=1e-9)
    assert glued["lc_slip_amplitude"] == pytest.approx(cycle.slip_velocity_amplitude_m_s,
                                                       rel=1e-9)
    assert glued["lc_frequency_hz"] == pytest.approx(cycle.frequency_hz, rel=1e-9)
    assert math.isclose(glued["lc_frequency_hz"], 1000.0, rel_tol=0.01)
    assert glued["lc_creep_min_mrad"] < glued["saturation_creep_mrad"]
    # the prose says the cycle is partial adhesion, never full stick: creepage stays positive
    assert 0 < glued["lc_creep_min_mrad"] and glued["lc_slip_over_nominal"] < 1
    assert glued["lc_n_final"] == cycle.n_final_periods
    assert glued["simulation_rtol"] == nonlinear.SIMULATION_RTOL


@pytest.mark.chapter
def test_finite_kicks_supercritical_at_saturation_subcritical_at_low_friction(glued, library):
    mode, point = library
    # saturation boundary: no finite kick grows where S > 0; large kicks decay where S < 0
    assert glued["kick_n_stable_finite"] == 20 and glued["kick_n_runs"] == 48
    assert glued["kick_n_stable_growing"] == 0 and glued["kick_max_rate_stable"] < 0
    assert glued["kick_n_unstable_decaying_large"] == glued["kick_n_unstable_large"] > 0
    assert glued["hb_rise_phrase"] == "rises steadily with amplitude"
    assert glued["hb_stable_s"] > 0 and glued["hb_stable_at_full_kick"] > glued["hb_stable_s"]
    # the limit cycle's amplitude grows like the square root of the distance to the boundary
    assert glued["hb_amplitude_ratio"] == pytest.approx(glued["hb_sqrt_ratio"], rel=0.05)
    boundary = dynamics.linear_stability_boundary(mode, point, "creep", (0.002, 0.015))
    at = point.replace(creep=boundary * 1.01)
    amplitude = nonlinear.harmonic_balance_limit_cycle_amplitude_m_s(mode, at)
    assert glued["hb_amplitude_large"] == pytest.approx(
        amplitude / (at.speed_m_s * at.creep), rel=1e-9)
    # low-friction boundary: finite kicks grow while S > 0 (subcritical), in a narrow band
    assert glued["low_s"] > 0 and glued["low_rate_small_kick"] < 0
    assert glued["low_n_growing"] >= 1 and glued["low_rate_large_kick"] > 0
    assert 0 < glued["low_s"] < glued["low_band"] < 0.01 * mode.modal_damping_n_s_per_m
    assert glued["low_mu"] < 0.05


@pytest.mark.chapter
def test_figures_are_glued(glued):
    for name in ("fig_time_histories", "fig_growth_check", "fig_finite_kicks"):
        assert "Figure" in glued[name], name
    # no E-notation in the prose: the tiny numbers are glued as powers of ten
    for name in ("simulation_rtol_text", "small_kick_text", "boundary_mu_err_text",
                 "lc_spread_text"):
        assert "e-" not in glued[name] and "10" in glued[name], name
