"""The pass-level fit of eq (16): alpha and beta from each pass's speed (``squeal fit --method
passes``).

Read literally (eqs 10-13 with S_crit = 0), the complex model says a pass squeals exactly when
it is slower than the speed threshold

    V*(H) = sqrt2 sigma_V (alpha + beta mu(H)),  mu(H) = mu0 + mu1 H    (eq 14),

with sigma_V the site's own spread of speed over passes. The daily counts only see the share of
passes below V*, P(V < V*); a site that records each pass's speed sees the threshold itself. Day
to day, friction scatters about eq (14) (and a train's wheels may squeal more or less readily),
which blurs the threshold; for a normal blur the probability that a pass of speed V squeals on
a day of humidity H is the probit

    P(squeal | V, H) = Phi(c0 + c_V V + c_H H),

whose midpoint -(c0 + c_H H)/c_V is V*(H). So the probit's coefficients and sigma_V give

    beta  = -c_H / (c_V sqrt2 sigma_V mu1),
    alpha = -c0 / (c_V sqrt2 sigma_V) - beta mu0,

the blur's width is 1/|c_V| km/h, and kappa = <V>/(sqrt2 sigma_V) is eq (15) of the same passes.
Passes are not independent: all passes of a day share its friction, the passes of a train its
speed, and friction persists from day to day. The intervals therefore come from a delete-one-
block jackknife over blocks of consecutive days, each train kept whole in the block of the day
it started on (a ``train_id`` column; without one, each pass counts on its own day), the block
length chosen from the persistence of the days' influence on beta
(:func:`squeal.stats.jackknife.choose_block_days`, as the daily fits choose theirs); ``interval``
"month" leaves out calendar months instead, and "days" treats days as independent clusters
(the sandwich of the days' influences: too narrow when days persist). The independent-passes
standard error (the probit's information alone) is reported beside them, for comparison only.

The probit is fitted by Newton's method on the passes slower than a speed cap and merged into
distinct (day, speed) rows; every faster pass is quiet with a fitted linear predictor below
:data:`NEGLIGIBLE_ETA` at the estimate and at every jackknife estimate, so that its share of
the likelihood's score is below 1e-30 and the estimates are those of all passes (the cap is
raised until that holds). Selecting passes by speed, a regressor, does not bias a conditional
model; the check makes it exact besides.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats
from scipy.special import log_ndtr, ndtr, ndtri

from squeal.errors import SquealError
from squeal.models import PAPER_MODEL, SQRT2
from squeal.results import Field, Reported, Summary, Table, field_table, field_values
from squeal.stats import jackknife

#: The interval kinds of the pass-level fit (the same names as the daily fits').
INTERVALS = ("block", "month", "days")
#: A pass left out of the probit must have a fitted linear predictor below this [-].
NEGLIGIBLE_ETA = -12.0
#: First speed cap above the fastest squealing pass [km/h], and how much it grows [km/h].
CAP_MARGIN_KMH = 10.0
#: Newton's method stops when no coefficient moves by more than this (scaled units) [-].
NEWTON_TOLERANCE = 1e-10
LOG_SQRT_2PI = 0.5 * math.log(2.0 * math.pi)


@dataclass(frozen=True)
class PassFit(Reported):
    """The pass-level fit of alpha and beta (module docstring); ``summary()``, ``to_frame()``
    (its coefficient table), ``as_dict()``/``to_json()`` and ``str()`` as the other fits.

    Attributes
    ----------
    alpha, beta : float
        Estimates of eq (16) [-].
    covariance : numpy.ndarray
        2 x 2 covariance of (alpha, beta) behind the intervals.
    alpha_ci, beta_ci : tuple of float or None
        Intervals at level ``confidence`` (Student t on ``n_blocks`` - 1 degrees of freedom for
        a jackknife, the normal law for ``interval`` "days").
    interval, se_method : str
        The interval kind and how it was made, in words.
    n_blocks, block_days, last_block_days : int
        Groups of the jackknife (0 for "days"), the chosen block length and the length of the
        last block [days] ("block"; else 0).
    persistence_c, persistence_phi : float
        The persistence of the days' influence on beta behind the block ("block" only).
    se_independent_passes : tuple of float
        (alpha, beta) standard errors if every pass were independent (for comparison).
    coefficients_probit : tuple of float
        (c0, c_V, c_H) of the probit [-, per km/h, per %RH].
    mean_speed_kmh, sd_speed_kmh : float
        <V> and sigma_V of the passes fitted [km/h].
    n_passes, n_squeal, n_days, n_trains : int
        Passes fitted (on days with humidity), squealing ones, days, trains (0 without a
        ``train_id`` column).
    n_passes_in_probit : int
        Passes below the speed cap (the others are quiet and carry no weight, module docstring).
    speed_cap_kmh : float
    share_squeal_above : float
        Share of squealing passes faster than the fitted V*(H) of their day [-].
    mu_intercept, mu_slope_per_rh_percent, confidence : float
    truth : dict or None
        The generating values and the ``passes`` target of a campaign of ``squeal simulate``
        (its ``truth.json``), else None.
    """

    alpha: float
    beta: float
    covariance: np.ndarray
    alpha_ci: tuple | None
    beta_ci: tuple | None
    interval: str
    se_method: str
    n_blocks: int
    block_days: int
    last_block_days: int
    persistence_c: float
    persistence_phi: float
    se_independent_passes: tuple
    coefficients_probit: tuple
    mean_speed_kmh: float
    sd_speed_kmh: float
    n_passes: int
    n_squeal: int
    n_days: int
    n_trains: int
    n_passes_in_probit: int
    speed_cap_kmh: float
    share_squeal_above: float
    mu_intercept: float
    mu_slope_per_rh_percent: float
    confidence: float
    truth: dict | None = None

    method = "passes"

    @property
    def alpha_se(self) -> float:
        return _sqrt(self.covariance[0, 0])

    @property
    def beta_se(self) -> float:
        return _sqrt(self.covariance[1, 1])

    @property
    def corr_alpha_beta(self) -> float:
        with np.errstate(invalid="ignore", divide="ignore"):
            return float(self.covariance[0, 1] / (self.alpha_se * self.beta_se))

    @property
    def kappa(self) -> float:
        """kappa = <V>/(sqrt2 sigma_V) of the passes fitted, eq (15) [-]."""
        return self.mean_speed_kmh / (SQRT2 * self.sd_speed_kmh)

    @property
    def transition_width_kmh(self) -> float:
        """1/|c_V|: the width of the blurred threshold [km/h]."""
        return 1.0 / abs(self.coefficients_probit[1])

    @property
    def interval_df(self) -> float:
        return float(self.n_blocks - 1) if self.n_blocks else math.nan

    def threshold_speed_kmh(self, rh_percent):
        """The fitted V*(H) at relative humidity ``rh_percent`` [%] [km/h]."""
        mu = self.mu_intercept + self.mu_slope_per_rh_percent * np.asarray(rh_percent, float)
        return SQRT2 * self.sd_speed_kmh * (self.alpha + self.beta * mu)

    @property
    def target(self) -> dict | None:
        """The ``passes`` target of a synthetic campaign (what this fit converges to on its
        generator, :func:`squeal.studies.recovery.passes_target`) and whether the intervals
        cover it; None without one or for another eq (14)."""
        targets = (self.truth or {}).get("targets") or {}
        entry = targets.get("passes")
        if not entry or (self.mu_intercept, self.mu_slope_per_rh_percent) != (
                targets.get("mu_intercept"), targets.get("mu_slope_per_rh_percent")):
            return None
        out = {"alpha": entry["alpha"], "beta": entry["beta"]}
        for name, ci in (("alpha", self.alpha_ci), ("beta", self.beta_ci)):
            out[f"{name}_covered"] = None if ci is None else bool(ci[0] <= entry[name] <= ci[1])
        return out

    def coefficient_table(self) -> pd.DataFrame:
        """alpha and beta: estimate, standard error, interval, independent-passes standard
        error, and for a synthetic campaign the generating value and the target."""
        rows = {}
        for k, (name, ci) in enumerate((("alpha", self.alpha_ci), ("beta", self.beta_ci))):
            lo, hi = ci or (math.nan, math.nan)
            rows[name] = {"estimate": getattr(self, name), "std err": getattr(self, f"{name}_se"),
                          f"{100 * self.confidence:g} % from": lo, "to": hi,
                          "std err, passes independent": self.se_independent_passes[k]}
            if self.truth is not None:
                rows[name]["generating value"] = _number(self.truth.get(name))
                if self.target is not None:
                    rows[name]["target"] = float(self.target[name])
        frame = pd.DataFrame(rows).T
        frame.index.name = "coefficient"
        return frame

    def to_frame(self) -> pd.DataFrame:
        """The coefficient table (:meth:`coefficient_table`)."""
        return self.coefficient_table()

    def as_dict(self) -> dict:
        out = field_values(self, PASS_FIT_FIELDS)
        out["synthetic_input"] = self.truth is not None
        out["truth"] = None if self.truth is None else {
            k: v for k, v in self.truth.items() if k != "targets"}
        out["target"] = self.target
        return out

    def summary(self) -> Summary:
        table = self.coefficient_table()
        formats = {c: ".4f" for c in table.columns}
        notes = [f"V*(H) = sqrt2 sigma_V (alpha + beta mu(H)): the speed below which a pass "
                 f"squeals (eqs 10-13), here {self.threshold_speed_kmh(0.0):.2f} km/h at 0 % RH "
                 f"and {self.threshold_speed_kmh(100.0):.2f} km/h at 100 % RH; sigma_V = "
                 f"{self.sd_speed_kmh:.2f} km/h and kappa = {self.kappa:.4f} (eq 15) from the "
                 "same passes"]
        warnings = []
        if self.truth is not None:
            warnings.append(SYNTHETIC_NOTE)
            if self.target is not None:
                inside = {True: "yes", False: "NO", None: "-"}
                notes.append("target: what this fit converges to on the generator of these "
                             "synthetic data (squeal.studies.recovery.passes_target); inside the "
                             f"{100 * self.confidence:g} % intervals: " + ", ".join(
                                 f"{n} {inside[self.target[f'{n}_covered']]}"
                                 for n in ("alpha", "beta")))
        return Summary("Pass-level fit of eq (16): the speed threshold V*(H)",
                       [Table(table, formats=formats),
                        field_table(self, PASS_FIT_SUMMARY_FIELDS)], notes, warnings)


SYNTHETIC_NOTE = ("note: these passes were made by 'squeal simulate' (truth.json beside them): "
                  "SYNTHETIC data, not field data; the generating values are shown beside the "
                  "estimates")

#: Every single value of a :class:`PassFit` (``as_dict()`` keys, in order).
PASS_FIT_FIELDS = (
    *jackknife.ESTIMATE_FIELDS,
    *jackknife.INTERVAL_FIELDS,
    Field("persistence_c", "persistent share of the days' influence on beta", ".3f"),
    Field("persistence_phi", "lag-one autocorrelation of that persistent part", ".3f"),
    Field("alpha_se_independent_passes", "standard error of alpha, passes independent", ".4f",
          get=lambda f: f.se_independent_passes[0]),
    Field("beta_se_independent_passes", "standard error of beta, passes independent", ".4f",
          get=lambda f: f.se_independent_passes[1]),
    Field("confidence", "interval level", ".2f"),
    Field("kappa", "kappa = <V>/(sqrt2 sd), eq (15)", ".4f", "-"),
    Field("mean_speed_kmh", "mean speed of the passes fitted", ".2f", "km/h"),
    Field("sd_speed_kmh", "sigma_V, sd of speed of the passes fitted", ".3f", "km/h"),
    Field("v_star_at_0_kmh", "V* at 0 % RH", ".3f", "km/h",
          get=lambda f: float(f.threshold_speed_kmh(0.0))),
    Field("v_star_at_100_kmh", "V* at 100 % RH", ".3f", "km/h",
          get=lambda f: float(f.threshold_speed_kmh(100.0))),
    Field("transition_width_kmh", "width of the threshold, 1/|c_V|", ".3f", "km/h"),
    Field("c0", "probit c0", ".4f", get=lambda f: f.coefficients_probit[0]),
    Field("c_v", "probit c_V", ".5f", "per km/h", get=lambda f: f.coefficients_probit[1]),
    Field("c_h", "probit c_H", ".6f", "per %RH", get=lambda f: f.coefficients_probit[2]),
    Field("share_squeal_above", "squealing passes faster than the fitted V*(H)", ".4f"),
    Field("mu_intercept", "mu at 0 % RH, eq (14)", "g"),
    Field("mu_slope_per_rh_percent", "change of mu per % RH, eq (14)", "g", "1/%"),
    Field("n_days", "days fitted", ",d"),
    Field("n_trains", "trains (train_id; 0: none given)", ",d"),
    Field("n_passes_fitted", "passes fitted", ",d", get=lambda f: f.n_passes),
    Field("n_squeal", "squealing passes", ",d"),
    Field("n_passes_in_probit", "passes below the speed cap (the rest carry no weight)", ",d"),
    Field("speed_cap_kmh", "speed cap", ".1f", "km/h"),
)
#: The fields of the report's second table: all but those of its coefficient table.
PASS_FIT_SUMMARY_FIELDS = tuple(f for f in PASS_FIT_FIELDS if f.key not in (
    "alpha", "beta", "alpha_se", "beta_se", "alpha_ci", "beta_ci",
    "alpha_se_independent_passes", "beta_se_independent_passes"))
PassFit.FIELDS = PASS_FIT_FIELDS
PassFit.PARTS = ("synthetic_input", "truth", "target")


def _sqrt(value) -> float:
    v = float(value)
    return math.sqrt(v) if math.isfinite(v) and v >= 0 else math.nan


def _number(value) -> float:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    return float(value) if ok else math.nan


# --------------------------------------------------------------------------------------------
# The probit of squeal on speed and humidity, on merged rows
# --------------------------------------------------------------------------------------------

def _log_likelihood_parts(x, n, y, theta):
    eta = x @ theta
    log_p, log_q = log_ndtr(eta), log_ndtr(-eta)
    log_pdf = -0.5 * eta**2 - LOG_SQRT_2PI
    ll = float(np.sum(y * log_p + (n - y) * log_q))
    lam1, lam0 = np.exp(log_pdf - log_p), np.exp(log_pdf - log_q)
    score = x.T @ (y * lam1 - (n - y) * lam0)
    weight = y * lam1 * (lam1 + eta) + (n - y) * lam0 * (lam0 - eta)
    return ll, score, (x * weight[:, None]).T @ x


def probit_newton(x, n, y, start=None, iterations: int = 200) -> np.ndarray:
    """Maximum-likelihood probit of ``y`` successes in ``n`` trials on the columns of ``x``
    (centred and scaled inside) by Newton's method with step halving on the log-likelihood
    (concave, so it converges from any start unless the data separate exactly).

    >>> rng = np.random.default_rng(1)
    >>> v = rng.normal(size=40000)
    >>> x = np.column_stack([np.ones_like(v), v])
    >>> c = probit_newton(x, np.ones_like(v), (rng.normal(size=v.size) < 0.3 - 2 * v) * 1.0)
    >>> [round(float(t), 1) for t in c]
    [0.3, -2.0]
    """
    x = np.asarray(x, dtype=float)
    varying = np.ptp(x, axis=0) > 0
    centre = np.where(varying, np.average(x, axis=0, weights=n), 0.0)
    spread = np.where(varying, np.sqrt(np.average((x - centre) ** 2, axis=0, weights=n)), 1.0)
    transform = np.diag(1.0 / spread)
    transform[~varying, :] -= (centre / spread)[None, :]
    xs = (x - centre) / spread
    if start is None:
        theta = np.zeros(x.shape[1])
        theta[~varying] = ndtri(np.clip(np.sum(y) / np.sum(n), 1e-9, 1 - 1e-9))
    else:
        theta = np.linalg.solve(transform, np.asarray(start, dtype=float))
    with np.errstate(over="ignore", invalid="ignore"):
        ll, score, info = _log_likelihood_parts(xs, n, y, theta)
        for _ in range(iterations):
            try:
                step = np.linalg.solve(info, score)
            except np.linalg.LinAlgError:
                break
            t = 1.0
            while t > 1e-8:
                trial = theta + t * step
                ll_trial, score_t, info_t = _log_likelihood_parts(xs, n, y, trial)
                if np.isfinite(ll_trial) and ll_trial >= ll - 1e-12 * abs(ll):
                    break
                t /= 2.0
            else:
                break
            theta, ll, score, info = trial, ll_trial, score_t, info_t
            if np.max(np.abs(t * step)) < NEWTON_TOLERANCE:
                return transform @ theta
    raise SquealError("the probit of squeal on speed and humidity did not converge (do the "
                      "squealing and quiet passes separate exactly by speed?)")


def _information(x, n, y, theta) -> np.ndarray:
    return _log_likelihood_parts(np.asarray(x, float), n, y, np.asarray(theta, float))[2]


def alpha_beta_of(c, sd_speed_kmh: float, mu_intercept: float, mu_slope: float):
    """(alpha, beta) of eq (16) from the probit (c0, c_V, c_H) and sigma_V (module docstring)."""
    c0, c_v, c_h = np.moveaxis(np.asarray(c, dtype=float), -1, 0)
    scale = SQRT2 * np.asarray(sd_speed_kmh, dtype=float)
    beta = -c_h / (c_v * scale * mu_slope)
    return -c0 / (c_v * scale) - beta * mu_intercept, beta


# --------------------------------------------------------------------------------------------
# The fit
# --------------------------------------------------------------------------------------------

def _merged_rows(day, speed, rh, squeal, group):
    """Distinct (group, day, speed) rows of the passes given: their columns and counts."""
    frame = pd.DataFrame({"g": group, "d": day, "v": speed, "h": rh, "y": squeal})
    merged = frame.groupby(["g", "d", "v"], sort=True).agg(h=("h", "first"), n=("y", "size"),
                                                           y=("y", "sum")).reset_index()
    x = np.column_stack([np.ones(len(merged)), merged["v"].to_numpy(float),
                         merged["h"].to_numpy(float)])
    return (x, merged["n"].to_numpy(float), merged["y"].to_numpy(float),
            merged["g"].to_numpy(np.int64), merged["d"].to_numpy(np.int64))


def train_start_day(day, train) -> np.ndarray:
    """The day each pass's train started on (the earliest day of its ``train`` key); the
    pass's own day where ``train`` is None."""
    day = np.asarray(day, dtype=np.int64)
    if train is None:
        return day
    codes = pd.factorize(np.asarray(train))[0]
    first = np.full(codes.max() + 1, np.iinfo(np.int64).max)
    np.minimum.at(first, codes, day)
    return first[codes]


