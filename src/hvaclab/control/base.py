"""
The controller protocol and the small helpers every controller shares.

A controller is called at its own sampling period with what a real thermostat would have:

- ``observation``: an :class:`~hvaclab.observation.Observation` (also readable as a mapping):
  ``time`` [s], ``temp_in`` [°C], ``hum_ratio_in`` [kg/kg], ``temp_out`` [°C] (measured now),
  ``power_elec`` [W] (over the last plant step), ``speed`` [-], ``running`` and ``command``;
- ``forecast``: a :class:`~hvaclab.weather.forecast.Forecast` of outdoor temperature and
  irradiance at ``time + k * sample_time``, ``k = 0 .. horizon``;

and returns the compressor command in {0} U [command_min, 1], ``command_min`` being the
unit's smallest running command. A controller takes it from its design (the model records the
range it was identified over, :attr:`~hvaclab.model.StateSpaceModel.input_min`) or its
settings (:func:`hvaclab.design.build` passes the plant's); never from a default unit.
``info()`` gives the internal signals of the last step (set-point, shutdown flag, QP status,
solve time) for the logs.

A controller of a unit that heats also says the mode to run it in: an optional ``mode``
member, a method (or a string attribute) giving ``"cool"``, ``"heat"`` or ``"off"`` for the
period just commanded; the closed loop reads it after each step (:func:`controller_mode`) and
passes it to the plant. A controller without one leaves the unit in its mode (a cooling
controller, as before). It is not a member of the :class:`Controller` protocol, so a
controller written before it still is one.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Protocol, runtime_checkable

from hvaclab.comfort import ComfortBand
from hvaclab.errors import ConfigError
from hvaclab.observation import Observation

if TYPE_CHECKING:  # the weather package (pandas, pvlib) is not needed to define a controller
    from hvaclab.weather.forecast import Forecast

__all__ = [
    "MODES",
    "ComfortBand",
    "Controller",
    "Observation",
    "command_min_of",
    "controller_mode",
    "is_feasible_command",
]

#: The modes a controller may ask the unit to run in (``"off"`` holds it off).
MODES = ("cool", "heat", "off")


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
        """The command for the next sampling period [-]."""
        raise NotImplementedError

    def info(self) -> dict[str, float]:
        """Internal signals of the last step (floats), for the logs."""
        return {}


def is_feasible_command(u: object, command_min: float) -> bool:
    """
    True for a Python float in {0} U [command_min, 1].

    Parameters
    ----------
    u : object
        A controller's command. [-]
    command_min : float
        The smallest running command. [-]
    """
    return isinstance(u, float) and math.isfinite(u) and (u == 0.0 or command_min <= u <= 1.0)


def command_min_of(controller: object) -> float | None:
    """
    The smallest running command a built controller uses, or None if it declares none.

    Read from its ``command_min`` attribute, else its settings' ``mv_min`` or ``command_min``,
    else those of the controller it wraps (``.inner``, e.g. the gradient rule's).

    Parameters
    ----------
    controller : object
        A built controller.

    Returns
    -------
    float or None
        [-]
    """
    seen: set[int] = set()
    while controller is not None and id(controller) not in seen:
        seen.add(id(controller))
        settings = getattr(controller, "settings", None)
        for value in (
            getattr(controller, "command_min", None),
            getattr(settings, "mv_min", None),
            getattr(settings, "command_min", None),
        ):
            if isinstance(value, int | float) and not isinstance(value, bool):
                return float(value)
        controller = getattr(controller, "inner", None)
    return None


def controller_mode(controller: object) -> str | None:
    """
    The mode a controller asks for now, or None if it says none.

    Read from its optional ``mode`` member: a method called without arguments, or a string.

    Parameters
    ----------
    controller : object
        A built controller.

    Returns
    -------
    str or None
        One of :data:`MODES`; None: the unit stays in its mode.

    Raises
    ------
    ConfigError
        For a mode that is not one of :data:`MODES`.
    """
    member = getattr(controller, "mode", None)
    mode = member() if callable(member) else member
    if mode is None:
        return None
    if mode not in MODES:
        raise ConfigError(
            f"controller {getattr(controller, 'id', '?')!r} asks for mode {mode!r}; expected "
            f"one of {MODES}"
        )
    return str(mode)
