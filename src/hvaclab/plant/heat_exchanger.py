r"""
Air-to-refrigerant coils by the effectiveness-NTU method.

Both coils are modelled with the refrigerant side at its saturation temperature (the
two-phase region dominates the area; its heat-transfer coefficient is an order of magnitude
above the air side's), so the refrigerant capacity rate is infinite and the effectiveness is
:math:`\varepsilon = 1 - e^{-NTU}`, :math:`NTU = UA / (\dot m_a c_{p})`. The overall
conductance UA scales with the air flow to the power 0.8 (air-side, turbulent Colburn law).

The indoor coil may be wet. Its conductance is split in series into an air-side part
:math:`UA_a` and an internal part :math:`UA_i` (refrigerant film and tube wall), in the ratio
:data:`INTERNAL_TO_AIR_RATIO`, so :math:`1/UA = 1/UA_a + 1/UA_i` and a dry coil is unchanged.
A wet coil is solved with the enthalpy effectiveness of Braun, Klein and Mitchell [2]_: with a
Lewis number of one, the heat flux from the air to the wet surface is driven by the air's
enthalpy above that of saturated air at the surface temperature, and the surface sits between
the air and the refrigerant, where :math:`UA_i (T_s - T_e)` carries the flux away. Linearising
the saturated-air enthalpy over :math:`[T_e, T_s]` (slope :math:`c_s`) gives an enthalpy NTU
:math:`NTU^* = (UA_a / c_p) / (1 + UA_a c_s / (c_p UA_i)) / \dot m_a` and the total duty
:math:`\dot Q = (1 - e^{-NTU^*}) \dot m_a (h_1 - h_{s}(T_e))`. The leaving air then lies on the
straight line from the entering state to saturated air at the *effective surface temperature*
(the apparatus dew point), with the air side's bypass factor :math:`e^{-NTU_a}`; the apparatus
dew point follows the coil surface, warmer than the refrigerant by the internal resistance's
share of the duty. The coil is taken as all dry or all wet, whichever analysis gives the larger
duty (Braun [2]_: this is close to the partly wet coil; the wet analysis wins where the
entering air is above saturation at the apparatus dew point). Saturation is taken over liquid
water even below 0 °C: frosting is not modelled (a cooling-mode indoor coil runs above 0 °C in
any normal operation). ``tests/plant/test_heat_pump.py`` checks the closed form against a marching
solution of the local balances along the coil.

References
----------
.. [1] F. P. Incropera, D. P. DeWitt, Fundamentals of Heat and Mass Transfer, ch. 11.
.. [2] J. E. Braun, S. A. Klein, J. W. Mitchell, "Effectiveness models for cooling towers and
   cooling coils", ASHRAE Transactions 95(2) (1989) 164-174.
.. [3] EnergyPlus Engineering Reference, "Single-speed electric DX air cooling coil".
.. [4] Typical film coefficients: forced convection of air 25-250 W/(m2 K), boiling
   2500-1e5 W/(m2 K) (Incropera and DeWitt, Table 1.1); with the outer (finned) area of a
   residential fin-and-tube coil 15-25 times its inner area and fin efficiencies near 0.8, the
   internal conductance is 2-5 times the air side's.
"""

from __future__ import annotations

import numpy as np

from hvaclab.psychro import (
    CP_DRY_AIR,
    CP_VAPOUR,
    H_FG_0,
    MOLAR_MASS_RATIO,
    enthalpy,
    hum_ratio_sat,
    sat_water_and_slope,
)

#: Specific heat of liquid water (the condensate). [J/(kg K)]
CP_WATER = 4186.0
#: Width of the smooth transition between a dry and a wet coil, in humidity ratio. It stands
#: for the partly wet coil of reality and keeps the cycle equations differentiable; the
#: condensation it implies on a dry coil is below 1e-5 kg/kg times the air flow. [kg/kg]
WET_TRANSITION = 1e-5
#: Internal (refrigerant film and tube wall) over air-side conductance of the indoor coil,
#: the middle of the 2-5 range of reference [4]. It sets how far the wet coil's surface, and so
#: its apparatus dew point, sits above the evaporating temperature. [-]
INTERNAL_TO_AIR_RATIO = 3.0
#: Width of the blend between the all-dry and all-wet analyses, as a fraction of the dry
#: duty. [-]
DRY_WET_BLEND = 1e-3
#: Exponent of the air-flow dependence of a coil's conductance (turbulent air side). [-]
UA_FLOW_EXPONENT = 0.8


def effectiveness(ua, capacity_rate):
    r"""
    Effectiveness of a coil whose refrigerant side is at a uniform saturation temperature.

    Parameters
    ----------
    ua : float or array
        Overall conductance. [W/K]
    capacity_rate : float or array
        Air mass flow times its specific heat. [W/K]

    Returns
    -------
    float or array
        :math:`1 - \exp(-UA / C_{air})`. [-]
    """
    return -np.expm1(-np.asarray(ua, dtype=float) / capacity_rate)


