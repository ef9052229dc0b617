"""RH at the rail against the air's RH on half-hourly station observations, and what the
difference does to the fitted model's daily P(squeal).

The paper's model takes each day's mean RH of the *air* (eq 14 into eq 16). The study here
reads one BoM half-hourly file twice through :func:`squeal.io.weather.read_bom_half_hourly` --
once for the air's daily means, as ``squeal days`` does, and once with a rail-temperature
assumption (:class:`squeal.physics.railtemperature.RailTemperatureAssumption`) for the RH at the
rail
of every observation and its daily means, as ``squeal days --rh-at rail`` does -- and puts
both daily means through one fitted model (:meth:`squeal.stats.fitting.SquealFit.probability`).

It describes the input and the assumption; it does not say which humidity drives the friction
of eq (14). That needs a site's squeal counts fitted once with each (their log-likelihoods,
``squeal fit``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from squeal.io import bom
from squeal.results import Field, Reported, Summary, field_table, field_values


@dataclass
class RailHumidityStudy(Reported):
    """Result of :func:`rail_humidity_study` (``str()``, ``_repr_html_`` and ``to_json()`` from
    :class:`squeal.results.Reported`).

    Attributes
    ----------
    observations : pandas.DataFrame
        Every observation used (:attr:`squeal.io.weather.DailyHumidity.observations`) plus
        ``rail_minus_air_rh_percent``.
    days : pandas.DataFrame
        ``date``, ``air_rh_percent`` and ``rail_rh_percent`` (the reader's daily means),
        ``p_air`` and ``p_rail`` (the fit's P(squeal per axle pass) at each).
    assumption : squeal.physics.railtemperature.RailTemperatureAssumption
    notes : tuple of str
        The reader's account lines (the assumption, the condensing count).
    """

    observations: pd.DataFrame
    days: pd.DataFrame
    assumption: object
    notes: tuple[str, ...]

    @property
    def n_observations(self) -> int:
        return len(self.observations)

    @property
    def condensing_share(self) -> float:
        """Share of observations with the rail at or below the dew point (RH 100 % there)."""
        rh = self.observations["rh_percent"]
        return float(np.mean(rh >= 100.0)) if len(rh) else np.nan

    def difference_quantile(self, q: float) -> float:
        """Quantile ``q`` of rail minus air RH over the observations [% RH]."""
        return float(np.quantile(self.observations["rail_minus_air_rh_percent"], q))

    def mean_difference_percent(self, daytime: bool) -> float:
        """Mean rail minus air RH [% RH] over the observations between the assumption's
        sunrise and sunset (``daytime``) or outside them."""
        t = pd.DatetimeIndex(self.observations["time"])
        hour = t.hour + t.minute / 60.0
        a = self.assumption
        sun = (hour > a.sunrise_hour) & (hour < a.sunset_hour)
        chosen = sun if daytime else ~sun
        return float(self.observations["rail_minus_air_rh_percent"][chosen].mean())

    @property
    def daily_difference(self) -> pd.Series:
        return self.days["rail_rh_percent"] - self.days["air_rh_percent"]

    @property
    def p_ratio(self) -> pd.Series:
        """Each day's P at the rail's RH over P at the air's."""
        return self.days["p_rail"] / self.days["p_air"]

    def as_dict(self) -> dict:
        return field_values(self, RAIL_HUMIDITY_FIELDS)

    def summary(self) -> Summary:
        return Summary("RH at the rail against the air's", [field_table(
            self, RAIL_HUMIDITY_FIELDS)], list(self.notes))


RAIL_HUMIDITY_FIELDS = (
    Field("n_observations", "observations used", ",d"),
    Field("condensing_share", "  rail at or below the dew point", ".1%"),
    Field("median_difference", "rail - air RH, median of observations", "+.1f", "% RH",
          get=lambda s: s.difference_quantile(0.5)),
    Field("p05_difference", "  5th percentile", "+.1f", "% RH",
          get=lambda s: s.difference_quantile(0.05)),
    Field("p95_difference", "  95th percentile", "+.1f", "% RH",
          get=lambda s: s.difference_quantile(0.95)),
    Field("mean_day_difference", "rail - air RH, mean between sunrise and sunset", "+.1f",
          "% RH", get=lambda s: s.mean_difference_percent(True)),
    Field("mean_night_difference", "rail - air RH, mean at night", "+.1f", "% RH",
          get=lambda s: s.mean_difference_percent(False)),
    Field("n_days", "days", ",d", get=lambda s: len(s.days)),
    Field("mean_daily_difference", "rail - air daily mean RH, mean over days", "+.1f", "% RH",
          get=lambda s: float(s.daily_difference.mean())),
    Field("min_daily_difference", "  smallest", "+.1f", "% RH",
          get=lambda s: float(s.daily_difference.min())),
    Field("max_daily_difference", "  largest", "+.1f", "% RH",
          get=lambda s: float(s.daily_difference.max())),
    Field("mean_p_air", "mean daily P(squeal) at the air's RH", ".4f",
          get=lambda s: float(s.days["p_air"].mean())),
    Field("mean_p_rail", "mean daily P(squeal) at the rail's RH", ".4f",
          get=lambda s: float(s.days["p_rail"].mean())),
    Field("min_p_ratio", "P(rail) / P(air), smallest day", ".3f",
          get=lambda s: float(s.p_ratio.min())),
    Field("max_p_ratio", "P(rail) / P(air), largest day", ".3f",
          get=lambda s: float(s.p_ratio.max())),
)
RailHumidityStudy.FIELDS = RAIL_HUMIDITY_FIELDS


def rail_humidity_study(station_path, tz: str, assumption, fit) -> RailHumidityStudy:
    """Air and rail RH of one BoM half-hourly file, and the fitted P(squeal) at each.

    Parameters
    ----------
    station_path : str or Path
        A BoM half-hourly AWS file (with air temperature; see :mod:`squeal.io.weather`).
    tz : str
        IANA time zone of the site.
    assumption : squeal.physics.railtemperature.RailTemperatureAssumption
        The rail temperature, labelled as the user's assumption.
    fit : squeal.stats.fitting.SquealFit
        A fitted model; its :meth:`~squeal.stats.fitting.SquealFit.probability` gives P at each
        day's mean RH.
    """
    air = bom.read_bom_half_hourly(station_path, tz=tz)
    rail = bom.read_bom_half_hourly(station_path, tz=tz, rail_temperature=assumption)
    days = air.days.rename(columns={"rh_percent": "air_rh_percent"}).merge(
        rail.days.rename(columns={"rh_percent": "rail_rh_percent"}), on="date", how="inner")
    days["p_air"] = np.asarray(fit.probability(days["air_rh_percent"].to_numpy()), float)
    days["p_rail"] = np.asarray(fit.probability(days["rail_rh_percent"].to_numpy()), float)
    observations = rail.observations.copy()
    observations["rail_minus_air_rh_percent"] = (observations["rh_percent"]
                                                 - observations["air_rh_percent"])
    return RailHumidityStudy(observations=observations, days=days, assumption=assumption,
                             notes=tuple(rail.notes))
