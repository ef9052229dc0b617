"""A SYNTHETIC weather station: air temperature, dew point and RH every half hour, written in
the Bureau of Meteorology's half-hourly layout that :func:`squeal.io.weather.read_bom_half_hourly`
reads.

No real BoM half-hourly file ships with the book (none whose licence clearly allows
redistribution could be found), so the chapter *Humidity at the rail*
reads this generator's file. Its values describe no real station or day.

The generator, for consecutive local days with a given daily mean RH (the stand-in campaign's,
:func:`squeal.studies.synthetic.daily_mean_rh_percent`):

1. Air temperature every 30 min of UTC time, at local clock hour h of day d:
   T = T0 + A_s cos(2 pi (doy - doy_warm) / 365.25) + x_d + R_d cos(2 pi (h - h_max) / 24),
   with x_d a stationary AR(1) day anomaly and a diurnal half-range
   R_d = clip(r (100 - RH_d), R_min, R_max): dry days are clear days with wide ranges.
2. The day's dew point Td_d is the one for which the day's mean of
   RH(t) = min(100, 100 e_s(min(Td_d, T(t))) / e_s(T(t))) equals RH_d (vectorised bisection;
   e_s the Magnus form of :mod:`squeal.physics.psychrometrics`). The vapour in the air is then
   constant
   over the day, so RH peaks at dawn and bottoms out in mid-afternoon, as observed; where the
   air cools below Td_d the dew point follows the air (RH 100 %, fog or dew).
3. Written as BoM writes them: T and Td rounded to 0.1 degC, RH to a whole percent, computed
   from the rounded T and Td through the same Magnus form (so the file's three fields agree to
   within the RH rounding), every quality flag ``N``, the other columns empty.

Every parameter of :class:`TemperatureClimate` is an assumption (an Adelaide-like climate),
not a fitted climatology. The same seed gives a byte-identical file.
"""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass
from pathlib import Path
from zoneinfo import ZoneInfo

import numpy as np
import pandas as pd

from squeal.io import bom, safeio
from squeal.physics import psychrometrics
from squeal.studies.synthetic import ar1_series

#: Columns of the half-hourly file, in the BoM order (the reader's column names).
HALF_HOURLY_HEADER = (
    "hm", "Station Number",
    "Year Month Day Hour Minutes in YYYY", "MM", "DD", "HH24", "MI format in Local time",
    "Year Month Day Hour Minutes in YYYY", "MM", "DD", "HH24",
    "MI format in Local standard time",
    "Precipitation since 9am local time in mm", "Quality of precipitation since 9am local time",
    bom.AWS_AIR_TEMPERATURE, bom.AWS_AIR_TEMPERATURE_QUALITY,
    bom.AWS_DEW_POINT, bom.AWS_DEW_POINT_QUALITY,
    bom.AWS_RH, bom.AWS_RH_QUALITY,
    "Wind speed in km/h", "Wind speed quality",
    "Wind direction in degrees true", "Wind direction quality",
    "Speed of maximum windgust in last 10 minutes in  km/h",
    "Quality of speed of maximum windgust in last 10 minutes",
    "Mean sea level pressure in hPa", "Quality of mean sea level pressure",
    "Station level pressure in hPa", "Quality of station level pressure",
    "AWS Flag", "#",
)


@dataclass(frozen=True)
class TemperatureClimate:
    """Parameters of the synthetic air temperature (all assumptions; see module docstring).

    Attributes
    ----------
    annual_mean_c : float
        T0, annual mean air temperature [degC].
    seasonal_amplitude_c : float
        A_s, half the difference between the warmest and coldest day of the mean cycle [degC].
    warmest_day_of_year : float
        doy_warm, day of year of the warm peak (late January, southern hemisphere) [day].
    persistence_ar1 : float
        Lag-one autocorrelation of the day anomaly x_d [-].
    anomaly_sd_c : float
        Stationary standard deviation of x_d [degC].
    half_range_per_rh_deficit_c : float
        r, diurnal half-range per percent of (100 - RH_d) [degC/%].
    half_range_limits_c : tuple of float
        (R_min, R_max), limits of the diurnal half-range [degC].
    warmest_hour : float
        h_max, local clock hour of the daily maximum [h].
    """

    annual_mean_c: float = 17.0
    seasonal_amplitude_c: float = 6.0
    warmest_day_of_year: float = 25.0
    persistence_ar1: float = 0.7
    anomaly_sd_c: float = 2.5
    half_range_per_rh_deficit_c: float = 0.15
    half_range_limits_c: tuple[float, float] = (1.0, 8.0)
    warmest_hour: float = 15.0


def _standard_offset(tz: str) -> dt.timedelta:
    zone = ZoneInfo(tz)
    return min(dt.datetime(2001, m, 15, tzinfo=zone).utcoffset() for m in (1, 7))


