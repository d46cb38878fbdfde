"""The runtime as a Home Assistant climate entity over a real MQTT broker (Mosquitto when it is
installed, else amqtt, the pure-Python broker of the [test] extra), started here.

The consumer below is written from Home Assistant's documentation of its MQTT integration
("MQTT HVAC", the climate platform, and "MQTT Discovery"), not from hvaclab's code: it finds
the entity by its retained config on ``homeassistant/climate/<object_id>/config``, expands the
``~`` base topic, subscribes to the state topics the config names, takes the availability
payloads (default ``online`` / ``offline``) and sends the modes and the target temperature to
the command topics."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

pytest.importorskip("pymodbus")
mqtt = pytest.importorskip("paho.mqtt.client")

from hvaclab.comfort import default_band  # noqa: E402
from hvaclab.hardware.emulator import Emulator, EmulatorThread  # noqa: E402
from hvaclab.hardware.link import ModbusLink  # noqa: E402
from hvaclab.hardware.log import LogStore, read_log  # noqa: E402
from hvaclab.hardware.mqtt import ClimateBridge  # noqa: E402
from hvaclab.hardware.registers import load_map  # noqa: E402
from hvaclab.hardware.runtime import Runtime, Schedule, build_controllers  # noqa: E402
from hvaclab.plant.plant import Plant  # noqa: E402
from hvaclab.plant.state import PlantState  # noqa: E402
from hvaclab.sim import PerfectForecast  # noqa: E402
from hvaclab.weather import load_weather  # noqa: E402

SRC = Path(__file__).resolve().parents[2] / "src"
AMQTT = """
import asyncio, sys
from amqtt.broker import Broker
async def main():
    broker = Broker({"listeners": {"default": {"type": "tcp", "bind": "127.0.0.1:" + sys.argv[1]}},
                     "plugins": {"amqtt.plugins.authentication.AnonymousAuthPlugin":
                                 {"allow_anonymous": True}}})
    await broker.start()
    await asyncio.Event().wait()
asyncio.run(main())
"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(condition, timeout: float, what: str) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if condition():
            return
        time.sleep(0.02)
    pytest.fail(f"timed out after {timeout:g} s waiting for {what}")


class Broker:
    """A broker process on a fixed loopback port, stopped and started at will."""

    def __init__(self, port: int):
        self.port = port
        self.process: subprocess.Popen | None = None
        if shutil.which("mosquitto"):
            self.command = ["mosquitto", "-p", str(port)]  # 2.x: loopback only, anonymous
        else:
            pytest.importorskip("amqtt", reason="no MQTT broker: neither mosquitto nor amqtt")
            self.command = [sys.executable, "-c", AMQTT, str(port)]

    def start(self) -> None:
        self.process = subprocess.Popen(self.command, stdout=subprocess.DEVNULL,
                                        stderr=subprocess.DEVNULL)  # fmt: skip
        end = time.monotonic() + 20.0
        while time.monotonic() < end:
            try:
                socket.create_connection(("127.0.0.1", self.port), timeout=0.2).close()
                return
            except OSError:
                if self.process.poll() is not None:
                    break
                time.sleep(0.05)
        self.stop()
        pytest.skip(f"the MQTT broker ({self.command[0]}) did not start")

    def stop(self) -> None:
        if self.process is not None and self.process.poll() is None:
            self.process.kill()
            self.process.wait(10)
        self.process = None


@pytest.fixture
def broker():
    b = Broker(free_port())
    b.start()
    yield b
    b.stop()


#: The climate platform's state topics and the entity attribute each feeds.
STATES = {
        "availability_topic": "available", "mode_state_topic": "hvac_mode",
        "action_topic": "hvac_action", "current_temperature_topic": "current_temperature",
        "current_humidity_topic": "current_humidity", "temperature_state_topic": "temperature",
        "temperature_low_state_topic": "target_temp_low",
        "temperature_high_state_topic": "target_temp_high",
    }  # fmt: skip
#: The action values the documentation lists.
ACTIONS = frozenset({"off", "heating", "cooling", "drying", "idle", "fan"})


