"""EN 14825 SCOP: bins, a hand computation, the standard's worked example, bad input."""

from __future__ import annotations

import pytest

from hvaclab.errors import ConfigError
from hvaclab.sizing import reference_heating, sources
from hvaclab.sizing.scop import CLIMATES, MODE_HOURS, DeclaredPoint, degraded_cop, scop, scop_all


def test_bin_hours_of_the_three_seasons():
    # EN 14825:2018 Annex B / Reg. 206/2012 Annex II: 4910, 3590 and 6446 h.
    assert sum(CLIMATES["average"].bin_hours) == 4910
    assert sum(CLIMATES["warmer"].bin_hours) == 3590
    assert sum(CLIMATES["colder"].bin_hours) == 6446
    assert CLIMATES["average"].bin_temps[0] == -10 and CLIMATES["colder"].bin_temps[0] == -22
    assert CLIMATES["warmer"].bin_temps == tuple(float(t) for t in range(2, 16))
    # the part-load points: A -7 °C at 88 %, B +2 °C at 54 %, C 35 %, D 15 % (average)
    pl = CLIMATES["average"].part_load_ratio
    assert [round(100 * float(pl(t))) for t in (-7, 2, 7, 12)] == [88, 54, 35, 15]


def test_constant_cop_unit_without_cycling_is_its_cop():
    # A unit that modulates to any load at COP 3 with plenty of capacity: SCOPon = 3 exactly.
    result = scop(lambda t: (1e6, lambda q: 3.0), "average", pdesignh=5000.0)
    assert result["scop_on"] == pytest.approx(3.0) and result["scop_net"] == pytest.approx(3.0)
    assert result["q_backup"] == 0.0 and result["tbiv"] == -10.0


def test_hand_computation_with_cycling_backup_and_off_mode():
    # Warmer season (2..15 °C), design load 4 kW at +2 °C. The unit: full capacity 3.5 kW, so
    # at +2 °C back-up supplies 0.5 kW; minimum capacity 1.5 kW, so it cycles where the load
    # is smaller; COP 4 at any capacity. Cdh 0.25. Off-mode powers 10 W (thermostat off) and
    # 20 W (crankcase), reversible: HTO = HCK = 755 h, HHE = 1400 h.
    unit = lambda t: (3500.0, lambda q: 4.0, 1500.0)  # noqa: E731
    result = scop(unit, "warmer", pdesignh=4000.0, power_to=10.0, power_ck=20.0)
    hours = dict(zip(CLIMATES["warmer"].bin_temps, CLIMATES["warmer"].bin_hours, strict=True))
    heat = energy = hp_heat = hp_energy = 0.0
    for t, h in hours.items():
        load = 4000.0 * (t - 16.0) / (2.0 - 16.0)
        backup = max(load - 3500.0, 0.0)
        cr = min(load / 1500.0, 1.0)
        cop = 4.0 * (1.0 - 0.25 * (1.0 - cr))
        heat += h * load
        energy += h * ((load - backup) / cop + backup)
        hp_heat += h * (load - backup)
        hp_energy += h * (load - backup) / cop
    assert result["scop_on"] == pytest.approx(heat / energy, rel=1e-12)
    assert result["scop_net"] == pytest.approx(hp_heat / hp_energy, rel=1e-12)
    q_h = 4000.0 * 1400.0
    q_he = q_h / (heat / energy) + 755.0 * 10.0 + 755.0 * 20.0
    assert result["scop"] == pytest.approx(q_h / q_he, rel=1e-12)
    assert result["tbiv"] == 4.0  # +3 °C needs back-up (3714 W), +4 °C not (3429 W)
    assert result["points"]["C"]["cr"] == 1.0  # 2571 W: it modulates to the load
    assert result["points"]["D"]["cr"] == pytest.approx(4000 * 4 / 14 / 1500)  # it cycles


