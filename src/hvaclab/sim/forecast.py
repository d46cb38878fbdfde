"""
Weather forecasts for controllers: perfect (the study), noisy (AR(1) errors of a given RMSE)
and persistence.

A forecast issued at time ``t`` gives the outdoor temperature and global irradiance at
``t + k * step`` for ``k = 0 .. horizon`` (``k = 0`` is now). Providers see the true weather;
controllers see only what the provider hands them.
"""

from __future__ import annotations

import math

import numpy as np

from hvaclab.errors import ConfigError
from hvaclab.weather.forecast import Forecast

#: Correlation time of forecast errors along the lead time (a weather forecast's error grows
#: over hours, not minutes). [s]
ERROR_CORRELATION_TIME = 3 * 3600.0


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

    def reset(self, *, seed: int | None = None) -> None:
        """Start again (a noisy provider reseeds its errors)."""

    def _grid(self, step: float, horizon: int):
        """The truth on the grid k * step over the period plus a horizon, sampled once."""
        grid = self._grids.get(step)
        needed = int(np.ceil(self.weather.duration / step)) + horizon + 1
        if grid is None or grid[0].size < needed:
            times = np.clip(step * np.arange(needed), 0.0, self.weather.duration)
            sample = self.weather.sample(times)
            grid = self._grids[step] = (sample["temp_out"], sample["ghi"])
        return grid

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
    """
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
    :math:`e_0 = 0`, :math:`e_k = \\phi e_{k-1} + \\sigma\\sqrt{1 - \\phi^2}\\, w_k`,
    :math:`\\phi = e^{-\\Delta t / \\tau}` with :math:`\\tau` = 3 h, so the error's RMSE at
    lead :math:`k` is :math:`\\sigma \\sqrt{1 - \\phi^{2k}}`: small at short leads, ``rmse``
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
        self._rng = np.random.default_rng(self.seed if seed is None else seed)

    def __call__(self, time, step, horizon):
        temp, ghi = self._truth(time, step, horizon)
        phi = math.exp(-step / ERROR_CORRELATION_TIME)
        shocks = self._rng.standard_normal(horizon) * self.rmse * math.sqrt(1.0 - phi * phi)
        error = np.zeros(horizon + 1)
        for k in range(1, horizon + 1):
            error[k] = phi * error[k - 1] + shocks[k - 1]
        return Forecast(time=time, step=step, temp_out=temp + error, ghi=ghi)


def forecast_provider(spec: str, weather, *, seed: int | None = 0) -> ForecastProvider:
    """
    A provider from its command-line spelling.

    Parameters
    ----------
    spec : str
        ``"perfect"``, ``"persistence"`` or ``"noisy:RMSE"`` (RMSE in K, e.g. ``"noisy:0.5"``).
    weather : Weather
        The true weather.
    seed : int, optional
        Seed for ``noisy``.

    Returns
    -------
    ForecastProvider
    """
    if spec == "perfect":
        return PerfectForecast(weather)
    if spec == "persistence":
        return PersistenceForecast(weather)
    if spec.startswith("noisy:"):
        try:
            rmse = float(spec.split(":", 1)[1])
        except ValueError:
            raise ConfigError(
                f"forecast {spec!r}: the RMSE after 'noisy:' is not a number"
            ) from None
        return NoisyForecast(weather, rmse, seed=seed)
    raise ConfigError(f"unknown forecast {spec!r}; expected perfect, persistence or noisy:RMSE")
