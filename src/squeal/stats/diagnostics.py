"""What the daily counts say about a fitted model: likelihood, AIC, dispersion, out-of-sample skill.

The paper judges its fit by R^2 between ten bin means and the curve (Figure 7). That number
cannot tell one smooth curve from another; the daily counts themselves can say more. Every
function here is a pure function of a per-day table (``n_passes``, ``n_squeal``, ``rh_percent``
and, for the holdout split, ``date``; see ``squeal days``) and of the model probability P_d of
each day -- for the paper's model P_d = 1/2 [1 + erf(alpha + beta mu(H_d) - kappa)] (eqs 14-16).

With n_d passes and k_d squeals on day d:

- log-likelihood (binomial coefficient included, :func:`scipy.stats.binom.logpmf`)
  ll = sum_d [log C(n_d, k_d) + k_d log P_d + (n_d - k_d) log(1 - P_d)]  (:func:`log_likelihood`);
- Akaike's criterion AIC = 2 q - 2 ll for a model with q fitted parameters (q = 2 for alpha,
  beta: kappa is measured, not fitted) (:func:`aic`);
- the Pearson dispersion chi^2 / (n_days - q), chi^2 = sum_d (k_d - n_d P_d)^2 / (n_d P_d (1 - P_d))
  (:func:`dispersion`): about 1 when the days scatter only binomially about the model, larger
  when something besides humidity moves the daily rate (for the ``"mle"`` fit it equals the
  quasi-binomial scale of :mod:`squeal.stats.fitting`);
- a holdout score (:func:`holdout_score`): the log-likelihood of days the model was not fitted
  to, beside that of a constant rate equal to the training days' squeal fraction sum k / sum n;
- a calibration table (:func:`calibration_table`): days grouped by predicted P, the observed
  rate sum k / sum n of each group beside the group's mean predicted P.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import special, stats

from squeal.errors import SquealError
from squeal.stats.jackknife import CONFIDENCE

#: Fitted parameters of eq (16) (alpha, beta; kappa is measured from the speeds, eq 15).
N_PARAMS_COMPLEX = 2


def _counts(days: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    missing = [c for c in ("n_passes", "n_squeal") if c not in days.columns]
    if missing:
        raise SquealError(f"per-day table lacks column(s): {', '.join(missing)}")
    return days["n_passes"].to_numpy(float), days["n_squeal"].to_numpy(float)


def _probabilities(p_model, n_days: int) -> np.ndarray:
    p = np.asarray(p_model, dtype=float)
    if p.shape != (n_days,):
        raise SquealError(f"need one model probability per day ({n_days}), got shape {p.shape}")
    if np.any(~np.isfinite(p)) or np.any((p < 0.0) | (p > 1.0)):
        raise SquealError("model probabilities must be finite and within 0-1")
    return p


def daily_log_likelihood(days: pd.DataFrame, p_model) -> np.ndarray:
    """log C(n_d, k_d) + k_d log P_d + (n_d - k_d) log(1 - P_d) of each day [-].

    >>> days = pd.DataFrame({"n_passes": [10, 10], "n_squeal": [1, 0]})
    >>> [round(float(x), 4) for x in daily_log_likelihood(days, [0.1, 0.1])]
    [-0.9482, -1.0536]
    """
    n, k = _counts(days)
    return binomial_logpmf(k, n, _probabilities(p_model, len(n)))


def binomial_logpmf(k, n, p) -> np.ndarray:
    """log C(n, k) + k log p + (n - k) log(1 - p) [-]: ``scipy.stats.binom.logpmf``.

    Where every k and n is a whole number with 0 <= k <= n and every p is within 0-1, the
    formula scipy's binomial evaluates (``binom_gen._logpmf``) is called directly, bit for bit
    the same (tested) without the per-call argument handling (about 0.1 ms a call); otherwise
    (fractional or impossible counts, which scipy scores -inf or NaN) ``stats.binom.logpmf``.
    """
    k, n, p = (np.asarray(a, dtype=float) for a in (k, n, p))
    if not (np.all(k == np.floor(k)) and np.all(n == np.floor(n)) and np.all(k >= 0.0)
            and np.all(k <= n) and np.all((p >= 0.0) & (p <= 1.0))):
        return stats.binom.logpmf(k, n, p)
    combiln = special.gammaln(n + 1) - (special.gammaln(k + 1) + special.gammaln(n - k + 1))
    return combiln + special.xlogy(k, p) + special.xlog1py(n - k, -p)


def log_likelihood(days: pd.DataFrame, p_model) -> float:
    """Binomial log-likelihood of the daily counts at the model probabilities, sum over days.

    >>> days = pd.DataFrame({"n_passes": [10, 10], "n_squeal": [1, 0]})
    >>> round(log_likelihood(days, [0.1, 0.1]), 4)
    -2.0018
    """
    return float(np.sum(daily_log_likelihood(days, p_model)))


def aic(log_likelihood_value: float, n_params: int = N_PARAMS_COMPLEX) -> float:
    """Akaike's information criterion 2 q - 2 ll.

    >>> aic(-100.0)
    204.0
    """
    return 2.0 * n_params - 2.0 * float(log_likelihood_value)


def pearson_chi2(days: pd.DataFrame, p_model) -> float:
    """sum_d (k_d - n_d P_d)^2 / (n_d P_d (1 - P_d)) [-]; inf where a day has P_d in {0, 1}
    and a count the model calls impossible."""
    n, k = _counts(days)
    p = _probabilities(p_model, len(n))
    expected = n * p
    variance = expected * (1.0 - p)
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = np.where(variance > 0.0, (k - expected) ** 2 / variance,
                         np.where(k == expected, 0.0, np.inf))
    return float(np.sum(terms))


def dispersion(days: pd.DataFrame, p_model, n_params: int = N_PARAMS_COMPLEX) -> float:
    """Pearson chi^2 / (n_days - q): 1 for binomial scatter about the model [-]; NaN when
    there are no degrees of freedom.

    >>> days = pd.DataFrame({"n_passes": [100, 100, 100], "n_squeal": [10, 20, 10]})
    >>> round(dispersion(days, [0.1, 0.1, 0.1], n_params=1), 4)
    5.5556
    """
    n, _ = _counts(days)
    df = len(n) - n_params
    return pearson_chi2(days, p_model) / df if df > 0 else math.nan


@dataclass(frozen=True)
class LikelihoodDiagnostics:
    """Log-likelihood, AIC and dispersion of one model on one set of days."""

    log_likelihood: float
    aic: float
    dispersion: float
    n_days: int
    n_params: int

    def to_dict(self) -> dict:
        """The keys ``squeal fit --json`` adds (``None`` for an undefined dispersion)."""
        return {"log_likelihood": self.log_likelihood, "aic": self.aic,
                "dispersion": self.dispersion if math.isfinite(self.dispersion) else None}


def likelihood_diagnostics(days: pd.DataFrame, p_model,
                           n_params: int = N_PARAMS_COMPLEX) -> LikelihoodDiagnostics:
    """:func:`log_likelihood`, :func:`aic` and :func:`dispersion` together."""
    ll = log_likelihood(days, p_model)
    return LikelihoodDiagnostics(log_likelihood=ll, aic=aic(ll, n_params),
                                 dispersion=dispersion(days, p_model, n_params),
                                 n_days=len(days), n_params=n_params)


def squeal_fraction(days: pd.DataFrame) -> float:
    """Pooled squeal fraction sum k / sum n of a set of days [-] (the constant-rate model's
    maximum-likelihood P).

    >>> squeal_fraction(pd.DataFrame({"n_passes": [100, 300], "n_squeal": [2, 6]}))
    0.02
    """
    n, k = _counts(days)
    total = float(n.sum())
    if total <= 0.0:
        raise SquealError("no passes: the squeal fraction is undefined")
    return float(k.sum()) / total


def split_at_date(days: pd.DataFrame, holdout_from) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(days before ``holdout_from``, days from it on), both in the table's order.

    ``holdout_from`` is a date (``"YYYY-MM-DD"``, :class:`datetime.date` or a timestamp); the
    table's ``date`` column holds local calendar days.
    """
    if "date" not in days.columns:
        raise SquealError("per-day table has no 'date' column: cannot split at a date")
    cut = pd.Timestamp(holdout_from).normalize()
    before = pd.DatetimeIndex(days["date"]) < cut
    return days.loc[before], days.loc[~before]


