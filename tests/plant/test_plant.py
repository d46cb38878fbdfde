"""Tests of hvaclab.plant.plant: the issue's acceptance criteria for the time-stepping plant.

Energy closure, time-step convergence, cycling losses, anti-short-cycle delay, speed ramp,
agreement with the steady cycle, the step/advance API, and input validation.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from hvaclab.errors import CommandError, ConfigError, HvaclabError
from hvaclab.plant.heat_pump import HeatPumpParams
from hvaclab.plant.plant import Plant
from hvaclab.plant.result import COLUMNS
from hvaclab.plant.state import PlantState
from hvaclab.plant.steady import steady_state
from hvaclab.weather import Weather

HP = HeatPumpParams()
HOURS_48 = 48 * 3600.0


def _cycling(plant: Plant, half_period: float = 900.0, high: float = 1.0) -> np.ndarray:
    """Full speed for ``half_period`` seconds, off for as long, defined in time (not steps)."""
    t = np.arange(plant.n_steps) * plant.dt
    return np.where((t // half_period) % 2 == 0, high, 0.0)


def _constant_weather(hours: int = 72, temp_out: float = 35.0) -> Weather:
    n = hours + 1
    frame = pd.DataFrame(
        {
            "temp_out": np.full(n, temp_out),
            "hum_ratio_out": np.full(n, 0.012),
            "ghi": np.zeros(n),
            "dni": np.zeros(n),
            "dhi": np.zeros(n),
            "pressure": np.full(n, 101325.0),
        },
        index=pd.date_range("2023-07-15 00:00", periods=n, freq="h", tz="UTC"),
    )
    return Weather(
        frame, name="constant", latitude=41.33, longitude=19.82, altitude=0.0, source="test"
    )


# --- fixtures: a handful of 48 h runs shared by the tests -----------------------------------


@pytest.fixture(scope="module")
def plant10():
    return Plant(dt=10.0)


@pytest.fixture(scope="module")
def plant5():
    return Plant(dt=5.0)


@pytest.fixture(scope="module")
def runs(plant10, plant5):
    """Constant 0.6 and 15-min on/off cycling at 10 s and 5 s."""
    return {
        ("const", 10): plant10.run(0.6),
        ("cycle", 10): plant10.run(_cycling(plant10)),
        ("const", 5): plant5.run(0.6),
        ("cycle", 5): plant5.run(_cycling(plant5)),
    }


# --- energy closure -------------------------------------------------------------------------


@pytest.mark.parametrize("case", ["const", "cycle"])
def test_refrigerant_side_energy_closes(runs, case):
    result = runs[(case, 10)]
    e_cond = result.energy("power_cond")
    e_cool = result.energy("power_cool")
    e_comp = result.energy("power_comp")
    assert result.hours == pytest.approx(48.0)
    assert e_cool > 50.0  # kWh: the unit really ran
    # 0.5 % of the integrals, ignoring what the coils still hold at the end (at most
    # tau_cond * 11 kW = 1 MJ against ~1 GJ rejected): the acceptance criterion.
    assert abs(e_cond - e_cool - e_comp) <= 5e-3 * e_cond
    # With storage included the balance is exact: 1e-9 relative (float summation only).
    balance = result.energy_balance()
    assert abs(balance["refrigerant_relative"]) < 1e-9
    stored = result.final["stored_heat_cond"] - result.final["stored_cold_evap"]
    exact = (e_cond - e_cool - e_comp) * 3.6e6 + stored
    assert abs(exact) < 1e-9 * e_cond * 3.6e6


def _independent_house_flows(result) -> np.ndarray:
    """Heat into air and mass [W] per step, rebuilt from the network's conductances and the
    logged states (trapezoid of start/end temperatures), independent of PlantResult."""
    ts, net, house = result.timeseries, result.network, result.house
    t_a = np.append(ts["temp_in"].to_numpy(), result.final["temp_in"])
    t_m = np.append(ts["temp_mass"].to_numpy(), result.final["temp_mass"])
    t_a, t_m = 0.5 * (t_a[:-1] + t_a[1:]), 0.5 * (t_m[:-1] + t_m[1:])
    t_o = ts["temp_out"].to_numpy()
    internal, solar = ts["power_internal"].to_numpy(), ts["power_solar"].to_numpy()
    radiant = 0.5 * internal + solar  # ISO 13790 annex C: half the internal gains radiant
    phi_s = net.frac_surface * radiant
    t_s = (net.h_is * t_a + net.h_win * t_o + net.h_ms * t_m + phi_s) / (
        net.h_is + net.h_win + net.h_ms
    )
    envelope = (
        net.h_ve * (t_o - t_a)
        + net.h_win * (t_o - t_s)
        + net.h_em * (t_o - t_m)
        + net.h_eg * (house.temp_ground - t_m)
    )
    gains = 0.5 * internal + (net.frac_surface + net.frac_mass) * radiant
    # The indoor fan's electrical power ends up as heat in the room air while it runs.
    return envelope + gains + ts["power_fan_in"].to_numpy()


@pytest.mark.parametrize("case", ["const", "cycle"])
def test_house_energy_closes(runs, case):
    result = runs[(case, 10)]
    ts, net, dt = result.timeseries, result.network, result.dt
    stored = net.cap_air * (result.final["temp_in"] - ts["temp_in"].iloc[0]) + net.cap_mass * (
        result.final["temp_mass"] - ts["temp_mass"].iloc[0]
    )
    flows_own = _independent_house_flows(result)
    net_in = (flows_own - ts["power_sens"].to_numpy()).sum() * dt
    gross = (np.abs(flows_own) + ts["power_sens"].abs().to_numpy()).sum() * dt
    # Acceptance criterion: 0.5 % of the gross flows.
    assert abs(stored - net_in) <= 5e-3 * gross
    assert abs(ts["power_house"].sum() * dt - flows_own.sum() * dt) <= 5e-3 * gross
    # The stored change is only 0.5-6 % of the gross flows, so also hold the rebuilt balance
    # to 1e-6 of gross: the trapezoid of 10 s states differs from the exact step average by
    # dt^2/12 x'' (we see 6e-10 of gross); dropping a conductance or a gain fails by > 1e-3.
    assert abs(stored - net_in) <= 1e-6 * gross
    assert abs(ts["power_house"].sum() - flows_own.sum()) * dt <= 1e-6 * gross
    # Exactly (1e-9 of gross: float summation over 17 280 steps) via energy_balance.
    assert abs(result.energy_balance()["house_relative"]) < 1e-9


# --- convergence in dt ----------------------------------------------------------------------


@pytest.mark.parametrize("case", ["const", "cycle"])
def test_halving_dt_changes_results_by_less_than_one_percent(runs, case):
    coarse, fine = runs[(case, 10)].summary(), runs[(case, 5)].summary()
    for key in ("energy_elec", "energy_cool"):
        assert fine[key] == pytest.approx(coarse[key], rel=1e-2), key
    # Mean indoor temperature: 1 % of its value (in °C), as the acceptance criterion states.
    assert fine["temp_in_mean"] == pytest.approx(coarse["temp_in_mean"], rel=1e-2)
    # Same number of compressor starts: the cycling command is defined in time.
    assert fine["compressor_starts"] == coarse["compressor_starts"]


# --- cycling losses -------------------------------------------------------------------------


def test_cycling_costs_efficiency(plant10, runs):
    cycling = runs[("cycle", 10)].summary()
    assert runs[("cycle", 10)].timeseries["command"].mean() == pytest.approx(0.5, abs=1e-3)
    constant = plant10.run(0.5).summary()
    assert cycling["compressor_starts"] == 96  # 48 h of 30-min cycles
    assert constant["compressor_starts"] == 1
    assert cycling["cop_seasonal"] < constant["cop_seasonal"]


def test_more_starts_cost_more(plant10):
    short = plant10.run(_cycling(plant10, half_period=600.0)).summary()
    long = plant10.run(_cycling(plant10, half_period=1800.0)).summary()
    assert short["running_pct"] == pytest.approx(long["running_pct"], abs=1.0)  # same duty
    assert short["compressor_starts"] == 3 * long["compressor_starts"]
    assert short["cop_seasonal"] < long["cop_seasonal"]
    assert short["energy_cool"] < long["energy_cool"]


# --- compressor protection and ramp ---------------------------------------------------------


def test_anti_short_cycle_delay(plant10):
    n, dt = plant10.n_steps, plant10.dt
    commands = np.ones(n)
    stop = 60  # stop for one step at 600 s, then ask to run again at once
    commands[stop] = 0.0
    commands[stop + 200 : stop + 210] = 0.0  # a second, longer stop
    ts = plant10.run(commands).timeseries
    running = ts["running"].to_numpy()
    delay = math.ceil(HP.min_off_time / dt)  # 18 steps of 10 s
    assert running[:stop].all()
    assert not running[stop : stop + delay].any()  # restart refused within min_off_time
    assert running[stop + delay]  # ... and granted once it has passed
    assert (ts["power_comp"].to_numpy()[stop : stop + delay] == 0.0).all()
    second = stop + 200
    assert not running[second : second + delay].any()
    assert running[second + delay]


def test_speed_ramp_after_step_command(plant10):
    n, dt = plant10.n_steps, plant10.dt
    commands = np.full(n, HP.command_min)
    step = 100
    commands[step:] = 1.0
    commands[step + 100 :] = 0.5
    speed = plant10.run(commands).timeseries["speed_rps"].to_numpy()
    low = HP.speed_min  # the minimum command runs the compressor at minimum speed
    assert speed[step - 1] == pytest.approx(low, rel=1e-12)
    # Rises at speed_ramp [rps/s] until it reaches the maximum (1e-9: float sums only).
    n_ramp = int((HP.speed_max - low) // (HP.speed_ramp * dt))
    rises = np.diff(speed[step - 1 : step + n_ramp])
    np.testing.assert_allclose(rises, HP.speed_ramp * dt, rtol=1e-9)
    assert speed[step + n_ramp] == HP.speed_max
    assert (speed[step + n_ramp : step + 100] == HP.speed_max).all()
    # ...and falls at the same rate toward a lower command.
    falls = -np.diff(speed[step + 99 : step + 103])
    np.testing.assert_allclose(falls, HP.speed_ramp * dt, rtol=1e-9)


# --- agreement with the steady cycle --------------------------------------------------------


@pytest.mark.parametrize(
    "command",
    [
        0.6,
        1.0,
        0.3,
        0.23,
    ],
)
def test_steady_run_reaches_the_cycle_steady_state(command):
    plant = Plant(weather=_constant_weather(), dt=30.0, initial=PlantState(24.0, 24.0, 0.010))
    ts = plant.run(command).timeseries
    last = ts.iloc[-1]
    # The state has settled: the last hour drifts by less than 0.01 K.
    assert abs(last["temp_in"] - ts["temp_in"].iloc[-120]) < 1e-2
    ss = steady_state(command, last["temp_in"], 35.0, last["hum_ratio_in"], HP, pressure=101325.0)
    # 1 % of capacity: the map's interpolation error (see test_heat_pump) plus a settled lag.
    assert last["power_cool"] == pytest.approx(ss["power_cool"], rel=1e-2)
    assert last["power_comp"] == pytest.approx(ss["power_comp"], rel=1e-2)
    assert last["power_cond"] == pytest.approx(ss["power_cond"], rel=1e-2)
    assert last["power_elec"] == pytest.approx(ss["power_elec"], rel=1e-2)
    # {0} U [0.23, 1] maps linearly onto {0} U [30, 120] rps.
    expected_rps = HP.speed_min + (command - HP.command_min) / (1 - HP.command_min) * (
        HP.speed_max - HP.speed_min
    )
    assert last["speed_rps"] == pytest.approx(expected_rps, rel=1e-12)
    assert last["speed"] == pytest.approx(command, rel=1e-12)


# --- step / advance / observe / reset API ---------------------------------------------------


def test_advance_in_chunks_equals_run(plant10):
    rng = np.random.default_rng(7)
    chunk = 60.0
    steps_per_chunk = round(chunk / plant10.dt)
    n_chunks = plant10.n_steps // steps_per_chunk
    # Per-chunk commands: off, below-minimum, ramps and cycling, so every branch is exercised.
    chunk_commands = rng.choice([0.0, 0.1, 0.2, 0.23, 0.45, 0.8, 1.0], size=n_chunks)
    series = np.repeat(chunk_commands, steps_per_chunk)
    assert series.size == plant10.n_steps
    reference = plant10.run(series).timeseries

    obs = plant10.reset()
    assert obs["time"] == 0.0 and not obs["running"]
    for u in chunk_commands:
        obs = plant10.advance(float(u), chunk)
    assert plant10.done
    chunked = plant10.result().timeseries
    # 1e-12: the same arithmetic in the same order; only the loop is split.
    pd.testing.assert_frame_equal(chunked, reference, check_exact=False, rtol=1e-12, atol=0)
    assert obs["time"] == pytest.approx(HOURS_48)


def test_step_observe_reset(plant10):
    obs0 = plant10.reset()
    obs1 = plant10.step(0.7)
    assert obs1["time"] == plant10.dt
    # A start runs at minimum speed, reported in command units (0.23 = 30 rps).
    assert obs1["running"] and obs1["speed"] == pytest.approx(HP.command_min)
    assert obs1["power_elec"] > HP.power_fan_in  # compressor and fans drawing power
    obs2 = plant10.advance(0.7, 95.0)  # rounds to 10 steps
    assert obs2["time"] == pytest.approx(11 * plant10.dt)
    result = plant10.result()
    assert len(result.timeseries) == 11
    assert result.timeseries["temp_in"].iloc[0] == obs0["temp_in"]
    again = plant10.reset()
    assert again == obs0
    with pytest.raises(ConfigError):
        plant10.result()  # nothing simulated since the reset


# --- input validation -----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("call", "named"),
    [
        (lambda p: p.run(1.5), "1.5"),
        (lambda p: p.run(float("nan")), "nan"),
        (lambda p: p.run(-0.2), "-0.2"),
        (lambda p: p.run("abc"), "abc"),
        (lambda p: p.advance(-0.1, 60.0), "-0.1"),
        (lambda p: p.step(float("inf")), "inf"),
        (lambda p: p.run(np.full(5, 0.5)), "5 commands"),
        (lambda p: p.run(np.append(np.full(p.n_steps - 1, 0.5), 2.0)), "2.0"),
    ],
)
def test_bad_commands_raise_command_error_naming_the_value(plant10, call, named):
    with pytest.raises(CommandError) as info:
        call(plant10)
    assert isinstance(info.value, ValueError) and isinstance(info.value, HvaclabError)
    assert named in str(info.value)


def test_non_numeric_command_raises_command_error(plant10):
    with pytest.raises(CommandError):
        plant10.run("abc")
    with pytest.raises(CommandError, match="abc"):
        plant10.advance("abc", 60.0)


@pytest.mark.parametrize("dt", [0, -5, 10000, float("nan")])
def test_bad_dt_raises_config_error(dt):
    with pytest.raises(ConfigError, match="dt") as info:
        Plant(dt=dt)
    assert isinstance(info.value, ValueError)


# --- results --------------------------------------------------------------------------------


def test_summary_and_columns(runs):
    result = runs[("cycle", 10)]
    assert list(result.timeseries.columns) == list(COLUMNS)
    assert result.timeseries.index[1] - result.timeseries.index[0] == result.dt
    summary = result.summary()
    numeric = {
        "hours",
        "dt",
        "energy_elec",
        "energy_cool",
        "energy_sens",
        "energy_lat",
        "energy_cond",
        "energy_house",
        "power_elec_mean",
        "power_cool_mean",
        "power_cond_mean",
        "power_house_mean",
        "temp_in_mean",
        "temp_in_min",
        "temp_in_max",
        "rel_hum_in_mean",
        "temp_out_mean",
        "cop_seasonal",
        "compressor_starts",
        "running_pct",
        "grid_exits",
    }
    assert numeric <= set(summary)
    for key in numeric:
        assert math.isfinite(summary[key]), key
    assert summary["weather"] == "tirana-2023-07"
    assert summary["energy_cool"] == pytest.approx(
        summary["energy_sens"] + summary["energy_lat"], rel=1e-12
    )
    # Energies in kWh: mean power [kW] times hours (1e-12: same sums).
    assert summary["energy_elec"] == pytest.approx(
        summary["power_elec_mean"] * summary["hours"], rel=1e-12
    )
    assert summary["running_pct"] == pytest.approx(50.0, abs=0.5)
    # The COP column is NaN exactly when the unit is off.
    ts = result.timeseries
    assert ts["cop"].isna().to_numpy().tolist() == (ts["running"] == 0).tolist()
    assert ts["temp_evap"].isna().equals(ts["running"] == 0)


def test_the_indoor_fans_heat_reaches_the_room_air():
    # The heat the room receives from the indoor fan is that fan's electrical power: the
    # indoor part of power_fans (the outdoor fan's, with its flow fraction 0, removed).
    from hvaclab.plant.heat_pump import fan_power

    plant = Plant()
    commands = np.where(np.arange(plant.n_steps) < plant.n_steps // 2, 0.6, 0.0)
    ts = plant.run(commands).timeseries
    hp = plant.heat_pump
    indoor = fan_power(ts["speed_rps"].to_numpy(), hp, 0.0)
    # After the stop it runs on at minimum flow for its delay (fan_off_delay), then stops.
    stop = plant.n_steps // 2
    delay = round(hp.fan_off_delay / plant.dt)
    assert delay > 0
    indoor[stop : stop + delay] = hp.power_fan_in * hp.airflow_min_fraction**3
    np.testing.assert_allclose(ts["power_fan_in"].to_numpy(), indoor, rtol=1e-12, atol=1e-12)
    assert ts.loc[ts["running"] == 1, "power_fan_in"].min() > 0.0
    assert ts["power_fan_in"].iloc[stop + delay :].max() == 0.0
    # Its power is in the electrical input, running or not.
    np.testing.assert_allclose(
        ts["power_fans"].to_numpy()[stop:], ts["power_fan_in"].to_numpy()[stop:], rtol=1e-12
    )
    # It warms the house: the same run without it (a fan of zero power) ends cooler.
    import dataclasses

    quiet = Plant(dataclasses.replace(plant.house), dataclasses.replace(hp, power_fan_in=0.0))
    assert quiet.map is plant.map  # fan power is no cycle parameter: the map is not rebuilt
    assert quiet.run(commands).timeseries["temp_in"].mean() < ts["temp_in"].mean()
