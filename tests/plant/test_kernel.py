"""The compiled plant loop (hvaclab.plant.kernel) against the pure-Python reference loop."""

import numpy as np
import pytest

from hvaclab.errors import ConfigError
from hvaclab.plant import kernel
from hvaclab.plant.plant import Plant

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
