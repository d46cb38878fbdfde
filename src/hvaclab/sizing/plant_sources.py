r"""
The plant beside the independent variable-speed data of :mod:`hvaclab.sizing.sources`.

The sources give real units at minimum, rated and maximum speed, each normalised by its own rated
point; the plant is evaluated on the same basis (AHRI 210/240's: net capacity, the indoor fan's
heat removed in cooling and added in heating, over the whole unit's power), at the same outdoor
and indoor conditions, on a grid of compressor speeds. Speeds do not compare between units (a
unit's "minimum" may be 15 % or 50 % of its rated capacity), so each source point is set beside
the plant at the same capacity ratio: the residual is the plant's COP ratio there minus the
source's. A point whose capacity ratio lies outside the plant's range is flagged and left out of
the RMS.

Rated points: cooling at 35 °C outdoors and 80 °F / 67 °F (26.7 °C / 19.4 °C wet bulb) indoors,
at full speed (the unit's nameplate); heating at 47 °F / 43 °F (8.3 °C / 6.1 °C wet bulb)
outdoors and 70 °F (21.1 °C) indoors, at full speed. The heating points at 17 °F and 5 °F are
the clean coil's steady state (AHRI's 17 °F test integrates over frost and defrosts; the plant's
frost is in its time loop, not here).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hvaclab.plant.heat_pump import HeatPumpParams, fan_power, solve_cycle
from hvaclab.plant.heating import solve_heating_cycle
from hvaclab.sizing import sources
from hvaclab.sizing.heating_rating import outdoor_rel_hum
from hvaclab.sizing.reference import hum_ratio_from_wet_bulb

#: AHRI 210/240 indoor conditions: cooling dry and wet bulb, heating dry bulb. [°C]
TEMP_IN_COOLING, TEMP_WB_IN_COOLING = 26.67, 19.44
TEMP_IN_HEATING = (70.0 - 32.0) / 1.8
#: Outdoor wet-bulb depression used where a test point names none (EN 14825's air-to-air
#: heating points: 1 K). [K]
WET_BULB_DEPRESSION = 1.0
#: AHRI's heating outdoor wet bulbs at 47 °F and 17 °F. [°C]
_OUTDOOR_WET_BULB = {
    round((47.0 - 32.0) / 1.8, 2): (43.0 - 32.0) / 1.8,
    round((17.0 - 32.0) / 1.8, 2): (15.0 - 32.0) / 1.8,
}
#: The speed grid the plant is evaluated on, as fractions of its range. [-]
GRID_POINTS = 19


def _rel_hum_out(temp_out: float) -> float:
    """Outdoor relative humidity (over liquid water) at a heating test point's temperature."""
    wet = _OUTDOOR_WET_BULB.get(round(temp_out, 2))
    if wet is None:
        return outdoor_rel_hum(temp_out, WET_BULB_DEPRESSION)
    return outdoor_rel_hum(temp_out, temp_out - wet)


def plant_curves(heat_pump: HeatPumpParams, mode: str, temps: Sequence[float]) -> dict:
    """
    The plant's net capacity and COP over its rated point, on a speed grid, at some temperatures.

    Parameters
    ----------
    heat_pump : HeatPumpParams
        The unit.
    mode : {"cooling", "heating"}
    temps : sequence of float
        Outdoor dry bulbs. [°C]

    Returns
    -------
    dict
        Per temperature: ``speed`` [rps], ``capacity`` [W], ``cop`` [-], ``capacity_ratio`` and
        ``cop_ratio`` [-]; under ``"rated"`` the rated ``capacity`` [W] and ``cop`` [-].
    """
    hp = heat_pump
    grid = np.linspace(hp.speed_min, hp.speed_max, GRID_POINTS)
    rated_temp = sources.RATING_TEMP[mode]
    all_temps = [rated_temp, *temps]
    speed = np.tile(grid, len(all_temps))
    temp_out = np.repeat(all_temps, grid.size)
    fan_in = fan_power(speed, hp.replace(power_fan_out=0.0))
    if mode == "cooling":
        hum = hum_ratio_from_wet_bulb(TEMP_IN_COOLING, TEMP_WB_IN_COOLING)
        cyc = solve_cycle(hp, speed, TEMP_IN_COOLING, hum, temp_out)
        net = cyc["power_cool"] - fan_in  # the indoor fan's heat is a load on the coil
    else:
        rh = np.repeat([_rel_hum_out(t) for t in all_temps], grid.size)
        cyc = solve_heating_cycle(hp, speed, TEMP_IN_HEATING, temp_out, rh)
        net = cyc["power_heat"] + fan_in  # and adds to the heat delivered
    power = cyc["power_comp"] + fan_power(speed, hp, cyc["fan_out_fraction"]) + hp.power_controls
    cop = net / power
    rated = grid.size - 1  # full speed at the rating temperature
    out: dict = {"rated": {"capacity": float(net[rated]), "cop": float(cop[rated])}}
    for k, t in enumerate(all_temps):
        sl = slice(k * grid.size, (k + 1) * grid.size)
        out[t] = {
            "speed": grid,
            "capacity": net[sl],
            "cop": cop[sl],
            "capacity_ratio": net[sl] / net[rated],
            "cop_ratio": cop[sl] / cop[rated],
        }
    return out


