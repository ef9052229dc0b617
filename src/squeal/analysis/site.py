"""A site analysis: read a site's passes and weather once, fit eq (16) by every requested method.

:func:`analyse_site` is what ``squeal fit`` and the chapters *The field fit* and *Reproduction
report* run. It reads through the same per-day table as ``squeal days`` (same checks, same
errors naming file, line and column), takes kappa (eq 15) from the speeds of the used passes,
and fits the per-day table with :func:`squeal.stats.fitting.fit_squeal_model` once per method. When
the passes are a campaign of ``squeal simulate`` (its ``truth.json`` beside them), the
generating values are kept with the result and reported beside the estimates: the input is
SYNTHETIC, not field data.

The result, :class:`SiteAnalysis`, holds the per-day table and the fits; ``analysis[method]``
is a :class:`SiteFit` whose ``summary()`` is the report of the command line and the chapters and
whose ``as_dict()``/``to_json()`` is ``squeal fit --json``. The fields are listed once, in
:data:`SITE_FIELDS` (the site's) and :data:`squeal.stats.fitting.FIT_FIELDS` (the fit's).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from squeal import results
from squeal.cache import memo
from squeal.errors import SquealError
from squeal.io import daytable, manifest
from squeal.io.passes import MAX_SPEED_KMH
from squeal.models import PAPER_MODEL
from squeal.results import Field
from squeal.stats import diagnostics, fitting

#: What a site fit reports besides the fit itself (``squeal fit --json`` keys, in order): the
#: per-day table's account of the rows read and the speed statistics, one list for both.
SITE_FIELDS = daytable.DAY_TABLE_FIELDS

#: The score of held-out days (``squeal fit --holdout-from``; :mod:`squeal.stats.diagnostics`).
HOLDOUT_FIELDS = (
    Field("from", "first held-out day", get=lambda h: h.holdout_from),
    Field("n_days", "held-out days", ",d"),
    Field("log_likelihood", "log-likelihood of held-out days", ".2f"),
    Field("log_likelihood_constant", "  at the training days' constant rate", ".2f"),
    Field("rate_constant", "  that rate", ".5f"),
    Field("gain", "gain over the constant rate", "+.2f"),
)
#: How kappa is taken when days are held out (reported with the holdout score).
HOLDOUT_KAPPA_FROM = "all used passes (training and held-out days)"

#: The generating values of a simulated campaign reported beside the estimates.
TRUTH_KEYS = manifest.TRUTH_KEYS


@dataclass(frozen=True)
class SiteFit(results.Reported):
    """One method's fit of a site, with the per-day table it came from.

    Attributes
    ----------
    table : squeal.io.daytable.DayTable
        Per-day table, speed statistics and the account of every row read.
    fit : squeal.stats.fitting.SquealFit
        The fit, kappa from the used passes.
    truth : dict or None
        The generating values (:data:`TRUTH_KEYS`) when the passes are a simulated campaign.
    holdout : squeal.stats.diagnostics.HoldoutScore or None
        With ``holdout_from``: the score of the held-out days (the fit is of the days before).
    holdout_days : pandas.DataFrame or None
        Those days.
    """

    table: daytable.DayTable
    fit: fitting.SquealFit
    truth: dict | None = None
    holdout: diagnostics.HoldoutScore | None = None
    holdout_days: pd.DataFrame | None = None

    @property
    def synthetic_input(self) -> bool:
        """True when the passes are ``squeal simulate``'s (SYNTHETIC, not field data)."""
        return self.truth is not None

    @property
    def target(self) -> dict | None:
        """What this fit estimates on a synthetic campaign whose truth records ``targets``
        (:func:`squeal.studies.recovery.closed_form_targets`): ``alpha``, ``beta`` of the fit's
        method
        and whether the fit's intervals and its joint region of (alpha, beta) cover them
        (``alpha_covered``, ``beta_covered``, ``joint_covered``; ``interval``: their kind);
        None without targets, or when the fit's bins or eq (14) are not the ones the targets
        were computed for."""
        targets = (self.truth or {}).get("targets")
        f = self.fit
        if not targets or f.method not in targets:
            return None
        if (f.mu_intercept, f.mu_slope_per_rh_percent) != (
                targets.get("mu_intercept"), targets.get("mu_slope_per_rh_percent")):
            return None
        entry = targets[f.method]
        if entry is None:
            return None
        if f.method == "bins" and entry.get("bin_width_percent") != f.bin_width_percent:
            return None
        out = {"alpha": entry["alpha"], "beta": entry["beta"],
               "definition": targets.get("definition")}
        for name, ci in (("alpha", f.alpha_ci), ("beta", f.beta_ci)):
            out[f"{name}_covered"] = None if ci is None else bool(ci[0] <= entry[name] <= ci[1])
        out["joint_covered"] = f.joint_covers(entry["alpha"], entry["beta"])
        out["interval"] = f.interval
        return out

    def as_dict(self) -> dict:
        """Everything ``squeal fit --json`` prints: the fit
        (:data:`squeal.stats.fitting.FIT_FIELDS`),
        the speeds and accounting (:data:`SITE_FIELDS`), ``synthetic_input``, ``truth``
        (the generating values, or null) and ``target`` (:attr:`target`, or null)."""
        out = self.fit.as_dict()
        bins = out.pop("bins")
        out.update(self.table.as_dict())
        out["synthetic_input"] = self.synthetic_input
        out["truth"] = self.truth
        out["target"] = self.target
        if self.holdout is not None:
            out["holdout"] = results.field_values(self.holdout, HOLDOUT_FIELDS)
            out["holdout"]["kappa_from"] = HOLDOUT_KAPPA_FROM
        out["bins"] = bins
        return out

    FIELDS = (*results.delegated(fitting.FIT_FIELDS, "fit"),
              *results.delegated(SITE_FIELDS, "table"))
    PARTS = (*daytable.DAY_TABLE_PARTS, "synthetic_input", "truth", "target", "holdout",
             "bins")

    def summary(self) -> results.Summary:
        """The report: coefficients (with the generating values for a simulated campaign),
        fit statistics, accounting of the input, bins."""
        extra = [results.field_table(self.table, SITE_FIELDS, caption="input")]
        if self.holdout is not None:
            h = self.holdout
            extra.append(results.field_table(h, HOLDOUT_FIELDS, caption=(
                f"held out: {h.n_days} days from {h.holdout_from} on (the fit above is of the "
                f"days before; kappa from {HOLDOUT_KAPPA_FROM})")))
        target = self.target
        truth = None if self.truth is None else {**self.truth, "target": target}
        s = self.fit.summary(truth=truth, extra=extra)
        if target is not None:
            s.notes.append(TARGET_NOTE)
            inside = {True: "yes", False: "NO", None: "-"}
            s.notes.append(f"target inside the {100 * self.fit.confidence:g} % intervals: "
                           + ", ".join(
                f"{n} {inside[target[f'{n}_covered']]}" for n in ("alpha", "beta", "joint"))
                + f" ({target['interval']} intervals)")
        if self.truth is not None:
            s.warnings.append(SYNTHETIC_NOTE)
            t = {k: results.format_value(self.truth.get(k), ".4g") for k in TRUTH_KEYS}
            s.notes.append(f"generating kappa {t['kappa']} (speeds {t['mean_speed_kmh']} +- "
                           f"{t['sd_speed_kmh']} km/h, a normal law truncated at 0 km/h)")
        return s


