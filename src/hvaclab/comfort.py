"""
Comfort definitions: a band of indoor temperature plus the temperature it applies to.

A neutral module (no physics, no controller) so that the plant's users, the controllers and the
KPIs share one definition. The named definitions (:data:`COMFORT_DEFINITIONS`):

- ``study``: 24-27 °C on the indoor *air* temperature, the study's reading of its summer
  comfort range (seed section 4); not a standard's band, and labelled as such;
- ``en16798-1-i``, ``-ii``, ``-iii``: EN 16798-1:2019's default design ranges for mechanically
  cooled residential buildings (living spaces, summer, about 0.5 clo and 1.2 met), categories
  I 23.5-25.5 °C, II 23.0-26.0 °C and III 22.0-27.0 °C, on the *operative* temperature
  (ISO 13790 eq. C.12 in the plant: 0.3 air + 0.7 star node).

References
----------
.. [1] EN 16798-1:2019, Energy performance of buildings - Ventilation for buildings - Part 1:
   Indoor environmental input parameters (annex B, default operative temperature ranges for
   mechanically cooled buildings; residential, living spaces). The ranges come from PMV
   limits (I 0.2, II 0.5, III 0.7) at 0.5 clo and 1.2 met; ``tests/core/test_comfort_reference.py``
   checks ours against pythermalcomfort's ISO 7730 PMV.

Operative temperature is ISO 13790's 0.3 air + 0.7 star node, not ISO 7730's air/mean-radiant
weighting by air speed (pythermalcomfort's ``operative_tmp``): the 5R1C network has no mean
radiant temperature, and its star node already mixes radiant and convective exchange.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hvaclab.errors import ConfigError

#: Temperatures a band can apply to, and the time-series column of each.
BASES = {"air": "temp_in", "operative": "temp_op"}


@dataclass(frozen=True)
class ComfortBand:
    """A comfort definition: limits and the temperature they apply to (default: the study's)."""

    lower: float = 24.0
    """Lower limit. [°C]"""
    upper: float = 27.0
    """Upper limit. [°C]"""
    basis: str = "air"
    """The temperature the limits apply to: ``"air"`` (``temp_in``) or ``"operative"``
    (``temp_op``)."""
    name: str = ""
    """The definition's name in :data:`COMFORT_DEFINITIONS`; empty for a band of one's own."""
    source: str = ""
    """Where the limits come from (a standard and its category, or the study)."""

    def __post_init__(self) -> None:
        if isinstance(self.lower, bool) or isinstance(self.upper, bool):
            raise ConfigError("comfort band limits must be numbers")
        if not (math.isfinite(self.lower) and math.isfinite(self.upper)):
            raise ConfigError("comfort band limits must be finite")
        if not 10.0 <= self.lower < self.upper <= 35.0:
            raise ConfigError(
                f"comfort band {self.lower}..{self.upper} °C: need 10 <= lower < upper <= 35"
            )
        if not isinstance(self.basis, str) or self.basis not in BASES:
            raise ConfigError(
                f"comfort basis {self.basis!r} is not one of {', '.join(map(repr, BASES))}"
            )

    @property
    def column(self) -> str:
        """The time-series column the band is scored on (``temp_in`` or ``temp_op``)."""
        return BASES[self.basis]

    @property
    def label(self) -> str:
        """A short description for tables and reports."""
        what = self.name or "custom"
        return f"{what}: {self.lower:g}-{self.upper:g} °C on {self.basis} temperature"

    def to_dict(self) -> dict[str, object]:
        """For ``kpis.json``: name, limits [°C], basis and source."""
        return {
            "name": self.name or "custom",
            "lower": self.lower,
            "upper": self.upper,
            "basis": self.basis,
            "source": self.source or "user-defined",
        }


_EN = "EN 16798-1:2019 annex B, mechanically cooled residential (living spaces), category"

#: The named comfort definitions (``--comfort NAME``, ``[comfort] name = ...``).
COMFORT_DEFINITIONS: dict[str, ComfortBand] = {
    "study": ComfortBand(
        24.0, 27.0, "air", "study", "the study's summer comfort range, read on air temperature"
    ),
    "en16798-1-i": ComfortBand(23.5, 25.5, "operative", "en16798-1-i", f"{_EN} I"),
    "en16798-1-ii": ComfortBand(23.0, 26.0, "operative", "en16798-1-ii", f"{_EN} II"),
    "en16798-1-iii": ComfortBand(22.0, 27.0, "operative", "en16798-1-iii", f"{_EN} III"),
}


def comfort_definition(name: str) -> ComfortBand:
    """
    A named comfort definition.

    Raises
    ------
    ConfigError
        For an unknown name; the message lists the known ones.
    """
    if name not in COMFORT_DEFINITIONS:
        raise ConfigError(
            f"unknown comfort definition {name!r}; expected one of "
            f"{', '.join(COMFORT_DEFINITIONS)}"
        )
    return COMFORT_DEFINITIONS[name]


def default_band() -> ComfortBand:
    """The default comfort definition: the study's (24-27 °C on air temperature)."""
    return COMFORT_DEFINITIONS["study"]


#: Keys of a ``[comfort]`` table: a definition's name, or limits and a basis.
TABLE_KEYS = ("name", "lower", "upper", "basis")


def comfort_from_table(values: object, where: str = "[comfort]") -> ComfortBand:
    """
    A comfort definition from a TOML table.

    The table is ``name = "en16798-1-ii"``, or ``lower`` and ``upper`` [°C] (each defaulting to the
    study's 24 and 27) and ``basis`` (``"air"``, the default, or ``"operative"``). An empty table
    is the study's definition.

    Raises
    ------
    ConfigError
        Naming the table (``where``) and the bad key or value.
    """
    if not isinstance(values, dict):
        raise ConfigError(f"{where} must be a table")
    unknown = sorted(set(values) - set(TABLE_KEYS))
    if unknown:
        raise ConfigError(
            f"{where}: unknown key(s) {unknown}; expected name, or lower, upper and basis"
        )
    for key in ("name", "basis"):
        if key in values and not isinstance(values[key], str):
            raise ConfigError(f"{where}: {key} must be a string, got {values[key]!r}")
    if "name" in values:
        if len(values) > 1:
            raise ConfigError(f"{where}: give either name or lower/upper/basis, not both")
        try:
            return comfort_definition(values["name"])
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}") from None
    if not values:
        return default_band()
    base = default_band()
    limits = {"lower": base.lower, "upper": base.upper}  # a limit not given: the study's
    for key in limits:
        value = values.get(key, limits[key])
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{where}: {key} must be a number of °C, got {value!r}")
        limits[key] = float(value)
    basis = values.get("basis", "air")
    try:
        return ComfortBand(limits["lower"], limits["upper"], basis)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None
