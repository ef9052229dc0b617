"""A synthetic stand-in for the paper's field campaign (the real one is proprietary).

Everything produced here is **synthetic**: made by seeded code from the paper's stated numbers
and labelled assumptions (all listed, with values and reasons, in ``data/README.md``). Nothing
here is field data, and a fit to it can only show whether a method recovers the parameters that
generated it.

The generating model, per local calendar day d and axle pass i:

1. Relative humidity RH_d [%]: a seasonal cycle plus AR(1) day-to-day persistence for a temperate
   southern-Australian hill site (:func:`daily_mean_rh_percent`), written with
   0.1 % resolution.
2. Friction mu_d = mu_0 + m RH_d + e_d: eq (14) (mu_0 = 0.6, m = -0.0022 /%) plus day-to-day
   scatter e_d from causes eq (14) leaves out -- rail-head contamination (AR(1)), rain, rail
   temperature and traffic mix. Every scatter term has mean zero and is independent of RH_d, so
   E[mu | RH] is exactly eq (14).
3. Traffic: freight trains (Poisson number per day, locomotives of 6 axles, wagons of 4) and a few
   passenger railcars a week, about 2100 axle passes a day (the paper's figure). Trains arrive at
   uniform times of the local day; axles of a train pass 0.45 s apart.
4. Speed V_i [km/h] of each axle pass. Its law over passes is a normal law truncated at 0,
   whose mean and standard deviation are the paper's 37.2 and 14.3 km/h, in both modes of
   ``CampaignDesign.speed_per``: ``"axle"`` draws every axle pass's speed independently;
   ``"train"`` draws one speed per train and lets its axles scatter about it by
   ``within_train_sd_kmh`` (:func:`train_speed_scales`: a Gaussian copula, so the law of each
   pass stays exactly the truncated normal law and the spread over passes stays 14.3 km/h).
   Optionally (``train_propensity_sd`` > 0, off by default) a train also shifts the squeal
   threshold of all its axles (wheel condition).
5. Squeal: the complex model with S_crit = 0 (eqs 8, 12, 13, 16): pass i squeals iff
   V_i / (sqrt 2 sigma_V) < alpha + beta mu_d (+ u_t, the train's propensity, when on), with
   sigma_V = 14.3 km/h, alpha = 1.19, beta = -1.20 and mu_d the friction of the day the train
   started on. A squeal event gets a level 90 dB + an exponential excess; others have none.

For a normal speed law this rule gives P = 1/2 [1 + erf(alpha + beta mu - kappa)]
(:func:`squeal.models.squeal_probability_complex`). With the speed law truncated at 0 the exact
per-pass probability is :func:`squeal_probability_per_pass`. The two differ by less than 0.2
percentage points for mu in 0.38-0.6 (RH 100-0 %): the truncated law with the same mean and sd
has a slightly wider parent normal, so the exact P is up to 7 % (relative) lower at dry days
and 1 % higher at the wettest. A fit with the closed form absorbs that as a small bias of
alpha and beta; the datasheet says so.

:func:`simulate_campaign` makes the full pass-by-pass campaign; :func:`simulate_days` makes the
per-day table directly (same days, RH, friction, pass counts and train speeds for the same
seed; per axle, ``n_squeal ~ Binomial(n_passes, P(mu_d))``; per train, a binomial count per
train given its speed, :func:`train_squeal_probability`), fast enough for recovery studies.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import asdict, dataclass, field

import numpy as np
import pandas as pd
import pyarrow as pa
from scipy.special import expit, logit, ndtr, ndtri
from tqdm.auto import tqdm

from squeal import models
from squeal.models import SQRT2
from squeal.paper import paper_value
from squeal.studies.speedlaw import (
    speed_law_cdf,
    speed_of_score,
    train_speed_scales,
    train_squeal_probability,
    truncated_normal_parameters,
)

NS_PER_S = 10**9
#: How the generator draws speeds (``CampaignDesign.speed_per``): one speed per train, its axles
#: scattered about it, or every axle pass independently.
SPEED_MODES = ("train", "axle")
#: Gauss-Hermite nodes of the integral over a train's squeal propensity
#: (:func:`squeal_probability_per_pass`).
PROPENSITY_NODES = 24


# --------------------------------------------------------------------------------------------
# A synthetic relative-humidity climate
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class HumidityClimate:
    """Parameters of the synthetic daily-mean RH climate (values: see ``data/README.md``).

    Attributes
    ----------
    annual_mean_rh_percent : float
        Annual mean of the daily mean RH [%].
    seasonal_amplitude_rh_percent : float
        Half the difference between the wettest and driest day of the mean annual cycle [%].
    wettest_day_of_year : float
        Day of year (1 = 1 January) of the peak of the annual cycle [day].
    persistence_ar1 : float
        Lag-one autocorrelation of the daily anomaly (on the logit scale) [-].
    anomaly_sd_logit : float
        Stationary standard deviation of the daily anomaly of logit(RH/100) [-].
    diurnal_amplitude_rh_percent : float
        Amplitude of the diurnal cycle [%]: RH is highest near dawn, lowest mid-afternoon.
    diurnal_minimum_hour : float
        Local clock hour of the diurnal minimum [h].
    """

    annual_mean_rh_percent: float = 70.0
    seasonal_amplitude_rh_percent: float = 15.0
    wettest_day_of_year: float = 196.0
    persistence_ar1: float = 0.7
    anomaly_sd_logit: float = 0.45
    diurnal_amplitude_rh_percent: float = 10.0
    diurnal_minimum_hour: float = 15.0


def seasonal_mean_rh_percent(dates, climate: HumidityClimate = HumidityClimate()):
    """Mean annual cycle of daily mean RH [%] on ``dates`` (array of datetime64 or Timestamps).

    RH = m + A cos(2 pi (d - d_wet) / 365.25), with d the day of year.

    >>> float(seasonal_mean_rh_percent(np.array(["2019-07-15"], dtype="datetime64[D]"))[0]) > 84
    True
    """
    doy = pd.DatetimeIndex(np.asarray(dates, dtype="datetime64[ns]")).day_of_year.to_numpy()
    phase = 2.0 * np.pi * (doy - climate.wettest_day_of_year) / 365.25
    return climate.annual_mean_rh_percent + climate.seasonal_amplitude_rh_percent * np.cos(phase)


def ar1_series(rng: np.random.Generator, n: int, phi: float, sd: float) -> np.ndarray:
    """A stationary AR(1) series x_t = phi x_{t-1} + e_t with stationary standard deviation ``sd``.

    The recursion runs in :func:`itertools.accumulate` over Python floats: the same arithmetic
    as :func:`scipy.signal.lfilter` ``([1], [1, -phi])``, bit for bit (tested), without
    importing :mod:`scipy.signal` (about 0.2 s of every process that simulates).
    """
    innovations = rng.normal(0.0, sd * np.sqrt(1.0 - phi**2), size=n)
    if n:
        innovations[0] = rng.normal(0.0, sd)  # start in the stationary distribution
    phi = float(phi)
    return np.fromiter(itertools.accumulate(innovations.tolist(),
                                            lambda previous, e: e + phi * previous),
                       dtype=float, count=n)


def daily_mean_rh_percent(rng: np.random.Generator, dates,
                          climate: HumidityClimate = HumidityClimate()) -> np.ndarray:
    """Synthetic daily mean RH [%] on consecutive ``dates``: seasonal cycle + AR(1) anomaly.

    The anomaly is added on the logit scale, RH = 100 expit(logit(m/100) + x_t), so every value
    stays strictly inside 0-100 %.
    """
    seasonal = seasonal_mean_rh_percent(dates, climate) / 100.0
    x = ar1_series(rng, len(seasonal), climate.persistence_ar1, climate.anomaly_sd_logit)
    return 100.0 * expit(logit(seasonal) + x)


def half_hourly_rh_percent(daily: pd.DataFrame, tz: str,
                           climate: HumidityClimate = HumidityClimate()) -> pd.DataFrame:
    """Half-hourly RH [%] whose mean over each full local day is that day's ``rh_percent``.

    RH(t) = RH_day + A_day cos(2 pi (h - h_min + 12)/24), sampled every 30 min of UTC time, where
    h is the local clock hour and A_day = min(A, RH_day, 100 - RH_day) keeps RH within 0-100 %.
    On the two daylight-saving days of a year (23 h and 25 h long) the mean differs slightly.

    Parameters
    ----------
    daily : pandas.DataFrame
        Columns ``date`` (local calendar days, consecutive) and ``rh_percent`` [%].
    tz : str
        IANA time zone of the site.

    Returns
    -------
    pandas.DataFrame
        Columns ``timestamp`` (tz-aware, in ``tz``) and ``rh_percent``.
    """
    first = pd.Timestamp(daily["date"].iloc[0]).tz_localize(tz)
    last = (pd.Timestamp(daily["date"].iloc[-1]) + pd.Timedelta(days=1)).tz_localize(tz)
    stamps = pd.date_range(first.tz_convert("UTC"), last.tz_convert("UTC"), freq="30min",
                           inclusive="left").tz_convert(tz)
    local = stamps.tz_localize(None)
    day_index = pd.Index(pd.DatetimeIndex(daily["date"]).normalize())
    pos = day_index.get_indexer(local.normalize())
    rh_day = daily["rh_percent"].to_numpy(float)[pos]
    amplitude = np.minimum(climate.diurnal_amplitude_rh_percent,
                           np.minimum(rh_day, 100.0 - rh_day))
    hour = local.hour + local.minute / 60.0
    phase = 2.0 * np.pi * (hour - climate.diurnal_minimum_hour + 12.0) / 24.0
    return pd.DataFrame({"timestamp": stamps, "rh_percent": rh_day + amplitude * np.cos(phase)})


# --------------------------------------------------------------------------------------------
# The campaign
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CampaignDesign:
    """Every number of the synthetic campaign. Sources and reasons: ``data/README.md``.

    Paper values come from :mod:`squeal.paper`; the rest are labelled assumptions.
    """

    # site and period
    start_date: str = "2017-01-01"
    tz: str = "Australia/Adelaide"
    # the paper's model (truth; :attr:`model` gathers these six)
    alpha: float = models.PAPER_MODEL.alpha
    beta: float = models.PAPER_MODEL.beta
    mu_intercept: float = models.PAPER_MODEL.mu_intercept
    mu_slope_per_rh_percent: float = models.PAPER_MODEL.mu_slope_per_rh_percent
    mean_speed_kmh: float = models.PAPER_MODEL.mean_speed_kmh
    sd_speed_kmh: float = models.PAPER_MODEL.sd_speed_kmh
    squeal_threshold_db: float = paper_value("squeal_threshold_db")
    axle_passes_per_day: float = paper_value("axle_passes_per_day")
    # traffic (assumptions)
    wagons_per_train: tuple[int, int] = (30, 60)
    axles_per_wagon: int = 4
    locomotives_per_train: tuple[int, int] = (2, 3)
    axles_per_locomotive: int = 6
    passenger_trains_per_week: float = 3.0
    axles_per_passenger_train: int = 12
    axle_interval_s: float = 0.45
    # speeds (assumptions): one per train or per axle pass, see SPEED_MODES
    speed_per: str = "axle"
    within_train_sd_kmh: float = 2.0
    train_propensity_sd: float = 0.0
    # friction scatter (assumptions)
    contamination_sd: float = 0.02
    contamination_ar1: float = 0.9
    rain_probability_winter: float = 0.55
    rain_probability_summer: float = 0.15
    rain_friction_drop: float = 0.04
    rail_temperature_sd: float = 0.01
    traffic_mix_sd: float = 0.01
    # squeal level (assumption)
    squeal_level_excess_mean_db: float = 6.0
    # humidity climate (assumptions, see HumidityClimate)
    climate: HumidityClimate = field(default_factory=HumidityClimate)

    def __post_init__(self):
        if self.speed_per not in SPEED_MODES:
            raise ValueError(f"speed_per must be one of {', '.join(SPEED_MODES)}, "
                             f"got {self.speed_per!r}")
        if not (math.isfinite(self.within_train_sd_kmh) and self.within_train_sd_kmh >= 0):
            raise ValueError("within_train_sd_kmh must be a finite number >= 0, got "
                             f"{self.within_train_sd_kmh!r}")
        if not (math.isfinite(self.train_propensity_sd) and self.train_propensity_sd >= 0):
            raise ValueError("train_propensity_sd must be a finite number >= 0, got "
                             f"{self.train_propensity_sd!r}")

    @property
    def model(self) -> models.SquealModel:
        """The campaign's true eqs (14)-(16) as a :class:`squeal.models.SquealModel`."""
        return models.PAPER_MODEL.replace(
            alpha=self.alpha, beta=self.beta, mu_intercept=self.mu_intercept,
            mu_slope_per_rh_percent=self.mu_slope_per_rh_percent,
            mean_speed_kmh=self.mean_speed_kmh, sd_speed_kmh=self.sd_speed_kmh)

    @property
    def mean_axles_per_freight_train(self) -> float:
        w0, w1 = self.wagons_per_train
        l0, l1 = self.locomotives_per_train
        return (0.5 * (w0 + w1) * self.axles_per_wagon
                + 0.5 * (l0 + l1) * self.axles_per_locomotive)

    @property
    def freight_trains_per_day(self) -> float:
        passenger_axles = self.passenger_trains_per_week / 7.0 * self.axles_per_passenger_train
        return (self.axle_passes_per_day - passenger_axles) / self.mean_axles_per_freight_train


