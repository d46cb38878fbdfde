r"""
The degradation coefficient of on-off cycling, measured on the dynamic plant.

EN 14825 rates a unit that cycles below its smallest capacity with
:math:`EER_{bin} = EER_d\,(1 - C_d\,(1 - CR))` (and :math:`COP_{bin}` with :math:`C_{dh}` in
heating), :math:`C_d` = 0.25 unless measured. The measurement is the cyclic test of AHRI 210/240
and ASHRAE 116 (DOE 10 CFR 430 appendix M, tests C and D): the compressor 6 min on and 24 min
off at fixed indoor and outdoor conditions, beside the steady test at the same conditions, and

.. math::

    C_d = \frac{1 - EER_{cyc} / EER_{ss}}{1 - CLF}, \qquad
    CLF = \frac{Q_{cyc}}{Q_{ss}\,\tau_{cyc}}

with :math:`Q_{cyc}` and the electrical energy of :math:`EER_{cyc}` integrated over one whole
cycle (the indoor fan's delay after the stop, the coils' tails and the start-up included) and
:math:`\tau_{cyc}` its length. :func:`degradation_coefficient` runs both tests on
:class:`~hvaclab.plant.plant.Plant` in a test room (a house of very large heat and moisture
capacity and a tight envelope, so that the indoor state stays at the test's), at the unit's
minimum speed, at EN 14825's part-load point D, where a variable-speed unit cycles: 20 °C
outdoors and 27 °C / 19 °C wet bulb indoors in cooling; 12 °C / 11 °C wet bulb outdoors and
20 °C indoors in heating (average climate). The electrical energy is the compressor's and the
fans'; the controls' standby and the crankcase heater are rated by EN 14825 in their own modes
(:math:`P_{TO}`, :math:`P_{SB}`, :math:`P_{CK}`), not in :math:`C_d`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import pandas as pd

from hvaclab.errors import ConfigError
from hvaclab.plant.heat_pump import HeatPumpParams
from hvaclab.plant.house import HouseParams
from hvaclab.plant.plant import Plant
from hvaclab.plant.state import PlantState
from hvaclab.sizing.reference import hum_ratio_from_wet_bulb
from hvaclab.sizing.seer import CD_DEFAULT, TEMP_IN, TEMP_WB_IN
from hvaclab.weather import Weather

#: The cyclic test's compressor on and off times (AHRI 210/240 test D, ASHRAE 116). [s]
TIME_ON, TIME_OFF = 360.0, 1440.0
#: Cycles run before the one measured (the first starts after a long off period). [-]
CYCLES_BEFORE = 3
#: Steady running before the steady test's last ``STEADY_WINDOW`` is averaged. [s]
STEADY_TIME, STEADY_WINDOW = 3600.0, 600.0
#: Default degradation coefficient in heating (EN 14825, air-to-air units). [-]
CDH_DEFAULT = 0.25


@dataclass(frozen=True)
class CyclicTest:
    """The conditions of a cyclic test: indoor and outdoor air (dry bulb and wet bulb)."""

    mode: str
    """``"cool"`` or ``"heat"``."""
    temp_in: float
    """Indoor dry bulb. [°C]"""
    temp_wb_in: float
    """Indoor wet bulb. [°C]"""
    temp_out: float
    """Outdoor dry bulb. [°C]"""
    temp_wb_out: float
    """Outdoor wet bulb. [°C]"""


#: EN 14825's point D in cooling (20 °C outdoors; indoor 27 °C / 19 °C wet bulb) and in heating
#: for the average climate (12 °C / 11 °C wet bulb outdoors, 20 °C / 15 °C wet bulb indoors).
TESTS = {
    "cool": CyclicTest("cool", TEMP_IN, TEMP_WB_IN, 20.0, 15.0),
    "heat": CyclicTest("heat", 20.0, 15.0, 12.0, 11.0),
}
#: The defaults EN 14825 puts beside the measured coefficients. [-]
DEFAULTS = {"cool": CD_DEFAULT, "heat": CDH_DEFAULT}


def calorimeter_room(temp: float) -> HouseParams:
    """
    A house that holds its indoor state through a cyclic test, as a test room's controls do.

    The largest floor area and furniture and moisture capacities :class:`HouseParams` accepts
    (1 GJ/K on the air node), no windows, the tightest envelope, no gains and the ground at the
    room's temperature: over the tests the room air moves by a few hundredths of a kelvin.

    Parameters
    ----------
    temp : float
        The room's temperature (and the ground's). [°C]
    """
    return HouseParams(
        floor_area=5000.0,
        window_area_south=0.0,
        window_area_east=0.0,
        window_area_west=0.0,
        window_area_north=0.0,
        u_wall=0.05,
        u_roof=0.05,
        u_floor=0.0,
        thermal_bridges=0.0,
        air_changes=0.05,
        furniture_capacity=200e3,
        internal_gains=0.0,
        moisture_gains=0.0,
        moisture_capacity=50.0,
        temp_ground=temp,
    )


def constant_weather(test: CyclicTest, seconds: float) -> Weather:
    """
    Constant outdoor conditions for ``seconds`` (hourly stamps, no sun).

    The outdoor humidity ratio is the indoor one, so that ventilation leaves the room's as it
    is; the outdoor coil sees the outdoor wet bulb through the heating map's relative humidity
    only in heating, where the two are the same air.

    Parameters
    ----------
    test : CyclicTest
    seconds : float
        Length of the period. [s]
    """
    hours = int(np.ceil(seconds / 3600.0)) + 1
    index = pd.date_range("2001-06-01", periods=hours, freq="h", tz="UTC")
    wet = (
        (test.temp_out, test.temp_wb_out)
        if test.mode == "heat"
        else (test.temp_in, test.temp_wb_in)
    )
    data = pd.DataFrame(
        {
            "temp_out": test.temp_out,
            "hum_ratio_out": hum_ratio_from_wet_bulb(*wet),
            "pressure": 101325.0,
            "ghi": 0.0,
            "dni": 0.0,
            "dhi": 0.0,
        },
        index=index,
    )
    return Weather(data, f"cyclic test ({test.mode})", 45.0, 0.0, 0.0, "constant test conditions")


@dataclass(frozen=True)
class DegradationResult:
    """A cyclic test on the plant and the degradation coefficient it gives."""

    mode: str
    """``"cool"`` or ``"heat"``."""
    cd: float
    """The degradation coefficient. [-]"""
    cd_default: float
    """EN 14825's default beside it. [-]"""
    clf: float
    """Cooling (heating) load factor of the cyclic test. [-]"""
    plf: float
    """Part-load factor, the cyclic over the steady efficiency. [-]"""
    efficiency_steady: float
    """EER (COP) of the steady test. [-]"""
    efficiency_cyclic: float
    """EER (COP) of the cyclic test. [-]"""
    capacity_steady: float
    """Capacity of the steady test. [W]"""
    test: CyclicTest
    """The conditions."""


