"""Tests of the heat pump: compressor, coils, the steady cycle solver and the performance map."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hvaclab import psychro
from hvaclab.errors import ConfigError, HvaclabError, SolverError
from hvaclab.plant import compressor, heat_exchanger
from hvaclab.plant import performance_map as pm
from hvaclab.plant.heat_pump import (
    _HUM_RATIO_CONDENSER,
    CYCLE_FIELDS,
    CycleParams,
    HeatPumpParams,
    airflow_fraction,
    command_to_speed,
    fan_power,
    solve_cycle,
    speed_to_command,
)
from hvaclab.plant.heating import solve_heating_cycle
from hvaclab.plant.performance_map import QUANTITIES, performance_map
from hvaclab.plant.refrigerant import cycle_properties
from hvaclab.plant.steady import steady_state

HP = HeatPumpParams()
#: Room air at the rating point, 27 °C / 50 % RH. [kg/kg]
HUM_RATED = float(psychro.hum_ratio_from_rel_hum(27.0, 0.5))


# --- compressor -----------------------------------------------------------------------------


def test_volumetric_efficiency_at_design_ratio_equals_its_speed_anchors():
    r_d = HP.pressure_ratio_design
    # 1e-12: the clearance factor divides out exactly at the design ratio (rounding only).
    assert compressor.volumetric_efficiency(HP.speed_min, r_d, HP) == pytest.approx(
        HP.eta_vol_at_min, rel=1e-12
    )
    assert compressor.volumetric_efficiency(HP.speed_max, r_d, HP) == pytest.approx(
        HP.eta_vol_at_max, rel=1e-12
    )
    # Linear in speed between the anchors.
    mid = 0.5 * (HP.speed_min + HP.speed_max)
    assert compressor.volumetric_efficiency(mid, r_d, HP) == pytest.approx(
        0.5 * (HP.eta_vol_at_min + HP.eta_vol_at_max), rel=1e-12
    )


def test_volumetric_efficiency_falls_with_pressure_ratio_as_clearance_law():
    ratios = np.linspace(1.5, 6.0, 10)
    eta = compressor.volumetric_efficiency(60.0, ratios, HP)
    assert np.all(np.diff(eta) < 0)
    # Independent evaluation of the re-expansion law 1 - c (r^(1/n) - 1), normalised at r_d.
    x = (60.0 - HP.speed_min) / (HP.speed_max - HP.speed_min)
    eta_ref = HP.eta_vol_at_min + x * (HP.eta_vol_at_max - HP.eta_vol_at_min)
    n = 1.1
    law = 1 - HP.clearance * (ratios ** (1 / n) - 1)
    law_d = 1 - HP.clearance * (HP.pressure_ratio_design ** (1 / n) - 1)
    np.testing.assert_allclose(eta, eta_ref * law / law_d, rtol=1e-12)  # same closed form


def test_isentropic_efficiency_peaks_at_design_ratio_symmetric_in_log():
    r_d = HP.pressure_ratio_design
    ratios = r_d * np.exp(np.linspace(-0.8, 0.8, 17))
    eta = compressor.isentropic_efficiency(90.0, ratios, HP)
    assert int(np.argmax(eta)) == 8  # the design ratio is the middle point
    np.testing.assert_allclose(eta, eta[::-1], rtol=1e-12)  # symmetric in ln r (rounding)
    assert compressor.isentropic_efficiency(HP.speed_min, r_d, HP) == pytest.approx(
        HP.eta_is_at_min, rel=1e-12
    )
    assert compressor.isentropic_efficiency(HP.speed_max, r_d, HP) == pytest.approx(
        HP.eta_is_at_max, rel=1e-12
    )


def test_mass_flow_and_power_definitions():
    # m = eta_v rho V_d N and P = m w_s / (eta_is eta_motor): evaluated here by hand.
    rho, ratio, speed, work = 35.0, 3.0, 80.0, 30e3
    eta_v = compressor.volumetric_efficiency(speed, ratio, HP)
    flow = compressor.mass_flow(speed, rho, ratio, HP)
    assert flow == pytest.approx(eta_v * rho * HP.displacement * speed, rel=1e-12)
    eta_is = compressor.isentropic_efficiency(speed, ratio, HP)
    x = (speed - HP.speed_min) / (HP.speed_max - HP.speed_min)
    eta_motor = HP.eta_motor_at_min + x * (HP.eta_motor_at_max - HP.eta_motor_at_min)
    assert compressor.motor_efficiency(speed, HP) == pytest.approx(eta_motor, rel=1e-12)
    power = compressor.electric_power(flow, work, speed, ratio, HP)
    assert power == pytest.approx(flow * work / (eta_is * eta_motor), rel=1e-12)


# --- heat exchangers ------------------------------------------------------------------------


def test_effectiveness_limits_and_ntu_one():
    assert heat_exchanger.effectiveness(0.0, 500.0) == 0.0
    assert heat_exchanger.effectiveness(np.inf, 500.0) == 1.0
    assert heat_exchanger.effectiveness(1e9, 500.0) == 1.0
    # NTU = 1: 1 - 1/e exactly (rounding only).
    assert heat_exchanger.effectiveness(500.0, 500.0) == pytest.approx(1 - math.exp(-1), rel=1e-14)
    eps = heat_exchanger.effectiveness(np.linspace(1.0, 5000.0, 50), 500.0)
    assert np.all(np.diff(eps) > 0) and np.all((eps > 0) & (eps < 1))


def test_condenser_heat_is_eps_c_dt():
    ua, m_air = 1600.0, 1.1
    c = m_air * psychro.CP_DRY_AIR
    expected = (1 - math.exp(-ua / c)) * c * (48.0 - 35.0)
    # 1e-12: same closed form, evaluated with math.exp.
    assert heat_exchanger.condenser_heat(48.0, 35.0, ua, m_air) == pytest.approx(
        expected, rel=1e-12
    )
    assert heat_exchanger.condenser_heat(35.0, 35.0, ua, m_air) == 0.0


def test_dry_coil_has_no_latent_and_eps_m_cp_dt_sensible():
    temp_evap, temp_in, w_in, ua, m_air = 10.0, 27.0, 0.003, 620.0, 0.48
    assert w_in < psychro.hum_ratio_sat(temp_evap, over_ice=False) - 1e-3  # clearly dry
    sens, lat, cond = heat_exchanger.evaporator_heat(
        temp_evap, temp_in, w_in, ua, m_air, psychro.P_STANDARD
    )
    # The smooth dry/wet corner leaves exp(-400)-small condensation 4.6 g/kg below saturation.
    assert abs(lat) < 1e-9
    assert abs(cond) < 1e-15
    cp = psychro.CP_DRY_AIR + w_in * psychro.CP_VAPOUR
    eps = 1 - math.exp(-ua / (m_air * cp))
    # 1e-12: closed form eps m cp dT (rounding only).
    assert sens == pytest.approx(eps * m_air * cp * (temp_in - temp_evap), rel=1e-12)


WET_CASES = [(10.0, 27.0, 0.5), (5.0, 24.0, 0.7), (14.0, 30.0, 0.9), (8.0, 26.0, 0.6)]


@pytest.mark.parametrize(("temp_evap", "temp_in", "rel_hum"), WET_CASES)
def test_wet_coil_energy_identity_and_condensate(temp_evap, temp_in, rel_hum):
    ua, m_air, p = 620.0, 0.48, psychro.P_STANDARD
    w_in = float(psychro.hum_ratio_from_rel_hum(temp_in, rel_hum))
    adp = float(heat_exchanger.apparatus_dew_point(temp_evap, temp_in, w_in, ua, m_air, p))
    w_sat = float(psychro.hum_ratio_sat(adp, over_ice=False))
    assert w_in > w_sat + 1e-3  # clearly wet
    # The apparatus dew point follows the surface: above the refrigerant, below the air.
    assert temp_evap + 0.5 < adp < temp_in
    sens, lat, cond = heat_exchanger.evaporator_heat(temp_evap, temp_in, w_in, ua, m_air, p)
    # Leaving state on the line to saturated air at the apparatus dew point, with the air
    # side's bypass factor, computed here.
    cp = psychro.CP_DRY_AIR + w_in * psychro.CP_VAPOUR
    ua_air = ua * (1 + 1 / heat_exchanger.INTERNAL_TO_AIR_RATIO)
    eps = 1 - math.exp(-ua_air / (m_air * cp))
    temp_out = temp_in - eps * (temp_in - adp)
    w_out = w_in - eps * (w_in - w_sat)
    # Condensate: the dry-air flow times the drop in humidity ratio. 1e-9: the smooth corner
    # adds exp(-100) here; the rest is rounding.
    assert cond == pytest.approx(m_air * (w_in - w_out), rel=1e-9)
    assert cond > 0 and lat > 0
    # Energy: refrigerant duty = air enthalpy drop minus the enthalpy the liquid condensate
    # carries away at the surface (psychro.enthalpy as the independent oracle). 1e-9: algebra.
    h_in, h_out = psychro.enthalpy(temp_in, w_in), psychro.enthalpy(temp_out, w_out)
    duty = m_air * (h_in - h_out) - cond * heat_exchanger.CP_WATER * adp
    assert sens + lat == pytest.approx(duty, rel=1e-9)


def _march_coil(temp_evap, temp_in, w_in, ua, m_air, segments=2000):
    """The indoor coil solved by marching along it: in each slice the surface temperature
    balances sensible and condensing heat from the air (Lewis number 1, exact saturation
    curve, wet only where the air is above saturation at the surface) against the internal
    conductance to the refrigerant. Shares no formula with heat_exchanger but the split of UA."""
    brentq = pytest.importorskip("scipy.optimize").brentq
    ratio = heat_exchanger.INTERNAL_TO_AIR_RATIO
    ua_air = ua * (1 + 1 / ratio) / segments
    ua_int = ratio * ua * (1 + 1 / ratio) / segments
    temp, w, cond = temp_in, w_in, 0.0
    for _ in range(segments):
        cp = psychro.CP_DRY_AIR + w * psychro.CP_VAPOUR

        def condensing(ts, temp=temp, w=w, cp=cp):
            return ua_air / cp * max(w - float(psychro.hum_ratio_sat(ts, over_ice=False)), 0.0)

        def balance(ts, temp=temp):
            latent = condensing(ts) * (psychro.H_FG_0 + psychro.CP_VAPOUR * temp)
            return ua_air * (temp - ts) + latent - ua_int * (ts - temp_evap)

        ts = brentq(balance, temp_evap - 1e-9, temp + 1e-9, xtol=1e-12)
        mass = condensing(ts)
        temp -= ua_air * (temp - ts) / (m_air * cp)
        w -= mass / m_air
        cond += mass
    return temp, w, cond


@pytest.mark.parametrize(("temp_evap", "temp_in", "rel_hum"), [*WET_CASES, (12.0, 27.0, 0.3)])
def test_wet_coil_closed_form_matches_a_marching_solution(temp_evap, temp_in, rel_hum):
    ua, m_air, p = 620.0, 0.48, psychro.P_STANDARD
    w_in = float(psychro.hum_ratio_from_rel_hum(temp_in, rel_hum))
    temp_out, w_out, cond_ref = _march_coil(temp_evap, temp_in, w_in, ua, m_air)
    total_ref = m_air * (psychro.enthalpy(temp_in, w_in) - psychro.enthalpy(temp_out, w_out))
    sens, lat, cond = heat_exchanger.evaporator_heat(temp_evap, temp_in, w_in, ua, m_air, p)
    # 2.5 %: the closed form linearises the saturation curve over [T_e, T_adp] (Braun et al.
    # report 1-3 %); taking the apparatus dew point at T_e (the former model) is 15-25 % high
    # on the total here.
    assert sens + lat == pytest.approx(total_ref, rel=0.025)
    assert cond == pytest.approx(cond_ref, rel=0.03, abs=1e-7)
    assert sens / (sens + lat) == pytest.approx(1 - cond_ref * 2.5e6 / total_ref, abs=0.015)


# --- parameters and speed schedule ----------------------------------------------------------


def test_bad_heat_pump_params_raise_config_error():
    with pytest.raises(ConfigError, match="displacement") as info:
        HeatPumpParams(displacement=-1)
    assert isinstance(info.value, ValueError) and isinstance(info.value, HvaclabError)
    with pytest.raises(ConfigError, match="speed_min"):
        HeatPumpParams(speed_min=130.0)
    with pytest.raises(ConfigError, match="refrigerant"):
        HeatPumpParams(refrigerant="R22")
    with pytest.raises(ConfigError, match="ua_evap"):
        HeatPumpParams(ua_evap=float("nan"))
    with pytest.raises(ConfigError, match="tau_evap"):
        HP.replace(tau_evap=0.0)


def test_command_to_speed_semantics():
    # {0} U [0.23, 1] maps linearly onto {0} U [30, 120] rps; (0, 0.23) rounds to the nearer.
    def linear(u):
        return 30.0 + (u - 0.23) / (1.0 - 0.23) * 90.0

    assert command_to_speed(0.0, HP) == 0.0
    assert command_to_speed(0.1, HP) == 0.0  # below half of command_min = 0.115
    assert command_to_speed(0.15, HP) == pytest.approx(30.0, rel=1e-12)
    assert command_to_speed(0.5, HP) == pytest.approx(linear(0.5), rel=1e-12)
    assert command_to_speed(1.0, HP) == pytest.approx(120.0, rel=1e-12)
    speeds = command_to_speed(np.array([0.0, 0.114, 0.116, 0.23, 0.8]), HP)
    np.testing.assert_allclose(speeds, [0.0, 0.0, 30.0, 30.0, linear(0.8)], rtol=1e-12)
    np.testing.assert_allclose(speed_to_command(speeds[2:], HP), [0.23, 0.23, 0.8], rtol=1e-12)


def test_minimum_command_runs_the_compressor_at_minimum_speed():
    # HeatPumpParams documents speed_min as "command 0.23" and command_min as "minimum speed
    # over maximum speed": the smallest running command should give speed_min.
    assert command_to_speed(HP.command_min, HP) == pytest.approx(HP.speed_min, rel=1e-3)


def test_fan_power():
    assert fan_power(0.0, HP) == 0.0
    assert fan_power(HP.speed_max, HP) == pytest.approx(150.0, rel=1e-12)
    # Fan affinity law: power cubic in air flow, air flow 55 % at minimum speed.
    assert fan_power(HP.speed_min, HP) == pytest.approx(150.0 * 0.55**3, rel=1e-12)
    np.testing.assert_array_equal(fan_power(np.array([0.0, 0.0]), HP), [0.0, 0.0])
    assert airflow_fraction(HP.speed_max, HP) == 1.0


# --- steady cycle ---------------------------------------------------------------------------


def _grid():
    speed = np.linspace(0.23, 1.0, 8) * HP.speed_max
    temp_out = np.linspace(20.0, 45.0, 6)
    return np.meshgrid(speed, temp_out, indexing="ij")


@pytest.fixture(scope="module")
def grid_cycle():
    speed, temp_out = _grid()
    return speed, temp_out, solve_cycle(HP, speed, 27.0, HUM_RATED, temp_out)


def test_energy_closure_on_a_grid(grid_cycle):
    _, _, c = grid_cycle
    # 1e-9: the solver reports the condenser duty as cooling + compressor by construction.
    np.testing.assert_allclose(c["power_cond"], c["power_cool"] + c["power_comp"], rtol=1e-9)
    np.testing.assert_allclose(c["power_cool"], c["power_sens"] + c["power_lat"], rtol=1e-9)


def _air_side(speed, temp_in, hum_in, temp_out):
    """Coil air flows and conductances, from the documented fan schedule (computed here)."""
    frac = HP.airflow_min_fraction + (1 - HP.airflow_min_fraction) * np.clip(
        (speed - HP.speed_min) / (HP.speed_max - HP.speed_min), 0.0, 1.0
    )
    air_in = HP.airflow_in * frac * psychro.density_dry_air(temp_in, hum_in)
    air_out = HP.airflow_out * frac * psychro.density_dry_air(temp_out, _HUM_RATIO_CONDENSER)
    return air_in, air_out, HP.ua_evap * frac**0.8, HP.ua_cond * frac**0.8


def test_residual_equations_hold_when_recomputed_from_the_building_blocks(grid_cycle):
    """Both balances at the returned (T_e, T_c), rebuilt from the property splines, the
    compressor and the coil functions."""
    speed, temp_out, c = grid_cycle
    props = cycle_properties(HP.refrigerant, HP.superheat, HP.subcooling)
    t_e, t_c = c["temp_evap"], c["temp_cond"]
    ratio = props.pressure_sat(t_c) / props.pressure_sat(t_e)
    h1 = props.enthalpy_suction(t_e)
    flow = compressor.mass_flow(speed, props.density_suction(t_e), ratio, HP)
    work = props.enthalpy_discharge_isentropic(t_e, t_c) - h1
    power = compressor.electric_power(flow, work, speed, ratio, HP)
    q_evap = flow * (h1 - props.enthalpy_liquid(t_c))
    air_in, air_out, ua_in, ua_out = _air_side(speed, 27.0, HUM_RATED, temp_out)
    sens, lat, _ = heat_exchanger.evaporator_heat(
        t_e, 27.0, HUM_RATED, ua_in, air_in, psychro.P_STANDARD
    )
    fan = c["fan_out_fraction"]  # head-pressure control slows the outdoor fan in cool air
    rejected = heat_exchanger.condenser_heat(t_c, temp_out, ua_out * fan**0.8, air_out * fan)
    # 1e-6: the solver stops when both steps are below 1e-8 K and both residuals below 1 mW;
    # the balances' slopes are about 1 kW/K, so the remaining residual is ~1e-5 W of ~1e4 W.
    np.testing.assert_allclose(q_evap, sens + lat, rtol=1e-6)
    np.testing.assert_allclose(q_evap + power, rejected, rtol=1e-6)
    np.testing.assert_allclose(c["power_comp"], power, rtol=1e-6)
    np.testing.assert_allclose(c["power_cool"], q_evap, rtol=1e-6)
    np.testing.assert_allclose(c["mass_flow"], flow, rtol=1e-6)


def test_residual_equations_hold_with_coolprop_states(grid_cycle):
    """The same balances with the refrigerant states from CoolProp's full EOS (PropsSI)."""
    PropsSI = pytest.importorskip("CoolProp.CoolProp").PropsSI
    speed, temp_out, c = grid_cycle
    f, k = "HEOS::R410A", 273.15
    for i, j in [(0, 0), (0, 5), (3, 2), (7, 0), (7, 5), (5, 3)]:
        n, t_o = speed[i, j], temp_out[i, j]
        t_e, t_c = c["temp_evap"][i, j], c["temp_cond"][i, j]
        p_e = PropsSI("P", "T", t_e + k, "Q", 1, f)
        p_c = PropsSI("P", "T", t_c + k, "Q", 1, f)
        p_b = PropsSI("P", "T", t_c + k, "Q", 0, f)
        h1 = PropsSI("H", "P", p_e, "T", t_e + HP.superheat + k, f)
        rho1 = PropsSI("D", "P", p_e, "T", t_e + HP.superheat + k, f)
        s1 = PropsSI("S", "P", p_e, "T", t_e + HP.superheat + k, f)
        h2s = PropsSI("H", "P", p_c, "S", s1, f)
        h4 = PropsSI("H", "P", p_b, "T", t_c - HP.subcooling + k, f)
        flow = compressor.mass_flow(n, rho1, p_c / p_e, HP)
        power = compressor.electric_power(flow, h2s - h1, n, p_c / p_e, HP)
        air_in, air_out, ua_in, ua_out = _air_side(n, 27.0, HUM_RATED, t_o)
        sens, lat, _ = heat_exchanger.evaporator_heat(
            t_e, 27.0, HUM_RATED, ua_in, air_in, psychro.P_STANDARD
        )
        fan = c["fan_out_fraction"][i, j]
        rejected = heat_exchanger.condenser_heat(t_c, t_o, ua_out * fan**0.8, air_out * fan)
        q_evap = flow * (h1 - h4)
        # 1e-5: the tabulated liquid enthalpy differs from PropsSI by up to 2.4e-6 of h near
        # 60 °C condensing (test_refrigerant), i.e. ~5e-6 of h1 - h4. A wrong state or a
        # missing term in a balance is off by more than 1e-2.
        assert q_evap == pytest.approx(sens + lat, rel=1e-5)
        assert q_evap + power == pytest.approx(rejected, rel=1e-5)
        assert c["power_comp"][i, j] == pytest.approx(power, rel=1e-5)
        assert c["pressure_ratio"][i, j] == pytest.approx(p_c / p_e, rel=1e-5)


