"""The lateral creep-force law of the wheel/rail contact and its slope (the paper's eqs 2-4).

The paper writes the lateral creep (traction) force of one wheel as

    Q_y = mu N f(xi),                                                   (eq 4)

with mu the friction coefficient, N the normal load and f a function of the lateral creepage
xi that rises linearly (adhesion / partial slip, region a of Figure 1), saturates at the
friction limit (region b) and falls slightly in full sliding (region c). The paper does not give
f. This module builds one from three published ingredients:

1. **Kalker's linear theory** for the initial slope: Q_y = G a b c22 xi for small xi
   :cite:p:`kalker1990`. The product C = G a b c22 [N] is the *lateral creep coefficient*
   (:func:`lateral_creep_coefficient_n`); the contact is taken as circular with Hertz radius
   a = b (:func:`hertz_contact_radius_m`).
2. **Saturation** by the cubic of Vermeulen and Johnson :cite:p:`vermeulen1964`, in the
   form Shen, Hedrick and Elkins use to saturate Kalker's linear force :cite:p:`shen1983`:
   with the normalised creepage u = C |xi| / (mu N),
   g(u) = u - u**2/3 + u**3/27 for u < 3 and g(u) = 1 for u >= 3
   (:func:`saturation_ratio`).
3. **Falling friction** in full sliding after Polach :cite:p:`polach2005`: the friction
   coefficient falls with the sliding velocity w = V |xi| [m/s] as
   mu(w) = mu [(1 - A) exp(-B w) + A] (:func:`polach_friction_ratio` is the bracket).

Combined (our modelling choice, not a formula from any one of those papers),

    f(xi) = sign(xi) * [(1 - A) exp(-B V |xi|) + A] * g(C |xi| / (mu N)).

f is odd, continuously differentiable (g'(3) = 0 and g(0) = 0 hide the kinks of |xi|), has
slope f'(0) = C / (mu N) at the origin, peaks close to the saturation creepage
xi_sat = 3 mu N / C, and falls towards A beyond it. Because the fall is in sliding *velocity*,
f depends on the rolling speed V as well as on xi.

The law's parameters (Polach's A and B, Kalker's c22, the Hertz geometry and steel, or a given
C) are one value, :class:`CreepLaw`; every function takes it as ``law`` (default
``CreepLaw()``, the sets above). Public functions (all vectorised; arguments broadcast like
numpy arrays)::

    creep_force_ratio(creep, mu, normal_load_n, speed_m_s, *, law=CreepLaw())  -> f(xi) [-]
    creep_force_ratio_slope(...same arguments...)                              -> f'(xi) [-]
    lateral_creep_force_n(...same arguments...)                                -> Q_y [N]
    saturation_creepage(mu, normal_load_n, *, law=CreepLaw())                  -> xi_sat [-]
    lateral_creep_coefficient_n(normal_load_n, law=CreepLaw())                 -> C [N]

``CreepLaw(creep_coefficient_n=None)`` (the default) means "compute C from the normal load
with Hertz and Kalker".

>>> f = creep_force_ratio([0.002, 0.02], mu=0.5, normal_load_n=100e3, speed_m_s=10.0)
>>> [round(float(x), 3) for x in f]
[0.41, 0.932]
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

#: Young's modulus of wheel and rail steel [Pa] (standard value for steel).
YOUNGS_MODULUS_PA = 210e9
#: Poisson's ratio of steel [-], rounded to the value of Kalker's tabulated coefficients.
POISSON_RATIO = 0.25
#: Shear modulus G = E / (2 (1 + nu)) [Pa].
SHEAR_MODULUS_PA = YOUNGS_MODULUS_PA / (2.0 * (1.0 + POISSON_RATIO))
#: Kalker's lateral creep coefficient c22 for a circular contact (a/b = 1) and nu = 0.25 [-]
#: (Kalker's table of creepage coefficients).
KALKER_C22_CIRCULAR = 3.67
#: Wheel rolling radius of a freight wheel of 920 mm diameter [m].
WHEEL_RADIUS_M = 0.46
#: Rail head (crown) radius [m], a typical 300 mm crown.
RAIL_CROWN_RADIUS_M = 0.30
#: Polach's ratio A = mu_infinity / mu_0 of the falling friction law [-], his set for dry rail.
#: Polach identified it for longitudinal creep of traction vehicles; using it for lateral creep
#: in a curve is our assumption.
POLACH_A = 0.40
#: Polach's decay constant B of the falling friction law [s/m], dry rail (as for POLACH_A).
POLACH_B_S_PER_M = 0.60
#: Normalised creepage at which the Vermeulen-Johnson cubic saturates [-].
SATURATION_U = 3.0


@dataclass(frozen=True, kw_only=True)
class CreepLaw:
    """The parameters of the creep law f(xi) of eq (4) as this module builds it, one value.

    The defaults are the sets of the module constants (sources there): Polach's dry-rail A and
    B, Kalker's c22 for a circular patch, a 920 mm freight wheel on a 300 mm rail crown, steel.
    A changed law is ``CreepLaw().replace(polach_a=0.3)``.

    Attributes
    ----------
    polach_a : float
        A = mu_inf / mu_0 of Polach's falling friction [-] (:data:`POLACH_A`, 0.40).
    polach_b_s_per_m : float
        Polach's decay constant B [s/m] (:data:`POLACH_B_S_PER_M`, 0.60).
    creep_coefficient_n : float, array_like or None
        Kalker's lateral creep coefficient C [N], or None (default): C from the normal load
        with Hertz and Kalker (:func:`lateral_creep_coefficient_n`, the fields below).
    kalker_c22 : float
        Kalker's lateral creepage coefficient c22 [-] (:data:`KALKER_C22_CIRCULAR`, 3.67).
    wheel_radius_m : float
        Wheel rolling radius R_w [m] (:data:`WHEEL_RADIUS_M`, 0.46).
    rail_crown_radius_m : float
        Rail head crown radius R_r [m] (:data:`RAIL_CROWN_RADIUS_M`, 0.30).
    youngs_modulus_pa : float
        Young's modulus E of wheel and rail steel [Pa] (:data:`YOUNGS_MODULUS_PA`).
    poisson_ratio : float
        Poisson's ratio nu [-] (:data:`POISSON_RATIO`, 0.25).

    >>> law = CreepLaw()
    >>> law.polach_a, law.shear_modulus_pa == SHEAR_MODULUS_PA
    (0.4, True)
    >>> law.replace(polach_a=0.3).polach_a
    0.3
    """

    polach_a: float = POLACH_A
    polach_b_s_per_m: float = POLACH_B_S_PER_M
    creep_coefficient_n: float | None = None
    kalker_c22: float = KALKER_C22_CIRCULAR
    wheel_radius_m: float = WHEEL_RADIUS_M
    rail_crown_radius_m: float = RAIL_CROWN_RADIUS_M
    youngs_modulus_pa: float = YOUNGS_MODULUS_PA
    poisson_ratio: float = POISSON_RATIO

    @property
    def shear_modulus_pa(self) -> float:
        """Shear modulus G = E / (2 (1 + nu)) of the law's steel [Pa]."""
        return self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))

    def replace(self, **changes) -> CreepLaw:
        """A copy with ``changes`` (field name -> value)."""
        return dataclasses.replace(self, **changes)

    def creep_coefficient_at(self, normal_load_n):
        """C [N] at ``normal_load_n``: the given one, or Hertz and Kalker's for the load."""
        if self.creep_coefficient_n is None:
            return lateral_creep_coefficient_n(normal_load_n, self)
        return np.asarray(self.creep_coefficient_n, dtype=float)


