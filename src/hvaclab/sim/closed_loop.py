"""
The closed loop: plant at ``dt``, controller at its sampling period (zero-order hold), a
forecast handed to the controller at each call, and a log of everything.

Three symmetrical calls a period, as in do-mpc's loop::

    forecast = provider(t, controller.sample_time, controller.horizon)
    u = controller.step(observation, forecast)
    observation = plant.advance(u, controller.sample_time)
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from hvaclab.plant.plant import Plant, PlantResult
from hvaclab.sim.forecast import ForecastProvider, PerfectForecast


@dataclass(frozen=True)
class ClosedLoopResult:
    """One closed-loop run."""

    plant: PlantResult
    """The plant's run (time series at the plant step)."""
    controller_log: pd.DataFrame
    """One row per controller call: ``command``, ``solve_time_us`` (wall time of the call) and
    the controller's ``info()`` signals; index = call time [s]."""
    controller: str
    """Controller id."""
    forecast: str
    """Forecast kind (``perfect``, ``noisy``, ``persistence``)."""

    @property
    def timeseries(self) -> pd.DataFrame:
        """The plant time series with the controller's signals held over their periods."""
        ts = self.plant.timeseries
        log = self.controller_log.drop(columns=["command"], errors="ignore")
        held = log.reindex(ts.index, method="ffill")
        return pd.concat([ts, held], axis=1)

    def summary(self) -> dict:
        """The plant summary plus the controller's call-time statistics [us]."""
        out = self.plant.summary()
        times = self.controller_log["solve_time_us"].to_numpy()
        out.update(
            {
                "controller": self.controller,
                "forecast": self.forecast,
                "controller_calls": len(times),
                "solve_time_us_p50": float(np.percentile(times, 50)),
                "solve_time_us_p99": float(np.percentile(times, 99)),
                "solve_time_us_max": float(np.max(times)),
            }
        )
        return out


def run_closed_loop(
    controller,
    plant: Plant | None = None,
    forecast: ForecastProvider | None = None,
    *,
    seed: int | None = 0,
) -> ClosedLoopResult:
    """
    Run a controller on the plant over the whole weather period.

    Parameters
    ----------
    controller : Controller
        Called every ``controller.sample_time`` seconds.
    plant : Plant, optional
        Default: the default plant (Tirana, 10 s).
    forecast : ForecastProvider, optional
        Default: perfect forecast of the plant's weather.
    seed : int, optional
        Passed to ``controller.reset`` and ``forecast.reset``.

    Returns
    -------
    ClosedLoopResult
    """
    plant = plant if plant is not None else Plant()
    provider = forecast if forecast is not None else PerfectForecast(plant.weather)
    controller.reset(seed=seed)
    provider.reset(seed=seed)
    observation = plant.reset()
    period = controller.sample_time
    horizon = controller.horizon
    rows, times = [], []
    clock = _time.perf_counter
    while not plant.done:
        t = plant.time
        fc = provider(t, period, horizon)
        start = clock()
        command = controller.step(observation, fc)
        elapsed = clock() - start
        info = controller.info()
        rows.append({"command": command, "solve_time_us": 1e6 * elapsed, **info})
        times.append(t)
        observation = plant.advance(command, period)
    log = pd.DataFrame(rows, index=pd.Index(times, name="time"))
    return ClosedLoopResult(
        plant=plant.result(),
        controller_log=log,
        controller=controller.id,
        forecast=provider.kind,
    )