def test_rated_point_meets_acceptance_ranges():
    # The project's acceptance criteria for the default unit at full speed, 35 °C outdoors,
    # 27 °C / 50 % RH indoors (ranges, not our own output).
    s = steady_state(1.0, 27.0, 35.0, HUM_RATED)
    assert 7.5e3 <= s["power_cool"] <= 9.0e3
    assert 1.9e3 <= s["power_comp"] + s["power_fans"] <= 2.6e3
    assert s["power_elec"] >= s["power_comp"] + s["power_fans"]  # plus any standby
    assert 9.0e3 <= s["power_cond"] <= 11.0e3
    assert 0.0 < s["power_lat"] < s["power_sens"]  # a wet coil at 50 % RH
    assert s["cop"] == pytest.approx(s["power_cool"] / s["power_elec"], rel=1e-12)


def test_monotone_over_speed_and_outdoor_temperature(grid_cycle):
    speed, temp_out, c = grid_cycle
    cool = c["power_cool"]
    assert np.all(np.diff(cool, axis=0) > 0), "capacity must rise with speed"
    assert np.all(np.diff(cool, axis=1) < 0), "capacity must fall with outdoor temperature"
    cop = cool / (c["power_comp"] + fan_power(speed, HP))
    assert np.all(np.diff(cop, axis=1) < 0), "COP must fall with outdoor temperature"
    assert np.all(c["power_comp"] > 0) and np.all(c["pressure_ratio"] > 1)
    assert np.all(c["temp_evap"] < 27.0)
    assert np.all(c["temp_cond"] > temp_out)
    assert np.all(c["temp_cond"] > c["temp_evap"])


