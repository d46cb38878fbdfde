"""
The hardware commands of the ``hvaclab`` command line: ``emulate``, ``run``, ``analyze``.

:func:`register` adds them to the main app (``hvaclab.cli``). Each parses its options, checks
every input before any work (bad input: one ``error: ...`` line, exit status 2, nothing sent to
the unit), calls :mod:`hvaclab.hardware` and prints a short summary. Heavy imports happen
inside the commands, so that ``hvaclab --help`` stays fast.
"""

from __future__ import annotations

import signal
import sys
from pathlib import Path
from typing import Annotated

import typer

from hvaclab.errors import ConfigError

#: Exit statuses (the command line's contract, ``hvaclab.cli``).
EXIT_INTERRUPTED = 130


def _weather(weather: str, start: str | None, hours: float | None):
    from hvaclab.weather import load_weather

    return load_weather(weather, start=start, hours=hours)


def _need_pymodbus(command: str) -> None:
    """A missing extra is bad input: one ``error:`` line naming what to install."""
    import importlib.util

    if importlib.util.find_spec("pymodbus") is None:
        raise ConfigError(f"hvaclab {command} needs pymodbus: pip install 'hvaclab[hardware]'")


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
    print_map: Annotated[bool, typer.Option(help="Print the register map and exit.")] = False,
):
    """Serve the virtual plant as a Modbus TCP device (register map: docs/hardware.md).

    Runs until interrupted (Ctrl-C: exit status 130, SIGTERM: 0).
    """
    import asyncio

    _need_pymodbus("emulate")
    from hvaclab.hardware.emulator import Emulator
    from hvaclab.hardware.faults import load_faults
    from hvaclab.hardware.registers import load_map
    from hvaclab.plant.plant import Plant

    reg_map = load_map(register_map)
    if print_map:
        print(reg_map.describe())
        return
    if not 0 < modbus_port < 65536:
        raise ConfigError(f"--modbus-port {modbus_port} is outside 1..65535")
    injected = load_faults(faults) if faults is not None else None
    from hvaclab.plant.state import PlantState

    initial = PlantState(temp_in=temp_in, temp_mass=temp_in)
    plant = Plant(weather=_weather(weather, start, hours), dt=dt, initial=initial)
    emu = Emulator(plant, register_map=reg_map, speedup=speedup, faults=injected, hold=hold,
                   watchdog=watchdog, seed=seed)  # fmt: skip

    def ready() -> None:
        what = f"{plant.weather.name}, {plant.n_steps * plant.dt / 3600:g} h, x{speedup:g}"
        extra = ", faults on" if injected is not None and injected.any else ""
        extra += ", clock held until enable" if hold else ""
        print(f"serving {reg_map.name} on {host}:{modbus_port} ({what}{extra})", flush=True)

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
    except RuntimeError as exc:  # pymodbus: "Could not start listen, please check address."
        raise ConfigError(f"cannot listen on {host}:{modbus_port}: {exc}") from None
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    if stopped["signal"] == signal.SIGINT:
        raise typer.Exit(EXIT_INTERRUPTED)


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
):
    """Run a controller (or a schedule of them) on a unit over Modbus TCP.

    Deadlines follow the unit's clock register when the map has one (the emulator's does), else
    the wall clock. Faults put the unit in the map's fail-safe until they clear. SIGINT stops
    with exit status 130, SIGTERM with 0; both leave the unit in the fail-safe. With --chamber,
    the profile's outdoor temperature is written to the chamber's set-point as the run goes.
    """
    from hvaclab.comfort import comfort_definition, default_band
    from hvaclab.control import Controller
    from hvaclab.design import Design

    _need_pymodbus("run")
    from hvaclab.hardware.chamber import Chamber, load_chamber_map
    from hvaclab.hardware.link import ModbusLink, UnitError, parse_address
    from hvaclab.hardware.log import LogStore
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
    from hvaclab.sim import forecast_provider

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
    wx = _weather(weather, start, hours)
    provider = forecast_provider(forecast, wx)
    cmap = load_chamber_map(chamber_map) if chamber_map is not None else None
    chamber_where = parse_address(chamber) if chamber is not None else None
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
    runtime = Runtime(link, controllers, plan, provider, store,
                      duration=None if duration is None else duration * 3600.0,
                      speedup=speedup, origin=origin, chamber=chamber_unit)  # fmt: skip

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


def analyze(
    log: Annotated[Path, typer.Argument(help="The SQLite log of hvaclab run.")],
    out: Annotated[Path | None, typer.Option(help="Output folder.")] = None,
    comfort: Annotated[
        str | None, typer.Option(help="Comfort definition of the KPIs (default: study).")
    ] = None,
    base: Annotated[
        str,
        typer.Option(
            help="Base temperature of the cooling degree-hours [°C], or auto: the base at "
            "which the daily fits leave the least residual (variable-base degree-days)."
        ),
    ] = "18",
):
    """The benchmark's KPIs per controller period of a log, and a weather-normalised A/B
    comparison of daily energy (ASHRAE Guideline 14) when the log has enough days of each.

    Writes periods.csv, days.csv and analysis.json to --out (default results/analyze).
    """
    from hvaclab.comfort import comfort_definition, default_band
    from hvaclab.hardware.analysis import analyze_log, format_analysis
    from hvaclab.io import write_frame_csv, write_json

    band = comfort_definition(comfort) if comfort is not None else default_band()
    out_dir = out if out is not None else Path("results") / "analyze"
    if out_dir.exists() and not out_dir.is_dir():
        raise ConfigError(f"--out {out_dir} exists and is not a folder")
    if base == "auto":
        base_temp: float | str = base
    else:
        try:
            base_temp = float(base)
        except ValueError:
            raise ConfigError(f"--base {base!r}: a temperature in °C or auto") from None
        if not -50.0 < base_temp < 60.0:
            raise ConfigError(f"--base {base_temp:g} °C is outside (-50, 60)")
    result = analyze_log(log, band=band, base_temp=base_temp)
    out_dir.mkdir(parents=True, exist_ok=True)
    write_frame_csv(out_dir / "periods.csv", result.periods)
    write_frame_csv(out_dir / "days.csv", result.days)
    write_json(out_dir / "analysis.json", result.to_dict())
    print(format_analysis(result))
    print(f"wrote {out_dir}/periods.csv, days.csv, analysis.json")


def register(app: typer.Typer) -> None:
    """Add ``emulate``, ``run`` and ``analyze`` to the ``hvaclab`` app."""
    app.command()(emulate)
    app.command()(run)
    app.command()(analyze)