def test_operation_limit_turns_the_heat_pump_off():
    unit = lambda t: (1e6, lambda q: 3.0)  # noqa: E731
    result = scop(unit, "average", pdesignh=5000.0, tol=-5.0)
    cold = [b for b in result["bins"] if b["temp"] < -5]
    assert all(b["elbu"] == b["load"] and b["cop_bin"] == 0.0 for b in cold)
    assert result["scop_on"] < 3.0 and result["scop_net"] == pytest.approx(3.0)


def test_en14825_annex_h_worked_example():
    # EN 14825:2018 Annex H (fixed-capacity air-to-water unit, low temperature, average season,
    # Cdh 0.9, Pdesignh 11.46 kW, Tbiv -6 °C, TOL -10 °C), test points as transcribed in
    # SharodX/keymark-heat-pumps (scripts/analysis/calculate_scop_en14825.py, commit b294ccc):
    # the standard gives SCOPon 3.61. This implementation gives 3.625 (that one 3.60): the
    # standard's table rounds its intermediate values; agreement to 0.4 %.
    points = [
        DeclaredPoint(-7, 9.55, 3.26),
        DeclaredPoint(2, 11.17, 4.00),
        DeclaredPoint(7, 12.66, 4.91),
        DeclaredPoint(12, 14.3, 5.5),
        DeclaredPoint(-10, 7.8, 2.6),
        DeclaredPoint(-6, 9.7, 3.3),
    ]
    result = scop(points, "average", pdesignh=11.46, tol=-10.0, degradation="water")
    assert result["scop_on"] == pytest.approx(3.61, abs=0.02)
    assert result["tbiv"] == -6.0
    assert result["cdh"] == 0.9


def test_degradation_forms():
    assert degraded_cop(4.0, 1.0, 0.25) == 4.0
    assert degraded_cop(4.0, 0.5, 0.25) == pytest.approx(4.0 * (1 - 0.25 * 0.5))
    assert degraded_cop(4.0, 0.5, 0.9, "water") == pytest.approx(4.0 * 0.5 / (0.45 + 0.1))


def test_default_design_load_makes_full_capacity_meet_the_load_at_tbiv():
    unit = lambda t: (3000.0 + 100.0 * t, lambda q: 3.0)  # noqa: E731
    result = scop(unit, "average")  # Tbiv -7 °C by default
    assert result["pdesignh"] == pytest.approx((3000.0 - 700.0) / (23.0 / 26.0))
    assert result["tbiv"] == -7.0
    with pytest.raises(ConfigError, match="bivalent"):
        scop(unit, "average", tbiv=5.0)


def test_sources_and_energyplus_coil_give_plausible_scops():
    unit = sources.load_sources()[0]
    model = sources.heating_unit(unit)
    tol = min(p.temp_out for p in unit.mode_points("heating"))
    for result in scop_all(model, tol=tol).values():
        assert 1.5 < result["scop"] < 6.0
    coil = scop_all(reference_heating.heating_unit(8000.0))
    assert coil["average"]["tol"] == -5.0  # the coil's minimum compressor temperature
    assert 1.5 < coil["average"]["scop"] < coil["warmer"]["scop"] < 6.0


def test_mode_hours():
    assert MODE_HOURS["reversible"]["average"]["HE"] == 1400.0
    assert MODE_HOURS["heating-only"]["colder"]["HE"] == 2100.0


@pytest.mark.parametrize(
    "kwargs",
    [
        {"climate": "tropical"},
        {"degradation": "steam"},
        {"appliance": "fridge"},
        {"cdh": 1.5},
        {"pdesignh": -1.0},
        {"power_to": -1.0},
    ],
)
def test_bad_input(kwargs):
    with pytest.raises(ConfigError):
        scop(lambda t: (5000.0, lambda q: 3.0), **kwargs)


def test_bad_declared_points():
    with pytest.raises(ConfigError):
        scop([DeclaredPoint(2.0, 5.0, 3.0)], pdesignh=5.0)
    with pytest.raises(ConfigError):
        scop([DeclaredPoint(2.0, 5.0, 3.0), DeclaredPoint(7.0, -1.0, 3.0)], pdesignh=5.0)
