"""Rail temperature from air temperature: the labelled assumption behind RH at the rail.

The paper's further research asks for "an estimation method for the relative humidity of the
rail based on measurements of air temperature, rail temperature and relative humidity of the
air". Few sites record the rail's temperature, so the book and ``squeal days --rh-at rail``
take it from the air's, with an offset that follows the sun:

    T_rail - T_air = -D + (E + D) max(0, sin(pi (h - h_rise) / (h_set - h_rise)))      (i)

with h the local clock hour of the observation, E the rail's excess over the air at the middle
of the day (sunshine heats the steel) and D its deficit at night (a clear sky cools it by
radiation). Between sunrise and sunset the offset rises from -D to +E and falls back; at night
it is -D. A constant offset c is the case E = c, D = -c.

**Every number here is an assumption of the user's** (there are no defaults): E, D, the hours
of sunrise and sunset (fixed over the year) and the shape of (i). We found no stored,
readable measurement study to take E and D from; the book's values are labelled as assumed.
Cloud, wind, rail orientation and the season's day length all move the real rail temperature;
a site with rail-temperature records should use those instead.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from squeal.physics import psychrometrics


@dataclass(frozen=True)
class RailTemperatureAssumption:
    """Rail minus air temperature over the day, eq (i) of the module docstring.

    Attributes
    ----------
    day_excess_c : float
        E: rail minus air temperature at the middle of the day [degC].
    night_deficit_c : float
        D: air minus rail temperature at night [degC] (positive: the rail is colder).
    sunrise_hour, sunset_hour : float
        Local clock hours [h] between which the sun heats the rail (0 <= rise < set <= 24).
    """

    day_excess_c: float
    night_deficit_c: float
    sunrise_hour: float = 6.0
    sunset_hour: float = 18.0

    def __post_init__(self):
        for name in ("day_excess_c", "night_deficit_c", "sunrise_hour", "sunset_hour"):
            if not np.isfinite(getattr(self, name)):
                raise ValueError(f"{name} must be a finite number")
        if not 0.0 <= self.sunrise_hour < self.sunset_hour <= 24.0:
            raise ValueError("need 0 <= sunrise_hour < sunset_hour <= 24")

    @classmethod
    def constant(cls, offset_c: float) -> RailTemperatureAssumption:
        """Rail = air + ``offset_c`` [degC] at every hour."""
        return cls(day_excess_c=float(offset_c), night_deficit_c=-float(offset_c))

    @property
    def is_constant(self) -> bool:
        return self.day_excess_c == -self.night_deficit_c

    @property
    def extreme_offsets_c(self) -> tuple[float, float]:
        """The smallest and largest rail minus air temperature of the day [degC]."""
        return (min(-self.night_deficit_c, self.day_excess_c),
                max(-self.night_deficit_c, self.day_excess_c))

    def label(self) -> str:
        """One line naming the assumption, for accounts and figure legends.

        >>> RailTemperatureAssumption.constant(5.0).label()
        'rail = air +5 degC, an assumption'
        >>> RailTemperatureAssumption(15.0, 2.0).label()
        'rail = air +15 degC at midday, -2 degC at night (sun 06-18 h), an assumption'
        """
        if self.is_constant:
            return f"rail = air {self.day_excess_c:+g} degC, an assumption"
        return (f"rail = air {self.day_excess_c:+g} degC at midday, "
                f"{-self.night_deficit_c:+g} degC at night (sun {self.sunrise_hour:02g}-"
                f"{self.sunset_hour:02g} h), an assumption")

    # What a weather reader needs of the assumption (squeal.io.weather calls these methods, so
    # the reader applies the physics without importing it).
    @property
    def valid_range_c(self) -> tuple[float, float]:
        """Temperatures [degC] within which the Magnus form holds (air and rail)."""
        return psychrometrics.MAGNUS_VALID_RANGE_C

    def rail_minus_air_c(self, local_hour) -> np.ndarray:
        """:func:`rail_minus_air_c` of this assumption [degC]."""
        return rail_minus_air_c(local_hour, self)

    def rail_temperature_c(self, air_temperature_c, local_hour) -> np.ndarray:
        """:func:`rail_temperature_c` of this assumption [degC]."""
        return rail_temperature_c(air_temperature_c, local_hour, self)

    def surface_rh_percent(self, air_temperature_c, rh_percent, rail_temperature_c) -> np.ndarray:
        """RH at the rail surface [%]
        (:func:`squeal.physics.psychrometrics.surface_relative_humidity_percent`)."""
        return psychrometrics.surface_relative_humidity_percent(air_temperature_c, rh_percent,
                                                                rail_temperature_c)


def rail_minus_air_c(local_hour, assumption: RailTemperatureAssumption) -> np.ndarray:
    """T_rail - T_air [degC] at ``local_hour`` [h, 0-24], eq (i).

    >>> a = RailTemperatureAssumption(15.0, 2.0)
    >>> [round(float(x), 6) for x in rail_minus_air_c([0.0, 6.0, 12.0, 15.0, 23.5], a)]
    [-2.0, -2.0, 15.0, 10.020815, -2.0]
    """
    h = np.asarray(local_hour, dtype=float)
    a = assumption
    phase = np.pi * (h - a.sunrise_hour) / (a.sunset_hour - a.sunrise_hour)
    sun = np.where((h > a.sunrise_hour) & (h < a.sunset_hour), np.sin(phase), 0.0)
    return -a.night_deficit_c + (a.day_excess_c + a.night_deficit_c) * sun


def rail_temperature_c(air_temperature_c, local_hour,
                       assumption: RailTemperatureAssumption) -> np.ndarray:
    """Rail temperature [degC]: air temperature [degC] plus :func:`rail_minus_air_c`.

    >>> float(rail_temperature_c(20.0, 12.0, RailTemperatureAssumption(15.0, 2.0)))
    35.0
    """
    return np.asarray(air_temperature_c, dtype=float) + rail_minus_air_c(local_hour, assumption)
