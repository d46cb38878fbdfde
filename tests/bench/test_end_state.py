"""Warm-up and end states: the heat a run leaves in the house, priced, and its uncertainty."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from hvaclab.bench.kpis import (
    LATENT_HEAT,
    Kpis,
    end_state_corrections,
    stored_heat,
    stored_heat_change,
)
from hvaclab.control import reference_id, role_id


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


def test_corrections_price_the_deferred_heat_at_the_runs_cop():
    net = SimpleNamespace(cap_air=3.6e6, cap_mass=0.0, air_mass=0.0)  # 1 kWh per K of air

    def state(temp):
        return {"temp_in": temp, "temp_mass": 0.0, "hum_ratio_in": 0.0}

    # "warm" runs 3 K warmer than the reference throughout, and ends 1 K warmer still;
    # "cool" starts like the reference and ends 1 K cooler.
    change = {
        "ref": stored_heat_change(state(26.0), state(26.0), net, 0.0),
        "warm": stored_heat_change(state(29.0), state(30.0), net, 0.0),
        "cool": stored_heat_change(state(26.0), state(25.0), net, 0.0),
    }
    assert change["warm"] == pytest.approx(1.0) and change["cool"] == pytest.approx(-1.0)
    table = {
        "ref": _kpis(40.0, 3.0, change["ref"], (2.5, 3.5)),
        "warm": _kpis(36.0, 4.0, change["warm"], (3.0, 5.0)),
        "cool": _kpis(45.0, 2.5, change["cool"], (2.0, 3.0)),
    }
    ends = end_state_corrections(table, "ref")
    assert ends["ref"].heat_stored == 0.0 and ends["ref"].energy_corrected == 40.0
    # Only the change over the period counts: +1 kWh deferred, not the +4 of its end state
    # (running warm throughout is a saving the discomfort KPIs price, not deferred cooling).
    assert ends["warm"].heat_stored == pytest.approx(1.0)
    assert ends["warm"].energy_correction == pytest.approx(1.0 / 4.0)  # at its own COP
    assert ends["warm"].energy_corrected == pytest.approx(36.25)
    # Half the range of 1 kWh / COP over its own 10th-90th percentile COPs, 3..5.
    assert ends["warm"].uncertainty == pytest.approx(1.0 * (1 / 3.0 - 1 / 5.0) / 2)
    assert ends["cool"].heat_stored == pytest.approx(-1.0)
    assert ends["cool"].energy_corrected == pytest.approx(45.0 - 1.0 / 2.5)  # credited
    with pytest.raises(KeyError):
        end_state_corrections(table, "absent")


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
        expected = row["energy_elec"] + row["heat_stored_end"] / row["cop_mean"]
        assert row["energy_elec_corrected"] == pytest.approx(expected, rel=1e-12), cid
        assert row["energy_correction_uncertainty"] >= 0.0
    assert table[reference_id()]["heat_stored_end"] == 0.0
    assert result.end_states[ids[0]].reference == reference_id()
    # The files cover the period only: 12 h of 10 s rows from t = 0 (the warm-up left out).
    write_benchmark(result, tmp_path, wall_time=0.0)
    lines = (tmp_path / "timeseries" / f"{reference_id()}.csv").read_text().splitlines()
    assert len(lines) == 1 + 12 * 360 and lines[1].startswith("0")
    payload = json.loads((tmp_path / "kpis.json").read_text())
    assert payload["end_state"]["reference"] == reference_id()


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
