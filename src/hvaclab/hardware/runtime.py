"""
The runtime: any registered controller driving a unit over Modbus TCP (``hvaclab run``).

One loop, on the unit's clock:

- **Clock.** With a ``clock`` input in the map (the emulator's), every deadline is on the
  unit's clock, so an accelerated emulator is followed whatever its speed-up; without one, the
  unit's time is ``speedup * (wall time - the log's origin)`` (``speedup`` 1 for real units).
- **Fixed rate, no drift.** The controller is called at the absolute instants ``k *
  sample_time`` of that clock (stamped with the instant, whatever the poll's latency); a late
  call does not shift the next one, and missed instants are counted, not made up. Every second
  of the clock the readings, the command sent, the mode and the active faults are logged.
- **Fail-safe.** Lost communication, a timeout, a critical reading out of its range, a clock
  that stands still for ``stale_after`` seconds of wall time (the watchdog) or a controller that
  raises or returns an infeasible command put the runtime into the map's fail-safe: ``enable =
  0`` (the unit's own thermostat) or a safe command. Each cause is an ``alarm`` event in the log;
  the fail-safe is written as soon as the unit can be reached, and control resumes at the first
  controller instant after every cause has cleared (a ``recovered`` event). The runtime feeds
  the unit's own watchdog with a heartbeat every ``heartbeat_period`` seconds, so a runtime that
  dies (``kill -9``) leaves the unit to fall back on its own.
- **Home Assistant.** With a :class:`~hvaclab.hardware.mqtt.ClimateBridge` the unit is a
  climate entity: its state is published every poll that changes it, its ``off`` mode holds
  the unit off, a new target or range rebuilds the controllers on the shifted comfort band
  (their designs kept), applied at once. A lost broker is the ``mqtt`` cause.
- **Stop.** :meth:`Runtime.request_stop` (the CLI's SIGINT/SIGTERM handlers) ends the loop at
  once; the fail-safe is written and the log closed.
"""

from __future__ import annotations

import collections
import math
import threading
import time as _time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hvaclab.comfort import ComfortBand
from hvaclab.control import Controller, spec
from hvaclab.control.base import command_min_of, controller_mode, is_feasible_command
from hvaclab.design import Design, build, model_file_design
from hvaclab.errors import ConfigError
from hvaclab.hardware.chamber import Chamber
from hvaclab.hardware.link import ModbusLink, UnitError
from hvaclab.hardware.log import LogStore
from hvaclab.hardware.mqtt import ClimateBridge, apply_commands, climate_state
from hvaclab.hardware.registers import RegisterMap
from hvaclab.ident.excitation import excitation
from hvaclab.io import read_toml
from hvaclab.observation import Observation
from hvaclab.plant.plant import Plant
from hvaclab.psychro import hum_ratio_from_rel_hum
from hvaclab.sim import ForecastProvider
from hvaclab.units import SECONDS_PER_HOUR

#: Fault causes, as the log names them (each puts the unit in its fail-safe; a lost chamber,
#: ``chamber``, is an alarm only).
CAUSES = ("comm", "range", "stale", "controller", "mqtt")
#: Causes during which no controller is called (its inputs or its audience are missing).
_BLIND = frozenset({"comm", "range", "stale", "mqtt"})
#: Longest sleep between two polls of the unit. [s of wall time]
POLL_MAX = 0.25
#: Retry pause after a failed request. [s of wall time]
RETRY = 0.2


@dataclass(frozen=True)
class Schedule:
    """Which controller runs when: blocks of the unit's clock, optionally repeated.

    A schedule file (``hvaclab run --schedule FILE``)::

        repeat = true                 # cycle through the blocks (weekly A/B)
        [[block]]
        controller = "pi-hysteresis"
        hours = 168
        [[block]]
        controller = "mpc-gradient"
        hours = 168
    """

    blocks: tuple[tuple[str, float], ...]
    """``(controller id, length [s])`` in order."""
    repeat: bool = True
    """Cycle through the blocks; otherwise the last one runs on."""

    @classmethod
    def single(cls, controller_id: str) -> Schedule:
        """One controller all the time."""
        spec(controller_id)
        return cls(((controller_id, math.inf),), repeat=False)

    @property
    def controllers(self) -> tuple[str, ...]:
        """The ids, each once, in order of appearance."""
        return tuple(dict.fromkeys(cid for cid, _ in self.blocks))

    def at(self, time: float) -> str:
        """The controller in charge at ``time`` (the unit's clock) [s]."""
        total = sum(length for _, length in self.blocks)
        t = time % total if self.repeat and math.isfinite(total) else time
        for cid, length in self.blocks:
            if t < length:
                return cid
            t -= length
        return self.blocks[-1][0]


