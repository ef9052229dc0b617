"""The stand-in's speed law: a normal law truncated at 0 km/h with the site's mean and sd, drawn
per axle pass or one speed per train (:mod:`squeal.studies.synthetic`, ``speed_per``).

Per train, a Gaussian copula keeps the law of every pass the truncated normal law: a train
draws a standard normal score z_t and each of its axles the score (between z_t + within e) /
scale (:func:`train_speed_scales`), mapped to a speed by the law's quantile function
(:func:`speed_of_score`). The functions take a ``design`` with ``mean_speed_kmh``,
``sd_speed_kmh`` (and for trains ``within_train_sd_kmh``, ``alpha``, ``beta``), e.g. a
:class:`squeal.studies.synthetic.CampaignDesign`. Everything here describes SYNTHETIC data.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy import optimize, stats
from scipy.special import ndtr, ndtri

from squeal import models
from squeal.models import SQRT2


@lru_cache(maxsize=16)
def truncated_normal_parameters(mean: float, sd: float, lower: float = 0.0):
    """Location and scale of a normal law truncated below at ``lower`` with given mean and sd.

    Solves the truncated-normal moment equations with :func:`scipy.optimize.fsolve`.

    >>> loc, scale = truncated_normal_parameters(37.2, 14.3)
    >>> round(loc, 2), round(scale, 2)
    (36.96, 14.61)
    """
    def moments(x):
        loc, log_scale = x
        scale = np.exp(log_scale)
        law = stats.truncnorm((lower - loc) / scale, np.inf, loc=loc, scale=scale)
        return [law.mean() - mean, law.std() - sd]

    loc, log_scale = optimize.fsolve(moments, [mean, np.log(sd)], xtol=1e-12)
    return float(loc), float(np.exp(log_scale))


def speed_law_cdf(speed_kmh, design):
    """F(v): the share of passes slower than ``speed_kmh`` under the site's speed law (normal,
    truncated below at 0, with the design's mean and sd) [-]; 0 at and below 0 km/h.

    >>> from squeal.studies.synthetic import CampaignDesign
    >>> d = CampaignDesign()
    >>> float(speed_law_cdf(0.0, d)), round(float(speed_law_cdf(37.2, d)), 3)
    (0.0, 0.504)
    """
    loc, scale = truncated_normal_parameters(design.mean_speed_kmh, design.sd_speed_kmh)
    v = np.asarray(speed_kmh, dtype=float)
    f0 = ndtr((0.0 - loc) / scale)
    p = (ndtr((v - loc) / scale) - f0) / (1.0 - f0)
    return np.where(v > 0, p, 0.0)


def train_speed_scales(design) -> tuple[float, float]:
    """(between, within): the spread of the speed law's parent normal between trains and
    within a train [km/h], between^2 + within^2 = scale^2 (``speed_per="train"``).

    A train draws a standard normal score z_t and each of its axles the score
    z = (between z_t + within e) / scale, e ~ N(0, 1) its own; the axle's speed is the quantile
    of the site's truncated law at Phi(z) (:func:`speed_of_score`). So every pass's score is
    standard normal and its speed follows the site's law exactly (mean 37.2, sd 14.3 km/h over
    passes, whatever the split), while the axles of a train differ by ``within_train_sd_kmh``
    in the parent law's units (in km/h about as much for trains above 20 km/h, less for
    slower ones, whose axles the truncation at 0 km/h squeezes together).

    >>> from squeal.studies.synthetic import CampaignDesign
    >>> [round(x, 3) for x in train_speed_scales(CampaignDesign())]
    [14.469, 2.0]
    """
    _, scale = truncated_normal_parameters(design.mean_speed_kmh, design.sd_speed_kmh)
    within = float(design.within_train_sd_kmh)
    if within >= scale:
        raise ValueError(f"within_train_sd_kmh {within:g} must be less than the speed law's "
                         f"parent scale {scale:.4g} km/h")
    return math.sqrt(scale**2 - within**2), within


def speed_of_score(z, design):
    """The speed [km/h] at quantile Phi(z) of the site's truncated speed law: F^-1(Phi(z)),
    accurate in both tails (the inverse of :func:`score_of_speed`).

    >>> from squeal.studies.synthetic import CampaignDesign
    >>> d = CampaignDesign()
    >>> round(float(speed_of_score(0.0, d)), 2), float(speed_of_score(-40.0, d))
    (37.07, 0.0)
    """
    loc, scale = truncated_normal_parameters(design.mean_speed_kmh, design.sd_speed_kmh)
    z = np.asarray(z, dtype=float)
    f0 = ndtr(-loc / scale)
    with np.errstate(divide="ignore"):
        parent = np.where(z > 0, -ndtri(ndtr(-z) * (1.0 - f0)), ndtri(f0 + ndtr(z) * (1.0 - f0)))
    return np.maximum(loc + scale * parent, 0.0)


def score_of_speed(speed_kmh, design):
    """Phi^-1(F(v)): the standard normal score of a speed under the site's truncated law
    (-inf at and below 0 km/h; the inverse of :func:`speed_of_score`)."""
    with np.errstate(divide="ignore"):
        return ndtri(speed_law_cdf(speed_kmh, design))


def train_squeal_probability(mu, score, propensity, design):
    """P(an axle of a train squeals | the train's score z_t, its propensity u_t, the day's
    friction mu) under ``speed_per="train"`` (:func:`train_speed_scales`): the axle's score
    (between z_t + within e)/scale must fall below the score of the train's threshold
    V* + sqrt2 sigma_V u_t, so P = Phi((scale z* - between z_t) / within) (a step for
    ``within`` 0)."""
    _, scale = truncated_normal_parameters(design.mean_speed_kmh, design.sd_speed_kmh)
    between, within = train_speed_scales(design)
    v_star = (models.threshold_speed_kmh(mu, design.model)
              + SQRT2 * design.sd_speed_kmh * np.asarray(propensity, dtype=float))
    z_star = score_of_speed(v_star, design)
    margin = scale * z_star - between * np.asarray(score, dtype=float)
    if within == 0.0:
        return (margin > 0).astype(float)
    with np.errstate(invalid="ignore"):
        return np.where(np.isneginf(z_star), 0.0, ndtr(margin / within))
