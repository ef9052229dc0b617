"""The recovery study: how well a fit of eq (16) recovers known constants from synthetic campaigns.

A campaign of the paper's size gives one estimate of alpha and beta; this module repeats the
fit on many campaigns of the generator (:mod:`squeal.studies.synthetic`, its fast day-level version)
whose constants are known, and reports, per method, the bias and spread of the estimates and
how often their intervals cover the reference (:func:`parameter_recovery`,
:func:`recovery_summary`). Two references are used in the book: the generating values, and the
*large-campaign limit* -- what the closed form of eq (16) converges to when fitted to the
generator's expected daily counts (:func:`large_campaign_limit`), which isolates the intervals
from the bias that the generator's truncated speed law puts into the closed form. (Which R^2
such campaigns produce: :mod:`squeal.studies.r2study`.) Every campaign here is SYNTHETIC.

:func:`closed_form_target` computes that limit without simulating: by quadrature over the
generator's distribution of days (its seasonal humidity climate, the rain, contamination, rail
temperature and traffic-mix friction terms, and its truncated speed law). It is the *target* a
fit of a synthetic campaign estimates -- the values ``truth.json`` of a synthetic network
records beside the generating ones, and the values the fit's intervals should cover.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Sequence

import numpy as np
import pandas as pd
from scipy import stats
from scipy.special import expit, logit, ndtr

from squeal import models, results
from squeal.cache import memo
from squeal.errors import SquealError
from squeal.stats import fitting, humiditybins, jackknife, probit
from squeal.studies import synthetic

#: Day-to-day friction scatter terms of :class:`squeal.studies.synthetic.CampaignDesign`.
SCATTER_FIELDS = ("contamination_sd", "rain_friction_drop", "rail_temperature_sd",
                  "traffic_mix_sd")


def campaign_days(seed: int, n_days: int = 1096,
                  design: synthetic.CampaignDesign | None = None,
                  dates: bool = True) -> pd.DataFrame:
    """The per-day table of one synthetic campaign (:func:`squeal.studies.synthetic.simulate_days`),
    without its ``date`` column when ``dates`` is False (then the fits use independent-days
    intervals, no month jackknife). With :func:`functools.partial` it is the ``simulate_days``
    argument of the studies below, e.g. ``partial(campaign_days, n_days=365)``."""
    days = synthetic.simulate_days(seed, n_days, design=design)
    return days if dates else days.drop(columns="date")


@memo.memoize
def parameter_recovery(simulate_days: Callable[[int], pd.DataFrame], n_campaigns: int,
                       kappa: float, seed: int = 0, methods=fitting.METHODS,
                       **fit_kwargs) -> pd.DataFrame:
    """Fit many simulated campaigns; one row per campaign and method.

    Parameters
    ----------
    simulate_days : callable
        ``simulate_days(seed) -> per-day table``, one synthetic campaign per seed (for the
        book's result cache, :mod:`squeal.cache.memo`, a ``functools.partial`` of
        :func:`campaign_days`).
    n_campaigns : int
        Number of campaigns (seeds ``seed``, ``seed + 1``, ...).
    kappa : float
        The kappa to fit with [-].
    **fit_kwargs
        Passed to :func:`squeal.stats.fitting.fit_squeal_model`.

    Returns
    -------
    pandas.DataFrame
        Columns ``seed``, ``method``, ``alpha``, ``beta``, their interval ends ``alpha_lo``,
        ``alpha_hi``, ``beta_lo``, ``beta_hi`` (the fit's own intervals) and the same with
        suffix ``_days`` (the independent-days intervals), ``r2_pearson``,
        ``r2_determination``, ``dispersion``. Campaigns that cannot be fitted
        (``SquealError``) are left out; ``len`` then falls short of
        ``n_campaigns * len(methods)``. Score the intervals with :func:`recovery_summary`.
    """
    rows = []
    for s in range(seed, seed + n_campaigns):
        days = simulate_days(s)
        for method in methods:
            try:
                fit = fitting.fit_squeal_model(days, kappa, method=method, **fit_kwargs)
            except SquealError:
                continue
            z = float(stats.norm.ppf(0.5 + fit.confidence / 2.0))
            row = {"seed": s, "method": method, "alpha": fit.alpha, "beta": fit.beta}
            for i, name in enumerate(("alpha", "beta")):
                value = row[name]
                lo, hi = (fit.alpha_ci, fit.beta_ci)[i] or (math.nan, math.nan)
                days_ci = fitting.normal_interval(value, fit.covariance_independent_days[i, i], z)
                lo_d, hi_d = days_ci or (math.nan, math.nan)
                row.update({f"{name}_lo": lo, f"{name}_hi": hi,
                            f"{name}_lo_days": lo_d, f"{name}_hi_days": hi_d})
            row.update({"r2_pearson": fit.r2_pearson, "r2_determination": fit.r2_determination,
                        "dispersion": fit.dispersion})
            rows.append(row)
    return pd.DataFrame(rows)



@dataclasses.dataclass(frozen=True)
class RecoverySummary(results.Reported):
    """Per method: bias and spread of alpha and beta about reference values, and how often the
    intervals cover them; ``to_frame()`` is the table, ``summary()`` the report (``str()``,
    ``_repr_html_`` and ``to_json()`` from :class:`squeal.results.Reported`)."""

    frame: pd.DataFrame
    alpha_ref: float
    beta_ref: float

    FIELDS = (results.Field("alpha_ref", "reference alpha", ".4g"),
              results.Field("beta_ref", "reference beta", ".4g"))
    PARTS = ("methods",)

    def to_frame(self) -> pd.DataFrame:
        """One row per method: ``n_campaigns``, ``{alpha,beta}_bias``, ``_sd``,
        ``_coverage`` (the fit's own intervals), ``_coverage_days`` (the independent-days
        ones) and ``r2_pearson_median``."""
        return self.frame.copy()

    def as_dict(self) -> dict:
        """``{method: {column: value}}`` plus the references, plain values."""
        return results.plain({"alpha_ref": self.alpha_ref, "beta_ref": self.beta_ref,
                              "methods": self.frame.to_dict("index")})

    def summary(self) -> results.Summary:
        """The table with a title naming the references."""
        formats = {c: ("d" if c == "n_campaigns" else ".3f") for c in self.frame.columns}
        frame = self.frame.astype({"n_campaigns": int})
        frame.index.name = "method"
        return results.Summary(
            f"Recovery of alpha = {self.alpha_ref:.4g}, beta = {self.beta_ref:.4g} over "
            "synthetic campaigns", [results.Table(frame, formats=formats)],
            ["bias = mean estimate - reference; sd over campaigns; coverage: share of "
             "campaigns whose interval contains the reference (the fit's own intervals, and "
             "_days: the independent-days ones)"])


def recovery_summary(recovery: pd.DataFrame, alpha_ref: float,
                     beta_ref: float) -> RecoverySummary:
    """Score a :func:`parameter_recovery` table against reference values (see
    :class:`RecoverySummary`)."""
    out = {}
    for method, group in recovery.groupby("method", sort=False):
        row = {"n_campaigns": len(group)}
        for name, ref in (("alpha", alpha_ref), ("beta", beta_ref)):
            row[f"{name}_bias"] = group[name].mean() - ref
            row[f"{name}_sd"] = group[name].std()
            for suffix in ("", "_days"):
                lo, hi = group[f"{name}_lo{suffix}"], group[f"{name}_hi{suffix}"]
                covered = (lo <= ref) & (ref <= hi)
                row[f"{name}_coverage{suffix}"] = covered.mean()
        row["r2_pearson_median"] = group["r2_pearson"].median()
        out[method] = row
    frame = pd.DataFrame(out).T.astype(float).astype({"n_campaigns": int})  # a count, in JSON too
    return RecoverySummary(frame, float(alpha_ref), float(beta_ref))


def interval_widening(recovery: pd.DataFrame, name: str = "beta") -> pd.Series:
    """Per method, the median over campaigns of (the fit's interval width) / (the
    independent-days interval width) of ``name`` [-]."""
    width = recovery[f"{name}_hi"] - recovery[f"{name}_lo"]
    width_days = recovery[f"{name}_hi_days"] - recovery[f"{name}_lo_days"]
    return (width / width_days).groupby(recovery["method"], sort=False).median()


@memo.memoize
def large_campaign_limit(design: synthetic.CampaignDesign, kappa: float, n_days: int,
                         seed: int, methods: Sequence[str] = fitting.METHODS,
                         **fit_kwargs) -> dict:
    """What a fit of the closed form of eq (16) converges to for unlimited data.

    The generator's expected daily counts (passes x its exact probability per pass,
    :func:`squeal.studies.synthetic.squeal_probability_per_pass`, at eq (14)'s friction; no sampling
    noise and no friction scatter) of an ``n_days`` humidity record are fitted by each method.
    Returns ``{method: SquealFit}``.
    """
    long = synthetic.simulate_days(seed=seed, n_days=n_days, design=design)
    mu = models.friction_from_humidity(long["rh_percent"].to_numpy(), design.mu_intercept,
                                       design.mu_slope_per_rh_percent)
    expected = long[["n_passes", "rh_percent"]].assign(
        n_squeal=long["n_passes"] * synthetic.squeal_probability_per_pass(mu, design))
    return {m: fitting.fit_squeal_model(expected, kappa, method=m, **fit_kwargs)
            for m in methods}


def probit_slope_attenuation(beta: float, scatter_sd: float) -> float:
    """Factor 1/sqrt(1 + 2 beta^2 sigma_e^2) by which a normal friction scatter of sd sigma_e
    flattens the probit slope of P = Phi(sqrt2 (alpha + beta mu - kappa)) averaged over it [-].

    >>> round(probit_slope_attenuation(-1.2, 0.05), 4)
    0.9964
    """
    return float(1.0 / math.sqrt(1.0 + 2.0 * beta**2 * scatter_sd**2))


@memo.memoize
def residual_persistence(design: synthetic.CampaignDesign, n_days: int, n_campaigns: int,
                         seed: int = 0, method: str = "mle", month_days: int = 30) -> dict:
    """The persistence of a fit's day residuals over ``n_campaigns`` synthetic campaigns of
    the design (seeds ``seed``, ...), as the block jackknife measures it (the fit's
    ``persistence_c``, ``persistence_phi``, :func:`squeal.stats.jackknife.persistence`): medians
    over
    the campaigns of ``c``, ``phi``, the lag-one autocorrelation ``lag_one`` = c phi, and
    ``month_share``, the share R(``month_days``) of the variance a jackknife of month-long
    blocks keeps (:func:`squeal.stats.jackknife.block_variance_share`). With a scatter term of the
    design set to zero it shows whose persistence the residuals carry.

    >>> p = residual_persistence(synthetic.CampaignDesign(), 730, 2)
    >>> sorted(p), 0.0 <= p["lag_one"] <= p["c"] <= 1.0, 0.0 < p["month_share"] <= 1.0
    (['c', 'lag_one', 'month_share', 'phi'], True, True)
    """
    kappa = float(models.speed_ratio_kappa(design.mean_speed_kmh, design.sd_speed_kmh))
    rows = []
    for s in range(seed, seed + n_campaigns):
        fit = fitting.fit_squeal_model(synthetic.simulate_days(s, n_days, design=design),
                                       kappa, method=method, interval="block")
        c, phi = fit.persistence_c, fit.persistence_phi
        rows.append((c, phi, c * phi, float(jackknife.block_variance_share(month_days, c, phi))))
    c, phi, lag_one, share = np.nanmedian(np.array(rows, dtype=float), axis=0)
    return {"c": float(c), "phi": float(phi), "lag_one": float(lag_one),
            "month_share": float(share)}


def scaled_scatter_design(design: synthetic.CampaignDesign,
                          scale: float) -> synthetic.CampaignDesign:
    """The generator with every day-to-day friction scatter term (:data:`SCATTER_FIELDS`)
    multiplied by ``scale``."""
    return dataclasses.replace(design, **{f: scale * getattr(design, f) for f in SCATTER_FIELDS})


#: Gauss-Hermite nodes per normal variable in :func:`expected_daily_probability`.
QUADRATURE_NODES = 24

#: How :func:`closed_form_target` defines the target (recorded in ``truth.json``).
TARGET_DEFINITION = (
    "large-campaign limit: the alpha, beta of the closed form of eq (16) that the fit converges "
    "to on the generator's expected daily squeal fractions (its truncated speed law and "
    "friction scatter included), by quadrature over its distribution of days "
    "(squeal.studies.recovery.closed_form_target)")


def normal_speed_law_probability(mu, design: synthetic.CampaignDesign):
    """P(squeal per pass) at friction ``mu`` if the generator drew its speeds from the closed
    form's own normal law (mean and sd of the design, not truncated): eq (16) with the design's
    alpha, beta and kappa of eq (15) (:func:`squeal.models.squeal_probability_complex`). Passed
    as ``probability_per_pass`` to the targets below, it turns the truncation off and nothing
    else.

    >>> d = synthetic.CampaignDesign()
    >>> p = float(normal_speed_law_probability(0.5, d))
    >>> p == float(models.squeal_probability_complex(0.5, d.alpha, d.beta,
    ...     models.speed_ratio_kappa(d.mean_speed_kmh, d.sd_speed_kmh)))
    True
    """
    kappa = models.speed_ratio_kappa(design.mean_speed_kmh, design.sd_speed_kmh)
    return models.squeal_probability_complex(mu, design.alpha, design.beta, kappa)


def expected_daily_probability(design: synthetic.CampaignDesign, n_days: int,
                               n_nodes: int = QUADRATURE_NODES,
                               probability_per_pass: Callable | None = None):
    """The generator's days as weighted quadrature nodes: (RH [%], weight, E[P | RH]).

    Computed once per (design, days, nodes) in a process and then handed out again as
    read-only arrays: a site's targets of both methods and of the pooled fit
    (:func:`closed_form_targets`, :func:`pooled_closed_form_target`) use the same nodes.

    Over the campaign's ``n_days`` dates (from ``design.start_date``) each day's RH is
    100 expit(logit(seasonal mean) + x) with the stationary anomaly x ~ N(0, s^2)
    (:func:`squeal.studies.synthetic.daily_mean_rh_percent`; AR(1) persistence changes which days
    follow which, not their distribution), taken at ``n_nodes`` Gauss-Hermite nodes. At each
    node the generator's exact probability per pass (:func:`squeal.studies.synthetic.
    squeal_probability_per_pass`, truncated speed law) is averaged over its friction scatter:
    the rain term -drop (R - p_rain(day)) with R ~ Bernoulli(p_rain), and the normal sum of the
    contamination (AR(1), stationary sd), rail-temperature and traffic-mix terms. The weights
    sum to 1. Traffic does not depend on the weather, so every day weighs the same.
    ``probability_per_pass(mu, design)`` replaces the generator's per-pass probability (e.g.
    :func:`normal_speed_law_probability`, to take the truncated speed law out).

    Returns
    -------
    (rh_percent, weight, probability) : three 1-d arrays of equal length (read-only)
    """
    # the generator's probability function is part of the key (a test may replace it)
    return _expected_daily_probability(design, int(n_days), int(n_nodes),
                                       probability_per_pass
                                       or synthetic.squeal_probability_per_pass)


def _day_nodes(design: synthetic.CampaignDesign, n_days: int, n_nodes: int):
    """The generator's days as quadrature nodes (:func:`expected_daily_probability`): per
    calendar day of year and Gauss-Hermite node of the humidity anomaly, RH [%] (days of year,
    nodes), the days of the campaign on each day of year, the nodes' normal quadrature
    (nodes, weights summing to 1), the rain probability of each day of year and the sd of the
    normal friction scatter terms."""
    dates = synthetic.campaign_dates(design, int(n_days))
    climate = design.climate
    # The days of a year share their season: one row per calendar day of year, weighted.
    day_of_year, days_each = np.unique(dates.day_of_year.to_numpy(), return_counts=True)
    dates = dates[np.unique(dates.day_of_year.to_numpy(), return_index=True)[1]]
    seasonal = synthetic.seasonal_mean_rh_percent(dates, climate) / 100.0
    nodes, node_weights = np.polynomial.hermite_e.hermegauss(n_nodes)
    node_weights = node_weights / node_weights.sum()
    winter = 0.5 * (1 + np.cos(2 * np.pi * (day_of_year - climate.wettest_day_of_year)
                               / 365.25))
    p_rain = design.rain_probability_summer + (
        design.rain_probability_winter - design.rain_probability_summer) * winter
    normal_sd = math.sqrt(design.contamination_sd**2 + design.rail_temperature_sd**2
                          + design.traffic_mix_sd**2)
    rh = 100.0 * expit(logit(seasonal)[:, None] + climate.anomaly_sd_logit * nodes[None, :])
    return rh, days_each, (nodes, node_weights), p_rain, normal_sd


@functools.lru_cache(maxsize=64)
def _expected_daily_probability(design: synthetic.CampaignDesign, n_days: int, n_nodes: int,
                                probability_per_pass):
    rh, days_each, (nodes, node_weights), p_rain, normal_sd = _day_nodes(design, n_days,
                                                                         n_nodes)
    mu = models.friction_from_humidity(rh, design.mu_intercept, design.mu_slope_per_rh_percent)
    probability = np.zeros_like(rh)
    for rained, p_state in ((1.0, p_rain), (0.0, 1.0 - p_rain)):
        shift = -design.rain_friction_drop * (rained - p_rain)
        for e, w in zip(nodes, node_weights, strict=True):
            probability += (p_state * w)[:, None] * probability_per_pass(
                mu + shift[:, None] + normal_sd * e, design)
    weight = days_each[:, None] * node_weights[None, :] / days_each.sum()
    out = rh.ravel(), weight.ravel(), probability.ravel()
    for array in out:
        array.setflags(write=False)  # shared by every later call with the same arguments
    return out


def closed_form_target(design: synthetic.CampaignDesign, n_days: int, method: str = "mle",
                       bin_width_percent: float = 10.0, kappa: float | None = None,
                       min_expected_days: float = 2.0,
                       probability_per_pass: Callable | None = None) -> tuple[float, float]:
    """(alpha, beta) that a fit of a synthetic campaign of ``n_days`` converges to as its
    sampling noise vanishes: the fit of the closed form of eq (16), by ``method``, to the
    generator's expected daily squeal fractions (:func:`expected_daily_probability`).

    The design's alpha and beta generate the data, but through a speed law truncated at 0 km/h
    (and a friction that scatters about eq (14)), so the closed form -- a normal speed law --
    does not reproduce the generator's probabilities exactly, and its best fit differs from the
    generating values. This is what the fit estimates and what its intervals should cover.

    Parameters
    ----------
    design : squeal.studies.synthetic.CampaignDesign
    n_days : int
        Length of the campaign [days] (its dates weigh the seasons).
    method : {"mle", "bins"}
        "mle": probit maximum likelihood (every day weighs the same); "bins": least squares of
        the bin means of ``bin_width_percent`` bins, each bin that holds on average at least
        ``min_expected_days`` days of the campaign (a fit uses the bins with >= 2 days).
    kappa : float, optional
        The kappa fitted with; default: eq (15) of the design's mean and sd of speed (which
        the truncated law keeps).
    probability_per_pass : callable, optional
        ``(mu, design) -> P`` in place of the generator's (:func:`expected_daily_probability`);
        :func:`normal_speed_law_probability` turns the truncation off.

    >>> a, b = closed_form_target(synthetic.CampaignDesign(), 1096)
    >>> round(a, 3), round(b, 3)
    (1.232, -1.294)
    """
    if method not in fitting.METHODS:
        raise SquealError(f"unknown fit method {method!r}; choose one of "
                          f"{', '.join(fitting.METHODS)}")
    if kappa is None:
        kappa = float(models.speed_ratio_kappa(design.mean_speed_kmh, design.sd_speed_kmh))
    rh, weight, probability = expected_daily_probability(
        design, n_days, probability_per_pass=probability_per_pass)
    mu0, mu1 = design.mu_intercept, design.mu_slope_per_rh_percent
    start = np.array([design.alpha, design.beta], dtype=float)
    if method == "mle":
        theta = _probit_limit(models.friction_from_humidity(rh, mu0, mu1), weight, probability,
                              kappa, start)
    else:
        edges = humiditybins.humidity_bin_edges(bin_width_percent)
        index = humiditybins.humidity_bin_index(rh, edges)
        n_bins = len(edges) - 1
        share = np.bincount(index, weight, n_bins)
        use = share * n_days >= min_expected_days
        if use.sum() < 2:
            raise SquealError(f"a campaign of {n_days} days has {int(use.sum())} humidity "
                              f"bin(s) of {min_expected_days:g} or more days on average: no "
                              "target for the bins fit")
        rh_mean = np.bincount(index, weight * rh, n_bins)[use] / share[use]
        p_mean = np.bincount(index, weight * probability, n_bins)[use] / share[use]
        theta = fitting.least_squares_bins(rh_mean, p_mean, kappa, mu0, mu1, start=start)
    return float(theta[0]), float(theta[1])


#: The blur of the threshold is sampled at this many speeds per width in
#: :func:`passes_target` [-], over this many widths either side of the threshold.
PASSES_TARGET_STEPS_PER_WIDTH = 3
PASSES_TARGET_WIDTHS = 9.0
#: Gauss-Hermite nodes of the humidity anomaly in :func:`passes_target` (24 give the same
#: target to 1e-14).
PASSES_TARGET_NODES = 12

#: How :func:`passes_target` defines the pass-level fit's target (recorded in ``truth.json``).
PASSES_TARGET_DEFINITION = (
    "large-campaign limit of the pass-level fit: the alpha, beta of the probit of squeal on "
    "speed and humidity (its midpoint V*(H)) that the fit converges to on the generator's "
    "passes, by quadrature over its days and speed law (squeal.studies.recovery.passes_target)")


def passes_target(design: synthetic.CampaignDesign, n_days: int,
                  n_nodes: int = PASSES_TARGET_NODES) -> tuple[float, float]:
    """(alpha, beta) that the pass-level fit (:func:`squeal.stats.passfit.fit_passes`) of a
    synthetic campaign of ``n_days`` converges to as its sampling noise vanishes.

    A pass of speed V on a day of humidity H squeals when V < V*(mu(H) + e) + sqrt2 sigma_V u,
    e the day's friction scatter and u its train's propensity (0 unless the design has one).
    The normal parts of e (contamination, rail temperature, traffic mix) and u make the probit
    P(squeal | V, H) = Phi((alpha + beta (mu(H) + r) - V/(sqrt2 sigma_V)) / s) given the rain
    term r, s^2 = beta^2 s_e^2 + s_u^2; the rain term (a two-point law whose probability
    follows the season, as humidity does) mixes two such probits, which is not one probit, so
    the fit's midpoint need not be the generating V*. The limit is the probit maximum
    likelihood on these probabilities, weighted by the speed law's density (the site's
    truncated law, which per train and per axle alike is the law of every pass) and by the
    generator's days (:func:`expected_daily_probability`'s nodes), sampled over
    :data:`PASSES_TARGET_WIDTHS` widths either side of each threshold (beyond, a pass's
    contribution is below 1e-22). With no rain term it is the generating (alpha, beta)
    exactly. The written speeds' 0.1 km/h resolution is left out.

    >>> a, b = passes_target(synthetic.CampaignDesign(rain_friction_drop=0.0), 1096)
    >>> round(a, 6), round(b, 6)
    (1.19, -1.2)
    """
    rh, days_each, (nodes, node_weights), p_rain, normal_sd = _day_nodes(design, n_days,
                                                                         n_nodes)
    alpha, beta = design.alpha, design.beta
    blur = math.sqrt(beta**2 * normal_sd**2 + design.train_propensity_sd**2)
    if blur == 0.0:
        raise SquealError("the generator's threshold has no normal blur (no friction scatter "
                          "or propensity): the pass-level probit has no limit")
    scale_v = fitting.SQRT2 * design.sd_speed_kmh
    width = scale_v * blur  # of the threshold in km/h
    mu = models.friction_from_humidity(rh, design.mu_intercept, design.mu_slope_per_rh_percent)
    weight_day = (days_each[:, None] * node_weights[None, :] / days_each.sum()).ravel()
    shifts = [(-design.rain_friction_drop * (1.0 - p_rain), p_rain),
              (design.rain_friction_drop * p_rain, 1.0 - p_rain)]
    centres = [(alpha + beta * (mu + r[:, None])).ravel() for r, _ in shifts]
    lo, hi = np.minimum(*centres), np.maximum(*centres)
    step = width / PASSES_TARGET_STEPS_PER_WIDTH
    n_steps = int(np.ceil((np.max(hi - lo) * scale_v + 2 * PASSES_TARGET_WIDTHS * width)
                          / step))
    offsets = (np.arange(n_steps) + 0.5) * step
    speed = scale_v * lo[:, None] - PASSES_TARGET_WIDTHS * width + offsets[None, :]
    loc, scale = synthetic.truncated_normal_parameters(design.mean_speed_kmh,
                                                       design.sd_speed_kmh)
    density = np.where(speed > 0, models.standard_normal_pdf((speed - loc) / scale)
                       / (scale * ndtr(loc / scale)), 0.0)
    probability = np.zeros_like(speed)
    for (_, p_state), centre in zip(shifts, centres, strict=True):
        probability += np.repeat(p_state, rh.shape[1])[:, None] * ndtr(
            (centre[:, None] - speed / scale_v) / blur)
    weight = (weight_day[:, None] * density * step).ravel()
    h = np.broadcast_to(rh.ravel()[:, None], speed.shape).ravel()
    x = np.column_stack([np.ones_like(h), speed.ravel(), h])
    keep = weight > 0
    start = np.array([(alpha + beta * design.mu_intercept) * scale_v / width, -1.0 / width,
                      beta * design.mu_slope_per_rh_percent * scale_v / width])
    theta, last_step = probit.fisher_scoring(x[keep], weight[keep] / weight.sum(),
                                             (weight * probability.ravel())[keep]
                                             / weight.sum(), 0.0, start, None, 50,
                                             tolerance=1e-12, merge=False)
    if not last_step < 1e-10:
        raise SquealError("the large-campaign limit of the pass-level fit did not converge")
    c0, c_v, c_h = theta
    beta_t = -c_h / (c_v * scale_v * design.mu_slope_per_rh_percent)
    return float(-c0 / (c_v * scale_v) - beta_t * design.mu_intercept), float(beta_t)


def _probit_limit(mu, weight, probability, kappa, start, iterations: int = 50) -> np.ndarray:
    """(alpha, beta) maximising sum w [p log P + (1 - p) log(1 - P)], P = Phi(sqrt2 (alpha +
    beta mu - kappa)): the probit MLE's limit on expected fractions ``probability``, by Fisher
    scoring (:func:`squeal.stats.probit.fisher_scoring`, fractional counts weight x probability)."""
    x = fitting.SQRT2 * np.column_stack([np.ones_like(mu), mu])
    return _probit_limit_design(x, weight, probability, kappa, start, iterations)


def _probit_limit_design(x, weight, probability, kappa, start, iterations: int = 50):
    """:func:`_probit_limit` for a design matrix ``x`` (already times sqrt2) and ``kappa``
    a number or one per row."""
    theta, last_step = probit.fisher_scoring(x, weight, weight * probability,
                                             -fitting.SQRT2 * kappa, start, None, iterations,
                                             tolerance=1e-13)
    if not last_step < 1e-13:
        raise SquealError("the large-campaign limit of the probit fit did not converge")
    return theta


def pooled_closed_form_target(designs: dict, n_days: dict, kappa: dict | None = None,
                              probability_per_pass: Callable | None = None
                              ) -> tuple[float, dict]:
    """(beta, {site: alpha}) that the pooled fit (:func:`squeal.stats.pooled.fit_pooled`: one beta,
    an alpha per site, probit maximum likelihood) converges to on a synthetic network whose
    sites have the generator designs ``designs`` (site -> CampaignDesign) over ``n_days``
    (site -> days), as :func:`closed_form_target` does for one site. Each site's days weigh by
    its mean axle passes a day (the likelihood counts passes); ``kappa`` (site -> kappa)
    defaults to eq (15) of each design's speed law. Where the sites' betas differ, this is the
    one beta the pooled model can estimate. ``probability_per_pass`` as for
    :func:`closed_form_target`."""
    sites = list(designs)
    kappa = kappa or {s: float(models.speed_ratio_kappa(d.mean_speed_kmh, d.sd_speed_kmh))
                      for s, d in designs.items()}
    blocks = []
    for k, s in enumerate(sites):
        d = designs[s]
        rh, weight, probability = expected_daily_probability(
            d, n_days[s], probability_per_pass=probability_per_pass)
        mu = models.friction_from_humidity(rh, d.mu_intercept, d.mu_slope_per_rh_percent)
        x = np.zeros((mu.size, len(sites) + 1))
        x[:, k], x[:, -1] = 1.0, mu
        blocks.append((fitting.SQRT2 * x, weight * n_days[s] * d.axle_passes_per_day,
                       probability, np.full(mu.size, kappa[s])))
    x, weight, probability, kappas = (np.concatenate(b) for b in zip(*blocks, strict=True))
    theta = np.array([*(designs[s].alpha for s in sites),
                      np.mean([designs[s].beta for s in sites])])
    theta = _probit_limit_design(x, weight / weight.sum(), probability, kappas, theta)
    return float(theta[-1]), {s: float(theta[k]) for k, s in enumerate(sites)}


def closed_form_targets(design: synthetic.CampaignDesign, n_days: int,
                        bin_width_percent: float = 10.0) -> dict:
    """Both methods' :func:`closed_form_target`, as ``truth.json`` records it:
    ``{"mle": {"alpha", "beta"}, "bins": {"alpha", "beta", "bin_width_percent"},
    "mu_intercept", "mu_slope_per_rh_percent", "kappa", "n_days", "definition"}`` (eq (14)'s
    constants and the kappa the targets assume a fit uses); ``bins`` is None for a campaign
    too short to have two bins of two days on average. ``passes``: the pass-level fit's
    target (:func:`passes_target`, with its own ``definition``), None where it has none."""
    out: dict = {"definition": TARGET_DEFINITION, "mu_intercept": design.mu_intercept,
                 "mu_slope_per_rh_percent": design.mu_slope_per_rh_percent,
                 "kappa": float(models.speed_ratio_kappa(design.mean_speed_kmh,
                                                         design.sd_speed_kmh)),
                 "n_days": int(n_days)}
    for method in fitting.METHODS:
        try:
            a, b = closed_form_target(design, n_days, method, bin_width_percent)
        except SquealError:  # too short a campaign for the bins fit: no bins target
            out[method] = None
            continue
        out[method] = {"alpha": round(a, 6), "beta": round(b, 6)}
    if out["bins"] is not None:
        out["bins"]["bin_width_percent"] = float(bin_width_percent)
    try:
        a, b = passes_target(design, n_days)
        out["passes"] = {"alpha": round(a, 6), "beta": round(b, 6),
                         "definition": PASSES_TARGET_DEFINITION}
    except SquealError:  # a threshold without blur: no pass-level limit
        out["passes"] = None
    return out
