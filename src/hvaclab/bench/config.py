"""
Benchmark settings from a TOML file, checked strictly.

An unknown section or key, or a value out of range, is a :class:`~hvaclab.errors.ConfigError`
naming it.

Example::

    [house]
    floor_area = 150.0
    u_wall = 0.6

    [heat_pump]
    ua_cond = 1800.0

    [comfort]                # or name = "en16798-1-ii" (hvaclab.comfort.COMFORT_DEFINITIONS)
    lower = 23.0             # the cooling season's band (or a [comfort.cooling] table)
    upper = 26.0
    basis = "air"            # or "operative"

    [comfort.heating]        # the heating season's band (default 20-25 °C)
    lower = 20.0
    upper = 24.0

    [changeover]             # a unit that heats and cools
    modes = "heat,cool"      # or "cool", "heat"; default: what the period calls for
    deadband = 2.0           # K
    min_hours = 1.0          # h

    [controllers.pi-hysteresis]
    kp = 0.9

    [controllers.mpc]
    weight_mv = 5.0

    [tariff]                 # the home around the unit (hvaclab.home): any of these sections
    preset = "ontario-ulo"   # or constant, dayahead = "FILE.csv", default + [[tariff.periods]]
    demand_charge = 9.0

    [pv]
    kwp = 5.0

    [battery]
    capacity = 10.0          # [kWh]; power_charge, power_discharge [W], efficiencies, SOC limits

    [home]
    base_load = "h25:3500"   # or "none", "FILE.csv"
    objective = "cost"       # or "co2", "energy", "cost:0.7,co2:0.3"

    [events]
    file = "events.csv"      # demand-response windows; heartbeat, ttl [s], silent_after_hours
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from hvaclab.comfort import (
    HEATING_DEFINITIONS,
    ComfortBand,
    default_band,
    seasonal_comfort_from_table,
)
from hvaclab.control import registered
from hvaclab.control.changeover import ChangeoverSettings, check_modes
from hvaclab.control.registry import check_settings
from hvaclab.design.seasons import auto_modes
from hvaclab.errors import ConfigError
from hvaclab.home.base_load import BaseLoad, parse_base_load
from hvaclab.home.battery import BatteryParams
from hvaclab.home.events import EventSchedule, read_events
from hvaclab.home.home import Home
from hvaclab.home.objective import Objective, parse_objective
from hvaclab.home.pv import PVParams
from hvaclab.home.tariff import Tariff, tariff_from_table
from hvaclab.io import read_toml
from hvaclab.plant.heat_pump import HeatPumpParams
from hvaclab.plant.house import HouseParams
from hvaclab.sim.scenario import Scenario
from hvaclab.units import SECONDS_PER_HOUR
from hvaclab.weather import Weather

SECTIONS = ("house", "heat_pump", "comfort", "changeover", "controllers", "tariff", "pv",
            "battery", "home", "events")  # fmt: skip
#: Keys of ``[home]`` and ``[events]``.
HOME_KEYS = ("base_load", "objective")
EVENT_KEYS = ("file", "heartbeat", "ttl", "silent_after_hours")


@dataclass(frozen=True)
class BenchmarkConfig:
    """Plant and controller settings of a benchmark."""

    house: HouseParams = field(default_factory=HouseParams)
    """The house."""
    heat_pump: HeatPumpParams = field(default_factory=HeatPumpParams)
    """The unit."""
    band: ComfortBand = field(default_factory=default_band)
    """Comfort band (KPIs, and the controllers that use one); the cooling season's."""
    controllers: dict = field(default_factory=dict)
    """Settings per controller id (passed to :func:`hvaclab.design.build`)."""
    heating_band: ComfortBand = field(default_factory=lambda: HEATING_DEFINITIONS["study"])
    """The heating season's band."""
    changeover: ChangeoverSettings = field(default_factory=ChangeoverSettings)
    """The changeover's deadband and minimum time."""
    modes: tuple[str, ...] | None = None
    """The modes the unit runs in; None: those the period calls for
    (:func:`hvaclab.design.seasons.auto_modes`)."""
    tariff: Tariff | None = None
    """The home's tariff."""
    pv: PVParams | None = None
    """The home's rooftop PV."""
    battery: BatteryParams | None = None
    """The home's battery."""
    base_load: BaseLoad | None = field(default_factory=BaseLoad)
    """The household's base load, when the run has a home (None: the unit alone)."""
    events: EventSchedule | None = None
    """Demand-response events."""
    objective: Objective | None = None
    """What the grid-aware controllers minimise (None: the bill with a tariff)."""

    def home(self) -> Home | None:
        """The home of these settings: None without a tariff, PV, a battery or events."""
        if all(part is None for part in (self.tariff, self.pv, self.battery, self.events)):
            return None
        return Home(
            tariff=self.tariff, pv=self.pv, base_load=self.base_load, battery=self.battery,
            events=self.events, objective=self.objective,
        )  # fmt: skip

    def scenario(self, weather: Weather, **fields) -> Scenario:
        """
        The scenario of these settings on a weather period.

        Parameters
        ----------
        weather : Weather
            The period.
        **fields
            The scenario's other fields (``dt``, ``warmup_hours``, ``warmup_source``,
            ``forecast``, ``seed``).
        """
        if "modes" not in fields:
            fields["modes"] = self.modes or auto_modes(weather, self.heat_pump)
        return Scenario(weather, self.house, self.heat_pump, self.band,
                        heating_band=self.heating_band, changeover=self.changeover,
                        home=self.home(), **fields)  # fmt: skip


