"""Controllers that read the home: mpc-economic's weighted objective and battery, the pre-cooling
rule, the day-ahead LP, the stochastic MPC."""

from __future__ import annotations

import numpy as np
import pytest

from hvaclab import Scenario
from hvaclab.bench.case import run_case
from hvaclab.control import make
from hvaclab.control.dayahead import DayAheadLP
from hvaclab.control.economic import EconomicMPC, EconomicSettings
from hvaclab.control.economic_home import plan_weights
from hvaclab.control.stochastic import StochasticMPC, StochasticSettings
from hvaclab.home import parse_tariff
from hvaclab.home.battery import BatteryParams
from hvaclab.home.forecast import EVENT_NONE, EVENT_SHED, HomeForecast
from hvaclab.home.home import Home
from hvaclab.home.objective import Objective
from hvaclab.home.pv import PVParams
from hvaclab.observation import Observation
from hvaclab.sim import Forecast
from hvaclab.weather import tirana_2023_07

#: The bill alone.
COST = Objective(cost=1.0, energy=0.0)


@pytest.fixture(scope="module")
def models(default_economic_models):
    return default_economic_models


def _home(points, step=600.0, price=0.0, **changes):
    temps = 30.0 + 5.0 * np.sin(np.arange(points) * step / 86400.0 * 2 * np.pi)
    fields = {
        "time": 0.0, "step": step, "temp_out": temps, "ghi": np.zeros(points),
        "price_import": np.full(points, price), "price_export": np.zeros(points),
        "co2": np.full(points, np.nan), "power_pv": np.zeros(points),
        "power_base": np.full(points, 400.0), "power_cap": np.full(points, np.inf),
        "event": np.full(points, EVENT_NONE), "battery": None, "battery_energy": np.nan,
        "demand_charge": 0.0, "demand_peak": 0.0,
    }  # fmt: skip
    fields.update(changes)
    return HomeForecast(**fields)


def _observations(n, temps):
    for k in range(n):
        yield Observation(k * 600.0, float(temps[k]), 0.01, 32.0, 0.0, 0.0, False, 0.0)


@pytest.mark.parametrize("price", [0.0, 0.25])
def test_a_zero_or_constant_price_makes_the_cost_plan_the_energy_plan(models, price):
    # The cost objective's weights are the prices over their horizon mean: a constant price
    # gives every step weight one, and a zero price gives the cost's weight to the energy.
    energy = EconomicMPC(models.model, models.power, EconomicSettings(), fast=False)
    cost = EconomicMPC(models.model, models.power, EconomicSettings(objective=COST), fast=False)
    p = energy.horizon
    rng = np.random.default_rng(3)
    temps = 26.0 + np.cumsum(rng.normal(0.0, 0.3, 30))
    home = _home(p + 1, price=price)
    weather_only = Forecast(time=0.0, step=600.0, temp_out=home.temp_out, ghi=home.ghi)
    for obs in _observations(30, temps):
        u_energy = energy.step(obs, weather_only)
        u_cost = cost.step(obs, home)
        assert u_cost == u_energy
        assert cost.info() == pytest.approx(energy.info() | {"solve_us": cost.info()["solve_us"]})
    xa = energy._estimator.xa
    z_energy, *_ = energy.optimal_moves(xa, home.temp_out, 0.5)
    z_cost, *_ = cost.optimal_moves(xa, home.temp_out, 0.5, home)
    np.testing.assert_array_equal(z_cost, z_energy)


def test_the_weights_follow_the_prices_and_never_pay_export_above_import():
    home = _home(73, price=0.1, price_export=np.full(73, 0.3))
    home.price_import[10:20] = 0.4
    w = plan_weights(Objective(cost=1.0, energy=0.0), home, 72)
    assert w.import_.mean() == pytest.approx(1.0)
    assert w.import_[15] / w.import_[0] == pytest.approx(4.0)
    assert np.all(w.export <= w.import_)
    zero = plan_weights(Objective(cost=0.5, energy=0.5), _home(73, price=0.0), 72)
    assert zero.energy == 1.0 and not zero.import_.any()


