"""What "correlated ... with 95 % confidence" can mean: tests behind the paper's conclusion.

The paper concludes that "the model-based probability of a squeal event occurring over the full
humidity range correlated with field measured results with 95 % confidence", and reports
R^2 = 0.87 between model and binned field data. It names no test. Two tests could give such a
statement, and this module computes both from a fit (:class:`squeal.stats.fitting.SquealFit`):

- :func:`bin_correlation_test` -- the t test of a Pearson correlation between the binned
  squeal fractions and the model at the bins (H0: no correlation; n bins, n - 2 degrees of
  freedom). It treats each bin as one point, whatever its number of days, and a model fitted
  to the same bins; since the model is monotone in humidity, it tests a humidity *trend*, not
  the model's shape;
- :func:`slope_test` -- the test of beta = 0 in eq (16) (no friction, hence no humidity,
  effect), with the fit's own covariance and degrees of freedom.

:func:`min_bins_for_significant_r2` answers the reverse question: how many bins does a squared
correlation need before the correlation test calls it significant at a level?
:func:`critical_r2` is the smallest significant r**2 for a number of bins.

Pure functions of fits and arrays; no file is read here.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats


def bin_correlation_test(p_observed, p_model) -> dict:
    """Pearson correlation of binned squeal fractions with the model, and its t test.

    Parameters
    ----------
    p_observed, p_model : array_like
        Observed bin means and the model at the same bins [-] (at least three bins).

    Returns
    -------
    dict
        ``r``, ``r_squared``, ``n_bins``, ``t`` (r sqrt(n - 2) / sqrt(1 - r**2)) and
        ``p_value`` (two-sided, from :func:`scipy.stats.pearsonr`).

    >>> t = bin_correlation_test([0.02, 0.03, 0.05, 0.04, 0.06], [0.02, 0.03, 0.04, 0.05, 0.06])
    >>> t["n_bins"], round(t["r_squared"], 3), t["p_value"] < 0.05
    (5, 0.81, True)
    """
    x = np.asarray(p_observed, dtype=float)
    y = np.asarray(p_model, dtype=float)
    if x.size < 3 or x.size != y.size:
        raise ValueError("need at least three bins, the same number in both arrays")
    result = stats.pearsonr(x, y)
    r = float(result.statistic)
    t = r * math.sqrt(x.size - 2) / math.sqrt(1.0 - r**2) if abs(r) < 1 else math.copysign(
        math.inf, r)
    return {"r": r, "r_squared": r**2, "n_bins": int(x.size), "t": float(t),
            "p_value": float(result.pvalue)}


def min_bins_for_significant_r2(r_squared: float, level: float = 0.95,
                                max_bins: int = 1000) -> int:
    """Fewest bins n for which a positive correlation with this r**2 is significant [-].

    Two-sided t test of a Pearson correlation at ``level`` (H0: rho = 0), n - 2 degrees of
    freedom.

    >>> min_bins_for_significant_r2(0.87)
    5
    """
    r = math.sqrt(r_squared)
    for n in range(3, max_bins + 1):
        t = r * math.sqrt(n - 2) / math.sqrt(1.0 - r_squared)
        if 2.0 * stats.t.sf(t, n - 2) < 1.0 - level:
            return n
    raise ValueError(f"r^2 = {r_squared} is not significant with up to {max_bins} bins")


def critical_r2(n_bins, level: float = 0.95):
    """Smallest r**2 of a positive correlation over ``n_bins`` bins that the two-sided t test
    calls significant at ``level`` [-]: t**2 / (t**2 + n - 2), t the Student quantile on n - 2
    degrees of freedom.

    >>> round(float(critical_r2(5)), 3), bool(critical_r2(5) < 0.87 < critical_r2(4))
    (0.771, True)
    """
    n = np.asarray(n_bins, dtype=float)
    if np.any(n < 3):
        raise ValueError("need at least three bins")
    t = stats.t.ppf(0.5 + level / 2.0, n - 2)
    return t**2 / (t**2 + n - 2)


def slope_test(fit) -> dict:
    """Test of beta = 0 in eq (16) with the fit's covariance [-].

    The statistic is beta / se(beta), with se from ``fit.covariance``; when the covariance is
    a jackknife (``fit.n_blocks`` > 0: blocks or months) the reference law is Student's t with
    ``fit.interval_df`` = groups - 1 degrees of freedom, otherwise the normal law -- the same
    choices as the fit's intervals.

    Returns
    -------
    dict
        ``beta``, ``se``, ``statistic``, ``df`` (NaN for the normal law) and ``p_value``
        (two-sided).
    """
    se = float(math.sqrt(fit.covariance[1, 1]))
    statistic = float(fit.beta) / se
    if fit.n_blocks > 0:
        df = float(fit.interval_df)
        p_value = float(2.0 * stats.t.sf(abs(statistic), df))
    else:
        df = math.nan
        p_value = float(2.0 * stats.norm.sf(abs(statistic)))
    return {"beta": float(fit.beta), "se": se, "statistic": statistic, "df": df,
            "p_value": p_value}
