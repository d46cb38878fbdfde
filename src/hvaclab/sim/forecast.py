"""
Weather forecasts for controllers: perfect, noisy and persistence; and BOPTEST's emulator.

Perfect is the study's; noisy has AR(1) errors of a given RMSE. BOPTEST's forecast error emulator
(AR(1) errors of its uncertainty scenarios) is what the BOPTEST-compatible service serves.

A forecast issued at time ``t`` gives the outdoor temperature and global irradiance at
``t + k * step`` for ``k = 0 .. horizon`` (``k = 0`` is now). Providers see the true weather;
controllers see only what the provider hands them.

Both error models are AR(1) along the lead time. :class:`NoisyForecast`'s is hvaclab's own
(zero error now, one stationary RMSE); BOPTEST's (:func:`boptest_temperature_forecast`,
:func:`boptest_solar_forecast`) has a random first error, a drift and, for the irradiance,
Laplace errors, on hourly points, with the parameters BOPTEST fitted for its three levels.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hvaclab.errors import ConfigError
from hvaclab.ranges import is_number
from hvaclab.weather import Weather
from hvaclab.weather.forecast import ERROR_CORRELATION_TIME as ERROR_CORRELATION_TIME
from hvaclab.weather.forecast import Forecast, noisy_errors


class ForecastProvider:
    """
    Base of the forecast providers.

    Parameters
    ----------
    weather : hvaclab.weather.Weather
        The true weather.
    """

    kind = "perfect"

    def __init__(self, weather):
        self.weather = weather
        self._grids: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        self._counts: dict[float, int] = {}

    def reset(self, *, seed: int | None = None) -> None:
        """Start again (a noisy provider reseeds its errors)."""

    def _grid(self, step: float, horizon: int):
        """The truth on the grid k * step over the period plus a horizon, sampled once."""
        grid = self._grids.get(step)
        needed = self._period_samples(step) + horizon + 1
        if grid is None or grid[0].size < needed:
            times = np.clip(step * np.arange(needed), 0.0, self.weather.duration)
            sample = self.weather.sample(times)
            grid = self._grids[step] = (sample["temp_out"], sample["ghi"])
        return grid

    def _period_samples(self, step: float) -> int:
        """Samples of ``step`` over the period (cached: asked at every controller call)."""
        count = self._counts.get(step)
        if count is None:
            count = self._counts[step] = int(np.ceil(self.weather.duration / step))
        return count

    def _truth(self, time: float, step: float, horizon: int):
        k = time / step
        if abs(k - round(k)) < 1e-9 and k >= 0:  # on the controller's grid: slice the cache
            temp, ghi = self._grid(step, horizon)
            k = round(k)
            return temp[k : k + horizon + 1].copy(), ghi[k : k + horizon + 1].copy()
        times = time + step * np.arange(horizon + 1)
        sample = self.weather.sample(np.clip(times, 0.0, self.weather.duration))
        return sample["temp_out"], sample["ghi"]

    def __call__(self, time: float, step: float, horizon: int) -> Forecast:
        """The forecast issued at ``time`` [s] for ``horizon`` steps of ``step`` [s]."""
        temp, ghi = self._truth(time, step, horizon)
        return Forecast(time=time, step=step, temp_out=temp, ghi=ghi)


class PerfectForecast(ForecastProvider):
    """The true future weather (the study's assumption)."""


class PersistenceForecast(ForecastProvider):
    """Tomorrow is like now: the current outdoor temperature and irradiance held."""

    kind = "persistence"

    def __call__(self, time, step, horizon):
        """The current weather held over the horizon: ``horizon + 1`` points."""
        temp, ghi = self._truth(time, step, 0)
        return Forecast(
            time=time,
            step=step,
            temp_out=np.full(horizon + 1, temp[0]),
            ghi=np.full(horizon + 1, ghi[0]),
        )


#: Largest RMSE of a noisy forecast. [K]
NOISY_RMSE_MAX = 10.0


class NoisyForecast(ForecastProvider):
    r"""
    The truth plus an AR(1) error along the lead time, zero now and of RMSE ``rmse`` far ahead.

    Parameters
    ----------
    weather : Weather
        The true weather.
    rmse : float
        Stationary root-mean-square error of the temperature forecast. [K]
    seed : int, optional
        Seed of the error generator (each issue draws a new error path).

    Notes
    -----
    :math:`e_0 = 0`, :math:`e_k = \phi e_{k-1} + \sigma\sqrt{1 - \phi^2}\, w_k`,
    :math:`\phi = e^{-\Delta t / \tau}` with :math:`\tau` = 3 h, so the error's RMSE at
    lead :math:`k` is :math:`\sigma \sqrt{1 - \phi^{2k}}`: small at short leads, ``rmse``
    beyond a few hours (the study's future work: 1-6 h forecasts with 0.5-1.0 °C RMSE).
    """

    kind = "noisy"

    def __init__(self, weather, rmse: float, seed: int | None = 0):
        super().__init__(weather)
        if not (isinstance(rmse, int | float) and 0.0 <= rmse <= NOISY_RMSE_MAX):
            raise ConfigError(f"forecast RMSE {rmse!r} K is outside 0..{NOISY_RMSE_MAX:g} K")
        self.rmse = float(rmse)
        self.seed = seed
        self.reset(seed=seed)

    def reset(self, *, seed=None):
        """Restart the error generator from ``seed`` (default: the provider's own)."""
        self._rng = np.random.default_rng(self.seed if seed is None else seed)

    def __call__(self, time, step, horizon):
        """The truth plus a new AR(1) error path, zero at lead 0."""
        temp, ghi = self._truth(time, step, horizon)
        error = noisy_errors(self._rng, 1, horizon, step, self.rmse)[0]
        return Forecast(time=time, step=step, temp_out=temp + error, ghi=ghi)


#: BOPTEST's forecast error parameters (``forecast/forecast_uncertainty_params.json``; model in
#: ``forecast/error_emulator.py`` and docs/design/source/forecasts.rst): temperature AR(1) with
#: normal errors (F0, K0: mean and std of the first error [K]; F: autocorrelation; K: std [K];
#: mu: drift [K]); solar AR(1) with Laplace errors (ag0, bg0: location and scale of the first
#: [W/m2]; phi: autocorrelation; ag, bg: location and scale [W/m2]).
TEMPERATURE_UNCERTAINTY = {
    "low": {"F0": 0.0, "K0": 0.6, "F": 0.92, "K": 0.4, "mu": 0.0},
    "medium": {"F0": 0.15, "K0": 1.2, "F": 0.93, "K": 0.6, "mu": 0.0},
    "high": {"F0": -0.58, "K0": 1.5, "F": 0.95, "K": 0.7, "mu": -0.015},
}
SOLAR_UNCERTAINTY = {
    "low": {"ag0": 4.44, "bg0": 57.42, "phi": 0.62, "ag": 1.86, "bg": 45.64},
    "medium": {"ag0": 15.02, "bg0": 122.6, "phi": 0.63, "ag": 4.44, "bg": 91.97},
    "high": {"ag0": 32.09, "bg0": 119.94, "phi": 0.67, "ag": 10.63, "bg": 87.44},
}
#: Redraws of a solar error path before its values are clipped instead (BOPTEST's). [-]
SOLAR_REDRAWS = 200


def ar1_errors(n: int, first: tuple[float, float], factor: float, step: tuple[float, float], draw):
    """
    AR(1) errors: ``e_0 ~ draw(*first)``, ``e_i ~ draw(factor e_(i-1) + step[0], step[1])``.

    Parameters
    ----------
    n : int
        Number of errors (points of the forecast). [-]
    first : (float, float)
        Location and scale of the first error (the unit of the forecast quantity).
    factor : float
        Autocorrelation. [-]
    step : (float, float)
        Drift added to the location, and the scale, of each later error.
    draw : callable
        ``draw(location, scale)``: one random number (a generator's ``normal``, ``laplace``).

    Returns
    -------
    numpy.ndarray
    """
    error = np.empty(n)
    error[0] = draw(first[0], first[1])
    for i in range(1, n):
        error[i] = draw(factor * error[i - 1] + step[0], step[1])
    return error


def mean_filter(values: np.ndarray) -> np.ndarray:
    """Three-point mean, zeros (night) left as they are (BOPTEST's ``mean_filter``)."""
    out = values.copy()
    for i in range(1, values.size - 1):
        if values[i] != 0.0:
            out[i] = values[i - 1 : i + 2].mean()
    return out


def boptest_temperature_forecast(truth: np.ndarray, level: str, seed: int | None) -> np.ndarray:
    """
    An outdoor temperature forecast under BOPTEST's ``temperature_uncertainty`` ``level``.

    Parameters
    ----------
    truth : numpy.ndarray
        The true temperature at hourly points from now (BOPTEST's model is hourly). [K]
    level : str
        ``low``, ``medium`` or ``high`` (:data:`TEMPERATURE_UNCERTAINTY`).
    seed : int or None
        Seed of the error path (None: a fresh random one).

    Returns
    -------
    numpy.ndarray
        ``truth`` minus the errors. [K]
    """
    q = TEMPERATURE_UNCERTAINTY[level]
    rng = np.random.default_rng(seed)
    error = ar1_errors(truth.size, (q["F0"], q["K0"]), q["F"], (q["mu"], q["K"]), rng.normal)
    return truth - error


def boptest_solar_forecast(truth: np.ndarray, level: str, seed: int | None) -> np.ndarray:
    """
    A global irradiance forecast under BOPTEST's ``solar_uncertainty`` ``level``.

    Parameters
    ----------
    truth : numpy.ndarray
        The true irradiance at hourly points from now. [W/m2]
    level : str
        ``low``, ``medium`` or ``high`` (:data:`SOLAR_UNCERTAINTY`).
    seed : int or None
        Seed of the first error path; redraw ``i`` is seeded ``seed + i * i`` (None: fresh).

    Returns
    -------
    numpy.ndarray
        ``truth`` minus Laplace AR(1) errors, redrawn until the sunny hours (above 50 W/m2)
        stay within 0.2 to 2 times the truth (at most :data:`SOLAR_REDRAWS` draws), then
        three-point mean filtered and clipped to that range, as BOPTEST's emulator. [W/m2]
    """
    q = SOLAR_UNCERTAINTY[level]
    sunny = truth > 50.0
    for attempt in range(SOLAR_REDRAWS):
        rng = np.random.default_rng(None if seed is None else seed + attempt * attempt)
        error = ar1_errors(truth.size, (q["ag0"], q["bg0"]), q["phi"], (q["ag"], q["bg"]),
                           rng.laplace)  # fmt: skip
        values = truth - error
        inside = (values[sunny] <= 2.0 * truth[sunny]) & (values[sunny] >= 0.2 * truth[sunny])
        if inside.all():
            break
    return np.clip(mean_filter(values), 0.2 * truth, 2.0 * truth)


#: The forecasts a scenario can give its controllers.
FORECAST_KINDS = ("perfect", "persistence", "noisy")


@dataclass(frozen=True)
class ForecastSpec:
    """Which forecast the controllers get (:mod:`hvaclab.sim.forecast`)."""

    kind: str = "perfect"
    """``"perfect"`` (the weather itself), ``"persistence"`` (now, held) or ``"noisy"``."""
    rmse: float = 0.0
    """RMSE of the noisy forecast's temperature error far ahead; ``noisy`` only. [K]"""

    def __post_init__(self) -> None:
        if self.kind not in FORECAST_KINDS:
            raise ConfigError(
                f"unknown forecast {self.kind!r}; expected one of {', '.join(FORECAST_KINDS)}"
            )
        rmse = self.rmse
        if not (is_number(rmse) and 0.0 <= rmse <= NOISY_RMSE_MAX):
            raise ConfigError(f"forecast RMSE {rmse!r} K is outside 0..{NOISY_RMSE_MAX:g} K")
        if self.kind != "noisy" and rmse != 0.0:
            raise ConfigError(f"a {self.kind} forecast has no error; got rmse = {rmse:g} K")
        object.__setattr__(self, "rmse", float(rmse))

    @classmethod
    def parse(cls, text: str) -> ForecastSpec:
        """
        From its command-line spelling: ``perfect``, ``persistence`` or ``noisy:RMSE``.

        Raises
        ------
        ConfigError
            Naming the spelling and what was expected.
        """
        if text in ("perfect", "persistence"):
            return cls(text)
        if isinstance(text, str) and text.startswith("noisy:"):
            try:
                rmse = float(text.split(":", 1)[1])
            except ValueError:
                raise ConfigError(
                    f"forecast {text!r}: the RMSE after 'noisy:' is not a number"
                ) from None
            return cls("noisy", rmse)
        raise ConfigError(
            f"unknown forecast {text!r}; expected perfect, persistence or noisy:RMSE"
        )

    @property
    def label(self) -> str:
        """The spelling :meth:`parse` reads (and results record)."""
        return f"noisy:{self.rmse!r}" if self.kind == "noisy" else self.kind

    def provider(self, weather: Weather, seed: int | None = 0) -> ForecastProvider:
        """The provider of this forecast of ``weather`` (seeded with ``seed``)."""
        if self.kind == "perfect":
            return PerfectForecast(weather)
        if self.kind == "persistence":
            return PersistenceForecast(weather)
        return NoisyForecast(weather, self.rmse, seed=seed)
