"""``hvaclab benchmark``: the study's comparison (identify, run every controller, report)."""

from __future__ import annotations

import contextlib
import dataclasses
import math
import time
from pathlib import Path
from typing import Annotated

import typer

from hvaclab.cli.common import (
    RUN,
    fail_if,
    log,
    make_console,
    model_design,
    open_output,
    out_path,
    repeated_year_warning,
    split_list,
    started,
)
from hvaclab.errors import ConfigError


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
        str | None,
        typer.Option(
            help="Comma-separated controller ids (default: every registered one, "
            "hvaclab simulate --list)."
        ),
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
            help="House preset: default, insulated, light, heavy, study-load (the default's "
            "construction on 28 m2: the study's mean cooling); overrides [house] of --config."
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
            "60s for periods longer than 7 days, 300s beyond 150 days, the plant step "
            "otherwise)."
        ),
    ] = None,
    timeseries: Annotated[
        str | None,
        typer.Option(
            help="Format of timeseries/<id>: csv or parquet (default parquet for periods "
            "longer than 7 days, csv otherwise)."
        ),
    ] = None,
    tariff: Annotated[
        str | None,
        typer.Option(
            help="The home's tariff: a preset (ontario-tou, ontario-ulo, boptest-constant, "
            "boptest-dynamic), constant:PRICE, dayahead:FILE.csv or a tariff FILE.toml. A "
            "tariff, PV, a battery or events add the home around the unit: its bill, CO2 and "
            "grid KPIs, and the price-aware controllers; overrides [tariff] of --config."
        ),
    ] = None,
    pv: Annotated[
        str | None, typer.Option(help="Rooftop PV: KWP[:TILT[:AZIMUTH]], e.g. 5:30:180.")
    ] = None,
    battery: Annotated[
        str | None, typer.Option(help="Home battery: CAPACITY_KWH[:POWER_KW], e.g. 10:5.")
    ] = None,
    objective: Annotated[
        str | None,
        typer.Option(
            help="What the grid-aware controllers minimise: cost (the default with a tariff), "
            "co2, energy, or weights such as cost:0.7,co2:0.3."
        ),
    ] = None,
    events: Annotated[
        Path | None,
        typer.Option(
            help="Demand-response events: a CSV of start, end, kind (shed/shift), price, "
            "power_cap_kw, notice_h."
        ),
    ] = None,
    base_load: Annotated[
        str | None,
        typer.Option(
            help="The household's base load in a home: h25 (BDEW's H25 profile at 3500 kWh a "
            "year, the default), h25:KWH, none or a time,power FILE.csv."
        ),
    ] = None,
    repeat_weather: Annotated[
        bool,
        typer.Option(
            help="Let a period longer than the weather's year repeat it (without it, an error)."
        ),
    ] = False,
    modes: Annotated[
        str | None,
        typer.Option(
            help="The unit's modes: cool, heat or heat,cool (default: [changeover] modes of "
            "--config, else what the period calls for: heating where a day's mean is below "
            "12 °C, cooling where one is above 18 °C)."
        ),
    ] = None,
):
    """The study's comparison in one command: identify, run every controller, report.

    Writes kpis.json, kpis.csv, timeseries/<id>.csv, PNG figures and report.html to --out;
    a period longer than 7 days (a season: --start 06-01 --days 122) adds its month-by-month
    KPIs, weekly savings and season figures.
    """
    from hvaclab.plant.refrigerant import prefetch

    # A first run's refrigerant tables (the default unit's) are built on another core while
    # the modules below import and the inputs are read.
    prefetch()
    from hvaclab import progress
    from hvaclab.bench.benchmark import run_benchmark
    from hvaclab.bench.config import BenchmarkConfig, load_config
    from hvaclab.bench.sensitivity import ranking_sensitivity
    from hvaclab.comfort import comfort_definition, heating_definition
    from hvaclab.control import spec
    from hvaclab.control.changeover import check_modes
    from hvaclab.control.registry import check_settings
    from hvaclab.design import store
    from hvaclab.parallel import Background
    from hvaclab.plant.house import HouseParams, house_preset
    from hvaclab.ranges import check_resample, check_step, check_warmup
    from hvaclab.report.files import EarlyFiles, start_figure_worker, write_benchmark
    from hvaclab.sim.forecast import ForecastSpec
    from hvaclab.weather import load_weather

    # Every input is checked before any work starts or any file is written.
    out_dir = out_path(out, "benchmark")
    settings = load_config(config) if config is not None else BenchmarkConfig()
    settings = _with_home(settings, tariff, pv, battery, objective, events, base_load)
    ids = parse_controllers(controllers, home=settings.home() is not None)
    for cid in ids:  # names and values of every controller's settings, before any work
        check_settings(cid, settings.controllers.get(cid, {}))
    if comfort is not None:
        settings = dataclasses.replace(settings, band=comfort_definition(comfort),
                                       heating_band=heating_definition(comfort))  # fmt: skip
    if modes is not None:
        settings = dataclasses.replace(settings, modes=check_modes(modes, "--modes"))
    if house is not None:
        settings = dataclasses.replace(settings, house=house_preset(house))
    from hvaclab.bench import season

    hours = season.season_hours(days, hours)
    source = load_weather(weather)
    wx = source.select(start, 48.0 if hours is None else hours, repeat=repeat_weather)
    long_run = season.is_long(wx.duration / 3600.0)
    step = _seconds(resample, "--resample") if resample is not None else None
    if step is None:
        step = season.default_resample(wx.duration / 3600.0)
    if timeseries is not None and timeseries not in ("csv", "parquet"):
        raise ConfigError(f"--timeseries {timeseries!r}: expected csv or parquet")
    ts_format = timeseries or ("parquet" if long_run else "csv")
    check_step(dt, wx.duration)
    if step is not None:
        check_resample(step, dt)
    check_warmup(warmup, dt)  # --warmup checked before any work
    scenario = settings.scenario(wx, dt=dt, warmup_hours=warmup, warmup_source=source,
                                 forecast=ForecastSpec.parse(forecast), seed=seed)  # fmt: skip
    _ = scenario.warmup_weather  # the warm-up's weather, checked before any work
    from hvaclab.design.seasons import check_season

    check_season(scenario.plant_weather, scenario.modes, "the benchmark's period")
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
        loaded = model_design(model, users[0])
        given[loaded.name] = loaded
    output = open_output(out_dir, "benchmark")  # a folder that cannot be written: an error now
    repeated_year_warning(source, wx)
    from hvaclab.plant.warmup import compile_kernel, kernel_cached

    # A first run: the plant's kernel compiled while the refrigerant tables are built.
    first_run = not kernel_cached()
    if first_run:
        compile_kernel(settings.heat_pump, settings.house, dt)

    # matplotlib imported here, before the figure worker forks: it inherits it, and this
    # process draws too at the end (the comparison, the last of the worker's queue).
    start_figure_worker()
    with (contextlib.closing(output), store.using(),
          Background(initializer=start_figure_worker) as pool):  # fmt: skip
        # Figures and time series are drawn and written by forked workers as their data
        # come, while the next design or controller runs here.
        early = EarlyFiles(output.staging, pool, band=settings.band, warmup_hours=warmup,
                           timeseries_format=ts_format)  # fmt: skip
        early.weather(wx)
        t0 = time.perf_counter()
        ahead = _compile_ahead(scenario, ids, settings.controllers) if first_run else None
        designs = dict.fromkeys(spec(c).design for c in ids if spec(c).design is not None)
        # What runs, in run_benchmark's order: the bar says which one is running now.
        stages = ["building the plant, identifying the study's models",
                  *(f"designing {name} on the plant" for name in designs if name not in given),
                  *(f"running {cid}" for cid in ids)]  # fmt: skip
        log.info("benchmark: started (%d controllers)", len(ids))
        with progress.task(f"benchmark: {stages[0]}", total=len(stages)) as bar:
            upcoming = iter(stages[1:])

            def tick(label):
                log.info("benchmark: %s done", label)
                bar.advance()
                stage = next(upcoming, "the KPIs")
                bar.update(f"benchmark: {stage}")
                if ahead is not None and stage.startswith("running "):
                    # The runs need the loop it compiles: waiting beats compiling it twice.
                    ahead.join(timeout=30.0)

            result = run_benchmark(
                scenario, ids, settings=settings.controllers, progress=tick, designs=given,
                resample_step=step, on_study=lambda study: early.identification(study, wx),
                on_run=early.run,
            )  # fmt: skip
            table = None
            ran = [c for c in ids if c in result.runs]
        if sensitivity and ran:
            from hvaclab.bench.sensitivity import BANDS

            with progress.task("sensitivity: the benchmark under each band",
                               total=len(BANDS)) as bar:  # fmt: skip
                table = ranking_sensitivity(
                    scenario, ran, max_discomfort=max_discomfort, designs=result.designs,
                    settings=settings.controllers, progress=bar,
                )  # fmt: skip
        compute = time.perf_counter() - t0
        if ahead is not None:  # done long before, as a rule; never waited for, never left
            if ahead.is_alive():
                ahead.terminate()
            ahead.join()
        preset = house or ("default" if settings.house == HouseParams() else None)
        with progress.task("benchmark: writing the report, figures and time series"):
            write_benchmark(
                result, output, max_discomfort=max_discomfort, sensitivity=table,
                started=started(), compute_time=compute, command_line=RUN["command_line"],
                weather_source=weather, house_preset=preset, timeseries_format=ts_format,
                early=early,
            )  # fmt: skip
    wall = time.perf_counter() - started()
    console = _print_benchmark(result, out_dir, wall, max_discomfort, compute)
    fail_if(result.failures, console, "controller(s)")