def test_the_cost_objective_moves_energy_out_of_the_peak(models):
    # Against a ten-fold peak two hours ahead, the cost MPC cools before it and less during
    # it than the energy MPC (the same state and weather).
    mpc = {
        name: EconomicMPC(models.model, models.power, EconomicSettings(objective=o), fast=False)
        for name, o in (("energy", Objective()), ("cost", Objective(cost=1.0, energy=0.0)))
    }
    home = _home(73, price=0.05)
    home.price_import[12:36] = 0.5
    obs = Observation(0.0, 26.5, 0.01, 35.0, 0.0, 0.0, False, 0.0)
    plans = {}
    for name, controller in mpc.items():
        controller.step(obs, home)
        z, status, _ = controller.optimal_moves(controller._estimator.xa, home.temp_out, 0.0,
                                               home if name == "cost" else None)  # fmt: skip
        assert status >= 1
        steps = controller._block_of
        plans[name] = z[steps]  # the command at each step
    assert plans["cost"][:12].sum() > plans["energy"][:12].sum()
    assert plans["cost"][12:36].sum() < plans["energy"][12:36].sum()


def test_the_planned_battery_keeps_its_limits_and_serves_the_peak(models):
    battery = BatteryParams(6.0, 3000.0, 3000.0, soc_min=0.2, soc_max=0.9, soc_initial=0.5)
    mpc = EconomicMPC(models.model, models.power, EconomicSettings(objective=COST), fast=False)
    home = _home(73, price=0.05, battery=battery, battery_energy=3.0)
    home.price_import[6:30] = 0.5
    obs = Observation(0.0, 26.0, 0.01, 30.0, 0.0, 0.0, False, 0.0)
    mpc.step(obs, home)
    assert 0.0 <= mpc.battery_setpoint() <= 3000.0  # cheap now: charge (or hold)
    home.price_import[:] = 0.5
    mpc.step(obs, home)
    assert -3000.0 <= mpc.battery_setpoint() < 0.0  # expensive now and ahead: discharge


def test_the_closed_loop_battery_never_exceeds_its_limits_under_the_mpc():
    weather = tirana_2023_07().select(hours=16.0)
    battery = BatteryParams(4.0, 2000.0, 1500.0, soc_min=0.25, soc_max=0.8)
    home = Home(tariff=parse_tariff("ontario-ulo"), pv=PVParams(3.0), battery=battery)
    case = run_case(Scenario(weather, warmup_hours=0.0, home=home), "mpc-economic")
    flows = case.run.home["power_battery"].to_numpy()
    stored = case.run.home["energy_battery"].to_numpy()
    assert flows.max() <= 2000.0 + 1e-9 and flows.min() >= -1500.0 - 1e-9
    assert stored.min() >= 1.0 - 1e-9 and stored.max() <= 3.2 + 1e-9
    assert np.abs(flows).max() > 100.0  # the battery was used


def test_the_precool_rule_lowers_its_setpoint_before_the_peak_and_sheds_in_a_window():
    rule = make("tou-precool", command_min=0.23)
    n = rule.horizon + 1
    home = _home(n, step=60.0, price=0.1)
    home.price_import[120:300] = 0.3  # the peak in two hours
    obs = Observation(0.0, 25.8, 0.01, 32.0, 0.0, 0.0, False, 0.0)
    rule.step(obs, home)
    assert rule.info()["precool"] == 1.0 and rule.inner.setpoint < 26.0
    shed = _home(n, step=60.0, price=0.1, event=np.full(n, EVENT_SHED))
    hot = Observation(60.0, 27.3, 0.01, 32.0, 0.0, 0.0, False, 0.0)
    assert rule.step(hot, shed) == 0.0  # within the tolerance above the band: off
    plain = Forecast(time=0.0, step=60.0, temp_out=np.full(n, 32.0), ghi=np.zeros(n))
    rule.reset()
    pi = make("pi-hysteresis", command_min=0.23)
    assert rule.step(hot, plain) == pi.step(hot, plain)  # without a home: the PI


