"""
The virtual plant as a Modbus TCP device (``hvaclab emulate``).

The plant runs on its own clock: simulated time advances ``speedup`` times as fast as wall
time and the plant is stepped at its ``dt`` when the clock passes each step's end, holding the
command that is in the registers at that moment (a command written at any time during a step
applies to that whole step, as a unit's inverter would take it up within its own cycle). The
plant is :class:`hvaclab.sim.ClosedLoop` with the unit's own thermostat (the registry's
``thermostat`` role) embedded as its controller: while ``enable`` is 1 and the watchdog is fed,
the speed command overrides it (BOPTEST's overwrite block); otherwise the thermostat drives the
unit. The register map is :func:`~hvaclab.hardware.registers.emulator_map_path` (or any map with
the same names); docs/hardware.md lists it.

The server (:mod:`hvaclab.hardware.modbus_server`, function codes 3, 4, 6 and 16; every other
code, coils included, is "illegal function" with no effect) and the clock share one asyncio
event loop, so a Modbus read sees one consistent state: the clock, the readings and the alarm
word of the same instant. It answers the unit identifiers ``unit_ids`` (default 0 and the
map's ``device_id``).
"""

from __future__ import annotations

import asyncio
import collections
import logging
import math
import threading
import time as _time
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np

from hvaclab.comfort import default_band
from hvaclab.control import role_id
from hvaclab.design import build
from hvaclab.errors import ConfigError
from hvaclab.hardware.faults import Faults, in_window
from hvaclab.hardware.modbus_server import (
    ILLEGAL_ADDRESS,
    ILLEGAL_VALUE,
    ModbusError,
    ModbusTcpServer,
)
from hvaclab.hardware.mqtt import ClimateBridge, apply_commands, climate_state
from hvaclab.hardware.registers import TYPES, Register, RegisterMap, load_map
from hvaclab.observation import Observation
from hvaclab.plant.plant import Plant
from hvaclab.psychro import rel_hum
from hvaclab.sim import ClosedLoop, PerfectForecast
from hvaclab.units import SECONDS_PER_HOUR
from hvaclab.weather import load_weather

log = logging.getLogger("hvaclab.hardware.emulator")

#: Bits of the alarm word.
ALARM_LOCAL = 1
"""The unit's own thermostat is in charge (``enable`` is 0 or the watchdog expired)."""
ALARM_WATCHDOG = 2
"""Nothing was written for longer than the watchdog's timeout while enabled."""
ALARM_METER = 4
"""The power meter gives no reading (its registers read invalid)."""
ALARM_REJECTED = 8
"""A write was refused (value out of the register's range); cleared by the next good write."""
ALARM_END = 16
"""The profile has ended: the clock stands still."""
#: Default watchdog timeout, on the simulated clock. [s]
WATCHDOG_TIMEOUT = 300.0
#: Longest sleep of the clock's loop (how soon stop() and network() are seen). [s wall]
_IDLE = 0.05


def invalid_words(reg: Register) -> list[int]:
    """What a register reads while its sensor gives nothing: the largest raw value of its type.

    That is 0xFFFF, 0x7FFF, ..., outside any sensible range.
    """
    high, width = TYPES[reg.type][1], TYPES[reg.type][2]
    return reg.encode(high * reg.scale) if width == 1 else [high >> 16, high & 0xFFFF]


def _words(reg: Register, value: float) -> list[int]:
    """A reading's words, saturated at the type's range (a sensor at its limit)."""
    low, high, _ = TYPES[reg.type]
    raw = min(max(round(value / reg.scale), low), high)
    return reg.encode(raw * reg.scale)


