"""
The scenarios of ``residential_cooling`` (``PUT /scenario``).

Its price scenarios (instances of :class:`~hvaclab.home.tariff.Tariff`:
:func:`~hvaclab.home.presets.boptest_tariffs`, whose module says where the figures come from;
Albania's own grid, mostly hydropower, would make emis_tot near 0), the time periods found on
the year's cooling load, and the validation of a scenario.

The forecast errors of the uncertainty scenarios are BOPTEST's emulator, in
:mod:`hvaclab.sim.forecast`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hvaclab.errors import ConfigError
from hvaclab.home.presets import BOPTEST_PRICES, boptest_tariffs
from hvaclab.home.presets import EMISSION_FACTOR as EMISSION_FACTOR  # the service's figures
from hvaclab.home.presets import PRICE_CONSTANT as PRICE_CONSTANT
from hvaclab.home.presets import PRICE_DAY as PRICE_DAY
from hvaclab.home.presets import PRICE_NIGHT as PRICE_NIGHT
from hvaclab.interfaces.boptest.bodies import check_fields
from hvaclab.plant.house import HouseParams, house_network, solar_gains
from hvaclab.sim.scenario import WARMUP_HOURS
from hvaclab.units import SECONDS_PER_DAY, SECONDS_PER_HOUR
from hvaclab.weather import Weather

#: The ``electricity_price`` scenarios (:data:`~hvaclab.home.presets.BOPTEST_PRICES`).
ELECTRICITY_PRICES = BOPTEST_PRICES
#: The scenario's keys, in BOPTEST's order (``GET /scenario``).
SCENARIO_KEYS = (
    "electricity_price",
    "time_period",
    "temperature_uncertainty",
    "solar_uncertainty",
    "seed",
)
UNCERTAINTY_LEVELS = ("none", "low", "medium", "high")
#: Longest forecast horizon under an uncertainty scenario (BOPTEST's ``testcase.py``). [s]
UNCERTAIN_HORIZON_MAX = 48 * 3600.0

#: A scenario period: 14 days after a 7-day warm-up (BOPTEST's time periods). [s]
PERIOD_LENGTH = 14 * SECONDS_PER_DAY
PERIOD_WARMUP = 7 * SECONDS_PER_DAY
#: BOPTEST chooses period centres between day 14 and day 358 (``data/find_days.py``). [day]
PERIOD_CENTRE_FIRST, PERIOD_CENTRE_LAST = 14, 358
#: Indoor temperature at which the cooling load that chooses the periods is evaluated (the
#: study's set-point, REFERENCE section 1). [°C]
LOAD_TEMP_IN = 26.0
#: Indoor temperature at which the heating load that chooses the heating periods is evaluated
#: (BOPTEST's heat-pump case holds 21 °C when occupied; the heating PI's set-point). [°C]
LOAD_TEMP_IN_HEAT = 21.0


@dataclass(frozen=True)
class Period:
    """A scenario time period (``PUT /scenario {"time_period": name}``)."""

    name: str
    """``study_48h``, ``peak_cool_day``, ``typical_cool_day``, ``peak_heat_day``,
    ``typical_heat_day`` or ``full_period``."""
    start: float
    """Start of the test (KPIs count from here). [s]"""
    end: float
    """End of the test. [s]"""
    warmup: float
    """Warm-up before ``start``, run by the baseline. [s]"""
    description: str
    """How it was chosen."""


def hourly_prices(weather: Weather, duration: float) -> dict[str, np.ndarray]:
    """
    The hourly rates of each ``electricity_price`` scenario from time 0.

    The scenarios are :class:`~hvaclab.home.tariff.Tariff` instances
    (:func:`~hvaclab.home.presets.boptest_tariffs`), sampled each hour.

    Parameters
    ----------
    weather : Weather
        The year (its local time of day sets the day and night rates).
    duration : float
        Length of the data from its first stamp. [s]

    Returns
    -------
    dict
        Scenario name -> rates, one an hour from time 0 and one past the end. [EUR/kWh]
    """
    n = math.ceil(duration / SECONDS_PER_HOUR) + 1
    times = weather.times(np.arange(n) * SECONDS_PER_HOUR + 1.0)
    return {
        name: tariff.sample(times).price_import
        for name, tariff in boptest_tariffs(weather, duration).items()
    }


def cooling_load(house: HouseParams, weather: Weather, stamps: np.ndarray) -> np.ndarray:
    """
    The quasi-steady sensible cooling load at :data:`LOAD_TEMP_IN` at each stamp [W].

    Envelope conductance times the outdoor-indoor difference, plus solar and internal gains.

    Parameters
    ----------
    house : HouseParams
    weather : Weather
    stamps : numpy.ndarray
        The weather's stamps from its first. [s]
    """
    sample = weather.sample(stamps)
    gains = solar_gains(house, weather, stamps)
    ua = house_network(house).ua
    internal = house.internal_gains * house.floor_area
    load = ua * (sample["temp_out"] - LOAD_TEMP_IN) + internal
    return np.maximum(load + gains["solar_windows"] + gains["solar_opaque"], 0.0)


def heating_load(house: HouseParams, weather: Weather, stamps: np.ndarray) -> np.ndarray:
    """
    The quasi-steady heating load at :data:`LOAD_TEMP_IN_HEAT` at each stamp [W].

    Envelope conductance times the indoor-outdoor difference, less solar and internal gains
    (the mirror of :func:`cooling_load`; BOPTEST's heat-pump case uses its baseline's simulated
    condenser heat, ``reaQHeaPumCon_y``).
    """
    sample = weather.sample(stamps)
    gains = solar_gains(house, weather, stamps)
    ua = house_network(house).ua
    internal = house.internal_gains * house.floor_area
    load = ua * (LOAD_TEMP_IN_HEAT - sample["temp_out"]) - internal
    return np.maximum(load - gains["solar_windows"] - gains["solar_opaque"], 0.0)


def peak_and_typical(loads: np.ndarray, stamps: np.ndarray) -> tuple[int, int] | None:
    """
    BOPTEST's peak and typical days of a load (``data/find_days.py``), or None without one.

    The peak is the day of the highest load among days :data:`PERIOD_CENTRE_FIRST` to
    :data:`PERIOD_CENTRE_LAST`; the typical day, among the same days, the one whose highest
    load is the largest at or below the median of every day's highest load (over the days with a
    load above 1 W).

    Parameters
    ----------
    loads : numpy.ndarray
        The load at the stamps. [W]
    stamps : numpy.ndarray
        Seconds from the first stamp. [s]
    """
    day = np.floor(stamps / SECONDS_PER_DAY + 1e-9).astype(int)
    n_days = int(day.max())
    daily = np.zeros(n_days + 1)
    np.maximum.at(daily, day, loads)
    daily = daily[:n_days]
    centres = np.arange(n_days)
    ok = (centres >= PERIOD_CENTRE_FIRST) & (centres <= PERIOD_CENTRE_LAST)
    if not daily[ok].max() > 1.0:
        return None
    peak = int(np.flatnonzero(ok)[np.argmax(daily[ok])])
    median = float(np.median(daily[daily > 1.0]))
    below = ok & (daily <= median)
    typical = int(np.flatnonzero(below)[np.argmax(daily[below])])
    return peak, typical


def find_periods(
    weather: Weather,
    stamps: np.ndarray,
    duration: float,
    load: Callable[[], np.ndarray],
    heat_load: Callable[[], np.ndarray] | None = None,
) -> dict[str, Period]:
    """
    The scenario time periods of a year of weather (see :class:`~.data.TestCaseData`).

    Parameters
    ----------
    weather : Weather
        The year (``study_48h`` needs one that starts on 1 January).
    stamps : numpy.ndarray
        Its stamps from the first. [s]
    duration : float
        Its length. [s]
    load : callable
        The cooling load at the stamps (:func:`cooling_load`) [W], called for a full year only.
    heat_load : callable, optional
        The heating load at the stamps (:func:`heating_load`) [W], for the heating periods
        ``peak_heat_day`` and ``typical_heat_day`` (a unit that heats).

    Returns
    -------
    dict
        Period name -> :class:`Period`.
    """
    periods: dict[str, Period] = {}
    start = weather.start
    july15 = start.replace(month=7, day=15, hour=0, minute=0) if start.month == 1 else None
    if july15 is not None:
        t = (july15 - start).total_seconds()
        warmup = WARMUP_HOURS * SECONDS_PER_HOUR
        if t - warmup >= 0.0 and t + 2 * SECONDS_PER_DAY <= duration:
            periods["study_48h"] = Period(
                "study_48h", t, t + 2 * SECONDS_PER_DAY, warmup,
                "the study's 15-16 July (48 h) after the benchmark's 24 h warm-up",
            )  # fmt: skip
    if duration >= 365 * SECONDS_PER_DAY - 1.0:
        kinds = [("cool", load)] + ([("heat", heat_load)] if heat_load is not None else [])
        for kind, of in kinds:
            found = peak_and_typical(of(), stamps)
            if found is None:
                continue
            what = "cooling" if kind == "cool" else "heating"
            for name, centre, how in (
                (f"peak_{kind}_day", found[0], f"the year's highest 15-minute {what} load"),
                (f"typical_{kind}_day", found[1],
                 f"the daily highest 15-minute {what} load closest below the median"),
            ):  # fmt: skip
                t0 = centre * SECONDS_PER_DAY - 7 * SECONDS_PER_DAY
                periods[name] = Period(
                    name, t0, t0 + PERIOD_LENGTH, PERIOD_WARMUP,
                    f"14 days centred on day {centre} ({how}), 7-day warm-up",
                )  # fmt: skip
    periods["full_period"] = Period(
        "full_period", 0.0, duration, 0.0,
        "the whole weather data from time 0, without a warm-up (nothing precedes time 0)",
    )  # fmt: skip
    return periods


def default_scenario() -> dict:
    """A new test's scenario: the constant price, no period, no uncertainty, no seed."""
    scenario: dict = dict.fromkeys(SCENARIO_KEYS)
    scenario["electricity_price"] = "constant"
    return scenario


