"""Rival models of the daily squeal counts, compared by likelihood (``squeal compare``).

The paper's evidence for its model is R^2 between ten bin means and the fitted curve. Any
smooth curve through ten points that rise with humidity gets a similar R^2; what can tell
models apart is the likelihood of the daily counts, penalised for the parameters each model
spends, and its skill on days it was not fitted to. The rivals here, each fitted by maximum
likelihood to the same per-day table (``n_passes``, ``n_squeal``, ``rh_percent``, ``date``):

- ``complex`` -- the paper's model, P = Phi(sqrt2 (alpha + beta mu(H) - kappa)) with mu(H) of
  eq (14) and kappa measured (eq 15): 2 parameters (alpha, beta). Binomial daily counts.
- ``complex_bins`` -- the same curve at the paper's own estimate, least squares of the bin
  means (:func:`squeal.stats.fitting.fit_squeal_model` with ``"bins"``), scored on the daily counts.
- ``constant`` -- one rate for every day: 1 parameter.
- ``probit`` -- a generic probit in H, P = Phi(a + b H): 2 parameters. Because mu(H) is linear
  in H, this is the complex model re-parametrised (b = sqrt2 beta mu1, a = sqrt2 (alpha +
  beta mu0 - kappa)): the two have the same maximum likelihood, and no daily data can tell the
  paper's mechanism from a generic probit trend.
- ``logistic`` -- a generic logistic in H, P = 1/(1 + exp(-(a + b H))): 2 parameters.
- ``curvature`` -- the complex model with the structural-damping term of the eq (16) family
  (chapter "Simple versus complex model"): P = Phi(sqrt2 (alpha + beta mu - gamma/mu - kappa)),
  3 parameters. gamma = 0 is the paper's model; the physics asks gamma >= 0, the fit leaves it
  free so that the data say what they can.
- ``beta_binomial`` -- the complex model's mean with beta-binomial daily counts: the day's
  rate scatters about P with intra-day correlation rho, Var k = n P (1 - P) (1 + (n - 1) rho);
  3 parameters (alpha, beta, rho). Fitted with :func:`scipy.optimize.minimize`.

The generalised linear models (every one but ``beta_binomial``) are fitted with statsmodels'
binomial GLM (probit or logit link, the day's passes as variance weights). Every score is a
function of the table and the model's P of each day (:mod:`squeal.stats.diagnostics`):
log-likelihood
(each model's own distribution of the daily counts, binomial coefficient included), AIC =
2 q - 2 ll, the Pearson dispersion, QAIC = 2 q - 2 ll / c (c the dispersion of the largest
binomial model, the usual allowance for overdispersion when ranking binomial models), the
holdout gain (log-likelihood of the held-out days minus that of the training days' constant
rate) and R^2 of the bin means (:func:`squeal.stats.fitting.r_squared`).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np
import pandas as pd
from scipy import optimize, special, stats

from squeal import models, results
from squeal.cache import memo
from squeal.errors import SquealError
from squeal.models import PAPER_MODEL, SQRT2
from squeal.stats import diagnostics, fitting, humiditybins, identifiability

#: The rivals, in the order of the table.
RIVALS = ("complex", "complex_bins", "constant", "probit", "logistic", "curvature",
          "beta_binomial")
#: How each is described in a table.
RIVAL_LABELS = {
    "complex": "complex model (eq 16), MLE",
    "complex_bins": "complex model, bins least squares (paper's)",
    "constant": "constant rate",
    "probit": "probit in H",
    "logistic": "logistic in H",
    "curvature": "complex + curvature gamma/mu",
    "beta_binomial": "complex, beta-binomial counts",
}
#: Rivals with binomial daily counts (ranked together by QAIC).
BINOMIAL_RIVALS = ("complex", "complex_bins", "constant", "probit", "logistic", "curvature")


@dataclass(frozen=True)
class RivalFit:
    """One rival fitted to a per-day table.

    Attributes
    ----------
    name : str
        One of :data:`RIVALS`.
    params : dict
        The fitted parameters by name.
    n_params : int
        Parameters fitted (kappa and eq 14 are inputs, not fitted).
    probability : callable
        ``probability(rh_percent) -> P`` [-].
    rho : float
        Intra-day correlation of the beta-binomial (0 for binomial rivals).
    """

    name: str
    params: dict
    n_params: int
    probability: Callable
    rho: float = 0.0
    extra: dict = field(default_factory=dict)

    def daily_log_likelihood(self, days: pd.DataFrame) -> np.ndarray:
        """The log-probability of each day's count under this model [-]."""
        p = self.probability(days["rh_percent"].to_numpy(float))
        if self.rho == 0.0:
            return diagnostics.daily_log_likelihood(days, p)
        return beta_binomial_logpmf(days["n_squeal"].to_numpy(float),
                                    days["n_passes"].to_numpy(float), p, self.rho)

    def log_likelihood(self, days: pd.DataFrame) -> float:
        return float(np.sum(self.daily_log_likelihood(days)))

    def dispersion(self, days: pd.DataFrame) -> float:
        """Pearson chi^2 / (days - q) with this model's own variance of the counts [-]."""
        n = days["n_passes"].to_numpy(float)
        k = days["n_squeal"].to_numpy(float)
        p = self.probability(days["rh_percent"].to_numpy(float))
        variance = n * p * (1.0 - p) * (1.0 + (n - 1.0) * self.rho)
        df = len(n) - self.n_params
        return float(np.sum((k - n * p) ** 2 / variance) / df) if df > 0 else math.nan


