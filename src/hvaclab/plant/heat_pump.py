r"""
The variable-speed split heat pump: parameters and the steady cooling cycle.

The quasi-steady vapour-compression cycle is solved from physics: for a compressor speed,
room air state and outdoor temperature, the evaporating and condensing temperatures are those
at which the compressor's refrigerant flow times the enthalpy differences equals what the
coils transfer to and from the air (:mod:`hvaclab.plant.heat_exchanger`). Refrigerant
properties come from CoolProp (:mod:`hvaclab.plant.refrigerant`), the compressor from
:mod:`hvaclab.plant.compressor`. The solver is a damped Newton iteration vectorised over any
number of operating points, so a whole performance map (85 000 points) solves in about 2.6 s
of CPU time.

The time-stepping plant never calls this solver: it interpolates a
:class:`~hvaclab.plant.performance_map.PerformanceMap` built from it once. The solver reads only
the unit's :class:`CycleParams` (``HeatPumpParams.cycle``), which therefore key that map.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Collection
from dataclasses import dataclass

import numpy as np

from hvaclab.errors import ConfigError, SolverError
from hvaclab.plant import compressor, heat_exchanger
from hvaclab.plant.newton import newton2, remember_last
from hvaclab.plant.refrigerant import REFRIGERANTS, cycle_properties
from hvaclab.psychro import P_STANDARD, density_dry_air

#: Speed command below which the unit is off: half the minimum, so that a command is rounded
#: to the nearer of "off" and "minimum speed". [-]
_OFF_FRACTION_OF_MIN = 0.5


@dataclass(frozen=True)
class HeatPumpParams:
    """
    Parameters of a variable-speed split heat pump (reversible air conditioner).

    The defaults describe an 8 kW-class R410A inverter unit with a rotary compressor: at full
    speed, 35 °C outdoors and 27 °C / 50 % indoors it delivers about 8 kW of cooling for about
    2.3 kW of electrical input. Every field is validated on construction (:class:`ConfigError`).
    """

    refrigerant: str = "R410A"
    """Refrigerant, ``"R410A"`` or ``"R32"``."""
    displacement: float = 13.0e-6
    """Swept volume per revolution. [m3]"""
    speed_min: float = 30.0
    """Minimum compressor speed (command 0.23). [rps]"""
    speed_max: float = 120.0
    """Maximum compressor speed (command 1). [rps]"""
    superheat: float = 5.0
    """Suction superheat held by the expansion valve. [K]"""
    subcooling: float = 5.0
    """Condenser-outlet subcooling. [K]"""
    eta_vol_at_min: float = 0.85
    """Volumetric efficiency at minimum speed and the design pressure ratio. [-]

    Calibrated (``benchmarks/calibrate_compressor.py``) against six NEEP-listed variable-speed
    units (:mod:`hvaclab.sizing.sources`): the middle of the 0.74-0.92 that the rolling-piston
    correlation of ACHP (CenterHighPerformanceBuildingsPurdue/ACHP,
    ``Compressor_VariableSpeed_HitachiRotary.py``) gives at 30 rps; it was 0.92."""
    eta_vol_at_max: float = 0.82
    """Volumetric efficiency at maximum speed and the design pressure ratio. [-]"""
    clearance: float = 0.04
    """Clearance-volume ratio (re-expansion loss as the pressure ratio rises). [-]"""
    eta_is_at_min: float = 0.763
    """Isentropic efficiency at minimum speed and the design pressure ratio. [-]

    With the motor's, the overall efficiency at minimum speed is 0.92 of that at maximum (it
    was 1.04: rising toward low speed, against the same correlation's 0.85-1.00); the value that
    fits the sources' part-load COP best with ``eta_vol_at_min`` 0.85 (it was 0.86)."""
    eta_is_at_max: float = 0.72
    """Isentropic efficiency at maximum speed and the design pressure ratio. [-]"""
    pressure_ratio_design: float = 2.6
    """Built-in pressure ratio at which the isentropic efficiency peaks. [-]"""
    ratio_penalty: float = 0.15
    """Fall of isentropic efficiency per (ln of the ratio's departure from design)^2. [-]"""
    eta_motor_at_min: float = 0.80
    """Efficiency of motor and inverter together at minimum speed. [-]"""
    eta_motor_at_max: float = 0.92
    """Efficiency of motor and inverter together at maximum speed. [-]"""
    ua_evap: float = 620.0
    """Indoor-coil conductance at nominal indoor air flow. [W/K]"""
    ua_cond: float = 1600.0
    """Outdoor-coil conductance at nominal outdoor air flow. [W/K]"""
    airflow_in: float = 0.42
    """Nominal (maximum-speed) indoor air flow. [m3/s]"""
    airflow_out: float = 0.95
    """Nominal (maximum-speed) outdoor air flow. [m3/s]"""
    airflow_min_fraction: float = 0.55
    """Air flow of both fans at minimum compressor speed, as a fraction of nominal. [-]"""
    power_fan_in: float = 55.0
    """Indoor fan electrical power at nominal air flow. [W]"""
    power_fan_out: float = 95.0
    """Outdoor fan electrical power at nominal air flow. [W]"""
    power_controls: float = 8.0
    """Control board and inverter standby, drawn at all times, running or not. [W]"""
    command_min: float = 0.23
    """Smallest running command (minimum speed over maximum speed, 30/120 rounded). [-]"""
    speed_ramp: float = 1.5
    """Largest rate of change of the compressor speed while running. [rps/s]"""
    tau_evap: float = 60.0
    """Time constant of the indoor coil's delivered capacity (coil mass, charge): alone, Cd 0.20
    at EN 14825's point D, inside the 0.11 (cooling) to 0.26 (heating) measured on a field heat
    pump (ASHRAE Trans. 91(2B), 1985); EnergyPlus suggests 45 s for the latent capacity. [s]"""
    tau_cond: float = 90.0
    """Time constant of the outdoor coil's heat rejection. [s]"""
    min_off_time: float = 180.0
    """Anti-short-cycle delay: a stopped compressor restarts no sooner than this. [s]"""
    migration_loss: float = 0.165
    """Share of the capacity missing at a start after a long off period: the charge migrated to
    the coldest part (compressor shell, accumulator; Mulroy and Didion 1985) until pumped back.
    0.165 costs the 6/24 min cyclic test 5 % of its COP, as measured on a split heat pump
    ("Dynamic characteristics of an air-to-water heat-pump system", UK cyclic tests). [-]"""
    tau_migration: float = 900.0
    """Time constant of the migration while the compressor is stopped (assumed: most of it
    within the cyclic test's 24 min off, where Mulroy and Didion weighed it). [s]"""
    tau_pumpback: float = 120.0
    """Time constant of pumping the migrated charge back after a start: the slow one of the two
    exponentials Kim and Bullard (2001) fit to a split unit's start-up (assumed 2 tau_evap). [s]"""
    coil_water_max: float = 0.9
    """Condensate the indoor coil holds before it drains (Henderson's t_wet 1000 s times the
    2.2 kW latent capacity at 26.7/19.4 °C, 35 °C, full speed, over h_fg); 0 disables. [kg]"""
    coil_dry_time: float = 1333.0
    """Time a full indoor coil takes to dry with its fan at nominal flow: 2 t_wet / gamma with
    Henderson's gamma 1.5, the initial evaporation rate over the latent capacity. [s]"""
    fan_off_delay: float = 60.0
    """Time the indoor fan runs on, at minimum flow, after the compressor stops (EnergyPlus's
    default fan delay; 0: it stops with the compressor). [s]"""
    temp_cond_min: float = 25.0
    """Head-pressure control: the outdoor fan slows to keep condensing at least this warm. [°C]"""
    pressure_ratio_min: float = 1.5
    """Head-pressure control: the smallest pressure ratio the unit runs at (the expansion
    valve needs a pressure difference; rotary compressors a minimum lift). [-]"""
    frost_airflow_loss: float = 0.35
    """Share of the outdoor coil's air flow that frost has blocked when a defrost starts. [-]"""
    reversible: bool = True
    """Whether the unit heats: a four-way valve reverses the cycle (``False``: cooling only)."""
    frost_mass_defrost: float = 1.2
    """Frost on the outdoor coil at which a (demand) defrost starts. [kg]"""
    defrost_speed: float = 120.0
    """Compressor speed during a reverse-cycle defrost (inverter units defrost at full speed
    to keep the defrost short). [rps]"""
    defrost_indoor_fan: bool = False
    """Whether the indoor fan runs during a defrost, blowing the reversed cycle's cold into the
    room (a ducted system, its back-up heater covering it). ``False``: it stops, as a ductless
    split's does (no cold draught); the frost is then melted by the compressor's power and the
    heat the coils had stored, and takes longer."""
    defrost_time_max: float = 600.0
    """Longest defrost: it ends then even if frost is left. [s]"""
    defrost_end_temp: float = 10.0
    """Outdoor-coil temperature at which a defrost ends, the frost melted. [°C]"""
    coil_heat_capacity_out: float = 9000.0
    """Heat capacity of the outdoor coil's metal, warmed by a defrost. [J/K]"""
    ua_frost_melt: float = 40.0
    """Conductance from outdoor air to frost on a coil whose fan is still (frost melting in
    air above 0 °C) and from the coil to the air during a defrost. [W/K]"""
    power_crankcase: float = 25.0
    """Crankcase heater, on while the compressor is stopped in cold weather. [W]"""
    temp_crankcase_on: float = 5.0
    """Outdoor temperature below which the crankcase heater runs. [°C]"""
    temp_out_heat_min: float = -20.0
    """Operating limit in heating: below this outdoor temperature the unit stops. [°C]"""
    temp_out_heat_max: float = 24.0
    """Operating limit in heating: above this outdoor temperature the unit stops. [°C]"""

    def __post_init__(self):
        _check(self, [f.name for f in dataclasses.fields(self)])
        if self.command_min >= 1.0:
            raise ConfigError(
                f"heat_pump.command_min = {self.command_min} leaves no modulation range: it "
                "must be below 1 (the command at speed_min)"
            )

    @property
    def cycle(self) -> CycleParams:
        """
        The fields the refrigerant-cycle solver reads (:class:`CycleParams`).

        What the performance map is built from and cached by.
        """
        return CycleParams(**{name: getattr(self, name) for name in CYCLE_FIELDS})

    def replace(self, **changes) -> HeatPumpParams:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class CycleParams:
    """
    The unit's parameters that the refrigerant-cycle solver reads.

    Those of :func:`solve_cycle`, its compressor and coils: they alone fix the steady cycle, so the
    performance map is built from them and cached by them
    (:func:`~hvaclab.plant.performance_map.performance_map`).

    Take it from a unit: ``HeatPumpParams(...).cycle``. Each field is the
    :class:`HeatPumpParams` field of the same name, with its unit and range; the others (fan
    powers, controls, smallest command, ramp, coil time constants, anti-short-cycle delay)
    act only in the time loop and the electrical balance, and changing them reuses the map.
    """

    refrigerant: str
    displacement: float
    speed_min: float
    speed_max: float
    superheat: float
    subcooling: float
    eta_vol_at_min: float
    eta_vol_at_max: float
    clearance: float
    eta_is_at_min: float
    eta_is_at_max: float
    pressure_ratio_design: float
    ratio_penalty: float
    eta_motor_at_min: float
    eta_motor_at_max: float
    ua_evap: float
    ua_cond: float
    airflow_in: float
    airflow_out: float
    airflow_min_fraction: float
    temp_cond_min: float
    pressure_ratio_min: float
    frost_airflow_loss: float

    def __post_init__(self):
        _check(self, CYCLE_FIELDS)