@dataclass(frozen=True)
class ScenarioChange:
    """A validated ``PUT /scenario`` body (:func:`read_scenario`)."""

    price: str | None
    """The ``electricity_price`` sent (None: left as it is)."""
    period: str | None
    """The ``time_period`` sent (None: none; the test is not re-initialised)."""
    levels: dict[str, str | None]
    """``temperature_uncertainty`` and ``solar_uncertainty`` (None: no uncertainty)."""
    seed: int | None
    """The seed (None: none)."""

    def apply(self, scenario: dict) -> dict:
        """
        Set the change into ``scenario`` and return the payload.

        As in BOPTEST, an uncertainty or seed left out is reset to none. The payload holds every
        key, the value set by this change or null (the caller sets ``time_period`` to the period's
        initial state).
        """
        payload: dict = dict.fromkeys(SCENARIO_KEYS)
        if self.price:
            scenario["electricity_price"] = payload["electricity_price"] = self.price
        for name, level in self.levels.items():
            scenario[name] = payload[name] = level
        scenario["seed"] = payload["seed"] = self.seed
        if self.period:
            scenario["time_period"] = self.period
        return payload


def read_scenario(body: dict, periods) -> ScenarioChange:
    """
    Validate a ``PUT /scenario`` body, as BOPTEST's ``set_scenario``: every key optional.

    Parameters
    ----------
    body : dict
        Keys of :data:`SCENARIO_KEYS` only.
    periods : collection of str
        The test case's period names.

    Raises
    ------
    ConfigError
        For an unknown key or value (BOPTEST's wording).
    """
    check_fields(body, SCENARIO_KEYS, "scenario")
    price = body.get("electricity_price")
    if price and price not in ELECTRICITY_PRICES:
        raise ConfigError(
            f"Scenario parameter electricity_price is {price!r}, but should be 'constant', "
            "'dynamic', or 'highly_dynamic'."
        )
    period = body.get("time_period")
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
    return ScenarioChange(price or None, period or None, levels, seed or None)
