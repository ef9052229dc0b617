"""The coverage study: how often each kind of interval of eq (16)'s alpha, beta contains the target.

For each site design of a SYNTHETIC network (:func:`squeal.studies.network.network_sites`, the sites
of ``squeal simulate --sites N``) this fits many campaigns of the generator's day-level version
(:func:`squeal.studies.synthetic.simulate_days`, seeds ``seed``, ``seed + 1``, ...) by each method
and
each kind of interval of :func:`squeal.stats.fitting.fit_squeal_model` (:data:`squeal.stats.fitting.
INTERVALS`), and scores them against the target each method converges to on that design
(:func:`squeal.studies.recovery.closed_form_target`) -- not the generating values, which the closed
form of eq (16) does not reach on a truncated speed law. :func:`interval_study` gives one row
per campaign, method and interval; :func:`coverage_table` the coverage of alpha, of beta and of
the joint region of (alpha, beta) (:meth:`squeal.stats.fitting.SquealFit.joint_covers`) with their
Monte Carlo standard errors sqrt(p (1 - p) / N), and the median standard error against the
spread of the estimates over campaigns. ``benchmarks/bench_coverage.py`` runs it and writes
``benchmarks/results/coverage.csv``. Every campaign here is SYNTHETIC.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd
from scipy import stats

from squeal import models
from squeal.errors import SquealError
from squeal.stats import fitting, jackknife
from squeal.studies import recovery, synthetic

#: Columns of :func:`coverage_table`, after the (site, method, interval) index.
COVERAGE_COLUMNS = (
    "n_campaigns", "alpha_coverage", "alpha_coverage_mc_se", "beta_coverage",
    "beta_coverage_mc_se", "joint_coverage", "joint_coverage_mc_se", "ellipse_coverage",
    "ellipse_coverage_mc_se", "alpha_se_median",
    "alpha_sd", "beta_se_median", "beta_sd", "alpha_bias", "beta_bias", "groups_median",
    "block_days_median", "persistence_c_median", "persistence_phi_median")


def site_designs(n_sites: int = 3, seed: int = 0, years: float = 3.0,
                 base: synthetic.CampaignDesign | None = None) -> dict:
    """``{site: (CampaignDesign, n_days)}`` of the synthetic network ``squeal simulate --sites
    n_sites --seed seed --years years`` writes (its campaign seeds are not used here); ``base``
    sets everything the sites do not vary (e.g. the speed mode)."""
    from squeal.studies import network

    return {site: (design, synthetic.n_days_of_years(years, design))
            for site, _, design in network.network_sites(n_sites, seed, base=base)}


def interval_study(design: synthetic.CampaignDesign, n_days: int, n_campaigns: int,
                   seed: int = 0, methods=fitting.METHODS, intervals=fitting.INTERVALS,
                   fixed_block_days=(), **fit_kwargs) -> pd.DataFrame:
    """Fit ``n_campaigns`` synthetic campaigns of ``design`` (``n_days`` each) by every method
    and interval kind; one row per campaign, method and interval.

    kappa is eq (15) of the design's speed law (as
    :func:`squeal.studies.recovery.closed_form_target`
    assumes). Columns: ``seed``, ``method``, ``interval``, ``alpha``, ``beta``, ``alpha_se``,
    ``beta_se``, the interval ends ``alpha_lo`` ... ``beta_hi``, ``target_alpha``,
    ``target_beta``, ``alpha_covers``, ``beta_covers``, ``joint_covers`` (of the target),
    ``groups`` (jackknife groups; 0 for independent days) and ``block_days``. Campaigns a
    method cannot fit are left out. ``fixed_block_days`` adds, for the diagnosis, a
    delete-one-block jackknife of each of those block lengths [days] (interval
    ``"fixed<b>"``, :func:`fixed_block_fit`).
    """
    kappa = float(models.speed_ratio_kappa(design.mean_speed_kmh, design.sd_speed_kmh))
    width = fit_kwargs.get("bin_width_percent", 10.0)
    targets = {m: recovery.closed_form_target(design, n_days, m, width, kappa)
               for m in methods}
    rows = []
    for s in range(seed, seed + n_campaigns):
        days = synthetic.simulate_days(s, n_days, design=design)
        for method in methods:
            ta, tb = targets[method]
            fits = []
            for interval in intervals:
                try:
                    fits.append(fitting.fit_squeal_model(days, kappa, method=method,
                                                         interval=interval, **fit_kwargs))
                except SquealError:
                    continue
            if fits and fixed_block_days:
                fits += [f for b in fixed_block_days
                         if (f := fixed_block_fit(days, fits[0], b)) is not None]
            for f in fits:
                (a_lo, a_hi), (b_lo, b_hi) = (ci or (math.nan, math.nan)
                                              for ci in (f.alpha_ci, f.beta_ci))
                rows.append({
                    "seed": s, "method": method, "interval": f.interval,
                    "alpha": f.alpha, "beta": f.beta, "alpha_se": f.alpha_se,
                    "beta_se": f.beta_se, "alpha_lo": a_lo, "alpha_hi": a_hi,
                    "beta_lo": b_lo, "beta_hi": b_hi, "target_alpha": ta, "target_beta": tb,
                    "alpha_covers": a_lo <= ta <= a_hi, "beta_covers": b_lo <= tb <= b_hi,
                    "joint_covers": bool(f.joint_covers(ta, tb)),
                    "ellipse_covers": bool(f.joint_region.ellipse_covers(ta, tb)),
                    "groups": f.n_blocks, "block_days": f.block_days,
                    "persistence_c": f.persistence_c, "persistence_phi": f.persistence_phi})
    return pd.DataFrame(rows)


def fixed_block_fit(days: pd.DataFrame, fit: fitting.SquealFit, block_days: int):
    """``fit`` with the intervals of a delete-one-block jackknife of blocks of ``block_days``
    days fixed in advance (not chosen from the data; interval ``"fixed<b>"``), or None if a
    block's refit fails: the diagnosis of how long blocks must be."""
    days = days.loc[days["n_passes"] > 0]
    offsets = jackknife.day_offsets(days)
    groups = jackknife.block_index(offsets, block_days)
    estimates = fitting.group_estimates(
        days, fit.method, groups, len(fit.bins),
        fit.bin_width_percent, fit.kappa, fit.mu_intercept, fit.mu_slope_per_rh_percent,
        np.array([fit.alpha, fit.beta]))
    if estimates is None:
        return None
    cov = jackknife.covariance(estimates)
    q = float(stats.t.ppf(0.5 + fit.confidence / 2.0, len(estimates) - 1))
    return dataclasses.replace(
        fit, covariance=cov, n_blocks=len(estimates), block_days=int(block_days),
        last_block_days=jackknife.last_block_days(int(offsets.max()) + 1, block_days),
        interval=f"fixed{int(block_days)}",
        alpha_ci=fitting.normal_interval(fit.alpha, cov[0, 0], q),
        beta_ci=fitting.normal_interval(fit.beta, cov[1, 1], q))


