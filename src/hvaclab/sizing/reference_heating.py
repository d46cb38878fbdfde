r"""
The independent reference in heating: EnergyPlus's variable-speed DX heating coil with defrost.

The heating counterpart of :mod:`hvaclab.sizing.reference`: the ``Coil:Heating:DX:VariableSpeed``
of the same EnergyPlus example input file, evaluated with EnergyPlus's own equations, frost and
defrost included. Like the cooling reference it shares no code and no model with the plant: it
imports numpy, the standard library, :mod:`hvaclab.errors`, :mod:`hvaclab.psychro` and the
curve objects and psychrometric helpers of :mod:`hvaclab.sizing.reference`.

Source
------
Repository NREL/EnergyPlus, file ``testfiles/HeatPumpVSAS.idf`` at commit
98b3af1f656afe915333d92b0b3f3d077ac960d8 (``Version,24.1;``): object
``Coil:Heating:DX:VariableSpeed`` named ``Heat Pump DX Heating Coil 1`` (10 speeds, nominal
speed level 10, rated heating capacity 35000 W at the nominal speed; every speed COP 5.0), its
curves ``HPACHeatCapFT`` and ``HPACHeatEIRFT`` (``Curve:Biquadratic``, with output limits),
``HPACHeatCapFFF`` (``Curve:Cubic``), ``HPACHeatEIRFFF`` and ``HPACCOOLPLFFPLR``
(``Curve:Quadratic``); minimum outdoor dry bulb for compressor operation -5 °C, maximum outdoor
dry bulb for defrost 5 °C, crankcase heater 200 W below 10 °C, defrost strategy ``Resistive``,
control ``TIMED``, defrost time period fraction 0.166667, resistive defrost heater 20000 W.

Equations
---------
EnergyPlus Engineering Reference (NREL/EnergyPlus,
``doc/engineering-reference/src/simulation-models-encyclopedic-reference-001/coils.tex``,
commit 0bc09f60f54217b4e70dc4cf34bd66098f577931), sections "Variable Speed DX Heating Coil"
(capacity and power by speed ratio; "the defrost operation ... is treated the same as the
single-speed DX heating coil, except using the total heating capacity at the max speed level to
replace the rated heating capacity ... when a reverse-cycle defrost strategy is specified") and
"Single-Speed Electric Heat Pump DX Air Heating Coil" (frost adjustment factors, defrost
operation, crankcase heater). With :math:`DB_i` the dry bulb of the air entering the indoor
coil and :math:`DB_o` that of the outdoor air [°C], the curves give
:math:`CAPFT(DB_i, DB_o)`, :math:`EIRFT(DB_i, DB_o)`, :math:`CAPFFF(ff)`, :math:`EIRFFF(ff)`;
between speeds :math:`x-1` and :math:`x` at speed ratio :math:`SR`,

.. math::

    Q_k = S\,Q_{ref,k}\,CAPFT\,CAPFFF, \qquad EIR_k = \frac{EIRFT\,EIRFFF}{COP_{ref,k}},
    \qquad Q = (1-SR)\,Q_{x-1} + SR\,Q_x, \qquad
    P = (1-SR)\,Q_{x-1} EIR_{x-1} + SR\,Q_x EIR_x .

Frost. Below the maximum outdoor temperature for defrost,
:math:`T_{coil} = 0.82\,DB_o - 8.589` and
:math:`\Delta\omega = \max(10^{-6}, \omega_o - \omega_{sat}(T_{coil}))`; timed control
(time fraction :math:`t_{df}` given): capacity multiplier :math:`0.909 - 107.33\,\Delta\omega`,
input power multiplier :math:`0.9 - 36.45\,\Delta\omega`; on-demand control:
:math:`t_{df} = 1 / (1 + 0.01446 / \Delta\omega)`, multipliers :math:`0.875 (1 - t_{df})` and
:math:`0.954 (1 - t_{df})`. Above it :math:`t_{df} = 0` and both multipliers are 1. Then
:math:`Q \leftarrow Q \cdot` capacity multiplier. Defrost: reverse cycle,
:math:`Q_{df} = 0.01\,t_{df} (7.222 - DB_o) Q_{rated} / 1.01667` (an extra indoor load) and
:math:`P_{df} = DefrostEIRFT(WB_i, DB_o)\,(Q_{rated} / 1.01667)\,t_{df}\,RTF`; resistive,
:math:`Q_{df} = 0` and :math:`P_{df} = Q_{heater}\,t_{df}\,RTF`. With the part-load ratio
:math:`PLR` (1 at any speed above the lowest), :math:`PLR' = \min(1, PLR + Q_{df}/Q)`,
:math:`PLF = PLF(PLR')` (at least 0.7), :math:`RTF = \min(1, PLR'/PLF)`,
:math:`P_{heating} = Q\,EIR\,PLR'/PLF \cdot` input power multiplier and the crankcase heater
:math:`Q_{ck} (1 - RTF)` below its cut-out temperature. Below the minimum outdoor temperature
for compressor operation the coil is off (no heat, no compressor power, crankcase at capacity).

:math:`Q` is the gross heating capacity (no indoor-fan heat) and the powers exclude the indoor
fan. EnergyPlus rates the coil at 21.11 °C indoors and 8.33 °C outdoors, where the curves equal 1
to their printed digits.

Scaling
-------
One factor, EnergyPlus's :math:`S = Q_{rated} / Q_{ref,10}`: the caller gives the rated
(gross, top-speed) heating capacity of the unit represented. The file's resistive-defrost heater
(20000 W) and crankcase heater (200 W) belong to its 35000 W unit; here they scale with the
rated capacity by the same ratio (hvaclab's choice: EnergyPlus takes them in watts).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hvaclab.errors import ConfigError
from hvaclab.psychro import P_STANDARD, hum_ratio_sat
from hvaclab.sizing.reference import Biquadratic, Quadratic, hum_ratio_from_wet_bulb

#: Where the coil's data come from (cited in docs/validation.md).
SOURCE = {
    "repository": "NREL/EnergyPlus",
    "file": "testfiles/HeatPumpVSAS.idf",
    "commit": "98b3af1f656afe915333d92b0b3f3d077ac960d8",
    "energyplus_version": "24.1",
    "object": "Coil:Heating:DX:VariableSpeed 'Heat Pump DX Heating Coil 1'",
    "curves": "HPACHeatCapFT, HPACHeatEIRFT (Curve:Biquadratic); HPACHeatCapFFF (Curve:Cubic); "
    "HPACHeatEIRFFF, HPACCOOLPLFFPLR (Curve:Quadratic)",
    "equations": "EnergyPlus Engineering Reference, Variable Speed DX Heating Coil and "
    "Single-Speed Electric Heat Pump DX Air Heating Coil (frost, defrost, crankcase), "
    "coils.tex at commit 0bc09f60f54217b4e70dc4cf34bd66098f577931",
}

#: EnergyPlus's heating rating conditions: indoor dry bulb, outdoor dry bulb. [°C]
RATED_TEMP_IN = 21.11
RATED_TEMP_OUT = 8.33
#: Defrost strategies and controls of the Engineering Reference.
STRATEGIES = ("reverse-cycle", "resistive")
CONTROLS = ("timed", "on-demand")


@dataclass(frozen=True)
class Cubic:
    """An EnergyPlus ``Curve:Cubic``: y = C1 + C2 x + C3 x² + C4 x³, x limited to its range."""

    coeffs: tuple[float, float, float, float]
    """C1..C4. [-]"""
    x_range: tuple[float, float]
    """Minimum and maximum value of x. [-]"""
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
        return c[0] + x * (c[1] + x * (c[2] + x * c[3]))


@dataclass(frozen=True)
class Defrost:
    """A DX heating coil's frost and defrost settings (EnergyPlus's fields)."""

    strategy: str = "resistive"
    """``"reverse-cycle"`` or ``"resistive"``."""
    control: str = "timed"
    """``"timed"`` or ``"on-demand"``."""
    time_fraction: float = 0.166667
    """Defrost time period fraction (timed control). [-]"""
    heater_fraction: float = 20000.0 / 35000.0
    """Resistive defrost heater capacity over the coil's rated heating capacity. [-]"""
    temp_max: float = 5.0
    """Maximum outdoor dry bulb for defrost operation. [°C]"""
    eir_ft: Biquadratic | None = None
    """Defrost EIR curve of (indoor wet bulb, outdoor dry bulb); required for reverse cycle."""

    def __post_init__(self):
        if self.strategy not in STRATEGIES:
            raise ConfigError(f"defrost strategy {self.strategy!r} is not one of {STRATEGIES}")
        if self.control not in CONTROLS:
            raise ConfigError(f"defrost control {self.control!r} is not one of {CONTROLS}")
        if self.strategy == "reverse-cycle" and self.eir_ft is None:
            raise ConfigError("reverse-cycle defrost needs its defrost EIR curve (eir_ft)")
        for name in ("time_fraction", "heater_fraction"):
            value = float(getattr(self, name))
            if not (math.isfinite(value) and 0.0 <= value <= (1.0 if name[0] == "t" else 10.0)):
                raise ConfigError(f"defrost {name} = {value} is out of range")
        if not math.isfinite(float(self.temp_max)):
            raise ConfigError("defrost temp_max must be finite")


