"""The creep-force law of squeal.physics.contact: shape, limits, and its analytic slope."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from squeal.physics import contact

creeps = st.floats(-0.06, 0.06, allow_nan=False)
mus = st.floats(0.1, 0.8)
loads = st.floats(40e3, 160e3)
speeds = st.floats(1.0, 30.0)


@settings(max_examples=300, deadline=None)
@given(xi=creeps, mu=mus, load=loads, speed=speeds)
def test_slope_matches_central_finite_difference(xi, mu, load, speed):
    h = 1e-9
    f_plus = contact.creep_force_ratio(xi + h, mu, load, speed)
    f_minus = contact.creep_force_ratio(xi - h, mu, load, speed)
    finite_difference = (f_plus - f_minus) / (2 * h)
    slope = contact.creep_force_ratio_slope(xi, mu, load, speed)
    # f' is continuous; f'' jumps only at xi = 0, so there the central difference is
    # accurate to O(h f'') ~ 1e-4 and elsewhere to O(h^2). The slope scale is C/(mu N) ~ 300.
    assert slope == pytest.approx(finite_difference, rel=1e-5, abs=1e-4)


def test_slope_matches_finite_difference_on_a_dense_grid_through_saturation():
    xi = np.linspace(1e-4, 0.05, 2001)
    h = 1e-8
    fd = (contact.creep_force_ratio(xi + h, 0.49, 100e3, 10.0)
          - contact.creep_force_ratio(xi - h, 0.49, 100e3, 10.0)) / (2 * h)
    np.testing.assert_allclose(contact.creep_force_ratio_slope(xi, 0.49, 100e3, 10.0), fd,
                               rtol=1e-5, atol=1e-4)


@given(xi=creeps, mu=mus, load=loads, speed=speeds)
def test_law_is_odd_and_bounded_by_friction(xi, mu, load, speed):
    f = contact.creep_force_ratio(xi, mu, load, speed)
    assert contact.creep_force_ratio(-xi, mu, load, speed) == pytest.approx(-f, abs=1e-15)
    assert abs(f) <= 1.0
    assert contact.creep_force_ratio_slope(-xi, mu, load, speed) == pytest.approx(
        contact.creep_force_ratio_slope(xi, mu, load, speed))


def test_initial_slope_is_kalkers_linear_coefficient():
    load, mu = 100e3, 0.5
    c = contact.lateral_creep_coefficient_n(load)
    assert float(contact.creep_force_ratio_slope(0.0, mu, load, 10.0)) == pytest.approx(
        c / (mu * load))
    # so for tiny creepage Q_y = C xi (Kalker's linear theory)
    xi = 1e-7
    assert float(contact.lateral_creep_force_n(xi, mu, load, 10.0)) == pytest.approx(
        c * xi, rel=1e-5)


def test_three_regions_rising_saturating_falling():
    load, mu, speed = 100e3, 0.49, 10.33
    sat = float(contact.saturation_creepage(mu, load))
    xi = np.linspace(1e-5, 4 * sat, 4000)
    slope = contact.creep_force_ratio_slope(xi, mu, load, speed)
    assert np.all(slope[xi < 0.5 * sat] > 0)          # a) rises
    assert np.all(slope[xi >= sat] < 0)               # c) falls in full sliding
    peak = xi[np.argmax(contact.creep_force_ratio(xi, mu, load, speed))]
    assert 0.5 * sat < peak <= sat                   # b) maximum just before full sliding
    # in full sliding the slope is V times the slope of Polach's friction ratio
    beyond = xi[xi > sat]
    np.testing.assert_allclose(
        contact.creep_force_ratio_slope(beyond, mu, load, speed),
        speed * contact.polach_friction_ratio_slope(speed * beyond))


def test_vermeulen_johnson_cubic_written_out():
    u = np.linspace(0.0, 3.0, 31)
    np.testing.assert_allclose(contact.saturation_ratio(u), u - u**2 / 3 + u**3 / 27)
    assert float(contact.saturation_ratio_slope(3.0)) == 0.0
    assert float(contact.saturation_ratio(10.0)) == 1.0


def test_polach_friction_limits():
    assert float(contact.polach_friction_ratio(0.0)) == 1.0
    assert float(contact.polach_friction_ratio(1e4)) == pytest.approx(contact.POLACH_A)
    w = np.linspace(0, 5, 50)
    assert np.all(np.diff(contact.polach_friction_ratio(w)) < 0)


def test_hertz_radius_scales_with_cube_root_of_load():
    a1, a8 = contact.hertz_contact_radius_m([1e4, 8e4])
    assert a8 / a1 == pytest.approx(2.0)
    # a few millimetres for a freight wheel load (sanity of units)
    assert 3e-3 < float(contact.hertz_contact_radius_m(100e3)) < 10e-3


def test_functions_broadcast():
    xi = np.linspace(0, 0.03, 7)[None, :]
    mu = np.array([0.3, 0.5, 0.7])[:, None]
    assert contact.creep_force_ratio(xi, mu, 100e3, 10.0).shape == (3, 7)
    assert contact.creep_force_ratio_slope(xi, mu, 100e3, 10.0).shape == (3, 7)
    coefficient = contact.lateral_creep_coefficient_n(100e3)
    explicit = contact.creep_force_ratio(0.01, 0.5, 100e3, 10.0, creep_coefficient_n=coefficient)
    default = contact.creep_force_ratio(0.01, 0.5, 100e3, 10.0)
    assert float(explicit) == pytest.approx(float(default))


@settings(max_examples=200, deadline=None)
@given(xi=creeps, mu=mus, load=loads, speed=speeds,
       coefficient=st.one_of(st.none(), st.floats(5e6, 2e7)))
def test_force_function_is_bit_for_bit_the_creep_force(xi, mu, load, speed, coefficient):
    """contact.lateral_creep_force_function (constants computed once) gives exactly
    lateral_creep_force_n, for a scalar creepage and for arrays of runs side by side."""
    force = contact.lateral_creep_force_function(mu, load, speed,
                                                 creep_coefficient_n=coefficient)
    expected = contact.lateral_creep_force_n(xi, mu, load, speed,
                                             creep_coefficient_n=coefficient)
    assert force(np.float64(xi)) == expected
    axis = np.array([-2 * xi, -xi, 0.0, xi, 3 * xi, 0.05])
    mus_ = mu * np.linspace(0.8, 1.2, 6)
    stacked = contact.lateral_creep_force_function(mus_, load, speed,
                                                   creep_coefficient_n=coefficient)
    np.testing.assert_array_equal(stacked(axis), contact.lateral_creep_force_n(
        axis, mus_, load, speed, creep_coefficient_n=coefficient))
