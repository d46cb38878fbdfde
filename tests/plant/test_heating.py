"""The reversible unit: the heating cycle, frost, defrost, modes and the balances that hold."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest
from CoolProp.CoolProp import PropsSI

from hvaclab.errors import ConfigError
from hvaclab.plant import compressor
from hvaclab.plant.heat_pump import HeatPumpParams, airflow_fraction
from hvaclab.plant.heating import solve_heating_cycle
from hvaclab.plant.plant import Plant
from hvaclab.plant.state import PlantState
from hvaclab.weather import Weather

HP = HeatPumpParams()


def winter(hours: int, temp_out, rel_hum: float = 0.85, per_hour: int = 1) -> Weather:
    """Weather at fixed outdoor temperatures (one value, or one a stamp) and humidity, with
    ``per_hour`` stamps an hour."""
    n = hours * per_hour + 1
    temps = np.resize(np.asarray(temp_out, dtype=float), n)
    # Humidity ratio at the given relative humidity over liquid water (ASHRAE's Hyland-Wexler,
    # written out here rather than taken from hvaclab.psychro).
    t = temps + 273.15
    p_ws = np.exp(
        -5.8002206e3 / t + 1.3914993 - 4.8640239e-2 * t + 4.1764768e-5 * t**2
        - 1.4452093e-8 * t**3 + 6.5459673 * np.log(t)
    )  # fmt: skip
    p_w = rel_hum * p_ws
    frame = pd.DataFrame(
        {
            "temp_out": temps,
            "hum_ratio_out": 0.621945 * p_w / (101325.0 - p_w),
            "ghi": np.zeros(n),
            "dni": np.zeros(n),
            "dhi": np.zeros(n),
            "pressure": np.full(n, 101325.0),
        },
        index=pd.date_range(
            "2023-01-10 00:00", periods=n, freq=pd.Timedelta(hours=1) / per_hour, tz="UTC"
        ),
    )
    return Weather(
        frame, name="winter", latitude=41.9, longitude=-87.6, altitude=0.0, source="test"
    )


# --- the steady heating cycle against an independent calculation ---------------------------


@pytest.mark.parametrize(("speed", "temp_in", "temp_out"), [(30.0, 20.0, 7.0), (90.0, 22.0, 10.0)])
def test_the_heating_cycle_against_an_independent_coolprop_calculation(speed, temp_in, temp_out):
    # Dry outdoor air (30 %): the outdoor coil is a dry evaporator, so both coils are plain
    # effectiveness-NTU exchangers that a few lines compute here from first principles.
    got = solve_heating_cycle(HP, speed, temp_in, temp_out, 0.3)
    te, tc, flow = (float(got[k]) for k in ("temp_evap", "temp_cond", "mass_flow"))
    assert float(got["frost_rate"]) == 0.0 and float(got["drain_rate"]) < 1e-7
    fluid, kelvin = "R410A", 273.15
    p_e = PropsSI("P", "T", te + kelvin, "Q", 1, fluid)
    p_c = PropsSI("P", "T", tc + kelvin, "Q", 1, fluid)  # discharge at the dew pressure
    p_b = PropsSI("P", "T", tc + kelvin, "Q", 0, fluid)
    h1 = PropsSI("H", "P", p_e, "T", te + HP.superheat + kelvin, fluid)
    s1 = PropsSI("S", "P", p_e, "T", te + HP.superheat + kelvin, fluid)
    h2s = PropsSI("H", "P", p_c, "S", s1, fluid)
    h3 = PropsSI("H", "P", p_b, "T", tc - HP.subcooling + kelvin, fluid)
    # Refrigerant side: the evaporator's duty and the compressor's isentropic work.
    assert float(got["power_evap"]) == pytest.approx(flow * (h1 - h3), rel=2e-4)
    ratio = p_c / p_e
    eta = compressor.isentropic_efficiency(speed, ratio, HP) * compressor.motor_efficiency(
        speed, HP
    )
    assert float(got["power_comp"]) * eta == pytest.approx(flow * (h2s - h1), rel=2e-4)
    # Energy: all the compressor's power ends in the refrigerant, delivered indoors.
    assert float(got["power_heat"]) == pytest.approx(
        float(got["power_evap"]) + float(got["power_comp"]), rel=1e-12
    )

    # Air sides, effectiveness-NTU with an ideal-gas density.
    def air(flow_nominal, temp, hum):
        return flow_nominal * frac * 101325.0 / (287.042 * (temp + kelvin) * (1 + 1.6078 * hum))

    frac = float(airflow_fraction(speed, HP))
    m_in = air(HP.airflow_in, temp_in, 0.007)
    c_in = m_in * 1006.0
    ua_in = HP.ua_evap * frac**0.8
    indoor = (1 - math.exp(-ua_in / c_in)) * c_in * (tc - temp_in)
    assert float(got["power_heat"]) == pytest.approx(indoor, rel=1e-3)
    w_out = 0.3 * 0.621945 * PropsSI("P", "T", temp_out + kelvin, "Q", 0, "Water") / 101325.0
    m_out = air(HP.airflow_out, temp_out, w_out)
    c_out = m_out * (1006.0 + w_out * 1860.0)
    ua_out = HP.ua_cond * frac**0.8
    outdoor = (1 - math.exp(-ua_out / c_out)) * c_out * (temp_out - te)
    assert float(got["power_evap"]) == pytest.approx(outdoor, rel=5e-3)


def test_a_frosted_coil_delivers_less_and_humid_cold_air_frosts():
    clean = solve_heating_cycle(HP, 90.0, 20.0, 2.0, 0.85)
    frosted = solve_heating_cycle(HP, 90.0, 20.0, 2.0, 0.85, frosted=True)
    assert 0.85 < float(frosted["power_heat"] / clean["power_heat"]) < 1.0
    assert float(frosted["temp_evap"]) < float(clean["temp_evap"])
    assert float(clean["frost_rate"]) > 1e-4  # kg/s: about a kilogram an hour
    assert float(solve_heating_cycle(HP, 90.0, 20.0, 12.0, 0.85)["frost_rate"]) < 1e-9
    # Capacity falls and the evaporating temperature with the outdoor air.
    cold = solve_heating_cycle(HP, 90.0, 20.0, -15.0, 0.7)
    assert float(cold["power_heat"]) < 0.7 * float(clean["power_heat"])


# --- the time loop: frost, defrost and balances ---------------------------------------------


@pytest.fixture(scope="module")
def frosting_runs():
    """36 h at 2 °C / 85 %, heating at 0.8 then off and on: both loops."""
    weather = winter(36, [2.0] * 18 + [-6.0] * 12 + [6.0] * 7)
    runs = []
    for fast in (True, False):
        plant = Plant(weather=weather, fast=fast, initial=PlantState(20.0, 20.0, mode="heat"))
        t = np.arange(plant.n_steps) * plant.dt
        commands = np.where((t // 7200) % 4 == 3, 0.0, 0.8)  # off one hour in four
        runs.append(plant.run(commands))
    return runs


def test_frost_grows_until_a_defrost_melts_it(frosting_runs):
    run = frosting_runs[0]
    ts = run.timeseries
    defrost = ts["defrost"].to_numpy()
    starts = np.flatnonzero(np.diff(defrost) == 1) + 1
    assert run.final["defrosts"] >= 5 and len(starts) == run.final["defrosts"]
    frost = ts["frost_mass"].to_numpy()
    for k in starts:
        # A defrost starts at the trigger and leaves the coil clear (or ends at its longest).
        assert frost[k] == pytest.approx(HP.frost_mass_defrost, rel=0.02)
        end = k + int(np.argmax(defrost[k:] == 0))
        assert (end - k) * run.dt <= HP.defrost_time_max + run.dt
        assert frost[end] < 0.05 * HP.frost_mass_defrost
        # The cycle is reversed: the room is cooled and the compressor at its defrost speed.
        assert ts["power_cool"].iloc[k + 6 : end].min() > 0.0
        assert ts["speed_rps"].iloc[end - 1] == pytest.approx(HP.defrost_speed)
    # In the mild last hours the frost left melts off in the air.
    assert frost[-1] < frost[np.flatnonzero(ts["temp_out"] > 5.0)[0]] + 1e-12


def test_balances_close_with_defrosts(frosting_runs):
    for run in frosting_runs:
        balance = run.energy_balance()
        assert abs(balance["refrigerant_relative"]) < 1e-12
        assert abs(balance["house_relative"]) < 1e-12
        assert abs(balance["frost_relative"]) < 1e-12
        # The heat the reversed cycle put into the outdoor coil is counted, and came from the
        # electricity and the room (the cycle's own balance, step by step).
        ts = run.timeseries
        rows = ts["defrost"] == 1
        assert run.energy("power_defrost") > 0.0
        assert ts.loc[rows, "power_defrost"].sum() == pytest.approx(
            ts.loc[rows, "power_cond"].sum(), rel=1e-12
        )


def test_the_compiled_loop_equals_the_reference_in_heating(frosting_runs):
    fast, reference = frosting_runs
    a, b = fast.timeseries, reference.timeseries
    assert list(a.columns) == list(b.columns)
    np.testing.assert_allclose(a.to_numpy(), b.to_numpy(), rtol=1e-9, atol=1e-9, equal_nan=True)
    for key, value in reference.final.items():
        assert fast.final[key] == pytest.approx(value, rel=1e-9, abs=1e-9), key


def test_a_mode_change_stops_the_compressor_and_waits(frosting_runs):
    plant = Plant(weather=winter(4, 12.0), initial=PlantState(20.0, 20.0, mode="heat"))
    plant.advance(0.6, 1800.0)
    assert plant.observe().running and plant.mode == "heat"
    plant.advance(0.6, 60.0, mode="cool")
    assert plant.mode == "cool" and not plant.observe().running
    plant.advance(0.6, HP.min_off_time - 120.0)
    assert not plant.observe().running  # the anti-short-cycle delay holds
    plant.advance(0.6, 300.0)
    obs = plant.observe()
    assert obs.running and obs.mode == "cool"
    run = plant.result()
    assert run.timeseries["power_cool"].iloc[-1] > 0.0  # cooling now
    # "off" holds the unit off whatever the command, and keeps the mode.
    plant.advance(1.0, 600.0, mode="off")
    assert not plant.observe().running and plant.mode == "cool"


def test_the_unit_stops_outside_its_heating_limits():
    plant = Plant(weather=winter(6, -25.0, 0.7), initial=PlantState(20.0, 20.0, mode="heat"))
    run = plant.run(1.0)
    assert run.timeseries["running"].sum() == 0
    # The crankcase heater keeps the stopped compressor warm in the cold.
    assert run.timeseries["power_crankcase"].min() == HP.power_crankcase


def test_modes_that_the_unit_lacks_are_errors():
    cooling_only = HP.replace(reversible=False)
    with pytest.raises(ConfigError, match="reversible"):
        Plant(heat_pump=cooling_only, weather=winter(2, 5.0)).run(0.5, modes="heat")
    with pytest.raises(ConfigError, match="reversible"):
        Plant(heat_pump=cooling_only, initial=PlantState(mode="heat"))
    with pytest.raises(ConfigError, match="unknown"):
        Plant(weather=winter(2, 5.0)).advance(0.5, 60.0, mode="dry")
    with pytest.raises(ConfigError, match="mode"):
        PlantState(mode="auto")
    with pytest.raises(ConfigError, match="true or false"):
        HP.replace(reversible="yes")


def test_windows_chained_through_a_defrost_equal_one_run():
    weather = winter(8, 1.0, 0.9, per_hour=60)  # a stamp a minute: a boundary anywhere
    init = PlantState(20.0, 20.0, mode="heat")
    whole = Plant(weather=weather, initial=init).run(0.9)
    ts = whole.timeseries
    inside = np.flatnonzero(ts["defrost"].to_numpy())
    stamp = int(inside[len(inside) // 4] * whole.dt // 60)  # a minute inside a defrost
    boundary = stamp * 60.0
    nb = round(boundary / whole.dt)
    assert ts["defrost"].iloc[nb] == 1 and ts["defrost"].iloc[nb - 1] == 1

    def part(i0, i1):
        return dataclasses.replace(weather, data=weather.data.iloc[i0 : i1 + 1].copy())

    first = Plant(weather=part(0, stamp + 1), initial=init)
    first.run(np.full(nb, 0.9), partial=True)
    state = first.state()
    assert state.mode == "heat" and state.defrost[1] > 0.0 and state.frost_mass > 0.0
    second = Plant(weather=part(stamp, len(weather.data) - 1), initial=state)
    assert second.observe().defrost
    tail = second.run(0.9)
    series = pd.concat(
        [first.result().timeseries, tail.timeseries.set_axis(tail.timeseries.index + boundary)]
    )
    for column in ts.columns:
        np.testing.assert_allclose(
            series[column].to_numpy(), ts[column].to_numpy(), rtol=1e-12, atol=1e-9,
            err_msg=column,
        )  # fmt: skip
    for name, value in whole.final.items():
        assert tail.final[name] == pytest.approx(value, rel=1e-12, abs=1e-9), name
