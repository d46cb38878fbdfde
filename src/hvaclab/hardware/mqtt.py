"""
A unit as a Home Assistant climate entity over MQTT (``hvaclab run --mqtt HOST:PORT``).

Home Assistant's MQTT integration finds the entity by **MQTT discovery**: a retained JSON
configuration on ``homeassistant/climate/<id>/config`` (its "MQTT HVAC" platform: ``modes``,
``mode_state_topic`` and ``mode_command_topic``, ``action_topic``, ``current_temperature_topic``,
``current_humidity_topic``, ``temperature_state_topic`` and ``temperature_command_topic``, the
range's ``temperature_low_*`` and ``temperature_high_*``, ``min_temp``, ``max_temp``,
``temp_step``, ``precision``, ``temperature_unit``, ``availability_topic`` with
``payload_available`` / ``payload_not_available``, ``unique_id``, ``device``). Every state is
published retained under ``hvaclab/<id>/``; commands arrive on ``.../set`` topics. The
availability topic is the client's **last will**: the broker publishes ``offline`` when the
process dies without saying goodbye, and a clean stop publishes it too.

The entity's modes are ``off`` (the unit held off) and ``cool`` (the controllers in charge); its
target temperature is the middle of the comfort band (a new target shifts the band, its width
kept) and its range the band's limits. The client (paho-mqtt) runs in its own thread and
reconnects by itself; :attr:`ClimateBridge.connected` tells the runtime whether the broker is
there (its fail-safe while it is not, :mod:`hvaclab.hardware.runtime`).
"""

from __future__ import annotations

import collections
import contextlib
import dataclasses
import json
import logging
import math
import os
import re
import threading
from dataclasses import dataclass
from typing import Any

from hvaclab.comfort import ComfortBand
from hvaclab.errors import ConfigError
from hvaclab.hardware.link import UnitError

#: Home Assistant's default discovery prefix.
DISCOVERY_PREFIX = "homeassistant"
#: Availability payloads (Home Assistant's defaults).
AVAILABLE, UNAVAILABLE = "online", "offline"
#: The entity's modes: the unit held off, or the controllers in charge.
MODES = ("off", "cool")
#: Seconds between keep-alive pings: a silent broker is noticed within 1.5 of them.
KEEPALIVE = 5
_ID = re.compile(r"^[A-Za-z0-9_-]{1,64}$")


@dataclass(frozen=True)
class ClimateState:
    """What the entity shows."""

    mode: str
    """``off`` or ``cool`` (:data:`MODES`)."""
    action: str
    """``off``, ``cooling`` or ``idle`` (Home Assistant's actions)."""
    temp_in: float
    """Current indoor temperature (NaN: unknown). [°C]"""
    rel_hum_in: float
    """Current indoor relative humidity (NaN: unknown). [%]"""
    lower: float
    """The comfort band's lower limit. [°C]"""
    upper: float
    """The comfort band's upper limit. [°C]"""

    @property
    def target(self) -> float:
        """The target temperature: the band's middle [°C]."""
        return 0.5 * (self.lower + self.upper)


def check_object_id(object_id: str) -> str:
    """An entity id for the topics: letters, digits, ``_`` and ``-`` (a ConfigError if not)."""
    if not isinstance(object_id, str) or not _ID.match(object_id):
        raise ConfigError(
            f"MQTT id {object_id!r}: use 1..64 letters, digits, '_' or '-' (it names the topics)"
        )
    return object_id