def squeal_probability_per_pass(mu, design: CampaignDesign = CampaignDesign()):
    """Exact P(squeal per pass) of the generator at friction ``mu`` (truncated speed law).

    P = [F(V*) - F(0)] / [1 - F(0)] for V* > 0, else 0, with F the parent normal law.
    Compare :func:`squeal.models.squeal_probability_complex`, the closed form for a normal law.

    >>> round(float(squeal_probability_per_pass(0.49)), 4)
    0.0394
    >>> round(float(models.squeal_probability_vs_humidity(50.0)), 4)
    0.0401
    """
    v_star = models.threshold_speed_kmh(mu, design.model)
    if design.train_propensity_sd == 0.0:
        return speed_law_cdf(v_star, design)
    # a train's propensity u ~ N(0, s^2) moves its threshold by sqrt2 sigma_V u
    nodes, weights = np.polynomial.hermite_e.hermegauss(PROPENSITY_NODES)
    shift = SQRT2 * design.sd_speed_kmh * design.train_propensity_sd
    return sum(w / weights.sum() * speed_law_cdf(v_star + shift * x, design)
               for x, w in zip(nodes, weights, strict=True))


def speed_law_text(design: CampaignDesign = CampaignDesign()) -> str:
    """The speed law in words, as ``truth.json`` records it."""
    law = "normal truncated below at 0 km/h"
    if design.speed_per == "axle":
        return law + ", drawn per axle pass"
    text = (f"{law} over passes; one speed per train, its axles scattered about it by "
            f"{design.within_train_sd_kmh:g} km/h (Gaussian copula)")
    if design.train_propensity_sd > 0:
        text += f"; a squeal propensity per train of sd {design.train_propensity_sd:g}"
    return text