def test_impossible_point_raises_solver_error_with_message():
    with pytest.raises(SolverError, match=r"no steady state.*outdoor 70\.0 °C") as info:
        solve_cycle(HP, 120.0, 27.0, HUM_RATED, 70.0)
    assert isinstance(info.value, RuntimeError)


def test_cycle_stays_physical_at_the_cold_end_of_the_map():
    # The performance map spans outdoor -5..50 °C. A compressor never runs with a pressure
    # ratio below 1 or gives electrical power back: head-pressure control slows the outdoor
    # fan to hold the pressure ratio at pressure_ratio_min (and T_c >= temp_cond_min).
    w = float(psychro.hum_ratio_from_rel_hum(30.0, 0.9))
    c = solve_cycle(HP, 120.0, 30.0, w, -5.0)
    assert float(c["pressure_ratio"]) == pytest.approx(HP.pressure_ratio_min, rel=1e-6)
    assert float(c["power_comp"]) > 0.0
    assert 0.0 < float(c["fan_out_fraction"]) < 1.0
    assert float(c["temp_cond"]) >= HP.temp_cond_min
    # The energy balance still closes under head-pressure control.
    assert float(c["power_cond"]) == pytest.approx(
        float(c["power_cool"] + c["power_comp"]), rel=1e-12
    )


