"""
The plant's time loop compiled with numba.

The same arithmetic as :func:`hvaclab.plant.reference.run_steps`, in the same order, on numpy
arrays.

The pure-Python loop stays the reference (``Plant(fast=False)``); ``tests/plant/test_kernel.py``
checks that both give the same trajectory to 1e-9 for constant, stepped and cycling commands.
Compilation happens once per machine: numba caches the machine code on disk (next to this
module, or in its user-wide cache when the package folder is read-only), so later processes
only load it. Without numba installed, :data:`AVAILABLE` is False and the plant uses the
reference loop.

State and parameter vectors are flat ``float64`` arrays; their layouts are the ``STATE_*`` and
``PAR_*`` indices below, filled by :mod:`hvaclab.plant.packing`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from hvaclab._compat import NUMBA_AVAILABLE, njit
from hvaclab.psychro import H_FG_COIL, L_FUSION, MOLAR_MASS_RATIO, P_STANDARD

#: Whether numba compiles the kernels (else they run as pure Python).
AVAILABLE = NUMBA_AVAILABLE

#: Indices of the state vector: air, mass, humidity, speed, the four lags, last stop, starts,
#: then the mode (0 cooling, 1 heating), the frost on the outdoor coil [kg], a defrost's
#: energy still to deliver [J], its energy and frost at its start [J, kg], its time so far [s],
#: the defrosts so far, the share of the capacity the migrated refrigerant takes [-] and the
#: water held on the indoor coil [kg].
(
    STATE_TA,
    STATE_TM,
    STATE_W,
    STATE_SPEED,
    STATE_QS,
    STATE_QL,
    STATE_MC,
    STATE_QC,
    STATE_LAST_STOP,
    STATE_STARTS,
    STATE_MODE,
    STATE_FROST,
    STATE_DEFROST_LEFT,
    STATE_DEFROST_NEED,
    STATE_DEFROST_FROST,
    STATE_DEFROST_TIME,
    STATE_DEFROSTS,
    STATE_MIGRATED,
    STATE_WATER,
) = range(19)
N_STATE = 19

#: Indices of the parameter vector.
(
    PAR_DT,
    PAR_SPEED_MIN,
    PAR_FAN_IN,
    PAR_FLOW_MIN,
    PAR_FLOW_SLOPE,
    PAR_RAMP,
    PAR_MIN_OFF,
    PAR_TAU_E,
    PAR_TAU_C,
    PAR_A_E,
    PAR_A_C,
    PAR_R_E,
    PAR_R_C,
    PAR_AD00,
    PAR_AD01,
    PAR_AD10,
    PAR_AD11,
    PAR_BD_AIR_A,
    PAR_BD_AIR_M,
    PAR_A_W,
    PAR_GAIN_W,
    PAR_FLOW_VE,
    PAR_FROST_MAX,
    PAR_DEFROST_SPEED,
    PAR_DEFROST_TIME_MAX,
    PAR_DEFROST_END_TEMP,
    PAR_COIL_CAPACITY,
    PAR_UA_MELT,
    PAR_HEAT_TEMP_MIN,
    PAR_HEAT_TEMP_MAX,
    PAR_MIGRATION_MAX,
    PAR_A_MIGRATION,
    PAR_A_PUMPBACK,
    PAR_FAN_DELAY,
    PAR_WATER_MAX,
    PAR_EVAP_RATE,
    PAR_EVAP_DELAY,
) = range(37)
N_PAR = 37

#: Deposition below which the outdoor coil counts as not frosting, so that frost on it melts in
#: air above 0 °C. [kg/s]
FROSTING_RATE_MIN = 1e-6
#: The outdoor coil's temperature during a defrost (the frost melting) where the cooling map is
#: read for the reversed cycle. [°C]
TEMP_DEFROST_COIL = 0.0
#: Evaporation from the wet indoor coil with its fan still, over the rate at nominal flow: mass
#: transfer follows the heat transfer coefficient (Chilton-Colburn), 2-5 W/(m2 K) in natural
#: convection against 40-60 on fins in a 2 m/s air stream. [-]
EVAP_STILL_AIR = 0.05
#: Exponent of the evaporation rate on the indoor air flow (as the coil's conductance). [-]
EVAP_FLOW_EXPONENT = 0.8


def saturation_deficit(temp: float, hum_ratio: float) -> float:
    """
    How far air is from saturation: the humidity ratio it could still take up [kg/kg].

    Magnus's saturation pressure over water (Alduchov and Eskridge 1996) at standard pressure;
    the driving potential of the wet coil's evaporation, used only as a ratio to its value at
    the rating point (:data:`DEFICIT_RATED`), which leaves out the pressure's effect. The
    reference loop calls it as it is, the compiled loop compiled (:data:`_deficit`).

    Parameters
    ----------
    temp : float
        Air temperature. [°C]
    hum_ratio : float
        Its humidity ratio. [kg/kg]
    """
    p_sat = 610.94 * math.exp(17.625 * temp / (temp + 243.04))
    return MOLAR_MASS_RATIO * p_sat / (P_STANDARD - p_sat) - hum_ratio


_deficit = njit(cache=True, nogil=True)(saturation_deficit)

#: The saturation deficit at the rating point where ``coil_dry_time`` holds: 26.7 °C dry bulb and
#: 19.4 °C wet bulb (11.1 g/kg; AHRI 210/240 A, EnergyPlus's Henderson model). [kg/kg]
DEFICIT_RATED = saturation_deficit(26.7, 0.01109)


@njit(cache=True, nogil=True)
def _interp(speed, temp_in, temp_out, hum_in, lower, step, shape, table):  # pragma: no cover
    """Quadrilinear interpolation, clamped: the loop interpolator's sums in its order."""
    n0, n1, n2, n3 = shape[0], shape[1], shape[2], shape[3]
    s0, s1, s2 = n1 * n2 * n3, n2 * n3, n3
    f0 = min(max((speed - lower[0]) / step[0], 0.0), n0 - 1.0)
    f1 = min(max((temp_in - lower[1]) / step[1], 0.0), n1 - 1.0)
    f2 = min(max((temp_out - lower[2]) / step[2], 0.0), n2 - 1.0)
    f3 = min(max((hum_in - lower[3]) / step[3], 0.0), n3 - 1.0)
    i0 = min(int(f0), n0 - 2)
    i1 = min(int(f1), n1 - 2)
    i2 = min(int(f2), n2 - 2)
    i3 = min(int(f3), n3 - 2)
    f0 -= i0
    f1 -= i1
    f2 -= i2
    f3 -= i3
    base = i0 * s0 + i1 * s1 + i2 * s2 + i3
    g3 = 1.0 - f3
    a = b = c = d = e = 0.0
    for j0 in range(2):
        off0 = s0 if j0 else 0
        w0 = f0 if j0 else 1.0 - f0
        for j1 in range(2):
            off1 = s1 if j1 else 0
            w1 = f1 if j1 else 1.0 - f1
            w01 = w0 * w1
            for j2 in range(2):
                off2 = s2 if j2 else 0
                w2 = f2 if j2 else 1.0 - f2
                k = base + off0 + off1 + off2
                wp = w01 * w2 * g3
                wq = w01 * w2 * f3
                a += wp * table[k, 0] + wq * table[k + 1, 0]
                b += wp * table[k, 1] + wq * table[k + 1, 1]
                c += wp * table[k, 2] + wq * table[k + 1, 2]
                d += wp * table[k, 3] + wq * table[k + 1, 3]
                e += wp * table[k, 4] + wq * table[k + 1, 4]
    return a, b, c, d, e


