"""
A trained agent as an hvaclab controller, to run it where controllers run: the benchmark.

:class:`AgentController` builds the environment's observation from what the closed loop hands a
controller (the plant's observation and a perfect forecast at its sample time), calls the
agent's policy and returns its command, so that an agent is scored by
:func:`hvaclab.bench.case.run_case` and the benchmark's KPIs beside the classical controllers
and the MPCs. Its observation is the environment's, value for value (a test runs both).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from hvaclab.control.base import Controller
from hvaclab.errors import ConfigError
from hvaclab.interfaces.gym.engine import Settings
from hvaclab.units import SECONDS_PER_DAY


class AgentController(Controller):
    """
    An agent's policy as a controller, at the environment's control step.

    Parameters
    ----------
    policy : callable
        ``policy(observation) -> action``: the environment's observation (float32 array) to
        its action (a number or a one-value array).
    settings : Settings
        The environment's settings (``env.settings``): control step, forecast, action's kind.
    tod_start : float
        Local time of day at the start of the plant's weather (warm-up included) the
        controller runs on. [s]
    id : str, default "agent"
        The controller's id in the logs.
    """

    def __init__(
        self,
        policy: Callable[[np.ndarray], object],
        settings: Settings,
        tod_start: float,
        id: str = "agent",
    ):
        self.policy = policy
        self.settings = settings
        self.id = id
        self.sample_time = settings.control_step
        stride = settings.forecast_step / settings.control_step
        if settings.n_forecast and abs(stride - round(stride)) > 1e-9:
            raise ConfigError(
                "the agent's forecast_step must be a multiple of its control_step to run as a "
                "controller"
            )
        self._stride = max(1, round(stride))
        self.horizon = max(1, settings.n_forecast * self._stride)
        self.tod_start = float(tod_start)
        self._both = len(settings.modes) == 2
        self._mode: str | None = "heat" if settings.modes == ("heat",) else None
        self._last = 0.0

    def reset(self, *, seed: int | None = None) -> None:
        """No state but the last command."""
        self._last = 0.0
        self._mode = "heat" if self.settings.modes == ("heat",) else None

    def observation(self, obs, forecast) -> np.ndarray:
        """The environment's observation of a closed loop's observation and forecast."""
        s = self.settings
        t = float(obs["time"])
        values = np.empty(s.obs_low.size)
        values[0] = obs["temp_in"]
        values[1] = obs["temp_out"]
        phase = 2.0 * math.pi * ((self.tod_start + t) % SECONDS_PER_DAY) / SECONDS_PER_DAY
        values[2] = math.sin(phase)
        values[3] = math.cos(phase)
        fc = np.asarray(forecast.temp_out, dtype=float)
        for j in range(s.n_forecast):
            values[4 + j] = fc[min((j + 1) * self._stride, fc.size - 1)]
        if self._both:
            values[-1] = 1.0 if obs["mode"] == "heat" else 0.0
        return np.clip(values, s.obs_low, s.obs_high).astype(np.float32)

    def step(self, observation, forecast) -> float:
        """The policy's command (its magnitude; a signed action also sets :meth:`mode`)."""
        action = float(np.asarray(self.policy(self.observation(observation, forecast))).ravel()[0])
        if not math.isfinite(action):
            raise ConfigError(f"the policy returned {action}")
        u = min(max(action, self.settings.action_low), 1.0)
        if self._both and u != 0.0:
            self._mode = "heat" if u < 0.0 else "cool"
        self._last = abs(u)
        return self._last

    def mode(self) -> str | None:
        """The mode of the last command (None: the unit's)."""
        return self._mode

    def info(self) -> dict[str, float]:
        """The last command."""
        return {"agent_command": self._last}
