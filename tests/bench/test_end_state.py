"""Warm-up and end states: the heat a run leaves in the house, its worth by run-outs, and its
uncertainty."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from hvaclab.bench.end_state import (
    COMMON,
    MEET_TOLERANCE,
    RunOut,
    RunOuts,
    end_state_corrections,
    house_state,
)
from hvaclab.bench.kpis import LATENT_HEAT, Kpis, stored_heat, stored_heat_change
from hvaclab.control import reference_id, role_id
from hvaclab.errors import ConfigError
from hvaclab.weather.core import with_runout


def _kpis(energy, cop, heat=0.0, cop_range=(float("nan"), float("nan"))):
    values = dict.fromkeys(Kpis.__dataclass_fields__, 0.0)
    values.update(energy_elec=energy, cop_mean=cop, compressor_starts=0, heat_stored_change=heat)
    values.update(cop_p10=cop_range[0], cop_p90=cop_range[1])
    return Kpis(**values)


def test_stored_heat_is_the_houses_sensible_and_latent_heat():
    net = SimpleNamespace(cap_air=2.0e6, cap_mass=2.0e7, air_mass=400.0)
    a = {"temp_in": 26.0, "temp_mass": 27.0, "hum_ratio_in": 0.010}
    b = {"temp_in": 25.0, "temp_mass": 26.5, "hum_ratio_in": 0.009}
    diff = stored_heat(a, net, 4.0) - stored_heat(b, net, 4.0)
    # 2 MJ/K x 1 K + 20 MJ/K x 0.5 K + 2.45 MJ/kg x 400 kg x 4 x 0.001 kg/kg
    assert diff == pytest.approx(2.0e6 + 1.0e7 + LATENT_HEAT * 1.6, rel=1e-12)
    assert stored_heat_change(b, a, net, 4.0) == pytest.approx(diff / 3.6e6, rel=1e-12)  # kWh


def _out(energy, stored=0.0, temp=(26.0, 26.0), cop=3.0):
    return RunOut(energy=energy, stored=stored, temp_in=temp[0], temp_mass=temp[1], cop=cop)


def test_corrections_are_the_run_outs_energy_differences():
    # Each run: (start run-out, end run-out) under each common controller. "warm" ends the
    # period with a house whose run-out costs 0.6 kWh more than from its start, 0.1 kWh more
    # than the reference's difference (0.5); held 1 K lower, 0.3 kWh more.
    main, second = COMMON
    runouts = {
        "ref": {main: (_out(10.0), _out(10.5)), second: (_out(12.0), _out(12.2))},
        "warm": {main: (_out(9.9), _out(10.5)), second: (_out(11.9), _out(12.4))},
        "cool": {main: (_out(10.0), _out(10.2)), second: (_out(12.0), _out(12.0))},
    }
    table = {
        "ref": _kpis(40.0, 3.0, 0.0),
        "warm": _kpis(36.0, 4.0, 1.0),
        "cool": _kpis(45.0, 2.5, -1.0),
    }
    ends = end_state_corrections(table, "ref", runouts)
    assert ends["ref"].energy_correction == 0.0 and ends["ref"].energy_corrected == 40.0
    assert ends["ref"].uncertainty == 0.0 and ends["ref"].met
    # 0.6 - 0.5 under PI + hysteresis; 0.5 - 0.2 under the second: half of 0.2 apart.
    assert ends["warm"].energy_correction == pytest.approx(0.1)
    assert ends["warm"].energy_corrected == pytest.approx(36.1)
    assert ends["warm"].uncertainty == pytest.approx(0.1)
    assert ends["warm"].heat_stored == pytest.approx(1.0)  # kept for information
    assert ends["cool"].energy_correction == pytest.approx(-0.3)  # credited
    assert ends["cool"].uncertainty == pytest.approx(0.05)
    # Run-outs that have not settled: the stored heat they still differ by counts at the
    # reference's COP, in the correction and in its uncertainty, and they have not met.
    runouts["late"] = {main: (_out(10.0), _out(10.5, 0.3, (26.5, 26.1))),
                       second: (_out(12.0), _out(12.2, 0.3))}  # fmt: skip
    table["late"] = _kpis(40.0, 3.0, 0.3)
    late = end_state_corrections(table, "ref", runouts)["late"]
    assert late.energy_correction == pytest.approx(0.3 / 3.0)
    assert late.uncertainty == pytest.approx(0.3 / 3.0)
    assert not late.met
    with pytest.raises(KeyError):
        end_state_corrections(table, "absent", runouts)


def test_runout_weather_repeats_the_last_day_or_takes_the_following_data(shared_weather_dir):
    from hvaclab.weather import load_weather, read_epw, tirana_2023_07

    window = tirana_2023_07()
    after, how = with_runout(window, 48.0)
    assert how == "last day repeated"
    assert after.start == window.data.index[-1] and after.duration == 48 * 3600.0
    last_day = window.data[window.data.index > window.data.index[-1] - pd.Timedelta(days=1)]
    for shift in (1, 2):  # the copies, a day and two days on
        copy = after.data.loc[last_day.index + pd.Timedelta(days=shift)]
        assert np.array_equal(copy.to_numpy(), last_day.to_numpy())
    assert with_runout(window, 6.0)[0].duration == 6 * 3600.0
    year = load_weather("tirana-year")
    window = year.select("07-15", 48.0)
    after, how = with_runout(window, 24.0, year)
    assert how == "following data"
    assert after.data.equals(year.select("07-17", 24.0).data)
    assert with_runout(year.select("12-31", 24.0), 24.0, year)[1] == "last day repeated"
    chicago = read_epw(shared_weather_dir / "chicago.epw")  # a typical year wraps around
    after, how = with_runout(chicago.select("12-31", 24.0), 24.0, chicago)
    assert how == "following data" and after.duration == 24 * 3600.0
    assert np.array_equal(after.data["temp_out"].to_numpy()[1:],
                          chicago.data["temp_out"].to_numpy()[:24])  # fmt: skip
    for bad in (0.0, -1.0, 1000.0, 0.1):
        with pytest.raises(ConfigError):
            with_runout(window, bad)


def test_a_warmer_end_state_costs_less_than_its_heat_at_the_cop():
    # The run-out of a house whose mass ends 1 K warmer: PI + hysteresis removes that heat
    # over the next hours, while part of it leaks out through the envelope (in the night's
    # cooler air) on its own; so it costs more than nothing and less than all of it at the
    # run-out's COP, the former rule's price. After 24 h the two run-outs have met.
    from hvaclab import Scenario

    scenario = Scenario()
    outs = RunOuts(scenario)
    base = {"temp_in": 26.0, "temp_mass": 26.5, "hum_ratio_in": 0.0105}
    warm = dict(base, temp_mass=27.5)
    a = outs.run(house_state(base))
    b = outs.run(house_state(warm))
    heat = outs.plant.network.cap_mass * 1.0 / 3.6e6  # 1 K of mass [kWh]
    extra = b.energy - a.energy
    assert 0.0 < extra < heat / a.cop
    assert abs(b.temp_mass - a.temp_mass) < MEET_TOLERANCE
    assert abs(b.temp_in - a.temp_in) < MEET_TOLERANCE
    assert outs.run(house_state(warm), COMMON[0]) is b  # cached
    print(f"\n1 K of mass ({heat:.2f} kWh th): {extra:.3f} kWh by the run-out, "
          f"{heat / a.cop:.3f} kWh at its COP {a.cop:.2f}")  # fmt: skip


def test_the_benchmarks_table_applies_the_correction_to_its_own_runs(tmp_path):
    import json

    from hvaclab import Scenario
    from hvaclab.bench.benchmark import run_benchmark
    from hvaclab.report.files import write_benchmark
    from hvaclab.weather import tirana_2023_07

    ids = (role_id("thermostat"), reference_id(), "pi-variable-setpoint")
    result = run_benchmark(Scenario(tirana_2023_07().select(hours=12.0)), controllers=ids)
    table = result.kpi_table()
    for cid, row in table.items():
        end = result.end_states[cid]
        assert row["energy_end_correction"] == end.energy_correction
        assert row["energy_elec_corrected"] == pytest.approx(
            row["energy_elec"] + row["energy_end_correction"], rel=1e-12
        ), cid
        assert row["energy_correction_uncertainty"] >= 0.0
        assert end.met, cid  # the run-outs settle within their 24 h
    assert table[reference_id()]["heat_stored_end"] == 0.0
    assert table[reference_id()]["energy_end_correction"] == 0.0
    assert result.end_states[ids[0]].reference == reference_id()
    assert result.runout_weather == "last day repeated"
    # The files cover the period only: 12 h of 10 s rows from t = 0 (the warm-up left out).
    write_benchmark(result, tmp_path, wall_time=0.0)
    lines = (tmp_path / "timeseries" / f"{reference_id()}.csv").read_text().splitlines()
    assert len(lines) == 1 + 12 * 360 and lines[1].startswith("0")
    payload = json.loads((tmp_path / "kpis.json").read_text())
    assert payload["end_state"]["reference"] == reference_id()
    assert payload["end_state"]["runout_weather"] == "last day repeated"
    assert payload["end_state"]["runouts_met"][reference_id()] is True


@pytest.mark.xdist_group("default_benchmark")  # its readers on one worker: it runs once
def test_energies_converge_with_the_warmup(default_benchmark):
    # 24 h against 72 h of warm-up (the bundled profile's first day repeated): energies within
    # 0.5 % (measured: 0.01-0.10 % for the classical controllers). An MPC too (its model is
    # identified over warm-up and period, so the warm-up changes it). Each controller's run
    # is its own in a benchmark of several (tests/bench/test_case_runner.py).
    from hvaclab import Scenario
    from hvaclab.bench.benchmark import run_benchmark

    ids = (role_id("thermostat"), reference_id())
    short = default_benchmark  # the default 24 h warm-up
    assert short.scenario.warmup_hours == 24.0
    long = run_benchmark(Scenario(warmup_hours=72.0), (*ids, "mpc"))
    for cid in (*ids, "mpc"):
        a, b = short.kpis[cid].energy_elec, long.kpis[cid].energy_elec
        assert abs(b - a) / a < 0.005, cid
    # Without a warm-up the run starts from the initial 26 °C with the unit off.
    none = run_benchmark(Scenario(warmup_hours=0.0), ids)
    assert none.warmup_weather == "none"
    assert none.test_run(reference_id()).plant.timeseries["temp_in"].iloc[0] == 26.0
    assert short.test_run(reference_id()).plant.timeseries["temp_in"].iloc[0] != 26.0


def test_the_second_run_outs_hold_the_house_lower():
    # The reference as the benchmark runs it, and the same held SHIFT lower: its band moved
    # down (its set-point follows the band), or its own set-point where the benchmark sets one.
    from hvaclab import Scenario
    from hvaclab.bench.end_state import SHIFT
    from hvaclab.bench.provenance import controller_settings

    def setpoints(outs):
        return [controller_settings(reference_id(), outs.controllers[k])["setpoint"]
                for k in COMMON]  # fmt: skip

    assert setpoints(RunOuts(Scenario())) == [26.0, 26.0 - SHIFT]
    own = RunOuts(Scenario(), {reference_id(): {"setpoint": 25.5}})
    assert setpoints(own) == [25.5, 25.5 - SHIFT]
