r"""
The plant's ratings: EN 14825 EER and SEER, and its steady states beside the reference.

Both use the plant's steady states (:func:`hvaclab.plant.steady.steady_state`).

SEER (EN 14825, variable-capacity air-to-air unit, reference cooling season)
----------------------------------------------------------------------------
Indoor air at 27 °C dry bulb / 19 °C wet bulb. The design load :math:`P_{designc}` is the
unit's net capacity (below) at full speed and :math:`T_{designc}` = 35 °C; the part load at a bin
temperature is :math:`P_c(T_j) = P_{designc}\,pl(T_j)` with
:math:`pl(T_j) = (T_j - 16) / (T_{designc} - 16)`, which gives the points A (35 °C, 100 %),
B (30 °C, 74 %), C (25 °C, 47 %) and D (20 °C, 21 %). At each point the compressor speed is
set so that the plant's net capacity equals the part load (bisection on the command); where even
the minimum speed gives more (capacity ratio :math:`CR = P_c / Q_{min} < 1`) the unit cycles
and :math:`EER_{bin} = EER_d\,(1 - C_d\,(1 - CR))`, :math:`C_d` = 0.25 by default. Between the
points :math:`EER_{bin}` is interpolated linearly, and held at A's value above 35 °C and at D's
below 20 °C. Then

.. math::

    SEER_{on} = \frac{\sum_j h_j P_c(T_j)}{\sum_j h_j P_c(T_j) / EER_{bin}(T_j)}, \qquad
    SEER = \frac{Q_C}{Q_C / SEER_{on} + H_{TO} P_{TO} + H_{SB} P_{SB} + H_{CK} P_{CK}
    + H_{OFF} P_{OFF}}

with :math:`Q_C = P_{designc} H_{CE}`. The bin hours :math:`h_j` (17..40 °C, 2602 h) are the
reference cooling season of Commission Regulation (EU) No 206/2012, Annex II, Table 1 (the
same as EN 14825:2012); the equivalent active-mode hours :math:`H_{CE}` = 350 h and the
thermostat-off, standby, crankcase-heater and off-mode hours are those of its Annex II, Table
4. The plant's controls power (``power_controls``, drawn at all times) is taken as the
thermostat-off, standby and off-mode power; the plant has no crankcase heater.

Capacities and EER are EN 14511's net values. The plant adds the indoor fan's heat to the room
air (its ``power_fan_in`` column), so the cooling the room receives is the coil's gross
capacity minus the indoor fan's power (``power_cool_net`` of
:func:`~hvaclab.plant.steady.steady_state`), which is what EN 14511-3 measures on the air side
of a non-ducted unit; the effective power input is the whole electrical input (compressor,
both fans, controls). EER is their ratio: 0.7 % below the gross-capacity ratio at A, 0.3 % at
minimum speed (the fan's power goes with the cube of its flow).

The reference comparison
------------------------
:func:`reference_comparison` runs the plant and the EnergyPlus coil of
:mod:`hvaclab.sizing.reference` at the same indoor wet bulb, outdoor dry bulb and indoor air
flow. The plant's speed maps to the reference's capacity fraction as the compressor speed over
its maximum (capacity at fixed temperatures taken proportional to compressor speed). Both sides
are compared on EnergyPlus's basis: gross capacity, electrical power without the indoor fan,
and their ratio.
"""

from __future__ import annotations

import math

import numpy as np

from hvaclab.errors import ConfigError
from hvaclab.plant.heat_pump import HeatPumpParams, command_to_speed, fan_power
from hvaclab.plant.steady import steady_state
from hvaclab.psychro import P_STANDARD
from hvaclab.sizing.reference import (
    HEAT_PUMP_VSAS,
    RATED_TEMP_IN,
    RATED_TEMP_OUT,
    RATED_TEMP_WB_IN,
    SOURCE,
    VariableSpeedCoil,
    hum_ratio_from_wet_bulb,
    reference_point,
)