def network_interval_study(n_campaigns: int, n_sites: int = 3, network_seed: int = 0,
                           years: float = 3.0, seed: int = 0,
                           base: synthetic.CampaignDesign | None = None,
                           **kwargs) -> pd.DataFrame:
    """:func:`interval_study` for every site design of :func:`site_designs` (of ``base``), with
    a ``site`` column (site k's campaigns use seeds ``seed + k n_campaigns``, ...)."""
    parts = []
    for k, (site, (design, n_days)) in enumerate(
            site_designs(n_sites, network_seed, years, base).items()):
        part = interval_study(design, n_days, n_campaigns, seed + k * n_campaigns, **kwargs)
        parts.append(part.assign(site=site))
    return pd.concat(parts, ignore_index=True)


def coverage_table(study: pd.DataFrame) -> pd.DataFrame:
    """Score an :func:`interval_study` (or :func:`network_interval_study`) table: one row per
    (site,) method and interval with :data:`COVERAGE_COLUMNS` (coverage as a fraction; its
    Monte Carlo standard error sqrt(p (1 - p) / N); ``*_se_median`` the median standard error
    of the fits against ``*_sd`` the spread of the estimates; ``*_bias`` the mean estimate
    minus the target)."""
    keys = [k for k in ("site", "method", "interval") if k in study.columns]
    out = {}
    for key, g in study.groupby(keys, sort=False):
        n = len(g)
        row = {"n_campaigns": n}
        for what in ("alpha", "beta", "joint", "ellipse"):
            p = float(g[f"{what}_covers"].mean())
            row[f"{what}_coverage"] = p
            row[f"{what}_coverage_mc_se"] = math.sqrt(p * (1.0 - p) / n)
        for name in ("alpha", "beta"):
            row[f"{name}_se_median"] = float(g[f"{name}_se"].median())
            row[f"{name}_sd"] = float(g[name].std())
            row[f"{name}_bias"] = float((g[name] - g[f"target_{name}"]).mean())
        row["groups_median"] = float(g["groups"].median())
        row["block_days_median"] = float(g["block_days"].median())
        row["persistence_c_median"] = float(g["persistence_c"].median())
        row["persistence_phi_median"] = float(g["persistence_phi"].median())
        out[key] = row
    frame = pd.DataFrame.from_dict(out, orient="index")
    frame.index = pd.MultiIndex.from_tuples(list(out), names=keys)
    return frame[list(COVERAGE_COLUMNS)].astype({"n_campaigns": int})


