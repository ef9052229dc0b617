"""Simultaneous coverage over seeds: how often do every site's intervals cover at once?

A network fit (``squeal simulate --sites 3 --out N && squeal fit --passes N/passes
--weather N/weather.csv --sites N/sites.csv --by site --json``) gives each site's alpha and
beta of eq (16) with an interval. Whether all of them contain their targets is, at one seed,
one draw of a random event.
``benchmarks/bench_simultaneous_coverage.py`` runs those commands (as subprocesses of
``squeal``)
at seeds 0 ... K-1 (``--seed k``: each seed is a new SYNTHETIC network, its sites' alpha, beta
and traffic drawn too, :func:`squeal.studies.network.network_sites`), with the default bins fit and
with ``--method mle``,
and keeps from each JSON output one row per seed, site and method (:func:`site_rows`) and one
per seed and method for the pooled beta (:func:`pooled_row`): the estimates, the intervals,
the targets they should contain and the covers flags ``squeal fit`` reports itself.

:func:`simultaneous_coverage_summary` scores those rows (an :class:`SimultaneousCoverage`): per
site and method
the coverage of alpha, beta, both, and the joint region, each with its Monte Carlo standard
error sqrt(p (1 - p) / K); per method the share of seeds at which the simultaneous check
passes (every site's alpha and beta intervals contain the target; the variant: every site's joint
region does), against the share expected if the sites' misses were independent (the product
of the sites' rates); and where the reference seed (0, the default of ``--seed``) stands.
Every network here is SYNTHETIC.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd

from squeal import results
from squeal.errors import SquealError

#: Columns of the per-site rows (:func:`site_rows`), in the committed CSV's order.
SITE_COLUMNS = (
    "seed", "site", "method", "tz", "truth_alpha", "truth_beta", "target_alpha",
    "target_beta", "alpha", "beta", "alpha_se", "beta_se", "corr_alpha_beta", "alpha_lo",
    "alpha_hi", "beta_lo", "beta_hi", "alpha_covers", "beta_covers", "joint_covers",
    "n_blocks", "block_days", "interval_df", "n_days", "error")
#: Columns of the pooled rows (:func:`pooled_row`).
POOLED_COLUMNS = ("seed", "method", "target_beta", "beta", "beta_lo", "beta_hi",
                  "beta_covers", "n_blocks", "block_days", "error")


def _nan(value) -> float:
    return math.nan if value is None else float(value)


def site_rows(out: dict, seed: int, method: str) -> list[dict]:
    """One row (:data:`SITE_COLUMNS`) per site of the JSON ``out`` that ``squeal fit --by site
    --json`` printed for the network of ``seed``, fitted by ``method``. The covers flags are
    the ones ``squeal fit`` reports (``target.alpha_covered`` ...); a site without a fit has
    NaN estimates, flags False and its reason in ``error``. Raises :class:`SquealError` if the
    output has no target (not a synthetic network)."""
    rows = []
    for s in out["sites"]:
        row = {"seed": int(seed), "site": s["site"], "method": method, "tz": s.get("tz")}
        if "error" in s:
            row.update({c: math.nan for c in SITE_COLUMNS if c not in row})
            row.update({"alpha_covers": False, "beta_covers": False, "joint_covers": False,
                        "error": s["error"]})
            rows.append(row)
            continue
        target, truth = s.get("target"), s.get("truth") or {}
        if target is None:
            raise SquealError(f"seed {seed}, site {s['site']}: the fit reports no target "
                              "(not a synthetic network)")
        if s["method"] != method:
            raise SquealError(f"seed {seed}, site {s['site']}: fitted by {s['method']}, "
                              f"not {method}")
        (a_lo, a_hi), (b_lo, b_hi) = (s[k] or (None, None) for k in ("alpha_ci", "beta_ci"))
        row.update({
            "truth_alpha": _nan(truth.get("alpha")), "truth_beta": _nan(truth.get("beta")),
            "target_alpha": float(target["alpha"]), "target_beta": float(target["beta"]),
            "alpha": _nan(s["alpha"]), "beta": _nan(s["beta"]),
            "alpha_se": _nan(s["alpha_se"]), "beta_se": _nan(s["beta_se"]),
            "corr_alpha_beta": _nan(s["corr_alpha_beta"]),
            "alpha_lo": _nan(a_lo), "alpha_hi": _nan(a_hi),
            "beta_lo": _nan(b_lo), "beta_hi": _nan(b_hi),
            "alpha_covers": bool(target["alpha_covered"]),
            "beta_covers": bool(target["beta_covered"]),
            "joint_covers": bool(target["joint_covered"]),
            "n_blocks": _nan(s.get("n_blocks")), "block_days": _nan(s.get("block_days")),
            "interval_df": _nan(s.get("interval_df")), "n_days": _nan(s.get("n_days")),
            "error": ""})
        rows.append(row)
    return rows


def pooled_row(out: dict, seed: int, method: str) -> dict:
    """The pooled beta of ``squeal fit --by site --json``'s output ``out`` (:data:`POOLED_
    COLUMNS`; the pooled fit is the probit MLE whatever ``--method``), with the flag the
    output reports (``pooled.target.beta_covered``); NaN and False without a pooled fit."""
    p = out.get("pooled")
    row = {"seed": int(seed), "method": method}
    if p is None or p.get("target") is None:
        row.update({c: math.nan for c in POOLED_COLUMNS if c not in row})
        row.update({"beta_covers": False,
                    "error": out.get("pooled_error") or "no pooled target"})
        return row
    lo, hi = p["beta_ci"] or (None, None)
    row.update({"target_beta": float(p["target"]["beta"]), "beta": _nan(p["beta"]),
                "beta_lo": _nan(lo), "beta_hi": _nan(hi),
                "beta_covers": bool(p["target"]["beta_covered"]),
                "n_blocks": _nan(p.get("n_blocks")), "block_days": _nan(p.get("block_days")),
                "error": ""})
    return row


def _rate(flags) -> tuple[float, float]:
    """Share of True in ``flags`` and its Monte Carlo standard error sqrt(p (1 - p) / K)."""
    flags = np.asarray(flags, dtype=bool)
    p = float(flags.mean())
    return p, math.sqrt(p * (1.0 - p) / flags.size)


def _product_rate(rates, n: int) -> tuple[float, float]:
    """The product of independent rates ``rates`` (each from ``n`` seeds) and its delta-method
    standard error sqrt(sum_i (prod / p_i)^2 p_i (1 - p_i) / n)."""
    rates = np.asarray(rates, dtype=float)
    prod = float(np.prod(rates))
    others = np.array([np.prod(np.delete(rates, i)) for i in range(rates.size)])
    return prod, float(math.sqrt(np.sum(others**2 * rates * (1.0 - rates) / n)))


def _checked(sites: pd.DataFrame) -> pd.DataFrame:
    """``sites`` with ``both_covers`` (alpha and beta); raises if the seeds of a method do not
    all hold the same sites, once each (a pass rate over unlike seeds means nothing)."""
    for method, g in sites.groupby("method", sort=False):
        per_seed = g.groupby("seed")["site"].apply(lambda s: tuple(sorted(s)))
        if per_seed.nunique() != 1 or any(len(set(s)) != len(s) for s in per_seed):
            raise SquealError(f"method {method}: the seeds do not all hold the same sites once")
    return sites.assign(both_covers=sites["alpha_covers"].astype(bool)
                        & sites["beta_covers"].astype(bool))


def site_coverage(sites: pd.DataFrame) -> pd.DataFrame:
    """Per (method, site) of :func:`site_rows` rows: ``n_seeds``, the share of seeds whose
    interval contains the target for alpha, beta, both (``both``: the simultaneous check at
    that site) and the joint region, each with its Monte Carlo standard error (``*_mc_se``), and
    ``n_errors`` (seeds without a fit, counted as misses)."""
    sites = _checked(sites)
    out = {}
    for key, g in sites.groupby(["method", "site"], sort=False):
        row = {"n_seeds": len(g)}
        for what in ("alpha", "beta", "both", "joint"):
            row[f"{what}_coverage"], row[f"{what}_coverage_mc_se"] = _rate(g[f"{what}_covers"])
        row["n_errors"] = int((g["error"].fillna("") != "").sum())
        out[key] = row
    frame = pd.DataFrame.from_dict(out, orient="index")
    frame.index = pd.MultiIndex.from_tuples(list(out), names=["method", "site"])
    return frame


def check_rates(sites: pd.DataFrame, pooled: pd.DataFrame | None = None) -> pd.DataFrame:
    """Per method: ``n_seeds``, ``n_sites``, ``n_site_misses`` (site-seeds whose alpha or
    beta interval misses) and ``n_both_miss`` (both miss); ``pass_rate``, the share of seeds
    at which every site's alpha and beta intervals contain its target (the simultaneous
    check), and
    ``independent_rate``, the product of the sites' rates of :func:`site_coverage` (what the
    pass rate would be if the sites missed independently), each with its standard error
    (``*_se``: binomial, and delta method for the product); ``joint_pass_rate`` and
    ``joint_independent_rate`` the same with the joint regions; and, given the :func:`pooled_
    row` rows, ``pooled_beta_coverage`` with its standard error."""
    sites = _checked(sites)
    per_site = site_coverage(sites)
    out = {}
    for method, g in sites.groupby("method", sort=False):
        seeds = g.groupby("seed")
        n, rates = seeds.ngroups, per_site.loc[method]
        a, b = g["alpha_covers"].astype(bool), g["beta_covers"].astype(bool)
        row = {"n_seeds": n, "n_sites": len(rates), "n_site_misses": int((~(a & b)).sum()),
               "n_both_miss": int((~a & ~b).sum())}
        for name, what in (("", "both"), ("joint_", "joint")):
            row[f"{name}pass_rate"], row[f"{name}pass_rate_se"] = _rate(
                seeds[f"{what}_covers"].all())
            row[f"{name}independent_rate"], row[f"{name}independent_rate_se"] = _product_rate(
                rates[f"{what}_coverage"], n)
        if pooled is not None:
            p = pooled.loc[pooled["method"] == method, "beta_covers"]
            row["pooled_beta_coverage"], row["pooled_beta_coverage_se"] = (
                _rate(p) if len(p) else (math.nan, math.nan))
        out[method] = row
    frame = pd.DataFrame.from_dict(out, orient="index")
    frame.index.name = "method"
    return frame.astype({"n_seeds": int, "n_sites": int, "n_site_misses": int,
                         "n_both_miss": int})


def seed_position(sites: pd.DataFrame, seed: int = 0, site: str = "S01") -> pd.DataFrame:
    """Where ``site`` at ``seed`` (seed 0: the default of ``--seed``) stands among the seeds, per
    method: ``beta_deviation`` (estimate - target), ``beta_deviation_sd`` (the standard
    deviation of that deviation over the seeds at that site, each seed its own network),
    ``beta_z`` (their ratio), ``beta_share_as_far`` (share of seeds at that site whose
    |deviation| is at least as large); ``beta_t`` (deviation / the fit's own standard error)
    with ``beta_t_share_as_far``; ``beta_se_share_below``, the share of seeds at that site
    whose standard error of beta is smaller than the reference's; and whether the simultaneous
    check passes at that seed (``check_passes``: every site's alpha and beta intervals contain
    the target)."""
    sites = _checked(sites)
    out = {}
    for method, g in sites.groupby("method", sort=False):
        at = g.loc[g["site"] == site]
        ref = at.loc[at["seed"] == seed]
        if len(ref) != 1:
            raise SquealError(f"method {method}: no row of site {site} at seed {seed}")
        dev = (at["beta"] - at["target_beta"]).to_numpy()
        t = dev / at["beta_se"].to_numpy()
        d0 = float(ref["beta"].iloc[0] - ref["target_beta"].iloc[0])
        t0 = d0 / float(ref["beta_se"].iloc[0])
        sd = float(np.nanstd(dev, ddof=1))
        out[method] = {
            "beta_deviation": d0, "beta_deviation_sd": sd, "beta_z": d0 / sd,
            "beta_share_as_far": float(np.mean(np.abs(dev) >= abs(d0))),
            "beta_t": t0, "beta_t_share_as_far": float(np.mean(np.abs(t) >= abs(t0))),
            "beta_se_share_below": float(np.mean(at["beta_se"] < ref["beta_se"].iloc[0])),
            "check_passes": bool(g.loc[g["seed"] == seed, "both_covers"].all())}
    frame = pd.DataFrame.from_dict(out, orient="index")
    frame.index.name = "method"
    return frame


def interval_distance(sites: pd.DataFrame, name: str = "beta") -> pd.Series:
    """(estimate - target) / half-width of the 95 % interval of ``name`` ("alpha" or "beta")
    per row [-]: beyond -1 or 1 the interval misses its target (the intervals are symmetric
    about the estimate)."""
    half = (sites[f"{name}_hi"] - sites[f"{name}_lo"]) / 2.0
    return (sites[name] - sites[f"target_{name}"]) / half


def seed_table(sites: pd.DataFrame, seed: int = 0, decimals: int = 3) -> pd.DataFrame:
    """The rows of one seed as the book shows them, narrow enough for a page: per (method,
    site) the estimates with their 95 % intervals as text ("[lo, hi]", ``decimals`` places), the
    targets, and whether the intervals of alpha and beta and the joint region contain their
    targets ("yes"/"NO", in that order)."""
    rows = sites.loc[sites["seed"] == seed]
    if rows.empty:
        raise SquealError(f"no rows at seed {seed}")

    def number(x) -> str:
        return f"{x:.{decimals}f}".replace("-", "\N{MINUS SIGN}")

    def interval(name):
        return [f"[{number(lo)}, {number(hi)}]"
                for lo, hi in zip(rows[f"{name}_lo"], rows[f"{name}_hi"], strict=True)]

    word = {True: "yes", False: "NO"}
    covers = [" ".join(word[bool(v)] for v in flags) for flags in zip(
        rows["alpha_covers"], rows["beta_covers"], rows["joint_covers"], strict=True)]
    out = pd.DataFrame({
        "method": rows["method"].to_numpy(), "site": rows["site"].to_numpy(),
        "α": [number(v) for v in rows["alpha"]], "α interval": interval("alpha"),
        "α target": [number(v) for v in rows["target_alpha"]],
        "β": [number(v) for v in rows["beta"]], "β interval": interval("beta"),
        "β target": [number(v) for v in rows["target_beta"]],
        "covers: α β joint": covers})
    return out.sort_values(["method", "site"], kind="stable").set_index(["method", "site"])


@dataclasses.dataclass(frozen=True)
class SimultaneousCoverage(results.Reported):
    """Simultaneous coverage over seeds (:func:`simultaneous_coverage_summary`): ``to_frame()``
    the pass rates per method (:func:`check_rates`), ``sites`` the per-site coverage (:func:`site_
    coverage`), ``position`` the reference seed's place (:func:`seed_position`)."""

    checks: pd.DataFrame
    sites: pd.DataFrame
    position: pd.DataFrame
    first_seed: int
    last_seed: int
    reference_seed: int
    reference_site: str

    FIELDS = (results.Field("first_seed", "first seed", "d"),
              results.Field("last_seed", "last seed", "d"),
              results.Field("reference_seed", "reference seed", "d"),
              results.Field("reference_site", "reference site"))
    PARTS = ("checks", "sites", "position")

    def to_frame(self) -> pd.DataFrame:
        """The pass rates per method (:func:`check_rates`)."""
        return self.checks.copy()

    def as_dict(self) -> dict:
        """The fields, then each table as records (plain values)."""
        return results.plain({
            **results.field_values(self, self.FIELDS),
            "checks": self.checks.reset_index().to_dict("records"),
            "sites": self.sites.reset_index().to_dict("records"),
            "position": self.position.reset_index().to_dict("records")})

    def summary(self) -> results.Summary:
        """Pass rates, per-site coverage and the reference seed's place, as tables."""
        def fmt(frame):
            return {c: ("d" if frame[c].dtype.kind == "i" else "" if frame[c].dtype == bool
                        else ".3f") for c in frame.columns}

        sites = self.sites.reset_index().set_index("site")
        return results.Summary(
            f"Every site's intervals at once, at seeds {self.first_seed}-{self.last_seed} "
            "(squeal simulate --sites 3 --seed k; squeal fit --by site --json)",
            [results.Table(self.checks, "pass rates", fmt(self.checks)),
             results.Table(sites, "per site", fmt(sites)),
             results.Table(self.position, f"{self.reference_site} at seed "
                           f"{self.reference_seed}", fmt(self.position)),
             results.field_table(self, self.FIELDS)],
            ["pass: every site's alpha and beta intervals contain its target (joint_: every "
             "joint region); independent: the product of the sites' rates; *_se, *_mc_se: "
             "Monte Carlo standard errors"],
            warnings=["SYNTHETIC networks (squeal simulate), not field data"])


def simultaneous_coverage_summary(sites: pd.DataFrame, pooled: pd.DataFrame | None = None,
                                  reference_seed: int = 0, reference_site: str = "S01"
                                  ) -> SimultaneousCoverage:
    """Score the rows of ``benchmarks/bench_simultaneous_coverage.py`` (:func:`site_rows`, and
    :func:`pooled_row`) as an :class:`SimultaneousCoverage`."""
    return SimultaneousCoverage(check_rates(sites, pooled), site_coverage(sites),
                      seed_position(sites, reference_seed, reference_site),
                      int(sites["seed"].min()), int(sites["seed"].max()),
                      int(reference_seed), str(reference_site))


#: The committed rows of ``benchmarks/bench_simultaneous_coverage.py`` (per site; pooled).
RESULTS_CSV = ("benchmarks", "results", "simultaneous_coverage.csv")
POOLED_RESULTS_CSV = ("benchmarks", "results", "simultaneous_coverage_pooled.csv")


def load_results(path=None, pooled_path=None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The committed per-site and pooled rows (:data:`RESULTS_CSV`, :data:`POOLED_RESULTS_
    CSV` under the repository, or the paths given)."""
    from squeal import paths

    def read(path, default):
        frame = pd.read_csv(path or paths.ROOT.joinpath(*default))
        frame["error"] = ["" if pd.isna(v) else str(v) for v in frame["error"]]  # "" = none
        return frame

    return read(path, RESULTS_CSV), read(pooled_path, POOLED_RESULTS_CSV)