class Excitation(Controller):
    """
    An identification experiment on a unit (``hvaclab run --excitation SIGNAL``).

    The excitation :func:`hvaclab.ident.excitation.excitation` makes for the virtual plant's design
    stage, played open loop through the runtime (with its fail-safe and log), one level per sample
    of the unit's clock. ``hvaclab identify --data LOG`` identifies from its log.

    Parameters
    ----------
    signal : {"step", "prbs", "multilevel"}
    duration : float
        Length of the experiment (the signal's length). [s]
    sample_time : float, default 600
        One level per sample (the MPC's period, the design stage's). [s]
    seed : int, default 0
        Seed of the random signals.
    command_min : float
        The unit's smallest running command (the signal's low level). [-]
    """

    horizon = 1

    def __init__(
        self,
        signal: str,
        duration: float,
        *,
        sample_time: float = 600.0,
        seed: int = 0,
        command_min: float,
    ):
        if not (isinstance(duration, int | float) and 0.0 < duration < math.inf):
            raise ConfigError(f"an excitation needs a finite duration, got {duration!r}")
        self.id = f"excitation-{signal}"
        self.signal, self.seed = signal, int(seed)
        self.sample_time = float(sample_time)
        self.command_min = float(command_min)
        n = math.ceil(duration / self.sample_time - 1e-9) + 1
        self.levels = excitation(signal, n, self.sample_time, seed=seed, command_min=command_min)
        self._k = 0

    def step(self, observation: Observation, forecast) -> float:
        """The level of the sample that starts at the observation's time."""
        k = math.floor(float(observation["time"]) / self.sample_time + 1e-9)
        self._k = min(max(k, 0), len(self.levels) - 1)
        return float(self.levels[self._k])

    def info(self) -> dict[str, float]:
        """The sample number."""
        return {"sample": float(self._k)}

    @classmethod
    def schedule(cls, signal: str) -> Schedule:
        """The one-block schedule that runs it."""
        return Schedule(((f"excitation-{signal}", math.inf),), repeat=False)


def load_schedule(path: str | Path) -> Schedule:
    """Read a schedule file (:class:`Schedule`); unknown keys and ids are a ConfigError."""
    data = read_toml(path, "schedule file")
    unknown = sorted(set(data) - {"repeat", "block"})
    if unknown:
        raise ConfigError(f"{path}: unknown key(s) {unknown}; expected repeat and [[block]]")
    blocks = data.get("block")
    if not isinstance(blocks, list) or not blocks:
        raise ConfigError(f"{path}: no [[block]] (each with controller and hours)")
    out = []
    for i, block in enumerate(blocks):
        where = f"{path}: block {i + 1}"
        if not isinstance(block, Mapping) or set(block) - {"controller", "hours"}:
            raise ConfigError(f"{where}: needs exactly controller and hours")
        cid, hours = block.get("controller"), block.get("hours")
        if not isinstance(cid, str):
            raise ConfigError(f"{where}: controller must be an id string")
        spec(cid)
        if (
            not isinstance(hours, int | float)
            or isinstance(hours, bool)
            or not 0.0 < hours < math.inf
        ):
            raise ConfigError(f"{where}: hours = {hours!r} must be a positive number")
        out.append((cid, float(hours) * SECONDS_PER_HOUR))
    repeat = data.get("repeat", True)
    if not isinstance(repeat, bool):
        raise ConfigError(f"{path}: repeat must be true or false")
    return Schedule(tuple(out), repeat)


def build_controllers(
    ids: tuple[str, ...],
    plant: Plant,
    band: ComfortBand,
    model: str | Path | None = None,
) -> tuple[dict[str, Controller], dict[str, Design]]:
    """
    The controllers of a run, built from their specs.

    Each design they name is run once on ``plant`` (the simulated plant: the model a unit starts
    from), or read from ``model``.

    Returns
    -------
    controllers, designs : dict, dict
        By controller id; by design name.
    """
    designs: dict[str, Design] = {}
    controllers: dict[str, Controller] = {}
    for cid in ids:
        name = spec(cid).design
        given: Design | None = None
        if name is not None:
            given = designs.get(name)
            if given is None and model is not None and name == "mpc_model":
                given = model_file_design(model, cid)
        controllers[cid], used = build(cid, plant, band=band, design=given)
        if used is not None:
            designs[used.name] = used
    return controllers, designs