#: The default creep law (the module constants), shared as a default argument.
DEFAULT_LAW = CreepLaw()


def hertz_contact_radius_m(normal_load_n, law: CreepLaw = DEFAULT_LAW):
    """Radius of the (approximately circular) Hertz contact patch [m].

    The wheel (rolling radius R_w, flat transverse profile) meets a rail head of crown radius
    R_r along crossed axes. The patch is mildly elliptical; we use the circle of the same area,
    c = (3 N R_e / (4 E*))**(1/3) with the equivalent radius R_e = sqrt(R_w R_r) and the
    contact modulus E* = E / (2 (1 - nu**2)) for two bodies of the same steel.

    Parameters
    ----------
    normal_load_n : array_like
        Normal wheel load N [N], > 0.
    law : CreepLaw
        Its radii of curvature of wheel (rolling) and rail head (crown) [m], Young's modulus
        [Pa] and Poisson's ratio [-].

    >>> round(float(hertz_contact_radius_m(100e3)) * 1e3, 2)
    6.29
    """
    load = np.asarray(normal_load_n, dtype=float)
    contact_modulus = law.youngs_modulus_pa / (2.0 * (1.0 - law.poisson_ratio**2))
    equivalent_radius = np.sqrt(law.wheel_radius_m * law.rail_crown_radius_m)
    return np.cbrt(3.0 * load * equivalent_radius / (4.0 * contact_modulus))