def _day_dew_point_c(t_air: np.ndarray, day: np.ndarray, rh_day: np.ndarray) -> np.ndarray:
    """Td_d of step 2 of the module docstring, for every day (bisection on all days at once)."""
    n_days = len(rh_day)
    counts = np.bincount(day, minlength=n_days)
    es_air = psychrometrics.saturation_vapour_pressure_hpa(t_air)
    lo_c, hi_c = psychrometrics.MAGNUS_VALID_RANGE_C
    lo = np.full(n_days, lo_c)
    hi = np.minimum(np.maximum.reduceat(t_air, np.r_[0, np.cumsum(counts)[:-1]]), hi_c)

    def mean_rh(td_day):
        td = np.minimum(td_day[day], t_air)
        rh = 100.0 * psychrometrics.saturation_vapour_pressure_hpa(td) / es_air
        return np.bincount(day, weights=rh, minlength=n_days) / counts

    for _ in range(60):  # 60 halvings of a < 90 degC bracket: far below 0.1 degC
        mid = 0.5 * (lo + hi)
        wet = mean_rh(mid) > rh_day
        hi = np.where(wet, mid, hi)
        lo = np.where(wet, lo, mid)
    return 0.5 * (lo + hi)


def station_observations(daily: pd.DataFrame, tz: str, seed: int,
                         climate: TemperatureClimate = TemperatureClimate()) -> pd.DataFrame:
    """Synthetic half-hourly observations, rounded as they are written (steps 1-3).

    Parameters
    ----------
    daily : pandas.DataFrame
        ``date`` (consecutive local calendar days) and ``rh_percent``, the day's mean RH [%]
        (e.g. the stand-in campaign's ``weather``).
    tz : str
        IANA time zone of the site.
    seed : int
        Seed of the temperature anomaly (``numpy.random.default_rng(seed)``).

    Returns
    -------
    pandas.DataFrame
        ``local_time``, ``standard_time`` (naive clock times), ``air_temperature_c``,
        ``dew_point_c`` (0.1 degC) and ``rh_percent`` (whole %), one row per half hour.
    """
    dates = pd.DatetimeIndex(daily["date"]).normalize().as_unit("ns")
    if len(dates) == 0 or not (np.diff(dates.asi8) == 86_400 * 10**9).all():
        raise ValueError("daily must hold consecutive days")
    rh_day = np.asarray(daily["rh_percent"], dtype=float)
    if not np.all((rh_day > 0) & (rh_day < 100)):
        raise ValueError("daily rh_percent must lie strictly between 0 and 100 %")
    first = dates[0].tz_localize(tz).tz_convert("UTC")
    last = (dates[-1] + pd.Timedelta(days=1)).tz_localize(tz).tz_convert("UTC")
    stamps = pd.date_range(first, last, freq="30min", inclusive="left")
    local = stamps.tz_convert(tz).tz_localize(None)
    standard = stamps.tz_localize(None) + _standard_offset(tz)
    day = dates.get_indexer(local.normalize())
    c = climate
    doy = dates.day_of_year.to_numpy()
    anomaly = ar1_series(np.random.default_rng(seed), len(dates), c.persistence_ar1,
                         c.anomaly_sd_c)
    mean_c = (c.annual_mean_c + c.seasonal_amplitude_c
              * np.cos(2 * np.pi * (doy - c.warmest_day_of_year) / 365.25) + anomaly)
    half_range = np.clip(c.half_range_per_rh_deficit_c * (100.0 - rh_day),
                         *c.half_range_limits_c)
    hour = (local.hour + local.minute / 60.0).to_numpy()
    t_air = mean_c[day] + half_range[day] * np.cos(2 * np.pi * (hour - c.warmest_hour) / 24.0)
    td_day = _day_dew_point_c(t_air, day, rh_day)
    t_written = np.round(t_air, 1)
    td_written = np.round(np.minimum(td_day[day], t_air), 1)
    td_written = np.minimum(td_written, t_written)
    rh = psychrometrics.relative_humidity_from_dew_point_percent(t_written, td_written)
    return pd.DataFrame({"local_time": local, "standard_time": standard,
                         "air_temperature_c": t_written, "dew_point_c": td_written,
                         "rh_percent": np.round(rh).astype(int)})


def half_hourly_text(observations: pd.DataFrame, station_number: int = 99999) -> str:
    """The BoM half-hourly file of :func:`station_observations` (CRLF line ends, ASCII)."""
    lt = pd.DatetimeIndex(observations["local_time"]).strftime("%Y,%m,%d,%H,%M")
    st = pd.DatetimeIndex(observations["standard_time"]).strftime("%Y,%m,%d,%H,%M")
    t = observations["air_temperature_c"].map("{:5.1f}".format)
    td = observations["dew_point_c"].map("{:5.1f}".format)
    rh = observations["rh_percent"].map("{:3d}".format)
    station = f"{station_number:6d}"
    empty = ",".join(["     ", " "] * 5 + [" "])  # wind, gust, pressures, AWS flag: none
    rows = ("hm," + station + "," + lt + "," + st + ",      , ," + t + ",N," + td + ",N,"
            + rh + ",N," + empty + ",#")
    return "\r\n".join([",".join(HALF_HOURLY_HEADER), *rows]) + "\r\n"


def write_half_hourly_file(path, daily: pd.DataFrame, tz: str, seed: int,
                           climate: TemperatureClimate = TemperatureClimate(),
                           station_number: int = 99999) -> Path:
    """Write the synthetic station's half-hourly file to ``path`` (atomically, creating its
    folder); returns it.

    Name it like the Bureau's (``HM01X_Data_<station>_....txt``) if you like; the reader
    detects the layout from the header, not the name.
    """
    text = half_hourly_text(station_observations(daily, tz, seed, climate), station_number)
    path = Path(path)
    with safeio.atomic_output(path, "wb", create_parents=True) as f:
        f.write(text.encode("ascii"))
    return path
