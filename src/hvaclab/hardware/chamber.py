"""
A climatic chamber beside the unit (``hvaclab run --chamber HOST:PORT --chamber-map FILE``).

The study's chamber test (seed section 7.2) replays the 48 h profile on a real heat pump: the
chamber's outdoor room must follow the profile's outdoor temperature while the controller runs
the unit. The runtime does that on the unit's clock: every ``period`` seconds it writes the
profile's outdoor temperature at ``time + lead`` (``lead``: how far ahead the chamber needs its
set-point, its own lag) to the chamber's ``temp_setpoint`` holding register, and reads the
chamber's ``temp_air`` input register if the map has one; both go to the log's ``chamber``
table.

A chamber map is a TOML file (docs/examples/chamber.toml)::

    [chamber]
    name = "climatic chamber"
    device_id = 1
    timeout = 1.0          # s per Modbus request
    period = 60.0          # s (unit clock) between set-point writes
    lead = 0.0             # s: write the profile this far ahead
    stop_setpoint = 25.0   # optional: written when the runtime stops

    [holding]
    temp_setpoint = { address = 0, type = "int16", scale = 0.1, unit = "°C", min = -10, max = 50 }

    [input]                # optional
    temp_air = { address = 0, type = "int16", scale = 0.1, unit = "°C", min = -20, max = 60 }

Registers take the unit map's keys (``address``, ``type``, ``scale``, ``min``, ``max``, ...).
A profile that leaves the set-point register's range is bad input (one ``error:`` line, exit
status 2, before anything is written). A lost chamber is an alarm (cause ``chamber``, shown in
the readings' ``fault`` column), not a fail-safe: the unit stays safe under its controller and
the chamber holds its last set-point; the runtime retries every ``period`` and logs
``recovered`` when a write succeeds again.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hvaclab.errors import ConfigError
from hvaclab.hardware.link import ModbusLink, UnitError
from hvaclab.hardware.registers import Register, RegisterMap, _keys, _number, _table
from hvaclab.io import read_toml

#: Holding and input registers a chamber map may name.
CHAMBER_HOLDING = {"temp_setpoint": "the chamber's air temperature set-point [°C]"}
CHAMBER_INPUT = {"temp_air": "the chamber's measured air temperature [°C]"}
_SECTIONS = ("chamber", "holding", "input")
_CHAMBER_KEYS = ("name", "device_id", "timeout", "period", "lead", "stop_setpoint")


@dataclass(frozen=True)
class ChamberMap:
    """What the runtime needs to drive a chamber's set-point."""

    registers: RegisterMap
    """``temp_setpoint`` (holding) and optionally ``temp_air`` (input), for
    :class:`~hvaclab.hardware.link.ModbusLink`."""
    period: float = 60.0
    """Time between set-point writes, on the unit's clock. [s]"""
    lead: float = 0.0
    """The set-point written at ``t`` is the profile at ``t + lead``. [s]"""
    stop_setpoint: float | None = None
    """Written when the runtime stops (None: the chamber keeps its last set-point). [°C]"""

    @property
    def setpoint(self) -> Register:
        """The set-point register."""
        return self.registers.holding["temp_setpoint"]

    @property
    def name(self) -> str:
        """The chamber's name."""
        return self.registers.name


