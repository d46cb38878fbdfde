"""hvaclab.psychro against PsychroLib (the ASHRAE Handbook Fundamentals formulas, an independent
implementation) over the plant's whole range: 5-55 °C, 5-95 % relative humidity, 90-102 kPa."""

from __future__ import annotations

import itertools

import numpy as np
import psychrolib  # a test dependency ([test] extra): never skipped
import pytest

from hvaclab import psychro

psychrolib.SetUnitSystem(psychrolib.SI)

TEMPS = np.linspace(5.0, 55.0, 11)
REL_HUMS = (0.05, 0.3, 0.6, 0.95)
PRESSURES = (90_000.0, 101_325.0, 102_000.0)
GRID = list(itertools.product(TEMPS, REL_HUMS, PRESSURES))


def test_saturation_and_humidity_ratio_agree_with_psychrolib():
    # Same ASHRAE correlations (Hyland-Wexler saturation, w = 0.621945 pw / (p - pw)): agreement
    # to 1e-9 relative, the floating-point rounding of two implementations.
    for temp, phi, pressure in GRID:
        assert psychro.sat_vapour_pressure(temp) == pytest.approx(
            psychrolib.GetSatVapPres(temp), rel=1e-9
        )
        assert psychro.hum_ratio_sat(temp, pressure) == pytest.approx(
            psychrolib.GetSatHumRatio(temp, pressure), rel=1e-9
        )
        w = psychrolib.GetHumRatioFromRelHum(temp, phi, pressure)
        assert psychro.hum_ratio_from_rel_hum(temp, phi, pressure) == pytest.approx(w, rel=1e-9)
        assert psychro.rel_hum(temp, w, pressure) == pytest.approx(phi, rel=1e-9)


def test_dew_point_and_enthalpy_agree_with_psychrolib():
    for temp, phi, pressure in GRID:
        w = psychrolib.GetHumRatioFromRelHum(temp, phi, pressure)
        # PsychroLib iterates the dew point to its own tolerance (about 1e-4 K): 1e-3 K here.
        assert psychro.dew_point(w, pressure) == pytest.approx(
            psychrolib.GetTDewPointFromHumRatio(temp, w, pressure), abs=1e-3
        )
        # h = 1006 T + w (2 501 000 + 1860 T) J/kg: the same formula, to 1e-9.
        assert psychro.enthalpy(temp, w) == pytest.approx(
            psychrolib.GetMoistAirEnthalpy(temp, w), rel=1e-9
        )