def lateral_creep_coefficient_n(normal_load_n, law: CreepLaw = DEFAULT_LAW):
    """Kalker's linear lateral creep coefficient C = G a b c22 [N].

    Small lateral creepage xi gives the force Q_y = C xi (Kalker's linear theory). The patch
    semi-axes a = b are from :func:`hertz_contact_radius_m`, so C grows like N**(2/3).

    Parameters
    ----------
    normal_load_n : array_like
        Normal wheel load N [N].
    law : CreepLaw
        Its Kalker coefficient c22 [-], shear modulus G [Pa] and Hertz contact
        (:func:`hertz_contact_radius_m`); its ``creep_coefficient_n`` is not used here.

    >>> round(float(lateral_creep_coefficient_n(100e3)) / 1e6, 2)
    12.19
    """
    radius = hertz_contact_radius_m(normal_load_n, law)
    return law.shear_modulus_pa * radius * radius * law.kalker_c22


def _creep_law_terms(creep, mu, normal_load_n, speed_m_s, law):
    """The pieces shared by f and f': xi, sliding velocity w = V |xi| [m/s], the normalised
    creepage u = C |xi| / (mu N) [-] and the initial slope C / (mu N) [-]."""
    xi = np.asarray(creep, dtype=float)
    load = np.asarray(normal_load_n, dtype=float)
    initial_slope = law.creep_coefficient_at(load) / (np.asarray(mu, dtype=float) * load)
    magnitude = np.abs(xi)
    sliding_velocity_m_s = np.asarray(speed_m_s, dtype=float) * magnitude
    return xi, sliding_velocity_m_s, initial_slope * magnitude, initial_slope


def saturation_creepage(mu, normal_load_n, *, law: CreepLaw = DEFAULT_LAW):
    """Creepage xi_sat = 3 mu N / C at which the contact reaches full sliding [-].

    Below it part of the patch still adheres (region a of the paper's Figure 1); above it the
    whole patch slides (region c).

    >>> round(float(saturation_creepage(0.5, 100e3)) * 1e3, 2)
    12.3
    """
    load = np.asarray(normal_load_n, dtype=float)
    coefficient = law.creep_coefficient_at(load)
    return SATURATION_U * np.asarray(mu, dtype=float) * load / coefficient


def saturation_ratio(u):
    """The Vermeulen-Johnson cubic g(u) = 1 - (1 - u/3)**3 for 0 <= u < 3, else 1 [-].

    Written out, g(u) = u - u**2/3 + u**3/27: slope 1 at u = 0, value 1 and slope 0 at u = 3.
    ``u`` is the normalised creepage C |xi| / (mu N) >= 0.

    >>> float(saturation_ratio(3.0)), float(saturation_ratio(6.0))
    (1.0, 1.0)
    """
    return _cubic(np.minimum(np.asarray(u, dtype=float), SATURATION_U))


def _cubic(clipped):
    """g(u) of :func:`saturation_ratio` for u already clipped to [0, 3] (no array conversion:
    also the inner step of :func:`lateral_creep_force_function`)."""
    return 1.0 - (1.0 - clipped / SATURATION_U) ** 3


def saturation_ratio_slope(u):
    """dg/du = (1 - u/3)**2 for 0 <= u < 3, else 0 [-]."""
    clipped = np.minimum(np.asarray(u, dtype=float), SATURATION_U)
    return (1.0 - clipped / SATURATION_U) ** 2


def polach_friction_ratio(slip_velocity_m_s, law: CreepLaw = DEFAULT_LAW):
    """Polach's falling friction, mu(w) / mu_0 = (1 - A) exp(-B w) + A [-].

    Parameters
    ----------
    slip_velocity_m_s : array_like
        Magnitude of the sliding velocity w [m/s], >= 0.
    law : CreepLaw
        Its A = mu_inf / mu_0, the ratio of friction at infinite to zero sliding velocity [-],
        and B, the rate of exponential decrease [s/m].

    >>> float(polach_friction_ratio(0.0))
    1.0
    """
    return _polach(np.asarray(slip_velocity_m_s, dtype=float), law.polach_a,
                   law.polach_b_s_per_m)


def _polach(w, polach_a, polach_b_s_per_m):
    """(1 - A) exp(-B w) + A of :func:`polach_friction_ratio` for an array ``w`` (no array
    conversion: also the inner step of :func:`lateral_creep_force_function`)."""
    return (1.0 - polach_a) * np.exp(-polach_b_s_per_m * w) + polach_a


def polach_friction_ratio_slope(slip_velocity_m_s, law: CreepLaw = DEFAULT_LAW):
    """d(mu/mu_0)/dw = -(1 - A) B exp(-B w) [s/m], with A and B of ``law``."""
    w = np.asarray(slip_velocity_m_s, dtype=float)
    a, b = law.polach_a, law.polach_b_s_per_m
    return -(1.0 - a) * b * np.exp(-b * w)


