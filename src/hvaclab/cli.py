"""
The ``hvaclab`` command line: parses arguments, calls the public API, writes files, prints.

Every command takes ``--out DIR`` (default ``results/<command>``). Exit statuses, the same for
every command: 0 success; 1 the run completed but some of its work failed (named in the
summary: a sweep's failed cases, a benchmark's failed controllers); 2 bad input (one line
``error: ...``, before any work, nothing written); 130 interrupted (``interrupted`` on stderr;
the output folder as it was before the run). A command writes its files into a private
staging folder in ``--out`` and moves them into place at the end, replacing the files of its
previous run there (listed in the folder's manifest) and no others.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import math
import shlex
import sys
import time
import warnings
from pathlib import Path
from typing import Annotated

import typer

from hvaclab import __version__
from hvaclab.errors import ConfigError, HvaclabError
from hvaclab.hardware.cli import register as _register_hardware

#: Exit status of a success.
EXIT_OK = 0
#: Exit status of a run that completed with failures (named in its summary).
EXIT_FAILURES = 1
#: Exit status for bad input (as argparse and click use).
EXIT_BAD_INPUT = 2
#: Exit status of an interrupted run (128 + SIGINT, as shells report it).
EXIT_INTERRUPTED = 130

log = logging.getLogger("hvaclab.cli")

#: The command line and start time of the running command (set by :func:`main`).
_RUN: dict = {"command_line": None, "started": None}

app = typer.Typer(
    name="hvaclab",
    help="A virtual lab for residential HVAC control.",
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)


def _version(value: bool):
    if value:
        print(f"hvaclab {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Print the version."),
    ] = False,
    verbose: Annotated[
        bool,
        typer.Option(
            "--verbose", "-v", help="Log progress and libraries' warnings and messages to stderr."
        ),
    ] = False,
):
    """A virtual lab for residential HVAC control."""
    if verbose:
        _verbose_logging()


def _started() -> float:
    started = _RUN.get("started")
    return started if started is not None else time.perf_counter()


def _out_dir(out: Path | None, command: str) -> Path:
    path = out if out is not None else Path("results") / command
    if path.exists() and not path.is_dir():
        raise ConfigError(f"--out {path} exists and is not a folder")
    return path


def _output(out_dir: Path, command: str):
    """The command's output folder, opened (created, staging made) before any work: an
    unwritable ``--out`` is an ``error:`` line now, not after the run."""
    from hvaclab.io import OutputFolder

    return OutputFolder(out_dir, command).open()


def _fail_if(failures: dict[str, str], console, what: str) -> None:
    """Name the failed parts of a completed run and exit with status 1."""
    if not failures:
        return
    from rich.text import Text

    for name, message in failures.items():
        console.print(Text(f"failed: {name}: {message}"))
    console.print(Text(f"{len(failures)} {what} failed (exit status {EXIT_FAILURES})"))
    raise typer.Exit(EXIT_FAILURES)


def _console():
    import shutil

    from rich.console import Console

    # Tables stay readable when the output goes to a file or a narrow pipe.
    return Console(width=max(130, shutil.get_terminal_size((130, 24)).columns))


@app.command()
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
    list_controllers: Annotated[
        bool, typer.Option("--list", help="List the controller ids and exit.")
    ] = False,
):
    """One run of the plant, open loop (--speed, --speed-profile) or closed loop (--controller).

    A model-based controller is designed on the simulated plant (its weather period, house and
    unit) unless --model is given. A closed-loop run reports the benchmark's KPIs. Writes
    timeseries.csv, summary.json and simulate.png to --out.
    """
    from hvaclab import io
    from hvaclab.bench.benchmark import check_step
    from hvaclab.bench.kpis import KPI_UNITS, kpis, short_cycling, stored_heat_change
    from hvaclab.bench.provenance import controller_settings, model_order, provenance
    from hvaclab.comfort import comfort_definition, default_band
    from hvaclab.control import make, registered, spec
    from hvaclab.design import design as run_design
    from hvaclab.errors import CommandError
    from hvaclab.plant.plant import Plant, check_command
    from hvaclab.sim import forecast_provider, run_closed_loop
    from hvaclab.units import SECONDS_PER_HOUR
    from hvaclab.weather import load_weather

    if list_controllers:
        print("\n".join(registered()))
        return
    given = [v is not None for v in (speed, speed_profile, controller)]
    if sum(given) != 1:
        raise CommandError("give exactly one of --speed, --speed-profile and --controller")
    out_dir = _out_dir(out, "simulate")
    # Check every input before any work or any file is written.
    if speed is not None:
        check_command(speed)
    profile = io.read_command_profile(speed_profile) if speed_profile is not None else None
    wx = load_weather(weather, start=start, hours=48.0 if hours is None else hours)
    check_step(dt, wx.duration)
    band = comfort_definition(comfort) if comfort is not None else default_band()
    design_name = spec(controller).design if controller is not None else None
    if model is not None and controller is None:
        raise CommandError("--model needs --controller")
    loaded = _model_design(model, controller) if model is not None and controller else None
    provider = forecast_provider(forecast, wx, seed=seed) if controller is not None else None
    output = _output(out_dir, "simulate")
    with contextlib.closing(output):
        t0 = time.perf_counter()
        plant = Plant(weather=wx, dt=dt)
        log.info("simulate: %g h at %g s steps started", wx.duration / SECONDS_PER_HOUR, dt)
        settings: dict = {}
        models: dict = {}
        warning = None
        if controller is not None:
            used = loaded
            if design_name is not None and used is None:
                log.info("simulate: design %s", design_name)
                used = run_design(design_name, plant)  # on the plant it will run on
            ctrl = make(
                controller,
                design=used.result if used is not None else None,
                band=band,
                command_min=plant.heat_pump.command_min,
            )
            settings = {controller: controller_settings(controller, ctrl)}
            log.info("simulate: closed loop with %s", controller)
            closed = run_closed_loop(ctrl, plant, provider, seed=seed)
            result, summary, frame = closed.plant, closed.summary(), closed.timeseries
            ts = result.timeseries
            change = stored_heat_change(
                ts.iloc[0], result.final, plant.network, plant.house.moisture_capacity
            )
            # The benchmark's KPIs, from the same function (bench.kpis).
            k = kpis(ts, plant.dt, band, closed.controller_log, heat_stored_change=change)
            summary["kpis"] = k.to_dict()
            summary["kpi_units"] = dict(KPI_UNITS)
            summary["comfort"] = band.to_dict()
            warning = short_cycling(k.compressor_starts, summary["hours"], controller)
            command_info = {"controller": ctrl.id, "forecast": forecast, "seed": seed}
            if used is not None:
                summary["models"] = {used.name: used.provenance(simulated=plant)}
                models = {used.name: {**used.provenance(simulated=plant),
                                      "order": model_order(used.result)}}  # fmt: skip
        else:
            commands = io.hold_profile(*profile, plant.n_steps, plant.dt) if profile else speed
            result = plant.run(commands)
            summary, frame = result.summary(), result.timeseries
            command_info = {"profile": str(speed_profile)} if profile else {"constant": speed}
        compute = time.perf_counter() - t0

        summary["energy_balance"] = result.energy_balance()
        summary["hvaclab_version"] = __version__
        summary["command"] = command_info
        summary["warnings"] = [warning] if warning else []
        stage = output.staging
        io.write_frame_csv(stage / "timeseries.csv", frame)
        from hvaclab.report.figures import plot_plant_run, save_figure

        save_figure(
            plot_plant_run(result, band=band, title=controller), stage / "simulate.png"
        )  # the benchmark's run figure: comfort band, controller named
        wall = time.perf_counter() - _started()
        summary["wall_time_s"] = wall
        summary["compute_time_s"] = compute
        summary["provenance"] = provenance(
            command_line=_RUN["command_line"], weather=wx, weather_source=weather, dt=dt,
            house=plant.house, heat_pump=plant.heat_pump, band=band, controllers=settings,
            models=models, seeds={"forecast": seed, "controller": seed} if controller else {},
            wall_time_s=wall, compute_time_s=compute, house_preset="default",
            heat_pump_preset="default",
        )  # fmt: skip
        io.write_json(stage / "summary.json", summary)
        output.commit()
    _print_summary(summary, out_dir)


@app.command()
def benchmark(
    out: Annotated[Path | None, typer.Option(help="Output folder.")] = None,
    weather: Annotated[
        str, typer.Option(help="Bundled profile name, or an .epw or .csv file.")
    ] = "tirana-2023-07",
    start: Annotated[str | None, typer.Option(help="First day MM-DD.")] = None,
    hours: Annotated[float | None, typer.Option(help="Length of the period [h] (48).")] = None,
    config: Annotated[
        Path | None,
        typer.Option(help="TOML with [house], [heat_pump], [comfort], [controllers.ID]."),
    ] = None,
    controllers: Annotated[
        str | None, typer.Option(help="Comma-separated controller ids (default: all seven).")
    ] = None,
    forecast: Annotated[
        str, typer.Option(help="perfect, persistence or noisy:RMSE (K).")
    ] = "perfect",
    seed: Annotated[int, typer.Option(help="Seed of the noisy forecast.")] = 0,
    dt: Annotated[float, typer.Option(help="Plant time step [s].")] = 10.0,
    model: Annotated[
        Path | None,
        typer.Option(help="model.json for the MPCs (default: designed on the simulated plant)."),
    ] = None,
    max_discomfort: Annotated[
        float,
        typer.Option(
            help="Comfort limit of the recommendation [K h per 48 h of period, in proportion "
            "for other lengths]; cold the house has without cooling is not counted."
        ),
    ] = 0.5,
    comfort: Annotated[
        str | None,
        typer.Option(
            help="Comfort definition: study (24-27 °C air, the default), en16798-1-i, "
            "en16798-1-ii, en16798-1-iii (operative); overrides [comfort] of --config."
        ),
    ] = None,
    warmup: Annotated[
        float,
        typer.Option(
            help="Warm-up before the period [h], run with each controller, outside the KPIs."
        ),
    ] = 24.0,
    house: Annotated[
        str | None,
        typer.Option(
            help="House preset: default, insulated, light, heavy, study-load (the study's "
            "mean cooling); overrides [house] of --config."
        ),
    ] = None,
    sensitivity: Annotated[
        bool,
        typer.Option(
            help="Also rank under EN 16798-1 II and III, on air and operative temperature, "
            "with and without the end-state correction (three more runs of each controller)."
        ),
    ] = False,
    days: Annotated[
        float | None,
        typer.Option(help="Length of the period [d] (instead of --hours; 122 for a season)."),
    ] = None,
    resample: Annotated[
        str | None,
        typer.Option(
            help="Interval of the written time series, e.g. 60s (a multiple of --dt; default "
            "60s for periods longer than 7 days, the plant step otherwise)."
        ),
    ] = None,
    timeseries: Annotated[
        str | None,
        typer.Option(
            help="Format of timeseries/<id>: csv or parquet (default parquet for periods "
            "longer than 7 days, csv otherwise)."
        ),
    ] = None,
):
    """The study's comparison in one command: identify, run every controller, report.

    Writes kpis.json, kpis.csv, timeseries/<id>.csv, PNG figures and report.html to --out;
    a period longer than 7 days (a season: --start 06-01 --days 122) adds its month-by-month
    KPIs, weekly savings and season figures.
    """
    from rich.progress import Progress

    from hvaclab.bench.benchmark import check_step, check_warmup, parse_controllers, run_benchmark
    from hvaclab.bench.config import BenchmarkConfig, load_config
    from hvaclab.bench.sensitivity import ranking_sensitivity
    from hvaclab.comfort import comfort_definition
    from hvaclab.control import spec
    from hvaclab.control.registry import check_settings
    from hvaclab.parallel import Background
    from hvaclab.plant.house import HouseParams, house_preset
    from hvaclab.report.files import EarlyFiles, start_figure_worker, write_benchmark
    from hvaclab.sim import forecast_provider
    from hvaclab.weather import load_weather
    from hvaclab.weather.core import with_warmup

    # Every input is checked before any work starts or any file is written.
    out_dir = _out_dir(out, "benchmark")
    ids = parse_controllers(controllers)
    settings = load_config(config) if config is not None else BenchmarkConfig()
    for cid in ids:  # names and values of every controller's settings, before any work
        check_settings(cid, settings.controllers.get(cid, {}))
    if comfort is not None:
        settings = dataclasses.replace(settings, band=comfort_definition(comfort))
    if house is not None:
        settings = dataclasses.replace(settings, house=house_preset(house))
    from hvaclab.bench import season

    hours = season.season_hours(days, hours)
    source = load_weather(weather)
    wx = source.select(start, 48.0 if hours is None else hours)
    long_run = season.is_long(wx.duration / 3600.0)
    step = _seconds(resample, "--resample") if resample is not None else None
    if step is None and long_run:
        step = season.RESAMPLE_DEFAULT
    if timeseries is not None and timeseries not in ("csv", "parquet"):
        raise ConfigError(f"--timeseries {timeseries!r}: expected csv or parquet")
    ts_format = timeseries or ("parquet" if long_run else "csv")
    forecast_provider(forecast, wx, seed=seed)
    check_step(dt, wx.duration)
    if step is not None:
        season.check_resample(step, dt)
    check_warmup(warmup, dt)  # --warmup checked before any work
    with_warmup(wx, warmup, source)
    if not (math.isfinite(max_discomfort) and max_discomfort >= 0.0):
        raise ConfigError(f"--max-discomfort {max_discomfort} K h must be a finite number >= 0")
    given = {}
    if model is not None:
        users = [c for c in ids if spec(c).design == "mpc_model"]
        if not users:
            raise ConfigError(
                "--model: none of the controllers is built from a model file's model "
                "(hvaclab.design.mpc_model)"
            )
        loaded = _model_design(model, users[0])
        given[loaded.name] = loaded
    output = _output(out_dir, "benchmark")  # a folder that cannot be written: an error now

    with contextlib.closing(output), Background(initializer=start_figure_worker) as pool:
        # Figures and time series are drawn and written by forked workers as their data
        # come, while the next design or controller runs here.
        early = EarlyFiles(output.staging, pool, band=settings.band, warmup_hours=warmup,
                           timeseries_format=ts_format)  # fmt: skip
        early.weather(wx)
        t0 = time.perf_counter()
        n_designs = len({spec(c).design for c in ids} - {None} - set(given))
        log.info("benchmark: started (%d controllers)", len(ids))
        with Progress(transient=True) as bar:
            task = bar.add_task("benchmark", total=1 + n_designs + len(ids))

            def tick(label):
                log.info("benchmark: %s done", label)
                bar.update(task, advance=1, description=label)

            result = run_benchmark(
                wx, settings, ids, forecast=forecast, seed=seed, dt=dt, progress=tick,
                designs=given, warmup_hours=warmup, warmup_source=source, resample_step=step,
                on_study=lambda study: early.identification(study, wx), on_run=early.run,
            )  # fmt: skip
            table = None
            ran = [c for c in ids if c in result.runs]
            if sensitivity and ran:
                table = ranking_sensitivity(
                    wx, settings, ran, max_discomfort=max_discomfort, designs=result.designs,
                    forecast=forecast, seed=seed, dt=dt, warmup_hours=warmup,
                    warmup_source=source,
                )  # fmt: skip
        compute = time.perf_counter() - t0
        preset = house or ("default" if settings.house == HouseParams() else None)
        write_benchmark(
            result, output, max_discomfort=max_discomfort, sensitivity=table,
            started=_started(), compute_time=compute, command_line=_RUN["command_line"],
            weather_source=weather, house_preset=preset, timeseries_format=ts_format,
            early=early,
        )  # fmt: skip
    wall = time.perf_counter() - _started()
    console = _print_benchmark(result, out_dir, wall, max_discomfort, compute)
    _fail_if(result.failures, console, "controller(s)")


@app.command()
def sweep(
    config: Annotated[
        Path | None,
        typer.Argument(help="Campaign TOML file (or --example; --example season for seasons)."),
    ] = None,
    out: Annotated[Path | None, typer.Option(help="Output folder (the results store).")] = None,
    scheduler: Annotated[
        str | None, typer.Option(help="Address of a running Dask scheduler.")
    ] = None,
    serial: Annotated[bool, typer.Option(help="Run without Dask (debugging).")] = False,
    workers: Annotated[
        int | None, typer.Option(help="Local workers (default: the machine's cores).")
    ] = None,
    example: Annotated[bool, typer.Option(help="Run the built-in example campaign.")] = False,
    limit: Annotated[int | None, typer.Option(help="Run only the first N cases.")] = None,
    report: Annotated[
        bool, typer.Option(help="Aggregate the store in --out into tables and figures.")
    ] = False,
    worker_timeout: Annotated[
        float,
        typer.Option(
            help="Seconds to wait for a live Dask worker (at the start, or when every worker "
            "has gone) before giving up with status 1; the store keeps every finished case."
        ),
    ] = 60.0,
):
    """A campaign over climates, houses, units, controllers, forecast errors and seeds.

    Runs on Dask (a local cluster, or --scheduler), commits every finished case to the store in
    --out, and skips finished cases when rerun. Exits with status 1 if a case failed.
    """
    from hvaclab.report.sweep import sweep_command

    kind: bool | str = example
    if example and config is not None and str(config) in ("48h", "season"):
        kind, config = str(config), None  # `--example season`: the example's name, not a file
    console = _console()
    result = sweep_command(
        config=config, out=out if out is not None else _out_dir(None, "sweep"),
        scheduler=scheduler, serial=serial, workers=workers, example=kind, limit=limit,
        report=report, console=console, worker_timeout=worker_timeout,
        command_line=_RUN["command_line"],
    )  # fmt: skip
    if result.get("gave_up") or result.get("failed"):
        raise typer.Exit(EXIT_FAILURES)  # the summary above says how many failed, or why


@app.command()
def serve(
    host: Annotated[str, typer.Option(help="Address to listen on.")] = "127.0.0.1",
    port: Annotated[int, typer.Option(help="TCP port (BOPTEST v0.x used 5000).")] = 5000,
    weather: Annotated[
        str | None,
        typer.Option(help="A year of weather (EPW or CSV); default: synthetic Tirana 2023."),
    ] = None,
):
    """The plant as a BOPTEST-compatible HTTP service (test case residential_cooling).

    Prints its URL and "ready" once it accepts requests; Ctrl-C stops it (exit status 130).
    """
    from hvaclab.interfaces.boptest.app import create_app
    from hvaclab.interfaces.boptest.serve import check_address, serve_in_thread

    check_address(host, port)  # port 0 and bad addresses are errors here, as before
    level = "info" if logging.getLogger().isEnabledFor(logging.INFO) else "warning"
    app = create_app(weather=weather)
    with serve_in_thread(app, host=host, port=port, log_level=level) as url:
        print(f"hvaclab serve: BOPTEST-compatible service at {url} (test case "
              "residential_cooling)", flush=True)  # fmt: skip
        print("ready (Ctrl-C stops)", flush=True)
        while True:
            time.sleep(3600.0)


@app.command()
def validate(
    out: Annotated[Path | None, typer.Option(help="Output folder.")] = None,
):
    """The plant's steady states beside ASHPC (the study's Table 1) and an independent reference.

    The reference is EnergyPlus's variable-speed DX coil curves (HeatPumpVSAS.idf), which share
    no code with the plant; also prints the plant's EN 14825 SEER and EER at points A-D.
    """
    out_dir = _out_dir(out, "validate")
    output = _output(out_dir, "validate")
    with contextlib.closing(output):
        data = _validate_files(output)
    wall = time.perf_counter() - _started()
    _print_validation(out_dir, wall, *data)


def _validate_files(output) -> tuple:
    import pandas as pd

    from hvaclab import io
    from hvaclab.report.figures import plot_validation, save_figure
    from hvaclab.sizing.seer import REFERENCE_COMPARED, reference_comparison, seer
    from hvaclab.sizing.validation import COMPARED, flat_rows, sweep_outdoor, validation_table

    log.info("validate: started")
    out_dir = output.staging
    rows = validation_table()
    sweep = sweep_outdoor()
    comparison = reference_comparison()
    rating = seer()
    flat = flat_rows(
        rows, ("temp_out", "temp_in", "speed", "rel_hum"), ("ashpc", "plant"), COMPARED
    )
    ref_flat = flat_rows(
        comparison["rows"], ("temp_out", "command", "speed", "capacity_fraction"),
        ("plant", "reference"), REFERENCE_COMPARED,
    )  # fmt: skip
    io.write_frame_csv(out_dir / "validation.csv", pd.DataFrame(flat).set_index("temp_out"))
    io.write_frame_csv(out_dir / "reference.csv", pd.DataFrame(ref_flat).set_index("temp_out"))
    io.write_json(
        out_dir / "validation.json", {"points": rows, "reference": comparison, "seer": rating}
    )
    save_figure(plot_validation(sweep), out_dir / "validation.png")
    output.commit()
    return rows, comparison, rating


def _print_validation(out_dir: Path, wall: float, rows, comparison, rating) -> None:
    from rich.table import Table
    from rich.text import Text

    table = Table(title=Text("hvaclab validate: ASHPC / plant [kW], plant vs ASHPC [%]"))
    for name in ("T_out °C", "u", "cooling", "compressor", "condenser"):
        table.add_column(Text(name), justify="right")
    for row in rows:
        a, p, e = row["ashpc"], row["plant"], row["error_pct"]
        cells = [f"{row['temp_out']:g}", f"{row['speed']:g}" + (" *" if row["warning"] else "")]
        cells += [
            f"{a[k] / 1e3:.2f} / {p[k] / 1e3:.2f} {e[k]:+.1f}%"
            for k in ("power_cool", "power_comp", "power_cond")
        ]
        table.add_row(*(Text(c) for c in cells))
    console = _console()
    console.print(table)
    if any(row["warning"] for row in rows):
        console.print(Text("* ASHPC extrapolates: the balance lies outside the map's envelope"))

    ref_table = Table(
        title=Text(
            "independent reference (EnergyPlus HeatPumpVSAS.idf variable-speed DX coil): "
            "plant / reference, plant vs reference [%]"
        )
    )
    for name in ("T_out °C", "u", "capacity [kW]", "power w/o indoor fan [kW]", "COP"):
        ref_table.add_column(Text(name), justify="right")
    for row in comparison["rows"]:
        p, r, e = row["plant"], row["reference"], row["error_pct"]
        ref_table.add_row(
            Text(f"{row['temp_out']:g}"),
            Text(f"{row['command']:g}"),
            Text(f"{p['capacity'] / 1e3:.2f} / {r['capacity'] / 1e3:.2f} {e['capacity']:+.1f}%"),
            Text(f"{p['power'] / 1e3:.2f} / {r['power'] / 1e3:.2f} {e['power']:+.1f}%"),
            Text(f"{p['cop']:.2f} / {r['cop']:.2f} {e['cop']:+.1f}%"),
        )
    console.print(ref_table)
    console.print(
        Text(
            f"reference scaled by {comparison['scale_factor']:.4f} (rated "
            f"{comparison['rated_capacity'] / 1e3:.2f} kW at 26.67 °C / 19.44 °C wet bulb, "
            f"35 °C, full speed); indoor {comparison['temp_in']:g} °C / "
            f"{comparison['temp_wb_in']:g} °C wet bulb"
        )
    )
    eers = ", ".join(
        f"{p['name']} {p['eer']:.2f}" + (f" (cycles, CR {p['cr']:.2f})" if p["cr"] < 1.0 else "")
        for p in rating["points"]
    )
    console.print(
        Text(
            f"EN 14825 ({rating['appliance']}, Cd {rating['cd']:g}, reference cooling season of "
            f"Reg. (EU) 206/2012): SEER {rating['seer']:.2f}, SEERon {rating['seer_on']:.2f}, "
            f"Pdesignc {rating['p_design'] / 1e3:.2f} kW; EER {eers}"
        )
    )
    console.print(
        Text(
            f"wrote {out_dir}/validation.csv, reference.csv, validation.json, validation.png "
            f"in {wall:.2f} s"
        )
    )


@app.command()
def identify(
    out: Annotated[Path | None, typer.Option(help="Output folder.")] = None,
    sample_time: Annotated[float, typer.Option(help="Sampling period [s].")] = 600.0,
    signal: Annotated[
        str, typer.Option(help="Excitation: step (the study's), prbs or multilevel.")
    ] = "step",
    seed: Annotated[int, typer.Option(help="Seed of the random excitations.")] = 0,
    train_fraction: Annotated[float, typer.Option(help="Estimation share of the data.")] = 0.7,
    estimator: Annotated[
        str, typer.Option(help="arx (the study's) or oe (output error: fits the simulation).")
    ] = "arx",
    data: Annotated[
        Path | None,
        typer.Option(
            help="Identify from a log of hvaclab run instead, beside the virtual plant under "
            "the same commands (docs/hardware.md); --signal and --seed do not apply."
        ),
    ] = None,
):
    """The identification study: excitation run, ARX order search, chosen model.

    Writes orders.csv, model.json, data.png, criteria.png, predictions.png and prints the best
    structures like the study's Table 2. With --data LOG: orders.csv, model.json, samples.csv
    and mismatch.json (the unit's model against the virtual plant's).
    """
    from rich.table import Table
    from rich.text import Text

    from hvaclab import io
    from hvaclab.design import identification, plant_fingerprint
    from hvaclab.errors import ConfigError
    from hvaclab.ident import save_model, summary_table
    from hvaclab.ident.excitation import SIGNALS
    from hvaclab.ident.search import ESTIMATORS
    from hvaclab.plant.plant import Plant
    from hvaclab.report.figures import (
        plot_identification_data,
        plot_order_criteria,
        plot_predictions,
        save_figure,
    )

    out_dir = _out_dir(out, "identify")
    if signal not in SIGNALS:
        raise ConfigError(f"unknown --signal {signal!r}; expected one of {', '.join(SIGNALS)}")
    if not 0.1 <= train_fraction <= 0.95:
        raise ConfigError(f"--train-fraction {train_fraction} is outside 0.1..0.95")
    if not 10.0 <= sample_time <= 3600.0:
        raise ConfigError(f"--sample-time {sample_time} s is outside 10..3600 s")
    if estimator not in ESTIMATORS:
        raise ConfigError(
            f"unknown --estimator {estimator!r}; expected one of {', '.join(ESTIMATORS)}"
        )
    output = _output(out_dir, "identify")
    if data is not None:
        from hvaclab.hardware.identify import write_log_identification

        with contextlib.closing(output):
            summary = write_log_identification(
                data, output.staging, sample_time=sample_time, train_fraction=train_fraction,
                estimator=estimator, meta={"command_line": _RUN["command_line"],
                                           "hvaclab_version": __version__},
            )  # fmt: skip
            output.commit()
        print(summary)
        print(f"wrote {out_dir}/orders.csv, model.json, samples.csv, mismatch.json")
        return
    with contextlib.closing(output):
        t0 = time.perf_counter()
        plant = Plant()
        log.info("identify: %s excitation run started", signal)
        result = identification(
            plant, signal, sample_time, seed=seed, train_fraction=train_fraction,
            estimator=estimator,
        )  # fmt: skip
        compute = time.perf_counter() - t0
        stage = output.staging
        io.write_frame_csv(stage / "orders.csv", result.table.set_index("output"))
        meta = {**result.meta(), "designed_on": plant_fingerprint(plant),
                "command_line": _RUN["command_line"], "hvaclab_version": __version__,
                "seed": seed, "compute_time_s": compute}  # fmt: skip
        save_model(stage / "model.json", result.system, arx=result.models, meta=meta)
        data, predictions = result.data, result.predictions()
        for name, axes in (
            ("data", plot_identification_data(data, start=plant.weather.start)),
            ("criteria", plot_order_criteria(result.table)),
            (
                "predictions",
                plot_predictions(
                    data, predictions, result.fit_test_pct, start=plant.weather.start
                ),
            ),
        ):
            save_figure(axes, stage / f"{name}.png")
        output.commit()
    wall = time.perf_counter() - _started()

    best = summary_table(result.table).head(6)
    table = Table(
        title=Text(f"hvaclab identify: {signal} excitation, {estimator}, Ts = {sample_time:g} s")
    )
    for name in ("structure", "FPE (multi)", "nAIC (multi)", "mean FIT [%]", "stable"):
        table.add_column(Text(name), justify="right")
    for _, row in best.iterrows():
        cells = (
            str(row["structure"]),
            f"{row['fpe_multi']:.4g}",
            f"{row['naic_multi']:.2f}",
            f"{row['fit_sim_test']:.2f}",
            "yes" if row["stable"] else "no",
        )
        table.add_row(*(Text(v) for v in cells))
    console = _console()
    console.print(table)
    fits = ", ".join(f"{k} {v:.1f} %" for k, v in result.fit_test_pct.items())
    poles = ", ".join(f"{k} {v:.4f}" for k, v in result.pole_max().items())
    console.print(
        Text(
            f"chosen {result.selected.label} (FPE minimum {result.fpe_min.label}, "
            f"nAIC minimum {result.naic_min.label}, both multi-output in °C and kW; unstable "
            f"structures are never chosen); test FIT: {fits}; largest pole modulus: {poles}"
        )
    )
    console.print(
        Text(
            f"wrote {out_dir}/orders.csv, model.json, figures in {wall:.1f} s (identification "
            f"{compute:.1f} s)"
        )
    )


def _seconds(text: str, option: str) -> float:
    """``"60s"``, ``"60"`` or ``"2min"`` as seconds."""
    raw = text.strip().lower()
    factor = 1.0
    for suffix, scale in (("min", 60.0), ("s", 1.0), ("h", 3600.0)):
        if raw.endswith(suffix):
            raw, factor = raw[: -len(suffix)].strip(), scale
            break
    try:
        value = float(raw) * factor
    except ValueError:
        raise ConfigError(f"{option} {text!r} is not a duration (say 60s, 60 or 2min)") from None
    if not (math.isfinite(value) and value > 0):
        raise ConfigError(f"{option} {text!r} must be a positive duration")
    return value


def _model_design(path: Path, controller_id: str):
    """A model file as the design of a model-based controller (a Design with its source)."""
    from hvaclab.design import model_file_design

    return model_file_design(path, controller_id)


def _print_benchmark(result, out_dir: Path, wall: float, max_discomfort: float, compute: float):
    from rich.table import Table
    from rich.text import Text

    from hvaclab.bench.ranking import LIMIT_HOURS, draws, recommend

    table_data = result.kpi_table()
    limit = result.comfort_limit(max_discomfort)
    best = recommend(table_data, limit)
    wx = result.weather
    band = result.config.band.label
    title = (
        f"hvaclab benchmark: {wx.name}, {wx.duration / 3600:g} h after a "
        f"{result.warmup_hours:g} h warm-up ({result.warmup_weather}); comfort {band}"
    )
    table = Table(title=Text(title))
    free = result.free_floating
    cold_alone = result.cold_without_cooling  # then a controller's "own" discomfort differs
    columns = (
        ("controller", None), ("energy [kWh]", "energy_elec"),
        ("corrected [kWh]", "energy_elec_corrected"), ("± [kWh]", "energy_correction_uncertainty"),
        ("discomfort [K h]", "discomfort"),
        *((("own [K h]", "discomfort_attributable"),) if cold_alone else ()),
        ("mean T_in [°C]", "temp_in_mean"),
        ("starts", "compressor_starts"), ("peak [kW]", "power_elec_peak_15min"),
    )  # fmt: skip
    width = max((len(c) for c in table_data), default=10) + 2  # ids are never cut
    for name, _ in columns:
        if name == "controller":
            table.add_column(Text(name), justify="right", no_wrap=True, min_width=width)
        else:
            table.add_column(Text(name), justify="right")
    for cid, k in table_data.items():
        mark = " *" if cid == best else ""
        cells = [f"{k[key]:.0f}" if key == "compressor_starts" else f"{k[key]:.2f}"
                 for _, key in columns[1:]]  # fmt: skip
        table.add_row(Text(cid + mark), *(Text(c) for c in cells))
    console = _console()
    console.print(table)
    counted = (
        f" of its own (below the band: beyond the {free.discomfort_cold:.1f} K h of the house "
        "without cooling)"
        if free is not None and cold_alone
        else ""
    )
    per = (
        ""
        if abs(wx.duration / 3600 - LIMIT_HOURS) < 1e-9
        else f" ({max_discomfort:g} K h per {LIMIT_HOURS:g} h)"
    )
    if best is not None:
        rule = f"least corrected energy with discomfort <= {limit:.3g} K h{per}{counted}"
        tied = draws(table_data, limit)
        tie = (
            f"; a draw with {', '.join(tied)} (within the correction's uncertainty)"
            if tied
            else ""
        )
        console.print(Text(f"* recommended: {rule}{tie}"))
    else:
        console.print(
            Text(f"no recommendation: no controller kept discomfort <= {limit:.3g} K h{per}"
                 f"{counted}")
        )  # fmt: skip
    designed = ", ".join(
        f"{name} ({'on this plant' if rec['designed_on_simulated_plant'] else rec['source']})"
        for name, rec in result.models().items()
    )
    if designed:
        console.print(Text(f"models: {designed}"))
    from hvaclab.bench.kpis import short_cycling

    hours = result.weather.duration / 3600.0
    for cid, k in table_data.items():
        warning = short_cycling(int(k["compressor_starts"]), hours, cid)
        if warning:
            console.print(Text(f"warning: {warning}"))
    console.print(
        Text(
            f"wrote {out_dir}/report.html, kpis.json, kpis.csv, timeseries/, figures in "
            f"{wall:.1f} s (designs and runs {compute:.1f} s)"
        )
    )
    return console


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
    rows = [
        ("electrical energy [kWh]", f"{summary['energy_elec']:.2f}"),
        ("cooling energy [kWh]", f"{summary['energy_cool']:.2f}"),
        ("  of which latent [kWh]", f"{summary['energy_lat']:.2f}"),
        ("condenser heat [kWh]", f"{summary['energy_cond']:.2f}"),
        ("house heat gain [kWh]", f"{summary['energy_house']:.2f}"),
        ("mean electrical power [kW]", f"{summary['power_elec_mean']:.3f}"),
        ("mean cooling power [kW]", f"{summary['power_cool_mean']:.3f}"),
        ("seasonal COP [-]", f"{summary['cop_seasonal'] or 0:.2f}"),
        (
            "indoor air mean / min / max [°C]",
            f"{summary['temp_in_mean']:.2f} / {summary['temp_in_min']:.2f} / "
            f"{summary['temp_in_max']:.2f}",
        ),
        ("indoor RH mean [%]", f"{summary['rel_hum_in_mean']:.1f}"),
        ("compressor starts", str(summary["compressor_starts"])),
    ]
    k = summary.get("kpis")
    if k is not None:  # a closed loop: the benchmark's KPIs
        rows += [
            ("discomfort [K h]", f"{k['discomfort']:.2f}"),
            ("time in band [%]", f"{k['time_in_band']:.1f}"),
            ("worst violation [K]", f"{k['violation_max']:.2f}"),
            ("peak 15 min [kW]", f"{k['power_elec_peak_15min']:.2f}"),
            ("COP [-]", f"{k['cop_mean']:.2f}"),
            ("heat stored over the period [kWh th]", f"{k['heat_stored_change']:+.2f}"),
            ("controller step p99 [us]", f"{k['solve_time_us_p99']:.0f}"),
        ]
    rows += [
        ("wall time [s]", f"{summary['wall_time_s']:.2f}"),
        ("compute time [s]", f"{summary['compute_time_s']:.2f}"),
    ]
    for name, value in rows:
        table.add_row(Text(name), Text(value))
    console = _console()
    console.print(table)
    for warning in summary.get("warnings", []):
        console.print(Text(f"warning: {warning}"))
    console.print(f"wrote {out_dir}/timeseries.csv, summary.json, simulate.png")


# emulate, run, analyze: the virtual plant as a Modbus device, controllers on units, logs.
_register_hardware(app)


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """hvaclab's own warnings as ``warning: ...`` lines; libraries' to the log (``--verbose``)."""
    if "hvaclab" in Path(str(filename)).parts:
        print(f"warning: {message}", file=sys.stderr)
        return
    text = warnings.formatwarning(message, category, filename, lineno, line).strip()
    logging.getLogger("py.warnings").warning("%s", " ".join(text.split()))


def _verbose_logging() -> None:
    """``--verbose``: progress and every library's messages and warnings to stderr."""
    root = logging.getLogger()
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(name)s: %(message)s"))
    handler.set_name("hvaclab-verbose")
    root.addHandler(handler)
    root.setLevel(logging.INFO)


