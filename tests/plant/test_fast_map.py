"""The first run's set-up: a map solved on every core, at its own site's pressure, and the
refrigerant tables built ahead on another core (issue 27)."""

from __future__ import annotations

import os

import numpy as np
import pytest

from hvaclab import psychro
from hvaclab.plant import performance_map as pm
from hvaclab.plant import refrigerant as rf
from hvaclab.plant.heat_exchanger import _sat_enthalpy, _sat_temp_from_enthalpy
from hvaclab.plant.heat_pump import HeatPumpParams, solve_cycle
from hvaclab.plant.newton import remember_last

HP = HeatPumpParams()
#: Barometric pressure at Denver (1609 m), by the standard atmosphere. [Pa]
DENVER = float(psychro.pressure_at_altitude(1609.0))


@pytest.fixture
def small_grid(monkeypatch):
    """A 3 x 2 x 3 x 2 cooling grid and a 3 x 2 x 2 x 2 heating grid, an empty memory."""
    rf.cycle_properties(HP.refrigerant, HP.superheat, HP.subcooling)
    monkeypatch.setattr(pm, "_SPEED_POINTS", 3)
    monkeypatch.setitem(pm.AXES, "temp_in", (22.0, 6.0, 2))
    monkeypatch.setitem(pm.AXES, "temp_out", (20.0, 10.0, 3))
    monkeypatch.setitem(pm.AXES, "hum_in", (0.008, 0.004, 2))
    monkeypatch.setitem(pm.HEATING_AXES, "temp_in", (18.0, 4.0, 2))
    monkeypatch.setitem(pm.HEATING_AXES, "temp_out", (-5.0, 10.0, 2))
    monkeypatch.setitem(pm.HEATING_AXES, "rel_hum_out", (0.5, 0.4, 2))
    monkeypatch.setattr(pm, "_MEMORY", {})


@pytest.mark.parametrize("mode", pm.MODES)
def test_the_grid_solved_by_workers_equals_it_solved_in_one_piece(small_grid, mode):
    # Every node is solved on its own: splitting the speeds among processes changes no bit.
    whole = pm._solve_speeds(HP.cycle, DENVER, mode, np.arange(pm._SPEED_POINTS))
    assert np.array_equal(pm._solve_grid(HP.cycle, DENVER, mode), whole)


def test_a_map_is_solved_at_its_sites_pressure(small_grid, monkeypatch, tmp_path):
    # No interpolation in pressure: the map at Denver's pressure is the cycle solved there,
    # and differs from sea level's by far more than the solver's tolerance.
    monkeypatch.setenv("HVACLAB_CACHE_DIR", str(tmp_path))
    denver = pm.performance_map(HP, pressure=DENVER)
    sea = pm.performance_map(HP, pressure=psychro.P_STANDARD)
    speed, temp_in, temp_out, hum = np.meshgrid(*(denver.axis(i) for i in range(4)),
                                                indexing="ij")  # fmt: skip
    hum = np.minimum(hum, psychro.hum_ratio_sat(temp_in, DENVER))
    direct = solve_cycle(HP, speed, temp_in, hum, temp_out, DENVER)
    for j, name in enumerate(pm.QUANTITIES):
        np.testing.assert_allclose(denver.values[..., j], direct[name], rtol=1e-12, atol=1e-12)
    capacity = denver.values[..., 0] + denver.values[..., 1]
    sea_capacity = sea.values[..., 0] + sea.values[..., 1]
    assert np.max(np.abs(capacity / sea_capacity - 1.0)) > 0.01
    assert len(list(tmp_path.glob("map-*.npy"))) == 2


def test_the_saturated_air_inversion_and_its_analytic_slope():
    temp = np.linspace(-15.0, 35.0, 11)
    p_sat, slope = psychro.sat_water_and_slope(temp)
    np.testing.assert_allclose(p_sat, psychro.sat_vapour_pressure(temp, over_ice=False),
                               rtol=1e-14)  # fmt: skip
    step = 1e-4
    ln = np.log(psychro.sat_vapour_pressure(temp + step, over_ice=False))
    ln_back = np.log(psychro.sat_vapour_pressure(temp - step, over_ice=False))
    np.testing.assert_allclose(slope, (ln - ln_back) / (2 * step), rtol=1e-7)
    # The inversion finds the temperature back from a guess 8 K off, at two pressures.
    for pressure in (psychro.P_STANDARD, DENVER):
        found = _sat_temp_from_enthalpy(_sat_enthalpy(temp, pressure), temp + 8.0, pressure)
        np.testing.assert_allclose(found, temp, atol=1e-10)


def test_remember_last_reuses_the_result_for_the_same_array_and_index():
    calls = []

    @remember_last
    def double(x, index):
        calls.append(1)
        return 2.0 * x[index]

    x, index = np.arange(5.0), np.array([1, 3])
    first = double(x, index)
    assert double(x, index.copy()) is first and len(calls) == 1  # the index by value
    assert np.array_equal(double(x.copy(), index), first) and len(calls) == 2  # x by identity
    assert np.array_equal(double(x, np.array([0])), [0.0]) and len(calls) == 3


def test_prefetch_builds_the_tables_in_another_process(monkeypatch, tmp_path):
    real = rf._load_or_tabulate("R410A", 5.0, 5.0)  # from the cache as it is
    monkeypatch.setenv("HVACLAB_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(rf, "workers_available", lambda: 2)
    marker = tmp_path / "built-by"

    def tabulate(fluid, superheat, subcooling):  # CoolProp's seconds left out
        marker.write_text(str(os.getpid()))
        return real

    monkeypatch.setattr(rf, "_tabulate", tabulate)
    assert rf.prefetch("R410A", 5.0, 5.0)
    assert not rf.prefetch("R410A", 5.0, 5.0)  # one build at a time
    tables = rf._load_or_tabulate("R410A", 5.0, 5.0)  # waits for it, then reads its file
    assert int(marker.read_text()) != os.getpid()
    assert all(np.array_equal(tables[name], real[name]) for name in real)
    assert not rf._PREFETCH
    assert not rf.prefetch("R410A", 5.0, 5.0)  # on disk now
    monkeypatch.setattr(rf, "workers_available", lambda: 1)
    monkeypatch.setenv("HVACLAB_CACHE_DIR", str(tmp_path / "other"))
    assert not rf.prefetch("R410A", 5.0, 5.0)  # one core: nothing to gain
    assert not rf.prefetch("R600", 5.0, 5.0)  # not a refrigerant hvaclab knows


def test_the_kernel_compiled_ahead_on_a_stand_in_map_leaves_no_map_behind(monkeypatch):
    from hvaclab.plant import plant as plant_module
    from hvaclab.plant import warmup

    stand_in = warmup._stand_in_map(HP)
    real_grid = pm._grid(HP.cycle, "cool")
    assert (stand_in.lower, stand_in.step, stand_in.shape) == real_grid
    assert stand_in.values.shape == (*real_grid[2], len(pm.QUANTITIES))
    monkeypatch.setattr(pm, "_MEMORY", {})
    monkeypatch.setattr(warmup, "kernel_cached", lambda: False)
    original = plant_module.performance_map
    assert warmup.compile_kernel(HP) is warmup.kernel.AVAILABLE
    assert plant_module.performance_map is original and not pm._MEMORY
    monkeypatch.setattr(warmup, "kernel_cached", lambda: True)
    assert not warmup.compile_kernel(HP)
