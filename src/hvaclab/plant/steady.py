"""
The unit's steady operation at fixed conditions (:func:`steady_state`).

The refrigerant cycle solved directly, with the fans and controls the dynamic plant adds, as the
plant reaches it when a command is held long enough.
"""

from __future__ import annotations

from hvaclab.errors import CommandError
from hvaclab.plant.heat_pump import (
    HeatPumpParams,
    airflow_fraction,
    command_to_speed,
    fan_power,
    solve_cycle,
)
from hvaclab.plant.plant import check_command
from hvaclab.psychro import P_STANDARD


def steady_state(
    speed: float,
    temp_in: float,
    temp_out: float,
    hum_in: float,
    heat_pump: HeatPumpParams | None = None,
    pressure: float | None = None,
) -> dict[str, float]:
    """
    The unit's steady operation at fixed conditions, as the dynamic plant reaches it.

    Parameters
    ----------
    speed : float
        Compressor command in [command_min, 1]. [-]
    temp_in : float
        Room air temperature. [°C]
    temp_out : float
        Outdoor temperature. [°C]
    hum_in : float
        Room humidity ratio. [kg/kg]
    heat_pump : HeatPumpParams, optional
        The unit.
    pressure : float, optional
        Barometric pressure. [Pa]

    Returns
    -------
    dict
        The cycle's quantities (:func:`~hvaclab.plant.heat_pump.solve_cycle`) plus
        ``power_fans``, ``power_controls`` and ``power_elec`` [W] and ``cop`` [-].
    """
    hp = heat_pump or HeatPumpParams()
    rps = command_to_speed(check_command(speed), hp)
    if rps <= 0.0:
        raise CommandError(f"command {speed} switches the unit off; no steady operation")
    cycle = solve_cycle(hp, rps, temp_in, hum_in, temp_out, pressure or P_STANDARD)
    out = {name: float(value) for name, value in cycle.items()}
    out["power_fans"] = float(fan_power(rps, hp))
    out["power_controls"] = hp.power_controls
    out["power_elec"] = out["power_comp"] + out["power_fans"] + hp.power_controls
    out["cop"] = out["power_cool"] / out["power_elec"]
    out["airflow_fraction"] = float(airflow_fraction(rps, hp))
    return out
