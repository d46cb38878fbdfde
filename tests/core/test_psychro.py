"""Tests of hvaclab.psychro against ASHRAE tables, IAPWS (via CoolProp) and closed forms."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hvaclab import psychro

DATA = Path(__file__).resolve().parents[1] / "data"


def _iapws_sublimation_pressure(temp):
    """IAPWS R14-08(2011) sublimation pressure of ice [Pa] at ``temp`` [°C]: an oracle
    written out here, independent of the Hyland-Wexler correlation under test."""
    theta = (np.asarray(temp, dtype=float) + 273.15) / 273.16
    a = (-0.212144006e2, 0.273203819e2, -0.610598130e1)
    b = (0.333333333e-2, 0.120666667e1, 0.170333333e1)
    total = sum(ai * theta**bi for ai, bi in zip(a, b, strict=True))
    return 611.657 * np.exp(total / theta)


# --- saturation pressure --------------------------------------------------------------------


@pytest.mark.parametrize(
    "row", pd.read_csv(DATA / "ashrae_sat_pressure.csv", comment="#").to_dict("records")
)
def test_sat_vapour_pressure_matches_ashrae_table(row):
    # 0.1 %: the table has 5 significant figures and Hyland-Wexler agrees with IAPWS-95 (the
    # basis of the 2017 table) to about 0.02 %; a wrong coefficient or branch is off by >1 %.
    assert psychro.sat_vapour_pressure(row["temp"]) == pytest.approx(row["p_sat"], rel=1e-3)


def test_sat_vapour_pressure_over_liquid_matches_iapws95():
    pytest.importorskip("CoolProp")
    from CoolProp.CoolProp import PropsSI

    temps = np.array([0.01, 5.0, 10.0, 15.0, 25.0, 30.0, 35.0, 45.0, 50.0, 60.0])
    oracle = np.array([PropsSI("P", "T", t + 273.15, "Q", 0, "Water") for t in temps])
    # 0.1 %: ASHRAE quotes Hyland-Wexler as within 0.02 % of IAPWS-95 over 0..200 °C.
    np.testing.assert_allclose(psychro.sat_vapour_pressure(temps), oracle, rtol=1e-3)


def test_sat_vapour_pressure_over_ice_matches_iapws_sublimation():
    temps = np.array([-40.0, -30.0, -20.0, -10.0, -5.0, -0.5])
    # 0.1 %: same reasoning as over liquid; the over-ice branch differs from the liquid one by
    # 10 % at -10 °C, so a wrong branch would fail loudly.
    np.testing.assert_allclose(
        psychro.sat_vapour_pressure(temps), _iapws_sublimation_pressure(temps), rtol=1e-3
    )


def test_over_ice_false_gives_supercooled_liquid_below_zero():
    # At -10 °C supercooled water has the higher vapour pressure (286.5 Pa vs 259.9 Pa over ice,
    # ASHRAE 2017 ch. 1). 0.5 %: only the branch choice is under test here.
    assert psychro.sat_vapour_pressure(-10.0, over_ice=False) == pytest.approx(286.5, rel=5e-3)
    assert psychro.sat_vapour_pressure(-10.0, over_ice=False) > psychro.sat_vapour_pressure(-10.0)


def test_sat_vapour_pressure_is_vectorised_and_returns_float_for_scalar():
    assert isinstance(psychro.sat_vapour_pressure(20.0), float)
    values = psychro.sat_vapour_pressure(np.array([[0.0, 10.0], [20.0, 30.0]]))
    assert values.shape == (2, 2)
    assert np.all(np.diff(values.ravel()) > 0)  # strictly increasing with temperature


# --- humidity ratio, dew point, relative humidity -------------------------------------------


def test_hum_ratio_from_vapour_pressure_matches_ashrae_eq_20():
    # ASHRAE eq. (20), W = 0.621945 p_w / (p - p_w), evaluated by hand at p_w = 2000 Pa:
    # 0.621945 * 2000 / 99325 = 0.0125234... Exact formula, so 1e-12 (rounding only).
    expected = 0.621945 * 2000.0 / (101325.0 - 2000.0)
    assert psychro.hum_ratio_from_vapour_pressure(2000.0) == pytest.approx(expected, rel=1e-12)
    # Inverse: back to the vapour pressure, again exact up to rounding.
    assert psychro.vapour_pressure_from_hum_ratio(expected) == pytest.approx(2000.0, rel=1e-12)


@pytest.mark.parametrize("temp_dew", [-30.0, -10.0, -0.3, -0.001, 0.002, 5.0, 12.5, 20.0, 50.0])
def test_dew_point_inverts_hum_ratio_from_dew_point(temp_dew):
    w = psychro.hum_ratio_from_dew_point(temp_dew)
    # 1e-6 K: the Newton iteration is documented to reach machine precision (we see 1e-13 K);
    # 1e-6 K still catches a wrong branch or a missing iteration by orders of magnitude.
    assert psychro.dew_point(w) == pytest.approx(temp_dew, abs=1e-6)


def test_dew_point_at_the_ice_liquid_switch():
    # Hyland-Wexler's ice and liquid fits differ by 0.059 Pa at 0 °C (611.154 vs 611.213 Pa),
    # i.e. 1.3 mK of dew point at 44 Pa/K: the inverse is only defined to that width there.
    # 2 mK: that width plus margin. (The Newton slope straddles the jump; it lands 0.05 mK off.)
    jump = psychro.sat_vapour_pressure(0.0) - psychro.sat_vapour_pressure(-1e-9)
    assert 0.0 < jump < 0.1
    w = psychro.hum_ratio_from_dew_point(0.0)
    assert psychro.dew_point(w) == pytest.approx(0.0, abs=2e-3)


def test_dew_point_round_trip_at_other_pressure():
    pressure = psychro.pressure_at_altitude(1500.0)
    w = psychro.hum_ratio_from_dew_point(15.0, pressure)
    assert psychro.dew_point(w, pressure) == pytest.approx(15.0, abs=1e-6)  # as above
    # Lower pressure holds more water per kg of dry air at the same dew point.
    assert w > psychro.hum_ratio_from_dew_point(15.0)


def test_rel_hum_inverts_hum_ratio_from_rel_hum():
    temps = np.array([-5.0, 0.0, 10.0, 22.0, 27.0, 35.0, 45.0])
    rh = np.array([0.1, 0.35, 0.5, 0.6, 0.5, 0.8, 1.0])
    w = psychro.hum_ratio_from_rel_hum(temps, rh)
    # 1e-12: both are closed-form rearrangements of the same two equations (rounding only).
    np.testing.assert_allclose(psychro.rel_hum(temps, w), rh, rtol=1e-12)


def test_saturated_air_has_dew_point_at_its_temperature():
    w_sat = psychro.hum_ratio_sat(25.0)
    assert psychro.rel_hum(25.0, w_sat) == pytest.approx(1.0, rel=1e-12)  # identity, rounding
    assert psychro.dew_point(w_sat) == pytest.approx(25.0, abs=1e-6)  # Newton precision


# --- enthalpy, density, pressure ------------------------------------------------------------


def test_enthalpy_matches_ashrae_eq_32_by_hand():
    # ASHRAE eq. (32) in kJ/kg: h = 1.006 t + W (2501 + 1.86 t). At 25 °C, W = 0.010:
    # 25.15 + 0.010 * (2501 + 46.5) = 50.625 kJ/kg. Exact arithmetic, so 1e-12 (rounding).
    assert psychro.enthalpy(25.0, 0.010) == pytest.approx(50_625.0, rel=1e-12)
    # Dry air at 0 °C is the reference state.
    assert psychro.enthalpy(0.0, 0.0) == 0.0


def test_density_dry_air_is_ideal_gas():
    # Dry air at 20 °C, 101325 Pa: p / (R T) = 101325 / (287.042 * 293.15) = 1.20416 kg/m3
    # (ASHRAE gives 1.2041). 1e-4: ideal gas, only rounding of the quoted value.
    assert psychro.density_dry_air(20.0, 0.0) == pytest.approx(1.2041, rel=1e-4)
    # Water vapour displaces dry air: the partial pressure of dry air is p - p_w.
    p_w = psychro.vapour_pressure_from_hum_ratio(0.015)
    expected = (101325.0 - p_w) / (287.042 * 293.15)
    assert psychro.density_dry_air(20.0, 0.015) == pytest.approx(expected, rel=1e-12)


def test_pressure_at_altitude():
    assert psychro.pressure_at_altitude(0.0) == 101325.0
    # U.S. Standard Atmosphere 1976 at 1000 m: 89 874.6 Pa. 0.05 %: ASHRAE's fit (eq. 3)
    # reproduces the standard atmosphere to about 0.01 % in the troposphere.
    assert psychro.pressure_at_altitude(1000.0) == pytest.approx(89_874.6, rel=5e-4)
    assert math.isclose(
        float(psychro.pressure_at_altitude(np.array([0.0, 500.0]))[0]), 101325.0, rel_tol=0.0
    )
