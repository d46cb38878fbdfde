"""The compiled plant loop (hvaclab.plant.kernel) against the pure-Python reference loop."""

import numpy as np
import pytest

from hvaclab.errors import ConfigError
from hvaclab.plant import kernel
from hvaclab.plant.plant import Plant
from hvaclab.plant.state import PlantState
from hvaclab.weather import load_weather

pytestmark = pytest.mark.skipif(not kernel.AVAILABLE, reason="numba is not installed")


@pytest.fixture(scope="module")
def plants():
    return Plant(fast=True), Plant(fast=False)


def _commands(n, case):
    rng = np.random.default_rng(7)
    if case == "constant":
        return np.full(n, 0.6)
    if case == "stepped":  # a new level every hour, across the whole range and off
        levels = rng.choice([0.0, 0.1, 0.23, 0.4, 0.7, 1.0], size=n // 360 + 1)
        return np.repeat(levels, 360)[:n]
    # cycling: 10 min on, 20 min off, with the anti-short-cycle delay and stops mid-ramp
    return np.where((np.arange(n) // 60) % 3 == 0, 0.5 + 0.5 * rng.random(n), 0.0)


@pytest.mark.parametrize("case", ["constant", "stepped", "cycling"])
def test_the_compiled_loop_equals_the_reference_over_48_h(plants, case):
    fast, reference = plants
    assert fast.fast and not reference.fast
    commands = _commands(fast.n_steps, case)
    a, b = fast.run(commands), reference.run(commands)
    assert a.final["compressor_starts"] == b.final["compressor_starts"]
    if case == "cycling":
        assert a.final["compressor_starts"] > 50  # the case does cycle
    # 1e-9: the same operations in the same order; in practice they agree bit for bit.
    np.testing.assert_allclose(
        a.timeseries.to_numpy(), b.timeseries.to_numpy(), rtol=1e-9, atol=1e-9, equal_nan=True
    )
    for key, value in b.final.items():
        assert a.final[key] == pytest.approx(value, rel=1e-9, abs=1e-9)


def _assert_same_runs(a, b):
    assert a.final["compressor_starts"] == b.final["compressor_starts"]
    np.testing.assert_allclose(
        a.timeseries.to_numpy(), b.timeseries.to_numpy(), rtol=1e-9, atol=1e-9, equal_nan=True
    )
    for key, value in b.final.items():
        assert a.final[key] == pytest.approx(value, rel=1e-9, abs=1e-9)


def test_the_new_states_are_active_in_the_cycling_comparison(plants):
    # The cycling case above exercises migration, the coil's water and the fan delay.
    fast = plants[0]
    ts = fast.run(_commands(fast.n_steps, "cycling")).timeseries
    assert ts["migrated"].max() > 0.1 and ts["migrated"].min() < 0.01
    assert ts["coil_water"].max() == pytest.approx(fast.heat_pump.coil_water_max)
    assert (ts["evap_rate"] > 0).any() and (ts["drain_rate"] > 0).any()
    assert ((ts["running"] == 0) & (ts["power_fan_in"] > 0)).any()  # the fan's delay


@pytest.fixture(scope="module")
def winter(shared_weather_dir):
    """48 h of Chicago in January: frost, defrosts; the coil wet and refrigerant migrated."""
    weather = load_weather(shared_weather_dir / "chicago.epw").select("01-10", 48)
    initial = PlantState(
        temp_in=20.0, temp_mass=20.0, mode="heat", coil_water=0.6, migrated=0.1, off_time=120.0
    )
    return [Plant(weather=weather, initial=initial, fast=fast) for fast in (True, False)]


def test_the_compiled_loop_equals_the_reference_heating_with_defrost(winter):
    fast, reference = winter
    n = fast.n_steps
    # 10 min off every 30 min, then a stretch in cooling (the valve moves, the coil wets).
    commands = np.where((np.arange(n) // 60) % 3 == 0, 0.0, 0.8)
    modes = np.where(np.arange(n) < n - 720, "heat", "cool")
    a, b = fast.run(commands, modes=modes), reference.run(commands, modes=modes)
    assert a.final["defrosts"] >= 5
    ts = a.timeseries
    assert (ts["evap_rate"] > 0).any() and ts["migrated"].max() > 0.1
    _assert_same_runs(a, b)
    balance = a.energy_balance()
    for key in ("refrigerant", "house", "frost", "coil_water"):
        assert abs(balance[f"{key}_relative"]) < 1e-12, key


def test_advancing_in_held_steps_equals_the_reference(plants):
    fast, reference = plants
    observations = []
    for plant in (fast, reference):
        plant.reset()
        seen = []
        while not plant.done:
            command = 0.8 if (plant.time // 3600) % 2 == 0 else 0.0
            seen.append(plant.advance(command, 120.0))
        observations.append(seen)
    assert len(observations[0]) == len(observations[1]) > 100
    for got, want in zip(*observations, strict=True):
        assert got.keys() == want.keys()
        for key in want:
            if isinstance(want[key], str):
                assert got[key] == want[key]
            else:
                assert got[key] == pytest.approx(want[key], rel=1e-9, abs=1e-9)


def test_unknown_map_quantities_are_a_config_error(plants):
    with pytest.raises(ConfigError, match="unknown map quantities"):
        plants[0].map.interpolate(60.0, 26.0, 35.0, 0.01, quantities=("temp_evap", "nope"))