@dataclass(frozen=True)
class HoldoutScore:
    """The log-likelihood of held-out days under a fitted model and under a constant rate.

    Attributes
    ----------
    holdout_from : str
        First held-out day, ``YYYY-MM-DD``.
    n_days : int
        Held-out days.
    log_likelihood : float
        Binomial log-likelihood of the held-out counts at the model fitted to the days before.
    log_likelihood_constant : float
        The same at a constant rate equal to the training days' squeal fraction.
    rate_constant : float
        That rate, sum k / sum n over the training days [-].
    """

    holdout_from: str
    n_days: int
    log_likelihood: float
    log_likelihood_constant: float
    rate_constant: float

    @property
    def gain(self) -> float:
        """log_likelihood - log_likelihood_constant: what humidity adds on unseen days
        (positive: the model predicts them better than the training period's mean rate)."""
        return self.log_likelihood - self.log_likelihood_constant

    def to_dict(self) -> dict:
        """The ``holdout`` object of ``squeal fit --json``."""
        return {"from": self.holdout_from, "n_days": self.n_days,
                "log_likelihood": self.log_likelihood,
                "log_likelihood_constant": self.log_likelihood_constant,
                "rate_constant": self.rate_constant, "gain": self.gain}


def holdout_score(train_days: pd.DataFrame, test_days: pd.DataFrame, p_test,
                  holdout_from) -> HoldoutScore:
    """Score held-out days: the model's P on them (``p_test``, from a fit to ``train_days``)
    against the training days' constant rate.

    >>> train = pd.DataFrame({"n_passes": [100, 100], "n_squeal": [2, 4]})
    >>> test = pd.DataFrame({"n_passes": [100], "n_squeal": [5]})
    >>> s = holdout_score(train, test, [0.05], "2020-01-01")
    >>> s.rate_constant, round(s.gain, 4)
    (0.03, 0.5749)
    """
    if len(test_days) == 0:
        raise SquealError(f"no days from {pd.Timestamp(holdout_from):%Y-%m-%d} on: nothing to "
                          "hold out")
    rate = squeal_fraction(train_days)
    return HoldoutScore(
        holdout_from=f"{pd.Timestamp(holdout_from):%Y-%m-%d}", n_days=len(test_days),
        log_likelihood=log_likelihood(test_days, p_test),
        log_likelihood_constant=log_likelihood(test_days, np.full(len(test_days), rate)),
        rate_constant=rate)