class HomeAssistant:
    """An MQTT climate consumer after Home Assistant's documentation."""

    def __init__(self, port: int):
        self.config: dict | None = None
        self.state: dict = {"available": False}
        self._topics: dict[str, str] = {}
        self.client = mqtt.Client(mqtt.CallbackAPIVersion.VERSION2, client_id="home-assistant")
        self.client.reconnect_delay_set(min_delay=1, max_delay=2)
        self.client.on_connect = lambda c, *_: c.subscribe("homeassistant/climate/+/config")
        self.client.on_message = self._message
        self.client.connect("127.0.0.1", port, keepalive=5)
        self.client.loop_start()

    def _message(self, client, userdata, msg) -> None:
        text = msg.payload.decode()
        if msg.topic.startswith("homeassistant/climate/") and msg.topic.endswith("/config"):
            config = json.loads(text)
            base = config.pop("~", None)
            if base is not None:  # the docs' abbreviation of a base topic
                config = {k: (v.replace("~", base) if k.endswith("_topic") else v)
                          for k, v in config.items()}  # fmt: skip
            config.setdefault("modes", ["auto", "off", "cool", "heat", "dry", "fan_only"])
            config.setdefault("payload_available", "online")
            config.setdefault("payload_not_available", "offline")
            self.config = config
            for key, attribute in STATES.items():
                if key in config:
                    self._topics[config[key]] = attribute
                    client.subscribe(config[key])
            return
        attribute = self._topics.get(msg.topic)
        if attribute is None or text == "":  # an empty payload is ignored
            return
        config = self.config or {}
        if attribute == "available":
            if text in (config["payload_available"], config["payload_not_available"]):
                self.state["available"] = text == config["payload_available"]
        elif attribute == "hvac_mode":
            if text in config["modes"]:
                self.state["hvac_mode"] = text
        elif attribute == "hvac_action":
            if text in ACTIONS:
                self.state["hvac_action"] = text
        else:
            self.state[attribute] = float(text)

    def set_hvac_mode(self, mode: str) -> None:
        assert self.config is not None and mode in self.config["modes"]
        self.client.publish(self.config["mode_command_topic"], mode, qos=1)

    def set_temperature(self, value: float) -> None:
        assert self.config is not None
        self.client.publish(self.config["temperature_command_topic"], f"{value:g}", qos=1)

    def close(self) -> None:
        self.client.disconnect()
        self.client.loop_stop()


def test_home_assistant_commands_the_unit_and_a_lost_broker_is_a_fail_safe(tmp_path, broker):
    # 25.5 °C: inside the study's band, where the on-off thermostat (on above 27 °C) idles.
    plant = Plant(weather=load_weather("tirana-2023-07", hours=6),
                  initial=PlantState(temp_in=25.5, temp_mass=25.5))  # fmt: skip
    emu = Emulator(plant, speedup=100.0, hold=True)
    port = free_port()
    ha = HomeAssistant(broker.port)
    with EmulatorThread(emu, port=port):
        link = ModbusLink("127.0.0.1", port, load_map())
        link.probe()
        model_plant = Plant()
        controllers, _ = build_controllers(("on-off",), model_plant, default_band())
        store = LogStore(tmp_path / "log.sqlite")
        store.start_session({"test": True})
        bridge = ClimateBridge("127.0.0.1", broker.port, object_id="lab1").connect()
        runtime = Runtime(
            link, controllers, Schedule.single("on-off"), PerfectForecast(model_plant.weather),
            store, climate=bridge, band=default_band(),
            rebuild=lambda band: build_controllers(("on-off",), model_plant, band)[0],
        )  # fmt: skip
        worker = threading.Thread(target=runtime.run, daemon=True)
        worker.start()
        try:
            # Discovery: the entity, available, idle in cool, the unit's temperature.
            # (each state is its own retained message: wait for all of them, not the first)
            wait_for(lambda: ha.state.get("hvac_action") == "idle" and ha.state["available"]
                     and {"hvac_mode", "temperature", "target_temp_low", "target_temp_high",
                          "current_temperature"} <= set(ha.state),
                     10, "the entity")  # fmt: skip
            assert ha.config["unique_id"] == "hvaclab_lab1"
            assert ha.config["modes"] == ["off", "cool"]
            assert ha.state["hvac_mode"] == "cool"
            assert ha.state["temperature"] == pytest.approx(25.5)  # the band's middle
            assert (ha.state["target_temp_low"], ha.state["target_temp_high"]) == (24.0, 27.0)
            assert ha.state["current_temperature"] == pytest.approx(25.5, abs=0.3)
            # A lower target: the band shifts and the unit starts cooling.
            ha.set_temperature(22.0)
            wait_for(lambda: ha.state.get("temperature") == 22.0, 10, "the new target")
            assert (runtime.band.lower, runtime.band.upper) == (20.5, 23.5)
            wait_for(lambda: ha.state.get("hvac_action") == "cooling"
                     and emu.readings()["command"] > 0.5, 10, "the unit to cool")  # fmt: skip
            # Off holds the unit off; cool hands it back to the controller.
            ha.set_hvac_mode("off")
            wait_for(lambda: ha.state.get("hvac_mode") == "off"
                     and ha.state.get("hvac_action") == "off"
                     and emu.readings()["command"] == 0.0, 10, "the unit off")  # fmt: skip
            assert emu.remote  # held off by the runtime, not left to its thermostat
            ha.set_hvac_mode("cool")
            wait_for(lambda: ha.state.get("hvac_action") == "cooling", 10, "cooling again")
            # The broker dies: the fail-safe (enable = 0, the unit's thermostat) at once.
            broker.stop()
            wait_for(lambda: runtime.mode == "failsafe" and not emu.remote, 10, "fail-safe")
            assert "mqtt" in runtime.faults
            broker.start()
            wait_for(lambda: runtime.mode == "control" and emu.remote, 15, "recovery")
            wait_for(lambda: ha.state["available"] and ha.state.get("temperature") == 22.0,
                     15, "the entity back")  # fmt: skip
        finally:
            runtime.request_stop("test")
            worker.join(30)
        # A clean stop says offline.
        wait_for(lambda: not ha.state["available"], 10, "offline")
    ha.close()
    events = read_log(tmp_path / "log.sqlite")["events"]
    kinds = list(events["kind"])
    assert "band" in kinds and kinds.count("mode") == 2
    alarm = kinds.index("alarm")
    assert events["message"].iloc[alarm].startswith("mqtt")
    assert "recovered" in kinds[alarm:]
    modes = set(read_log(tmp_path / "log.sqlite")["readings"]["mode"])
    assert {"control", "off", "failsafe"} <= modes


