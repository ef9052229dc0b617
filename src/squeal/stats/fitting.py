"""Fitting the complex model to daily squeal counts binned by relative humidity (Figure 7).

The paper's field result (its Figure 7 and eq 16) comes from three steps, defined here exactly:

1. **Per day** d: the fraction of axle passes that squealed, p_d = n_squeal_d / n_passes_d, next
   to the day's mean relative humidity H_d [%] (:func:`daily_squeal_fraction`).
2. **Bins** of relative humidity with edges 0, w, 2w, ..., 100 % (w = 10 % in the paper; 100 %
   falls in the last bin; a width that does not divide 100 leaves a narrower last bin). For each
   bin: its number of days n, the mean RH of its days, p_mean = the mean of p_d over its days, and
   the 95 % confidence interval p_mean +- t_{0.975, n-1} s / sqrt(n), s the sample standard
   deviation (ddof = 1) of p_d. Bins with n < 2 have no interval and are left out of fitting and
   of R^2 (:func:`humidity_bins`).
3. **Model** P(H) = 1/2 [1 + erf(alpha + beta mu(H) - kappa)], mu(H) = mu0 + mu1 H (eq 14 by
   default), kappa = <V> / (sqrt2 sigma_V) of the used passes (eq 15); alpha and beta (eq 16) are
   fitted (:func:`fit_squeal_model`) in one of two ways:

   - ``"bins"`` -- least squares of the bin means against P at each bin's mean RH, unweighted, as
     the paper did. For independent days the covariance of the estimate is the sandwich
     (J'J)^-1 J' diag(s_k^2/n_k) J (J'J)^-1: each bin mean carries the variance its own
     confidence interval shows, and the unweighted fit does not pretend those are equal.
   - ``"mle"`` -- maximum likelihood on the daily counts, n_squeal_d ~ Binomial(n_passes_d,
     P(H_d)), a binomial GLM with a probit link (by Fisher scoring, :mod:`squeal.stats.probit`;
     statsmodels' GLM where that does not settle). For independent days, scatter
     beyond the binomial (friction varies for reasons humidity does not capture) is absorbed by
     a quasi-binomial scale, the Pearson chi^2 over its degrees of freedom.

   Days are not independent in the field: wet spells, dry spells and rail-head contamination
   last for days to weeks, so neighbouring days share their departures from the model. When
   the per-day table has dates spanning at least :data:`MIN_JACKKNIFE_MONTHS` calendar months,
   the intervals of both methods therefore come from a delete-one-group jackknife (refit with
   each group of days left out; covariance (G-1)/G sum (theta_g - mean)(theta_g - mean)'),
   which allows for any overdispersion and for correlation within a group, with Student's t
   on G - 1 degrees of freedom (:mod:`squeal.stats.jackknife`). By default (``interval="block"``)
   the groups are blocks of consecutive days as long as the persistence of the day residuals
   requires (:func:`squeal.stats.jackknife.choose_block_days`): calendar months are too short when
   spells outlast them, and their intervals then cover less than they claim (about 93 % for a
   nominal 95 % on the synthetic stand-in, against about 95 % for the chosen blocks:
   ``benchmarks/results/coverage.csv``). ``interval="month"`` keeps the month jackknife,
   ``"days"`` the independent-days covariance (which is kept for comparison in any case).
   The joint region of (alpha, beta) is :mod:`squeal.stats.intervals`'.

   In both, p_model of a bin is the fitted P at the bin's mean RH, and
   ``r2_pearson`` = corr(p_mean, p_model)^2 (the paper's "correlation coefficient squared") and
   ``r2_determination`` = 1 - SS_res / SS_tot are taken over the bins with n >= 2.

Because Phi^-1(P) / sqrt2 = alpha + beta (mu0 + mu1 H) - kappa is linear in H, the data fix only
an intercept and a slope in H; alpha and beta are that pair re-expressed through eq (14), so
their estimates are strongly correlated and their intervals depend on mu0 and mu1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import optimize, stats
from scipy.special import ndtri

from squeal import models, results
from squeal.errors import SquealError
from squeal.models import PAPER_MODEL, SQRT2
from squeal.results import Field, field_values
from squeal.stats import diagnostics, identifiability, intervals, jackknife
from squeal.stats.humiditybins import (
    daily_squeal_fraction,
    humidity_bin_edges,
    humidity_bin_index,
    humidity_bins,
)
from squeal.stats.jackknife import (
    CONFIDENCE,
)

METHODS = ("bins", "mle")
#: How the intervals of alpha and beta are made (``fit_squeal_model(interval=...)``).
INTERVALS = ("block", "month", "days")
#: The interval kind ``fit_squeal_model`` and ``squeal fit`` use unless told.
DEFAULT_INTERVAL = "block"
#: Column of the coefficient table for the target of a fit of synthetic data.
TARGET_COLUMN = "target"
#: Columns of the per-day table this module reads (the ``squeal.io.daytable`` contract).
DAY_COLUMNS = ("n_passes", "n_squeal", "rh_percent")


def squeal_probability_fitted(rh_percent, alpha: float, beta: float, kappa: float,
                              mu_intercept: float = PAPER_MODEL.mu_intercept,
                              mu_slope_per_rh_percent: float =
                              PAPER_MODEL.mu_slope_per_rh_percent):
    """P(H) = 1/2 [1 + erf(alpha + beta mu(H) - kappa)] with mu(H) from eq (14) [-].

    >>> round(float(squeal_probability_fitted(0.0, 1.19, -1.20, 1.8395)), 4)
    0.0264
    """
    mu = models.friction_from_humidity(rh_percent, mu_intercept, mu_slope_per_rh_percent)
    return models.squeal_probability_complex(mu, alpha, beta, kappa)


def r_squared(p_observed, p_model) -> tuple[float, float]:
    """(corr(p_observed, p_model)^2, 1 - SS_res/SS_tot); NaN where undefined.

    >>> [round(r, 4) for r in r_squared([0.1, 0.2, 0.4], [0.12, 0.2, 0.35])]
    [0.9997, 0.9379]
    """
    obs = np.asarray(p_observed, dtype=float)
    mod = np.asarray(p_model, dtype=float)
    if obs.size < 2 or np.ptp(obs) == 0.0:
        return math.nan, math.nan
    ss_res = float(np.sum((obs - mod) ** 2))
    ss_tot = float(np.sum((obs - obs.mean()) ** 2))
    pearson = math.nan if np.ptp(mod) == 0.0 else float(np.corrcoef(obs, mod)[0, 1] ** 2)
    return pearson, 1.0 - ss_res / ss_tot


@dataclass(frozen=True)
class SquealFit(results.Reported):
    """Fitted alpha, beta of eq (16) with their confidence intervals, the bins and R^2.

    ``summary()`` is the report (:class:`squeal.results.Summary`: text, HTML, DataFrame),
    ``as_dict()``/``to_json()`` the same fields as plain values (:data:`FIT_FIELDS`); ``str()``,
    ``_repr_html_`` and ``to_json()`` from :class:`squeal.results.Reported`.

    Attributes
    ----------
    method : str
        ``"bins"`` or ``"mle"``.
    alpha, beta : float
        Estimates [-].
    alpha_ci, beta_ci : tuple of float or None
        Confidence intervals at level ``confidence`` (None when the data leave no degrees of
        freedom, e.g. only two usable bins).
    covariance : numpy.ndarray
        2 x 2 covariance of (alpha, beta) behind the intervals (NaN where undefined).
    se_method : str
        How it was estimated, in words: a delete-one-block or delete-one-month jackknife
        (when the days carry dates and span at least :data:`MIN_JACKKNIFE_MONTHS` calendar
        months; intervals then use Student's t with groups - 1 degrees of freedom) or
        "independent days" (the formulas of the module docstring, normal quantile).
    n_months : int
        Calendar months spanned by a jackknife's days (0 for independent days).
    covariance_independent_days : numpy.ndarray
        The independent-days covariance (kept for comparison).
    interval : str
        ``"block"``, ``"month"`` or ``"days"`` (:data:`INTERVALS`): the kind used.
    n_blocks, block_days, last_block_days : int
        Groups of the jackknife (blocks or months; 0 for independent days) and, for
        ``"block"``, the block length [days] chosen from the data
        (:func:`squeal.stats.jackknife.choose_block_days`) and the length of the last block,
        shorter unless the blocks divide the span (:func:`squeal.stats.jackknife.last_block_days`).
    persistence_c, persistence_phi : float
        The residuals' persistence behind that choice (:func:`squeal.stats.jackknife.persistence`;
        NaN unless ``"block"``).
    kappa : float
        <V>/(sqrt2 sigma_V) used, eq (15) [-].
    bins : pandas.DataFrame
        :func:`humidity_bins` plus ``p_model`` (the fitted P at ``rh_mean``).
    r2_pearson, r2_determination : float
        Over the bins with n_days >= 2.
    dispersion : float
        Pearson chi^2 / (n_days - 2) of the daily counts against the fitted P, sum over days
        of (n_squeal - n P)^2 / (n P (1 - P)) (:func:`squeal.stats.diagnostics.dispersion`): 1 for
        pure binomial scatter, larger when days scatter more (for ``"mle"`` the
        quasi-binomial scale of the fit).
    log_likelihood, aic : float
        Binomial log-likelihood of the daily counts at the fitted P and Akaike's criterion
        with 2 parameters (:func:`squeal.stats.diagnostics.likelihood_diagnostics`).
    dispersion_bin_means : float
        ``"bins"``: Pearson chi^2 / df of the bin means against their own standard errors
        (NaN for ``"mle"``).
    """

    method: str
    alpha: float
    beta: float
    alpha_ci: tuple[float, float] | None
    beta_ci: tuple[float, float] | None
    covariance: np.ndarray
    se_method: str
    n_months: int
    covariance_independent_days: np.ndarray
    kappa: float
    mu_intercept: float
    mu_slope_per_rh_percent: float
    bin_width_percent: float
    confidence: float
    bins: pd.DataFrame
    r2_pearson: float
    r2_determination: float
    dispersion: float
    n_days: int
    n_passes: int
    n_squeal: int
    log_likelihood: float = math.nan
    aic: float = math.nan
    dispersion_bin_means: float = math.nan
    interval: str = "days"
    n_blocks: int = 0
    block_days: int = 0
    last_block_days: int = 0
    persistence_c: float = math.nan
    persistence_phi: float = math.nan
    mu_bar: float = math.nan

    @property
    def interval_df(self) -> float:
        """Degrees of freedom of the intervals' Student t: jackknife groups - 1 (NaN for the
        independent-days covariance, whose intervals use the normal law)."""
        return float(self.n_blocks - 1) if self.n_blocks else math.nan

    @property
    def joint_region(self) -> intervals.JointRegion:
        """The joint region of (alpha, beta) at level ``confidence``
        (:class:`squeal.stats.intervals.JointRegion`)."""
        return intervals.JointRegion(self.alpha, self.beta, self.covariance, self.interval_df,
                                     self.confidence, self.mu_bar)

    def joint_covers(self, alpha: float, beta: float) -> bool | None:
        """Whether the joint region contains (``alpha``, ``beta``); None where undefined."""
        return self.joint_region.covers(alpha, beta)

    def probability(self, rh_percent):
        """The fitted P(squeal per axle pass) at relative humidity ``rh_percent`` [%]."""
        return squeal_probability_fitted(rh_percent, self.alpha, self.beta, self.kappa,
                                         self.mu_intercept, self.mu_slope_per_rh_percent)

    @property
    def alpha_se(self) -> float:
        """Standard error of alpha, sqrt of the covariance behind the intervals [-]."""
        return _sqrt_or_nan(self.covariance[0, 0])

    @property
    def beta_se(self) -> float:
        """Standard error of beta [-]."""
        return _sqrt_or_nan(self.covariance[1, 1])

    @property
    def corr_alpha_beta(self) -> float:
        """Correlation of the alpha and beta estimates (near -1: the data fix an intercept and
        a slope in H, and alpha, beta are that pair re-expressed through eq 14)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return float(self.covariance[0, 1] / (self.alpha_se * self.beta_se))

    def coefficients(self, truth: dict | None = None) -> pd.DataFrame:
        """The coefficient table: estimate, standard error, interval ends, how the interval was
        made; with ``truth`` (the generating values of a simulated campaign, keys ``alpha``,
        ``beta``) a column ``generating value`` beside them, and with ``truth["target"]``
        (``alpha``, ``beta``: what this fit converges to on that campaign's generator,
        :func:`squeal.studies.recovery.closed_form_target`) a column :data:`TARGET_COLUMN`."""
        rows = {}
        for name, ci in (("alpha", self.alpha_ci), ("beta", self.beta_ci)):
            lo, hi = ci or (math.nan, math.nan)
            rows[name] = {"estimate": getattr(self, name), "std err": getattr(self, f"{name}_se"),
                          f"{self.confidence * 100:g} % from": lo, "to": hi}
            if truth is not None:
                value = truth.get(name)
                rows[name]["generating value"] = math.nan if value is None else float(value)
                if truth.get("target") is not None:  # what the fit estimates (synthetic data)
                    rows[name][TARGET_COLUMN] = float(truth["target"][name])
        frame = pd.DataFrame(rows).T
        frame.index.name = "coefficient"
        return frame

    def as_dict(self) -> dict:
        """The fit as plain values (:data:`FIT_FIELDS` and the bins), JSON-ready."""
        out = field_values(self, FIT_FIELDS)
        out["bins"] = self.bins_records()
        return out

    def bins_records(self) -> list[dict]:
        """The bins as JSON-ready dicts (None where a value is undefined)."""
        keys = ("rh_lo", "rh_hi", "n_days", "rh_mean", "p_mean", "ci_lo", "ci_hi", "p_model")
        return [{k: results.plain(int(row[k]) if k == "n_days" else float(row[k]))
                 for k in keys} for row in self.bins.to_dict("records")]

    def bins_table(self, non_empty: bool = False) -> results.Table:
        """The bins as a :class:`squeal.results.Table` ("-" where undefined); with
        ``non_empty`` only the bins that have days."""
        b = self.bins[self.bins["n_days"] > 0] if non_empty else self.bins
        frame = pd.DataFrame({
            "days": b["n_days"].to_numpy(int), "mean RH [%]": b["rh_mean"].to_numpy(),
            "mean p": b["p_mean"].to_numpy(), "95 % CI from": b["ci_lo"].to_numpy(),
            "to": b["ci_hi"].to_numpy(), "model P": b["p_model"].to_numpy()},
            index=pd.Index([f"{lo:g}-{hi:g}" for lo, hi in zip(b["rh_lo"], b["rh_hi"],
                                                                  strict=True)],
                           name="RH bin [%]"))
        caption = ("p = fraction of a day's axle passes that squealed [-], per bin of daily "
                   "mean RH (bins of fewer than 2 days: no interval, not fitted)")
        return results.Table(frame, caption, formats={"mean RH [%]": ".2f", "mean p": ".5f",
                                                      "95 % CI from": ".5f", "to": ".5f",
                                                      "model P": ".5f"})

    def summary(self, truth: dict | None = None, extra=()) -> results.Summary:
        """The report: coefficients, fit statistics (:data:`FIT_FIELDS`), bins; ``truth`` adds
        the generating values, ``extra`` tables after the statistics (a site's accounting)."""
        coef = results.Table(self.coefficients(truth), formats={
            c: ".4f" for c in ("estimate", "std err", f"{self.confidence * 100:g} % from", "to",
                               "generating value", TARGET_COLUMN)})
        stats_table = results.field_table(self, FIT_SUMMARY_FIELDS)
        tables = [coef, stats_table, *extra, self.bins_table()]
        model = (f"P(H) = 1/2[1 + erf(alpha + beta mu(H) - kappa)], mu(H) = "
                 f"{self.mu_intercept:g} + ({self.mu_slope_per_rh_percent:g}) H [H in %RH]")
        notes = [f"model: {model}",
                 f"intervals ({self.confidence * 100:g} %): {self.se_method}"
                 + (f", Student t on {self.interval_df:.0f} degrees of freedom"
                    if self.n_blocks else
                    " (too few calendar months for a jackknife; days are serially "
                    "correlated, so these intervals are likely too narrow)")
                 + (f"; day residuals' persistence: a share {self.persistence_c:.3f} of "
                    f"their variance with lag-one autocorrelation {self.persistence_phi:.3f}"
                    if self.interval == "block" else "")]
        region = self.joint_region
        if region.corners() is not None:
            notes.append(
                f"joint {self.confidence * 100:g} % region of (alpha, beta): |lambda - "
                f"{region.level:.4f}| <= {region.quantile:.3f} x {region.level_se:.4f} and "
                f"|beta - ({self.beta:.4f})| <= {region.quantile:.3f} x {self.beta_se:.4f}, "
                f"lambda = alpha + beta x {self.mu_bar:.4f} (the days' mean friction); "
                "corners " + ", ".join(f"({a:.4f}, {b:.4f})" for a, b in region.corners()))
        title = (f"Fit of eq (16) to daily squeal counts, method {self.method} "
                 f"({_METHOD_NAMES[self.method]})")
        return results.Summary(title, tables, notes)


