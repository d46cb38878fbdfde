"""
The plant's reference time loop: pure-Python floats throughout, no numpy in the loop.

:class:`~hvaclab.plant.plant.Plant` runs it when ``fast`` is False (or numba is missing); the
compiled loop (:mod:`hvaclab.plant.kernel`) does the same arithmetic in the same order.
The reference derives its constants from the unit, the house and the discretised network
itself rather than from the kernel's packed parameter vector (:mod:`hvaclab.plant.packing`),
so that ``tests/plant/test_kernel.py``, comparing the two loops, checks the packing too.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from hvaclab.plant.heat_pump import HeatPumpParams
from hvaclab.plant.house import HouseNetwork, HouseParams
from hvaclab.plant.kernel import (
    DEFICIT_RATED,
    EVAP_FLOW_EXPONENT,
    EVAP_STILL_AIR,
    FROSTING_RATE_MIN,
    TEMP_DEFROST_COIL,
    saturation_deficit,
)
from hvaclab.psychro import H_FG_COIL, L_FUSION
from hvaclab.units import SECONDS_PER_HOUR


def run_steps(
    k0: int,
    commands: Sequence[float],
    targets: Sequence[float],
    modes: Sequence[float],
    state: list,
    *,
    heat_pump: HeatPumpParams,
    house: HouseParams,
    network: HouseNetwork,
    dt: float,
    ad: np.ndarray,
    bd: np.ndarray,
    steps: Sequence[Sequence[float]],
    interp: Callable,
    interp_heat: Callable | None,
    interp_frosted: Callable | None,
    log: np.ndarray,
) -> int:
    """
    Simulate one plant step per command from step ``k0``, updating ``state`` in place.

    Parameters
    ----------
    k0 : int
        Index of the first step. [-]
    commands : sequence of float
        Compressor command of each step, as logged. [-]
    targets : sequence of float
        The commands' target speeds (:func:`~hvaclab.plant.heat_pump.command_to_speed`). [rps]
    modes : sequence of float
        The mode asked for at each step: 0 cooling, 1 heating. [-]
    state : list
        ``[temp_in [°C], temp_mass [°C], hum_ratio_in [kg/kg], speed [rps], the four coil lags
        (sensible [W], latent [W], condensate [kg/s], rejection [W]), last stop [s], starts,
        mode, frost [kg], defrost energy left [J], defrost energy and frost at its start [J,
        kg], defrost time [s], defrosts, the capacity share of the migrated refrigerant [-], the
        water on the indoor coil [kg]]``, replaced by the state after the last step.
    heat_pump : HeatPumpParams
        The unit (speeds, fan and its delay, ramp, anti-short-cycle delay, coil time constants,
        refrigerant migration, the indoor coil's water, frost and defrost).
    house : HouseParams
        The house (moisture capacity and gains).
    network : HouseNetwork
        Its RC network (air mass, ventilation flow).
    dt : float
        Plant step. [s]
    ad, bd : ndarray
        The network's zero-order-hold state and input matrices at ``dt``
        (:meth:`~hvaclab.plant.house.HouseNetwork.discretise`).
    steps : sequence of five sequences of float
        Per step: the forced parts of the air and mass updates [°C], the outdoor temperature
        [°C], humidity ratio [kg/kg] and relative humidity over liquid water [-].
    interp : callable
        The cooling map's loop interpolator
        (:meth:`~hvaclab.plant.performance_map.PerformanceMap.loop_interpolator`).
    interp_heat, interp_frosted : callable or None
        The heating maps' (clean and frosted outdoor coil) loop interpolators; None for a run
        that never heats.
    log : ndarray
        The plant's log, rows in :data:`~hvaclab.plant.packing.LOG_NAMES` order; one column
        written per step.

    Returns
    -------
    int
        Index of the next step. [-]
    """
    hp = heat_pump
    speed_min = hp.speed_min
    # Indoor fan heat to the room air while running: its power, cubic in the air flow,
    # which is linear in speed from its minimum fraction (heat_pump.fan_power).
    fan_in_nominal, flow_min = hp.power_fan_in, hp.airflow_min_fraction
    flow_slope = (1.0 - flow_min) / (hp.speed_max - speed_min)
    ramp = hp.speed_ramp * dt
    min_off = hp.min_off_time
    tau_e, tau_c = hp.tau_evap, hp.tau_cond
    a_e, a_c = math.exp(-dt / tau_e), math.exp(-dt / tau_c)
    r_e, r_c = tau_e / dt, tau_c / dt
    (ad00, ad01), (ad10, ad11) = ad.tolist()
    bd_air_a, bd_air_m = float(bd[0, 2]), float(bd[1, 2])
    net = network
    # Moisture: M dw/dt = m_ve (w_out - w) + G - m_cond, exact for w over a step.
    moisture_mass = net.air_mass * house.moisture_capacity
    a_w = math.exp(-dt * net.flow_ve / moisture_mass)
    gain_w = house.moisture_gains / SECONDS_PER_HOUR
    flow_ve = net.flow_ve
    frost_max = hp.frost_mass_defrost
    # Refrigerant migration: toward migration_loss while stopped, pumped back while running.
    mig_max = hp.migration_loss
    a_mig, a_pump = math.exp(-dt / hp.tau_migration), math.exp(-dt / hp.tau_pumpback)
    fan_delay = hp.fan_off_delay
    # Water on the indoor coil: evaporation from a full coil at nominal flow (Henderson's
    # linear decay empties it in coil_dry_time), at the fan delay's minimum flow.
    water_max = hp.coil_water_max
    evap_rate = 2.0 * water_max / hp.coil_dry_time
    evap_delay = flow_min**EVAP_FLOW_EXPONENT
    forced_a, forced_m, temp_out, hum_out, rel_hum_out = steps
    (log_u, log_n, log_ta, log_tm, log_w, log_qs, log_ql, log_mc, log_qc, log_pc, log_fan) = log[
        :11
    ]
    log_mode, log_frost, log_defrost, log_deposit, log_melt, log_power_defrost = log[11:17]
    log_fan_in, log_mig, log_water, log_evap, log_drain = log[17:]
    (ta, tm, w, speed, qs, ql, mc, qc, last_stop, starts) = state[:10]
    mode, frost, d_left, d_need, d_frost, d_time, defrosts, mig, water = state[10:]
    k = k0
    for u, target, want in zip(commands, targets, modes, strict=True):
        t = k * dt
        o = temp_out[k]
        switching = want != mode
        defrosting = d_need > 0.0
        if mode == 1.0 and not hp.temp_out_heat_min <= o <= hp.temp_out_heat_max:
            target = 0.0  # outside the unit's operating limits in heating
        if speed > 0.0:
            if (target == 0.0 and not defrosting) or switching:
                # Stop: pressure equalisation spends the indoor coil's stored cold (heat, in
                # heating) against the outdoor coil's stored heat (cold).
                speed = 0.0
                last_stop = t
                stored_in = tau_e * (qs + ql)
                stored_out = tau_c * qc
                if stored_in * stored_out > 0.0:
                    spent = min(abs(stored_in), abs(stored_out))
                    keep = 1.0 - spent / abs(stored_in)
                    qs, ql, mc = qs * keep, ql * keep, mc * keep
                    qc -= spent / tau_c if stored_out > 0.0 else -spent / tau_c
                if defrosting:  # abandoned with the compressor: the frost left stays
                    d_left = d_need = d_time = 0.0
                    defrosting = False
            else:
                goal = hp.defrost_speed if defrosting else target
                step = goal - speed
                speed += ramp if step > ramp else (-ramp if step < -ramp else step)
        elif target > 0.0 and t - last_stop >= min_off and not switching:
            speed = speed_min
            starts += 1
        if switching and speed == 0.0:
            mode = want  # the four-way valve moves with the compressor stopped
        deposit = 0.0
        if speed > 0.0:
            if mode == 0.0:
                ss_s, ss_l, ss_m, pc, fan = interp(speed, ta, o, w)
            elif defrosting:
                # Reverse-cycle defrost: the cooling cycle, its condenser the frosted coil at
                # the melting point; the outdoor fan stands still.
                ss_s, ss_l, ss_m, pc, _ = interp(speed, ta, TEMP_DEFROST_COIL, w)
                fan = 0.0
            else:
                assert interp_heat is not None and interp_frosted is not None
                x = rel_hum_out[k]
                c0, c1, c2, c3, c4 = interp_heat(speed, ta, o, x)
                f0, f1, f2, f3, f4 = interp_frosted(speed, ta, o, x)
                phi = min(frost / frost_max, 1.0)  # the coil's blockage, 1 at a defrost
                ss_s = c0 + (f0 - c0) * phi
                ss_l = c1 + (f1 - c1) * phi
                deposit = c2 + (f2 - c2) * phi
                pc = c3 + (f3 - c3) * phi
                fan = c4 + (f4 - c4) * phi
                ss_m = 0.0  # the indoor coil is the condenser: dry
            # The charge migrated off-cycle and not yet pumped back takes its share of the
            # refrigerating effect; the compressor's power is as in steady operation.
            live = 1.0 - mig
            ss_s *= live
            ss_l *= live
            ss_m *= live
            deposit *= live
            ss_c = ss_s + ss_l + pc
        else:
            ss_s = ss_l = ss_m = ss_c = pc = fan = 0.0
        # First-order lags, exact for a held input; the step averages close the energy.
        ns = ss_s + (qs - ss_s) * a_e
        nl = ss_l + (ql - ss_l) * a_e
        nm = ss_m + (mc - ss_m) * a_e
        nc = ss_c + (qc - ss_c) * a_c
        mean_s = ss_s - r_e * (ns - qs)
        mean_l = ss_l - r_e * (nl - ql)
        mean_m = ss_m - r_e * (nm - mc)
        mean_c = ss_c - r_c * (nc - qc)
        qs, ql, mc, qc = ns, nl, nm, nc
        # Frost: grows while heating; a defrost's heat (what the reversed cycle rejects to the
        # outdoor coil, less the coil's exchange with the still outdoor air) warms the coil and
        # melts it in proportion; out of a defrost it melts in air above 0 °C.
        frost_start = frost
        melt = 0.0
        power_defrost = 0.0
        if defrosting:
            power_defrost = mean_c
            d_left -= (mean_c - hp.ua_frost_melt * (TEMP_DEFROST_COIL - o)) * dt
            d_time += dt
            remaining = min(d_frost * max(d_left, 0.0) / d_need, frost)
            melt = (frost - remaining) / dt
            frost = remaining
            if d_left <= 0.0 or d_time >= hp.defrost_time_max:
                d_left = d_need = d_time = 0.0
        else:
            frost += deposit * dt
            if frost > 0.0 and o > 0.0 and deposit < FROSTING_RATE_MIN:
                melt = min(frost, hp.ua_frost_melt * o * dt / L_FUSION) / dt
                frost -= melt * dt
            if mode == 1.0 and speed > 0.0 and frost >= frost_max:
                # Demand defrost, from the next step.
                warm = hp.coil_heat_capacity_out * max(hp.defrost_end_temp - o, 0.0)
                d_need = frost * L_FUSION + warm
                d_left = d_need
                d_frost = frost
                d_time = 0.0
                defrosts += 1
        # The indoor fan runs with the compressor, then on for the fan delay at minimum flow.
        if speed > 0.0:
            flow = flow_min + flow_slope * min(max(speed - speed_min, 0.0), 1.0 / flow_slope)
        elif t - last_stop < fan_delay:
            flow = flow_min
        else:
            flow = 0.0
        fan_heat = fan_in_nominal * flow * flow * flow
        # Water on the indoor coil (Henderson): condensate first fills the coil, then drains;
        # while the coil does not cool, the water evaporates into the room air, the faster the
        # fan and the drier the air, at a rate that falls as the square root of what is left:
        # linear in time from a full coil, exact over the step since sqrt(water) falls linearly.
        water_start = water
        evap = 0.0
        if water > 0.0 and water_max > 0.0 and (speed == 0.0 or (mode == 1.0 and not defrosting)):
            if speed > 0.0:
                reach = flow**EVAP_FLOW_EXPONENT
            elif flow > 0.0:
                reach = evap_delay
            else:
                reach = EVAP_STILL_AIR
            rate = evap_rate * reach * max(saturation_deficit(ta, w), 0.0) / DEFICIT_RATED
            root = math.sqrt(water / water_max) - 0.5 * rate * dt / water_max
            remaining = water_max * root * root if root > 0.0 else 0.0
            evap = (water - remaining) / dt
            water = remaining
        water += mean_m * dt
        drain = 0.0
        if water > water_max:
            drain = (water - water_max) / dt
            water = water_max
        # Evaporating, the water takes its latent heat from the air it humidifies: sensible
        # cooling, latent heating, the coil's total unchanged.
        evap_heat = evap * H_FG_COIL
        log_u[k] = u
        log_n[k] = speed
        log_ta[k] = ta
        log_tm[k] = tm
        log_w[k] = w
        log_qs[k] = mean_s + evap_heat
        log_ql[k] = mean_l - evap_heat
        log_mc[k] = mean_m
        log_qc[k] = mean_c
        log_pc[k] = pc
        log_fan[k] = fan
        log_mode[k] = mode
        log_frost[k] = frost_start
        log_defrost[k] = 1.0 if defrosting else 0.0
        log_deposit[k] = deposit
        log_melt[k] = melt
        log_power_defrost[k] = power_defrost
        log_fan_in[k] = fan_heat
        log_mig[k] = mig
        log_water[k] = water_start
        log_evap[k] = evap
        log_drain[k] = drain
        if speed > 0.0:
            mig *= a_pump
        else:
            mig = mig_max + (mig - mig_max) * a_mig
        # House (exact ZOH) and moisture.
        net_cooling = mean_s + evap_heat - fan_heat  # the sensible cooling the room air receives
        ta, tm = (
            ad00 * ta + ad01 * tm + forced_a[k] - bd_air_a * net_cooling,
            ad10 * ta + ad11 * tm + forced_m[k] - bd_air_m * net_cooling,
        )
        w_eq = hum_out[k] + (gain_w - mean_m + evap) / flow_ve
        w = w_eq + (w - w_eq) * a_w
        k += 1
    state[:] = [ta, tm, w, speed, qs, ql, mc, qc, last_stop, starts]
    state += [mode, frost, d_left, d_need, d_frost, d_time, defrosts, mig, water]
    return k
