r"""
Variable-speed rotary compressor: volumetric and overall efficiencies, mass flow and power.

Pure, vectorised functions of the compressor speed and the pressure ratio. The efficiency
trends follow a published pi-group correlation for a rotary R410A compressor (ACHP project):
volumetric efficiency falling from about 0.92 at 30 rps to 0.82 at 120 rps, isentropic
efficiency from about 0.86 to 0.70 over the same range (friction and flow losses grow with
speed). Both fall further away from the design pressure ratio: re-expansion of the clearance
gas lowers the volumetric efficiency as the ratio rises, and under- or over-compression
against the fixed built-in ratio lowers the isentropic efficiency on both sides of it.

References
----------
.. [1] I. H. Bell, ACHP: Air Conditioning Heat Pump model, rotary compressor correlation.
.. [2] ASHRAE Handbook - HVAC Systems and Equipment (2020), ch. 38 Compressors.
"""

from __future__ import annotations

import numpy as np

#: Polytropic exponent of the re-expanding clearance gas (R410A vapour). [-]
RE_EXPANSION_EXPONENT = 1.1


def speed_fraction(speed, speed_min, speed_max):
    """
    Position of a speed between the minimum and the maximum.

    Parameters
    ----------
    speed : float or array
        Compressor speed. [rps]
    speed_min, speed_max : float
        Speed range of the compressor. [rps]

    Returns
    -------
    float or array
        0 at ``speed_min``, 1 at ``speed_max`` (not clipped). [-]
    """
    return (np.asarray(speed, dtype=float) - speed_min) / (speed_max - speed_min)


def volumetric_efficiency(speed, pressure_ratio, params):
    r"""
    Volumetric efficiency of the compressor.

    Parameters
    ----------
    speed : float or array
        Compressor speed. [rps]
    pressure_ratio : float or array
        Discharge over suction pressure. [-]
    params : CycleParams or HeatPumpParams
        Uses ``eta_vol_at_min``, ``eta_vol_at_max`` (at the design pressure ratio),
        ``clearance``, ``pressure_ratio_design``, ``speed_min`` and ``speed_max``.

    Returns
    -------
    float or array
        Ratio of the delivered suction volume to the swept volume. [-]

    Notes
    -----
    :math:`\eta_v = \eta_{v,ref}(N) \frac{1 - c (r^{1/n} - 1)}{1 - c (r_d^{1/n} - 1)}`, the
    clearance re-expansion law scaled so that :math:`\eta_v = \eta_{v,ref}(N)` at the design
    ratio :math:`r_d`; :math:`\eta_{v,ref}` is linear in speed.
    """
    x = speed_fraction(speed, params.speed_min, params.speed_max)
    eta_ref = params.eta_vol_at_min + (params.eta_vol_at_max - params.eta_vol_at_min) * x
    n = RE_EXPANSION_EXPONENT

    def clearance_term(ratio):
        return 1.0 - params.clearance * (np.asarray(ratio, dtype=float) ** (1.0 / n) - 1.0)

    return eta_ref * clearance_term(pressure_ratio) / clearance_term(params.pressure_ratio_design)


def isentropic_efficiency(speed, pressure_ratio, params):
    r"""
    Isentropic efficiency of the compression (shaft work basis).

    Parameters
    ----------
    speed : float or array
        Compressor speed. [rps]
    pressure_ratio : float or array
        Discharge over suction pressure. [-]
    params : CycleParams or HeatPumpParams
        Uses ``eta_is_at_min``, ``eta_is_at_max``, ``ratio_penalty``,
        ``pressure_ratio_design``, ``speed_min`` and ``speed_max``.

    Returns
    -------
    float or array
        Isentropic work over shaft work. [-]

    Notes
    -----
    :math:`\eta_{is} = \eta_{is,ref}(N) \left[1 - k \ln^2(r / r_d)\right]`: a peak at the
    built-in ratio :math:`r_d`, symmetric in :math:`\ln r`, and linear in speed.
    """
    x = speed_fraction(speed, params.speed_min, params.speed_max)
    eta_ref = params.eta_is_at_min + (params.eta_is_at_max - params.eta_is_at_min) * x
    log_ratio = np.log(np.asarray(pressure_ratio, dtype=float) / params.pressure_ratio_design)
    return eta_ref * (1.0 - params.ratio_penalty * log_ratio**2)


def mass_flow(speed, density_suction, pressure_ratio, params):
    r"""
    Refrigerant mass flow delivered by the compressor.

    Parameters
    ----------
    speed : float or array
        Compressor speed. [rps]
    density_suction : float or array
        Density of the gas at the suction port. [kg/m3]
    pressure_ratio : float or array
        Discharge over suction pressure. [-]
    params : CycleParams or HeatPumpParams
        Uses ``displacement`` [m3 per revolution] and the volumetric-efficiency parameters.

    Returns
    -------
    float or array
        Mass flow, :math:`\eta_v \rho_{suc} V_d N`. [kg/s]
    """
    eta_v = volumetric_efficiency(speed, pressure_ratio, params)
    return eta_v * density_suction * params.displacement * np.asarray(speed, dtype=float)


def electric_power(flow, work_isentropic, speed, pressure_ratio, params):
    """
    Electrical power drawn by compressor, motor and inverter.

    Parameters
    ----------
    flow : float or array
        Refrigerant mass flow. [kg/s]
    work_isentropic : float or array
        Isentropic enthalpy rise from suction to discharge pressure. [J/kg]
    speed : float or array
        Compressor speed. [rps]
    pressure_ratio : float or array
        Discharge over suction pressure. [-]
    params : CycleParams or HeatPumpParams
        Uses the motor-and-inverter and the isentropic-efficiency parameters.

    Returns
    -------
    float or array
        Electrical power. [W]

    Notes
    -----
    The compressor is hermetic: the motor and inverter losses heat the refrigerant (the motor
    sits in the gas stream), so all of this power leaves through the condenser.
    """
    eta = isentropic_efficiency(speed, pressure_ratio, params) * motor_efficiency(speed, params)
    return flow * work_isentropic / eta


def motor_efficiency(speed, params):
    """
    Efficiency of the brushless DC motor and its inverter together.

    Parameters
    ----------
    speed : float or array
        Compressor speed. [rps]
    params : CycleParams or HeatPumpParams
        Uses ``eta_motor_at_min``, ``eta_motor_at_max``, ``speed_min``, ``speed_max``.

    Returns
    -------
    float or array
        Shaft power over electrical input, linear in speed: at low speed and light torque the
        fixed (iron, switching, control) losses weigh more. [-]
    """
    x = speed_fraction(speed, params.speed_min, params.speed_max)
    return params.eta_motor_at_min + (params.eta_motor_at_max - params.eta_motor_at_min) * x
