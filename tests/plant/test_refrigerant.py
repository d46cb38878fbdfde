"""Tests of hvaclab.plant.refrigerant against CoolProp's full Helmholtz EOS (PropsSI, HEOS)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from hvaclab.errors import ConfigError, HvaclabError
from hvaclab.plant.refrigerant import (
    REFRIGERANTS,
    TABLE_STEP,
    TEMP_COND_RANGE,
    TEMP_EVAP_RANGE,
    cycle_properties,
)

CoolProp = pytest.importorskip("CoolProp.CoolProp")
PropsSI = CoolProp.PropsSI

K = 273.15
#: Operating points deliberately between the 0.5 K table nodes (the splines' worst case).
TEMPS_EVAP = (-12.34, 0.21, 7.3, 12.77)
TEMPS_COND = (31.6, 43.1, 51.9, 60.37)
#: 1e-4 relative: the brief's accuracy target for the tabular backend plus cubic splines; the
#: source claims 1e-5 (we see 1e-7 or better). A wrong state definition (e.g. superheat
#: forgotten, bubble vs dew) is off by 1e-2 or more, so the test can fail.
RTOL = 1e-4


def _oracle(fluid, temp_evap, temp_cond, superheat=5.0, subcooling=5.0):
    """Cycle states straight from PropsSI (full Helmholtz EOS), per the documented definitions."""
    f = f"HEOS::{fluid}"
    p_evap = PropsSI("P", "T", temp_evap + K, "Q", 1, f)
    p_cond = PropsSI("P", "T", temp_cond + K, "Q", 1, f)
    p_bubble = PropsSI("P", "T", temp_cond + K, "Q", 0, f)
    t_suction = temp_evap + superheat + K
    return {
        "p_evap": p_evap,
        "p_cond": p_cond,
        "h_suction": PropsSI("H", "P", p_evap, "T", t_suction, f),
        "rho_suction": PropsSI("D", "P", p_evap, "T", t_suction, f),
        "s_suction": PropsSI("S", "P", p_evap, "T", t_suction, f),
        "h_liquid": PropsSI("H", "P", p_bubble, "T", temp_cond - subcooling + K, f),
    }


@pytest.mark.parametrize("fluid", ["R410A", "R32"])
@pytest.mark.parametrize(
    ("temp_evap", "temp_cond"), list(itertools.product(TEMPS_EVAP, TEMPS_COND))
)
def test_cycle_properties_match_coolprop_heos_between_nodes(fluid, temp_evap, temp_cond):
    props = cycle_properties(fluid)
    ref = _oracle(fluid, temp_evap, temp_cond)
    assert props.pressure_sat(temp_evap) == pytest.approx(ref["p_evap"], rel=RTOL)
    assert props.pressure_sat(temp_cond) == pytest.approx(ref["p_cond"], rel=RTOL)
    assert props.enthalpy_suction(temp_evap) == pytest.approx(ref["h_suction"], rel=RTOL)
    assert props.density_suction(temp_evap) == pytest.approx(ref["rho_suction"], rel=RTOL)
    assert props.enthalpy_liquid(temp_cond) == pytest.approx(ref["h_liquid"], rel=RTOL)
    h_dis = PropsSI("H", "P", ref["p_cond"], "S", ref["s_suction"], f"HEOS::{fluid}")
    assert props.enthalpy_discharge_isentropic(temp_evap, temp_cond) == pytest.approx(
        h_dis, rel=RTOL
    )
    # The compressor uses the difference h_2s - h_1 (a tenth of h): hold it to the same 1e-4.
    work = props.enthalpy_discharge_isentropic(temp_evap, temp_cond) - props.enthalpy_suction(
        temp_evap
    )
    assert work == pytest.approx(h_dis - ref["h_suction"], rel=RTOL)


def _oracle_suction(fluid, temp_evap, superheat):
    f = f"HEOS::{fluid}"
    if superheat == 0.0:  # saturated vapour: PT is ambiguous on the line, use the quality
        return (
            PropsSI("H", "T", temp_evap + K, "Q", 1, f),
            PropsSI("D", "T", temp_evap + K, "Q", 1, f),
        )
    p_evap = PropsSI("P", "T", temp_evap + K, "Q", 1, f)
    t = temp_evap + superheat + K
    return PropsSI("H", "P", p_evap, "T", t, f), PropsSI("D", "P", p_evap, "T", t, f)


def _oracle_liquid(fluid, temp_cond, subcooling):
    f = f"HEOS::{fluid}"
    if subcooling == 0.0:
        return PropsSI("H", "T", temp_cond + K, "Q", 0, f)
    p_bubble = PropsSI("P", "T", temp_cond + K, "Q", 0, f)
    return PropsSI("H", "P", p_bubble, "T", temp_cond - subcooling + K, f)


@pytest.mark.parametrize(
    "superheat",
    [
        0.0,
        1.0,
        2.0,
        3.0,
        5.0,
        10.0,
        20.0,
    ],
)
def test_suction_state_matches_coolprop_over_the_allowed_superheats(superheat):
    # HeatPumpParams accepts any superheat in 0..20 K, so every one must give right states.
    props = cycle_properties("R410A", superheat=superheat, subcooling=5.0)
    assert props.superheat == superheat
    for temp_evap in (-20.3, 0.3, 10.3, 25.3):
        h_ref, rho_ref = _oracle_suction("R410A", temp_evap, superheat)
        assert props.enthalpy_suction(temp_evap) == pytest.approx(h_ref, rel=RTOL)
        assert props.density_suction(temp_evap) == pytest.approx(rho_ref, rel=RTOL)


@pytest.mark.parametrize(
    "subcooling",
    [
        0.0,
        0.5,
        1.0,
        2.0,
        3.0,
        5.0,
        8.0,
        20.0,
    ],
)
def test_liquid_state_matches_coolprop_over_the_allowed_subcoolings(subcooling):
    props = cycle_properties("R410A", superheat=5.0, subcooling=subcooling)
    assert props.subcooling == subcooling
    for temp_cond in (6.25, 25.75, 40.25, 45.45, 60.25, 66.25):
        h_ref = _oracle_liquid("R410A", temp_cond, subcooling)
        assert props.enthalpy_liquid(temp_cond) == pytest.approx(h_ref, rel=RTOL)


def test_cycle_properties_are_vectorised():
    props = cycle_properties("R410A")
    temps_e = np.array([[0.0, 5.0], [10.0, 15.0]])
    temps_c = np.full((2, 2), 45.0)
    assert props.enthalpy_discharge_isentropic(temps_e, temps_c).shape == (2, 2)
    # A higher evaporating temperature at the same condensing pressure means less work.
    work = props.enthalpy_discharge_isentropic(temps_e, temps_c) - props.enthalpy_suction(temps_e)
    assert np.all(np.diff(work.ravel()) < 0)


def test_tables_cover_documented_ranges_and_critical_point():
    props = cycle_properties("R410A")
    temp_critical = PropsSI("Tcrit", "HEOS::R410A") - K
    # 1e-9: the same constant from the same library.
    assert props.temp_critical == pytest.approx(temp_critical, rel=1e-9)
    assert props.temp_cond_max <= temp_critical - 3.0 + 1e-12
    assert props.temp_cond_max == pytest.approx(
        TABLE_STEP * round(min(TEMP_COND_RANGE[1], temp_critical - 3.0) / TABLE_STEP), abs=1e-9
    )
    assert TEMP_EVAP_RANGE[0] < TEMPS_EVAP[0] and TEMPS_EVAP[-1] < TEMP_EVAP_RANGE[1]


def test_cycle_properties_is_cached_per_argument_set():
    # functools.lru_cache keys on the call as written, so compare like with like.
    assert cycle_properties("R410A", 5.0, 5.0) is cycle_properties("R410A", 5.0, 5.0)
    assert cycle_properties("R32").fluid == "R32"


@pytest.mark.parametrize(
    ("args", "word"),
    [
        (("R22",), "R22"),
        (("r410a",), "r410a"),
        (("R410A", 25.0, 5.0), "superheat"),
        (("R410A", -1.0, 5.0), "superheat"),
        (("R410A", 5.0, 30.0), "subcooling"),
        (("R410A", 5.0, -0.5), "subcooling"),
    ],
)
def test_bad_arguments_raise_config_error(args, word):
    with pytest.raises(ConfigError, match=word) as info:
        cycle_properties(*args)
    assert isinstance(info.value, ValueError)
    assert isinstance(info.value, HvaclabError)


def test_known_refrigerants():
    assert set(REFRIGERANTS) == {"R410A", "R32"}
