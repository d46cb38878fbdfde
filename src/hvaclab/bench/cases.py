"""
A sweep's case: a scenario and one controller, and its stable id.

A case is one closed-loop run of a campaign: a weather period (:class:`WeatherSpec`, read when
the case runs), a house, a unit (the base unit scaled by ``unit_scale``,
:func:`scaled_heat_pump`), the unit's modes, a controller and its settings, a forecast error, a
seed and, optionally, the home around the unit (a tariff, PV, a battery: their command-line
spellings). :meth:`Case.scenario` is the :class:`~hvaclab.sim.scenario.Scenario` it runs.

A case's id is the first 16 hex digits of the SHA-256 of its canonical settings
(:meth:`Case.settings`): JSON with sorted keys, numbers as floats where the setting is a
float, house and unit given as their differences from hvaclab's defaults (so a preset and the
same values written inline share an id), weather files as absolute paths, and only the
settings of the case's own controller. The modes and the home enter the settings only when a
case has them (heating, a tariff, PV or a battery), so the ids of cooling cases without a home
are those they had before. The id does not include the hvaclab version (stored beside each
result instead), so an upgrade resumes a campaign instead of restarting it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

from hvaclab.comfort import ComfortBand, default_band
from hvaclab.control import reference_id, spec
from hvaclab.home.battery import parse_battery
from hvaclab.home.home import Home
from hvaclab.home.pv import parse_pv
from hvaclab.home.tariff import parse_tariff
from hvaclab.io import HASH_DIGITS, settings_hash
from hvaclab.plant.heat_pump import HeatPumpParams
from hvaclab.plant.house import HouseParams
from hvaclab.sim.forecast import ForecastSpec
from hvaclab.sim.scenario import Scenario
from hvaclab.weather import Weather, load_weather
from hvaclab.weather.synthetic import CLIMATES, synthetic_profile

__all__ = [
    "HOURS_DEFAULT",
    "ID_DIGITS",
    "SCALED_FIELDS",
    "SETTINGS_SCHEMA",
    "Case",
    "WeatherSpec",
    "differences",
    "scaled_heat_pump",
]

#: Version of the canonical settings; part of every id (bump it only to invalidate all ids).
SETTINGS_SCHEMA = 2  # 2: a warm-up before every period (its results differ from 1's)
#: Hex digits of SHA-256 kept in an id (64 bits: no collision in any realistic store).
ID_DIGITS = HASH_DIGITS
#: Length of a weather period when none is given. [h]
HOURS_DEFAULT = 48.0
#: HeatPumpParams fields multiplied by ``unit_scale``.
SCALED_FIELDS = (
    "displacement",
    "ua_evap",
    "ua_cond",
    "airflow_in",
    "airflow_out",
    "power_fan_in",
    "power_fan_out",
)


def _frozen(value):
    """Lists to tuples and dicts to sorted pairs, recursively (hashable, order-free)."""
    if isinstance(value, dict):
        return tuple(sorted((k, _frozen(v)) for k, v in value.items()))
    if isinstance(value, list | tuple):
        return tuple(_frozen(v) for v in value)
    return value


def _thawed(pairs) -> dict:
    """Inverse of :func:`_frozen` for a settings table (tuples stay tuples)."""
    return {k: (_thawed(v) if _is_pairs(v) else v) for k, v in pairs}


def _is_pairs(value) -> bool:
    return (
        isinstance(value, tuple)
        and len(value) > 0
        and all(isinstance(p, tuple) and len(p) == 2 and isinstance(p[0], str) for p in value)
    )


def _table(pairs) -> dict:
    """A settings table of sorted pairs as a JSON object (empty: ``{}``)."""
    return {k: _jsonable(v) for k, v in pairs}


def _jsonable(value):
    """A frozen value as JSON: sorted pairs as an object, tuples as arrays."""
    if _is_pairs(value):
        return {k: _jsonable(v) for k, v in value}
    if isinstance(value, tuple | list):
        return [_jsonable(v) for v in value]
    return value


def differences(params) -> dict[str, Any]:
    """
    The fields of a parameter dataclass that differ from its defaults.

    Parameters
    ----------
    params : HouseParams or HeatPumpParams
        The parameters.

    Returns
    -------
    dict
        By field name, in sorted order; an int where the default is a float is written as a
        float (``120`` and ``120.0`` are one setting). The canonical form of a house or unit
        in a case's settings: a preset and the same values inline give the same table.
    """
    defaults = type(params)()
    out: dict[str, Any] = {}
    for name in sorted(f.name for f in dataclasses.fields(params)):
        value, default = getattr(params, name), getattr(defaults, name)
        if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if value != default:
            out[name] = _jsonable(value)
    return out


@dataclass(frozen=True)
class WeatherSpec:
    """Where a case's weather comes from."""

    name: str | None = None
    """A bundled or synthetic profile name (exactly one of `name` and `file` is set)."""
    file: str | None = None
    """Absolute path of an ``.epw`` or ``.csv`` file."""
    start: str | None = None
    """First day ``MM-DD`` (00:00 local); ``None``: the first stamp."""
    hours: float = HOURS_DEFAULT
    """Length of the period. [h]"""

    @property
    def label(self) -> str:
        """Short label for tables: the name or the file's stem, then ``@start`` if given."""
        base = self.name if self.name is not None else Path(str(self.file)).stem
        base += f"@{self.start}" if self.start else ""
        return base if self.hours == HOURS_DEFAULT else f"{base}/{self.hours:g}h"

    def settings(self) -> dict:
        """Canonical settings (part of the case id)."""
        source = {"name": self.name} if self.name is not None else {"file": self.file}
        return {**source, "start": self.start, "hours": self.hours}

    def load(self) -> Weather:
        """
        The weather period (synthetic, bundled or read from the file).

        Raises
        ------
        WeatherError, InputFileError
            If the file is missing, unreadable or the period is not in it.
        """
        return self.cut(self.source())

    def cut(self, source: Weather) -> Weather:
        """The period, from :meth:`source`'s data already read."""
        return source.select(self.start, self.hours)

    def source(self) -> Weather:
        """All of the weather data the period is cut from (for its warm-up)."""
        if self.name is not None and self.name in CLIMATES:
            return synthetic_profile(self.name)
        return load_weather(self.name if self.name is not None else str(self.file))


