"""``hvaclab simulate``: one run of the plant, open or closed loop, its summary and figure."""

from __future__ import annotations

import contextlib
import time
from pathlib import Path
from typing import Annotated

import typer

from hvaclab.cli.common import (
    RUN,
    log,
    make_console,
    model_design,
    open_output,
    out_path,
    repeated_year_warning,
    started,
)


def simulate(
    speed: Annotated[
        float | None,
        typer.Option(help="Constant compressor command in [0, 1] (0 = off, 0.23..1 running)."),
    ] = None,
    speed_profile: Annotated[
        Path | None,
        typer.Option(help="CSV with columns time [s], command [-] (held until the next row)."),
    ] = None,
    controller: Annotated[
        str | None, typer.Option(help="Closed loop with this controller id (see --list).")
    ] = None,
    forecast: Annotated[
        str, typer.Option(help="Forecast for the controller: perfect, persistence, noisy:RMSE.")
    ] = "perfect",
    seed: Annotated[int, typer.Option(help="Seed of the noisy forecast.")] = 0,
    hours: Annotated[
        float | None, typer.Option(help="Length of the period [h] (default 48).")
    ] = None,
    weather: Annotated[
        str, typer.Option(help="Bundled profile name, or an .epw or .csv file.")
    ] = "tirana-2023-07",
    start: Annotated[
        str | None, typer.Option(help="First day MM-DD (default: the start of the data).")
    ] = None,
    dt: Annotated[float, typer.Option(help="Plant time step [s].")] = 10.0,
    out: Annotated[Path | None, typer.Option(help="Output folder.")] = None,
    model: Annotated[
        Path | None,
        typer.Option(
            help="model.json for a model-based controller (default: design it on the "
            "simulated plant)."
        ),
    ] = None,
    comfort: Annotated[
        str | None,
        typer.Option(
            help="Comfort definition of the KPIs and the controller: study (24-27 °C air, "
            "the default), en16798-1-i, en16798-1-ii, en16798-1-iii (operative)."
        ),
    ] = None,
    warmup: Annotated[
        float | None,
        typer.Option(
            help="Warm-up before the period [h], run with the controller, outside the "
            "outputs and KPIs (default 24, the benchmark's: the same controller gives the "
            "benchmark's numbers; 0 for none)."
        ),
    ] = None,
    config: Annotated[
        Path | None,
        typer.Option(help="TOML with [house] and [heat_pump] (the benchmark's --config format)."),
    ] = None,
    mode: Annotated[
        str,
        typer.Option(
            help="The unit's mode in an open-loop run: cool or heat (a reversible unit; the "
            "heating maps are built on first use)."
        ),
    ] = "cool",
    repeat_weather: Annotated[
        bool,
        typer.Option(
            help="Let a period longer than the weather's year repeat it (without it, an error)."
        ),
    ] = False,
    list_controllers: Annotated[
        bool,
        typer.Option(
            "--list",
            help="List the controller ids and exit.",
            is_eager=True,
            callback=lambda value: _list_and_exit(value),
        ),
    ] = False,
):
    """One run of the plant, open loop (--speed, --speed-profile) or closed loop (--controller).

    An open-loop run cools or heats (--mode); a closed-loop run cools.

    A model-based controller is designed on the simulated plant (its weather period, house and
    unit) unless --model is given. A closed-loop run starts with the benchmark's warm-up and
    reports the benchmark's KPIs. Writes timeseries.csv, summary.json and simulate.png to --out.
    """
    if list_controllers:  # before the run's imports: the registry alone is quick
        _print_controllers()
        return
    from hvaclab.plant.refrigerant import prefetch

    # A first run's refrigerant tables (the default unit's) are built on another core while
    # the modules below import and the inputs are read.
    prefetch()
    from hvaclab import __version__, io, progress
    from hvaclab.bench.case import run_case
    from hvaclab.bench.kpis import KPI_UNITS, short_cycling
    from hvaclab.bench.provenance import model_order, provenance
    from hvaclab.comfort import comfort_definition, default_band
    from hvaclab.design import store
    from hvaclab.errors import CommandError
    from hvaclab.plant.plant import check_command
    from hvaclab.ranges import check_step
    from hvaclab.sim.forecast import ForecastSpec
    from hvaclab.sim.scenario import WARMUP_HOURS, Scenario
    from hvaclab.units import SECONDS_PER_HOUR
    from hvaclab.weather import load_weather

    given = [v is not None for v in (speed, speed_profile, controller)]
    if sum(given) != 1:
        raise CommandError("give exactly one of --speed, --speed-profile and --controller")
    out_dir = out_path(out, "simulate")
    # Check every input before any work or any file is written.
    if speed is not None:
        check_command(speed)
    profile = io.read_command_profile(speed_profile) if speed_profile is not None else None
    source = load_weather(weather)
    wx = source.select(start, 48.0 if hours is None else hours, repeat=repeat_weather)
    check_step(dt, wx.duration)
    band = comfort_definition(comfort) if comfort is not None else default_band()
    if model is not None and controller is None:
        raise CommandError("--model needs --controller")
    if mode not in ("cool", "heat"):
        raise CommandError(f"--mode {mode!r} is unknown; expected cool or heat")
    if mode != "cool" and controller is not None:
        raise CommandError("--mode heat is for an open-loop run (--speed, --speed-profile)")
    if warmup and controller is None:
        raise CommandError("--warmup needs --controller (an open-loop run has no warm-up)")
    if warmup is None:  # the benchmark's, so that a controller's numbers are the benchmark's
        warmup = WARMUP_HOURS if controller is not None else 0.0
    loaded = model_design(model, controller) if model is not None and controller else None
    unit: dict = {}
    if config is not None:
        from hvaclab.bench.config import load_config

        cfg = load_config(config)
        unit = {"house": cfg.house, "heat_pump": cfg.heat_pump}
    scenario = Scenario(
        wx, band=band, dt=dt, warmup_hours=warmup, forecast=ForecastSpec.parse(forecast),
        seed=seed, warmup_source=source, **unit,
    )  # fmt: skip
    _ = scenario.warmup_weather  # the warm-up's weather, checked before any work
    if mode == "heat":
        from hvaclab.plant.plant import mode_code

        mode_code(mode, scenario.heat_pump)  # a cooling-only unit cannot heat
    output = open_output(out_dir, "simulate")
    repeated_year_warning(source, wx)
    hours_run = wx.duration / SECONDS_PER_HOUR
    doing = (
        f"simulate: {controller}, {hours_run:g} h after a {warmup:g} h warm-up"
        if controller is not None
        else f"simulate: the plant open loop, {hours_run:g} h"
    )
    # Designs kept on disk (hvaclab.design.store): the benchmark's on the same plant serve here.
    with contextlib.closing(output), store.using(), progress.task(doing):
        t0 = time.perf_counter()
        plant = scenario.plant()
        log.info("simulate: %g h at %g s steps started", hours_run, dt)
        settings: dict = {}
        models: dict = {}
        warning = None
        if controller is not None:
            log.info("simulate: closed loop with %s", controller)
            # The benchmark's case: designed on this plant, run, scored by bench.kpis.
            case = run_case(scenario, controller, plant=plant, design=loaded)
            settings = {controller: case.settings}
            closed = case.test_run
            result, summary, frame = closed.plant, closed.summary(), closed.timeseries
            whole = case.run.plant  # the balances close over the whole run, warm-up included
            k = case.kpis
            summary["kpis"] = k.to_dict()
            summary["kpi_units"] = dict(KPI_UNITS)
            summary["comfort"] = band.to_dict()
            summary["warmup"] = {"hours": scenario.warmup_hours,
                                 "weather": scenario.warmup_weather}  # fmt: skip
            warning = short_cycling(k.compressor_starts, summary["hours"], controller)
            command_info = {"controller": case.controller, "forecast": forecast, "seed": seed}
            used = case.design
            if used is not None:
                summary["models"] = {used.name: used.provenance(simulated=plant)}
                models = {used.name: {**used.provenance(simulated=plant),
                                      "order": model_order(used.result)}}  # fmt: skip
        else:
            commands = io.hold_profile(*profile, plant.n_steps, plant.dt) if profile else speed
            result = plant.run(commands, modes=mode)
            whole = result
            summary, frame = result.summary(), result.timeseries
            command_info = {"profile": str(speed_profile)} if profile else {"constant": speed}
            command_info["mode"] = mode
        compute = time.perf_counter() - t0

        summary["energy_balance"] = whole.energy_balance()
        summary["hvaclab_version"] = __version__
        summary["command"] = command_info
        summary["warnings"] = [warning] if warning else []
        stage = output.staging
        io.write_frame_csv(stage / "timeseries.csv", frame)
        from hvaclab.report.figures import plot_plant_run, save_figure

        save_figure(
            plot_plant_run(result, band=band if mode == "cool" else None, title=controller),
            stage / "simulate.png",
        )  # the benchmark's run figure: comfort band, controller named
        wall = time.perf_counter() - started()
        summary["wall_time_s"] = wall
        summary["compute_time_s"] = compute
        summary["provenance"] = provenance(
            command_line=RUN["command_line"], weather=wx, weather_source=weather, dt=dt,
            house=plant.house, heat_pump=plant.heat_pump, band=band, controllers=settings,
            models=models, seeds={"forecast": seed, "controller": seed} if controller else {},
            wall_time_s=wall, compute_time_s=compute,
            house_preset="default" if config is None else str(config),
            heat_pump_preset="default" if config is None else str(config),
        )  # fmt: skip
        io.write_json(stage / "summary.json", summary)
        output.commit()
    _print_summary(summary, out_dir)