#: EN 14825 indoor rating state of air-to-air units in cooling: dry bulb, wet bulb. [°C]
TEMP_IN = 27.0
TEMP_WB_IN = 19.0
#: Reference design temperature for cooling. [°C]
TEMP_DESIGN_C = 35.0
#: Default degradation coefficient for cooling. [-]
CD_DEFAULT = 0.25
#: Part-load points: name, outdoor dry bulb [°C].
PART_LOAD_POINTS = (("A", 35.0), ("B", 30.0), ("C", 25.0), ("D", 20.0))
#: Bin temperatures of the reference cooling season. [°C]
BIN_TEMPS = tuple(float(t) for t in range(17, 41))
#: Hours of each bin, Regulation (EU) No 206/2012, Annex II, Table 1 (2602 h in all). [h]
BIN_HOURS = (
    205.0, 227.0, 225.0, 225.0, 216.0, 215.0, 218.0, 197.0, 178.0, 158.0, 137.0, 109.0,
    88.0, 63.0, 39.0, 31.0, 24.0, 17.0, 13.0, 9.0, 4.0, 3.0, 1.0, 0.0,
)  # fmt: skip
#: Hours per functional mode in the cooling season, Regulation (EU) No 206/2012, Annex II,
#: Table 4: equivalent active (CE), thermostat-off (TO), standby (SB), crankcase-heater (CK)
#: and off (OFF) mode. [h]
MODE_HOURS = {
    "cooling-only": {"CE": 350.0, "TO": 221.0, "SB": 2142.0, "CK": 7760.0, "OFF": 5088.0},
    "reversible": {"CE": 350.0, "TO": 221.0, "SB": 2142.0, "CK": 2672.0, "OFF": 0.0},
}
#: Operating points of the reference comparison (outdoor [°C], command [-]) at 27 °C /
#: 19 °C wet bulb indoors: full speed across outdoor temperatures, part and minimum speed.
REFERENCE_POINTS = (
    (20.0, 1.0),
    (25.0, 1.0),
    (30.0, 1.0),
    (35.0, 1.0),
    (40.0, 1.0),
    (46.0, 1.0),
    (35.0, 0.6),
    (30.0, 0.4),
    (35.0, 0.23),
    (25.0, 0.23),
    (20.0, 0.23),
)
#: Quantities compared with the reference.
REFERENCE_COMPARED = ("capacity", "power", "cop")


def part_load_ratio(temp_out):
    """
    EN 14825 part-load ratio of the cooling load line.

    Parameters
    ----------
    temp_out : float or array
        Outdoor (bin) temperature. [°C]

    Returns
    -------
    float or array
        :math:`(T_j - 16) / (T_{designc} - 16)`. [-]
    """
    return (np.asarray(temp_out, dtype=float) - 16.0) / (TEMP_DESIGN_C - 16.0)


def plant_point(
    command: float,
    temp_in: float,
    temp_wb_in: float,
    temp_out: float,
    heat_pump: HeatPumpParams | None = None,
    pressure: float = P_STANDARD,
) -> dict[str, float]:
    """
    The plant's steady state at an indoor dry-bulb / wet-bulb state.

    Parameters
    ----------
    command : float
        Compressor command in [command_min, 1]. [-]
    temp_in, temp_wb_in : float
        Indoor dry bulb and wet bulb. [°C]
    temp_out : float
        Outdoor dry bulb. [°C]
    heat_pump : HeatPumpParams, optional
        The unit (default: the default unit).
    pressure : float
        Barometric pressure. [Pa]

    Returns
    -------
    dict
        ``capacity`` (the plant's ``power_cool``), ``power_elec`` (all inputs),
        ``power_fan_in`` (indoor fan), ``power`` (``power_elec`` without the indoor fan) [W];
        ``eer`` (capacity over ``power_elec``) and ``cop`` (capacity over ``power``) [-];
        ``speed`` [rps]; ``air_flow_in`` [m3/s]; ``power_lat`` [W].
    """
    hp = heat_pump or HeatPumpParams()
    hum = hum_ratio_from_wet_bulb(temp_in, temp_wb_in, pressure)
    state = steady_state(command, temp_in, temp_out, hum, hp, pressure)
    rps = float(command_to_speed(float(command), hp))
    fan_in = float(fan_power(rps, hp.replace(power_fan_out=0.0)))
    power = state["power_elec"] - fan_in
    return {
        "capacity": state["power_cool"],
        "power_elec": state["power_elec"],
        "power_fan_in": fan_in,
        "power": power,
        "eer": state["power_cool"] / state["power_elec"],
        "cop": state["power_cool"] / power,
        "speed": rps,
        "air_flow_in": hp.airflow_in * state["airflow_fraction"],
        "power_lat": state["power_lat"],
    }