def speed_manifest(design: CampaignDesign) -> dict:
    """How the speeds were drawn, as a campaign's manifest records it: ``speed_per`` and, per
    train, ``within_train_sd_kmh`` and ``train_propensity_sd``."""
    out = {"speed_per": design.speed_per}
    if design.speed_per == "train":
        out.update(within_train_sd_kmh=design.within_train_sd_kmh,
                   train_propensity_sd=design.train_propensity_sd)
    return out


def truth_parameters(design: CampaignDesign = CampaignDesign()) -> dict:
    """The known generating parameters, as plain Python numbers (for ``truth.json``)."""
    loc, scale = truncated_normal_parameters(design.mean_speed_kmh, design.sd_speed_kmh)
    rain_var = 0.5 * (design.rain_probability_winter + design.rain_probability_summer)
    rain_var = design.rain_friction_drop**2 * rain_var * (1 - rain_var)
    scatter_sd = float(np.sqrt(design.contamination_sd**2 + rain_var
                               + design.rail_temperature_sd**2 + design.traffic_mix_sd**2))
    d = asdict(design)
    d["climate"] = asdict(design.climate)
    return {
        "synthetic": True,
        "alpha": design.alpha,
        "beta": design.beta,
        "mu_intercept": design.mu_intercept,
        "mu_slope_per_rh_percent": design.mu_slope_per_rh_percent,
        "s_crit": 0.0,
        "speed_law": speed_law_text(design),
        "speed_per": design.speed_per,
        "within_train_sd_kmh": (design.within_train_sd_kmh if design.speed_per == "train"
                                else None),
        "train_propensity_sd": (design.train_propensity_sd if design.speed_per == "train"
                                else None),
        "mean_speed_kmh": design.mean_speed_kmh,
        "sd_speed_kmh": design.sd_speed_kmh,
        "speed_parent_loc_kmh": loc,
        "speed_parent_scale_kmh": scale,
        "kappa": float(models.speed_ratio_kappa(design.mean_speed_kmh, design.sd_speed_kmh)),
        "friction_scatter_sd_approx": scatter_sd,
        "design": d,
    }


