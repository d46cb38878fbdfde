r"""
Air-to-refrigerant coils by the effectiveness-NTU method.

Both coils are modelled with the refrigerant side at its saturation temperature (the
two-phase region dominates the area; its heat-transfer coefficient is an order of magnitude
above the air side's), so the refrigerant capacity rate is infinite and the effectiveness is
:math:`\varepsilon = 1 - e^{-NTU}`, :math:`NTU = UA / (\dot m_a c_{p})`. The overall
conductance UA scales with the air flow to the power 0.8 (air-side, turbulent Colburn law).

The indoor coil may be wet. We use the apparatus-dew-point / bypass-factor method (as in
EnergyPlus and Modelica Buildings' DX coils) with the apparatus dew point at the evaporating
temperature and bypass factor :math:`1 - \varepsilon`: the leaving air lies on the straight
line from the entering state to saturated air at the evaporating temperature. When the
entering air is drier than that saturated state the coil runs dry (no condensation, sensible
cooling only). Saturation is taken over liquid water even below 0 °C: frosting is not modelled
(a cooling-mode indoor coil runs above 0 °C in any normal operation).

References
----------
.. [1] F. P. Incropera, D. P. DeWitt, Fundamentals of Heat and Mass Transfer, ch. 11.
.. [2] J. E. Braun, S. A. Klein, J. W. Mitchell, "Effectiveness models for cooling towers and
   cooling coils", ASHRAE Transactions 95(2) (1989) 164-174.
.. [3] EnergyPlus Engineering Reference, "Single-speed electric DX air cooling coil".
"""

from __future__ import annotations

import numpy as np

from hvaclab.psychro import CP_DRY_AIR, CP_VAPOUR, H_FG_0, hum_ratio_sat

#: Specific heat of liquid water (the condensate). [J/(kg K)]
CP_WATER = 4186.0
#: Width of the smooth transition between a dry and a wet coil, in humidity ratio. It stands
#: for the partly wet coil of reality and keeps the cycle equations differentiable; the
#: condensation it implies on a dry coil is below 1e-5 kg/kg times the air flow. [kg/kg]
WET_TRANSITION = 1e-5
#: Exponent of the air-flow dependence of a coil's conductance (turbulent air side). [-]
UA_FLOW_EXPONENT = 0.8


def effectiveness(ua, capacity_rate):
    """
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
        :math:`1 - \\exp(-UA / C_{air})`. [-]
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


def evaporator_heat(temp_evap, temp_air_in, hum_air_in, ua, mass_flow_air, pressure):
    """
    Sensible and latent heat the indoor coil takes from the room air, and its condensate.

    Parameters
    ----------
    temp_evap : float or array
        Evaporating temperature (taken as the apparatus dew point). [°C]
    temp_air_in : float or array
        Room air temperature entering the coil. [°C]
    hum_air_in : float or array
        Humidity ratio of the entering air. [kg/kg]
    ua : float or array
        Coil conductance at this air flow. [W/K]
    mass_flow_air : float or array
        Dry-air mass flow through the coil. [kg/s]
    pressure : float
        Barometric pressure. [Pa]

    Returns
    -------
    power_sens, power_lat, cond_rate : float or array
        Sensible heat [W], latent heat [W] and condensate mass flow [kg/s] taken from the air.

    Notes
    -----
    With :math:`\\varepsilon` from :func:`effectiveness`, the leaving state is
    :math:`T_2 = T_1 - \\varepsilon (T_1 - T_e)` and
    :math:`W_2 = W_1 - \\varepsilon \\max(W_1 - W_s(T_e), 0)` (the max smoothed over
    :data:`WET_TRANSITION`). The refrigerant absorbs
    :math:`\\dot m_a (h_1 - h_2) - \\dot m_w c_w T_e` (the condensate leaves as liquid at
    :math:`T_e`), split exactly into
    :math:`\\dot Q_s = \\dot m_a (c_{p,a} + W_2 c_{p,v}) (T_1 - T_2)` and
    :math:`\\dot Q_l = \\dot m_w (h_{fg,0} + c_{p,v} T_1 - c_w T_e)`.
    """
    cp_moist = CP_DRY_AIR + hum_air_in * CP_VAPOUR
    eps = effectiveness(ua, mass_flow_air * cp_moist)
    temp_drop = eps * (temp_air_in - temp_evap)
    excess = _smooth_positive(
        hum_air_in - hum_ratio_sat(temp_evap, pressure, over_ice=False), WET_TRANSITION
    )
    hum_out = hum_air_in - eps * excess
    cond_rate = mass_flow_air * (hum_air_in - hum_out)
    power_sens = mass_flow_air * (CP_DRY_AIR + hum_out * CP_VAPOUR) * temp_drop
    power_lat = cond_rate * (H_FG_0 + CP_VAPOUR * temp_air_in - CP_WATER * temp_evap)
    return power_sens, power_lat, cond_rate


def _smooth_positive(x, width):
    """Softplus: max(x, 0) with its corner rounded over ``width`` (exact to 1e-300 beyond)."""
    return width * np.logaddexp(0.0, np.asarray(x, dtype=float) / width)
