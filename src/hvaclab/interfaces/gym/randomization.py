"""
Domain randomisation of the learning environments: what an episode draws, from which ranges.

Each episode draws, from its environment's generator (seeded by ``reset(seed=...)``), in this
order: its start (``start="random"``), its initial indoor temperature, its comfort band's
shift, its forecast error's RMSE and key, its house (one of a pool built when the environment
is made) and its unit's constants. A range is a ``(min, max)`` pair drawn uniformly; a single
number fixes the value.

Unit parameters are drawn only among those that leave the performance map as it is
(:data:`UNIT_FIELDS`: the time loop's and the electrical balance's constants, outside
:class:`~hvaclab.plant.heat_pump.CycleParams`): a different map would cost seconds to build
per draw, and the batch shares one. Houses vary by any numeric
:class:`~hvaclab.plant.house.HouseParams` field, but through a pool of ``houses`` variants
drawn when the environment is made (each needs its own boundary: the solar gains and the house
update over the whole weather period, 25 MB per variant and month at 10 s steps).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hvaclab.errors import ConfigError
from hvaclab.plant.heat_pump import CYCLE_FIELDS, HeatPumpParams
from hvaclab.plant.house import HouseParams

#: The unit's fields an episode may draw: they act in the time loop and the electrical balance
#: only, so the performance map stays the batch's.
UNIT_FIELDS = (
    "tau_evap",
    "tau_cond",
    "min_off_time",
    "speed_ramp",
    "power_controls",
    "migration_loss",
    "tau_migration",
    "fan_off_delay",
    "power_crankcase",
)

#: Ranges of :func:`domain` ("default" randomisation), each a plausible spread around the
#: default unit and house: the coil time constants from half to twice ASHRAE's 45-60 s and the
#: study's 90 s (O'Neal and Katipamula, ASHRAE Trans. 97(2), 1991), the anti-short-cycle delay
#: of split units' controllers (2-5 min), the ramp and standby of inverter units' data sheets,
#: internal gains and infiltration of ISO 13790 / EN 16798-1's residential values, the
#: comfort band moved by up to 1 K (occupants' set-points), forecast errors up to the study's
#: 1 °C RMSE. [the fields' units]
DOMAIN_RANGES: dict[str, Any] = {
    "temp_in": (22.0, 29.0),
    "band_shift": (-1.0, 1.0),
    "forecast_rmse": (0.0, 1.0),
    "unit": {
        "tau_evap": (30.0, 120.0),
        "tau_cond": (45.0, 180.0),
        "min_off_time": (120.0, 300.0),
        "speed_ramp": (0.75, 3.0),
        "power_controls": (4.0, 15.0),
        "migration_loss": (0.1, 0.25),
    },
    "house": {"internal_gains": (2.0, 6.0), "air_changes": (0.4, 1.2), "u_wall": (0.5, 1.6)},
    "houses": 4,
}


def _pair(name: str, value) -> tuple[float, float]:
    """A range ``(min, max)`` or one number, checked: finite, min <= max."""
    if isinstance(value, bool):
        raise ConfigError(f"{name} = {value!r} must be a number or a (min, max) pair")
    if isinstance(value, int | float):
        low = high = float(value)
    else:
        try:
            low, high = (float(v) for v in value)
        except (TypeError, ValueError):
            raise ConfigError(
                f"{name} = {value!r} must be a number or a (min, max) pair"
            ) from None
    if not (math.isfinite(low) and math.isfinite(high)):
        raise ConfigError(f"{name} = {value!r} must be finite")
    if low > high:
        raise ConfigError(f"{name} = ({low:g}, {high:g}): min > max")
    return low, high


def _draw(rng: np.random.Generator, pair: tuple[float, float]) -> float:
    low, high = pair
    return float(rng.uniform(low, high)) if high > low else low


@dataclass(frozen=True)
class Randomization:
    """
    What an episode draws and from which ranges (see the module's notes).

    Build it with :meth:`parse` from a dict: ``{"temp_in": (25, 28), "band_shift": (-1, 1),
    "forecast_rmse": (0, 1), "unit": {"tau_evap": (30, 120)}, "house": {"air_changes":
    (0.4, 1.2)}, "houses": 4}`` (keys optional), or ``"default"`` for :data:`DOMAIN_RANGES`.
    """

    temp_in: tuple[float, float] = (25.0, 28.0)
    """Initial indoor air and mass temperature. [°C]"""
    band_shift: tuple[float, float] = (0.0, 0.0)
    """Shift of both comfort limits. [K]"""
    forecast_rmse: tuple[float, float] = (0.0, 0.0)
    """RMSE of the outdoor temperature forecast's AR(1) error far ahead. [K]"""
    unit: dict[str, tuple[float, float]] = field(default_factory=dict)
    """Unit fields (:data:`UNIT_FIELDS`) and their ranges."""
    house: dict[str, tuple[float, float]] = field(default_factory=dict)
    """House fields and their ranges (drawn once per variant of the pool)."""
    houses: int = 1
    """Size of the pool of houses (1 with no house ranges). [-]"""

    @classmethod
    def parse(cls, spec, *, temp_in=None, name: str = "randomize") -> Randomization:
        """
        The randomisation of a spec (a dict, ``"default"`` or None).

        Parameters
        ----------
        spec : dict, str or None
            See the class.
        temp_in : float or (float, float), optional
            The initial temperature's range when ``spec`` has none (the ``temp_in_init``
            argument). [°C]
        name : str
            The argument's name, for errors.
        """
        if spec is None:
            spec = {}
        elif spec == "default":
            spec = DOMAIN_RANGES
        if not isinstance(spec, Mapping):
            raise ConfigError(f"{name} = {spec!r} must be a dict, 'default' or None")
        unknown = set(spec) - {"temp_in", "band_shift", "forecast_rmse", "unit", "house",
                               "houses"}  # fmt: skip
        if unknown:
            raise ConfigError(f"{name}: unknown key(s) {', '.join(map(repr, sorted(unknown)))}")
        out: dict[str, Any] = {}
        if "temp_in" in spec:
            out["temp_in"] = _pair(f"{name}['temp_in']", spec["temp_in"])
        elif temp_in is not None:
            out["temp_in"] = _pair("temp_in_init", temp_in)
        for key in ("band_shift", "forecast_rmse"):
            if key in spec:
                out[key] = _pair(f"{name}[{key!r}]", spec[key])
        if out.get("forecast_rmse", (0.0, 0.0))[0] < 0.0:
            raise ConfigError(f"{name}['forecast_rmse'] must be non-negative")
        unit = dict(spec.get("unit", {}))
        for field_name in unit:
            if field_name in CYCLE_FIELDS:
                raise ConfigError(
                    f"{name}['unit'][{field_name!r}]: it changes the performance map; the unit "
                    f"fields an episode may draw are {', '.join(UNIT_FIELDS)}"
                )
            if field_name not in UNIT_FIELDS:
                raise ConfigError(
                    f"{name}['unit'][{field_name!r}] is not one of {', '.join(UNIT_FIELDS)}"
                )
        out["unit"] = {k: _pair(f"{name}['unit'][{k!r}]", v) for k, v in sorted(unit.items())}
        house = dict(spec.get("house", {}))
        numeric = {f.name for f in dataclasses.fields(HouseParams) if f.type in ("float", float)}
        for field_name in house:
            if field_name not in numeric:
                raise ConfigError(
                    f"{name}['house'][{field_name!r}] is not a numeric HouseParams field"
                )
        out["house"] = {k: _pair(f"{name}['house'][{k!r}]", v) for k, v in sorted(house.items())}
        houses = spec.get("houses", 4 if house else 1)
        if isinstance(houses, bool) or not isinstance(houses, int) or not 1 <= houses <= 64:
            raise ConfigError(f"{name}['houses'] = {houses!r} must be an int in 1..64")
        if houses > 1 and not house:
            houses = 1  # identical variants: one boundary
        out["houses"] = houses
        return cls(**out)

    def house_pool(self, base: HouseParams, seed: int = 0) -> list[HouseParams]:
        """The pool of houses: the base first, then variants drawn from ``seed``."""
        if not self.house or self.houses == 1:
            return [base]
        rng = np.random.default_rng(seed)
        pool = [base]
        for _ in range(self.houses - 1):
            pool.append(base.replace(**{k: _draw(rng, v) for k, v in self.house.items()}))
        return pool

    def draw_unit(self, rng: np.random.Generator, base: HeatPumpParams) -> HeatPumpParams | None:
        """An episode's unit, or None when no unit field varies (the base unit)."""
        if not self.unit:
            return None
        return base.replace(**{k: _draw(rng, v) for k, v in self.unit.items()})


draw = _draw