def _compile_ahead(scenario, ids, settings):
    """
    On a first run, the classical controllers' compiled loop compiled on another core.

    With numba's cache empty (a fresh clone; the caller checks), compiling the kernels costs
    seconds each time a run first needs one: the plant's (compiled ahead while the refrigerant
    tables are built, :mod:`hvaclab.plant.warmup`), the closed loop's for the first classical
    controller. A forked process runs the classical controllers (the plant built here first:
    its map is shared) while this one identifies the models and designs the MPCs, and numba's
    cache hands this process the loop already compiled when its runs come. The runs' results
    are dropped; nothing else changes. With one core or no ``fork`` it does nothing.

    Returns
    -------
    multiprocessing.Process or None
        The process, to be joined (or ended) when the runs are done.
    """
    import multiprocessing

    from hvaclab.control import spec
    from hvaclab.parallel import workers_available
    from hvaclab.plant import kernel

    classical = [cid for cid in ids if spec(cid).design is None]
    if not (classical and kernel.AVAILABLE and workers_available() >= 2):
        return None
    if "fork" not in multiprocessing.get_all_start_methods():  # pragma: no cover - Linux
        return None
    plant = scenario.plant()  # the performance map built here, where the benchmark finds it
    process = multiprocessing.get_context("fork").Process(
        target=_run_classical, args=(scenario, classical, settings, plant), daemon=True
    )
    process.start()
    return process