def degradation_coefficient(
    heat_pump: HeatPumpParams | None = None,
    mode: str = "cool",
    *,
    test: CyclicTest | None = None,
    dt: float = 10.0,
) -> DegradationResult:
    """
    EN 14825's degradation coefficient :math:`C_d` (:math:`C_{dh}` in heating) of the plant.

    Parameters
    ----------
    heat_pump : HeatPumpParams, optional
        The unit (default: the default unit).
    mode : {"cool", "heat"}
        Which coefficient.
    test : CyclicTest, optional
        The conditions (default: EN 14825's point D, :data:`TESTS`).
    dt : float, default 10
        Plant step; it must divide the on and off times. [s]

    Returns
    -------
    DegradationResult

    Raises
    ------
    ConfigError
        For an unknown mode, a step that does not divide the cycle, or a cooling-only unit asked
        for its heating coefficient.
    """
    if mode not in TESTS:
        raise ConfigError(f"mode {mode!r} has no cyclic test; expected one of {sorted(TESTS)}")
    hp = heat_pump if heat_pump is not None else HeatPumpParams()
    test = test if test is not None else TESTS[mode]
    on, off = round(TIME_ON / dt), round(TIME_OFF / dt)
    if not (on * dt == TIME_ON and off * dt == TIME_OFF):
        raise ConfigError(f"dt = {dt} s does not divide the test's {TIME_ON:g} s / {TIME_OFF:g} s")
    cycles = CYCLES_BEFORE + 1
    seconds = max(cycles * (TIME_ON + TIME_OFF), STEADY_TIME)
    hum_in = hum_ratio_from_wet_bulb(test.temp_in, test.temp_wb_in)
    initial = PlantState(
        temp_in=test.temp_in, temp_mass=test.temp_in, hum_ratio_in=hum_in, mode=test.mode
    )
    plant = Plant(
        calorimeter_room(test.temp_in), hp, constant_weather(test, seconds), dt=dt, initial=initial
    )
    command = hp.command_min  # the minimum speed, where a variable-speed unit cycles
    capacity = "power_cool" if test.mode == "cool" else "power_heat"
    # The steady test.
    steady = plant.run(np.full(round(STEADY_TIME / dt), command), partial=True).timeseries
    window = steady.iloc[-round(STEADY_WINDOW / dt) :]
    q_ss = float(window[capacity].mean())
    eff_ss = q_ss / float((window["power_comp"] + window["power_fans"]).mean())
    # The cyclic test: the last of ``cycles`` cycles, from a start to the next.
    one = np.concatenate([np.full(on, command), np.zeros(off)])
    cyclic = plant.run(np.tile(one, cycles), partial=True).timeseries.iloc[-(on + off) :]
    q_cyc = float(cyclic[capacity].sum()) * dt
    e_cyc = float((cyclic["power_comp"] + cyclic["power_fans"]).sum()) * dt
    clf = q_cyc / (q_ss * (TIME_ON + TIME_OFF))
    plf = (q_cyc / e_cyc) / eff_ss
    return DegradationResult(
        mode=test.mode,
        cd=(1.0 - plf) / (1.0 - clf),
        cd_default=DEFAULTS[test.mode],
        clf=clf,
        plf=plf,
        efficiency_steady=eff_ss,
        efficiency_cyclic=q_cyc / e_cyc,
        capacity_steady=q_ss,
        test=test,
    )


def without_cycling_physics(heat_pump: HeatPumpParams) -> HeatPumpParams:
    """
    The unit without refrigerant migration, the coil's water and the indoor fan's delay.

    The plant as it was before they were modelled (the coils' lags and the pressure
    equalisation at a stop remain), for comparison.
    """
    return dataclasses.replace(
        heat_pump, migration_loss=0.0, coil_water_max=0.0, fan_off_delay=0.0
    )