def test_head_pressure_control_is_inactive_in_normal_summer_operation():
    c = solve_cycle(HP, 120.0, 27.0, HUM_RATED, 35.0)
    assert float(c["fan_out_fraction"]) == 1.0


def test_whole_map_is_physical():
    # Every node: positive compressor power, pressure ratio at least the minimum.
    values = performance_map(HP).values
    names = list(QUANTITIES)
    assert values[..., names.index("power_comp")].min() > 0.0
    te = values[..., names.index("temp_evap")]
    tc = values[..., names.index("temp_cond")]
    assert np.all(tc > te + 5.0)


def test_r32_unit_solves():
    hp = HP.replace(refrigerant="R32")
    assert cycle_properties("R32").fluid == "R32"
    c = solve_cycle(hp, 120.0, 27.0, HUM_RATED, 35.0)
    assert float(c["temp_evap"]) < 27.0 < 35.0 < float(c["temp_cond"])
    assert float(c["power_cond"]) == pytest.approx(
        float(c["power_cool"] + c["power_comp"]), rel=1e-9
    )


# --- performance map ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def pmap():
    return performance_map(HP)


def test_map_at_nodes_equals_solve_cycle(pmap):
    rng = np.random.default_rng(1)
    idx = [rng.integers(0, n, 60) for n in pmap.shape]
    nodes = [pmap.axis(i)[k] for i, k in enumerate(idx)]
    below_sat = nodes[3] <= psychro.hum_ratio_sat(nodes[1], pmap.pressure)  # real states only
    speed, temp_in, temp_out, hum_in = (v[below_sat] for v in nodes)
    assert speed.size > 20
    ref = solve_cycle(HP, speed, temp_in, hum_in, temp_out, pmap.pressure)
    got = pmap.interpolate(speed, temp_in, temp_out, hum_in)
    for name in ("power_sens", "power_lat", "cond_rate", "power_comp", "temp_evap", "mass_flow"):
        # 1e-9 relative (of each point's largest term, so dry nodes with zero latent count):
        # at a node the weights are 0 or 1; Newton converged to 1e-8 K in both solves.
        scale = np.abs(ref["power_cool"]) if name.startswith("power") else np.abs(ref[name])
        if name == "cond_rate":
            scale = ref["power_cool"] / psychro.H_FG_0
        np.testing.assert_array_less(np.abs(got[name] - ref[name]), 1e-9 * scale + 1e-300)


