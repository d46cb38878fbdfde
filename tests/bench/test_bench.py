"""KPIs against hand-computed series, and the ``hvaclab benchmark`` command."""

from __future__ import annotations

import json
import shutil
import subprocess

import numpy as np
import pandas as pd
import pytest

from hvaclab.bench.benchmark import VERDICT_UNITS
from hvaclab.bench.kpis import (
    END_STATE_UNITS,
    KPI_UNITS,
    TIMING_KPIS,
    compressor_starts,
    kpis,
    peak_demand,
)
from hvaclab.cli import EXIT_BAD_INPUT, main
from hvaclab.control.base import ComfortBand


def _series(temp, power, command=None, running=None, rel_hum=None):
    n = len(temp)
    rel_hum = np.full(n, 50.0) if rel_hum is None else np.asarray(rel_hum, dtype=float)
    command = np.zeros(n) if command is None else np.asarray(command, dtype=float)
    running = (command > 0) if running is None else np.asarray(running)
    return pd.DataFrame(
        {
            "temp_in": np.asarray(temp, dtype=float),
            "temp_op": np.asarray(temp, dtype=float) + 1.0,
            "rel_hum_in": rel_hum,
            "power_elec": np.asarray(power, dtype=float),
            "power_cool": 3.0 * np.asarray(power, dtype=float),
            "command": command,
            "running": running.astype(int),
        }
    )


def test_kpis_on_a_hand_computed_series():
    # Six samples 600 s apart; band 24-27 °C.
    temp = [26.0, 28.0, 28.0, 26.0, 23.0, 24.0]
    power = [1000.0, 2000.0, 2000.0, 0.0, 0.0, 500.0]
    command = [0.5, 1.0, 1.0, 0.0, 0.0, 0.3]
    k = kpis(_series(temp, power, command), 600.0, ComfortBand(24.0, 27.0))
    # Energy: (1000 + 2000 + 2000 + 0 + 0 + 500) W x 600 s = 3.3e6 J = 0.91667 kWh.
    assert k.energy_elec == pytest.approx(5500 * 600 / 3.6e6)
    assert k.cop_mean == pytest.approx(3.0)
    # Above 27: 0, 1, 1, 0 -> trapezoids 0.5 + 1 + 0.5 = 2 K x 600 s = 1/3 K h.
    assert k.discomfort_hot == pytest.approx(2 * 600 / 3600)
    # Below 24: 0, 1, 0 at samples 3..5 -> 0.5 + 0.5 = 1 K x 600 s = 1/6 K h.
    assert k.discomfort_cold == pytest.approx(600 / 3600)
    assert k.discomfort == pytest.approx(3 * 600 / 3600)
    assert k.violation_max == pytest.approx(1.0)
    assert k.time_in_band == pytest.approx(100 * 3 / 6)  # 26, 26, 24 are inside
    assert k.compressor_starts == 2  # running at the start, then again at the end
    assert k.speed_travel == pytest.approx(0.5 + 0 + 1 + 0 + 0.3)
    assert k.temp_in_mean == pytest.approx(np.mean(temp))
    assert k.temp_op_mean == pytest.approx(np.mean(temp) + 1.0)
    assert set(k.to_dict()) == set(KPI_UNITS)


def test_kpis_score_the_band_on_its_basis_and_count_humid_hours():
    temp = [26.0, 28.0, 28.0, 26.0, 23.0, 24.0]  # operative: each 1 K warmer
    rel_hum = [55.0, 65.0, 75.0, 50.0, 50.0, 61.0]
    series = _series(temp, [0.0] * 6, rel_hum=rel_hum)
    k = kpis(series, 600.0, ComfortBand(24.0, 27.0, "operative"))
    # Operative 27, 29, 29, 27, 24, 25: above 27 by 0, 2, 2, 0 -> 1 + 2 + 1 = 4 K x 600 s.
    assert k.discomfort_hot == pytest.approx(4 * 600 / 3600)
    assert k.discomfort_cold == 0.0  # 24 is on the limit, not below
    assert k.time_in_band == pytest.approx(100 * 4 / 6)
    # On air temperature the same band gives the hand-computed values of the test above.
    assert kpis(series, 600.0, ComfortBand(24.0, 27.0)).discomfort == pytest.approx(0.5)
    # Relative humidity above 60 %: 3 samples; above 70 %: 1 (600 s each).
    assert k.hours_rh_above_60 == pytest.approx(3 * 600 / 3600)
    assert k.hours_rh_above_70 == pytest.approx(600 / 3600)


