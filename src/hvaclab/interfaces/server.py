"""
The plant as a BOPTEST-compatible HTTP service: test case ``residential_cooling``.

Three layers:

- :class:`TestCaseData`, the read-only part of the test case shared by every test: a year of
  weather (by default the synthetic Tirana year :func:`~hvaclab.weather.tirana_year.tirana_year`,
  or any EPW/CSV), the scenario time periods found on its cooling load, the price, emission and
  comfort-bound series, and a cache of plants built for the periods;
- :class:`ResidentialCoolingCase`, one test in pure Python (no web framework): independent
  :class:`~hvaclab.plant.plant.Plant` windows chained over the test's part of the year, the
  baseline controller, the control step, the scenario and the KPI bookkeeping. Each method
  validates its input (:class:`~hvaclab.errors.ConfigError`, with BOPTEST's message wording)
  and returns ``(message, payload)``, as BOPTEST's ``testcase.py`` does;
- :func:`create_app`, a thin FastAPI layer: BOPTEST's v0.x single-test paths (``/advance``,
  ...), its service paths (``POST /testcases/residential_cooling/select`` then
  ``/advance/{testid}``, ...), and BOPTEST's JSON envelope
  ``{"status": int, "message": str, "payload": ...}`` with the HTTP code equal to ``status``.

Conventions (BOPTEST's: its OpenAPI document ``service/web/server/docs/openapi.yaml`` and
``testcase.py``): temperatures in K, powers in W, time in seconds since 1 January 00:00 of the
weather's year; inputs ``oveSpeed_u`` (compressor command [1]) and ``oveSpeed_activate``;
when an advance does not activate the override the baseline controller (``pi-hysteresis``)
drives the unit. Input values outside their range (infinity included) are clipped with a
warning in the message (status 200); unknown inputs, bad JSON, non-numeric values and
out-of-range settings give 400.

FastAPI and uvicorn are optional (``pip install hvaclab[serve]``); they are imported by
:func:`create_app` and :func:`serve`, not by this module.
"""

from __future__ import annotations

import collections
import contextlib
import copy
import dataclasses
import functools
import ipaddress
import json
import math
import re
import socket
import threading
import time
import uuid
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from urllib.parse import parse_qsl

import numpy as np

from hvaclab import __version__
from hvaclab.bench.benchmark import WARMUP_HOURS
from hvaclab.bench.kpis import PEAK_WINDOW, discomfort, energy
from hvaclab.comfort import default_band
from hvaclab.control import ComfortBand, Controller, make, reference_id, spec
from hvaclab.errors import ConfigError, HvaclabError
from hvaclab.plant.heat_pump import HeatPumpParams
from hvaclab.plant.house import SOLAR_GRID, HouseParams, house_network, solar_gains
from hvaclab.plant.plant import Plant, PlantState
from hvaclab.sim import ClosedLoop, PerfectForecast
from hvaclab.sim.forecast import boptest_solar_forecast, boptest_temperature_forecast
from hvaclab.units import JOULES_PER_KWH, KELVIN, SECONDS_PER_HOUR, WATTS_PER_KW
from hvaclab.weather import Weather, load_weather
from hvaclab.weather.tirana_year import tirana_year

#: Test case name, as in ``POST /testcases/residential_cooling/select``.
TESTCASE_NAME = "residential_cooling"
#: BOPTEST API version this service follows (``GET /version``).
API_VERSION = "0.8.0"
#: Control step of a new test (BOPTEST's default). [s]
DEFAULT_STEP = 3600.0
#: Plant step. [s]
PLANT_DT = 10.0
DAY = 86400.0
#: A scenario period: 14 days after a 7-day warm-up (BOPTEST's time periods). [s]
PERIOD_LENGTH = 14 * DAY
PERIOD_WARMUP = 7 * DAY
#: BOPTEST chooses period centres between day 14 and day 358 (``data/find_days.py``). [day]
PERIOD_CENTRE_FIRST, PERIOD_CENTRE_LAST = 14, 358
#: Longest warm-up accepted. [s]
MAX_WARMUP = 31 * DAY
#: A test runs on to the end of the data (BOPTEST's unbounded ``end_time``) on consecutive
#: plants of this length, each started from the state the one before ends in
#: (:meth:`~hvaclab.plant.plant.Plant.state`), so that a test holds one window's 10 s log,
#: not the year's. [s]
WINDOW = 14 * DAY
#: Indoor temperature at which the cooling load that chooses the periods is evaluated (the
#: study's set-point, REFERENCE section 1). [°C]
LOAD_TEMP_IN = 26.0
#: Most points in one forecast. [-]
FORECAST_POINTS_MAX = 10_000
#: Longest forecast horizon under an uncertainty scenario (BOPTEST's ``testcase.py``). [s]
UNCERTAIN_HORIZON_MAX = 48 * 3600.0
#: Spacing of ``/results`` (BOPTEST samples its results every 30 s). [s]
RESULTS_INTERVAL = 30.0
#: Default cap on concurrent tests (service paths) and idle time before a test expires. [s]
MAX_TESTS = 64
IDLE_TIMEOUT = 3600.0
#: Plants kept built for reuse: the first two windows of tests (scenario periods, repeated
#: start times); later windows of long tests are built for the test alone. [-]
TEMPLATE_CACHE = 8
CACHED_WINDOWS = 2
INPUT_U = "oveSpeed_u"
#: Range of the command input. [1]
U_MIN, U_MAX = 0.0, 1.0
INPUT_ACTIVATE = "oveSpeed_activate"

# Tariffs and emission factor: BOPTEST's documented residential data set of its
# ``bestest_hydronic_heat_pump`` case (testcases/bestest_hydronic_heat_pump/doc/index.html):
# Engie "Easy Indexed" energy prices (June 2020) plus 0.20 EUR/kWh of network fees and taxes
# (Eurostat), and AIB's 2018 grid factor. Chosen so that cost_tot and emis_tot compare with
# BOPTEST's heat-pump case; Albania's own grid (mostly hydropower) would make emis_tot near 0.
#: ``constant``. [EUR/kWh]
PRICE_CONSTANT = 0.2535
#: ``dynamic``: day (07:00-22:00 local) and night rates. [EUR/kWh]
PRICE_DAY, PRICE_NIGHT = 0.2666, 0.2383
PRICE_DAY_HOURS = (7, 22)
#: ``highly_dynamic``: the same fees plus a synthetic spot-like energy price (BOPTEST uses the
#: BELPEX 2019 day-ahead prices, which are not bundled): mean 0.0535 EUR/kWh (the constant
#: scenario's energy price), a fixed two-peak daily shape and a seeded day-to-day factor.
PRICE_FEES = 0.20
PRICE_ENERGY_MEAN = 0.0535
#: Grid emission factor (AIB 2018, as in BOPTEST's heat-pump case). [kgCO2/kWh]
EMISSION_FACTOR = 0.167

UNCERTAINTY_LEVELS = ("none", "low", "medium", "high")
ELECTRICITY_PRICES = ("constant", "dynamic", "highly_dynamic")

#: ``GET /inputs``: name -> Unit, Description, Minimum, Maximum (BOPTEST's metadata keys).
INPUTS = {
    INPUT_U: {
        "Unit": "1",
        "Description": (
            "Compressor speed command: below 0.115 off, 0.115 to 0.23 minimum speed "
            "(30 rps), 0.23 to 1 linear onto 30 to 120 rps"
        ),
        "Minimum": U_MIN,
        "Maximum": U_MAX,
    },
    INPUT_ACTIVATE: {
        "Unit": None,
        "Description": f"Activation of {INPUT_U} (1: override the baseline controller)",
        "Minimum": None,
        "Maximum": None,
    },
}


def _meta(unit: str, description: str) -> dict:
    return {"Unit": unit, "Description": description, "Minimum": None, "Maximum": None}


#: ``GET /measurements``. Powers and states follow :meth:`~hvaclab.plant.plant.Plant.observe`.
MEASUREMENTS = {
    "reaTZon_y": _meta("K", "Zone (indoor) air temperature"),
    "reaXZon_y": _meta("kg/kg", "Zone air humidity ratio"),
    "reaTOut_y": _meta("K", "Outdoor dry-bulb temperature"),
    "weaSta_reaWeaTDryBul_y": _meta("K", "Outdoor dry-bulb temperature (BOPTEST's name)"),
    "reaPEle_y": _meta("W", "Electrical power of the unit, average over the last plant step"),
    "reaSpe_y": _meta("1", "Actual compressor speed in command units (0.23 = 30 rps, 1 = 120)"),
    "reaCom_y": _meta("1", "Compressor command applied (override or baseline)"),
    "reaOn_y": _meta("1", "Compressor running (1) or stopped (0)"),
}

