"""
The read-only part of the ``residential_cooling`` test case, shared by all its tests.

A year of weather, its scenario periods and price series, the comfort band, and the plants built
for the windows a test is chained from.
"""

from __future__ import annotations

import collections
import copy
import dataclasses
import functools
import math
import threading

import numpy as np

from hvaclab.comfort import HEATING_DEFINITIONS, ComfortBand, SeasonalComfort, default_band
from hvaclab.control.changeover import ChangeoverSettings, check_modes
from hvaclab.design.seasons import auto_modes
from hvaclab.errors import ConfigError
from hvaclab.interfaces.boptest.bodies import read_number
from hvaclab.interfaces.boptest.scenario import (
    cooling_load,
    find_periods,
    heating_load,
    hourly_prices,
)
from hvaclab.plant.heat_pump import HeatPumpParams
from hvaclab.plant.house import HouseParams
from hvaclab.plant.plant import Plant
from hvaclab.units import SECONDS_PER_DAY, SECONDS_PER_HOUR
from hvaclab.weather import Weather, load_weather
from hvaclab.weather.tirana_year import tirana_year

#: Plant step. [s]
PLANT_DT = 10.0
#: A test runs on to the end of the data (BOPTEST's unbounded ``end_time``) on consecutive
#: plants of this length, each started from the state the one before ends in
#: (:meth:`~hvaclab.plant.plant.Plant.state`), so that a test holds one window's 10 s log,
#: not the year's. [s]
WINDOW = 14 * SECONDS_PER_DAY
#: Plants kept built for reuse: the first two windows of tests (scenario periods, repeated
#: start times); later windows of long tests are built for the test alone. [-]
TEMPLATE_CACHE = 8
CACHED_WINDOWS = 2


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
        Comfort bounds (default 24-27 °C); where the unit heats, the cooling season's.
    window : float, default :data:`WINDOW`
        Length of the plant windows a test is chained from. [s]
    modes : sequence of str, optional
        The modes the baseline runs the unit in (default: those the year calls for,
        :func:`~hvaclab.design.seasons.auto_modes`: heating and cooling on the Tirana year).
    heating_band : ComfortBand, optional
        The heating season's bounds (default 20-25 °C).
    changeover : ChangeoverSettings, optional
        The baseline's changeover between heating and cooling.

    Notes
    -----
    The periods ``peak_cool_day`` and ``typical_cool_day`` are chosen as BOPTEST's
    ``data/find_days.py`` chooses them, on the house's quasi-steady sensible cooling load at
    :data:`~.scenario.LOAD_TEMP_IN` (envelope conductance times the outdoor-indoor
    difference, plus solar and internal gains, 15-minute values; BOPTEST uses its baseline's
    simulated load): the period is centred on the day with the year's highest 15-minute load
    (peak), or on the day whose highest 15-minute load is the largest at or below the median
    of all days' highest loads (typical, median over days with a load above 1 W), among days
    14 to 358; it starts 7 days before that day, lasts 14 days and has a 7-day warm-up.
    ``study_48h`` is 15-16 July with the benchmark's 24 h warm-up; ``full_period`` the whole
    data from time 0 without a warm-up (nothing precedes time 0: BOPTEST's ``initialize``
    warms up from ``max(start_time - warmup_period, 0)``). Where the unit heats,
    ``peak_heat_day`` and ``typical_heat_day`` are chosen by the same rule on the quasi-steady
    heating load at :data:`~.scenario.LOAD_TEMP_IN_HEAT` (BOPTEST's heat-pump case uses its
    baseline's condenser heat, ``reaQHeaPumCon_y``), and a test is scored on its period's band
    (:meth:`period_band`).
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
        modes=None,
        heating_band: ComfortBand | None = None,
        changeover: ChangeoverSettings | None = None,
    ):
        window = read_number(window, "window")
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
        self.heating_band = heating_band or HEATING_DEFINITIONS["study"]
        self.changeover = changeover or ChangeoverSettings()
        self.modes = (
            check_modes(modes) if modes is not None else auto_modes(self.weather, self.heat_pump)
        )
        if "heat" in self.modes:
            SeasonalComfort(self.heating_band, self.band)  # the two must go together
        self.dt = PLANT_DT
        self.area = float(self.house.floor_area)
        index = self.weather.data.index
        self.stamps = np.asarray((index - index[0]).total_seconds(), dtype=float)
        self.spacing = float(self.weather.spacing)
        self.duration = float(self.stamps[-1])
        self._prices = hourly_prices(self.weather, self.duration)
        heat = self.heating_load if "heat" in self.modes else None
        self.periods = find_periods(
            self.weather, self.stamps, self.duration, self.cooling_load, heat
        )
        self._templates: collections.OrderedDict[tuple[int, int], Plant] = (
            collections.OrderedDict()
        )
        self._lock = threading.Lock()

    # -- boundary series ------------------------------------------------------------------

    def price(self, scenario: str, seconds) -> np.ndarray:
        """Electricity price of a scenario at times of the year, hourly rates [EUR/kWh]."""
        return self._prices[scenario][self.price_hours(seconds)]

    def price_table(self, scenario: str) -> np.ndarray:
        """Hourly rates of a price scenario from time 0 (:meth:`price`) [EUR/kWh]."""
        return self._prices[scenario]

    def price_hours(self, seconds) -> np.ndarray:
        """Index in :meth:`price_table` of the rate at times of the year."""
        n = self._prices["constant"].size
        hour = np.floor(np.asarray(seconds, dtype=float) / SECONDS_PER_HOUR).astype(int)
        return np.clip(hour, 0, n - 1)

    def sample(self, seconds) -> dict[str, np.ndarray]:
        """Weather at times of the year, the last value held beyond the data."""
        return self.weather.sample(np.clip(np.asarray(seconds, dtype=float), 0.0, self.duration))

    def cooling_load(self) -> np.ndarray:
        """The quasi-steady sensible cooling load at each stamp (see Notes of the class) [W]."""
        return cooling_load(self.house, self.weather, self.stamps)

    def heating_load(self) -> np.ndarray:
        """The quasi-steady heating load at each stamp (see Notes of the class) [W]."""
        return heating_load(self.house, self.weather, self.stamps)

    def build_context(self) -> dict:
        """What :func:`hvaclab.design.build` takes for the baseline besides the unit."""
        if "heat" not in self.modes:
            return {"band": self.band}
        return {"band": self.band, "modes": self.modes, "heating_band": self.heating_band,
                "changeover": self.changeover}  # fmt: skip

    def period_band(self, name: str | None) -> ComfortBand:
        """
        The band a test of a period is scored on.

        A heating period's the heating band; a cooling period's the cooling band; ``full_period``
        and a test of the client's own window (``name`` None), where the unit heats and cools,
        the year's (:attr:`~hvaclab.comfort.SeasonalComfort.year`: a February test is not
        scored on the summer band); on a cooling-only case the cooling band.
        """
        if name is not None and name.endswith("_heat_day"):
            return self.heating_band
        if name in ("full_period", None) and len(self.modes) == 2:
            return SeasonalComfort(self.heating_band, self.band).year
        return self.band

    @classmethod
    def from_plant(cls, plant: Plant) -> TestCaseData:
        """The test case of one plant: its weather, house and unit.

        The plant itself (copied) serves the window of its whole weather.
        """
        data = cls(plant.weather, plant.house, plant.heat_pump)
        data.dt = plant.dt
        data.window = max(data.window, data.duration)  # that plant serves a whole test
        data._templates[(0, len(data.stamps) - 1)] = plant
        return data

    # -- plants ---------------------------------------------------------------------------

    def first_stamp(self, seconds: float) -> float:
        """The last stamp at or before ``seconds`` (a plant starts on a stamp) [s]."""
        return float(math.floor(seconds / self.spacing + 1e-9) * self.spacing)

    def stamp_after(self, seconds: float) -> int:
        """Index of the first stamp at or after ``seconds``, the data's last at the latest."""
        return min(math.ceil(seconds / self.spacing - 1e-9), len(self.stamps) - 1)

    def between(self, i0: int, i1: int) -> Weather:
        """The weather from stamp ``i0`` to stamp ``i1``, both included (time 0 at ``i0``)."""
        return dataclasses.replace(self.weather, data=self.weather.data.iloc[i0 : i1 + 1].copy())

    def plant(self, t0: float, t1: float, *, cache: bool = True) -> Plant:
        """
        A plant over ``[t0, t1]`` of the year.

        ``t0`` is on a stamp; its weather runs to the stamp at or after ``t1``. With ``cache``, a
        shallow copy of a cached template: it shares only read-only boundary arrays and the
        stateless performance-map interpolator, and its reset (by the loop) rebinds every piece of
        mutable state.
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


@functools.lru_cache(maxsize=1)
def default_data() -> TestCaseData:
    """The default test case data (the synthetic Tirana year), built once per process."""
    return TestCaseData()
