"""
The controller protocol, the registry of controllers by id, and the contract checker.

A controller is called at its own sampling period with what a real thermostat would have:

- ``observation``: a dict of measurements: ``time`` [s], ``temp_in`` [°C],
  ``hum_ratio_in`` [kg/kg], ``temp_out`` [°C] (measured now), ``power_elec`` [W] (over the last
  plant step), ``speed`` [-] and ``running``;
- ``forecast``: a :class:`~hvaclab.sim.forecast.Forecast` of outdoor temperature and
  irradiance at ``time + k * sample_time``, ``k = 0 .. horizon``;

and returns the compressor command in {0} U [0.23, 1]. ``info()`` gives the internal signals
of the last step (set-point, shutdown flag, QP status, solve time) for the logs.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hvaclab.errors import ConfigError

#: Smallest running command of the default unit (30 of 120 rps). [-]
COMMAND_MIN = 0.23


@dataclass(frozen=True)
class ComfortBand:
    """Summer comfort range of the indoor temperature (EN 16798-1 category III by default)."""

    lower: float = 24.0
    """Lower limit. [°C]"""
    upper: float = 27.0
    """Upper limit. [°C]"""

    def __post_init__(self):
        if not (math.isfinite(self.lower) and math.isfinite(self.upper)):
            raise ConfigError("comfort band limits must be finite")
        if not 10.0 <= self.lower < self.upper <= 35.0:
            raise ConfigError(
                f"comfort band {self.lower}..{self.upper} °C: need 10 <= lower < upper <= 35"
            )


class Controller:
    """
    Base of hvaclab's controllers: the protocol with defaults.

    Subclasses set ``id`` and implement :meth:`step`; ``__init__`` stores and validates the
    settings only. ``sample_time`` [s] is how often the closed loop calls :meth:`step`;
    ``horizon`` is how many forecast steps it wants.
    """

    id: str = "controller"
    sample_time: float = 60.0
    horizon: int = 1

    def reset(self, *, seed: int | None = None) -> None:
        """Forget all internal state (called before each run)."""

    def step(self, observation: dict, forecast) -> float:
        """The command for the next sampling period. [-]"""
        raise NotImplementedError

    def info(self) -> dict:
        """Internal signals of the last step (floats), for the logs."""
        return {}


def check_positive(name: str, value, *, allow_zero: bool = False) -> float:
    """Validate a positive (or non-negative) finite setting; returns it as float."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(f"{name} must be a finite number, got {value!r}")
    if value < 0.0 or (value == 0.0 and not allow_zero):
        raise ConfigError(
            f"{name} must be {'non-negative' if allow_zero else 'positive'}, got {value}"
        )
    return float(value)


_REGISTRY: dict[str, Callable[..., Controller]] = {}


def register(controller_id: str, factory: Callable[..., Controller]) -> None:
    """Register a controller factory under an id (``hvaclab simulate --controller ID``)."""
    _REGISTRY[controller_id] = factory


def registered() -> tuple[str, ...]:
    """Ids of all registered controllers, in registration order."""
    from hvaclab.control import library  # noqa: F401 - registers the built-in controllers

    return tuple(_REGISTRY)


def make(controller_id: str, **settings) -> Controller:
    """
    A new controller by id.

    Raises
    ------
    ConfigError
        For an unknown id (the message lists the known ones) or a bad setting.
    """
    ids = registered()
    if controller_id not in _REGISTRY:
        raise ConfigError(
            f"unknown controller {controller_id!r}; expected one of {', '.join(ids)}"
        )
    factory = _REGISTRY[controller_id]
    _check_settings(controller_id, factory, settings)
    try:
        return factory(**settings)
    except TypeError as exc:
        # A factory that forwards **settings to a class: its unknown keyword, not a bug.
        if "unexpected keyword argument" not in str(exc):
            raise
        raise ConfigError(f"controller {controller_id!r}: {exc}") from None


def _check_settings(controller_id: str, factory, settings: dict) -> None:
    """Unknown keywords are a ConfigError naming them (other errors are left alone)."""
    import inspect

    params = inspect.signature(factory).parameters.values()
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params):
        return  # the factory forwards its settings and checks them itself
    names = {p.name for p in params if p.kind is not inspect.Parameter.VAR_POSITIONAL}
    unknown = sorted(set(settings) - names)
    if unknown:
        raise ConfigError(
            f"controller {controller_id!r}: unknown setting(s) {unknown}; "
            f"expected some of {sorted(names)}"
        )


def is_feasible_command(u: float, command_min: float = COMMAND_MIN) -> bool:
    """True for a finite command in {0} U [command_min, 1]."""
    return isinstance(u, float) and math.isfinite(u) and (u == 0.0 or command_min <= u <= 1.0)


def check_controller(controller: Controller, *, n_steps: int = 300, seed: int = 0) -> None:
    """
    Check a controller against the protocol (Gymnasium's env_checker in spirit).

    It must: have an id, a positive sample time and horizon; return a Python float in
    {0} U [0.23, 1] for every step of a varied synthetic episode (hot and cool indoor air,
    rising and falling outdoor temperature); be deterministic after ``reset`` (two episodes give
    identical commands); and return a dict of finite numbers from ``info``.

    Raises
    ------
    AssertionError
        Naming the first violation. (This is a test utility, so it asserts.)
    """
    from hvaclab.sim.forecast import Forecast

    if not isinstance(controller.id, str) or not controller.id:
        raise AssertionError("controller.id must be a non-empty string")
    if not (controller.sample_time > 0.0 and math.isfinite(controller.sample_time)):
        raise AssertionError(f"{controller.id}: sample_time must be positive")
    if not (isinstance(controller.horizon, int) and controller.horizon >= 1):
        raise AssertionError(f"{controller.id}: horizon must be a positive integer")
    rng = np.random.default_rng(seed)
    dt = controller.sample_time
    n_ahead = controller.horizon
    times = np.arange(n_steps + n_ahead + 1) * dt
    temp_out = 30.0 + 8.0 * np.sin(2 * np.pi * times / 86400.0)
    temp_in = (
        25.5 + 2.5 * np.sin(2 * np.pi * times[:n_steps] / 7200.0) + rng.normal(0, 0.2, n_steps)
    )

    def episode():
        controller.reset(seed=seed)
        commands = []
        for k in range(n_steps):
            obs = {
                "time": float(times[k]),
                "temp_in": float(temp_in[k]),
                "hum_ratio_in": 0.010,
                "temp_out": float(temp_out[k]),
                "power_elec": 500.0,
                "speed": 0.5,
                "running": True,
                "command": 0.5,
            }
            fc = Forecast(
                time=float(times[k]),
                step=dt,
                temp_out=temp_out[k : k + n_ahead + 1].copy(),
                ghi=np.zeros(n_ahead + 1),
            )
            u = controller.step(obs, fc)
            if not is_feasible_command(u):
                raise AssertionError(
                    f"{controller.id}: step {k} returned {u!r}; "
                    "expected a float in {0} U [0.23, 1]"
                )
            info = controller.info()
            if not isinstance(info, dict) or not all(
                isinstance(v, int | float) and math.isfinite(v) for v in info.values()
            ):
                raise AssertionError(f"{controller.id}: info() must be a dict of finite numbers")
            commands.append(u)
        return commands

    first, second = episode(), episode()
    if first != second:
        raise AssertionError(f"{controller.id}: not deterministic after reset()")
