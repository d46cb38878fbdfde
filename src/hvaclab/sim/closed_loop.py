"""
The closed loop: plant, controller, forecast and a log of everything.

The plant runs at ``dt``, the controller at its sampling period (zero-order hold), with a forecast
handed to the controller at each call.

Three symmetrical calls a period, as in do-mpc's loop::

    forecast = provider(t, controller.sample_time, controller.horizon)
    u = controller.step(observation, forecast)
    observation = plant.advance(u, controller.sample_time)

:class:`ClosedLoop` is the one implementation: :func:`run_closed_loop` runs it to the end, the
BOPTEST service advances it by its control step with an optional override (BOPTEST's
``oveSpeed``), and the Gymnasium environment advances it with the agent's command as the
override and no controller.

A controller of a unit that heats says the mode of each command (its optional ``mode``,
:func:`~hvaclab.control.base.controller_mode`); the loop runs the unit in it. An override may
come with a mode of its own (``override_mode``).
"""

from __future__ import annotations

import dataclasses
import math
import time as _time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import pandas as pd

from hvaclab.control.base import Controller, controller_mode
from hvaclab.errors import ConfigError
from hvaclab.observation import Observation
from hvaclab.plant.plant import Plant
from hvaclab.plant.result import PlantResult
from hvaclab.plant.state import PlantState
from hvaclab.sim.forecast import ForecastProvider, PerfectForecast
from hvaclab.sim.home import HomeRuntime


@dataclass(frozen=True)
class ClosedLoopResult:
    """One closed-loop run."""

    plant: PlantResult
    """The plant's run (time series at the plant step)."""
    controller_log: pd.DataFrame
    """One row per controller call: ``command`` (the controller's), ``solve_time_us`` (wall
    time of the call), the controller's ``info()`` signals and, if any call was overridden,
    ``override`` (the command applied instead, NaN where none); index = call time [s]."""
    controller: str
    """Controller id (``"none"`` without a controller)."""
    forecast: str
    """Forecast kind (``perfect``, ``noisy``, ``persistence``)."""
    home: pd.DataFrame | None = None
    """The home's time series at the plant step (:data:`~hvaclab.home.meter.HOME_COLUMNS`),
    when the run had a home (:mod:`hvaclab.sim.home`); index [s] as the plant's."""

    def since(self, seconds: float) -> ClosedLoopResult:
        """The run from ``seconds`` on (the test window after a warm-up).

        Times are counted from there (:meth:`PlantResult.since`).
        """
        if seconds == 0.0:
            return self
        log = self.controller_log
        keep = log.index.to_numpy() >= seconds - 1e-9
        part = log[keep].set_axis(pd.Index(log.index.to_numpy()[keep] - seconds, name="time"))
        home = self.home
        if home is not None:
            rows = home.index.to_numpy() >= seconds - 1e-9
            home = home[rows].set_axis(
                pd.Index(home.index.to_numpy()[rows] - seconds, name="time")
            )
        return dataclasses.replace(
            self, plant=self.plant.since(seconds), controller_log=part, home=home
        )

    def to_pandas(self) -> pd.DataFrame:
        """:attr:`timeseries`: the plant's series with the controller's signals."""
        return self.timeseries

    def plot(self, ax=None, band=None):
        """
        Plot the run: temperatures and band, command and speed, powers.

        Returns the Axes (:func:`hvaclab.report.figures.plot_plant_run`).
        """
        from hvaclab.report.figures import plot_plant_run

        return plot_plant_run(self.plant, ax=ax, band=band, title=self.controller)

    @property
    def timeseries(self) -> pd.DataFrame:
        """The plant time series with the controller's signals held over their periods."""
        ts = self.plant.timeseries
        if self.home is not None:
            ts = pd.concat([ts, self.home.reindex(ts.index)], axis=1)
        if self.controller_log.empty:
            return ts
        log = self.controller_log.drop(columns=["command"], errors="ignore")
        held = log.reindex(ts.index, method="ffill")
        return pd.concat([ts, held], axis=1)

    def summary(self) -> dict[str, Any]:
        """The plant summary plus the controller's call-time statistics [us]."""
        out = self.plant.summary()
        times = self.controller_log["solve_time_us"].to_numpy() if len(self.controller_log) else []
        out.update(
            {
                "controller": self.controller,
                "forecast": self.forecast,
                "controller_calls": len(times),
                "solve_time_us_p50": float(np.percentile(times, 50)) if len(times) else None,
                "solve_time_us_p99": float(np.percentile(times, 99)) if len(times) else None,
                "solve_time_us_max": float(np.max(times)) if len(times) else None,
            }
        )
        return out