class ClimateBridge:
    """
    One climate entity on an MQTT broker (see the module's docstring).

    Parameters
    ----------
    host, port : str, int
        The broker.
    object_id : str, default "hvaclab"
        The entity's id in the topics and its ``unique_id``.
    name : str, default "hvaclab heat pump"
        The name Home Assistant shows.
    temp_range : tuple of float, default (10, 35)
        Lowest and highest band limit a command may set. [°C]
    """

    def __init__(
        self,
        host: str,
        port: int,
        *,
        object_id: str = "hvaclab",
        name: str = "hvaclab heat pump",
        temp_range: tuple[float, float] = (10.0, 35.0),
    ):
        import paho.mqtt.client as mqtt

        self.host, self.port = host, port
        self.object_id = check_object_id(object_id)
        self.name = name
        self.temp_range = temp_range
        base = f"hvaclab/{object_id}"
        self.topics = {
            "availability": f"{base}/availability",
            "mode": f"{base}/mode", "action": f"{base}/action",
            "temp_in": f"{base}/temperature", "rel_hum_in": f"{base}/humidity",
            "target": f"{base}/target", "lower": f"{base}/target_low",
            "upper": f"{base}/target_high",
        }  # fmt: skip
        self.commands_topics = {
            "mode": f"{base}/mode/set", "target": f"{base}/target/set",
            "lower": f"{base}/target_low/set", "upper": f"{base}/target_high/set",
        }  # fmt: skip
        self.config_topic = f"{DISCOVERY_PREFIX}/climate/{object_id}/config"
        self._connected = threading.Event()
        self._lock = threading.Lock()
        self._pending: collections.deque = collections.deque()
        self._shown: dict[str, str] = {}
        self._last: ClimateState | None = None
        client = mqtt.Client(
            mqtt.CallbackAPIVersion.VERSION2, client_id=f"hvaclab-{object_id}-{os.getpid()}"
        )
        client.will_set(self.topics["availability"], UNAVAILABLE, qos=1, retain=True)
        client.reconnect_delay_set(min_delay=1, max_delay=2)
        client.on_connect = self._on_connect
        client.on_disconnect = self._on_disconnect
        client.on_message = self._on_message
        client.enable_logger(logging.getLogger("hvaclab.hardware.mqtt"))
        self._client = client

    @property
    def where(self) -> str:
        """``host:port`` of the broker."""
        return f"{self.host}:{self.port}"

    @property
    def connected(self) -> bool:
        """True while the broker is connected."""
        return self._connected.is_set()

    def discovery(self) -> dict[str, Any]:
        """The discovery configuration published on :attr:`config_topic`."""
        t, c = self.topics, self.commands_topics
        low, high = self.temp_range
        return {
            "name": None,  # the device's name is the entity's
            "unique_id": f"hvaclab_{self.object_id}",
            "device": {"identifiers": [f"hvaclab_{self.object_id}"], "name": self.name,
                       "manufacturer": "hvaclab", "model": "virtual lab runtime"},
            "availability_topic": t["availability"],
            "payload_available": AVAILABLE, "payload_not_available": UNAVAILABLE,
            "modes": list(MODES),
            "mode_state_topic": t["mode"], "mode_command_topic": c["mode"],
            "action_topic": t["action"],
            "current_temperature_topic": t["temp_in"],
            "current_humidity_topic": t["rel_hum_in"],
            "temperature_state_topic": t["target"], "temperature_command_topic": c["target"],
            "temperature_low_state_topic": t["lower"],
            "temperature_low_command_topic": c["lower"],
            "temperature_high_state_topic": t["upper"],
            "temperature_high_command_topic": c["upper"],
            "min_temp": low, "max_temp": high, "temp_step": 0.5, "precision": 0.1,
            "temperature_unit": "C", "retain": True, "qos": 1,
        }  # fmt: skip

    def connect(self, timeout: float = 5.0) -> ClimateBridge:
        """
        Connect and start the client's thread.

        Raises
        ------
        UnitError
            If the broker does not accept the connection within ``timeout`` seconds.
        """
        try:
            self._client.connect_async(self.host, self.port, keepalive=KEEPALIVE)
        except (OSError, ValueError) as exc:
            raise UnitError(f"MQTT broker {self.where}: {exc}") from None
        self._client.loop_start()
        if not self._connected.wait(timeout):
            self._client.loop_stop()
            raise UnitError(f"MQTT broker {self.where}: no connection within {timeout:g} s")
        return self

    def _on_connect(self, client, userdata, flags, reason_code, properties=None) -> None:
        if reason_code.is_failure:
            return
        for topic in self.commands_topics.values():
            client.subscribe(topic, qos=1)
        client.publish(self.config_topic, json.dumps(self.discovery()), qos=1, retain=True)
        client.publish(self.topics["availability"], AVAILABLE, qos=1, retain=True)
        with self._lock:
            self._shown.clear()  # the broker may have restarted without its retained states
            last = self._last
        self._connected.set()
        if last is not None:
            self.publish(last)

    def _on_disconnect(self, client, userdata, flags, reason_code, properties=None) -> None:
        self._connected.clear()

    def _on_message(self, client, userdata, message) -> None:
        kind = next((k for k, t in self.commands_topics.items() if t == message.topic), None)
        text = message.payload.decode("utf-8", "replace").strip()
        if kind == "mode":
            if text in MODES:
                self._pending.append(("mode", text))
            return
        try:
            value = float(text)
        except ValueError:
            return
        low, high = self.temp_range
        if kind is not None and math.isfinite(value) and low <= value <= high:
            self._pending.append((kind, value))

    def commands(self) -> list[tuple[str, Any]]:
        """The commands received since the last call, in order.

        ``("mode", "off" | "cool")`` or ``("target" | "lower" | "upper", °C)``; malformed
        ones are dropped on arrival.
        """
        out = []
        while self._pending:
            out.append(self._pending.popleft())
        return out

    def publish(self, state: ClimateState) -> None:
        """Publish what changed (retained); nothing is sent while disconnected."""
        values = {
            "mode": state.mode, "action": state.action, "temp_in": _number(state.temp_in),
            "rel_hum_in": _number(state.rel_hum_in), "target": _number(state.target),
            "lower": _number(state.lower), "upper": _number(state.upper),
        }  # fmt: skip
        with self._lock:
            self._last = state
            if not self.connected:
                return
            changed = {k: v for k, v in values.items() if v and self._shown.get(k) != v}
            self._shown.update(changed)
        for key, payload in changed.items():
            self._client.publish(self.topics[key], payload, qos=1, retain=True)

    def close(self) -> None:
        """Say ``offline`` (retained) and disconnect."""
        if self.connected:
            info = self._client.publish(self.topics["availability"], UNAVAILABLE, qos=1,
                                        retain=True)  # fmt: skip
            with contextlib.suppress(RuntimeError, ValueError):  # the broker went meanwhile
                info.wait_for_publish(2.0)
        self._client.disconnect()
        self._client.loop_stop()
        self._connected.clear()