def test_the_last_will_marks_a_killed_process_unavailable(broker):
    ha = HomeAssistant(broker.port)
    script = (
        "import sys, time\n"
        "from hvaclab.hardware.mqtt import ClimateBridge\n"
        f"ClimateBridge('127.0.0.1', {broker.port}, object_id='doomed').connect()\n"
        "print('ready', flush=True)\n"
        "time.sleep(60)\n"
    )
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True,
                             env={**os.environ, "PYTHONPATH": str(SRC)})  # fmt: skip
    try:
        assert child.stdout.readline().strip() == "ready"
        wait_for(lambda: ha.state["available"], 10, "online")
        child.send_signal(signal.SIGKILL)
        wait_for(lambda: not ha.state["available"], 10, "the broker's last will")
    finally:
        child.kill()
        child.wait(10)
        ha.close()


def test_run_refuses_a_bad_or_unreachable_broker(capsys):
    from hvaclab.cli import main

    for argv, needle in (
        (["--mqtt", "127.0.0.1:notaport"], "--mqtt"),
        (["--mqtt", "127.0.0.1:1883", "--mqtt-id", "a/b"], "MQTT id"),
    ):
        assert main(["run", "--controller", "on-off", "--modbus", "127.0.0.1:1", *argv]) == 2
        assert needle in capsys.readouterr().err


def test_the_emulators_own_thermostat_follows_home_assistant(broker):
    plant = Plant(weather=load_weather("tirana-2023-07", hours=6),
                  initial=PlantState(temp_in=25.5, temp_mass=25.5))  # fmt: skip
    bridge = ClimateBridge("127.0.0.1", broker.port, object_id="emulator").connect()
    emu = Emulator(plant, speedup=100.0, climate=bridge)
    ha = HomeAssistant(broker.port)
    try:
        with EmulatorThread(emu, port=free_port()):
            wait_for(lambda: ha.state.get("hvac_action") == "idle", 10, "the idle unit")
            assert ha.config["unique_id"] == "hvaclab_emulator" and ha.state["available"]
            ha.set_temperature(22.0)  # the thermostat's band 20.5..23.5: on above 23.5 °C
            wait_for(lambda: emu.readings()["command"] == 1.0
                     and ha.state.get("hvac_action") == "cooling", 10, "cooling")  # fmt: skip
            assert (emu.band.lower, emu.band.upper) == (20.5, 23.5)
            ha.set_hvac_mode("off")
            wait_for(lambda: emu.readings()["command"] == 0.0
                     and ha.state.get("hvac_action") == "off", 10, "off")  # fmt: skip
            assert not emu.remote  # no runtime: the thermostat, switched off
    finally:
        bridge.close()
        ha.close()