@contextlib.contextmanager
def _quiet_libraries():
    """Keep libraries' warnings and log messages (Dask's "Port 8787 is already in use", ...)
    out of normal output; ``--verbose`` shows them. Restored when the command ends."""
    import os

    root = logging.getLogger()
    saved = (root.level, list(root.handlers), warnings.showwarning)
    quiet = logging.NullHandler()  # a handler on the root: logging's last resort stays silent
    root.addHandler(quiet)
    warnings.showwarning = _show_warning
    # Dask's own loggers print to stderr unless told otherwise (read when it is imported).
    os.environ.setdefault("DASK_DISTRIBUTED__LOGGING__DISTRIBUTED", "error")
    try:
        yield
    finally:
        warnings.showwarning = saved[2]
        for handler in list(root.handlers):
            if handler not in saved[1]:
                root.removeHandler(handler)
        root.setLevel(saved[0])


def main(argv: list[str] | None = None) -> int:
    """
    Entry point of the ``hvaclab`` console script.

    Returns
    -------
    int
        Exit status: 0 success; 1 the run completed but some of its work failed (named in
        its summary); 2 bad input (one line ``error: ...`` on stderr); 130 interrupted
        (``interrupted`` on stderr, the output folder as it was).
    """
    args = list(sys.argv[1:] if argv is None else argv)
    if not args:
        args = ["--help"]
    _one_blas_thread()
    _RUN.update(command_line=shlex.join(["hvaclab", *args]), started=time.perf_counter())
    try:
        with _quiet_libraries():
            status = _invoke(args)
    except KeyboardInterrupt:  # outside the command (typer turns those inside into 130)
        status = EXIT_INTERRUPTED
    finally:
        _RUN.update(command_line=None, started=None)
    if status == EXIT_INTERRUPTED:
        print("interrupted", file=sys.stderr)
    return status