def pooled_coverage(table: pd.DataFrame) -> pd.DataFrame:
    """The coverage of :func:`coverage_table` pooled over sites, per method and interval
    (campaign-weighted), with Monte Carlo standard errors."""
    rows = {}
    for key, g in table.groupby(["method", "interval"], sort=False):
        n = int(g["n_campaigns"].sum())
        row = {"n_campaigns": n}
        for what in ("alpha", "beta", "joint", "ellipse"):
            p = float(np.sum(g[f"{what}_coverage"] * g["n_campaigns"]) / n)
            row[f"{what}_coverage"] = p
            row[f"{what}_coverage_mc_se"] = math.sqrt(p * (1.0 - p) / n)
        rows[key] = row
    frame = pd.DataFrame.from_dict(rows, orient="index")
    frame.index = pd.MultiIndex.from_tuples(list(rows), names=["method", "interval"])
    return frame


#: The committed results of ``benchmarks/bench_coverage.py`` (3-year and 1-year campaigns).
RESULTS_CSV = ("benchmarks", "results", "coverage.csv")


def load_results(path=None, speed_per: str | None = None) -> pd.DataFrame:
    """The committed coverage table (:data:`RESULTS_CSV` under the repository, or ``path``)
    of the campaigns whose speeds were drawn per ``speed_per`` (default: the generator's
    default mode), indexed by (years, site, method, interval)."""
    table = _rows_of_mode(_read_results(path, RESULTS_CSV), speed_per)
    return table.set_index(["years", "site", "method", "interval"]).sort_index()


def _read_results(path, default) -> pd.DataFrame:
    """A committed results table; rows written before the speed mode was recorded were per
    axle pass (the generator had no other mode)."""
    from squeal import paths

    table = pd.read_csv(path or paths.ROOT.joinpath(*default))
    if "speed_per" not in table.columns:
        table["speed_per"] = "axle"
    table["speed_per"] = table["speed_per"].fillna("axle")
    return table


def _rows_of_mode(table: pd.DataFrame, speed_per: str | None) -> pd.DataFrame:
    mode = speed_per or synthetic.CampaignDesign().speed_per
    rows = table[table["speed_per"] == mode]
    if rows.empty:
        raise SquealError(f"no committed coverage results for speeds drawn per {mode}")
    return rows.drop(columns="speed_per")


def merge_results(old: pd.DataFrame | None, new: pd.DataFrame,
                  keys=("speed_per", "years")) -> pd.DataFrame:
    """``new`` rows in place of the rows of ``old`` with the same ``keys`` (a benchmark run
    replaces its own earlier results and keeps the others')."""
    if old is None or old.empty:
        return new
    if "speed_per" not in old.columns:
        old = old.assign(speed_per="axle")
    old = old.assign(speed_per=old["speed_per"].fillna("axle"))
    done = pd.MultiIndex.from_frame(new[list(keys)].drop_duplicates())
    keep = ~pd.MultiIndex.from_frame(old[list(keys)]).isin(done)
    return pd.concat([old[keep], new], ignore_index=True)


def results_table(table: pd.DataFrame, years: float) -> pd.DataFrame:
    """Coverage of alpha, beta and the joint region in percent, with their Monte Carlo
    standard errors, pooled over sites (:func:`pooled_coverage`), for the campaigns of
    ``years`` of a :func:`load_results` table; one row per (method, interval)."""
    pooled = pooled_coverage(table.xs(years, level="years"))
    out = {}
    for what, label in (("alpha", "α"), ("beta", "β"), ("joint", "joint region"),
                        ("ellipse", "ellipse")):
        out[f"{label} [%]"] = 100 * pooled[f"{what}_coverage"]
        out[f"{label} ± [%]"] = 100 * pooled[f"{what}_coverage_mc_se"]
    return pd.DataFrame(out)