@dataclass
class Campaign:
    """A synthetic campaign.

    Attributes
    ----------
    passes : pandas.DataFrame
        One row per axle pass: ``timestamp`` (tz-aware, site zone), ``speed_kmh``, ``squeal``
        (bool), ``level_db`` (NaN unless squeal), ``train_id``, ``axle_id``, ``direction``.
    weather : pandas.DataFrame
        Daily: ``date`` (datetime64[ns]), ``rh_percent``.
    days : pandas.DataFrame
        The hidden day-level truth: ``date``, ``rh_percent``, ``mu``, ``p_squeal`` and the
        friction scatter terms, plus ``n_passes`` and ``n_squeal`` as generated.
    truth : dict
        :func:`truth_parameters` of the design.
    design : CampaignDesign
    seed : int or None
        The seed it was simulated from.
    years : float or None
        The length asked for [years] (None when given in days).
    """

    passes: pd.DataFrame
    weather: pd.DataFrame
    days: pd.DataFrame
    truth: dict
    design: CampaignDesign
    seed: int | None = None
    years: float | None = None


def _streams(seed: int) -> dict[str, np.random.Generator]:
    # a stream added at the end leaves the earlier ones as they were (SeedSequence children)
    names = ("weather", "friction", "traffic", "passes", "counts", "train_speeds")
    children = np.random.SeedSequence(seed).spawn(len(names))
    return {n: np.random.default_rng(s) for n, s in zip(names, children, strict=True)}


