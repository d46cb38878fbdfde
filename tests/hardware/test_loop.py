"""The closed loop over real TCP sockets: ``hvaclab run`` against the accelerated emulator
matches the in-process closed loop; a lost emulator puts the runtime into its fail-safe and
back; a runtime killed with SIGKILL and restarted loses no committed row and writes no
duplicate. Timeouts are generous; nothing asserts on wall time."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pymodbus")

from hvaclab import design
from hvaclab.bench.kpis import kpis
from hvaclab.cli import main
from hvaclab.comfort import default_band
from hvaclab.errors import InputFileError
from hvaclab.hardware.analysis import analyze_log
from hvaclab.hardware.emulator import Emulator, EmulatorThread
from hvaclab.hardware.link import ModbusLink
from hvaclab.hardware.log import LogStore, read_log
from hvaclab.hardware.registers import load_map
from hvaclab.hardware.runtime import Runtime, Schedule, build_controllers
from hvaclab.plant.plant import Plant
from hvaclab.plant.state import PlantState
from hvaclab.sim import ClosedLoop, PerfectForecast

SRC = Path(__file__).resolve().parents[2] / "src"
#: A warm start, so that every controller cools from the first minutes.
WARM = PlantState(temp_in=29.0, temp_mass=29.0)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def listening(port: int) -> bool:
    """Whether a server accepts connections on the port."""
    try:
        with socket.create_connection(("127.0.0.1", port), timeout=1.0):
            return True
    except OSError:
        return False


def wait_for(condition, timeout: float, what: str) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if condition():
            return
        time.sleep(0.05)
    pytest.fail(f"timed out after {timeout:g} s waiting for {what}")


def in_process(controller_id: str, hours: float):
    """The reference: the same controller in hvaclab's own closed loop."""
    plant = Plant(initial=WARM)
    controller, _ = design.build(controller_id, plant, band=default_band())
    loop = ClosedLoop(plant, controller)
    loop.advance(hours * 3600.0)
    return kpis(loop.result().plant.timeseries, plant.dt, default_band())


@pytest.mark.slow
# The speed-ups: 12 s of wall time each. The differences asserted below hardly depend on them:
# energy -0.10..-0.11 % (PI) and -0.005..-0.04 % (MPC), discomfort +0.003 K h, the same starts,
# from x200 to x1200 (PI) and x400 to x2400 (MPC), measured on the shared 2-core machine while
# the whole suite ran (docs/hardware.md, "How fast": the runtime keeps up to x3000).
@pytest.mark.parametrize(("controller_id", "hours", "speedup"),
                         [("pi-hysteresis", 2.0, 600.0), ("mpc", 4.0, 1200.0)])  # fmt: skip
def test_run_over_modbus_matches_the_in_process_closed_loop(
    controller_id, hours, speedup, tmp_path, capsys
):
    emu = Emulator(Plant(initial=WARM), speedup=speedup, hold=True)
    port = free_port()
    log = tmp_path / "log.sqlite"
    with EmulatorThread(emu, port=port):
        status = main(["run", "--controller", controller_id, "--modbus", f"127.0.0.1:{port}",
                       "--log", str(log), "--duration", str(hours)])  # fmt: skip
        # The runtime left the unit on its own thermostat.
        assert emu.snapshot()["holding"]["enable"] == 0.0
    assert status == 0, capsys.readouterr()
    periods = analyze_log(log).periods
    assert list(periods["controller"]) == [controller_id]
    over_modbus = periods.iloc[0]
    assert over_modbus["hours"] == pytest.approx(hours, abs=0.01)
    reference = in_process(controller_id, hours)
    assert reference.energy_elec > 0.5  # the test window has real work in it
    # The issue's tolerances: 0.5 % energy, 0.1 K h discomfort. What remains is the registers'
    # resolution (0.01 K, 1e-4 command) and the log's 1 s grid against the plant's 10 s steps
    # (one step of power at each end of the window).
    assert over_modbus["energy_elec"] == pytest.approx(reference.energy_elec, rel=0.005)
    assert over_modbus["energy_meter"] == pytest.approx(reference.energy_elec, rel=0.005)
    assert over_modbus["discomfort"] == pytest.approx(reference.discomfort, abs=0.1)
    assert over_modbus["compressor_starts"] == reference.compressor_starts
    assert over_modbus["failsafe_hours"] == 0.0 and over_modbus["alarms"] == 0


def _runtime(port: int, log: Path, controller_id: str = "pi-hysteresis") -> Runtime:
    reg_map = load_map()
    link = ModbusLink("127.0.0.1", port, reg_map)
    link.probe()
    plant = Plant()
    controllers, _ = build_controllers((controller_id,), plant, default_band())
    store = LogStore(log)
    store.start_session({"test": True})
    return Runtime(link, controllers, Schedule.single(controller_id),
                   PerfectForecast(plant.weather), store)  # fmt: skip