#: The :class:`HeatPumpParams` fields the cycle solver reads, in order.
CYCLE_FIELDS = tuple(f.name for f in dataclasses.fields(CycleParams))

#: Accepted range of each numeric unit parameter, in the order they are checked.
_RANGES = {
    "displacement": (1e-6, 1e-4),
    "speed_min": (1.0, 200.0),
    "speed_max": (1.0, 300.0),
    "superheat": (0.0, 20.0),
    "subcooling": (0.0, 20.0),
    "eta_vol_at_min": (0.3, 1.0),
    "eta_vol_at_max": (0.3, 1.0),
    "clearance": (0.0, 0.2),
    "eta_is_at_min": (0.2, 1.0),
    "eta_is_at_max": (0.2, 1.0),
    "pressure_ratio_design": (1.2, 10.0),
    "ratio_penalty": (0.0, 1.0),
    "eta_motor_at_min": (0.3, 1.0),
    "eta_motor_at_max": (0.3, 1.0),
    "ua_evap": (10.0, 1e5),
    "ua_cond": (10.0, 1e5),
    "airflow_in": (0.01, 20.0),
    "airflow_out": (0.01, 50.0),
    "airflow_min_fraction": (0.1, 1.0),
    "power_fan_in": (0.0, 5e3),
    "power_fan_out": (0.0, 1e4),
    "power_controls": (0.0, 500.0),
    "command_min": (0.01, 1.0),
    "speed_ramp": (0.01, 1e3),
    "tau_evap": (1.0, 3600.0),
    "tau_cond": (1.0, 3600.0),
    "min_off_time": (0.0, 3600.0),
    "migration_loss": (0.0, 0.9),
    "tau_migration": (1.0, 86400.0),
    "tau_pumpback": (1.0, 3600.0),
    "coil_water_max": (0.0, 50.0),
    "coil_dry_time": (10.0, 86400.0),
    "fan_off_delay": (0.0, 86400.0),
    "temp_cond_min": (0.0, 50.0),
    "pressure_ratio_min": (1.0, 4.0),
    "frost_airflow_loss": (0.0, 0.9),
    "frost_mass_defrost": (0.01, 50.0),
    "defrost_speed": (1.0, 300.0),
    "defrost_time_max": (30.0, 3600.0),
    "defrost_end_temp": (0.5, 30.0),
    "coil_heat_capacity_out": (0.0, 1e6),
    "ua_frost_melt": (0.0, 1e4),
    "power_crankcase": (0.0, 500.0),
    "temp_crankcase_on": (-30.0, 30.0),
    "temp_out_heat_min": (-40.0, 10.0),
    "temp_out_heat_max": (5.0, 40.0),
}