def test_peak_demand_is_the_highest_15_minute_bin_average():
    # 10 s steps, bins of 90 steps from the start (BOPTEST).
    power = np.array([3000.0] * 90 + [1000.0] * 90 + [0.0] * 20)
    assert peak_demand(power, 10.0) == pytest.approx(3.0)
    # A peak straddling two bins is split between them (not a sliding window).
    power = np.array([0.0] * 45 + [4000.0] * 90 + [0.0] * 45)
    assert peak_demand(power, 10.0) == pytest.approx(2.0)
    power = np.array([4000.0] * 45 + [0.0] * 100)  # 7.5 min at 4 kW in the first bin
    assert peak_demand(power, 10.0) == pytest.approx(2.0)
    assert compressor_starts([0, 1, 1, 0, 1, 0]) == 2


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    assert main(["benchmark", "--out", str(out)]) == 0
    return out


@pytest.mark.slow
def test_benchmark_writes_every_file(default_run):
    out = default_run
    data = json.loads((out / "kpis.json").read_text())
    ids = ["on-off", "pi-hysteresis", "pi-variable-setpoint", "pi-variable-setpoint-gradient",
           "mpc", "mpc-gradient", "mpc-economic"]  # fmt: skip
    assert list(data["controllers"]) == ids
    assert data["units"] == {**KPI_UNITS, **END_STATE_UNITS, **VERDICT_UNITS}
    for cid in ids:
        assert set(data["controllers"][cid]) == set(KPI_UNITS) | set(END_STATE_UNITS) | set(
            VERDICT_UNITS
        )
        assert (out / "timeseries" / f"{cid}.csv").stat().st_size > 100_000
        assert (out / f"run-{cid}.png").stat().st_size > 10_000
    for name in ("weather", "identification", "comparison"):
        assert (out / f"{name}.png").stat().st_size > 10_000
    csv = pd.read_csv(out / "kpis.csv", index_col="controller")
    assert list(csv.index) == ids
    page = (out / "report.html").read_text()
    assert page.startswith("<!DOCTYPE html>") and page.rstrip().endswith("</html>")
    assert page.count("data:image/png;base64,") == 3 + len(ids)
    assert "Recommendation" in page
    assert not list(out.glob(".staging-*"))


@pytest.mark.slow
def test_the_study_headline_on_our_plant(default_run):
    # Reported whatever it is (docs/study-comparison.md); these assertions only pin the
    # direction the physics gives: MPC + gradient uses less energy than PI + hysteresis.
    k = json.loads((default_run / "kpis.json").read_text())["controllers"]
    assert k["mpc-gradient"]["energy_elec"] < k["pi-hysteresis"]["energy_elec"]
    assert k["pi-hysteresis"]["energy_elec"] < k["on-off"]["energy_elec"]
    assert k["mpc-economic"]["discomfort"] < k["mpc-gradient"]["discomfort"]
    # hvaclab's own controller against the study's best: its energy a draw within 0.5 % (it
    # was 0.26 % below before the compressor's part-load calibration, 0.3 % above since, as
    # on the hot-humid climate before: docs/controllers.md), bought with no discomfort.
    economic, gradient = k["mpc-economic"], k["mpc-gradient"]
    assert economic["energy_elec"] == pytest.approx(gradient["energy_elec"], rel=0.005)
    assert economic["discomfort"] <= 0.05 < gradient["discomfort"]