def beta_binomial_logpmf(k, n, p, rho):
    """log P(k) of a beta-binomial count with mean n p and intra-class correlation rho [-]
    (shape parameters a = p (1 - rho)/rho, b = (1 - p)(1 - rho)/rho; scipy.stats.betabinom)."""
    scale = (1.0 - rho) / rho
    return stats.betabinom.logpmf(k, n, p * scale, (1.0 - p) * scale)


def beta_binomial_ll_gradient(k, n, p, dp_deta, mu, rho) -> np.ndarray:
    """Gradient of sum_i log P(k_i) (:func:`beta_binomial_logpmf`) over (alpha, beta,
    logit rho), with P_i = Phi(eta_i), eta_i = sqrt2 (alpha + beta mu_i - kappa) (eq 16) and
    ``dp_deta`` = dP_i/d(alpha) = sqrt2 phi(eta_i).

    With s = (1 - rho)/rho, a = P s, b = (1 - P) s and psi the digamma function,
    d log P(k)/da = psi(k + a) - psi(a) + psi(a + b) - psi(n + a + b), likewise for b with
    n - k; then d/dP = s (d/da - d/db), d/ds = P d/da + (1 - P) d/db and ds/d(logit rho) = -s.
    Exact where the forward differences BFGS would otherwise take have errors of about 1e-8
    (tested against central differences).
    """
    scale = (1.0 - rho) / rho
    a, b = p * scale, (1.0 - p) * scale
    common = special.digamma(a + b) - special.digamma(n + a + b)
    d_a = special.digamma(k + a) - special.digamma(a) + common
    d_b = special.digamma(n - k + b) - special.digamma(b) + common
    d_alpha = scale * (d_a - d_b) * dp_deta
    return np.array([np.sum(d_alpha), np.sum(d_alpha * mu),
                     -scale * np.sum(p * d_a + (1.0 - p) * d_b)])