def test_map_between_nodes_is_within_interpolation_error(pmap):
    """Random interior points of the operating envelope against an uncached solve.

    Quadrilinear interpolation errs by O(h^2 f'') on smooth parts; the latent/sensible split
    has a kink where the coil turns wet (W_in = W_sat(T_e)), and a cell straddling it errs by
    up to about a quarter of the slope change times the node spacing (1 g/kg): a few percent of
    the total cooling. Hence 3 % of total cooling for power_sens. The compressor power has a
    kink of its own where head-pressure control starts (the pressure ratio reaches its
    minimum: low speed, humid room air, mild outdoor air), where cells err by up to about 2 %;
    elsewhere it is smooth, so its mean error stays below 0.2 %.
    """
    rng = np.random.default_rng(2)
    n = 300
    speed = rng.uniform(HP.speed_min, HP.speed_max, n)
    temp_in = rng.uniform(18.0, 32.0, n)
    temp_out = rng.uniform(20.0, 45.0, n)
    hum_in = psychro.hum_ratio_from_rel_hum(temp_in, rng.uniform(0.2, 0.9, n))
    inside = hum_in < pmap.axis(3)[-1]  # humid hot air beyond 24 g/kg is clamped: not interior
    assert inside.sum() > 250
    speed, temp_in, temp_out, hum_in = (v[inside] for v in (speed, temp_in, temp_out, hum_in))
    ref = solve_cycle(HP, speed, temp_in, hum_in, temp_out, pmap.pressure)
    got = pmap.interpolate(speed, temp_in, temp_out, hum_in)
    err_sens = np.abs(got["power_sens"] - ref["power_sens"]) / ref["power_cool"]
    err_comp = np.abs(got["power_comp"] / ref["power_comp"] - 1)
    assert err_sens.max() < 0.03
    assert err_comp.max() < 0.03
    assert err_comp.mean() < 0.002
    # ...and it is a genuine interpolation, not exact: the bound is not vacuous.
    assert err_sens.max() > 1e-4