@njit(cache=True, nogil=True)
def _run_steps(
    k0,
    n,
    commands,
    targets,
    modes,
    state,
    par,
    forced_a,
    forced_m,
    temp_out,
    hum_out,
    rel_hum_out,
    lower,
    step,
    shape,
    table,
    heat_lower,
    heat_step,
    heat_shape,
    heat_table,
    frosted_table,
    log,
):  # pragma: no cover - compiled; tested against the reference loop
    """
    Simulate ``n`` plant steps from step ``k0``; returns the next step index.

    It updates ``state`` in place and writes one column of ``log`` (rows in ``Plant``'s log order)
    per step; ``commands``, ``targets`` and ``modes`` (0 cooling, 1 heating) hold one value per
    step, or one value held over all ``n``. The heating tables may be empty for a run that never
    heats.
    """
    dt = par[PAR_DT]
    speed_min = par[PAR_SPEED_MIN]
    fan_in_nominal = par[PAR_FAN_IN]
    flow_min = par[PAR_FLOW_MIN]
    flow_slope = par[PAR_FLOW_SLOPE]
    ramp = par[PAR_RAMP]
    min_off = par[PAR_MIN_OFF]
    tau_e = par[PAR_TAU_E]
    tau_c = par[PAR_TAU_C]
    a_e = par[PAR_A_E]
    a_c = par[PAR_A_C]
    r_e = par[PAR_R_E]
    r_c = par[PAR_R_C]
    ad00 = par[PAR_AD00]
    ad01 = par[PAR_AD01]
    ad10 = par[PAR_AD10]
    ad11 = par[PAR_AD11]
    bd_air_a = par[PAR_BD_AIR_A]
    bd_air_m = par[PAR_BD_AIR_M]
    a_w = par[PAR_A_W]
    gain_w = par[PAR_GAIN_W]
    flow_ve = par[PAR_FLOW_VE]
    frost_max = par[PAR_FROST_MAX]
    defrost_speed = par[PAR_DEFROST_SPEED]
    defrost_time_max = par[PAR_DEFROST_TIME_MAX]
    defrost_end_temp = par[PAR_DEFROST_END_TEMP]
    coil_capacity = par[PAR_COIL_CAPACITY]
    ua_melt = par[PAR_UA_MELT]
    heat_temp_min = par[PAR_HEAT_TEMP_MIN]
    heat_temp_max = par[PAR_HEAT_TEMP_MAX]
    mig_max = par[PAR_MIGRATION_MAX]
    a_mig = par[PAR_A_MIGRATION]
    a_pump = par[PAR_A_PUMPBACK]
    fan_delay = par[PAR_FAN_DELAY]
    water_max = par[PAR_WATER_MAX]
    evap_rate = par[PAR_EVAP_RATE]
    evap_delay = par[PAR_EVAP_DELAY]
    ta = state[STATE_TA]
    tm = state[STATE_TM]
    w = state[STATE_W]
    speed = state[STATE_SPEED]
    qs = state[STATE_QS]
    ql = state[STATE_QL]
    mc = state[STATE_MC]
    qc = state[STATE_QC]
    last_stop = state[STATE_LAST_STOP]
    starts = state[STATE_STARTS]
    mode = state[STATE_MODE]
    frost = state[STATE_FROST]
    d_left = state[STATE_DEFROST_LEFT]
    d_need = state[STATE_DEFROST_NEED]
    d_frost = state[STATE_DEFROST_FROST]
    d_time = state[STATE_DEFROST_TIME]
    defrosts = state[STATE_DEFROSTS]
    mig = state[STATE_MIGRATED]
    water = state[STATE_WATER]
    k = k0
    held = commands.shape[0] == 1
    for i in range(n):
        j = 0 if held else i
        u = commands[j]
        target = targets[j]
        switching = modes[j] != mode
        t = k * dt
        o = temp_out[k]
        defrosting = d_need > 0.0
        if mode == 1.0 and not heat_temp_min <= o <= heat_temp_max:
            target = 0.0  # outside the operating limits in heating
        if speed > 0.0:
            if (target == 0.0 and not defrosting) or switching:
                speed = 0.0
                last_stop = t
                # Pressure equalisation: the indoor coil's stored cold (heat, in heating) is
                # spent against the outdoor coil's stored heat (cold).
                stored_in = tau_e * (qs + ql)
                stored_out = tau_c * qc
                if stored_in * stored_out > 0.0:
                    spent = min(abs(stored_in), abs(stored_out))
                    keep = 1.0 - spent / abs(stored_in)
                    qs, ql, mc = qs * keep, ql * keep, mc * keep
                    qc -= spent / tau_c if stored_out > 0.0 else -spent / tau_c
                if defrosting:  # abandoned: the frost left stays
                    d_left = d_need = d_time = 0.0
                    defrosting = False
            else:
                goal = defrost_speed if defrosting else target
                delta = goal - speed
                speed += ramp if delta > ramp else (-ramp if delta < -ramp else delta)
        elif target > 0.0 and t - last_stop >= min_off and not switching:
            speed = speed_min
            starts += 1.0
        if switching and speed == 0.0:
            mode = modes[j]  # the four-way valve moves while the compressor is stopped
        deposit = 0.0
        if speed > 0.0:
            if mode == 0.0:
                ss_s, ss_l, ss_m, pc, fan = _interp(speed, ta, o, w, lower, step, shape, table)
            elif defrosting:  # reversed: the cooling cycle, the outdoor coil melting frost
                ss_s, ss_l, ss_m, pc, fan = _interp(
                    speed, ta, TEMP_DEFROST_COIL, w, lower, step, shape, table
                )
                fan = 0.0  # the outdoor fan stands still
            else:
                x = rel_hum_out[k]
                c0, c1, c2, c3, c4 = _interp(
                    speed, ta, o, x, heat_lower, heat_step, heat_shape, heat_table
                )
                f0, f1, f2, f3, f4 = _interp(
                    speed, ta, o, x, heat_lower, heat_step, heat_shape, frosted_table
                )
                phi = min(frost / frost_max, 1.0)
                ss_s = c0 + (f0 - c0) * phi
                ss_l = c1 + (f1 - c1) * phi
                deposit = c2 + (f2 - c2) * phi
                pc = c3 + (f3 - c3) * phi
                fan = c4 + (f4 - c4) * phi
                ss_m = 0.0  # the indoor coil is dry
            live = 1.0 - mig  # the migrated charge's share of the capacity is missing
            ss_s *= live
            ss_l *= live
            ss_m *= live
            deposit *= live
            ss_c = ss_s + ss_l + pc
        else:
            ss_s = ss_l = ss_m = ss_c = pc = fan = 0.0
        ns = ss_s + (qs - ss_s) * a_e
        nl = ss_l + (ql - ss_l) * a_e
        nm = ss_m + (mc - ss_m) * a_e
        nc = ss_c + (qc - ss_c) * a_c
        mean_s = ss_s - r_e * (ns - qs)
        mean_l = ss_l - r_e * (nl - ql)
        mean_m = ss_m - r_e * (nm - mc)
        mean_c = ss_c - r_c * (nc - qc)
        qs, ql, mc, qc = ns, nl, nm, nc
        # Frost on the outdoor coil: it grows while heating, melts in a defrost or in air
        # above 0 °C; a defrost starts (at the next step) once it reaches frost_max.
        frost_start = frost
        melt = 0.0
        power_defrost = 0.0
        if defrosting:
            power_defrost = mean_c
            d_left -= (mean_c - ua_melt * (TEMP_DEFROST_COIL - o)) * dt
            d_time += dt
            remaining = min(d_frost * max(d_left, 0.0) / d_need, frost)
            melt = (frost - remaining) / dt
            frost = remaining
            if d_left <= 0.0 or d_time >= defrost_time_max:
                d_left = d_need = d_time = 0.0
        else:
            frost += deposit * dt
            if frost > 0.0 and o > 0.0 and deposit < FROSTING_RATE_MIN:
                melt = min(frost, ua_melt * o * dt / L_FUSION) / dt
                frost -= melt * dt
            if mode == 1.0 and speed > 0.0 and frost >= frost_max:
                d_need = frost * L_FUSION + coil_capacity * max(defrost_end_temp - o, 0.0)
                d_left = d_need
                d_frost = frost
                d_time = 0.0
                defrosts += 1.0
        # The indoor fan: with the compressor, then on for the fan delay at minimum flow.
        if speed > 0.0:
            flow = flow_min + flow_slope * min(max(speed - speed_min, 0.0), 1.0 / flow_slope)
        elif t - last_stop < fan_delay:
            flow = flow_min
        else:
            flow = 0.0
        fan_heat = fan_in_nominal * flow * flow * flow
        # Water on the indoor coil: condensate fills it, then drains; while the coil is not
        # cooling, it evaporates into the room air at Henderson's rate, linear in time from a
        # full coil (exact over the step: sqrt(water) falls linearly).
        water_start = water
        evap = 0.0
        if water > 0.0 and water_max > 0.0 and (speed == 0.0 or (mode == 1.0 and not defrosting)):
            if speed > 0.0:
                reach = flow**EVAP_FLOW_EXPONENT
            elif flow > 0.0:
                reach = evap_delay
            else:
                reach = EVAP_STILL_AIR
            rate = evap_rate * reach * max(_deficit(ta, w), 0.0) / DEFICIT_RATED
            root = math.sqrt(water / water_max) - 0.5 * rate * dt / water_max
            remaining = water_max * root * root if root > 0.0 else 0.0
            evap = (water - remaining) / dt
            water = remaining
        water += mean_m * dt
        drain = 0.0
        if water > water_max:
            drain = (water - water_max) / dt
            water = water_max
        evap_heat = evap * H_FG_COIL  # the evaporating water cools the air it humidifies
        log[0, k] = u
        log[1, k] = speed
        log[2, k] = ta
        log[3, k] = tm
        log[4, k] = w
        log[5, k] = mean_s + evap_heat
        log[6, k] = mean_l - evap_heat
        log[7, k] = mean_m
        log[8, k] = mean_c
        log[9, k] = pc
        log[10, k] = fan
        log[11, k] = mode
        log[12, k] = frost_start
        log[13, k] = 1.0 if defrosting else 0.0
        log[14, k] = deposit
        log[15, k] = melt
        log[16, k] = power_defrost
        log[17, k] = fan_heat
        log[18, k] = mig
        log[19, k] = water_start
        log[20, k] = evap
        log[21, k] = drain
        # Migration: off, the charge moves to the coldest part; running, it is pumped back.
        if speed > 0.0:
            mig *= a_pump
        else:
            mig = mig_max + (mig - mig_max) * a_mig
        net_cooling = mean_s + evap_heat - fan_heat
        ta, tm = (
            ad00 * ta + ad01 * tm + forced_a[k] - bd_air_a * net_cooling,
            ad10 * ta + ad11 * tm + forced_m[k] - bd_air_m * net_cooling,
        )
        w_eq = hum_out[k] + (gain_w - mean_m + evap) / flow_ve
        w = w_eq + (w - w_eq) * a_w
        k += 1
    state[STATE_TA] = ta
    state[STATE_TM] = tm
    state[STATE_W] = w
    state[STATE_SPEED] = speed
    state[STATE_QS] = qs
    state[STATE_QL] = ql
    state[STATE_MC] = mc
    state[STATE_QC] = qc
    state[STATE_LAST_STOP] = last_stop
    state[STATE_STARTS] = starts
    state[STATE_MODE] = mode
    state[STATE_FROST] = frost
    state[STATE_DEFROST_LEFT] = d_left
    state[STATE_DEFROST_NEED] = d_need
    state[STATE_DEFROST_FROST] = d_frost
    state[STATE_DEFROST_TIME] = d_time
    state[STATE_DEFROSTS] = defrosts
    state[STATE_MIGRATED] = mig
    state[STATE_WATER] = water
    return k


