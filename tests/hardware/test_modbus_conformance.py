"""The emulator's Modbus TCP server against the Modbus specifications, with clients that are not
the one it is built on (it is built on none: hvaclab.hardware.modbus_server): a raw-socket MBAP
client written here from *MODBUS Application Protocol Specification V1.1b3* and *MODBUS
Messaging on TCP/IP Implementation Guide V1.0b*, pyModbusTCP and umodbus. One test per function
code; unsupported codes, coils included, are exception 1 with no effect on anything."""

from __future__ import annotations

import socket
import struct

import pytest

from hvaclab.hardware.emulator import Emulator, EmulatorThread
from hvaclab.hardware.registers import load_map
from hvaclab.plant.plant import Plant
from hvaclab.plant.state import PlantState
from hvaclab.weather import load_weather

MAP = load_map()
HOLD, INPUT = MAP.holding, MAP.input
N_INPUT = max(r.address + r.width for r in INPUT.values())
N_HOLD = max(r.address + r.width for r in HOLD.values())


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class RawClient:
    """Modbus TCP from the specification: MBAP header (transaction, protocol 0, length, unit)
    and a PDU; one request at a time."""

    def __init__(self, port: int):
        self.sock = socket.create_connection(("127.0.0.1", port), timeout=5.0)
        self.transaction = 0

    def send(self, pdu: bytes, unit: int = 1, protocol: int = 0) -> bytes | None:
        self.transaction = (self.transaction + 1) % 65536
        header = struct.pack(">HHHB", self.transaction, protocol, len(pdu) + 1, unit)
        self.sock.sendall(header + pdu)
        try:
            head = self._exactly(7)
        except TimeoutError:
            return None
        transaction, proto, length, unit_back = struct.unpack(">HHHB", head)
        assert (transaction, proto, unit_back) == (self.transaction, 0, unit)
        return self._exactly(length - 1)

    def _exactly(self, n: int) -> bytes:
        data = b""
        while len(data) < n:
            chunk = self.sock.recv(n - len(data))
            if not chunk:
                raise ConnectionError("closed")
            data += chunk
        return data

    def close(self) -> None:
        self.sock.close()


def exception_of(response: bytes, code: int) -> int | None:
    """The exception code of an exception response to function ``code`` (None: not one)."""
    if response[0] == code | 0x80:
        assert len(response) == 2
        return response[1]
    return None


@pytest.fixture
def served():
    weather = load_weather("tirana-2023-07", hours=2)
    emu = Emulator(Plant(weather=weather), hold=True, watchdog=0)
    port = free_port()
    with EmulatorThread(emu, port=port):
        client = RawClient(port)
        yield emu, client, port
        client.close()


def state(emu: Emulator) -> tuple:
    snap = emu.snapshot()
    return snap["holding"], emu.writes, emu.holding_words()


# --- the four function codes served -----------------------------------------------------------


def test_function_3_reads_the_holding_registers(served):
    emu, client, _ = served
    assert emu.write(0, [1, 4321, 7])
    response = client.send(struct.pack(">BHH", 3, 0, N_HOLD))
    assert response[:2] == bytes([3, 2 * N_HOLD])
    assert list(struct.unpack(f">{N_HOLD}H", response[2:])) == [1, 4321, 7, 0]  # mode: cool
    # One register past the map: illegal data address; 0 and 126 registers: illegal value.
    assert exception_of(client.send(struct.pack(">BHH", 3, 0, N_HOLD + 1)), 3) == 2
    assert exception_of(client.send(struct.pack(">BHH", 3, 0, 0)), 3) == 3
    assert exception_of(client.send(struct.pack(">BHH", 3, 0, 126)), 3) == 3
    assert exception_of(client.send(struct.pack(">BH", 3, 0)), 3) == 3  # truncated