def reference_comparison(
    points=REFERENCE_POINTS,
    *,
    heat_pump: HeatPumpParams | None = None,
    temp_in: float = TEMP_IN,
    temp_wb_in: float = TEMP_WB_IN,
    rated_capacity: float | None = None,
    coil: VariableSpeedCoil = HEAT_PUMP_VSAS,
    pressure: float = P_STANDARD,
) -> dict:
    """
    The plant beside the EnergyPlus variable-speed coil at each operating point.

    Parameters
    ----------
    points : sequence of (temp_out [°C], command [-])
        Operating points.
    heat_pump : HeatPumpParams, optional
        The unit (default: the default unit).
    temp_in, temp_wb_in : float
        Indoor dry bulb and wet bulb of every point. [°C]
    rated_capacity : float, optional
        Gross rated capacity that scales the reference (its one factor). Default: the plant's
        capacity at full speed at EnergyPlus's rating point (26.67 °C / 19.44 °C wet bulb
        indoors, 35 °C outdoors). [W]
    coil : VariableSpeedCoil
        The reference (default: :data:`~hvaclab.sizing.reference.HEAT_PUMP_VSAS`).
    pressure : float
        Barometric pressure. [Pa]

    Returns
    -------
    dict
        ``source`` (the reference's provenance), ``rated_capacity`` [W], ``scale_factor`` [-],
        ``temp_in``, ``temp_wb_in`` [°C] and ``rows``: per point ``temp_out`` [°C],
        ``command`` [-], ``speed`` [rps], ``capacity_fraction`` [-], ``plant`` and
        ``reference`` with ``capacity``, ``power`` [W] and ``cop`` [-] (the reference also
        ``speed_level`` and ``flow_fraction`` [-], the plant ``power_elec`` [W] and ``eer``
        [-]) and ``error_pct``: plant minus reference over reference, per quantity. [%]
    """
    hp = heat_pump or HeatPumpParams()
    if rated_capacity is None:
        rated = plant_point(1.0, RATED_TEMP_IN, RATED_TEMP_WB_IN, RATED_TEMP_OUT, hp, pressure)
        rated_capacity = rated["capacity"]
    rows = []
    scale = float("nan")
    for temp_out, command in points:
        plant = plant_point(command, temp_in, temp_wb_in, temp_out, hp, pressure)
        fraction = plant["speed"] / hp.speed_max
        ref = reference_point(
            fraction,
            temp_wb_in,
            temp_out,
            rated_capacity,
            air_flow=plant["air_flow_in"],
            coil=coil,
        )
        scale = ref["scale_factor"]
        rows.append(
            {
                "temp_out": float(temp_out),
                "command": float(command),
                "speed": plant["speed"],
                "capacity_fraction": fraction,
                "plant": {
                    "capacity": plant["capacity"],
                    "power": plant["power"],
                    "cop": plant["cop"],
                    "power_elec": plant["power_elec"],
                    "eer": plant["eer"],
                },
                "reference": {
                    "capacity": ref["capacity"],
                    "power": ref["power"],
                    "cop": ref["cop"],
                    "speed_level": ref["speed_level"],
                    "flow_fraction": ref["flow_fraction"],
                },
                "error_pct": {k: 100.0 * (plant[k] - ref[k]) / ref[k] for k in REFERENCE_COMPARED},
            }
        )
    return {
        "source": dict(SOURCE, coil=coil.name),
        "rated_capacity": float(rated_capacity),
        "scale_factor": scale,
        "temp_in": float(temp_in),
        "temp_wb_in": float(temp_wb_in),
        "rows": rows,
    }


