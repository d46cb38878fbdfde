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
from hvaclab.units import SECONDS_PER_HOUR


def run_steps(
    k0: int,
    commands: Sequence[float],
    targets: Sequence[float],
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
    state : list
        ``[temp_in [°C], temp_mass [°C], hum_ratio_in [kg/kg], speed [rps], the four coil lags
        (sensible [W], latent [W], condensate [kg/s], rejection [W]), last stop [s], starts]``,
        replaced by the state after the last step.
    heat_pump : HeatPumpParams
        The unit (speeds, fan, ramp, anti-short-cycle delay, coil time constants).
    house : HouseParams
        The house (moisture capacity and gains).
    network : HouseNetwork
        Its RC network (air mass, ventilation flow).
    dt : float
        Plant step. [s]
    ad, bd : ndarray
        The network's zero-order-hold state and input matrices at ``dt``
        (:meth:`~hvaclab.plant.house.HouseNetwork.discretise`).
    steps : sequence of four sequences of float
        Per step: the forced parts of the air and mass updates [°C], the outdoor temperature
        [°C] and humidity ratio [kg/kg].
    interp : callable
        The performance map's loop interpolator
        (:meth:`~hvaclab.plant.performance_map.PerformanceMap.loop_interpolator`).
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
    forced_a, forced_m, temp_out, hum_out = steps
    log_u, log_n, log_ta, log_tm, log_w, log_qs, log_ql, log_mc, log_qc, log_pc, log_fan = log
    ta, tm, w, speed, qs, ql, mc, qc, last_stop, starts = state
    k = k0
    for u, target in zip(commands, targets, strict=True):
        t = k * dt
        if speed > 0.0:
            if target == 0.0:
                # Stop: pressure equalisation spends the evaporator's stored cold against
                # the condenser's stored heat.
                speed = 0.0
                last_stop = t
                stored_cold = tau_e * (qs + ql)
                stored_heat = tau_c * qc
                if stored_cold > 0.0:
                    spent = min(stored_cold, stored_heat)
                    keep = 1.0 - spent / stored_cold
                    qs, ql, mc = qs * keep, ql * keep, mc * keep
                    qc -= spent / tau_c
            else:
                step = target - speed
                speed += ramp if step > ramp else (-ramp if step < -ramp else step)
        elif target > 0.0 and t - last_stop >= min_off:
            speed = speed_min
            starts += 1
        o = temp_out[k]
        if speed > 0.0:
            ss_s, ss_l, ss_m, pc, fan = interp(speed, ta, o, w)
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
        log_u[k] = u
        log_n[k] = speed
        log_ta[k] = ta
        log_tm[k] = tm
        log_w[k] = w
        log_qs[k] = mean_s
        log_ql[k] = mean_l
        log_mc[k] = mean_m
        log_qc[k] = mean_c
        log_pc[k] = pc
        log_fan[k] = fan
        # House (exact ZOH) and moisture.
        if speed > 0.0:
            flow = flow_min + flow_slope * min(max(speed - speed_min, 0.0), 1.0 / flow_slope)
            fan_heat = fan_in_nominal * flow * flow * flow
        else:
            fan_heat = 0.0
        net_cooling = mean_s - fan_heat  # the sensible cooling the room air receives
        ta, tm = (
            ad00 * ta + ad01 * tm + forced_a[k] - bd_air_a * net_cooling,
            ad10 * ta + ad11 * tm + forced_m[k] - bd_air_m * net_cooling,
        )
        w_eq = hum_out[k] + (gain_w - mean_m) / flow_ve
        w = w_eq + (w - w_eq) * a_w
        k += 1
    state[:] = [ta, tm, w, speed, qs, ql, mc, qc, last_stop, starts]
    return k
