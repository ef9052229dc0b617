"""The modal system of eqs (1)-(5): eigenvalues, the S < 0 criterion, and the nonlinear check."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from squeal.physics import contact, dynamics, nonlinear

MODE = dynamics.NOMINAL_MODE
POINT = dynamics.NOMINAL_POINT


def test_system_parameter_x_is_n_fprime_over_v_and_broadcasts():
    load = np.array([80e3, 100e3, 120e3])[:, None]
    creep = np.linspace(0.002, 0.03, 5)[None, :]
    x = dynamics.system_parameter_x(load, creep, 10.0, 0.49)
    assert x.shape == (3, 5)
    expected = load * contact.creep_force_ratio_slope(creep, 0.49, load, 10.0) / 10.0
    np.testing.assert_allclose(x, expected)


def test_system_damping_is_eq_5():
    s = float(dynamics.system_damping_at(MODE, POINT))
    slope = float(contact.creep_force_ratio_slope(POINT.creep, POINT.mu, POINT.normal_load_n,
                                                  POINT.speed_m_s))
    p = MODE.participation_factor
    expected = (MODE.modal_damping_n_s_per_m
                + POINT.mu * POINT.normal_load_n * slope * p**2 / POINT.speed_m_s)
    assert s == pytest.approx(expected)
    assert s < 0  # the nominal point is in full sliding: it squeals


def test_wheel_mode_round_trip():
    mode = dynamics.WheelMode.from_frequency(1234.0, 2e-3, 31.0, participation_factor=0.7)
    assert mode.natural_frequency_hz == pytest.approx(1234.0)
    assert mode.damping_ratio == pytest.approx(2e-3)
    assert mode.participation_factor == 0.7


@settings(max_examples=300, deadline=None)
@given(
    # subnormal S would underflow to a zero real part in -S/(2m)
    s_damp=st.floats(-1e6, 1e6, allow_nan=False, allow_subnormal=False),
    mass=st.floats(1.0, 500.0),
    frequency=st.floats(100.0, 10_000.0),
)
def test_negative_system_damping_exactly_when_an_eigenvalue_has_positive_real_part(
        s_damp, mass, frequency):
    mode = dynamics.WheelMode.from_frequency(frequency, 0.0, mass)
    roots = dynamics.eigenvalues_per_s(mode, s_damp)
    # the roots solve m s^2 + S s + k = 0
    residual = mass * roots**2 + s_damp * roots + mode.modal_stiffness_n_per_m
    assert np.all(np.abs(residual) <= 1e-9 * mode.modal_stiffness_n_per_m)
    unstable = bool(np.any(roots.real > 0))
    assert unstable == (s_damp < 0)


def test_criterion_holds_over_a_stability_map():
    creep = np.linspace(0.0005, 0.03, 60)[None, :]
    mu = np.linspace(0.05, 0.8, 50)[:, None]
    s = dynamics.system_damping_at(MODE, POINT, creep=creep, mu=mu)
    growth = dynamics.growth_rate_per_s(MODE, s)
    assert np.any(s < 0) and np.any(s > 0)
    np.testing.assert_array_equal(growth > 0, s < 0)


def test_underdamped_growth_rate_is_minus_s_over_2m_and_frequency_shifts_little():
    s = float(dynamics.system_damping_at(MODE, POINT))
    assert float(dynamics.growth_rate_per_s(MODE, s)) == pytest.approx(
        float(dynamics.linear_growth_rate_per_s(MODE, s)))
    assert float(dynamics.damped_frequency_hz(MODE, s)) == pytest.approx(1000.0, rel=1e-3)


@pytest.mark.parametrize("creep", [0.015, 0.010])  # growing (S < 0) and decaying (S > 0)
def test_simulated_small_amplitude_growth_rate_matches_linear_theory(creep):
    point = POINT.replace(creep=creep)
    s = float(dynamics.system_damping_at(MODE, point))
    linear = float(dynamics.linear_growth_rate_per_s(MODE, s))
    simulated = nonlinear.simulated_growth_rate_per_s(MODE, point)
    assert np.sign(simulated) == np.sign(linear) == (1 if creep == 0.015 else -1)
    assert simulated == pytest.approx(linear, rel=0.05)


def test_simulated_boundary_in_mu_agrees_with_s_equals_zero():
    bracket = (0.6, 0.8)
    linear = dynamics.linear_stability_boundary(MODE, POINT, "mu", bracket)
    simulated = nonlinear.simulated_stability_boundary(MODE, POINT, "mu", bracket)
    assert simulated == pytest.approx(linear, rel=0.02)
    assert float(dynamics.system_damping_at(MODE, POINT, mu=linear)) == pytest.approx(
        0.0, abs=1e-6)


def test_simulated_boundary_in_angle_of_attack_agrees_with_s_equals_zero():
    bracket = (0.009, 0.013)
    linear = dynamics.linear_stability_boundary(MODE, POINT, "creep", bracket)
    simulated = nonlinear.simulated_stability_boundary(MODE, POINT, "creep", bracket)
    assert simulated == pytest.approx(linear, rel=0.02)


def test_limit_cycle_where_s_negative():
    cycle = nonlinear.limit_cycle(MODE, POINT, duration_s=0.12)
    assert cycle.peak_spread < 1e-3                       # steady
    assert cycle.frequency_hz == pytest.approx(MODE.natural_frequency_hz, rel=0.01)
    assert cycle.displacement_amplitude_m > 0
    # the slip swings far enough to re-enter partial slip (stick) on every cycle
    creep = cycle.response.instantaneous_creep
    sat = float(contact.saturation_creepage(POINT.mu, POINT.normal_load_n))
    assert creep.min() < sat < POINT.creep < creep.max()
    # amplitude consistent: velocity amplitude ~ omega x displacement amplitude
    omega = 2 * np.pi * cycle.frequency_hz
    assert cycle.slip_velocity_amplitude_m_s == pytest.approx(
        omega * cycle.displacement_amplitude_m, rel=0.05)


def test_no_limit_cycle_where_s_positive():
    point = POINT.replace(creep=0.010)
    kick = 1e-3 * point.speed_m_s * point.creep
    run = nonlinear.simulate_modal_response(MODE, point, 0.05, kick)
    assert abs(run.slip_velocity_m_s[-50:]).max() < 1e-3 * kick


def test_simulation_is_deterministic():
    a = nonlinear.simulated_growth_rate_per_s(MODE, POINT, n_periods=10)
    b = nonlinear.simulated_growth_rate_per_s(MODE, POINT, n_periods=10)
    assert a == b


def test_rigid_bogie_angle_of_attack():
    assert float(dynamics.angle_of_attack_rigid_bogie_rad(300.0, 1.8)) == pytest.approx(0.006)



def test_effective_damping_is_eq5_at_small_amplitude_and_matches_peak_decrements():
    mode, point = dynamics.NOMINAL_MODE, dynamics.NOMINAL_POINT
    boundary = dynamics.linear_stability_boundary(mode, point, "creep", (0.002, 0.015))
    at = point.replace(creep=0.999 * boundary)
    sliding = at.speed_m_s * at.creep
    s = float(dynamics.system_damping_at(mode, at))
    assert float(nonlinear.effective_damping_n_s_per_m(mode, at, 1e-7 * sliding)) == (
        pytest.approx(s, rel=1e-5))
    run = nonlinear.simulate_modal_response(mode, at, 0.03, sliding)
    amplitude, damping = nonlinear.peak_decrement_damping(run, mode)
    balance = nonlinear.effective_damping_n_s_per_m(mode, at, amplitude)
    # harmonic balance keeps only the first harmonic: within 10 % of the simulated decrement
    np.testing.assert_allclose(damping, balance, rtol=0.1)


def test_finite_kicks_never_grow_on_the_stable_side_of_the_saturation_boundary():
    mode, point = dynamics.NOMINAL_MODE, dynamics.NOMINAL_POINT
    boundary = dynamics.linear_stability_boundary(mode, point, "mu", (0.3, 0.95))
    table = nonlinear.finite_kick_check(mode, point, "mu", [1.001 * boundary, 0.999 * boundary],
                                       [1e-4, 0.1, 0.5, 1.0], n_periods=8)
    stable = table[table["system_damping"] > 0]
    unstable = table[table["system_damping"] < 0]
    assert len(stable) == len(unstable) == 4
    assert not stable["grows"].any()
    # the smallest kick follows the linearisation, the largest decays onto the limit cycle
    assert unstable.iloc[0]["grows"] and not unstable.iloc[-1]["grows"]
    np.testing.assert_allclose(table["growth_rate_per_s"].iloc[[0, 4]],
                               table["linear_rate_per_s"].iloc[[0, 4]], rtol=1e-3)


def test_low_friction_boundary_is_subcritical():
    mode, point = dynamics.NOMINAL_MODE, dynamics.NOMINAL_POINT
    boundary = dynamics.linear_stability_boundary(mode, point, "mu", (1e-4, 0.3))
    at = point.replace(mu=boundary * (1 - 3e-4))
    assert float(dynamics.system_damping_at(mode, at)) > 0
    table = nonlinear.finite_kick_check(mode, at, "mu", [at.mu], [1e-4, 0.8], n_periods=200)
    assert list(table["grows"]) == [False, True]
    assert table["effective_damping"].iloc[1] < 0


def test_limit_cycle_amplitude_grows_like_a_square_root_and_is_nan_when_stable():
    mode, point = dynamics.NOMINAL_MODE, dynamics.NOMINAL_POINT
    boundary = dynamics.linear_stability_boundary(mode, point, "creep", (0.002, 0.015))
    amplitudes = [nonlinear.harmonic_balance_limit_cycle_amplitude_m_s(
        mode, point.replace(creep=boundary * (1 + d))) for d in (1e-4, 1e-3)]
    assert amplitudes[1] / amplitudes[0] == pytest.approx(np.sqrt(10.0), rel=0.05)
    stable = point.replace(creep=boundary * 0.99)
    assert np.isnan(nonlinear.harmonic_balance_limit_cycle_amplitude_m_s(mode, stable))


def test_speed_slope_of_x_matches_full_sliding_formula_and_turns_negative_near_saturation():
    load, creep, speed = 100e3, 0.02, 10.0
    a, b = contact.POLACH_A, contact.POLACH_B_S_PER_M
    exact = load * (1 - a) * b**2 * creep * np.exp(-b * speed * creep)
    assert float(dynamics.system_parameter_x_speed_slope(load, creep, speed, 0.5)) == (
        pytest.approx(exact, rel=1e-6))
    mode, point = dynamics.NOMINAL_MODE, dynamics.NOMINAL_POINT
    boundary = dynamics.linear_stability_boundary(mode, point, "mu", (0.3, 0.95))
    assert float(dynamics.system_parameter_x_speed_slope(
        load, point.creep, point.speed_m_s, boundary)) < 0


def _kick_runs():
    boundary = dynamics.linear_stability_boundary(MODE, POINT, "creep", (0.002, 0.015))
    points = [POINT.replace(creep=boundary * f) for f in (0.99, 1.01) for _ in range(3)]
    kicks = [1e-4, 0.3, 1.0] * 2
    return points, kicks


def test_stacked_runs_agree_with_solo_runs_within_the_integration_error():
    # Runs integrated side by side are the same nonlinear equations; they differ from runs
    # integrated one by one only by the integrator's error, which a much tighter tolerance
    # (1e-11 instead of 1e-8) measures: every step of the stack passes each run's own error
    # test, so the stacked runs' error is of the solo runs' size (measured: 1.6e-5 against
    # 1.1e-5 s^-1 here; over the book's 24-run check 1.5e-5 against 2.1e-5).
    points, kicks = _kick_runs()
    stacked = nonlinear.simulated_growth_rates_per_s(MODE, points, 10, kicks)
    solo = np.array([nonlinear.simulated_growth_rate_per_s(MODE, p, 10, k)
                     for p, k in zip(points, kicks, strict=True)])
    reference = np.array([nonlinear.simulated_growth_rate_per_s(MODE, p, 10, k, rtol=1e-11)
                          for p, k in zip(points, kicks, strict=True)])
    solo_error = np.max(np.abs(solo - reference))
    assert 0 < solo_error < 1e-4  # s^-1, on rates of 10-200 s^-1
    assert np.max(np.abs(stacked - reference)) <= 3 * solo_error
    np.testing.assert_allclose(stacked, solo, rtol=0, atol=4 * solo_error)
    assert not np.array_equal(stacked, solo)  # a real, separate integration


def test_a_stack_of_one_run_is_the_solo_run_exactly():
    points, kicks = _kick_runs()
    slip = kicks[1] * points[1].speed_m_s * points[1].creep
    one = nonlinear.simulate_modal_responses(MODE, points[1:2], 0.01, [slip])[0]
    solo = nonlinear.simulate_modal_response(MODE, points[1], 0.01, slip)
    np.testing.assert_array_equal(one.displacement_m, solo.displacement_m)
    np.testing.assert_array_equal(one.peak_time_s, solo.peak_time_s)


def test_each_stacked_run_has_its_own_peaks_and_states():
    points, kicks = _kick_runs()
    slips = [k * p.speed_m_s * p.creep for p, k in zip(points, kicks, strict=True)]
    runs = nonlinear.simulate_modal_responses(MODE, points, 0.01, slips)
    assert len(runs) == len(points)
    for run, p, slip in zip(runs, points, slips, strict=True):
        assert run.creep == p.creep
        assert run.slip_velocity_m_s[0] == pytest.approx(slip)  # its own kick
        # every peak is a maximum of its own displacement history
        i = np.searchsorted(run.time_s, run.peak_time_s[1:-1])
        assert np.all(run.peak_displacement_m[1:-1] >= run.displacement_m[i] - 1e-15)
    with pytest.raises(ValueError, match="one initial slip velocity per"):
        nonlinear.simulate_modal_responses(MODE, points, 0.01, slips[:-1])


def test_runs_are_bit_for_bit_those_of_the_creep_force_function_they_replaced(monkeypatch):
    """The integrator's right-hand side uses contact.lateral_creep_force_function; with the
    plain lateral_creep_force_n in its place (the code before) every sample of a solo and of
    a stacked run is the same to the last bit."""
    points = [POINT, POINT.replace(creep=0.012), POINT.replace(mu=0.45)]
    kicks = [1e-3, 0.5 * POINT.speed_m_s * POINT.creep, 1e-3]
    new = nonlinear.simulate_modal_responses(MODE, points, 0.01, kicks)
    solo = nonlinear.simulate_modal_response(MODE, POINT, 0.01, 1e-3)

    def plain(mu, load, speed, **kwargs):
        return lambda creep: contact.lateral_creep_force_n(creep, mu, load, speed, **kwargs)

    monkeypatch.setattr(contact, "lateral_creep_force_function", plain)
    old = nonlinear.simulate_modal_responses(MODE, points, 0.01, kicks)
    old_solo = nonlinear.simulate_modal_response(MODE, POINT, 0.01, 1e-3)
    for a, b in zip(new + [solo], old + [old_solo], strict=True):
        np.testing.assert_array_equal(a.displacement_m, b.displacement_m)
        np.testing.assert_array_equal(a.velocity_m_s, b.velocity_m_s)
        np.testing.assert_array_equal(a.peak_time_s, b.peak_time_s)
