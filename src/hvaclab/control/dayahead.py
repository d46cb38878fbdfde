"""
``lp-dayahead``: a day-ahead linear-program scheduler of the kind EMHASS runs, for a head-to-head.

Once a day (``replan_hours``) it solves one linear program over the next ``plan_hours`` with
HiGHS (``scipy.optimize.linprog(method="highs")``), at the temperature model's step: the unit's
command and running flag (relaxed to [0, 1]), the comfort band as a soft constraint priced
linearly, the battery's charge and discharge within its limits, and the grid import, minimising
the home's objective: ``mpc-economic``'s home-extended problem
(:mod:`hvaclab.control.economic_home`) with its quadratic parts made linear (no rate penalty,
linear discomfort, the power model's curvature by its secant). It then executes the plan until
the next one: the planned indoor temperature is the set-point of a PI with hysteresis (a power
schedule run open loop drifts with the model's error; a set-point is what a thermostat-driven
unit accepts), the planned battery power is sent as it is.

The thermal model is the identified one of ``mpc-economic`` (EMHASS's own is first order), its
state kept by the same Kalman filter, updated at the model's step with the commands applied.

Heating (``mode="heat"``, on the heating season's models), the PI heats and the planned
temperature is its set-point between the band's lower limit plus the hysteresis (the PI's
normal set-point) and the upper limit less it; cooling, between the upper limit less the
hysteresis (its normal one) and the lower limit plus it.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.optimize import linprog

from hvaclab.comfort import default_band
from hvaclab.control.base import ComfortBand, Controller
from hvaclab.control.classical import DEFAULT_KP, DEFAULT_TI, PI, check_mode
from hvaclab.control.economic import EconomicModels, EconomicMPC, EconomicSettings
from hvaclab.errors import ConfigError
from hvaclab.home.forecast import HomeForecast, home_of
from hvaclab.home.objective import Objective
from hvaclab.ranges import check_number, check_positive
from hvaclab.units import SECONDS_PER_HOUR, WATTS_PER_KW

__all__ = ["DayAheadLP", "make_dayahead"]

#: Bounds at or beyond this magnitude are none (the QP data's infinity is 1e30).
_UNBOUNDED = 1e29


class DayAheadLP(Controller):
    """
    A day-ahead LP scheduler whose plan a PI tracks (see the module notes).

    Parameters
    ----------
    models : EconomicModels
        ``mpc-economic``'s models (:func:`hvaclab.design.economic_models`).
    plan_hours : float, default 24
        The plan's horizon. [h]
    replan_hours : float, default 24
        How often it plans (from the run's start: 00:00 of its first day). [h]
    sample_time : float, default 60
        The tracking PI's period; the plan's step is the model's. [s]
    hysteresis : float, default 0.5
        The PI's switching distance from the planned temperature. [K]
    kp, ti
        The PI's gains.
    margin : float, default 0.3
        The plan aims this far inside the band. [K]
    discomfort_price : float, default 5
        Linear price of planned discomfort. [kWh per K h]
    band : ComfortBand, optional
    command_min : float, optional
        The unit's smallest running command (default: the model's).
    objective : Objective, optional
        What it minimises (the run's; default the unit's energy).
    mode : {"cool", "heat"}, default "cool"
        The unit's mode (its models are that mode's): the PI cools or heats.
    """

    id = "lp-dayahead"
    reads_home = True

    def __init__(
        self,
        models: EconomicModels,
        plan_hours: float = 24.0,
        replan_hours: float = 24.0,
        sample_time: float = 60.0,
        hysteresis: float = 0.5,
        kp: float = DEFAULT_KP,
        ti: float = DEFAULT_TI,
        margin: float = 0.3,
        discomfort_price: float = 5.0,
        band: ComfortBand | None = None,
        command_min: float | None = None,
        objective: Objective | None = None,
        mode: str = "cool",
    ):
        self.action = check_mode(mode)
        if not isinstance(models, EconomicModels):
            raise ConfigError(
                "lp-dayahead needs the EconomicModels designed on its plant "
                "(hvaclab.design.economic_models)"
            )
        self.band = band or default_band()
        step = models.model.sample_time
        self.plan_hours = check_number(plan_hours, "lp-dayahead.plan_hours", 1.0, 72.0)
        self.replan_hours = check_number(replan_hours, "lp-dayahead.replan_hours", 1.0, 72.0)
        self.sample_time = check_positive("lp-dayahead.sample_time", sample_time)
        per = step / self.sample_time
        if abs(per - round(per)) > 1e-9 or per < 1:
            raise ConfigError(
                f"lp-dayahead.sample_time {sample_time:g} s must divide the model's {step:g} s"
            )
        self._per = round(per)
        replans = self.replan_hours * SECONDS_PER_HOUR / step
        if abs(replans - round(replans)) > 1e-9:
            raise ConfigError(f"lp-dayahead.replan_hours must be whole {step:g} s steps")
        steps = round(self.plan_hours * SECONDS_PER_HOUR / step)
        settings = EconomicSettings(
            sample_time=step, blocks=(1,) * steps, binary_blocks=1, band=self.band,
            margin=check_number(margin, "lp-dayahead.margin", 0.0, 2.0),
            discomfort_price=check_positive("lp-dayahead.discomfort_price", discomfort_price),
            discomfort_price_quadratic=0.0, weight_rate=0.0, command_min=command_min,
            objective=objective or Objective(),
        )  # fmt: skip
        self.planner = EconomicMPC(models.model, models.power, settings, fast=False)
        self.command_min = self.planner.settings.command_min
        self.objective = settings.objective
        self.inner = PI(None, hysteresis, kp, ti, self.sample_time, self.command_min,
                        band=self.band, mode=self.action)  # fmt: skip
        self._normal = self.inner.setpoint
        self._steps = steps
        self.reset()

    @property
    def horizon(self) -> int:  # type: ignore[override]
        """Forecast steps wanted at the next call: the plan's at a replan, else one."""
        return self._steps * self._per if self._replan_next else 1

    def reset(self, *, seed=None):
        """Forget the plan and the estimate."""
        self.inner.reset(seed=seed)
        self.planner.reset(seed=seed)
        self._calls = 0
        self._applied = np.zeros(2)
        self._plan_start = -math.inf
        self._temps = np.full(self._steps, self._normal)
        self._battery_plan = np.zeros(self._steps)
        self._battery: float | None = None
        self._status = 0.0
        self._replan_next = True

    def _update_estimate(self, observation, temp_out: float) -> np.ndarray:
        """The Kalman update at the model's step, with the mean inputs applied over it."""
        inputs = self._applied / self._per if self._calls else np.zeros(2)
        self._applied[:] = 0.0
        return self.planner._estimator.update(observation["temp_in"], inputs, temp_out)

    def _coarse(self, forecast) -> tuple[np.ndarray, HomeForecast | None]:
        """The forecast at the plan's step: outdoor temperatures and interval means."""
        per, steps = self._per, self._steps
        temps = np.asarray(forecast.temp_out, dtype=float)
        need = steps * per + 1
        if temps.size < need:
            temps = np.concatenate([temps, np.full(need - temps.size, temps[-1])])
        d = temps[::per][: steps + 1]
        home = home_of(forecast)
        if home is None:
            return d, None

        def mean(values):
            return _pad(values, need)[: steps * per].reshape(steps, per).mean(axis=1)

        coarse = dataclasses.replace(
            home, step=home.step * per, temp_out=d, ghi=d * 0.0,
            price_import=mean(home.price_import), price_export=mean(home.price_export),
            co2=mean(home.co2), power_pv=mean(home.power_pv), power_base=mean(home.power_base),
            power_cap=_min_blocks(home.power_cap, per, steps, need),
            event=_max_blocks(home.event, per, steps, need),
        )  # fmt: skip
        return d, coarse

    def plan(self, xa, d, home: HomeForecast | None) -> int:
        """Solve the day-ahead LP from the estimate ``xa``; returns HiGHS's status (0: solved)."""
        mpc = self.planner
        s = mpc.settings
        nb = len(s.blocks)
        qp = mpc._home_plan.problem(xa, d, 0.0, home, always=True) if home is not None else None
        if qp is None:
            qp = mpc._home_plan.base_problem(xa, d, 0.0)
        c = qp.f.copy()
        # The power model's curvature: the secant through the smallest command and full speed.
        curvature = 0.5 * np.diag(qp.h)[:nb]
        cmin = s.command_min
        c[:nb] += curvature * (1.0 + cmin)
        c[nb : 2 * nb] -= curvature * cmin
        nz = c.size
        lower, upper = qp.lower, qp.upper
        bounds = [(_finite(lower[i]), _finite(upper[i])) for i in range(nz)]
        rows_up = upper[nz:] < _UNBOUNDED
        rows_lo = lower[nz:] > -_UNBOUNDED
        a_ub = np.vstack([qp.a[rows_up], -qp.a[rows_lo]])
        b_ub = np.concatenate([upper[nz:][rows_up], -lower[nz:][rows_lo]])
        result = linprog(c, A_ub=a_ub, b_ub=b_ub, bounds=bounds, method="highs")
        if result.status != 0:
            return int(result.status)
        z = result.x
        free = mpc._sx @ xa[: mpc._n] + mpc._sd @ d + xa[mpc._n]
        self._temps = free + mpc._su @ z[: 2 * nb]
        if qp.battery is not None:
            ic, ie = qp.battery
            self._battery_plan = (z[ic : ic + nb] - z[ie : ie + nb]) * WATTS_PER_KW
        else:
            self._battery_plan = np.zeros(nb)
        return 0

    def step(self, observation, forecast):
        """The tracking PI's command, at the planned temperature of this plan step [-]."""
        time = float(observation["time"])
        plan_step = self._per * self.sample_time
        applied = float(observation.get("command", 0.0))
        self._applied += (applied, 1.0 if applied > 0.0 else 0.0)
        at_model_step = self._calls % self._per == 0
        if at_model_step:
            xa = self._update_estimate(observation, float(forecast.temp_out[0]))
            replan = time - self._plan_start >= self.replan_hours * SECONDS_PER_HOUR - 1e-6
            if replan:
                d, home = self._coarse(forecast)
                status = self.plan(xa, d, home)
                self._status = float(status)
                if status == 0:
                    self._plan_start = time
                self._battery = None if home is None or home.battery is None else 0.0
        self._calls += 1
        k = min(int((time - self._plan_start + 1e-6) // plan_step), self._steps - 1)
        planned = float(self._temps[k]) if math.isfinite(self._plan_start) else self._normal
        self.inner.setpoint = self._setpoint(planned)
        if self._battery is not None:
            self._battery = float(self._battery_plan[k])
        next_time = time + self.sample_time
        self._replan_next = (
            self._calls % self._per == 0
            and next_time - self._plan_start >= self.replan_hours * SECONDS_PER_HOUR - 1e-6
        )
        return self.inner.step(observation, forecast)

    def _setpoint(self, planned: float) -> float:
        """The planned temperature as the PI's set-point [°C].

        Between its normal set-point and the band's other limit less the hysteresis.
        """
        h = self.inner.hysteresis
        if self.action == "cool":
            return min(max(planned, self.band.lower + h), self._normal)
        return max(min(planned, self.band.upper - h), self._normal)

    def battery_setpoint(self) -> float | None:
        """The planned battery power of this plan step [W] (None without a planned battery)."""
        return self._battery

    def info(self):
        """The PI's signals and the LP's status (0: solved)."""
        return {**self.inner.info(), "lp_status": self._status}


def _finite(value: float) -> float | None:
    return None if abs(value) >= _UNBOUNDED else float(value)


def _pad(values, need: int) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    if values.size < need:
        values = np.concatenate([values, np.full(need - values.size, values[-1])])
    return values


def _min_blocks(values, per: int, steps: int, need: int) -> np.ndarray:
    return _pad(values, need)[: steps * per].reshape(steps, per).min(axis=1)


def _max_blocks(values, per: int, steps: int, need: int) -> np.ndarray:
    return _pad(values, need)[: steps * per].reshape(steps, per).max(axis=1)


def make_dayahead(models: EconomicModels, **settings) -> DayAheadLP:
    """``lp-dayahead`` from ``mpc-economic``'s models and its settings."""
    return DayAheadLP(models, **settings)