#: ``GET /forecast_points`` (BOPTEST's names, ``docs/design/source/tables``).
FORECAST_POINTS = {
    "TDryBul": {"Unit": "K", "Description": "Outdoor dry-bulb temperature"},
    "HGloHor": {"Unit": "W/m2", "Description": "Global horizontal irradiance"},
    "HDirNor": {"Unit": "W/m2", "Description": "Direct normal irradiance"},
    "HDifHor": {"Unit": "W/m2", "Description": "Diffuse horizontal irradiance"},
    "LowerSetp[1]": {"Unit": "K", "Description": "Lower comfort bound of the zone"},
    "UpperSetp[1]": {"Unit": "K", "Description": "Upper comfort bound of the zone"},
    "LowerSetp": {"Unit": "K", "Description": "Lower comfort bound (alias of LowerSetp[1])"},
    "UpperSetp": {"Unit": "K", "Description": "Upper comfort bound (alias of UpperSetp[1])"},
    "PriceElectricPowerConstant": {
        "Unit": "EUR/kWh",
        "Description": "Completely constant electricity price",
    },
    "PriceElectricPowerDynamic": {
        "Unit": "EUR/kWh",
        "Description": "Electricity price for a day/night tariff",
    },
    "PriceElectricPowerHighlyDynamic": {
        "Unit": "EUR/kWh",
        "Description": "Spot-like electricity price (synthetic)",
    },
    "EmissionsElectricPower": {
        "Unit": "kgCO2/kWh",
        "Description": "Kilograms of carbon dioxide to produce 1 kWh of electricity",
    },
}
_PRICE_POINT = {
    "constant": "PriceElectricPowerConstant",
    "dynamic": "PriceElectricPowerDynamic",
    "highly_dynamic": "PriceElectricPowerHighlyDynamic",
}

#: KPI names of ``GET /kpi`` with their units (BOPTEST's core KPIs).
KPI_UNITS = {
    "tdis_tot": "K h",
    "idis_tot": "ppm h",
    "ener_tot": "kWh/m2",
    "cost_tot": "EUR/m2",
    "emis_tot": "kgCO2/m2",
    "pele_tot": "kW/m2",
    "pgas_tot": "kW/m2",
    "pdih_tot": "kW/m2",
    "time_rat": "-",
}


class CapacityError(HvaclabError, RuntimeError):
    """The service already runs its maximum number of tests (HTTP 429)."""


class NotFoundError(HvaclabError, LookupError):
    """An unknown test case (HTTP 404, as BOPTEST's ``select``)."""


class UnknownTestError(ConfigError):
    """A testid that was never selected, was stopped or expired (HTTP 400, as BOPTEST)."""

    def __init__(self, testid: str):
        super().__init__(f"Invalid testid: {testid} (never selected, stopped or expired).")
        self.testid = testid


# -- validation (BOPTEST's message wording) -----------------------------------------------


def _number(value, name: str, what: str = "parameter", *, finite: bool = True) -> float:
    """A number from JSON (int, float or a numeric string, as BOPTEST's ``float()``)."""
    where = f"{what} {name}"
    if isinstance(value, bool) or not isinstance(value, int | float | str):
        raise ConfigError(
            f"Invalid value {value!r} for {where}. Value must be a float, integer, or string "
            f"able to be converted to a float, but is {type(value).__name__}."
        )
    try:
        number = float(value)
    except ValueError:
        raise ConfigError(
            f"Invalid value {value!r} for {where}. Value must be a float, integer, or string "
            f"able to be converted to a float, but is {type(value).__name__}."
        ) from None
    if math.isnan(number) or (finite and math.isinf(number)):
        raise ConfigError(f"Invalid value {value!r} for {where}. Value must be a finite number.")
    return number


def _non_negative(value, name: str) -> float:
    number = _number(value, name)
    if number < 0.0:
        raise ConfigError(
            f"Invalid value {value!r} for parameter {name}. Value must not be negative."
        )
    return number


def _flag(value, name: str) -> bool:
    """A 0/1 activation flag (also true/false), as BOPTEST's overwrite activation."""
    if value is None:
        return False
    if isinstance(value, bool):
        return value
    if isinstance(value, str) and value.strip().lower() in ("true", "false"):
        return value.strip().lower() == "true"
    number = None
    if isinstance(value, int | float | str):
        with contextlib.suppress(ValueError):
            number = float(value)
    if number not in (0.0, 1.0):
        raise ConfigError(
            f"Invalid value {value!r} and/or type {type(value).__name__} for input {name}. "
            "Input must be a boolean, float, integer, string, or unicode able to be converted "
            "to a 1 or 0 (or 'T[t]rue' or 'F[f]alse')."
        )
    return number == 1.0


def _only(body: dict, allowed: tuple[str, ...], where: str) -> None:
    unknown = sorted(set(body) - set(allowed))
    if unknown:
        raise ConfigError(
            f"Unexpected field(s) {', '.join(map(repr, unknown))} for {where}; "
            f"expected {', '.join(allowed)}."
        )


def _point_names(body: dict, known, what: str) -> list[str]:
    names = body.get("point_names", body.get("point_name"))  # v0.x sent one "point_name"
    if isinstance(names, str):
        names = [names]
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise ConfigError(
            f"Invalid value {names!r} for parameter point_names. Value must be a non-empty "
            "list of point names."
        )
    unknown = [n for n in names if n not in known]
    if unknown:
        raise ConfigError(
            f"Invalid point name(s) {unknown} in parameter point_names.  Check list of "
            f"available {what}."
        )
    return names


def parse_body(raw: bytes, content_type: str = "") -> dict:
    """
    A request body as a dict: JSON or form-encoded (v0.x clients).

    ``Infinity`` and ``-Infinity`` literals are read as infinities (BOPTEST's web server
    accepts them: an input is then clipped to its range, a parameter refused); ``NaN`` is
    refused.

    Raises
    ------
    ConfigError
        For malformed JSON, ``NaN`` or a body that is not an object.
    """
    if not raw.strip():
        return {}
    if content_type.startswith("application/x-www-form-urlencoded"):
        try:
            return dict(
                parse_qsl(raw.decode("utf-8"), keep_blank_values=True, strict_parsing=True)
            )
        except (UnicodeDecodeError, ValueError) as exc:
            raise ConfigError(f"Invalid form body ({exc}).") from None

    def constant(name):
        if name == "NaN":
            raise ValueError("NaN is not a number")
        return math.inf if name == "Infinity" else -math.inf

    try:
        body = json.loads(raw, parse_constant=constant)
    except (UnicodeDecodeError, ValueError) as exc:
        raise ConfigError(f"Invalid JSON body ({exc}).") from None
    if not isinstance(body, dict):
        raise ConfigError(f"Invalid JSON body: must be an object, got {type(body).__name__}.")
    return body


# -- the test case's data -----------------------------------------------------------------


@dataclass(frozen=True)
class Period:
    """A scenario time period (``PUT /scenario {"time_period": name}``)."""

    name: str
    """``study_48h``, ``peak_cool_day``, ``typical_cool_day`` or ``full_period``."""
    start: float
    """Start of the test (KPIs count from here). [s]"""
    end: float
    """End of the test. [s]"""
    warmup: float
    """Warm-up before ``start``, run by the baseline. [s]"""
    description: str
    """How it was chosen."""


def _year_of(weather: Weather) -> Weather:
    """A full typical year starting 1 January 00:00 (EPW); other data as they are."""
    if weather.is_full_year:
        return weather.select("01-01", 365 * 24.0)
    return weather


def _uniform_pressure(weather: Weather) -> Weather:
    # One pressure for every window of the year, so every plant shares one performance map
    # (the plant builds its map at the window's mean pressure; a map per window is slow).
    pressure = weather.data["pressure"].to_numpy()
    if np.ptp(pressure) == 0.0:
        return weather  # already uniform (the synthetic year): the very same values
    data = weather.data.copy()
    data["pressure"] = float(pressure.mean())
    return dataclasses.replace(weather, data=data)


