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

Heating season (:data:`HEATING_DEFINITIONS`, a unit that heats): each named definition has a
winter band beside its summer one. EN 16798-1:2019 Table B.2 gives, for residential living
spaces at about 1.0 clo and 1.2 met, the lowest operative temperature a heating system is
designed for, I 21.0, II 20.0, III 18.0 °C (PMV -0.2, -0.5, -0.7; the same table's cooling
maxima 25.5, 26.0, 27.0 °C are the summer bands' upper limits); annex B's ranges for the
energy calculation cap heating at 25.0 °C in all three categories. The study has no winter
band: its definition takes category II's heating range, 20-25 °C, read on the air temperature
as the study reads its own. A :class:`SeasonalComfort` holds the two bands of a run that heats
and cools; its :attr:`~SeasonalComfort.year` band (the heating band's lower limit to the
cooling band's upper) is what such a run is scored on: too cold below the one, too warm above
the other.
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


_EN_HEAT = (
    "EN 16798-1:2019 Table B.2 (minimum for heating, about 1.0 clo) and annex B's heating "
    "range (25 °C maximum), residential living spaces, category"
)

#: The heating-season band of each named definition (a unit that heats).
HEATING_DEFINITIONS: dict[str, ComfortBand] = {
    "study": ComfortBand(
        20.0, 25.0, "air", "study",
        "EN 16798-1:2019 category II's heating range read on air temperature (the study has "
        "no winter band)",
    ),
    "en16798-1-i": ComfortBand(21.0, 25.0, "operative", "en16798-1-i", f"{_EN_HEAT} I"),
    "en16798-1-ii": ComfortBand(20.0, 25.0, "operative", "en16798-1-ii", f"{_EN_HEAT} II"),
    "en16798-1-iii": ComfortBand(18.0, 25.0, "operative", "en16798-1-iii", f"{_EN_HEAT} III"),
}  # fmt: skip


@dataclass(frozen=True)
class SeasonalComfort:
    """
    The two bands of a run whose unit heats and cools.

    The heating band applies to the controllers while they heat, the cooling band while they cool;
    the run is scored on :attr:`year`.

    Raises
    ------
    ConfigError
        If the bands are on different temperatures, or the heating band lies above the cooling
        band (either of its limits above the cooling band's).
    """

    heating: ComfortBand
    """The heating-season band."""
    cooling: ComfortBand
    """The cooling-season band."""

    def __post_init__(self) -> None:
        for name in ("heating", "cooling"):
            if not isinstance(getattr(self, name), ComfortBand):
                raise ConfigError(f"the {name} band must be a ComfortBand")
        check_season_bands(self.heating, self.cooling)

    @property
    def year(self) -> ComfortBand:
        """The band a run that heats and cools is scored on.

        From the heating band's lower limit to the cooling band's upper limit: below it too cold
        whatever the season's clothing, above it too warm.
        """
        h, c = self.heating, self.cooling
        name = h.name if h.name == c.name else ""
        return ComfortBand(
            h.lower, c.upper, c.basis, name,
            f"heating {h.lower:g}-{h.upper:g} °C and cooling {c.lower:g}-{c.upper:g} °C "
            f"({c.source or h.source or 'user-defined'})",
        )  # fmt: skip

    def band(self, mode: str) -> ComfortBand:
        """The band of a mode (``"heat"`` or ``"cool"``)."""
        if mode not in ("heat", "cool"):
            raise ConfigError(f"mode {mode!r} has no band; expected 'heat' or 'cool'")
        return self.heating if mode == "heat" else self.cooling

    def to_dict(self) -> dict[str, object]:
        """For ``kpis.json``: both bands and the year's."""
        return {
            "heating": self.heating.to_dict(),
            "cooling": self.cooling.to_dict(),
            "year": self.year.to_dict(),
        }


def check_season_bands(heating: ComfortBand, cooling: ComfortBand) -> None:
    """
    A :class:`ConfigError` unless a heating band can go with a cooling band.

    Both must be on the same temperature (air or operative), and the heating band must not lie
    above the cooling band: its lower limit at most the cooling band's lower limit, its upper
    at most the cooling band's upper.
    """
    if heating.basis != cooling.basis:
        raise ConfigError(
            f"the heating band is on {heating.basis} temperature and the cooling band on "
            f"{cooling.basis}: both must be on the same"
        )
    if heating.lower > cooling.lower or heating.upper > cooling.upper:
        raise ConfigError(
            f"the heating band {heating.lower:g}-{heating.upper:g} °C lies above the cooling "
            f"band {cooling.lower:g}-{cooling.upper:g} °C; a heating band's limits must not "
            "exceed the cooling band's"
        )


def heating_definition(name: str) -> ComfortBand:
    """
    The heating-season band of a named definition.

    Raises
    ------
    ConfigError
        For an unknown name; the message lists the known ones.
    """
    if name not in HEATING_DEFINITIONS:
        raise ConfigError(
            f"unknown comfort definition {name!r}; expected one of "
            f"{', '.join(HEATING_DEFINITIONS)}"
        )
    return HEATING_DEFINITIONS[name]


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
    return _band_of_limits(values, default_band(), values.get("basis", "air"), where)


def _band_of_limits(values: dict, base: ComfortBand, basis: object, where: str) -> ComfortBand:
    """A band from a table's ``lower`` and ``upper`` (each defaulting to ``base``'s)."""
    limits = {"lower": base.lower, "upper": base.upper}  # a limit not given: the base's
    for key in limits:
        value = values.get(key, limits[key])
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{where}: {key} must be a number of °C, got {value!r}")
        limits[key] = float(value)
    try:
        return ComfortBand(limits["lower"], limits["upper"], basis)  # type: ignore[arg-type]
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None


#: The season sub-tables a ``[comfort]`` table may hold (``[comfort.heating]``, ...).
SEASON_KEYS = ("heating", "cooling")


def seasonal_comfort_from_table(
    values: object, where: str = "[comfort]"
) -> tuple[ComfortBand, ComfortBand]:
    """
    The cooling and heating bands of a TOML ``[comfort]`` table.

    ``name = "en16798-1-ii"`` gives both of a named definition (:data:`COMFORT_DEFINITIONS`,
    :data:`HEATING_DEFINITIONS`); otherwise the cooling band is the table's own ``lower`` and
    ``upper`` (:func:`comfort_from_table`) or its ``[comfort.cooling]`` sub-table's, the
    heating band its ``[comfort.heating]`` sub-table's ``lower`` and ``upper`` (each defaulting
    to the study's heating range, 20 and 25 °C), both on the table's ``basis``. Whether the two
    go together (:func:`check_season_bands`) is checked where a run heats and cools.

    Returns
    -------
    cooling, heating : ComfortBand

    Raises
    ------
    ConfigError
        Naming the table and the bad key or value.
    """
    if not isinstance(values, dict):
        raise ConfigError(f"{where} must be a table")
    seasons = {key: values[key] for key in SEASON_KEYS if key in values}
    rest = {key: value for key, value in values.items() if key not in SEASON_KEYS}
    if "name" in rest and seasons:
        raise ConfigError(f"{where}: give either name or heating/cooling tables, not both")
    if "cooling" in seasons and ({"lower", "upper"} & set(rest)):
        raise ConfigError(f"{where}: give the cooling band's limits once (lower/upper or "
                          "[comfort.cooling])")  # fmt: skip
    if "cooling" in seasons:
        rest_basis = {k: v for k, v in rest.items() if k == "basis"}
        basis_band = comfort_from_table(rest_basis, where)  # checks the basis
        table = _season_table(seasons["cooling"], f"{where}.cooling")
        cooling = _band_of_limits(table, default_band(), basis_band.basis, f"{where}.cooling")
    else:
        cooling = comfort_from_table(rest, where)
    if "name" in rest:
        return cooling, heating_definition(rest["name"])
    table = _season_table(seasons.get("heating", {}), f"{where}.heating")
    base = HEATING_DEFINITIONS["study"]
    if not table and cooling.basis == base.basis:
        return cooling, base
    return cooling, _band_of_limits(table, base, cooling.basis, f"{where}.heating")


def _season_table(values: object, where: str) -> dict:
    if not isinstance(values, dict):
        raise ConfigError(f"{where} must be a table")
    unknown = sorted(set(values) - {"lower", "upper"})
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {unknown}; expected lower and upper")
    return values