TARGET_NOTE = ("target: what this fit converges to on the generator of these synthetic data "
               "(its speed law is truncated at 0 km/h, which the closed form of eq (16) does "
               "not know, so the target is not the generating value); the intervals should "
               "cover the target (squeal.studies.recovery.closed_form_target)")

SYNTHETIC_NOTE = ("note: these passes were made by 'squeal simulate' (truth.json beside them): "
                  "SYNTHETIC data, not field data; the generating values are shown beside the "
                  "estimates")


@dataclass(frozen=True)
class SiteAnalysis:
    """A site's per-day table and its fits, one per method (``analysis["mle"]``: a
    :class:`SiteFit`)."""

    table: daytable.DayTable
    fits: dict
    truth: dict | None = None
    holdouts: dict | None = None
    holdout_days: pd.DataFrame | None = None

    def __getitem__(self, method: str) -> SiteFit:
        if method not in self.fits:
            raise KeyError(f"no {method!r} fit; fitted: {', '.join(self.fits)}")
        holdout = None if self.holdouts is None else self.holdouts[method]
        return SiteFit(self.table, self.fits[method], self.truth, holdout,
                       None if holdout is None else self.holdout_days)

    @property
    def methods(self) -> tuple[str, ...]:
        return tuple(self.fits)

    def estimates(self) -> pd.DataFrame:
        """One row per method: estimates, standard errors, intervals, correlation, R^2 and
        dispersion (the :data:`squeal.stats.fitting.FIT_FIELDS` that are numbers)."""
        keys = ("alpha", "alpha_se", "beta", "beta_se", "corr_alpha_beta", "r2_pearson",
                "r2_determination", "dispersion")
        rows = {}
        for m, f in self.fits.items():
            d = f.as_dict()
            row = {k: d[k] for k in keys}
            for name in ("alpha", "beta"):
                lo, hi = d[f"{name}_ci"] or (None, None)
                row[f"{name}_lo"], row[f"{name}_hi"] = lo, hi
            rows[m] = row
        order = ["alpha", "alpha_se", "alpha_lo", "alpha_hi", "beta", "beta_se", "beta_lo",
                 "beta_hi", "corr_alpha_beta", "r2_pearson", "r2_determination", "dispersion"]
        return pd.DataFrame(rows).T[order].astype(float)