def _check(params: HeatPumpParams | CycleParams, names: Collection[str]) -> None:
    """Validate the fields ``names`` of a unit's parameters (:class:`ConfigError`)."""
    if "refrigerant" in names and params.refrigerant not in REFRIGERANTS:
        raise ConfigError(
            f"heat_pump.refrigerant {params.refrigerant!r} is unknown; "
            f"expected one of {sorted(REFRIGERANTS)}"
        )
    for name, (lo, hi) in _RANGES.items():
        if name not in names:
            continue
        value = getattr(params, name)
        if not isinstance(value, int | float) or not np.isfinite(value):
            raise ConfigError(f"heat_pump.{name} must be a finite number, got {value!r}")
        if not lo <= value <= hi:
            raise ConfigError(f"heat_pump.{name} = {value} is outside {lo}..{hi}")
    if "reversible" in names:
        for flag in ("reversible", "defrost_indoor_fan"):
            value = getattr(params, flag, True)
            if not isinstance(value, bool):
                raise ConfigError(f"heat_pump.{flag} must be true or false, got {value!r}")
        low = getattr(params, "temp_out_heat_min", 0.0)
        high = getattr(params, "temp_out_heat_max", 1.0)
        if low >= high:
            raise ConfigError(
                f"heat_pump.temp_out_heat_min ({low}) must be below temp_out_heat_max ({high})"
            )
        defrost = getattr(params, "defrost_speed", params.speed_min)
        if not params.speed_min <= defrost <= params.speed_max:
            raise ConfigError(
                f"heat_pump.defrost_speed = {defrost} is outside speed_min..speed_max "
                f"({params.speed_min}..{params.speed_max})"
            )
    if params.speed_min >= params.speed_max:
        raise ConfigError(
            f"heat_pump.speed_min ({params.speed_min}) must be below "
            f"speed_max ({params.speed_max})"
        )


