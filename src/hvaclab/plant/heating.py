r"""
The heat pump's steady cycle in heating: the four-way valve reversed.

In heating the indoor coil is the condenser and the outdoor coil the evaporator; the compressor,
the refrigerant properties and the coil models are those of cooling
(:func:`~hvaclab.plant.heat_pump.solve_cycle`). The unknowns are again the evaporating and
condensing temperatures, with

.. math::

    \dot m (h_1 - h_4) = \dot Q_{e,air}(T_e) + L_f\,\dot m_{frost}(T_e), \qquad
    \dot m (h_1 - h_4) + P_{comp} = \dot Q_{c,air}(T_c)

where :math:`\dot Q_{e,air}` is the outdoor coil's sensible and latent duty on the outdoor air
(:func:`~hvaclab.plant.heat_exchanger.evaporator_heat`, a wet coil when the air is humid) and
:math:`\dot Q_{c,air}` the indoor coil's heat to the room air
(:func:`~hvaclab.plant.heat_exchanger.condenser_heat`). Where the outdoor coil's surface (its
surface) lies below 0 °C the water it takes from the air freezes on it: the frost's
heat of fusion :math:`L_f` adds to the evaporator duty (it is paid back when a defrost melts it),
and the frost deposition rate :math:`\dot m_{frost}` is the time loop's input to the frost on the
coil; the surface is the coil's mean surface temperature, above the evaporating temperature by
the duty over the coil's internal conductance. The switch from condensate to frost is smoothed
over :data:`FROST_TRANSITION` of surface temperature. Saturation is taken over liquid water on
the frosted surface too (over ice it is 5-10 % lower between -5 and -15 °C), so deposition
there is slightly underestimated.

A frosted coil passes less air: the map is solved twice, clean and with the outdoor air flow cut
by ``frost_airflow_loss`` (the blockage when a defrost starts, its conductance following the flow
by :data:`~hvaclab.plant.heat_exchanger.UA_FLOW_EXPONENT`); the time loop blends the two by the
frost on the coil.

Low-lift control mirrors cooling's head-pressure control: where the pressure ratio would fall
below ``pressure_ratio_min`` (mild outdoor air, cool room), the outdoor fan slows and the
evaporating temperature falls to hold it.
"""

from __future__ import annotations

import numpy as np

from hvaclab.errors import SolverError
from hvaclab.plant import heat_exchanger
from hvaclab.plant.heat_pump import (
    CycleParams,
    HeatPumpParams,
    airflow_fraction,
    physical_compressor,
)
from hvaclab.plant.newton import newton2, remember_last
from hvaclab.plant.refrigerant import TEMP_EVAP_RANGE, cycle_properties
from hvaclab.psychro import L_FUSION, P_STANDARD, density_dry_air, hum_ratio_sat

#: Width of the smooth switch from condensate to frost in the coil's surface temperature. [K]
FROST_TRANSITION = 0.5
#: Humidity ratio assumed for the room air crossing the indoor coil in heating (its only effect
#: is on the air's density, below 0.3 % over 2-12 g/kg). [kg/kg]
_HUM_RATIO_ROOM = 0.007


def frost_share(temp_surface):
    """
    Share of the water a coil takes from the air that freezes on it (smooth in temperature).

    Parameters
    ----------
    temp_surface : float or array
        The coil's mean surface temperature. [°C]

    Returns
    -------
    float or array
        1 well below 0 °C, 0 well above, a logistic switch over :data:`FROST_TRANSITION`. [-]
    """
    return 0.5 * (1.0 - np.tanh(np.asarray(temp_surface, dtype=float) / FROST_TRANSITION))