def _run_classical(scenario, ids, settings, plant) -> None:
    """Run each classical controller once (:func:`_compile_ahead`'s forked process)."""
    import signal

    from hvaclab.bench.case import run_case

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the command's: it ends this process

    for cid in ids:
        try:
            run_case(scenario, cid, settings=settings.get(cid), plant=plant)
        except Exception:  # the benchmark's own run reports any error
            continue


def _with_home(settings, tariff, pv, battery, objective, events, base_load):
    """The settings with the home's command-line options in place of the config's."""
    from hvaclab.home.base_load import parse_base_load
    from hvaclab.home.battery import parse_battery
    from hvaclab.home.events import read_events
    from hvaclab.home.objective import parse_objective
    from hvaclab.home.pv import parse_pv
    from hvaclab.home.tariff import parse_tariff

    changes: dict[str, object] = {}
    if tariff is not None:
        changes["tariff"] = parse_tariff(tariff)
    if pv is not None:
        changes["pv"] = parse_pv(pv)
    if battery is not None:
        changes["battery"] = parse_battery(battery)
    if events is not None:
        changes["events"] = read_events(events)
    if base_load is not None:
        changes["base_load"] = parse_base_load(base_load)
    if objective is not None:
        changes["objective"] = parse_objective(objective)
    settings = dataclasses.replace(settings, **changes)
    if settings.home() is None and (objective is not None or base_load is not None):
        raise ConfigError(
            "--objective and --base-load need a home: give --tariff, --pv, --battery or --events"
        )
    return settings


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


