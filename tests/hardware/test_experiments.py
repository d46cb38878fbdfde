"""Experiments through the emulator over real TCP sockets: a schedule that switches
controllers on the unit's calendar (the shipped weekly A/B file, shortened), identification
from a unit's log beside the virtual plant, a climatic chamber's set-point following the
profile (a second Modbus server stands in for the chamber), and a unit without a clock
register (the wall clock times an accelerated emulator). Timeouts are generous; nothing
asserts on wall time."""

from __future__ import annotations

import asyncio
import contextlib
import json
import logging
import math
import os
import re
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pymodbus")

from hvaclab.cli import main
from hvaclab.comfort import default_band
from hvaclab.hardware.analysis import analyze_log
from hvaclab.hardware.emulator import Emulator, EmulatorThread
from hvaclab.hardware.log import read_log
from hvaclab.hardware.registers import emulator_map_path
from hvaclab.hardware.runtime import Excitation, build_controllers, load_schedule
from hvaclab.model import load_model
from hvaclab.plant.house import HouseParams
from hvaclab.plant.plant import Plant
from hvaclab.plant.state import PlantState
from hvaclab.weather import load_weather

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "docs" / "examples"
WARM = PlantState(temp_in=29.0, temp_mass=29.0)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), err
    return err[0]


# --- a schedule on the unit's calendar -------------------------------------------------------


@pytest.mark.slow
def test_the_weekly_ab_schedule_switches_at_its_boundaries_and_is_scored_per_period(tmp_path):
    shipped = EXAMPLES / "ab-weekly.toml"
    weekly = load_schedule(shipped)
    assert weekly.repeat and [h for _, h in weekly.blocks] == [168 * 3600.0] * 2
    a, b = weekly.controllers
    # The same file with 3 h blocks instead of weeks: three periods in 9 simulated hours
    # (A, B, then A again: the cycle repeats); the unit cools in each of them.
    block = 3.0
    short = tmp_path / "ab.toml"
    text = shipped.read_text(encoding="utf-8")
    short.write_text(re.sub(r"hours = 168", f"hours = {block:g}", text), encoding="utf-8")
    emu = Emulator(Plant(initial=WARM), speedup=1500.0, hold=True)
    port = free_port()
    log = tmp_path / "ab.sqlite"
    with EmulatorThread(emu, port=port):
        status = main(["run", "--schedule", str(short), "--modbus", f"127.0.0.1:{port}",
                       "--log", str(log), "--duration", str(3 * block)])  # fmt: skip
    assert status == 0
    content = read_log(log)
    edges = [block * 3600.0, 2 * block * 3600.0]
    switches = content["events"][content["events"]["kind"] == "switch"]
    assert list(switches["time"]) == edges
    assert list(switches["message"]) == [f"{a} -> {b}", f"{b} -> {a}"]
    # Every reading and every call is stamped with the controller of its block.
    for table in (content["readings"], content["calls"]):
        t = table.index.to_numpy(dtype=float)
        expected = np.where((t >= edges[0]) & (t < edges[1]), b, a)
        assert (table["controller"].to_numpy() == expected).all()
    # Each block's first call is at its first instant (whole hours are instants of both).
    calls = content["calls"]
    assert calls.loc[int(edges[0]), "controller"] == b
    assert calls.loc[int(edges[1]), "controller"] == a
    periods = analyze_log(log).periods
    assert list(periods["controller"]) == [a, b, a]
    assert np.allclose(periods["hours"], block, atol=0.01)
    assert (periods["failsafe_hours"] == 0.0).all() and (periods["alarms"] == 0).all()
    assert (periods["energy_elec"] > 0.0).all()
    assert np.allclose(periods["energy_elec"], periods["energy_meter"], rtol=0.02, atol=0.002)


# --- identification from a log ---------------------------------------------------------------


def _excitation_logs(tmp_path: Path, plants: dict[str, Plant], hours: float) -> dict[str, Path]:
    """The multilevel excitation played on each plant, all at once: an emulator each (threads
    of this process), each driven by an ``hvaclab run`` process of its own; their logs."""
    # An excitation's levels are known ahead and held for 600 s: the command's arrival within
    # a plant step is all a high speed-up changes (both sides use the applied command). x2000:
    # a control instant is missed if the runtime stalls for 0.3 s (x3000 missed some while
    # two runs shared the loaded machine).
    logs = {name: tmp_path / f"{name}.sqlite" for name in plants}
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    with contextlib.ExitStack() as stack:
        runs: dict[str, subprocess.Popen] = {}
        for name, plant in plants.items():
            port = free_port()
            stack.enter_context(
                EmulatorThread(Emulator(plant, speedup=2000.0, hold=True), port=port)
            )
            runs[name] = subprocess.Popen(
                [sys.executable, "-m", "hvaclab.cli", "run", "--excitation", "multilevel",
                 "--seed", "3", "--modbus", f"127.0.0.1:{port}", "--log", str(logs[name]),
                 "--duration", str(hours)],
                env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
            )  # fmt: skip
        try:
            for proc in runs.values():
                _, err = proc.communicate(timeout=600)
                assert proc.returncode == 0, err
        finally:
            for proc in runs.values():
                if proc.poll() is None:
                    proc.kill()
                    proc.wait(30)
    return logs


