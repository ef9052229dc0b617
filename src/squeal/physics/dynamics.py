"""The least stable wheel mode coupled to the creep law: eqs (1)-(5) and (7) of the paper.

One lateral (axial) wheel mode with modal mass m, damping c, stiffness k and participation
factor p at the contact obeys eq (1), m u'' + c u' + k u = p dQ_y. The mode's velocity changes
the lateral creepage by -p u'/V (eq 3), so linearising the creep law about the nominal creepage
xi_0 (eqs 2-4) gives the one-degree-of-freedom system of eq (5),

    m u'' + S u' + k u = 0,    S = c + mu N f'(xi_0) p**2 / V = c + mu p**2 X,

with the *system parameter* X = N f'(xi_0) / V of eq (7). S < 0 (falling creep curve
overcoming structural damping) makes the mode grow: squeal.

API used by other chapters (``law`` is the creep law's parameters,
:class:`squeal.physics.contact.CreepLaw`, by default the module's sets)::

    system_parameter_x(normal_load_n, creep, speed_m_s, mu, *, law=CreepLaw())
        -> X = N f'(xi) / V  [N s/m], eq (7); numpy-vectorised, all arguments broadcast.
    system_damping_n_s_per_m(mode, normal_load_n, creep, speed_m_s, mu, *, law=CreepLaw())
        -> S = c + mu p**2 X  [N s/m], eq (5).

``mu`` is needed by X because the creep law saturates at mu N (a lower mu saturates the
contact at a smaller creepage); see :mod:`squeal.physics.contact`. For the paper's eq (7) one calls,
e.g., ``system_parameter_x(100e3, 0.015, 10.0, 0.5)``.

>>> round(float(system_parameter_x(100e3, 0.02, 10.0, 0.5)), 1)
-31929.1
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy import optimize

from squeal.physics import contact
from squeal.physics.contact import DEFAULT_LAW, CreepLaw


def system_parameter_x(
    normal_load_n,
    creep,
    speed_m_s,
    mu,
    *,
    law: CreepLaw = DEFAULT_LAW,
):
    """The system parameter X = N f'(xi) / V of eq (7) [N s/m].

    Parameters
    ----------
    normal_load_n : array_like
        Normal wheel load N [N], > 0.
    creep : array_like
        Nominal lateral creepage xi_0 [-] (about the angle of attack, rad).
    speed_m_s : array_like
        Rolling speed V [m/s], > 0.
    mu : array_like
        Friction coefficient mu_0 [-], > 0.
    law : squeal.physics.contact.CreepLaw
        The creep law's parameters (Polach's A and B, Kalker's C or the Hertz and Kalker
        constants it is computed from).

    Returns
    -------
    numpy.ndarray
        X [N s/m]; negative where the creep curve falls (full sliding).

    >>> x = system_parameter_x(100e3, [0.005, 0.02], 10.0, 0.5)
    >>> bool(x[0] > 0), bool(x[1] < 0)
    (True, True)
    """
    load = np.asarray(normal_load_n, dtype=float)
    speed = np.asarray(speed_m_s, dtype=float)
    slope = contact.creep_force_ratio_slope(creep, mu, load, speed, law=law)
    return load * slope / speed


@dataclass(frozen=True)
class WheelMode:
    """One lateral (axial) wheel mode, the "least stable mode" of eq (1).

    Attributes
    ----------
    modal_mass_kg : float
        Modal mass m [kg].
    modal_stiffness_n_per_m : float
        Modal stiffness k [N/m].
    modal_damping_n_s_per_m : float
        Modal (structural) viscous damping c [N s/m].
    participation_factor : float
        Modal participation factor p [-]: lateral contact displacement per unit modal
        displacement.
    """

    modal_mass_kg: float
    modal_stiffness_n_per_m: float
    modal_damping_n_s_per_m: float
    participation_factor: float = 1.0

    @classmethod
    def from_frequency(
        cls, natural_frequency_hz: float, damping_ratio: float, modal_mass_kg: float,
        participation_factor: float = 1.0,
    ) -> WheelMode:
        """Build a mode from its natural frequency [Hz], damping ratio [-] and mass [kg]."""
        omega = 2.0 * np.pi * natural_frequency_hz
        return cls(
            modal_mass_kg=float(modal_mass_kg),
            modal_stiffness_n_per_m=float(modal_mass_kg * omega**2),
            modal_damping_n_s_per_m=float(2.0 * damping_ratio * modal_mass_kg * omega),
            participation_factor=float(participation_factor),
        )

    @property
    def natural_frequency_hz(self) -> float:
        """Undamped natural frequency sqrt(k/m) / (2 pi) [Hz]."""
        return float(np.sqrt(self.modal_stiffness_n_per_m / self.modal_mass_kg) / (2 * np.pi))

    @property
    def damping_ratio(self) -> float:
        """Structural damping ratio c / (2 sqrt(k m)) [-]."""
        return float(
            self.modal_damping_n_s_per_m
            / (2.0 * np.sqrt(self.modal_stiffness_n_per_m * self.modal_mass_kg))
        )


def system_damping_n_s_per_m(mode: WheelMode, normal_load_n, creep, speed_m_s, mu, *,
                             law: CreepLaw = DEFAULT_LAW):
    """Combined structural and contact damping S = c + mu N f'(xi_0) p**2 / V of eq (5) [N s/m].

    Arguments as for :func:`system_parameter_x`.
    """
    x = system_parameter_x(normal_load_n, creep, speed_m_s, mu, law=law)
    return system_damping_from_x(x, mu, mode.modal_damping_n_s_per_m, mode.participation_factor)


def system_damping_from_x(system_parameter_x, mu, damping_c, participation_p):
    """System damping S = c + mu p**2 X of eq (5), written with the system parameter X of eq (7).

    Parameters
    ----------
    system_parameter_x : array_like
        X = N f'(xi) / V [N s/m]; negative on the falling branch of the creep curve.
    mu : array_like
        Friction coefficient [-].
    damping_c : array_like
        Modal (structural) damping c of the wheel mode [N s/m].
    participation_p : array_like
        Modal participation factor p [-].

    Returns
    -------
    numpy.ndarray
        S [N s/m].

    >>> float(system_damping_from_x(-100.0, 0.5, 30.0, 1.0))
    -20.0
    """
    x = np.asarray(system_parameter_x, dtype=float)
    return np.asarray(damping_c, dtype=float) + np.asarray(mu, dtype=float) * (
        np.asarray(participation_p, dtype=float) ** 2 * x
    )


def eigenvalues_per_s(mode: WheelMode, system_damping):
    """The two roots s of m s**2 + S s + k = 0, eq (5) [1/s], stacked on a last axis of 2.

    Complex in general; for S**2 < 4 m k they are the conjugate pair -S/(2m) +- i omega_d.

    >>> mode = WheelMode(1.0, 4.0, 0.0)
    >>> [complex(s).imag for s in eigenvalues_per_s(mode, 0.0)]
    [2.0, -2.0]
    """
    s_damp = np.asarray(system_damping, dtype=float)
    m, k = mode.modal_mass_kg, mode.modal_stiffness_n_per_m
    root = np.sqrt((s_damp**2 - 4.0 * m * k).astype(complex))
    return np.stack([(-s_damp + root) / (2 * m), (-s_damp - root) / (2 * m)], axis=-1)


def growth_rate_per_s(mode: WheelMode, system_damping):
    """Largest real part of the eigenvalues of eq (5) [1/s]; > 0 means the mode grows."""
    return eigenvalues_per_s(mode, system_damping).real.max(axis=-1)


def linear_growth_rate_per_s(mode: WheelMode, system_damping):
    """The underdamped growth rate -S / (2 m) of eq (5) [1/s] (valid while S**2 < 4 m k)."""
    return -np.asarray(system_damping, dtype=float) / (2.0 * mode.modal_mass_kg)


def damped_frequency_hz(mode: WheelMode, system_damping):
    """Damped natural frequency |Im s| / (2 pi) of eq (5) [Hz]; 0 when overdamped."""
    return np.abs(eigenvalues_per_s(mode, system_damping).imag).max(axis=-1) / (2 * np.pi)


def angle_of_attack_rigid_bogie_rad(curve_radius_m, bogie_wheelbase_m):
    """Leading-axle angle of attack of a rigid bogie whose trailing axle runs radially [rad].

    The wheelbase 2a is then a chord of the curve seen from the trailing axle, so the leading
    axle is yawed against the radial direction by the angle the wheelbase subtends,
    psi ~ 2a / R (small angles). The lateral creepage of the leading wheels is then
    xi_0 ~ psi (the paper's Figure 2 b). Real bogies warp and steer imperfectly, so this
    geometric value is a lower estimate.

    >>> round(float(angle_of_attack_rigid_bogie_rad(300.0, 1.7)) * 1e3, 2)
    5.67
    """
    return np.asarray(bogie_wheelbase_m, dtype=float) / np.asarray(curve_radius_m, dtype=float)


@dataclass(frozen=True)
class OperatingPoint:
    """The quasi-static state the mode vibrates about: load, nominal creepage, speed, friction.

    Attributes
    ----------
    normal_load_n : float
        Normal wheel load N [N].
    creep : float
        Nominal lateral creepage xi_0 [-] (about the angle of attack).
    speed_m_s : float
        Rolling speed V [m/s].
    mu : float
        Friction coefficient mu_0 [-].
    law : squeal.physics.contact.CreepLaw
        The creep law's parameters (Polach's A and B; Kalker's C, by default from the load
        with Hertz and Kalker).
    """

    normal_load_n: float
    creep: float
    speed_m_s: float
    mu: float
    law: CreepLaw = DEFAULT_LAW

    def replace(self, **changes) -> OperatingPoint:
        """A copy with some fields changed, e.g. ``point.replace(mu=0.3)``."""
        return replace(self, **changes)

    def creep_force_n(self, creep):
        """Q_y(xi) = mu N f(xi) at this point's load, speed and friction [N]."""
        return contact.lateral_creep_force_n(
            creep, self.mu, self.normal_load_n, self.speed_m_s, law=self.law
        )