def calibration_table(days: pd.DataFrame, p_model, n_groups: int = 10,
                      confidence: float = CONFIDENCE, dispersion: float = 1.0) -> pd.DataFrame:
    """Days grouped by predicted P (equal-count groups in order of P): per group the number of
    days, the mean predicted P (pass-weighted), the observed rate sum k / sum n and its
    interval.

    With ``dispersion`` phi = 1 the interval is Wilson's (binomial, so too narrow for
    overdispersed days). With phi, the fit's Pearson dispersion (quasi-binomial: Var k_d =
    phi n_d P_d (1 - P_d), the scale of :mod:`squeal.stats.fitting`), it is Wilson's at n / phi
    passes: the binomial standard error times sqrt(phi), kept within 0-1. A phi that is not
    finite and positive (no degrees of freedom) leaves the binomial interval.

    Returns
    -------
    pandas.DataFrame
        ``n_days``, ``p_predicted``, ``p_observed``, ``ci_lo``, ``ci_hi``, ``n_passes``.

    >>> days = pd.DataFrame({"n_passes": [1000, 1000], "n_squeal": [50, 70]})
    >>> t1 = calibration_table(days, [0.06, 0.06], n_groups=1)
    >>> t9 = calibration_table(days, [0.06, 0.06], n_groups=1, dispersion=9.0)
    >>> round(float(t1.ci_hi[0] - t1.ci_lo[0]), 4), round(float(t9.ci_hi[0] - t9.ci_lo[0]), 4)
    (0.0209, 0.0637)
    """
    n, k = _counts(days)
    p = _probabilities(p_model, len(n))
    if len(n) == 0:
        raise SquealError("no days: nothing to calibrate")
    phi = float(dispersion) if math.isfinite(dispersion) and dispersion > 0.0 else 1.0
    order = np.argsort(p, kind="stable")
    groups = np.array_split(order, min(int(n_groups), len(n)))
    z = stats.norm.ppf(0.5 + confidence / 2.0)
    rows = []
    for g in groups:
        n_g, k_g = n[g].sum(), k[g].sum()
        rate = k_g / n_g
        n_eff = n_g / phi
        centre = (rate + z**2 / (2 * n_eff)) / (1 + z**2 / n_eff)
        half = z / (1 + z**2 / n_eff) * math.sqrt(rate * (1 - rate) / n_eff
                                                  + z**2 / (4 * n_eff**2))
        rows.append({"n_days": len(g), "p_predicted": float(np.sum(n[g] * p[g]) / n_g),
                     "p_observed": float(rate), "ci_lo": float(max(centre - half, 0.0)),
                     "ci_hi": float(min(centre + half, 1.0)), "n_passes": int(n_g)})
    return pd.DataFrame(rows)


