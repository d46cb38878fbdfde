"""A long run taken in parts: the same KPI columns, the same resampled series, the same
controller calls as the whole run held at once; the released steps can no longer be read."""

import numpy as np
import pandas as pd
import pytest

from hvaclab.bench.parts import KPI_COLUMNS, LongRunParts, open_loop_in_parts
from hvaclab.bench.season import resample_result
from hvaclab.design import build
from hvaclab.errors import ConfigError
from hvaclab.plant.plant import Plant
from hvaclab.sim.closed_loop import ClosedLoop
from hvaclab.weather import load_weather

STEP = 300.0  # the resampling step [s]
PART = 7 * 86400.0  # parts of a week; the period is not a whole number of them [s]


@pytest.fixture(scope="module")
def weather():
    """Sixteen spring days of the synthetic year: heating nights, mild afternoons."""
    return load_weather("tirana-year", start="03-25", hours=16 * 24.0 + 5.0)


def _assert_same(whole, parts, result):
    np.testing.assert_array_equal(
        result.timeseries.to_numpy(), whole.timeseries[list(KPI_COLUMNS)].to_numpy()
    )
    assert list(result.timeseries.columns) == list(KPI_COLUMNS)
    assert result.timeseries.index.equals(whole.timeseries.index)
    expected = resample_result(whole, STEP)
    pd.testing.assert_frame_equal(parts.resampled.timeseries, expected.timeseries)
    assert parts.resampled.dt == STEP
    assert parts.resampled.final == whole.final == result.final
    assert result.grid_exits == whole.grid_exits


def test_an_open_loop_in_parts_is_the_whole_run(weather):
    plant = Plant(weather=weather)
    whole = plant.run(0.3)
    parts = LongRunParts(plant.dt, STEP, part_seconds=PART)
    _assert_same(whole, parts, open_loop_in_parts(plant, 0.3, parts))


@pytest.mark.parametrize("compiled", [True, False])
@pytest.mark.parametrize("cid", ["on-off", "pi-hysteresis"])
def test_a_closed_loop_in_parts_is_the_whole_run(weather, cid, compiled):
    plant = Plant(weather=weather)
    controller, _ = build(cid, plant, None)
    whole = ClosedLoop(plant, controller, compiled=compiled).run()
    again, _ = build(cid, plant, None)
    loop = ClosedLoop(plant, again, compiled=compiled)
    parts = LongRunParts(plant.dt, STEP, part_seconds=PART)
    run = loop.run(parts=parts)
    _assert_same(whole.plant, parts, run.plant)
    calls, calls_in_parts = whole.controller_log, run.controller_log
    assert calls.index.equals(calls_in_parts.index)
    same = calls.drop(columns="solve_time_us").to_numpy()
    np.testing.assert_array_equal(same, calls_in_parts.drop(columns="solve_time_us").to_numpy())


def test_parts_are_whole_controller_periods():
    # 7 min calls (42 steps) and 5 min resampling (30 steps): parts of lcm multiples.
    weather = load_weather("tirana-year", start="07-01", hours=30.0)
    plant = Plant(weather=weather)
    controller, _ = build("pi-hysteresis", plant, {"sample_time": 420.0})
    whole = ClosedLoop(plant, controller).run()
    again, _ = build("pi-hysteresis", plant, {"sample_time": 420.0})
    parts = LongRunParts(plant.dt, STEP, part_seconds=3 * 3600.0)
    run = ClosedLoop(plant, again).run(parts=parts)
    _assert_same(whole.plant, parts, run.plant)


def test_released_steps_cannot_be_read(weather):
    plant = Plant(weather=weather)
    plant.advance(0.5, 2 * 86400.0)
    plant.release(8640)
    with pytest.raises(ConfigError, match="not all held"):
        plant.result()
    with pytest.raises(ConfigError, match="outside 8640"):
        plant.trace(0)
    part = plant.result(steps=(8640, plant.k))
    assert part.timeseries.index[0] == 8640 * plant.dt
    with pytest.raises(ConfigError, match="release"):
        plant.release(plant.k + 1)
    plant.reset()  # a new run holds its steps again
    plant.advance(0.5, 3600.0)
    assert len(plant.result().timeseries) == 360


def test_a_run_in_parts_takes_no_override(weather):
    plant = Plant(weather=weather)
    controller, _ = build("on-off", plant, None)
    loop = ClosedLoop(plant, controller)
    with pytest.raises(ConfigError, match="override"):
        loop.run(lambda t: 0.5, parts=LongRunParts(plant.dt, STEP))