@dataclass(frozen=True)
class VariableSpeedHeatingCoil:
    """The reference-unit data of a ``Coil:Heating:DX:VariableSpeed`` whose speeds share curves."""

    name: str
    capacities: tuple[float, ...]
    """Reference unit gross rated heating capacity per speed, lowest first. [W]"""
    cops: tuple[float, ...]
    """Reference unit gross rated heating COP per speed (indoor fan excluded). [-]"""
    air_flows: tuple[float, ...]
    """Reference unit rated air flow per speed. [m3/s]"""
    cap_ft: Biquadratic
    cap_fff: Cubic
    eir_ft: Biquadratic
    eir_fff: Quadratic
    plf: Quadratic
    """Part-load fraction of the part-load ratio (lowest speed cycling). [-]"""
    rated_capacity: float = 35000.0
    """The file's rated heating capacity at the nominal (top) speed. [W]"""
    temp_min_compressor: float = -5.0
    """Minimum outdoor dry bulb for compressor operation. [°C]"""
    crankcase_fraction: float = 200.0 / 35000.0
    """Crankcase heater capacity over the rated heating capacity. [-]"""
    temp_max_crankcase: float = 10.0
    """Maximum outdoor dry bulb for crankcase heater operation. [°C]"""
    defrost: Defrost = Defrost()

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
        """Each speed's rated capacity over the top speed's [-]."""
        caps = np.asarray(self.capacities, dtype=float)
        return caps / caps[-1]