def system_damping_at(mode: WheelMode, point: OperatingPoint, **changes):
    """S of eq (5) at ``point``, with any field of the point replaced by an array [N s/m].

    The arrays broadcast, so a stability map over (creep, mu) is
    ``system_damping_at(mode, point, creep=xi[None, :], mu=mu[:, None])``.
    """
    values = {
        "normal_load_n": point.normal_load_n, "creep": point.creep,
        "speed_m_s": point.speed_m_s, "mu": point.mu, "law": point.law,
    }
    values.update(changes)
    return system_damping_n_s_per_m(
        mode, values.pop("normal_load_n"), values.pop("creep"), values.pop("speed_m_s"),
        values.pop("mu"), **values,
    )


def linear_stability_boundary(mode: WheelMode, point: OperatingPoint, parameter: str,
                              bracket: tuple[float, float]) -> float:
    """Value of ``parameter`` (a field of the point, e.g. "mu") at which S = 0, eq (5)-(6).

    Found with Brent's method inside ``bracket``, over which S must change sign.
    """
    return float(optimize.brentq(
        lambda value: float(system_damping_at(mode, point, **{parameter: value})),
        *bracket, xtol=1e-12, rtol=1e-12,
    ))


#: The book's example wheel mode (chapter "Mechanics", parameter table; all values assumed):
#: a 1 kHz axial mode, damping ratio 1e-3, modal mass 50 kg for unit contact displacement.
NOMINAL_MODE = WheelMode.from_frequency(1000.0, 1e-3, 50.0, participation_factor=1.0)
#: The book's example operating point: 100 kN wheel load (assumed), the site's mean speed
#: 37.2 km/h (paper), mu = 0.49 (eq 14 at 50 % RH) and an assumed angle of attack of 15 mrad.
NOMINAL_POINT = OperatingPoint(normal_load_n=100e3, creep=0.015, speed_m_s=37.2 / 3.6, mu=0.49)


def system_parameter_x_speed_slope(normal_load_n, creep, speed_m_s, mu, *,
                                   relative_step: float = 1e-5, law: CreepLaw = DEFAULT_LAW):
    """dX/dV of the system parameter X of eq (7), by central difference [N s**2/m**2].

    The sensitivity the complex model calls dX/dV|_0 (eqs 10-13), here at a fixed nominal
    creepage (no cornering equilibrium xi_0(V)). Eq (13), sigma_S = mu p**2 X_V sigma_V, and
    the threshold form "slow passes squeal" presume X_V > 0. With the creep law of
    :mod:`squeal.physics.contact` that holds in full sliding, where X = -N (1 - A) B exp(-B V xi)
    rises with speed; near saturation the partly adhering patch adds a positive term
    proportional to 1/V, and X_V < 0.

    >>> bool(system_parameter_x_speed_slope(100e3, 0.02, 10.0, 0.5) > 0)
    True
    """
    speed = np.asarray(speed_m_s, dtype=float)
    h = relative_step * speed
    x = [system_parameter_x(normal_load_n, creep, speed + sign * h, mu, law=law)
         for sign in (1.0, -1.0)]
    return (x[0] - x[1]) / (2.0 * h)