def _identify(log: Path, out: Path) -> dict:
    assert main(["identify", "--data", str(log), "--out", str(out)]) == 0
    return json.loads((out / "mismatch.json").read_text(encoding="utf-8"))


@pytest.mark.slow
def test_identify_from_a_log_puts_the_mismatch_between_unit_and_virtual_plant_in_numbers(
    tmp_path, capsys
):
    hours = 24.0  # 144 samples: the order search needs a day of levels to be well posed
    # The unit that is the virtual plant, and one that is not (a bigger, heavier house).
    other_house = HouseParams(floor_area=180.0, mass_class="heavy")
    logs = _excitation_logs(tmp_path, {"same": Plant(), "other": Plant(house=other_house)}, hours)
    same = logs["same"]
    # The excitation was played as the design stage makes it, one level per 600 s.
    calls = read_log(same)["calls"]
    levels = Excitation("multilevel", hours * 3600.0, seed=3,
                        command_min=Plant().heat_pump.command_min).levels  # fmt: skip
    assert list(calls.index) == list(range(0, int(hours * 3600), 600))
    assert np.allclose(calls["command"], levels[: len(calls)], atol=1e-12)
    result = _identify(same, tmp_path / "same")
    # The longest complete stretch: the whole day unless the loaded machine stalled the
    # emulator's thread for longer than half a sample (its clock then jumps).
    assert result["samples"] >= 96 and result["sample_time"] == 600.0
    m = result["mismatch"]
    # The emulator is the virtual plant: what separates them is the registers' resolution,
    # the meter's 10 s step and the command's arrival within a plant step.
    assert m["plant_fit_pct"]["temp_in"] > 95.0 and m["plant_fit_pct"]["power_elec"] > 90.0
    assert abs(m["plant_bias"]["temp_in"]) < 0.05
    # The virtual plant's model (a controller's design model) predicts the unit as well as it
    # predicts the virtual plant, and the same structure fitted on the unit's record has the
    # same gain. (The unit's own order search may pick another structure: on a day of data it
    # is sensitive to differences this small, so its model is reported, not compared.)
    for name in ("temp_in", "power_elec"):
        own = m["fit_virtual_model_on_virtual"][name]
        assert abs(m["fit_virtual_model_on_unit"][name] - own) < 5.0
        assert name in m["fit_unit_model_on_unit"] and name in m["gain_unit"]
    gain = m["gain_unit_same_structure"]["temp_in"], m["gain_virtual"]["temp_in"]
    assert gain[0] == pytest.approx(gain[1], rel=0.1)
    # The unit's model is a model file for the MPC (hvaclab run --model model.json).
    system, _ = load_model(tmp_path / "same" / "model.json")
    assert tuple(system.output_names) == ("temp_in", "power_elec")
    built, _ = build_controllers(
        ("mpc",), Plant(), default_band(), tmp_path / "same" / "model.json"
    )
    assert built["mpc"].sample_time == 600.0
    assert "virtual model on unit data" in capsys.readouterr().out
    # A unit that is not the virtual plant (a bigger, heavier house): the same numbers show it.
    differ = _identify(logs["other"], tmp_path / "other")
    d = differ["mismatch"]
    assert d["plant_fit_pct"]["temp_in"] < m["plant_fit_pct"]["temp_in"] - 20.0
    assert abs(d["plant_bias"]["temp_in"]) > 0.5  # K: its load differs, so does its air
    # The model a controller would be designed with on the virtual plant mispredicts it.
    design_fit = d["fit_virtual_model_on_virtual"]["temp_in"]
    assert d["fit_virtual_model_on_unit"]["temp_in"] < design_fit - 30.0


def test_identify_from_a_log_too_short_is_one_error_line(tmp_path, capsys):
    log = _excitation_logs(tmp_path, {"short": Plant()}, 2.0)["short"]
    assert main(["identify", "--data", str(log), "--out", str(tmp_path / "x")]) == 2
    assert "consecutive complete samples" in _one_error_line(capsys)


# --- a climatic chamber ----------------------------------------------------------------------