#: ``Heat Pump DX Heating Coil 1`` of EnergyPlus's HeatPumpVSAS.idf (see :data:`SOURCE`):
#: reference unit gross rated heating capacity [W], COP [-] and air flow [m3/s] of speeds 1 to
#: 10, its curves and its defrost, crankcase and low-temperature settings, transcribed.
HEAT_PUMP_VSAS_HEATING = VariableSpeedHeatingCoil(
    name="EnergyPlus HeatPumpVSAS.idf, Heat Pump DX Heating Coil 1",
    capacities=(1838.7, 2295.5, 2751.3, 3659.6, 4563.7, 5463.3, 6358.4, 7248.5, 8133.6, 9013.2),
    cops=(5.0,) * 10,
    air_flows=(
        0.1661088,
        0.179322,
        0.1925352,
        0.2189616,
        0.245388,
        0.2718144,
        0.2982408,
        0.3246672,
        0.3510936,
        0.37752,
    ),
    cap_ft=Biquadratic(
        (0.8529681407, -0.0004847169, -0.0000010693, 0.0185542164, 0.0000872425, -0.0000166868),
        x_range=(17.78, 23.33),
        y_range=(-28.89, 17.22),
        name="HPACHeatCapFT",
        output_range=(0.3799, 1.1896),
    ),
    cap_fff=Cubic((0.84, 0.16, 0.0, 0.0), x_range=(0.5, 1.5), name="HPACHeatCapFFF"),
    eir_ft=Biquadratic(
        (0.7077081462, 0.0148163478, 0.0002622589, -0.0113239622, 0.0002939277, -0.0003605284),
        x_range=(17.78, 23.33),
        y_range=(-28.89, 17.22),
        name="HPACHeatEIRFT",
        output_range=(0.8266, 2.0277),
    ),
    eir_fff=Quadratic((1.3824, -0.4336, 0.0512), x_range=(0.0, 1.0), name="HPACHeatEIRFFF"),
    plf=Quadratic((0.85, 0.15, 0.0), x_range=(0.0, 1.0), name="HPACCOOLPLFFPLR"),
)