def _command_for_load(load, temp_out, hp, hum, pressure, rel_tol=1e-4, max_iter=60):
    """The command whose steady net capacity equals ``load`` [W] (bisection), or command_min."""
    lo, hi = hp.command_min, 1.0
    low = steady_state(lo, TEMP_IN, temp_out, hum, hp, pressure)
    if low["power_cool_net"] >= load:
        return lo, low
    high = steady_state(hi, TEMP_IN, temp_out, hum, hp, pressure)
    if high["power_cool_net"] <= load:
        return hi, high
    state = high
    for _ in range(max_iter):  # capacity rises with the compressor speed
        mid = 0.5 * (lo + hi)
        state = steady_state(mid, TEMP_IN, temp_out, hum, hp, pressure)
        if abs(state["power_cool_net"] - load) <= rel_tol * load:
            return mid, state
        if state["power_cool_net"] < load:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi), state


def eer_points(
    heat_pump: HeatPumpParams | None = None,
    *,
    cd: float = CD_DEFAULT,
    pressure: float = P_STANDARD,
) -> list[dict]:
    """
    The plant at the EN 14825 part-load points A-D.

    Parameters
    ----------
    heat_pump : HeatPumpParams, optional
        The unit (default: the default unit).
    cd : float
        Degradation coefficient for cooling, within [0, 1]. [-]
    pressure : float
        Barometric pressure. [Pa]

    Returns
    -------
    list of dict
        Per point A, B, C, D: ``name``, ``temp_out`` [°C], ``part_load`` (the ratio ``pl``)
        [-], ``load`` (:math:`P_c`) [W], ``command`` [-], ``capacity`` (the plant's net
        capacity at that command, EN 14511), ``capacity_gross`` (the coil's, the indoor fan's
        heat not deducted) and ``power`` (all electrical input) [W], ``eer`` (:math:`EER_d`,
        net capacity over power) [-], ``cr``
        (load over capacity, 1 when the speed matches the load) [-] and ``eer_bin`` [-].

    Raises
    ------
    ConfigError
        For ``cd`` outside [0, 1].
    """
    if not (math.isfinite(float(cd)) and 0.0 <= cd <= 1.0):
        raise ConfigError(f"degradation coefficient cd = {cd} is outside 0..1")
    hp = heat_pump or HeatPumpParams()
    hum = hum_ratio_from_wet_bulb(TEMP_IN, TEMP_WB_IN, pressure)
    design = steady_state(1.0, TEMP_IN, TEMP_DESIGN_C, hum, hp, pressure)
    p_design = design["power_cool_net"]
    out = []
    for name, temp_out in PART_LOAD_POINTS:
        pl = float(part_load_ratio(temp_out))
        load = p_design * pl
        if temp_out == TEMP_DESIGN_C:
            command, state = 1.0, design
        else:
            command, state = _command_for_load(load, temp_out, hp, hum, pressure)
        capacity = state["power_cool_net"]
        eer = capacity / state["power_elec"]
        # Cycling only where even the minimum speed gives more than the load.
        cr = load / capacity if command <= hp.command_min and capacity > load else 1.0
        out.append(
            {
                "name": name,
                "temp_out": temp_out,
                "part_load": pl,
                "load": load,
                "command": float(command),
                "capacity": capacity,
                "capacity_gross": state["power_cool"],
                "power": state["power_elec"],
                "eer": eer,
                "cr": cr,
                "eer_bin": eer * (1.0 - cd * (1.0 - cr)),
            }
        )
    return out


