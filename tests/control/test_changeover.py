"""Controllers in both modes: the changeover's deadband and minimum time, the mirrored classical
controllers, and the wrapper that holds one controller per mode."""

from __future__ import annotations

import numpy as np
import pytest

from hvaclab.comfort import HEATING_DEFINITIONS, ComfortBand, SeasonalComfort, default_band
from hvaclab.control import make
from hvaclab.control.base import controller_mode
from hvaclab.control.changeover import (
    Changeover,
    ChangeoverSettings,
    ScheduleChangeover,
    check_modes,
)
from hvaclab.control.checks import check_controller
from hvaclab.control.classical import GradientShutdown, OnOff
from hvaclab.control.yearround import YearRound
from hvaclab.errors import ConfigError
from hvaclab.observation import Observation
from hvaclab.weather.forecast import Forecast

HEATING = HEATING_DEFINITIONS["study"]  # 20-25 °C on air
COOLING = default_band()  # 24-27 °C on air


def _obs(time: float, temp_in: float, *, temp_out: float = 10.0, mode: str = "cool",
         command: float = 0.0) -> Observation:  # fmt: skip
    return Observation(time, temp_in, 0.008, temp_out, 100.0, command, command > 0, command, mode)


def _forecast(temp_out: float, slope: float = 0.0, n: int = 8) -> Forecast:
    values = temp_out + slope * np.arange(n)
    return Forecast(0.0, 600.0, values, np.zeros(n))


def test_the_changeover_holds_its_mode_inside_the_deadband_and_for_its_minimum_time():
    rule = Changeover(HEATING, COOLING, ChangeoverSettings(deadband=2.0, min_hours=1.0))
    # The middle of 20 (heating's lower) and 27 (cooling's upper) is 23.5 °C: heating below
    # 22.5, cooling above 24.5.
    assert (rule.middle, rule.heat_below, rule.cool_above) == (23.5, 22.5, 24.5)
    assert rule.update(_obs(0.0, 25.0)) == "cool"  # the first call picks without waiting
    modes = []
    # The house drifts down 0.02 K a minute from 25 °C to 22.3 °C (past 22.5 °C after more than
    # an hour), then up 0.2 K a minute to 26 °C (past 24.5 °C within minutes), and stays.
    temps = np.concatenate(
        [np.arange(25.0, 22.3, -0.02), np.arange(22.3, 26.0, 0.2), np.full(60, 26.0)]
    )
    for k, temp in enumerate(temps, start=1):
        modes.append(rule.update(_obs(60.0 * k, float(temp))))
    modes = np.array(modes)
    changes = np.flatnonzero(modes[1:] != modes[:-1]) + 1
    assert rule.changes == len(changes) == 2
    first, second = changes
    # No change inside the deadband: to heating only once below 22.5 °C ...
    assert modes[first] == "heat" and temps[first] < 22.5 and temps[first - 1] >= 22.5
    # ... and back to cooling above 24.5 °C, but not before an hour has passed since.
    assert modes[second] == "cool" and temps[second] > 24.5
    assert 60.0 * (second - first) >= 3600.0
    # The minimum time, not the temperature, held the heating: it was above 24.5 °C sooner.
    assert np.sum(temps[first:second] > 24.5) > 30
    assert 60.0 * (second - first) == pytest.approx(3600.0, abs=60.0)


def test_the_changeover_with_no_minimum_time_follows_the_deadband_alone():
    rule = Changeover(HEATING, COOLING, ChangeoverSettings(deadband=1.0, min_hours=0.0))
    seen = [rule.update(_obs(60.0 * k, t)) for k, t in enumerate([24.0, 23.1, 22.9, 23.9, 24.1])]
    assert seen == ["cool", "cool", "heat", "heat", "cool"]
    rule.reset()
    assert rule.mode is None and rule.changes == 0
    assert rule.update(_obs(0.0, 22.0)) == "heat"


@pytest.mark.parametrize("deadband", [0.0, -1.0, float("nan"), True, "2"])
def test_a_deadband_of_zero_or_less_is_an_error(deadband):
    with pytest.raises(ConfigError, match="deadband"):
        ChangeoverSettings(deadband=deadband)


def test_bad_changeover_settings_and_schedules_are_errors():
    with pytest.raises(ConfigError, match="min_hours"):
        ChangeoverSettings(min_hours=-1.0)
    with pytest.raises(ConfigError, match="narrower"):
        Changeover(HEATING, COOLING, ChangeoverSettings(deadband=7.0))
    for schedule in ([], [(10.0, "heat")], [(0.0, "heat"), (0.0, "cool")], [(0.0, "dry")]):
        with pytest.raises(ConfigError, match="schedule"):
            ScheduleChangeover(schedule)
    for modes in ("", "dry", "heat,heat", ["cool", "fan"]):
        with pytest.raises(ConfigError, match="expected cool, heat"):
            check_modes(modes)
    assert check_modes("cool,heat") == check_modes(["heat", "cool"]) == ("heat", "cool")


def test_a_schedule_changes_at_its_times():
    rule = ScheduleChangeover([(0.0, "heat"), (3600.0, "cool")])
    assert [rule.update(_obs(t, 22.0)) for t in (0.0, 1800.0, 3600.0, 7200.0)] == [
        "heat", "heat", "cool", "cool",
    ]  # fmt: skip
    assert rule.changes == 1


