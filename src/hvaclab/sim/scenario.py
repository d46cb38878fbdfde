"""
A scenario: everything a run is made of except the controller.

The weather period, the house, the unit, the comfort band, the plant step, the warm-up before
the period, the forecast and the seed; for a unit that heats, the modes it runs in, the heating
band and the changeover's settings. A benchmark is a scenario and many controllers; a
sweep's case is a scenario and one controller; ``hvaclab simulate``, the BOPTEST service, the
Gymnasium environment and the hardware runtime build their plants from one. Strings are
parsed at the edges (the command line, TOML files): a scenario holds objects.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

from hvaclab.comfort import HEATING_DEFINITIONS, ComfortBand, SeasonalComfort, default_band
from hvaclab.control.changeover import COOL, ChangeoverSettings, check_modes
from hvaclab.errors import ConfigError
from hvaclab.home.home import Home
from hvaclab.io import settings_hash
from hvaclab.plant.fingerprint import fingerprint
from hvaclab.plant.heat_pump import HeatPumpParams
from hvaclab.plant.house import HouseParams
from hvaclab.plant.plant import Plant
from hvaclab.ranges import check_step, check_warmup
from hvaclab.sim.forecast import ForecastProvider, ForecastSpec
from hvaclab.units import SECONDS_PER_HOUR
from hvaclab.weather import Weather, tirana_2023_07
from hvaclab.weather.core import with_warmup

__all__ = ["WARMUP_HOURS", "Scenario"]

#: Default warm-up before the period, run with the same controller, outside the KPIs
#: (BOPTEST runs a warm-up before its test periods). [h]
WARMUP_HOURS = 24.0


@dataclass(frozen=True, eq=False)
class Scenario:
    """
    Everything a run is made of except the controller.

    Examples
    --------
    >>> from hvaclab import Scenario
    >>> scenario = Scenario()                  # Tirana, 15-16 July 2023, 24 h warm-up
    >>> plant = scenario.plant()               # warm-up and period, at 10 s steps
    >>> plant.n_steps
    25920
    """

    weather: Weather = field(default_factory=tirana_2023_07)
    """The period the KPIs cover (the warm-up comes before it)."""
    house: HouseParams = field(default_factory=HouseParams)
    """The house."""
    heat_pump: HeatPumpParams = field(default_factory=HeatPumpParams)
    """The unit."""
    band: ComfortBand = field(default_factory=default_band)
    """The comfort band: the KPIs' and the controllers' that use one; with heating, the cooling
    season's band."""
    dt: float = 10.0
    """The plant step. [s]"""
    warmup_hours: float = WARMUP_HOURS
    """Warm-up before the period, run with the same controller, outside the KPIs (BOPTEST
    runs one before its test periods). [h]"""
    warmup_source: Weather | None = None
    """The data :attr:`weather` was cut from: the warm-up uses its hours before the period
    when it has them, else the period's first day repeated
    (:func:`~hvaclab.weather.core.with_warmup`)."""
    forecast: ForecastSpec = field(default_factory=ForecastSpec)
    """The controllers' forecast."""
    seed: int = 0
    """Seed of the controller and of the forecast errors."""
    home: Home | None = None
    """The home around the unit: tariff, PV, base load, battery, demand-response events
    (:class:`~hvaclab.home.home.Home`); None: the unit alone, as the study."""
    modes: tuple[str, ...] = ("cool",)
    """The modes the unit runs in: ``("cool",)`` (as before), ``("heat",)`` or
    ``("heat", "cool")`` (a reversible unit; :func:`hvaclab.design.seasons.auto_modes` gives
    those a period calls for)."""
    heating_band: ComfortBand = field(default_factory=lambda: HEATING_DEFINITIONS["study"])
    """The heating season's band (used where the unit heats)."""
    changeover: ChangeoverSettings = field(default_factory=ChangeoverSettings)
    """Deadband and minimum time of the mode changeover (a unit that heats and cools)."""

    def __post_init__(self) -> None:
        for name, kind in (("weather", Weather), ("house", HouseParams),
                           ("heat_pump", HeatPumpParams), ("band", ComfortBand),
                           ("forecast", ForecastSpec), ("heating_band", ComfortBand),
                           ("changeover", ChangeoverSettings)):  # fmt: skip
            if not isinstance(getattr(self, name), kind):
                raise ConfigError(
                    f"Scenario.{name} must be a {kind.__name__}, "
                    f"got {type(getattr(self, name)).__name__}"
                )
        if self.warmup_source is not None and not isinstance(self.warmup_source, Weather):
            raise ConfigError("Scenario.warmup_source must be a Weather or None")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int):
            raise ConfigError(f"Scenario.seed must be an int, got {self.seed!r}")
        if self.home is not None:
            if not isinstance(self.home, Home):
                raise ConfigError(f"Scenario.home must be a Home, got {type(self.home).__name__}")
            self.home.check_period(self.weather.start, self.weather.data.index[-1])
        object.__setattr__(self, "dt", check_step(self.dt, self.weather.duration))
        object.__setattr__(self, "warmup_hours", check_warmup(self.warmup_hours, self.dt))
        modes = check_modes(self.modes, "Scenario.modes")
        object.__setattr__(self, "modes", modes)
        if "heat" in modes and not self.heat_pump.reversible:
            raise ConfigError("Scenario.modes heat: this unit only cools (reversible = false)")
        if "heat" in modes:
            SeasonalComfort(self.heating_band, self.band)  # the two must go together

    @property
    def heats(self) -> bool:
        """Whether the unit heats in this scenario."""
        return "heat" in self.modes

    @property
    def cools(self) -> bool:
        """Whether the unit cools in this scenario."""
        return COOL in self.modes

    @property
    def seasons(self) -> SeasonalComfort | None:
        """The two bands of a scenario that heats and cools (None otherwise)."""
        return SeasonalComfort(self.heating_band, self.band) if len(self.modes) == 2 else None

    @property
    def score_band(self) -> ComfortBand:
        """The band the KPIs are scored on.

        The cooling band cooling only (as before), the heating band heating only, the year's
        band (:attr:`SeasonalComfort.year`) heating and cooling.
        """
        if self.modes == ("cool",):
            return self.band
        if self.modes == ("heat",):
            return self.heating_band
        return SeasonalComfort(self.heating_band, self.band).year

    def build_context(self) -> dict[str, Any]:
        """What :func:`hvaclab.design.build` takes from the scenario besides the plant."""
        if not self.heats:
            return {"band": self.band}
        return {"band": self.band, "modes": self.modes, "heating_band": self.heating_band,
                "changeover": self.changeover}  # fmt: skip

    def replace(self, **changes: Any) -> Scenario:
        """A copy with some fields changed (checked as a new scenario)."""
        return dataclasses.replace(self, **changes)

    @property
    def warmup_seconds(self) -> float:
        """The warm-up [s]."""
        return self.warmup_hours * SECONDS_PER_HOUR

    @cached_property
    def _extended(self) -> tuple[Weather, str]:
        return with_warmup(self.weather, self.warmup_hours, self.warmup_source)

    @property
    def plant_weather(self) -> Weather:
        """The plant's weather: the warm-up, then the period."""
        return self._extended[0]

    @property
    def warmup_weather(self) -> str:
        """Where the warm-up's weather comes from.

        One of ``"preceding data"``, ``"first day repeated"`` or ``"none"``.
        """
        return self._extended[1]

    def plant(self) -> Plant:
        """A new plant of this scenario (the warm-up, then the period)."""
        return Plant(self.house, self.heat_pump, self.plant_weather, dt=self.dt)

    def provider(self) -> ForecastProvider:
        """A new forecast provider of the plant's weather."""
        return self.forecast.provider(self.plant_weather, seed=self.seed)

    def plant_fingerprint(self) -> dict[str, Any]:
        """The fingerprint of :meth:`plant`, without building it.

        As :func:`hvaclab.plant.fingerprint.fingerprint` computes it.
        """
        return fingerprint(self.house, self.heat_pump, self.plant_weather, self.dt)

    def fingerprint(self) -> dict[str, Any]:
        """
        What identifies the scenario.

        Its plant's fingerprint, the band, the forecast, the warm-up and the seed.

        Returns
        -------
        dict
            ``hash`` of everything below, ``plant`` (:meth:`plant_fingerprint`), ``band``,
            ``forecast`` (its spelling), ``warmup_hours`` [h], ``seed`` and, with a home,
            ``home`` (:meth:`~hvaclab.home.home.Home.describe`).
        """
        out: dict[str, Any] = {
            "plant": self.plant_fingerprint(),
            "band": self.band.to_dict(),
            "forecast": self.forecast.label,
            "warmup_hours": self.warmup_hours,
            "seed": self.seed,
        }
        if self.heats:  # a scenario that only cools keeps the fingerprint it always had
            out["modes"] = list(self.modes)
            out["heating_band"] = self.heating_band.to_dict()
            out["changeover"] = self.changeover.to_dict()
        if self.home is not None:  # only then: the unit alone keeps its fingerprint
            out["home"] = self.home.describe()
        out["hash"] = settings_hash(out)
        return out