def seer(
    heat_pump: HeatPumpParams | None = None,
    *,
    cd: float = CD_DEFAULT,
    appliance: str = "cooling-only",
    power_low: float | None = None,
    power_crankcase: float = 0.0,
    pressure: float = P_STANDARD,
) -> dict:
    """
    The plant's EN 14825 seasonal energy efficiency ratio in the reference cooling season.

    Parameters
    ----------
    heat_pump : HeatPumpParams, optional
        The unit (default: the default unit).
    cd : float
        Degradation coefficient for cooling. [-]
    appliance : str
        ``"cooling-only"`` (default: hvaclab models cooling only) or ``"reversible"``: which
        functional-mode hours of :data:`MODE_HOURS` apply.
    power_low : float, optional
        Power in thermostat-off, standby and off mode. Default: the unit's
        ``power_controls``. [W]
    power_crankcase : float
        Crankcase-heater power (the plant models none). [W]
    pressure : float
        Barometric pressure. [Pa]

    Returns
    -------
    dict
        ``seer`` and ``seer_on`` [-], ``p_design`` [W], ``q_c`` (reference annual cooling
        demand) and ``q_ce`` (annual electricity) [kWh], ``cd`` [-], ``appliance``,
        ``hours`` (per mode) [h], ``power_low`` and ``power_crankcase`` [W], ``points`` (from
        :func:`eer_points`), ``bins`` (``temp`` [°C], ``hours`` [h], ``load`` [W],
        ``eer_bin`` [-] each) and ``bin_source``.

    Raises
    ------
    ConfigError
        For an unknown ``appliance``, or a negative or non-finite power.
    """
    if appliance not in MODE_HOURS:
        raise ConfigError(f"unknown appliance {appliance!r}; expected one of {sorted(MODE_HOURS)}")
    hp = heat_pump or HeatPumpParams()
    p_low = hp.power_controls if power_low is None else float(power_low)
    for name, value in (("power_low", p_low), ("power_crankcase", float(power_crankcase))):
        if not (math.isfinite(value) and value >= 0.0):
            raise ConfigError(f"{name} must be a non-negative number of W, got {value}")
    points = eer_points(hp, cd=cd, pressure=pressure)
    p_design = points[0]["load"]
    anchor_t = [p["temp_out"] for p in reversed(points)]  # 20, 25, 30, 35 °C, increasing
    anchor_eer = [p["eer_bin"] for p in reversed(points)]
    temps = np.asarray(BIN_TEMPS)
    hours = np.asarray(BIN_HOURS)
    loads = p_design * part_load_ratio(temps)
    eer_bin = np.interp(temps, anchor_t, anchor_eer)  # held at D below 20 °C, at A above 35
    seer_on = float(np.sum(hours * loads) / np.sum(hours * loads / eer_bin))
    h = MODE_HOURS[appliance]
    q_c = p_design * h["CE"] / 1e3
    low = (h["TO"] + h["SB"] + h["OFF"]) * p_low + h["CK"] * float(power_crankcase)
    q_ce = q_c / seer_on + low / 1e3
    return {
        "seer": q_c / q_ce,
        "seer_on": seer_on,
        "p_design": p_design,
        "q_c": q_c,
        "q_ce": q_ce,
        "cd": float(cd),
        "appliance": appliance,
        "hours": dict(h),
        "power_low": p_low,
        "power_crankcase": float(power_crankcase),
        "points": points,
        "bins": [
            {"temp": float(t), "hours": float(n), "load": float(q), "eer_bin": float(e)}
            for t, n, q, e in zip(temps, hours, loads, eer_bin, strict=True)
        ],
        "bin_source": "Commission Regulation (EU) No 206/2012, Annex II, Table 1 "
        "(reference cooling season, as EN 14825:2012)",
    }
