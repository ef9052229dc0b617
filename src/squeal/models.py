"""Friction against humidity and the probability of squeal per axle pass.

This module holds the paper's *final* model, the one behind its Figure 7:

- :class:`SquealModel` and :data:`PAPER_MODEL` -- the model's published parameters of
  eqs (14)-(16) as one value, looked up once from :data:`squeal.paper.PAPER_PARAMETERS`;
- :func:`friction_from_humidity` -- eq (14), a straight line mu(H);
- :func:`speed_ratio_kappa` -- eq (15), kappa = <V> / (sigma_V sqrt 2);
- :func:`squeal_probability_complex` -- eqs (8), (12), (13) and (16) combined,
  P = 1/2 [1 + erf(alpha + beta mu - kappa)];
- :func:`squeal_probability_simple` -- the simplified model of eq (9), for comparison
  (the complex model's moments <S>, sigma_S of eqs 12-13 live in :mod:`squeal.physics.probability`).

How eqs (8), (12) and (13) collapse to that form is derived in the chapter
"Simple versus complex model". Everything here takes scalars or numpy arrays.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from scipy.special import ndtr

from squeal.paper import paper_value

SQRT2 = np.sqrt(2.0)
#: sqrt(2 pi), the normal density's constant (the value scipy.stats.norm uses).
SQRT_2PI = np.sqrt(2.0 * np.pi)


@dataclass(frozen=True, kw_only=True)
class SquealModel:
    """The parameters of the paper's final model, eqs (14)-(16), as one value.

    :data:`PAPER_MODEL` is the set the paper publishes; a fitted or changed set is
    ``PAPER_MODEL.replace(alpha=..., beta=...)``. Functions that need more than one of these
    numbers take the whole object (``model=PAPER_MODEL``).

    Attributes
    ----------
    mu_intercept : float
        Friction coefficient at 0 % relative humidity [-], eq (14): 0.6.
    mu_slope_per_rh_percent : float
        Change of friction coefficient per % relative humidity [1/%], eq (14): -0.0022.
    mean_speed_kmh : float
        Mean axle-pass speed <V> [km/h], text before eq (15): 37.2.
    sd_speed_kmh : float
        Standard deviation of axle-pass speed sigma_V [km/h], > 0, text before eq (15): 14.3.
    alpha : float
        Intercept of the cornering-parameter combination alpha + beta mu [-], eq (16): 1.19.
    beta : float
        Coefficient of mu in that combination [-], eq (16): -1.20.
    s_crit : float
        Critical system damping S_crit of eq (6) [N s/m]; the complex model takes it as 0.

    >>> PAPER_MODEL.alpha, PAPER_MODEL.beta
    (1.19, -1.2)
    >>> round(PAPER_MODEL.kappa, 4)
    1.8395
    >>> PAPER_MODEL.replace(alpha=1.0).alpha
    1.0
    """

    mu_intercept: float
    mu_slope_per_rh_percent: float
    mean_speed_kmh: float
    sd_speed_kmh: float
    alpha: float
    beta: float
    s_crit: float

    @classmethod
    def published(cls) -> SquealModel:
        """The parameter set the paper publishes, from :data:`squeal.paper.PAPER_PARAMETERS`."""
        return cls(**{f.name: paper_value(f.name) for f in dataclasses.fields(cls)})

    def replace(self, **changes) -> SquealModel:
        """A copy with ``changes`` (field name -> value), e.g. fitted alpha and beta."""
        return dataclasses.replace(self, **changes)

    @property
    def kappa(self) -> float:
        """<V> / (sigma_V sqrt 2) of eq (15) [-] (:func:`speed_ratio_kappa`)."""
        return float(speed_ratio_kappa(self.mean_speed_kmh, self.sd_speed_kmh))


#: The paper's published model, eqs (14)-(16).
PAPER_MODEL = SquealModel.published()


def standard_normal_pdf(z):
    """phi(z) = exp(-z**2 / 2) / sqrt(2 pi), the standard normal density [-].

    Bit for bit ``scipy.stats.norm.pdf(z)`` (the same expression), without its per-call
    argument handling, which costs about a millisecond a call in the fits' inner loops.

    >>> bool(standard_normal_pdf(0.0) == 1.0 / SQRT_2PI)
    True
    """
    z = np.asarray(z, dtype=float)
    return np.exp(-z**2 / 2.0) / SQRT_2PI


def friction_from_humidity(
    rh_percent,
    mu_intercept: float = PAPER_MODEL.mu_intercept,
    mu_slope_per_rh_percent: float = PAPER_MODEL.mu_slope_per_rh_percent,
):
    """Friction coefficient at relative humidity ``rh_percent``, eq (14).

    mu = mu_intercept + mu_slope_per_rh_percent * H, by default mu = 0.6 - 0.0022 H.

    Parameters
    ----------
    rh_percent : array_like
        Relative humidity of the air [%], 0 to 100.
    mu_intercept : float
        Friction coefficient at 0 % RH [-]. Default: eq (14), 0.6.
    mu_slope_per_rh_percent : float
        Change of friction coefficient per % RH [1/%]. Default: eq (14), -0.0022.

    Returns
    -------
    numpy.ndarray or float
        Friction coefficient [-].

    >>> float(friction_from_humidity(50.0))
    0.49
    """
    rh = np.asarray(rh_percent, dtype=float)
    return mu_intercept + mu_slope_per_rh_percent * rh


def speed_ratio_kappa(mean_speed_kmh, sd_speed_kmh):
    """The ratio kappa = <V> / (sigma_V sqrt 2) of eq (15).

    In the complex model the spread of the system damping comes from the spread of speed alone
    (eq 13), so the term <X>/(sigma_X sqrt 2) of eq (9) becomes <V>/(sigma_V sqrt 2). Any unit
    of speed works as long as both arguments share it.

    Parameters
    ----------
    mean_speed_kmh : array_like
        Mean axle-pass speed <V> [km/h].
    sd_speed_kmh : array_like
        Standard deviation of axle-pass speed sigma_V [km/h], > 0.

    >>> round(float(speed_ratio_kappa(37.2, 14.3)), 4)
    1.8395
    """
    sd = np.asarray(sd_speed_kmh, dtype=float)
    if np.any(sd <= 0):
        raise ValueError("sd_speed_kmh must be > 0")
    return np.asarray(mean_speed_kmh, dtype=float) / (SQRT2 * sd)


def erf_argument_complex(mu, alpha, beta, kappa):
    """The argument alpha + beta mu - kappa of the complex model's error function (eq 16)."""
    return alpha + beta * np.asarray(mu, dtype=float) - kappa