class TestCaseData:
    """
    The read-only part of ``residential_cooling`` shared by all its tests.

    Parameters
    ----------
    weather : Weather or str, optional
        A year of weather (default: :func:`~hvaclab.weather.tirana_year.tirana_year`); a
        name or path is read with :func:`~hvaclab.weather.load_weather`. A full typical year
        (EPW) is taken from 1 January 00:00. Its first stamp is time 0.
    house : HouseParams, optional
    heat_pump : HeatPumpParams, optional
    band : ComfortBand, optional
        Comfort bounds (default 24-27 °C).
    window : float, default :data:`WINDOW`
        Length of the plant windows a test is chained from. [s]

    Notes
    -----
    The periods ``peak_cool_day`` and ``typical_cool_day`` are chosen as BOPTEST's
    ``data/find_days.py`` chooses them, on the house's quasi-steady sensible cooling load at
    :data:`LOAD_TEMP_IN` (envelope conductance times the outdoor-indoor difference, plus solar
    and internal gains, 15-minute values; BOPTEST uses its baseline's simulated load): the
    period is centred on the day with the year's highest 15-minute load (peak), or on the day
    whose highest 15-minute load is the largest at or below the median of all days' highest
    loads (typical, median over days with a load above 1 W), among days 14 to 358; it starts
    7 days before that day, lasts 14 days and has a 7-day warm-up. ``study_48h`` is 15-16 July
    with the benchmark's 24 h warm-up; ``full_period`` the whole data from time 0 without a
    warm-up (nothing precedes time 0: BOPTEST's ``initialize`` warms up from
    ``max(start_time - warmup_period, 0)``).
    """

    __test__ = False  # not a pytest test class

    def __init__(
        self,
        weather: Weather | str | None = None,
        house: HouseParams | None = None,
        heat_pump: HeatPumpParams | None = None,
        band: ComfortBand | None = None,
        *,
        window: float = WINDOW,
    ):
        window = _number(window, "window")
        if window < SECONDS_PER_HOUR:
            raise ConfigError(f"window = {window:g} s must be at least an hour")
        self.window = window
        if weather is None:
            weather = tirana_year()
        elif isinstance(weather, str):
            weather = load_weather(weather)
        if not isinstance(weather, Weather):
            raise ConfigError(f"weather must be a Weather or a file name, got {weather!r}")
        self.weather = _uniform_pressure(_year_of(weather))
        self.house = house if house is not None else HouseParams()
        self.heat_pump = heat_pump if heat_pump is not None else HeatPumpParams()
        self.band = band or default_band()
        self.dt = PLANT_DT
        self.area = float(self.house.floor_area)
        index = self.weather.data.index
        self.stamps = np.asarray((index - index[0]).total_seconds(), dtype=float)
        self.spacing = float(self.weather.spacing)
        self.duration = float(self.stamps[-1])
        self._hourly_prices()
        self.periods = self._find_periods()
        self._templates: collections.OrderedDict[tuple[int, int], Plant] = (
            collections.OrderedDict()
        )
        self._lock = threading.Lock()

    # -- boundary series ------------------------------------------------------------------

    def _hourly_prices(self) -> None:
        n = math.ceil(self.duration / SECONDS_PER_HOUR) + 1
        hours = self.weather.times(np.arange(n) * SECONDS_PER_HOUR + 1.0).hour.to_numpy()
        day = (hours >= PRICE_DAY_HOURS[0]) & (hours < PRICE_DAY_HOURS[1])
        # A two-peak daily shape (morning 08-10 h, evening 18-21 h, night trough), mean 0.
        shape = np.array(
            [-0.45, -0.5, -0.55, -0.55, -0.5, -0.35, -0.05, 0.3, 0.45, 0.35, 0.15, 0.05,
             -0.05, -0.1, -0.1, -0.05, 0.1, 0.35, 0.6, 0.65, 0.5, 0.25, -0.05, -0.3]
        )  # fmt: skip
        shape = shape - shape.mean()
        days = np.arange(n) // 24
        factor = np.random.default_rng(2019).lognormal(0.0, 0.25, int(days[-1]) + 1)
        factor = factor / factor.mean()
        energy = PRICE_ENERGY_MEAN * factor[days] * (1.0 + shape[hours])
        self._prices = {
            "constant": np.full(n, PRICE_CONSTANT),
            "dynamic": np.where(day, PRICE_DAY, PRICE_NIGHT),
            "highly_dynamic": PRICE_FEES + np.maximum(energy, 0.0),
        }

    def price(self, scenario: str, seconds) -> np.ndarray:
        """Electricity price of a scenario at times of the year, hourly rates. [EUR/kWh]"""
        return self._prices[scenario][self.price_hours(seconds)]

    def sample(self, seconds) -> dict[str, np.ndarray]:
        """Weather at times of the year, the last value held beyond the data."""
        return self.weather.sample(np.clip(np.asarray(seconds, dtype=float), 0.0, self.duration))

    def cooling_load(self) -> np.ndarray:
        """The quasi-steady sensible cooling load at each stamp (see Notes of the class). [W]"""
        sample = self.weather.sample(self.stamps)
        gains = solar_gains(self.house, self.weather, self.stamps)
        ua = house_network(self.house).ua
        internal = self.house.internal_gains * self.house.floor_area
        load = ua * (sample["temp_out"] - LOAD_TEMP_IN) + internal
        return np.maximum(load + gains["solar_windows"] + gains["solar_opaque"], 0.0)

    def _find_periods(self) -> dict[str, Period]:
        periods: dict[str, Period] = {}
        start = self.weather.start
        july15 = start.replace(month=7, day=15, hour=0, minute=0) if start.month == 1 else None
        if july15 is not None:
            t = (july15 - start).total_seconds()
            warmup = WARMUP_HOURS * SECONDS_PER_HOUR
            if t - warmup >= 0.0 and t + 2 * DAY <= self.duration:
                periods["study_48h"] = Period(
                    "study_48h", t, t + 2 * DAY, warmup,
                    "the study's 15-16 July (48 h) after the benchmark's 24 h warm-up",
                )  # fmt: skip
        if self.duration >= 365 * DAY - 1.0:
            load = self.cooling_load()
            day = np.floor(self.stamps / DAY + 1e-9).astype(int)
            n_days = int(day.max())
            daily = np.zeros(n_days + 1)
            np.maximum.at(daily, day, load)
            daily = daily[:n_days]
            centres = np.arange(n_days)
            ok = (centres >= PERIOD_CENTRE_FIRST) & (centres <= PERIOD_CENTRE_LAST)
            if daily[ok].max() > 1.0:
                peak = int(np.flatnonzero(ok)[np.argmax(daily[ok])])
                median = float(np.median(daily[daily > 1.0]))
                below = ok & (daily <= median)
                typical = int(np.flatnonzero(below)[np.argmax(daily[below])])
                for name, centre, how in (
                    ("peak_cool_day", peak, "the year's highest 15-minute cooling load"),
                    ("typical_cool_day", typical,
                     "the daily highest 15-minute cooling load closest below the median"),
                ):  # fmt: skip
                    t0 = centre * DAY - 7 * DAY
                    periods[name] = Period(
                        name, t0, t0 + PERIOD_LENGTH, PERIOD_WARMUP,
                        f"14 days centred on day {centre} ({how}), 7-day warm-up",
                    )  # fmt: skip
        periods["full_period"] = Period(
            "full_period", 0.0, self.duration, 0.0,
            "the whole weather data from time 0, without a warm-up (nothing precedes time 0)",
        )  # fmt: skip
        return periods

    @classmethod
    def from_plant(cls, plant: Plant) -> TestCaseData:
        """The test case of one plant: its weather, house and unit; the plant itself (copied)
        serves the window of its whole weather."""
        data = cls(plant.weather, plant.house, plant.heat_pump)
        data.dt = plant.dt
        data.window = max(data.window, data.duration)  # that plant serves a whole test
        data._templates[(0, len(data.stamps) - 1)] = plant
        return data

    # -- plants ---------------------------------------------------------------------------

    def first_stamp(self, seconds: float) -> float:
        """The last stamp at or before ``seconds`` (a plant starts on a stamp). [s]"""
        return float(math.floor(seconds / self.spacing + 1e-9) * self.spacing)

    def stamp_after(self, seconds: float) -> int:
        """Index of the first stamp at or after ``seconds``, the data's last at the latest."""
        return min(math.ceil(seconds / self.spacing - 1e-9), len(self.stamps) - 1)

    def between(self, i0: int, i1: int) -> Weather:
        """The weather from stamp ``i0`` to stamp ``i1``, both included (time 0 at ``i0``)."""
        return dataclasses.replace(self.weather, data=self.weather.data.iloc[i0 : i1 + 1].copy())

    def plant(self, t0: float, t1: float, *, cache: bool = True) -> Plant:
        """
        A plant over ``[t0, t1]`` of the year (``t0`` on a stamp; its weather to the stamp at
        or after ``t1``). With ``cache``, a shallow copy of a cached template: it shares only
        read-only boundary arrays and the stateless performance-map interpolator, and its reset
        (by the loop) rebinds every piece of mutable state.
        """
        i0 = round(t0 / self.spacing)
        i1 = max(self.stamp_after(t1), i0 + 1)
        key = (i0, i1)
        with self._lock:
            template = self._templates.get(key)
            if template is not None:
                self._templates.move_to_end(key)
                return copy.copy(template)
        built = Plant(self.house, self.heat_pump, self.between(i0, i1), dt=self.dt)
        if not cache:
            return built
        with self._lock:
            self._templates[key] = built
            while len(self._templates) > TEMPLATE_CACHE:
                self._templates.popitem(last=False)
        return copy.copy(built)

    def price_table(self, scenario: str) -> np.ndarray:
        """Hourly rates of a price scenario from time 0 (:meth:`price`). [EUR/kWh]"""
        return self._prices[scenario]

    def price_hours(self, seconds) -> np.ndarray:
        """Index in :meth:`price_table` of the rate at times of the year."""
        n = self._prices["constant"].size
        hour = np.floor(np.asarray(seconds, dtype=float) / SECONDS_PER_HOUR).astype(int)
        return np.clip(hour, 0, n - 1)


@functools.lru_cache(maxsize=1)
def default_data() -> TestCaseData:
    """The default test case data (the synthetic Tirana year), built once per process."""
    return TestCaseData()


# -- one test -----------------------------------------------------------------------------


@dataclass
class _Window:
    """One plant of a test: steps ``base`` to ``base + steps`` of the test's 10 s clock."""

    index: int
    base: int
    """First step, counted from the test's first (the warm-up's start)."""
    steps: int
    """Plant steps it serves."""
    plant: Plant
    loop: ClosedLoop
    initial: dict
    """The observation at its start."""
    active_before: float
    """``oveSpeed_activate`` over the step before its start."""
    active: list[tuple[int, int]] = dataclasses.field(default_factory=list)
    """Its steps ``[k0, k1)`` under an activated override."""
    cache: tuple[int, object] | None = None