def test_function_4_reads_the_input_registers_from_one_instant(served):
    emu, client, _ = served
    response = client.send(struct.pack(">BHH", 4, 0, N_INPUT))
    assert response[:2] == bytes([4, 2 * N_INPUT])
    words = list(struct.unpack(f">{N_INPUT}H", response[2:]))
    assert words == [emu.input_words()[a] for a in range(N_INPUT)]
    temp = INPUT["temp_in"]
    assert temp.decode([words[temp.address]]) == pytest.approx(26.0, abs=0.01)
    assert exception_of(client.send(struct.pack(">BHH", 4, N_INPUT, 1)), 4) == 2
    assert exception_of(client.send(struct.pack(">BHH", 4, 65535, 2)), 4) == 2


def test_function_6_writes_one_register_and_echoes_the_request(served):
    emu, client, _ = served
    pdu = struct.pack(">BHH", 6, HOLD["speed_command"].address, 5000)
    assert client.send(pdu) == pdu
    assert emu.snapshot()["holding"]["speed_command"] == pytest.approx(0.5)
    before = state(emu)
    # Out of its range (2.0 > 1): illegal data value, nothing stored, alarm bit 8.
    bad = struct.pack(">BHH", 6, HOLD["speed_command"].address, 20000)
    assert exception_of(client.send(bad), 6) == 3
    assert state(emu) == before and emu.alarm_word() & 8
    assert exception_of(client.send(struct.pack(">BHH", 6, 40, 1)), 6) == 2


def test_function_16_writes_registers_all_or_nothing(served):
    emu, client, _ = served
    pdu = struct.pack(">BHHB3H", 16, 0, 3, 6, 1, 9000, 3)
    assert client.send(pdu) == pdu[:5]
    assert emu.snapshot()["holding"] == pytest.approx(
        {"enable": 1.0, "speed_command": 0.9, "heartbeat": 3.0, "mode": 0.0}
    )
    before = state(emu)
    # enable = 2 is out of range: neither the enable nor the good command is stored.
    assert exception_of(client.send(struct.pack(">BHHB2H", 16, 0, 2, 4, 2, 100)), 16) == 3
    # A byte count that is not twice the quantity, a quantity of 0: illegal data value.
    assert exception_of(client.send(struct.pack(">BHHB2H", 16, 0, 2, 3, 0, 0)), 16) == 3
    assert exception_of(client.send(struct.pack(">BHHB", 16, 0, 0, 0)), 16) == 3
    assert exception_of(client.send(struct.pack(">BHHBH", 16, N_HOLD, 1, 2, 0)), 16) == 2
    assert state(emu) == before


# --- everything else: illegal function, no side effect ---------------------------------------

UNSUPPORTED = {
    1: struct.pack(">HH", 0, 8),  # read coils
    2: struct.pack(">HH", 0, 8),  # read discrete inputs
    5: struct.pack(">HH", 0, 0xFF00),  # write single coil: enable's address, ON
    7: b"",  # read exception status (serial line)
    8: struct.pack(">HH", 4, 0),  # diagnostics: force listen-only mode
    11: b"",  # get comm event counter
    12: b"",  # get comm event log
    15: struct.pack(">HHBB", 0, 8, 1, 0xFF),  # write multiple coils
    17: b"",  # report server id
    20: bytes([7, 6, 0, 1, 0, 0, 0, 1]),  # read file record
    21: bytes([9, 6, 0, 1, 0, 0, 0, 1, 0, 1]),  # write file record
    22: struct.pack(">HHH", 0, 0, 1),  # mask write register: would set enable
    23: struct.pack(">HHHHBH", 0, 3, 0, 1, 2, 1),  # read/write multiple: would set enable
    24: struct.pack(">H", 0),  # read FIFO queue
    43: bytes([14, 1, 0]),  # read device identification
    0x41: b"",  # user-defined
    0x7F: b"",  # the last function code
    0x83: struct.pack(">HH", 0, 1),  # an exception code sent as a request
}