def pooled_interval_study(n_campaigns: int, n_sites: int = 3, network_seed: int = 0,
                          years: float = 3.0, seed: int = 0, intervals=None,
                          base: synthetic.CampaignDesign | None = None) -> pd.DataFrame:
    """The coverage of the POOLED fit's beta (:func:`squeal.stats.pooled.fit_pooled`, common beta,
    one alpha per site) on ``n_campaigns`` SYNTHETIC networks of the site designs of
    :func:`site_designs` (those of ``squeal simulate --sites n_sites``), by each interval kind
    of :data:`squeal.stats.pooled.INTERVALS`, against the pooled target
    (:func:`squeal.studies.recovery.pooled_closed_form_target`). Campaign c draws site k's days with
    :func:`squeal.studies.synthetic.simulate_days` seed ``seed + c n_sites + k``; kappa is eq (15)
    of
    each design's speed law (as the target assumes). One row per campaign and interval:
    ``seed``, ``interval``, ``beta``, ``beta_se``, ``beta_lo``, ``beta_hi``, ``target_beta``,
    ``beta_covers``, ``groups``, ``block_days``; campaigns an interval cannot fit are left out.
    """
    from squeal.stats import pooled

    intervals = intervals or pooled.INTERVALS
    designs = site_designs(n_sites, network_seed, years, base)
    sites = list(designs)
    kappa = {s: float(models.speed_ratio_kappa(d.mean_speed_kmh, d.sd_speed_kmh))
             for s, (d, _) in designs.items()}
    target, _ = recovery.pooled_closed_form_target({s: d for s, (d, _) in designs.items()},
                                                   {s: n for s, (_, n) in designs.items()},
                                                   kappa)
    rows = []
    for c in range(n_campaigns):
        first = seed + c * n_sites
        frames = {s: synthetic.simulate_days(first + k, n, design=d)
                  for k, (s, (d, n)) in enumerate(designs.items())}
        for interval in intervals:
            try:
                f = pooled.fit_pooled(frames, kappa, interval=interval)
            except SquealError:
                continue
            lo, hi = f.beta_ci or (math.nan, math.nan)
            rows.append({"seed": first, "interval": f.interval, "beta": f.beta,
                         "beta_se": math.sqrt(f.covariance[len(sites), len(sites)]),
                         "beta_lo": lo, "beta_hi": hi, "target_beta": target,
                         "beta_covers": bool(lo <= target <= hi), "groups": f.n_blocks,
                         "block_days": f.block_days})
    return pd.DataFrame(rows)


def pooled_coverage_table(study: pd.DataFrame) -> pd.DataFrame:
    """Score a :func:`pooled_interval_study`: one row per interval kind with ``n_campaigns``,
    ``beta_coverage`` (a fraction) and its Monte Carlo standard error sqrt(p (1 - p) / N),
    ``beta_se_median`` against ``beta_sd`` (the spread of the estimates), ``beta_bias`` (mean
    estimate minus the target), ``groups_median`` and ``block_days_median``."""
    out = {}
    for interval, g in study.groupby("interval", sort=False):
        n = len(g)
        p = float(g["beta_covers"].mean())
        out[interval] = {"n_campaigns": n, "beta_coverage": p,
                         "beta_coverage_mc_se": math.sqrt(p * (1.0 - p) / n),
                         "beta_se_median": float(g["beta_se"].median()),
                         "beta_sd": float(g["beta"].std()),
                         "beta_bias": float((g["beta"] - g["target_beta"]).mean()),
                         "groups_median": float(g["groups"].median()),
                         "block_days_median": float(g["block_days"].median())}
    frame = pd.DataFrame.from_dict(out, orient="index")
    frame.index.name = "interval"
    return frame.astype({"n_campaigns": int})


#: The committed results of ``benchmarks/bench_coverage.py --pooled``.
POOLED_RESULTS_CSV = ("benchmarks", "results", "coverage_pooled.csv")


def load_pooled_results(path=None, speed_per: str | None = None) -> pd.DataFrame:
    """The committed pooled coverage table (:data:`POOLED_RESULTS_CSV`) of the networks whose
    speeds were drawn per ``speed_per`` (default: the generator's default), indexed by
    interval."""
    return _rows_of_mode(_read_results(path, POOLED_RESULTS_CSV), speed_per).set_index(
        "interval")