@dataclass
class _KpiPart:
    """What the KPIs need from one window's steps after ``start_time``."""

    hot: float
    cold: float
    """Degree-hours above and below the band, the trapezoid from the step before. [K h]"""
    energy: float
    """[kWh]"""
    first_hour: int
    hourly: np.ndarray
    """Energy in each hour of the price table from ``first_hour``. [J]"""
    first_bin: int
    bin_sums: np.ndarray
    bin_counts: np.ndarray
    """Sums of the step powers [W] and step counts in the 15-minute bins from ``first_bin``."""
    last: float
    """The band's temperature at the window's last step. [°C]"""


class ResidentialCoolingCase:
    """
    One test of ``residential_cooling``: an independent plant with its baseline controller.

    Parameters
    ----------
    data : TestCaseData or Plant, optional
        The shared test case data (default: :func:`default_data`, the synthetic Tirana year);
        a plant makes a test case of its own weather, house and unit, with that very plant
        (copied) over the whole of its weather.
    baseline : str or Controller, optional
        The controller that drives the unit when the override is not activated: a model-free
        registered id or a controller (default: the registry's reference controller, the
        study's PI + hysteresis).

    Notes
    -----
    A test runs from ``start_time - warmup_period`` (at the stamp at or before it) to the end
    of the scenario's period, to ``final_time``, or to the data's end (BOPTEST's unbounded
    ``end_time``). It is simulated on consecutive plant windows of ``data.window`` (14 days),
    each started from the state the one before ends in (:meth:`~hvaclab.plant.plant.Plant.state`:
    air, mass, humidity, compressor speed, coil lags, time since the last stop, starts) with
    the baseline's state kept: the run equals one plant's over the whole test. Windows start
    on weather stamps, on the baseline's sampling instants and on the solar-gain grid, and a
    window's weather runs a little past its end, so that its boundary series are the long
    run's. A window is dropped once passed; what ``/results`` and ``/kpi`` need of it is kept
    (its results on the 30 s grid, its KPI sums). The plant and the baseline form one
    :class:`~hvaclab.sim.ClosedLoop` per window (the loop ``run_closed_loop`` and the Gym env
    use): the baseline runs at its own sampling period (60 s) on the plant's clock during
    every advance, activated or not (as BOPTEST's embedded controllers do), and an activated
    ``oveSpeed_u`` is the loop's override for that advance. The service's clock is exact
    (any step, e.g. 101 s); the plant, stepped every 10 s, stops at the plant step nearest
    to it.
    """

    _window: _Window
    """The current plant window."""

    def __init__(
        self,
        data: TestCaseData | Plant | None = None,
        baseline: str | Controller | None = None,
    ):
        if isinstance(data, Plant):
            data = TestCaseData.from_plant(data)
        self.data = data if data is not None else default_data()
        self.band = self.data.band
        if baseline is None:
            baseline = reference_id()
        if isinstance(baseline, str):
            if spec(baseline).design is not None:
                raise ConfigError(f"the baseline {baseline!r} needs a design; pass a Controller")
            baseline = make(baseline, band=self.band, command_min=self.data.heat_pump.command_min)
        self.baseline = baseline
        ratio = self.baseline.sample_time / self.data.dt
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ConfigError(
                f"baseline sample time {self.baseline.sample_time:g} s is not a multiple of the "
                f"plant step {self.data.dt:g} s"
            )
        self._window_steps = self._chain_steps(round(ratio))
        self.area = self.data.area
        self.step = DEFAULT_STEP
        self.scenario: dict = {
            "electricity_price": "constant",
            "time_period": None,
            "temperature_uncertainty": None,
            "solar_uncertainty": None,
            "seed": None,
        }
        self.last_used = time.monotonic()
        self._errors: dict[str, tuple] = {}
        self.initialize(0.0, 0.0)

    def _chain_steps(self, period: int) -> int | None:
        """Plant steps of a window: a whole number of weather stamps, of baseline periods and
        of the solar-gain grid, at least ``data.window``; None if the steps do not divide them
        (then one plant serves the whole test)."""
        data = self.data
        units = [period]
        for seconds in (data.spacing, SOLAR_GRID):
            ratio = seconds / data.dt
            if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
                return None
            units.append(round(ratio))
        unit = math.lcm(*units)
        return max(1, math.ceil(data.window / data.dt / unit - 1e-9)) * unit

    # -- simulation -----------------------------------------------------------------------

    @property
    def time(self) -> float:
        """The test's clock, seconds since the start of the weather's year. [s]"""
        return self._clock

    @property
    def plant(self) -> Plant:
        """The plant of the current window."""
        return self._window.plant

    @property
    def loop(self) -> ClosedLoop:
        """The closed loop of the current window."""
        return self._window.loop

    def _full_state(self) -> dict:
        o = self._obs
        temp_out = o["temp_out"] + KELVIN
        return {
            "reaTZon_y": o["temp_in"] + KELVIN,
            "reaXZon_y": o["hum_ratio_in"],
            "reaTOut_y": temp_out,
            "weaSta_reaWeaTDryBul_y": temp_out,
            "reaPEle_y": o["power_elec"],
            "reaSpe_y": o["speed"],
            "reaCom_y": o["command"],
            "reaOn_y": 1.0 if o["running"] else 0.0,
            # What the overwrite block passes on: the override, or the baseline's command.
            INPUT_U: o["command"],
            INPUT_ACTIVATE: self._active,
            "time": self._clock,
        }

    def _open_window(self, index: int, state: PlantState | None, active_before: float) -> _Window:
        """The plant and loop of window ``index``, from ``state`` (None: the test's start)."""
        data, dt = self.data, self.data.dt
        size = self._window_steps or self._n_steps
        base = index * size
        steps = min(size, self._n_steps - base)
        t_start = self._t0 + base * dt
        last = base + steps >= self._n_steps
        # A window's weather runs past its end (two solar-grid points, a stamp at least), so
        # that the irradiance and solar gains of its last steps are interpolated as the long
        # run's; the last window's ends where a single plant's would.
        margin = max(1, math.ceil(2.0 * SOLAR_GRID / data.spacing - 1e-9)) * data.spacing
        t_weather = self._end if last else min(t_start + steps * dt + margin, self._end)
        plant = data.plant(t_start, t_weather, cache=index < CACHED_WINDOWS)
        # The baseline's forecasts reach as far past the window as they would in one run.
        i0 = round(t_start / data.spacing)
        reach = self.baseline.horizon * self.baseline.sample_time + 2.0 * data.spacing
        i1 = data.stamp_after(min(t_start + steps * dt + reach, self._end))
        provider = PerfectForecast(data.between(i0, max(i1, i0 + 1)))
        if state is None:
            loop = ClosedLoop(plant, self.baseline, provider)
        else:
            # The loop resets the controller it is given: give it a copy, then the baseline
            # itself, whose state carries on.
            loop = ClosedLoop(plant, copy.deepcopy(self.baseline), provider, initial=state)
            loop.controller = self.baseline
        return _Window(index, base, steps, plant, loop, dict(loop.observation), active_before)

    def _next_window(self) -> None:
        """Keep what results and KPIs need of the current window, then continue on the next."""
        w = self._window
        first, count = self._grid_span(w)
        if count:
            g = np.arange(first, first + count)
            times = self._grid_first + RESULTS_INTERVAL * g
            samples = self._samples(w, times)
            for name in ("running", "activate"):
                samples[name] = samples[name].astype(np.int8)
            self._archive.append((first, samples))
            self._archived += count
        part = self._kpi_part(w)
        if part is not None:
            self._kpi_parts.append(part)
        before = 1.0 if w.active and w.active[-1][1] >= w.steps else 0.0
        self._window = self._open_window(w.index + 1, w.plant.state(), before)

    def _advance_plant_to(self, clock: float, override: float | None, active=False) -> None:
        """Simulate to the plant step nearest ``clock``, the baseline on its clock, across
        windows."""
        dt = self.data.dt
        target = min(round((clock - self._t0) / dt), self._n_steps)
        while True:
            w = self._window
            k0 = w.plant.k
            k = min(target - w.base, w.steps)
            if k > k0:
                w.loop.advance((k - k0) * dt, override)
                if active:
                    w.active.append((k0, w.plant.k))
            if w.plant.k >= w.steps and w.base + w.steps < self._n_steps:
                self._next_window()  # at once: the state at a boundary is the next window's
                continue
            break
        self._obs = self._window.loop.observation

    def initialize(self, start_time=0.0, warmup_period=0.0, final_time=None, *, end=None):
        """
        Restart the test at ``start_time`` after a warm-up: KPIs and ``time_rat`` count from
        ``start_time``.

        Parameters
        ----------
        start_time : float
            Start, seconds since 1 January 00:00 of the weather's year, within the data. [s]
        warmup_period : float
            Time before ``start_time`` simulated with the baseline (from 0 at the earliest),
            at most :data:`MAX_WARMUP`. [s]
        final_time : float, optional
            End of the test (BOPTEST's service accepts it), after ``start_time``; default and
            at the latest the data's end. [s]

        Returns
        -------
        message, payload
            The measurements and inputs at ``start_time``, and ``time``.
        """
        start = _non_negative(start_time, "start_time")
        warmup = _non_negative(warmup_period, "warmup_period")
        data = self.data
        if start >= data.duration:
            raise ConfigError(
                f"Invalid value {start_time!r} for parameter start_time. Value must be within "
                f"the test case's data, [0, {data.duration:g}) s."
            )
        if warmup > MAX_WARMUP:
            raise ConfigError(
                f"Invalid value {warmup_period!r} for parameter warmup_period. Value must be at "
                f"most {MAX_WARMUP:g} s."
            )
        if end is None:
            if final_time is None:
                end = data.duration
            else:
                end = _number(final_time, "final_time", finite=False)
                if not end > start:
                    raise ConfigError(
                        f"Invalid value {final_time!r} for parameter final_time. Value must be "
                        "after start_time."
                    )
        end = min(float(end), data.duration)
        dt = data.dt
        t0 = data.first_stamp(max(start - warmup, 0.0))
        self._t0, self._end = t0, end
        last_stamp = float(data.stamps[max(data.stamp_after(end), round(t0 / data.spacing) + 1)])
        self._n_steps = min(round((end - t0) / dt), math.floor((last_stamp - t0) / dt + 1e-9))
        self._k_start = min(round((start - t0) / dt), self._n_steps)
        self._grid_first = math.ceil((t0 - 1e-9) / RESULTS_INTERVAL) * RESULTS_INTERVAL
        self._archive: list[tuple[int, dict[str, np.ndarray]]] = []
        self._archived = 0  # grid samples kept from passed windows
        self._kpi_parts: list[_KpiPart] = []
        self._ratio_sum, self._ratio_count = 0.0, 0
        self._advance_end: float | None = None
        self._errors = {}
        self._active = 0.0
        self._window = self._open_window(0, None, 0.0)
        self._obs = self._window.loop.observation
        self._advance_plant_to(start, None)
        self._clock = start
        return (
            f"Test simulation initialized successfully to {start:g}s with warmup period of "
            f"{warmup:g}s.",
            self._full_state(),
        )

    def advance(self, body: dict) -> tuple[str, dict]:
        """
        Advance one control step with the inputs in ``body``.

        Parameters
        ----------
        body : dict
            ``{"oveSpeed_u": float, "oveSpeed_activate": 0 or 1}``; both optional (not
            activated: the baseline acts). Other names are rejected.

        Returns
        -------
        message, payload
            Measurements, inputs (``oveSpeed_u``: the command the unit got) and ``time`` at
            the end of the step; ``{}`` once the test's period has ended.
        """
        wall = time.perf_counter()
        for key in body:
            if key not in INPUTS:
                raise ConfigError(f"Unexpected input variable: {key}.")
        active = _flag(body.get(INPUT_ACTIVATE), INPUT_ACTIVATE)
        value = body.get(INPUT_U)
        warning = ""
        if value is None:
            if active:
                raise ConfigError(
                    f"Invalid value None for input {INPUT_U}. {INPUT_ACTIVATE} = 1 needs a value."
                )
            u = 0.0
        else:
            u = _number(value, INPUT_U, "input", finite=False)
            if not U_MIN <= u <= U_MAX:
                side, bound = ("above maximum", U_MAX) if u > U_MAX else ("below minimum", U_MIN)
                warning = (
                    f"WARNING: value of {u:g} for {INPUT_U} is {side} of {bound:g}.  "
                    f"Using {bound:g}. "
                )
                u = bound
        if self._clock >= self._end - 1e-9:
            return "End of test case scenario time period reached.", {}
        if self._advance_end is not None:
            # BOPTEST's time_rat: wall time from the end of one advance to the start of the
            # next (the controller's computation and the exchange), over the control step.
            self._ratio_sum += (wall - self._advance_end) / max(self.step, 1e-9)
            self._ratio_count += 1
        t_from = self._clock
        t_to = min(t_from + self.step, self._end)
        self._active = 1.0 if active else 0.0
        self._advance_plant_to(t_to, u if active else None, active)
        self._clock = t_to
        payload = self._full_state()
        message = warning or f"Advanced simulation successfully from {t_from:g}s to {t_to:g}s."
        self._advance_end = time.perf_counter()
        return message, payload

    # -- settings -------------------------------------------------------------------------

    def set_step(self, body: dict) -> tuple[str, dict]:
        """Set the control step ``{"step": seconds}`` (any non-negative number, as BOPTEST)."""
        _only(body, ("step",), "step")
        if "step" not in body:
            raise ConfigError("Invalid value None for parameter step. Value must be a float, "
                              "integer, or string able to be converted to a float.")  # fmt: skip
        self.step = _non_negative(body["step"], "step")
        return "Control step set successfully.", {"step": self.step}

    def get_step(self) -> tuple[str, float]:
        """The control step. [s]"""
        return "Queried the control step successfully.", self.step

    def set_scenario(self, body: dict) -> tuple[str, dict]:
        """
        Set the scenario, as BOPTEST's ``set_scenario``: every key optional; the payload
        holds all five keys, each the value set by this call or null; a ``time_period``
        initialises the test (its payload is the initial state); an uncertainty or seed
        left out (or null) is reset to none, as BOPTEST does.
        """
        fields = tuple(self.scenario)
        _only(body, fields, "scenario")
        price = body.get("electricity_price")
        if price and price not in ELECTRICITY_PRICES:
            raise ConfigError(
                f"Scenario parameter electricity_price is {price!r}, but should be 'constant', "
                "'dynamic', or 'highly_dynamic'."
            )
        period = body.get("time_period")
        periods = self.data.periods
        if period and period not in periods:
            raise ConfigError(
                f"Scenario parameter time_period is {period!r}, but should be one of the "
                f"following: {list(periods)}."
            )
        levels = {}
        for name in ("temperature_uncertainty", "solar_uncertainty"):
            level = body.get(name)
            if level and level not in UNCERTAINTY_LEVELS:
                raise ConfigError(
                    f"Scenario parameter {name} is {level!r}, but should be 'none', 'low', "
                    "'medium', or 'high'."
                )
            levels[name] = None if not level or level == "none" else level
        seed = body.get("seed")
        if seed and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
            raise ConfigError(
                f"Scenario parameter seed is {seed!r}, but should be a non-negative integer."
            )
        payload: dict = dict.fromkeys(fields)
        if price:
            self.scenario["electricity_price"] = payload["electricity_price"] = price
        for name, level in levels.items():
            self.scenario[name] = level
            if body.get(name):
                payload[name] = level
        self.scenario["seed"] = seed or None
        payload["seed"] = seed or None
        self._errors = {}
        if period:
            self.scenario["time_period"] = period
            p = periods[period]
            payload["time_period"] = self.initialize(p.start, p.warmup, end=p.end)[1]
        return "Test case scenario was set successfully.", payload

    def get_scenario(self) -> tuple[str, dict]:
        """The scenario (all five keys)."""
        return "Queried current test case for scenario successfully.", dict(self.scenario)

    # -- data -----------------------------------------------------------------------------

    def _uncertain(self, kind: str, level: str, horizon: float, truth_fn) -> tuple:
        """Hourly forecast errors from the start of the hour (cached within the hour)."""
        hour0 = self._clock - self._clock % SECONDS_PER_HOUR
        key = (hour0, horizon, level)
        cached = self._errors.get(kind)
        if cached is not None and cached[0] == key:
            return cached[1], cached[2]
        n = int((horizon + SECONDS_PER_HOUR) / SECONDS_PER_HOUR + 1)
        hours = hour0 + SECONDS_PER_HOUR * np.arange(n)
        truth = truth_fn(hours)
        seed = self.scenario["seed"]
        base = None if seed is None else int(seed + self._clock)
        if kind == "temperature":
            values = boptest_temperature_forecast(truth, level, base)
        else:
            values = boptest_solar_forecast(truth, level, base)
        self._errors[kind] = (key, hours, values)
        return hours, values

    def get_forecast(self, body: dict) -> tuple[str, dict]:
        """
        Forecast ``{"point_names": [...], "horizon": s, "interval": s}`` from now.

        Returns
        -------
        message, payload
            ``{"time": [t, t + interval, ..., t + horizon], name: [...]}``; temperatures in K.
            Perfect unless an uncertainty scenario is set; beyond the data's end the last
            value is held.
        """
        _only(body, ("point_names", "point_name", "horizon", "interval"), "forecast")
        names = _point_names(body, FORECAST_POINTS, "forecast points")
        horizon = _non_negative(body.get("horizon", DAY), "horizon")
        interval = _number(body.get("interval", SECONDS_PER_HOUR), "interval")
        if not interval > 0.0:
            raise ConfigError(
                f"Invalid value {body.get('interval')!r} for parameter interval. Value must be "
                "positive."
            )
        n = math.floor(horizon / interval + 1e-9)
        if n + 1 > FORECAST_POINTS_MAX:
            raise ConfigError(
                f"Invalid values for parameters horizon and interval: {n + 1} points; at most "
                f"{FORECAST_POINTS_MAX} allowed."
            )
        message = "Queried the forecast data successfully."
        uncertain = {
            "TDryBul": self.scenario["temperature_uncertainty"],
            "HGloHor": self.scenario["solar_uncertainty"],
        }
        for point, level in uncertain.items():
            if level and point in names:
                kind = "temperature" if point == "TDryBul" else "solar"
                if horizon > UNCERTAIN_HORIZON_MAX:
                    raise ConfigError(
                        f"Invalid value {horizon:g} for parameter horizon. Value must <= 48 "
                        f"hours in a {kind}_uncertainty scenario."
                    )
                if interval != SECONDS_PER_HOUR:
                    message = (
                        f"Value {interval:g} for parameter interval. Note that error model for "
                        f"{kind}_uncertainty scenario validated at hourly intervals."
                    )
        data = self.data
        times = self._clock + interval * np.arange(n + 1)
        sample = data.sample(times)
        lower = np.full(n + 1, self.band.lower + KELVIN)
        upper = np.full(n + 1, self.band.upper + KELVIN)
        columns: dict[str, Callable[[], np.ndarray]] = {
            "TDryBul": lambda: sample["temp_out"] + KELVIN,
            "HGloHor": lambda: sample["ghi"],
            "HDirNor": lambda: sample["dni"],
            "HDifHor": lambda: sample["dhi"],
            "LowerSetp[1]": lambda: lower,
            "UpperSetp[1]": lambda: upper,
            "LowerSetp": lambda: lower,
            "UpperSetp": lambda: upper,
            "EmissionsElectricPower": lambda: np.full(n + 1, EMISSION_FACTOR),
            **{
                point: functools.partial(data.price, scenario, times)
                for scenario, point in _PRICE_POINT.items()
            },
        }
        if uncertain["TDryBul"] and "TDryBul" in names:
            level = uncertain["TDryBul"]
            hours, values = self._uncertain(
                "temperature", level, horizon, lambda t: data.sample(t)["temp_out"] + KELVIN
            )
            columns["TDryBul"] = lambda: np.interp(times, hours, values)
        if uncertain["HGloHor"] and "HGloHor" in names:
            level = uncertain["HGloHor"]
            hours_s, values_s = self._uncertain(
                "solar", level, horizon, lambda t: data.sample(t)["ghi"]
            )
            columns["HGloHor"] = lambda: np.interp(times, hours_s, values_s)
        payload = {"time": times.tolist()}
        for name in names:
            payload[name] = np.asarray(columns[name](), dtype=float).tolist()
        return message, payload

    def _timeseries(self, w: _Window):
        """A window's plant time series so far (cached until it advances), or None."""
        k = w.plant.k
        if k == 0:
            return None
        if w.cache is None or w.cache[0] != k:
            w.cache = (k, w.plant.result().timeseries)
        return w.cache[1]

    def _grid_span(self, w: _Window) -> tuple[int, int]:
        """The results grid's samples that fall on window ``w``'s steps before its end:
        the first's index on the grid and their number."""
        dt, first = self.data.dt, self._archived
        # Samples map to the nearest plant step; those before the window's end are its own.
        limit = w.base + w.steps
        beyond = math.ceil((self._t0 + limit * dt - self._grid_first) / RESULTS_INTERVAL) + 2
        g = np.arange(first, max(beyond, first))
        steps = np.rint((self._grid_first + RESULTS_INTERVAL * g - self._t0) / dt)
        return first, int(np.count_nonzero(steps < limit))

    def _samples(self, w: _Window, times: np.ndarray) -> dict[str, np.ndarray]:
        """
        What a measurement reads at ``times`` on window ``w`` (its steps, or now): states at
        the time, powers, speed, command and running over the plant step that ends there, the
        activation flag of that step.
        """
        dt = self.data.dt
        k_now = w.plant.k
        k = np.minimum(np.rint((times - self._t0) / dt).astype(int) - w.base, k_now)
        ts = self._timeseries(w)
        o, init = w.loop.observation, w.initial

        def state(column):  # at the step start k (k_now: the current state)
            if ts is None:
                return np.full(k.size, float(init[column]))
            values = np.empty(k.size)
            inner = k < k_now
            values[inner] = ts[column].to_numpy()[k[inner]]
            values[~inner] = o[column]
            return values

        def ending(column, initial):  # over the step ending at k (k = 0: the initial value)
            values = np.full(k.size, float(initial))
            if ts is not None:
                col = ts[column].to_numpy(dtype=float)
                after = k > 0
                values[after] = col[k[after] - 1]
            return values

        flags = np.zeros(max(k_now, 1))
        for k0, k1 in w.active:
            flags[k0:k1] = 1.0
        return {
            "temp_in": state("temp_in"),
            "hum_ratio_in": state("hum_ratio_in"),
            "temp_out": state("temp_out"),
            "power_elec": ending("power_elec", init["power_elec"]),
            "speed": ending("speed", init["speed"]),
            "command": ending("command", init["command"]),
            "running": ending("running", 1.0 if init["running"] else 0.0),
            "activate": np.where(k > 0, flags[np.maximum(k - 1, 0)], w.active_before),
        }

    def get_results(self, body: dict) -> tuple[str, dict]:
        """
        Results ``{"point_names": [...], "start_time": s, "final_time": s}``: every 30 s of
        the year from the warm-up's start, and the current time, within the bounds.

        Each value is what a measurement at that time reads (:meth:`advance`'s payload):
        states at the time, powers averaged over the plant step that ends there; ``oveSpeed_u``
        the command the unit got (BOPTEST: "the values used for simulation"), and
        ``oveSpeed_activate`` the flag of that step. Passed windows' samples are kept: the
        whole test's results are served.
        """
        _only(body, ("point_names", "point_name", "start_time", "final_time"), "results")
        names = _point_names(body, (*MEASUREMENTS, *INPUTS), "inputs and measurements")
        start = _number(body.get("start_time", 0.0), "start_time", finite=False)
        final = _number(body.get("final_time", self._clock), "final_time", finite=False)
        first, step, clock = self._grid_first, RESULTS_INTERVAL, self._clock
        # The grid first + step * g below clock (+1e-9), within [start, final] (+-1e-9).
        size = max(0, math.ceil((clock + 1e-9 - first) / step))
        if start <= first:
            lo = 0
        elif start > clock + step:  # infinity too
            lo = size
        else:
            lo = min(math.ceil((start - 1e-9 - first) / step), size)
        if final >= clock:
            hi = size
        elif final < first - step:  # -infinity too
            hi = 0
        else:
            hi = min(math.floor((final + 1e-9 - first) / step) + 1, size)
        on_grid = size > 0 and abs(first + step * (size - 1) - clock) <= 1e-9
        with_clock = not on_grid and start - 1e-9 <= clock <= final + 1e-9
        pieces: list[dict[str, np.ndarray]] = []
        archived = min(hi, self._archived)
        for g0, samples in self._archive:  # passed windows
            a, b = max(lo, g0), min(archived, g0 + len(samples["temp_in"]))
            if a < b:
                pieces.append({n: v[a - g0 : b - g0] for n, v in samples.items()})
        live = first + step * np.arange(max(lo, self._archived), max(hi, self._archived))
        if with_clock:
            live = np.append(live, clock)
        if live.size or not pieces:
            pieces.append(self._samples(self._window, live))
        times = first + step * np.arange(lo, max(lo, hi))
        if with_clock:
            times = np.append(times, clock)
        value = {n: np.concatenate([p[n] for p in pieces]).astype(float) for n in pieces[0]}
        temp_out = value["temp_out"] + KELVIN
        columns = {
            "reaTZon_y": value["temp_in"] + KELVIN,
            "reaXZon_y": value["hum_ratio_in"],
            "reaTOut_y": temp_out,
            "weaSta_reaWeaTDryBul_y": temp_out,
            "reaPEle_y": value["power_elec"],
            "reaSpe_y": value["speed"],
            "reaCom_y": value["command"],
            "reaOn_y": value["running"],
            INPUT_U: value["command"],
            INPUT_ACTIVATE: value["activate"],
        }
        payload = {"time": times.tolist()}
        for name in names:
            payload[name] = columns[name].tolist()
        return f"Queried results data successfully for point names {names}.", payload

    def _kpi_part(self, w: _Window) -> _KpiPart | None:
        """The KPI sums of window ``w``'s steps from ``start_time`` on (None if none)."""
        dt = self.data.dt
        first = max(self._k_start - w.base, 0)
        k = w.plant.k
        if k <= first:
            return None
        if self.band.column == "temp_in":  # the two series alone, without the time series
            trace = w.plant.trace(first)
            temp, power = trace["temp_in"][:-1], trace["power_elec"]
        else:
            ts = self._timeseries(w)
            temp = ts[self.band.column].to_numpy()[first:k]
            power = ts["power_elec"].to_numpy()[first:k]
        steps = w.base + np.arange(first, k)
        if w.base + first > self._k_start and self._kpi_parts:  # the trapezoid from before
            temp_trapezoid = np.concatenate([[self._kpi_parts[-1].last], temp])
        else:
            temp_trapezoid = temp
        hot, cold = discomfort(temp_trapezoid, self.band, dt)
        hours = self.data.price_hours(self._t0 + (steps + 0.5) * dt)
        bins = np.floor((steps - self._k_start) * dt / PEAK_WINDOW + 1e-9).astype(int)
        return _KpiPart(
            hot=hot,
            cold=cold,
            energy=energy(power, dt),
            first_hour=int(hours[0]),
            hourly=np.bincount(hours - hours[0], weights=power * dt),
            first_bin=int(bins[0]),
            bin_sums=np.bincount(bins - bins[0], weights=power),
            bin_counts=np.bincount(bins - bins[0]),
            last=float(temp[-1]),
        )

    def get_kpis(self) -> tuple[str, dict]:
        """
        BOPTEST's core KPIs from ``start_time`` (see :data:`KPI_UNITS`), over the whole test.

        Notes
        -----
        ``tdis_tot``: trapezoid integral of the distance outside [LowerSetp, UpperSetp] [K h]
        (hvaclab's :func:`~hvaclab.bench.kpis.discomfort`); ``ener_tot``: electrical energy
        over the floor area [kWh/m2], the exact integral of the step-average powers;
        ``cost_tot``: the energy of each plant step at the scenario's price then [EUR/m2];
        ``emis_tot``: ``ener_tot`` times :data:`EMISSION_FACTOR`; ``pele_tot``: highest mean
        power over 15-minute bins from ``start_time`` [kW/m2]; ``time_rat``: mean wall time
        between advances over the control step (None before the second advance);
        ``idis_tot`` is 0 (no CO2 model); ``pgas_tot``, ``pdih_tot`` are None (no gas, no
        district heating), as BOPTEST reports them. Passed windows count through their sums
        (each window's trapezoid starts from the step before it), as over one plant.
        """
        out: dict[str, float | None] = dict.fromkeys(KPI_UNITS, 0.0)
        out["pgas_tot"] = out["pdih_tot"] = None
        count = self._ratio_count
        out["time_rat"] = self._ratio_sum / count if count else None
        parts = list(self._kpi_parts)
        live = self._kpi_part(self._window)
        if live is not None:
            parts.append(live)
        if not parts:
            return "Queried KPIs successfully.", out
        e = sum(p.energy for p in parts)
        table = self.data.price_table(self.scenario["electricity_price"])
        cost = sum(
            float(np.dot(p.hourly, table[p.first_hour : p.first_hour + p.hourly.size]))
            for p in parts
        )
        n_bins = max(p.first_bin + p.bin_sums.size for p in parts)
        sums, counts = np.zeros(n_bins), np.zeros(n_bins)
        for p in parts:
            sums[p.first_bin : p.first_bin + p.bin_sums.size] += p.bin_sums
            counts[p.first_bin : p.first_bin + p.bin_counts.size] += p.bin_counts
        filled = counts > 0
        peak = float(np.max(sums[filled] / counts[filled])) / WATTS_PER_KW
        out.update(
            {
                "tdis_tot": sum(p.hot + p.cold for p in parts),
                "idis_tot": 0.0,
                "ener_tot": e / self.area,
                "cost_tot": cost / JOULES_PER_KWH / self.area,
                "emis_tot": e * EMISSION_FACTOR / self.area,
                "pele_tot": peak / self.area,
            }
        )
        return "Queried KPIs successfully.", out