_METHOD_NAMES = {"bins": "least squares of the bin means, the paper's",
                 "mle": "binomial probit maximum likelihood on the daily counts"}

#: The fields of a fit, in the order of ``as_dict()`` (``squeal fit --json``); the bins follow.
FIT_FIELDS = (
    *jackknife.ESTIMATE_FIELDS,
    *jackknife.INTERVAL_FIELDS,
    Field("joint_region", "joint region of (alpha, beta): corners (alpha, beta)", ".4f",
          get=lambda f: f.joint_region.corners()),
    Field("level", "lambda = alpha + beta mu_bar, the level the joint region uses", ".4f",
          get=lambda f: f.joint_region.level),
    Field("level_se", "standard error of lambda", ".4f", get=lambda f: f.joint_region.level_se),
    Field("mu_bar", "mu_bar, the fitted days' mean friction (eq 14)", ".4f"),
    Field("joint_quantile", "q of the joint region (t at sqrt of the level)", ".3f",
          get=lambda f: f.joint_region.quantile),
    Field("persistence_c", "persistent share of the day residuals' variance", ".3f"),
    Field("persistence_phi", "lag-one autocorrelation of that persistent part", ".3f"),
    Field("n_months", "calendar months of the jackknife", "d"),
    Field("confidence", "interval level", ".2f"),
    Field("kappa", "kappa = <V>/(sqrt2 sd), eq (15)", ".4f", "-"),
    Field("r2_pearson", "R^2 over bins with >= 2 days, Pearson (the paper's)", ".4f"),
    Field("r2_determination", "R^2 over bins with >= 2 days, 1 - SS_res/SS_tot", ".4f"),
    Field("dispersion", "dispersion of daily counts, Pearson chi^2/(n_days - 2)", ".3f"),
    Field("log_likelihood", "log-likelihood of daily counts (binomial)", ".2f"),
    Field("aic", "AIC (2 parameters)", ".2f"),
    Field("dispersion_bin_means", "dispersion of bin means (bins fit)", ".3f"),
    Field("mu_intercept", "mu at 0 % RH, eq (14)", "g"),
    Field("mu_slope_per_rh_percent", "change of mu per % RH, eq (14)", "g", "1/%"),
    Field("bin_width_percent", "bin width", "g", "%RH"),
    Field("n_days", "days fitted", ",d"),
    Field("n_passes_fitted", "passes fitted", ",d", get=lambda f: f.n_passes),
    Field("n_squeal", "squeal events", ",d"),
)
#: The fit statistics of the text/HTML report, in its order (the coefficient table and the
#: notes show the others).
FIT_SUMMARY_FIELDS = tuple({f.key: f for f in FIT_FIELDS}[k] for k in (
    "corr_alpha_beta", "dispersion", "dispersion_bin_means", "log_likelihood", "aic",
    "r2_pearson", "r2_determination", "kappa", "confidence", "n_days", "n_months",
    "n_blocks", "block_days", "last_block_days", "joint_quantile", "n_passes_fitted", "n_squeal"))