def apply_commands(
    commands: list[tuple[str, Any]], mode: str, band: ComfortBand
) -> tuple[str, ComfortBand, list[str]]:
    """
    The mode and comfort band after Home Assistant's commands, in order.

    A ``target`` shifts the band to centre on it, its width kept; ``lower`` and ``upper`` set
    one limit. A band :class:`~hvaclab.comfort.ComfortBand` refuses (a lower limit not below
    the upper, outside 10..35 °C) is left out and its reason returned.

    Returns
    -------
    mode, band, rejected : str, ComfortBand, list of str
    """
    rejected = []
    for kind, value in commands:
        if kind == "mode":
            mode = value
            continue
        lower, upper = band.lower, band.upper
        if kind == "target":
            half = 0.5 * (upper - lower)
            lower, upper = value - half, value + half
        elif kind == "lower":
            lower = value
        else:
            upper = value
        try:
            band = dataclasses.replace(band, lower=lower, upper=upper, name="",
                                       source="Home Assistant")  # fmt: skip
        except ConfigError as exc:
            rejected.append(f"{kind} {value:g} °C: {exc}")
    return mode, band, rejected


def climate_state(mode: str, values: dict[str, float], band: ComfortBand) -> ClimateState:
    """The entity's state from the unit's readings (``running``, else ``speed``)."""
    running = values.get("running", math.nan)
    if not math.isfinite(running):
        running = 1.0 if values.get("speed", 0.0) > 0.0 else 0.0
    action = "cooling" if running >= 0.5 else ("off" if mode == "off" else "idle")
    return ClimateState(mode, action, values.get("temp_in", math.nan),
                        values.get("rel_hum_in", math.nan), band.lower, band.upper)  # fmt: skip


def _number(value: float) -> str:
    """A payload for a number: ``25.13``; empty for NaN (Home Assistant ignores an empty one)."""
    return f"{value:.2f}" if math.isfinite(value) else ""