def fit_passes(speed_kmh, squeal, day, rh_percent, train=None,
               mu_intercept: float = PAPER_MODEL.mu_intercept,
               mu_slope_per_rh_percent: float = PAPER_MODEL.mu_slope_per_rh_percent,
               interval: str = "block", confidence: float = jackknife.CONFIDENCE,
               truth: dict | None = None) -> PassFit:
    """Fit alpha and beta of eq (16) from each pass's speed (module docstring).

    Parameters
    ----------
    speed_kmh, squeal : array_like
        Each pass's speed [km/h] and whether it squealed.
    day : array_like of int
        Each pass's local calendar day (days since 1970-01-01).
    rh_percent : array_like
        Daily mean RH of each pass's day [%] (finite: passes on days without humidity are
        left out before).
    train : array_like, optional
        Each pass's train (any hashable key, e.g. a ``train_id`` column): its passes stay in
        the block of the day the train started on. Without it each pass counts on its day.
    mu_intercept, mu_slope_per_rh_percent : float
        eq (14).
    interval : {"block", "month", "days"}
    confidence : float
    truth : dict, optional
        Generating values of a synthetic campaign (reported beside the estimates).
    """
    return fit_passes_intervals(speed_kmh, squeal, day, rh_percent, train, mu_intercept,
                                mu_slope_per_rh_percent, (interval,), confidence,
                                truth)[interval]


