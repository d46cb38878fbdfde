"""
Which modes a period calls for, and the part of it each mode's experiments run on.

A controller that heats is identified on heating data: its experiments run on the plant it
will run on (its house, unit and step, its weather data) over a window of that weather in the
mode's season, the unit in that mode. :func:`season_plant` builds that plant; a period's days are
*heating days* when their mean outdoor temperature is below :data:`HEATING_DAY_TEMP` and
*cooling days* above :data:`COOLING_DAY_TEMP` (12 °C lies below the 15 °C from which
Eurostat's heating degree days count, base 18 °C: a house with its internal and solar gains
needs little heat between the two; 18 °C is near the 65 °F, 18.3 °C, base of US cooling
degree days).
:func:`auto_modes` gives the modes a period calls for, :func:`check_season` the error for a
heating period without winter.

The window is :data:`~hvaclab.design.experiments.MAX_HOURS` long (14 days; the whole period
when shorter) and is, among the windows of whole days, the one whose mean outdoor temperature
is nearest the mean of the mode's season days: typical conditions, not the extremes (the
coldest fortnight of a Chicago winter keeps the unit locked out below -20 °C for days).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd

from hvaclab.errors import ConfigError
from hvaclab.plant.heat_pump import HeatPumpParams
from hvaclab.plant.plant import Plant
from hvaclab.plant.state import PlantState
from hvaclab.units import SECONDS_PER_DAY, SECONDS_PER_HOUR
from hvaclab.weather import Weather

__all__ = [
    "COOLING_DAY_TEMP",
    "HEATING_DAY_TEMP",
    "auto_modes",
    "check_season",
    "daily_means",
    "season_plant",
    "season_window",
]

#: A day whose mean outdoor temperature is below this is a heating day. [°C]
HEATING_DAY_TEMP = 12.0
#: A day whose mean outdoor temperature is above this is a cooling day. [°C]
COOLING_DAY_TEMP = 18.0
#: Indoor temperature a season plant's experiments start from, by mode. [°C]
START_TEMP = {"heat": 20.0, "cool": 26.0}
#: Longest experiment window. [d]
WINDOW_DAYS = 14


def daily_means(weather: Weather) -> pd.Series:
    """The mean outdoor temperature of each whole local day of the weather [°C]."""
    temp = weather.data["temp_out"]
    days = temp.index.normalize()
    means = temp.groupby(days).mean()
    counts = temp.groupby(days).size()
    full = counts >= max(1, round(SECONDS_PER_DAY / weather.spacing))
    return means[full] if full.any() else means


def auto_modes(weather: Weather, heat_pump: HeatPumpParams) -> tuple[str, ...]:
    """
    The modes a period calls for: heating if it has a heating day and the unit is reversible.

    Cooling if it has a cooling day, or no heating day (a summer period, as before).

    Parameters
    ----------
    weather : Weather
        The period.
    heat_pump : HeatPumpParams
        The unit (a cooling-only one never heats).

    Returns
    -------
    tuple of str
        ``("cool",)``, ``("heat",)`` or ``("heat", "cool")``.
    """
    means = daily_means(weather)
    heat = bool(heat_pump.reversible and (means < HEATING_DAY_TEMP).any())
    cool = bool((means > COOLING_DAY_TEMP).any()) or not heat
    return tuple(m for m, on in (("heat", heat), ("cool", cool)) if on)


def check_season(weather: Weather, modes: tuple[str, ...], where: str = "the period") -> None:
    """
    A :class:`ConfigError` if a run that heats has no winter to identify heating on.

    Raises
    ------
    ConfigError
        If ``"heat"`` is among the modes and no day of the weather has a mean outdoor
        temperature below :data:`HEATING_DAY_TEMP`.
    """
    if "heat" not in modes:
        return
    means = daily_means(weather)
    if not (means < HEATING_DAY_TEMP).any():
        warmest = float(means.min()) if len(means) else math.nan
        raise ConfigError(
            f"{where} ({weather.name}, from {weather.start:%Y-%m-%d}) has no winter: the "
            f"heating models are identified on days whose mean outdoor temperature is below "
            f"{HEATING_DAY_TEMP:g} °C, and its coldest day's mean is {warmest:.1f} °C; choose a "
            "period or weather file with winter data, or cool only (--modes cool)"
        )


def season_window(weather: Weather, mode: str, days: int = WINDOW_DAYS) -> Weather:
    """
    The part of the weather the experiments of ``mode`` run on.

    Parameters
    ----------
    weather : Weather
        The plant's weather.
    mode : {"heat", "cool"}
    days : int
        Length of the window (the whole weather when shorter). [d]

    Returns
    -------
    Weather
        Whole days from midnight, the window's mean outdoor temperature nearest that of the
        mode's season days (heating days for ``"heat"``; cooling days for ``"cool"``, the
        warmest window where there is none).

    Raises
    ------
    ConfigError
        For heating on a weather without a heating day (:func:`check_season`).
    """
    if mode not in START_TEMP:
        raise ConfigError(f"mode {mode!r}: expected heat or cool")
    if mode == "heat":
        check_season(weather, ("heat",), "the design's weather")
    means = daily_means(weather)
    if len(means) <= days:
        return weather
    values = means.to_numpy()
    window = np.convolve(values, np.ones(days) / days, mode="valid")  # mean of days k..k+days
    season = values < HEATING_DAY_TEMP if mode == "heat" else values > COOLING_DAY_TEMP
    if season.any():
        start = int(np.argmin(np.abs(window - values[season].mean())))
    else:  # cooling without a cooling day: the warmest window
        start = int(np.argmax(window))
    t0 = means.index[start]
    t1 = t0 + pd.Timedelta(days=days)
    data = weather.data
    part = data[(data.index >= t0) & (data.index <= t1)]
    return dataclasses.replace(weather, data=part.copy())


def season_plant(plant: Plant, mode: str) -> Plant:
    """
    The plant of a mode's experiments: ``plant``'s house, unit and step on its season window.

    The unit starts in ``mode``, the house at :data:`START_TEMP`. (A run that only cools
    designs on the plant itself, its first days, as it always has: ``design(..., modes=None)``.)

    Parameters
    ----------
    plant : Plant
        The plant the controller will run on.
    mode : {"heat", "cool"}

    Returns
    -------
    Plant
    """
    if not isinstance(plant, Plant):
        raise ConfigError("a season's design needs a Plant")
    window = season_window(plant.weather, mode)
    if window.duration < 6.0 * SECONDS_PER_HOUR:
        window = plant.weather
    temp = START_TEMP[mode]
    initial = PlantState(temp_in=temp, temp_mass=temp, mode=mode)
    return Plant(plant.house, plant.heat_pump, window, dt=plant.dt, initial=initial)
