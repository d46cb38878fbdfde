"""
Register maps: how a unit's Modbus registers carry hvaclab's quantities.

A map is a TOML file (the emulator's own is shipped, :func:`emulator_map_path`; see
docs/hardware.md for the format)::

    [unit]
    name = "my heat pump"
    device_id = 1
    timeout = 1.0                 # s per Modbus request

    [failsafe]
    mode = "thermostat"           # write enable = 0: the unit's own thermostat takes over
    # mode = "command"; command = 0.0   # or hold a safe command

    [holding]
    enable = { address = 0 }
    speed_command = { address = 1, scale = 0.0001, min = 0.0, max = 1.0 }

    [input]
    temp_in = { address = 2, type = "int16", scale = 0.01, min = 5.0, max = 45.0 }

Each register holds a scaled integer: ``value = raw * scale`` (``raw`` of its ``type``:
``int16``, ``uint16``, ``int32``, ``uint32``; 32-bit values take two registers, high word
first). Register names are hvaclab's quantities (the glossary's names); unknown names, keys
and overlapping addresses are a :class:`~hvaclab.errors.ConfigError` naming them.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hvaclab.errors import ConfigError
from hvaclab.io import read_toml
from hvaclab.ranges import check_finite

#: Register types: (smallest raw value, largest raw value, number of 16-bit registers).
TYPES: dict[str, tuple[int, int, int]] = {
    "int16": (-(2**15), 2**15 - 1, 1),
    "uint16": (0, 2**16 - 1, 1),
    "int32": (-(2**31), 2**31 - 1, 2),
    "uint32": (0, 2**32 - 1, 2),
}

#: Holding registers (written by the runtime) a map may name, and what each means.
HOLDING = {
    "enable": "1: the unit follows speed_command; 0: the unit's own thermostat [-]",
    "speed_command": "compressor command, 0 = off, command_min..1 running [-]",
    "heartbeat": "incremented by the runtime; the unit falls back when it stops changing [-]",
    "mode": "the mode the command runs a reversible unit in: 0 cool, 1 heat [-]",
}
#: Input registers (read by the runtime) a map may name, and what each means.
INPUT = {
    "clock": "the unit's clock: seconds since the start of its profile [s]",
    "temp_in": "indoor air temperature [°C]",
    "rel_hum_in": "indoor relative humidity [%]",
    "temp_out": "outdoor dry-bulb temperature [°C]",
    "power_elec": "electrical power of the unit [W]",
    "speed": "actual compressor speed in command units (0.23 = 30 rps, 1 = 120 rps) [-]",
    "running": "1 while the compressor runs [-]",
    "alarm": "the unit's alarm word (bits, see docs/hardware.md) [-]",
    "command": "command the unit applies (after its own limits) [-]",
    "energy_elec": "electrical energy meter, cumulative [Wh]",
    "unit_mode": "the unit's mode now: 0 cool, 1 heat [-]",
    "defrost": "1 while a reverse-cycle defrost runs [-]",
}
#: Inputs whose bad reading puts the runtime into its fail-safe by default (the controllers
#: need them); a bad reading of any other input is logged as missing and an alarm.
CRITICAL_DEFAULT = ("clock", "temp_in")
#: Fail-safe modes: hand back to the unit's thermostat, or hold a safe command.
FAILSAFE_MODES = ("thermostat", "command")
#: Largest number of registers one Modbus read may return (the protocol's limit).
MAX_READ = 125

_REGISTER_KEYS = ("address", "type", "scale", "min", "max", "unit", "critical", "description")
_SECTIONS = ("unit", "failsafe", "watchdog", "holding", "input")


@dataclass(frozen=True)
class Register:
    """One quantity in one (or two) Modbus registers."""

    name: str
    """hvaclab's name of the quantity (:data:`HOLDING`, :data:`INPUT`)."""
    address: int
    """Address of its first register (0-based, as on the wire)."""
    type: str = "uint16"
    """Raw type (:data:`TYPES`)."""
    scale: float = 1.0
    """``value = raw * scale``. [unit of the quantity per count]"""
    min: float | None = None
    """Smallest valid value (a reading below is out of range). [unit]"""
    max: float | None = None
    """Largest valid value. [unit]"""
    unit: str = ""
    """Unit of the value, for the docs and the log."""
    critical: bool = False
    """A bad reading puts the runtime into its fail-safe (else: logged missing, an alarm)."""
    description: str = ""
    """Free text."""

    @property
    def width(self) -> int:
        """Number of 16-bit registers it takes."""
        return TYPES[self.type][2]

    def encode(self, value: float) -> list[int]:
        """
        The register words of a value (high word first for 32-bit types).

        Raises
        ------
        ConfigError
            If the value is not finite or its raw integer does not fit the type.
        """
        if not isinstance(value, int | float) or not math.isfinite(value):
            raise ConfigError(f"register {self.name}: {value!r} is not a finite number")
        raw = round(value / self.scale)
        low, high, width = TYPES[self.type]
        if not low <= raw <= high:
            raise ConfigError(
                f"register {self.name}: {value:g} is {raw} counts, outside the {self.type} "
                f"range {low}..{high}"
            )
        unsigned = raw % (1 << (16 * width))
        if width == 1:
            return [unsigned]
        return [unsigned >> 16, unsigned & 0xFFFF]

    def decode(self, words: list[int]) -> float:
        """The value of its register words."""
        low, _high, width = TYPES[self.type]
        raw = words[0] if width == 1 else (words[0] << 16) | words[1]
        if low < 0 and raw >= 1 << (16 * width - 1):
            raw -= 1 << (16 * width)
        return raw * self.scale

    def in_range(self, value: float) -> bool:
        """True if a reading is within ``min``..``max`` (and finite)."""
        if not math.isfinite(value):
            return False
        return (self.min is None or value >= self.min) and (self.max is None or value <= self.max)


