"""
A plant run's time series: the loop's log turned into the columns of a :class:`PlantResult`.

The loops (:mod:`hvaclab.plant.kernel`, :mod:`hvaclab.plant.reference`) log only what they
integrate; this module adds what follows from it: the fans', controls' and crankcase heater's
power, the house's envelope flows, the operative temperature, the refrigerant temperatures, the
heat delivered in heating and the coefficient of performance.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from hvaclab.plant import kernel
from hvaclab.plant.heat_pump import crankcase_power, fan_power, speed_to_command
from hvaclab.plant.performance_map import PerformanceMap
from hvaclab.plant.result import PlantResult
from hvaclab.psychro import rel_hum

if TYPE_CHECKING:  # the plant hands itself in; no import of it at run time
    from hvaclab.plant.plant import Plant

#: Weights of the air and the surface (star) node in the operative temperature (ISO 13790,
#: annex C, eq. C.12: theta_op = 0.3 theta_air + 0.7 theta_s). [-]
OPERATIVE_AIR, OPERATIVE_SURFACE = 0.3, 0.7


def plant_result(plant: Plant, steps: tuple[int, int] | None = None) -> PlantResult:
    """
    The run of ``plant`` so far (at least one step) as a :class:`PlantResult`.

    Parameters
    ----------
    plant : Plant
        A plant that has simulated some steps.
    steps : (int, int), optional
        Only the plant steps ``first <= k < stop`` (default: all so far), indexed by their own
        times: each row as the whole run's result has it, so that consecutive parts
        concatenated are that result (``final`` is the plant's state now, whatever the part).

    Returns
    -------
    PlantResult
    """
    first, stop = (0, plant.k) if steps is None else steps
    n = stop - first
    hp, net = plant.heat_pump, plant.network
    log = {name: np.asarray(values[first:stop]) for name, values in plant._log.items()}
    b = {name: value[..., first:stop] for name, value in plant._boundary.items()}
    rel_hum_out = plant._steps[4][first:stop]
    speed_rps = log["speed_rps"]
    running = speed_rps > 0.0
    heating = log["mode"] == 1.0
    defrost = log["defrost"] == 1.0
    # The indoor fan's heat reaches the room air (a sensible gain while it runs: with the
    # compressor and for its delay after a stop).
    power_fan_in = log["power_fan_in"]
    # Step-average house temperatures (exact), for the envelope flows.
    # The unit's share of the air node's gains, added to the boundary's (a year's phi is 126 MB:
    # not copied to change one row).
    phi = _phi_rows(plant, b)
    unit_air = power_fan_in - log["power_sens"]
    x = np.stack([log["temp_in"], log["temp_mass"]])
    x_mean = plant._am @ x + _times_phi(plant._bm, phi)
    x_mean += plant._bm[:, 2:3] * unit_air
    _, _, c_s = net.continuous()
    # c_s: the surface node's coefficients of the two states, then of phi's five rows.
    temp_surface = c_s[:2] @ x_mean + _times_phi(c_s[None, 2:], phi)[0]
    temp_surface += c_s[2 + 2] * unit_air
    temp_out = b["temp_out"]
    envelope = (
        net.h_ve * (temp_out - x_mean[0])
        + net.h_win * (temp_out - temp_surface)
        + net.h_em * (temp_out - x_mean[1])
        + net.h_eg * (plant.house.temp_ground - x_mean[1])
    )
    # Gains as the nodes receive them: ISO 13790's split sends a share of the radiant
    # gains (h_win / (9.1 A_t)) straight back out through the glazing.
    del temp_surface, x_mean
    gains = phi[2]() + phi[3]() + phi[4]() + power_fan_in
    power_house = envelope + gains
    del envelope, gains
    power_fans = fan_power(speed_rps, hp, log["fan_out_fraction"])
    power_fans = power_fans + np.where(running, 0.0, power_fan_in)  # the indoor fan's delay
    # In a defrost the outdoor fan stands still: the fans draw what the indoor one does.
    power_fans = np.where(defrost, power_fan_in, power_fans)
    power_controls = np.full(n, hp.power_controls)
    power_crankcase = crankcase_power(speed_rps, temp_out, hp)
    power_elec = log["power_comp"] + power_fans + power_controls + power_crankcase
    # The coil's heat removal from the room air, signed: negative when it heats.
    power_cool = log["power_sens"] + log["power_lat"]
    # Heat delivered in heating mode: the indoor coil's, less what a defrost takes back.
    power_heat = np.where(heating, -power_cool, 0.0)
    temp_evap, temp_cond = _refrigerant_temperatures(plant, log, temp_out, rel_hum_out, running)
    with np.errstate(invalid="ignore", divide="ignore"):
        cop = np.where(
            running & ~defrost, np.where(heating, power_heat, power_cool) / power_elec, np.nan
        )
    # Operative temperature: 0.3 air + 0.7 surface (star) node (ISO 13790, eq. C.12).
    temp_surface_start = c_s[:2] @ x + _times_phi(c_s[None, 2:], phi)[0]
    temp_surface_start += c_s[2 + 2] * unit_air
    del x, unit_air
    frame = pd.DataFrame(
        {
            "command": log["command"],
            "speed": speed_to_command(speed_rps, hp),
            "speed_rps": speed_rps,
            # flags as one byte each (a year's three int64 columns were 76 MB)
            "running": running.astype(np.int8),
            "mode": log["mode"].astype(np.int8),
            "defrost": defrost.astype(np.int8),
            "temp_in": log["temp_in"],
            "temp_op": OPERATIVE_AIR * log["temp_in"] + OPERATIVE_SURFACE * temp_surface_start,
            "temp_mass": log["temp_mass"],
            "hum_ratio_in": log["hum_ratio_in"],
            "rel_hum_in": 100.0 * rel_hum(log["temp_in"], log["hum_ratio_in"], b["pressure"]),
            "temp_out": temp_out,
            "hum_ratio_out": b["hum_ratio_out"],
            "power_elec": power_elec,
            "power_comp": log["power_comp"],
            "power_fans": power_fans,
            "power_fan_in": power_fan_in,
            "power_controls": power_controls,
            "power_crankcase": power_crankcase,
            "power_cool": power_cool,
            "power_heat": power_heat,
            "power_sens": log["power_sens"],
            "power_lat": log["power_lat"],
            "power_cond": log["power_cond"],
            "power_defrost": log["power_defrost"],
            "power_house": power_house,
            "power_solar": b["power_solar"],
            "power_internal": b["power_internal"],
            "cond_rate": log["cond_rate"],
            "evap_rate": log["evap_rate"],
            "drain_rate": log["drain_rate"],
            "coil_water": log["coil_water"],
            "migrated": log["migrated"],
            "frost_mass": log["frost_mass"],
            "frost_rate": log["frost_rate"],
            "melt_rate": log["melt_rate"],
            "cop": cop,
            "temp_evap": temp_evap,
            "temp_cond": temp_cond,
        },
        index=pd.Index((first + np.arange(n)) * plant.dt, name="time"),
        copy=False,  # one block per column: a season's columns are not copied together
    )
    qs, ql, _, qc = plant._lags
    final = {
        "temp_in": plant._x[0],
        "temp_mass": plant._x[1],
        "hum_ratio_in": plant._x[2],
        "stored_cold_evap": hp.tau_evap * (qs + ql),
        "stored_heat_cond": hp.tau_cond * qc,
        "compressor_starts": plant._starts,
        "frost_mass": plant._frost,
        "defrosts": plant._defrosts,
        "coil_water": plant._water,
        "migrated": plant._migrated,
    }
    cooling_rows = running & ~heating
    heating_rows = running & heating & ~defrost
    conditions = frame[["temp_in", "temp_out", "hum_ratio_in"]]  # not the whole frame's rows
    grid_exits = count_grid_exits(plant.map, conditions[cooling_rows])
    if plant.heating_maps is not None and heating_rows.any():
        grid_exits += count_grid_exits(
            plant.heating_maps[0],
            conditions[heating_rows],
            fourth=rel_hum_out[heating_rows],
        )
    return PlantResult(
        timeseries=frame,
        dt=plant.dt,
        final=final,
        house=plant.house,
        heat_pump=hp,
        network=net,
        weather_name=plant.weather.name,
        start=plant.weather.start,
        grid_exits=grid_exits,
    )


def _phi_rows(plant: Plant, b: dict) -> list:
    """
    The house's five boundary inputs, each a function that computes its row when asked.

    ISO 13790's outdoor and ground temperatures and the air, surface and mass nodes' gains,
    rebuilt from the plant's boundary as :meth:`Plant._prepare_boundary` built them, so that
    the 5 x n matrix is never held whole.
    """
    net, house = plant.network, plant.house
    internal, solar = b["power_internal"], b["power_solar"]

    def radiant():
        return 0.5 * internal + solar

    return [
        lambda: b["temp_out"],
        lambda: np.full(internal.shape, house.temp_ground),
        lambda: 0.5 * internal,
        lambda: net.frac_surface * radiant(),
        lambda: net.frac_mass * radiant(),
    ]


def _times_phi(matrix: np.ndarray, phi: list) -> np.ndarray:
    """``matrix @ phi`` row by row of phi (:func:`_phi_rows`)."""
    out = matrix[:, 0:1] * phi[0]()
    for j, row in enumerate(phi[1:], start=1):
        out = out + matrix[:, j : j + 1] * row()
    return out


def _refrigerant_temperatures(plant: Plant, log, temp_out, rel_hum_out, running):
    """Evaporating and condensing temperatures of the running steps (NaN when stopped)."""
    n = running.size
    temp_evap, temp_cond = np.full(n, np.nan), np.full(n, np.nan)
    heating = log["mode"] == 1.0
    defrost = log["defrost"] == 1.0
    speed, temp_in, hum_in = log["speed_rps"], log["temp_in"], log["hum_ratio_in"]
    grid: tuple = plant._kernel_inputs[6:9] if plant.fast else ()

    def cooling_map(rows, outdoor):
        """The cooling map's temperatures at some rows (outdoor: the outdoor coil's air)."""
        point = (speed[rows], temp_in[rows], outdoor, hum_in[rows])
        if plant.fast:
            at = kernel.interpolate_points(*point, *grid, plant._kernel_temperatures)
            return at[:, 0], at[:, 1]
        both = plant.map.interpolate(*point, quantities=("temp_evap", "temp_cond"))
        return both["temp_evap"], both["temp_cond"]

    maps = plant.heating_maps

    def heating_maps(rows):
        """The clean and frosted heating maps' temperatures, weighed by the coil's blockage."""
        assert maps is not None  # (only asked for when the unit has heated)
        blockage = np.minimum(log["frost_mass"][rows] / plant.heat_pump.frost_mass_defrost, 1.0)
        point = (speed[rows], temp_in[rows], temp_out[rows], rel_hum_out[rows])
        if plant.fast:  # the compiled interpolation on the heating maps' tables
            heat_grid = plant._kernel_inputs[10:13]
            clean, frosted = (kernel.interpolate_points(*point, *heat_grid, table)
                              for table in plant._kernel_heat_temperatures)  # fmt: skip
            pairs = ((clean[:, 0], frosted[:, 0]), (clean[:, 1], frosted[:, 1]))
        else:
            a, f = (m.interpolate(*point, quantities=("temp_evap", "temp_cond"))
                    for m in maps)  # fmt: skip
            pairs = ((a["temp_evap"], f["temp_evap"]), (a["temp_cond"], f["temp_cond"]))
        return tuple(c + (fr - c) * blockage for c, fr in pairs)

    # Chunks of rows: a year's points would be tens of MB of copies at once. [rows]
    chunk = 1 << 18
    cases = [
        (running & ~heating, lambda rows: cooling_map(rows, temp_out[rows])),
        # the reversed cycle, its outdoor coil melting frost
        (running & defrost,
         lambda rows: cooling_map(rows, np.full(rows.size, kernel.TEMP_DEFROST_COIL))),
    ]  # fmt: skip
    if maps is not None:
        cases.append((running & heating & ~defrost, heating_maps))
    for mask, temperatures in cases:
        index = np.flatnonzero(mask)
        for first in range(0, index.size, chunk):
            rows = index[first : first + chunk]
            temp_evap[rows], temp_cond[rows] = temperatures(rows)
    return temp_evap, temp_cond


def count_grid_exits(pmap: PerformanceMap, frame: pd.DataFrame, fourth=None) -> int:
    """
    Running steps whose room or outdoor conditions lay outside a performance map.

    Their interpolation was clamped to its edge.

    Parameters
    ----------
    pmap : PerformanceMap
        The map the run interpolated.
    frame : pandas.DataFrame
        The running steps' rows: ``temp_in`` [°C], ``temp_out`` [°C], ``hum_ratio_in`` [kg/kg].
    fourth : array, optional
        The steps' values on the map's fourth axis, where it is not the room's humidity ratio
        (the outdoor relative humidity of a heating map). [-]

    Returns
    -------
    int
    """
    outside = np.zeros(len(frame), dtype=bool)
    values_of = {
        1: frame["temp_in"].to_numpy(),
        2: frame["temp_out"].to_numpy(),
        3: frame["hum_ratio_in"].to_numpy() if fourth is None else np.asarray(fourth),
    }
    for i, values in values_of.items():
        axis = pmap.axis(i)
        outside |= (values < axis[0] - 1e-9) | (values > axis[-1] + 1e-9)
    return int(outside.sum())