def calibration_table(table: pd.DataFrame, years: float) -> pd.DataFrame:
    """What R(b) predicts against what the campaigns of ``years`` of a :func:`load_results`
    table show, for beta's jackknife intervals (calendar months, fixed blocks and the chosen
    block): one row per (method, interval), the mean over sites of ``R`` (R(b) at each site's
    median persistence, :func:`squeal.stats.jackknife.block_variance_share`; months taken as 30
    days),
    ``se_ratio_predicted`` and ``coverage_predicted`` (:func:`squeal.stats.jackknife.
    block_calibration`, on each site's median number of groups), ``se_ratio`` (the median
    standard error over the spread of the estimates) and ``coverage`` [-]."""
    rows = {}
    at = table.xs(years, level="years")
    for (site, method, interval), row in at.iterrows():
        if interval == "days":
            continue
        block = at.loc[(site, method, "block")]
        days = 30.0 if interval == "month" else row["block_days_median"]
        share, ratio, cover = jackknife.block_calibration(
            days, row["groups_median"], block["persistence_c_median"],
            block["persistence_phi_median"])
        rows[(site, method, interval)] = {
            "R": float(share), "se_ratio_predicted": float(ratio),
            "se_ratio": row["beta_se_median"] / row["beta_sd"],
            "coverage_predicted": float(cover), "coverage": row["beta_coverage"]}
    frame = pd.DataFrame.from_dict(rows, orient="index")
    frame.index.names = ["site", "method", "interval"]
    return frame.groupby(level=["method", "interval"]).mean()


#: The committed results of ``benchmarks/bench_passfit.py`` (one row per campaign and fit).
PASSES_RESULTS_CSV = ("benchmarks", "results", "passfit.csv")


def load_passes_results(path=None) -> pd.DataFrame:
    """The committed pass-level fit study (:data:`PASSES_RESULTS_CSV`, or ``path``)."""
    from squeal import paths

    return pd.read_csv(path or paths.ROOT.joinpath(*PASSES_RESULTS_CSV))


def passes_coverage_table(study: pd.DataFrame, confidence: float = jackknife.CONFIDENCE
                          ) -> pd.DataFrame:
    """Score a pass-level study (``benchmarks/bench_passfit.py``): per (method, interval),
    ``n_campaigns``, the coverage of the target and of the generating value for alpha and
    beta with Monte Carlo standard errors sqrt(p (1 - p) / N), the mean estimate minus the
    target (``*_bias``) and its Monte Carlo standard error, the spread of the estimates, the
    median standard error, and the share of campaigns whose estimate lies within 3 of its own
    standard errors of the generating value (``*_within_3se``)."""
    out = {}
    for key, g in study.groupby(["method", "interval"], sort=False):
        n = len(g)
        row = {"n_campaigns": n}
        for name in ("alpha", "beta"):
            for ref, label in ((g[f"target_{name}"], "coverage"),
                               (g[f"generating_{name}"], "coverage_generating")):
                p = float(((g[f"{name}_lo"] <= ref) & (ref <= g[f"{name}_hi"])).mean())
                row[f"{name}_{label}"] = p
                row[f"{name}_{label}_mc_se"] = math.sqrt(p * (1.0 - p) / n)
            row[f"{name}_bias"] = float((g[name] - g[f"target_{name}"]).mean())
            row[f"{name}_bias_mc_se"] = float(g[name].std() / math.sqrt(n))
            row[f"{name}_sd"] = float(g[name].std())
            row[f"{name}_se_median"] = float(g[f"{name}_se"].median())
            row[f"{name}_within_3se"] = float(
                (np.abs(g[name] - g[f"generating_{name}"]) <= 3 * g[f"{name}_se"]).mean())
        row["groups_median"] = float(g["groups"].median())
        row["block_days_median"] = float(g["block_days"].median())
        out[key] = row
    frame = pd.DataFrame.from_dict(out, orient="index")
    frame.index = pd.MultiIndex.from_tuples(list(out), names=["method", "interval"])
    return frame.astype({"n_campaigns": int})


def width_ratio_summary(study: pd.DataFrame, reference: str = "mle",
                        name: str = "beta") -> pd.DataFrame:
    """Per interval kind of the pass-level fit, the ratio of the ``reference`` daily fit's
    interval width of ``name`` to the pass-level fit's on the same campaign [-]: its median,
    5 % and 95 % quantiles, and the share of campaigns with a ratio of at least 3."""
    width = (study[f"{name}_hi"] - study[f"{name}_lo"]).to_numpy()
    ref = study[study["method"] == reference].set_index("seed")
    ref_width = (ref[f"{name}_hi"] - ref[f"{name}_lo"])
    rows = {}
    for interval, g in study[study["method"] == "passes"].groupby("interval", sort=False):
        ratio = ref_width.reindex(g["seed"]).to_numpy() / width[g.index]
        rows[interval] = {"n_campaigns": len(g), "ratio_median": float(np.median(ratio)),
                          "ratio_p05": float(np.quantile(ratio, 0.05)),
                          "ratio_p95": float(np.quantile(ratio, 0.95)),
                          "share_at_least_3": float(np.mean(ratio >= 3.0))}
    frame = pd.DataFrame.from_dict(rows, orient="index")
    frame.index.name = "interval"
    return frame
