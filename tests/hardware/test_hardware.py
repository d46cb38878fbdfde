"""hvaclab.hardware without the closed loop over the wire: register maps, faults, the log,
the schedule, the analysis, and the command line's bad-input cases (real sockets)."""

from __future__ import annotations

import math
import socket
import sqlite3
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("pymodbus")

from hvaclab.cli import main
from hvaclab.errors import ConfigError, DataError
from hvaclab.hardware.analysis import analyze_log, fit_daily, grid
from hvaclab.hardware.emulator import (
    ALARM_METER,
    Emulator,
    EmulatorThread,
    invalid_words,
)
from hvaclab.hardware.faults import Faults, parse_faults
from hvaclab.hardware.log import LogStore, read_log
from hvaclab.hardware.registers import (
    emulator_map_path,
    load_map,
    parse_map,
)
from hvaclab.hardware.runtime import Schedule, load_schedule
from hvaclab.plant.plant import Plant
from hvaclab.weather import load_weather

MAP_TEXT = emulator_map_path().read_text(encoding="utf-8")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def short_weather():
    return load_weather("tirana-2023-07", hours=6)


# --- register maps -----------------------------------------------------------------------------


def test_the_shipped_map_has_every_register_the_docs_list():
    reg_map = load_map()
    assert set(reg_map.holding) == {"enable", "speed_command", "heartbeat", "mode"}
    assert {"clock", "temp_in", "rel_hum_in", "temp_out", "power_elec", "speed", "running",
            "alarm", "command", "energy_elec", "unit_mode",
            "defrost"} == set(reg_map.input)  # fmt: skip
    assert len(reg_map.spans()) == 1  # one read gives one consistent snapshot
    docs = (Path(__file__).resolve().parents[2] / "docs" / "hardware.md").read_text(
        encoding="utf-8"
    )
    for name in [*reg_map.holding, *reg_map.input]:
        assert f"`{name}`" in docs, name


def test_print_map_writes_a_map_file_that_reads_back_as_the_map(tmp_path, capsys):
    import dataclasses
    import tomllib

    custom = tmp_path / "unit.toml"
    custom.write_text(
        '[unit]\nname = "a \\"quoted\\" unit"\ndevice_id = 3\n'
        '[failsafe]\nmode = "command"\ncommand = 0.25\n'
        "[holding]\nspeed_command = { address = 4, scale = 0.001, min = 0.0, max = 1.0 }\n"
        '[input]\ntemp_in = { address = 7, type = "int32", scale = 0.1, critical = false }\n'
        'temp_out = { address = 9, type = "int16", critical = true, unit = "°C" }\n',
        encoding="utf-8",
    )
    for path in (None, custom):
        assert main(["emulate", "--print-map", *(["--map", str(path)] if path else [])]) == 0
        text = capsys.readouterr().out
        again = parse_map(tomllib.loads(text), "printed")
        assert dataclasses.replace(again, source="") == dataclasses.replace(
            load_map(path), source=""
        )


@pytest.mark.parametrize(
    ("value", "kind", "scale"),
    [(-12.34, "int16", 0.01), (25.5, "int16", 0.01), (0.6123, "uint16", 0.0001),
     (172800.0, "uint32", 1.0), (-70000.0, "int32", 1.0)],
)  # fmt: skip
def test_a_value_survives_its_register(value, kind, scale):
    reg = parse_map(
        {"holding": {"speed_command": {"address": 0}}, "failsafe": {"mode": "command"},
         "input": {"temp_in": {"address": 10, "type": kind, "scale": scale}}}
    ).input["temp_in"]  # fmt: skip
    words = reg.encode(value)
    assert all(0 <= w <= 0xFFFF for w in words)
    # Exact to half a count of the scale.
    assert reg.decode(words) == pytest.approx(value, abs=scale / 2)


