"""The compiled closed loop of the classical controllers against the Python loop it replaces."""

from __future__ import annotations

import numpy as np
import pytest

from hvaclab import Scenario, design
from hvaclab.sim.closed_loop import ClosedLoop
from hvaclab.sim.compiled import encode, usable
from hvaclab.weather import load_weather

CLASSICAL = ("on-off", "pi-hysteresis", "pi-variable-setpoint", "pi-variable-setpoint-gradient")


def _run(cid, scenario, compiled):
    plant = scenario.plant()
    controller, _ = design.build(cid, plant, **scenario.build_context())
    loop = ClosedLoop(plant, controller, scenario.provider(), compiled=compiled)
    assert (usable(loop) is not None) == compiled
    return loop.run(), loop


def _assert_same(cid, scenario):
    python, _ = _run(cid, scenario, False)
    fast, loop = _run(cid, scenario, True)
    a, b = python.plant.timeseries, fast.plant.timeseries
    assert list(a.columns) == list(b.columns) and a.shape == b.shape
    np.testing.assert_allclose(b.to_numpy(float), a.to_numpy(float), rtol=1e-9, atol=1e-9)
    la = python.controller_log.drop(columns="solve_time_us")
    lb = fast.controller_log.drop(columns="solve_time_us")
    assert list(la.columns) == list(lb.columns) and la.index.equals(lb.index)
    np.testing.assert_allclose(lb.to_numpy(float), la.to_numpy(float), rtol=1e-9, atol=1e-9)
    # The final state is the Python loop's too: the controller continues as it would have.
    assert fast.plant.final == python.plant.final
    return python, loop


@pytest.mark.parametrize("cid", CLASSICAL)
def test_the_compiled_loop_equals_the_python_loop_over_48_h(cid):
    _assert_same(cid, Scenario())


@pytest.fixture(scope="module")
def tirana_year():
    return load_weather("tirana-year")


@pytest.mark.parametrize("cid", ["on-off", "pi-hysteresis", "pi-variable-setpoint-gradient"])
def test_the_compiled_loop_equals_the_python_loop_through_changeovers(tirana_year, cid):
    # Ten days of late April: the unit heats at night and cools by day, the changeover's
    # deadband and minimum time between them, each mode's controller reset when it comes.
    scenario = Scenario(tirana_year.select("04-20", 240.0), warmup_source=tirana_year,
                        modes=("heat", "cool"))  # fmt: skip
    python, loop = _assert_same(cid, scenario)
    assert python.controller_log["changeovers"].iloc[-1] >= 2
    assert set(python.plant.timeseries["mode"]) == {0.0, 1.0}
    assert loop.controller.changeover.changes == python.controller_log["changeovers"].iloc[-1]


def test_the_compiled_loop_equals_the_python_loop_in_a_heating_week(tirana_year):
    # January, heating only (a schedule of one mode), defrosts included.
    scenario = Scenario(tirana_year.select("01-10", 72.0), warmup_source=tirana_year,
                        modes=("heat",))  # fmt: skip
    python, _ = _assert_same("pi-hysteresis", scenario)
    assert python.plant.timeseries["defrost"].max() == 1.0


def test_what_the_compiled_loop_does_not_run_goes_to_the_python_loop():
    # A model-based controller has no compiled form; nor a controller tracking its waiting
    # mode, or an unknown controller class; those run the Python loop unchanged.
    from hvaclab.control.classical import PI

    class MyPI(PI):
        pass

    assert encode(MyPI(command_min=0.23)) is None
    assert encode(PI(command_min=0.23)) is not None
    plant = Scenario().plant()
    mpc, _ = design.build("mpc", plant)
    assert encode(mpc) is None
