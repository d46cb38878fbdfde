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
        The cycle's quantities (:func:`~hvaclab.plant.heat_pump.solve_cycle`, with its
        ``fan_out_fraction`` [-]) plus ``power_fans`` (both fans, the outdoor one at its
        head-pressure fraction, as the plant runs it), ``power_fan_in`` (the indoor fan, whose
        heat the plant adds to the room), ``power_cool_net`` (``power_cool`` minus it: the
        cooling the room receives, EN 14511's net capacity), ``power_controls`` and
        ``power_elec`` [W], ``cop`` (gross capacity over ``power_elec``) [-] and
        ``airflow_fraction`` [-].
    """
    hp = heat_pump or HeatPumpParams()
    rps = command_to_speed(check_command(speed), hp)
    if rps <= 0.0:
        raise CommandError(f"command {speed} switches the unit off; no steady operation")
    cycle = solve_cycle(hp, rps, temp_in, hum_in, temp_out, pressure or P_STANDARD)
    out = {name: float(value) for name, value in cycle.items()}
    # Under head-pressure control (cool outdoor air) the outdoor fan runs below its schedule;
    # the plant's fan power follows the cycle's fraction, so this does too.
    out["power_fans"] = float(fan_power(float(rps), hp, out["fan_out_fraction"]))
    # The indoor fan's power, all of it heat in the room air (the plant's power_fan_in column).
    out["power_fan_in"] = hp.power_fan_in * float(airflow_fraction(rps, hp)) ** 3
    out["power_cool_net"] = out["power_cool"] - out["power_fan_in"]
    out["power_controls"] = hp.power_controls
    out["power_elec"] = out["power_comp"] + out["power_fans"] + hp.power_controls
    out["cop"] = out["power_cool"] / out["power_elec"]
    out["airflow_fraction"] = float(airflow_fraction(rps, hp))
    return out