def _print_benchmark(result, out_dir: Path, wall: float, max_discomfort: float, compute: float):
    from rich.table import Table
    from rich.text import Text

    from hvaclab.bench.ranking import LIMIT_HOURS, draws, recommend

    table_data = result.kpi_table()
    limit = result.comfort_limit(max_discomfort)
    best = recommend(table_data, limit)
    wx = result.weather
    band = result.band.label
    title = (
        f"hvaclab benchmark: {wx.name}, {wx.duration / 3600:g} h after a "
        f"{result.warmup_hours:g} h warm-up ({result.warmup_weather}); comfort {band}"
    )
    table = Table(title=Text(title))
    free = result.free_floating
    cold_alone = result.discounted  # then a controller's "own" discomfort differs
    heats = result.scenario.heats
    columns = (
        ("controller", None), ("energy [kWh]", "energy_elec"),
        *((("heating [kWh]", "energy_elec_heat"), ("COP heat", "cop_heat")) if heats else ()),
        *((("COP cool", "cop_cool"),) if heats and result.scenario.cools else ()),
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
    console = make_console()
    console.print(table)
    counted = ""
    if free is not None and cold_alone:
        side, own, unit = (
            ("above", free.discomfort_hot, "heating") if result.modes == ("heat",)
            else ("below", free.discomfort_cold, "cooling")
        )  # fmt: skip
        counted = (
            f" of its own ({side} the band: beyond the {own:.1f} K h of the house without {unit})"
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
    for name, verdict in result.season_verdicts(max_discomfort).items():
        console.print(
            Text(f"{name}: {verdict['recommended'] or 'none'} recommended (least energy with "
                 f"discomfort <= {verdict['limit']:.3g} K h over {verdict['days']:.3g} days)")
        )  # fmt: skip

    def origin(rec):
        where = "on this plant" if rec["designed_on_simulated_plant"] else rec["source"]
        return where + (", read from the design store" if rec.get("stored") else "")

    designed = ", ".join(f"{name} ({origin(rec)})" for name, rec in result.models().items())
    if designed:
        console.print(Text(f"models: {designed}"))
    if result.home_kpis:
        console.print(_home_table(result))
    console.print(Text(result.identification_note()))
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


def _home_table(result):
    """The home's table: the bill, CO2, the grid and the self-consumption per controller."""
    from rich.table import Table
    from rich.text import Text

    home = result.home
    tariff = home.tariff
    currency = tariff.currency if tariff is not None else "-"
    title = f"the home: tariff {tariff.name if tariff else 'none'}"
    title += f", PV {home.pv.kwp:g} kWp" if home.pv else ""
    title += f", battery {home.battery.capacity:g} kWh" if home.battery else ""
    title += f"; objective {home.objective.label}" if home.objective else ""
    table = Table(title=Text(title))
    columns = (
        ("controller", None), (f"cost [{currency}]", "cost"), ("import [kWh]", "energy_import"),
        ("export [kWh]", "energy_export"), ("CO2 [kg]", "co2"),
        ("self-cons. [%]", "self_consumption"), ("self-suff. [%]", "self_sufficiency"),
        ("peak [kW]", "peak_import_15min"),
    )  # fmt: skip
    for name, _ in columns:
        table.add_column(Text(name), justify="right", no_wrap=name == "controller")
    for cid, k in result.home_kpis.items():
        row = k.to_dict()
        table.add_row(Text(cid), *(Text(f"{row[key]:.2f}") for _, key in columns[1:]))
    return table


def parse_controllers(text: str | None, home: bool = False) -> tuple[str, ...]:
    """
    ``"id1,id2"`` -> ids, checked against the registry.

    The default is the benchmark's (:func:`~hvaclab.bench.benchmark.default_controllers`): with
    a home (``home``), the price-aware controllers too.
    """
    from hvaclab.bench.benchmark import default_controllers
    from hvaclab.control import registered

    if text is None or text.strip() == "":
        return default_controllers(home)
    ids = split_list(text, "--controllers")
    unknown = [i for i in ids if i not in registered()]
    if unknown:
        raise ConfigError(
            f"unknown controller(s) {', '.join(unknown)}; expected ids from "
            f"{', '.join(registered())}"
        )
    if len(set(ids)) != len(ids):
        raise ConfigError(f"controller list {text!r} names an id twice")
    return ids