def _glm(days: pd.DataFrame, exog: np.ndarray, link: str, offset=None, start=None):
    from statsmodels.genmod import families
    from statsmodels.genmod.generalized_linear_model import GLM
    from statsmodels.tools.sm_exceptions import PerfectSeparationWarning

    n = days["n_passes"].to_numpy(float)
    k = days["n_squeal"].to_numpy(float)
    links = {"probit": families.links.Probit(), "logit": families.links.Logit()}
    model = GLM(k / n, exog, family=families.Binomial(link=links[link]), offset=offset,
                var_weights=n)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PerfectSeparationWarning)
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            result = model.fit(start_params=start, maxiter=100)
            if not result.converged:
                result = model.fit(start_params=result.params, method="newton", maxiter=200,
                                   disp=False)
        except (np.linalg.LinAlgError, ValueError) as err:
            raise SquealError(f"a rival model's fit failed: {err}") from None
    params = np.asarray(result.params, dtype=float)
    if not np.all(np.isfinite(params)):
        raise SquealError("a rival model's fit did not converge")
    return params, np.asarray(result.cov_params(), dtype=float)


def _mu(rh, mu_intercept, mu_slope):
    return models.friction_from_humidity(rh, mu_intercept, mu_slope)


def fit_complex(days, kappa, mu_intercept=PAPER_MODEL.mu_intercept,
                mu_slope_per_rh_percent=PAPER_MODEL.mu_slope_per_rh_percent) -> RivalFit:
    """The paper's model by binomial maximum likelihood (probit GLM with offset -sqrt2 kappa)."""
    mu = _mu(days["rh_percent"], mu_intercept, mu_slope_per_rh_percent)
    exog = SQRT2 * np.column_stack([np.ones_like(mu), mu])
    theta, cov = _glm(days, exog, "probit", offset=np.full_like(mu, -SQRT2 * kappa))
    alpha, beta = float(theta[0]), float(theta[1])
    return RivalFit("complex", {"alpha": alpha, "beta": beta}, 2,
                    lambda rh: fitting.squeal_probability_fitted(
                        rh, alpha, beta, kappa, mu_intercept, mu_slope_per_rh_percent),
                    extra={"covariance": cov})


def fit_complex_bins(days, kappa, bin_width_percent=10.0, mu_intercept=PAPER_MODEL.mu_intercept,
                     mu_slope_per_rh_percent=PAPER_MODEL.mu_slope_per_rh_percent) -> RivalFit:
    """The paper's curve at the least-squares estimate of the bin means."""
    fit = fitting.fit_squeal_model(days, kappa, "bins", bin_width_percent, mu_intercept,
                                   mu_slope_per_rh_percent)
    return RivalFit("complex_bins", {"alpha": fit.alpha, "beta": fit.beta}, 2, fit.probability)


def fit_constant(days) -> RivalFit:
    rate = diagnostics.squeal_fraction(days)
    return RivalFit("constant", {"p": rate}, 1, lambda rh: np.full(np.shape(rh), rate))


#: The generic trends in H, P = F(a + b H): rival -> (link F^-1 of the binomial GLM, F).
TRENDS_IN_H = {"probit": ("probit", special.ndtr), "logistic": ("logit", special.expit)}


def fit_trend_in_h(days, name: str) -> RivalFit:
    """A generic trend in H, P = F(a + b H), 2 parameters: the binomial GLM of the daily counts
    on (1, H) with link F^-1 (:data:`TRENDS_IN_H`: ``"probit"``, F = Phi; ``"logistic"``, F the
    logistic function)."""
    link, inverse_link = TRENDS_IN_H[name]
    rh = days["rh_percent"].to_numpy(float)
    theta, _ = _glm(days, np.column_stack([np.ones_like(rh), rh]), link)
    a, b = float(theta[0]), float(theta[1])
    return RivalFit(name, {"a": a, "b_per_rh_percent": b}, 2,
                    lambda h: inverse_link(a + b * np.asarray(h, dtype=float)))