def campaign_dates(design: CampaignDesign, n_days: int) -> pd.DatetimeIndex:
    return pd.date_range(design.start_date, periods=n_days, freq="D").astype("datetime64[ns]")


def _day_arrays(streams, dates: pd.DatetimeIndex, design: CampaignDesign) -> dict:
    """RH, friction and its scatter terms per day as arrays, in :func:`_day_level`'s column
    order (shared by campaign and day-level model; steps 1-2 of the module docstring)."""
    n = len(dates)
    rh = np.round(daily_mean_rh_percent(streams["weather"], dates, design.climate), 1)
    rng = streams["friction"]
    contamination = ar1_series(rng, n, design.contamination_ar1, design.contamination_sd)
    doy = dates.day_of_year.to_numpy()
    winter = 0.5 * (1 + np.cos(2 * np.pi * (doy - design.climate.wettest_day_of_year) / 365.25))
    p_rain = design.rain_probability_summer + (
        design.rain_probability_winter - design.rain_probability_summer) * winter
    rain = rng.random(n) < p_rain
    rain_term = -design.rain_friction_drop * (rain - p_rain)  # mean zero given the season
    rail_temperature = rng.normal(0.0, design.rail_temperature_sd, n)
    traffic_mix = rng.normal(0.0, design.traffic_mix_sd, n)
    scatter = contamination + rain_term + rail_temperature + traffic_mix
    mu = models.friction_from_humidity(rh, design.mu_intercept,
                                       design.mu_slope_per_rh_percent) + scatter
    return {
        "date": dates, "rh_percent": rh, "mu": mu,
        "p_squeal": squeal_probability_per_pass(mu, design),
        "contamination": contamination, "rain": rain, "rain_term": rain_term,
        "rail_temperature_term": rail_temperature, "traffic_mix_term": traffic_mix,
    }


def _day_level(streams, dates: pd.DatetimeIndex, design: CampaignDesign) -> pd.DataFrame:
    """RH, friction and its scatter terms per day (:func:`_day_arrays` as a table)."""
    return pd.DataFrame(_day_arrays(streams, dates, design))


