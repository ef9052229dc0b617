"""Fitting a network: eq (16) at each site (in parallel processes) and the pooled model.

Input is the network's per-site day tables (:func:`squeal.io.engines.load_network_days`); every
fit is a pure function of a day table (:func:`squeal.stats.fitting.fit_squeal_model` per site,
:func:`squeal.stats.pooled.fit_pooled` for all sites at once). A site that cannot be fitted (no pass
on a day with weather, no squeal, one humidity value ...) keeps its accounting and says why,
and the rest of the network is still fitted.

What the network gains: the pooled model's interval of the common beta against the intervals of
beta from each site alone (``beta_ci_width`` and ``median_site_beta_ci_width`` in
:meth:`NetworkFit.as_dict`).
"""

from __future__ import annotations

import math
import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from squeal.analysis import site as site_analysis
from squeal.errors import SquealError
from squeal.io.engines.network_days import NETWORK_TOTAL_FIELDS
from squeal.models import PAPER_MODEL
from squeal.results import Field, Reported, Summary, Table, delegated
from squeal.stats import fitting, jackknife, pooled

#: The level of the per-site fits' intervals, as the report's headings name it [%].
LEVEL_PERCENT = 100 * jackknife.CONFIDENCE


def fit_one_site(table, where: str, method: str = "bins", truth: dict | None = None,
                 **options) -> site_analysis.SiteFit:
    """Eq (16) fitted to one site's day table (a ``DayTable``) by ``method``; ``options`` as
    :func:`squeal.stats.fitting.fit_squeal_model`; ``truth``: the generating values of a synthetic
    site (reported beside the estimates). Raises :class:`SquealError` as ``squeal fit``
    (:func:`squeal.analysis.site.fit_day_table`)."""
    return site_analysis.fit_day_table(table, where, methods=(method,), truth=truth,
                                       **options)[method]


def _fit_or_reason(args):
    site, table, truth, options = args
    try:
        return site, fit_one_site(table, f"site {site}", truth=truth, **options), None
    except SquealError as err:
        return site, None, str(err)