@pytest.mark.parametrize(
    ("edit", "named"),
    [
        ({"input": {"temp_in": {"address": 2, "type": "int16"},
                    "temp_out": {"address": 1, "type": "int32"}}}, "overlap"),
        ({"input": {"temp_in": {"address": 70000}}}, "70000"),
        ({"input": {"temp_in": {"address": 1, "type": "float"}}}, "float"),
        ({"input": {"temp_in": {"address": 1, "scale": 0.01, "max": 1000.0}}}, "max"),
        ({"input": {"temp_in": {"address": 1, "colour": "red"}}}, "colour"),
        ({"input": {"temperature": {"address": 1}}}, "temperature"),
        ({"input": {"temp_out": {"address": 1}}}, "temp_in"),
        ({"failsafe": {"mode": "panic"}}, "panic"),
    ],
)  # fmt: skip
def test_a_malformed_map_is_a_config_error_naming_the_problem(edit, named):
    data = {"holding": {"enable": {"address": 0}, "speed_command": {"address": 1}},
            "input": {"temp_in": {"address": 0}}}  # fmt: skip
    for section, values in edit.items():
        data[section] = values
    with pytest.raises(ConfigError, match=named):
        parse_map(data)


def test_a_thermostat_fail_safe_needs_an_enable_register():
    with pytest.raises(ConfigError, match="enable"):
        parse_map({"holding": {"speed_command": {"address": 1}},
                   "input": {"temp_in": {"address": 0}}})  # fmt: skip
    ok = parse_map({"holding": {"speed_command": {"address": 1}},
                    "input": {"temp_in": {"address": 0}},
                    "failsafe": {"mode": "command", "command": 0.0}})  # fmt: skip
    assert ok.failsafe == "command"


# --- faults ------------------------------------------------------------------------------------


def test_faults_reject_unknown_sensors_and_bad_windows():
    with pytest.raises(ConfigError, match="humidity"):
        parse_faults({"noise": {"humidity": 1.0}})
    with pytest.raises(ConfigError, match="ends before"):
        parse_faults({"power_meter": {"outages": [[100, 50]]}})
    with pytest.raises(ConfigError, match="probability"):
        parse_faults({"connections": {"drop": 2.0}})
    assert not Faults().any


def _emulator(short_weather, faults=None, seed=0):
    # No watchdog: these tests write once and step the plant by hand.
    return Emulator(Plant(weather=short_weather), faults=faults, hold=True, seed=seed, watchdog=0)


def test_quantisation_delay_and_meter_outage_show_in_the_registers(short_weather):
    faults = parse_faults(
        {"quantisation": {"temp_in": 0.1}, "delay": {"seconds": 60.0},
         "power_meter": {"outages": [[1800, 2400]]}}
    )  # fmt: skip
    clean, faulty = _emulator(short_weather), _emulator(short_weather, faults)
    reg_map = load_map()
    temp = reg_map.input["temp_in"]
    past = {}
    for t in range(0, 3600, 10):
        clean.run_until(float(t))
        faulty.run_until(float(t))
        past[t] = clean.readings()["temp_in"]
        words = faulty.input_words()
        shown = temp.decode([words[temp.address]])
        # Quantised to 0.1 K (within the register's own 0.01 K count).
        assert shown == pytest.approx(round(shown / 0.1) * 0.1, abs=0.006)
        if t >= 60:
            # Delayed by 60 s: what the clean unit read a minute earlier, to the quantum.
            assert shown == pytest.approx(past[t - 60], abs=0.051)
        power = reg_map.input["power_elec"]
        outage = 1800 <= t < 2400
        assert (words[power.address] == invalid_words(power)[0]) == outage
        assert bool(faulty.alarm_word() & ALARM_METER) == outage


def test_noise_has_the_standard_deviation_asked_for(short_weather):
    clean = _emulator(short_weather)
    noisy = _emulator(short_weather, parse_faults({"noise": {"temp_out": 0.5}}), seed=3)
    errors = []
    for t in range(10, 6 * 3600, 10):
        clean.run_until(float(t))
        noisy.run_until(float(t))
        errors.append(noisy.readings()["temp_out"] - clean.readings()["temp_out"])
    # 2159 draws: the sample deviation is within 5 % of 0.5 K with overwhelming probability.
    assert np.std(errors) == pytest.approx(0.5, rel=0.05)


def test_the_actuator_rate_limit_bounds_the_applied_command(short_weather):
    emu = _emulator(short_weather, parse_faults({"actuator": {"rate_limit": 0.002}}))
    reg = load_map().holding
    assert emu.write(reg["enable"].address, [1, *reg["speed_command"].encode(0.9)])
    applied = []
    for t in range(10, 1200, 10):
        emu.run_until(float(t))
        applied.append(emu.readings()["command"])
    steps = np.diff([0.0, *applied])
    assert steps.max() <= 0.002 * 10 + 1e-9  # 0.002 /s over the 10 s step
    assert applied[-1] == pytest.approx(0.9)  # reached after 450 s


