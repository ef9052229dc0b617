"""Psychrometrics: dew point, and the relative humidity at a surface warmer or colder than the air.

The paper uses the relative humidity of the air, measured at a weather station 2-3 km away,
and names as further research "an estimation method for the relative humidity of the rail based
on measurements of air temperature, rail temperature and relative humidity of the air". The
step is standard psychrometrics. Air at temperature T with relative humidity RH holds water
vapour at partial pressure e = RH/100 e_s(T), e_s the saturation vapour pressure over a plane
water surface. Next to a surface at temperature T_s the same vapour gives

    RH_s = 100 e / e_s(T_s) = RH e_s(T) / e_s(T_s)                          (i)

(above 100 %: the surface is below the dew point and water condenses on it). The dew point T_d
solves e_s(T_d) = e.

Saturation vapour pressure: the Magnus form e_s(T) = C exp(A T / (B + T)) with the constants of
Alduchov and Eskridge (1996, "Improved Magnus form approximation of saturation vapor pressure",
J. Appl. Meteor. 35, 601-609): C = 6.1094 hPa, A = 17.625, B = 243.04 degC, over water
(:data:`MAGNUS_ALDUCHOV_ESKRIDGE`). Validity range: -40 to +50 degC
(:data:`MAGNUS_VALID_RANGE_C`; outside it the functions raise ``ValueError``). **That range is
quoted from secondary sources only.** The paper's abstract, which we could read (the
publisher's page of doi:10.1175/1520-0450(1996)035<0601:IMFAOS>2.0.CO;2), states no range, and
we could not read the paper itself. The range -40 to 50 degC is the one that code comments of
public implementations citing the paper give; no primary or authoritative text stating it was
at hand. It is labelled here as quoted, not checked. Below 0 degC the formula is over
supercooled water, not ice (the convention of station RH).

Tested (``tests/physics/test_psychrometrics.py``) against the vapour pressure of water tabulated
in the CRC Handbook of Chemistry and Physics, 73rd edition (1992-93), 0-50 degC, and that table
itself against the IAPWS-IF97 saturation-pressure equation (IAPWS R7-97, region 4; checked there on
IF97's own published check values): the table agrees with IF97 to 0.06 %, the Magnus form to
0.3 % from 0 to 50 degC. Below 0 degC nothing tabulated was at hand, so the form is not tested
there against a table.

An assumption the module does not make for you: the rail's temperature. A rail in sun is warmer
than the air by day and can be colder on clear nights; a user supplies it (measured, or an
offset from the air temperature, labelled as an assumption: ``squeal days --rh-at rail``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class MagnusConstants:
    """e_s(T) = c_hpa exp(a T / (b_c + T)), T in degC, e_s in hPa."""

    c_hpa: float
    a: float
    b_c: float
    source: str


#: Alduchov and Eskridge (1996), over water.
MAGNUS_ALDUCHOV_ESKRIDGE = MagnusConstants(
    6.1094, 17.625, 243.04,
    "Alduchov & Eskridge (1996), J. Appl. Meteor. 35, 601-609, over water")
#: Temperature range [degC] in which the constants are used (as quoted; see module docstring).
MAGNUS_VALID_RANGE_C = (-40.0, 50.0)


def _temperature(temperature_c, name: str) -> np.ndarray:
    t = np.asarray(temperature_c, dtype=float)
    lo, hi = MAGNUS_VALID_RANGE_C
    bad = ~np.isfinite(t) | (t < lo) | (t > hi)
    if np.any(bad):
        first = t[bad].ravel()[0] if t.ndim else float(t)
        raise ValueError(f"{name} must be within {lo:g} to {hi:g} degC (the Magnus form's "
                         f"range), got {first:g}")
    return t


def _relative_humidity(rh_percent) -> np.ndarray:
    rh = np.asarray(rh_percent, dtype=float)
    bad = ~np.isfinite(rh) | (rh <= 0.0) | (rh > 100.0)
    if np.any(bad):
        first = rh[bad].ravel()[0] if rh.ndim else float(rh)
        raise ValueError(f"relative humidity must be within (0, 100] %, got {first:g}")
    return rh


def saturation_vapour_pressure_hpa(temperature_c,
                                   constants: MagnusConstants = MAGNUS_ALDUCHOV_ESKRIDGE):
    """Saturation vapour pressure over water e_s(T) [hPa] (Magnus form).

    Parameters
    ----------
    temperature_c : array_like
        Temperature [degC], within :data:`MAGNUS_VALID_RANGE_C`.

    >>> round(float(saturation_vapour_pressure_hpa(20.0)), 3)
    23.334
    """
    t = _temperature(temperature_c, "temperature")
    return constants.c_hpa * np.exp(constants.a * t / (constants.b_c + t))


def vapour_pressure_hpa(temperature_c, rh_percent,
                        constants: MagnusConstants = MAGNUS_ALDUCHOV_ESKRIDGE):
    """Partial pressure of water vapour e = RH/100 e_s(T) of air [hPa].

    >>> round(float(vapour_pressure_hpa(20.0, 50.0)), 3)
    11.667
    """
    return _relative_humidity(rh_percent) / 100.0 * saturation_vapour_pressure_hpa(
        temperature_c, constants)


def dew_point_c(temperature_c, rh_percent,
                constants: MagnusConstants = MAGNUS_ALDUCHOV_ESKRIDGE):
    """Dew point T_d [degC] of air at ``temperature_c`` [degC] and ``rh_percent`` [%]: the
    inverse of the Magnus form at e = RH/100 e_s(T).

    T_d = B g / (A - g), g = ln(RH/100) + A T / (B + T).

    >>> round(float(dew_point_c(20.0, 100.0)), 6)
    20.0
    >>> round(float(dew_point_c(30.0, 50.0)), 2)
    18.45
    """
    t = _temperature(temperature_c, "air temperature")
    g = np.log(_relative_humidity(rh_percent) / 100.0) + constants.a * t / (constants.b_c + t)
    return constants.b_c * g / (constants.a - g)


def relative_humidity_from_dew_point_percent(temperature_c, dew_point_temperature_c,
                                             constants: MagnusConstants =
                                             MAGNUS_ALDUCHOV_ESKRIDGE):
    """RH [%] of air at ``temperature_c`` with dew point ``dew_point_temperature_c`` [degC]:
    100 e_s(T_d) / e_s(T) (above 100 when the dew point exceeds the temperature).

    >>> round(float(relative_humidity_from_dew_point_percent(30.0, 20.0)), 2)
    55.08
    """
    return 100.0 * (saturation_vapour_pressure_hpa(dew_point_temperature_c, constants)
                    / saturation_vapour_pressure_hpa(temperature_c, constants))


def surface_relative_humidity_percent(air_temperature_c, rh_percent, surface_temperature_c,
                                      constants: MagnusConstants = MAGNUS_ALDUCHOV_ESKRIDGE):
    """RH [%] of the air's water vapour next to a surface at ``surface_temperature_c``,
    eq (i) of the module docstring: RH e_s(T_air) / e_s(T_surface).

    Not capped: a value above 100 % means the surface is below the dew point (condensation).
    A surface warmer than the air sees a lower RH than the station reports.

    >>> round(float(surface_relative_humidity_percent(20.0, 60.0, 30.0)), 2)
    33.05
    >>> round(float(surface_relative_humidity_percent(20.0, 60.0, 20.0)), 6)
    60.0
    """
    e = vapour_pressure_hpa(air_temperature_c, rh_percent, constants)
    return 100.0 * e / saturation_vapour_pressure_hpa(surface_temperature_c, constants)