def _train_axles(rng: np.random.Generator, n: int, design: CampaignDesign):
    """(day, passenger, axles) of every train of an ``n``-day campaign, in drawing order: the
    traffic stream's first draws (step 3 of the module docstring), shared by :func:`_trains`
    and :func:`simulate_days` so that both see the same trains for the same seed."""
    n_freight = rng.poisson(design.freight_trains_per_day, n)
    n_passenger = rng.poisson(design.passenger_trains_per_week / 7.0, n)
    day = np.concatenate([np.repeat(np.arange(n), n_freight), np.repeat(np.arange(n),
                                                                        n_passenger)])
    kind = np.concatenate([np.zeros(n_freight.sum(), bool), np.ones(n_passenger.sum(), bool)])
    n_tr = day.size
    w0, w1 = design.wagons_per_train
    l0, l1 = design.locomotives_per_train
    freight_axles = (rng.integers(w0, w1 + 1, n_tr) * design.axles_per_wagon
                     + rng.integers(l0, l1 + 1, n_tr) * design.axles_per_locomotive)
    return day, kind, np.where(kind, design.axles_per_passenger_train, freight_axles)


def _train_scores(rng: np.random.Generator, n_trains: int, design: CampaignDesign):
    """(score, propensity) of every train in drawing order (``speed_per="train"``): a standard
    normal speed score (:func:`train_speed_scales`) and, only when ``train_propensity_sd`` > 0,
    the squeal propensity u ~ N(0, train_propensity_sd^2) (else zeros, nothing drawn), from
    the ``train_speeds`` stream, shared by :func:`simulate_campaign` and :func:`simulate_days`."""
    score = rng.standard_normal(n_trains)
    if design.train_propensity_sd > 0:
        return score, rng.normal(0.0, design.train_propensity_sd, n_trains)
    return score, np.zeros(n_trains)


def _trains(rng: np.random.Generator, dates: pd.DatetimeIndex,
            design: CampaignDesign, score_rng: np.random.Generator | None = None
            ) -> pd.DataFrame:
    """Every train of the campaign: day, number of axles, start instant, direction, and with
    ``score_rng`` (the ``train_speeds`` stream) each train's speed score and propensity
    (:func:`_train_scores`, drawn in the trains' drawing order)."""
    day, kind, axles = _train_axles(rng, len(dates), design)
    n_tr = day.size
    midnight = dates.tz_localize(design.tz)
    next_midnight = (dates + pd.Timedelta(days=1)).tz_localize(design.tz)
    start_ns = midnight.tz_convert("UTC").asi8
    length_ns = next_midnight.tz_convert("UTC").asi8 - start_ns
    duration_ns = (axles * design.axle_interval_s * NS_PER_S).astype(np.int64)
    margin = 60 * NS_PER_S
    offset = rng.random(n_tr) * (length_ns[day] - duration_ns - 2 * margin) + margin
    direction = rng.random(n_tr) < 0.5
    trains = pd.DataFrame({
        "day": day, "axles": axles.astype(np.int64),
        "start_ns": start_ns[day] + offset.astype(np.int64),
        "passenger": kind, "up": direction,
    })
    if score_rng is not None:
        trains["speed_score"], trains["propensity"] = _train_scores(score_rng, n_tr, design)
    return trains.sort_values(["start_ns", "day"], kind="stable").reset_index(drop=True)


