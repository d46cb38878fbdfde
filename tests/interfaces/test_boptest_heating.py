"""The service's winter: BOPTEST's heating periods, chosen by its own rule on the heating load,
a baseline that heats, and a heating period scored on the heating band."""

from __future__ import annotations

import numpy as np
import pytest

from hvaclab.errors import ConfigError
from hvaclab.interfaces.boptest.case import ResidentialCoolingCase
from hvaclab.interfaces.boptest.data import default_data
from hvaclab.interfaces.boptest.scenario import PERIOD_LENGTH, PERIOD_WARMUP, peak_and_typical
from hvaclab.units import SECONDS_PER_DAY


def test_the_peak_and_typical_days_follow_boptests_rule():
    # BOPTEST's data/find_days.py: the peak day holds the highest value among days 14-358; the
    # typical day the largest daily maximum at or below the median of every day's maximum
    # (days above 1 W).
    days = 365
    stamps = np.arange(days * 24) * 3600.0
    daily = np.concatenate([np.full(10, 9000.0), np.linspace(5000.0, 100.0, days - 10)])
    daily[200] = 7000.0  # the peak among the allowed days (the first ten are not allowed)
    daily[300:] = 0.0  # no load: left out of the median
    loads = np.repeat(daily, 24) * np.tile(np.linspace(0.5, 1.0, 24), days)
    peak, typical = peak_and_typical(loads, stamps)
    assert peak == 200
    allowed = daily[14:359]
    median = np.median(daily[daily > 1.0])
    assert typical == 14 + int(np.argmax(np.where(allowed <= median, allowed, -1.0)))
    assert peak_and_typical(np.zeros_like(loads), stamps) is None


def test_the_year_case_has_heating_periods_on_its_heating_load():
    data = default_data()
    assert data.modes == ("heat", "cool")
    for name in ("peak_heat_day", "typical_heat_day"):
        period = data.periods[name]
        assert period.end - period.start == PERIOD_LENGTH and period.warmup == PERIOD_WARMUP
        centre = (period.start + 7 * SECONDS_PER_DAY) / SECONDS_PER_DAY
        assert f"day {centre:g}" in period.description
    peak, typical = peak_and_typical(data.heating_load(), data.stamps)
    assert data.periods["peak_heat_day"].start == (peak - 7) * SECONDS_PER_DAY
    assert data.periods["typical_heat_day"].start == (typical - 7) * SECONDS_PER_DAY
    # Winter: the peak in January, the typical day in the heating season's shoulder.
    assert peak < 45 and (typical < 120 or typical > 270)
    assert data.period_band("typical_heat_day") == data.heating_band
    assert data.period_band("typical_cool_day") == data.band
    assert data.period_band("full_period").lower == data.heating_band.lower


def test_a_heating_period_runs_the_baseline_heating_inside_the_heating_band():
    case = ResidentialCoolingCase()
    case.set_scenario({"time_period": "typical_heat_day"})
    assert case.band == case.data.heating_band
    case.set_step({"step": 86400.0})
    temps = []
    while True:
        _, y = case.advance({})
        if not y:
            break
        temps.append(y["reaTZon_y"] - 273.15)
        assert case.loop.observation.mode == "heat"
    assert len(temps) == 14
    kpis = case.get_kpis()[1]
    assert kpis["ener_tot"] > 0.0 and kpis["cost_tot"] > 0.0
    assert kpis["tdis_tot"] < 0.1  # the heating PI holds 20-25 °C (K h per zone)
    assert min(temps) > 19.5 and max(temps) < 25.0


def test_boptests_heat_pump_names_drive_the_unit_as_its_own_do():
    # A client written for bestest_hydronic_heat_pump sends oveHeaPumY_u / _activate and reads
    # reaPHeaPum_y and reaHeaPumY_y: the same input and measurements as oveSpeed's.
    runs = []
    for body in ({"oveSpeed_u": 0.6, "oveSpeed_activate": 1},
                 {"oveHeaPumY_u": 0.6, "oveHeaPumY_activate": 1}):  # fmt: skip
        case = ResidentialCoolingCase()
        case.set_scenario({"time_period": "peak_heat_day"})
        case.set_step({"step": 3600.0})
        runs.append([case.advance(body)[1] for _ in range(3)])
    own, aliased = runs
    for a, b in zip(own, aliased, strict=True):
        assert a == b
        assert a["reaPHeaPum_y"] == a["reaPEle_y"] > 0.0
        assert a["reaHeaPumY_y"] == a["oveHeaPumY_u"] == 0.6
    case = ResidentialCoolingCase()
    with pytest.raises(ConfigError, match="the same input"):
        case.advance({"oveSpeed_u": 0.5, "oveHeaPumY_u": 0.6, "oveSpeed_activate": 1})


def test_a_february_test_of_a_heat_pump_client_is_scored_on_the_year_band():
    # BOPTEST-Gym's examples select BOPTEST's heat pump case by name and initialise 1 February
    # after a 3-day warm-up, without a final time; the baseline heats to the heating band, which
    # the summer band (24-27 °C) would have counted as 3 K too cold all along.
    from hvaclab.interfaces.boptest.points import TESTCASE_ALIASES
    from hvaclab.interfaces.boptest.registry import TestRegistry

    registry = TestRegistry()
    with pytest.raises(Exception, match="Unknown test case"):
        registry.select("bestest_air")
    case = registry.get(registry.select(TESTCASE_ALIASES[0]))
    case.initialize(31 * SECONDS_PER_DAY, 3 * SECONDS_PER_DAY)
    year = case.data.period_band(None)
    assert case.band == year and year.lower == case.data.heating_band.lower
    case.set_step({"step": 3600.0})
    temps = [case.advance({})[1]["reaTZon_y"] - 273.15 for _ in range(24)]
    assert min(temps) > year.lower  # the baseline holds the house inside the year's band
    kpis = case.get_kpis()[1]
    # (the summer band would count about 3 K x 24 h; the year's counts a few minutes' dips)
    assert kpis["tdis_tot"] < 1.0 and kpis["ener_tot"] > 0.0
