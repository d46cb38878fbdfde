"""
What a controller sees at each call: one typed :class:`Observation`.

The plant (:meth:`hvaclab.plant.plant.Plant.observe`), the hardware runtime (from a unit's
registers) and the BOPTEST client (from a test case's measurements) all hand controllers this
one type. It is a frozen dataclass that also reads as a mapping (``observation["temp_in"]``),
so a controller written against the earlier dict keeps working.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, fields
from typing import Any

__all__ = ["OBSERVATION_FIELDS", "Observation"]


@dataclass(frozen=True, slots=True)
class Observation(Mapping[str, Any]):
    """What a thermostat or controller can measure now."""

    time: float
    """Time since the start of the period. [s]"""
    temp_in: float
    """Indoor air temperature. [°C]"""
    hum_ratio_in: float
    """Indoor humidity ratio. [kg/kg]"""
    temp_out: float
    """Outdoor dry-bulb temperature, measured now. [°C]"""
    power_elec: float
    """Electrical power over the last plant step (NaN where the unit does not report it). [W]"""
    speed: float
    """The compressor's actual speed in command units (0.23 at 30 rps, 1 at 120 rps). [-]"""
    running: bool
    """Whether the compressor runs."""
    command: float
    """The command applied over the last step: what a controller wrapped by an override (the
    gradient rule, BOPTEST's overwrite block) really sent. [-]"""
    mode: str = "cool"
    """The unit's mode, ``"cool"`` or ``"heat"`` (a cooling-only source reports ``"cool"``)."""
    defrost: bool = False
    """Whether the unit is defrosting its outdoor coil (cycle reversed, not heating)."""

    # A mapping too: controllers written against the earlier dict read it by key.
    def __getitem__(self, key: str) -> Any:
        if key not in OBSERVATION_FIELDS:
            raise KeyError(key)
        return getattr(self, key)

    def __iter__(self) -> Iterator[str]:
        return iter(OBSERVATION_FIELDS)

    def __len__(self) -> int:
        return len(OBSERVATION_FIELDS)

    def to_dict(self) -> dict[str, Any]:
        """The observation as a plain dict (for JSON and logs)."""
        return {name: getattr(self, name) for name in OBSERVATION_FIELDS}


#: The fields of an :class:`Observation`, in order.
OBSERVATION_FIELDS: tuple[str, ...] = tuple(f.name for f in fields(Observation))