def command_to_speed(command, params: HeatPumpParams):
    """
    Compressor speed the unit runs at for a command.

    Parameters
    ----------
    command : float or array
        Normalised speed command in [0, 1]. [-]
    params : HeatPumpParams
        Uses ``command_min``, ``speed_min`` and ``speed_max``.

    Returns
    -------
    float or array
        Target speed; 0 means off. [rps]

    Notes
    -----
    The feasible set is {0} U [command_min, 1], mapped linearly onto
    [speed_min, speed_max]: the study's 0.23 is its minimum speed of 30 rps and 1 its maximum
    of 120 rps (0.23 x 120 would be 27.6 rps, below the compressor's minimum). A command in
    (0, command_min) is rounded to the nearer feasible state: below half of ``command_min`` the
    unit stays off, above it runs at minimum speed. A controller that wants less than minimum
    capacity must cycle.
    """
    if isinstance(command, float):  # the time loop's case: skip numpy's per-call overhead
        if command < _OFF_FRACTION_OF_MIN * params.command_min:
            return 0.0
        return params.speed_min + _speed_per_command(params) * max(
            command - params.command_min, 0.0
        )
    u = np.asarray(command, dtype=float)
    running = u >= _OFF_FRACTION_OF_MIN * params.command_min
    speed = np.where(
        running,
        params.speed_min + _speed_per_command(params) * np.maximum(u - params.command_min, 0.0),
        0.0,
    )
    return speed if speed.ndim else float(speed)


