"""
The controller contract as small named checks, in the spirit of Gymnasium's ``env_checker``.

Each check takes a controller, drives it through a varied synthetic episode (hot and cool
indoor air, rising and falling outdoor temperature) without any plant, and raises
:class:`AssertionError` naming the first violation; :func:`check_controller` runs them all.
They are test utilities, so they assert::

    from hvaclab.control.checks import check_controller, check_feasible_commands

    check_controller(my_controller, command_min=0.3)         # every check
    check_feasible_commands(my_controller, command_min=0.3)  # one of them

Without ``command_min`` the feasibility check takes the controller's own
(:func:`~hvaclab.control.base.command_min_of`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator

import numpy as np

from hvaclab.control.base import Controller, command_min_of, is_feasible_command
from hvaclab.observation import Observation
from hvaclab.units import SECONDS_PER_DAY
from hvaclab.weather.forecast import Forecast

#: Length of the synthetic episode. [controller calls]
N_STEPS = 300


def synthetic_episode(
    controller: Controller, n_steps: int = N_STEPS, seed: int = 0
) -> Iterator[tuple[Observation, Forecast]]:
    """
    Observations and forecasts of a synthetic episode on the controller's own clock.

    The indoor temperature swings 25.5 +- 2.5 °C over 2 h with noise, the outdoor 30 +- 8 °C
    over a day; the forecast is the outdoor truth over the controller's horizon.
    """
    rng = np.random.default_rng(seed)
    dt = controller.sample_time
    ahead = controller.horizon
    times = np.arange(n_steps + ahead + 1) * dt
    temp_out = 30.0 + 8.0 * np.sin(2 * np.pi * times / SECONDS_PER_DAY)
    temp_in = 25.5 + 2.5 * np.sin(2 * np.pi * times[:n_steps] / 7200.0)
    temp_in = temp_in + rng.normal(0.0, 0.2, n_steps)
    for k in range(n_steps):
        observation = Observation(
            time=float(times[k]),
            temp_in=float(temp_in[k]),
            hum_ratio_in=0.010,
            temp_out=float(temp_out[k]),
            power_elec=500.0,
            speed=0.5,
            running=True,
            command=0.5,
        )
        forecast = Forecast(
            time=float(times[k]),
            step=dt,
            temp_out=temp_out[k : k + ahead + 1].copy(),
            ghi=np.zeros(ahead + 1),
        )
        yield observation, forecast


def _episode(controller: Controller, n_steps: int, seed: int) -> list[float]:
    controller.reset(seed=seed)
    return [controller.step(obs, fc) for obs, fc in synthetic_episode(controller, n_steps, seed)]


def check_attributes(controller: Controller) -> None:
    """A non-empty ``id``, a positive finite ``sample_time`` and a positive integer ``horizon``."""
    if not isinstance(controller.id, str) or not controller.id:
        raise AssertionError("controller.id must be a non-empty string")
    if not (controller.sample_time > 0.0 and math.isfinite(controller.sample_time)):
        raise AssertionError(f"{controller.id}: sample_time must be positive")
    if not (isinstance(controller.horizon, int) and controller.horizon >= 1):
        raise AssertionError(f"{controller.id}: horizon must be a positive integer")


def check_feasible_commands(
    controller: Controller,
    *,
    command_min: float | None = None,
    n_steps: int = N_STEPS,
    seed: int = 0,
) -> None:
    """
    Every command is a Python float in {0} U [command_min, 1].

    Parameters
    ----------
    command_min : float, optional
        The unit's smallest running command (default: the one the controller uses,
        :func:`~hvaclab.control.base.command_min_of`; for a controller that declares none,
        0: its commands are then checked against [0, 1]). [-]
    """
    low = command_min_of(controller) if command_min is None else command_min
    low = 0.0 if low is None else low
    for k, u in enumerate(_episode(controller, n_steps, seed)):
        if not is_feasible_command(u, low):
            raise AssertionError(
                f"{controller.id}: step {k} returned {u!r}; expected a float in "
                f"{{0}} U [{low:g}, 1]"
            )


def check_finite_info(controller: Controller, *, n_steps: int = N_STEPS, seed: int = 0) -> None:
    """After every step, ``info()`` is a dict of finite numbers."""
    controller.reset(seed=seed)
    for obs, fc in synthetic_episode(controller, n_steps, seed):
        controller.step(obs, fc)
        info = controller.info()
        if not isinstance(info, dict) or not all(
            isinstance(v, int | float) and math.isfinite(v) for v in info.values()
        ):
            raise AssertionError(f"{controller.id}: info() must be a dict of finite numbers")


def check_reset_determinism(
    controller: Controller, *, n_steps: int = N_STEPS, seed: int = 0
) -> None:
    """Two episodes after ``reset(seed=...)`` give identical commands."""
    if _episode(controller, n_steps, seed) != _episode(controller, n_steps, seed):
        raise AssertionError(f"{controller.id}: not deterministic after reset()")


#: Every check, by name, in the order :func:`check_controller` runs them.
CHECKS: dict[str, Callable[..., None]] = {
    "attributes": check_attributes,
    "feasible_commands": check_feasible_commands,
    "finite_info": check_finite_info,
    "reset_determinism": check_reset_determinism,
}


def check_controller(
    controller: Controller,
    *,
    command_min: float | None = None,
    n_steps: int = N_STEPS,
    seed: int = 0,
) -> None:
    """
    Run every check of :data:`CHECKS` on a controller.

    Parameters
    ----------
    command_min : float, optional
        The unit's smallest running command, for :func:`check_feasible_commands` (default:
        the one the controller uses). [-]

    Raises
    ------
    AssertionError
        Naming the first violation. (This is a test utility, so it asserts.)
    """
    check_attributes(controller)
    check_feasible_commands(controller, command_min=command_min, n_steps=n_steps, seed=seed)
    check_finite_info(controller, n_steps=n_steps, seed=seed)
    check_reset_determinism(controller, n_steps=n_steps, seed=seed)
