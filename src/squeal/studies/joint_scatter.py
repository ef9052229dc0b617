"""Why Hotelling's ellipse under-covers: the scatter of the jackknife's estimated correlation.

The joint region of (alpha, beta) (:mod:`squeal.stats.intervals`) is a parallelogram in (lambda,
beta), lambda = alpha + beta mu_bar: it uses only the two standard errors. Hotelling's ellipse
of the same jackknife covariance C also uses the estimated correlation of lambda_hat and
beta_hat, and its bound holds only if C scatters like a Wishart matrix on the jackknife's
degrees of freedom nu (blocks - 1). On SYNTHETIC campaigns this module measures one way in
which it does not: the campaign-to-campaign standard deviation of the estimated correlation
r_hat, against that of the correlation of a Wishart matrix on each campaign's own nu whose true
correlation is the estimates' correlation across campaigns (:func:`correlation_scatter`,
:func:`scatter_summary`; ``benchmarks/bench_joint_scatter.py`` writes
``benchmarks/results/joint_scatter.csv``). Every campaign here is SYNTHETIC.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from squeal import models
from squeal.errors import SquealError
from squeal.stats import fitting
from squeal.studies import synthetic

#: The committed results of ``benchmarks/bench_joint_scatter.py``.
RESULTS_CSV = ("benchmarks", "results", "joint_scatter.csv")


def estimated_correlation(fit: fitting.SquealFit) -> float:
    """The fit's estimated correlation of lambda_hat and beta_hat, from its covariance C:
    (C_ab + mu_bar C_bb) / (se(lambda) se(beta)) [-].

    >>> import math
    >>> f = fitting.fit_squeal_model(synthetic.simulate_days(1, 730), 1.84, method="mle")
    >>> -1.0 <= estimated_correlation(f) <= 1.0
    True
    """
    c, region = np.asarray(fit.covariance, dtype=float), fit.joint_region
    return float((c[0, 1] + region.mu_bar * c[1, 1]) / (region.level_se * math.sqrt(c[1, 1])))


def correlation_scatter(design: synthetic.CampaignDesign, n_days: int, n_campaigns: int,
                        seed: int = 0, method: str = "mle") -> pd.DataFrame:
    """Fit ``n_campaigns`` synthetic campaigns of ``design`` (seeds ``seed``, ...) with the
    default (block) intervals; one row per campaign: ``seed``, ``level`` (lambda_hat),
    ``beta``, ``r_hat`` (:func:`estimated_correlation`) and ``df`` (the jackknife's nu).
    Campaigns that cannot be fitted are left out."""
    kappa = float(models.speed_ratio_kappa(design.mean_speed_kmh, design.sd_speed_kmh))
    rows = []
    for s in range(seed, seed + n_campaigns):
        try:
            fit = fitting.fit_squeal_model(synthetic.simulate_days(s, n_days, design=design),
                                           kappa, method=method)
        except SquealError:
            continue
        rows.append({"seed": s, "level": fit.joint_region.level, "beta": fit.beta,
                     "r_hat": estimated_correlation(fit), "df": fit.interval_df})
    return pd.DataFrame(rows)


def wishart_correlations(df, rho: float, seed: int = 0) -> np.ndarray:
    """The correlation of one Wishart matrix on each of the degrees of freedom ``df`` with
    true correlation ``rho`` (drawn with a generator seeded by ``seed``): the law Hotelling's
    bound assumes r_hat follows [-].

    >>> r = wishart_correlations(np.full(20000, 8), 0.0)
    >>> round(float(r.std()), 2)  # 1/sqrt(nu) at rho = 0
    0.35
    """
    rng = np.random.default_rng(seed)
    cov = np.array([[1.0, rho], [rho, 1.0]])
    out = np.empty(len(df))
    for i, nu in enumerate(np.asarray(df, dtype=int)):
        w = rng.multivariate_normal(np.zeros(2), cov, int(nu))
        s = w.T @ w
        out[i] = s[0, 1] / math.sqrt(s[0, 0] * s[1, 1])
    return out


def scatter_summary(study: pd.DataFrame, seed: int = 0) -> dict:
    """Score a :func:`correlation_scatter` table: ``n_campaigns``, ``rho`` (the correlation of
    lambda_hat and beta_hat across campaigns), ``r_hat_median``, ``r_hat_sd`` (the
    campaign-to-campaign sd of the estimated correlation), ``wishart_sd`` (the same for
    :func:`wishart_correlations` on the campaigns' own degrees of freedom at ``rho``) and
    ``df_median``."""
    rho = float(np.corrcoef(study["level"], study["beta"])[0, 1])
    return {"n_campaigns": len(study), "rho": rho,
            "r_hat_median": float(study["r_hat"].median()),
            "r_hat_sd": float(study["r_hat"].std()),
            "wishart_sd": float(wishart_correlations(study["df"], rho, seed).std(ddof=1)),
            "df_median": float(study["df"].median())}


def load_results(path=None) -> pd.DataFrame:
    """The committed table (:data:`RESULTS_CSV`), indexed by (site, method)."""
    from squeal import paths

    table = pd.read_csv(path or paths.ROOT.joinpath(*RESULTS_CSV))
    return table.set_index(["site", "method"]).sort_index()