def _checked_methods(methods) -> tuple[str, ...]:
    methods = tuple(methods)
    for m in methods:
        if m not in fitting.METHODS:
            raise SquealError(f"unknown fit method {m!r}; choose one of "
                              f"{', '.join(fitting.METHODS)}")
    return methods


def _number_or_none(value):
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    return float(value) if ok else None


def analyse_campaign(files, **options) -> SiteAnalysis:
    """:func:`analyse_site` of a campaign folder of ``squeal simulate`` (``files``: the paths
    of its ``passes``, ``weather`` and ``truth`` files, as :func:`squeal.book.standin.standin_files`
    gives them), through the book's result cache (:mod:`squeal.cache.memo`; off outside
    ``make book``): the key holds the contents of all three files and every option, so the
    chapters that analyse the same campaign the same way share one analysis.
    """
    return memo.cached(analyse_site, passes_path=Path(files["passes"]),
                       weather_path=Path(files["weather"]), depends_on=[Path(files["truth"])],
                       **options)


def analyse_site(passes_path, weather_path, methods: Sequence[str] = fitting.METHODS,
                 tz: str | None = None, lenient: bool = False, rejects_path=None,
                 bin_width_percent: float = 10.0,
                 mu_intercept: float = PAPER_MODEL.mu_intercept,
                 mu_slope_per_rh_percent: float = PAPER_MODEL.mu_slope_per_rh_percent,
                 holdout_from=None, max_speed_kmh: float = MAX_SPEED_KMH,
                 interval: str = fitting.DEFAULT_INTERVAL, reading=None) -> SiteAnalysis:
    """Read a site's passes and weather once and fit eq (16) by each of ``methods``.

    Parameters
    ----------
    passes_path, weather_path
        The passes file and the weather file(s), as for ``squeal days``.
    methods : sequence of {"bins", "mle"}
        The fits to make (:func:`squeal.stats.fitting.fit_squeal_model`).
    tz, lenient, rejects_path, max_speed_kmh, reading
        As :func:`squeal.io.daytable.load_days`.
    bin_width_percent, mu_intercept, mu_slope_per_rh_percent, interval
        As :func:`squeal.stats.fitting.fit_squeal_model`.
    holdout_from : date-like, optional
        Fit the days before this date and score the days from it on
        (:func:`squeal.stats.fitting.fit_with_holdout`); kappa is still from all used passes.

    Raises
    ------
    squeal.errors.SquealError
        On bad input (one line naming file, line and column) or data that cannot be fitted.
    """
    methods = _checked_methods(methods)  # before reading: a typo costs no read
    table = daytable.load_days(passes_path, weather_path, tz=tz, lenient=lenient,
                               rejects_path=rejects_path, max_speed_kmh=max_speed_kmh,
                               reading=reading)
    return fit_day_table(table, str(passes_path), methods, bin_width_percent=bin_width_percent,
                         mu_intercept=mu_intercept,
                         mu_slope_per_rh_percent=mu_slope_per_rh_percent,
                         holdout_from=holdout_from, truth=generating_values(passes_path),
                         interval=interval)


def generating_values(passes_path) -> dict | None:
    """:data:`TRUTH_KEYS` of the ``truth.json`` beside ``passes_path`` (a ``squeal simulate``
    campaign; None where a number is absent), or None for field data."""
    truth = manifest.truth_beside(passes_path)
    if truth is None:
        return None
    out = {k: _number_or_none(truth.get(k)) for k in TRUTH_KEYS}
    out["targets"] = truth.get("targets") if isinstance(truth.get("targets"), dict) else None
    return out


def used_passes_kappa(table: daytable.DayTable, where: str) -> float:
    """kappa = <V>/(sqrt2 sigma_V) of eq (15) over the used passes of a per-day table; a
    one-line :class:`SquealError` naming ``where`` when no pass falls on a day with weather or
    the speeds have no spread."""
    if table.n_passes_used == 0:
        raise SquealError(f"{where}: no pass falls on a day with weather, nothing to fit "
                          f"({table.n_passes_without_weather} valid passes on "
                          f"{table.n_days_without_weather} days without weather; "
                          f"{table.n_weather_days} weather days)")
    return fitting.kappa_of_used_passes(table.mean_speed_kmh, table.sd_speed_kmh, where)


