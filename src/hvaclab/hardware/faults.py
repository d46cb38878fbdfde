"""
Faults the emulator can inject, from a TOML file.

An example of the file that ``hvaclab emulate --faults FILE`` reads::

    [noise]                    # standard deviation of sensor noise, a draw per plant step
    temp_in = 0.05             # K
    power_elec = 20.0          # W

    [quantisation]             # sensor resolution: readings rounded to multiples of it
    temp_in = 0.1              # K

    [delay]
    seconds = 30.0             # readings show the plant as it was this long ago (simulated)

    [power_meter]
    outages = [[3600, 7200]]   # simulated-time windows [s]: power and energy read invalid

    [connections]
    refuse = [[1800, 2400]]    # windows [s]: no connection accepted, open ones dropped
    drop = 0.01                # probability that a request gets no answer

    [actuator]
    rate_limit = 0.01          # largest change of the applied command per second [1/s]

Every section is optional; an unknown section, key or sensor is a
:class:`~hvaclab.errors.ConfigError` naming it. Times are on the emulator's simulated clock.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hvaclab.errors import ConfigError
from hvaclab.io import read_toml
from hvaclab.ranges import is_number

#: Sensors that noise and quantisation apply to, with their units.
SENSORS = {"temp_in": "K", "rel_hum_in": "%", "temp_out": "K", "power_elec": "W"}
_SECTIONS = {
    "noise": tuple(SENSORS),
    "quantisation": tuple(SENSORS),
    "delay": ("seconds",),
    "power_meter": ("outages",),
    "connections": ("refuse", "drop"),
    "actuator": ("rate_limit",),
}


@dataclass(frozen=True)
class Faults:
    """What to get wrong, and when (all off by default)."""

    noise: dict[str, float] = field(default_factory=dict)
    """Standard deviation of sensor noise by sensor (:data:`SENSORS`). [K, %, W]"""
    quantisation: dict[str, float] = field(default_factory=dict)
    """Resolution of each sensor's reading. [K, %, W]"""
    delay: float = 0.0
    """Age of the readings served. [s]"""
    meter_outages: tuple[tuple[float, float], ...] = ()
    """Windows without a power-meter reading: ``(start, end)``. [s]"""
    refuse: tuple[tuple[float, float], ...] = ()
    """Windows in which the server refuses connections: ``(start, end)``. [s]"""
    drop: float = 0.0
    """Probability that a request is never answered. [-]"""
    rate_limit: float = math.inf
    """Largest change of the applied command per second. [1/s]"""

    @property
    def any(self) -> bool:
        """True if any fault is on."""
        return bool(
            self.noise or self.quantisation or self.delay or self.meter_outages or self.refuse
            or self.drop or math.isfinite(self.rate_limit)
        )  # fmt: skip


def _positive(value: Any, where: str, *, allow_zero: bool = True) -> float:
    if not is_number(value) or value < 0.0 or (value == 0.0 and not allow_zero):
        raise ConfigError(f"{where} = {value!r} must be a non-negative number")
    return float(value)


def _windows(value: Any, where: str) -> tuple[tuple[float, float], ...]:
    if not isinstance(value, list):
        raise ConfigError(f"{where} must be a list of [start, end] pairs in seconds")
    out = []
    for item in value:
        if not (isinstance(item, list) and len(item) == 2):
            raise ConfigError(f"{where}: {item!r} is not a [start, end] pair")
        start, end = (_positive(v, where) for v in item)
        if not start < end:
            raise ConfigError(f"{where}: window {item!r} ends before it starts")
        out.append((start, end))
    return tuple(out)


def parse_faults(data: Mapping[str, Any], source: str = "faults file") -> Faults:
    """Faults from a parsed TOML document (:func:`load_faults` reads the file)."""
    unknown = sorted(set(data) - set(_SECTIONS))
    if unknown:
        raise ConfigError(f"{source}: unknown section(s) {unknown}; expected {tuple(_SECTIONS)}")
    for section, values in data.items():
        if not isinstance(values, Mapping):
            raise ConfigError(f"{source}: [{section}] must be a table")
        bad = sorted(set(values) - set(_SECTIONS[section]))
        if bad:
            raise ConfigError(
                f"{source}: [{section}] unknown key(s) {bad}; expected some of "
                f"{_SECTIONS[section]}"
            )
    noise = {k: _positive(v, f"{source}: noise.{k}") for k, v in data.get("noise", {}).items()}
    quant = data.get("quantisation", {})
    steps = {k: _positive(v, f"{source}: quantisation.{k}", allow_zero=False)
             for k, v in quant.items()}  # fmt: skip
    conn = data.get("connections", {})
    drop = _positive(conn.get("drop", 0.0), f"{source}: connections.drop")
    if drop > 1.0:
        raise ConfigError(f"{source}: connections.drop = {drop:g} is a probability, above 1")
    rate = data.get("actuator", {}).get("rate_limit")
    return Faults(
        noise=noise,
        quantisation=steps,
        delay=_positive(data.get("delay", {}).get("seconds", 0.0), f"{source}: delay.seconds"),
        meter_outages=_windows(data.get("power_meter", {}).get("outages", []),
                               f"{source}: power_meter.outages"),
        refuse=_windows(conn.get("refuse", []), f"{source}: connections.refuse"),
        drop=drop,
        rate_limit=math.inf if rate is None else _positive(
            rate, f"{source}: actuator.rate_limit", allow_zero=False),
    )  # fmt: skip


def load_faults(path: str | Path) -> Faults:
    """Read a faults file (see the module's docstring)."""
    return parse_faults(read_toml(path, "faults file"), str(path))


def in_window(time: float, windows: tuple[tuple[float, float], ...]) -> bool:
    """True if ``time`` [s] falls in one of the ``(start, end)`` windows."""
    return any(start <= time < end for start, end in windows)
