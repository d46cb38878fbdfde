"""EnergyPlus's variable-speed DX heating coil: its equations against a hand computation."""

from __future__ import annotations

import dataclasses

import pytest

from hvaclab.errors import ConfigError
from hvaclab.psychro import hum_ratio_sat
from hvaclab.sizing.reference import Biquadratic, hum_ratio_from_wet_bulb
from hvaclab.sizing.reference_heating import (
    HEAT_PUMP_VSAS_HEATING,
    Defrost,
    frost_factors,
    heating_point,
    heating_unit,
    outdoor_hum_ratio,
)

COIL = HEAT_PUMP_VSAS_HEATING


def cap_ft(db_i, db_o):
    # HPACHeatCapFT of HeatPumpVSAS.idf written out, its output limits 0.3799..1.1896
    z = (
        0.8529681407 - 0.0004847169 * db_i - 0.0000010693 * db_i**2 + 0.0185542164 * db_o
        + 0.0000872425 * db_o**2 - 0.0000166868 * db_i * db_o
    )  # fmt: skip
    return min(max(z, 0.3799), 1.1896)


def eir_ft(db_i, db_o):
    z = (
        0.7077081462 + 0.0148163478 * db_i + 0.0002622589 * db_i**2 - 0.0113239622 * db_o
        + 0.0002939277 * db_o**2 - 0.0003605284 * db_i * db_o
    )  # fmt: skip
    return min(max(z, 0.8266), 2.0277)


def test_rating_point_returns_the_rated_capacity_and_cop():
    # 21.11 °C indoors, 8.33 °C outdoors (above the 5 °C defrost limit), top speed: the curves
    # equal 1 to their printed digits, COP 5.0 at every speed.
    p = heating_point(1.0, 21.11, 8.33, 35000.0)
    assert p["capacity"] == pytest.approx(35000.0, rel=1e-3)
    assert p["cop"] == pytest.approx(5.0, rel=1e-3)
    assert p["time_fraction"] == 0.0 and p["power_defrost"] == 0.0
    assert p["power_crankcase"] == 0.0  # running continuously: RTF 1


def test_no_frost_point_by_hand_between_speeds():
    # 20 °C indoors, 7 °C outdoors (no defrost above 5 °C), halfway between speeds 4 and 5,
    # unit scaled to 8 kW: Q = S (Q4 + Q5)/2 CAPFT CAPFFF(1), P = Q EIRFT EIRFFF(1) / 5.
    rated, q4, q5 = 8000.0, 3659.6, 4563.7
    scale = rated / 9013.2
    p = heating_point(0.5 * (q4 + q5) / 9013.2, 20.0, 7.0, rated)
    q = scale * 0.5 * (q4 + q5) * cap_ft(20.0, 7.0) * (0.84 + 0.16)
    eirfff = 1.3824 - 0.4336 + 0.0512
    assert p["speed_level"] == pytest.approx(4.5)
    assert p["capacity"] == pytest.approx(q, rel=1e-12)
    assert p["power"] == pytest.approx(q * eir_ft(20.0, 7.0) * eirfff / 5.0, rel=1e-12)


def test_curve_output_limits_apply():
    # The file's heating curves carry output limits (0.3799..1.1896 and 0.8266..2.0277), which
    # the curve inputs' own limits keep them within; the mechanism, on a curve that leaves them:
    steep = Biquadratic((0.0, 0, 0, 1.0, 0, 0), (0.0, 1.0), (-10.0, 10.0), output_range=(-2, 3))
    assert steep(0.5, -8.0) == -2.0 and steep(0.5, 8.0) == 3.0 and steep(0.5, 1.0) == 1.0
    assert COIL.cap_ft.output_range == (0.3799, 1.1896)
    assert COIL.eir_ft.output_range == (0.8266, 2.0277)


def test_timed_resistive_defrost_by_hand():
    # The file's defrost: resistive, timed, fraction 0.166667, 20000 W for its 35000 W unit,
    # below 5 °C. At 2 °C, wet bulb 1 °C: T_coil = 0.82*2 - 8.589, dw = w_o - w_sat(T_coil);
    # capacity x (0.909 - 107.33 dw), power x (0.9 - 36.45 dw), defrost power 20000 x 0.166667.
    w_o = hum_ratio_from_wet_bulb(2.0, 1.0)
    t_coil = 0.82 * 2.0 - 8.589
    dw = w_o - float(hum_ratio_sat(t_coil))
    assert dw > 1e-6
    p = heating_point(1.0, 20.0, 2.0, 35000.0)
    q0 = 35000.0 / 9013.2 * 9013.2 * cap_ft(20.0, 2.0)
    assert p["temp_coil"] == pytest.approx(t_coil)
    assert p["delta_hum"] == pytest.approx(dw, rel=1e-9)
    assert p["capacity"] == pytest.approx(q0 * (0.909 - 107.33 * dw), rel=1e-9)
    eirfff = 1.3824 - 0.4336 + 0.0512
    p_heat = q0 * (0.909 - 107.33 * dw) * eir_ft(20.0, 2.0) * eirfff / 5.0
    assert p["power"] == pytest.approx(p_heat * (0.9 - 36.45 * dw), rel=1e-9)
    assert p["power_defrost"] == pytest.approx(20000.0 * 0.166667, rel=1e-9)
    assert p["cop"] == pytest.approx(p["capacity"] / (p["power"] + p["power_defrost"]))


