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

from collections.abc import Callable
from typing import Any

import numpy as np

from hvaclab._compat import NUMBA_AVAILABLE, njit

#: Whether numba compiles the kernels (else they run as pure Python).
AVAILABLE = NUMBA_AVAILABLE

#: Indices of the state vector: air, mass, humidity, speed, the four lags, last stop, starts.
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
) = range(10)
N_STATE = 10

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
) = range(22)
N_PAR = 22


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
    state,
    par,
    forced_a,
    forced_m,
    temp_out,
    hum_out,
    lower,
    step,
    shape,
    table,
    log,
):  # pragma: no cover - compiled; tested against the reference loop
    """
    Simulate ``n`` plant steps from step ``k0``; returns the next step index.

    It updates ``state`` in place and writes one column of ``log`` (rows in ``Plant``'s log order)
    per step; ``commands`` and ``targets`` hold one value per step, or one value held over all
    ``n``.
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
    k = k0
    held = commands.shape[0] == 1
    for i in range(n):
        j = 0 if held else i
        u = commands[j]
        target = targets[j]
        t = k * dt
        if speed > 0.0:
            if target == 0.0:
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
                delta = target - speed
                speed += ramp if delta > ramp else (-ramp if delta < -ramp else delta)
        elif target > 0.0 and t - last_stop >= min_off:
            speed = speed_min
            starts += 1.0
        o = temp_out[k]
        if speed > 0.0:
            ss_s, ss_l, ss_m, pc, fan = _interp(speed, ta, o, w, lower, step, shape, table)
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
        log[0, k] = u
        log[1, k] = speed
        log[2, k] = ta
        log[3, k] = tm
        log[4, k] = w
        log[5, k] = mean_s
        log[6, k] = mean_l
        log[7, k] = mean_m
        log[8, k] = mean_c
        log[9, k] = pc
        log[10, k] = fan
        if speed > 0.0:
            flow = flow_min + flow_slope * min(max(speed - speed_min, 0.0), 1.0 / flow_slope)
            fan_heat = fan_in_nominal * flow * flow * flow
        else:
            fan_heat = 0.0
        net_cooling = mean_s - fan_heat
        ta, tm = (
            ad00 * ta + ad01 * tm + forced_a[k] - bd_air_a * net_cooling,
            ad10 * ta + ad11 * tm + forced_m[k] - bd_air_m * net_cooling,
        )
        w_eq = hum_out[k] + (gain_w - mean_m) / flow_ve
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