def fit_passes_intervals(speed_kmh, squeal, day, rh_percent, train=None,
                         mu_intercept: float = PAPER_MODEL.mu_intercept,
                         mu_slope_per_rh_percent: float = PAPER_MODEL.mu_slope_per_rh_percent,
                         intervals=INTERVALS, confidence: float = jackknife.CONFIDENCE,
                         truth: dict | None = None) -> dict[str, PassFit]:
    """:func:`fit_passes` with each interval kind of ``intervals``, the probit fitted once:
    ``{interval: PassFit}`` (the same estimates, different intervals)."""
    for interval in intervals:
        if interval not in INTERVALS:
            raise SquealError(f"unknown interval {interval!r}; choose one of "
                              f"{', '.join(INTERVALS)}")
    v = np.asarray(speed_kmh, dtype=float)
    s = np.asarray(squeal, dtype=bool)
    d = np.asarray(day, dtype=np.int64)
    h = np.asarray(rh_percent, dtype=float)
    if not (v.shape == s.shape == d.shape == h.shape) or v.size < 3:
        raise SquealError("the pass-level fit needs a speed, squeal flag, day and humidity per "
                          "pass, and at least three passes")
    if not np.all(np.isfinite(h)) or not np.all(np.isfinite(v)):
        raise SquealError("the pass-level fit needs a finite speed and the humidity of every "
                          "pass's day")
    n_squeal = int(s.sum())
    if n_squeal == 0 or n_squeal == v.size:
        raise SquealError("the pass-level fit needs both squealing and quiet passes")
    if np.ptp(h) == 0:
        raise SquealError("the pass-level fit needs days of different humidity")
    start_day = train_start_day(d, train)
    n_trains = 0 if train is None else int(pd.factorize(np.asarray(train))[0].max() + 1)
    month, n_months = _calendar_months(start_day)
    if "month" in intervals and n_months < jackknife.MIN_JACKKNIFE_MONTHS:
        raise SquealError(f"a delete-one-month jackknife needs at least "
                          f"{jackknife.MIN_JACKKNIFE_MONTHS} calendar months; the passes span "
                          f"{n_months} (use the days interval)")
    cap = float(v[s].max()) + CAP_MARGIN_KMH
    while True:
        core = _core(v, s, d, h, start_day, cap, mu_intercept, mu_slope_per_rh_percent)
        found = None if core is None else {
            i: _covariance(core, i, month, start_day, v, h, mu_intercept,
                           mu_slope_per_rh_percent) for i in intervals}
        if found is not None and all(f is not None for f in found.values()):
            break
        cap += CAP_MARGIN_KMH
    alpha, beta = (float(t) for t in alpha_beta_of(core["c"], core["sd"], mu_intercept,
                                                   mu_slope_per_rh_percent))
    mu = mu_intercept + mu_slope_per_rh_percent * h[s]
    v_star = SQRT2 * core["sd"] * (alpha + beta * mu)
    common = dict(
        alpha=alpha, beta=beta,
        se_independent_passes=tuple(float(x) for x in core["se_indep"]),
        coefficients_probit=tuple(float(x) for x in core["c"]), mean_speed_kmh=float(v.mean()),
        sd_speed_kmh=float(core["sd"]), n_passes=int(v.size), n_squeal=n_squeal,
        n_days=int(np.unique(d).size), n_trains=n_trains,
        n_passes_in_probit=int(core["below"].sum()), speed_cap_kmh=float(cap),
        share_squeal_above=float(np.mean(v[s] > v_star)),
        mu_intercept=float(mu_intercept), mu_slope_per_rh_percent=float(mu_slope_per_rh_percent),
        confidence=float(confidence), truth=truth)
    out = {}
    for interval, (covariance, n_groups, block) in found.items():
        if n_groups:
            q = float(stats.t.ppf(0.5 + confidence / 2.0, n_groups - 1))
        else:
            q = float(stats.norm.ppf(0.5 + confidence / 2.0))
        cis = [None if not np.isfinite(covariance[i, i]) else
               (value - q * math.sqrt(covariance[i, i]), value + q * math.sqrt(covariance[i, i]))
               for i, value in enumerate((alpha, beta))]
        if interval == "days":
            words = (f"days as independent clusters ({np.unique(start_day).size} days; trains "
                     "within them)")
        elif block is None:
            words = (f"delete-one-month jackknife over {n_groups} calendar months (trains kept "
                     "whole)")
        else:
            words = (f"delete-one-block jackknife over {n_groups} blocks of {block.block_days} "
                     "days (chosen from the persistence of the days' influence on beta; trains "
                     "kept whole)")
        out[interval] = PassFit(
            covariance=covariance, alpha_ci=cis[0], beta_ci=cis[1], interval=interval,
            se_method=words, n_blocks=int(n_groups),
            block_days=0 if block is None else int(block.block_days),
            last_block_days=0 if block is None else int(block.last_block_days),
            persistence_c=math.nan if block is None else float(block.c),
            persistence_phi=math.nan if block is None else float(block.phi), **common)
    return out