SquealFit.FIELDS = FIT_FIELDS
SquealFit.PARTS = ("bins",)


def _sqrt_or_nan(variance) -> float:
    v = float(variance)
    return math.sqrt(v) if math.isfinite(v) and v >= 0.0 else math.nan


def _check_columns(days: pd.DataFrame) -> None:
    missing = [c for c in DAY_COLUMNS if c not in days.columns]
    if missing:
        raise SquealError(f"per-day table lacks column(s): {', '.join(missing)}")


def _check_fittable(days: pd.DataFrame, bin_width_percent: float, mu_slope: float) -> None:
    """Before any estimate: a friction line that changes, and data that can fix alpha and beta
    (:func:`squeal.stats.identifiability.check_identifiable`)."""
    if mu_slope == 0.0:
        raise SquealError("mu slope is 0: friction does not change with humidity, so beta "
                          "cannot be fitted")
    identifiability.check_identifiable(days, bin_width_percent)


def _probit_start(rh, p, mu_intercept, mu_slope, kappa) -> np.ndarray:
    """Starting (alpha, beta) from a straight line through Phi^-1(p)/sqrt2 against mu(H)."""
    mu = models.friction_from_humidity(rh, mu_intercept, mu_slope)
    z = ndtri(np.clip(p, 1e-6, 1.0 - 1e-6)) / SQRT2 + kappa
    beta, alpha = np.polyfit(mu, z, 1) if np.ptp(mu) > 0 else (0.0, float(np.mean(z)))
    return np.array([alpha, beta], dtype=float)