def condenser_heat(temp_cond, temp_air_in, ua, mass_flow_air):
    """
    Heat the outdoor coil rejects to the outdoor air.

    Parameters
    ----------
    temp_cond : float or array
        Condensing temperature. [°C]
    temp_air_in : float or array
        Outdoor air temperature entering the coil. [°C]
    ua : float or array
        Coil conductance at this air flow. [W/K]
    mass_flow_air : float or array
        Air mass flow through the coil. [kg/s]

    Returns
    -------
    float or array
        Heat rejected (positive when the refrigerant is warmer than the air). [W]
    """
    capacity_rate = mass_flow_air * CP_DRY_AIR
    return effectiveness(ua, capacity_rate) * capacity_rate * (temp_cond - temp_air_in)


def evaporator_heat(
    temp_evap,
    temp_air_in,
    hum_air_in,
    ua,
    mass_flow_air,
    pressure,
    internal_ratio=INTERNAL_TO_AIR_RATIO,
):
    r"""
    Sensible and latent heat the indoor coil takes from the room air, and its condensate.

    Parameters
    ----------
    temp_evap : float or array
        Evaporating temperature. [°C]
    temp_air_in : float or array
        Room air temperature entering the coil. [°C]
    hum_air_in : float or array
        Humidity ratio of the entering air. [kg/kg]
    ua : float or array
        Coil conductance at this air flow, air side and internal in series. [W/K]
    mass_flow_air : float or array
        Dry-air mass flow through the coil. [kg/s]
    pressure : float
        Barometric pressure. [Pa]
    internal_ratio : float, default :data:`INTERNAL_TO_AIR_RATIO`
        Internal over air-side conductance. [-]

    Returns
    -------
    power_sens, power_lat, cond_rate : float or array
        Sensible heat [W], latent heat [W] and condensate mass flow [kg/s] taken from the air.

    Notes
    -----
    Dry: :math:`T_2 = T_1 - \varepsilon (T_1 - T_e)` with :math:`\varepsilon` from
    :func:`effectiveness` on the whole UA. Wet: the apparatus dew point :math:`T_{adp}` from
    :func:`apparatus_dew_point`, then :math:`T_2 = T_1 - \varepsilon_a (T_1 - T_{adp})`,
    :math:`W_2 = W_1 - \varepsilon_a (W_1 - W_s(T_{adp}))` with the air side's
    effectiveness :math:`\varepsilon_a`; the one taking more heat from the air applies, the
    switch smoothed over :data:`DRY_WET_BLEND` of the dry duty. The refrigerant absorbs
    :math:`\dot m_a (h_1 - h_2) - \dot m_w c_w T_{adp}` (the condensate drains as liquid at the
    surface temperature), split exactly into
    :math:`\dot Q_s = \dot m_a (c_{p,a} + W_2 c_{p,v}) (T_1 - T_2)` and
    :math:`\dot Q_l = \dot m_w (h_{fg,0} + c_{p,v} T_1 - c_w T_{adp})`.
    """
    temp_evap = np.asarray(temp_evap, dtype=float)
    temp_air_in = np.asarray(temp_air_in, dtype=float)
    cp_moist = CP_DRY_AIR + np.asarray(hum_air_in, dtype=float) * CP_VAPOUR
    temp_dry = temp_air_in - effectiveness(ua, mass_flow_air * cp_moist) * (
        temp_air_in - temp_evap
    )
    ua_air = ua * (1.0 + 1.0 / internal_ratio)
    eps_air = effectiveness(ua_air, mass_flow_air * cp_moist)
    temp_adp = apparatus_dew_point(
        temp_evap, temp_air_in, hum_air_in, ua, mass_flow_air, pressure, internal_ratio
    )
    hum_sat = hum_ratio_sat(temp_adp, pressure, over_ice=False)
    temp_wet = temp_air_in - eps_air * (temp_air_in - temp_adp)
    hum_wet = hum_air_in - eps_air * _smooth_positive(hum_air_in - hum_sat, WET_TRANSITION)
    # All dry or all wet, whichever takes more heat from the air (Braun's rule; the wet
    # analysis wins exactly where the air is above saturation at the apparatus dew point, to
    # within the linearisation), blended over DRY_WET_BLEND of the dry duty so the duty stays
    # continuous and monotonic in T_e for the cycle solver.
    # The wet analysis's own duty, with the evaporation it implies where the air is drier
    # than the surface (that is where the dry analysis wins).
    hum_wet_analysis = hum_air_in - eps_air * (hum_air_in - hum_sat)
    gain = mass_flow_air * (enthalpy(temp_dry, hum_air_in) - enthalpy(temp_wet, hum_wet_analysis))
    width = DRY_WET_BLEND * (np.abs(mass_flow_air * cp_moist * (temp_air_in - temp_dry)) + 1.0)
    wet = 0.5 * (1.0 + np.tanh(0.5 * gain / width))  # logistic weight
    temp_out = wet * temp_wet + (1.0 - wet) * temp_dry
    hum_out = wet * hum_wet + (1.0 - wet) * hum_air_in
    cond_rate = mass_flow_air * (hum_air_in - hum_out)
    power_sens = mass_flow_air * (CP_DRY_AIR + hum_out * CP_VAPOUR) * (temp_air_in - temp_out)
    power_lat = cond_rate * (H_FG_0 + CP_VAPOUR * temp_air_in - CP_WATER * temp_adp)
    return power_sens, power_lat, cond_rate