def creep_force_ratio(
    creep,
    mu,
    normal_load_n,
    speed_m_s,
    *,
    law: CreepLaw = DEFAULT_LAW,
):
    """The creep law f(xi) = Q_y / (mu N) of eq (4) [-].

    f(xi) = sign(xi) [(1 - A) exp(-B V |xi|) + A] g(C |xi| / (mu N)); see the module docstring.

    Parameters
    ----------
    creep : array_like
        Lateral creepage xi [-] (about the angle of attack in a curve, rad).
    mu : array_like
        Friction coefficient at zero sliding velocity, mu_0 [-], > 0.
    normal_load_n : array_like
        Normal wheel load N [N], > 0.
    speed_m_s : array_like
        Rolling speed V [m/s], > 0; the sliding velocity is w = V |xi|.
    law : CreepLaw
        The law's parameters: Polach's A [-] and B [s/m], Kalker's C [N] (given, or from the
        load by :func:`lateral_creep_coefficient_n`).

    Returns
    -------
    numpy.ndarray
        f(xi) [-], between -1 and 1.
    """
    xi, w, u, _ = _creep_law_terms(creep, mu, normal_load_n, speed_m_s, law)
    return np.sign(xi) * polach_friction_ratio(w, law) * saturation_ratio(u)


def creep_force_ratio_slope(
    creep,
    mu,
    normal_load_n,
    speed_m_s,
    *,
    law: CreepLaw = DEFAULT_LAW,
):
    """The slope f'(xi) = df/dxi of the creep law at fixed speed, as used in eq (4) [-].

    f'(xi) = V phi'(V |xi|) g(u) + phi(V |xi|) g'(u) C / (mu N), with phi the Polach ratio and
    u = C |xi| / (mu N). It is even in xi, equals C / (mu N) at xi = 0, is positive in partial
    slip and negative in full sliding (where it is V phi'(w) < 0). Arguments as for
    :func:`creep_force_ratio`.

    >>> round(float(creep_force_ratio_slope(0.02, 0.5, 100e3, 10.0)), 4)
    -3.1929
    """
    _, w, u, initial_slope = _creep_law_terms(creep, mu, normal_load_n, speed_m_s, law)
    speed = np.asarray(speed_m_s, dtype=float)
    return (
        speed * polach_friction_ratio_slope(w, law) * saturation_ratio(u)
        + polach_friction_ratio(w, law) * saturation_ratio_slope(u) * initial_slope
    )


def lateral_creep_force_n(
    creep,
    mu,
    normal_load_n,
    speed_m_s,
    *,
    law: CreepLaw = DEFAULT_LAW,
):
    """The lateral creep force Q_y = mu N f(xi) of eq (4) [N]. Arguments as for
    :func:`creep_force_ratio`.

    >>> round(float(lateral_creep_force_n(0.02, 0.5, 100e3, 10.0)))
    46608
    """
    ratio = creep_force_ratio(creep, mu, normal_load_n, speed_m_s, law=law)
    return np.asarray(mu, dtype=float) * np.asarray(normal_load_n, dtype=float) * ratio


def lateral_creep_force_function(
    mu,
    normal_load_n,
    speed_m_s,
    *,
    law: CreepLaw = DEFAULT_LAW,
):
    """Q_y(xi) = mu N f(xi) of eq (4) at fixed mu, N, V and C, as a function of xi alone [N].

    The terms that do not depend on xi (the initial slope C / (mu N), mu N) are computed
    once; each call then does :func:`lateral_creep_force_n`'s arithmetic on xi in the same
    order, through the same cores of the Polach ratio and the cubic (``_polach``, ``_cubic``),
    so its result is bit for bit that function's (tested), with a third of the numpy calls.
    For the right-hand side of an integrator, which calls it thousands of times per run
    (:mod:`squeal.physics.nonlinear`). Arguments as for :func:`creep_force_ratio`.

    >>> force = lateral_creep_force_function(0.5, 100e3, 10.0)
    >>> bool(force(0.02) == lateral_creep_force_n(0.02, 0.5, 100e3, 10.0))
    True
    """
    mu = np.asarray(mu, dtype=float)
    load = np.asarray(normal_load_n, dtype=float)
    speed = np.asarray(speed_m_s, dtype=float)
    initial_slope = law.creep_coefficient_at(load) / (mu * load)
    limit_n = mu * load
    polach_a, polach_b_s_per_m = law.polach_a, law.polach_b_s_per_m

    def force(creep):
        xi = np.asarray(creep, dtype=float)
        magnitude = np.abs(xi)
        polach = _polach(speed * magnitude, polach_a, polach_b_s_per_m)
        clipped = np.minimum(initial_slope * magnitude, SATURATION_U)  # saturation_ratio's u
        return limit_n * (np.sign(xi) * polach * _cubic(clipped))

    return force
