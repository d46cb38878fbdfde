"""
The compiled time loop's inputs (:func:`hvaclab.plant.kernel.run_steps`).

The unit's, the house's and the discretised network's constants packed into the kernel's parameter
vector, and the performance map's grid and node table in the layout the kernel reads.

Both time loops write the same log, one row per :data:`LOG_NAMES` entry (:func:`new_log`), in
memory whose pages a long run read part by part hands back (:func:`release_log`).
"""

from __future__ import annotations

import math
import mmap

import numpy as np

from hvaclab.plant import kernel
from hvaclab.plant.heat_pump import HeatPumpParams
from hvaclab.plant.house import HouseNetwork, HouseParams
from hvaclab.plant.performance_map import N_LOOP_QUANTITIES, PerformanceMap
from hvaclab.units import SECONDS_PER_HOUR

#: What the time loops record at every step: the rows of the plant's log, in this order.
LOG_NAMES = (
    "command",
    "speed_rps",
    "temp_in",
    "temp_mass",
    "hum_ratio_in",
    "power_sens",
    "power_lat",
    "cond_rate",
    "power_cond",
    "power_comp",
    "fan_out_fraction",
    "mode",
    "frost_mass",
    "defrost",
    "frost_rate",
    "melt_rate",
    "power_defrost",
    "power_fan_in",
    "migrated",
    "coil_water",
    "evap_rate",
    "drain_rate",
)


def loop_parameters(
    heat_pump: HeatPumpParams,
    house: HouseParams,
    network: HouseNetwork,
    dt: float,
    ad: np.ndarray,
    bd: np.ndarray,
) -> np.ndarray:
    """
    The kernel's parameter vector (layout: :mod:`hvaclab.plant.kernel`'s ``PAR_*`` indices).

    Parameters
    ----------
    heat_pump : HeatPumpParams
        The unit.
    house : HouseParams
        The house (moisture capacity and gains).
    network : HouseNetwork
        Its RC network.
    dt : float
        Plant step. [s]
    ad, bd : ndarray
        The network's zero-order-hold state and input matrices at ``dt``
        (:meth:`~hvaclab.plant.house.HouseNetwork.discretise`).

    Returns
    -------
    ndarray
        ``kernel.N_PAR`` values.
    """
    hp, net = heat_pump, network
    flow_slope = (1.0 - hp.airflow_min_fraction) / (hp.speed_max - hp.speed_min)
    moisture_mass = net.air_mass * house.moisture_capacity
    par = np.empty(kernel.N_PAR)
    par[kernel.PAR_DT] = dt
    par[kernel.PAR_SPEED_MIN] = hp.speed_min
    par[kernel.PAR_FAN_IN] = hp.power_fan_in
    par[kernel.PAR_FLOW_MIN] = hp.airflow_min_fraction
    par[kernel.PAR_FLOW_SLOPE] = flow_slope
    par[kernel.PAR_RAMP] = hp.speed_ramp * dt
    par[kernel.PAR_MIN_OFF] = hp.min_off_time
    par[kernel.PAR_TAU_E] = hp.tau_evap
    par[kernel.PAR_TAU_C] = hp.tau_cond
    par[kernel.PAR_A_E] = math.exp(-dt / hp.tau_evap)
    par[kernel.PAR_A_C] = math.exp(-dt / hp.tau_cond)
    par[kernel.PAR_R_E] = hp.tau_evap / dt
    par[kernel.PAR_R_C] = hp.tau_cond / dt
    par[kernel.PAR_AD00 : kernel.PAR_AD11 + 1] = ad.ravel()  # row-major 2 x 2
    par[kernel.PAR_BD_AIR_A] = float(bd[0, 2])
    par[kernel.PAR_BD_AIR_M] = float(bd[1, 2])
    par[kernel.PAR_A_W] = math.exp(-dt * net.flow_ve / moisture_mass)
    par[kernel.PAR_GAIN_W] = house.moisture_gains / SECONDS_PER_HOUR
    par[kernel.PAR_FLOW_VE] = net.flow_ve
    par[kernel.PAR_FROST_MAX] = hp.frost_mass_defrost
    par[kernel.PAR_DEFROST_SPEED] = hp.defrost_speed
    par[kernel.PAR_DEFROST_TIME_MAX] = hp.defrost_time_max
    par[kernel.PAR_DEFROST_END_TEMP] = hp.defrost_end_temp
    par[kernel.PAR_COIL_CAPACITY] = hp.coil_heat_capacity_out
    par[kernel.PAR_UA_MELT] = hp.ua_frost_melt
    par[kernel.PAR_HEAT_TEMP_MIN] = hp.temp_out_heat_min
    par[kernel.PAR_HEAT_TEMP_MAX] = hp.temp_out_heat_max
    par[kernel.PAR_DEFROST_FAN] = 1.0 if hp.defrost_indoor_fan else 0.0
    par[kernel.PAR_MIGRATION_MAX] = hp.migration_loss
    par[kernel.PAR_A_MIGRATION] = math.exp(-dt / hp.tau_migration)
    par[kernel.PAR_A_PUMPBACK] = math.exp(-dt / hp.tau_pumpback)
    par[kernel.PAR_FAN_DELAY] = hp.fan_off_delay
    par[kernel.PAR_WATER_MAX] = hp.coil_water_max
    par[kernel.PAR_EVAP_RATE] = 2.0 * hp.coil_water_max / hp.coil_dry_time
    par[kernel.PAR_EVAP_DELAY] = hp.airflow_min_fraction**kernel.EVAP_FLOW_EXPONENT
    return par