def fit_day_table(table: daytable.DayTable, where: str,
                  methods: Sequence[str] = fitting.METHODS, holdout_from=None,
                  truth: dict | None = None, **options) -> SiteAnalysis:
    """Fit a site's per-day table (already read) by each of ``methods``: kappa (eq 15) from
    the used passes, then :func:`squeal.stats.fitting.fit_squeal_model` (or, with ``holdout_from``,
    :func:`squeal.stats.fitting.fit_with_holdout`). ``where`` names the site in errors;
    ``options`` are ``bin_width_percent``, ``mu_intercept``, ``mu_slope_per_rh_percent``,
    ``interval``."""
    methods = _checked_methods(methods)
    kappa = used_passes_kappa(table, where)
    holdouts = holdout_days = None
    if holdout_from is None:
        fits = {m: fitting.fit_squeal_model(table.days, kappa, method=m, **options)
                for m in methods}
    else:
        fits, holdouts = {}, {}
        for m in methods:
            fits[m], holdouts[m], _, holdout_days = fitting.fit_with_holdout(
                table.days, kappa, holdout_from, method=m, **options)
    return SiteAnalysis(table=table, fits=fits, truth=truth, holdouts=holdouts,
                        holdout_days=holdout_days)


@dataclass(frozen=True)
class SiteSpeedCheck:
    """The speed-threshold check of a site (``squeal check-speed``).

    Attributes
    ----------
    check : squeal.stats.speedthreshold.SpeedThresholdCheck
        The check on the passes that fall on a day with weather.
    alpha_beta : str
        Where alpha and beta came from: ``"given"`` or fitted to the daily counts.
    n_passes_read, n_passes_without_weather : int
        Passes read; valid passes on days without weather (not checked).
    rejects : pandas.DataFrame
        The rows set aside (``lenient``), passes and weather, as ``squeal days`` writes them.
    """

    check: object
    alpha_beta: str
    n_passes_read: int
    n_passes_without_weather: int
    rejects: pd.DataFrame | None = None


def check_site_speed(passes_path, weather_path, tz: str | None = None, lenient: bool = False,
                     rejects_path=None, max_speed_kmh: float = MAX_SPEED_KMH,
                     alpha: float | None = None, beta: float | None = None,
                     mu_intercept: float = PAPER_MODEL.mu_intercept,
                     mu_slope_per_rh_percent: float = PAPER_MODEL.mu_slope_per_rh_percent,
                     reading=None) -> SiteSpeedCheck:
    """Read a site's passes (each with its speed) and weather, and test the complex model's
    speed threshold V*(H) pass by pass (:func:`squeal.stats.speedthreshold.check_speed_threshold`).

    ``alpha`` and ``beta`` are given together, or both None: then fitted to the daily counts
    (:func:`squeal.stats.fitting.fit_squeal_model`, ``"mle"``). kappa (eq 15) and sigma_V are taken
    from the passes on days with weather. ``tz``, ``lenient``, ``rejects_path`` and
    ``max_speed_kmh`` and ``reading`` are as for :func:`squeal.io.daytable.load_days` (the same
    checks).
    """
    import numpy as np

    from squeal.stats import speedthreshold

    if (alpha is None) != (beta is None):
        raise SquealError("give both alpha and beta, or neither (fitted)")
    site = daytable.load_site(passes_path, weather_path, tz, lenient, rejects_path,
                              max_speed_kmh, reading=reading)
    arrays, days = site.passes, site.table.days
    rh = speedthreshold.rh_of_each_pass(arrays.day, days)
    has = ~np.isnan(rh)
    if not has.any():
        raise SquealError(f"{passes_path}: no pass falls on a day with weather")
    speed, squeal = arrays.speed_kmh[has], arrays.squeal[has]
    kappa = fitting.kappa_of_used_passes(speed.mean(), speed.std(ddof=1), str(passes_path))
    sd_speed = float(speed.std(ddof=1))
    if alpha is None:
        fit = fitting.fit_squeal_model(days, kappa, method="mle", mu_intercept=mu_intercept,
                                       mu_slope_per_rh_percent=mu_slope_per_rh_percent)
        alpha, beta, source = fit.alpha, fit.beta, "fitted to the daily counts (mle)"
    else:
        source = "given"
    check = speedthreshold.check_speed_threshold(speed, squeal, rh[has], alpha, beta, sd_speed,
                                                 mu_intercept, mu_slope_per_rh_percent)
    return SiteSpeedCheck(check, source, int(arrays.n_read), int((~has).sum()),
                          site.table.rejects)