def test_same_seed_gives_identical_kpis_apart_from_timing(tmp_path):
    # 12 h periods: the seed's noise and the MPC's design are those of any period length.
    common = ["--controllers", "on-off,mpc", "--forecast", "noisy:0.8", "--hours", "12"]
    args = [*common, "--seed", "3"]
    first, second = tmp_path / "a", tmp_path / "b"
    assert main(["benchmark", *args, "--out", str(first)]) == 0
    assert main(["benchmark", *args, "--out", str(second)]) == 0

    def stripped(folder):
        data = json.loads((folder / "kpis.json").read_text())
        data.pop("wall_time_s")
        data.pop("compute_time_s", None)
        # What differs between two runs by design: when, where to, and how long.
        for key in ("created", "command_line", "wall_time_s", "compute_time_s"):
            data["provenance"].pop(key)
        for values in data["controllers"].values():
            for key in TIMING_KPIS:
                values.pop(key)
        return data

    assert stripped(first) == stripped(second)
    other = tmp_path / "c"
    assert main(["benchmark", *common, "--seed", "4", "--out", str(other)]) == 0
    assert stripped(other) != stripped(first)  # the seed matters


def _bad_inputs(tmp_path):
    no_temp = tmp_path / "no_temp.csv"
    no_temp.write_text("time,ghi\n2023-07-15T00:00,0\n2023-07-15T01:00,0\n")
    unknown_key = tmp_path / "unknown.toml"
    unknown_key.write_text("[house]\nfloor_area = 120.0\nbasement = true\n")
    negative = tmp_path / "negative.toml"
    negative.write_text("[house]\nfloor_area = -50.0\n")
    bad_toml = tmp_path / "bad.toml"
    bad_toml.write_text("[house\nfloor_area = 1\n")
    return {
        "unknown controller": ["--controllers", "on-off,fuzzy-logic"],
        "weather without temperature": ["--weather", str(no_temp)],
        "unknown TOML key": ["--config", str(unknown_key)],
        "negative floor area": ["--config", str(negative)],
        "broken TOML": ["--config", str(bad_toml)],
        "missing config": ["--config", str(tmp_path / "none.toml")],
        "bad forecast": ["--forecast", "noisy:lots"],
        "period too short": ["--hours", "3"],
        "unit that cannot run": ["--config", str(_unit_min(tmp_path))],
    }


def _unit_min(tmp_path):
    path = tmp_path / "unit.toml"
    path.write_text("[heat_pump]\ncommand_min = 1.0\n")
    return path