def test_a_heating_band_above_the_cooling_band_is_an_error():
    with pytest.raises(ConfigError, match="lies above the cooling band"):
        SeasonalComfort(ComfortBand(25.0, 28.0), ComfortBand(23.0, 26.0))
    with pytest.raises(ConfigError, match="same"):
        SeasonalComfort(ComfortBand(20.0, 25.0, "operative"), ComfortBand(23.0, 26.0))
    year = SeasonalComfort(HEATING, COOLING).year
    assert (year.lower, year.upper, year.basis) == (20.0, 27.0, "air")


def test_on_off_and_the_pi_heat_as_the_mirror_of_their_cooling():
    on_off = make("on-off", band=HEATING, mode="heat")
    assert on_off.setpoint == 21.0 and controller_mode(on_off) == "heat"  # 20 + 1 K
    fc = _forecast(5.0)
    # Full speed below 20 °C, off above 22 °C, unchanged in between.
    assert [on_off.step(_obs(0.0, t), fc) for t in (21.0, 19.9, 21.5, 22.1, 21.0)] == [
        0.0, 1.0, 1.0, 0.0, 0.0,
    ]  # fmt: skip
    pi = make("pi-hysteresis", band=HEATING, command_min=0.23, mode="heat")
    assert pi.setpoint == 21.0 and controller_mode(pi) == "heat"
    assert 0.23 <= pi.step(_obs(0.0, 19.5), fc) < 0.3  # on, bumpless from the minimum
    assert pi.step(_obs(60.0, 19.0), fc) > 0.23  # colder: more heat
    assert pi.step(_obs(120.0, 22.5), fc) == 0.0  # above 22 °C: off
    variable = make("pi-variable-setpoint", band=HEATING, command_min=0.23, mode="heat")
    # Heating, the set-point is the outdoor temperature plus 5 K, clipped to the band.
    assert variable.current_setpoint(_obs(0.0, 21.0, temp_out=17.5)) == 22.5
    assert variable.current_setpoint(_obs(0.0, 21.0, temp_out=5.0)) == 20.0
    assert controller_mode(make("pi-hysteresis", command_min=0.23)) == "cool"
    with pytest.raises(ConfigError, match="'cool' or 'heat'"):
        make("on-off", mode="dry")


def test_the_gradient_rule_mirrored_stops_heating_when_the_outdoors_warms_up():
    rule = make("pi-variable-setpoint-gradient", band=HEATING, command_min=0.23, mode="heat")
    assert isinstance(rule, GradientShutdown) and controller_mode(rule) == "heat"
    cold = _obs(0.0, 18.0)
    assert rule.step(cold, _forecast(19.5, slope=0.5)) == 0.0  # rising, within 1 K of 20 °C
    assert rule.info()["shutdown"] == 1.0
    assert rule.step(cold, _forecast(19.5, slope=-0.5)) > 0.0  # falling: it heats
    assert rule.step(cold, _forecast(10.0, slope=0.5)) > 0.0  # rising but far below the band


def test_a_year_round_controller_runs_the_mode_the_changeover_picks():
    cooling = make("pi-hysteresis", band=COOLING, command_min=0.23)
    heating = make("pi-hysteresis", band=HEATING, command_min=0.23, mode="heat")
    both = YearRound({"heat": heating, "cool": cooling},
                     Changeover(HEATING, COOLING, ChangeoverSettings(min_hours=0.0)))  # fmt: skip
    assert both.id == "pi-hysteresis" and both.command_min == 0.23
    fc = _forecast(10.0)
    assert both.step(_obs(0.0, 28.0), fc) > 0.0 and both.mode() == "cool"
    assert both.info()["heating"] == 0.0
    assert both.step(_obs(60.0, 19.0), fc) > 0.0 and both.mode() == "heat"
    assert both.info()["heating"] == 1.0 and both.info()["changeovers"] == 1.0
    # In the deadband the mode holds; the heating PI, above 22 °C, switches off.
    assert both.step(_obs(120.0, 23.5, mode="heat", command=0.3), fc) == 0.0
    assert controller_mode(both) == "heat"
    check_controller(both)
    with pytest.raises(ConfigError, match="different periods"):
        YearRound({"heat": make("on-off", mode="heat", sample_time=120.0), "cool": cooling},
                  ScheduleChangeover([(0.0, "cool")]))  # fmt: skip
    with pytest.raises(ConfigError, match="asks for"):
        lone = YearRound({"cool": cooling}, ScheduleChangeover([(0.0, "heat")]))
        lone.step(_obs(0.0, 22.0), fc)


class _Counting(OnOff):
    """On-Off that counts its steps and resets."""

    def reset(self, *, seed=None):
        super().reset(seed=seed)
        self.resets = getattr(self, "resets", 0) + 1
        self.steps = 0

    def step(self, observation, forecast):
        self.steps += 1
        return super().step(observation, forecast)


@pytest.mark.parametrize("track", [True, False])
def test_a_waiting_controller_is_stepped_or_started_afresh(track):
    heat, cool = _Counting(band=HEATING, mode="heat"), _Counting(band=COOLING)
    rule = Changeover(HEATING, COOLING, ChangeoverSettings(min_hours=0.0))
    both = YearRound({"heat": heat, "cool": cool}, rule, track_inactive=track)
    fc = _forecast(10.0)
    for k, temp in enumerate([28.0, 26.0, 25.0]):  # cooling
        both.step(_obs(60.0 * k, temp), fc)
    assert cool.steps == 3 and heat.steps == (3 if track else 0)
    resets = heat.resets
    both.step(_obs(240.0, 19.0), fc)  # heating now
    assert both.mode() == "heat" and heat.steps == (4 if track else 1)
    assert heat.resets == resets + (0 if track else 1)
