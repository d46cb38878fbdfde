"""
N plants as one Gymnasium vector environment (:class:`ResidentialVectorEnv`), and the year.

All plants advance in one compiled call (:func:`hvaclab.sim.batched.step_batch`), each with its
own episode: start, initial state, comfort band, forecast error, house of the pool, unit
constants (:mod:`~hvaclab.interfaces.gym.randomization`). Plant ``i`` reset with seed
``seed + i`` follows the single environment reset with that seed, to the last bit (the same
compiled arithmetic), as :class:`gymnasium.vector.SyncVectorEnv` seeds its copies.

Autoreset (``metadata["autoreset_mode"]``): Gymnasium's default, ``NEXT_STEP`` (the step after
an episode's last returns the next episode's first observation, reward 0, and ignores that
plant's action), or ``SAME_STEP`` (the ended episode's last observation in
``info["final_obs"]``, the next episode's first in the observation; Stable-Baselines3's
convention) or ``DISABLED`` (``reset(options={"reset_mask": ...})`` restarts plants).
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode

from hvaclab.errors import ConfigError
from hvaclab.interfaces.gym.engine import Batch, BatchState, Settings
from hvaclab.interfaces.gym.single import ResidentialCoolingEnv
from hvaclab.sim import batched
from hvaclab.sim.scenario import Scenario
from hvaclab.weather import load_weather

#: Most plants in one vector environment. [-]
NUM_ENVS_MAX = 65536
_MODES = {mode.name.lower(): mode for mode in AutoresetMode}
_MODES.update({mode.value: mode for mode in AutoresetMode})


class ResidentialVectorEnv(gymnasium.vector.VectorEnv):
    """
    ``num_envs`` plants of :class:`~hvaclab.interfaces.gym.single.ResidentialCoolingEnv`.

    Parameters
    ----------
    num_envs : int
        Plants. [-]
    autoreset_mode : {"next_step", "same_step", "disabled"}, default "next_step"
        Gymnasium's autoreset modes (:class:`gymnasium.vector.AutoresetMode`).
    **kwargs
        :class:`~hvaclab.interfaces.gym.single.ResidentialCoolingEnv`'s arguments, shared by
        the plants; ``randomize`` draws each plant's episode.

    Notes
    -----
    ``info`` holds one array per key of the single environment's info, with Gymnasium's
    ``_key`` masks.
    """

    def __init__(
        self,
        num_envs: int = 1,
        *,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        **kwargs: Any,
    ):
        if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer):
            raise ConfigError(f"num_envs = {num_envs!r} must be a positive int")
        if not 1 <= num_envs <= NUM_ENVS_MAX:
            raise ConfigError(f"num_envs = {num_envs} must be in 1..{NUM_ENVS_MAX}")
        mode = (
            _MODES.get(autoreset_mode, autoreset_mode)
            if isinstance(autoreset_mode, str)
            else autoreset_mode
        )
        if not isinstance(mode, AutoresetMode):
            raise ConfigError(
                f"autoreset_mode = {autoreset_mode!r} must be one of "
                f"{', '.join(m.name.lower() for m in AutoresetMode)}"
            )
        kwargs.pop("max_episode_steps", None)  # make_vec passes the spec's (None: ours)
        s = Settings(**kwargs)
        self.settings = s
        self.num_envs = int(num_envs)
        self.metadata = {"render_modes": [], "autoreset_mode": mode}
        self.render_mode = None
        self.single_observation_space = spaces.Box(
            s.obs_low.astype(np.float32), s.obs_high.astype(np.float32), dtype=np.float32
        )
        self.single_action_space = spaces.Box(s.action_low, 1.0, shape=(1,), dtype=np.float32)
        self.observation_space = gymnasium.vector.utils.batch_space(
            self.single_observation_space, self.num_envs
        )
        self.action_space = gymnasium.vector.utils.batch_space(
            self.single_action_space, self.num_envs
        )
        self.batch = Batch(s, self.num_envs)
        self._rngs: list[Any] = [None] * self.num_envs
        self._ended = np.zeros(self.num_envs, dtype=np.bool_)
        self._started = False
        self._all = np.arange(self.num_envs, dtype=np.int64)

    # -- the Gymnasium protocol -----------------------------------------------------------

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict | None = None):
        """
        Start episodes: all plants, or those of ``options["reset_mask"]``.

        Parameters
        ----------
        seed : int or list, optional
            Plant ``i`` is seeded with ``seed + i`` (or the list's ``i``-th seed).
        options : dict, optional
            ``temp_in`` [°C] and ``start`` [s] as for the single environment (for every plant
            reset), ``reset_mask`` (bool array: the plants to reset).

        Returns
        -------
        observations, infos
        """
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if mask is None:
            index = self._all
        else:
            mask = np.asarray(mask)
            if mask.shape != (self.num_envs,) or mask.dtype != np.bool_:
                raise ConfigError(f"reset_mask must be a bool array of {self.num_envs} values")
            index = np.flatnonzero(mask)
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, int | np.integer):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ConfigError(f"got {len(seeds)} seeds for {self.num_envs} environments")
        for i in index:
            if seeds[i] is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(seeds[i])
            self.batch.reset_one(int(i), self._rngs[i], options)
        self.batch.observe(index)
        self._ended[index] = False
        self._started = True
        return self.batch.obs.astype(np.float32), self._infos(index)

    def step(self, actions):
        """
        Advance every plant one control step (autoreset as ``metadata["autoreset_mode"]``).

        Returns
        -------
        observations, rewards, terminations, truncations, infos
        """
        if not self._started:
            raise ConfigError("call reset() before step()")
        b = self.batch
        commands = b.actions(actions)
        mode = self.metadata["autoreset_mode"]
        restart = np.flatnonzero(self._ended) if mode == AutoresetMode.NEXT_STEP else self._all[:0]
        if mode == AutoresetMode.DISABLED and self._ended.any():
            raise ConfigError("an episode has ended; reset it (options={'reset_mask': ...})")
        b.active[:] = True
        b.active[restart] = False
        b.step(commands)
        truncated = b.k >= b.k_end
        truncated[restart] = False
        for i in restart:
            b.reset_one(int(i), self._rngs[i])
        if restart.size:
            b.observe(restart)
            b.reward[restart] = 0.0
        infos = self._infos(self._all)
        obs = b.obs.astype(np.float32)
        rewards = b.reward.copy()
        rewards[restart] = 0.0
        if mode == AutoresetMode.SAME_STEP and truncated.any():
            # As SyncVectorEnv: the ended episodes' last observation and info in final_obs and
            # final_info, the next episodes' first in the observation and the info.
            ended = np.flatnonzero(truncated)
            final = np.full(self.num_envs, None, dtype=object)
            for i in ended:
                final[i] = obs[i].copy()
                b.reset_one(int(i), self._rngs[i])
            b.observe(ended)
            obs[ended] = b.obs[ended].astype(np.float32)
            final_info = {k: v for k, v in infos.items() if not k.startswith("_")}
            final_info.update({f"_{k}": truncated.copy() for k in list(final_info)})
            infos = self._infos(self._all)
            infos.update({"final_obs": final, "_final_obs": truncated.copy(),
                          "final_info": final_info, "_final_info": truncated.copy()})  # fmt: skip
        if mode != AutoresetMode.SAME_STEP:
            self._ended = truncated.copy()
        return obs, rewards, np.zeros(self.num_envs, dtype=np.bool_), truncated, infos

    # -- saving and restoring -------------------------------------------------------------

    def get_state(self) -> BatchState:
        """All plants' and episodes' state and the generators' (:meth:`set_state`)."""
        if not self._started:
            raise ConfigError("call reset() before get_state()")
        return self.batch.get_state(self._rngs, {"ended": self._ended.copy()})

    def set_state(self, state: BatchState) -> None:
        """Return to a state of :meth:`get_state` (of this environment or one made alike)."""
        self.batch.set_state(state, self._rngs)
        self._ended[...] = state.extra["ended"]
        self._started = True

    # -- helpers --------------------------------------------------------------------------

    def _infos(self, index: np.ndarray) -> dict[str, Any]:
        b = self.batch
        s = self.settings
        n = self.num_envs
        mask = np.zeros(n, dtype=np.bool_)
        mask[index] = True
        power = b.info[:, batched.I_POWER].copy()
        fresh = b.k == b.k_start
        power[fresh] = b.unit[fresh, batched.U_CONTROLS]
        energy = b.info[:, batched.I_ENERGY].copy()
        values = {
            "time": (b.k - b.k_start) * s.dt,
            "temp_in": b.state[:, 0].copy(),
            "command": b.info[:, batched.I_COMMAND].copy(),
            "power_elec": power,
            "energy_elec": energy,
            "discomfort": b.info[:, batched.I_DISCOMFORT].copy(),
            "cost": b.weights[:, 0] * energy,
        }
        infos: dict[str, Any] = {}
        for key, value in values.items():
            infos[key] = value
            infos[f"_{key}"] = mask
        return infos


def _year_kwargs(kwargs: dict[str, Any]) -> dict[str, Any]:
    """The year-round environment's defaults under the caller's arguments."""
    out = dict(kwargs)
    if "scenario" not in out:
        weather = out.pop("weather", None) or load_weather("tirana-year")
        parts = {k: out.pop(k) for k in ("house", "heat_pump") if out.get(k) is not None}
        out.pop("house", None), out.pop("heat_pump", None)
        out["scenario"] = Scenario(weather, warmup_hours=0.0, modes=("heat", "cool"), **parts)
    out.setdefault("episode_hours", 168.0)
    out.setdefault("start", "random")
    out.setdefault("temp_in_init", (16.0, 28.0))
    return out


def year_env(**kwargs: Any) -> ResidentialCoolingEnv:
    """
    ``hvaclab/ResidentialHeatPump-v0``: the reversible unit over a year, heating and cooling.

    The synthetic Tirana year (or ``weather``), week-long episodes (``episode_hours=168``)
    starting anywhere in it (``start="random"``), an initial temperature drawn in 16-28 °C,
    the year's band; a signed action. Other arguments as
    :class:`~hvaclab.interfaces.gym.single.ResidentialCoolingEnv`'s.
    """
    return ResidentialCoolingEnv(**_year_kwargs(kwargs))


def year_vector_env(num_envs: int = 1, **kwargs: Any) -> ResidentialVectorEnv:
    """The vector environment of :func:`year_env` (``gymnasium.make_vec``'s entry point)."""
    return ResidentialVectorEnv(num_envs, **_year_kwargs(kwargs))