def _list_and_exit(value: bool) -> None:
    """``--list`` as an eager option: answered before the other options are converted.

    typer converts the others with pydantic, whose import alone takes longer than the list.
    """
    if value:
        _print_controllers()
        raise typer.Exit()


def _print_controllers() -> None:
    """``--list``: each registered id and its one-line summary."""
    from hvaclab.control.registry import specs

    known = specs()
    width = max((len(s.id) for s in known), default=0)
    for s in known:
        print(f"{s.id:<{width}}  {s.summary}".rstrip())


def _print_summary(summary: dict, out_dir: Path) -> None:
    from rich.table import Table
    from rich.text import Text

    what = summary["command"].get("controller")
    title = f"hvaclab simulate: {summary['weather']}, {summary['hours']:g} h"
    if what is not None:
        title += f", {what} ({summary['command']['forecast']} forecast), comfort "
        title += summary["comfort"]["name"]
    table = Table(title=Text(title))
    table.add_column("quantity")
    table.add_column("value", justify="right")
    heating = summary["command"].get("mode") == "heat"
    if heating:
        rows = [
            ("electrical energy [kWh]", f"{summary['energy_elec']:.2f}"),
            ("heating energy [kWh]", f"{summary['energy_heat']:.2f}"),
            ("heat from outdoor air [kWh]", f"{-summary['energy_cond']:.2f}"),
            ("defrosts", str(summary["defrosts"])),
            ("heat to the frost in defrosts [kWh]", f"{summary['energy_defrost']:.2f}"),
            ("crankcase heater [kWh]", f"{summary['energy_crankcase']:.2f}"),
            ("house heat loss [kWh]", f"{-summary['energy_house']:.2f}"),
            ("mean electrical power [kW]", f"{summary['power_elec_mean']:.3f}"),
            ("seasonal COP [-]", f"{summary['cop_seasonal'] or 0:.2f}"),
        ]
    else:
        rows = [
            ("electrical energy [kWh]", f"{summary['energy_elec']:.2f}"),
            ("cooling energy [kWh]", f"{summary['energy_cool']:.2f}"),
            ("  of which latent [kWh]", f"{summary['energy_lat']:.2f}"),
            ("condenser heat [kWh]", f"{summary['energy_cond']:.2f}"),
            ("house heat gain [kWh]", f"{summary['energy_house']:.2f}"),
            ("mean electrical power [kW]", f"{summary['power_elec_mean']:.3f}"),
            ("mean cooling power [kW]", f"{summary['power_cool_mean']:.3f}"),
            ("seasonal COP [-]", f"{summary['cop_seasonal'] or 0:.2f}"),
        ]
    rows += [
        (
            "indoor air mean / min / max [°C]",
            f"{summary['temp_in_mean']:.2f} / {summary['temp_in_min']:.2f} / "
            f"{summary['temp_in_max']:.2f}",
        ),
        ("indoor RH mean [%]", f"{summary['rel_hum_in_mean']:.1f}"),
        ("compressor starts", str(summary["compressor_starts"])),
    ]
    balance = summary["energy_balance"]
    rows.append(
        ("energy balance: refrigerant / house / frost [-]",
         f"{balance['refrigerant_relative']:.1e} / {balance['house_relative']:.1e} / "
         f"{balance['frost_relative']:.1e}")
    )  # fmt: skip
    k = summary.get("kpis")
    if k is not None:  # a closed loop: the benchmark's KPIs
        rows += [
            ("discomfort [K h]", f"{k['discomfort']:.2f}"),
            ("time in band [%]", f"{k['time_in_band']:.1f}"),
            ("worst violation [K]", f"{k['violation_max']:.2f}"),
            ("peak 15 min [kW]", f"{k['power_elec_peak_15min']:.2f}"),
            ("heat stored over the period [kWh th]", f"{k['heat_stored_change']:+.2f}"),
            ("controller step p99 [us]", f"{k['solve_time_us_p99']:.0f}"),
        ]
    rows += [
        ("wall time [s]", f"{summary['wall_time_s']:.2f}"),
        ("compute time [s]", f"{summary['compute_time_s']:.2f}"),
    ]
    for name, value in rows:
        table.add_row(Text(name), Text(value))
    console = make_console()
    console.print(table)
    for warning in summary.get("warnings", []):
        console.print(Text(f"warning: {warning}"))
    console.print(f"wrote {out_dir}/timeseries.csv, summary.json, simulate.png")
