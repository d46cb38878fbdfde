"""
What identifies a plant: its house and unit parameters, its weather period and site, its step.

Two plants with the same fingerprint give the same run for the same commands, so a design made
on one serves the other (:func:`hvaclab.design.build` caches designs by it).
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
from typing import Any

from hvaclab.io import settings_hash
from hvaclab.units import SECONDS_PER_HOUR

__all__ = ["fingerprint", "plant_fingerprint"]


def fingerprint(house, heat_pump, weather, dt: float) -> dict[str, Any]:
    """
    The fingerprint of the plant these would build (without building it).

    Parameters
    ----------
    house : HouseParams
    heat_pump : HeatPumpParams
    weather : Weather
        The plant's whole weather (its warm-up included).
    dt : float
        The plant step. [s]

    Returns
    -------
    dict
        ``hash`` (of everything below), ``house`` and ``heat_pump`` (hashes of their
        parameters), ``weather`` (name), ``weather_data`` (hash of its values: two files of
        one station and period differ here), ``site`` (latitude and longitude [deg] and
        altitude [m]: the sun's position, and so the solar gains, follow them), ``start`` (ISO
        time), ``hours`` [h], ``dt`` [s].
    """
    n_steps = math.floor(weather.duration / dt + 1e-9)
    out: dict[str, Any] = {
        "house": settings_hash(dataclasses.asdict(house)),
        "heat_pump": settings_hash(dataclasses.asdict(heat_pump)),
        "weather": weather.name,
        "weather_data": hashlib.sha256(weather.data.to_numpy().tobytes()).hexdigest()[:16],
        "site": [float(weather.latitude), float(weather.longitude), float(weather.altitude)],
        "start": weather.start.isoformat(),
        "hours": n_steps * dt / SECONDS_PER_HOUR,
        "dt": dt,
    }
    out["hash"] = settings_hash(out)
    return out


def plant_fingerprint(plant) -> dict[str, Any]:
    """The fingerprint of a built plant (:func:`fingerprint` of its parts)."""
    return fingerprint(plant.house, plant.heat_pump, plant.weather, plant.dt)