class RunParts(Protocol):
    """
    Where a long run's plant series goes part by part (:meth:`ClosedLoop.run`'s ``parts``).

    The loop hands each part of ``steps`` plant steps (the last one shorter) to :meth:`take`
    as soon as it is simulated, then lets the plant release it (:meth:`Plant.release`);
    :meth:`result` is then the run's plant result, as the taker chose to keep it.
    """

    steps: int
    """Plant steps per part (the loop takes the least whole number of controller periods that
    is also a whole number of these)."""

    def take(self, plant: Plant, first: int, stop: int) -> None:
        """The steps ``first <= k < stop``, just simulated (``plant.result(steps=...)``)."""

    def result(self, plant: Plant) -> PlantResult:
        """The run's plant result, once every part is taken."""


class ClosedLoop:
    """
    A plant driven by a controller (or by commands from outside), advanced in any chunks.

    Parameters
    ----------
    plant : Plant
        The plant; it is reset here and owned by the loop from then on.
    controller : Controller, optional
        Called at its own sampling instants (every ``round(sample_time / dt)`` plant steps from
        the start); without one, every :meth:`advance` needs an ``override``.
    forecast : ForecastProvider, optional
        Default: a perfect forecast of the plant's weather.
    seed : int, optional
        Passed to ``controller.reset`` and ``forecast.reset``.
    initial : PlantState, optional
        Initial indoor state (default: the plant's).
    home : HomeRuntime, optional
        The home run beside the plant (:class:`~hvaclab.sim.home.HomeRuntime`): the controller
        then receives a :class:`~hvaclab.home.forecast.HomeForecast` and may dispatch the
        battery.
    compiled : bool, default True
        Let :meth:`run` use the compiled loop of the classical controllers
        (:mod:`hvaclab.sim.compiled`: On-Off, the PIs, the gradient rule, their changeover) where
        it applies; False: always the Python loop, the reference it is tested against.

    Notes
    -----
    An override replaces the controller's command for the plant steps of one :meth:`advance`;
    the controller is still called at its instants (its state follows the measurements,
    which include the command applied), as BOPTEST's embedded controllers behind an
    overwrite block.
    """

    def __init__(
        self,
        plant: Plant,
        controller: Controller | None = None,
        forecast: ForecastProvider | None = None,
        *,
        seed: int | None = 0,
        initial: PlantState | None = None,
        home: HomeRuntime | None = None,
        compiled: bool = True,
    ):
        if not isinstance(plant, Plant):
            raise ConfigError("ClosedLoop needs a Plant")
        self.compiled = bool(compiled)
        if controller is not None and not isinstance(controller, Controller):
            raise ConfigError(
                "the controller must follow hvaclab's protocol (hvaclab.control.Controller: "
                "id, sample_time, horizon, reset, step, info)"
            )
        self.plant = plant
        self.controller = controller
        self.home = home
        if home is not None:
            home.bind(controller)
        self.provider = forecast if forecast is not None else PerfectForecast(plant.weather)
        if controller is not None:
            steps = controller.sample_time / plant.dt
            self._period_steps = max(1, round(steps))
        self.reset(seed=seed, initial=initial)

    def reset(self, *, seed: int | None = 0, initial: PlantState | None = None) -> Observation:
        """Back to the start: plant, controller and forecast reset; returns the observation."""
        self.observation = self.plant.reset(initial)
        if self.controller is not None:
            self.controller.reset(seed=seed)
        self.provider.reset(seed=seed)
        if self.home is not None:
            self.home.reset()
        self._u_controller = 0.0
        self._mode: str | None = None
        self._rows: list[dict[str, float]] = []
        self._times: list[float] = []
        self._compiled_logs: list[pd.DataFrame] = []  # the compiled loop's (before any rows)
        self._overridden = False
        return self.observation

    @property
    def time(self) -> float:
        """Time since the start of the period [s]."""
        return self.plant.time

    @property
    def done(self) -> bool:
        """True once the whole weather period has been simulated."""
        return self.plant.done

    def _call_controller(self, override: float | None) -> None:
        controller = self.controller
        if controller is None:  # pragma: no cover - advance() calls it only with one
            raise ConfigError("no controller to call")
        t = self.plant.time
        fc = self.provider(t, controller.sample_time, controller.horizon)
        if self.home is not None:
            fc = self.home.forecast(fc, t)
        start = _time.perf_counter()
        command = controller.step(self.observation, fc)
        elapsed = _time.perf_counter() - start
        if self.home is not None:
            self.home.after_step(controller)
        row = {"command": command, "solve_time_us": 1e6 * elapsed, **controller.info()}
        if override is not None:
            row["override"] = override
            self._overridden = True
        self._rows.append(row)
        self._times.append(t)
        self._u_controller = command
        self._mode = controller_mode(controller)

    def advance(
        self, seconds: float, override: float | None = None, override_mode: str | None = None
    ) -> Observation:
        """
        Advance by ``seconds`` (whole plant steps, fewer at the end of the period).

        Parameters
        ----------
        seconds : float
            Time to advance, at least one plant step. [s]
        override : float, optional
            Command applied instead of the controller's over this advance. [-]
        override_mode : {"cool", "heat", "off"}, optional
            The mode to run the unit in over this advance instead of the controller's (default:
            the controller's, or the unit's present mode without one).

        Returns
        -------
        dict
            The plant's observation at the end.
        """
        plant = self.plant
        if not (isinstance(seconds, int | float) and 0.0 < seconds < float("inf")):
            raise ConfigError(f"advance: {seconds!r} s must be a positive number")
        if self.controller is None and override is None:
            raise ConfigError("a closed loop without a controller needs an override command")
        n = max(1, round(seconds / plant.dt))
        end = min(plant.k + n, plant.n_steps)
        if self.controller is None:
            if plant.k < end and override is not None:
                self.observation = plant.advance(override, (end - plant.k) * plant.dt,
                                                 mode=override_mode)  # fmt: skip
                self._advance_home()
            return self.observation
        period = self._period_steps
        while plant.k < end:
            k = plant.k
            if k % period == 0:
                self._call_controller(override)
            u = self._u_controller if override is None else override
            mode = self._mode if override_mode is None else override_mode
            stop = min(end, (k // period + 1) * period)
            self.observation = plant.advance(u, (stop - k) * plant.dt, mode=mode)
            self._advance_home()
        return self.observation

    def _advance_home(self) -> None:
        if self.home is not None:
            self.home.advance(self.plant)

    def run(
        self,
        override: Callable[[float], float | None] | None = None,
        *,
        parts: RunParts | None = None,
    ) -> ClosedLoopResult:
        """
        Advance to the end of the period, one controller period at a time.

        Parameters
        ----------
        override : callable, optional
            ``override(time)`` at each controller instant [s]: a command that replaces the
            controller's over that period, or None.
        parts : RunParts, optional
            Hand the plant's series over part by part as the run goes (a long run: the plant
            holds one part's log at a time, not the whole period's); the result's plant is
            then ``parts.result(plant)``. From the start of the period, without ``override``.
        """
        if self.controller is None:
            raise ConfigError("run() needs a controller; advance() takes commands")
        plant = self.plant
        period = self._period_steps * plant.dt
        if parts is not None:
            if override is not None:
                raise ConfigError("a run in parts takes no override")
            return self._run_in_parts(parts)
        if override is None and plant.k % self._period_steps == 0:
            if not self._rows:
                from hvaclab.sim.compiled import run_compiled, usable

                code = usable(self)
                if code is not None:  # On-Off, a PI, the gradient rule, their changeover
                    self._compiled_logs.append(run_compiled(self, code))
                    return self.result()
            # The common case, without advance()'s checks: one call, one held command.
            while not plant.done:
                self._call_controller(None)
                self.observation = plant.advance(self._u_controller, period, mode=self._mode)
                self._advance_home()
            return self.result()
        while not self.done:
            self.advance(period, None if override is None else override(self.time))
        return self.result()

    def _run_in_parts(self, parts: RunParts) -> ClosedLoopResult:
        """:meth:`run` handing each part of the plant's series to ``parts`` as it is done."""
        plant = self.plant
        if plant.k != 0 or self._rows or not (isinstance(parts.steps, int) and parts.steps > 0):
            raise ConfigError(
                f"a run in parts starts at the period's start, in parts of a positive whole "
                f"number of plant steps; got {parts.steps!r} steps at step {plant.k}"
            )
        size = math.lcm(parts.steps, self._period_steps)
        from hvaclab.sim.compiled import run_compiled, usable

        code = usable(self)
        period = self._period_steps * plant.dt
        while not plant.done:
            first = plant.k
            stop = min(first + size, plant.n_steps)
            if code is not None:  # the compiled loop to the part's end, its state carried on
                self._compiled_logs.append(run_compiled(self, code, until=stop))
            else:
                while plant.k < stop:
                    self._call_controller(None)
                    self.observation = plant.advance(self._u_controller, period,
                                                     mode=self._mode)  # fmt: skip
                    self._advance_home()
            parts.take(plant, first, stop)
            plant.release(stop)
        return self.result(plant_result=parts.result(plant))

    def result(self, plant_result: PlantResult | None = None) -> ClosedLoopResult:
        """The run so far (its plant's series ``plant_result``, default the plant's own)."""
        log = pd.DataFrame(self._rows, index=pd.Index(self._times, name="time", dtype=float))
        if self._compiled_logs:
            logs = [*self._compiled_logs, log] if self._rows else self._compiled_logs
            log = pd.concat(logs) if len(logs) > 1 else logs[0]
        if self._overridden and "override" not in log:
            log["override"] = np.nan
        controller = self.controller.id if self.controller is not None else "none"
        return ClosedLoopResult(
            plant=self.plant.result() if plant_result is None else plant_result,
            controller_log=log,
            controller=controller,
            forecast=self.provider.kind,
            home=self.home.result() if self.home is not None else None,
        )


def run_closed_loop(
    controller: Controller,
    plant: Plant | None = None,
    forecast: ForecastProvider | None = None,
    *,
    seed: int | None = 0,
    override: Callable[[float], float | None] | None = None,
    home: HomeRuntime | None = None,
    parts: RunParts | None = None,
) -> ClosedLoopResult:
    """
    Run a controller on the plant over the whole weather period (:class:`ClosedLoop`).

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
    override : callable, optional
        ``override(time)``: a command replacing the controller's for the period starting at
        that controller instant, or None (see :meth:`ClosedLoop.run`).
    home : HomeRuntime, optional
        The home run beside the plant (see :class:`ClosedLoop`).
    parts : RunParts, optional
        Take the plant's series part by part (see :meth:`ClosedLoop.run`).

    Returns
    -------
    ClosedLoopResult
    """
    plant = plant if plant is not None else Plant()
    loop = ClosedLoop(plant, controller, forecast, seed=seed, home=home)
    return loop.run(override, parts=parts)
