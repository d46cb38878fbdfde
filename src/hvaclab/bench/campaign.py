"""
Sweep campaigns: the TOML file, its expansion into cases, and each case's stable id.

A campaign is a list of cases. Each case is one closed-loop run: a weather period, a house, a
unit (the base unit scaled by ``unit_scale``), a controller, a forecast error and a seed. The
file gives them as axes expanded to their product (``[axes]``), as explicit cases
(``[[cases]]``), or both::

    [campaign]
    name = "climates"          # label stored with every result (default: the file's stem)
    dt = 10.0                  # plant step [s]
    timeseries = false         # also keep each run's time series (Parquet)
    batch_size = 0             # cases per Dask task; 0 chooses one
    warmup = 24.0              # [h] before each period, same controller, outside the KPIs

    [axes]                     # every key optional; the defaults are shown
    weather = ["tirana-2023-07"]          # names, files, or {file = "x.epw", start = "07-15"}
    house = ["default"]                   # presets (HOUSE_PRESETS, [houses.NAME]) or tables
    unit_scale = [1.0]                    # see scaled_heat_pump
    controllers = [...]                   # default: the seven of hvaclab benchmark
    forecast_rmse = [0.0]                 # [K]; 0 is the perfect forecast
    seeds = [0]

    [[cases]]                  # explicit cases: the same keys, singular, one value each
    weather = "hot-dry"
    controller = "<id>"                   # a registered controller id
    forecast_rmse = 1.0
    seed = 4

    [houses.leaky]             # a named house: HouseParams fields
    air_changes = 1.5

    [heat_pump]                # the base unit: HeatPumpParams fields (before unit_scale)
    [comfort]                  # lower, upper [°C], basis ("air"), or name = "en16798-1-ii"
    [controllers.mpc]          # settings per controller id, as in hvaclab benchmark

Every unknown section or key is a :class:`~hvaclab.errors.ConfigError` that names it.

A case's id is the first 16 hex digits of the SHA-256 of its canonical settings
(:meth:`Case.settings`): JSON with sorted keys, numbers as floats where the setting is a
float, house and unit given as their differences from hvaclab's defaults (so a preset and the
same values written inline share an id), weather files as absolute paths, and only the
settings of the case's own controller. The id does not include the hvaclab version (stored
beside each result instead), so an upgrade resumes a campaign instead of restarting it.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import os
import tomllib
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

from hvaclab.bench.benchmark import default_controllers
from hvaclab.bench.config import BenchmarkConfig
from hvaclab.comfort import ComfortBand, comfort_from_table, default_band
from hvaclab.control import reference_id, registered, spec
from hvaclab.control.registry import check_settings
from hvaclab.errors import ConfigError
from hvaclab.io import HASH_DIGITS, read_toml, settings_hash
from hvaclab.plant.heat_pump import HeatPumpParams
from hvaclab.plant.house import HOUSE_PRESETS, HouseParams
from hvaclab.ranges import check_step, check_warmup
from hvaclab.weather import bundled_names, load_weather
from hvaclab.weather.core import _parse_month_day, with_warmup
from hvaclab.weather.synthetic import CLIMATES, synthetic_names, synthetic_profile

#: Version of the canonical settings; part of every id (bump it only to invalidate all ids).
SETTINGS_SCHEMA = 2  # 2: a warm-up before every period (its results differ from 1's)
#: Hex digits of SHA-256 kept in an id (64 bits: no collision in any realistic store).
ID_DIGITS = HASH_DIGITS
#: Sections of a campaign file.
SECTIONS = ("campaign", "axes", "cases", "houses", "heat_pump", "comfort", "controllers")
#: Keys of [campaign].
CAMPAIGN_KEYS = ("name", "dt", "timeseries", "batch_size", "warmup")
#: Keys of [axes], and the matching key of an explicit case.
AXES = {
    "weather": "weather",
    "house": "house",
    "unit_scale": "unit_scale",
    "controllers": "controller",
    "forecast_rmse": "forecast_rmse",
    "seeds": "seed",
}
#: Keys of a weather table.
WEATHER_KEYS = ("name", "file", "start", "hours")
#: Length of a weather period when none is given. [h]
HOURS_DEFAULT = 48.0
#: Accepted range of ``unit_scale``. [-]
UNIT_SCALE_RANGE = (0.25, 4.0)
#: Accepted range of ``forecast_rmse`` (the noisy forecast's). [K]
FORECAST_RMSE_RANGE = (0.0, 10.0)
#: Longest plant step. [s]
DT_MAX = 600.0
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
    if _is_pairs(value):
        return {k: _jsonable(v) for k, v in value}
    if isinstance(value, tuple | list):
        return [_jsonable(v) for v in value]
    return value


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

    def load(self):
        """
        The weather period (synthetic, bundled or read from the file).

        Raises
        ------
        WeatherError, InputFileError
            If the file is missing, unreadable or the period is not in it.
        """

        if self.name is not None and self.name in CLIMATES:
            return synthetic_profile(self.name).select(self.start, self.hours)
        return self.source().select(self.start, self.hours)

    def source(self):
        """All of the weather data the period is cut from (for its warm-up)."""
        if self.name is not None and self.name in CLIMATES:
            return synthetic_profile(self.name)
        return load_weather(self.name if self.name is not None else self.file)

    def load_with_warmup(self, hours: float):
        """The period preceded by ``hours`` of warm-up (:func:`~hvaclab.weather.core.with_warmup`);
        returns ``(weather, how)``."""
        source = self.source()
        return with_warmup(source.select(self.start, self.hours), hours, source)


def scaled_heat_pump(params, scale: float):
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
    """The band's part of a case's canonical settings (an air band keeps its former form, so
    case ids of existing stores do not change)."""
    out: dict = {"lower": band.lower, "upper": band.upper}
    if band.basis != "air":
        out["basis"] = band.basis
    return out


@dataclass(frozen=True)
class Case:
    """One closed-loop run of a campaign."""

    weather: WeatherSpec
    """The weather period."""
    house: str = "default"
    """House label: the preset's name, or ``custom-<hash>`` for an inline table."""
    house_overrides: tuple = ()
    """Changes to the default HouseParams, as sorted ``(field, value)`` pairs."""
    heat_pump_overrides: tuple = ()
    """Changes to the default HeatPumpParams (before scaling), as sorted pairs."""
    unit_scale: float = 1.0
    """Size of the unit relative to the base unit (:func:`scaled_heat_pump`). [-]"""
    controller: str = field(default_factory=reference_id)
    """Controller id (default: the registry's reference controller)."""
    controller_settings: tuple = ()
    """Settings of this controller, as sorted pairs."""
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

    def settings(self) -> dict:
        """Canonical settings: everything that determines the run (its id is their hash)."""
        return {
            "schema": SETTINGS_SCHEMA,
            "weather": self.weather.settings(),
            "house": _table(self.house_overrides),
            "heat_pump": _table(self.heat_pump_overrides),
            "unit_scale": self.unit_scale,
            "controller": self.controller,
            "controller_settings": _table(self.controller_settings),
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
        """Hash of what determines the plant (weather, house, unit, step): the
        identification is shared by all cases with the same key."""
        s = self.settings()
        keys = ("weather", "house", "heat_pump", "unit_scale", "dt", "warmup_hours")
        return settings_hash({k: s[k] for k in keys})

    @property
    def models_needed(self) -> frozenset[str]:
        """The designs the controller needs (its spec's design), or none."""

        name = spec(self.controller).design
        return frozenset() if name is None else frozenset({name})

    @property
    def forecast(self) -> str:
        """Forecast spelling for :func:`~hvaclab.sim.forecast_provider`."""
        return "perfect" if self.forecast_rmse == 0.0 else f"noisy:{self.forecast_rmse!r}"

    def house_params(self):
        """The house (:class:`~hvaclab.plant.house.HouseParams`)."""

        return HouseParams(**dict(self.house_overrides))

    def heat_pump_params(self):
        """The scaled unit (:class:`~hvaclab.plant.heat_pump.HeatPumpParams`)."""

        return scaled_heat_pump(HeatPumpParams(**dict(self.heat_pump_overrides)),
                                self.unit_scale)  # fmt: skip

    def band(self):
        """The comfort definition (:class:`~hvaclab.comfort.ComfortBand`)."""
        return self.comfort

    def controller_config(self):
        """A BenchmarkConfig carrying this case's plant, band and controller settings."""

        return BenchmarkConfig(
            house=self.house_params(),
            heat_pump=self.heat_pump_params(),
            band=self.band(),
            controllers={self.controller: _thawed(self.controller_settings)},
        )


@dataclass(frozen=True)
class Campaign:
    """A named list of cases and how to run them."""

    name: str
    """Label stored with every result."""
    cases: tuple[Case, ...]
    """The cases, in file order (axes product first, the innermost axis varying fastest, then
    the explicit cases); duplicates (same id) kept once."""
    timeseries: bool = False
    """Also store each run's plant time series as Parquet."""
    batch_size: int = 0
    """Cases per Dask task; 0 lets the sweep choose."""
    source: str = ""
    """Where the campaign came from (a path, or ``"example"``)."""
    duplicates: int = field(default=0, compare=False)
    """How many cases were dropped as duplicates of earlier ones."""

    def limited(self, limit: int | None) -> Campaign:
        """The first ``limit`` cases (all if ``None``)."""
        if limit is None:
            return self
        if isinstance(limit, bool) or not isinstance(limit, int) or limit < 1:
            raise ConfigError(f"--limit {limit!r} must be a positive whole number")
        return dataclasses.replace(self, cases=self.cases[:limit])


# --- parsing -----------------------------------------------------------------------------


def _check_keys(table, allowed, where: str) -> None:
    if not isinstance(table, dict):
        raise ConfigError(f"{where} must be a table, got {type(table).__name__}")
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise ConfigError(
            f"unknown key(s) {', '.join(unknown)} in {where}; expected some of "
            f"{', '.join(allowed)}"
        )


def _number(value, where: str, low: float, high: float, *, low_open: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(f"{where} = {value!r} is not a number")
    ok = (low < value if low_open else low <= value) and value <= high
    if not ok:
        bracket = "(" if low_open else "["
        raise ConfigError(f"{where} = {value!r} is outside {bracket}{low:g}, {high:g}]")
    return float(value)


def _overrides(cls, values: dict, where: str) -> tuple:
    """Validated changes to a parameter dataclass's defaults, as sorted pairs."""
    fields = {f.name: f for f in dataclasses.fields(cls)}
    _check_keys(values, tuple(fields), where)
    defaults = cls()
    normal = {}
    for name, value in values.items():
        default = getattr(defaults, name)
        if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)  # 120 and 120.0 are the same setting, and the same id
        if value != default:
            normal[name] = value
    try:
        cls(**normal)
    except TypeError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    return tuple(sorted(normal.items()))


class _Parser:
    """Reads one campaign table (from a file or the built-in example)."""

    def __init__(self, data: dict, where: str, base: Path):

        self.where, self.base = where, base
        self.default_controllers = default_controllers()
        self.registered = registered()
        _check_keys(data, SECTIONS, f"{where} (sections)")
        self.data = data
        head = data.get("campaign", {})
        _check_keys(head, CAMPAIGN_KEYS, f"{where} [campaign]")
        self.name = head.get("name", Path(where).stem)
        if not isinstance(self.name, str) or not self.name.strip():
            raise ConfigError(f"{where} [campaign] name must be a non-empty string")
        self.dt = _number(head.get("dt", 10.0), f"{where} [campaign] dt", 0.0, DT_MAX,
                          low_open=True)  # fmt: skip
        self.timeseries = head.get("timeseries", False)
        if not isinstance(self.timeseries, bool):
            raise ConfigError(f"{where} [campaign] timeseries must be true or false")
        try:
            self.warmup = check_warmup(head.get("warmup", 24.0), self.dt)
        except ConfigError as exc:
            raise ConfigError(f"{where} [campaign] warmup: {exc}") from None
        self.batch_size = head.get("batch_size", 0)
        if (
            isinstance(self.batch_size, bool)
            or not isinstance(self.batch_size, int)
            or (self.batch_size < 0)
        ):
            raise ConfigError(f"{where} [campaign] batch_size must be a whole number >= 0")
        self.heat_pump = _overrides(HeatPumpParams, data.get("heat_pump", {}),
                                    f"{where} [heat_pump]")  # fmt: skip
        self.band = comfort_from_table(data.get("comfort", {}), f"{where} [comfort]")
        controllers = data.get("controllers", {})
        _check_keys(controllers, self.registered, f"{where} [controllers]")
        for cid, settings in controllers.items():
            if not isinstance(settings, dict):
                raise ConfigError(f"{where} [controllers.{cid}] must be a table of settings")
        for cid, settings in controllers.items():  # names checked before any case runs
            try:
                check_settings(cid, settings)
            except ConfigError as exc:
                raise ConfigError(f"{where} [controllers.{cid}]: {exc}") from None
        self.controller_settings = {cid: _frozen(s) for cid, s in controllers.items()}
        houses = data.get("houses", {})
        if not isinstance(houses, dict):
            raise ConfigError(f"{where} [houses] must hold tables [houses.NAME]")
        self.houses = {name: _overrides(HouseParams, values, f"{where} house preset {name!r}")
                       for name, values in HOUSE_PRESETS.items()}  # fmt: skip
        for name, values in houses.items():
            if name in HOUSE_PRESETS:
                raise ConfigError(f"{where} [houses.{name}] redefines a built-in house preset")
            self.houses[name] = _overrides(HouseParams, values, f"{where} [houses.{name}]")

    # -- one value of each axis -----------------------------------------------------------

    def weather(self, value, where: str) -> WeatherSpec:

        names = (*bundled_names(), *(n for n in synthetic_names() if n not in bundled_names()))
        table = value if isinstance(value, dict) else None
        if table is None:
            if not isinstance(value, str):
                raise ConfigError(f"{where}: weather {value!r} must be a name, path or table")
            table = {"name": value} if value in names else {"file": value}
        _check_keys(table, WEATHER_KEYS, f"{where} weather table")
        if ("name" in table) == ("file" in table):
            raise ConfigError(f"{where}: a weather table needs exactly one of name and file")
        start = table.get("start")
        if start is not None and not isinstance(start, str):
            raise ConfigError(f"{where}: weather start {start!r} must be a string 'MM-DD'")
        if start is not None:
            _parse_month_day(start, where)
        hours = _number(table.get("hours", HOURS_DEFAULT), f"{where} weather hours", 0.0,
                        24.0 * 366, low_open=True)  # fmt: skip
        check_step(self.dt, hours * 3600.0, f"{self.where} [campaign] dt")
        if "name" in table:
            if table["name"] not in names:
                raise ConfigError(
                    f"{where}: unknown weather {table['name']!r}; expected a profile "
                    f"({', '.join(names)}) or a file ending in .epw or .csv"
                )
            return WeatherSpec(name=table["name"], start=start, hours=hours)
        path = table["file"]
        if not isinstance(path, str) or Path(path).suffix.lower() not in (".epw", ".csv"):
            raise ConfigError(
                f"{where}: unknown weather {path!r}; expected a profile ({', '.join(names)}) "
                "or a file ending in .epw or .csv"
            )
        # Absolute, so the same relative name in two campaign folders is two settings.
        full = Path(path).expanduser()
        full = full if full.is_absolute() else self.base / full
        return WeatherSpec(file=os.path.abspath(full), start=start, hours=hours)

    def house(self, value, where: str) -> tuple[str, tuple]:

        if isinstance(value, str):
            if value not in self.houses:
                raise ConfigError(
                    f"{where}: unknown house {value!r}; expected a preset "
                    f"({', '.join(self.houses)}) or a table of HouseParams fields"
                )
            return value, self.houses[value]
        overrides = _overrides(HouseParams, value, f"{where} house")
        return f"custom-{settings_hash(_table(overrides), 6)}", overrides

    def unit_scale(self, value, where: str) -> float:

        scale = _number(value, f"{where} unit_scale", *UNIT_SCALE_RANGE)
        try:
            scaled_heat_pump(HeatPumpParams(**dict(self.heat_pump)), scale)
        except ConfigError as exc:
            raise ConfigError(
                f"{where}: unit_scale {scale:g} gives an invalid unit ({exc})"
            ) from None
        return scale

    def controller(self, value, where: str) -> str:
        if value not in self.registered:
            raise ConfigError(
                f"{where}: unknown controller {value!r}; expected one of "
                f"{', '.join(self.registered)}"
            )
        return value

    def forecast_rmse(self, value, where: str) -> float:
        return _number(value, f"{where} forecast_rmse", *FORECAST_RMSE_RANGE)

    def seed(self, value, where: str) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise ConfigError(f"{where}: seed {value!r} must be a whole number >= 0")
        return value

    # -- cases ----------------------------------------------------------------------------

    def case(self, values: dict, where: str) -> Case:
        house, house_overrides = values["house"]
        return Case(
            weather=values["weather"],
            house=house,
            house_overrides=house_overrides,
            heat_pump_overrides=self.heat_pump,
            unit_scale=values["unit_scale"],
            controller=values["controller"],
            controller_settings=self.controller_settings.get(values["controller"], ()),
            forecast_rmse=values["forecast_rmse"],
            seed=values["seed"],
            dt=self.dt,
            comfort=self.band,
            warmup_hours=self.warmup,
        )

    def parse_one(self, key: str, value, where: str):
        return getattr(self, key)(value, where)

    def defaults(self) -> dict:
        return {
            "weather": ["tirana-2023-07"],
            "house": ["default"],
            "unit_scale": [1.0],
            "controllers": list(self.default_controllers),
            "forecast_rmse": [0.0],
            "seeds": [0],
        }

    def cases(self) -> list[Case]:
        where = self.where
        out: list[Case] = []
        if "axes" not in self.data and "cases" not in self.data:
            raise ConfigError(f"{where}: no cases; give an [axes] table or [[cases]] tables")
        if "axes" in self.data:
            axes = self.data["axes"]
            _check_keys(axes, tuple(AXES), f"{where} [axes]")
            lists = {}
            for axis, default in self.defaults().items():
                values = axes.get(axis, default)
                if not isinstance(values, list) or not values:
                    raise ConfigError(f"{where} [axes] {axis} must be a non-empty list")
                key = AXES[axis]
                lists[key] = [self.parse_one(key, v, f"{where} [axes] {axis}") for v in values]
            for combo in itertools.product(*lists.values()):
                out.append(self.case(dict(zip(lists, combo, strict=True)), where))
        explicit = self.data.get("cases", [])
        if not isinstance(explicit, list):
            raise ConfigError(f"{where}: cases must be an array of tables [[cases]]")
        singular = {AXES[a]: d[0] for a, d in self.defaults().items()}
        singular["controller"] = None
        for i, table in enumerate(explicit):
            at = f"{where} [[cases]] #{i + 1}"
            _check_keys(table, tuple(singular), at)
            if "controller" not in table:
                raise ConfigError(f"{at}: missing key controller")
            values = {key: self.parse_one(key, table.get(key, default), at)
                      for key, default in singular.items()}  # fmt: skip
            out.append(self.case(values, at))
        return out


def parse_campaign(data: dict, where: str = "campaign", base: Path | None = None) -> Campaign:
    """
    A campaign from a parsed TOML table.

    Parameters
    ----------
    data : dict
        The TOML document.
    where : str
        Its name in messages (the file path).
    base : Path, optional
        Folder that relative weather paths are relative to (default: the working folder).

    Returns
    -------
    Campaign

    Raises
    ------
    ConfigError
        An unknown section or key (named), a bad value, an unknown controller, house or
        profile name. Weather files are not opened here: a missing or unreadable one makes
        its cases fail when they run.
    """
    parser = _Parser(data, where, Path(base) if base is not None else Path.cwd())
    expanded = parser.cases()
    seen, cases = set(), []
    for case in expanded:
        if case.id not in seen:
            seen.add(case.id)
            cases.append(case)
    return Campaign(
        name=parser.name,
        cases=tuple(cases),
        timeseries=parser.timeseries,
        batch_size=parser.batch_size,
        source=where,
        duplicates=len(expanded) - len(cases),
    )


def load_campaign(path) -> Campaign:
    """
    Read and validate a campaign TOML file (see the module docstring for the format).

    Raises
    ------
    InputFileError
        The file is missing or unreadable.
    ConfigError
        Invalid TOML, an unknown section or key, or a bad value.
    """

    path = Path(path)
    data = read_toml(path, "campaign file")
    return parse_campaign(data, str(path), path.resolve().parent)


#: The built-in campaign of ``hvaclab sweep --example``: the Tirana profile and the three
#: synthetic design days x the seven controllers x three forecast errors x three seeds
#: (4 x 7 x 3 x 3 = 252 cases of 48 h).
EXAMPLE_TOML = """\
[campaign]
name = "example"

[axes]
weather = ["tirana-2023-07", "hot-dry", "hot-humid", "temperate"]
controllers = {controllers}
forecast_rmse = [0.0, 0.5, 1.0]
seeds = [0, 1, 2]
"""


#: ``hvaclab sweep --example season``: a cooling season (1 June to 30 September) of each
#: bundled climate that has one (the synthetic Tirana year; the design-day profiles are 48 h)
#: x the seven controllers, perfect forecast (7 cases of 122 days).
SEASON_TOML = """\
[campaign]
name = "example-season"

[axes]
weather = [{name = "tirana-year", start = "06-01", hours = 2928}]
controllers = {controllers}
forecast_rmse = [0.0]
seeds = [0]
"""

#: The built-in campaigns by name (``hvaclab sweep --example [NAME]``).
EXAMPLES = {"48h": EXAMPLE_TOML, "season": SEASON_TOML}


def example_toml(kind: str = "48h") -> str:
    """A built-in campaign's TOML (:data:`EXAMPLES`), with every registered controller."""
    if kind not in EXAMPLES:
        raise ConfigError(
            f"unknown example campaign {kind!r}; expected one of {', '.join(EXAMPLES)}"
        )
    return EXAMPLES[kind].replace("{controllers}", json.dumps(list(registered())))


def example_campaign(kind: str = "48h") -> Campaign:
    """
    The built-in campaign (:func:`example_toml`), ordered so that its first cases span the
    controllers and the forecast errors (``--example --limit 6`` runs six controllers under
    all three forecast errors, not six identical On-Off runs).

    Notes
    -----
    The cases are in blocks of one case per controller; within a block, controller ``i`` has
    forecast error ``(i + b) mod 3`` for block ``b``; blocks go through the forecast errors,
    then the climates, then the seeds. Every case of the axes' product appears once (ids do not
    depend on the order). ``kind="season"``: :data:`SEASON_TOML`, one case per controller.
    """
    if kind != "48h":
        return parse_campaign(tomllib.loads(example_toml(kind)), f"example {kind}")
    campaign = parse_campaign(tomllib.loads(example_toml()), "example")
    data = tomllib.loads(example_toml())["axes"]
    controllers, rmses = data["controllers"], [float(r) for r in data["forecast_rmse"]]
    weathers = data["weather"]

    def key(case: Case) -> tuple:
        i = controllers.index(case.controller)
        block = (rmses.index(case.forecast_rmse) - i) % len(rmses)
        return (case.seed, weathers.index(case.weather.name), block, i)

    return dataclasses.replace(campaign, cases=tuple(sorted(campaign.cases, key=key)))
