"""Cycling physics of the plant: refrigerant migration off-cycle, the water held on the indoor
coil (Henderson's latent degradation) and the indoor fan's delay after a stop."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from hvaclab.plant import kernel
from hvaclab.plant.heat_pump import HeatPumpParams
from hvaclab.plant.plant import Plant
from hvaclab.plant.state import PlantState
from hvaclab.psychro import H_FG_COIL
from hvaclab.sizing.cycling import calorimeter_room, without_cycling_physics
from hvaclab.sizing.reference import hum_ratio_from_wet_bulb
from hvaclab.weather import Weather

HP = HeatPumpParams()
#: The rating point of the coil's water parameters: 26.7 °C / 19.4 °C wet bulb, 35 °C.
TEMP_RATED, HUM_RATED = 26.7, hum_ratio_from_wet_bulb(26.7, 19.4)


def _weather(hours: int = 12, temp_out: float = 35.0, hum: float = HUM_RATED) -> Weather:
    n = hours + 1
    frame = pd.DataFrame(
        {
            "temp_out": np.full(n, temp_out),
            "hum_ratio_out": np.full(n, hum),
            "ghi": np.zeros(n),
            "dni": np.zeros(n),
            "dhi": np.zeros(n),
            "pressure": np.full(n, 101325.0),
        },
        index=pd.date_range("2023-07-15", periods=n, freq="h", tz="UTC"),
    )
    return Weather(frame, "constant", 41.3, 19.8, 110.0, "test")


def _room(heat_pump: HeatPumpParams = HP, **state) -> Plant:
    """The unit in a test room held at the rating point's indoor state."""
    initial = PlantState(temp_in=TEMP_RATED, temp_mass=TEMP_RATED, hum_ratio_in=HUM_RATED, **state)
    return Plant(calorimeter_room(TEMP_RATED), heat_pump, _weather(), initial=initial)


def _start_after(off: float, heat_pump: HeatPumpParams, minutes: float = 5.0) -> float:
    """Cooling delivered over the first minutes after a start that follows ``off`` seconds off."""
    plant = _room(heat_pump)
    n_on, n_off = round(1800.0 / plant.dt), round(off / plant.dt)
    commands = np.concatenate([np.full(n_on, 0.6), np.zeros(n_off), np.full(n_on, 0.6)])
    ts = plant.run(commands, partial=True).timeseries
    first = ts.iloc[n_on + n_off : n_on + n_off + round(60.0 * minutes / plant.dt)]
    return float(first["power_cool"].sum() * plant.dt)


def test_migration_slows_a_start_after_a_long_off_period():
    # After 3 h off more refrigerant has migrated than after the 180 s anti-short-cycle delay:
    # the first 5 minutes deliver less. Without migration the two starts are the same.
    long, short = _start_after(3 * 3600.0, HP), _start_after(HP.min_off_time, HP)
    assert long < 0.97 * short
    plain = HP.replace(migration_loss=0.0)
    long0, short0 = _start_after(3 * 3600.0, plain), _start_after(HP.min_off_time, plain)
    assert long0 == pytest.approx(short0, rel=2e-3)
    assert long < long0  # the migrated charge costs capacity


def test_migration_grows_off_cycle_and_is_pumped_back():
    plant = _room()
    n = plant.n_steps
    on = round(1800.0 / plant.dt)
    ts = plant.run(np.concatenate([np.zeros(n - on), np.full(on, 0.6)])).timeseries
    migrated = ts["migrated"].to_numpy()
    # The default state has been off for ever: fully migrated; off, it stays there.
    assert migrated[0] == pytest.approx(HP.migration_loss)
    started = n - on
    # Running: exp(-t / tau_pumpback).
    t = 600.0
    expected = migrated[started] * np.exp(-t / HP.tau_pumpback)
    assert migrated[started + round(t / plant.dt)] == pytest.approx(expected, rel=1e-9)
    # And off again from a pumped-back state: toward migration_loss with tau_migration.
    state = PlantState(migrated=0.0, off_time=HP.min_off_time)
    off = Plant(calorimeter_room(26.0), HP, _weather(), initial=state).run(0.0)
    after = off.timeseries["migrated"].iloc[round(HP.tau_migration / 10.0)]
    assert after == pytest.approx(HP.migration_loss * (1.0 - np.exp(-1.0)), rel=1e-9)


def test_condensate_fills_the_coil_then_drains():
    # From a dry coil: nothing drains until the coil holds coil_water_max (Henderson's t_wet),
    # then the drain carries all the condensate.
    plant = _room(off_time=0.0)  # just stopped: no migration to wait for
    ts = plant.run(np.full(plant.n_steps, 1.0)).timeseries
    water, drain, cond = ts["coil_water"], ts["drain_rate"], ts["cond_rate"]
    full = int(np.argmax(water.to_numpy() >= HP.coil_water_max))
    assert full > 0 and drain.iloc[: full - 1].max() == 0.0
    t_wet = full * plant.dt
    # The coil fills in the time its holding capacity takes at the condensate rate, inside the
    # 990-1740 s Henderson et al. (2003) measured on residential coils at the rating point.
    assert t_wet == pytest.approx(HP.coil_water_max / cond.iloc[:full].mean(), rel=0.01)
    assert 990.0 < t_wet < 1740.0
    late = slice(full + 60, None)
    np.testing.assert_allclose(drain.iloc[late], cond.iloc[late], rtol=1e-9)