@njit(cache=True, nogil=True)
def _interpolate_points(  # pragma: no cover - compiled; tested against the numpy version
    speed, temp_in, temp_out, hum_in, lower, step, shape, table
):
    """Quadrilinear interpolation of the two columns of ``table`` at many points (clamped).

    As :meth:`~hvaclab.plant.performance_map.PerformanceMap.interpolate` does.
    """
    n = speed.shape[0]
    out = np.empty((n, 2))
    n0, n1, n2, n3 = shape[0], shape[1], shape[2], shape[3]
    s0, s1, s2 = n1 * n2 * n3, n2 * n3, n3
    for i in range(n):
        f0 = min(max((speed[i] - lower[0]) / step[0], 0.0), n0 - 1.0)
        f1 = min(max((temp_in[i] - lower[1]) / step[1], 0.0), n1 - 1.0)
        f2 = min(max((temp_out[i] - lower[2]) / step[2], 0.0), n2 - 1.0)
        f3 = min(max((hum_in[i] - lower[3]) / step[3], 0.0), n3 - 1.0)
        i0 = min(int(f0), n0 - 2)
        i1 = min(int(f1), n1 - 2)
        i2 = min(int(f2), n2 - 2)
        i3 = min(int(f3), n3 - 2)
        f0 -= i0
        f1 -= i1
        f2 -= i2
        f3 -= i3
        base = i0 * s0 + i1 * s1 + i2 * s2 + i3
        a = b = 0.0
        for j0 in range(2):
            w0 = f0 if j0 else 1.0 - f0
            for j1 in range(2):
                w1 = f1 if j1 else 1.0 - f1
                for j2 in range(2):
                    w2 = f2 if j2 else 1.0 - f2
                    for j3 in range(2):
                        w3 = f3 if j3 else 1.0 - f3
                        k = base + j0 * s0 + j1 * s1 + j2 * s2 + j3
                        weight = w0 * w1 * w2 * w3
                        a += weight * table[k, 0]
                        b += weight * table[k, 1]
        out[i, 0] = a
        out[i, 1] = b
    return out


#: The compiled functions, typed for callers (numba's dispatchers carry no signature).
run_steps: Callable[..., int] = _run_steps
interpolate_points: Callable[..., Any] = _interpolate_points


def loop_table(values: np.ndarray, n_quantities: int) -> np.ndarray:
    """The map's node values as the kernel reads them: ``(nodes, n_quantities)``, C order."""
    return np.ascontiguousarray(values[..., :n_quantities].reshape(-1, n_quantities), dtype=float)