def test_loop_interpolator_agrees_with_interpolate(pmap):
    f = pmap.loop_interpolator()
    rng = np.random.default_rng(3)
    # Inside and outside the grid (clamping must agree too).
    points = np.column_stack(
        [
            rng.uniform(20.0, 130.0, 200),
            rng.uniform(5.0, 45.0, 200),
            rng.uniform(-10.0, 55.0, 200),
            rng.uniform(0.0, 0.03, 200),
        ]
    )
    vec = pmap.interpolate(*points.T)
    for k, point in enumerate(points):
        got = f(*point.tolist())
        for j, name in enumerate(("power_sens", "power_lat", "cond_rate", "power_comp")):
            # 1e-9: same weights summed in another order (rounding only).
            assert got[j] == pytest.approx(vec[name][k], rel=1e-9, abs=1e-9 * 1e3)


def test_map_clamps_outside_the_grid(pmap):
    top = [pmap.axis(i)[-1] for i in range(4)]
    bottom = [pmap.axis(i)[0] for i in range(4)]
    above = pmap.interpolate(top[0] + 30, top[1] + 5, top[2] + 10, top[3] + 0.01)
    at_top = pmap.interpolate(*top)
    below = pmap.interpolate(bottom[0] - 10, bottom[1] - 5, bottom[2] - 10, 0.0)
    at_bottom = pmap.interpolate(*bottom)
    for name in at_top:
        assert float(above[name]) == float(at_top[name])
        assert float(below[name]) == float(at_bottom[name])