def test_the_wet_coil_dries_as_in_hendersons_model():
    # The fan kept running after the stop: evaporation starts at 2 m_max / t_dry at the
    # minimum flow and falls linearly to zero (Henderson's linear decay), the coil drying in
    # coil_dry_time / flow_min**0.8.
    unit = HP.replace(fan_off_delay=86400.0, migration_loss=0.0)
    plant = _room(unit, coil_water=unit.coil_water_max, off_time=0.0)
    ts = plant.run(0.0).timeseries
    reach = unit.airflow_min_fraction**kernel.EVAP_FLOW_EXPONENT
    rate0 = 2.0 * unit.coil_water_max / unit.coil_dry_time * reach
    ratio = kernel.saturation_deficit(TEMP_RATED, HUM_RATED) / kernel.DEFICIT_RATED
    assert ts["evap_rate"].iloc[0] == pytest.approx(rate0 * ratio, rel=5e-3)
    dry = int(np.argmax(ts["coil_water"].to_numpy() <= 0.0)) * plant.dt
    # (3 %: the room, holding its state only nearly, gets a little cooler and more humid.)
    assert dry == pytest.approx(unit.coil_dry_time / reach / ratio, rel=0.03)
    # Linear in time at a held potential: sqrt(water) falls by the rate of a full coil at the
    # step's potential, exactly.
    wet = ts.iloc[: round(dry / plant.dt) - 2]
    root = np.sqrt(ts["coil_water"].to_numpy() / unit.coil_water_max)
    states = zip(wet["temp_in"], wet["hum_ratio_in"], strict=True)
    potential = np.array([kernel.saturation_deficit(a, w) for a, w in states])
    fall = 0.5 * rate0 * potential / kernel.DEFICIT_RATED * plant.dt / unit.coil_water_max
    np.testing.assert_allclose(root[: len(wet)] - root[1 : len(wet) + 1], fall, rtol=1e-9)
    # Evaporating, the water cools the air it humidifies: the coil's total is nil.
    late = ts.iloc[60 : round(dry / plant.dt) - 1]
    np.testing.assert_allclose(late["power_sens"], late["evap_rate"] * H_FG_COIL, rtol=1e-6)
    np.testing.assert_allclose(late["power_cool"], 0.0, atol=1e-6)
    # With the fan still, a few per cent of that rate (natural draft).
    still = _room(HP.replace(fan_off_delay=0.0), coil_water=HP.coil_water_max).run(0.0)
    slow = still.timeseries["evap_rate"].iloc[0]
    assert slow == pytest.approx(kernel.EVAP_STILL_AIR * rate0 / reach * ratio, rel=5e-3)


def test_off_cycle_evaporation_returns_moisture_to_the_room():
    # Henderson's latent degradation: cycling, part of the condensate evaporates back, so the
    # room ends more humid than with a coil that drains at once, and the net moisture removed
    # is what drained plus what is still on the coil.
    plant = Plant()
    n = plant.n_steps
    commands = np.where((np.arange(n) // 60) % 3 == 0, 0.6, 0.0)
    wet = plant.run(commands)
    dry = Plant(heat_pump=HP.replace(coil_water_max=0.0)).run(commands)
    assert wet.timeseries["hum_ratio_in"].mean() > dry.timeseries["hum_ratio_in"].mean() + 2e-4
    ts = wet.timeseries
    removed = (ts["cond_rate"] - ts["evap_rate"]).sum() * plant.dt
    kept = wet.final["coil_water"] - ts["coil_water"].iloc[0]
    assert removed == pytest.approx(ts["drain_rate"].sum() * plant.dt + kept, rel=1e-12)
    balance = wet.energy_balance()
    assert abs(balance["coil_water_relative"]) < 1e-12
    assert abs(balance["refrigerant_relative"]) < 1e-12
    assert abs(balance["house_relative"]) < 1e-12


def test_the_fan_delay_costs_its_power_and_is_seen_by_observations():
    plant = Plant()
    plant.reset()
    plant.advance(0.6, 1800.0)
    obs = plant.advance(0.0, plant.dt)  # the step of the stop: compressor off, fan on
    fan = HP.power_fan_in * HP.airflow_min_fraction**3
    assert obs.power_elec == pytest.approx(HP.power_controls + fan, rel=1e-12)
    trace = plant.trace(plant.k - 1)["power_elec"]
    assert trace[-1] == pytest.approx(obs.power_elec, rel=1e-12)
    plant.advance(0.0, HP.fan_off_delay)
    assert plant.observe().power_elec == pytest.approx(HP.power_controls, rel=1e-12)


def test_without_the_new_physics_the_plant_is_as_before():
    # On/off every 15 min at full speed over the bundled 48 h: the numbers of the plant before
    # migration, the coil's water and the fan delay were modelled (fe8df30; to rounding: the
    # performance map is rebuilt when heat_pump.py changes).
    plant = Plant(heat_pump=without_cycling_physics(HP))
    t = np.arange(plant.n_steps) * plant.dt
    summary = plant.run(np.where((t // 900.0) % 2 == 0, 1.0, 0.0)).summary()
    assert summary["energy_elec"] == pytest.approx(48.65610306910797, rel=1e-12)
    assert summary["energy_cool"] == pytest.approx(169.42363214378108, rel=1e-12)
    assert summary["energy_lat"] == pytest.approx(26.804456216276552, rel=1e-12)
    assert summary["temp_in_mean"] == pytest.approx(25.846068729068868, rel=1e-12)