class ChamberStandIn:
    """A second Modbus TCP server in place of a chamber's controller: holding register 0 is
    the set-point, input register 0 the air temperature (an ideal chamber: its set-point),
    both int16 x 0.1 as docs/examples/chamber.toml says. Records every write."""

    def __init__(self, port: int):
        self.port = port
        self.raw = 250
        self.writes: list[int] = []
        self._loop: asyncio.AbstractEventLoop | None = None
        self._stop: asyncio.Event | None = None
        self._thread: threading.Thread | None = None

    def _device(self):
        from pymodbus.simulator import DataType, SimData, SimDevice

        async def action(function_code, start, address, count, registers, values):
            if values is None:  # a read of either table
                registers[0] = self.raw
                return None
            self.raw = int(values[0])
            self.writes.append(self.raw - 65536 if self.raw >= 32768 else self.raw)
            return None

        bits = [SimData(0, count=1, datatype=DataType.BITS)]
        regs = [SimData(0, count=1, datatype=DataType.REGISTERS)]
        return SimDevice(id=1, simdata=(bits, list(bits), regs, list(regs)), action=action)

    async def _serve(self, ready: threading.Event) -> None:
        from pymodbus.server import ModbusTcpServer

        logging.getLogger("pymodbus").setLevel(logging.CRITICAL)
        self._loop, self._stop = asyncio.get_running_loop(), asyncio.Event()
        server = ModbusTcpServer(self._device(), address=("127.0.0.1", self.port))
        await server.serve_forever(background=True)
        ready.set()
        await self._stop.wait()
        await server.shutdown()

    def start(self) -> ChamberStandIn:
        ready = threading.Event()
        self._thread = threading.Thread(target=asyncio.run, args=(self._serve(ready),),
                                        daemon=True)  # fmt: skip
        self._thread.start()
        assert ready.wait(30), "the chamber stand-in did not start"
        return self

    def stop(self) -> None:
        if self._thread is not None and self._loop is not None and self._stop is not None:
            self._loop.call_soon_threadsafe(self._stop.set)
            self._thread.join(30)
            self._thread = None

    def __enter__(self) -> ChamberStandIn:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


def _chamber_run(tmp_path, emu_port, chamber_port, chamber_map, hours="1"):
    return main(["run", "--controller", "pi-hysteresis", "--modbus", f"127.0.0.1:{emu_port}",
                 "--log", str(tmp_path / "chamber.sqlite"), "--duration", hours,
                 "--chamber", f"127.0.0.1:{chamber_port}",
                 "--chamber-map", str(chamber_map)])  # fmt: skip


@pytest.mark.slow
def test_the_chamber_set_point_follows_the_profile_on_the_units_clock(tmp_path):
    cmap = EXAMPLES / "chamber.toml"  # the shipped example: period 60 s, lead 300 s
    emu = Emulator(Plant(initial=WARM), speedup=300.0, hold=True)
    port, chamber_port = free_port(), free_port()
    with EmulatorThread(emu, port=port), ChamberStandIn(chamber_port) as chamber:
        assert _chamber_run(tmp_path, port, chamber_port, cmap) == 0
    table = read_log(tmp_path / "chamber.sqlite")["chamber"]
    times = table.index.to_numpy(dtype=float)
    assert times[0] == 0.0 and times[-1] >= 3540.0
    assert np.all(np.diff(times) == 60.0)  # every period once, in order
    profile = load_weather("tirana-2023-07")
    wanted = np.round(profile.sample(times + 300.0)["temp_out"] / 0.1) * 0.1
    assert np.allclose(table["setpoint"], wanted, atol=1e-9)
    assert wanted.max() - wanted.min() > 0.5  # the profile moved during the hour
    # The chamber received exactly what was logged, in order, then the stop set-point.
    assert chamber.writes[:-1] == [round(v / 0.1) for v in table["setpoint"]]
    assert chamber.writes[-1] == 250
    assert np.allclose(table["temp_air"], table["setpoint"])