def fit_curvature(days, kappa, mu_intercept=PAPER_MODEL.mu_intercept,
                  mu_slope_per_rh_percent=PAPER_MODEL.mu_slope_per_rh_percent) -> RivalFit:
    """P = Phi(sqrt2 (alpha + beta mu - gamma / mu - kappa)): a probit GLM in (1, mu, -1/mu)."""
    mu = _mu(days["rh_percent"], mu_intercept, mu_slope_per_rh_percent)
    if np.any(mu <= 0.0):
        raise SquealError("the curvature rival needs mu(H) > 0 on every day (eq 14 line gives "
                          f"{mu.min():g})")
    exog = SQRT2 * np.column_stack([np.ones_like(mu), mu, -1.0 / mu])
    theta, cov = _glm(days, exog, "probit", offset=np.full_like(mu, -SQRT2 * kappa))
    alpha, beta, gamma = (float(t) for t in theta)

    def probability(rh):
        m = _mu(rh, mu_intercept, mu_slope_per_rh_percent)
        return special.ndtr(SQRT2 * (alpha + beta * m - gamma / m - kappa))

    return RivalFit("curvature", {"alpha": alpha, "beta": beta, "gamma": gamma}, 3,
                    probability, extra={"covariance": cov})


def fit_beta_binomial(days, kappa, mu_intercept=PAPER_MODEL.mu_intercept,
                      mu_slope_per_rh_percent=PAPER_MODEL.mu_slope_per_rh_percent,
                      start: RivalFit | None = None) -> RivalFit:
    """The complex model's P with beta-binomial counts, by maximum likelihood over
    (alpha, beta, logit rho) (:func:`scipy.optimize.minimize`, BFGS); ``extra["covariance"]``
    is the inverse of the numerical Hessian of -ll, for (alpha, beta, logit rho)."""
    from statsmodels.tools.numdiff import approx_hess3

    n = days["n_passes"].to_numpy(float)
    k = days["n_squeal"].to_numpy(float)
    mu = _mu(days["rh_percent"], mu_intercept, mu_slope_per_rh_percent)
    start = start or fit_complex(days, kappa, mu_intercept, mu_slope_per_rh_percent)
    p0 = start.probability(days["rh_percent"].to_numpy(float))
    phi = float(np.sum((k - n * p0) ** 2 / (n * p0 * (1 - p0))) / max(len(n) - 2, 1))
    rho0 = min(max((phi - 1.0) / max(n.mean() - 1.0, 1.0), 1e-6), 0.5)

    def negative_ll(theta):
        p = special.ndtr(SQRT2 * (theta[0] + theta[1] * mu - kappa))
        p = np.clip(p, 1e-300, 1.0 - 1e-16)
        return -float(np.sum(beta_binomial_logpmf(k, n, p, special.expit(theta[2]))))

    def gradient(theta):
        eta = SQRT2 * (theta[0] + theta[1] * mu - kappa)
        p = np.clip(special.ndtr(eta), 1e-300, 1.0 - 1e-16)
        return -beta_binomial_ll_gradient(k, n, p, SQRT2 * models.standard_normal_pdf(eta),
                                          mu, special.expit(theta[2]))

    x0 = np.array([start.params["alpha"], start.params["beta"], special.logit(rho0)])
    with np.errstate(all="ignore"):
        result = optimize.minimize(negative_ll, x0, jac=gradient, method="BFGS",
                                   options={"gtol": 1e-6, "maxiter": 500})
        if not np.all(np.isfinite(result.x)):
            raise SquealError("the beta-binomial fit did not converge")
        hessian = approx_hess3(result.x, negative_ll)
    try:
        covariance = np.linalg.inv(hessian)
    except np.linalg.LinAlgError:
        covariance = np.full((3, 3), np.nan)
    alpha, beta, rho = float(result.x[0]), float(result.x[1]), float(special.expit(result.x[2]))
    return RivalFit("beta_binomial", {"alpha": alpha, "beta": beta, "rho": rho}, 3,
                    lambda rh: fitting.squeal_probability_fitted(
                        rh, alpha, beta, kappa, mu_intercept, mu_slope_per_rh_percent),
                    rho=rho, extra={"covariance": covariance, "converged": bool(result.success)})


