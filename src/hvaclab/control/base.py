"""
The controller protocol and the small helpers every controller shares.

A controller is called at its own sampling period with what a real thermostat would have:

- ``observation``: an :class:`~hvaclab.observation.Observation` (also readable as a mapping):
  ``time`` [s], ``temp_in`` [°C], ``hum_ratio_in`` [kg/kg], ``temp_out`` [°C] (measured now),
  ``power_elec`` [W] (over the last plant step), ``speed`` [-], ``running`` and ``command``;
- ``forecast``: a :class:`~hvaclab.weather.forecast.Forecast` of outdoor temperature and
  irradiance at ``time + k * sample_time``, ``k = 0 .. horizon``;

and returns the compressor command in {0} U [command_min, 1], ``command_min`` being the
unit's smallest running command (:attr:`~hvaclab.plant.heat_pump.HeatPumpParams.command_min`).
``info()`` gives the internal signals of the last step (set-point, shutdown flag, QP status,
solve time) for the logs.
"""

from __future__ import annotations

import math
from typing import Protocol, runtime_checkable

from hvaclab.comfort import ComfortBand
from hvaclab.observation import Observation
from hvaclab.plant.heat_pump import HeatPumpParams
from hvaclab.weather.forecast import Forecast

__all__ = [
    "ComfortBand",
    "Controller",
    "Observation",
    "default_command_min",
    "is_feasible_command",
]


@runtime_checkable
class Controller(Protocol):
    """
    The controller protocol, with defaults.

    Anything with these members is a controller to the closed loop (``isinstance(obj,
    Controller)`` checks them); hvaclab's own controllers subclass it to inherit the defaults.
    ``__init__`` stores and validates the settings only. ``sample_time`` [s] is how often the
    closed loop calls :meth:`step`; ``horizon`` is how many forecast steps it wants.
    """

    id: str = "controller"
    sample_time: float = 60.0
    horizon: int = 1

    def reset(self, *, seed: int | None = None) -> None:
        """Forget all internal state (called before each run)."""
        return None  # a default, not an abstract member

    def step(self, observation: Observation, forecast: Forecast) -> float:
        """The command for the next sampling period. [-]"""
        raise NotImplementedError

    def info(self) -> dict[str, float]:
        """Internal signals of the last step (floats), for the logs."""
        return {}


def default_command_min() -> float:
    """The default unit's smallest running command (a controller's default). [-]"""
    return HeatPumpParams().command_min


def is_feasible_command(u: object, command_min: float | None = None) -> bool:
    """True for a Python float in {0} U [command_min, 1] (default: the default unit's)."""
    low = default_command_min() if command_min is None else command_min
    return isinstance(u, float) and math.isfinite(u) and (u == 0.0 or low <= u <= 1.0)