# -- the tests of a service ---------------------------------------------------------------


class TestRegistry:
    """
    The tests of one service: select, look up, stop; idle tests expire, their number is capped.

    Parameters
    ----------
    max_tests : int, default 64
        Most concurrent tests on the service paths (the v0.x default test is not counted).
    idle_timeout : float, default 3600
        A test not used for this long is removed. [s]
    data : TestCaseData, optional
        The test case's data (default: :func:`default_data`, the synthetic Tirana year).
    """

    __test__ = False  # not a pytest test class

    def __init__(
        self,
        max_tests: int = MAX_TESTS,
        idle_timeout: float = IDLE_TIMEOUT,
        data: TestCaseData | None = None,
    ):
        if isinstance(max_tests, bool) or not isinstance(max_tests, int) or max_tests < 1:
            raise ConfigError(f"max_tests = {max_tests!r} must be a positive integer")
        timeout = _number(idle_timeout, "idle_timeout")
        self.data = data if data is not None else default_data()
        if timeout <= 0.0:
            raise ConfigError(f"idle_timeout = {idle_timeout!r} s must be positive")
        self.max_tests = max_tests
        self.idle_timeout = timeout
        self.tests: dict[str, ResidentialCoolingCase] = {}
        self._default: ResidentialCoolingCase | None = None

    def _new_case(self) -> ResidentialCoolingCase:
        # Each test's plant is a shallow copy of a cached template of its window
        # (TestCaseData.plant); the load test checks there is no cross-talk.
        return ResidentialCoolingCase(self.data)

    def purge(self) -> None:
        """Remove the tests idle for longer than ``idle_timeout``."""
        now = time.monotonic()
        for testid in [t for t, c in self.tests.items() if now - c.last_used > self.idle_timeout]:
            self.tests.pop(testid, None)

    def select(self, name: str) -> str:
        """A new test of ``name``; returns its id."""
        if name != TESTCASE_NAME:
            raise NotFoundError(
                f"Unknown test case {name!r}; this service runs {TESTCASE_NAME!r}."
            )
        self.purge()
        if len(self.tests) >= self.max_tests:
            raise CapacityError(
                f"the service already runs {self.max_tests} tests; stop one with "
                "PUT /stop/{testid} or wait for idle tests to expire"
            )
        testid = str(uuid.uuid4())
        self.tests[testid] = self._new_case()
        return testid

    def get(self, testid: str | None) -> ResidentialCoolingCase:
        """The test ``testid`` (None: the v0.x single test), marked as used."""
        if testid is None:
            if self._default is None:
                self._default = self._new_case()
            case = self._default
        else:
            found = self.tests.get(testid)
            if found is None:
                raise UnknownTestError(testid)
            case = found
        case.last_used = time.monotonic()
        return case

    def stop(self, testid: str) -> None:
        """Remove a test."""
        if self.tests.pop(testid, None) is None:
            raise UnknownTestError(testid)