def scaled_heat_pump(params: HeatPumpParams, scale: float) -> HeatPumpParams:
    """
    A unit ``scale`` times the size of ``params``.

    Parameters
    ----------
    params : HeatPumpParams
        The base unit.
    scale : float
        Size factor. [-]

    Returns
    -------
    HeatPumpParams
        Displacement, both coil conductances, both nominal air flows and both fan powers
        multiplied by ``scale`` (:data:`SCALED_FIELDS`); speeds, efficiencies, time constants,
        standby power and controls unchanged.

    Notes
    -----
    Scaling the swept volume, the coils' UA and their air flows together keeps the specific
    quantities (UA per air flow, refrigerant flow per UA) and hence the cycle's temperatures:
    capacity and compressor power scale by about ``scale`` and the COP stays about the same.
    The coils' thermal lags (``tau_evap``, ``tau_cond``) are kept, as for a family of units
    built on one platform.
    """
    return params.replace(**{name: getattr(params, name) * scale for name in SCALED_FIELDS})


def _comfort_settings(band: ComfortBand) -> dict:
    """The band's part of a case's canonical settings.

    An air band keeps its former form, so case ids of existing stores do not change.
    """
    out: dict = {"lower": band.lower, "upper": band.upper}
    if band.basis != "air":
        out["basis"] = band.basis
    return out