@dataclass(frozen=True)
class NetworkFit(Reported):
    """Per-site fits (or the reason a site has none), the pooled fit and the accounting."""

    network: object  # squeal.io.engines.NetworkDays
    site_fits: dict  # site -> squeal.analysis.site.SiteFit or None
    site_errors: dict  # site -> reason (sites without a fit)
    pooled: pooled.PooledFit | None
    pooled_error: str | None
    #: A synthetic network's pooled target (:func:`squeal.io.network.pooled_truth`), or None.
    pooled_truth: dict | None = None

    @property
    def pooled_target(self) -> dict | None:
        """The common beta the pooled fit converges to on the synthetic network's generator,
        and whether its interval covers it; None for field data, or when the pooled fit is
        not of every site the target was computed for, or uses another eq (14)."""
        t, p = self.pooled_truth, self.pooled
        if t is None or p is None or set(p.sites) != set(t.get("alpha", {})):
            return None
        if (p.mu_intercept, p.mu_slope_per_rh_percent) != (
                t.get("mu_intercept"), t.get("mu_slope_per_rh_percent")):
            return None
        covered = None if p.beta_ci is None else bool(p.beta_ci[0] <= t["beta"] <= p.beta_ci[1])
        return {"beta": t["beta"], "beta_covered": covered, "definition": t.get("definition")}

    def _rows(self) -> list[_SiteRow]:
        return [_SiteRow(s, t, self.site_fits.get(s)) for s, t in self.network.sites.items()]

    def to_frame(self) -> pd.DataFrame:
        """One row per site (:data:`SITE_FIT_FIELDS`, intervals as ``*_lo``, ``*_hi``; NaN:
        no fit)."""
        frame_rows = []
        for r in self._rows():
            row = {"site": r.site}
            for f in SITE_FIT_FIELDS:
                value = f.value(r)
                if f.key.endswith("_ci"):
                    lo, hi = value or (None, None)
                    name = f.key[:-3]
                    row.update({f"{name}_lo": _nan(lo), f"{name}_hi": _nan(hi)})
                else:
                    row[f.key] = _nan(value) if f.key in ("alpha", "beta") else value
            frame_rows.append(row)
        return pd.DataFrame(frame_rows, columns=["site", "tz", "n_passes_used", "n_days",
                                                 "alpha", "beta", "alpha_lo", "alpha_hi",
                                                 "beta_lo", "beta_hi"])

    def site_beta_ci_widths(self) -> np.ndarray:
        return np.array([f.fit.beta_ci[1] - f.fit.beta_ci[0] for f in self.site_fits.values()
                         if f is not None and f.fit.beta_ci is not None])

    def gain(self) -> dict | None:
        """The pooled interval of beta against the sites' own (None without a pooled fit)."""
        if self.pooled is None:
            return None
        widths = self.site_beta_ci_widths()
        return {
            "beta_ci_width": _finite(self.pooled.beta_ci_width),
            "median_site_beta_ci_width": _finite(np.median(widths)) if widths.size else None,
            "narrowest_site_beta_ci_width": _finite(widths.min()) if widths.size else None,
        }

    def as_dict(self) -> dict:
        """What ``squeal fit --by site --json`` prints: each site's fit (every key of the
        one-site output) or why it has none, the pooled fit with its gain, the totals."""
        sites = []
        for s, table in self.network.sites.items():
            f = self.site_fits.get(s)
            if f is not None:
                entry = {"site": s, **f.as_dict()}
            else:
                entry = {"site": s, "error": self.site_errors[s], "tz": table.tz,
                         "n_passes_read": table.n_passes_read,
                         "n_passes_used": table.n_passes_used,
                         "n_passes_rejected": table.n_passes_rejected,
                         "n_passes_without_weather": table.n_passes_without_weather,
                         "n_days_without_weather": table.n_days_without_weather}
            sites.append(entry)
        out = {"sites": sites,
               "pooled": None if self.pooled is None else {**self.pooled.as_dict(),
                                                             "gain": self.gain(),
                                                             "target": self.pooled_target},
               "pooled_error": self.pooled_error, "engine": self.network.engine}
        out.update(self.network.totals())
        return out

    def site_table(self) -> Table:
        """Each site's estimates (:data:`SITE_FIT_FIELDS`; "-" for a site without a fit)."""
        rows = self._rows()
        frame = pd.DataFrame([[f.text(r) for f in SITE_FIT_FIELDS] for r in rows],
                             columns=[f.heading for f in SITE_FIT_FIELDS],
                             index=pd.Index([r.site for r in rows], name="site"))
        return Table(frame)

    def target_table(self) -> Table | None:
        """For SYNTHETIC sites: generating values and the targets the fits estimate."""
        targets = {s: f.target for s, f in self.site_fits.items()
                   if f is not None and f.target is not None}
        if not targets:
            return None
        rows = {}
        for s, t in targets.items():
            g = self.site_fits[s].truth
            rows[s] = {"generating alpha": g["alpha"], "generating beta": g["beta"],
                       "target alpha": t["alpha"], "target beta": t["beta"],
                       f"target inside the {LEVEL_PERCENT:g} % CI":
                       "alpha {}, beta {}, joint {}".format(
                           *(_yes_no(t[f"{n}_covered"]) for n in ("alpha", "beta", "joint"))),
                       "interval": t["interval"]}
        frame = pd.DataFrame.from_dict(rows, orient="index")
        frame.index.name = "site"
        return Table(frame, "SYNTHETIC sites: generating values, and the targets the fits "
                            "estimate", formats={c: ".4f" for c in frame.columns[:4]})

    def summary(self) -> Summary:
        """Per-site estimates, the pooled fit and the accounting, for a person
        (:class:`squeal.results.Summary`: text, HTML, ``to_frame()`` = the per-site table)."""
        methods = {f.fit.method for f in self.site_fits.values() if f is not None}
        title = "Fits of eq (16) at each site" + (
            f", method {methods.pop()}" if len(methods) == 1 else "") + ", and the pooled model"
        tables = [self.site_table()]
        notes = [f"{s}: no fit: {reason}" for s, reason in self.site_errors.items()]
        target = self.target_table()
        if target is not None:
            tables.append(target)
            notes.append("target: what the fit converges to on the generator (its speed law "
                         "is truncated at 0 km/h; squeal.studies.recovery.closed_form_target)")
        if self.pooled is not None:
            pooled_summary = self.pooled.summary()
            tables += [replace(t, caption=pooled_summary.title) if k == 0 else t
                       for k, t in enumerate(pooled_summary.tables)]
            notes += [f"pooled {n}" for n in pooled_summary.notes]
            widths = self.site_beta_ci_widths()
            if widths.size:
                notes.append(f"width of beta's interval: pooled {self.pooled.beta_ci_width:.3f}"
                             f", one site alone (median) {np.median(widths):.3f}")
            target = self.pooled_target
            if target is not None:
                notes.append(f"SYNTHETIC: the pooled fit's target beta {target['beta']:.4f} is "
                             f"{'inside' if target['beta_covered'] else 'OUTSIDE'} its "
                             f"{100 * self.pooled.confidence:g} % "
                             "interval (squeal.studies.recovery.pooled_closed_form_target)")
        else:
            notes.append(f"pooled model: not fitted ({self.pooled_error})")
        tables.append(self.network.accounting_table("Passes of each site (read = used + rejected "
                                                    "+ on days without weather)"))
        notes += self.network.accounting_notes()
        return Summary(title, tables, notes)


