"""
The vector environment as a Stable-Baselines3 ``VecEnv`` (needs ``hvaclab[rl]``).

Stable-Baselines3 drives vectorised environments through its own :class:`VecEnv` protocol
(``reset`` returns the observations only; ``step_wait`` returns ``dones`` and one info dict per
environment, an ended episode's last observation in ``info["terminal_observation"]`` and the
next episode's first in the observation). :class:`SB3VecEnv` adapts a
:class:`~hvaclab.interfaces.gym.vector.ResidentialVectorEnv` made with
``autoreset_mode="same_step"``, which is that convention::

    from stable_baselines3 import PPO
    from hvaclab.interfaces.gym.sb3 import SB3VecEnv, make_sb3

    venv = make_sb3(64, control_step=600.0)          # 64 plants in one compiled call
    model = PPO("MlpPolicy", venv).learn(100_000)
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from hvaclab.errors import ConfigError

try:
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv
except ImportError:  # pragma: no cover - exercised only without the extra
    raise ConfigError(
        "hvaclab.interfaces.gym.sb3 needs stable-baselines3, which is not installed; "
        "install hvaclab[rl] (pip install 'hvaclab[rl]')"
    ) from None

from gymnasium.vector import AutoresetMode

from hvaclab.interfaces.gym.vector import ResidentialVectorEnv


class SB3VecEnv(VecEnv):
    """
    A :class:`ResidentialVectorEnv` (same-step autoreset) as a Stable-Baselines3 ``VecEnv``.

    Parameters
    ----------
    env : ResidentialVectorEnv
        Made with ``autoreset_mode="same_step"``.
    """

    def __init__(self, env: ResidentialVectorEnv):
        if not isinstance(env, ResidentialVectorEnv):
            raise ConfigError(f"SB3VecEnv needs a ResidentialVectorEnv, got {type(env).__name__}")
        if env.metadata["autoreset_mode"] != AutoresetMode.SAME_STEP:
            raise ConfigError("SB3VecEnv needs a vector env made with autoreset_mode='same_step'")
        self.env = env
        super().__init__(env.num_envs, env.single_observation_space, env.single_action_space)
        self._actions: np.ndarray | None = None

    def reset(self):
        """Reset every plant (with the seeds of :meth:`seed`, if given); the observations."""
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        options = self._options[0] if self._options and self._options[0] else None
        obs, _ = self.env.reset(seed=seeds, options=options)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        """Keep the actions for :meth:`step_wait`."""
        self._actions = actions

    def step_wait(self):
        """Advance every plant; the observations, rewards, dones and infos."""
        if self._actions is None:
            raise ConfigError("step_async() before step_wait()")
        obs, rewards, terminated, truncated, infos = self.env.step(self._actions)
        self._actions = None
        dones = terminated | truncated
        out: list[dict[str, Any]] = []
        final = infos.get("final_obs")
        for i in range(self.num_envs):
            info: dict[str, Any] = {
                "TimeLimit.truncated": bool(truncated[i] and not terminated[i])
            }
            if dones[i] and final is not None:
                info["terminal_observation"] = final[i]
            out.append(info)
        return obs, rewards.astype(np.float32), dones, out

    def close(self) -> None:
        """Close the vector environment."""
        self.env.close()

    def _count(self, indices) -> int:
        return len(list(self._get_indices(indices)))

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        """The vector environment's attribute, once per index (the plants share it)."""
        return [getattr(self.env, attr_name)] * self._count(indices)

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        """Set an attribute of the vector environment (shared by the plants)."""
        setattr(self.env, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs):
        """Call a method of the vector environment, once."""
        result = getattr(self.env, method_name)(*method_args, **method_kwargs)
        return [result] * self._count(indices)

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        """No plant is wrapped by a Gymnasium wrapper."""
        return [False] * self._count(indices)

    def get_images(self) -> Sequence[np.ndarray | None]:
        """No rendering is offered."""
        return [None] * self.num_envs


def make_sb3(num_envs: int, **kwargs: Any) -> SB3VecEnv:
    """
    ``num_envs`` plants as a Stable-Baselines3 ``VecEnv``.

    Parameters
    ----------
    num_envs : int
        Plants. [-]
    **kwargs
        :class:`~hvaclab.interfaces.gym.vector.ResidentialVectorEnv`'s arguments.
    """
    return SB3VecEnv(ResidentialVectorEnv(num_envs, autoreset_mode="same_step", **kwargs))
