"""
A Modbus TCP server, as the Modbus specifications describe it, for the emulator.

Written from *MODBUS Application Protocol Specification V1.1b3* (modbus.org, 2012; function
codes, PDU layouts and exception codes, section 6 and 7) and *MODBUS Messaging on TCP/IP
Implementation Guide V1.0b* (2006; the MBAP header, section 3.1.3, and the unit identifier,
section 4.4.1.2). It implements the four function codes a register device needs:

====  ===========================  ===========================================================
code  function                     request data (after the code)
====  ===========================  ===========================================================
3     Read Holding Registers       address (2 bytes), quantity 1..125 (2)
4     Read Input Registers         address (2), quantity 1..125 (2)
6     Write Single Register        address (2), value (2)
16    Write Multiple Registers     address (2), quantity 1..123 (2), byte count 2N (1), values
====  ===========================  ===========================================================

Every other function code, coils and discrete inputs (1, 2, 5, 15) included, is answered with
exception 1 (illegal function) before anything is read or written. A quantity or byte count
outside the specification's limits, or a request of the wrong length, is exception 3 (illegal
data value); an address the device does not have, exception 2 (illegal data address). The
device decides on the values (:class:`ModbusError`); a fault of its own is exception 4
(server device failure), logged. A request for a unit identifier the server
does not serve is answered with exception 11 (gateway target device failed to respond), as a
gateway answers for a device that is not there. A frame whose protocol identifier is not 0 is
not Modbus and is dropped (the implementation guide); a length field outside 2..254 (one unit
byte and a PDU of 1..253 bytes) closes the connection, since the stream can no longer be framed.
"""

from __future__ import annotations

import asyncio
import logging
import struct
from collections.abc import Callable, Iterable
from typing import Protocol

log = logging.getLogger("hvaclab.hardware.modbus_server")

#: Exception codes of the Application Protocol (section 7).
ILLEGAL_FUNCTION = 1
ILLEGAL_ADDRESS = 2
ILLEGAL_VALUE = 3
DEVICE_FAILURE = 4
GATEWAY_NO_RESPONSE = 11
#: Function codes served.
READ_HOLDING, READ_INPUT, WRITE_SINGLE, WRITE_MULTIPLE = 3, 4, 6, 16
FUNCTIONS = (READ_HOLDING, READ_INPUT, WRITE_SINGLE, WRITE_MULTIPLE)
#: Largest quantities per request (section 6.3, 6.4, 6.12).
MAX_READ = 125
MAX_WRITE = 123
#: MBAP length field bounds: the unit identifier and a PDU of 1..253 bytes.
_LENGTH = (2, 254)


class ModbusError(Exception):
    """A request the device refuses, with its Modbus exception code."""

    def __init__(self, code: int, message: str = ""):
        super().__init__(message or f"Modbus exception {code}")
        self.code = code


class RegisterDevice(Protocol):
    """What the server asks of the device behind it (each may raise :class:`ModbusError`)."""

    def read_registers(self, table: str, address: int, count: int) -> list[int]:
        """``count`` words from ``address`` of ``"holding"`` or ``"input"``."""
        ...

    def write_registers(self, address: int, words: list[int]) -> None:
        """Store ``words`` from ``address`` in the holding registers (all or none)."""
        ...


def answer(device: RegisterDevice, pdu: bytes) -> bytes:
    """
    The response PDU to a request PDU (function code and data).

    Parameters
    ----------
    device : RegisterDevice
        Reads and writes the registers.
    pdu : bytes
        The request: function code, then its data.

    Returns
    -------
    bytes
        The response, or an exception response (code + 0x80, exception code).
    """
    code = pdu[0]
    try:
        if code not in FUNCTIONS:
            raise ModbusError(ILLEGAL_FUNCTION)
        return bytes([code]) + _serve(device, code, pdu[1:])
    except ModbusError as exc:
        return bytes([(code | 0x80) & 0xFF, exc.code])
    except Exception:  # a fault of the device's own: the specification's "device failure"
        log.exception("Modbus request %s failed", pdu[:8].hex())
        return bytes([(code | 0x80) & 0xFF, DEVICE_FAILURE])


def _serve(device: RegisterDevice, code: int, data: bytes) -> bytes:
    if code in (READ_HOLDING, READ_INPUT):
        if len(data) != 4:
            raise ModbusError(ILLEGAL_VALUE)
        address, count = struct.unpack(">HH", data)
        if not 1 <= count <= MAX_READ:
            raise ModbusError(ILLEGAL_VALUE)
        if address + count > 0x10000:
            raise ModbusError(ILLEGAL_ADDRESS)
        table = "holding" if code == READ_HOLDING else "input"
        words = device.read_registers(table, address, count)
        return bytes([2 * count]) + struct.pack(f">{count}H", *words)
    if code == WRITE_SINGLE:
        if len(data) != 4:
            raise ModbusError(ILLEGAL_VALUE)
        address, value = struct.unpack(">HH", data)
        device.write_registers(address, [value])
        return data  # the response echoes the request
    # WRITE_MULTIPLE
    if len(data) < 5:
        raise ModbusError(ILLEGAL_VALUE)
    address, count, size = struct.unpack(">HHB", data[:5])
    if not 1 <= count <= MAX_WRITE or size != 2 * count or len(data) != 5 + size:
        raise ModbusError(ILLEGAL_VALUE)
    if address + count > 0x10000:
        raise ModbusError(ILLEGAL_ADDRESS)
    device.write_registers(address, list(struct.unpack(f">{count}H", data[5:])))
    return data[:4]


class ModbusTcpServer:
    """
    Serves a :class:`RegisterDevice` over Modbus TCP (asyncio).

    Parameters
    ----------
    device : RegisterDevice
    unit_ids : iterable of int
        The unit identifiers answered (0..255).
    admit : callable, optional
        ``admit()`` before each request is answered; False leaves it unanswered (a lost
        request: the client times out).
    """

    def __init__(
        self,
        device: RegisterDevice,
        unit_ids: Iterable[int],
        admit: Callable[[], bool] | None = None,
    ):
        self.device = device
        self.unit_ids = frozenset(unit_ids)
        self.admit = admit
        self._server: asyncio.AbstractServer | None = None
        self._writers: set[asyncio.StreamWriter] = set()

    async def start(self, host: str, port: int) -> None:
        """Listen on ``host:port`` (an OSError if it cannot)."""
        self._server = await asyncio.start_server(self._connection, host, port)

    async def close(self) -> None:
        """Stop listening and drop every open connection."""
        server, self._server = self._server, None
        if server is not None:
            server.close()
        for writer in list(self._writers):
            writer.close()
        if server is not None:
            await server.wait_closed()

    async def _connection(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter):
        self._writers.add(writer)
        try:
            while True:
                header = await reader.readexactly(7)
                transaction, protocol, length, unit = struct.unpack(">HHHB", header)
                if not _LENGTH[0] <= length <= _LENGTH[1]:
                    break  # the stream cannot be framed any more
                pdu = await reader.readexactly(length - 1)
                if protocol != 0:
                    continue
                if self.admit is not None and not self.admit():
                    continue
                if unit in self.unit_ids:
                    response = answer(self.device, pdu)
                else:
                    response = bytes([(pdu[0] | 0x80) & 0xFF, GATEWAY_NO_RESPONSE])
                mbap = struct.pack(">HHHB", transaction, 0, len(response) + 1, unit)
                writer.write(mbap + response)
                await writer.drain()
        except (asyncio.IncompleteReadError, ConnectionError):
            pass
        finally:
            self._writers.discard(writer)
            writer.close()