def _calendar_months(start_day) -> tuple[np.ndarray, int]:
    """The calendar month (0, 1, ...) of each pass's train start day, and how many."""
    dates = np.asarray(start_day, dtype="datetime64[D]")
    month = pd.factorize(dates.astype("datetime64[M]").astype(np.int64), sort=True)[0]
    return month, int(month.max()) + 1


def _core(v, s, d, h, start_day, cap, mu0, mu1) -> dict | None:
    """The probit on the passes below speed ``cap`` (merged rows), sigma_V, the
    independent-passes standard errors and each start day's influence on (alpha, beta); None
    if a pass above the cap squeals or is not negligible at the estimate (module docstring)."""
    below = v <= cap
    if np.any(s & ~below):
        return None
    x, n, y, start_of_row, _ = _merged_rows(d[below], v[below], h[below], s[below],
                                            start_day[below])
    c = probit_newton(x, n, y)
    fast = ~below
    if _max_eta_above(v[fast], h[fast], c) > NEGLIGIBLE_ETA:
        return None
    sd = float(v.std(ddof=1))
    cov_c = np.linalg.inv(_information(x, n, y, c))
    grad = _gradient(c, sd, mu0, mu1)
    var_sd = _sd_influence_variance(v, sd)
    cov_indep = grad[:, :3] @ cov_c @ grad[:, :3].T + np.outer(grad[:, 3], grad[:, 3]) * var_sd
    days_u, influence = _day_influence(x, n, y, c, cov_c, start_of_row, v, sd, start_day, grad)
    return {"c": c, "sd": sd, "x": x, "n": n, "y": y, "start_of_row": start_of_row,
            "below": below, "se_indep": np.sqrt(np.diag(cov_indep)), "days": days_u,
            "influence": influence}