@pytest.mark.slow
def test_a_lost_chamber_is_an_alarm_not_a_fail_safe_and_recovers(tmp_path):
    cmap = EXAMPLES / "chamber.toml"
    emu = Emulator(Plant(initial=WARM), speedup=300.0, hold=True)
    port, chamber_port = free_port(), free_port()
    chamber = ChamberStandIn(chamber_port).start()
    outage: dict[str, float] = {}

    def cut_and_restore() -> None:
        end = time.monotonic() + 120
        while emu.clock < 1200 and time.monotonic() < end:
            time.sleep(0.01)
        chamber.stop()
        outage["down"] = emu.clock
        while emu.clock < 2400 and time.monotonic() < end:
            time.sleep(0.01)
        chamber.start()
        outage["up"] = emu.clock

    with EmulatorThread(emu, port=port):
        helper = threading.Thread(target=cut_and_restore, daemon=True)
        helper.start()
        assert _chamber_run(tmp_path, port, chamber_port, cmap) == 0
        helper.join(60)
    chamber.stop()
    content = read_log(tmp_path / "chamber.sqlite")
    events = content["events"]
    alarm = events[(events["kind"] == "alarm")]
    assert list(alarm["message"].str.startswith("chamber:")) == [True]
    recovered = events[events["message"].str.startswith("chamber: set-point written again")]
    assert len(recovered) == 1
    assert outage["down"] <= alarm["time"].iloc[0] <= outage["up"] + 60
    readings = content["readings"]
    assert (readings["mode"] == "control").all()  # the unit never left its controller
    flagged = readings[readings["fault"] == "chamber"].index
    assert len(flagged) and flagged.min() >= outage["down"] and flagged.max() <= outage["up"] + 60
    times = content["chamber"].index.to_numpy()
    gap = np.diff(times).max()
    assert gap >= outage["up"] - outage["down"] - 120  # no set-point while it was away
    assert times[-1] >= 3540  # and every period again after it came back


def test_a_profile_outside_the_chamber_set_point_range_is_one_error_line(tmp_path, capsys):
    cmap = tmp_path / "chamber.toml"
    text = (EXAMPLES / "chamber.toml").read_text(encoding="utf-8")
    cmap.write_text(text.replace("max = 50.0", "max = 20.0"), encoding="utf-8")
    emu = Emulator(Plant(), hold=True)
    port, chamber_port = free_port(), free_port()
    with EmulatorThread(emu, port=port), ChamberStandIn(chamber_port) as chamber:
        assert _chamber_run(tmp_path, port, chamber_port, cmap) == 2
        line = _one_error_line(capsys)
    assert "temp_setpoint" in line and "outside" in line
    assert emu.writes == 0 and chamber.writes == []
    assert not (tmp_path / "chamber.sqlite").exists()


# --- a unit without a clock register ---------------------------------------------------------


@pytest.mark.slow
def test_without_a_clock_register_the_wall_clock_times_the_run_and_a_restart_goes_on(tmp_path):
    # The runtime's time is speedup x wall time whatever the speed-up; x100 keeps a control
    # period at 0.6 s of wall time, far above a loaded machine's stalls.
    speedup = 100.0
    text = emulator_map_path().read_text(encoding="utf-8")
    no_clock = tmp_path / "unit.toml"
    no_clock.write_text(re.sub(r"(?m)^clock = .*\n", "", text), encoding="utf-8")
    # The emulator runs on its own (not held): the runtime does not see its clock.
    emu = Emulator(Plant(initial=WARM), speedup=speedup)
    port = free_port()
    log = tmp_path / "log.sqlite"
    hours = 0.2  # 720 s of the unit's time, 7.2 s of wall time
    args = ["run", "--controller", "pi-hysteresis", "--modbus", f"127.0.0.1:{port}",
            "--map", str(no_clock), "--log", str(log), "--duration", str(hours)]  # fmt: skip
    with EmulatorThread(emu, port=port):
        assert main([*args, "--map", str(emulator_map_path()), "--speedup", "100"]) == 2
        assert main([*args, "--speedup", str(speedup)]) == 0
        assert emu.writes > 0
        assert main([*args, "--speedup", str(speedup)]) == 0
    content = read_log(log)
    sessions = content["sessions"]
    assert len(sessions) == 2
    origin = float(sessions["started"].iloc[0])
    readings, calls = content["readings"], content["calls"]
    times = readings.index.to_numpy(dtype=float)
    walls = readings["wall"].to_numpy()
    # The unit's time is speedup x (wall time - the log's first start): a row is stamped
    # with its read's time, taken before the row's wall stamp.
    assert np.all(times <= speedup * (walls - origin))
    for session, started in zip(sessions["id"], sessions["started"], strict=True):
        part = readings[readings["session"] == session]
        assert part.index.min() >= math.floor(speedup * (started - origin))
        # Each session ran for its duration of the unit's time, and its calls are at the
        # instants k x 60 s of that time, none twice.
        assert part.index.max() - part.index.min() >= hours * 3600.0 - 60.0
        mine = calls[(calls.index >= part.index.min()) & (calls.index <= part.index.max())]
        assert (mine.index.to_numpy() % 60 == 0).all() and len(mine) >= 0.9 * hours * 60
    # The restart went on along the same axis: no row skipped, none twice.
    assert readings.index.is_unique and np.all(np.diff(times) > 0)
    assert "skipped" not in set(content["events"]["kind"])
    first, second = (readings[readings["session"] == s] for s in sessions["id"])
    assert second.index.min() > first.index.max()
