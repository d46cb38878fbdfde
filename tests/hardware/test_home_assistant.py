"""docs/hardware.md's Home Assistant configurations, checked against what they describe: the
Modbus one against the register map (unit id, table, address, type, scale), the MQTT one
against the discovery configuration the bridge publishes."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

yaml = pytest.importorskip("yaml")
pytest.importorskip("paho.mqtt.client")

from hvaclab.hardware.mqtt import ClimateBridge  # noqa: E402
from hvaclab.hardware.registers import load_map  # noqa: E402

DOCS = (Path(__file__).resolve().parents[2] / "docs" / "hardware.md").read_text(encoding="utf-8")
#: Home Assistant's Modbus data types and the map's.
TYPES = {"int16": "int16", "uint16": "uint16", "int32": "int32", "uint32": "uint32"}


def block(marker: str) -> dict:
    match = re.search(rf"<!-- {marker} -->\n```yaml\n(.*?)```", DOCS, re.S)
    assert match, marker
    return yaml.safe_load(match.group(1))


def test_the_modbus_configuration_matches_the_register_map():
    reg_map = load_map()
    (hub,) = block("home-assistant-modbus")["modbus"]
    by_address = {r.address: r for r in reg_map.input.values()}
    seen = set()
    for sensor in hub["sensors"]:
        assert sensor["slave"] == reg_map.device_id and sensor["input_type"] == "input"
        reg = by_address[sensor["address"]]
        assert TYPES[sensor["data_type"]] == reg.type, reg.name
        assert sensor.get("scale", 1) == pytest.approx(reg.scale), reg.name
        if reg.unit not in ("", "-"):
            assert sensor["unit_of_measurement"] == reg.unit, reg.name
        seen.add(reg.name)
    # Every reading a person looks at is there.
    assert {"temp_in", "rel_hum_in", "temp_out", "power_elec", "energy_elec", "alarm"} <= seen
    (switch,) = hub["switches"]
    enable = reg_map.holding["enable"]
    assert switch["write_type"] == "holding" and switch["address"] == enable.address
    assert (switch["command_off"], switch["command_on"]) == (enable.min, enable.max)


def test_the_mqtt_configuration_names_the_bridges_topics():
    (climate,) = block("home-assistant-mqtt")["mqtt"]["climate"]
    published = ClimateBridge("127.0.0.1", 1883).discovery()  # not connected: topics only
    for key, value in climate.items():
        if key.endswith("_topic") or key in ("modes", "unique_id", "min_temp", "max_temp",
                                             "temp_step", "temperature_unit"):  # fmt: skip
            assert published[key] == value, key
    topics = {k for k in published if k.endswith("_topic")}
    assert topics <= set(climate), topics - set(climate)
