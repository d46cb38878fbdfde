"""
Sweep campaigns: the TOML file and its expansion into cases (:class:`~hvaclab.bench.cases.Case`).

A campaign is a list of cases. Each case is one closed-loop run: a weather period, a house, a
unit (the base unit scaled by ``unit_scale``), a controller, a forecast error, a seed and,
optionally, the home around the unit (a tariff, PV, a battery). The file gives them as axes
expanded to their product (``[axes]``), as explicit cases (``[[cases]]``), or both::

    [campaign]
    name = "climates"          # label stored with every result (default: the file's stem)
    dt = 10.0                  # plant step [s]
    timeseries = false         # also keep each run's time series (Parquet)
    batch_size = 0             # cases per Dask task; 0 chooses one
    warmup = 24.0              # [h] before each period, same controller, outside the KPIs
    modes = "cool"             # the unit's modes: "cool" or "heat" (a heating season)

    [axes]                     # every key optional; the defaults are shown
    weather = ["tirana-2023-07"]          # names, files, or {file = "x.epw", start = "07-15"}
    house = ["default"]                   # presets (HOUSE_PRESETS, [houses.NAME]) or tables
    unit_scale = [1.0]                    # see scaled_heat_pump
    controllers = [...]                   # default: every registered one (as benchmark)
    forecast_rmse = [0.0]                 # [K]; 0 is the perfect forecast
    seeds = [0]
    tariff = ["none"]                     # as --tariff: a preset, constant:P, dayahead:F.csv,
                                          # F.toml (relative to the campaign file); none: no home
    pv = ["none"]                         # as --pv: KWP[:TILT[:AZIMUTH]]; none: no PV
    battery = ["none"]                    # as --battery: KWH[:KW]; none: no battery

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

Case ids: :mod:`hvaclab.bench.cases`. The built-in campaigns: :mod:`hvaclab.bench.examples`.
"""

from __future__ import annotations

import dataclasses
import itertools
import os
from dataclasses import dataclass, field
from pathlib import Path

from hvaclab.bench.benchmark import default_controllers
from hvaclab.bench.cases import HOURS_DEFAULT, Case, WeatherSpec, differences, scaled_heat_pump
from hvaclab.comfort import comfort_from_table
from hvaclab.control import registered
from hvaclab.control.registry import check_settings
from hvaclab.errors import ConfigError
from hvaclab.home.battery import parse_battery
from hvaclab.home.pv import parse_pv
from hvaclab.home.tariff import parse_tariff
from hvaclab.io import read_toml, settings_hash
from hvaclab.plant.heat_pump import HeatPumpParams
from hvaclab.plant.house import HOUSE_PRESETS, HouseParams
from hvaclab.ranges import check_number, check_step, check_warmup
from hvaclab.weather import bundled_names
from hvaclab.weather.core import _parse_month_day
from hvaclab.weather.synthetic import synthetic_names

#: Sections of a campaign file.
SECTIONS = ("campaign", "axes", "cases", "houses", "heat_pump", "comfort", "controllers")
#: Keys of [campaign].
CAMPAIGN_KEYS = ("name", "dt", "timeseries", "batch_size", "warmup", "modes")
#: Keys of [axes], and the matching key of an explicit case.
AXES = {
    "weather": "weather",
    "house": "house",
    "unit_scale": "unit_scale",
    "controllers": "controller",
    "forecast_rmse": "forecast_rmse",
    "seeds": "seed",
    "tariff": "tariff",
    "pv": "pv",
    "battery": "battery",
}
#: The spelling of "no home part" on the tariff, pv and battery axes.
NONE = "none"
#: Keys of a weather table.
WEATHER_KEYS = ("name", "file", "start", "hours")
#: Accepted range of ``unit_scale``. [-]
UNIT_SCALE_RANGE = (0.25, 4.0)
#: Accepted range of ``forecast_rmse`` (the noisy forecast's). [K]
FORECAST_RMSE_RANGE = (0.0, 10.0)
#: Longest plant step. [s]
DT_MAX = 600.0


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