def _speed_per_command(params: HeatPumpParams) -> float:
    return (params.speed_max - params.speed_min) / (1.0 - params.command_min)


def speed_to_command(speed, params: HeatPumpParams):
    """
    The command that asks for a speed (inverse of :func:`command_to_speed`; 0 for off).

    Parameters
    ----------
    speed : float or array
        Compressor speed; 0 means off. [rps]
    params : HeatPumpParams

    Returns
    -------
    float or array
        Command in {0} U [command_min, 1]. [-]
    """
    if isinstance(speed, float):  # a scalar, as observations ask: skip numpy
        if speed <= 0.0:
            return 0.0
        return params.command_min + (speed - params.speed_min) / _speed_per_command(params)
    n = np.asarray(speed, dtype=float)
    u = params.command_min + (n - params.speed_min) / _speed_per_command(params)
    result = np.where(n > 0.0, u, 0.0)
    return result if result.ndim else float(result)


def airflow_fraction(speed, params: HeatPumpParams | CycleParams):
    """
    Fan air flow as a fraction of nominal at a compressor speed (linear from the minimum).

    Parameters
    ----------
    speed : float or array
        Compressor speed (at least ``speed_min``). [rps]
    params : HeatPumpParams or CycleParams
        Uses ``airflow_min_fraction``, ``speed_min``, ``speed_max``.

    Returns
    -------
    float or array
        Air-flow fraction of both fans. [-]
    """
    x = np.clip(compressor.speed_fraction(speed, params.speed_min, params.speed_max), 0.0, 1.0)
    return params.airflow_min_fraction + (1.0 - params.airflow_min_fraction) * x


