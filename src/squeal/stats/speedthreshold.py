"""The complex model's speed threshold, tested pass by pass (``squeal check-speed``).

Read literally, the complex model says more than daily counts can show. With eq (16) taken as
exact, eq (11) gives S < 0 -- squeal -- exactly when the pass is slower than

    V*(H) = sqrt2 sigma_V (alpha + beta mu(H))    (squeal.physics.models.threshold_speed_kmh)

(about 9.5 km/h at 0 % RH and 15 km/h at 100 % RH with the paper's constants): every squealing
pass is slower than V*, every slower pass squeals. The daily counts only see P(V < V*); a site
that records each pass's speed can test the threshold itself:

1. the share of squealing passes *faster* than V*(H) of their day (0 under the literal model;
   day-to-day friction scatter e about eq (14) blurs the threshold by about sqrt2 sigma_V |beta|
   sd(e) km/h, so a small share);
2. a probit of squeal on speed and humidity, P = Phi(c0 + c_V V + c_H H), whose coefficients the
   model pins down: the threshold rises with humidity at dV*/dH = sqrt2 sigma_V beta mu1
   [km/h per %RH], which must equal -c_H / c_V, and the transition is sharp, of width
   1/|c_V| km/h -- a few km/h, not the tens of km/h over which speeds spread.

On the book's synthetic stand-in both hold by construction (it generates squeal as V < V*(mu_d)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from squeal import models
from squeal.errors import SquealError
from squeal.models import PAPER_MODEL, SQRT2
from squeal.results import Field, Reported, Summary, field_table, field_values
from squeal.stats import identifiability

#: Resolution of the speeds squeal.studies.synthetic writes (it rounds each pass's speed to 0.1 km/h
#: after deciding squeal on the exact speed) [km/h].
STANDIN_SPEED_RESOLUTION_KMH = 0.1


@dataclass(frozen=True)
class SpeedThresholdCheck(Reported):
    """The pass-level test of the speed threshold (module docstring); ``str()``,
    ``_repr_html_`` and ``to_json()`` from :class:`squeal.results.Reported`.

    Attributes
    ----------
    n_passes, n_squeal : int
        Passes (on days with humidity) and squealing passes used.
    alpha, beta, sd_speed_kmh : float
        The model whose threshold is tested (alpha, beta of eq 16; sigma_V [km/h]).
    share_squeal_above : float
        Share of squealing passes faster than V*(H) of their day [-].
    share_passes_below : float
        Share of all passes slower than V*(H) [-] (the model's P, pooled).
    v_star_min_kmh, v_star_max_kmh : float
        V*(H) over the days' humidities [km/h].
    probit : dict
        ``const``, ``per_kmh`` (c_V), ``per_rh_percent`` (c_H) and their ``se_*``.
    threshold_slope_kmh_per_rh : float
        -c_H / c_V from the probit [km/h per %RH].
    model_threshold_slope_kmh_per_rh : float
        sqrt2 sigma_V beta mu1 [km/h per %RH].
    transition_width_kmh : float
        1 / |c_V| [km/h].
    """

    n_passes: int
    n_squeal: int
    alpha: float
    beta: float
    sd_speed_kmh: float
    share_squeal_above: float
    share_passes_below: float
    v_star_min_kmh: float
    v_star_max_kmh: float
    probit: dict
    threshold_slope_kmh_per_rh: float
    model_threshold_slope_kmh_per_rh: float
    transition_width_kmh: float

    def as_dict(self) -> dict:
        """The values of :data:`SPEED_CHECK_FIELDS` (the probit's coefficients and standard
        errors as ``c0``, ``c_v``, ``c_h``, ``c0_se``, ...), undefined values None."""
        return field_values(self, SPEED_CHECK_FIELDS)

    def summary(self) -> Summary:
        """The check as a :class:`squeal.results.Summary` (one table of
        :data:`SPEED_CHECK_FIELDS`)."""
        notes = ["V*(H) = sqrt2 sigma_V (alpha + beta mu(H)); the literal complex model: every "
                 "squealing pass is slower than V*, and -c_H/c_V equals the model's slope"]
        return Summary("Speed threshold of the complex model, pass by pass",
                       [field_table(self, SPEED_CHECK_FIELDS)], notes=notes)


#: The fields of a :class:`SpeedThresholdCheck`: its report and its ``as_dict()`` (``c0``,
#: ``c_v``, ``c_h``: its ``probit``'s ``const``, ``per_kmh``, ``per_rh_percent``; ``*_se`` their
#: standard errors).
SPEED_CHECK_FIELDS = (
    Field("alpha", "alpha (eq 16)", ".3f"),
    Field("beta", "beta (eq 16)", ".3f"),
    Field("sd_speed_kmh", "sigma_V", ".2f", "km/h"),
    Field("v_star_min_kmh", "V*(H), lowest over the days", ".2f", "km/h"),
    Field("v_star_max_kmh", "V*(H), highest over the days", ".2f", "km/h"),
    Field("n_passes", "passes on days with humidity", ",d"),
    Field("n_squeal", "squealing passes", ",d"),
    Field("share_squeal_above", "squealing passes faster than V*(H) (literal model: 0)",
          ".4f"),
    Field("share_passes_below", "all passes slower than V*(H)", ".4f"),
    Field("c0", "probit c0", ".3f", get=lambda r: r.probit["const"]),
    Field("c_v", "probit c_V", ".4f", "per km/h", get=lambda r: r.probit["per_kmh"]),
    Field("c_h", "probit c_H", ".5f", "per %RH", get=lambda r: r.probit["per_rh_percent"]),
    Field("c0_se", "  standard error of c0", ".3f", get=lambda r: r.probit["se_const"]),
    Field("c_v_se", "  standard error of c_V", ".4f", "per km/h",
          get=lambda r: r.probit["se_per_kmh"]),
    Field("c_h_se", "  standard error of c_H", ".5f", "per %RH",
          get=lambda r: r.probit["se_per_rh_percent"]),
    Field("threshold_slope_kmh_per_rh", "threshold slope -c_H/c_V", ".4f", "km/h per %RH"),
    Field("model_threshold_slope_kmh_per_rh", "model: sqrt2 sigma_V beta mu1", ".4f",
          "km/h per %RH"),
    Field("transition_width_kmh", "transition width 1/|c_V|", ".2f", "km/h"),
)
SpeedThresholdCheck.FIELDS = SPEED_CHECK_FIELDS


def rh_of_each_pass(day: np.ndarray, weather_days: pd.DataFrame) -> np.ndarray:
    """The daily mean RH [%] of each pass's local day (``day``: days since 1970-01-01);
    NaN where the day has no humidity."""
    dates = pd.DatetimeIndex(weather_days["date"]).normalize()
    lookup = pd.Series(weather_days["rh_percent"].to_numpy(float),
                       index=(dates - pd.Timestamp("1970-01-01")).days)
    return lookup.reindex(np.asarray(day)).to_numpy(float)


def probit_fit(y, exog) -> tuple[np.ndarray, np.ndarray]:
    """Maximum-likelihood probit of 0/1 outcomes ``y`` on ``exog`` (columns), by
    :func:`scipy.optimize.minimize` (trust-region Newton with the exact gradient and Hessian
    of the probit log-likelihood; hundreds of thousands of passes in well under a second,
    where statsmodels' generic fitters take many seconds). Returns the coefficients and their
    covariance (inverse of the observed information).

    >>> rng = np.random.default_rng(0)
    >>> x = rng.normal(size=20000)
    >>> y = rng.normal(size=x.size) < 0.5 - 2.0 * x
    >>> c, cov = probit_fit(y, np.column_stack([np.ones_like(x), x]))
    >>> [round(float(v), 1) for v in c]
    [0.5, -2.0]
    """
    from scipy import optimize
    from scipy.special import log_ndtr, ndtri

    y = np.asarray(y, dtype=bool)
    x_raw = np.asarray(exog, dtype=float)
    # Newton converges in a few steps on centred, scaled columns; map back at the end.
    centre = np.where(np.ptp(x_raw, axis=0) > 0, x_raw.mean(axis=0), 0.0)
    spread = np.where(np.ptp(x_raw, axis=0) > 0, x_raw.std(axis=0), 1.0)
    x = (x_raw - centre) / spread
    q = np.where(y, 1.0, -1.0)
    log_pdf_const = -0.5 * math.log(2.0 * math.pi)
    cache: dict = {}

    def parts(theta):
        key = theta.tobytes()
        if key not in cache:
            cache.clear()
            eta = x @ theta
            log_cdf = log_ndtr(q * eta)
            lam = q * np.exp(log_pdf_const - 0.5 * eta**2 - log_cdf)  # q phi / Phi(q eta)
            cache[key] = (eta, log_cdf, lam)
        return cache[key]

    def negative_ll(theta):
        return -float(np.sum(parts(theta)[1]))

    def gradient(theta):
        return -(parts(theta)[2] @ x)

    def hessian(theta):
        eta, _, lam = parts(theta)
        return (x * (lam * (lam + eta))[:, None]).T @ x

    start = np.zeros(x.shape[1])
    start[np.ptp(x_raw, axis=0) == 0] = float(ndtri(np.clip(np.mean(y), 1e-6, 1 - 1e-6)))
    with np.errstate(all="ignore"):
        result = optimize.minimize(negative_ll, start, jac=gradient, hess=hessian,
                                   method="trust-exact", options={"gtol": 1e-6})
    theta_s = np.asarray(result.x, dtype=float)
    if not np.all(np.isfinite(theta_s)):
        raise SquealError("the probit of squeal on speed and humidity did not converge")
    # eta = sum_j theta_s_j (x_j - c_j)/s_j = x_raw @ A theta_s with A = T below
    transform = np.diag(1.0 / spread)
    constant = np.ptp(x_raw, axis=0) == 0
    transform[constant, :] -= (centre / spread)[None, :]
    theta = transform @ theta_s
    try:
        covariance = transform @ np.linalg.inv(hessian(theta_s)) @ transform.T
    except np.linalg.LinAlgError:
        covariance = np.full((x.shape[1], x.shape[1]), np.nan)
    return theta, covariance


def check_speed_threshold(speed_kmh, squeal, rh_percent, alpha: float, beta: float,
                          sd_speed_kmh: float, mu_intercept: float = PAPER_MODEL.mu_intercept,
                          mu_slope_per_rh_percent: float = PAPER_MODEL.mu_slope_per_rh_percent,
                          ) -> SpeedThresholdCheck:
    """Test the speed threshold on passes (module docstring).

    Parameters
    ----------
    speed_kmh : array_like
        Speed of each pass [km/h].
    squeal : array_like of bool
        Whether each pass squealed.
    rh_percent : array_like
        Daily mean RH of each pass's day [%].
    alpha, beta : float
        eq (16), e.g. fitted to the site's daily counts.
    sd_speed_kmh : float
        sigma_V of the passes [km/h].
    """
    v = np.asarray(speed_kmh, dtype=float)
    s = np.asarray(squeal, dtype=bool)
    h = np.asarray(rh_percent, dtype=float)
    if not (v.shape == s.shape == h.shape) or v.size == 0:
        raise SquealError("need one speed, squeal flag and humidity per pass")
    n_squeal = int(s.sum())
    if n_squeal == 0 or n_squeal == v.size:
        raise SquealError("the speed check needs both squealing and quiet passes")
    identifiability.check_event_counts(n_squeal, v.size, n_predictors=2,
                                       what="the speed check's probit in speed and humidity")
    mu = models.friction_from_humidity(h, mu_intercept, mu_slope_per_rh_percent)
    v_star = models.threshold_speed_kmh(
        mu, PAPER_MODEL.replace(alpha=alpha, beta=beta, sd_speed_kmh=sd_speed_kmh))
    c, cov = probit_fit(s, np.column_stack([np.ones_like(v), v, h]))
    se = np.sqrt(np.diag(cov))
    probit = {"const": float(c[0]), "per_kmh": float(c[1]), "per_rh_percent": float(c[2]),
              "se_const": float(se[0]), "se_per_kmh": float(se[1]),
              "se_per_rh_percent": float(se[2])}
    return SpeedThresholdCheck(
        n_passes=int(v.size), n_squeal=n_squeal, alpha=float(alpha), beta=float(beta),
        sd_speed_kmh=float(sd_speed_kmh),
        share_squeal_above=float(np.mean(v[s] > v_star[s])),
        share_passes_below=float(np.mean(v < v_star)),
        v_star_min_kmh=float(v_star.min()), v_star_max_kmh=float(v_star.max()),
        probit=probit,
        threshold_slope_kmh_per_rh=float(-c[2] / c[1]),
        model_threshold_slope_kmh_per_rh=float(SQRT2 * sd_speed_kmh * beta
                                               * mu_slope_per_rh_percent),
        transition_width_kmh=float(1.0 / abs(c[1])),
    )


def local_day_of_timestamps(timestamps) -> np.ndarray:
    """Days since 1970-01-01 of the local calendar day of tz-aware time stamps."""
    local = pd.DatetimeIndex(timestamps).tz_localize(None).normalize()
    return np.asarray((local - pd.Timestamp("1970-01-01")).days)


def check_synthetic_campaign(campaign, alpha: float, beta: float,
                             speed_resolution_kmh: float = STANDIN_SPEED_RESOLUTION_KMH
                             ) -> tuple[SpeedThresholdCheck, float, float]:
    """:func:`check_speed_threshold` on a :class:`squeal.studies.synthetic.Campaign` (SYNTHETIC),
    and
    the generator's own threshold at the *hidden* friction mu_d: the share of squealing passes
    faster than V*(mu_d) of their calendar day, and the share faster than V* of both their
    calendar day and the day before (a train that runs past midnight keeps the friction of the
    day it started on), allowing for the half-step of the written speeds' resolution (the
    generator decides squeal on the exact speed and writes it to 0.1 km/h): 0 by construction."""
    p = campaign.passes
    day = local_day_of_timestamps(p["timestamp"])
    rh = rh_of_each_pass(day, campaign.weather)
    speed = p["speed_kmh"].to_numpy(float)
    squeal = p["squeal"].to_numpy(bool)
    check = check_speed_threshold(speed, squeal, rh, alpha, beta, float(np.std(speed, ddof=1)),
                                  campaign.design.mu_intercept,
                                  campaign.design.mu_slope_per_rh_percent)
    hidden = campaign.days[["date", "mu"]].rename(columns={"mu": "rh_percent"})
    mu_d = rh_of_each_pass(day, hidden)  # the same day lookup, carrying mu instead of RH
    v_star = models.threshold_speed_kmh(mu_d, campaign.design.model)
    mu_before = rh_of_each_pass(day - 1, hidden)
    v_star_before = models.threshold_speed_kmh(mu_before, campaign.design.model)
    slack = 0.5 * speed_resolution_kmh
    v = speed[squeal] - slack
    above = speed[squeal] > v_star[squeal]
    above_both = (v > v_star[squeal]) & ~(v < v_star_before[squeal])
    return check, float(np.mean(above)), float(np.mean(above_both))
