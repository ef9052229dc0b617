"""The joint confidence region of eq (16)'s (alpha, beta).

The data fix the squeal probability's level and its trend with humidity, and alpha, beta are
that pair re-expressed through eq (14) (:mod:`squeal.stats.fitting`), so their estimates are nearly
perfectly correlated (about -0.998 on the synthetic stand-in) and the two marginal intervals
together say little about which pairs are plausible. The joint region here is written in the
pair the data fix:

    lambda = alpha + beta mu_bar,   beta,

lambda the erf argument of eq (16) plus kappa at the fitted days' mean friction mu_bar (eq 14
at each day's RH, averaged over days), whose estimate is nearly uncorrelated with beta's. The
region is the parallelogram |lambda - lambda_hat| <= q se(lambda), |beta - beta_hat| <= q
se(beta) with q the two-sided quantile at level sqrt(confidence) of the intervals' law
(Student's t on the jackknife's degrees of freedom, or the normal law): by Sidak's inequality
it holds both with probability >= confidence when each does with sqrt(confidence)
(:class:`JointRegion`).

Why not the ellipse (theta - theta_hat)' C^-1 (theta - theta_hat) <= Hotelling's bound: its
calibration needs C to scatter like a Wishart matrix on the jackknife's degrees of freedom.
Blocks of a seasonal climate are not exchangeable, C's smallest direction is estimated from
the same few blocks, and on the synthetic stand-in the ellipse of the block jackknife covers
the target in about 92.5 % of campaigns against about 94.5 % for the parallelogram (both
computed in ``benchmarks/results/coverage.csv``; :attr:`JointRegion.ellipse_covers` is kept for
that comparison).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats


def line_correlation(mu) -> float:
    """corr(alpha_hat, beta_hat) of a straight line alpha + beta mu fitted with equal weights
    at the points ``mu``: -mean(mu) / sqrt(mean(mu)^2 + var(mu)) (var over the points, not
    n - 1). Near -1 when the points lie in a narrow range far from mu = 0, where alpha is the
    line's value: why eq (16)'s alpha and beta are nearly collinear (module docstring) [-].

    >>> round(line_correlation([0.40, 0.45, 0.50]), 4)
    -0.9959
    >>> abs(line_correlation([-1.0, 1.0]))
    0.0
    """
    x = np.asarray(mu, dtype=float)
    return float(-x.mean() / math.sqrt(x.mean() ** 2 + x.var()))


@dataclass(frozen=True)
class JointRegion:
    """The joint region of (alpha, beta) (module docstring).

    Attributes
    ----------
    alpha, beta : float
        The estimates.
    covariance : numpy.ndarray
        Their 2 x 2 covariance.
    df : float
        Degrees of freedom of the intervals' Student t (NaN or inf: the normal law).
    confidence : float
        Level of the region.
    mu_bar : float
        The fitted days' mean friction mu(H) of eq (14) [-].
    """

    alpha: float
    beta: float
    covariance: np.ndarray
    df: float
    confidence: float
    mu_bar: float

    @property
    def level(self) -> float:
        """lambda = alpha + beta mu_bar, the estimate [-]."""
        return float(self.alpha + self.beta * self.mu_bar)

    @property
    def level_se(self) -> float:
        """Standard error of lambda: sqrt(C_aa + 2 mu_bar C_ab + mu_bar^2 C_bb) [-]."""
        c, m = np.asarray(self.covariance, dtype=float), self.mu_bar
        v = float(c[0, 0] + 2.0 * m * c[0, 1] + m * m * c[1, 1])
        return math.sqrt(v) if math.isfinite(v) and v >= 0.0 else math.nan

    @property
    def beta_se(self) -> float:
        v = float(np.asarray(self.covariance, dtype=float)[1, 1])
        return math.sqrt(v) if math.isfinite(v) and v >= 0.0 else math.nan

    @property
    def quantile(self) -> float:
        """q: the two-sided quantile at level sqrt(confidence) of the t law on :attr:`df`
        degrees of freedom (normal law without them) [-].

        >>> round(JointRegion(1.0, -1.0, np.eye(2), math.nan, 0.95, 0.45).quantile, 4)
        2.2365
        """
        p = 0.5 + math.sqrt(self.confidence) / 2.0
        if not math.isfinite(self.df):
            return float(stats.norm.ppf(p))
        return float(stats.t.ppf(p, self.df)) if self.df > 0 else math.nan

    def covers(self, alpha: float, beta: float) -> bool | None:
        """Whether the parallelogram contains (``alpha``, ``beta``); None where undefined.

        >>> r = JointRegion(1.0, -1.0, np.array([[4e-4, -7e-4], [-7e-4, 1.6e-3]]), 8.0,
        ...                 0.95, 0.45)
        >>> r.covers(1.0, -1.0), r.covers(1.05, -1.0), r.covers(1.0 + 0.45 * 0.1, -1.1)
        (True, False, True)
        """
        q, se_l, se_b = self.quantile, self.level_se, self.beta_se
        if not all(math.isfinite(v) for v in (q, se_l, se_b)):
            return None
        level = alpha + beta * self.mu_bar
        return bool(abs(level - self.level) <= q * se_l and abs(beta - self.beta) <= q * se_b)

    def corners(self) -> list[tuple[float, float]] | None:
        """The parallelogram's four corners (alpha, beta), in order around it; None where
        undefined."""
        q, se_l, se_b = self.quantile, self.level_se, self.beta_se
        if not all(math.isfinite(v) for v in (q, se_l, se_b)):
            return None
        out = []
        for sl, sb in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            b = self.beta + sb * q * se_b
            out.append((float(self.level + sl * q * se_l - b * self.mu_bar), float(b)))
        return out

    @property
    def ellipse_quantile(self) -> float:
        """Hotelling's bound 2 nu / (nu - 1) F_{2, nu - 1}(confidence) of the ellipse on
        nu = :attr:`df` degrees of freedom (chi^2_2 without them) [-]."""
        nu = self.df
        if not math.isfinite(nu):
            return float(stats.chi2.ppf(self.confidence, 2))
        if nu <= 1:
            return math.nan
        return float(2.0 * nu / (nu - 1.0) * stats.f.ppf(self.confidence, 2, nu - 1.0))

    def ellipse_covers(self, alpha: float, beta: float) -> bool | None:
        """Whether (theta - theta_hat)' C^-1 (theta - theta_hat) <= :attr:`ellipse_quantile`
        (kept for comparison, module docstring); None where undefined."""
        d = np.array([alpha - self.alpha, beta - self.beta])
        c = np.asarray(self.covariance, dtype=float)
        det = c[0, 0] * c[1, 1] - c[0, 1] ** 2
        q = self.ellipse_quantile
        if not (np.all(np.isfinite(c)) and det > 0 and math.isfinite(q)):
            return None
        t2 = (d[0] ** 2 * c[1, 1] + d[1] ** 2 * c[0, 0] - 2 * d[0] * d[1] * c[0, 1]) / det
        return bool(t2 <= q)