def fan_power(speed, params: HeatPumpParams, fan_out_fraction=1.0):
    """
    Electrical power of the indoor and outdoor fans (zero when the compressor is off).

    Parameters
    ----------
    speed : float or array
        Compressor speed; 0 means off. [rps]
    params : HeatPumpParams
        Fan nominal powers and the air-flow schedule.
    fan_out_fraction : float or array, default 1
        Outdoor fan flow relative to its schedule (below 1 under head-pressure control). [-]

    Returns
    -------
    float or array
        Fan power, cubic in air flow (fan affinity law). [W]
    """
    if isinstance(speed, float) and isinstance(fan_out_fraction, float):  # skip numpy
        if speed <= 0.0:
            return 0.0
        x = min(max((speed - params.speed_min) / (params.speed_max - params.speed_min), 0.0), 1.0)
        frac = params.airflow_min_fraction + (1.0 - params.airflow_min_fraction) * x
        out = frac * fan_out_fraction
        return params.power_fan_in * frac**3 + params.power_fan_out * out**3
    speed = np.asarray(speed, dtype=float)
    fraction = airflow_fraction(np.maximum(speed, params.speed_min), params)
    outdoor = fraction * np.asarray(fan_out_fraction, dtype=float)
    power = params.power_fan_in * fraction**3 + params.power_fan_out * outdoor**3
    result = np.where(speed > 0.0, power, 0.0)
    return result if result.ndim else float(result)


def crankcase_power(speed_rps, temp_out, params: HeatPumpParams):
    """
    The crankcase heater's power: on while the compressor is stopped in cold weather [W].

    Parameters
    ----------
    speed_rps : float or array
        Compressor speed, 0 when stopped. [rps]
    temp_out : float or array
        Outdoor temperature. [°C]
    params : HeatPumpParams
        Uses ``power_crankcase`` and ``temp_crankcase_on``.
    """
    if isinstance(speed_rps, float) and isinstance(temp_out, float):  # skip numpy
        stopped_cold = speed_rps <= 0.0 and temp_out < params.temp_crankcase_on
        return params.power_crankcase if stopped_cold else 0.0
    on = (np.asarray(speed_rps) <= 0.0) & (np.asarray(temp_out) < params.temp_crankcase_on)
    result = np.where(on, params.power_crankcase, 0.0)
    return result if result.ndim else float(result)


def physical_compressor(params: HeatPumpParams | CycleParams):
    """
    The physically based compressor of :mod:`hvaclab.plant.compressor` as a cycle component.

    Parameters
    ----------
    params : HeatPumpParams or CycleParams
        Displacement and efficiency parameters.

    Returns
    -------
    callable
        ``f(speed [rps], temp_evap [°C], temp_cond [°C], props) -> (mass_flow [kg/s],
        power [W])``, vectorised.
    """

    def model(speed, temp_evap, temp_cond, props):
        ratio = props.pressure_sat(temp_cond) / props.pressure_sat(temp_evap)
        h_suc = props.enthalpy_suction(temp_evap)
        flow = compressor.mass_flow(speed, props.density_suction(temp_evap), ratio, params)
        work = props.enthalpy_discharge_isentropic(temp_evap, temp_cond) - h_suc
        return flow, compressor.electric_power(flow, work, speed, ratio, params)

    return model


#: Humidity ratio assumed for the outdoor air crossing the condenser (its effect on the dry
#: coil is below 0.2 %). [kg/kg]
_HUM_RATIO_CONDENSER = 0.010