def check_campaign_size(seed, n_days: int) -> None:
    """Raise ValueError unless ``seed`` is an integer >= 0 and ``n_days`` >= 1."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    if n_days < 1:
        raise ValueError(f"a campaign needs at least one day, got {n_days}")


def n_days_of_years(years: float, design: CampaignDesign | None = None) -> int:
    """Days in a campaign of ``years`` from ``design.start_date`` (as :func:`simulate_campaign`)."""
    return _n_days(design or CampaignDesign(), years)


def _n_days(design: CampaignDesign, years: float) -> int:
    start = pd.Timestamp(design.start_date)
    whole = int(years)
    end = start + pd.DateOffset(years=whole) + pd.Timedelta(days=round((years - whole) * 365.25))
    return int((end - start).days)


def _speed_kmh(rng: np.random.Generator, n: int, design: CampaignDesign) -> np.ndarray:
    """Truncated-normal speeds by inverse transform (deterministic for a given generator)."""
    loc, scale = truncated_normal_parameters(design.mean_speed_kmh, design.sd_speed_kmh)
    f0 = ndtr(-loc / scale)
    u = f0 + rng.random(n) * (1.0 - f0)
    return loc + scale * ndtri(u)


def _direction_text(up: np.ndarray) -> pd.api.extensions.ExtensionArray:
    """``"up"``/``"down"`` for each pass as pandas' string column (the same column as
    ``np.where(up, "up", "down")`` makes), built from a two-word dictionary instead of 2 million
    Python strings."""
    words = pa.DictionaryArray.from_arrays(pa.array(up.astype(np.int8)), pa.array(["down", "up"]))
    return pd.array(words.cast(pa.string()), dtype=pd.StringDtype("pyarrow", na_value=np.nan))


def simulate_campaign(seed: int = 0, years: float = 3, design: CampaignDesign | None = None,
                      n_days: int | None = None, progress: bool | None = None) -> Campaign:
    """Simulate a synthetic wayside campaign pass by pass (see the module docstring).

    Parameters
    ----------
    seed : int
        Seed of every random draw; the same seed gives the same campaign.
    years : float
        Length of the campaign [years] from ``design.start_date`` (ignored if ``n_days``).
    design : CampaignDesign, optional
        The generator's assumptions; default: the paper's values and the datasheet's.
    n_days : int, optional
        Length in days (for short test campaigns).
    progress : bool, optional
        Show a tqdm bar; default (None): only on a terminal.

    Returns
    -------
    Campaign
    """
    design = design or CampaignDesign()
    n_days_given = n_days is not None
    n_days = _n_days(design, years) if n_days is None else int(n_days)
    check_campaign_size(seed, n_days)
    streams = _streams(seed)
    dates = campaign_dates(design, n_days)
    days = _day_level(streams, dates, design)
    per_train = design.speed_per == "train"
    if per_train:
        between, within = train_speed_scales(design)
        scale = truncated_normal_parameters(design.mean_speed_kmh, design.sd_speed_kmh)[1]
    trains = _trains(streams["traffic"], dates, design,
                     streams["train_speeds"] if per_train else None)
    v_star = models.threshold_speed_kmh(days["mu"].to_numpy(), design.model)

    disable = None if progress is None else not progress
    blocks = np.array_split(np.arange(len(trains)), max(1, n_days // 30))
    block_streams = streams["passes"].spawn(len(blocks))
    names = ("timestamp_ns", "speed_kmh", "squeal", "level_db", "train_id", "axle_id",
             "direction", "day")  # the passes' columns, the last only to count them by day
    parts = []
    for rows, rng in tqdm(list(zip(blocks, block_streams, strict=True)), desc="simulating",
                          unit="block", disable=disable, leave=False):
        tr = trains.iloc[rows]
        axles = tr["axles"].to_numpy()
        total = int(axles.sum())
        train_of = np.repeat(np.arange(len(tr)), axles)
        first = np.repeat(np.cumsum(axles) - axles, axles)
        axle_id = (np.arange(total) - first).astype(np.int32)
        day = tr["day"].to_numpy()[train_of]
        ts = (tr["start_ns"].to_numpy()[train_of]
              + np.rint(axle_id * design.axle_interval_s * NS_PER_S).astype(np.int64))
        if per_train:
            z = (between * tr["speed_score"].to_numpy()[train_of]
                 + within * rng.standard_normal(total)) / scale
            speed = speed_of_score(z, design)
            threshold = v_star[day] + (SQRT2 * design.sd_speed_kmh
                                       * tr["propensity"].to_numpy()[train_of])
        else:
            speed = _speed_kmh(rng, total, design)
            threshold = v_star[day]
        squeal = speed < threshold
        level = np.full(total, np.nan)
        n_sq = int(squeal.sum())
        level[squeal] = np.round(design.squeal_threshold_db + rng.exponential(
            design.squeal_level_excess_mean_db, n_sq), 1)
        parts.append((ts // 10**6 * 10**6, np.maximum(np.round(speed, 1), 0.1),  # ms resolution
                      squeal, level, (rows[train_of]).astype(np.int32), axle_id,
                      tr["up"].to_numpy()[train_of], day))
    # Passes are made train by train and axle by axle, i.e. in (train_id, axle_id) order, so a
    # stable sort on the time alone is the (time, train_id, axle_id) order: the arrays are
    # sorted before the table is made, and the direction's text is made once, after.
    columns = [np.concatenate(c) for c in zip(*parts, strict=True)]
    order = np.argsort(columns[0], kind="stable")
    columns = [c[order] for c in columns]
    columns[6] = _direction_text(columns[6])
    days["n_passes"] = np.bincount(columns[7], minlength=n_days)
    days["n_squeal"] = np.bincount(columns[7], weights=columns[2],
                                   minlength=n_days).astype(np.int64)
    columns[0] = pd.to_datetime(columns[0], unit="ns", utc=True).tz_convert(design.tz)
    passes = pd.DataFrame(dict(zip(("timestamp",) + names[1:7], columns[:7], strict=True)))
    weather = days[["date", "rh_percent"]].copy()
    return Campaign(passes=passes, weather=weather, days=days,
                    truth=truth_parameters(design), design=design, seed=seed,
                    years=None if n_days_given else float(years))


def simulate_days(seed: int = 0, n_days: int = 1096, design: CampaignDesign | None = None
                  ) -> pd.DataFrame:
    """The per-day table of a synthetic campaign without simulating each pass.

    Same days, RH, friction and passes per day as :func:`simulate_campaign` with the same seed
    and length, and the exact distribution of the pass-by-pass count: per axle pass
    (``speed_per="axle"``), ``n_squeal ~ Binomial(n_passes, P(mu_d))`` with P from
    :func:`squeal_probability_per_pass`, and the day's mean speed drawn from its normal
    approximation (mean 37.2 km/h, sd 14.3/sqrt n); per train, the same trains' speed scores
    and propensities as the campaign's, each train's count ``Binomial(axles,
    P(train))`` (:func:`train_squeal_probability`), and the day's mean speed the axle-weighted
    mean of its trains' median axle speeds plus a normal within-train term (sd
    within_train_sd_kmh / sqrt n; an approximation the fits do not use).

    Returns
    -------
    pandas.DataFrame
        ``date``, ``n_passes``, ``n_squeal``, ``rh_percent``, ``mean_speed_kmh`` (the per-day
        table of :mod:`squeal.io.daytable`) plus the hidden truth ``mu`` and ``p_squeal``.

    >>> t = simulate_days(seed=1, n_days=40)
    >>> list(t.columns[:5]), len(t)
    (['date', 'n_passes', 'n_squeal', 'rh_percent', 'mean_speed_kmh'], 40)
    """
    design = design or CampaignDesign()
    streams = _streams(seed)
    dates = campaign_dates(design, int(n_days))
    days = _day_arrays(streams, dates, design)
    # Only the trains' days and axles count here: the traffic stream's later draws (start
    # instants, directions) would be the stream's last, so leaving them out changes nothing.
    day, _, axles = _train_axles(streams["traffic"], len(dates), design)
    n_passes = np.bincount(day, weights=axles, minlength=len(dates)).astype(np.int64)
    rng = streams["counts"]
    if design.speed_per == "axle":
        n_squeal = rng.binomial(n_passes, days["p_squeal"])
        se = design.sd_speed_kmh / np.sqrt(np.maximum(n_passes, 1))
        mean_speed = design.mean_speed_kmh + se * rng.standard_normal(len(dates))
    else:
        score, propensity = _train_scores(streams["train_speeds"], day.size, design)
        p_train = train_squeal_probability(days["mu"][day], score, propensity, design)
        n_squeal = np.bincount(day, weights=rng.binomial(axles, p_train),
                               minlength=len(dates))
        between, within = train_speed_scales(design)
        scale = truncated_normal_parameters(design.mean_speed_kmh, design.sd_speed_kmh)[1]
        centre = speed_of_score(between / scale * score, design)  # a train's median axle
        with np.errstate(invalid="ignore"):
            mean_speed = (np.bincount(day, weights=axles * centre, minlength=len(dates))
                          / n_passes + within / np.sqrt(np.maximum(n_passes, 1))
                          * rng.standard_normal(len(dates)))
    kept = n_passes > 0
    return pd.DataFrame({
        "date": dates[kept], "n_passes": n_passes[kept],
        "n_squeal": n_squeal.astype(np.int64)[kept], "rh_percent": days["rh_percent"][kept],
        "mean_speed_kmh": mean_speed[kept], "mu": days["mu"][kept],
        "p_squeal": days["p_squeal"][kept],
    })