@dataclass(frozen=True)
class Case:
    """One closed-loop run of a campaign: a scenario (:meth:`scenario`) and one controller."""

    weather: WeatherSpec
    """The weather period (read when the case runs)."""
    house: str = "default"
    """House label: the preset's name, or ``custom-<hash>`` for an inline table."""
    house_params: HouseParams = field(default_factory=HouseParams)
    """The house."""
    base_unit: HeatPumpParams = field(default_factory=HeatPumpParams)
    """The unit before scaling (the campaign's ``[heat_pump]``)."""
    unit_scale: float = 1.0
    """Size of the unit relative to the base unit (:func:`scaled_heat_pump`). [-]"""
    controller: str = field(default_factory=reference_id)
    """Controller id (default: the registry's reference controller)."""
    controller_settings: Mapping[str, Any] = field(default_factory=dict)
    """Settings of this controller (arrays held as tuples)."""
    forecast_rmse: float = 0.0
    """RMSE of the noisy temperature forecast far ahead; 0 is the perfect forecast. [K]"""
    seed: int = 0
    """Seed of the controller and of the forecast errors."""
    dt: float = 10.0
    """Plant step. [s]"""
    comfort: ComfortBand = field(default_factory=default_band)
    """Comfort definition."""
    warmup_hours: float = 24.0
    """Warm-up before the period, run with the same controller, outside the KPIs. [h]"""
    modes: tuple[str, ...] = ("cool",)
    """The unit's modes (``("heat",)`` heats; the scenario's :attr:`~Scenario.modes`)."""
    tariff: str = ""
    """The home's tariff as ``--tariff`` spells it (files as absolute paths); empty: none."""
    pv: str = ""
    """The home's PV as ``--pv`` spells it (``KWP[:TILT[:AZIMUTH]]``); empty: none."""
    battery: str = ""
    """The home's battery as ``--battery`` spells it (``KWH[:KW]``); empty: none."""

    def __post_init__(self) -> None:
        # One form whatever the spelling (lists or tuples, key order): the controller gets
        # the same values and the id the same JSON.
        settings = _thawed(_frozen(dict(self.controller_settings)))
        object.__setattr__(self, "controller_settings", settings)
        object.__setattr__(self, "modes", tuple(self.modes))  # a list is the same modes

    def __hash__(self) -> int:
        return hash(self.id)

    def settings(self) -> dict:
        """Canonical settings: everything that determines the run (its id is their hash)."""
        out = self._base_settings()
        if self.modes != ("cool",):
            out["modes"] = list(self.modes)
        if self.has_home:
            out["home"] = {"tariff": self.tariff, "pv": self.pv, "battery": self.battery}
        return out

    @property
    def has_home(self) -> bool:
        """Whether the case runs a home around the unit (a tariff, PV or a battery)."""
        return bool(self.tariff or self.pv or self.battery)

    def home(self) -> Home | None:
        """The home of the case's tariff, PV and battery (None without any); BDEW's base load."""
        if not self.has_home:
            return None
        return Home(
            tariff=parse_tariff(self.tariff) if self.tariff else None,
            pv=parse_pv(self.pv) if self.pv else None,
            battery=parse_battery(self.battery) if self.battery else None,
        )

    def _base_settings(self) -> dict:
        return {
            "schema": SETTINGS_SCHEMA,
            "weather": self.weather.settings(),
            "house": differences(self.house_params),
            "heat_pump": differences(self.base_unit),
            "unit_scale": self.unit_scale,
            "controller": self.controller,
            "controller_settings": _table(_frozen(dict(self.controller_settings))),
            "forecast_rmse": self.forecast_rmse,
            "seed": self.seed,
            "dt": self.dt,
            "comfort": _comfort_settings(self.comfort),
            "warmup_hours": self.warmup_hours,
        }

    @cached_property
    def id(self) -> str:
        """Stable id: hash of :meth:`settings`."""
        return settings_hash(self.settings())

    @cached_property
    def plant_key(self) -> str:
        """Hash of what determines the plant: weather, house, unit, step.

        The identification is shared by all cases with the same key.
        """
        s = self.settings()
        keys = ("weather", "house", "heat_pump", "unit_scale", "dt", "warmup_hours", "modes")
        return settings_hash({k: s[k] for k in keys if k in s})

    @property
    def cools_only(self) -> bool:
        """Whether the unit only cools (a shared identification serves it)."""
        return self.modes == ("cool",)

    @property
    def tariff_label(self) -> str:
        """The tariff for tables: a preset's or constant's spelling, a file's stem."""
        if not self.tariff:
            return ""
        kind, _, rest = self.tariff.partition(":")
        if kind == "dayahead" or self.tariff.endswith(".toml"):
            return Path(rest if kind == "dayahead" else self.tariff).stem
        return self.tariff

    @property
    def models_needed(self) -> frozenset[str]:
        """The designs the driver identifies for the controller (its spec's design), or none.

        None for a case that heats: its run designs each mode's models itself, on the worker.
        """
        name = spec(self.controller).design
        return frozenset() if name is None or not self.cools_only else frozenset({name})

    @property
    def heat_pump(self) -> HeatPumpParams:
        """The unit the case runs: the base unit scaled by :attr:`unit_scale`."""
        return scaled_heat_pump(self.base_unit, self.unit_scale)

    @property
    def forecast(self) -> ForecastSpec:
        """The controller's forecast: perfect for ``forecast_rmse = 0``, else noisy."""
        if self.forecast_rmse == 0.0:
            return ForecastSpec("perfect")
        return ForecastSpec("noisy", self.forecast_rmse)

    def scenario(self, source: Weather | None = None) -> Scenario:
        """
        The scenario the case runs (its controller aside).

        Parameters
        ----------
        source : Weather, optional
            The weather data the period is cut from, already read (:meth:`WeatherSpec.source`;
            a sweep reads it once per plant); by default read now.

        Returns
        -------
        Scenario
            The period and the data before it for the warm-up, the house, the scaled unit,
            the band, the step, the warm-up, the forecast and the seed.

        Raises
        ------
        WeatherError, InputFileError
            If the weather file is missing, unreadable or the period is not in it.
        """
        source = source if source is not None else self.weather.source()
        return Scenario(
            weather=self.weather.cut(source),
            house=self.house_params,
            heat_pump=self.heat_pump,
            band=self.comfort,
            dt=self.dt,
            warmup_hours=self.warmup_hours,
            warmup_source=source,
            forecast=self.forecast,
            seed=self.seed,
            home=self.home(),
            modes=self.modes,
        )