@dataclass(frozen=True)
class RegisterMap:
    """What the runtime needs to talk to one unit."""

    holding: dict[str, Register]
    """Registers the runtime writes, by name."""
    input: dict[str, Register]
    """Registers the runtime reads, by name."""
    name: str = "unit"
    """The unit's name (for the log)."""
    device_id: int = 1
    """Modbus unit identifier."""
    timeout: float = 1.0
    """Time a request may take before it counts as lost. [s]"""
    failsafe: str = "thermostat"
    """``"thermostat"`` (write ``enable = 0``) or ``"command"`` (hold :attr:`failsafe_command`)."""
    failsafe_command: float = 0.0
    """The safe command of ``failsafe = "command"``. [-]"""
    heartbeat_period: float = 60.0
    """Time between heartbeats, on the unit's clock. [s]"""
    stale_after: float = 10.0
    """Wall time the unit's clock may stand still before the runtime calls its data stale (with
    a ``clock`` register). [s]"""
    source: str = ""
    """The file it was read from."""
    extra: dict[str, Any] = field(default_factory=dict)
    """Keys of ``[unit]`` hvaclab does not use (kept for the log)."""

    def spans(self) -> list[tuple[int, list[Register]]]:
        """Contiguous runs of input registers, one Modbus read each: ``(address, registers)``.

        Only registers that touch are merged (a gap may be an address the unit refuses).
        """
        regs = sorted(self.input.values(), key=lambda r: r.address)
        out: list[tuple[int, list[Register]]] = []
        for reg in regs:
            if out:
                start, group = out[-1]
                end = group[-1].address + group[-1].width
                if reg.address == end and end + reg.width - start <= MAX_READ:
                    group.append(reg)
                    continue
            out.append((reg.address, [reg]))
        return out

    def to_toml(self) -> str:
        """
        The map as a register-map file (``hvaclab emulate --print-map``).

        :func:`parse_map` of it gives this map back (its ``source`` aside).
        """
        lines = [
            f"# Register map of {self.name} (hvaclab emulate --print-map).",
            "# value = raw * scale; 32-bit values take two registers, high word first.",
            "",
            "[unit]",
            f"name = {_toml(self.name)}",
            f"device_id = {self.device_id}",
            f"timeout = {_toml(self.timeout)}",
            f"stale_after = {_toml(self.stale_after)}",
            "",
            "[failsafe]",
            f"mode = {_toml(self.failsafe)}",
        ]
        if self.failsafe == "command":
            lines.append(f"command = {_toml(self.failsafe_command)}")
        lines += ["", "[watchdog]", f"heartbeat_period = {_toml(self.heartbeat_period)}"]
        for table, regs in (("holding", self.holding), ("input", self.input)):
            lines += ["", f"[{table}]"]
            for reg in sorted(regs.values(), key=lambda r: r.address):
                keys: dict[str, Any] = {"address": reg.address, "type": reg.type,
                                        "scale": reg.scale}  # fmt: skip
                for key in ("min", "max"):
                    if getattr(reg, key) is not None:
                        keys[key] = getattr(reg, key)
                if reg.unit:
                    keys["unit"] = reg.unit
                if reg.critical != (reg.name in CRITICAL_DEFAULT):
                    keys["critical"] = reg.critical
                if reg.description:
                    keys["description"] = reg.description
                inline = ", ".join(f"{k} = {_toml(v)}" for k, v in keys.items())
                lines.append(f"{reg.name} = {{ {inline} }}")
        return "\n".join(lines) + "\n"