def _covariance(core: dict, interval: str, month, start_day, v, h, mu0, mu1):
    """(covariance of (alpha, beta), jackknife groups, block choice) of ``interval``; None if
    a pass above the cap is not negligible at a jackknife estimate."""
    days_u, infl = core["days"], core["influence"]
    if interval == "days":
        g = len(days_u)
        return g / (g - 1) * infl.T @ infl, 0, None
    block = None
    if interval == "month":
        groups = month
    else:  # block: chosen from the persistence of the days' influence on beta
        block = jackknife.choose_block_days(days_u - days_u.min(), infl[:, 1])
        groups = jackknife.block_index(start_day - days_u.min(), block.block_days)
    below, c = core["below"], core["c"]
    x, n, y = core["x"], core["n"], core["y"]
    row_group = _row_groups(groups, below, start_day, core["start_of_row"])
    n_groups = int(groups.max()) + 1
    sums = [np.bincount(groups, weights=w, minlength=n_groups)
            for w in (np.ones_like(v), v, v * v)]
    n_all, s1, s2 = float(v.size), float(v.sum()), float(np.sum(v * v))
    fast = ~below
    estimates = np.empty((n_groups, 2))
    for g in range(n_groups):
        keep = row_group != g
        c_g = probit_newton(x[keep], n[keep], y[keep], start=c)
        m = n_all - sums[0][g]
        sd_g = math.sqrt(max((s2 - sums[2][g]) - (s1 - sums[1][g]) ** 2 / m, 0.0) / (m - 1))
        out = fast & (groups != g)
        if _max_eta_above(v[out], h[out], c_g) > NEGLIGIBLE_ETA:
            return None
        estimates[g] = alpha_beta_of(c_g, sd_g, mu0, mu1)
    return jackknife.covariance(estimates), n_groups, block