class _Clock:
    """The unit's clock as the runtime sees it, and when in wall time it reaches a given time.

    The estimate lets the runtime sleep until a deadline instead of polling.
    """

    def __init__(self) -> None:
        self.time: float | None = None
        self.changed_wall = 0.0
        self._marks: collections.deque = collections.deque(maxlen=64)

    def update(self, time: float, wall: float) -> bool:
        """Record a reading; True if the clock moved."""
        moved = self.time is None or time != self.time
        if moved:
            if self.time is not None and time < self.time:
                self._marks.clear()  # the clock went back (the unit restarted)
            self.time, self.changed_wall = time, wall
            self._marks.append((wall, time))
        return moved

    @property
    def rate(self) -> float | None:
        """Clock seconds per wall second, from the recent changes (None: unknown)."""
        if len(self._marks) < 3:
            return None
        (w0, t0), (w1, t1) = self._marks[0], self._marks[-1]
        return (t1 - t0) / (w1 - w0) if w1 > w0 and t1 > t0 else None

    def estimate(self, wall: float) -> float:
        """The clock now, extrapolated from the last change [s]."""
        if self.time is None:
            return math.nan
        rate = self.rate or 0.0
        return self.time + rate * (wall - self.changed_wall)

    def wall_until(self, time: float, wall: float) -> float:
        """Wall seconds until the clock shows ``time``.

        A short poll while the rate is unknown: the first reads after a start, when an accelerated
        clock moves fastest against it.
        """
        rate = self.rate
        if rate is None or self.time is None:
            return 0.001 if wall - self.changed_wall < 1.0 else 0.02
        return (time - self.estimate(wall)) / rate