# --- what the cycle solver reads, and what keys the map -------------------------------------


def test_the_cycle_solver_reads_exactly_the_cycle_parameters():
    """Every attribute the solver (compressor, coils, refrigerant, head-pressure control) and
    the map's grid read is a CycleParams field, and every CycleParams field is read: the map's
    cache key (CycleParams) covers exactly what fixes its numbers."""
    read = set()

    class Recorder:
        def __getattr__(self, name):
            read.add(name)
            return getattr(HP, name)

    # Both solver passes: summer points (pass 1) and cool outdoor air (pass 2, head-pressure
    # control slows the outdoor fan).
    speed, temp_in, temp_out, hum_in = np.meshgrid(
        [30.0, 75.0, 120.0], [16.0, 27.0], [-5.0, 10.0, 35.0], [0.006, 0.011], indexing="ij"
    )
    got = solve_cycle(Recorder(), speed, temp_in, hum_in, temp_out)
    pm._grid(Recorder())
    assert got["fan_out_fraction"].min() < 1.0 and got["fan_out_fraction"].max() == 1.0
    # The heating solver, frosted, both passes (mild air over a cool room: low-lift control).
    heating = solve_heating_cycle(
        Recorder(), speed[..., 0], temp_in[..., 0], temp_out[..., 0] - 5.0, 0.8, frosted=True
    )
    assert heating["fan_out_fraction"].min() < 1.0 and heating["fan_out_fraction"].max() == 1.0
    assert read == set(CYCLE_FIELDS)
    # And the full unit gives the very same numbers (the recorder only hands HP's values on).
    ref = solve_cycle(HP, speed, temp_in, hum_in, temp_out)
    for name, value in ref.items():
        assert np.array_equal(got[name], value), name