def fit_rivals(days: pd.DataFrame, kappa: float, names=RIVALS, bin_width_percent: float = 10.0,
               mu_intercept: float = PAPER_MODEL.mu_intercept,
               mu_slope_per_rh_percent: float = PAPER_MODEL.mu_slope_per_rh_percent,
               ) -> dict[str, RivalFit]:
    """Fit each rival in ``names`` to the days with passes of ``days``, once they can fix the
    paper's two parameters (:func:`squeal.stats.identifiability.check_identifiable`: every rival
    but the constant has at least as many)."""
    days = days.loc[days["n_passes"] > 0]
    identifiability.check_identifiable(days, bin_width_percent)
    line = {"mu_intercept": mu_intercept, "mu_slope_per_rh_percent": mu_slope_per_rh_percent}
    out = {}
    for name in names:
        if name == "complex":
            out[name] = fit_complex(days, kappa, **line)
        elif name == "complex_bins":
            out[name] = fit_complex_bins(days, kappa, bin_width_percent, **line)
        elif name == "constant":
            out[name] = fit_constant(days)
        elif name in TRENDS_IN_H:
            out[name] = fit_trend_in_h(days, name)
        elif name == "curvature":
            out[name] = fit_curvature(days, kappa, **line)
        elif name == "beta_binomial":
            out[name] = fit_beta_binomial(days, kappa, start=out.get("complex"), **line)
        else:
            raise SquealError(f"unknown rival {name!r}; choose from {', '.join(RIVALS)}")
    return out


def default_holdout_from(days: pd.DataFrame, fraction: float = 2.0 / 3.0) -> pd.Timestamp:
    """The day that leaves the first ``fraction`` of the days (in date order) for fitting."""
    dates = pd.DatetimeIndex(days.loc[days["n_passes"] > 0, "date"]).sort_values()
    if len(dates) < 2:
        raise SquealError("need at least 2 days to hold some out")
    return dates[min(max(int(round(fraction * len(dates))), 1), len(dates) - 1)]


@dataclass(frozen=True)
class Comparison(results.Reported):
    """The rivals on one per-day table: the comparison table and what it resolves (``str()``,
    ``_repr_html_`` and ``to_json()`` from :class:`squeal.results.Reported`).

    ``table`` has one row per rival (index: the rival's name) with ``label``, ``n_params``,
    ``log_likelihood``, ``aic``, ``delta_aic`` (to the lowest), ``qaic``, ``delta_qaic``
    (binomial rivals only), ``dispersion``, ``holdout_gain``, ``r2_bins``; ``fits`` the
    rivals fitted to all days; ``holdout_from``, ``n_days``, ``n_days_holdout``,
    ``c_hat`` (the dispersion used in QAIC).
    """

    table: pd.DataFrame
    fits: dict
    holdout_from: str
    n_days: int
    n_days_holdout: int
    c_hat: float

    def to_frame(self) -> pd.DataFrame:
        return self.table.copy()

    def findings(self, resolved_aic: float = 2.0) -> list[str]:
        """The differences the data resolve and those they do not, as sentences (see
        :func:`comparison_findings`)."""
        return comparison_findings(self, resolved_aic)

    def _rows(self):
        """Each rival's row of :attr:`table` with its ``params`` (what :data:`RIVAL_FIELDS`
        read), by the rival's name."""
        return {name: SimpleNamespace(**row.to_dict(), params=self.fits[name].params)
                for name, row in self.table.iterrows()}

    def summary(self, synthetic: bool = False) -> results.Summary:
        """The comparison table (:data:`RIVAL_FIELDS`), each rival's parameters and the
        findings as a :class:`squeal.results.Summary`."""
        label, *columns = RIVAL_FIELDS
        rows = self._rows()
        index = pd.Index([label.value(r) for r in rows.values()], name=label.heading)
        frame = pd.DataFrame({f.heading: [f.value(r) for r in rows.values()] for f in columns},
                             index=index).astype({f.heading: float for f in columns
                                                  if f.fmt != "d"})
        formats = {f.heading: f.fmt for f in columns}
        params = pd.DataFrame({RIVAL_PARAMS_FIELD.heading: [
            RIVAL_PARAMS_FIELD.text(r) for r in rows.values()]}, index=index)
        held = (f"holdout gain: log-likelihood of the {self.n_days_holdout} days from "
                f"{self.holdout_from} on (rivals fitted to the days before) minus that of the "
                "training days' constant rate" if self.holdout_from else "no holdout")
        notes = [f"{self.n_days} days; {held}; QAIC: AIC with the log-likelihood divided by "
                 f"c = {self.c_hat:.3f}, the dispersion of the largest binomial rival "
                 "(binomial rivals only)", ""] + [f"- {f}" for f in self.findings()]
        warnings = (["SYNTHETIC input (squeal simulate), not field data"] if synthetic else [])
        return results.Summary("Rival models of the daily squeal counts",
                               [results.Table(frame, formats=formats), results.Table(params)],
                               notes=notes, warnings=warnings)

    def as_dict(self) -> dict:
        """The counts, the holdout and ``c_hat`` (:data:`COMPARISON_FIELDS`), one record per
        rival (``model``, its name, then :data:`RIVAL_FIELDS` and ``params``) and the findings;
        undefined values None."""
        models = [{"model": name, **results.field_values(row, RIVAL_FIELDS),
                   **results.field_values(row, (RIVAL_PARAMS_FIELD,))}
                  for name, row in self._rows().items()]
        return {**results.field_values(self, COMPARISON_FIELDS), "models": models,
                "findings": self.findings()}


