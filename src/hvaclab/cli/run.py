"""``hvaclab run``: a controller, a schedule of them or an excitation on a unit over Modbus TCP."""

from __future__ import annotations

import signal
import sys
from pathlib import Path
from typing import Annotated

import typer

from hvaclab.cli.common import EXIT_INTERRUPTED, need_mqtt, need_pymodbus
from hvaclab.errors import ConfigError


def run(
    modbus: Annotated[str, typer.Option(help="The unit: HOST:PORT.")],
    controller: Annotated[
        str | None, typer.Option(help="Controller id (hvaclab simulate --list).")
    ] = None,
    schedule: Annotated[
        Path | None, typer.Option(help="Schedule file alternating controllers (docs/hardware.md).")
    ] = None,
    register_map: Annotated[
        Path | None,
        typer.Option("--map", help="The unit's register map (default: the emulator's)."),
    ] = None,
    log: Annotated[Path, typer.Option(help="SQLite log (appended to).")] = Path(
        "results/run/log.sqlite"
    ),
    duration: Annotated[
        float | None, typer.Option(help="Stop after this many hours of the unit's clock.")
    ] = None,
    weather: Annotated[
        str, typer.Option(help="Forecast source: bundled profile name, or .epw/.csv file.")
    ] = "tirana-2023-07",
    start: Annotated[str | None, typer.Option(help="First day MM-DD of the profile.")] = None,
    hours: Annotated[float | None, typer.Option(help="Length of the profile [h].")] = None,
    forecast: Annotated[
        str, typer.Option(help="Forecast kind: perfect, persistence, noisy:RMSE.")
    ] = "perfect",
    model: Annotated[
        Path | None,
        typer.Option(
            help="model.json for a model-based controller (default: designed on the "
            "simulated plant)."
        ),
    ] = None,
    comfort: Annotated[
        str | None, typer.Option(help="Comfort definition for the controllers (default: study).")
    ] = None,
    speedup: Annotated[
        float, typer.Option(help="Only for a map without a clock register: unit s per wall s.")
    ] = 1.0,
    excitation: Annotated[
        str | None,
        typer.Option(
            help="Instead of a controller: an identification experiment, step, prbs or "
            "multilevel, one level per 600 s (needs --duration; hvaclab identify --data LOG)."
        ),
    ] = None,
    seed: Annotated[int, typer.Option(help="Seed of the --excitation signal.")] = 0,
    chamber: Annotated[
        str | None,
        typer.Option(help="A climatic chamber HOST:PORT whose set-point follows the profile."),
    ] = None,
    chamber_map: Annotated[
        Path | None, typer.Option(help="The chamber's register map (docs/examples/chamber.toml).")
    ] = None,
    mqtt: Annotated[
        str | None,
        typer.Option(
            help="An MQTT broker HOST:PORT: the unit as a Home Assistant climate entity "
            "(discovery, mode and set-point commands; a lost broker is a fail-safe)."
        ),
    ] = None,
    mqtt_id: Annotated[
        str, typer.Option(help="The entity's id in the MQTT topics (with --mqtt).")
    ] = "hvaclab",
):
    """Run a controller (or a schedule of them) on a unit over Modbus TCP.

    Deadlines follow the unit's clock register when the map has one (the emulator's does), else
    the wall clock. Faults put the unit in the map's fail-safe until they clear. SIGINT stops
    with exit status 130, SIGTERM with 0; both leave the unit in the fail-safe. With --chamber,
    the profile's outdoor temperature is written to the chamber's set-point as the run goes.
    With --mqtt, Home Assistant sees and commands the unit (docs/hardware.md).
    """
    from hvaclab.comfort import comfort_definition, default_band
    from hvaclab.control import Controller
    from hvaclab.design import Design

    need_pymodbus("run")
    from hvaclab.hardware.chamber import Chamber, load_chamber_map
    from hvaclab.hardware.link import ModbusLink, UnitError, parse_address
    from hvaclab.hardware.log import LogStore
    from hvaclab.hardware.mqtt import ClimateBridge, check_object_id
    from hvaclab.hardware.registers import load_map
    from hvaclab.hardware.runtime import (
        Excitation,
        Runtime,
        Schedule,
        build_controllers,
        load_schedule,
        unit_speedup_hint,
    )
    from hvaclab.ident.excitation import SIGNALS
    from hvaclab.plant.plant import Plant
    from hvaclab.sim import ForecastSpec
    from hvaclab.weather import load_weather

    # Every input is checked before the unit is contacted, and the unit is probed (read only)
    # before anything is written to it.
    if sum(x is not None for x in (controller, schedule, excitation)) != 1:
        raise ConfigError("give exactly one of --controller, --schedule and --excitation")
    if controller is not None:
        plan = Schedule.single(controller)
    elif schedule is not None:
        plan = load_schedule(schedule)
    elif excitation not in SIGNALS:
        raise ConfigError(f"--excitation {excitation!r}: expected one of {', '.join(SIGNALS)}")
    elif duration is None:
        raise ConfigError("--excitation needs --duration (the length of the signal)")
    else:
        plan = Excitation.schedule(excitation)
    host, port = parse_address(modbus)
    reg_map = load_map(register_map)
    unit_speedup_hint(reg_map, speedup)
    if duration is not None and not 0.0 < duration < float("inf"):
        raise ConfigError(f"--duration {duration:g} h must be positive")
    if (chamber is None) != (chamber_map is None):
        raise ConfigError("--chamber and --chamber-map go together")
    band = comfort_definition(comfort) if comfort is not None else default_band()
    wx = load_weather(weather, start=start, hours=hours)
    provider = ForecastSpec.parse(forecast).provider(wx)
    cmap = load_chamber_map(chamber_map) if chamber_map is not None else None
    chamber_where = parse_address(chamber) if chamber is not None else None
    broker = parse_address(mqtt, 1883, "--mqtt") if mqtt is not None else None
    if broker is not None:
        need_mqtt()
        check_object_id(mqtt_id)
    chamber_unit = None
    if cmap is not None and chamber_where is not None:
        chamber_unit = Chamber(ModbusLink(*chamber_where, cmap.registers), cmap, wx)
        chamber_unit.check()  # the whole profile fits the set-point register
    link = ModbusLink(host, port, reg_map)
    try:
        link.probe()
        if chamber_unit is not None:
            try:
                chamber_unit.link.probe()
            except UnitError as exc:
                raise ConfigError(f"chamber unreachable: {exc}") from None
    except UnitError as exc:
        link.close()
        raise ConfigError(f"unit unreachable: {exc}") from None
    except ConfigError:
        link.close()
        if chamber_unit is not None:
            chamber_unit.link.close()
        raise
    climate = None
    if broker is not None:
        try:
            climate = ClimateBridge(*broker, object_id=mqtt_id, name=reg_map.name).connect()
        except UnitError as exc:
            link.close()
            raise ConfigError(f"MQTT broker unreachable: {exc}") from None
    plant = Plant(weather=wx)
    controllers: dict[str, Controller]
    designs: dict[str, Design]
    if excitation is not None and duration is not None:
        experiment = Excitation(excitation, duration * 3600.0, seed=seed,
                                command_min=plant.heat_pump.command_min)  # fmt: skip
        controllers, designs = {experiment.id: experiment}, {}
    else:
        controllers, designs = build_controllers(plan.controllers, plant, band, model)
    store = LogStore(log)
    store.start_session(
        {"unit": f"{host}:{port}", "map": reg_map.source, "schedule": plan.blocks,
         "forecast": forecast, "designs": {n: d.source for n, d in designs.items()},
         "weather": {"name": weather, "start": start, "hours": hours},
         "excitation": None if excitation is None else {"signal": excitation, "seed": seed},
         "chamber": None if chamber is None else {"unit": chamber, "map": cmap.registers.source
                                                  if cmap else None}}
    )  # fmt: skip
    # Without a clock register the log's time axis starts at its first session (a restart
    # goes on along it).
    origin = store.first_started

    def rebuild(new_band):
        """The schedule's controllers on Home Assistant's band (their designs are cached)."""
        return build_controllers(plan.controllers, plant, new_band, model)[0]

    runtime = Runtime(link, controllers, plan, provider, store,
                      duration=None if duration is None else duration * 3600.0,
                      speedup=speedup, origin=origin, chamber=chamber_unit, climate=climate,
                      band=band, rebuild=None if excitation is not None else rebuild)  # fmt: skip

    def on_signal(signum, _frame) -> None:
        runtime.request_stop("SIGINT" if signum == signal.SIGINT else "SIGTERM")

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    print(
        f"running {', '.join(plan.controllers)} on {reg_map.name} at {host}:{port}, "
        f"logging to {log}",
        flush=True,
    )
    try:
        reason = runtime.run()
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    print(
        f"stopped ({reason}): {runtime.calls} controller calls, {len(runtime.alarms)} alarms, "
        f"{runtime.missed} missed instants; the unit is in its fail-safe ({reg_map.failsafe})",
        file=sys.stderr if reason == "SIGINT" else sys.stdout,
    )
    if reason == "SIGINT":
        raise typer.Exit(EXIT_INTERRUPTED)
