"""Intervals for alpha, beta of eq (16) that allow for overdispersed daily counts.

Daily squeal counts scatter more than binomially about any curve in humidity: friction moves
for reasons humidity does not capture (rail-head contamination, rain, temperature, traffic), so
the day's rate itself varies. A binomial likelihood then overstates what the data know. Four
intervals side by side (all on the daily counts, probit maximum likelihood of eq 16):

- ``binomial`` -- the binomial model's own Wald interval (inverse Fisher information), which
  assumes the days scatter binomially and independently;
- ``quasi_binomial`` -- the same widened by sqrt(dispersion), the Pearson chi^2 / (days - 2)
  of :func:`squeal.stats.diagnostics.dispersion` (the quasi-binomial scale; independent days);
- ``beta_binomial`` -- the Wald interval of the beta-binomial model
  (:func:`squeal.stats.rivals.fit_beta_binomial`), whose extra parameter rho is the day-to-day
  scatter of the rate (independent days);
- ``jackknife`` -- :mod:`squeal.stats.fitting`'s default interval of the binomial MLE, the
  delete-one-block jackknife with blocks as long as the persistence of the day residuals
  requires (:func:`squeal.stats.jackknife.choose_block_days`): it allows for any overdispersion
  and for correlation between neighbouring days. It is the interval ``squeal fit`` reports.

All are normal-quantile intervals except the jackknife's (Student's t on blocks - 1 degrees of
freedom, as in :mod:`squeal.stats.fitting`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pandas as pd
from scipy import stats

from squeal.cache import memo
from squeal.errors import SquealError
from squeal.stats import diagnostics, fitting, jackknife, rivals

#: The intervals compared, in table order.
INTERVALS = ("binomial", "quasi_binomial", "beta_binomial", "jackknife")
INTERVAL_LABELS = {
    "binomial": "binomial MLE (independent days)",
    "quasi_binomial": "quasi-binomial: x sqrt(dispersion)",
    "beta_binomial": "beta-binomial MLE",
    "jackknife": "delete-one-block jackknife",
}


def interval_table(days: pd.DataFrame, kappa: float, confidence: float = jackknife.CONFIDENCE,
                   intervals=INTERVALS, **line) -> pd.DataFrame:
    """alpha, beta and their intervals four ways (module docstring) for one per-day table
    (``intervals``: a subset of :data:`INTERVALS`, e.g. to skip the beta-binomial fit).

    Returns
    -------
    pandas.DataFrame
        Index :data:`INTERVALS`; columns ``alpha``, ``alpha_lo``, ``alpha_hi``, ``beta``,
        ``beta_lo``, ``beta_hi``, ``se_alpha``, ``se_beta``, ``label``; plus the attributes
        ``attrs["dispersion"]``, ``attrs["rho"]`` and ``attrs["n_blocks"]`` (the jackknife's).
    """
    _check(confidence)
    days = days.loc[days["n_passes"] > 0]
    z = float(stats.norm.ppf(0.5 + confidence / 2.0))
    complex_fit = rivals.fit_complex(days, kappa, **line)
    phi = diagnostics.dispersion(days, complex_fit.probability(days["rh_percent"].to_numpy()))
    unknown = set(intervals) - set(INTERVALS)
    if unknown:
        raise SquealError(f"unknown interval(s) {sorted(unknown)}; choose from {INTERVALS}")
    cov_binomial = complex_fit.extra["covariance"]
    rows = {
        "binomial": (complex_fit.params, cov_binomial, z),
        "quasi_binomial": (complex_fit.params, cov_binomial * max(phi, 0.0), z),
    }
    rho, n_blocks = math.nan, 0
    if "beta_binomial" in intervals:
        bb = rivals.fit_beta_binomial(days, kappa, start=complex_fit, **line)
        rows["beta_binomial"] = (bb.params, bb.extra["covariance"][:2, :2], z)
        rho = bb.rho
    if "jackknife" in intervals:
        jack = fitting.fit_squeal_model(days, kappa, method="mle", confidence=confidence,
                                        interval="block", **line)
        n_blocks = jack.n_blocks
        if jack.n_blocks:
            t = float(stats.t.ppf(0.5 + confidence / 2.0, jack.n_blocks - 1))
            rows["jackknife"] = ({"alpha": jack.alpha, "beta": jack.beta}, jack.covariance, t)
    rows = {k: v for k, v in rows.items() if k in intervals}
    out = {}
    for name, (params, cov, q) in rows.items():
        se = np.sqrt(np.diag(cov))
        out[name] = {"label": INTERVAL_LABELS[name],
                     "alpha": params["alpha"], "alpha_lo": params["alpha"] - q * se[0],
                     "alpha_hi": params["alpha"] + q * se[0],
                     "beta": params["beta"], "beta_lo": params["beta"] - q * se[1],
                     "beta_hi": params["beta"] + q * se[1],
                     "se_alpha": float(se[0]), "se_beta": float(se[1])}
    table = pd.DataFrame(out).T
    for col in table.columns.drop("label"):
        table[col] = table[col].astype(float)
    table.attrs["dispersion"] = float(phi)
    table.attrs["rho"] = float(rho)
    table.attrs["n_blocks"] = int(n_blocks)
    return table


@memo.memoize
def coverage_study(simulate_days: Callable[[int], pd.DataFrame], n_campaigns: int,
                   kappa: float, alpha_true: float, beta_true: float, seed: int = 0,
                   confidence: float = jackknife.CONFIDENCE, intervals=INTERVALS,
                   **line) -> pd.DataFrame:
    """:func:`interval_table` on repeated synthetic campaigns; one row per campaign and
    interval (``seed``, ``interval``, the table's columns, ``covers_alpha``, ``covers_beta``)."""
    rows = []
    for s in range(seed, seed + n_campaigns):
        try:
            t = interval_table(simulate_days(s), kappa, confidence, intervals, **line)
        except SquealError:
            continue
        t = t.assign(seed=s, interval=t.index,
                     covers_alpha=(t["alpha_lo"] <= alpha_true) & (alpha_true <= t["alpha_hi"]),
                     covers_beta=(t["beta_lo"] <= beta_true) & (beta_true <= t["beta_hi"]))
        rows.append(t)
    if not rows:
        raise SquealError("no campaign could be fitted")
    return pd.concat(rows, ignore_index=True)


def coverage_summary(study: pd.DataFrame, alpha_true: float, beta_true: float) -> pd.DataFrame:
    """Per interval: campaigns, coverage of alpha and beta, coverage of the campaigns' mean
    estimate of beta (``coverage_beta_centred``: the intervals' calibration with the estimator's
    bias set aside), the median standard error of beta, the spread (sd) of the estimates across
    campaigns and their bias."""
    out = {}
    for name, g in study.groupby("interval", sort=False):
        centre = g["beta"].mean()  # what the estimator converges to, bias included
        centred = ((g["beta_lo"] <= centre) & (centre <= g["beta_hi"])).mean()
        out[name] = {
            "label": INTERVAL_LABELS[name], "n_campaigns": len(g),
            "coverage_alpha": float(g["covers_alpha"].mean()),
            "coverage_beta": float(g["covers_beta"].mean()),
            "coverage_beta_centred": float(centred),
            "median_se_beta": float(g["se_beta"].median()),
            "sd_beta_estimates": float(g["beta"].std()),
            "bias_beta": float(g["beta"].mean() - beta_true),
        }
    table = pd.DataFrame(out).T
    for col in table.columns.drop("label"):
        table[col] = table[col].astype(float)
    return table.loc[[i for i in INTERVALS if i in table.index]]


def _check(confidence: float) -> None:
    if not 0.0 < confidence < 1.0 or not math.isfinite(confidence):
        raise SquealError(f"confidence must be within (0, 1), got {confidence}")