def frost_factors(
    temp_out: float, hum_out: float, defrost: Defrost, pressure: float = P_STANDARD
) -> dict[str, float]:
    """
    EnergyPlus's frost adjustment factors and defrost time fraction.

    Parameters
    ----------
    temp_out : float
        Outdoor dry bulb. [°C]
    hum_out : float
        Outdoor humidity ratio. [kg/kg]
    defrost : Defrost
    pressure : float
        Barometric pressure. [Pa]

    Returns
    -------
    dict
        ``temp_coil`` (estimated outdoor coil temperature) [°C], ``delta_hum`` (outdoor
        humidity ratio above saturation at it, at least 1e-6) [kg/kg], ``time_fraction``,
        ``capacity_multiplier`` and ``power_multiplier`` [-] (0, 1 and 1 above the defrost
        temperature limit).
    """
    t = float(temp_out)
    t_coil = 0.82 * t - 8.589
    dw = max(1.0e-6, float(hum_out) - float(hum_ratio_sat(t_coil, pressure)))
    out = {"temp_coil": t_coil, "delta_hum": dw}
    if t >= defrost.temp_max:
        out.update(time_fraction=0.0, capacity_multiplier=1.0, power_multiplier=1.0)
    elif defrost.control == "timed":
        out.update(
            time_fraction=float(defrost.time_fraction),
            capacity_multiplier=0.909 - 107.33 * dw,
            power_multiplier=0.9 - 36.45 * dw,
        )
    else:
        frac = 1.0 / (1.0 + 0.01446 / dw)
        out.update(
            time_fraction=frac,
            capacity_multiplier=0.875 * (1.0 - frac),
            power_multiplier=0.954 * (1.0 - frac),
        )
    return out


def outdoor_hum_ratio(temp_out: float, pressure: float = P_STANDARD) -> float:
    """
    Outdoor humidity ratio at EN 14825's air-to-air heating conditions: wet bulb 1 K below.

    EN 14825's part-load heating points of air-to-air units pair each outdoor dry bulb with a
    wet bulb 1 K lower (-7/-8, +2/+1, +7/+6, +12/+11 °C); this applies the same rule at every
    temperature (an ice bulb below 0 °C).

    Parameters
    ----------
    temp_out : float
        Outdoor dry bulb. [°C]
    pressure : float
        Barometric pressure. [Pa]

    Returns
    -------
    float
        Humidity ratio. [kg/kg]
    """
    return hum_ratio_from_wet_bulb(temp_out, float(temp_out) - 1.0, pressure)