def test_the_mode_register_heats_and_the_unit_reports_its_mode_and_defrosts():
    # A January morning (2-5 °C outdoors): mode = 1 with the remote command runs the unit
    # heating; the input registers show the mode and, as frost builds, a defrost.
    year = load_weather("tirana-year")
    emu = Emulator(Plant(weather=year.select("01-20", 6.0)), hold=True, watchdog=0)
    reg = load_map().holding
    assert emu.write(reg["enable"].address, [1, *reg["speed_command"].encode(1.0)])
    assert emu.write(reg["mode"].address, [1])
    seen = []
    for t in range(60, 6 * 3600, 60):
        emu.run_until(float(t))
        seen.append(emu.readings())
    assert all(r["unit_mode"] == 1.0 for r in seen)
    assert seen[-1]["temp_in"] > seen[0]["temp_in"]  # it heats
    assert any(r["defrost"] == 1.0 for r in seen)  # and defrosts
    assert emu.write(reg["mode"].address, [0])  # back to cooling
    emu.run_until(float(6 * 3600 - 10))
    assert emu.readings()["unit_mode"] == 0.0
    assert not emu.write(reg["mode"].address, [2])  # outside 0..1: refused


def test_a_write_out_of_range_is_refused_and_flagged(short_weather):
    emu = _emulator(short_weather)
    address = load_map().holding["speed_command"].address
    assert not emu.write(address, [20000])  # 2.0 > 1
    assert emu.alarm_word() & 8
    assert emu.snapshot()["holding"]["speed_command"] == 0.0


# --- the log -----------------------------------------------------------------------------------


def test_the_log_skips_rows_not_after_its_last_and_survives_reopening(tmp_path):
    path = tmp_path / "log.sqlite"
    store = LogStore(path)
    store.start_session({"test": 1})
    for t in range(10):
        assert store.add_reading(t, {"temp_in": 25.0 + t, "controller": "x", "mode": "control"})
    store.close()
    assert sqlite3.connect(path).execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    again = LogStore(path)
    again.start_session({"test": 2})
    assert not again.add_reading(5, {"temp_in": 0.0})
    assert again.add_reading(10, {"temp_in": 35.0})
    again.close()
    log = read_log(path)
    readings = log["readings"]
    assert list(readings.index) == list(range(11))
    assert readings.loc[5, "temp_in"] == 30.0
    assert list(log["events"]["kind"]) == ["skipped"]
    assert len(log["sessions"]) == 2


# --- schedules ---------------------------------------------------------------------------------


def test_a_weekly_schedule_alternates(tmp_path):
    path = tmp_path / "ab.toml"
    path.write_text(
        '[[block]]\ncontroller = "pi-hysteresis"\nhours = 168\n'
        '[[block]]\ncontroller = "mpc-gradient"\nhours = 168\n',
        encoding="utf-8",
    )
    plan = load_schedule(path)
    week = 7 * 86400
    assert [plan.at(t) for t in (0, week - 1, week, 2 * week, 3 * week + 5)] == [
        "pi-hysteresis", "pi-hysteresis", "mpc-gradient", "pi-hysteresis", "mpc-gradient",
    ]  # fmt: skip
    assert Schedule.single("mpc").at(1e9) == "mpc"
    path.write_text('[[block]]\ncontroller = "no-such"\nhours = 1\n', encoding="utf-8")
    with pytest.raises(ConfigError, match="no-such"):
        load_schedule(path)


# --- analysis ----------------------------------------------------------------------------------