@pytest.mark.parametrize(
    "case",
    ["unknown controller", "weather without temperature", "unknown TOML key",
     "negative floor area", "broken TOML", "missing config", "bad forecast",
     "period too short", "unit that cannot run"],
)  # fmt: skip
def test_bad_options_are_one_error_line_and_leave_no_report(case, tmp_path, capsys):
    args = _bad_inputs(tmp_path)[case]
    out = tmp_path / "out"
    status = main(["benchmark", *args, "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == EXIT_BAD_INPUT
    assert len(err) == 1 and err[0].startswith("error: ")
    assert not (out / "report.html").exists()


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("chromium") is None, reason="Chromium is not installed")
def test_report_loads_in_headless_chromium_without_console_errors(default_run, tmp_path):
    # Chromium's --enable-logging=stderr prints console messages; a broken page (bad image
    # data, a script error) shows up there as "Uncaught" or ERROR lines from the page.
    page = (default_run / "report.html").resolve().as_uri()
    done = subprocess.run(
        ["chromium", "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
         "--no-first-run", "--disable-background-networking", "--disable-component-update",
         "--disable-sync", f"--user-data-dir={tmp_path / 'profile'}", "--enable-logging=stderr",
         "--v=0", "--dump-dom", page],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 0
    assert "Recommendation" in done.stdout
    console = [line for line in done.stderr.splitlines() if "CONSOLE" in line]
    assert not [line for line in console if "Uncaught" in line or "ERROR" in line]


def test_a_short_period_benchmarks_too(tmp_path):
    # 6 h: the study's step excitation moves to a quarter of the period, so the
    # identification still sees both command levels.
    out = tmp_path / "short"
    args = ["benchmark", "--hours", "6", "--controllers", "on-off,pi-hysteresis,mpc"]
    assert main([*args, "--out", str(out)]) == 0
    data = json.loads((out / "kpis.json").read_text())
    assert list(data["controllers"]) == ["on-off", "pi-hysteresis", "mpc"]


def test_controllers_respect_the_configured_units_minimum_command():
    # A unit whose compressor cannot run below 0.35: every modulating controller (and the
    # identification excitation behind the MPCs) must command 0 or at least 0.35, never a
    # value the plant would have to round.
    import dataclasses

    from hvaclab import Scenario
    from hvaclab.bench.benchmark import run_benchmark
    from hvaclab.plant.heat_pump import HeatPumpParams
    from hvaclab.weather import tirana_2023_07

    weather = tirana_2023_07().select(hours=16)
    unit = dataclasses.replace(HeatPumpParams(), command_min=0.35)
    ids = ("pi-hysteresis", "pi-variable-setpoint", "mpc", "mpc-economic")
    result = run_benchmark(Scenario(weather, heat_pump=unit), controllers=ids)
    for cid in ids:
        commands = result.runs[cid].controller_log["command"].to_numpy()
        running = commands[commands > 0]
        assert running.size, cid
        assert running.min() >= 0.35 - 1e-12, cid


def test_runs_in_parallel_give_the_serial_results():
    """The controllers' runs in forked workers (the default) equal the runs done in order."""
    from hvaclab import Scenario
    from hvaclab.bench.benchmark import run_benchmark
    from hvaclab.weather import tirana_2023_07

    weather = tirana_2023_07().select(None, 12.0)
    ids = ["on-off", "pi-hysteresis", "mpc"]
    scenario = Scenario(weather, warmup_hours=6.0)
    serial = run_benchmark(scenario, controllers=ids, workers=1)
    forked = run_benchmark(scenario, controllers=ids, workers=2)
    assert list(forked.runs) == list(serial.runs) == ids
    for cid in ids:
        a, b = serial.kpis[cid].to_dict(), forked.kpis[cid].to_dict()
        for key in a:
            if key.startswith("solve_time"):
                continue  # wall-clock timings differ by nature
            assert b[key] == pytest.approx(a[key], rel=1e-12, abs=1e-12, nan_ok=True), key
        ta, tb = serial.runs[cid].plant.timeseries, forked.runs[cid].plant.timeseries
        assert ta.equals(tb)


@pytest.mark.parametrize("fmt, resample", [("csv", None), ("parquet", 60.0)])
def test_files_started_during_the_run_equal_those_written_after(fmt, resample, tmp_path):
    """EarlyFiles (each controller's figure and series drawn while the next one runs, as
    ``hvaclab benchmark`` does) writes the files write_benchmark alone writes, byte for byte,
    at the plant step as CSV and resampled as Parquet."""
    from hvaclab import Scenario
    from hvaclab.bench.benchmark import run_benchmark
    from hvaclab.io import OutputFolder
    from hvaclab.parallel import Background
    from hvaclab.report.files import EarlyFiles, start_figure_worker, write_benchmark
    from hvaclab.weather import tirana_2023_07

    weather = tirana_2023_07().select(None, 12.0)
    ids = ["on-off", "mpc"]
    folder = OutputFolder(tmp_path / "early", "benchmark").open()
    with Background(initializer=start_figure_worker) as pool:
        early = EarlyFiles(folder.staging, pool, band=ComfortBand(24.0, 27.0), warmup_hours=6.0,
                           timeseries_format=fmt)  # fmt: skip
        early.weather(weather)
        result = run_benchmark(
            Scenario(weather, warmup_hours=6.0), controllers=ids, resample_step=resample,
            on_study=lambda study: early.identification(study, weather), on_run=early.run,
        )  # fmt: skip
        assert {p.name for p in early.paths} >= {"weather.png", "run-mpc.png", f"mpc.{fmt}"}
        with pytest.raises(ValueError, match="OutputFolder"):  # not where they were started
            write_benchmark(result, tmp_path / "elsewhere", early=early)
        write_benchmark(result, folder, early=early, timeseries_format=fmt)
    write_benchmark(result, tmp_path / "after", timeseries_format=fmt)
    names = ["weather.png", "identification.png", "run-on-off.png", "run-mpc.png",
             "comparison.png", f"timeseries/on-off.{fmt}", f"timeseries/mpc.{fmt}"]  # fmt: skip
    for name in names:
        assert (tmp_path / "early" / name).read_bytes() == (tmp_path / "after" / name).read_bytes()
    assert not (tmp_path / "elsewhere").exists()


def test_a_rerun_reads_its_designs_from_the_store_with_the_same_results(tmp_path):
    """With the design store (what ``hvaclab benchmark`` uses), a second benchmark on the same
    plant reads the study's identification and the designs back, and every KPI is the same."""
    from hvaclab import Scenario
    from hvaclab.bench.benchmark import run_benchmark
    from hvaclab.design import clear_design_cache, store
    from hvaclab.weather import tirana_2023_07

    scenario = Scenario(tirana_2023_07().select(None, 12.0), warmup_hours=6.0)
    ids = ["on-off", "mpc", "mpc-economic"]
    results = []
    for _ in range(2):
        clear_design_cache()  # a new command: nothing in this process's cache
        with store.using(tmp_path):
            results.append(run_benchmark(scenario, controllers=ids))
    first, second = results
    assert first.identification_stored is None
    assert second.identification_stored is not None
    assert "read from the design store" in second.identification_note()
    assert all(d.stored is None for d in first.designs.values())
    assert all(d.stored for d in second.designs.values())
    assert second.identification.selected == first.identification.selected
    for cid in ids:
        a, b = first.kpis[cid].to_dict(), second.kpis[cid].to_dict()
        for key in a:
            if key.startswith("solve_time"):
                continue  # wall-clock timings differ by nature
            assert b[key] == pytest.approx(a[key], rel=0, abs=0, nan_ok=True), key


def test_the_command_says_when_its_models_come_from_the_store(tmp_path, monkeypatch, capsys):
    """``hvaclab benchmark`` keeps its designs (hvaclab.design.store); a rerun on the same plant
    reads them, says so on the console and in kpis.json, and writes the same KPIs."""
    from hvaclab.design import clear_design_cache, store

    monkeypatch.setenv("HVACLAB_DESIGN_STORE", "1")  # the suite turns the default store off
    monkeypatch.setattr(store, "folder", lambda: tmp_path / "designs")
    args = ["benchmark", "--hours", "6", "--warmup", "6", "--controllers", "on-off,mpc"]
    records = []
    for run in ("first", "again"):
        clear_design_cache()
        assert main([*args, "--out", str(tmp_path / run)]) == 0
        records.append(json.loads((tmp_path / run / "kpis.json").read_text()))
    printed = " ".join(capsys.readouterr().out.split())  # the console wraps its lines
    assert printed.count("read from the design store") == 2  # the MPC's model, the study's
    first, again = (r["provenance"]["models"] for r in records)
    assert "stored" not in first["mpc_model"] and "stored" not in first["identification (study)"]
    assert again["mpc_model"]["stored"].startswith(str(tmp_path / "designs"))
    assert again["identification (study)"]["stored"].startswith(str(tmp_path / "designs"))
    for cid in ("on-off", "mpc"):
        a, b = (r["controllers"][cid] for r in records)
        assert {k: v for k, v in a.items() if "solve_time" not in k} == {
            k: v for k, v in b.items() if "solve_time" not in k
        }