def heating_point(
    capacity_fraction: float,
    temp_in: float,
    temp_out: float,
    rated_capacity: float,
    *,
    hum_out: float | None = None,
    temp_wb_in: float | None = None,
    air_flow: float | None = None,
    part_load_ratio: float = 1.0,
    coil: VariableSpeedHeatingCoil = HEAT_PUMP_VSAS_HEATING,
    pressure: float = P_STANDARD,
) -> dict[str, float]:
    r"""
    The reference heating coil at one operating point, frost and defrost included.

    Parameters
    ----------
    capacity_fraction : float
        The speed, as the fraction of the top speed's rated capacity it is rated at, within
        [lowest speed's fraction, 1]. [-]
    temp_in : float
        Dry bulb of the air entering the indoor coil. [°C]
    temp_out : float
        Outdoor dry bulb. [°C]
    rated_capacity : float
        Gross rated heating capacity of the represented unit at the top speed, which sets the
        one scale factor. [W]
    hum_out : float, optional
        Outdoor humidity ratio. Default: :func:`outdoor_hum_ratio`. [kg/kg]
    temp_wb_in : float, optional
        Indoor wet bulb for the reverse-cycle defrost curve. Default: 15 °C (EN 14825's indoor
        maximum in heating). [°C]
    air_flow : float, optional
        Indoor air flow. Default: the design flow at the speed (flow fraction 1). [m3/s]
    part_load_ratio : float
        Heating load over the steady capacity at the lowest speed, where the coil cycles; 1 at
        any higher speed. [-]
    coil : VariableSpeedHeatingCoil
        Default: :data:`HEAT_PUMP_VSAS_HEATING`.
    pressure : float
        Barometric pressure. [Pa]

    Returns
    -------
    dict
        ``capacity`` (heat delivered, :math:`Q \cdot PLR`), ``capacity_steady`` (:math:`Q`
        with the frost multiplier), ``capacity_no_frost``, ``power`` (compressor and outdoor
        fan), ``power_defrost``, ``power_crankcase``, ``power_total`` (their sum),
        ``load_defrost`` (reverse-cycle indoor load) [W]; ``cop`` (capacity over
        ``power_total``; 0 when off) [-], ``running`` (False below the compressor's minimum
        outdoor temperature), ``speed_level``, ``speed_ratio``, ``flow_fraction``,
        ``scale_factor``, ``rtf``, the curve values and the frost factors
        (:func:`frost_factors`).

    Raises
    ------
    ConfigError
        For a non-positive or non-finite rated capacity, air flow or part-load ratio, a
        non-finite temperature or humidity, or a capacity fraction outside the coil's speeds.
    """
    r = float(capacity_fraction)
    rated = float(rated_capacity)
    plr = float(part_load_ratio)
    if not (math.isfinite(rated) and rated > 0.0):
        raise ConfigError(f"rated capacity must be a positive number of W, got {rated_capacity}")
    if not (math.isfinite(float(temp_in)) and math.isfinite(float(temp_out))):
        raise ConfigError("reference heating point temperatures must be finite")
    if not (math.isfinite(plr) and 0.0 < plr <= 1.0):
        raise ConfigError(f"part-load ratio must lie in (0, 1], got {part_load_ratio}")
    fractions = coil.capacity_fractions
    if not (math.isfinite(r) and fractions[0] - 1e-9 <= r <= 1.0 + 1e-9):
        raise ConfigError(
            f"capacity fraction {r} is outside the reference coil's speeds ({fractions[0]:.3f}..1)"
        )
    r = min(max(r, float(fractions[0])), 1.0)
    w_out = outdoor_hum_ratio(temp_out, pressure) if hum_out is None else float(hum_out)
    if not (math.isfinite(w_out) and w_out >= 0.0):
        raise ConfigError(f"outdoor humidity ratio must be a non-negative number, got {hum_out}")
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
    cap_ft = coil.cap_ft(temp_in, temp_out)
    eir_ft = coil.eir_ft(temp_in, temp_out)
    cap_fff = coil.cap_fff(flow_fraction)
    eir_fff = coil.eir_fff(flow_fraction)
    frost = frost_factors(temp_out, w_out, coil.defrost, pressure)
    out = {
        "speed_level": lower + 1 + speed_ratio,
        "speed_ratio": speed_ratio,
        "flow_fraction": flow_fraction,
        "scale_factor": scale,
        "cap_ft": cap_ft,
        "cap_fff": cap_fff,
        "eir_ft": eir_ft,
        "eir_fff": eir_fff,
        **frost,
    }
    crankcase = coil.crankcase_fraction * rated
    if float(temp_out) < coil.temp_min_compressor:
        out.update(
            running=False,
            capacity=0.0,
            capacity_steady=0.0,
            capacity_no_frost=0.0,
            power=0.0,
            power_defrost=0.0,
            power_crankcase=crankcase,
            power_total=crankcase,
            load_defrost=0.0,
            rtf=0.0,
            cop=0.0,
        )
        return out
    q_lo = scale * coil.capacities[lower] * cap_ft * cap_fff
    q_hi = scale * coil.capacities[upper] * cap_ft * cap_fff
    eir_lo = eir_ft * eir_fff / coil.cops[lower]
    eir_hi = eir_ft * eir_fff / coil.cops[upper]
    q_no_frost = (1.0 - speed_ratio) * q_lo + speed_ratio * q_hi
    p_no_frost = (1.0 - speed_ratio) * q_lo * eir_lo + speed_ratio * q_hi * eir_hi
    q = q_no_frost * frost["capacity_multiplier"]
    eir = p_no_frost / q_no_frost
    t_df = frost["time_fraction"]
    q_rated_df = rated / 1.01667  # the top speed's rated capacity stands for the coil's
    if t_df > 0.0 and coil.defrost.strategy == "reverse-cycle":
        load_defrost = 0.01 * t_df * (7.222 - float(temp_out)) * q_rated_df
    else:
        load_defrost = 0.0
    plr_adj = min(1.0, plr + load_defrost / q)
    plf = max(coil.plf(plr_adj), 0.7)
    rtf = min(1.0, plr_adj / plf)
    power = q * eir * plr_adj / plf * frost["power_multiplier"]
    if t_df <= 0.0:
        power_defrost = 0.0
    elif coil.defrost.strategy == "reverse-cycle":
        wb_in = 15.0 if temp_wb_in is None else float(temp_wb_in)
        assert coil.defrost.eir_ft is not None  # checked by Defrost
        power_defrost = coil.defrost.eir_ft(wb_in, temp_out) * q_rated_df * t_df * rtf
    else:
        power_defrost = coil.defrost.heater_fraction * rated * t_df * rtf
    power_crankcase = crankcase * (1.0 - rtf) if float(temp_out) < coil.temp_max_crankcase else 0.0
    capacity = q * plr
    total = power + power_defrost + power_crankcase
    out.update(
        running=True,
        capacity=capacity,
        capacity_steady=q,
        capacity_no_frost=q_no_frost,
        power=power,
        power_defrost=power_defrost,
        power_crankcase=power_crankcase,
        power_total=total,
        load_defrost=load_defrost,
        rtf=rtf,
        cop=capacity / total,
    )
    return out