#: What a :class:`Comparison` reports once (its ``as_dict()``'s single values; the report's
#: note says each).
COMPARISON_FIELDS = (
    results.Field("n_days", "days", "d"),
    results.Field("holdout_from", "first held-out day", empty="no holdout"),
    results.Field("n_days_holdout", "held-out days", "d"),
    results.Field("c_hat", "dispersion c of QAIC", ".3f"),
)
#: One rival's row: the comparison table (``label`` its row label, the others its columns)
#: and the keys of its record in ``as_dict()["models"]`` (after ``model``, its name).
RIVAL_FIELDS = (
    results.Field("label", "model"),
    results.Field("n_params", "q", "d"),
    results.Field("log_likelihood", "log-lik", ".2f"),
    results.Field("aic", "AIC", ".2f"),
    results.Field("delta_aic", "dAIC", ".2f"),
    results.Field("qaic", "QAIC", ".2f"),
    results.Field("delta_qaic", "dQAIC", ".2f"),
    results.Field("dispersion", "dispersion", ".3f"),
    results.Field("holdout_gain", "holdout gain", "+.2f"),
    results.Field("r2_bins", "bin R2", ".3f"),
)
#: A rival's parameters fitted to all days (the report's second table; ``params`` of its
#: record).
RIVAL_PARAMS_FIELD = results.Field("params", "parameters (fitted to all days)", ".4g")
Comparison.FIELDS = COMPARISON_FIELDS
Comparison.PARTS = ("models", "findings")


