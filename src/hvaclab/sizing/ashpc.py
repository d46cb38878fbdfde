r"""
ASHPC: the steady balance of powers of a split unit built on a manufacturer compressor map.

For a compressor speed, indoor air and outdoor air, the evaporating and condensing
temperatures are those at which the map's refrigerant flow times the refrigerant enthalpy
differences equals what the coils transfer: the evaporator
:math:`\dot m (h_1 - h_4) = \dot Q_{evap,air}(T_e)` and the condenser
:math:`\dot m (h_1 - h_4) + P = \dot Q_{cond,air}(T_c)` (the map's electrical power all
reaches the refrigerant). The coils are the plant's (:mod:`hvaclab.plant.heat_exchanger`,
same UA and air flows), so the comparison with the plant isolates the compressor model: the
manufacturer's polynomial here, the physical displacement-and-efficiency model there. The
solver is the plant's damped Newton iteration (:func:`hvaclab.plant.heat_pump.solve_cycle`),
which raises :class:`~hvaclab.errors.SolverError` when no balance exists.

References
----------
.. [1] The study's reference [18]: Daci and Bundo, a balance-of-powers algorithm for air-source
   heat pump component dimensioning (ASHPC).
"""

from __future__ import annotations

import numpy as np

from hvaclab.errors import ConfigError, SolverError
from hvaclab.plant.heat_pump import HeatPumpParams, command_to_speed, fan_power, solve_cycle
from hvaclab.plant.plant import check_command
from hvaclab.plant.refrigerant import cycle_properties
from hvaclab.psychro import P_STANDARD
from hvaclab.sizing.compressor_map import CompressorMap, default_compressor_map


def map_compressor(cmap: CompressorMap, params: HeatPumpParams):
    """
    A compressor map as a cycle component for :func:`~hvaclab.plant.heat_pump.solve_cycle`.

    Parameters
    ----------
    cmap : CompressorMap
        The manufacturer's map.
    params : HeatPumpParams
        The unit (refrigerant, superheat and subcooling for the density correction).

    Returns
    -------
    callable
        ``f(speed, temp_evap, temp_cond, props) -> (mass_flow [kg/s], power [W])``.
    """
    rated = cycle_properties(params.refrigerant, cmap.rating_superheat, params.subcooling)

    def model(speed, temp_evap, temp_cond, props):
        # Newton's iterates may wander; the polynomial only sees the evaluable range (the
        # converged point is checked against it afterwards, in ashpc_point).
        te, tc = cmap.clip(temp_evap, temp_cond)
        return cmap.evaluate(
            speed,
            te,
            tc,
            density_rated=rated.density_suction(temp_evap),
            density_actual=props.density_suction(temp_evap),
        )

    return model


def ashpc_point(
    speed: float,
    temp_in: float,
    temp_out: float,
    hum_in: float,
    *,
    heat_pump: HeatPumpParams | None = None,
    compressor_map: CompressorMap | None = None,
    pressure: float = P_STANDARD,
) -> dict[str, float]:
    """
    Steady balance of powers at one operating point.

    Parameters
    ----------
    speed : float
        Compressor command in [command_min, 1]. [-]
    temp_in : float
        Indoor air temperature. [°C]
    temp_out : float
        Outdoor air temperature. [°C]
    hum_in : float
        Indoor humidity ratio. [kg/kg]
    heat_pump : HeatPumpParams, optional
        Coils, fans, superheat and subcooling (default: the default unit).
    compressor_map : CompressorMap, optional
        Default: :func:`~hvaclab.sizing.compressor_map.default_compressor_map`.
    pressure : float
        Barometric pressure. [Pa]

    Returns
    -------
    dict
        ``temp_evap``, ``temp_cond`` [°C], ``mass_flow`` [kg/s], ``power_cool``,
        ``power_sens``, ``power_lat``, ``power_comp``, ``power_cond``, ``power_fans``,
        ``power_elec`` [W], ``cop`` [-], ``in_envelope`` (False when the balance lies outside
        the map's validated envelope: a warning, the numbers are extrapolated).

    Raises
    ------
    ConfigError
        For a command outside (0, 1] or that switches the unit off.
    SolverError
        When no balance exists.
    """
    hp = heat_pump or HeatPumpParams()
    cmap = compressor_map or default_compressor_map()
    rps = command_to_speed(check_command(speed), hp)
    if rps <= 0.0:
        raise ConfigError(f"speed {speed} switches the unit off; ASHPC needs a running unit")
    cycle = solve_cycle(
        hp, rps, temp_in, hum_in, temp_out, pressure, compressor=map_compressor(cmap, hp)
    )
    out = {name: float(np.asarray(value)) for name, value in cycle.items()}
    te_clipped, tc_clipped = cmap.clip(out["temp_evap"], out["temp_cond"])
    if te_clipped != out["temp_evap"] or tc_clipped != out["temp_cond"]:
        raise SolverError(
            f"the ASHPC balance at speed {speed}, indoor {temp_in} °C, outdoor {temp_out} °C "
            f"lies at evaporating {out['temp_evap']:.1f} °C / condensing "
            f"{out['temp_cond']:.1f} °C, beyond the compressor map's range"
        )
    out["power_fans"] = float(fan_power(rps, hp))
    out["power_elec"] = out["power_comp"] + out["power_fans"] + hp.power_controls
    out["cop"] = out["power_cool"] / out["power_elec"]
    out["in_envelope"] = bool(cmap.in_envelope(out["temp_evap"], out["temp_cond"]))
    return out