def _row_groups(groups, below, start_day, start_of_row):
    """The group of each merged row (rows are merged within a start day, so a row's group is
    its start day's)."""
    lookup = pd.Series(groups[below], index=start_day[below])
    lookup = lookup[~lookup.index.duplicated()]
    return lookup.reindex(start_of_row).to_numpy(np.int64)


def _max_eta_above(v, h, c) -> float:
    """The largest linear predictor c0 + c_V V + c_H H over passes (-inf for none)."""
    if v.size == 0:
        return -math.inf
    return float(np.max(c[0] + c[1] * v + c[2] * h))


def _gradient(c, sd, mu0, mu1) -> np.ndarray:
    """d(alpha, beta) / d(c0, c_V, c_H, sigma_V), 2 x 4, numerically (central differences)."""
    point = np.array([*c, sd], dtype=float)
    out = np.empty((2, 4))
    for j in range(4):
        step = 1e-6 * max(abs(point[j]), 1e-3)
        up, down = point.copy(), point.copy()
        up[j] += step
        down[j] -= step
        out[:, j] = (np.array(alpha_beta_of(up[:3], up[3], mu0, mu1))
                     - np.array(alpha_beta_of(down[:3], down[3], mu0, mu1))) / (2 * step)
    return out


def _sd_influence_variance(v, sd) -> float:
    """Var of sigma_V's estimate if passes were independent: sum of squared influences."""
    infl = ((v - v.mean()) ** 2 - sd**2) / (2.0 * sd * v.size)
    return float(np.sum(infl**2))