def compare_rivals(days: pd.DataFrame, kappa: float, holdout_from=None, names=RIVALS,
                   bin_width_percent: float = 10.0,
                   mu_intercept: float = PAPER_MODEL.mu_intercept,
                   mu_slope_per_rh_percent: float = PAPER_MODEL.mu_slope_per_rh_percent,
                   ) -> Comparison:
    """Fit every rival to all days (log-likelihood, AIC, dispersion, bin R^2) and to the days
    before ``holdout_from`` (default: :func:`default_holdout_from`), scored on the days from
    it on (holdout gain over the training days' constant rate); ``holdout_from=False``: no
    holdout (``holdout_gain`` NaN; faster, for repeated-campaign studies)."""
    days = days.loc[days["n_passes"] > 0]
    kwargs = {"bin_width_percent": bin_width_percent, "mu_intercept": mu_intercept,
              "mu_slope_per_rh_percent": mu_slope_per_rh_percent}
    fits = fit_rivals(days, kappa, names, **kwargs)
    if holdout_from is False:
        cut, test, train_fits = "", days.iloc[:0], None
    else:
        if holdout_from is None:
            holdout_from = default_holdout_from(days)
        train, test = diagnostics.split_at_date(days, holdout_from)
        cut = f"{pd.Timestamp(holdout_from):%Y-%m-%d}"
        if len(train) == 0 or len(test) == 0:
            raise SquealError(f"holdout from {cut} leaves no days to "
                              f"{'fit' if len(train) == 0 else 'score'}")
        try:
            train_fits = fit_rivals(train, kappa, names, **kwargs)
        except SquealError as err:
            raise SquealError(f"the days before {cut}: {err}") from None
        rate = diagnostics.squeal_fraction(train)
        ll_constant = diagnostics.log_likelihood(test, np.full(len(test), rate))
    bins = humiditybins.humidity_bins(days, bin_width_percent)
    use = bins["n_days"] >= 2
    rows = {}
    for name, fit in fits.items():
        ll = fit.log_likelihood(days)
        p_bins = fit.probability(bins.loc[use, "rh_mean"].to_numpy(float))
        rows[name] = {
            "label": RIVAL_LABELS[name], "n_params": fit.n_params, "log_likelihood": ll,
            "aic": diagnostics.aic(ll, fit.n_params), "dispersion": fit.dispersion(days),
            "holdout_gain": (math.nan if train_fits is None
                             else train_fits[name].log_likelihood(test) - ll_constant),
            "r2_bins": fitting.r_squared(bins.loc[use, "p_mean"], p_bins)[0],
        }
    table = pd.DataFrame(rows).T
    for col in ("n_params",):
        table[col] = table[col].astype(int)
    for col in ("log_likelihood", "aic", "dispersion", "holdout_gain", "r2_bins"):
        table[col] = table[col].astype(float)
    table["delta_aic"] = table["aic"] - table["aic"].min()
    binomial = [n for n in table.index if n in BINOMIAL_RIVALS]
    largest = max(binomial, key=lambda n: (table.loc[n, "n_params"], n == "curvature"),
                  default=None)
    c_hat = float(max(table.loc[largest, "dispersion"], 1.0)) if largest else 1.0
    qaic = pd.Series(np.nan, index=table.index)
    for n in binomial:
        qaic[n] = 2 * table.loc[n, "n_params"] - 2 * table.loc[n, "log_likelihood"] / c_hat
    table["qaic"] = qaic
    table["delta_qaic"] = qaic - qaic.min()
    return Comparison(table=table, fits=fits, holdout_from=cut, n_days=len(days),
                      n_days_holdout=len(test), c_hat=c_hat)