class Emulator:
    """
    The plant behind a Modbus TCP server.

    Parameters
    ----------
    plant : Plant, optional
        Default: the default plant (bundled 48 h profile, 10 s step).
    register_map : RegisterMap, optional
        Default: the emulator's map.
    speedup : float, default 1
        Simulated seconds per wall second. [-]
    faults : Faults, optional
        Faults to inject (default none).
    hold : bool, default False
        Keep the clock at 0 until ``enable`` is first set to 1 (a chamber run that starts
        the profile when the controller takes over; tests compare with an in-process run).
    watchdog : float, default 300
        Simulated time without any write after which an enabled unit falls back to its own
        thermostat; 0 disables it. [s]
    seed : int, default 0
        Seed of the noise and dropped requests.
    unit_ids : iterable of int, optional
        Modbus unit identifiers answered (default 0 and the map's ``device_id``; Home
        Assistant's Modbus integration sends 0 when none is configured).
    climate : ClimateBridge, optional
        The unit's own thermostat as a Home Assistant climate entity (``hvaclab emulate
        --mqtt``), connected: its mode (``off`` stops the thermostat, not a remote command)
        and its comfort band; published while serving.
    """

    def __init__(
        self,
        plant: Plant | None = None,
        *,
        register_map: RegisterMap | None = None,
        speedup: float = 1.0,
        faults: Faults | None = None,
        hold: bool = False,
        watchdog: float = WATCHDOG_TIMEOUT,
        seed: int = 0,
        unit_ids: Iterable[int] | None = None,
        climate: ClimateBridge | None = None,
    ):
        if isinstance(speedup, bool) or not isinstance(speedup, int | float):
            raise ConfigError(f"speedup {speedup!r} is not a number")
        if not 0.0 < speedup <= 1e5 or not math.isfinite(speedup):
            raise ConfigError(f"speedup {speedup:g} is outside (0, 100000]")
        if not (isinstance(watchdog, int | float) and 0.0 <= watchdog < math.inf):
            raise ConfigError(f"watchdog {watchdog!r} s must be a non-negative number")
        self.plant = plant if plant is not None else Plant()
        self.map = register_map if register_map is not None else load_map()
        self.speedup = float(speedup)
        self.faults = faults if faults is not None else Faults()
        self.watchdog = float(watchdog)
        ids = (0, self.map.device_id) if unit_ids is None else tuple(unit_ids)
        if not ids or any(isinstance(i, bool) or not isinstance(i, int) or not 0 <= i <= 255
                          for i in ids):  # fmt: skip
            raise ConfigError(f"unit ids {ids!r}: expected one or more integers 0..255")
        self.unit_ids = frozenset(ids)
        # The unit's own thermostat is called here, not by the loop: at its own instants and
        # at once when the unit is handed back to it (enable = 0, the watchdog), so that it
        # never applies a decision taken while the remote command was in force.
        self.thermostat, _ = build(role_id("thermostat"), self.plant, band=default_band())
        self.loop = ClosedLoop(self.plant)
        self._forecast = PerfectForecast(self.plant.weather)
        self.thermostat.reset(seed=0)
        self._thermostat_steps = max(1, round(self.thermostat.sample_time / self.plant.dt))
        self._local_command = 0.0
        self._was_remote = False
        self.climate = climate
        self.band = default_band()
        self.local_mode = "cool"
        """The thermostat's mode from Home Assistant: ``cool`` or ``off``."""
        self._replan = False
        self._next_publish = 0.0
        self._rng = np.random.default_rng(seed)
        self._holding: dict[str, float] = {name: 0.0 for name in self.map.holding}
        self._hold = bool(hold)
        self._started = not hold
        self._sim0 = 0.0
        self._wall0 = _time.monotonic()
        self._last_write = 0.0
        self._rejected = False
        self._applied = 0.0
        self._energy_wh = 0.0
        self._history: collections.deque = collections.deque()
        self._history.append((0.0, self._measure(self.loop.observation)))
        self._clock = 0.0
        self._server: Any = None
        self._network_wanted = True
        self._closing: asyncio.Event | None = None
        self._aloop: asyncio.AbstractEventLoop | None = None
        self.address: tuple[str, int] | None = None
        self.requests = 0
        """Modbus requests received."""
        self.writes = 0
        """Writes accepted into the holding registers."""

    # -- the plant's clock -----------------------------------------------------------------

    def sim_now(self) -> float:
        """The simulated clock now [s]."""
        if not self._started:
            return self._sim0
        return self._sim0 + self.speedup * (_time.monotonic() - self._wall0)

    @property
    def clock(self) -> float:
        """The clock as the registers show it (whole seconds, never past the plant) [s]."""
        return self._clock

    @property
    def remote(self) -> bool:
        """True while the speed command drives the unit (enabled, watchdog fed)."""
        enabled = self._holding.get("enable", 1.0) >= 0.5
        return enabled and not self._watchdog_expired()

    def _watchdog_expired(self) -> bool:
        if self.watchdog <= 0.0 or self._holding.get("enable", 1.0) < 0.5:
            return False
        return self.plant.time - self._last_write > self.watchdog

    def _start_clock(self) -> None:
        if not self._started:
            self._started = True
            self._wall0 = _time.monotonic()
            self._last_write = self._sim0

    def _step(self) -> None:
        """One plant step with the command now in force."""
        wanted = min(max(self._holding.get("speed_command", 0.0), 0.0), 1.0)
        dt = self.plant.dt
        limit = self.faults.rate_limit * dt
        if math.isfinite(limit):
            wanted = self._applied + min(max(wanted - self._applied, -limit), limit)
        remote = self.remote
        handed_back = self._was_remote and not remote
        if self.plant.k % self._thermostat_steps == 0 or handed_back or self._replan:
            self._replan = False
            self._local_command = self._call_thermostat()
        self._was_remote = remote
        self._applied = wanted if remote else self._local_command
        # The mode register while the remote command drives a reversible unit; the unit's own
        # thermostat cools.
        heat = remote and self._holding.get("mode", 0.0) >= 0.5 and self.plant.heat_pump.reversible
        obs = self.loop.advance(dt, self._applied, override_mode="heat" if heat else "cool")
        self._energy_wh += obs["power_elec"] * dt / SECONDS_PER_HOUR
        self._history.append((self.plant.time, self._measure(obs)))
        keep = self.plant.time - self.faults.delay
        while len(self._history) > 1 and self._history[1][0] <= keep:
            self._history.popleft()

    def _call_thermostat(self) -> float:
        """The unit's own thermostat's command now (it follows the plant while overridden)."""
        t = self.plant.time
        fc = self._forecast(t, self.thermostat.sample_time, self.thermostat.horizon)
        command = float(self.thermostat.step(self.loop.observation, fc))
        return 0.0 if self.local_mode == "off" else command

    def _serve_climate(self) -> None:
        """Home Assistant's commands to the thermostat, and the entity's state (5 per wall s)."""
        climate = self.climate
        if climate is None or _time.monotonic() < self._next_publish:
            return
        self._next_publish = _time.monotonic() + 0.2
        commands = climate.commands()
        if commands:
            self.local_mode, band, _ = apply_commands(commands, self.local_mode, self.band)
            if band != self.band:
                self.band = band
                self.thermostat, _ = build(role_id("thermostat"), self.plant, band=band)
                self.thermostat.reset(seed=0)
            self._replan = True  # decided again from the next plant step
        climate.publish(climate_state(self.local_mode, self.readings(), self.band))

    def _measure(self, obs: Observation) -> dict[str, float]:
        """The sensors' readings of an observation (noise and quantisation applied)."""
        temp_in = float(obs["temp_in"])
        values = {
            "temp_in": temp_in,
            "rel_hum_in": 100.0 * float(rel_hum(temp_in, obs["hum_ratio_in"])),
            "temp_out": float(obs["temp_out"]),
            "power_elec": float(obs["power_elec"]),
            "speed": float(obs["speed"]),
            "running": 1.0 if obs["running"] else 0.0,
            "command": float(obs.get("command", 0.0)),
            "energy_elec": math.floor(self._energy_wh),
            "unit_mode": 1.0 if obs["mode"] == "heat" else 0.0,
            "defrost": 1.0 if obs["defrost"] else 0.0,
        }
        for name, sigma in self.faults.noise.items():
            values[name] += sigma * float(self._rng.standard_normal())
        for name, q in self.faults.quantisation.items():
            values[name] = q * round(values[name] / q)
        return values

    def advance_clock(self) -> None:
        """Step the plant up to the clock (called by the server's loop; tests may call it)."""
        now = self.sim_now()
        plant = self.plant
        while not plant.done and plant.time + plant.dt <= now + 1e-9:
            self._step()
        self._clock = float(min(max(math.floor(now), plant.time), plant.n_steps * plant.dt))

    def run_until(self, time: float) -> None:
        """Step the plant up to ``time`` [s] on the simulated clock, whatever the wall clock says.

        For batch use and tests; the clock then goes on from there.
        """
        plant = self.plant
        while not plant.done and plant.time + plant.dt <= time + 1e-9:
            self._step()
        self._started, self._sim0, self._wall0 = True, float(time), _time.monotonic()
        self._clock = float(min(max(math.floor(time), plant.time), plant.n_steps * plant.dt))

    def alarm_word(self) -> int:
        """The alarm word now (bits :data:`ALARM_LOCAL` ... :data:`ALARM_END`)."""
        word = 0 if self.remote else ALARM_LOCAL
        if self._watchdog_expired():
            word |= ALARM_WATCHDOG
        if in_window(self._clock, self.faults.meter_outages):
            word |= ALARM_METER
        if self._rejected:
            word |= ALARM_REJECTED
        if self.plant.done:
            word |= ALARM_END
        return word

    def readings(self) -> dict[str, float]:
        """What the input registers show now (delayed readings, clock, alarm)."""
        delayed = self._history[0][1]
        return {**delayed, "clock": self._clock, "alarm": float(self.alarm_word())}

    def input_words(self) -> dict[int, int]:
        """The input registers now, by address."""
        values = self.readings()
        meter_out = in_window(self._clock, self.faults.meter_outages)
        out: dict[int, int] = {}
        for name, reg in self.map.input.items():
            if meter_out and name in ("power_elec", "energy_elec"):
                words = invalid_words(reg)
            else:
                words = _words(reg, values.get(name, 0.0))
            for i, w in enumerate(words):
                out[reg.address + i] = w
        return out

    def holding_words(self) -> dict[int, int]:
        """The holding registers now, by address."""
        out: dict[int, int] = {}
        for name, reg in self.map.holding.items():
            for i, w in enumerate(_words(reg, self._holding[name])):
                out[reg.address + i] = w
        return out

    def write(self, address: int, words: list[int]) -> bool:
        """
        A write to the holding registers, as the server receives it.

        Returns
        -------
        bool
            False if refused (a value outside its register's range, or a partial write of a
            32-bit register); nothing is stored then.
        """
        new = dict(self._holding)
        touched = set(range(address, address + len(words)))
        for name, reg in self.map.holding.items():
            span = set(range(reg.address, reg.address + reg.width))
            if not span & touched:
                continue
            if not span <= touched:
                self._rejected = True
                return False
            offset = reg.address - address
            value = reg.decode(words[offset : offset + reg.width])
            if not reg.in_range(value):
                self._rejected = True
                return False
            new[name] = value
        self._rejected = False
        enable_before = self._holding.get("enable", 0.0)
        self._holding = new
        self.writes += 1
        self._last_write = self.plant.time
        if self._hold and not self._started and new.get("enable", 1.0) >= 0.5 > enable_before:
            self._start_clock()
        elif self._hold and not self._started and "enable" not in new:
            self._start_clock()
        return True

    # -- the server --------------------------------------------------------------------------

    def read_registers(self, table: str, address: int, count: int) -> list[int]:
        """
        ``count`` words from ``address`` of the ``"holding"`` or ``"input"`` registers.

        Raises
        ------
        ModbusError
            Illegal data address, if one of them is not in the map.
        """
        words = self.input_words() if table == "input" else self.holding_words()
        try:
            return [words[a] for a in range(address, address + count)]
        except KeyError:
            raise ModbusError(ILLEGAL_ADDRESS) from None

    def write_registers(self, address: int, words: list[int]) -> None:
        """
        A Modbus write of the holding registers (function 6 or 16), all or nothing.

        Raises
        ------
        ModbusError
            Illegal data address for an address outside the map, illegal data value for a
            value :meth:`write` refuses.
        """
        known = self.holding_words()
        if any(a not in known for a in range(address, address + len(words))):
            raise ModbusError(ILLEGAL_ADDRESS)
        if not self.write(address, words):
            raise ModbusError(ILLEGAL_VALUE)

    def _admit(self) -> bool:
        """Count a request; False drops it (never answered: the client times out).

        The plant is first stepped up to the clock, so a request is answered as of now (a
        write then applies from the step in which it arrives, never to an earlier one) and
        the answer does not wait for the clock's own wake-up.
        """
        self.requests += 1
        if self.faults.drop and self._rng.random() < self.faults.drop:
            return False
        self.advance_clock()
        return True

    async def _open(self) -> None:
        if self._server is not None or self.address is None:
            return
        server = ModbusTcpServer(self, self.unit_ids, self._admit)
        await server.start(*self.address)
        self._server = server

    async def _close(self) -> None:
        server, self._server = self._server, None
        if server is not None:
            await server.close()

    async def serve(
        self, host: str = "127.0.0.1", port: int = 5020, ready: Callable[[], None] | None = None
    ) -> None:
        """
        Serve until :meth:`stop` (or the task is cancelled).

        Parameters
        ----------
        host, port : str, int
            Where to listen.
        ready : callable, optional
            Called once the server listens.
        """
        self._aloop = asyncio.get_running_loop()
        self._closing = asyncio.Event()
        self.address = (host, port)
        self._warm_up()
        self.advance_clock()
        await self._open()
        if ready is not None:
            ready()
        try:
            while not self._closing.is_set():
                self.advance_clock()
                self._serve_climate()
                wanted = self._network_wanted and not in_window(self._clock, self.faults.refuse)
                if wanted and self._server is None:
                    await self._open()
                elif not wanted and self._server is not None:
                    await self._close()
                now = self.sim_now()
                if self._started and not self.plant.done:
                    # Wake at the next plant step's end (requests step the plant meanwhile).
                    target = self.plant.time + self.plant.dt
                    pause = max(0.0, (target - now) / self.speedup)
                else:
                    pause = _IDLE
                # A plain sleep (wait_for would make a task per wake-up: at a high speed-up
                # that was most of the emulator's time); stop() is seen within _IDLE.
                await asyncio.sleep(min(pause, _IDLE))
        finally:
            await self._close()

    def _warm_up(self) -> None:
        """Load the plant's compiled loop before serving, on a throwaway one-hour plant.

        The plant has the same house and unit. numba loads its machine code on the first call:
        ~0.2 s that would otherwise stall the clock's first step, 200 simulated seconds at x1000.
        """
        if not self.plant.fast:
            return
        spare = Plant(self.plant.house, self.plant.heat_pump, load_weather("tirana-2023-07",
                      hours=1), dt=self.plant.dt, fast=True)  # fmt: skip
        spare.advance(0.5, self.plant.dt)

    def _call(self, function: Callable[[], None]) -> None:
        if self._aloop is None:
            raise ConfigError("the emulator is not serving")
        self._aloop.call_soon_threadsafe(function)

    def stop(self) -> None:
        """Stop serving (thread-safe)."""
        if self._closing is not None:
            self._call(self._closing.set)

    def network(self, up: bool) -> None:
        """Take the Modbus server down or bring it back, while the plant goes on (thread-safe).

        Down, it refuses connections and drops the open ones.
        """

        def apply() -> None:
            self._network_wanted = up

        self._call(apply)

    def snapshot(self) -> dict[str, Any]:
        """The emulator's state for tests and reports: clock, holding values, mode, energy."""
        return {
            "clock": self._clock,
            "holding": dict(self._holding),
            "remote": self.remote,
            "alarm": self.alarm_word(),
            "energy_wh": self._energy_wh,
            "plant_time": self.plant.time,
        }