#: Thread counts of the linear-algebra libraries in a command's process (unless set already).
_BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS")


def _one_blas_thread() -> None:
    """
    One BLAS thread in the command's process, unless the user chose otherwise (and only if
    numpy is not loaded yet, when the setting still counts).

    A command's parallel work is by process (a benchmark's figure worker, Dask's workers);
    BLAS threads that wait spinning for a core another process holds slowed the benchmark's
    identification and designs by half, and a 48 h run's least squares are too small to
    gain from a second thread (the same times with one).
    """
    import os

    if "numpy" in sys.modules:
        return
    for name in _BLAS_THREADS:
        os.environ.setdefault(name, "1")


def _invoke(args: list[str]) -> int:
    try:
        status = app(args=args, prog_name="hvaclab", standalone_mode=False)
    except HvaclabError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:
        # A file we were asked to write could not be (read-only folder, disk full).
        print(f"error: {exc.strerror or exc}: {exc.filename or ''}".rstrip(": "), file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception as exc:
        # typer's (click's) own signals; typer may vendor click, so match them by shape.
        name = type(exc).__name__
        if name == "Exit":
            return int(getattr(exc, "exit_code", 0) or 0)
        if name == "Abort":
            return EXIT_INTERRUPTED
        if hasattr(exc, "format_message") and hasattr(exc, "exit_code"):
            message = " ".join(exc.format_message().split())
            print(f"error: {message}", file=sys.stderr)
            return EXIT_BAD_INPUT
        raise
    # Without standalone mode, typer returns an Exit's code (KeyboardInterrupt: 130) or the
    # command's return value (None).
    return status if isinstance(status, int) and not isinstance(status, bool) else EXIT_OK


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