def parse_chamber_map(data: Mapping[str, Any], source: str = "chamber map") -> ChamberMap:
    """A chamber map from a parsed TOML document (see the module's docstring)."""
    path = source
    unknown = sorted(set(data) - set(_SECTIONS))
    if unknown:
        raise ConfigError(f"{path}: unknown section(s) {unknown}; expected {_SECTIONS}")
    head = _keys(data.get("chamber", {}), _CHAMBER_KEYS, "chamber", path)
    device_id = head.get("device_id", 1)
    if isinstance(device_id, bool) or not isinstance(device_id, int) or not 0 <= device_id <= 247:
        raise ConfigError(f"{path}: chamber.device_id = {device_id!r} is not a Modbus id 0..247")
    timeout = _number(head.get("timeout", 1.0), f"{path}: chamber.timeout")
    if not 0.0 < timeout <= 60.0:
        raise ConfigError(f"{path}: chamber.timeout = {timeout:g} s is outside (0, 60] s")
    period = _number(head.get("period", 60.0), f"{path}: chamber.period")
    if period <= 0.0:
        raise ConfigError(f"{path}: chamber.period = {period:g} s must be positive")
    lead = _number(head.get("lead", 0.0), f"{path}: chamber.lead")
    if lead < 0.0:
        raise ConfigError(f"{path}: chamber.lead = {lead:g} s must not be negative")
    name = head.get("name", "chamber")
    if not isinstance(name, str):
        raise ConfigError(f"{path}: chamber.name must be a string")
    # A chamber register is not critical (the unit stopped if it fails) unless the map says so.
    chamber = {"critical": False}
    holding = _table(data.get("holding", {}), CHAMBER_HOLDING, "holding", path, chamber)
    inputs = _table(data.get("input", {}), CHAMBER_INPUT, "input", path, chamber)
    if "temp_setpoint" not in holding:
        raise ConfigError(f"{path}: [holding] needs temp_setpoint (the chamber's set-point)")
    stop = head.get("stop_setpoint")
    if stop is not None:
        stop = _number(stop, f"{path}: chamber.stop_setpoint")
        reg = holding["temp_setpoint"]
        if not reg.in_range(stop):
            raise ConfigError(
                f"{path}: chamber.stop_setpoint = {stop:g} is outside temp_setpoint's range"
            )
        reg.encode(stop)
    registers = RegisterMap(holding=holding, input=inputs, name=name, device_id=device_id,
                            timeout=timeout, failsafe="command", source=source)  # fmt: skip
    return ChamberMap(registers, period=period, lead=lead, stop_setpoint=stop)


def load_chamber_map(path: str | Path) -> ChamberMap:
    """Read a chamber map file (:class:`~hvaclab.errors.InputFileError`, ConfigError)."""
    return parse_chamber_map(read_toml(path, "chamber map"), str(path))


class Chamber:
    """
    The chamber's link and the profile it replays.

    Parameters
    ----------
    link : ModbusLink
        Bound to ``chamber_map.registers``.
    chamber_map : ChamberMap
    profile : hvaclab.weather.Weather
        The profile (the runtime's ``--weather``), on the unit's clock (seconds from its
        start).
    """

    def __init__(self, link: ModbusLink, chamber_map: ChamberMap, profile):
        self.link, self.map, self.profile = link, chamber_map, profile

    def setpoint_at(self, time: float) -> float:
        """The profile's outdoor temperature at ``time + lead``, as the register holds it [°C].

        Held at the profile's ends, rounded to the register's resolution.
        """
        t = min(max(time + self.map.lead, 0.0), self.profile.duration)
        value = float(self.profile.sample(np.array([t]))["temp_out"][0])
        scale = self.map.setpoint.scale
        return round(value / scale) * scale

    def check(self) -> None:
        """Check that the whole profile fits the set-point register, before anything is written.

        A value that does not is a ConfigError naming the first such value.
        """
        times = np.arange(0.0, self.profile.duration + self.map.period, self.map.period)
        values = self.profile.sample(np.clip(times + self.map.lead, 0.0, self.profile.duration))
        reg = self.map.setpoint
        for t, value in zip(times, values["temp_out"], strict=True):
            if not reg.in_range(float(value)):
                raise ConfigError(
                    f"chamber map {self.map.registers.source}: the profile's outdoor "
                    f"temperature {value:.2f} °C at {t:g} s is outside temp_setpoint's range "
                    f"{reg.min}..{reg.max}"
                )
            reg.encode(float(value))

    def update(self, time: float) -> tuple[float, float]:
        """
        Write the set-point of ``time`` and read the chamber's air temperature.

        Returns
        -------
        setpoint, temp_air : float, float
            [°C] (``temp_air`` NaN without that register or out of its range).

        Raises
        ------
        UnitError
            The chamber did not take the write or answer the read.
        """
        setpoint = self.setpoint_at(time)
        self.link.write({"temp_setpoint": setpoint})
        measured = math.nan
        if self.map.registers.input:
            value = self.link.read().get("temp_air", math.nan)
            reg = self.map.registers.input.get("temp_air")
            measured = value if reg is not None and reg.in_range(value) else math.nan
        return setpoint, measured

    def stop(self) -> None:
        """Write the stop set-point if the map has one.

        Errors are ignored: the runtime is stopping.
        """
        if self.map.stop_setpoint is not None:
            try:
                self.link.write({"temp_setpoint": self.map.stop_setpoint})
            except UnitError:
                pass
        self.link.close()
