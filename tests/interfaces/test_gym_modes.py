"""The Gym environment in both modes: a signed action heats or cools, the mode observed."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("gymnasium")

from hvaclab.interfaces.gym import ResidentialCoolingEnv
from hvaclab.sim.scenario import Scenario
from hvaclab.weather import load_weather


@pytest.fixture(scope="module")
def april():
    year = load_weather("tirana-year")
    return year.select("04-01", 48.0)


def test_a_negative_action_heats_a_positive_one_cools(april):
    env = ResidentialCoolingEnv(scenario=Scenario(april, warmup_hours=0.0, modes=("heat", "cool")))
    assert env.action_space.low[0] == -1.0 and env.observation_space.shape == (11,)
    obs, _ = env.reset(seed=0, options={"temp_in": 18.0})
    assert obs[-1] == 0.0  # it starts in cooling mode
    temps = [env.step(np.array([-0.8], dtype=np.float32))[4]["temp_in"] for _ in range(6)]
    obs = env.step(np.array([-0.8], dtype=np.float32))[0]
    assert obs[-1] == 1.0 and temps[-1] > temps[0] + 2.0  # heating warms the house
    obs, reward, _, _, info = env.step(np.array([0.5], dtype=np.float32))
    assert obs[-1] == 0.0 and reward < 0.0  # cooling now
    warm = info["temp_in"]
    for _ in range(3):
        info = env.step(np.array([0.5], dtype=np.float32))[4]
    assert info["temp_in"] < warm
    assert env.band.lower == 20.0 and env.band.upper == 27.0  # the year's band


def test_a_heating_only_env_heats_with_its_usual_action(april):
    env = ResidentialCoolingEnv(scenario=Scenario(april, warmup_hours=0.0, modes=("heat",)))
    assert env.action_space.low[0] == 0.0 and env.observation_space.shape == (10,)
    env.reset(seed=0, options={"temp_in": 18.0})
    first = env.step(np.array([1.0], dtype=np.float32))[4]["temp_in"]
    for _ in range(5):
        info = env.step(np.array([1.0], dtype=np.float32))[4]
    assert info["temp_in"] > first + 1.0 and env.plant_state().mode == "heat"
