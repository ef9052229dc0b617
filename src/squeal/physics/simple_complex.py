"""The simplified model against the complex one, and what eq (16) leaves undetermined.

The code of the chapter "Simple versus complex model", kept apart from the criterion itself
(:mod:`squeal.physics.probability`, eqs 6-13) and the final model (:mod:`squeal.models`, eqs 14-16):

- :func:`eq16_combination` -- the quantity eq (16) fits by alpha + beta mu, written out from
  eqs (12) and (13); its 1/mu term and the best straight line through it over the friction
  range (:func:`inverse_friction_line`);
- :func:`complex_model_from_eq16` -- a set of physical parameters c, A, dX/dV, dX/dmu of
  eqs (10)-(13) whose eq (16) combination is the published alpha + beta mu (one for every
  structural-damping group gamma >= 0), and its Monte Carlo check in physical form
  (:func:`monte_carlo_check_sensitivities`); :func:`curvature_after_refit`, what of a member's
  curve a fit of alpha and beta at the data's humidities cannot absorb;
- :func:`squeal_probability_simple_margin`, :func:`fit_simple_model` -- the simplified model of
  eq (9) in its two dimensionless groups, fitted to a curve P(H);
- :func:`probability_jacobian` -- how P(H) of the published model depends on <V>, sigma_V,
  alpha and beta (rank 2: a curve fixes two combinations of the four).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from squeal import models
from squeal.models import PAPER_MODEL, SQRT2, SquealModel
from squeal.paper import paper_value
from squeal.physics import probability
from squeal.physics.dynamics import system_damping_from_x


def eq16_combination(
    mu, damping_c, participation_p, x_offset, dx_dspeed, dx_dmu, sd_speed_kmh,
    s_crit: float = PAPER_MODEL.s_crit,
):
    """The quantity the paper's eq (16) fits by alpha + beta mu, written out consistently [-].

    Inserting eqs (12) and (13) into the argument of eq (8) gives, for dX/dV > 0,

        (S_crit - <S>) / (sigma_S sqrt2)
            = [(S_crit - c) / (mu p**2) - A - dX/dmu mu] / (sqrt2 sigma_V dX/dV) - kappa,

    with kappa = <V> / (sqrt2 sigma_V). This function returns the bracket over its denominator,
    the part that eq (16) replaces by alpha + beta mu. The paper prints the numerator as
    -c - A - mu dX/dmu (no 1/(mu p**2) on c) and writes the denominator as a product; here it is
    the quotient that makes the argument dimensionless. The term (S_crit - c)/(mu p**2) is not
    linear in mu, so alpha + beta mu can only approximate it (:func:`inverse_friction_line`).

    Parameters are those of :func:`squeal.physics.probability.system_damping_mean_complex` plus
    ``sd_speed_kmh`` (sigma_V [km/h]) and ``s_crit`` [N s/m].

    >>> float(eq16_combination(0.5, 0.0, 1.0, -2.0, 1.0, 2.0, 1.0 / np.sqrt(2.0)))
    1.0
    """
    mu = np.asarray(mu, dtype=float)
    numerator = (s_crit - damping_c) / (mu * participation_p**2) - x_offset - dx_dmu * mu
    return numerator / (SQRT2 * np.asarray(sd_speed_kmh, dtype=float) * dx_dspeed)


@dataclass(frozen=True)
class InverseFrictionLine:
    """Least-squares line 1/mu ~ intercept + slope mu over a friction range.

    Attributes
    ----------
    intercept : float
        [-]
    slope : float
        [-]
    max_abs_error : float
        Largest |1/mu - line| over the range [-].
    mu_min, mu_max : float
        The friction range [-].
    """

    intercept: float
    slope: float
    max_abs_error: float
    mu_min: float
    mu_max: float


def inverse_friction_line(mu_min: float, mu_max: float, n_points: int = 1001):
    """Best straight line through 1/mu on [mu_min, mu_max] (uniform grid, least squares).

    The structural damping enters the argument of eq (8) as -gamma / mu with
    gamma = (c - S_crit) / (p**2 sqrt2 sigma_V dX/dV) (see :func:`eq16_combination`). A line
    alpha + beta mu fitted over the friction range of the data replaces -gamma/mu by
    -gamma (intercept + slope mu), shifting alpha by -gamma intercept and beta by
    -gamma slope, and leaves an error of at most gamma ``max_abs_error`` in the argument.

    >>> line = inverse_friction_line(0.38, 0.6)
    >>> round(line.slope, 2), round(line.max_abs_error, 3)
    (-4.3, 0.083)
    """
    if not 0 < mu_min < mu_max:
        raise ValueError("need 0 < mu_min < mu_max")
    mu = np.linspace(mu_min, mu_max, n_points)
    slope, intercept = np.polyfit(mu, 1.0 / mu, 1)
    error = np.max(np.abs(1.0 / mu - (intercept + slope * mu)))
    return InverseFrictionLine(float(intercept), float(slope), float(error), mu_min, mu_max)




def squeal_probability_simple_margin(mu, margin, kappa_x: float):
    """The simplified model, eq (9), in its two dimensionless groups [-].

    With the damping margin m = (S_crit - c) / (p**2 sigma_X) [-] and kappa_X =
    <X> / (sigma_X sqrt2) [-], eq (9) reads P = Phi(m / mu - sqrt2 kappa_X); this is
    :func:`squeal.models.squeal_probability_simple` with damping measured in units of
    p**2 sigma_X. There is no default for kappa_X: the paper's 1.84 of eq (15) is the speed
    ratio kappa = <V>/(sqrt2 sigma_V) of the complex model, not this ratio (the
    simple-vs-complex chapter), and the sign of the humidity trend is that of m whatever
    kappa_X is.

    >>> round(float(squeal_probability_simple_margin(0.5, 0.0, kappa_x=1.0)), 5)
    0.07865
    """
    return models.squeal_probability_simple(mu, s_crit=margin, damping_c=0.0, participation_p=1.0,
                                            mean_x=SQRT2 * kappa_x, sd_x=1.0)


@dataclass(frozen=True)
class SimpleModelFit:
    """Least-squares fit of eq (9) to a curve P(H).

    Attributes
    ----------
    margin : float
        m = (S_crit - c) / (p**2 sigma_X) [-]; positive means S_crit > c.
    kappa_x : float
        <X> / (sigma_X sqrt2) [-] (fixed or fitted).
    max_abs_error : float
        Largest |P_simple - P_target| over the fitted points [-].
    r_squared : float
        Squared correlation of fitted and target P over the points [-].
    """

    margin: float
    kappa_x: float
    max_abs_error: float
    r_squared: float


def fit_simple_model(rh_percent, p_target, kappa_x: float | None = None):
    """Fit the simplified model (eq 9) to probabilities ``p_target`` at ``rh_percent``.

    Friction is eq (14). With ``None`` (the default) both the margin and kappa_X are fitted
    (:func:`scipy.optimize.least_squares` on P, unweighted); with ``kappa_x`` given, only the
    margin. kappa_X = <X>/(sigma_X sqrt2) is not the paper's 1.84 (eq 15's speed ratio), which
    serves only as the starting value of the search.
    """
    from scipy.optimize import least_squares

    rh = np.asarray(rh_percent, dtype=float)
    target = np.asarray(p_target, dtype=float)
    mu = models.friction_from_humidity(rh)
    if kappa_x is None:
        def residual(theta):
            return squeal_probability_simple_margin(mu, theta[0], theta[1]) - target
        theta0 = [0.0, float(paper_value("kappa"))]
    else:
        def residual(theta):
            return squeal_probability_simple_margin(mu, theta[0], kappa_x) - target
        theta0 = [0.0]
    solution = least_squares(residual, theta0, x_scale="jac")
    margin = float(solution.x[0])
    kappa = float(solution.x[1]) if kappa_x is None else float(kappa_x)
    fitted = squeal_probability_simple_margin(mu, margin, kappa)
    return SimpleModelFit(
        margin=margin,
        kappa_x=kappa,
        max_abs_error=float(np.max(np.abs(fitted - target))),
        r_squared=float(np.corrcoef(fitted, target)[0, 1] ** 2),
    )


def complex_model_from_eq16(
    gamma: float,
    model: SquealModel = PAPER_MODEL,
    dx_dspeed: float = 1.0,
    participation_p: float = 1.0,
    mu_min: float | None = None,
    mu_max: float | None = None,
) -> dict:
    """A set of physical parameters of eqs (10)-(13) whose eq (16) combination is fitted by
    alpha + beta mu over [mu_min, mu_max].

    The combination is -gamma/mu - A' - X_mu' mu, with A' = A / D, X_mu' = dX/dmu / D,
    D = sqrt2 sigma_V dX/dV and gamma = (c - S_crit) / (p**2 D) >= 0 (:func:`eq16_combination`).
    Its least-squares line over the friction range is alpha + beta mu exactly when
    A' = -alpha - gamma i and X_mu' = -beta - gamma s, with 1/mu ~ i + s mu
    (:func:`inverse_friction_line`). Every gamma >= 0 gives such a set: alpha and beta do not
    determine the structural damping.

    Parameters
    ----------
    gamma : float
        Structural-damping group (c - S_crit) / (p**2 sqrt2 sigma_V dX/dV) [-], >= 0.
    model : squeal.models.SquealModel
        alpha, beta (eq 16), sigma_V (eq 15) and S_crit to match; default the paper's.
    dx_dspeed, participation_p : float
        The scale of the set: dX/dV [N s/m per km/h] and p [-] (they only scale S).
    mu_min, mu_max : float, optional
        The friction range of the line [-]; default ``model``'s eq (14) at 100 % and 0 % RH.

    Returns
    -------
    dict
        Keyword arguments for :func:`squeal.physics.probability.erf_argument_from_sensitivities` and
        :func:`squeal.physics.probability.system_damping_mean_complex` (without ``mu`` and
        ``mean_speed_kmh``): ``sd_speed_kmh``, ``damping_c``, ``participation_p``,
        ``x_offset``, ``dx_dspeed``, ``dx_dmu``, ``s_crit``.
    """
    if gamma < 0:
        raise ValueError("gamma must be >= 0 (structural damping c >= S_crit)")
    line_of = (model.mu_intercept, model.mu_slope_per_rh_percent)
    if mu_min is None:
        mu_min = models.friction_from_humidity(100.0, *line_of)
    if mu_max is None:
        mu_max = models.friction_from_humidity(0.0, *line_of)
    line = inverse_friction_line(mu_min, mu_max)
    alpha, beta, s_crit = model.alpha, model.beta, model.s_crit
    sd_speed_kmh = model.sd_speed_kmh
    scale = SQRT2 * sd_speed_kmh * dx_dspeed
    return {
        "sd_speed_kmh": float(sd_speed_kmh),
        "damping_c": float(s_crit + gamma * participation_p**2 * scale),
        "participation_p": float(participation_p),
        "x_offset": float(-(alpha + gamma * line.intercept) * scale),
        "dx_dspeed": float(dx_dspeed),
        "dx_dmu": float(-(beta + gamma * line.slope) * scale),
        "s_crit": float(s_crit),
    }


def curvature_after_refit(gamma: float, rh_percent, model: SquealModel = PAPER_MODEL):
    """P of the eq (16) family member ``gamma`` at ``rh_percent`` minus the best curve of the
    paper's form (gamma = 0) refitted to it there [-].

    A campaign fits alpha and beta to its own humidities, so what could tell a structurally
    damped member from the published form is not its difference from the published curve but
    what is left after that refit. The refit is the paper's own: unweighted least squares of
    P = Phi(sqrt2 (a + b mu(H))) at the given humidities (kappa is absorbed into a).

    Parameters
    ----------
    gamma : float
        Structural-damping group of :func:`complex_model_from_eq16` [-], >= 0.
    rh_percent : array_like
        Humidities at which the curves are compared (e.g. a campaign's bin means) [%].
    model : squeal.models.SquealModel
        The published constants the family reproduces.

    Returns
    -------
    numpy.ndarray
        The difference at each humidity [-]; zero for gamma = 0.

    >>> h = np.array([40.0, 55.0, 65.0, 75.0, 85.0, 92.0])
    >>> bool(np.all(np.abs(curvature_after_refit(0.0, h)) < 1e-10))
    True
    >>> d = curvature_after_refit(1.0, h)
    >>> bool(np.max(np.abs(d)) < np.max(np.abs(
    ...     curvature_after_refit(1.0, np.linspace(0.0, 100.0, 6)))))
    True
    """
    from scipy.optimize import least_squares
    from scipy.special import ndtr

    h = np.asarray(rh_percent, dtype=float)
    mu = models.friction_from_humidity(h, model.mu_intercept, model.mu_slope_per_rh_percent)
    member = complex_model_from_eq16(gamma=gamma, model=model)
    p = ndtr(SQRT2 * probability.erf_argument_from_sensitivities(mu, model.mean_speed_kmh,
                                                                  **member))
    start = np.array([model.alpha - models.speed_ratio_kappa(model.mean_speed_kmh,
                                                              model.sd_speed_kmh), model.beta])
    fit = least_squares(lambda t: ndtr(SQRT2 * (t[0] + t[1] * mu)) - p, start,
                        xtol=1e-14, ftol=1e-14, gtol=1e-14)
    return p - ndtr(SQRT2 * (fit.x[0] + fit.x[1] * mu))


#: The published model's parameters that :func:`probability_jacobian` differentiates by.
MODEL_PARAMETERS = ("mean_speed_kmh", "sd_speed_kmh", "alpha", "beta")


def probability_jacobian(rh_percent, model: SquealModel = PAPER_MODEL):
    """dP/dtheta of the published model at each humidity, theta = (<V>, sigma_V, alpha, beta).

    With z = alpha + beta mu(H) - <V> / (sqrt2 sigma_V) and P = Phi(sqrt2 z),
    dP/dtheta = sqrt2 phi(sqrt2 z) dz/dtheta, where dz/d<V> = -1/(sqrt2 sigma_V),
    dz/dsigma_V = <V>/(sqrt2 sigma_V**2), dz/dalpha = 1 and dz/dbeta = mu(H). Three of the four
    columns are proportional to the same function of H, so the matrix has rank 2: a P(H) curve
    fixes two combinations of the four parameters. ``model`` (default the paper's) is the
    point of the derivative, and its eq (14) gives mu(H).

    Returns
    -------
    pandas.DataFrame
        Index ``rh_percent``, one column per name in :data:`MODEL_PARAMETERS`
        [1/(km/h), 1/(km/h), 1, 1].
    """
    rh = np.atleast_1d(np.asarray(rh_percent, dtype=float))
    mu = models.friction_from_humidity(rh, model.mu_intercept, model.mu_slope_per_rh_percent)
    mean_speed_kmh, sd_speed_kmh = model.mean_speed_kmh, model.sd_speed_kmh
    kappa = models.speed_ratio_kappa(mean_speed_kmh, sd_speed_kmh)
    z = models.erf_argument_complex(mu, model.alpha, model.beta, kappa)
    weight = SQRT2 * stats.norm.pdf(SQRT2 * z)
    ones = np.ones_like(mu)
    dz = {
        "mean_speed_kmh": -ones / (SQRT2 * sd_speed_kmh),
        "sd_speed_kmh": ones * mean_speed_kmh / (SQRT2 * sd_speed_kmh**2),
        "alpha": ones,
        "beta": mu,
    }
    return pd.DataFrame({k: weight * v for k, v in dz.items()},
                        index=pd.Index(rh, name="rh_percent"))


def monte_carlo_check_sensitivities(
    rh_percent,
    n_passes: int,
    seed: int = 0,
    mean_speed_kmh: float = PAPER_MODEL.mean_speed_kmh,
    **sensitivities,
):
    """Simulate passes of the complex model in its physical form and compare with eq (8).

    Each pass gets S = c + mu p**2 (A + dX/dV V + dX/dmu mu) (eq 11, in the unit of
    ``damping_c``) with V drawn from N(<V>, sigma_V); the closed form is eq (8) with the
    moments of eqs (12)-(13). ``sensitivities`` are the keyword arguments of
    :func:`complex_model_from_eq16` output (``sd_speed_kmh``, ``damping_c``,
    ``participation_p``, ``x_offset``, ``dx_dspeed``, ``dx_dmu``, ``s_crit``).

    Returns
    -------
    pandas.DataFrame
        One row per humidity: ``rh_percent``, ``mu``, ``p_closed_form``, ``p_published``
        (the paper's curve at the same speed statistics), ``p_monte_carlo``,
        ``standard_error``, ``z``.
    """
    par = dict(sensitivities)
    s_crit = par.pop("s_crit", PAPER_MODEL.s_crit)
    sd_speed_kmh = par.pop("sd_speed_kmh")

    def closed_form(m):
        mean_s = probability.system_damping_mean_complex(m, mean_speed_kmh, **par)
        sd_s = probability.system_damping_sd_complex(m, sd_speed_kmh, par["participation_p"],
                                                     par["dx_dspeed"])
        return probability.squeal_probability_normal(mean_s, sd_s, s_crit)

    def simulate_damping(rng, m):
        speed = rng.normal(mean_speed_kmh, sd_speed_kmh, n_passes)
        x = par["x_offset"] + par["dx_dspeed"] * speed + par["dx_dmu"] * m
        return system_damping_from_x(x, m, par["damping_c"], par["participation_p"])

    return probability.monte_carlo_table(
        rh_percent, seed, closed_form, simulate_damping,
        published=lambda h: models.squeal_probability_vs_humidity(
            h, PAPER_MODEL.replace(mean_speed_kmh=mean_speed_kmh, sd_speed_kmh=sd_speed_kmh)),
        s_crit=s_crit,
    )
