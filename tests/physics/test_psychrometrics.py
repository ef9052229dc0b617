"""squeal.physics.psychrometrics against tabulated vapour pressures of water, and its identities."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from squeal.physics import psychrometrics as ps

#: Vapour pressure of water [kPa] at 0-50 degC, CRC Handbook of Chemistry and Physics, 73rd
#: edition (1992-93), table "Vapor pressure of water" (as transcribed from it).
CRC_VAPOUR_PRESSURE_KPA = {0: 0.61129, 5: 0.8726, 10: 1.2281, 15: 1.7056, 20: 2.3388,
                           25: 3.169, 30: 4.2455, 35: 5.6267, 40: 7.3814, 45: 9.5895,
                           50: 12.344}


#: IAPWS-IF97 (IAPWS R7-97; Wagner et al. 2000, J. Eng. Gas Turbines Power 122, 150), region 4:
#: the saturation-pressure equation and its coefficients n1..n10, checked below on IF97's
#: published check values (its Table 35).
IF97_N = (0.11670521452767e4, -0.72421316703206e6, -0.17073846940092e2, 0.12020824702470e5,
          -0.32325550322333e7, 0.14915108613530e2, -0.48232657361591e4, 0.40511340542057e6,
          -0.23855557567849, 0.65017534844798e3)


def if97_saturation_pressure_mpa(t_k):
    n = IF97_N
    theta = t_k + n[8] / (t_k - n[9])
    a = theta**2 + n[0] * theta + n[1]
    b = n[2] * theta**2 + n[3] * theta + n[4]
    c = n[5] * theta**2 + n[6] * theta + n[7]
    return (2.0 * c / (-b + np.sqrt(b**2 - 4.0 * a * c))) ** 4


@pytest.mark.parametrize("t_k, p_mpa", [(300.0, 0.353658941e-2), (500.0, 0.263889776e1),
                                        (600.0, 0.123443146e2)])
def test_the_if97_reference_reproduces_its_own_check_values(t_k, p_mpa):
    # IF97's Table 35 check values: a mistyped coefficient above would fail here
    assert if97_saturation_pressure_mpa(t_k) == pytest.approx(p_mpa, rel=1e-8)


@pytest.mark.parametrize("t_c, e_kpa", sorted(CRC_VAPOUR_PRESSURE_KPA.items()))
def test_the_transcribed_crc_table_agrees_with_if97(t_c, e_kpa):
    # two independent sources of the same physical quantity: a transcription slip would show
    assert 1e3 * if97_saturation_pressure_mpa(t_c + 273.15) == pytest.approx(e_kpa, rel=1e-3)


def test_magnus_against_if97_every_degree_0_to_50():
    t = np.arange(0.0, 50.5, 1.0)
    reference_hpa = 1e4 * if97_saturation_pressure_mpa(t + 273.15)
    assert np.max(np.abs(ps.saturation_vapour_pressure_hpa(t) / reference_hpa - 1.0)) < 3e-3


@pytest.mark.parametrize("t_c, e_kpa", sorted(CRC_VAPOUR_PRESSURE_KPA.items()))
def test_saturation_vapour_pressure_matches_the_crc_table(t_c, e_kpa):
    # Alduchov & Eskridge state their form is good to a few tenths of a percent over water.
    assert ps.saturation_vapour_pressure_hpa(t_c) == pytest.approx(10.0 * e_kpa, rel=3e-3)


@pytest.mark.parametrize("t_c, td_c", [(30, 20), (25, 10), (40, 5), (15, 0), (50, 35)])
def test_dew_point_of_air_made_from_the_table(t_c, td_c):
    # Air at t_c whose vapour pressure is the table's e_s(td_c) has dew point td_c.
    table = CRC_VAPOUR_PRESSURE_KPA
    rh = 100.0 * table[td_c] / table[t_c]
    assert ps.dew_point_c(t_c, rh) == pytest.approx(td_c, abs=0.1)
    assert ps.relative_humidity_from_dew_point_percent(t_c, td_c) == pytest.approx(rh, rel=4e-3)


def test_surface_rh_from_the_table():
    # 60 % RH air at 20 degC next to a rail at 30 degC: 60 * e_s(20) / e_s(30), tabulated.
    table = CRC_VAPOUR_PRESSURE_KPA
    expected = 60.0 * table[20] / table[30]
    assert ps.surface_relative_humidity_percent(20.0, 60.0, 30.0) == pytest.approx(expected,
                                                                                   rel=3e-3)


@given(t=st.floats(-40, 50), rh=st.floats(1.0, 100.0))
def test_dew_point_round_trip_and_bounds(t, rh):
    td = ps.dew_point_c(t, rh)
    assert td <= t + 1e-9
    if td >= -40.0:  # a dew point below the range cannot be fed back
        assert ps.relative_humidity_from_dew_point_percent(t, td) == pytest.approx(rh, rel=1e-9)
        # the surface at the dew point is exactly saturated
        assert ps.surface_relative_humidity_percent(t, rh, td) == pytest.approx(100.0, rel=1e-9)


@given(t=st.floats(-30, 40), rh=st.floats(5.0, 100.0), dt=st.floats(0.1, 10.0))
def test_warmer_surface_is_drier_colder_is_wetter(t, rh, dt):
    assert ps.surface_relative_humidity_percent(t, rh, t + dt) < rh
    assert ps.surface_relative_humidity_percent(t, rh, t - dt) > rh


def test_vectorised():
    t = np.array([0.0, 10.0, 20.0])
    out = ps.surface_relative_humidity_percent(t, np.array([50.0, 60.0, 70.0]), t + 5.0)
    assert out.shape == (3,) and np.all(out < [50.0, 60.0, 70.0])


@pytest.mark.parametrize("bad", [-40.5, 50.5, float("nan")])
def test_outside_the_validity_range_is_an_error(bad):
    with pytest.raises(ValueError, match="Magnus"):
        ps.saturation_vapour_pressure_hpa(bad)
    with pytest.raises(ValueError, match="Magnus"):
        ps.dew_point_c(np.array([10.0, bad]), 50.0)


@pytest.mark.parametrize("bad", [0.0, -1.0, 100.5])
def test_bad_relative_humidity_is_an_error(bad):
    with pytest.raises(ValueError, match="relative humidity"):
        ps.dew_point_c(20.0, bad)