def least_squares_bins(rh, p, kappa, mu_intercept, mu_slope, start=None) -> np.ndarray:
    """(alpha, beta) minimising sum_k (P(rh_k) - p_k)^2 over the given bins."""
    mu = models.friction_from_humidity(rh, mu_intercept, mu_slope)

    def residuals(theta):
        return models.squeal_probability_complex(mu, theta[0], theta[1], kappa) - p

    def jacobian(theta):
        return _bins_jacobian(mu, theta, kappa)

    if start is None:
        start = _probit_start(rh, p, mu_intercept, mu_slope, kappa)
    result = optimize.least_squares(residuals, start, jac=jacobian, method="lm",
                                    xtol=1e-14, ftol=1e-14, gtol=1e-14)
    if not (result.success and np.all(np.isfinite(result.x))):
        raise SquealError(f"the least-squares fit of the bin means did not converge "
                          f"({result.message})")
    return result.x


def _bins_jacobian(mu, theta, kappa) -> np.ndarray:
    eta = SQRT2 * models.erf_argument_complex(mu, theta[0], theta[1], kappa)
    dp = SQRT2 * models.standard_normal_pdf(eta)
    return np.column_stack([dp, dp * mu])


def _fit_bins(bins, kappa, mu_intercept, mu_slope):
    """Least squares of the bin means; covariance for independent days (sandwich)."""
    use = (bins["n_days"] >= 2).to_numpy()
    rh = bins["rh_mean"].to_numpy(float)[use]
    p = bins["p_mean"].to_numpy(float)[use]
    se2 = bins["p_sd"].to_numpy(float)[use] ** 2 / bins["n_days"].to_numpy(float)[use]
    if np.all(p == 0.0):
        raise SquealError("no squeal on any day of the humidity bins with at least 2 days: "
                          "nothing to fit")
    theta = least_squares_bins(rh, p, kappa, mu_intercept, mu_slope)
    mu = models.friction_from_humidity(rh, mu_intercept, mu_slope)
    jac = _bins_jacobian(mu, theta, kappa)
    residual = models.squeal_probability_complex(mu, theta[0], theta[1], kappa) - p
    with np.errstate(invalid="ignore", divide="ignore"):
        bread = np.linalg.pinv(jac.T @ jac)
        covariance = bread @ (jac.T * se2) @ jac @ bread
        dof = use.sum() - 2
        dispersion = float(np.sum(residual**2 / se2) / dof) if dof > 0 else math.nan
    if use.sum() < 3:  # two points, two parameters: an exact fit with no degrees of freedom
        covariance = np.full((2, 2), np.nan)
    return theta, covariance, dispersion