class Runtime:
    """
    A schedule of controllers driving one unit (see the module's docstring).

    Parameters
    ----------
    link : ModbusLink
        The unit, probed already.
    controllers : dict
        The controllers of the schedule, by id.
    schedule : Schedule
    forecast : ForecastProvider
        Forecasts on the unit's clock (seconds from the profile's start).
    store : LogStore
        The log.
    duration : float, optional
        Stop after this long on the unit's clock. [s]
    speedup : float, default 1
        Without a clock register: unit seconds per wall second. [-]
    origin : float, optional
        Without a clock register: the Unix time at which the unit's clock was 0 (default:
        the log's first session, else now).
    chamber : Chamber, optional
        A climatic chamber whose set-point follows the profile
        (:mod:`hvaclab.hardware.chamber`), probed already.
    climate : ClimateBridge, optional
        The unit as a Home Assistant climate entity (:mod:`hvaclab.hardware.mqtt`), connected.
    band : ComfortBand, optional
        The controllers' comfort band (the entity's target; default the study's).
    rebuild : callable, optional
        ``rebuild(band)``: the schedule's controllers on another band (without it, target
        commands are refused).
    """

    def __init__(
        self,
        link: ModbusLink,
        controllers: dict[str, Controller],
        schedule: Schedule,
        forecast: ForecastProvider,
        store: LogStore,
        *,
        duration: float | None = None,
        speedup: float = 1.0,
        origin: float | None = None,
        chamber: Chamber | None = None,
        climate: ClimateBridge | None = None,
        band: ComfortBand | None = None,
        rebuild: Callable[[ComfortBand], dict[str, Controller]] | None = None,
    ):
        self.link, self.map = link, link.map
        self.chamber = chamber
        self._next_chamber = -math.inf
        self.chamber_fault: str | None = None
        """Why the chamber cannot be reached (None: it can)."""
        self.controllers = controllers
        self.schedule = schedule
        self.forecast = forecast
        self.store = store
        self.duration = duration
        self.speedup = speedup
        self.origin = _time.time() if origin is None else origin
        self.has_clock = "clock" in self.map.input
        self._stop = threading.Event()
        self.stop_reason: str | None = None
        self.faults: dict[str, str] = {}
        self.mode = "failsafe"
        self._failsafe_written = False
        self._clock = _Clock()
        self._command_sent = math.nan
        self._heartbeat = 0
        self._next_heartbeat = -math.inf
        self._current: str | None = None
        self._bad_inputs: set[str] = set()
        self.calls = 0
        self.missed = 0
        self.alarms: list[tuple[float, str]] = []
        """(unit time, cause) of each alarm raised."""
        self.climate, self._rebuild = climate, rebuild
        self.band = band if band is not None else ComfortBand()
        self.hvac_mode = "cool"
        """Home Assistant's mode: ``cool`` (the controllers) or ``off`` (the unit held off)."""
        self._replan = False

    # -- time -------------------------------------------------------------------------------

    def _unit_time(self, values: dict[str, float], wall: float) -> float:
        if self.has_clock:
            return values["clock"]
        return self.speedup * (_time.time() - self.origin)

    def _now_estimate(self) -> float:
        if not self.has_clock:
            return self.speedup * (_time.time() - self.origin)
        return self._clock.estimate(_time.monotonic())

    def _wait(self, target: float | None, wall: float) -> None:
        if target is None:
            pause = RETRY
        elif self.has_clock:
            pause = self._clock.wall_until(target, wall)
        else:
            pause = (target - self.speedup * (_time.time() - self.origin)) / self.speedup
        self._stop.wait(min(max(pause, 0.0005), POLL_MAX))

    def request_stop(self, reason: str = "stopped") -> None:
        """End the loop as soon as possible (thread- and signal-safe)."""
        self.stop_reason = self.stop_reason or reason
        self._stop.set()

    # -- faults -----------------------------------------------------------------------------

    def _raise(self, cause: str, message: str, time: float) -> None:
        if cause in self.faults:
            self.faults[cause] = message
            return
        self.faults[cause] = message
        self.alarms.append((time, cause))
        self.store.event(time, "alarm", f"{cause}: {message}")
        if self.mode != "failsafe":
            self.mode = "failsafe"
            self._failsafe_written = False
        if cause != "comm":
            self._write_failsafe(time)

    def _clear(self, cause: str) -> None:
        self.faults.pop(cause, None)

    def _write_failsafe(self, time: float) -> None:
        if self._failsafe_written:
            return
        values: dict[str, float] = {}
        if self.map.failsafe == "thermostat":
            values["enable"] = 0.0
        else:
            values["speed_command"] = self.map.failsafe_command
            if "enable" in self.map.holding:
                values["enable"] = 1.0
        values.update(self._beat())
        try:
            self.link.write(values)
        except UnitError as exc:
            self._raise("comm", str(exc), time)
            return
        self._command_sent = values.get("speed_command", math.nan)
        self._failsafe_written = True
        self.store.event(time, "failsafe", f"fail-safe written ({self.map.failsafe})")

    def _beat(self) -> dict[str, float]:
        if "heartbeat" not in self.map.holding:
            return {}
        self._heartbeat = (self._heartbeat + 1) % 65536
        return {"heartbeat": float(self._heartbeat)}

    # -- control ----------------------------------------------------------------------------

    def _observation(self, time: float, values: dict[str, float], fc) -> Observation:
        temp_in = values["temp_in"]
        rh = values.get("rel_hum_in", math.nan)
        hum = float(hum_ratio_from_rel_hum(temp_in, rh / 100.0)) if math.isfinite(rh) else math.nan
        temp_out = values.get("temp_out", math.nan)
        command = values.get("command", self._command_sent)
        speed = values.get("speed", command)
        running = values.get("running", math.nan)
        return Observation(
            time=time,
            temp_in=temp_in,
            hum_ratio_in=hum,
            temp_out=temp_out if math.isfinite(temp_out) else float(fc.temp_out[0]),
            power_elec=values.get("power_elec", math.nan),
            speed=speed if math.isfinite(speed) else 0.0,
            running=bool(running >= 0.5) if math.isfinite(running) else bool(speed > 0.0),
            command=command if math.isfinite(command) else 0.0,
            mode="heat" if values.get("unit_mode", 0.0) >= 0.5 else "cool",
            defrost=bool(values.get("defrost", 0.0) >= 0.5),
        )

    def _control(self, instant: float, values: dict[str, float]) -> None:
        cid = self.schedule.at(instant)
        controller = self.controllers[cid]
        switched = None
        if cid != self._current:
            controller.reset(seed=0)
            if self._current is not None:
                switched = f"{self._current} -> {cid}"
            self._current = cid
        try:
            self._command(instant, cid, controller, values)
        finally:
            # Logged (and committed) once the new controller's first command is out.
            if switched is not None:
                self.store.event(instant, "switch", switched)

    def _command(
        self, instant: float, cid: str, controller: Controller, values: dict[str, float]
    ) -> None:
        command: float | None = None
        if self.hvac_mode == "off" and not self.faults:
            command = 0.0  # Home Assistant's off: the unit held off, no controller called
        elif not (set(self.faults) & _BLIND):
            try:
                fc = self.forecast(instant, controller.sample_time, controller.horizon)
                obs = self._observation(instant, values, fc)
                start = _time.perf_counter()
                u = controller.step(obs, fc)
                solve = 1e6 * (_time.perf_counter() - start)
                low = self.controllers_command_min(controller)
                if not is_feasible_command(u, 0.0 if low is None else low):
                    raise ConfigError(f"infeasible command {u!r}")
                command = float(u)
                self.calls += 1
                self.store.add_call(int(instant), cid, command, solve, controller.info())
                self._clear("controller")
            except Exception as exc:  # any controller failure is a fault, never a crash
                self._raise("controller", f"{cid}: {type(exc).__name__}: {exc}", instant)
        if command is None or self.faults:
            self._write_failsafe(instant)
            return
        write = {"speed_command": command, **self._beat()}
        if "enable" in self.map.holding:
            write["enable"] = 1.0
        mode = controller_mode(controller)
        if "mode" in self.map.holding and mode is not None:  # a unit that heats and cools
            write["mode"] = 1.0 if mode == "heat" else 0.0
        try:
            self.link.write(write)
        except UnitError as exc:
            self._raise("comm", str(exc), instant)
            return
        self._command_sent = command
        self._next_heartbeat = instant + self.map.heartbeat_period
        if self.mode != "control":
            self.mode = "control"
            self._failsafe_written = False
            self.store.event(
                instant, "recovered" if self.alarms else "control", f"{cid} in charge"
            )

    @staticmethod
    def controllers_command_min(controller: Controller) -> float | None:
        """The smallest running command a controller was built with [-].

        From :func:`~hvaclab.control.base.command_min_of`; None: it declares none, and its commands
        are held to [0, 1], the unit's own minimum applying.
        """
        return command_min_of(controller)

    # -- the loop ---------------------------------------------------------------------------

    def run(self) -> str:
        """
        Run until the duration has passed on the unit's clock or :meth:`request_stop`.

        Returns
        -------
        str
            Why it stopped: ``"duration"`` or the reason given to :meth:`request_stop`.
        """
        start: float | None = None
        next_log = -math.inf
        next_control = -math.inf
        period = 0.0
        self.forecast.reset(seed=0)
        self.store.event(0.0 if self.has_clock else self._now_estimate(), "start",
                         f"runtime started on {self.link.where}")  # fmt: skip
        try:
            while not self._stop.is_set():
                wall = _time.monotonic()
                try:
                    values = self.link.read()
                except UnitError as exc:
                    self._raise("comm", str(exc), self._now_estimate())
                    self._wait(None, wall)
                    continue
                self._clear("comm")
                now = self._unit_time(values, wall)
                if self.climate is not None:
                    self._serve_climate(now, values)
                if self.has_clock:
                    if self._clock.update(now, wall):
                        self._clear("stale")
                    elif (
                        wall - self._clock.changed_wall > self.map.stale_after
                        and start is not None
                    ):
                        self._raise(
                            "stale",
                            f"the unit's clock has stood at {now:g} s for "
                            f"{wall - self._clock.changed_wall:.0f} s",
                            now,
                        )
                bad = [n for n, r in self.map.input.items() if not r.in_range(values[n])]
                for name in bad:
                    values[name] = math.nan
                for name in set(bad) - self._bad_inputs:
                    self.store.event(now, "reading", f"{name} out of range or unreadable")
                self._bad_inputs = set(bad)
                critical = [n for n in bad if self.map.input[n].critical]
                if critical:
                    shown = ", ".join(critical)
                    self._raise("range", f"{shown} out of range (or unreadable)", now)
                else:
                    self._clear("range")
                if self.mode == "failsafe" and not self._failsafe_written:
                    self._write_failsafe(now)
                if start is None:
                    start = now
                if self.duration is not None and now >= start + self.duration:
                    self.stop_reason = "duration"
                    break
                if self.chamber is not None and now >= self._next_chamber:
                    self._update_chamber(now)
                cid = self.schedule.at(now)
                period = self.controllers[cid].sample_time
                if now >= next_control or self._replan:
                    self._replan = False
                    instant = math.floor(now / period + 1e-9) * period
                    if math.isfinite(next_control) and instant > next_control + 0.5 * period:
                        self.missed += round((instant - next_control) / period)
                    self._control(instant, values)
                    next_control = instant + period
                elif now >= self._next_heartbeat and self.mode == "control":
                    try:
                        self.link.write(self._beat())
                        self._next_heartbeat = now + self.map.heartbeat_period
                    except UnitError as exc:
                        self._raise("comm", str(exc), now)
                second = math.floor(now)
                if second >= next_log:
                    row: dict[str, Any] = {name: values.get(name) for name in self.map.input}
                    faults = set(self.faults) | ({"chamber"} if self.chamber_fault else set())
                    off = self.hvac_mode == "off" and self.mode == "control"
                    row.update(
                        controller=self._current, mode="off" if off else self.mode,
                        fault=",".join(sorted(faults)), command_sent=self._command_sent,
                    )  # fmt: skip
                    self.store.add_reading(second, row)
                    next_log = second + 1
                self.store.maybe_commit()
                self._wait(min(next_log, next_control), wall)
        finally:
            self._shutdown()
        return self.stop_reason or "stopped"

    def _serve_climate(self, now: float, values: dict[str, float]) -> None:
        """Home Assistant's side of a poll: the broker's presence, its commands, the state."""
        climate = self.climate
        assert climate is not None
        if not climate.connected:
            self._raise("mqtt", f"the MQTT broker {climate.where} is unreachable", now)
            return
        self._clear("mqtt")
        commands = climate.commands()
        if commands:
            mode, band, rejected = apply_commands(commands, self.hvac_mode, self.band)
            if band != self.band and self._rebuild is None:
                rejected.append("this run has no comfort band to change")
                band = self.band
            for reason in rejected:
                self.store.event(now, "rejected", f"Home Assistant: {reason}")
            if band != self.band and self._rebuild is not None:
                self.controllers = self._rebuild(band)
                self._current = None  # reset and called at once
                self.store.event(now, "band", f"Home Assistant: {band.lower:g}..{band.upper:g} °C")
            if mode != self.hvac_mode:
                self.store.event(now, "mode", f"Home Assistant: {mode}")
            self.band, self.hvac_mode = band, mode
            self._replan = True
        climate.publish(climate_state(self.hvac_mode, values, self.band))

    def _update_chamber(self, now: float) -> None:
        """Write the chamber's set-point of this period (a failure: an alarm, retried next period).

        Not a fail-safe: the unit is safe under its controller.
        """
        assert self.chamber is not None
        period = self.chamber.map.period
        instant = math.floor(now / period + 1e-9) * period
        self._next_chamber = instant + period
        try:
            setpoint, measured = self.chamber.update(instant)
        except UnitError as exc:
            if self.chamber_fault is None:
                self.alarms.append((now, "chamber"))
                self.store.event(now, "alarm", f"chamber: {exc}")
            self.chamber_fault = str(exc)
            return
        if self.chamber_fault is not None:
            self.chamber_fault = None
            self.store.event(now, "recovered", "chamber: set-point written again")
        self.store.add_chamber(int(instant), setpoint, measured)

    def _shutdown(self) -> None:
        time = self._now_estimate()
        time = time if math.isfinite(time) else 0.0
        self._failsafe_written = False
        self.mode = "failsafe"
        self._write_failsafe(time)
        if self.chamber is not None:
            self.chamber.stop()
        if self.climate is not None:
            self.climate.close()
        self.store.event(time, "stop", f"runtime stopped ({self.stop_reason or 'stopped'})")
        self.store.close()
        self.link.close()


def unit_speedup_hint(register_map: RegisterMap, speedup: float) -> None:
    """Check ``--speedup`` against the map: it only applies to a unit without a clock."""
    if not (isinstance(speedup, int | float) and 0.0 < speedup <= 1e5):
        raise ConfigError(f"--speedup {speedup!r} is outside (0, 100000]")
    if "clock" in register_map.input and speedup != 1.0:
        raise ConfigError(
            "--speedup: the map has a clock register, and the runtime follows the unit's clock; "
            "leave --speedup out"
        )
