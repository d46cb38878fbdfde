"""The home in a run that heats: the grid-aware controllers read it through the year-round
wrapper, the day-ahead LP's PI heats, and the winter data files load and cover their months."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hvaclab import Scenario
from hvaclab.bench.case import run_case
from hvaclab.comfort import ComfortBand
from hvaclab.control import make
from hvaclab.control.changeover import ScheduleChangeover
from hvaclab.control.dayahead import DayAheadLP
from hvaclab.control.yearround import YearRound
from hvaclab.home import parse_tariff
from hvaclab.home.home import Home
from hvaclab.home.series import read_series_csv
from hvaclab.observation import Observation
from hvaclab.sim import Forecast
from hvaclab.weather import load_weather

EXAMPLES = Path(__file__).resolve().parents[2] / "docs" / "examples" / "home"
HEATING = ComfortBand(20.0, 25.0)


def _obs(temp_in: float) -> Observation:
    return Observation(0.0, temp_in, 0.005, 0.0, 0.0, 0.0, False, 0.0, "heat")


def test_the_day_ahead_lp_heats_and_clamps_its_setpoint_inside_the_heating_band(
    default_economic_models,
):
    # Its tracking PI heats, and a planned temperature becomes a set-point between the PI's
    # normal one (the lower limit plus the hysteresis) and the upper limit less it; cooling,
    # the mirror image. Before the fix the PI cooled whatever the mode: heating the house
    # when it was warm.
    heat = DayAheadLP(default_economic_models, band=HEATING, mode="heat")
    h = heat.inner.hysteresis
    assert heat.inner.action == "heat" and heat._normal == HEATING.lower + h
    assert heat._setpoint(30.0) == HEATING.upper - h
    assert heat._setpoint(10.0) == heat._normal
    assert heat._setpoint(22.0) == 22.0
    cool = DayAheadLP(default_economic_models)
    assert cool._setpoint(30.0) == cool._normal == cool.band.upper - h
    assert cool._setpoint(10.0) == cool.band.lower + h
    plain = Forecast(time=0.0, step=60.0, temp_out=np.zeros(3), ghi=np.zeros(3))
    assert heat.inner.step(_obs(18.0), plain) > 0.0  # a cold room: it heats
    heat.reset()
    assert heat.inner.step(_obs(24.5), plain) == 0.0  # a warm one: it does not


def test_the_year_round_wrapper_passes_the_home_on_and_forwards_the_battery():
    class Dispatching:
        id, sample_time, horizon, reads_home = "stub", 60.0, 5, True

        def reset(self, *, seed=None):
            pass

        def step(self, observation, forecast):
            return 0.0

        def battery_setpoint(self):
            return -1200.0

        def info(self):
            return {}

    schedule = ScheduleChangeover([(0.0, "heat")])
    wrapped = YearRound({"heat": Dispatching()}, schedule)
    assert wrapped.reads_home and wrapped.horizon == 5
    assert wrapped.battery_setpoint() == -1200.0
    pi = make("pi-hysteresis", command_min=0.23, band=HEATING, mode="heat")
    alone = YearRound({"heat": pi}, ScheduleChangeover([(0.0, "heat")]))
    assert not alone.reads_home and alone.battery_setpoint() is None


@pytest.fixture(scope="module")
def winter_day_home():
    """20 January (a Friday) of the Tirana year, heating, under Ontario's ULO plan."""
    year = load_weather("tirana-year")
    home = Home(tariff=parse_tariff("ontario-ulo"))
    return Scenario(year.select("01-20", 24.0), warmup_source=year, modes=("heat",), home=home)


def test_the_rule_pre_heats_before_the_peak_in_a_run_that_heats(winter_day_home):
    # Through the year-round wrapper the rule now sees the prices: it raises its set-point in
    # the 3 h before the 16-21 h weekday peak, and so differs from the PI it is built on.
    rule = run_case(winter_day_home, "tou-precool")
    pi = run_case(winter_day_home, "pi-hysteresis")
    log = rule.test_run.controller_log
    hours = log.index.to_numpy() / 3600.0
    preheating = log["precool"].to_numpy() == 1.0
    assert preheating.any() and np.all((hours[preheating] >= 13.0) & (hours[preheating] < 16.0))
    assert rule.kpis.energy_elec != pi.kpis.energy_elec
    assert rule.home_kpis.cost < pi.home_kpis.cost


def test_the_winter_price_and_co2_files_cover_january_to_march():
    prices = read_series_csv(EXAMPLES / "belpex_2019_winter.csv", ("price",))["price"]
    co2 = read_series_csv(EXAMPLES / "pjm_2022_q1_co2.csv", ("co2",))["co2"]
    assert prices.values.size == 89 * 24 and co2.values.size == 90 * 24
    assert prices.values[0] == pytest.approx(0.051)  # BOPTEST's 51.00 EUR/MWh, 1 Jan 00:00
    assert 0.25 < co2.values.min() and co2.values.max() < 0.5  # PJM's mix [kg/kWh]
    tariff = parse_tariff(str(EXAMPLES / "belpex-2019-winter.toml"))
    # A Chicago February stands in for the same weeks of 2019, weekdays kept.
    times = pd.date_range("2023-02-08", periods=28 * 24, freq="h", tz="-06:00")
    sample = tariff.sample(times)
    assert np.all(sample.price_import > 0.15) and np.all(np.isfinite(co2.at(times)))