def _fit_mle(days, kappa, mu_intercept, mu_slope, start):
    """(alpha, beta), their quasi-binomial covariance and the Pearson scale of the probit
    maximum likelihood of the daily counts (``"mle"`` of the module docstring), from the bins
    estimate ``start``: by Fisher scoring (:func:`squeal.stats.probit.quasi_binomial_fit`), or by
    statsmodels' GLM where that does not settle (:func:`squeal.stats.probit.glm_fit`)."""
    from squeal.stats import probit

    n_passes = days["n_passes"].to_numpy(float)
    n_squeal = days["n_squeal"].to_numpy(float)
    mu = models.friction_from_humidity(days["rh_percent"].to_numpy(float), mu_intercept,
                                       mu_slope)
    # Probit link: P = Phi(eta), eta = sqrt2 (alpha + beta mu - kappa).
    exog = SQRT2 * np.column_stack([np.ones_like(mu), mu])
    offset = -SQRT2 * kappa
    fit = probit.quasi_binomial_fit(exog, n_passes, n_squeal, offset, start)
    if fit is not None:
        return fit
    # The bins estimate can lie far from the likelihood's maximum (a bin of two days that
    # happened to squeal a lot), where the scoring steps run away; the log-likelihood is
    # concave, so start again from the constant rate (beta = 0), then try the GLM from there.
    rate = np.clip(n_squeal.sum() / n_passes.sum(), 1e-12, 1.0 - 1e-12)
    flat = np.array([float(ndtri(rate)) / SQRT2 + kappa, 0.0])
    fit = probit.quasi_binomial_fit(exog, n_passes, n_squeal, offset, flat)
    return fit if fit is not None else probit.glm_fit(exog, n_passes, n_squeal, offset, flat)