def comparison_findings(comparison: Comparison, resolved_aic: float = 2.0) -> list[str]:
    """Which differences the data resolve (a QAIC or AIC difference above ``resolved_aic``)
    and which they do not, read from the comparison's numbers."""
    t = comparison.table
    out = []

    def has(*names):
        return all(n in t.index for n in names)

    if has("complex", "probit"):
        d = abs(t.loc["complex", "log_likelihood"] - t.loc["probit", "log_likelihood"])
        out.append(f"complex model and generic probit in H: log-likelihoods differ by {d:.1e} "
                   "-- the same model (mu is linear in H); the daily data cannot tell the "
                   "paper's mechanism from a generic probit trend.")
    if has("complex", "logistic"):
        d = t.loc["logistic", "delta_qaic"] - t.loc["complex", "delta_qaic"]
        verdict = "resolved" if abs(d) > resolved_aic else "not resolved"
        out.append(f"probit (complex) against logistic link: QAIC difference {d:+.2f} "
                   f"({verdict}; > {resolved_aic:g} counts as resolved).")
    if has("complex", "constant"):
        d = t.loc["constant", "delta_qaic"] - t.loc["complex", "delta_qaic"]
        verdict = "resolved" if d > resolved_aic else "not resolved"
        gain = t.loc["complex", "holdout_gain"]
        held = (f"; holdout gain of the complex model {gain:+.1f}" if np.isfinite(gain)
                else "")
        out.append(f"humidity trend against a constant rate: QAIC {d:+.1f} for the constant "
                   f"({verdict}){held}.")
    if has("complex", "curvature"):
        d = t.loc["complex", "delta_qaic"] - t.loc["curvature", "delta_qaic"]
        verdict = "resolved" if d > resolved_aic else "not resolved"
        g = comparison.fits["curvature"].params["gamma"]
        out.append(f"curvature gamma/mu of the eq (16) family (gamma = {g:.3f}): adding it "
                   f"changes QAIC by {-d:+.2f} ({verdict}; a drop of more than "
                   f"{resolved_aic:g} would count).")
    if has("complex", "beta_binomial"):
        d = t.loc["complex", "aic"] - t.loc["beta_binomial", "aic"]
        verdict = "resolved" if d > resolved_aic else "not resolved"
        rho = comparison.fits["beta_binomial"].rho
        out.append(f"overdispersion: beta-binomial counts (rho = {rho:.2e}) lower AIC by "
                   f"{d:.1f} ({verdict}); binomial dispersion of the complex model "
                   f"{t.loc['complex', 'dispersion']:.2f}.")
    if has("complex", "complex_bins"):
        d = t.loc["complex", "log_likelihood"] - t.loc["complex_bins", "log_likelihood"]
        out.append(f"the paper's bins least squares scores {d:.2f} below the MLE of the same "
                   "curve on the daily counts.")
    if "r2_bins" in t:
        trend = t.drop(index=[n for n in ("constant",) if n in t.index])["r2_bins"]
        out.append(f"bin R^2 of every trend model: {trend.min():.3f}-{trend.max():.3f} -- it "
                   "does not separate them.")
    return out


@memo.memoize
def aic_winners(simulate_days: Callable[[int], pd.DataFrame], n_campaigns: int, kappa: float,
                seed: int = 0, names=RIVALS, **kwargs) -> pd.DataFrame:
    """Repeated campaigns: for each simulated campaign, every rival's AIC and QAIC; one row per
    campaign and rival (``seed``, ``model``, ``aic``, ``qaic``, ``log_likelihood``,
    ``dispersion``, ``holdout_gain``, ``r2_bins``, ``aic_rank``, ``qaic_rank``).
    Campaigns that cannot be fitted are left out."""
    rows = []
    for s in range(seed, seed + n_campaigns):
        days = simulate_days(s)
        try:
            c = compare_rivals(days, kappa, names=names, **kwargs)
        except SquealError:
            continue
        t = c.table.assign(seed=s, model=c.table.index,
                           aic_rank=c.table["aic"].rank(method="min"),
                           qaic_rank=c.table["qaic"].rank(method="min"))
        rows.append(t)
    if not rows:
        raise SquealError("no campaign could be fitted")
    return pd.concat(rows, ignore_index=True)


def win_shares(study: pd.DataFrame, criterion: str = "aic", among=None,
               tie: float = 1e-6) -> pd.Series:
    """Share of campaigns in which each model has the lowest ``criterion`` among ``among``
    (default: all); models within ``tie`` of the lowest share the win equally."""
    among = list(among) if among is not None else list(study["model"].unique())
    sub = study[study["model"].isin(among)]
    wins = pd.Series(0.0, index=among)
    n = 0
    for _, g in sub.groupby("seed"):
        best = g[criterion].min()
        winners = g.loc[g[criterion] <= best + tie, "model"]
        wins[winners] += 1.0 / len(winners)
        n += 1
    return wins / n


def share_within(study: pd.DataFrame, model: str, among, criterion: str = "qaic",
                 margin: float = 2.0) -> float:
    """Share of campaigns of an :func:`aic_winners` study in which ``model``'s ``criterion``
    is within ``margin`` of the lowest among ``among`` (its shape not rejected)."""
    sub = study[study["model"].isin(list(among))]
    inside = [float(g.loc[g["model"] == model, criterion].iloc[0] <= g[criterion].min() + margin)
              for _, g in sub.groupby("seed")]
    return float(np.mean(inside))