def solve_cycle(
    params: HeatPumpParams | CycleParams,
    speed,
    temp_in,
    hum_in,
    temp_out,
    pressure: float = P_STANDARD,
    *,
    compressor=None,
    tol: float = 1e-8,
    max_iter: int = 60,
) -> dict[str, np.ndarray]:
    r"""
    Steady state of the refrigerant cycle at one or many operating points.

    Parameters
    ----------
    params : HeatPumpParams or CycleParams
        The unit; only its :class:`CycleParams` fields are read.
    speed : float or array
        Compressor speed, within [speed_min, speed_max]. [rps]
    temp_in : float or array
        Room air temperature entering the indoor coil. [°C]
    hum_in : float or array
        Humidity ratio of the room air. [kg/kg]
    temp_out : float or array
        Outdoor air temperature entering the outdoor coil. [°C]
    pressure : float, default 101325
        Barometric pressure at the site. [Pa]
    compressor : callable, optional
        ``compressor(speed, temp_evap, temp_cond, props) -> (mass_flow [kg/s], power [W])``
        on arrays; ``props`` is the :class:`~hvaclab.plant.refrigerant.CycleProperties`. The
        default is the physical compressor of :mod:`hvaclab.plant.compressor`
        (:func:`physical_compressor`); :mod:`hvaclab.sizing` passes a manufacturer map.
    tol : float
        Convergence tolerance on both saturation temperatures. [K]
    max_iter : int
        Iteration limit.

    Returns
    -------
    dict of arrays
        ``temp_evap``, ``temp_cond`` [°C]; ``mass_flow`` [kg/s]; ``power_comp``,
        ``power_sens``, ``power_lat``, ``power_cool`` (= sens + lat), ``power_cond``
        (= cool + comp) [W]; ``cond_rate`` [kg/s]; ``pressure_ratio`` [-]. Arrays broadcast
        from the inputs.

    Raises
    ------
    SolverError
        If some point does not converge (for example a condensing temperature that would
        exceed the refrigerant's table range, i.e. the high-pressure limit).

    Notes
    -----
    Unknowns :math:`T_e, T_c`; equations
    :math:`\dot m (h_1 - h_4) = \dot Q_{e,air}(T_e)` and
    :math:`\dot m (h_1 - h_4) + P_{comp} = \dot Q_{c,air}(T_c)` with
    :math:`\dot m = \eta_v \rho_1 V_d N` and
    :math:`P_{comp} = \dot m (h_{2s} - h_1) / (\eta_{is} \eta_{motor})`. The Jacobian is taken
    by forward differences; steps are limited to 4 K.
    """
    props = cycle_properties(params.refrigerant, params.superheat, params.subcooling)
    speed, temp_in, hum_in, temp_out = np.broadcast_arrays(
        *(np.asarray(v, dtype=float) for v in (speed, temp_in, hum_in, temp_out))
    )
    shape = speed.shape
    speed, temp_in, hum_in, temp_out = (v.ravel() for v in (speed, temp_in, hum_in, temp_out))

    flow_fraction = airflow_fraction(speed, params)
    air_in = params.airflow_in * flow_fraction * density_dry_air(temp_in, hum_in, pressure)
    air_out = (
        params.airflow_out
        * flow_fraction
        * density_dry_air(temp_out, _HUM_RATIO_CONDENSER, pressure)
    )
    ua_in = params.ua_evap * flow_fraction**heat_exchanger.UA_FLOW_EXPONENT
    ua_out = params.ua_cond * flow_fraction**heat_exchanger.UA_FLOW_EXPONENT
    temp_cond_max = props.temp_cond_max

    compressor_model = compressor if compressor is not None else physical_compressor(params)

    @remember_last
    def evaporator_duty(te, index):
        sens, lat, _ = heat_exchanger.evaporator_heat(
            te, temp_in[index], hum_in[index], ua_in[index], air_in[index], pressure
        )
        return sens, lat

    def residuals(te, tc, fan_out, index):
        q_evap, power, _, _ = refrigerant_side_at(te, tc, index)
        sens, lat = evaporator_duty(te, index)  # the same te for the derivative in tc
        ua = ua_out[index] * fan_out**heat_exchanger.UA_FLOW_EXPONENT
        rej = heat_exchanger.condenser_heat(tc, temp_out[index], ua, air_out[index] * fan_out)
        scale = 1e-3  # work in kW so the Jacobian is well scaled
        return (q_evap - sens - lat) * scale, (q_evap + power - rej) * scale

    def refrigerant_side_at(te, tc, index):
        ratio = props.pressure_sat(tc) / props.pressure_sat(te)
        flow, power = compressor_model(speed[index], te, tc, props)
        q_evap = flow * (props.enthalpy_suction(te) - props.enthalpy_liquid(tc))
        return q_evap, power, flow, ratio

    everywhere = np.arange(speed.size)
    # Pass 1: outdoor fan at its scheduled flow; unknowns (T_e, T_c).
    te, tc, ok = newton2(
        lambda x, y, idx: residuals(x, y, 1.0, everywhere[idx]),
        temp_in - 15.0,
        np.maximum(np.minimum(temp_out + 12.0, temp_cond_max - 1.0), params.temp_cond_min),
        (temp_in - 45.0, temp_in - 0.05),
        (temp_out + 0.05, np.full_like(temp_out, temp_cond_max)),
        tol,
        max_iter,
    )
    ok &= tc < temp_cond_max
    fan_out = np.ones_like(te)

    def head_pressure_floor(te):
        # Low-ambient control holds the condensing temperature at least at temp_cond_min and
        # the pressure ratio at least at pressure_ratio_min.
        floor = props.temp_sat(params.pressure_ratio_min * props.pressure_sat(te))
        return np.maximum(floor, params.temp_cond_min)

    # Pass 2, head-pressure control: where the condensing temperature would fall below its
    # floor (cool outdoor air), the outdoor fan slows to hold it there; unknowns
    # (T_e, outdoor fan fraction).
    low = (~ok) | (tc < head_pressure_floor(te) - 1e-9)
    if low.any():
        idx = np.flatnonzero(low)
        te2, fan2, ok2 = newton2(
            lambda x, y, sub: residuals(x, head_pressure_floor(x), y, idx[sub]),
            np.where(ok[idx], te[idx], temp_in[idx] - 15.0),  # pass 1 is a good start
            np.full(idx.size, 0.8),
            (temp_in[idx] - 45.0, temp_in[idx] - 0.05),
            (np.full(idx.size, 1e-3), np.full(idx.size, 1.0)),
            tol,
            max_iter,
            step_limit=(4.0, 0.2),
        )
        te[idx], tc[idx], fan_out[idx] = te2, head_pressure_floor(te2), fan2
        ok[idx] = ok2
    if not ok.all():
        i = int(np.flatnonzero(~ok)[0])
        raise SolverError(
            f"refrigerant cycle has no steady state at speed {speed[i]:.1f} rps, "
            f"indoor {temp_in[i]:.1f} °C / {1000 * hum_in[i]:.1f} g/kg, outdoor "
            f"{temp_out[i]:.1f} °C (iteration ended at evaporating {te[i]:.1f} °C, condensing "
            f"{tc[i]:.1f} °C; table limit {temp_cond_max:.1f} °C)"
        )

    q_evap, power, flow, ratio = refrigerant_side_at(te, tc, everywhere)
    sens, lat, cond = heat_exchanger.evaporator_heat(te, temp_in, hum_in, ua_in, air_in, pressure)
    # Report the refrigerant-side duty split in the air side's proportions so that
    # power_cool = sens + lat and power_cond = power_cool + power_comp hold exactly.
    share = sens / (sens + lat)
    out = {
        "temp_evap": te,
        "temp_cond": tc,
        "mass_flow": flow,
        "pressure_ratio": ratio,
        "power_comp": power,
        "power_sens": q_evap * share,
        "power_lat": q_evap * (1.0 - share),
        "power_cool": q_evap,
        "power_cond": q_evap + power,
        "cond_rate": cond * (q_evap / (sens + lat)),
        "fan_out_fraction": fan_out,
    }
    return {name: value.reshape(shape) for name, value in out.items()}