def solve_heating_cycle(
    params: HeatPumpParams | CycleParams,
    speed,
    temp_in,
    temp_out,
    rel_hum_out,
    pressure: float = P_STANDARD,
    *,
    frosted: bool = False,
    tol: float = 1e-8,
    max_iter: int = 60,
) -> dict[str, np.ndarray]:
    """
    Steady state of the refrigerant cycle in heating at one or many operating points.

    Parameters
    ----------
    params : HeatPumpParams or CycleParams
        The unit; only its :class:`~hvaclab.plant.heat_pump.CycleParams` fields are read.
    speed : float or array
        Compressor speed, within [speed_min, speed_max]. [rps]
    temp_in : float or array
        Room air temperature entering the indoor coil. [°C]
    temp_out : float or array
        Outdoor air temperature entering the outdoor coil. [°C]
    rel_hum_out : float or array
        Outdoor relative humidity over liquid water, as a fraction. [-]
    pressure : float, default 101325
        Barometric pressure at the site. [Pa]
    frosted : bool, default False
        Solve with the outdoor air flow cut by ``frost_airflow_loss`` (the coil when a defrost
        starts).
    tol : float
        Convergence tolerance on both saturation temperatures. [K]
    max_iter : int
        Iteration limit.

    Returns
    -------
    dict of arrays
        ``temp_evap``, ``temp_cond`` [°C]; ``mass_flow`` [kg/s]; ``pressure_ratio`` [-];
        ``power_comp``, ``power_heat`` (heat to the room air), ``power_evap`` (taken from the
        outdoor air, = heat - comp), ``power_sens`` (= -heat: the signed sensible cooling of
        the room air, as in cooling) and ``power_lat`` (0: the indoor coil is dry) [W];
        ``frost_rate`` (water frozen on the outdoor coil) and ``drain_rate`` (water draining
        from it as liquid) [kg/s]; ``temp_surface_out`` (the outdoor coil's surface) [°C];
        ``fan_out_fraction`` [-].

    Raises
    ------
    SolverError
        If some point does not converge (the condensing temperature above the refrigerant's
        tables, the evaporating temperature below them).
    """
    props = cycle_properties(params.refrigerant, params.superheat, params.subcooling)
    speed, temp_in, temp_out, rel_hum_out = np.broadcast_arrays(
        *(np.asarray(v, dtype=float) for v in (speed, temp_in, temp_out, rel_hum_out))
    )
    shape = speed.shape
    speed, temp_in, temp_out, rel_hum_out = (
        v.ravel() for v in (speed, temp_in, temp_out, rel_hum_out)
    )
    hum_out = np.clip(rel_hum_out, 0.0, 1.0) * hum_ratio_sat(temp_out, pressure, over_ice=False)
    flow_fraction = airflow_fraction(speed, params)
    blocked = 1.0 - params.frost_airflow_loss if frosted else 1.0
    rho_in = density_dry_air(temp_in, _HUM_RATIO_ROOM, pressure)
    air_in = params.airflow_in * flow_fraction * rho_in
    air_out = (
        params.airflow_out * flow_fraction * blocked * density_dry_air(temp_out, hum_out, pressure)
    )
    exponent = heat_exchanger.UA_FLOW_EXPONENT
    ua_in = params.ua_evap * flow_fraction**exponent  # the indoor coil, condensing
    ua_out = params.ua_cond * (flow_fraction * blocked) ** exponent  # the outdoor, evaporating
    compressor_model = physical_compressor(params)

    def outdoor_coil(te, fan, index):
        ua = ua_out[index] * fan**exponent
        air = air_out[index] * fan
        sens, lat, water = heat_exchanger.evaporator_heat(
            te, temp_out[index], hum_out[index], ua, air, pressure
        )
        # The mean surface temperature: the internal conductance carries the duty from it to
        # the refrigerant (heat_exchanger's split of the coil's conductance).
        surface = te + (sens + lat) / (ua * (1.0 + heat_exchanger.INTERNAL_TO_AIR_RATIO))
        frost = water * frost_share(surface)
        return sens + lat + L_FUSION * frost, frost, water - frost, surface

    def refrigerant_side(te, tc, index):
        flow, power = compressor_model(speed[index], te, tc, props)
        return flow * (props.enthalpy_suction(te) - props.enthalpy_liquid(tc)), power, flow

    @remember_last
    def outdoor_duty_scheduled(te, index):  # pass 1's: the fan at its schedule
        return outdoor_coil(te, 1.0, index)[0]

    def residuals(te, tc, fan, index):
        q_evap, power, _ = refrigerant_side(te, tc, index)
        if isinstance(fan, float) and fan == 1.0:  # the same te for the derivative in tc
            duty_out = outdoor_duty_scheduled(te, index)
        else:
            duty_out = outdoor_coil(te, fan, index)[0]
        duty_in = heat_exchanger.condenser_heat(tc, temp_in[index], ua_in[index], air_in[index])
        return (q_evap - duty_out) * 1e-3, (q_evap + power - duty_in) * 1e-3

    everywhere = np.arange(speed.size)
    te_low = np.maximum(temp_out - 40.0, TEMP_EVAP_RANGE[0] + 0.5)
    # Pass 1: outdoor fan at its scheduled flow; unknowns (T_e, T_c).
    te, tc, ok = newton2(
        lambda x, y, idx: residuals(x, y, 1.0, everywhere[idx]),
        np.maximum(temp_out - 8.0, te_low + 0.5),
        np.minimum(temp_in + 15.0, props.temp_cond_max - 1.0),
        (te_low, temp_out - 0.05),
        (temp_in + 0.05, np.full_like(temp_in, props.temp_cond_max)),
        tol,
        max_iter,
    )
    ok &= tc < props.temp_cond_max
    fan_out = np.ones_like(te)

    def low_lift_floor(tc):
        # The evaporating temperature at which the pressure ratio is pressure_ratio_min.
        return props.temp_sat(props.pressure_sat(tc) / params.pressure_ratio_min)

    # Pass 2, low-lift control: where the ratio would fall below its floor, the outdoor fan
    # slows until the evaporating temperature holds it; unknowns (T_c, fan fraction).
    low = (~ok) | (te > low_lift_floor(tc) + 1e-9)
    if low.any():
        idx = np.flatnonzero(low)
        tc2, fan2, ok2 = newton2(
            lambda y, f, sub: residuals(low_lift_floor(y), y, f, idx[sub]),
            np.where(ok[idx], tc[idx], temp_in[idx] + 10.0),
            np.full(idx.size, 0.8),
            (temp_in[idx] + 0.05, np.full(idx.size, props.temp_cond_max)),
            (np.full(idx.size, 1e-3), np.full(idx.size, 1.0)),
            tol,
            max_iter,
            step_limit=(4.0, 0.2),
        )
        te[idx], tc[idx], fan_out[idx] = low_lift_floor(tc2), tc2, fan2
        ok[idx] = ok2
    if not ok.all():
        i = int(np.flatnonzero(~ok)[0])
        raise SolverError(
            f"heating cycle has no steady state at speed {speed[i]:.1f} rps, indoor "
            f"{temp_in[i]:.1f} °C, outdoor {temp_out[i]:.1f} °C / {100 * rel_hum_out[i]:.0f} % "
            f"(iteration ended at evaporating {te[i]:.1f} °C, condensing {tc[i]:.1f} °C)"
        )
    q_evap, power, flow = refrigerant_side(te, tc, everywhere)
    _, frost, drain, surface = outdoor_coil(te, fan_out, everywhere)
    heat = q_evap + power
    out = {
        "temp_evap": te,
        "temp_cond": tc,
        "mass_flow": flow,
        "pressure_ratio": props.pressure_sat(tc) / props.pressure_sat(te),
        "power_comp": power,
        "power_heat": heat,
        "power_evap": q_evap,
        "power_sens": -heat,
        "power_lat": np.zeros_like(heat),
        "frost_rate": frost,
        "drain_rate": drain,
        "temp_surface_out": surface,
        "fan_out_fraction": fan_out,
    }
    return {name: value.reshape(shape) for name, value in out.items()}