def map_tables(pmap: PerformanceMap) -> tuple[tuple[np.ndarray, ...], np.ndarray, np.ndarray]:
    """
    A performance map as the kernel reads it.

    Parameters
    ----------
    pmap : PerformanceMap
        One of the unit's maps (cooling or heating).

    Returns
    -------
    grid : tuple of ndarray
        The map's first node, node spacing (float) and number of nodes (int64) of each axis.
    table : ndarray
        The quantities the loop interpolates at every node (:func:`kernel.loop_table`).
    temperatures : ndarray
        The evaporating and condensing temperatures at every node, for the result's columns.
    """
    grid = (
        np.asarray(pmap.lower, dtype=float),
        np.asarray(pmap.step, dtype=float),
        np.asarray(pmap.shape, dtype=np.int64),
    )
    table = kernel.loop_table(pmap.values, N_LOOP_QUANTITIES)
    names = pmap.quantities
    columns = [names.index("temp_evap"), names.index("temp_cond")]
    temperatures = kernel.loop_table(pmap.values[..., columns], 2)
    return grid, table, temperatures


def empty_heating_tables() -> tuple[tuple[np.ndarray, ...], np.ndarray, np.ndarray]:
    """
    Placeholder heating grid and tables (clean, frosted) for a plant that has not heated yet.

    A 2 x 2 x 2 x 2 grid of zeros, never read: the loop reads the heating tables in heating only.
    """
    grid = (np.zeros(4), np.ones(4), np.full(4, 2, dtype=np.int64))
    table = np.zeros((16, N_LOOP_QUANTITIES))
    return grid, table, table.copy()


def new_log(n_steps: int) -> tuple[np.ndarray, mmap.mmap]:
    """
    A zero log of ``n_steps`` columns (rows :data:`LOG_NAMES`) in its own anonymous memory map.

    Returns
    -------
    (ndarray, mmap.mmap)
        The log, and the map that holds it (for :func:`release_log`).
    """
    shape = (len(LOG_NAMES), n_steps)
    count = shape[0] * shape[1]
    memory = mmap.mmap(-1, max(1, count) * 8)
    return np.frombuffer(memory, dtype=float, count=count).reshape(shape), memory


def release_log(memory: mmap.mmap, shape: tuple[int, int], first: int, stop: int) -> None:
    """
    Hand back the whole memory pages of a :func:`new_log`'s columns ``first <= k < stop``.

    Where the platform offers it (``madvise``; on Linux the pages read as zeros afterwards);
    elsewhere nothing is handed back and nothing changes.
    """
    dontneed = getattr(mmap, "MADV_DONTNEED", None)
    if dontneed is None or not hasattr(memory, "madvise"):
        return
    page = mmap.PAGESIZE
    row_bytes = shape[1] * 8
    for row in range(shape[0]):
        lo = -(-(row * row_bytes + first * 8) // page) * page  # the pages wholly inside
        hi = (row * row_bytes + stop * 8) // page * page
        if hi > lo:
            memory.madvise(dontneed, lo, hi - lo)