def test_the_day_ahead_lp_plans_inside_the_band(models):
    lp = DayAheadLP(models, objective=Objective(cost=1.0, energy=0.0))
    home = _home(lp._steps * lp._per + 1, step=60.0, price=0.1)
    home.price_import[16 * 60 : 21 * 60] = 0.4
    obs = Observation(0.0, 26.0, 0.01, 30.0, 0.0, 0.0, False, 0.0)
    assert lp.horizon == 1440
    lp.step(obs, home)
    assert lp.info()["lp_status"] == 0.0
    # The plan keeps the upper limit (the house floats below the lower one on its own at night:
    # a cooling-only unit cannot prevent that).
    assert np.all(lp._temps <= lp.band.upper - 0.3 + 0.05)
    assert lp.horizon == 1  # until the next plan


def test_the_stochastic_mpc_tightens_the_band_with_the_error_and_the_probability(models):
    def tightening(rmse, probability):
        settings = StochasticSettings(error_rmse=rmse, probability=probability)
        mpc = StochasticMPC(models.model, models.power, settings)
        above, below = mpc.band_offsets(np.full(mpc.horizon + 1, 30.0))
        assert np.all(above >= below)
        return float(above[-1] - below[-1])

    assert tightening(0.0, 0.9) == 0.0
    assert 0.0 < tightening(0.5, 0.9) < tightening(1.0, 0.9) < tightening(1.0, 0.99)


def test_the_stochastic_mpc_with_no_error_is_the_deterministic_one(models):
    stochastic = StochasticMPC(models.model, models.power, StochasticSettings(error_rmse=0.0))
    deterministic = EconomicMPC(models.model, models.power, fast=False)
    home = _home(stochastic.horizon + 1)
    forecast = Forecast(time=0.0, step=600.0, temp_out=home.temp_out, ghi=home.ghi)
    for obs in _observations(10, np.linspace(27.0, 25.0, 10)):
        assert stochastic.step(obs, forecast) == deterministic.step(obs, forecast)


def test_the_mpc_honours_a_demand_response_cap(models):
    # At the band's upper limit on a hot afternoon the energy MPC runs; told that import is
    # capped at 0 kW for the next hour, it coasts instead (whatever its objective).
    commands = {}
    for capped in (False, True):
        mpc = EconomicMPC(models.model, models.power, EconomicSettings(), fast=False)
        cap, event = np.full(73, np.inf), np.full(73, EVENT_NONE)
        if capped:
            cap[:6], event[:6] = 0.0, EVENT_SHED
        home = _home(73, price=0.1, power_cap=cap, event=event, power_base=np.zeros(73))
        home.temp_out[:] = 36.0
        obs = Observation(0.0, 27.0, 0.01, 36.0, 0.0, 0.0, False, 0.0)
        commands[capped] = mpc.step(obs, home)
        assert mpc.plans_home(home) is capped
    assert commands[False] > 0.0 and commands[True] == 0.0


def test_precool_heating_raises_the_setpoint_before_expensive_hours_and_sheds_below_the_band():
    # The same rule in heat mode: pre-heating raises the set-point (within the band less the
    # hysteresis), and a shed window keeps the unit off while the room stays above the band's
    # lower limit less the tolerance.
    from hvaclab.comfort import ComfortBand
    from hvaclab.control.precool import PreCool

    band = ComfortBand(20.0, 25.0)
    heat = PreCool(band=band, command_min=0.23, mode="heat", shift=5.0)
    assert heat.inner.action == "heat"
    assert heat._precool == band.upper - heat.inner.hysteresis > heat._normal
    cool = PreCool(band=ComfortBand(24.0, 27.0), command_min=0.23, shift=5.0)
    assert cool._precool == 24.0 + cool.inner.hysteresis < cool._normal
    assert heat._sheddable(band.lower - 0.4) and not heat._sheddable(band.lower - 0.6)