def normal_interval(estimate: float, variance: float, quantile: float):
    """(estimate - q sd, estimate + q sd) for the given variance; None if it is not finite or
    not positive (a variance of 0 -- bin means without scatter, noise-free counts -- measures
    no uncertainty, and an interval of zero width would claim an exact value)."""
    if not (np.isfinite(variance) and variance > 0.0):
        return None
    half = quantile * math.sqrt(variance)
    return (float(estimate - half), float(estimate + half))


def fit_squeal_model(days: pd.DataFrame, kappa: float, method: str = "bins",
                     bin_width_percent: float = 10.0,
                     mu_intercept: float = PAPER_MODEL.mu_intercept,
                     mu_slope_per_rh_percent: float = PAPER_MODEL.mu_slope_per_rh_percent,
                     confidence: float = CONFIDENCE, interval: str = DEFAULT_INTERVAL) -> SquealFit:
    """Fit alpha and beta of eq (16) to a per-day table (see the module docstring).

    Parameters
    ----------
    days : pandas.DataFrame
        Per-day table with ``n_passes``, ``n_squeal`` and ``rh_percent`` [%]; days without
        passes are ignored.
    kappa : float
        <V>/(sqrt2 sigma_V) of the used passes, eq (15) [-].
    method : {"bins", "mle"}
        Least squares of the bin means (the paper's) or binomial-probit maximum likelihood on
        the daily counts with a quasi-binomial (Pearson chi^2) scale.
    bin_width_percent : float
        Width of the humidity bins [%RH].
    mu_intercept, mu_slope_per_rh_percent : float
        mu(H) = mu_intercept + mu_slope_per_rh_percent H, eq (14) by default.
    confidence : float
        Level of the intervals of alpha, beta and of the bin means.
    interval : {"block", "month", "days"}
        How the intervals are made (:data:`INTERVALS`): a delete-one-block jackknife with
        blocks chosen from the data (default), a delete-one-month jackknife, or the
        independent-days covariance; the jackknives need :data:`MIN_JACKKNIFE_MONTHS`
        calendar months of dated days, else the independent-days covariance is used.

    Raises
    ------
    squeal.errors.SquealError
        When the data cannot fix alpha and beta (:mod:`squeal.stats.identifiability`: too few
        squealing or quiet passes, fewer than three bins with at least two days, fewer than
        two bins with both outcomes) or the fit does not converge.
    """
    if method not in METHODS:
        raise SquealError(f"unknown fit method {method!r}; choose one of {', '.join(METHODS)}")
    if interval not in INTERVALS:
        raise SquealError(f"unknown interval {interval!r}; choose one of "
                          f"{', '.join(INTERVALS)}")
    if not math.isfinite(kappa):
        raise SquealError(f"kappa must be finite, got {kappa}")
    mu_slope = float(mu_slope_per_rh_percent)
    _check_columns(days)
    days = days.loc[days["n_passes"] > 0]
    _check_fittable(days, bin_width_percent, mu_slope)
    bins = humidity_bins(days, bin_width_percent, confidence)

    params, cov_days, dispersion_bin_means = _fit_bins(bins, kappa, mu_intercept, mu_slope)
    if method == "mle":
        params, cov_days, _ = _fit_mle(days, kappa, mu_intercept, mu_slope, params)
        dispersion_bin_means = math.nan
    alpha, beta = float(params[0]), float(params[1])

    # Intervals (module docstring): a delete-one-block jackknife, blocks chosen from the
    # residuals' persistence ("block"), or of calendar months ("month"), when the data span
    # enough calendar months; else the independent-days covariance.
    groups, n_months, block = jackknife.jackknife_groups(
        days, interval, squeal_probability_fitted(days["rh_percent"].to_numpy(float), params[0],
                                                  params[1], kappa, mu_intercept, mu_slope))
    estimates = None if groups is None else group_estimates(
        days, method, groups, len(bins), bin_width_percent, kappa, mu_intercept, mu_slope,
        params)
    if estimates is not None:
        covariance = jackknife.covariance(estimates)
        n_blocks = len(estimates)
        quantile = float(stats.t.ppf(0.5 + confidence / 2.0, n_blocks - 1))
        se_method = jackknife.describe(n_blocks, n_months, block)
        interval_kind = "month" if block is None else "block"
    else:
        covariance = cov_days
        quantile = float(stats.norm.ppf(0.5 + confidence / 2.0))
        se_method = "independent days"
        n_months, n_blocks, block, interval_kind = 0, 0, None, "days"
    alpha_ci, beta_ci = (normal_interval(v, covariance[i, i], quantile)
                         for i, v in enumerate((alpha, beta)))

    bins = bins.assign(p_model=squeal_probability_fitted(
        bins["rh_mean"].to_numpy(float), alpha, beta, kappa, mu_intercept, mu_slope))
    used = bins["n_days"] >= 2
    r2_pearson, r2_determination = r_squared(bins.loc[used, "p_mean"], bins.loc[used, "p_model"])
    likelihood = diagnostics.likelihood_diagnostics(days, squeal_probability_fitted(
        days["rh_percent"].to_numpy(float), alpha, beta, kappa, mu_intercept, mu_slope))
    return SquealFit(
        method=method, alpha=alpha, beta=beta,
        alpha_ci=alpha_ci, beta_ci=beta_ci, covariance=covariance, se_method=se_method,
        n_months=n_months, covariance_independent_days=cov_days, kappa=float(kappa),
        mu_intercept=float(mu_intercept),
        mu_slope_per_rh_percent=mu_slope, bin_width_percent=float(bin_width_percent),
        confidence=float(confidence), bins=bins, r2_pearson=r2_pearson,
        interval=interval_kind, n_blocks=n_blocks, mu_bar=float(np.mean(
            models.friction_from_humidity(days["rh_percent"].to_numpy(float), mu_intercept,
                                          mu_slope))),
        block_days=0 if block is None else block.block_days,
        last_block_days=0 if block is None else block.last_block_days,
        persistence_c=math.nan if block is None else block.c,
        persistence_phi=math.nan if block is None else block.phi,
        r2_determination=r2_determination,
        dispersion=likelihood.dispersion, log_likelihood=likelihood.log_likelihood,
        aic=likelihood.aic, dispersion_bin_means=dispersion_bin_means,
        n_days=int(len(days)), n_passes=int(days["n_passes"].sum()),
        n_squeal=int(days["n_squeal"].sum()),
    )