def _params(cls, values: dict, where: str):
    """A parameter dataclass from a table of changes to its defaults, validated.

    The dataclass is HouseParams or HeatPumpParams.
    """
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
        return cls(**normal)
    except TypeError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None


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
        self.dt = check_number(head.get("dt", 10.0), f"{where} [campaign] dt", 0.0, DT_MAX,
                               low_open=True)  # fmt: skip
        self.timeseries = head.get("timeseries", False)
        if not isinstance(self.timeseries, bool):
            raise ConfigError(f"{where} [campaign] timeseries must be true or false")
        try:
            self.warmup = check_warmup(head.get("warmup", 24.0), self.dt)
        except ConfigError as exc:
            raise ConfigError(f"{where} [campaign] warmup: {exc}") from None
        modes = head.get("modes", "cool")
        if modes not in ("cool", "heat"):
            raise ConfigError(f"{where} [campaign] modes {modes!r}: expected 'cool' or 'heat'")
        self.modes = (modes,)
        self.batch_size = head.get("batch_size", 0)
        if (
            isinstance(self.batch_size, bool)
            or not isinstance(self.batch_size, int)
            or (self.batch_size < 0)
        ):
            raise ConfigError(f"{where} [campaign] batch_size must be a whole number >= 0")
        self.heat_pump = _params(HeatPumpParams, data.get("heat_pump", {}),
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
        self.controller_settings = controllers
        houses = data.get("houses", {})
        if not isinstance(houses, dict):
            raise ConfigError(f"{where} [houses] must hold tables [houses.NAME]")
        self.houses = {name: _params(HouseParams, values, f"{where} house preset {name!r}")
                       for name, values in HOUSE_PRESETS.items()}  # fmt: skip
        for name, values in houses.items():
            if name in HOUSE_PRESETS:
                raise ConfigError(f"{where} [houses.{name}] redefines a built-in house preset")
            self.houses[name] = _params(HouseParams, values, f"{where} [houses.{name}]")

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
        hours = check_number(table.get("hours", HOURS_DEFAULT), f"{where} weather hours", 0.0,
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

    def house(self, value, where: str) -> tuple[str, HouseParams]:

        if isinstance(value, str):
            if value not in self.houses:
                raise ConfigError(
                    f"{where}: unknown house {value!r}; expected a preset "
                    f"({', '.join(self.houses)}) or a table of HouseParams fields"
                )
            return value, self.houses[value]
        house = _params(HouseParams, value, f"{where} house")
        return f"custom-{settings_hash(differences(house), 6)}", house

    def unit_scale(self, value, where: str) -> float:

        scale = check_number(value, f"{where} unit_scale", *UNIT_SCALE_RANGE)
        try:
            scaled_heat_pump(self.heat_pump, scale)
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
        return check_number(value, f"{where} forecast_rmse", *FORECAST_RMSE_RANGE)

    def seed(self, value, where: str) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise ConfigError(f"{where}: seed {value!r} must be a whole number >= 0")
        return value

    def tariff(self, value, where: str) -> str:
        """A tariff's spelling, files as absolute paths (read once here: bad files fail now)."""
        text = self._spelling(value, "tariff", where)
        if not text:
            return text
        kind, _, rest = text.partition(":")
        if kind == "dayahead" and rest:
            text = f"dayahead:{self._absolute(rest)}"
        elif text.endswith(".toml"):
            text = self._absolute(text)
        try:
            parse_tariff(text)
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}") from None
        return text

    def pv(self, value, where: str) -> str:
        return self._checked(value, "pv", where, parse_pv)

    def battery(self, value, where: str) -> str:
        return self._checked(value, "battery", where, parse_battery)

    def _checked(self, value, name: str, where: str, parse) -> str:
        """A home axis's spelling (empty: none), checked by its command-line parser."""
        text = self._spelling(value, name, where)
        if text:
            try:
                parse(text)
            except ConfigError as exc:
                raise ConfigError(f"{where}: {exc}") from None
        return text

    @staticmethod
    def _spelling(value, name: str, where: str) -> str:
        """A home part's spelling; ``none`` (no such part) as the empty string."""
        if isinstance(value, int | float) and not isinstance(value, bool):
            value = f"{value:g}"
        if not isinstance(value, str) or not value.strip():
            raise ConfigError(f"{where}: {name} {value!r} must be a string (or 'none')")
        return "" if value.strip() == NONE else value.strip()

    def _absolute(self, path: str) -> str:
        # As weather files: the same relative name in two campaign folders is two settings.
        full = Path(path).expanduser()
        return os.path.abspath(full if full.is_absolute() else self.base / full)

    # -- cases ----------------------------------------------------------------------------

    def case(self, values: dict, where: str) -> Case:
        house, house_params = values["house"]
        return Case(
            weather=values["weather"],
            house=house,
            house_params=house_params,
            base_unit=self.heat_pump,
            unit_scale=values["unit_scale"],
            controller=values["controller"],
            controller_settings=self.controller_settings.get(values["controller"], {}),
            forecast_rmse=values["forecast_rmse"],
            seed=values["seed"],
            dt=self.dt,
            comfort=self.band,
            warmup_hours=self.warmup,
            modes=self.modes,
            tariff=values["tariff"],
            pv=values["pv"],
            battery=values["battery"],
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
            "tariff": [NONE],
            "pv": [NONE],
            "battery": [NONE],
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