def _synthetic_log(path, days=16, seed=1, base=18.0, spread=0.0):
    """A field log of alternating days, daily energy = a + b * CDH(base) + noise (known truth);
    ``spread``: the daily mean temperature varies by that much (K)."""
    rng = np.random.default_rng(seed)
    truth = {"pi-hysteresis": (6.0, 0.05), "mpc-gradient": (4.5, 0.045)}
    store = LogStore(path)
    store.start_session({})
    step = 60
    for day in range(days):
        cid = "pi-hysteresis" if day % 2 == 0 else "mpc-gradient"
        swing = 8.0 + 6.0 * rng.random()  # each day's weather differs
        times = np.arange(day * 86400, (day + 1) * 86400, step)
        hour = (times % 86400) / 3600.0
        mean = 26.0 + spread * (rng.random() - 0.5)
        temp_out = mean + swing * np.sin(2 * np.pi * (hour - 9.0) / 24.0)
        cdh = float(np.sum(np.clip(temp_out - base, 0, None)) * step / 3600.0)
        a, b = truth[cid]
        energy = a + b * cdh + rng.normal(0.0, 0.1)  # kWh
        power = np.full(times.size, energy * 3.6e6 / 86400.0)
        for t, p, to in zip(times, power, temp_out, strict=True):
            store.add_reading(int(t), {"temp_in": 25.0, "temp_out": to, "power_elec": p,
                                       "controller": cid, "mode": "control", "running": 1.0,
                                       "command": 0.5})  # fmt: skip
    store.close()
    return truth


def test_fit_daily_matches_the_closed_form_and_guideline_14():
    x = np.array([100.0, 150.0, 200.0, 260.0, 300.0])
    y = np.array([10.0, 12.1, 14.2, 16.6, 18.1])
    fit = fit_daily(x, y)
    slope, intercept = np.polyfit(x, y, 1)
    assert fit["slope"] == pytest.approx(slope, rel=1e-12)
    assert fit["intercept"] == pytest.approx(intercept, rel=1e-12)
    resid = y - (intercept + slope * x)
    cv = 100.0 * math.sqrt(np.sum(resid**2) / (5 - 2)) / y.mean()  # Guideline 14, p = 2
    assert fit["cv_rmse"] == pytest.approx(cv, rel=1e-12)
    assert fit["slope_low"] < slope < fit["slope_high"]
    with pytest.raises(DataError):
        fit_daily(x[:2], y[:2])


def test_the_ab_comparison_recovers_a_known_saving(tmp_path):
    path = tmp_path / "field.sqlite"
    truth = _synthetic_log(path)
    result = analyze_log(path)
    assert set(result.fits) == set(truth)
    c = result.comparison
    assert c is not None and c["reference"] == "pi-hysteresis"
    x0 = c["cdh_normal"]
    (a1, b1), (a2, b2) = truth["pi-hysteresis"], truth["mpc-gradient"]
    true_saving = 100.0 * (1.0 - (a2 + b2 * x0) / (a1 + b1 * x0))
    assert c["saving_pct_low"] < true_saving < c["saving_pct_high"]
    assert c["saving_pct_high"] - c["saving_pct_low"] < 10.0  # 8 days each: a useful interval
    for fit in result.fits.values():
        assert fit["cv_rmse"] < 5.0  # 0.1 kWh noise on ~10 kWh days
    assert len(result.periods) == 16  # one period per day


def test_base_auto_finds_the_balance_point_of_the_data(tmp_path, capsys):
    path = tmp_path / "field.sqlite"
    truth = _synthetic_log(path, days=20, base=24.0, spread=8.0)
    fixed, auto = analyze_log(path), analyze_log(path, base_temp="auto")
    assert auto.base_temp == pytest.approx(24.0, abs=0.5)
    assert auto.base_search is not None and len(auto.base_search["sse"]) > 20
    for cid in truth:  # the balance point fits what a low base bends
        assert auto.fits[cid]["cv_rmse"] < 0.5 * fixed.fits[cid]["cv_rmse"]
    c = auto.comparison
    assert c is not None
    x0 = c["cdh_normal"]
    (a1, b1), (a2, b2) = truth["pi-hysteresis"], truth["mpc-gradient"]
    true_saving = 100.0 * (1.0 - (a2 + b2 * x0) / (a1 + b1 * x0))
    assert c["saving_pct_low"] < true_saving < c["saving_pct_high"]
    out = tmp_path / "out"
    assert main(["analyze", str(path), "--out", str(out), "--base", "auto"]) == 0
    assert "the best fit" in capsys.readouterr().out
    # Every column of the tables written is named (no blank index column first).
    for name, first in (("periods.csv", "period"), ("days.csv", "day")):
        header = (out / name).read_text().splitlines()[0].split(",")
        assert header[0] == first and all(header), (name, header[:3])
    assert len(pd.read_csv(out / "periods.csv", index_col="period")) == len(auto.periods)
    assert main(["analyze", str(path), "--out", str(out), "--base", "warm"]) == 2
    assert "--base" in _one_error_line(capsys)