def group_estimates(days, method, groups, n_bins, bin_width_percent, kappa, mu_intercept,
                     mu_slope, params):
    """Leave-one-group-out (alpha, beta) of the fit (:mod:`squeal.stats.jackknife`), None if one
    cannot be fitted."""
    rh_d = days["rh_percent"].to_numpy(float)
    if method == "bins":
        bin_d = humidity_bin_index(rh_d, humidity_bin_edges(bin_width_percent))
        return jackknife.bins_fit_estimates(
            rh_d, daily_squeal_fraction(days), bin_d, groups, n_bins, kappa, mu_intercept,
            mu_slope, params, refit=lambda rh, p: least_squares_bins(
                rh, p, kappa, mu_intercept, mu_slope, params))
    return jackknife.mle_fit_estimates(
        models.friction_from_humidity(rh_d, mu_intercept, mu_slope),
        days["n_passes"].to_numpy(float), days["n_squeal"].to_numpy(float), groups, kappa,
        params)


def kappa_of_used_passes(mean_speed_kmh: float, sd_speed_kmh: float,
                         where: str = "passes") -> float:
    """kappa = <V> / (sqrt2 sigma_V) of eq (15) from the used passes' speed statistics [-];
    a :class:`SquealError` naming ``where`` when the speeds have no spread."""
    mean_kmh, sd_kmh = float(mean_speed_kmh), float(sd_speed_kmh)
    if not (math.isfinite(mean_kmh) and math.isfinite(sd_kmh) and sd_kmh > 0.0):
        raise SquealError(f"{where}: the speeds of the used passes have no spread "
                          f"(mean {mean_kmh:g}, sd {sd_kmh:g} km/h), so kappa (eq 15) is "
                          "undefined")
    return float(models.speed_ratio_kappa(mean_kmh, sd_kmh))


