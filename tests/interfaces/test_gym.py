"""The Gymnasium environment hvaclab/ResidentialCooling-v0."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from hvaclab.bench.kpis import kpis  # noqa: E402
from hvaclab.control import ComfortBand  # noqa: E402
from hvaclab.errors import CommandError, ConfigError  # noqa: E402
from hvaclab.interfaces.gym import ENV_ID, ResidentialCoolingEnv  # noqa: E402
from hvaclab.plant.plant import Plant  # noqa: E402
from hvaclab.plant.state import PlantState  # noqa: E402


@pytest.fixture(scope="module")
def env():
    return ResidentialCoolingEnv()


def test_check_env_passes_without_warnings():
    made = gymnasium.make(ENV_ID)  # through the registry, so the checker sees a spec
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any checker warning fails the test
        check_env(made.unwrapped)
    made.close()


def test_registered_on_import_and_makeable_by_module_path():
    assert ENV_ID in gymnasium.registry
    made = gymnasium.make(f"hvaclab.interfaces.gym:{ENV_ID}", control_step=300.0)
    assert made.unwrapped.control_step == 300.0
    made.close()


def test_spaces_and_observation_layout(env):
    assert env.action_space.shape == (1,)
    assert float(env.action_space.low[0]) == 0.0 and float(env.action_space.high[0]) == 1.0
    obs, info = env.reset(options={"temp_in": 26.5})
    # indoor, outdoor, sin and cos of the time of day, 6 hourly forecast points.
    assert obs.shape == (4 + 6,) and obs.dtype == np.float32
    assert obs[0] == pytest.approx(26.5, abs=1e-5)  # float32 rounding
    assert obs[1] == pytest.approx(Plant(weather=env.weather).observe()["temp_out"], abs=1e-5)
    # The bundled weather starts at local midnight: sin 0, cos 1.
    assert obs[2] == pytest.approx(0.0, abs=1e-7) and obs[3] == pytest.approx(1.0, abs=1e-7)
    truth = env.weather.sample(np.arange(1, 7) * 3600.0)["temp_out"]
    np.testing.assert_allclose(obs[4:], truth, atol=1e-5)  # a perfect forecast (float32)
    assert info["time"] == 0.0


def test_seeding_reproduces_and_varies_the_initial_state(env):
    first, _ = env.reset(seed=7)
    again, _ = env.reset(seed=7)
    other, _ = env.reset(seed=8)
    assert np.array_equal(first, again)
    assert first[0] != other[0]
    assert 25.0 <= first[0] <= 28.0  # drawn from temp_in_init = (25, 28)


def _thermostat(temp: float) -> float:
    return 0.8 if temp > 26.5 else 0.0


def test_episode_return_equals_the_kpis_of_the_run():
    # A thermostat policy over the whole 48 h: the rewards must add up to the run's cost by the
    # benchmark's KPI definitions, on a plant driven alone with the same commands.
    band = ComfortBand(24.0, 26.0)
    env = ResidentialCoolingEnv(price=0.3, comfort_weight=2.0, band=band)
    obs, _ = env.reset(options={"temp_in": 27.5})
    total, steps, truncated, commands = 0.0, 0, False, []
    while not truncated:
        commands.append(_thermostat(float(obs[0])))
        action = np.array([commands[-1]], dtype=np.float32)
        obs, reward, terminated, truncated, _ = env.step(action)
        assert terminated is False
        total += reward
        steps += 1
    assert steps == 288  # 48 h of 600 s steps
    plant = Plant(weather=env.weather, initial=PlantState(temp_in=27.5, temp_mass=27.5))
    for u in commands:
        plant.advance(float(np.float32(u)), 600.0)
    ts = plant.result().timeseries
    k = kpis(ts, plant.dt, band)
    assert k.discomfort > 1.0 and k.energy_elec > 5.0  # both terms matter
    # The KPI's trapezoid stops at the last step start; the rewards also cover the last 10 s
    # up to the final state. Add that interval, then the two agree to rounding.

    def outside(temp):
        return max(temp - band.upper, 0.0) + max(band.lower - temp, 0.0)

    last = 0.5 * (outside(ts["temp_in"].iloc[-1]) + outside(plant.observe()["temp_in"]))
    discomfort = k.discomfort + last * plant.dt / 3600.0
    expected = -(0.3 * k.energy_elec + 2.0 * discomfort)
    assert total == pytest.approx(expected, rel=1e-9)  # sums of the same terms, reordered
    assert env.plant_state().temp_in == pytest.approx(plant.state().temp_in, abs=1e-9)
    with pytest.raises(ConfigError, match="episode has ended"):
        env.step(np.array([0.5], dtype=np.float32))


def test_action_semantics_off_minimum_and_clipping(env):
    env.reset(options={"temp_in": 27.0})
    _, _, _, _, info = env.step(np.array([0.1]))  # below 0.115: off
    assert info["command"] == pytest.approx(0.1) and env.plant_state().speed_rps == 0.0
    env.reset(options={"temp_in": 27.0})
    env.step(np.array([0.2]))  # 0.115..0.23: minimum speed (0.23 in command units)
    assert env.plant_state().speed_rps == pytest.approx(30.0, abs=1e-9)  # command 0.23
    _, _, _, _, info = env.step(np.array([1.7]))  # clipped to 1
    assert info["command"] == 1.0
    assert info["energy_elec"] > 0.0 and info["cost"] == pytest.approx(0.25 * info["energy_elec"])
    assert math.isfinite(info["power_elec"])


def test_bad_actions_and_settings_are_rejected(env):
    env.reset(seed=0)
    with pytest.raises(CommandError, match="finite"):
        env.step(np.array([np.nan]))
    with pytest.raises(CommandError, match="one command"):
        env.step(np.array([0.5, 0.5]))
    with pytest.raises(ConfigError, match="control_step"):
        ResidentialCoolingEnv(control_step=15.0)
    with pytest.raises(ConfigError, match="comfort_weight"):
        ResidentialCoolingEnv(comfort_weight=-1.0)
    with pytest.raises(ConfigError, match="unknown reset option"):
        env.reset(options={"temp_mass": 20.0})
    fresh = ResidentialCoolingEnv(temp_in_init=26.0)
    with pytest.raises(ConfigError, match="reset"):
        fresh.step(np.array([0.5]))