def test_the_grid_fills_short_gaps_and_drops_long_ones():
    index = pd.Index([0, 1, 2, 10, 200, 201], name="time")
    values = {"temp_in": [25.0, 25.1, 25.2, 25.3, 26.0, 26.1], "power_elec": [100.0] * 6,
              "command": [0.5] * 6}  # fmt: skip
    readings = pd.DataFrame(values, index=index)
    frame = grid(readings)
    assert list(frame.index[:11]) == list(range(11))  # the 8 s gap is filled
    assert 100 not in frame.index  # the 190 s gap is not
    assert frame.loc[5, "temp_in"] == 25.2  # held from the last reading


# --- bad input on the command line: one error line, exit 2, nothing written ---------------------


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), err
    return err[0]


def test_a_malformed_map_file_is_one_error_line(tmp_path, capsys):
    bad = tmp_path / "unit.toml"
    bad.write_text(MAP_TEXT.replace('temp_out = { address = 4', 'temp_out = { address = 3'),
                   encoding="utf-8")  # fmt: skip
    status = main(["run", "--controller", "pi-hysteresis", "--modbus", "127.0.0.1:1",
                   "--map", str(bad), "--log", str(tmp_path / "log.sqlite")])  # fmt: skip
    assert status == 2
    assert "overlap" in _one_error_line(capsys)
    assert not (tmp_path / "log.sqlite").exists()
    bad.write_text("[holding\n", encoding="utf-8")
    assert main(["run", "--controller", "on-off", "--modbus", "127.0.0.1:1", "--map",
                 str(bad)]) == 2  # fmt: skip
    assert "TOML" in _one_error_line(capsys)


def test_an_unreachable_unit_is_one_error_line(tmp_path, capsys):
    port = free_port()  # nothing listens there
    status = main(["run", "--controller", "pi-hysteresis", "--modbus", f"127.0.0.1:{port}",
                   "--log", str(tmp_path / "log.sqlite")])  # fmt: skip
    assert status == 2
    assert "unreachable" in _one_error_line(capsys)
    assert not (tmp_path / "log.sqlite").exists()


def test_a_register_the_unit_lacks_is_one_error_line_and_nothing_is_written(tmp_path, capsys):
    emu = Emulator(Plant(weather=load_weather("tirana-2023-07", hours=2)), hold=True)
    port = free_port()
    wrong = tmp_path / "unit.toml"
    moved = MAP_TEXT.replace("energy_elec = { address = 10", "energy_elec = { address = 300")
    wrong.write_text(moved, encoding="utf-8")
    with EmulatorThread(emu, port=port):
        status = main(["run", "--controller", "pi-hysteresis", "--modbus", f"127.0.0.1:{port}",
                       "--map", str(wrong), "--log", str(tmp_path / "log.sqlite")])  # fmt: skip
        line = _one_error_line(capsys)
        assert status == 2
        assert "energy_elec" in line and "300" in line
        assert emu.requests > 0  # the unit was asked (read only) ...
        assert emu.writes == 0  # ... and nothing was written to it
    assert not (tmp_path / "log.sqlite").exists()


def test_emulate_on_a_port_in_use_is_one_error_line(capsys):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        assert main(["emulate", "--modbus-port", str(port), "--hours", "6"]) == 2
    assert f"cannot listen on 127.0.0.1:{port}" in _one_error_line(capsys)


def test_a_bad_modbus_address_and_a_bad_faults_file(tmp_path, capsys):
    assert main(["run", "--controller", "mpc", "--modbus", "localhost:http"]) == 2
    assert "port" in _one_error_line(capsys)
    faults = tmp_path / "faults.toml"
    faults.write_text("[noise]\nhumidity = 1\n", encoding="utf-8")
    assert main(["emulate", "--modbus-port", str(free_port()), "--faults", str(faults)]) == 2
    assert "humidity" in _one_error_line(capsys)


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["emulate", "--unit-ids", "0,,1"], "empty item"),
        (["emulate", "--unit-ids", "1,"], "empty item"),
        (["emulate", "--unit-ids", "0,256"], "'256'"),
        (["benchmark", "--controllers", "on-off,,pi-hysteresis"], "empty item"),
    ],
)
def test_list_options_refuse_empty_and_bad_items(argv, needle, capsys):
    assert main(argv) == 2
    assert needle in _one_error_line(capsys)