def fit_with_holdout(days: pd.DataFrame, kappa: float, holdout_from, **fit_kwargs):
    """Fit eq (16) to the days before ``holdout_from`` and score the days from it on.

    Parameters
    ----------
    days : pandas.DataFrame
        Per-day table with ``date``.
    kappa : float
        eq (15) [-].
    holdout_from : date-like
        First held-out day.
    **fit_kwargs
        Passed to :func:`fit_squeal_model` (``method``, ``bin_width_percent``,
        ``mu_intercept``, ``mu_slope_per_rh_percent``).

    Returns
    -------
    (SquealFit, squeal.stats.diagnostics.HoldoutScore, pandas.DataFrame, pandas.DataFrame)
        The training fit, the score, the training days and the held-out days (days with
        passes only).
    """
    used = days.loc[days["n_passes"] > 0]
    train, test = diagnostics.split_at_date(used, holdout_from)
    cut = f"{pd.Timestamp(holdout_from):%Y-%m-%d}"
    if len(train) == 0:
        raise SquealError(f"no days before {cut}: nothing to fit (the data start "
                          f"{pd.Timestamp(used['date'].min()):%Y-%m-%d})")
    if len(test) == 0:
        raise SquealError(f"no days from {cut} on: nothing to hold out (the data end "
                          f"{pd.Timestamp(used['date'].max()):%Y-%m-%d})")
    fit = fit_squeal_model(train, kappa, **fit_kwargs)
    p_test = diagnostics.fit_probability(fit, test)
    score = diagnostics.holdout_score(train, test, p_test, holdout_from)
    return fit, score, train, test