# -- the web layer ------------------------------------------------------------------------


def _require(module: str):
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise ConfigError(
            f"the BOPTEST service needs {module}, which is not installed; "
            "install hvaclab[serve] (pip install 'hvaclab[serve]')"
        ) from None


def create_app(
    *,
    max_tests: int = MAX_TESTS,
    idle_timeout: float = IDLE_TIMEOUT,
    weather: Weather | str | None = None,
    data: TestCaseData | None = None,
):
    """
    The FastAPI application of the ``residential_cooling`` service.

    Parameters
    ----------
    weather : Weather or str, optional
        The year of weather (an EPW or CSV path, a bundled name, or a Weather); default the
        synthetic Tirana year.
    data : TestCaseData, optional
        The test case's data, instead of ``weather``.
    max_tests : int, default 64
        Cap on concurrent tests selected on the service paths.
    idle_timeout : float, default 3600
        Idle time after which a test expires. [s]

    Returns
    -------
    fastapi.FastAPI
        With the registry as ``app.state.registry``.

    Raises
    ------
    ConfigError
        If FastAPI is not installed, or for a bad setting.

    Notes
    -----
    Handlers are ``async`` and do their (short, CPU-bound) work on the event loop: requests
    are served one at a time, so no two touch a test at once and an advance pays no thread
    hand-off. Long calls (``/initialize`` with a long warm-up, an advance that opens a new
    14-day window, ``/results`` over weeks) take tens of milliseconds to seconds and hold other
    clients for that time.
    """
    fastapi = _require("fastapi")
    if data is None:
        data = default_data() if weather is None else TestCaseData(weather)
    registry = TestRegistry(max_tests=max_tests, idle_timeout=idle_timeout, data=data)
    from fastapi.exceptions import RequestValidationError
    from starlette.exceptions import HTTPException
    from starlette.requests import Request
    from starlette.responses import Response

    app = fastapi.FastAPI(
        title="hvaclab BOPTEST-compatible service",
        version=__version__,
        description=f"Test case {TESTCASE_NAME}: hvaclab's residential air conditioner.",
    )
    app.state.registry = registry
    last_purge = [time.monotonic()]

    def envelope(status: int, message: str, payload, **extra) -> Response:
        body = json.dumps(
            {"status": status, "message": message, "payload": payload, **extra},
            allow_nan=False,
        )
        return Response(body, status_code=status, media_type="application/json")

    def error(exc: Exception) -> Response:
        if isinstance(exc, CapacityError):
            return envelope(429, str(exc), None)
        if isinstance(exc, NotFoundError):
            return envelope(404, str(exc), None)
        if isinstance(exc, UnknownTestError):
            # BOPTEST's web server answers a bad testid with express-validator's
            # {"errors": [...]}; both that list and the envelope are given.
            errors = [{"msg": f"Invalid testid: {exc.testid}", "param": "testid",
                       "value": exc.testid, "location": "params"}]  # fmt: skip
            return envelope(400, str(exc), None, errors=errors)
        if isinstance(exc, HvaclabError):  # every intended error is the client's input
            return envelope(400, str(exc), None)
        # Never a traceback: the exception's class and message only.
        return envelope(500, f"internal error: {type(exc).__name__}: {exc}", None)

    @app.exception_handler(HTTPException)
    async def _http_error(request, exc):  # unknown path, wrong method: still the envelope
        return envelope(
            exc.status_code, f"{request.method} {request.url.path}: {exc.detail}", None
        )

    @app.exception_handler(RequestValidationError)
    async def _validation_error(request, exc):
        return envelope(400, f"{request.method} {request.url.path}: bad request ({exc})", None)

    def route(method: str, op: str, handler, *, needs_body: bool = False) -> None:
        """Register ``/op`` (v0.x single test) and ``/op/{testid}`` (service)."""

        async def call(request: Request, testid: str | None):
            try:
                now = time.monotonic()
                if now - last_purge[0] > 1.0:
                    registry.purge()
                    last_purge[0] = now
                body = {}
                if needs_body:
                    raw = await request.body()
                    body = parse_body(raw, request.headers.get("content-type", ""))
                case = registry.get(testid)
                message, payload = handler(case, body)
            except Exception as exc:
                return error(exc)
            return envelope(200, message, payload)

        async def single(request: Request):
            return await call(request, None)

        async def service(request: Request, testid: str):
            return await call(request, testid)

        # This module defers annotations; FastAPI needs the class itself to inject the request.
        single.__annotations__["request"] = Request
        service.__annotations__["request"] = Request

        app.add_api_route(f"/{op}", single, methods=[method], name=f"{op}_{method}")
        app.add_api_route(
            f"/{op}/{{testid}}", service, methods=[method], name=f"{op}_{method}_testid"
        )

    route("GET", "name", lambda c, b: ("Queried the name successfully.", {"name": TESTCASE_NAME}))
    route("GET", "inputs", lambda c, b: ("Queried the inputs successfully.", INPUTS))
    route(
        "GET",
        "measurements",
        lambda c, b: ("Queried the measurements successfully.", MEASUREMENTS),
    )
    route(
        "GET",
        "forecast_points",
        lambda c, b: ("Queried the forecast points successfully.", FORECAST_POINTS),
    )
    route("GET", "step", lambda c, b: c.get_step())
    route("PUT", "step", lambda c, b: c.set_step(b), needs_body=True)
    route("GET", "scenario", lambda c, b: c.get_scenario())
    route("PUT", "scenario", lambda c, b: c.set_scenario(b), needs_body=True)
    route("GET", "kpi", lambda c, b: c.get_kpis())
    route("POST", "advance", lambda c, b: c.advance(b), needs_body=True)
    route("PUT", "forecast", lambda c, b: c.get_forecast(b), needs_body=True)
    route("PUT", "results", lambda c, b: c.get_results(b), needs_body=True)

    def initialize(case, body):
        _only(body, ("start_time", "warmup_period", "final_time"), "initialize")
        final = body.get("final_time") or None  # BOPTEST's service: falsy means no end
        return case.initialize(body.get("start_time", 0.0), body.get("warmup_period", 0.0), final)

    route("PUT", "initialize", initialize, needs_body=True)

    @app.get("/version")
    async def version():
        return envelope(
            200,
            "Queried the version successfully.",
            {"version": API_VERSION, "hvaclab": __version__},
        )

    @app.get("/testcases")
    async def testcases():
        # BOPTEST's service answers this and select without the envelope.
        return Response(json.dumps([{"testcaseid": TESTCASE_NAME}]), media_type="application/json")

    @app.post("/testcases/{name}/select")
    async def select(name: str):
        try:
            testid = registry.select(name)
        except Exception as exc:
            return error(exc)
        return Response(json.dumps({"testid": testid}), media_type="application/json")

    @app.get("/status/{testid}")
    async def status(testid: str):
        # BOPTEST answers a bare JSON string ("Running" once a test has started).
        try:
            registry.get(testid)
        except Exception as exc:
            return error(exc)
        return Response(json.dumps("Running"), media_type="application/json")

    @app.put("/stop/{testid}")
    async def stop(testid: str):
        try:
            registry.stop(testid)
        except Exception as exc:
            return error(exc)
        return envelope(200, f"Stopped test {testid}.", None)

    return app