@pytest.mark.parametrize("code", sorted(UNSUPPORTED))
def test_an_unsupported_function_is_illegal_function_and_touches_nothing(served, code):
    emu, client, _ = served
    assert emu.write(0, [0, 1234, 5])  # enable = 0: a coil write must not flip it
    before = state(emu)
    response = client.send(bytes([code]) + UNSUPPORTED[code])
    assert exception_of(response, code & 0x7F) == 1
    assert state(emu) == before
    assert not emu.remote
    # The connection goes on.
    assert client.send(struct.pack(">BHH", 3, 0, 1))[:2] == bytes([3, 2])


# --- unit identifiers and framing -------------------------------------------------------------


def test_unit_ids_0_and_the_maps_id_answer_and_others_are_refused(served):
    _, client, _ = served
    for unit in (0, 1):
        assert client.send(struct.pack(">BHH", 4, 0, 2), unit=unit)[:2] == bytes([4, 4])
    for unit in (2, 247, 255):
        assert exception_of(client.send(struct.pack(">BHH", 4, 0, 2), unit=unit), 4) == 11


def test_the_unit_ids_are_configurable():
    emu = Emulator(
        Plant(weather=load_weather("tirana-2023-07", hours=1)), hold=True, unit_ids=[7, 255]
    )
    port = free_port()
    with EmulatorThread(emu, port=port):
        client = RawClient(port)
        try:
            assert client.send(struct.pack(">BHH", 3, 0, 1), unit=7)[0] == 3
            assert client.send(struct.pack(">BHH", 3, 0, 1), unit=255)[0] == 3
            assert exception_of(client.send(struct.pack(">BHH", 3, 0, 1), unit=1), 3) == 11
        finally:
            client.close()
    with pytest.raises(ValueError, match="unit ids"):
        Emulator(Plant(weather=load_weather("tirana-2023-07", hours=1)), unit_ids=[256])


def test_a_frame_of_another_protocol_is_dropped_and_the_connection_goes_on(served):
    _, client, _ = served
    client.sock.settimeout(0.5)
    assert client.send(struct.pack(">BHH", 3, 0, 1), protocol=1) is None
    client.sock.settimeout(5.0)
    assert client.send(struct.pack(">BHH", 3, 0, 1))[:2] == bytes([3, 2])


# --- enable = 0 hands the unit back at once ----------------------------------------------------


class TimedThermostat:
    """A thermostat whose decision changes at 610 s, between two of its 60 s instants."""

    id, sample_time, horizon = "timed", 60.0, 1

    def __init__(self):
        self.calls: list[float] = []

    def reset(self, *, seed=None):
        self.calls.clear()

    def step(self, observation, forecast):
        self.calls.append(float(observation["time"]))
        return 0.3 if observation["time"] >= 610.0 else 1.0

    def info(self):
        return {}


@pytest.mark.parametrize("handback", ["enable", "watchdog"])
def test_the_unit_is_handed_back_to_its_thermostat_at_once(handback):
    plant = Plant(weather=load_weather("tirana-2023-07", hours=1),
                  initial=PlantState(temp_in=28.0, temp_mass=28.0))  # fmt: skip
    emu = Emulator(plant, hold=True, watchdog=0 if handback == "enable" else 600.0)
    emu.thermostat = TimedThermostat()
    speed = HOLD["speed_command"]
    assert emu.write(0, [1, *speed.encode(0.8)])
    emu.run_until(600.0)
    assert emu.readings()["command"] == pytest.approx(0.8)
    if handback == "enable":
        emu.run_until(615.0)  # the plant stands at 610 s, mid-way to the thermostat's 660 s
        assert emu.write(0, [0])
    else:
        emu.run_until(605.0)  # 600 s after the last write: the watchdog expires at 610 s
    emu.run_until(620.0)
    # The step from 610 s runs on the thermostat's decision of 610 s, not on the remote
    # command nor on its decision of 600 s (1.0).
    assert 610.0 in emu.thermostat.calls
    assert emu.readings()["command"] == pytest.approx(0.3)
    assert not emu.remote


