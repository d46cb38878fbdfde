r"""
An independent reference: EnergyPlus's variable-speed DX cooling coil performance curves.

ASHPC (:mod:`hvaclab.sizing.ashpc`) shares the plant's coils, fans and solver, so its agreement
with the plant holds largely by construction. This module shares no code and no model with the
plant: it evaluates the published performance curves of a residential variable-speed split
unit, the ``Coil:Cooling:DX:VariableSpeed`` object of an EnergyPlus example input file, with
EnergyPlus's own equations. It imports only numpy, the standard library, :mod:`hvaclab.errors`
and the neutral psychrometrics of :mod:`hvaclab.psychro` (for the wet-bulb temperature the
curves take).

Source
------
Repository NREL/EnergyPlus, file ``testfiles/HeatPumpVSAS.idf`` at commit
98b3af1f656afe915333d92b0b3f3d077ac960d8 (``Version,24.1;``): object
``Coil:Cooling:DX:VariableSpeed`` named ``Heat Pump ACDXCoil 1`` (10 speeds, nominal speed
level 10), its ``Curve:Biquadratic`` objects ``HPACCoolCapFT`` and ``HPACCOOLEIRFT`` and its
``Curve:Quadratic`` objects ``HPACCoolCapFFF`` and ``HPACCOOLEIRFFF`` (all ten speeds name the
same four curves). The same values are in the file's version 9.1 form (commit
007154444b5e02cc3212e891bcb8d08f776dfc29). The reference unit is 6.76 kW (1.9 ton) at its top
speed, a residential size; it is scaled to hvaclab's unit by one factor (below).

Equations
---------
EnergyPlus Engineering Reference, section "Variable Speed DX Cooling Coil" (NREL/EnergyPlus,
``doc/engineering-reference/src/simulation-models-encyclopedic-reference-001/coils.tex``,
commit 0bc09f60f54217b4e70dc4cf34bd66098f577931). With :math:`WB_i` the wet bulb of the air
entering the indoor coil and :math:`DB_o` the dry bulb of the air entering the condenser [°C],

.. math::

    CAPFT = a + b\,WB_i + c\,WB_i^2 + d\,DB_o + e\,DB_o^2 + f\,WB_i\,DB_o

and likewise :math:`EIRFT`; :math:`CAPFFF = a + b\,ff + c\,ff^2` and likewise :math:`EIRFFF`,
with :math:`ff` the air flow over the design air flow at the speed. Curve inputs outside the
curve's minimum and maximum are replaced by them (EnergyPlus Input Output Reference, group
Performance Curves: "Values of x less than the minimum will be replaced by the minimum"). With
the capacity scale factor :math:`S = Q_{rated} / Q_{ref,10}` and, at a speed ratio :math:`SR`
between speed levels :math:`x-1` and :math:`x`,

.. math::

    Q_k = S\,Q_{ref,k}\,CAPFT\,CAPFFF, \qquad
    EIR_k = \frac{EIRFT\,EIRFFF}{COP_{ref,k}}, \qquad k \in \{x-1, x\}

    Q = (1 - SR)\,Q_{x-1} + SR\,Q_x, \qquad
    P = (1 - SR)\,Q_{x-1}\,EIR_{x-1} + SR\,Q_x\,EIR_x, \qquad COP = Q / P

with :math:`ff = \dot V / (S\,[(1 - SR)\,\dot V_{ref,x-1} + SR\,\dot V_{ref,x}])`. :math:`Q` is
the gross total cooling capacity (no supply-fan heat) and :math:`P` the electrical power
excluding the indoor fan (compressor, outdoor fan, controls): the Engineering Reference's
"power consumption excluding the indoor fan", at run-time fraction 1 (continuous operation).
The EnergyPlus rating point is 26.67 °C dry bulb / 19.44 °C wet bulb indoors and 35 °C outdoors
(``RatedInletWetbulbTemp`` = 19.44 and ``RatedAmbAirTemp`` = 35.0 in EnergyPlus's
``VariableSpeedCoils`` module), where the published curves equal 1 to their printed digits
(:math:`CAPFT` = 0.9994, :math:`EIRFT` = 1.0009).

Scaling and speed mapping
-------------------------
The only scaling is EnergyPlus's own capacity scale factor :math:`S`: the caller gives the rated
(gross, full-speed) capacity of the unit to be represented. A part speed is given as a
``capacity_fraction`` :math:`r`, the fraction of the top speed's rated capacity; the speed ratio
is where the reference unit's rated capacities interpolate to :math:`r\,Q_{ref,10}` (its
lowest speed is :math:`r` = 0.226).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hvaclab.errors import ConfigError
from hvaclab.psychro import CP_DRY_AIR, CP_VAPOUR, H_FG_0, P_STANDARD, hum_ratio_sat

#: Where the coil's data come from (cited in docs/validation.md and written to validation.json).
SOURCE = {
    "repository": "NREL/EnergyPlus",
    "file": "testfiles/HeatPumpVSAS.idf",
    "commit": "98b3af1f656afe915333d92b0b3f3d077ac960d8",
    "energyplus_version": "24.1",
    "object": "Coil:Cooling:DX:VariableSpeed 'Heat Pump ACDXCoil 1'",
    "curves": "HPACCoolCapFT, HPACCOOLEIRFT (Curve:Biquadratic); "
    "HPACCoolCapFFF, HPACCOOLEIRFFF (Curve:Quadratic)",
    "equations": "EnergyPlus Engineering Reference, Variable Speed DX Cooling Coil",
}

#: EnergyPlus's rating conditions of a DX cooling coil: indoor dry bulb, indoor wet bulb,
#: outdoor dry bulb. [°C]
RATED_TEMP_IN = 26.67
RATED_TEMP_WB_IN = 19.44
RATED_TEMP_OUT = 35.0

#: Specific heat of liquid water in the psychrometric wet-bulb equation. [J/(kg K)]
CP_WATER = 4186.0
#: Specific heat of ice and enthalpy of sublimation at 0 °C in the ice-bulb equation
#: (ASHRAE Handbook - Fundamentals 2017, ch. 1, eq. 35). [J/(kg K)], [J/kg]
CP_ICE = 2100.0
H_IG_0 = 2.830e6


@dataclass(frozen=True)
class Biquadratic:
    """An EnergyPlus ``Curve:Biquadratic``: z = C1 + C2 x + C3 x² + C4 y + C5 y² + C6 x y."""

    coeffs: tuple[float, float, float, float, float, float]
    """C1..C6. [-]"""
    x_range: tuple[float, float]
    """Minimum and maximum value of x (inputs beyond are replaced by them). [°C]"""
    y_range: tuple[float, float]
    """Minimum and maximum value of y. [°C]"""
    name: str = ""
    output_range: tuple[float, float] | None = None
    """Minimum and maximum curve output (EnergyPlus's optional fields), or None. [-]"""

    def __call__(self, x: float, y: float) -> float:
        """
        The curve at (x, y), inputs (and output) limited to the curve's ranges as EnergyPlus does.

        Parameters
        ----------
        x, y : float
            Independent variables (here the indoor wet bulb and outdoor dry bulb). [°C]

        Returns
        -------
        float
            The modifier. [-]
        """
        c = self.coeffs
        x = min(max(float(x), self.x_range[0]), self.x_range[1])
        y = min(max(float(y), self.y_range[0]), self.y_range[1])
        z = c[0] + c[1] * x + c[2] * x * x + c[3] * y + c[4] * y * y + c[5] * x * y
        if self.output_range is not None:
            z = min(max(z, self.output_range[0]), self.output_range[1])
        return z


@dataclass(frozen=True)
class Quadratic:
    """An EnergyPlus ``Curve:Quadratic``: y = C1 + C2 x + C3 x²."""

    coeffs: tuple[float, float, float]
    """C1..C3. [-]"""
    x_range: tuple[float, float]
    """Minimum and maximum value of x (inputs beyond are replaced by them). [-]"""
    name: str = ""

    def __call__(self, x: float) -> float:
        """
        The curve at x, limited to the curve's range.

        Parameters
        ----------
        x : float
            Independent variable (here the air-flow fraction). [-]

        Returns
        -------
        float
            The modifier. [-]
        """
        c = self.coeffs
        x = min(max(float(x), self.x_range[0]), self.x_range[1])
        return c[0] + c[1] * x + c[2] * x * x


@dataclass(frozen=True)
class VariableSpeedCoil:
    """
    The reference-unit data of a ``Coil:Cooling:DX:VariableSpeed`` whose speeds share curves.

    Speed levels are listed from the lowest; the last is the nominal speed level.
    """

    name: str
    capacities: tuple[float, ...]
    """Reference unit gross rated total cooling capacity per speed. [W]"""
    cops: tuple[float, ...]
    """Reference unit gross rated cooling COP per speed (indoor fan excluded). [-]"""
    air_flows: tuple[float, ...]
    """Reference unit rated (indoor) air flow rate per speed. [m3/s]"""
    cap_ft: Biquadratic
    """Total cooling capacity function of temperature. [-]"""
    cap_fff: Quadratic
    """Total cooling capacity function of air-flow fraction. [-]"""
    eir_ft: Biquadratic
    """Energy input ratio function of temperature. [-]"""
    eir_fff: Quadratic
    """Energy input ratio function of air-flow fraction. [-]"""

    def __post_init__(self):
        n = len(self.capacities)
        if n < 2 or len(self.cops) != n or len(self.air_flows) != n:
            raise ConfigError(
                f"coil {self.name!r}: capacities, COPs and air flows need one value per speed "
                f"(at least two speeds)"
            )
        for field in ("capacities", "cops", "air_flows"):
            values = np.asarray(getattr(self, field), dtype=float)
            if not (np.all(np.isfinite(values)) and np.all(values > 0.0)):
                raise ConfigError(f"coil {self.name!r}: {field} must be positive numbers")
        if np.any(np.diff(self.capacities) <= 0.0):
            raise ConfigError(f"coil {self.name!r}: capacities must rise with the speed level")

    @property
    def capacity_fractions(self) -> np.ndarray:
        """Each speed's rated capacity over the nominal (top) speed's [-]."""
        caps = np.asarray(self.capacities, dtype=float)
        return caps / caps[-1]


#: ``Heat Pump ACDXCoil 1`` of EnergyPlus's HeatPumpVSAS.idf (see :data:`SOURCE`): reference
#: unit gross rated total cooling capacity [W], gross rated COP [-] and rated air flow [m3/s]
#: of speeds 1 to 10, and its four curves, transcribed from the file.
HEAT_PUMP_VSAS = VariableSpeedCoil(
    name="EnergyPlus HeatPumpVSAS.idf, Heat Pump ACDXCoil 1",
    capacities=(1524.1, 1877.9, 2226.6, 2911.3, 3581.7, 4239.5, 4885.7, 5520.7, 6144.8, 6758.0),
    cops=(4.0,) * 10,
    air_flows=(
        0.1359072,
        0.151008,
        0.1661088,
        0.1963104,
        0.226512,
        0.2567136,
        0.2869152,
        0.3171168,
        0.3473184,
        0.37752,
    ),
    cap_ft=Biquadratic(
        (0.766956, 0.0107756, -0.0000414703, 0.00134961, -0.000261144, 0.000457488),
        x_range=(12.77778, 23.88889),
        y_range=(18.0, 46.11111),
        name="HPACCoolCapFT",
    ),
    cap_fff=Quadratic((0.8, 0.2, 0.0), x_range=(0.5, 1.5), name="HPACCoolCapFFF"),
    eir_ft=Biquadratic(
        (0.297145, 0.0430933, -0.000748766, 0.00597727, 0.000482112, -0.000956448),
        x_range=(12.77778, 23.88889),
        y_range=(18.0, 46.11111),
        name="HPACCOOLEIRFT",
    ),
    eir_fff=Quadratic((1.156, -0.1816, 0.0256), x_range=(0.5, 1.5), name="HPACCOOLEIRFFF"),
)


def hum_ratio_from_wet_bulb(temp, temp_wb, pressure=P_STANDARD) -> float:
    """
    Humidity ratio of moist air from its dry-bulb and (psychrometric) wet-bulb temperatures.

    Parameters
    ----------
    temp : float
        Dry-bulb temperature. [°C]
    temp_wb : float
        Wet-bulb temperature, at most ``temp`` (below 0 °C an ice bulb). [°C]
    pressure : float, default 101325
        Barometric pressure. [Pa]

    Returns
    -------
    float
        Humidity ratio. [kg/kg]

    Raises
    ------
    ConfigError
        For a non-finite temperature or a wet bulb above the dry bulb.

    Notes
    -----
    ASHRAE Handbook - Fundamentals (2017), chapter 1, eq. (33) above freezing,
    :math:`W = [(h_{fg,0} - (c_w - c_{p,v}) t^*) W_s^* - c_{p,a} (t - t^*)] /
    (h_{fg,0} + c_{p,v} t - c_w t^*)`, with :math:`W_s^*` saturated over water at :math:`t^*`,
    and eq. (35) below it (an iced bulb): :math:`h_{ig,0}` = 2830 kJ/kg and the specific heat
    of ice :math:`c_i` in place of :math:`h_{fg,0}` and :math:`c_w`, :math:`W_s^*` over ice.
    """
    t, t_wb = float(temp), float(temp_wb)
    if not (math.isfinite(t) and math.isfinite(t_wb)) or t_wb > t + 1e-9:
        raise ConfigError(
            f"wet bulb {t_wb} °C must be finite and at most the dry bulb {t} °C for the "
            "psychrometric equation"
        )
    if t_wb >= 0.0:
        h_0, cp_bulb, ws = H_FG_0, CP_WATER, float(hum_ratio_sat(t_wb, pressure, over_ice=False))
    else:
        h_0, cp_bulb, ws = H_IG_0, CP_ICE, float(hum_ratio_sat(t_wb, pressure, over_ice=True))
    num = (h_0 - (cp_bulb - CP_VAPOUR) * t_wb) * ws - CP_DRY_AIR * (t - t_wb)
    return num / (h_0 + CP_VAPOUR * t - cp_bulb * t_wb)


def wet_bulb(temp, hum_ratio, pressure=P_STANDARD) -> float:
    """
    Psychrometric wet-bulb temperature (inverse of :func:`hum_ratio_from_wet_bulb`).

    Parameters
    ----------
    temp : float
        Dry-bulb temperature. [°C]
    hum_ratio : float
        Humidity ratio, between the value at a 0 °C wet bulb and saturation. [kg/kg]
    pressure : float, default 101325
        Barometric pressure. [Pa]

    Returns
    -------
    float
        Wet-bulb temperature, to 1e-6 K. [°C]

    Raises
    ------
    ConfigError
        For a humidity ratio above saturation or whose wet bulb would be below 0 °C.
    """
    t, w = float(temp), float(hum_ratio)
    lo, hi = 0.0, t
    if not (math.isfinite(t) and math.isfinite(w)) or t <= 0.0:
        raise ConfigError(f"wet bulb needs a dry bulb above 0 °C, got {t} °C")
    w_lo, w_hi = hum_ratio_from_wet_bulb(t, lo, pressure), hum_ratio_from_wet_bulb(t, hi, pressure)
    if not w_lo <= w <= w_hi:
        raise ConfigError(
            f"humidity ratio {w} kg/kg at {t} °C is above saturation or has a wet bulb below 0 °C"
        )
    for _ in range(80):  # bisection: the humidity ratio rises with the wet bulb
        mid = 0.5 * (lo + hi)
        if hum_ratio_from_wet_bulb(t, mid, pressure) < w:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-6:
            break
    return 0.5 * (lo + hi)


def reference_point(
    capacity_fraction: float,
    temp_wb_in: float,
    temp_out: float,
    rated_capacity: float,
    *,
    air_flow: float | None = None,
    coil: VariableSpeedCoil = HEAT_PUMP_VSAS,
) -> dict[str, float]:
    """
    The reference coil's capacity, power and COP at one operating point.

    Parameters
    ----------
    capacity_fraction : float
        The speed, as the fraction of the top speed's rated capacity it is rated at, within
        [lowest speed's fraction, 1]. [-]
    temp_wb_in : float
        Wet bulb of the air entering the indoor coil. [°C]
    temp_out : float
        Dry bulb of the air entering the outdoor coil. [°C]
    rated_capacity : float
        Gross rated total cooling capacity of the represented unit at the top speed (the
        EnergyPlus field "Gross Rated Total Cooling Capacity At Selected Nominal Speed
        Level"), which sets the one scale factor. [W]
    air_flow : float, optional
        Indoor air flow over the coil. Default: the design flow at the speed (flow fraction 1).
        [m3/s]
    coil : VariableSpeedCoil
        Default: :data:`HEAT_PUMP_VSAS`.

    Returns
    -------
    dict
        ``capacity`` (gross total cooling) and ``power`` (indoor fan excluded) [W], ``cop`` and
        ``eir`` [-], ``speed_level`` (continuous, 1 = lowest) [-], ``speed_ratio`` [-],
        ``flow_fraction`` [-], ``design_air_flow`` [m3/s], ``scale_factor`` [-], and the four
        curve values ``cap_ft``, ``cap_fff``, ``eir_ft``, ``eir_fff`` [-].

    Raises
    ------
    ConfigError
        For a non-positive or non-finite rated capacity or air flow, non-finite temperatures,
        or a capacity fraction outside the coil's speed range (below its lowest speed the unit
        would cycle, which this steady comparison does not model).
    """
    r = float(capacity_fraction)
    rated = float(rated_capacity)
    if not (math.isfinite(rated) and rated > 0.0):
        raise ConfigError(f"rated capacity must be a positive number of W, got {rated_capacity}")
    if not (math.isfinite(float(temp_wb_in)) and math.isfinite(float(temp_out))):
        raise ConfigError("reference point temperatures must be finite")
    fractions = coil.capacity_fractions
    if not (math.isfinite(r) and fractions[0] - 1e-9 <= r <= 1.0 + 1e-9):
        raise ConfigError(
            f"capacity fraction {r} is outside the reference coil's speeds ({fractions[0]:.3f}..1)"
        )
    r = min(max(r, float(fractions[0])), 1.0)
    upper = max(int(np.searchsorted(fractions, r, side="left")), 1)
    lower = upper - 1
    speed_ratio = float((r - fractions[lower]) / (fractions[upper] - fractions[lower]))
    scale = rated / coil.capacities[-1]
    design_flow = scale * (
        (1.0 - speed_ratio) * coil.air_flows[lower] + speed_ratio * coil.air_flows[upper]
    )
    if air_flow is None:
        flow_fraction = 1.0
    else:
        flow = float(air_flow)
        if not (math.isfinite(flow) and flow > 0.0):
            raise ConfigError(f"air flow must be a positive number of m3/s, got {air_flow}")
        flow_fraction = flow / design_flow
    cap_ft = coil.cap_ft(temp_wb_in, temp_out)
    eir_ft = coil.eir_ft(temp_wb_in, temp_out)
    cap_fff = coil.cap_fff(flow_fraction)
    eir_fff = coil.eir_fff(flow_fraction)
    q_lo = scale * coil.capacities[lower] * cap_ft * cap_fff
    q_hi = scale * coil.capacities[upper] * cap_ft * cap_fff
    eir_lo = eir_ft * eir_fff / coil.cops[lower]
    eir_hi = eir_ft * eir_fff / coil.cops[upper]
    capacity = (1.0 - speed_ratio) * q_lo + speed_ratio * q_hi
    power = (1.0 - speed_ratio) * q_lo * eir_lo + speed_ratio * q_hi * eir_hi
    return {
        "capacity": capacity,
        "power": power,
        "cop": capacity / power,
        "eir": power / capacity,
        "speed_level": lower + 1 + speed_ratio,
        "speed_ratio": speed_ratio,
        "flow_fraction": flow_fraction,
        "design_air_flow": design_flow,
        "scale_factor": scale,
        "cap_ft": cap_ft,
        "cap_fff": cap_fff,
        "eir_ft": eir_ft,
        "eir_fff": eir_fff,
    }
