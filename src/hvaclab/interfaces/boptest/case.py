"""
One test of ``residential_cooling`` in pure Python (no web framework).

Independent :class:`~hvaclab.plant.plant.Plant` windows chained over the test's part of the year,
the baseline controller, the control step and the scenario. Each method validates its input
(:class:`~hvaclab.errors.ConfigError`, with BOPTEST's message wording) and returns
``(message, payload)``, as BOPTEST's ``testcase.py`` does.

Conventions (BOPTEST's: its OpenAPI document ``service/web/server/docs/openapi.yaml`` and
``testcase.py``): temperatures in K, powers in W, time in seconds since 1 January 00:00 of the
weather's year; inputs ``oveSpeed_u`` (compressor command [1]) and ``oveSpeed_activate``;
when an advance does not activate the override the baseline controller (``pi-hysteresis``)
drives the unit. Input values outside their range (infinity included) are clipped with a
warning in the message (status 200); unknown inputs, bad JSON, non-numeric values and
out-of-range settings give 400.
"""

from __future__ import annotations

import copy
import functools
import math
import time
from collections.abc import Callable

import numpy as np

from hvaclab.control import Controller, reference_id, spec
from hvaclab.design import build
from hvaclab.errors import ConfigError
from hvaclab.interfaces.boptest.bodies import (
    check_fields,
    read_flag,
    read_non_negative,
    read_number,
    read_point_names,
)
from hvaclab.interfaces.boptest.data import CACHED_WINDOWS, TestCaseData, default_data
from hvaclab.interfaces.boptest.kpis import KpiAccumulator
from hvaclab.interfaces.boptest.points import (
    FORECAST_POINTS,
    INPUT_ACTIVATE,
    INPUT_ALIASES,
    INPUT_U,
    INPUTS,
    PRICE_POINTS,
    U_MAX,
    U_MIN,
    measurement_points,
)
from hvaclab.interfaces.boptest.results import Results
from hvaclab.interfaces.boptest.scenario import (
    EMISSION_FACTOR,
    UNCERTAIN_HORIZON_MAX,
    default_scenario,
    read_scenario,
)
from hvaclab.interfaces.boptest.window import Window
from hvaclab.plant.house import SOLAR_GRID
from hvaclab.plant.plant import Plant
from hvaclab.plant.state import PlantState
from hvaclab.sim import ClosedLoop, PerfectForecast
from hvaclab.sim.forecast import boptest_solar_forecast, boptest_temperature_forecast
from hvaclab.units import KELVIN, SECONDS_PER_DAY, SECONDS_PER_HOUR

#: Control step of a new test (BOPTEST's default). [s]
DEFAULT_STEP = 3600.0
#: Longest warm-up accepted. [s]
MAX_WARMUP = 31 * SECONDS_PER_DAY
#: Most points in one forecast. [-]
FORECAST_POINTS_MAX = 10_000