# --- clients no one here wrote -----------------------------------------------------------------


def test_pymodbustcp_speaks_every_function_code(served):
    client_mod = pytest.importorskip("pyModbusTCP.client")
    emu, _, port = served
    for unit in (0, 1):
        c = client_mod.ModbusClient(host="127.0.0.1", port=port, unit_id=unit, timeout=5.0)
        try:
            assert c.write_multiple_registers(0, [1, 2500, 9])
            assert c.read_holding_registers(0, 3) == [1, 2500, 9]
            assert c.write_single_register(1, 6000)
            assert emu.snapshot()["holding"]["speed_command"] == pytest.approx(0.6)
            words = c.read_input_registers(0, N_INPUT)
            assert words == [emu.input_words()[a] for a in range(N_INPUT)]
            before = state(emu)
            assert c.read_coils(0, 1) is None and c.last_except == 1
            assert c.read_discrete_inputs(0, 1) is None and c.last_except == 1
            assert not c.write_single_coil(0, False) and c.last_except == 1
            assert not c.write_multiple_coils(0, [False, True]) and c.last_except == 1
            assert c.write_read_multiple_registers(0, [0], 0, 1) is None
            assert c.last_except == 1
            assert state(emu) == before
            assert not c.write_single_register(1, 20000) and c.last_except == 3
        finally:
            c.close()


def test_umodbus_speaks_every_function_code(served):
    tcp = pytest.importorskip("umodbus.client.tcp")
    errors = pytest.importorskip("umodbus.exceptions")
    emu, _, port = served
    with socket.create_connection(("127.0.0.1", port), timeout=5.0) as sock:
        for unit in (0, 1):
            tcp.send_message(tcp.write_multiple_registers(unit, 0, [1, 3300, 4]), sock)
            assert tcp.send_message(tcp.read_holding_registers(unit, 0, 3), sock) == [1, 3300, 4]
            tcp.send_message(tcp.write_single_register(unit, 1, 7000), sock)
            assert emu.snapshot()["holding"]["speed_command"] == pytest.approx(0.7)
            words = tcp.send_message(tcp.read_input_registers(unit, 0, N_INPUT), sock)
            assert words == [emu.input_words()[a] for a in range(N_INPUT)]
            before = state(emu)
            for request in (
                tcp.read_coils(unit, 0, 1),
                tcp.read_discrete_inputs(unit, 0, 1),
                tcp.write_single_coil(unit, 0, 0),
                tcp.write_multiple_coils(unit, 0, [0, 1]),
            ):
                with pytest.raises(errors.IllegalFunctionError):
                    tcp.send_message(request, sock)
            assert state(emu) == before
            with pytest.raises(errors.IllegalDataAddressError):
                tcp.send_message(tcp.read_input_registers(unit, N_INPUT, 1), sock)
            with pytest.raises(errors.IllegalDataValueError):
                tcp.send_message(tcp.write_single_register(unit, 1, 20000), sock)
        with pytest.raises(errors.GatewayTargetDeviceFailedToRespondError):
            tcp.send_message(tcp.read_holding_registers(3, 0, 1), sock)


def test_a_fault_of_the_device_is_device_failure_not_a_dropped_connection():
    from hvaclab.hardware.modbus_server import answer

    class Broken:
        def read_registers(self, table, address, count):
            raise RuntimeError("sensor bus down")

        def write_registers(self, address, words):
            raise RuntimeError("actuator bus down")

    assert answer(Broken(), struct.pack(">BHH", 4, 0, 1)) == bytes([0x84, 4])
    assert answer(Broken(), struct.pack(">BHH", 6, 0, 1)) == bytes([0x86, 4])