def fit_probability(fit, days: pd.DataFrame) -> np.ndarray:
    """P of each day of ``days`` under a :class:`squeal.stats.fitting.SquealFit` (at its reported
    alpha, beta, kappa and eq (14) line) [-]."""
    return np.asarray(fit.probability(days["rh_percent"].to_numpy(float)), dtype=float)


def fit_diagnostics(fit, days: pd.DataFrame) -> LikelihoodDiagnostics:
    """:func:`likelihood_diagnostics` of a fitted eq (16) on the days it was fitted to
    (days without passes, which the fit ignores, are left out here too)."""
    used = days.loc[days["n_passes"] > 0]
    return likelihood_diagnostics(used, fit_probability(fit, used), N_PARAMS_COMPLEX)


def reexpress_for_friction_line(alpha: float, beta: float, mu_intercept: float,
                                mu_slope_per_rh_percent: float, mu_intercept_new: float,
                                mu_slope_per_rh_percent_new: float) -> tuple[float, float]:
    """(alpha', beta') that give the same P(H) as (alpha, beta) when eq (14)'s line is
    mu' = mu_intercept_new + mu_slope_new H instead of mu0 + mu1 H.

    The daily counts fix the curve in H, that is alpha + beta mu0 (intercept) and beta mu1
    (slope); alpha and beta follow only through eq (14). Hence beta' = beta mu1 / mu1' and
    alpha' = alpha + beta mu0 - beta' mu0'. A slope of eq (14) larger by x % gives a beta
    smaller in magnitude by the factor 1/(1 + x/100), and moves alpha with it.

    >>> a, b = reexpress_for_friction_line(1.19, -1.20, 0.6, -0.0022, 0.6, -0.0022 * 1.1)
    >>> round(b, 4), round(a, 4)
    (-1.0909, 1.1245)
    """
    if mu_slope_per_rh_percent_new == 0.0:
        raise SquealError("the new friction slope is 0: beta is undefined")
    beta_new = beta * mu_slope_per_rh_percent / mu_slope_per_rh_percent_new
    alpha_new = alpha + beta * mu_intercept - beta_new * mu_intercept_new
    return float(alpha_new), float(beta_new)


def friction_slope_sensitivity(alpha: float, beta: float, relative_changes,
                               mu_intercept: float, mu_slope_per_rh_percent: float
                               ) -> pd.DataFrame:
    """alpha and beta implied by the same P(H) when eq (14)'s slope is off by each relative
    change (e.g. -0.2 ... +0.2; intercept kept): columns ``slope_change``, ``mu_slope``,
    ``alpha``, ``beta``, ``beta_times_slope`` (the same in every row: what the data fix)."""
    rows = []
    for x in np.asarray(relative_changes, dtype=float):
        slope = mu_slope_per_rh_percent * (1.0 + x)
        a, b = reexpress_for_friction_line(alpha, beta, mu_intercept, mu_slope_per_rh_percent,
                                           mu_intercept, slope)
        rows.append({"slope_change": float(x), "mu_slope": slope, "alpha": a, "beta": b,
                     "beta_times_slope": b * slope})
    return pd.DataFrame(rows)
