"""
Numbers and ranges: the one place where a setting's value is checked.

Each check takes the value and how messages name it, and returns the value as a float or
raises :class:`~hvaclab.errors.ConfigError` naming the value and what was expected. A boolean
is never a number here (``True`` is an ``int`` to Python, never a step length to a user).
"""

from __future__ import annotations

import math

from hvaclab.errors import ConfigError
from hvaclab.units import SECONDS_PER_HOUR

__all__ = [
    "WARMUP_MAX_HOURS",
    "check_finite",
    "check_number",
    "check_positive",
    "check_resample",
    "check_step",
    "check_warmup",
    "is_number",
]

#: Longest warm-up accepted (a month: BOPTEST's longest is two weeks). [h]
WARMUP_MAX_HOURS = 31 * 24.0


def is_number(value: object) -> bool:
    """True for a finite int or float that is not a bool."""
    return not isinstance(value, bool) and isinstance(value, int | float) and math.isfinite(value)


def check_number(
    value: object,
    name: str,
    low: float = -math.inf,
    high: float = math.inf,
    *,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """
    A finite number in a range.

    Parameters
    ----------
    value : object
        What was given.
    name : str
        How messages name it (``"[campaign] dt"``, ``"kp"``).
    low, high : float
        The range's ends (default: unbounded).
    low_open, high_open : bool
        Whether an end is excluded.

    Returns
    -------
    float

    Raises
    ------
    ConfigError
        ``"<name> = <value> is not a number"`` or ``"... is outside [low, high]"``.
    """
    if not is_number(value):
        raise ConfigError(f"{name} = {value!r} is not a number")
    v = float(value)  # type: ignore[arg-type]
    above = low < v if low_open else low <= v
    below = v < high if high_open else v <= high
    if not (above and below):
        left, right = "(" if low_open else "[", ")" if high_open else "]"
        raise ConfigError(f"{name} = {value!r} is outside {left}{low:g}, {high:g}{right}")
    return v


def check_finite(name: str, value: object) -> float:
    """A finite number (not a bool), as float: ``"<name> must be a finite number, got ..."``."""
    if not is_number(value):
        raise ConfigError(f"{name} must be a finite number, got {value!r}")
    return float(value)  # type: ignore[arg-type]


def check_positive(name: str, value: object, *, allow_zero: bool = False) -> float:
    """A positive (or non-negative) finite setting, as float."""
    v = check_finite(name, value)
    if v < 0.0 or (v == 0.0 and not allow_zero):
        raise ConfigError(
            f"{name} must be {'non-negative' if allow_zero else 'positive'}, got {value}"
        )
    return v


def check_warmup(hours: float, dt: float) -> float:
    """
    A warm-up length: a whole number of hours from 0 to 744, and a whole number of plant steps.

    Whole hours so that every controller's sampling grid, 60 or 600 s, runs on through it.

    Parameters
    ----------
    hours : float
        The warm-up. [h]
    dt : float
        The plant step. [s]

    Raises
    ------
    ConfigError
        Naming the value and what was expected.
    """
    if not is_number(hours):
        raise ConfigError(f"warm-up {hours!r} h must be a finite number of hours")
    if not 0.0 <= hours <= WARMUP_MAX_HOURS or hours != round(hours):
        raise ConfigError(
            f"warm-up {hours:g} h must be a whole number of hours from 0 to {WARMUP_MAX_HOURS:g}"
        )
    steps = hours * SECONDS_PER_HOUR / dt
    if abs(steps - round(steps)) > 1e-9:
        raise ConfigError(f"warm-up {hours:g} h is not a whole number of {dt:g} s plant steps")
    return float(hours)


def check_step(dt: float, seconds: float, name: str = "--dt") -> float:
    """
    A plant step: a number in (0, 600] s that divides the period into whole steps.

    A step that does not would end the run early, silently.

    Parameters
    ----------
    dt : float
        The step. [s]
    seconds : float
        Length of the period. [s]
    name : str
        How messages name the step.

    Raises
    ------
    ConfigError
        Naming the value and what was expected.
    """
    if not is_number(dt):
        raise ConfigError(f"{name} {dt!r} s must be a finite number")
    if not 0.0 < dt <= 600.0:
        raise ConfigError(f"{name} {dt:g} s is outside (0, 600] s")
    steps = seconds / dt
    if abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
        short = seconds - math.floor(steps + 1e-9) * dt
        raise ConfigError(
            f"{name} {dt:g} s does not divide the {seconds / SECONDS_PER_HOUR:g} h period into "
            f"whole steps (the run would end {short:g} s early); choose a step that divides "
            f"{seconds:g} s, e.g. 10 or 60"
        )
    return float(dt)


def check_resample(step: float, dt: float) -> float:
    """
    A resampling step: a whole multiple of the plant step.

    Parameters
    ----------
    step : float
        The interval to resample to. [s]
    dt : float
        The plant step. [s]

    Raises
    ------
    ConfigError
        If it is not a positive number or not a whole multiple of ``dt``.
    """
    if not is_number(step):
        raise ConfigError(f"--resample {step!r} must be a number of seconds")
    ratio = step / dt
    if step <= 0 or ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-9:
        raise ConfigError(
            f"--resample {step:g} s must be a whole multiple of the plant step ({dt:g} s)"
        )
    return float(step)