def apparatus_dew_point(
    temp_evap,
    temp_air_in,
    hum_air_in,
    ua,
    mass_flow_air,
    pressure,
    internal_ratio=INTERNAL_TO_AIR_RATIO,
):
    r"""
    Effective surface temperature of the indoor coil run wet (its apparatus dew point).

    Parameters are those of :func:`evaporator_heat`.

    Returns
    -------
    float or array
        The temperature of saturated air whose enthalpy is the effective surface enthalpy
        :math:`h_1 - \dot Q / (\dot m_a \varepsilon_a)`. [°C]

    Notes
    -----
    :math:`\dot Q` is the wet duty of Braun, Klein and Mitchell (module notes); the slope
    :math:`c_s` of the saturated-air enthalpy is the secant over :math:`[T_e, T_{adp}]`, found by
    a fixed number of substitutions (four; the slope changes by under 1e-6 after the third) so
    the result is a smooth function of its inputs.
    """
    temp_evap = np.asarray(temp_evap, dtype=float)
    cp_moist = CP_DRY_AIR + np.asarray(hum_air_in, dtype=float) * CP_VAPOUR
    ua_air = ua * (1.0 + 1.0 / internal_ratio)
    ua_int = internal_ratio * ua_air
    eps_air = effectiveness(ua_air, mass_flow_air * cp_moist)
    h_in = enthalpy(temp_air_in, hum_air_in)
    h_evap = _sat_enthalpy(temp_evap, pressure)
    # Start from the dry coil's inlet surface temperature.
    temp_adp = (ua_air * np.asarray(temp_air_in) + ua_int * temp_evap) / (ua_air + ua_int)
    for _ in range(4):
        gap = np.hypot(temp_adp - temp_evap, 1e-2)  # > 0 and smooth, even at no load
        slope = (_sat_enthalpy(temp_evap + gap, pressure) - h_evap) / gap
        ua_enthalpy = (ua_air / cp_moist) / (1.0 + ua_air * slope / (cp_moist * ua_int))
        duty = -np.expm1(-ua_enthalpy / mass_flow_air) * mass_flow_air * (h_in - h_evap)
        temp_adp = _sat_temp_from_enthalpy(
            h_in - duty / (mass_flow_air * eps_air), temp_adp, pressure
        )
    return temp_adp


def _sat_enthalpy(temp, pressure):
    """Enthalpy of saturated air (over liquid water) [J/kg]."""
    return enthalpy(temp, hum_ratio_sat(temp, pressure, over_ice=False))


def _sat_temp_from_enthalpy(h, guess, pressure):
    """Temperature of saturated air of enthalpy ``h``: Newton from ``guess``, five steps.

    The saturation curve is smooth and convex; with the analytic slope the fourth step is below
    1e-5 K and the fifth below 1e-12 K over every map's grid (a map's grid solve spends most of
    its time here).
    """
    temp = np.asarray(guess, dtype=float)
    for _ in range(5):
        p_sat, ln_slope = sat_water_and_slope(temp)
        dry = pressure - p_sat
        hum = MOLAR_MASS_RATIO * p_sat / dry
        latent = H_FG_0 + CP_VAPOUR * temp
        value = CP_DRY_AIR * temp + hum * latent
        # dW/dT = 0.622 p / (p - p_s)^2 dp_s/dT, with dp_s/dT = p_s d(ln p_s)/dT.
        d_hum = MOLAR_MASS_RATIO * pressure * p_sat * ln_slope / (dry * dry)
        slope = CP_DRY_AIR + hum * CP_VAPOUR + latent * d_hum
        temp = temp - (value - h) / slope
    return temp


def _smooth_positive(x, width):
    """Softplus: max(x, 0) with its corner rounded over ``width`` (exact to 1e-300 beyond)."""
    return width * np.logaddexp(0.0, np.asarray(x, dtype=float) / width)