def _toml(value: Any) -> str:
    """A TOML literal of a string, a bool or a finite number."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    # A JSON string is a TOML basic string (the same escapes).
    return json.dumps(str(value), ensure_ascii=False)


def emulator_map_path() -> Path:
    """The register map of ``hvaclab emulate`` (shipped with the package)."""
    return Path(__file__).with_name("maps") / "emulator.toml"


def _number(value: Any, where: str) -> float:
    return check_finite(where, value)


def _register(name: str, values: Any, where: str) -> Register:
    if not isinstance(values, Mapping):
        raise ConfigError(f"{where} must be a table such as {{ address = 0 }}")
    unknown = sorted(set(values) - set(_REGISTER_KEYS))
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {unknown}; expected some of {_REGISTER_KEYS}")
    if "address" not in values:
        raise ConfigError(f"{where}: no address")
    address = values["address"]
    if isinstance(address, bool) or not isinstance(address, int) or not 0 <= address <= 65535:
        raise ConfigError(f"{where}.address = {address!r} is not a register address 0..65535")
    kind = values.get("type", "uint16")
    if kind not in TYPES:
        raise ConfigError(f"{where}.type = {kind!r}; expected one of {', '.join(TYPES)}")
    width = TYPES[kind][2]
    if address + width - 1 > 65535:
        raise ConfigError(f"{where}: a {kind} at {address} runs past register 65535")
    scale = _number(values.get("scale", 1.0), f"{where}.scale")
    if scale <= 0.0:
        raise ConfigError(f"{where}.scale = {scale:g} must be positive")
    low = _number(values["min"], f"{where}.min") if "min" in values else None
    high = _number(values["max"], f"{where}.max") if "max" in values else None
    if low is not None and high is not None and not low < high:
        raise ConfigError(f"{where}: min {low:g} is not below max {high:g}")
    raw_low, raw_high, _ = TYPES[kind]
    for bound, label in ((low, "min"), (high, "max")):
        if bound is not None and not raw_low <= round(bound / scale) <= raw_high:
            raise ConfigError(
                f"{where}.{label} = {bound:g} cannot be held by a {kind} scaled by {scale:g} "
                f"(range {raw_low * scale:g}..{raw_high * scale:g})"
            )
    critical = values.get("critical", name in CRITICAL_DEFAULT)
    if not isinstance(critical, bool):
        raise ConfigError(f"{where}.critical must be true or false, got {critical!r}")
    for key in ("unit", "description"):
        if not isinstance(values.get(key, ""), str):
            raise ConfigError(f"{where}.{key} must be a string")
    return Register(
        name, address, kind, scale, low, high, values.get("unit", ""), critical,
        values.get("description", ""),
    )  # fmt: skip


def _table(
    values: Any, names: Mapping[str, str], section: str, path: str,
    defaults: Mapping[str, Any] | None = None,
) -> dict[str, Register]:  # fmt: skip
    """One section's registers, checked: known names, valid entries, no two sharing an address.

    Each table entry is read over ``defaults``.
    """
    if not isinstance(values, Mapping):
        raise ConfigError(f"{path}: [{section}] must be a table")
    unknown = sorted(set(values) - set(names))
    if unknown:
        raise ConfigError(
            f"{path}: [{section}] unknown register(s) {unknown}; expected some of "
            f"{', '.join(names)}"
        )
    extra = dict(defaults or {})
    regs = {
        n: _register(n, {**extra, **v} if extra and isinstance(v, Mapping) else v,
                     f"{path}: {section}.{n}")
        for n, v in values.items()
    }  # fmt: skip
    used: dict[int, str] = {}
    for reg in regs.values():
        for a in range(reg.address, reg.address + reg.width):
            if a in used:
                raise ConfigError(
                    f"{path}: {section}.{reg.name} and {section}.{used[a]} overlap at register {a}"
                )
            used[a] = reg.name
    return regs


def _keys(values: Any, allowed: Iterable[str], section: str, path: str) -> Mapping[str, Any]:
    if not isinstance(values, Mapping):
        raise ConfigError(f"{path}: [{section}] must be a table")
    allowed = tuple(allowed)
    unknown = sorted(set(values) - set(allowed))
    if unknown:
        raise ConfigError(f"{path}: [{section}] unknown key(s) {unknown}; expected {allowed}")
    return values


def parse_map(data: Mapping[str, Any], source: str = "register map") -> RegisterMap:
    """
    A register map from a parsed TOML document (:func:`load_map` reads the file).

    Raises
    ------
    ConfigError
        For an unknown section, key or register name, a bad address, type, scale or range,
        overlapping registers, a missing ``temp_in`` or ``speed_command``, or a fail-safe the
        map cannot carry out (``thermostat`` without an ``enable`` register).
    """
    path = source
    unknown = sorted(set(data) - set(_SECTIONS))
    if unknown:
        raise ConfigError(f"{path}: unknown section(s) {unknown}; expected {_SECTIONS}")
    unit = _keys(data.get("unit", {}), ("name", "device_id", "timeout", "stale_after"), "unit",
                 path)  # fmt: skip
    device_id = unit.get("device_id", 1)
    if isinstance(device_id, bool) or not isinstance(device_id, int) or not 0 <= device_id <= 247:
        raise ConfigError(f"{path}: unit.device_id = {device_id!r} is not a Modbus id 0..247")
    timeout = _number(unit.get("timeout", 1.0), f"{path}: unit.timeout")
    stale = _number(unit.get("stale_after", 10.0), f"{path}: unit.stale_after")
    if not 0.0 < timeout <= 60.0:
        raise ConfigError(f"{path}: unit.timeout = {timeout:g} s is outside (0, 60] s")
    if stale <= 0.0:
        raise ConfigError(f"{path}: unit.stale_after = {stale:g} s must be positive")
    holding = _table(data.get("holding", {}), HOLDING, "holding", path)
    inputs = _table(data.get("input", {}), INPUT, "input", path)
    if "speed_command" not in holding:
        raise ConfigError(f"{path}: [holding] needs speed_command (the compressor command)")
    if "temp_in" not in inputs:
        raise ConfigError(f"{path}: [input] needs temp_in (the indoor temperature)")
    failsafe = _keys(data.get("failsafe", {}), ("mode", "command"), "failsafe", path)
    mode = failsafe.get("mode", "thermostat")
    if mode not in FAILSAFE_MODES:
        raise ConfigError(
            f"{path}: failsafe.mode = {mode!r}; expected one of {', '.join(FAILSAFE_MODES)}"
        )
    if mode == "thermostat" and "enable" not in holding:
        raise ConfigError(
            f"{path}: failsafe.mode = 'thermostat' needs an enable register in [holding] "
            "(or use mode = 'command')"
        )
    command = _number(failsafe.get("command", 0.0), f"{path}: failsafe.command")
    if not 0.0 <= command <= 1.0:
        raise ConfigError(f"{path}: failsafe.command = {command:g} is outside [0, 1]")
    holding["speed_command"].encode(command)  # the safe command must be writable
    watchdog = _keys(data.get("watchdog", {}), ("heartbeat_period",), "watchdog", path)
    period = _number(watchdog.get("heartbeat_period", 60.0), f"{path}: watchdog.heartbeat_period")
    if period <= 0.0:
        raise ConfigError(f"{path}: watchdog.heartbeat_period = {period:g} s must be positive")
    name = unit.get("name", "unit")
    if not isinstance(name, str):
        raise ConfigError(f"{path}: unit.name must be a string")
    return RegisterMap(
        holding=holding, input=inputs, name=name, device_id=device_id, timeout=timeout,
        failsafe=mode, failsafe_command=command, heartbeat_period=period, stale_after=stale,
        source=source,
    )  # fmt: skip


def load_map(path: str | Path | None = None) -> RegisterMap:
    """
    Read a register map file (default: the emulator's, :func:`emulator_map_path`).

    Raises
    ------
    InputFileError
        If the file is missing or unreadable.
    ConfigError
        If it is not valid TOML or not a valid map (:func:`parse_map`).
    """
    path = Path(path) if path is not None else emulator_map_path()
    return parse_map(read_toml(path, "register map"), str(path))