def _build(cls, values: dict, section: str, path: Path):
    _keys(values, tuple(sorted(f.name for f in dataclasses.fields(cls))), section, path)
    try:
        return cls(**values)
    except (ConfigError, TypeError) as exc:
        raise ConfigError(f"{path}: [{section}] {exc}") from None


def load_config(path) -> BenchmarkConfig:
    """
    Read and validate a benchmark TOML file.

    Raises
    ------
    InputFileError
        The file is missing or unreadable.
    ConfigError
        Invalid TOML, an unknown section or key, or a bad value.
    """
    path = Path(path)
    data = read_toml(path, "config file")
    unknown = sorted(set(data) - set(SECTIONS))
    if unknown:
        raise ConfigError(f"{path}: unknown section(s) {unknown}; expected some of {SECTIONS}")
    controllers = data.get("controllers", {})
    if not isinstance(controllers, dict) or not all(
        isinstance(v, dict) for v in controllers.values()
    ):
        raise ConfigError(f"{path}: [controllers.<id>] sections must be tables of settings")

    bad_ids = sorted(set(controllers) - set(registered()))
    if bad_ids:
        raise ConfigError(f"{path}: unknown controller(s) {bad_ids} in [controllers]")
    for cid, settings in controllers.items():  # names checked before any work
        try:
            check_settings(cid, settings)
        except ConfigError as exc:
            raise ConfigError(f"{path}: [controllers.{cid}] {exc}") from None
    band, heating = seasonal_comfort_from_table(data.get("comfort", {}), f"{path}: [comfort]")
    changeover = dict(data.get("changeover", {}))
    if not isinstance(data.get("changeover", {}), dict):
        raise ConfigError(f"{path}: [changeover] must be a table")
    modes = changeover.pop("modes", None)
    try:
        modes = check_modes(modes, "[changeover] modes") if modes is not None else None
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    home = data.get("home", {})
    _keys(home, HOME_KEYS, "home", path)
    base = path.parent
    return BenchmarkConfig(
        house=_build(HouseParams, data.get("house", {}), "house", path),
        heat_pump=_build(HeatPumpParams, data.get("heat_pump", {}), "heat_pump", path),
        band=band,
        controllers=controllers,
        tariff=(
            tariff_from_table(data["tariff"], f"{path}: [tariff]", base)
            if "tariff" in data
            else None
        ),
        pv=_build(PVParams, data["pv"], "pv", path) if "pv" in data else None,
        battery=_build(BatteryParams, data["battery"], "battery", path)
        if "battery" in data
        else None,
        base_load=parse_base_load(str(home.get("base_load", "h25")), base),
        events=_events(data["events"], path) if "events" in data else None,
        objective=parse_objective(str(home["objective"])) if "objective" in home else None,
        heating_band=heating,
        changeover=_build(ChangeoverSettings, changeover, "changeover", path),
        modes=modes,
    )


def _keys(table, keys: tuple[str, ...], section: str, path: Path) -> None:
    if not isinstance(table, dict):
        raise ConfigError(f"{path}: [{section}] must be a table")
    unknown = sorted(set(table) - set(keys))
    if unknown:
        raise ConfigError(
            f"{path}: unknown key(s) {unknown} in [{section}]; expected some of {sorted(keys)}"
        )


def _events(table, path: Path) -> EventSchedule:
    """``[events]``: the schedule file (relative to the config) and its source's timing."""
    _keys(table, EVENT_KEYS, "events", path)
    if "file" not in table:
        raise ConfigError(f'{path}: [events] needs file = "EVENTS.csv"')
    options = {k: table[k] for k in ("heartbeat", "ttl") if k in table}
    if "silent_after_hours" in table:
        hours = table["silent_after_hours"]
        if not isinstance(hours, int | float) or isinstance(hours, bool):
            raise ConfigError(f"{path}: [events] silent_after_hours must be a number")
        options["silent_after"] = float(hours) * SECONDS_PER_HOUR
    try:
        return read_events(path.parent / str(table["file"]), **options)
    except TypeError as exc:
        raise ConfigError(f"{path}: [events] {exc}") from None