@pytest.mark.slow
def test_a_lost_emulator_puts_the_runtime_in_fail_safe_and_back(tmp_path):
    speedup = 20.0  # a 60 s control period is 3 s of wall time
    emu = Emulator(Plant(initial=WARM), speedup=speedup, hold=True, watchdog=120.0)
    port = free_port()
    log = tmp_path / "log.sqlite"
    with EmulatorThread(emu, port=port):
        runtime = _runtime(port, log)
        period = runtime.controllers["pi-hysteresis"].sample_time
        worker = threading.Thread(target=runtime.run, daemon=True)
        worker.start()
        wait_for(lambda: runtime.mode == "control" and emu.clock > 3 * period, 60, "control")
        assert emu.remote
        emu.network(False)
        down = emu.sim_now()  # asked for: the server closes at the emulator's next wake-up
        wait_for(lambda: not listening(port), 30, "the emulator's server to close")
        closed = emu.sim_now()  # no reading can be answered after this
        wait_for(lambda: "comm" in runtime.faults, 60, "the comm alarm")
        # Within two control periods of the unit's clock (the runtime's own estimate of it).
        alarm_time = runtime.alarms[-1][0]
        assert runtime.alarms[-1][1] == "comm"
        assert alarm_time - down <= 2 * period
        # The alarm is raised, then the mode set: wait for the second, not the first.
        wait_for(lambda: runtime.mode == "failsafe", 10, "the fail-safe mode")
        # The unit's own watchdog hands it back to its thermostat meanwhile.
        wait_for(lambda: not emu.remote, 60, "the unit's watchdog")
        emu.network(True)
        wait_for(lambda: runtime.mode == "control" and emu.remote, 60, "recovery")
        runtime.request_stop("test")
        worker.join(30)
        assert not worker.is_alive()
        assert not emu.remote  # stopped: the unit is left on its thermostat
    content = read_log(log)
    events = content["events"]
    alarms = events[events["kind"] == "alarm"]
    assert len(alarms) == 1 and alarms["message"].iloc[0].startswith("comm")
    # Where the emulator's clock was when the alarm was logged (its wall time, mapped back).
    logged_at = emu.sim_now() - speedup * (time.time() - float(alarms["wall"].iloc[0]))
    assert logged_at - down <= 2 * period
    kinds = list(events["kind"])
    assert kinds.index("recovered") > kinds.index("alarm")
    # Nothing could be read during the outage: a gap in the readings, then control again.
    readings = content["readings"]
    gap = int(np.argmax(np.diff(readings.index.to_numpy())))
    assert readings.index[gap] <= closed and down <= readings.index[gap + 1]
    assert readings.index[gap + 1] - readings.index[gap] > period
    assert readings["mode"].iloc[-1] == "control"


def _rows(log: Path):
    return read_log(log)["readings"]


def _row_count(log: Path) -> int:
    """Rows committed so far; 0 while the runtime has created the file but not yet its
    tables (a log read in that instant is not an hvaclab log yet)."""
    try:
        return len(_rows(log))
    except InputFileError:
        return 0


def _start_runtime(port: int, log: Path) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    return subprocess.Popen(
        [sys.executable, "-m", "hvaclab.cli", "run", "--controller", "pi-hysteresis",
         "--modbus", f"127.0.0.1:{port}", "--log", str(log)],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip


@pytest.fixture
def start_runtime():
    """``_start_runtime``, and any runtime still running when the test ends killed (a runtime
    without ``--duration`` runs until it is stopped: a failed test must not leave it)."""
    started: list[subprocess.Popen] = []

    def start(port: int, log: Path) -> subprocess.Popen:
        started.append(_start_runtime(port, log))
        return started[-1]

    yield start
    for proc in started:
        if proc.poll() is None:
            proc.kill()
            proc.wait(30)


@pytest.mark.slow
def test_a_runtime_killed_and_restarted_loses_no_committed_row(tmp_path, start_runtime):
    # x100: 300 s of the unit's rows are 3 s of wall time, three of the log's 1 s commits.
    emu = Emulator(Plant(initial=WARM), speedup=100.0)
    port = free_port()
    log = tmp_path / "log.sqlite"
    with EmulatorThread(emu, port=port):
        first = start_runtime(port, log)
        wait_for(lambda: log.exists() and _row_count(log) > 300, 120, "rows from the first run")
        before = _rows(log)  # committed rows, read while it writes
        first.send_signal(signal.SIGKILL)
        first.wait(30)
        assert first.returncode == -signal.SIGKILL
        after_kill = _rows(log)
        assert len(after_kill) >= len(before)
        assert after_kill.loc[before.index].equals(before)  # every committed row, unchanged
        second = start_runtime(port, log)
        last = after_kill.index.max()
        wait_for(lambda: _rows(log).index.max() > last + 300, 120, "rows from the restart")
        second.send_signal(signal.SIGINT)
        second.wait(60)
        assert second.returncode == 130, second.stderr.read() if second.stderr else ""
        assert emu.snapshot()["holding"]["enable"] == 0.0  # left in the fail-safe
    final = read_log(log)
    rows = final["readings"]
    assert rows.loc[after_kill.index].equals(after_kill)
    times = rows.index.to_numpy()
    assert rows.index.is_unique and np.all(np.diff(times) > 0)
    assert set(rows["session"]) == {1.0, 2.0}
    assert rows[rows["session"] == 2.0].index.min() > last
    assert list(final["events"]["kind"])[-2:] == ["failsafe", "stop"]