def heating_unit(
    rated_capacity: float,
    *,
    temp_in: float = 20.0,
    coil: VariableSpeedHeatingCoil = HEAT_PUMP_VSAS_HEATING,
    pressure: float = P_STANDARD,
):
    """
    The reference coil as the SCOP calculation takes a unit (:func:`hvaclab.sizing.scop.scop`).

    At each outdoor temperature the coil runs continuously at the speed whose capacity is asked
    (EN 14825's indoor 20 °C, outdoor humidity by :func:`outdoor_hum_ratio`); below the lowest
    speed the SCOP's degradation coefficient applies, not the coil's own part-load curve.

    Returns
    -------
    callable
        ``unit(temp_out [°C]) -> (capacity_max [W], cop_at(capacity [W]) -> COP [-],
        capacity_min [W])``; capacity 0 below the compressor's minimum outdoor temperature.
    """
    low = float(coil.capacity_fractions[0])

    def model(temp_out: float):
        top = heating_point(1.0, temp_in, temp_out, rated_capacity, coil=coil, pressure=pressure)
        q_max = top["capacity"]
        if q_max <= 0.0:
            return 0.0, lambda _q: 0.0, 0.0

        def cop_at(capacity: float) -> float:
            fraction = min(max(capacity / q_max, low), 1.0)
            point = heating_point(
                fraction, temp_in, temp_out, rated_capacity, coil=coil, pressure=pressure
            )
            return point["cop"]

        return q_max, cop_at, q_max * low

    return model