def squeal_probability_complex(mu, alpha: float, beta: float, kappa: float):
    """Probability of squeal per axle pass of the complex model, eqs (8), (12), (13), (16).

    P = 1/2 [1 + erf(alpha + beta mu - kappa)] = Phi(sqrt 2 (alpha + beta mu - kappa)),

    where Phi is the standard normal distribution function. It is evaluated with
    :func:`scipy.special.ndtr`, which keeps full relative accuracy far into the lower tail
    (``1 + erf(x)`` loses every digit below about 1e-16).

    Parameters
    ----------
    mu : array_like
        Friction coefficient [-].
    alpha, beta : float
        The fitted combination of eq (16), alpha + beta mu [-]; the paper's 1.19 and -1.20.
    kappa : float
        <V>/(sigma_V sqrt 2) [-], eq (15); the paper's from 37.2 and 14.3 km/h.

    Returns
    -------
    numpy.ndarray or float
        Probability that one axle pass squeals [-].

    >>> m = PAPER_MODEL
    >>> round(float(squeal_probability_complex(0.6, m.alpha, m.beta, m.kappa)), 4)
    0.0264
    """
    return ndtr(SQRT2 * erf_argument_complex(mu, alpha, beta, kappa))


def squeal_probability_vs_humidity(rh_percent, model: SquealModel = PAPER_MODEL):
    """P(squeal per axle pass) at relative humidity ``rh_percent``: eq (14) into eq (16).

    Parameters
    ----------
    rh_percent : array_like
        Relative humidity of the air [%].
    model : SquealModel
        Friction line (eq 14), speed statistics (eq 15) and alpha, beta (eq 16); default the
        paper's.

    >>> [round(float(p), 4) for p in squeal_probability_vs_humidity([0, 100])]
    [0.0264, 0.059]
    >>> round(float(squeal_probability_vs_humidity(0, PAPER_MODEL.replace(alpha=1.0))), 4)
    0.0137
    """
    mu = friction_from_humidity(rh_percent, model.mu_intercept, model.mu_slope_per_rh_percent)
    kappa = speed_ratio_kappa(model.mean_speed_kmh, model.sd_speed_kmh)
    return squeal_probability_complex(mu, model.alpha, model.beta, kappa)


def squeal_probability_simple(
    mu,
    s_crit: float,
    damping_c: float,
    participation_p: float,
    mean_x: float,
    sd_x: float,
):
    """Probability of squeal per axle pass of the simplified model, eq (9).

    With X ~ N(<X>, sigma_X) independent of friction, S = c + mu p**2 X (eq 5) is normal with
    <S> = c + mu p**2 <X> and sigma_S = mu p**2 sigma_X, and eq (8) becomes

    P = 1/2 [1 + erf((S_crit - c) / (sigma_X sqrt2 mu p**2) - <X> / (sigma_X sqrt2))].

    Friction enters only through the first term, so P falls with falling friction when
    S_crit < c, rises when S_crit > c and does not depend on friction when S_crit = c.

    Parameters
    ----------
    mu : array_like
        Friction coefficient [-], > 0.
    s_crit : float
        Critical system damping S_crit [N s/m].
    damping_c : float
        Modal damping c [N s/m].
    participation_p : float
        Modal participation factor p [-].
    mean_x, sd_x : float
        Mean and standard deviation (> 0) of the system parameter X = N f'(xi)/V [N s/m].

    Returns
    -------
    numpy.ndarray or float
        Probability that one axle pass squeals [-].

    >>> round(float(squeal_probability_simple(0.5, 1.0, 1.0, 1.0, 2.0, 1.0)), 5)
    0.02275
    """
    if sd_x <= 0:
        raise ValueError("sd_x must be > 0")
    mu = np.asarray(mu, dtype=float)
    z = (s_crit - damping_c) / (sd_x * SQRT2 * mu * participation_p**2) - mean_x / (SQRT2 * sd_x)
    return ndtr(SQRT2 * z)


def threshold_speed_kmh(mu, model: SquealModel = PAPER_MODEL):
    """Speed V*(mu) = sqrt2 sigma_V (alpha + beta mu) below which a pass squeals [km/h].

    With eq (16) read as exact, eq (11) gives S < 0 exactly when V < V*(mu) (for dX/dV > 0).
    Of ``model`` (default the paper's) it uses alpha, beta and ``sd_speed_kmh``.

    >>> round(float(threshold_speed_kmh(0.6)), 3)
    9.505
    """
    return SQRT2 * model.sd_speed_kmh * (model.alpha + model.beta * np.asarray(mu, dtype=float))
