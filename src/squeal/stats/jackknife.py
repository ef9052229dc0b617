"""The delete-one-month jackknife of the fits of :mod:`squeal.stats.fitting`.

Days are not independent in the field (wet and dry spells, rail-head contamination last for days
to weeks), so when a per-day table spans at least :data:`MIN_JACKKNIFE_MONTHS` calendar months
the intervals of alpha and beta come from refitting with each calendar month left out in turn:
covariance (G-1)/G sum_g (theta_g - mean)(theta_g - mean)' over the G months
(:func:`covariance`), with Student's t on G - 1 degrees of freedom. The refits start from the
full-data estimate and run for every month side by side: Gauss-Newton steps for the bins fit
(:func:`bins_fit_estimates`), Fisher scoring for the probit maximum likelihood
(:func:`mle_fit_estimates`, through :func:`squeal.stats.probit.fisher_scoring`). Pure functions of
arrays; the model is eq (16) through :func:`squeal.models.erf_argument_complex` and eq (14)
through :func:`squeal.models.friction_from_humidity`.

**Blocks chosen from the data** (:func:`choose_block_days`, the default intervals of
:mod:`squeal.stats.fitting`). A delete-one-block jackknife treats blocks as independent, so the
covariance of neighbouring blocks is lost: for blocks of b days of a stationary day series with
autocorrelation rho_l its variance is a share

    R(b) = [1 + 2 sum_{l<b} (1 - l/b) rho_l] / [1 + 2 sum_{l>=1} rho_l]

of the true one (the Bartlett weights of a block sum). The day table's own Pearson residuals
(y_d - n_d P_d) / sqrt(n_d P_d (1 - P_d)) at the fitted P measure rho_l
(:func:`residual_autocorrelation`, on the calendar, gaps allowed), and rho_l = c phi^l -- a
persistent part plus independent day-to-day (binomial) noise -- is fitted to lags 1 to
:data:`MAX_LAG_DAYS` (:func:`persistence`; an ASSUMPTION about the form, checked on the
synthetic stand-in in ``benchmarks/results/coverage.csv``). The block is the shortest with
R(b) >= :data:`BLOCK_VARIANCE_SHARE` (:func:`block_variance_share`), at most a
:data:`MIN_BLOCKS`-th of the span. Why not calendar months: on the synthetic stand-in the
residuals' persistence (a share c ~ 0.16 with phi ~ 0.89: the generator's rail-head
contamination, an AR(1) of 0.9) makes R(30 days) ~ 0.77, and over 3000 three-year campaigns
(1000 of each site design of ``squeal simulate --sites 3``) the month jackknife's 95 %
intervals of beta cover the target in 93.2 % (bins) and 92.8 % (MLE) of campaigns, the
blocks chosen here (about 9 of 130 days) in 94.9 % and 94.9 % (Monte Carlo standard errors
0.4-0.5; ``benchmarks/results/coverage.csv``, :mod:`squeal.studies.coverage`). Over one-year
campaigns
the cap binds (blocks of 45 days) and they cover in 93-94.5 %.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.special import ndtr

from squeal import models
from squeal.errors import SquealError
from squeal.models import SQRT2
from squeal.results import Field
from squeal.stats import probit

#: The estimates of alpha and beta with their errors and intervals, first in the result field
#: lists of the daily fit (:data:`squeal.stats.fitting.FIT_FIELDS`) and the pass-level fit
#: (:data:`squeal.stats.passfit.PASS_FIT_FIELDS`).
ESTIMATE_FIELDS = (
    Field("method", "method"),
    Field("alpha", "alpha", ".4f"),
    Field("beta", "beta", ".4f"),
    Field("alpha_se", "standard error of alpha", ".4f"),
    Field("beta_se", "standard error of beta", ".4f"),
    Field("alpha_ci", "interval of alpha", ".4f"),
    Field("beta_ci", "interval of beta", ".4f"),
    Field("corr_alpha_beta", "correlation of alpha and beta estimates", ".4f"),
)

#: How a fit's intervals were made, in the result field lists of the site fit
#: (:data:`squeal.stats.fitting.FIT_FIELDS`), the pass-level fit and the pooled fit
#: (:data:`squeal.stats.pooled.POOLED_FIELDS`).
INTERVAL_FIELDS = (
    Field("se_method", "how the intervals were made"),
    Field("interval", "interval kind (block, month or days)"),
    Field("n_blocks", "groups of the jackknife (blocks or months)", "d"),
    Field("block_days", "block length of the block jackknife", "d", "days"),
    Field("last_block_days", "length of the last block", "d", "days"),
    Field("interval_df", "degrees of freedom of the intervals' t", ".0f"),
)

#: Level of every interval and joint region the fits report (site, pooled, bins, diagnostics):
#: the paper's Figure 7 shows 95 % confidence intervals. The chapters glue it from here.
CONFIDENCE = 0.95
#: Fewest calendar months for which the intervals come from a delete-one-month jackknife.
MIN_JACKKNIFE_MONTHS = 6
#: Share of the variance a delete-one-block jackknife must keep, R(b) (module docstring).
BLOCK_VARIANCE_SHARE = 0.95
#: Fewest blocks: the block is at most the span / MIN_BLOCKS days long.
MIN_BLOCKS = 8
#: Longest lag of the residual autocorrelation the persistence is fitted to [days].
MAX_LAG_DAYS = 60
#: Step of the grid of phi in :func:`persistence`.
PHI_STEP = 0.001


def calendar_month_index(days: pd.DataFrame) -> np.ndarray | None:
    """0, 1, 2, ... for the calendar month of each day (None without a ``date`` column)."""
    if "date" not in days.columns:
        return None
    if days["date"].dtype.kind == "M":  # tz-naive datetime64: numpy's months, same codes
        return pd.factorize(days["date"].to_numpy().astype("datetime64[M]").astype(np.int64))[0]
    dates = pd.DatetimeIndex(pd.to_datetime(days["date"]))
    return pd.factorize(np.asarray(dates.year * 12 + dates.month))[0]


def day_offsets(days: pd.DataFrame) -> np.ndarray | None:
    """Days since the table's first date, 0, 1, ... (gaps kept; None without ``date``)."""
    if "date" not in days.columns:
        return None
    if days["date"].dtype.kind == "M":  # tz-naive datetime64: numpy's days, same numbers
        day = days["date"].to_numpy().astype("datetime64[D]").astype(np.int64)
        return day - day.min()
    dates = pd.DatetimeIndex(pd.to_datetime(days["date"])).normalize()
    return np.asarray((dates - dates.min()) // pd.Timedelta(days=1), dtype=np.int64)


def residual_autocorrelation(offsets, residuals, max_lag: int) -> np.ndarray:
    """rho_1 .. rho_max_lag of a day series on the calendar (``offsets``: day numbers, gaps
    allowed): sum over the pairs l days apart of r_t r_{t+l} / their number, over the mean
    square, with r centred (NaN at a lag without pairs).

    >>> r = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
    >>> residual_autocorrelation(np.arange(6), r, 2).round(3).tolist()
    [-1.0, 1.0]
    """
    offsets = np.asarray(offsets, dtype=np.int64)
    r = np.asarray(residuals, dtype=float)
    r = r - r.mean()
    span = int(offsets.max()) + 1
    z, seen = np.zeros(span), np.zeros(span)
    z[offsets], seen[offsets] = r, 1.0
    mean_square = float(np.sum(r**2) / r.size)
    out = np.full(max_lag, np.nan)
    for lag in range(1, min(max_lag, span - 1) + 1):
        pairs = float(seen[:-lag] @ seen[lag:])
        if pairs > 0 and mean_square > 0:
            out[lag - 1] = float(z[:-lag] @ z[lag:]) / pairs / mean_square
    return out


def persistence(acf) -> tuple[float, float]:
    """(c, phi) of rho_l = c phi^l fitted by least squares to ``acf`` (rho_1, rho_2, ...),
    0 <= c <= 1, 0 <= phi <= 0.995: a persistent part (an AR(1) of lag-one autocorrelation phi)
    that makes up a share c of the day-to-day variance, plus independent noise. For each phi of
    a grid of step :data:`PHI_STEP` the best c is sum rho_l phi^l / sum phi^2l (clipped to
    [0, 1]); the pair of least squared error is returned.

    >>> c, phi = persistence(0.2 * 0.8 ** np.arange(1, 31))
    >>> round(c, 3), round(phi, 3)
    (0.2, 0.8)
    """
    acf = np.asarray(acf, dtype=float)
    lags = np.arange(1, acf.size + 1)
    ok = np.isfinite(acf)
    if ok.sum() < 2:
        return 0.0, 0.0
    rho, lags = acf[ok], lags[ok]
    phi = np.arange(0.0, 0.995 + PHI_STEP / 2, PHI_STEP)
    powers = phi[:, None] ** lags[None, :]
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.clip(powers @ rho / np.sum(powers**2, axis=1), 0.0, 1.0)
    c = np.nan_to_num(c)
    sse = np.sum((c[:, None] * powers - rho[None, :]) ** 2, axis=1)
    best = int(np.argmin(sse))
    return float(c[best]), float(phi[best])


def block_variance_share(block_days, c: float, phi: float):
    """R(b) of the module docstring for rho_l = c phi^l: the share of an estimate's variance
    a delete-one-block jackknife of blocks of b days keeps [-].

    >>> round(float(block_variance_share(30, 0.15, 0.9)), 3)
    0.767
    >>> float(block_variance_share(1, 0.0, 0.9))
    1.0
    """
    b = np.asarray(block_days, dtype=float)
    if phi <= 0.0 or c <= 0.0:
        return np.ones_like(b) if b.ndim else 1.0
    lost = 2.0 * c * phi * (1.0 - phi**b) / (b * (1.0 - phi) ** 2)
    return 1.0 - lost / (1.0 + 2.0 * c * phi / (1.0 - phi))


def block_calibration(block_days, n_groups, c: float, phi: float,
                      confidence: float = CONFIDENCE) -> tuple:
    """What R(b) (:func:`block_variance_share`) predicts for a delete-one-block jackknife of
    ``n_groups`` blocks of ``block_days`` days, under the ASSUMPTION that its variance scatters
    as R(b) times the true variance times chi^2 on n_groups - 1 degrees of freedom over their
    number, independently of the estimate: (R(b), the median of its standard error over the
    true spread, sqrt(R(b) median(chi^2)/df), and the coverage of its t interval at
    ``confidence``, P(|t_df| <= q sqrt(R(b))), q the interval's t quantile) [-].

    >>> r, ratio, cover = block_calibration(30, 36, 0.2, 0.885)
    >>> round(float(r), 3), round(float(ratio), 3), round(float(cover), 3)
    (0.787, 0.879, 0.92)
    >>> [round(float(x), 3) for x in block_calibration(30, 36, 0.0, 0.885)]
    [1.0, 0.99, 0.95]
    """
    # scipy.stats is imported here, not with the module: it takes about 0.7 s, and every command
    # line (``squeal days`` too) imports this module for CONFIDENCE while building its parser.
    from scipy import stats

    share = block_variance_share(block_days, c, phi)
    df = np.asarray(n_groups, dtype=float) - 1.0
    q = stats.t.ppf(0.5 + confidence / 2.0, df)
    ratio = np.sqrt(share * stats.chi2.median(df) / df)
    coverage = 1.0 - 2.0 * stats.t.sf(q * np.sqrt(share), df)
    return share, ratio, coverage


@dataclass(frozen=True)
class BlockChoice:
    """The block of a delete-one-block jackknife chosen from a day table's residuals:
    ``block_days`` [days], the fitted persistence ``c``, ``phi`` (:func:`persistence`),
    ``variance_share`` R(block_days) (:func:`block_variance_share`) and the ``span_days`` of
    calendar days the blocks are cut from."""

    block_days: int
    c: float
    phi: float
    variance_share: float
    span_days: int

    @property
    def last_block_days(self) -> int:
        """Length of the last block [days] (:func:`last_block_days`)."""
        return last_block_days(self.span_days, self.block_days)


def last_block_days(span_days: int, block_days: int) -> int:
    """Length [days] of the last block when ``span_days`` calendar days are cut into blocks of
    ``block_days`` from the first day (:func:`block_index`): ``block_days`` when they divide the
    span, else the remainder. The last block is a group of the jackknife like the others.

    >>> last_block_days(1095, 136), last_block_days(1088, 136), last_block_days(730, 91)
    (7, 136, 2)
    """
    return int(span_days) - (int(span_days) - 1) // int(block_days) * int(block_days)


def choose_block_days(offsets, residuals, share: float = BLOCK_VARIANCE_SHARE,
                      min_blocks: int = MIN_BLOCKS, max_lag: int = MAX_LAG_DAYS
                      ) -> BlockChoice:
    """The shortest block b [days] with R(b) >= ``share`` for the persistence of the day
    residuals, at most span // ``min_blocks`` days (module docstring). Errs on the long side:
    days without persistence can be read as a faint, long one (a small c at phi near 1), which
    makes the blocks longer and the intervals wider than needed, never narrower; discarding a
    weak persistence as noise would make them too narrow (on one-year campaigns of the
    stand-in, a white-noise test at lag one did: coverage 90-93.3 % instead of 93-94.5 %)."""
    offsets = np.asarray(offsets, dtype=np.int64)
    span = int(offsets.max()) + 1
    longest = max(1, span // min_blocks)
    c, phi = persistence(residual_autocorrelation(offsets, residuals,
                                                  max(2, min(max_lag, span // 4))))
    b = np.arange(1, longest + 1)
    enough = np.flatnonzero(block_variance_share(b, c, phi) >= share)
    block = int(b[enough[0]]) if enough.size else longest
    return BlockChoice(block, c, phi, float(block_variance_share(block, c, phi)), span)


def block_index(offsets, block_days: int) -> np.ndarray:
    """0, 1, 2, ... for the consecutive block of ``block_days`` days each day falls in
    (blocks without days are skipped)."""
    return pd.factorize(np.asarray(offsets, dtype=np.int64) // int(block_days), sort=True)[0]


def pearson_residuals(n_passes, n_squeal, probability) -> np.ndarray:
    """(y - n P) / sqrt(n P (1 - P)) of each day's counts at the fitted P [-]."""
    n = np.asarray(n_passes, dtype=float)
    p = np.clip(np.asarray(probability, dtype=float), 1e-12, 1.0 - 1e-12)
    return (np.asarray(n_squeal, dtype=float) - n * p) / np.sqrt(n * p * (1.0 - p))


def jackknife_groups(days: pd.DataFrame, interval: str, probability):
    """(groups, calendar months, BlockChoice or None) of a fit's jackknife: the group of each
    day (0, 1, ...; None for independent days -- ``interval`` "days", or fewer than
    :data:`MIN_JACKKNIFE_MONTHS` calendar months of dated days), the calendar months spanned,
    and for ``interval`` "block" the block chosen from the Pearson residuals of the days'
    counts at the fitted ``probability`` (:func:`choose_block_days`)."""
    month = calendar_month_index(days)
    n_months = 0 if month is None else int(month.max()) + 1
    if interval == "days" or n_months < MIN_JACKKNIFE_MONTHS:
        return None, n_months, None
    if interval == "month":
        return month, n_months, None
    offsets = day_offsets(days)
    block = choose_block_days(offsets, pearson_residuals(days["n_passes"], days["n_squeal"],
                                                         probability))
    return block_index(offsets, block.block_days), n_months, block


def describe(n_groups: int, n_months: int, block: BlockChoice | None) -> str:
    """How a jackknife's intervals were made, in words (``SquealFit.se_method``)."""
    if block is None:
        return f"delete-one-month jackknife over {n_months} calendar months"
    return (f"delete-one-block jackknife over "
            f"{blocks_phrase(n_groups, block.block_days, block.last_block_days)} "
            "(chosen from the residuals' persistence)")


def blocks_phrase(n_blocks: int, block_days: int, last_block_days: int) -> str:
    """A block jackknife's blocks in words, with the true length of the last one (the
    ``n_blocks``, ``block_days`` and ``last_block_days`` of a fit).

    >>> blocks_phrase(9, 136, 7)
    '9 blocks of 136 days, the last of 7'
    >>> blocks_phrase(8, 136, 136)
    '8 blocks of 136 days'
    """
    tail = "" if last_block_days == block_days else f", the last of {last_block_days}"
    return f"{n_blocks} blocks of {block_days} days{tail}"


def bins_fit_estimates(rh_d, p_d, bin_d, group_d, n_bins, kappa, mu_intercept, mu_slope,
                       theta, refit, iterations: int = 30):
    """The bins fit (least squares of the bin means, :mod:`squeal.stats.fitting`) with each calendar
    month left out in turn, one row (alpha, beta) per month; None if one cannot be fitted.

    ``rh_d``, ``p_d``, ``bin_d``, ``group_d``: each day's mean RH [%], squeal fraction, bin
    (0 .. ``n_bins`` - 1) and month (:func:`calendar_month_index`). All months are refitted side
    by side by Gauss-Newton steps from the full-data estimate ``theta``; a month whose steps do
    not settle below 1e-12 is refitted on its own by ``refit(rh_mean, p_mean)`` (the one-fit
    least squares, :func:`squeal.stats.fitting.least_squares_bins`), which raises
    :class:`SquealError` if it cannot."""
    n_groups = int(group_d.max()) + 1
    cell = group_d * n_bins + bin_d

    def per_cell(weights):
        return np.bincount(cell, weights, minlength=n_groups * n_bins).reshape(n_groups, -1)

    count, p_sum, rh_sum = per_cell(None), per_cell(p_d), per_cell(rh_d)
    n = count.sum(0) - count  # days of each bin with month g left out, (months, bins)
    use = n >= 2
    with np.errstate(invalid="ignore", divide="ignore"):
        p = np.where(use, (p_sum.sum(0) - p_sum) / n, 0.0)
        rh = np.where(use, (rh_sum.sum(0) - rh_sum) / n, 0.0)
    if np.any(use.sum(1) < 2) or np.any(np.all(p == 0.0, axis=1)):
        return None
    mu = models.friction_from_humidity(rh, mu_intercept, mu_slope)
    estimates = np.tile(np.asarray(theta, dtype=float), (n_groups, 1))
    settled = np.zeros(n_groups, dtype=bool)
    with np.errstate(all="ignore"):
        for _ in range(iterations):
            eta = SQRT2 * models.erf_argument_complex(mu, estimates[:, :1], estimates[:, 1:],
                                                      kappa)
            residual = (ndtr(eta) - p) * use
            dp = SQRT2 * models.standard_normal_pdf(eta) * use
            jac = np.stack([dp, dp * mu], axis=-1)
            normal = np.einsum("gki,gkj->gij", jac, jac)
            # a group whose steps ran away (a singular system) is refitted on its own below
            solvable = np.abs(np.linalg.det(normal)) > 0
            step = np.zeros_like(estimates)
            step[solvable] = -np.linalg.solve(
                normal[solvable],
                np.einsum("gki,gk->gi", jac, residual)[solvable][:, :, None])[:, :, 0]
            step[~solvable] = np.nan
            estimates = np.where(settled[:, None], estimates, estimates + step)
            settled |= np.all(np.abs(step) < 1e-12, axis=1)
            if settled.all():
                break
    for g in np.flatnonzero(~(settled & np.all(np.isfinite(estimates), axis=1))):
        try:
            estimates[g] = refit(rh[g, use[g]], p[g, use[g]])
        except SquealError:
            return None
    return estimates


def mle_fit_estimates(mu_d, n_d, y_d, group_d, kappa, theta, iterations: int = 8,
                      months_at_once: int = 48):
    """The probit maximum likelihood of the daily counts (:mod:`squeal.stats.fitting`, ``"mle"``)
    with each calendar month left out in turn, one row (alpha, beta) per month, by Fisher
    scoring from the full-data estimate ``theta`` (``months_at_once`` months side by side, to
    bound memory); None if one does not converge.

    ``mu_d``, ``n_d``, ``y_d``, ``group_d``: each day's friction mu(H) [-], passes, squeal
    events and month (:func:`calendar_month_index`)."""
    n_groups = int(group_d.max()) + 1
    x = SQRT2 * np.column_stack([np.ones_like(mu_d), mu_d])
    keep = group_d[None, :] != np.arange(n_groups)[:, None]  # row g: every day but month g's
    try:
        estimates, last_step = probit.fisher_scoring(x, n_d, y_d, -SQRT2 * kappa, theta, keep,
                                                     iterations, fits_at_once=months_at_once)
    except np.linalg.LinAlgError:  # a refit's information became singular: none to report
        return None
    return estimates if last_step < 1e-8 else None


def covariance(estimates) -> np.ndarray:
    """(G-1)/G sum_g (theta_g - mean)(theta_g - mean)' of the G leave-one-group-out (month or
    block) estimates (rows of ``estimates``)."""
    g = len(estimates)
    centred = estimates - estimates.mean(axis=0)
    return (g - 1) / g * centred.T @ centred