def test_on_demand_reverse_cycle_defrost_by_hand():
    # On-demand: t_df = 1 / (1 + 0.01446 / dw), multipliers 0.875 (1 - t_df), 0.954 (1 - t_df);
    # reverse cycle: extra indoor load 0.01 t_df (7.222 - T_o) Q_rated / 1.01667, defrost power
    # DefrostEIRFT(WB_i, T_o) Q_rated / 1.01667 t_df RTF. A constant defrost EIR of 0.3 is used.
    flat = Biquadratic((0.3, 0, 0, 0, 0, 0), (-100.0, 100.0), (-100.0, 100.0))
    defrost = Defrost("reverse-cycle", "on-demand", eir_ft=flat)
    coil = dataclasses.replace(COIL, defrost=defrost)
    w_o = 0.0025
    f = frost_factors(0.0, w_o, defrost)
    dw = w_o - float(hum_ratio_sat(-8.589))
    t_df = 1.0 / (1.0 + 0.01446 / dw)
    assert f["time_fraction"] == pytest.approx(t_df)
    assert f["capacity_multiplier"] == pytest.approx(0.875 * (1 - t_df))
    assert f["power_multiplier"] == pytest.approx(0.954 * (1 - t_df))
    p = heating_point(1.0, 20.0, 0.0, 10000.0, hum_out=w_o, coil=coil)
    assert p["load_defrost"] == pytest.approx(0.01 * t_df * 7.222 * 10000.0 / 1.01667)
    assert p["power_defrost"] == pytest.approx(0.3 * 10000.0 / 1.01667 * t_df)
    # continuous operation: PLR' = min(1, 1 + load/Q) = 1, so no extra compressor power
    assert p["rtf"] == 1.0


def test_lowest_speed_cycling_uses_the_part_load_curve():
    # PLR 0.5 at the lowest speed, 7 °C (no defrost): PLF = 0.85 + 0.15 * 0.5, RTF = PLR / PLF,
    # power Q EIR PLR / PLF, crankcase 200 W x (1 - RTF) below 10 °C, for the 35000 W unit.
    low = COIL.capacity_fractions[0]
    full = heating_point(low, 20.0, 7.0, 35000.0)
    half = heating_point(low, 20.0, 7.0, 35000.0, part_load_ratio=0.5)
    plf = 0.85 + 0.15 * 0.5
    assert half["capacity"] == pytest.approx(0.5 * full["capacity"])
    assert half["power"] == pytest.approx(full["power"] * 0.5 / plf)
    assert half["rtf"] == pytest.approx(0.5 / plf)
    assert half["power_crankcase"] == pytest.approx(200.0 * (1 - 0.5 / plf))


def test_below_the_compressor_limit_the_coil_is_off():
    p = heating_point(1.0, 20.0, -6.0, 35000.0)
    assert not p["running"] and p["capacity"] == 0.0 and p["power_crankcase"] == 200.0


def test_outdoor_humidity_rule_and_ice_bulb():
    # EN 14825's -7 / -8 °C: an ice bulb; its relative humidity is about 75 %.
    w = outdoor_hum_ratio(-7.0)
    assert 0.0014 < w < 0.0017
    assert outdoor_hum_ratio(2.0) == pytest.approx(hum_ratio_from_wet_bulb(2.0, 1.0))


def test_heating_unit_for_scop():
    model = heating_unit(8000.0)
    q_max, cop_at, q_min = model(7.0)
    assert q_min == pytest.approx(q_max * COIL.capacity_fractions[0])
    low = heating_point(COIL.capacity_fractions[0], 20.0, 7.0, 8000.0)
    assert cop_at(q_min) == pytest.approx(low["cop"])
    assert model(-10.0)[0] == 0.0


@pytest.mark.parametrize(
    "kwargs",
    [
        {"capacity_fraction": 0.1},
        {"rated_capacity": -1.0},
        {"part_load_ratio": 0.0},
        {"hum_out": float("nan")},
        {"temp_out": float("inf")},
    ],
)
def test_bad_input(kwargs):
    args = {"capacity_fraction": 1.0, "temp_in": 20.0, "temp_out": 2.0, "rated_capacity": 8000.0}
    args.update(kwargs)
    with pytest.raises(ConfigError):
        heating_point(**args)


def test_bad_defrost_settings():
    with pytest.raises(ConfigError):
        Defrost("hot-gas")
    with pytest.raises(ConfigError):
        Defrost("reverse-cycle")  # needs its defrost EIR curve
