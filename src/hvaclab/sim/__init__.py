"""Closed-loop simulation: the plant at its step, a controller at its own period, forecasts."""

from hvaclab.sim.closed_loop import ClosedLoop, ClosedLoopResult, run_closed_loop
from hvaclab.sim.forecast import (
    Forecast,
    ForecastProvider,
    ForecastSpec,
    NoisyForecast,
    PerfectForecast,
    PersistenceForecast,
)

__all__ = [
    "ClosedLoop",
    "ClosedLoopResult",
    "Forecast",
    "ForecastProvider",
    "ForecastSpec",
    "NoisyForecast",
    "PerfectForecast",
    "PersistenceForecast",
    "run_closed_loop",
]