def comparison(heat_pump: HeatPumpParams, units: Sequence[sources.SourceUnit] | None = None):
    """
    Every source point beside the plant at the same capacity ratio, cooling and heating.

    Parameters
    ----------
    heat_pump : HeatPumpParams
        The unit.
    units : sequence of SourceUnit, optional
        The sources (default: the bundled ones, :func:`~hvaclab.sizing.sources.load_sources`).

    Returns
    -------
    list of dict
        Per source point: ``unit``, ``mode``, ``temp_out`` [°C], ``speed``, the source's
        ``capacity_ratio``, ``cop_ratio`` and ``cop`` [-], the plant's ``plant_cop_ratio`` and
        ``plant_cop`` [-] at that capacity ratio, ``residual`` (plant minus source COP ratio)
        [-] and ``inside`` (whether the plant reaches that capacity ratio).
    """
    units = sources.load_sources() if units is None else units
    rows = []
    for mode in sources.MODES:
        points = [
            r
            for r in sources.normalised_table(units, modes=(mode,))
            if not (
                abs(r["temp_out"] - sources.RATING_TEMP[mode]) < 1e-6 and r["speed"] != "minimum"
            )
        ]  # the rated point is the normalisation itself; maximum at rating: an over-speed
        temps = sorted({round(r["temp_out"], 6) for r in points})
        curves = plant_curves(heat_pump, mode, temps)
        for r in points:
            curve = curves[round(r["temp_out"], 6)]
            cap = curve["capacity_ratio"]
            q = r["capacity_ratio"]
            inside = bool(cap[0] - 1e-9 <= q <= cap[-1] + 1e-9)
            q = min(max(q, cap[0]), cap[-1])
            plant_ratio = float(np.interp(q, cap, curve["cop_ratio"]))
            rows.append(
                {
                    "unit": r["unit"],
                    "mode": mode,
                    "temp_out": r["temp_out"],
                    "speed": r["speed"],
                    "capacity_ratio": r["capacity_ratio"],
                    "cop_ratio": r["cop_ratio"],
                    "cop": r["cop"],
                    "plant_cop_ratio": plant_ratio,
                    "plant_cop": float(np.interp(q, cap, curve["cop"])),
                    "residual": plant_ratio - r["cop_ratio"],
                    "inside": inside,
                }
            )
    return rows


def rms_residual(rows: Sequence[dict], mode: str | None = None) -> float:
    """RMS of the residuals of the points inside the plant's range (one mode or both)."""
    values = [r["residual"] for r in rows if r["inside"] and (mode is None or r["mode"] == mode)]
    return float(np.sqrt(np.mean(np.square(values)))) if values else float("nan")


def spread_check(heat_pump: HeatPumpParams, units: Sequence[sources.SourceUnit] | None = None):
    """
    The plant's COP ratio at its minimum speed against the sources' range at each temperature.

    Returns
    -------
    list of dict
        Per mode and temperature: ``plant`` (its COP ratio at minimum speed), ``low``,
        ``median``, ``high`` (the sources' at their minimum speed) and ``inside``.
    """
    units = sources.load_sources() if units is None else units
    checks = []
    for mode in sources.MODES:
        rows = [
            r for r in sources.normalised_table(units, modes=(mode,)) if r["speed"] == "minimum"
        ]
        temps = sorted({round(r["temp_out"], 6) for r in rows})
        curves = plant_curves(heat_pump, mode, temps)
        for t in temps:
            values = [r["cop_ratio"] for r in rows if abs(r["temp_out"] - t) < 1e-6]
            plant = float(curves[t]["cop_ratio"][0])
            checks.append(
                {
                    "mode": mode,
                    "temp_out": t,
                    "plant": plant,
                    "low": min(values),
                    "median": float(np.median(values)),
                    "high": max(values),
                    "count": len(values),
                    "inside": min(values) <= plant <= max(values),
                }
            )
    return checks
