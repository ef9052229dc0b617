"""The pooled model of a network: one humidity response beta, one alpha per site.

The paper's eq (16) has two parameters. Across a network the humidity physics -- how friction
follows humidity (eq 14) and how squeal follows friction (beta) -- is assumed shared, while the
site geometry (curve radius, rail profile, traffic) moves the intercept alpha. So for site s and
day d (eqs 8, 12, 13, 16):

    n_squeal_sd ~ Binomial(n_passes_sd, P_sd),
    P_sd = 1/2 [1 + erf(alpha_s + beta mu(H_sd) - kappa_s)]
         = Phi(sqrt2 (alpha_s + beta mu(H_sd) - kappa_s)),

with mu(H) = mu0 + mu1 H (eq 14) and kappa_s = <V>_s / (sqrt2 sigma_V,s) of the site's used
passes (eq 15). It is fitted by probit maximum likelihood (a binomial GLM, statsmodels) on the
daily counts of all sites at once, with a quasi-binomial (Pearson chi^2) scale, as the one-site
``"mle"`` fit of :mod:`squeal.stats.fitting`. Intervals (``interval``) come, when the network spans
at least :data:`squeal.stats.jackknife.MIN_JACKKNIFE_MONTHS` calendar months, from a
delete-one-group
jackknife whose groups are stretches of the calendar across all sites together (every site's
days of a group left out together, so weather shared between sites is allowed for), with
Student's t on groups - 1 degrees of freedom:

- ``"block"`` (the default): blocks of b calendar days, b chosen by
  :func:`squeal.stats.jackknife.choose_block_days` from the persistence of the network's day
  residuals -- each calendar day's sum over sites of the Pearson residuals at the pooled fit
  (the pooled estimate's score is a sum over sites, so this is the day series whose persistence
  its variance feels; shared weather included);
- ``"month"``: calendar months;
- ``"days"``: the GLM covariance (independent days, normal quantile), also the fallback.

Coverage of beta's 95 % intervals of the pooled target
(:func:`squeal.studies.recovery.pooled_closed_form_target`) over 2000 SYNTHETIC three-year networks
of
the site designs of ``squeal simulate --sites 3``
(:func:`squeal.studies.coverage.pooled_interval_study`,
``benchmarks/results/coverage_pooled.csv``): block 95.0 %, month 93.1 %, days 67.8 % (Monte
Carlo standard errors 0.5, 0.6, 1.0; median block 129 days, 9 blocks).

That the sites share beta is an ASSUMPTION of the pooled model; :func:`fit_pooled` does not test
it. The per-site fits are the check: compare their betas with the pooled one.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from squeal import models
from squeal.cache import memo
from squeal.errors import SquealError
from squeal.models import PAPER_MODEL, SQRT2
from squeal.results import Field, Reported, Summary, Table, field_table, field_values
from squeal.stats import jackknife, probit


@dataclass(frozen=True)
class PooledFit(Reported):
    """Common beta and per-site alpha of the pooled model, with intervals.

    Attributes
    ----------
    sites : list of str
    alpha : dict
        Site -> alpha_s. ``alpha_ci`` site -> (lo, hi) or None.
    beta : float
        The common beta; ``beta_ci`` its interval.
    kappa : dict
        Site -> kappa_s used (eq 15).
    se_method : str
    interval : str
        ``"block"``, ``"month"`` or ``"days"`` (module docstring).
    n_blocks, block_days, last_block_days : int
        Groups of the jackknife (blocks or months; 0 for ``"days"``), the block length [days]
        and the length of the last block, shorter unless the blocks divide the span (both 0
        unless ``"block"``); ``interval_df`` the t's degrees of freedom.
    n_months : int
    dispersion : float
        Pearson chi^2 / df of the daily counts.
    n_days, n_passes, n_squeal : int
    """

    sites: list
    alpha: dict
    alpha_ci: dict
    beta: float
    beta_ci: tuple | None
    kappa: dict
    covariance: np.ndarray
    se_method: str
    interval: str
    n_blocks: int
    block_days: int
    last_block_days: int
    n_months: int
    dispersion: float
    confidence: float
    mu_intercept: float
    mu_slope_per_rh_percent: float
    n_days: int
    n_passes: int
    n_squeal: int

    @property
    def interval_df(self) -> float:
        """Degrees of freedom of the intervals' Student t: jackknife groups - 1 (NaN for the
        GLM covariance, whose intervals use the normal law)."""
        return float(self.n_blocks - 1) if self.n_blocks else math.nan

    @property
    def beta_ci_width(self) -> float:
        return math.nan if self.beta_ci is None else self.beta_ci[1] - self.beta_ci[0]

    def to_frame(self) -> pd.DataFrame:
        """One row per parameter: ``parameter, site, estimate, ci_lo, ci_hi``."""
        rows = [{"parameter": "beta", "site": "(all)", "estimate": self.beta,
                 "ci_lo": (self.beta_ci or (math.nan, math.nan))[0],
                 "ci_hi": (self.beta_ci or (math.nan, math.nan))[1]}]
        for s in self.sites:
            lo, hi = self.alpha_ci[s] or (math.nan, math.nan)
            rows.append({"parameter": "alpha", "site": s, "estimate": self.alpha[s],
                         "ci_lo": lo, "ci_hi": hi})
        return pd.DataFrame(rows)

    def as_dict(self) -> dict:
        """JSON-ready (the ``pooled`` object of ``squeal fit --by site --json``;
        :data:`POOLED_FIELDS`)."""
        return field_values(self, POOLED_FIELDS)

    def coefficient_table(self) -> Table:
        """beta and each site's alpha: estimate, interval, the site's kappa."""
        def row(estimate, ci, kappa):
            lo, hi = ci or (math.nan, math.nan)
            return {"estimate": estimate, f"{self.confidence * 100:g} % from": lo, "to": hi,
                    "kappa": kappa}

        frame = pd.DataFrame([row(self.beta, self.beta_ci, math.nan)]
                             + [row(self.alpha[s], self.alpha_ci[s], self.kappa[s])
                                for s in self.sites],
                             index=pd.Index(["beta", *(f"alpha[{s}]" for s in self.sites)],
                                            name="coefficient"))
        return Table(frame, formats={c: ".4f" for c in frame.columns})

    def summary(self) -> Summary:
        """The estimates, for a person (:class:`squeal.results.Summary`: text, HTML,
        ``to_frame()``)."""
        notes = [f"model: {POOLED_MODEL}", f"intervals ({self.confidence * 100:g} %): "
                 f"{self.se_method}"]
        return Summary(f"Pooled fit over {len(self.sites)} sites: one beta, one alpha per "
                       "site", [self.coefficient_table(),
                                field_table(self, POOLED_SUMMARY_FIELDS)], notes)



POOLED_MODEL = ("P_sd = 1/2[1 + erf(alpha_s + beta mu(H_sd) - kappa_s)], common beta, one "
                "alpha per site (probit MLE, quasi-binomial scale)")

#: The fields of a pooled fit, in the order of ``as_dict()`` (``squeal fit --by site --json``).
POOLED_FIELDS = (
    Field("model", "model", get=lambda f: POOLED_MODEL),
    Field("beta", "beta", ".4f"),
    Field("beta_ci", "interval of beta", ".4f"),
    Field("alpha", "alpha of each site", ".4f",
          get=lambda f: {s: f.alpha[s] for s in f.sites}),
    Field("alpha_ci", "interval of each site's alpha", ".4f",
          get=lambda f: {s: f.alpha_ci[s] for s in f.sites}),
    Field("kappa", "kappa of each site", ".4f", get=lambda f: {s: f.kappa[s] for s in f.sites}),
    *jackknife.INTERVAL_FIELDS,
    Field("n_months", "calendar months of the jackknife", "d"),
    Field("dispersion", "dispersion of daily counts, Pearson chi^2/df", ".3f"),
    Field("confidence", "interval level", ".2f"),
    Field("mu_intercept", "mu at 0 % RH, eq (14)", "g"),
    Field("mu_slope_per_rh_percent", "change of mu per % RH, eq (14)", "g", "1/%"),
    Field("n_sites", "sites", "d", get=lambda f: len(f.sites)),
    Field("n_days", "site-days fitted", ",d"),
    Field("n_passes", "passes fitted", ",d"),
    Field("n_squeal", "squeal events", ",d"),
)
#: The statistics of the text/HTML report (the coefficient table and notes show the others).
POOLED_SUMMARY_FIELDS = tuple({f.key: f for f in POOLED_FIELDS}[k] for k in (
    "dispersion", "confidence", "mu_intercept", "mu_slope_per_rh_percent", "n_sites", "n_days",
    "n_months", "interval", "n_blocks", "block_days", "last_block_days", "interval_df", "n_passes",
    "n_squeal"))
PooledFit.FIELDS = POOLED_FIELDS


def _design(frames: Mapping[str, pd.DataFrame], kappa: Mapping[str, float], mu0: float,
            mu1: float):
    sites = list(frames)
    parts = []
    for k, s in enumerate(sites):
        d = frames[s]
        d = d.loc[d["n_passes"] > 0]
        parts.append(pd.DataFrame({"k": k, "date": pd.to_datetime(d["date"]),
                                   "n": d["n_passes"].to_numpy(float),
                                   "y": d["n_squeal"].to_numpy(float),
                                   "mu": models.friction_from_humidity(d["rh_percent"], mu0, mu1),
                                   "kappa": float(kappa[s])}))
    data = pd.concat(parts, ignore_index=True)
    x = np.zeros((len(data), len(sites) + 1))
    x[np.arange(len(data)), data["k"].to_numpy()] = SQRT2
    x[:, -1] = SQRT2 * data["mu"].to_numpy()
    offset = -SQRT2 * data["kappa"].to_numpy()
    return sites, data, x, offset


def _glm_fit(data, x, offset, start=None):
    from statsmodels.genmod import families
    from statsmodels.genmod.generalized_linear_model import GLM
    from statsmodels.tools.sm_exceptions import PerfectSeparationWarning

    n = data["n"].to_numpy()
    model = GLM(data["y"].to_numpy() / n, x, offset=offset, var_weights=n,
                family=families.Binomial(link=families.links.Probit()))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PerfectSeparationWarning)
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            result = model.fit(start_params=start, scale="X2", maxiter=100)
        except (np.linalg.LinAlgError, ValueError) as err:
            raise SquealError(f"the pooled maximum-likelihood fit failed: {err}") from None
    params = np.asarray(result.params, float)
    if not (result.converged and np.all(np.isfinite(params))):
        raise SquealError("the pooled maximum-likelihood fit did not converge")
    return params, np.asarray(result.cov_params(), float), float(result.scale)


def _jackknife(x, n, y, offset, group, theta, iterations: int = 8):
    """The pooled fit with each group (calendar month or block) left out in turn, by Fisher
    scoring from the full-data estimate (:func:`squeal.stats.probit.fisher_scoring`, as
    :mod:`squeal.stats.fitting` does for one site); None if a refit does not converge or leaves a
    site without days."""
    n_groups = int(group.max()) + 1
    keep = group[None, :] != np.arange(n_groups)[:, None]  # row g: every day but group g's
    site_cols = x[:, :-1] != 0
    if not all(site_cols[k].any(axis=0).all() for k in keep):
        return None
    estimates, last_step = probit.fisher_scoring(x, n, y, offset, theta, keep, iterations)
    return estimates if last_step < 1e-8 else None


def network_block(data: pd.DataFrame, x, offset, params) -> jackknife.BlockChoice:
    """The block of the pooled block jackknife (module docstring): chosen by
    :func:`squeal.stats.jackknife.choose_block_days` from each calendar day's sum over sites of the
    Pearson residuals at the pooled fit ``params``."""
    from scipy.special import ndtr

    p = ndtr(x @ params + offset)
    r = jackknife.pearson_residuals(data["n"], data["y"], p)
    offsets = jackknife.day_offsets(data)
    day_sum = np.bincount(offsets, weights=r)
    seen = np.bincount(offsets) > 0
    return jackknife.choose_block_days(np.flatnonzero(seen), day_sum[seen])


#: Interval kinds of :func:`fit_pooled` (module docstring); the first is the default.
INTERVALS = ("block", "month", "days")


@memo.memoize
def fit_pooled(frames: Mapping[str, pd.DataFrame], kappa: Mapping[str, float],
               mu_intercept: float = PAPER_MODEL.mu_intercept,
               mu_slope_per_rh_percent: float = PAPER_MODEL.mu_slope_per_rh_percent,
               confidence: float = jackknife.CONFIDENCE, interval: str = "block") -> PooledFit:
    """Fit the pooled model (module docstring) to per-site day tables.

    Parameters
    ----------
    frames : mapping site -> per-day table
        ``date``, ``n_passes``, ``n_squeal``, ``rh_percent`` of each site.
    kappa : mapping site -> float
        kappa_s of eq (15) from each site's used passes.
    interval : {"block", "month", "days"}
        How the intervals are made (module docstring).
    """
    if interval not in INTERVALS:
        raise SquealError(f"interval must be one of {', '.join(INTERVALS)}, got {interval!r}")
    if len(frames) < 1:
        raise SquealError("the pooled fit needs at least one site")
    sites, data, x, offset = _design(frames, kappa, mu_intercept, mu_slope_per_rh_percent)
    if data["y"].sum() == 0 or (data["y"] == data["n"]).all():
        raise SquealError("the pooled fit needs days with and without squeal")
    params, cov, scale = _glm_fit(data, x, offset)
    month = jackknife.calendar_month_index(data)
    n_months = int(month.max()) + 1
    group, block, kind = None, None, "days"
    if interval != "days" and n_months >= jackknife.MIN_JACKKNIFE_MONTHS:
        if interval == "month":
            group, kind = month, "month"
        else:
            block = network_block(data, x, offset, params)
            group = jackknife.block_index(jackknife.day_offsets(data), block.block_days)
            kind = "block"
        estimates = _jackknife(x, data["n"].to_numpy(), data["y"].to_numpy(), offset, group,
                               params)
        if estimates is None:
            group, block, kind = None, None, "days"
    n_groups = 0
    if group is not None:
        n_groups = len(estimates)
        cov = jackknife.covariance(estimates)
        quantile = float(stats.t.ppf(0.5 + confidence / 2.0, n_groups - 1))
        se_method = jackknife.describe(n_groups, n_months, block)
    else:
        n_months = 0
        quantile = float(stats.norm.ppf(0.5 + confidence / 2.0))
        se_method = "GLM covariance (independent days)"

    def interval(i):
        v = cov[i, i]
        if not np.isfinite(v):
            return None
        h = quantile * math.sqrt(v)
        return (float(params[i] - h), float(params[i] + h))

    return PooledFit(
        sites=sites, alpha={s: float(params[k]) for k, s in enumerate(sites)},
        alpha_ci={s: interval(k) for k, s in enumerate(sites)},
        beta=float(params[-1]), beta_ci=interval(len(sites)),
        kappa={s: float(kappa[s]) for s in sites}, covariance=cov, se_method=se_method,
        interval=kind, n_blocks=n_groups, block_days=0 if block is None else block.block_days,
        last_block_days=0 if block is None else block.last_block_days,
        n_months=n_months, dispersion=scale, confidence=float(confidence),
        mu_intercept=float(mu_intercept), mu_slope_per_rh_percent=float(mu_slope_per_rh_percent),
        n_days=len(data), n_passes=int(data["n"].sum()), n_squeal=int(data["y"].sum()))