@dataclass(frozen=True)
class _SiteRow:
    site: str
    table: object  # squeal.io.daytable.DayTable
    fit: object  # squeal.analysis.site.SiteFit or None


def _site_value(name: str):
    def get(r: _SiteRow):
        if r.fit is None:
            return None
        return getattr(r.fit.fit, name)
    return get


#: Each site's row of a network fit, in the order of :meth:`NetworkFit.to_frame` (after
#: ``site``; intervals there as ``*_lo``, ``*_hi``) and of its report.
SITE_FIT_FIELDS = (
    Field("tz", "zone", get=lambda r: r.table.tz, empty="(as written)"),
    Field("n_passes_used", "used", ",d", get=lambda r: r.table.n_passes_used),
    Field("n_days", "days", ",d", get=lambda r: len(r.table.days)),
    Field("alpha", "alpha", ".3f", get=_site_value("alpha")),
    Field("alpha_ci", f"{LEVEL_PERCENT:g} % CI of alpha", ".3f", get=_site_value("alpha_ci")),
    Field("beta", "beta", ".3f", get=_site_value("beta")),
    Field("beta_ci", f"{LEVEL_PERCENT:g} % CI of beta", ".3f", get=_site_value("beta_ci")),
)
#: The single values of a network fit's ``as_dict()``: why the pooled model was not fitted
#: (None when it was), the engine, the network's totals.
NetworkFit.FIELDS = (
    Field("pooled_error", "pooled model not fitted"),
    Field("engine", "engine", get=lambda r: r.network.engine),
    *delegated(NETWORK_TOTAL_FIELDS, "network"),
)
NetworkFit.PARTS = ("sites", "pooled")


def _yes_no(covered) -> str:
    return "-" if covered is None else ("yes" if covered else "NO")


def _nan(v):
    return math.nan if v is None else v


def _finite(v):
    v = float(v)
    return v if math.isfinite(v) else None


def analyse_network(network, processes: int | None = None, truths: dict | None = None,
                    pooled_truth: dict | None = None, **options) -> NetworkFit:
    """Fit every site of ``network`` (a ``NetworkDays``) and the pooled model.

    Parameters
    ----------
    truths : dict, optional
        Site -> generating values (:data:`squeal.analysis.site.TRUTH_KEYS`) of a synthetic network.
    pooled_truth : dict, optional
        Its pooled target (:func:`squeal.io.network.pooled_truth`), reported beside the pooled fit.
    processes : int, optional
        Worker processes for the per-site fits (default: one per core, at most one per site;
        1 fits in this process).
    options
        As :func:`squeal.stats.fitting.fit_squeal_model` (``method``, ``bin_width_percent``,
        ``mu_intercept``, ``mu_slope_per_rh_percent``, ``interval``); ``interval`` makes the
        pooled fit's intervals too (:func:`squeal.stats.pooled.fit_pooled`).
    """
    truths = truths or {}
    jobs = [(s, t, truths.get(s), options) for s, t in network.sites.items()]
    if processes is None:
        processes = min(len(jobs), os.cpu_count() or 1)
    if processes > 1 and len(jobs) > 1:
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=processes, mp_context=context) as pool:
            results = list(pool.map(_fit_or_reason, jobs))
    else:
        results = [_fit_or_reason(j) for j in jobs]
    site_fits = {s: f for s, f, _ in results if f is not None}
    site_errors = {s: e for s, _, e in results if e is not None}
    fitted = {s: f for s, f in site_fits.items()}
    pooled_fit, pooled_error = None, None
    if fitted:
        try:
            pooled_fit = pooled.fit_pooled(
                {s: f.table.days for s, f in fitted.items()},
                {s: f.fit.kappa for s, f in fitted.items()},
                mu_intercept=options.get("mu_intercept", PAPER_MODEL.mu_intercept),
                mu_slope_per_rh_percent=options.get(
                    "mu_slope_per_rh_percent", PAPER_MODEL.mu_slope_per_rh_percent),
                interval=options.get("interval", fitting.DEFAULT_INTERVAL))
        except SquealError as err:
            pooled_error = str(err)
    else:
        pooled_error = "no site could be fitted"
    return NetworkFit(network=network, site_fits=site_fits, site_errors=site_errors,
                      pooled=pooled_fit, pooled_error=pooled_error, pooled_truth=pooled_truth)
