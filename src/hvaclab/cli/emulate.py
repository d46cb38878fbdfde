"""``hvaclab emulate``: the virtual plant as a Modbus TCP device (docs/hardware.md)."""

from __future__ import annotations

import signal
from pathlib import Path
from typing import Annotated

import typer

from hvaclab.cli.common import EXIT_INTERRUPTED, need_mqtt, split_list
from hvaclab.errors import ConfigError


def emulate(
    modbus_port: Annotated[int, typer.Option(help="TCP port to serve Modbus on.")] = 5020,
    host: Annotated[str, typer.Option(help="Address to listen on.")] = "127.0.0.1",
    speedup: Annotated[float, typer.Option(help="Simulated seconds per wall second.")] = 1.0,
    weather: Annotated[
        str, typer.Option(help="Bundled profile name, or an .epw or .csv file.")
    ] = "tirana-2023-07",
    start: Annotated[str | None, typer.Option(help="First day MM-DD of the period.")] = None,
    hours: Annotated[float | None, typer.Option(help="Length of the period [h].")] = None,
    dt: Annotated[float, typer.Option(help="Plant time step [s].")] = 10.0,
    temp_in: Annotated[
        float, typer.Option(help="Initial indoor air and mass temperature [°C].")
    ] = 26.0,
    faults: Annotated[
        Path | None, typer.Option(help="TOML file of faults to inject (docs/hardware.md).")
    ] = None,
    register_map: Annotated[
        Path | None, typer.Option("--map", help="Register map to serve (default: the emulator's).")
    ] = None,
    hold: Annotated[
        bool, typer.Option(help="Keep the clock at 0 until enable is first set to 1.")
    ] = False,
    watchdog: Annotated[
        float,
        typer.Option(
            help="Fall back to the own thermostat after this long without a "
            "write [s, simulated]; 0: never."
        ),
    ] = 300.0,
    seed: Annotated[int, typer.Option(help="Seed of the sensor noise.")] = 0,
    unit_ids: Annotated[
        str | None,
        typer.Option(
            help="Modbus unit ids answered, comma-separated (default: 0 and the map's device_id)."
        ),
    ] = None,
    mqtt: Annotated[
        str | None,
        typer.Option(
            help="An MQTT broker HOST:PORT: the unit's own thermostat as a Home Assistant "
            "climate entity (mode and comfort band)."
        ),
    ] = None,
    mqtt_id: Annotated[
        str, typer.Option(help="The entity's id in the MQTT topics (with --mqtt).")
    ] = "hvaclab-emulator",
    print_map: Annotated[
        bool, typer.Option(help="Print the register map as a TOML map file and exit.")
    ] = False,
):
    """Serve the virtual plant as a Modbus TCP device (register map: docs/hardware.md).

    Runs until interrupted (Ctrl-C: exit status 130, SIGTERM: 0).
    """
    import asyncio

    from hvaclab.hardware.emulator import Emulator
    from hvaclab.hardware.faults import load_faults
    from hvaclab.hardware.registers import load_map
    from hvaclab.plant.plant import Plant
    from hvaclab.weather import load_weather

    reg_map = load_map(register_map)
    if print_map:
        print(reg_map.to_toml(), end="")
        return
    if not 0 < modbus_port < 65536:
        raise ConfigError(f"--modbus-port {modbus_port} is outside 1..65535")
    ids = None if unit_ids is None else _unit_ids(unit_ids)
    injected = load_faults(faults) if faults is not None else None
    climate = None
    if mqtt is not None:
        need_mqtt()
        from hvaclab.hardware.link import UnitError, parse_address
        from hvaclab.hardware.mqtt import ClimateBridge, check_object_id

        broker = parse_address(mqtt, 1883, "--mqtt")
        check_object_id(mqtt_id)
    from hvaclab.plant.state import PlantState

    initial = PlantState(temp_in=temp_in, temp_mass=temp_in)
    plant = Plant(weather=load_weather(weather, start=start, hours=hours), dt=dt, initial=initial)
    if mqtt is not None:  # connected once every other input has been checked
        try:
            climate = ClimateBridge(*broker, object_id=mqtt_id, name=reg_map.name).connect()
        except UnitError as exc:
            raise ConfigError(f"MQTT broker unreachable: {exc}") from None
    emu = Emulator(plant, register_map=reg_map, speedup=speedup, faults=injected, hold=hold,
                   watchdog=watchdog, seed=seed, unit_ids=ids, climate=climate)  # fmt: skip

    def ready() -> None:
        what = f"{plant.weather.name}, {plant.n_steps * plant.dt / 3600:g} h, x{speedup:g}"
        extra = ", faults on" if injected is not None and injected.any else ""
        extra += ", clock held until enable" if hold else ""
        units = ", ".join(map(str, sorted(emu.unit_ids)))
        print(f"serving {reg_map.name} on {host}:{modbus_port}, unit ids {units} ({what}{extra})",
              flush=True)  # fmt: skip

    stopped = {"signal": None}

    def on_signal(signum, _frame) -> None:
        stopped["signal"] = signum
        emu.stop()

    async def main() -> None:
        task = asyncio.create_task(emu.serve(host, modbus_port, ready=ready))
        await task

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        asyncio.run(main())
    except OSError as exc:
        raise ConfigError(
            f"cannot listen on {host}:{modbus_port}: {exc.strerror or exc}"
        ) from None
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        if climate is not None:
            climate.close()
    if stopped["signal"] == signal.SIGINT:
        raise typer.Exit(EXIT_INTERRUPTED)


def _unit_ids(text: str) -> tuple[int, ...]:
    """``--unit-ids "0,1"`` as integers 0..255 (a ConfigError naming a bad one)."""
    ids = []
    for item in split_list(text, "--unit-ids"):
        if not item.isdigit() or not 0 <= int(item) <= 255:
            raise ConfigError(f"--unit-ids {text!r}: {item!r} is not a Modbus unit id 0..255")
        ids.append(int(item))
    return tuple(ids)