def test_cycle_params_are_the_units_cycle_fields():
    cycle = HP.cycle
    assert isinstance(cycle, CycleParams)
    assert set(CYCLE_FIELDS) < {f.name for f in dataclasses.fields(HeatPumpParams)}
    assert all(getattr(cycle, name) == getattr(HP, name) for name in CYCLE_FIELDS)
    assert not hasattr(cycle, "power_fan_in")  # a solver reading it would fail on a map build
    with pytest.raises(ConfigError, match="ua_cond"):
        dataclasses.replace(cycle, ua_cond=-1.0)  # validated like the unit's own field


@pytest.fixture
def small_grid(monkeypatch, tmp_path):
    """A 2 x 2 x 2 x 2 map grid (16 points to solve instead of the full grid's), an empty
    memory and disk cache: the cache's logic, not the map's numbers."""
    cycle_properties(HP.refrigerant, HP.superheat, HP.subcooling)  # tables loaded from the
    # real cache before the cache folder moves (tabulating them would take CoolProp seconds)
    monkeypatch.setattr(pm, "_SPEED_POINTS", 2)
    monkeypatch.setitem(pm.AXES, "temp_in", (22.0, 6.0, 2))
    monkeypatch.setitem(pm.AXES, "temp_out", (25.0, 10.0, 2))
    monkeypatch.setitem(pm.AXES, "hum_in", (0.008, 0.004, 2))
    monkeypatch.setattr(pm, "_MEMORY", {})
    monkeypatch.setenv("HVACLAB_CACHE_DIR", str(tmp_path))
    solves = []
    solve_grid = pm._solve_grid

    def counted(params, pressure, mode="cool"):
        solves.append(params)
        return solve_grid(params, pressure, mode)

    monkeypatch.setattr(pm, "_solve_grid", counted)
    return tmp_path, solves


def test_a_map_builds_from_the_cycle_parameters_alone(small_grid):
    # CycleParams has no other attribute: a solver reading one would raise AttributeError.
    # The values are the solver's on the full unit, bit for bit (the map did not change).
    built = pm.performance_map(HP.cycle, use_cache=False)
    assert built.params == HP.cycle
    assert np.array_equal(built.values, pm._solve_grid(HP, psychro.P_STANDARD))
    assert np.array_equal(pm.performance_map(HP, use_cache=False).values, built.values)
    with pytest.raises(ConfigError, match="HeatPumpParams or CycleParams"):
        pm.performance_map({"ua_cond": 1600.0})


def test_the_map_is_cached_by_the_cycle_parameters_only(small_grid):
    folder, solves = small_grid
    first = pm.performance_map(HP)
    assert len(solves) == 1
    # Fans, controls, smallest command, ramp, time constants, anti-short-cycle delay: the same
    # map, from memory and, with memory cleared, from disk.
    other = HP.replace(
        power_fan_in=0.0,
        power_fan_out=120.0,
        power_controls=3.0,
        command_min=0.3,
        speed_ramp=0.5,
        tau_evap=30.0,
        tau_cond=45.0,
        min_off_time=60.0,
    )
    assert pm.performance_map(other) is first
    pm._MEMORY.clear()
    again = pm.performance_map(other)
    assert len(solves) == 1 and np.array_equal(again.values, first.values)
    # A cycle field solves a new map, kept beside the first.
    changed = pm.performance_map(HP.replace(ua_cond=1500.0))
    assert len(solves) == 2 and changed.params.ua_cond == 1500.0
    assert not np.array_equal(changed.values, first.values)
    assert len(list(folder.glob("map-*.npy"))) == 2


def test_the_cache_key_changes_with_every_cycle_field_and_no_other():
    base = pm._cache_key(HP.cycle, psychro.P_STANDARD)
    for field in dataclasses.fields(HeatPumpParams):
        value = getattr(HP, field.name)
        if isinstance(value, bool):
            new = not value
        elif isinstance(value, str):
            new = "R32"
        else:
            new = value * 1.01
        changed = HP.replace(**{field.name: new})
        key = pm._cache_key(changed.cycle, psychro.P_STANDARD)
        assert (key != base) == (field.name in CYCLE_FIELDS), field.name


def test_the_cache_key_carries_its_format_version(monkeypatch):
    # Files written under another key format (version 1 hashed every HeatPumpParams field)
    # have other names: they are never read as this version's.
    key = pm._cache_key(HP.cycle, psychro.P_STANDARD)
    monkeypatch.setattr(pm, "_SCHEMA", pm._SCHEMA - 1)
    assert pm._cache_key(HP.cycle, psychro.P_STANDARD) != key
