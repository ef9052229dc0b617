"""The nonlinear modal equation of the least stable wheel mode: beyond the paper's linearisation.

The paper (eqs 1-7, :mod:`squeal.physics.dynamics`) linearises the creep law about the nominal
creepage
and calls the mode unstable when the system damping S < 0. This module keeps the creep law
nonlinear: it integrates eq (1) with the full creep force of :mod:`squeal.physics.contact` (one run
or
several stacked side by side), measures growth rates from the response's peaks, finds the
simulated stability boundary, the limit cycle and, by harmonic balance, the amplitude-dependent
damping that tells whether the Hopf bifurcation at S = 0 is sub- or supercritical (the
finite-kick check).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import integrate, optimize, stats

from squeal.cache import memo
from squeal.physics import contact
from squeal.physics.dynamics import (
    OperatingPoint,
    WheelMode,
    linear_growth_rate_per_s,
    system_damping_at,
)

# --- Beyond the paper: the nonlinear modal equation -----------------------------------------

#: Default relative tolerance of the integrator in :func:`simulate_modal_response` [-].
SIMULATION_RTOL = 1e-8


@dataclass(frozen=True)
class ModalResponse:
    """A time history of the nonlinear modal equation (see :func:`simulate_modal_response`).

    Attributes
    ----------
    time_s, displacement_m, velocity_m_s : numpy.ndarray
        Samples of t [s], u [m] and u' [m/s] on a uniform grid.
    peak_time_s, peak_displacement_m : numpy.ndarray
        Every local maximum of u (where u' falls through zero), located exactly by the solver.
    participation_factor, speed_m_s, creep : float
        p, V and xi_0 of the run, to turn u' into slip quantities.
    """

    time_s: np.ndarray
    displacement_m: np.ndarray
    velocity_m_s: np.ndarray
    peak_time_s: np.ndarray
    peak_displacement_m: np.ndarray
    participation_factor: float
    speed_m_s: float
    creep: float

    @property
    def slip_velocity_m_s(self) -> np.ndarray:
        """Vibration part of the lateral sliding velocity, p u' [m/s] (eq 3)."""
        return self.participation_factor * self.velocity_m_s

    @property
    def instantaneous_creep(self) -> np.ndarray:
        """Lateral creepage xi_0 - p u' / V along the run [-]."""
        return self.creep - self.slip_velocity_m_s / self.speed_m_s


def modal_rhs(mode: WheelMode, point: OperatingPoint):
    """Right-hand side of the nonlinear modal equation as a first-order system.

    m u'' + c u' + k u = p [Q_y(xi_0 - p u'/V) - Q_y(xi_0)], with Q_y the full creep law of
    :mod:`squeal.physics.contact`; state y = (u, u'). Linearised, it is eq (5).
    """
    return _stacked_modal_rhs(mode, [point])


def _stacked_modal_rhs(mode: WheelMode, points):
    """The right-hand side of :func:`modal_rhs` for several operating points at once.

    State y = (u_1, u'_1, u_2, u'_2, ...): the runs are independent copies of the modal
    equation, one per point, integrated side by side. The creep law is evaluated once per call
    for every run (numpy arrays over the runs); Kalker's coefficient C, which depends on the
    load only, is computed once here instead of on every call.
    """
    m, k = mode.modal_mass_kg, mode.modal_stiffness_n_per_m
    c, p = mode.modal_damping_n_s_per_m, mode.participation_factor
    xi0 = np.array([pt.creep for pt in points], dtype=float)
    speed = np.array([pt.speed_m_s for pt in points], dtype=float)
    mu = np.array([pt.mu for pt in points], dtype=float)
    load = np.array([pt.normal_load_n for pt in points], dtype=float)
    coefficient = np.array([float(pt.law.creep_coefficient_at(pt.normal_load_n))
                            for pt in points])
    if len(points) == 1:  # one run: scalars, so that its arithmetic is exactly the solo one
        xi0, speed, mu, load, coefficient = (float(a[0]) for a in
                                             (xi0, speed, mu, load, coefficient))
    polach = {(pt.law.polach_a, pt.law.polach_b_s_per_m) for pt in points}
    if len(polach) != 1:
        raise ValueError("the stacked runs must share Polach's A and B")
    law = points[0].law.replace(creep_coefficient_n=coefficient)  # each run's C, computed once

    # contact.lateral_creep_force_n with mu, N, V and C fixed: bit for bit, fewer numpy calls
    force = contact.lateral_creep_force_function(mu, load, speed, law=law)
    q0 = force(xi0)

    def rhs(_t, y):
        u, v = (y[0], y[1]) if len(y) == 2 else (y[0::2], y[1::2])
        dq = force(xi0 - p * v / speed) - q0
        out = np.empty_like(y)
        out[0::2] = v
        out[1::2] = (p * dq - c * v - k * u) / m
        return out

    return rhs


def simulate_modal_response(
    mode: WheelMode,
    point: OperatingPoint,
    duration_s: float,
    initial_slip_velocity_m_s: float,
    *,
    samples_per_period: int = 24,
    rtol: float = SIMULATION_RTOL,
) -> ModalResponse:
    """Integrate the nonlinear modal equation from rest at u = 0 with a velocity kick.

    The run starts at u = 0, p u' = ``initial_slip_velocity_m_s``, and is integrated with
    scipy's ``solve_ivp`` (DOP853, relative tolerance ``rtol``; absolute tolerances scaled to
    the kick). The creep law is C1 (its adhesion region regularises the Coulomb sign
    function), so an explicit high-order method copes with the stick phases of the cycle.

    Parameters
    ----------
    mode : WheelMode
        The wheel mode.
    point : OperatingPoint
        Load, nominal creepage, speed and friction.
    duration_s : float
        Length of the run [s].
    initial_slip_velocity_m_s : float
        Initial lateral slip velocity p u'(0) [m/s]; small for the linear regime.
    samples_per_period : int
        Output samples per period of the undamped mode.
    rtol : float
        Relative tolerance of the integrator.
    """
    return simulate_modal_responses(mode, [point], duration_s, [initial_slip_velocity_m_s],
                                    samples_per_period=samples_per_period, rtol=rtol)[0]


@memo.memoize
def simulate_modal_responses(
    mode: WheelMode,
    points,
    duration_s: float,
    initial_slip_velocities_m_s,
    *,
    samples_per_period: int = 24,
    rtol: float = SIMULATION_RTOL,
) -> list[ModalResponse]:
    """:func:`simulate_modal_response` for several (point, kick) runs, integrated side by side.

    The runs are stacked into one system of 2 x (number of runs) states and integrated in one
    ``solve_ivp`` call, so the integrator's per-step work and the creep law's numpy calls are
    shared by all runs (the nonlinear equations are integrated as they are; only the
    bookkeeping is shared). Each run keeps its own accuracy: ``solve_ivp`` controls the
    root-mean-square of the scaled local errors over all states, so the tolerances of a stack
    of M runs are divided by sqrt(M), which makes a step acceptable only if every run's own
    error norm would have passed on its own. The runs therefore differ from runs integrated
    one by one only within the integrator's error (``tests/physics/test_dynamics.py`` measures both
    against a 1000 times tighter tolerance). A stack of one run is exactly
    :func:`simulate_modal_response`.

    Parameters
    ----------
    mode : WheelMode
        The wheel mode (shared by the runs).
    points : sequence of OperatingPoint
        One operating point per run (they must share Polach's A and B).
    duration_s : float
        Length of every run [s].
    initial_slip_velocities_m_s : sequence of float
        Initial slip velocity p u'(0) of each run [m/s].

    Returns
    -------
    list of ModalResponse
        One per run, in order.
    """
    points = list(points)
    kicks = np.asarray(initial_slip_velocities_m_s, dtype=float)
    if kicks.shape != (len(points),) or not len(points):
        raise ValueError("give one initial slip velocity per operating point")
    n_runs = len(points)
    p = mode.participation_factor
    v0 = kicks / p
    omega = 2.0 * np.pi * mode.natural_frequency_hz
    scale = np.maximum(np.abs(v0), 1e-12)
    shrink = 1.0 / np.sqrt(n_runs)  # each run's own error norm stays within its tolerance
    atol = (rtol * 1e-3 * np.column_stack([scale / omega, scale])).ravel()
    if n_runs > 1:
        rtol, atol = rtol * shrink, atol * shrink

    def peak_of(run):
        def peak(_t, y):
            return y[2 * run + 1]

        peak.direction = -1.0
        return peak

    n_samples = int(np.ceil(duration_s * mode.natural_frequency_hz * samples_per_period)) + 1
    t_eval = np.linspace(0.0, duration_s, n_samples)
    start = np.column_stack([np.zeros(n_runs), v0]).ravel()
    solution = integrate.solve_ivp(
        _stacked_modal_rhs(mode, points), (0.0, duration_s), start, method="DOP853",
        t_eval=t_eval, events=[peak_of(run) for run in range(n_runs)], rtol=rtol, atol=atol,
    )
    if not solution.success:  # pragma: no cover - integrator failure is a bug to surface
        raise RuntimeError(f"modal simulation failed: {solution.message}")
    return [ModalResponse(
        time_s=solution.t, displacement_m=solution.y[2 * run],
        velocity_m_s=solution.y[2 * run + 1],
        peak_time_s=solution.t_events[run],
        peak_displacement_m=solution.y_events[run][:, 2 * run] if len(solution.t_events[run])
        else np.empty(0),
        participation_factor=p, speed_m_s=pt.speed_m_s, creep=pt.creep,
    ) for run, pt in enumerate(points)]


def growth_rate_from_peaks_per_s(response: ModalResponse, skip_peaks: int = 1,
                                 floor: float = 1e-6) -> float:
    """Exponential growth rate fitted to the displacement peaks of a run [1/s].

    Least-squares slope of ln u_peak against t_peak. For the linear system of eq (5) the peaks
    are exactly A exp(sigma t) cos(phi), so the slope is the real part sigma of the
    eigenvalues; positive means growth. Peaks below ``floor`` times the largest one are left
    out (a fast decay would otherwise reach the integrator's absolute tolerance).
    """
    t = response.peak_time_s[skip_peaks:]
    u = response.peak_displacement_m[skip_peaks:]
    if u.size:
        keep = u > floor * u.max()
        t, u = t[keep], u[keep]
    if t.size < 3 or np.any(u <= 0):
        raise ValueError("need at least three positive displacement peaks to fit a growth rate")
    return float(stats.linregress(t, np.log(u)).slope)


def simulated_growth_rate_per_s(
    mode: WheelMode,
    point: OperatingPoint,
    n_periods: float = 30.0,
    relative_kick: float = 1e-4,
    **simulate_kwargs,
) -> float:
    """Small-amplitude growth rate of the nonlinear modal equation, from simulation [1/s].

    Runs ``n_periods`` periods from a kick whose slip velocity is ``relative_kick`` times the
    nominal sliding velocity V xi_0 (so the creep law is probed only near xi_0), then fits the
    peaks. To compare with the linear prediction -S/(2m) of eq (5).
    """
    return float(simulated_growth_rates_per_s(mode, [point], n_periods, [relative_kick],
                                              **simulate_kwargs)[0])


@memo.memoize
def simulated_growth_rates_per_s(mode: WheelMode, points, n_periods: float = 30.0,
                                 relative_kicks=(1e-4,), **simulate_kwargs) -> np.ndarray:
    """:func:`simulated_growth_rate_per_s` of several (point, kick) runs, integrated side by
    side (:func:`simulate_modal_responses`) [1/s].

    ``relative_kicks`` gives one kick per point (or one for all).
    """
    points = list(points)
    kicks = np.broadcast_to(np.asarray(relative_kicks, dtype=float), (len(points),))
    duration = n_periods / mode.natural_frequency_hz
    slip = [kick * pt.speed_m_s * abs(pt.creep) for kick, pt in zip(kicks, points, strict=True)]
    responses = simulate_modal_responses(mode, points, duration, slip, **simulate_kwargs)
    return np.array([growth_rate_from_peaks_per_s(r) for r in responses])


@memo.memoize
def simulated_stability_boundary(
    mode: WheelMode,
    point: OperatingPoint,
    parameter: str,
    bracket: tuple[float, float],
    rtol: float = 1e-5,
    **growth_kwargs,
) -> float:
    """Value of ``parameter`` at which the *simulated* small-amplitude growth rate is zero.

    Brent's method on :func:`simulated_growth_rate_per_s`, to a relative tolerance ``rtol``
    of the bracket's scale; the simulated rate must change sign over ``bracket`` and the mode
    must oscillate (be underdamped) throughout it.
    """
    xtol = rtol * max(abs(bracket[0]), abs(bracket[1]))
    return float(optimize.brentq(
        lambda value: simulated_growth_rate_per_s(
            mode, point.replace(**{parameter: value}), **growth_kwargs),
        *bracket, xtol=xtol,
    ))


@dataclass(frozen=True)
class LimitCycle:
    """The steady stick-slip oscillation reached from a small disturbance where S < 0.

    Attributes
    ----------
    displacement_amplitude_m : float
        Half the peak-to-peak modal displacement over the final periods [m].
    slip_velocity_amplitude_m_s : float
        Half the peak-to-peak lateral slip velocity p u' over the final periods [m/s].
    frequency_hz : float
        Oscillation frequency from the spacing of the final peaks [Hz].
    peak_spread : float
        Relative spread (max - min) / mean of the final peaks; small when the cycle is steady.
    n_final_periods : int
        Number of final peaks the amplitude and frequency are measured over.
    settled_from_s : float
        Time of the first of those peaks [s]; the run from here on is the settled cycle.
    response : ModalResponse
        The full run.
    """

    displacement_amplitude_m: float
    slip_velocity_amplitude_m_s: float
    frequency_hz: float
    peak_spread: float
    n_final_periods: int
    settled_from_s: float
    response: ModalResponse


@memo.memoize
def limit_cycle(
    mode: WheelMode,
    point: OperatingPoint,
    duration_s: float,
    relative_kick: float = 1e-3,
    n_final_periods: int = 10,
    **simulate_kwargs,
) -> LimitCycle:
    """Run the nonlinear modal equation until it settles and measure the limit cycle.

    Parameters
    ----------
    mode, point :
        The mode and operating point; S < 0 there for a limit cycle to exist.
    duration_s : float
        Length of the run [s]; long enough for growth and settling.
    relative_kick : float
        Initial slip velocity as a fraction of the sliding velocity V xi_0 [-].
    n_final_periods : int
        Number of final peaks over which amplitude and frequency are measured.
    """
    kick = relative_kick * point.speed_m_s * abs(point.creep)
    response = simulate_modal_response(mode, point, duration_s, kick, **simulate_kwargs)
    peaks = response.peak_displacement_m[-n_final_periods:]
    times = response.peak_time_s[-n_final_periods:]
    final = response.time_s >= times[0]
    u, w = response.displacement_m[final], response.slip_velocity_m_s[final]
    return LimitCycle(
        displacement_amplitude_m=float((u.max() - u.min()) / 2),
        slip_velocity_amplitude_m_s=float((w.max() - w.min()) / 2),
        frequency_hz=float((times.size - 1) / (times[-1] - times[0])),
        peak_spread=float((peaks.max() - peaks.min()) / peaks.mean()),
        n_final_periods=int(n_final_periods),
        settled_from_s=float(times[0]),
        response=response,
    )





# --- Beyond the paper: finite disturbances (is the Hopf bifurcation at S = 0 sub- or
# supercritical?) ---------------------------------------------------------------------------


def effective_damping_n_s_per_m(mode: WheelMode, point: OperatingPoint, slip_amplitude_m_s,
                                n_phase: int = 512):
    """Amplitude-dependent damping of the nonlinear modal equation, by harmonic balance [N s/m].

    For a vibration whose lateral slip velocity is p u' = a cos(theta), the contact force of the
    nonlinear modal equation, F(theta) = p [Q_y(xi_0 - a cos(theta)/V) - Q_y(xi_0)], does the
    work of a viscous damper of coefficient -(1/(pi v)) * integral of F cos(theta) dtheta over a
    period (v = a/p, the velocity amplitude). Adding c gives the damping S_eff(a) that a
    vibration of amplitude a sees; S_eff(a -> 0) is S of eq (5), and a mode with S_eff(a) < 0
    grows at that amplitude. (The first harmonic of the describing-function method; the
    integral is the trapezoidal rule over ``n_phase`` phases, spectrally accurate for a
    periodic integrand.)

    Parameters
    ----------
    mode, point :
        The wheel mode and operating point.
    slip_amplitude_m_s : array_like
        Slip-velocity amplitudes a [m/s], > 0.

    >>> from squeal.physics.dynamics import NOMINAL_MODE, NOMINAL_POINT
    >>> mode, point = NOMINAL_MODE, NOMINAL_POINT
    >>> small = float(effective_damping_n_s_per_m(mode, point, 1e-6 * point.speed_m_s))
    >>> bool(abs(small / float(system_damping_at(mode, point)) - 1) < 1e-6)
    True
    """
    a = np.asarray(slip_amplitude_m_s, dtype=float)
    p = mode.participation_factor
    theta = np.linspace(0.0, 2.0 * np.pi, n_phase, endpoint=False)
    q0 = float(point.creep_force_n(point.creep))
    force = p * (point.creep_force_n(point.creep - a[..., None] * np.cos(theta) / point.speed_m_s)
                 - q0)
    # (1/pi) * integral over a period = 2 * mean over the phases
    work = 2.0 * np.mean(force * np.cos(theta), axis=-1)
    return mode.modal_damping_n_s_per_m - work / (a / p)


def peak_decrement_damping(response: ModalResponse, mode: WheelMode):
    """Damping seen by a simulated run at each amplitude, from its consecutive peaks.

    Between two displacement peaks u_i, u_(i+1) at t_i, t_(i+1) the amplitude changes at the
    rate ln(u_(i+1)/u_i)/(t_(i+1) - t_i), which for eq (5) is -S/(2m); so the run "sees" the
    damping S_i = -2 m ln(u_(i+1)/u_i)/(t_(i+1) - t_i) [N s/m] at the slip-velocity amplitude
    a_i = p * 2 pi f_n * sqrt(u_i u_(i+1)) [m/s] (f_n the mode's natural frequency). A run that
    decays from a large kick thus traces S_eff(a) of :func:`effective_damping_n_s_per_m`
    without the harmonic-balance approximation.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Slip-velocity amplitudes [m/s] and damping [N s/m], one per pair of positive peaks.
    """
    t, u = response.peak_time_s, response.peak_displacement_m
    keep = (u[:-1] > 0) & (u[1:] > 0)
    u0, u1 = u[:-1][keep], u[1:][keep]
    dt = (t[1:] - t[:-1])[keep]
    damping = -2.0 * mode.modal_mass_kg * np.log(u1 / u0) / dt
    amplitude = (mode.participation_factor * 2.0 * np.pi * mode.natural_frequency_hz
                 * np.sqrt(u0 * u1))
    return amplitude, damping


@memo.memoize
def finite_kick_check(mode: WheelMode, point: OperatingPoint, parameter: str, values,
                      relative_kicks, n_periods: float = 10.0, **simulate_kwargs):
    """Do finite disturbances grow where S > 0, or decay where S < 0? Nonlinear runs, tabulated.

    For each value of ``parameter`` (a field of the point, e.g. ``"creep"``) and each kick --
    an initial slip velocity of ``relative_kick`` times the nominal sliding velocity V xi_0 --
    the nonlinear modal equation is run for ``n_periods`` periods from u = 0 and the growth
    rate fitted to its peaks (:func:`growth_rate_from_peaks_per_s`). A kick of 1e-4 tests only
    the linearisation; kicks up to 1 swing the creepage from xi_0 down to zero (the contact
    no longer slides). If any kick grows where S > 0, instability can start before S changes
    sign (a subcritical Hopf bifurcation, with hysteresis); if none does, and on the S < 0
    side the large kicks decay onto a limit cycle whose amplitude shrinks to zero as S -> 0,
    the bifurcation is supercritical and S = 0 is the onset for disturbances of every size.

    Returns
    -------
    pandas.DataFrame
        One row per (value, kick): ``value``, ``system_damping`` (S of eq 5 [N s/m]),
        ``relative_kick`` [-], ``growth_rate_per_s`` (simulated [1/s]), ``linear_rate_per_s``
        (-S/(2m) [1/s]), ``effective_damping`` (harmonic balance at the kick's amplitude
        [N s/m]) and ``grows`` (simulated rate > 0). The runs are integrated side by side
        (:func:`simulate_modal_responses`).
    """
    runs = [(float(value), point.replace(**{parameter: float(value)}), float(kick))
            for value in np.atleast_1d(values) for kick in np.atleast_1d(relative_kicks)]
    # All (value, kick) runs are integrated side by side, one stacked system.
    rates = simulated_growth_rates_per_s(mode, [at for _, at, _ in runs], n_periods,
                                         [kick for _, _, kick in runs], **simulate_kwargs)
    rows = []
    for (value, at, kick), rate in zip(runs, rates, strict=True):
        s_linear = float(system_damping_at(mode, at))
        sliding = at.speed_m_s * abs(at.creep)
        rows.append({
            "value": value,
            "system_damping": s_linear,
            "relative_kick": kick,
            "growth_rate_per_s": float(rate),
            "linear_rate_per_s": float(linear_growth_rate_per_s(mode, s_linear)),
            "effective_damping": float(effective_damping_n_s_per_m(mode, at, kick * sliding)),
            "grows": bool(rate > 0),
        })
    return pd.DataFrame(rows)


def harmonic_balance_limit_cycle_amplitude_m_s(mode: WheelMode, point: OperatingPoint,
                                               max_relative_amplitude: float = 1.0) -> float:
    """Slip-velocity amplitude a* [m/s] at which S_eff(a*) = 0 (harmonic balance), or NaN.

    Searched between 1e-6 and ``max_relative_amplitude`` times the sliding velocity V xi_0,
    where :func:`effective_damping_n_s_per_m` must change sign (from S < 0 at small amplitude
    to damping at large). Near a supercritical Hopf bifurcation a* grows like the square root
    of the distance from the boundary; NaN means no sign change (no limit cycle in range).
    """
    sliding = point.speed_m_s * abs(point.creep)

    def damping(relative):
        return float(effective_damping_n_s_per_m(mode, point, relative * sliding))

    low, high = 1e-6, float(max_relative_amplitude)
    if np.sign(damping(low)) == np.sign(damping(high)):
        return float("nan")
    return float(optimize.brentq(damping, low, high, xtol=1e-12, rtol=1e-10)) * sliding