class EmulatorThread:
    """
    An :class:`Emulator` serving from a background thread (tests, notebooks).

    It is a context manager::

        with EmulatorThread(Emulator(speedup=100, hold=True), port=5020) as emu:
            ...                        # talk to 127.0.0.1:5020
            emu.emulator.network(False) # a communication outage

    Parameters
    ----------
    emulator : Emulator
    host, port : str, int
        Where to listen (the port must be free).
    """

    def __init__(self, emulator: Emulator, host: str = "127.0.0.1", port: int = 5020):
        self.emulator = emulator
        self.host, self.port = host, port
        self._thread: threading.Thread | None = None
        self._ready = threading.Event()
        self._error: BaseException | None = None

    def start(self, timeout: float = 30.0) -> EmulatorThread:
        """Start serving; returns once the server listens."""

        def run() -> None:
            try:
                asyncio.run(self.emulator.serve(self.host, self.port, ready=self._ready.set))
            except BaseException as exc:  # reported by start() or stop()
                self._error = exc
                self._ready.set()

        self._thread = threading.Thread(target=run, name="hvaclab-emulator", daemon=True)
        self._thread.start()
        if not self._ready.wait(timeout):
            raise ConfigError(f"the emulator did not start listening within {timeout:g} s")
        if self._error is not None:
            raise self._error
        return self

    def stop(self, timeout: float = 30.0) -> None:
        """Stop serving and wait for the thread."""
        if self._thread is None:
            return
        self.emulator.stop()
        self._thread.join(timeout)
        self._thread = None

    def __enter__(self) -> EmulatorThread:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()
