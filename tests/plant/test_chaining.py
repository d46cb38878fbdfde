"""Chaining plants: a plant reset to ``Plant.state()`` of another continues it exactly, so a long
period can be simulated as consecutive windows (the BOPTEST service's year-long tests)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest

from hvaclab.errors import ConfigError
from hvaclab.plant.plant import Plant
from hvaclab.plant.state import PlantState
from hvaclab.weather import tirana_2023_07

WEATHER = tirana_2023_07()  # 48 h, 15-minute stamps, uniform pressure, sun
SPACING = 900.0
#: Boundaries: the compressor ramping up 20 s after a step of its command (22 500 s), and
#: stopped 50 s before the boundary with its restart held by the anti-short-cycle delay
#: (23 400 s).
RAMPING, JUST_STOPPED = 22_500.0, 23_400.0


def _part(i0: int, i1: int):
    return dataclasses.replace(WEATHER, data=WEATHER.data.iloc[i0 : i1 + 1].copy())


def _commands(plant: Plant) -> np.ndarray:
    """Off from 50 s before each half hour to 100 s after it (shorter than the 180 s minimum
    off time), 0.6 for the next 780 s, 1.0 for the rest."""
    t = np.arange(plant.n_steps) * plant.dt
    m = t % 1800.0
    return np.where((m >= 1750.0) | (m < 100.0), 0.0, np.where(m < 880.0, 0.6, 1.0))


def _chained(boundary: float, fast: bool, carry=lambda state: state):
    """Two plants: the weather to one stamp past the boundary, then from the boundary on."""
    whole = Plant(weather=WEATHER, fast=fast)
    u = _commands(whole)
    nb, ib = round(boundary / whole.dt), round(boundary / SPACING)
    first = Plant(weather=_part(0, ib + 1), fast=fast)
    first.run(u[:nb], partial=True)
    second = Plant(weather=_part(ib, len(WEATHER.data) - 1), fast=fast,
                   initial=carry(first.state()))  # fmt: skip
    observed = second.observe()
    tail = second.run(u[nb:])
    series = pd.concat(
        [first.result().timeseries, tail.timeseries.set_axis(tail.timeseries.index + boundary)]
    )
    return whole.run(u), series, tail, observed, first


@pytest.mark.parametrize("fast", [True, False], ids=["compiled", "reference"])
@pytest.mark.parametrize("boundary", [RAMPING, JUST_STOPPED], ids=["ramping", "just-stopped"])
def test_two_chained_windows_equal_one_run(boundary, fast):
    if fast and not Plant().fast:
        pytest.skip("numba not installed")
    whole, series, tail, observed, first = _chained(boundary, fast)
    ts = whole.timeseries
    kb = round(boundary / 10.0)
    speed = ts["speed_rps"].to_numpy()
    if boundary == RAMPING:  # the boundary falls in a ramp, the coils' lags far from rest
        assert speed[kb - 1] > 0.0 and speed[kb] > speed[kb - 1]
    else:  # stopped 50 s before; commanded on 100 s after, held off until 130 s after
        assert np.all(speed[kb - 5 : kb + 13] == 0.0) and speed[kb + 13] > 0.0
        assert ts["command"].to_numpy()[kb + 10] > 0.0
    assert len(series) == len(ts)
    for column in ts.columns:
        np.testing.assert_allclose(
            series[column].to_numpy(), ts[column].to_numpy(), rtol=1e-12, atol=1e-9,
            err_msg=column,
        )  # fmt: skip
    for name, value in whole.final.items():
        assert tail.final[name] == pytest.approx(value, rel=1e-12, abs=1e-9), name
    # The second plant's first observation is the first plant's last.
    last = first.observe()
    for name in ("temp_in", "hum_ratio_in", "power_elec", "speed", "running", "command"):
        assert observed[name] == pytest.approx(last[name], rel=1e-12, abs=1e-12), name


def test_carrying_only_the_house_state_is_not_enough():
    # The test above can fail: without the refrigerant side's state (speed, lags, stop time)
    # the second window starts with the unit off and its coils at rest.
    def house_only(state):
        return PlantState(state.temp_in, state.temp_mass, state.hum_ratio_in)

    whole, series, _, _, _ = _chained(RAMPING, Plant().fast, house_only)
    gap = np.abs(series["power_elec"].to_numpy() - whole.timeseries["power_elec"].to_numpy())
    assert gap.max() > 100.0


def test_the_default_state_is_the_unit_off_with_its_coils_at_rest():
    plant = Plant()
    state = plant.state()
    assert state.speed_rps == 0.0 and state.coil == (0.0, 0.0, 0.0, 0.0)
    assert state.off_time == math.inf and state.starts == 0 and state.command == 0.0
    assert state.power_elec == plant.heat_pump.power_controls
    again = Plant(initial=state).run(0.6).timeseries
    np.testing.assert_array_equal(again.to_numpy(), Plant().run(0.6).timeseries.to_numpy())


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("speed_rps", -1.0),
        ("speed_rps", math.inf),
        ("coil", (0.0, 0.0, 0.0)),
        ("coil", (0.0, math.nan, 0.0, 0.0)),
        ("off_time", -10.0),
        ("off_time", math.nan),
        ("starts", -1),
        ("starts", 1.5),
        ("power_elec", -5.0),
        ("command", 1.5),
    ],
)
def test_bad_state_fields_are_refused(field, value):
    with pytest.raises(ConfigError, match=field):
        PlantState(**{field: value})
