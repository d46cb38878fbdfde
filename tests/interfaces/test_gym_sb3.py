"""Stable-Baselines3 on the Gym environments: its env checker, its VecEnv adapter."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

pytest.importorskip("gymnasium")
sb3 = pytest.importorskip("stable_baselines3")

from stable_baselines3.common.env_checker import check_env  # noqa: E402
from stable_baselines3.common.vec_env import VecMonitor  # noqa: E402

from hvaclab.errors import ConfigError  # noqa: E402
from hvaclab.interfaces.gym import ResidentialCoolingEnv  # noqa: E402
from hvaclab.interfaces.gym.sb3 import SB3VecEnv, make_sb3  # noqa: E402
from hvaclab.interfaces.gym.vector import ResidentialVectorEnv  # noqa: E402


@pytest.mark.parametrize("kwargs", [{}, {"control_step": 60.0, "randomize": "default"}])
def test_sb3_check_env_passes_without_warnings(kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # Its advice, not a fault: the command is [0, 1] (heating and cooling: [-1, 1]).
        warnings.filterwarnings("ignore", message="We recommend you to use a symmetric")
        check_env(ResidentialCoolingEnv(**kwargs), warn=True)


def test_the_vec_env_adapter_follows_sb3s_convention():
    venv = VecMonitor(make_sb3(4, control_step=600.0, episode_hours=1.0))
    venv.seed(3)
    obs = venv.reset()
    single = ResidentialCoolingEnv(control_step=600.0, episode_hours=1.0)
    assert np.array_equal(obs[2], single.reset(seed=5)[0])  # plant i seeded seed + i
    for _ in range(5):
        obs, rewards, dones, infos = venv.step(np.full((4, 1), 0.5, dtype=np.float32))
        assert not dones.any()
        np.testing.assert_array_equal(obs[2], single.step(np.array([0.5]))[0])
    obs, rewards, dones, infos = venv.step(np.full((4, 1), 0.5, dtype=np.float32))
    assert dones.all() and all(info["TimeLimit.truncated"] for info in infos)
    assert "episode" in infos[0] and infos[0]["episode"]["l"] == 6
    np.testing.assert_array_equal(
        infos[2]["terminal_observation"], single.step(np.array([0.5]))[0]
    )
    assert rewards.dtype == np.float32
    assert not np.array_equal(obs[2], infos[2]["terminal_observation"])  # the next episode's
    with pytest.raises(ConfigError, match="same_step"):
        SB3VecEnv(ResidentialVectorEnv(2))


def test_ppo_learns_a_few_steps_on_the_vector_env():
    from stable_baselines3 import PPO

    venv = make_sb3(8, control_step=600.0, episode_hours=4.0)
    model = PPO("MlpPolicy", venv, n_steps=16, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(256)
    action, _ = model.predict(venv.reset(), deterministic=True)
    assert action.shape == (8, 1)
