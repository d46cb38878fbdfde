"""
The Modbus TCP link to a unit: reads the map's inputs, writes its holding registers.

Every failure (refused or lost connection, a timeout, an exception response) is a
:class:`UnitError`; :meth:`ModbusLink.probe` checks, before anything is written, that the unit
answers and has every register of the map (a missing one is a
:class:`~hvaclab.errors.ConfigError`: bad input, exit status 2).
"""

from __future__ import annotations

import logging
import math
from typing import Any

from hvaclab.errors import ConfigError, HvaclabError
from hvaclab.hardware.registers import Register, RegisterMap

#: Modbus exception codes that mean "no such register" or "not allowed there".
_ADDRESS_CODES = {1: "illegal function", 2: "illegal data address"}


class UnitError(HvaclabError, ConnectionError):
    """The unit could not be reached or did not answer a request properly."""


def parse_address(text: str, default_port: int = 502, option: str = "--modbus") -> tuple[str, int]:
    """``"HOST:PORT"`` (or ``"HOST"``: the default port) as ``(host, port)``.

    A :class:`ConfigError` naming ``option`` if it is not one.
    """
    host, sep, port_text = text.rpartition(":")
    if not sep:
        host, port_text = text, str(default_port)
    try:
        port = int(port_text)
    except ValueError:
        raise ConfigError(f"{option} {text!r}: the port {port_text!r} is not a number") from None
    if not host or not 0 < port < 65536:
        raise ConfigError(f"{option} {text!r} is not HOST:PORT with a port 1..65535")
    return host, port


class ModbusLink:
    """
    A synchronous Modbus TCP client bound to a register map.

    Parameters
    ----------
    host, port : str, int
        The unit.
    register_map : RegisterMap
    """

    def __init__(self, host: str, port: int, register_map: RegisterMap):
        from pymodbus.client import ModbusTcpClient

        logging.getLogger("pymodbus").setLevel(logging.CRITICAL)
        self.host, self.port, self.map = host, port, register_map
        self._client = ModbusTcpClient(
            host,
            port=port,
            timeout=register_map.timeout,
            retries=0,
            reconnect_delay=0.0,
            reconnect_delay_max=0.0,
        )
        self.requests = 0

    @property
    def where(self) -> str:
        """``host:port``."""
        return f"{self.host}:{self.port}"

    def _call(self, what: str, function, *args: Any, **kwargs: Any):
        from pymodbus.exceptions import ModbusException

        self.requests += 1
        try:
            if not self._client.connected and not self._client.connect():
                raise UnitError(f"{self.where}: connection refused or unreachable")
            response = function(*args, device_id=self.map.device_id, **kwargs)
        except ModbusException as exc:
            self._client.close()
            raise UnitError(f"{self.where}: {what}: {' '.join(str(exc).split())}") from None
        except OSError as exc:
            self._client.close()
            raise UnitError(f"{self.where}: {what}: {exc}") from None
        if response.isError():
            code = getattr(response, "exception_code", None)
            raise UnitError(f"{self.where}: {what}: Modbus exception {code}")
        return response

    def read(self) -> dict[str, float]:
        """Every input of the map, decoded (one request per contiguous span)."""
        out: dict[str, float] = {}
        for start, regs in self.map.spans():
            count = regs[-1].address + regs[-1].width - start
            response = self._call(
                f"read {count} input registers at {start}",
                self._client.read_input_registers,
                start,
                count=count,
            )
            words = list(response.registers)
            if len(words) != count:
                raise UnitError(
                    f"{self.where}: read {count} registers at {start}: got {len(words)}"
                )
            for reg in regs:
                offset = reg.address - start
                out[reg.name] = reg.decode(words[offset : offset + reg.width])
        return out

    def write(self, values: dict[str, float]) -> None:
        """
        Write holding registers by name (contiguous ones in one request, in address order).

        Raises
        ------
        ConfigError
            A value that does not fit its register (before anything is sent).
        UnitError
            The unit did not take it.
        """
        regs = sorted((self.map.holding[n] for n in values), key=lambda r: r.address)
        encoded = {r.name: r.encode(values[r.name]) for r in regs}
        groups: list[list[Register]] = []
        for reg in regs:
            if groups and groups[-1][-1].address + groups[-1][-1].width == reg.address:
                groups[-1].append(reg)
            else:
                groups.append([reg])
        for group in groups:
            words = [w for r in group for w in encoded[r.name]]
            names = ", ".join(r.name for r in group)
            self._call(f"write {names}", self._client.write_registers, group[0].address, words)

    def probe(self) -> dict[str, float]:
        """
        Read every register of the map once (nothing is written).

        Returns
        -------
        dict
            The inputs' values.

        Raises
        ------
        UnitError
            The unit cannot be reached.
        ConfigError
            The unit refuses a register of the map (the message names it and its address).
        """
        values: dict[str, float] = {}
        for reg in sorted(self.map.input.values(), key=lambda r: r.address):
            values.update(self._probe_one(reg, self._client.read_input_registers, "input"))
        for reg in sorted(self.map.holding.values(), key=lambda r: r.address):
            self._probe_one(reg, self._client.read_holding_registers, "holding")
        return values

    def _probe_one(self, reg: Register, function, table: str) -> dict[str, float]:
        try:
            response = self._call(
                f"read {table} {reg.name}", function, reg.address, count=reg.width
            )
        except UnitError as exc:
            text = str(exc)
            for code, meaning in _ADDRESS_CODES.items():
                if text.endswith(f"Modbus exception {code}"):
                    raise ConfigError(
                        f"register map {self.map.source}: {table}.{reg.name} at address "
                        f"{reg.address} ({reg.width} register(s)): the unit at {self.where} "
                        f"refuses it ({meaning})"
                    ) from None
            raise
        return {reg.name: reg.decode(list(response.registers))}

    def close(self) -> None:
        """Close the connection."""
        self._client.close()


def finite(value: float | None) -> bool:
    """True for a finite float."""
    return value is not None and math.isfinite(value)
