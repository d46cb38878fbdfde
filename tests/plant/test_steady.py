"""Tests of hvaclab.plant.steady: the steady cycle as the time-stepping plant reaches it."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from hvaclab.errors import CommandError
from hvaclab.plant.heat_pump import HeatPumpParams, fan_power
from hvaclab.plant.house import HouseParams
from hvaclab.plant.plant import Plant
from hvaclab.plant.state import PlantState
from hvaclab.plant.steady import steady_state
from hvaclab.weather import Weather

HP = HeatPumpParams()


def _still_weather(temp_out: float, hours: int = 96) -> Weather:
    """Constant outdoor air (dry enough not to condense at ``temp_out``), no sun."""
    n = hours + 1
    frame = pd.DataFrame(
        {
            "temp_out": np.full(n, temp_out),
            "hum_ratio_out": np.full(n, 0.007),
            "ghi": np.zeros(n),
            "dni": np.zeros(n),
            "dhi": np.zeros(n),
            "pressure": np.full(n, 101325.0),
        },
        index=pd.date_range("2023-05-01 00:00", periods=n, freq="h", tz="UTC"),
    )
    return Weather(frame, name="still", latitude=41.33, longitude=19.82, altitude=0.0,
                   source="test")  # fmt: skip


@pytest.mark.parametrize("command", [0.23, 0.6])
def test_steady_state_under_head_pressure_control_matches_a_long_plant_run(command):
    # At 14 °C outdoors the condensing temperature would fall below the unit's 25 °C floor, so
    # the outdoor fan slows (head-pressure control). Internal gains of 40 W/m2 hold the room
    # near 20 °C against the unit's cooling, so the room settles and the run ends in the
    # steady operation steady_state describes.
    temp_out = 14.0
    house = HouseParams(internal_gains=40.0 if command < 0.5 else 50.0)
    plant = Plant(house, HP, _still_weather(temp_out), dt=30.0,
                  initial=PlantState(20.0, 20.0, 0.007))  # fmt: skip
    ts = plant.run(command).timeseries
    last = ts.iloc[-1]
    assert abs(last["temp_in"] - ts["temp_in"].iloc[-120]) < 1e-2  # settled over the last hour
    ss = steady_state(command, last["temp_in"], temp_out, last["hum_ratio_in"], HP, 101325.0)
    assert ss["fan_out_fraction"] < 0.9  # the outdoor fan really is slowed here
    # The fans' power is the plant's: both fans on the air-flow schedule, the outdoor one at
    # its head-pressure fraction (the bug this guards: steady_state ran it at full flow, twice
    # the plant's fan power at minimum speed). 3 %: the map interpolates the fan fraction
    # about 1 % high here, and the fan's power goes with its cube.
    assert ss["power_fans"] == pytest.approx(last["power_fans"], rel=3e-2)
    assert ss["power_fans"] == pytest.approx(
        fan_power(float(last["speed_rps"]), HP, float(ss["fan_out_fraction"])), rel=1e-12
    )
    assert ss["power_fans"] < fan_power(float(last["speed_rps"]), HP)  # less than full flow
    # 1 % of capacity: the map's interpolation error plus a settled lag (as at 35 °C).
    for name in ("power_cool", "power_comp", "power_cond", "power_elec"):
        assert ss[name] == pytest.approx(last[name], rel=1e-2), name
    # The indoor fan's heat to the room, and the net capacity the room receives.
    assert ss["power_fan_in"] == pytest.approx(last["power_fan_in"], rel=1e-9)
    assert ss["power_cool_net"] == pytest.approx(ss["power_cool"] - ss["power_fan_in"])


def test_steady_state_at_the_rating_point_runs_the_outdoor_fan_at_full_schedule():
    hum = 0.0105
    ss = steady_state(1.0, 27.0, 35.0, hum)
    assert ss["fan_out_fraction"] == 1.0
    assert ss["power_fans"] == pytest.approx(HP.power_fan_in + HP.power_fan_out)
    assert ss["power_fan_in"] == pytest.approx(HP.power_fan_in)  # full flow at full speed
    assert ss["power_elec"] == pytest.approx(ss["power_comp"] + ss["power_fans"] + 8.0)


def test_steady_state_of_an_off_command_is_an_error():
    with pytest.raises(CommandError, match="switches the unit off"):
        steady_state(0.0, 27.0, 35.0, 0.0105)