class ResidentialCoolingCase:
    """
    One test of ``residential_cooling``: an independent plant with its baseline controller.

    Parameters
    ----------
    data : TestCaseData or Plant, optional
        The shared test case data (default: :func:`~.data.default_data`, the synthetic
        Tirana year); a plant makes a test case of its own weather, house and unit, with that
        very plant (copied) over the whole of its weather.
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

    _window: Window
    """The current plant window."""

    def __init__(
        self,
        data: TestCaseData | Plant | None = None,
        baseline: str | Controller | None = None,
    ):
        if isinstance(data, Plant):
            data = TestCaseData.from_plant(data)
        self.data = data if data is not None else default_data()
        self.band = self.data.period_band(None)
        if baseline is None:
            baseline = reference_id()
        if isinstance(baseline, str):
            if spec(baseline).design is not None:
                raise ConfigError(f"the baseline {baseline!r} needs a design; pass a Controller")
            # Built as every controller is; a model-free baseline reads only the test case's
            # unit.
            baseline, _ = build(baseline, self.data, **self.data.build_context())
        self.baseline = baseline
        ratio = self.baseline.sample_time / self.data.dt
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ConfigError(
                f"baseline sample time {self.baseline.sample_time:g} s is not a multiple of the "
                f"plant step {self.data.dt:g} s"
            )
        self._window_steps = self._chain_steps(round(ratio))
        self.step = DEFAULT_STEP
        self.scenario = default_scenario()
        self.last_used = time.monotonic()
        self._errors: dict[str, tuple] = {}
        self.initialize(0.0, 0.0)

    def _chain_steps(self, period: int) -> int | None:
        """Plant steps of a window, or None if the steps do not divide the window's parts.

        A window is a whole number of weather stamps, of baseline periods and of the solar-gain
        grid, at least ``data.window``; with None, one plant serves the whole test.
        """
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
    def ended(self) -> bool:
        """True once the test has been advanced to its end (BOPTEST's ``scenario_end``)."""
        return self._clock >= self._end - 1e-9

    @property
    def time(self) -> float:
        """The test's clock, seconds since the start of the weather's year [s]."""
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
        names = ("temp_in", "hum_ratio_in", "temp_out", "power_elec", "speed", "command")
        values = {name: o[name] for name in names}
        values["running"] = 1.0 if o["running"] else 0.0
        values["activate"] = self._active
        return {**measurement_points(values), "time": self._clock}

    def _open_window(self, index: int, state: PlantState | None, active_before: float) -> Window:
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
        return Window(index, base, steps, plant, loop, dict(loop.observation), active_before)

    def _next_window(self) -> None:
        """Keep what results and KPIs need of the current window, then continue on the next."""
        w = self._window
        self._results.keep(w)
        self._kpis.keep(w)
        before = 1.0 if w.active and w.active[-1][1] >= w.steps else 0.0
        self._window = self._open_window(w.index + 1, w.plant.state(), before)

    def _advance_plant_to(self, clock: float, override: float | None, active=False) -> None:
        """Simulate to the step nearest ``clock`` across windows, the baseline on its clock."""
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

    def initialize(
        self, start_time=0.0, warmup_period=0.0, final_time=None, *, end=None, band=None
    ):
        """
        Restart the test at ``start_time`` after a warm-up.

        KPIs and ``time_rat`` count from ``start_time``.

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
        band : ComfortBand, optional
            The band the test is scored on (default :meth:`TestCaseData.period_band` of a test
            of the client's own window: the year's where the unit heats and cools, else the
            cooling band; a scenario period's is that period's).

        Returns
        -------
        message, payload
            The measurements and inputs at ``start_time``, and ``time``.
        """
        start = read_non_negative(start_time, "start_time")
        warmup = read_non_negative(warmup_period, "warmup_period")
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
                end = read_number(final_time, "final_time", finite=False)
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
        self.band = band if band is not None else data.period_band(None)
        self._results = Results(t0, dt)
        self._kpis = KpiAccumulator(data, self.band, t0, self._k_start)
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
        body = _unaliased(body)
        active = read_flag(body.get(INPUT_ACTIVATE), INPUT_ACTIVATE)
        value = body.get(INPUT_U)
        warning = ""
        if value is None:
            if active:
                raise ConfigError(
                    f"Invalid value None for input {INPUT_U}. {INPUT_ACTIVATE} = 1 needs a value."
                )
            u = 0.0
        else:
            u = read_number(value, INPUT_U, "input", finite=False)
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
            self._kpis.control_gap(wall - self._advance_end, self.step)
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
        check_fields(body, ("step",), "step")
        if "step" not in body:
            raise ConfigError("Invalid value None for parameter step. Value must be a float, "
                              "integer, or string able to be converted to a float.")  # fmt: skip
        self.step = read_non_negative(body["step"], "step")
        return "Control step set successfully.", {"step": self.step}

    def get_step(self) -> tuple[str, float]:
        """The control step [s]."""
        return "Queried the control step successfully.", self.step

    def set_scenario(self, body: dict) -> tuple[str, dict]:
        """
        Set the scenario, as BOPTEST's ``set_scenario``.

        Every key is optional; the payload holds all five keys, each the value set by this call or
        null; a ``time_period`` initialises the test (its payload is the initial state); an
        uncertainty or seed left out (or null) is reset to none, as BOPTEST does.
        """
        change = read_scenario(body, self.data.periods)
        payload = change.apply(self.scenario)
        self._errors = {}
        if change.period:
            p = self.data.periods[change.period]
            band = self.data.period_band(change.period)
            payload["time_period"] = self.initialize(p.start, p.warmup, end=p.end, band=band)[1]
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
        check_fields(body, ("point_names", "point_name", "horizon", "interval"), "forecast")
        names = read_point_names(body, FORECAST_POINTS, "forecast points")
        horizon = read_non_negative(body.get("horizon", SECONDS_PER_DAY), "horizon")
        interval = read_number(body.get("interval", SECONDS_PER_HOUR), "interval")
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
                for scenario, point in PRICE_POINTS.items()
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

    def get_results(self, body: dict) -> tuple[str, dict]:
        """
        Results ``{"point_names": [...], "start_time": s, "final_time": s}``.

        Every 30 s of the year from the warm-up's start, and the current time, within the bounds.

        Each value is what a measurement at that time reads (:meth:`advance`'s payload):
        states at the time, powers averaged over the plant step that ends there; ``oveSpeed_u``
        the command the unit got (BOPTEST: "the values used for simulation"), and
        ``oveSpeed_activate`` the flag of that step. Passed windows' samples are kept: the
        whole test's results are served.
        """
        return self._results.query(body, self._clock, self._window)

    def get_kpis(self) -> tuple[str, dict]:
        """
        BOPTEST's core KPIs from ``start_time``, over the whole test.

        The KPIs are those of :data:`~hvaclab.interfaces.boptest.kpis.KPI_UNITS`
        (:meth:`~hvaclab.interfaces.boptest.kpis.KpiAccumulator.totals`).
        """
        price = self.scenario["electricity_price"]
        return "Queried KPIs successfully.", self._kpis.totals(self._window, price)


def _unaliased(body: dict) -> dict:
    """The inputs under their own names (BOPTEST's heat pump names stand for them)."""
    out = dict(body)
    for alias, name in INPUT_ALIASES.items():
        if alias in out:
            value = out.pop(alias)
            if name in out and out[name] != value:
                raise ConfigError(
                    f"Inputs {alias} and {name} are the same input; got {value!r} and "
                    f"{out[name]!r}."
                )
            out[name] = value
    return out
