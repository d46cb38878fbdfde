"""
One house and unit as a Gymnasium environment (:class:`ResidentialCoolingEnv`).

The definitions (action, observation, reward, episode) are the package's
(:mod:`hvaclab.interfaces.gym`); the arithmetic is :mod:`hvaclab.sim.batched`'s, a batch of
one.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from hvaclab.comfort import ComfortBand
from hvaclab.errors import ConfigError
from hvaclab.interfaces.gym.engine import DEFAULT_PRICE, Batch, BatchState, Settings
from hvaclab.observation import Observation
from hvaclab.plant.state import PlantState
from hvaclab.sim import batched
from hvaclab.sim.scenario import Scenario


class ResidentialCoolingEnv(gymnasium.Env):
    """
    The default house and air conditioner under a weather period, one control step a call.

    Parameters
    ----------
    control_step : float, default 600
        Time the action is held; a multiple of the plant step (10 s). [s]
    forecast_hours : float, default 6
        Outdoor temperature forecast in the observation, this far ahead. [h]
    forecast_step : float, default 3600
        Spacing of the forecast points; a multiple of the plant step. [s]
    price : float, default 0.25
        Electricity price, the weight of the energy term. [€/kWh]
    comfort_weight : float, default 1
        Weight of the discomfort term. [€/(K h)]
    band : ComfortBand, optional
        Comfort definition (default: the scenario's, 24-27 °C cooling); the reward scores it
        on the air temperature, so a band on the operative temperature is refused.
    temp_in_init : float or (float, float), default (25, 28)
        Initial indoor (air and mass) temperature, or the range it is drawn from uniformly
        with the generator seeded by ``reset(seed=...)``. ``reset(options={"temp_in": x})``
        overrides it for one episode. [°C]
    weather, house, heat_pump : optional
        As for :class:`~hvaclab.sim.scenario.Scenario` (defaults: ``tirana-2023-07``, the
        default 120 m2 house and 8 kW-class unit).
    scenario : Scenario, optional
        The scenario instead (its plant, from the start of its warm-up; its band unless
        ``band`` is given); then ``weather``, ``house`` and ``heat_pump`` must be left out.
    episode_hours : float, optional
        Length of an episode (default: the whole weather period). [h]
    start : {"fixed", "random"}, default "fixed"
        Where an episode starts: the period's start, or drawn uniformly on the control-step
        grid among the starts that leave a whole episode. ``reset(options={"start": s})``
        starts one episode ``s`` seconds into the period.
    randomize : dict or "default", optional
        Domain randomisation (:class:`~hvaclab.interfaces.gym.randomization.Randomization`):
        the initial temperature, the band's shift, the forecast error, the unit's time-loop
        constants, a pool of houses.
    render_mode : None
        No rendering is offered.

    Notes
    -----
    A step advances the plant 10 s at a time through the compiled kernel and computes the
    reward and the next observation in the same compiled call; its cost is mostly Python's
    around it (about 0.1 ms, 60 s or 600 s alike).
    """

    metadata = {"render_modes": []}  # noqa: RUF012 - Gymnasium declares it an instance attribute

    def __init__(
        self,
        *,
        control_step: float = 600.0,
        forecast_hours: float = 6.0,
        forecast_step: float = 3600.0,
        price: float = DEFAULT_PRICE,
        comfort_weight: float = 1.0,
        band: ComfortBand | None = None,
        temp_in_init: float | tuple[float, float] = (25.0, 28.0),
        weather=None,
        house=None,
        heat_pump=None,
        scenario: Scenario | None = None,
        episode_hours: float | None = None,
        start: str = "fixed",
        randomize=None,
        render_mode: str | None = None,
    ):
        s = Settings(
            control_step=control_step, forecast_hours=forecast_hours, forecast_step=forecast_step,
            price=price, comfort_weight=comfort_weight, band=band, temp_in_init=temp_in_init,
            weather=weather, house=house, heat_pump=heat_pump, scenario=scenario,
            episode_hours=episode_hours, start=start, randomize=randomize,
            render_mode=render_mode,
        )  # fmt: skip
        self.settings = s
        self.render_mode = None
        self.scenario = s.scenario
        self.modes, self.band = s.modes, s.band
        self.price, self.comfort_weight = s.price, s.comfort_weight
        self.control_step, self.forecast_step = s.control_step, s.forecast_step
        self.forecast_hours, self.n_forecast = s.forecast_hours, s.n_forecast
        self.temp_in_init = s.randomization.temp_in
        self.weather, self.dt = s.weather, s.dt
        self.observation_space = spaces.Box(
            s.obs_low.astype(np.float32), s.obs_high.astype(np.float32), dtype=np.float32
        )
        self.action_space = spaces.Box(s.action_low, 1.0, shape=(1,), dtype=np.float32)
        self.batch = Batch(s, 1)
        self._index = np.zeros(1, dtype=np.int64)
        self._started = False

    # -- the Gymnasium protocol -----------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """
        Start an episode, the unit off.

        Parameters
        ----------
        seed : int, optional
            Seeds the generator of the episode's draws (start, initial temperature, ...).
        options : dict, optional
            ``{"temp_in": float}`` [°C], this episode's initial indoor temperature;
            ``{"start": float}`` [s], its start from the period's.

        Returns
        -------
        observation, info
        """
        super().reset(seed=seed)
        b = self.batch
        b.reset_one(0, self.np_random, options)
        b.observe(self._index)
        self._started = True
        info = self._info()
        info["start"] = float(b.k_start[0]) * self.settings.dt
        return b.obs[0].astype(np.float32), info

    def step(self, action):
        """
        Hold the command ``action`` for ``control_step`` seconds.

        Returns
        -------
        observation, reward, terminated, truncated, info
            ``info``: ``time`` (since the episode's start) [s], ``temp_in`` [°C], ``command``
            [-], ``power_elec`` (mean over the step) [W], ``energy_elec`` [kWh],
            ``discomfort`` [K h], ``cost`` [€].
        """
        b = self.batch
        if not self._started:
            raise ConfigError("call reset() before step()")
        if b.k[0] >= b.k_end[0]:
            raise ConfigError("the episode has ended (its time is over); call reset()")
        b.step(b.actions(action))
        return (
            b.obs[0].astype(np.float32),
            float(b.reward[0]),
            False,
            bool(b.k[0] >= b.k_end[0]),
            self._info(),
        )

    # -- saving and restoring -------------------------------------------------------------

    def get_state(self) -> BatchState:
        """
        The plant's and the episode's state, and the generator's: :meth:`set_state` returns to it.

        For rollouts from a state (model-based RL, tree search): what follows a restore is what
        followed the save, step for step.
        """
        if not self._started:
            raise ConfigError("call reset() before get_state()")
        return self.batch.get_state([self.np_random])

    def set_state(self, state: BatchState) -> None:
        """Return to a state of :meth:`get_state` (of this environment or one made alike)."""
        self.batch.set_state(state, [self.np_random])
        self._started = True

    def plant_state(self) -> PlantState:
        """The plant's state now (a :class:`~hvaclab.plant.state.PlantState`)."""
        return self.batch.plant_state(0)

    def plant_observation(self) -> Observation:
        """What the plant's thermostat measures now, for a controller run beside the agent.

        :meth:`Plant.observe <hvaclab.plant.plant.Plant.observe>`'s observation (``time``
        from the episode's start).
        """
        if not self._started:
            raise ConfigError("call reset() first")
        return self.batch.plant_observation(0)

    @property
    def time(self) -> float:
        """Time since the episode's start [s]."""
        b = self.batch
        return float(b.k[0] - b.k_start[0]) * self.settings.dt

    # -- helpers --------------------------------------------------------------------------

    def _info(self) -> dict[str, Any]:
        b = self.batch
        row = b.info[0]
        energy = float(row[batched.I_ENERGY])
        power = float(row[batched.I_POWER])
        if b.k[0] == b.k_start[0]:  # at a reset: the standby the plant's observation shows
            power = float(b.unit[0, batched.U_CONTROLS])
        return {
            "time": self.time,
            "temp_in": float(b.state[0, 0]),
            "command": float(row[batched.I_COMMAND]),
            "power_elec": power,
            "energy_elec": energy,
            "discomfort": float(row[batched.I_DISCOMFORT]),
            "cost": float(b.weights[0, 0]) * energy,
        }