# -- running it ---------------------------------------------------------------------------

_LABEL = r"[A-Za-z0-9](?:[A-Za-z0-9-]{0,61}[A-Za-z0-9])?"
_HOSTNAME = re.compile(rf"^(?=.{{1,253}}$){_LABEL}(?:\.{_LABEL})*$")


def check_address(host: str, port: int, *, allow_zero_port: bool = False) -> tuple[str, int]:
    """
    Validate a listening address: an IP address or host name, a port in 1..65535.

    Raises
    ------
    ConfigError
        Naming the bad value.
    """
    if not isinstance(host, str) or not host.strip():
        raise ConfigError(f"host {host!r} must be an IP address or a host name")
    host = host.strip()
    try:
        ipaddress.ip_address(host)
    except ValueError:
        if not _HOSTNAME.match(host):
            raise ConfigError(f"host {host!r} is neither an IP address nor a host name") from None
    low = 0 if allow_zero_port else 1
    if isinstance(port, bool) or not isinstance(port, int) or not low <= port <= 65535:
        raise ConfigError(f"port {port!r} must be an integer in {low}..65535")
    return host, port


def _listen(host: str, port: int) -> socket.socket:
    sock = None
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
        sock = socket.socket(infos[0][0], socket.SOCK_STREAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        # Accepted connections inherit this; without it a response's header and body writes
        # meet the client's delayed ACK (Nagle) and every request takes about 40 ms.
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        sock.bind(infos[0][4])
    except OSError as exc:
        if sock is not None:
            sock.close()
        raise ConfigError(f"cannot listen on {host}:{port} ({exc})") from None
    sock.listen(128)
    sock.set_inheritable(True)
    return sock


def _uvicorn_server(app, log_level: str):
    uvicorn = _require("uvicorn")
    config = uvicorn.Config(app, log_level=log_level, access_log=False, lifespan="off")
    return uvicorn.Server(config)


def serve(
    host: str = "127.0.0.1",
    port: int = 5000,
    *,
    max_tests: int = MAX_TESTS,
    idle_timeout: float = IDLE_TIMEOUT,
    log_level: str = "info",
    weather: str | Weather | None = None,
) -> None:
    """
    Run the service with uvicorn until interrupted (``hvaclab serve``).

    Parameters
    ----------
    host : str, default "127.0.0.1"
        Address to listen on (an IP address or a host name; ``0.0.0.0`` for all interfaces).
    port : int, default 5000
        TCP port (BOPTEST v0.x used 5000).
    max_tests : int, default 64
        Cap on concurrent tests.
    idle_timeout : float, default 3600
        Idle time after which a test expires. [s]
    log_level : str, default "info"
        uvicorn's log level.
    weather : str or Weather, optional
        The year of weather (``hvaclab serve --weather FILE.epw``); default the synthetic
        Tirana year.

    Raises
    ------
    ConfigError
        For a bad host or port, an address that cannot be bound, or missing FastAPI/uvicorn.
    """
    host, port = check_address(host, port)
    if log_level not in ("critical", "error", "warning", "info", "debug", "trace"):
        raise ConfigError(f"log_level {log_level!r} is not a uvicorn log level")
    app = create_app(max_tests=max_tests, idle_timeout=idle_timeout, weather=weather)
    server = _uvicorn_server(app, log_level)
    sock = _listen(host, port)  # bound here so a busy port is a ConfigError, not an exit
    try:
        server.run(sockets=[sock])
    finally:
        sock.close()


@contextlib.contextmanager
def serve_in_thread(
    app=None, host: str = "127.0.0.1", port: int = 0, *, log_level: str = "warning"
) -> Iterator[str]:
    """
    Run the service in a background thread for the duration of a ``with`` block.

    Parameters
    ----------
    app : fastapi.FastAPI, optional
        Default: a new :func:`create_app`.
    host : str, default "127.0.0.1"
    port : int, default 0
        0 picks a free port.
    log_level : str, default "warning"

    Yields
    ------
    str
        The base URL, e.g. ``"http://127.0.0.1:54321"``.

    Examples
    --------
    >>> with serve_in_thread() as url:                      # doctest: +SKIP
    ...     result = boptest.run(make(reference_id()), url)
    """
    host, port = check_address(host, port, allow_zero_port=True)
    app = app if app is not None else create_app()
    server = _uvicorn_server(app, log_level)
    sock = _listen(host, port)
    bound_host, bound_port = sock.getsockname()[:2]
    thread = threading.Thread(
        target=server.run, kwargs={"sockets": [sock]}, name="hvaclab-serve", daemon=True
    )
    thread.start()
    deadline = time.monotonic() + 10.0
    while not server.started:
        if not thread.is_alive() or time.monotonic() > deadline:
            sock.close()
            raise ConfigError(f"the service did not start on {host}:{bound_port}")
        time.sleep(0.005)
    shown = f"[{bound_host}]" if ":" in bound_host else bound_host
    try:
        yield f"http://{shown}:{bound_port}"
    finally:
        server.should_exit = True
        thread.join(timeout=10.0)
        sock.close()