def _day_influence(x, n, y, c, cov_c, start_of_row, v, sd, start_day, grad):
    """(start days, their influence on (alpha, beta)): the linearised change of the estimates
    from each day's passes, grad (cov_c score_d, sigma_V influence_d)."""
    eta = x @ c
    log_p, log_q = log_ndtr(eta), log_ndtr(-eta)
    log_pdf = -0.5 * eta**2 - LOG_SQRT_2PI
    per_row = (y * np.exp(log_pdf - log_p) - (n - y) * np.exp(log_pdf - log_q))[:, None] * x
    days_u, row_day = np.unique(start_of_row, return_inverse=True)
    all_days, pass_day = np.unique(start_day, return_inverse=True)
    score = np.zeros((all_days.size, 3))
    np.add.at(score, np.searchsorted(all_days, days_u)[row_day], per_row)
    sd_infl = np.bincount(pass_day, ((v - v.mean()) ** 2 - sd**2) / (2.0 * sd * v.size),
                          minlength=all_days.size)
    linear = np.column_stack([score @ cov_c.T, sd_infl])
    return all_days, linear @ grad.T


def probability_of_squeal(fit: PassFit, speed_kmh, rh_percent):
    """The fitted probit P(squeal | V, H) of a pass [-]."""
    c0, c_v, c_h = fit.coefficients_probit
    return ndtr(c0 + c_v * np.asarray(speed_kmh, float) + c_h * np.asarray(rh_percent, float))
