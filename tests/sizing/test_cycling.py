"""EN 14825's degradation coefficient from the dynamic plant (hvaclab.sizing.cycling)."""

from __future__ import annotations

import pytest

from hvaclab.errors import ConfigError
from hvaclab.plant.heat_pump import HeatPumpParams
from hvaclab.sizing.cycling import (
    TESTS,
    CyclicTest,
    degradation_coefficient,
    without_cycling_physics,
)

HP = HeatPumpParams()


@pytest.fixture(scope="module")
def default_cd():
    return {mode: degradation_coefficient(HP, mode) for mode in ("cool", "heat")}


@pytest.mark.parametrize("mode", ["cool", "heat"])
def test_the_plants_cd_is_physical_and_near_the_standards_default(default_cd, mode):
    result = default_cd[mode]
    assert result.mode == mode and result.cd_default == 0.25
    # Measured coefficients of residential units span about 0.05-0.3 (0.11 cooling and 0.26
    # heating on ORNL's field-tested heat pump, ASHRAE Trans. 91(2B), 1985).
    assert 0.1 < result.cd < 0.35
    # 6 min on in 30 min: a load factor below the on-time's 0.2, a cyclic efficiency below the
    # steady one.
    assert 0.1 < result.clf < 0.2
    assert 0.6 < result.plf < 1.0
    assert result.efficiency_cyclic < result.efficiency_steady
    assert result.capacity_steady > 2000.0  # the minimum speed's capacity


def test_cd_grows_with_the_coils_time_constant():
    cds = [degradation_coefficient(HP.replace(tau_evap=tau)).cd for tau in (30.0, 60.0, 90.0)]
    assert cds[0] < cds[1] < cds[2]


def test_migration_raises_cd(default_cd):
    # A test that fails if migration is ignored: the migrated charge costs capacity at every
    # start after the test's 24 min off.
    without = degradation_coefficient(HP.replace(migration_loss=0.0))
    assert default_cd["cool"].cd > without.cd + 0.03
    old = degradation_coefficient(without_cycling_physics(HP))
    assert old.cd < default_cd["cool"].cd


def test_the_test_room_holds_its_state():
    # The cyclic test's room: its air moves by hundredths of a kelvin over the test.
    from hvaclab.plant.plant import Plant
    from hvaclab.plant.state import PlantState
    from hvaclab.sizing.cycling import calorimeter_room, constant_weather

    test = TESTS["cool"]
    weather = constant_weather(test, 7200.0)
    initial = PlantState(temp_in=test.temp_in, temp_mass=test.temp_in)
    plant = Plant(calorimeter_room(test.temp_in), HP, weather, initial=initial)
    ts = plant.run(HP.command_min).timeseries  # 2 h at minimum speed, longer than the tests
    assert abs(ts["temp_in"] - test.temp_in).max() < 0.05


def test_bad_requests_are_config_errors():
    with pytest.raises(ConfigError, match="no cyclic test"):
        degradation_coefficient(HP, "dry")
    with pytest.raises(ConfigError, match="does not divide"):
        degradation_coefficient(HP, dt=7.0)
    with pytest.raises(ConfigError, match="reversible"):
        degradation_coefficient(HP.replace(reversible=False), "heat")
    custom = CyclicTest("cool", 26.7, 13.9, 19.4, 13.9)  # AHRI's dry-coil I1 conditions
    assert degradation_coefficient(HP, test=custom).test is custom
