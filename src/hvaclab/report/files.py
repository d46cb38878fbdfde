"""
The benchmark's files, written as one unit.

``kpis.json``, ``kpis.csv``, ``timeseries/<id>.csv``, the figures and ``report.html``.

Everything is staged in a private folder inside ``out``, then moved in; ``report.html`` goes
last, so a failure never leaves a fresh-looking report over stale or partial files. A rerun
removes the files of the previous benchmark there that it does not write again (the folder's
manifest, :class:`hvaclab.io.OutputFolder`); a user's other files are left alone.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pandas as pd

from hvaclab import __version__, io
from hvaclab.bench import season
from hvaclab.bench.benchmark import STUDY_SETPOINT, VERDICT_UNITS, BenchmarkResult, study_table_4
from hvaclab.bench.end_state import RUNOUT_HOURS
from hvaclab.bench.kpis import END_STATE_UNITS, KPI_UNITS
from hvaclab.bench.provenance import provenance
from hvaclab.bench.ranking import ACCEPTABLE_DISCOMFORT, draws, recommend
from hvaclab.bench.savings import saving_split
from hvaclab.control import reference_id
from hvaclab.errors import ConfigError
from hvaclab.parallel import Background, fork_map
from hvaclab.report import figures as fig
from hvaclab.report import season_figures, year_figures
from hvaclab.report.home import home_day, plot_home_day
from hvaclab.report.html import render_report
from hvaclab.units import SECONDS_PER_HOUR


def benchmark_provenance(
    result: BenchmarkResult,
    *,
    wall_time: float | None,
    compute_time: float | None = None,
    command_line: str | None = None,
    weather_source: str | None = None,
    house_preset: str | None = None,
) -> dict[str, Any]:
    """The benchmark's :func:`~hvaclab.bench.provenance.provenance` record."""
    scenario = result.scenario
    ident = result.identification
    study = {"structure": f"ARX{ident.selected.label}", "signal": ident.signal,
             "designed_on": result.plant}  # fmt: skip
    if result.identification_stored is not None:
        study["stored"] = result.identification_stored
    return provenance(
        command_line=command_line, weather=result.weather, weather_source=weather_source,
        dt=result.plant.get("dt", float("nan")), house=scenario.house,
        heat_pump=scenario.heat_pump, band=scenario.band, controllers=result.controller_settings,
        models={"identification (study)": study, **result.models()},
        seeds={"forecast": result.seed, "controllers": result.seed},
        wall_time_s=wall_time, compute_time_s=compute_time, house_preset=house_preset,
        warmup={"hours": result.warmup_hours, "weather": result.warmup_weather},
    )  # fmt: skip


def season_payload(
    result: BenchmarkResult, max_discomfort: float = ACCEPTABLE_DISCOMFORT
) -> dict[str, Any] | None:
    """A long run's month-by-month KPIs, weekly savings and seasons for ``kpis.json``.

    None for a short run. ``seasons`` holds the verdict of each season
    (:meth:`BenchmarkResult.season_verdicts`).
    """
    if not result.monthly:
        return None
    reference = reference_id()
    out: dict[str, Any] = {
        "units": dict(season.MONTHLY_UNITS),
        "monthly": {
            cid: table.reset_index().to_dict(orient="records")
            for cid, table in result.monthly.items()
        },
        "weekly_energy": {cid: series.to_dict() for cid, series in result.weekly.items()},
        "seasons": result.season_verdicts(max_discomfort),
        "modes": list(result.modes),
    }
    if reference in result.weekly and len(result.weekly[reference]):
        savings = season.weekly_savings(result.weekly, reference)
        out["weekly_savings"] = {
            "reference": reference,
            "unit": "%",
            "spread": season.savings_spread(savings).to_dict(orient="index"),
        }
    return out


def _home_payload(result: BenchmarkResult) -> dict[str, Any]:
    """``kpis.json``'s record of the home (nothing for the unit alone)."""
    if result.home is None:
        return {}
    return {"home": result.home.describe(), "home_units": result.home_units()}


#: ``kpis.json``'s note on the free-floating house: heating only, cooling only, both.
FREE_FLOATING_NOTES = (
    "the house with the unit off over the period (after the same warm-up): its warm "
    "discomfort no heating-only controller can prevent",
    "the house without cooling over the period (after the same warm-up without cooling): its "
    "cold discomfort no cooling-only controller can prevent",
    "the house with the unit off over the period (after the same warm-up): the unit heats and "
    "cools, so nothing of a controller's discomfort is discounted",
)


def modes_payload(result: BenchmarkResult) -> dict[str, Any]:
    """The modes the unit ran in and, where it heats, both seasons' bands and the changeover."""
    scenario = result.scenario
    if not scenario.heats:
        return {"modes": ["cool"]}
    return {
        "modes": list(scenario.modes),
        "heating_band": scenario.heating_band.to_dict(),
        "cooling_band": scenario.band.to_dict(),
        "changeover": scenario.changeover.to_dict(),
    }


def benchmark_payload(
    result: BenchmarkResult,
    *,
    wall_time: float | None,
    max_discomfort: float = ACCEPTABLE_DISCOMFORT,
    compute_time: float | None = None,
    command_line: str | None = None,
    weather_source: str | None = None,
    house_preset: str | None = None,
) -> dict[str, Any]:
    """What ``kpis.json`` holds.

    Units, KPIs per controller, the failed controllers, the recommendation, the run's settings,
    provenance.
    """
    weather = result.weather
    limit = result.comfort_limit(max_discomfort)
    free = result.free_floating
    return {
        "units": {**KPI_UNITS, **END_STATE_UNITS, **VERDICT_UNITS},
        "controllers": result.kpi_table(),
        "saving_split": _saving_splits(result.kpi_table()),
        "failed": dict(result.failures),
        "recommendation": {
            "controller": recommend(result.kpi_table(), limit),
            "draws": draws(result.kpi_table(), limit),
            "rule": "least end-state-corrected electrical energy among the controllers with at "
            "most limit of discomfort_attributable (all the discomfort above the band, and "
            "below it what lies beyond the free-floating house's); limit = max_discomfort per "
            "48 h of period; draws: within the corrections' uncertainty of it",
            "max_discomfort": max_discomfort,
            "limit": limit,
        },
        "free_floating": None
        if free is None
        else {
            "kpis": free.to_dict(),
            "note": FREE_FLOATING_NOTES[len(result.modes) if result.modes != ("heat",) else 0],
        },
        "weather": weather.name,
        "period": {
            "start": weather.start.isoformat(),
            "hours": weather.duration / SECONDS_PER_HOUR,
        },
        "comfort": result.band.to_dict(),
        "modes": modes_payload(result),
        "warmup": {
            "hours": result.warmup_hours,
            "weather": result.warmup_weather,
            "note": "run with each controller before the period, left out of the KPIs",
        },
        "end_state": {
            "reference": next(iter(result.end_states.values())).reference
            if result.end_states
            else None,
            "note": "heat_stored_end [kWh thermal]: the change of the heat in the house over "
            "the period (end minus start) minus the reference run's change; "
            "energy_end_correction: its worth by run-outs, the run's start and end states each "
            f"continued {RUNOUT_HOURS:g} h under PI + hysteresis over the weather after the "
            "period, the "
            "energy difference of the two minus the reference run's "
            "(hvaclab.bench.end_state); energy_elec_corrected = energy_elec + "
            "energy_end_correction; energy_correction_uncertainty: half the correction's "
            "difference under PI with a variable set-point, plus what the run-outs left "
            "unsettled",
            "runout_weather": result.runout_weather,
            "runouts_met": {cid: end.met for cid, end in result.end_states.items()},
        },
        "season": season_payload(result, max_discomfort),
        "timeseries": {
            "step_s": result.resample_step,
            "note": "written at the plant step"
            if result.resample_step is None
            else "each value the mean over its interval of the plant steps in it (energies "
            "integrate exactly); the KPIs were computed at the plant step",
        },
        **_home_payload(result),
        "forecast": result.forecast,
        "seed": result.seed,
        "plant": result.plant,
        "models": result.models(),
        "hvaclab_version": __version__,
        "wall_time_s": wall_time,
        "compute_time_s": compute_time,
        "provenance": benchmark_provenance(
            result,
            wall_time=wall_time,
            compute_time=compute_time,
            command_line=command_line,
            weather_source=weather_source,
            house_preset=house_preset,
        ),
    }


def _saving_splits(table: dict) -> dict:
    """Each controller's saving against PI + hysteresis, split (:mod:`hvaclab.bench.savings`)."""
    reference = reference_id()
    if reference not in table:
        return {}
    return {
        "reference": reference,
        "note": "saving = delivered_less + better_cop [kWh], and in percent of the reference's",
        "controllers": {cid: saving_split(table[reference], k) for cid, k in table.items()},
    }


def write_benchmark(
    result: BenchmarkResult,
    out: str | Path | io.OutputFolder,
    *,
    wall_time: float | None = None,
    max_discomfort: float = ACCEPTABLE_DISCOMFORT,
    sensitivity=None,
    started: float | None = None,
    compute_time: float | None = None,
    command_line: str | None = None,
    weather_source: str | None = None,
    house_preset: str | None = None,
    timeseries_format: str = "csv",
    early: EarlyFiles | None = None,
) -> list[Path]:
    """
    Write a benchmark's files into ``out`` (created if needed), atomically as a unit.

    Parameters
    ----------
    result : BenchmarkResult
    out : path-like or OutputFolder
        Output folder (an :class:`~hvaclab.io.OutputFolder` already opened by the caller,
        which checked it before any work). Files of an earlier benchmark there that this one
        does not write again are removed (its manifest); other files are left alone.
    wall_time : float, optional
        Seconds the benchmark took (shown in the report and ``kpis.json``); with ``started``,
        measured instead from ``started`` to the files written. [s]
    max_discomfort : float, default 0.5
        The recommendation's comfort limit per 48 h of period
        (:meth:`~hvaclab.bench.benchmark.BenchmarkResult.comfort_limit`). [K h]
    sensitivity : Sensitivity, optional
        The ranking-sensitivity tables (written as ``sensitivity.csv`` and shown in the report).
    started : float, optional
        ``time.perf_counter()`` when the command started. [s]
    compute_time : float, optional
        Seconds of the designs and runs alone. [s]
    command_line, weather_source, house_preset : str, optional
        Recorded in the provenance.
    timeseries_format : {"csv", "parquet"}, default "csv"
        Format of ``timeseries/<id>``.
    early : EarlyFiles, optional
        The files already started while the benchmark ran, in the staging folder of ``out``
        (then the :class:`~hvaclab.io.OutputFolder` they were started in); the others are
        written here by forked workers, and every one is waited for before the commit.

    Returns
    -------
    list of Path
        The files written, ``report.html`` last.
    """
    started_in = out.staging if isinstance(out, io.OutputFolder) else None
    if early is not None and early.staging != started_in:
        raise ValueError(
            f"the early files were started in {early.staging}: pass the OutputFolder whose "
            "staging folder that is"
        )
    folder = out if isinstance(out, io.OutputFolder) else io.OutputFolder(out, "benchmark")
    if folder.staging == folder.out:
        folder.open()
    staging = folder.staging
    try:
        table = pd.DataFrame(result.kpi_table()).T.rename_axis("controller")
        io.write_frame_csv(staging / "kpis.csv", table)
        if sensitivity is not None:
            io.write_frame_csv(staging / "sensitivity.csv", sensitivity.table)
            io.write_frame_csv(staging / "sensitivity_recommended.csv", sensitivity.recommended)
        (staging / "timeseries").mkdir(exist_ok=True)
        tests = {cid: result.test_run(cid) for cid in result.runs}  # the warm-up left out
        band = result.band
        if timeseries_format not in ("csv", "parquet"):
            raise ConfigError(f"timeseries format {timeseries_format!r}: csv or parquet")
        jobs = weather_job(staging, result.weather)
        jobs.update(
            identification_job(staging, result.identification, result.weather, result.warmup_hours)
        )
        if tests:
            limit = result.comfort_limit(max_discomfort)
            comparison = functools.partial(
                fig.plot_comparison, tests, result.kpi_table(), STUDY_SETPOINT, band=band,
                recommended=recommend(result.kpi_table(), limit), limit=limit,
            )  # fmt: skip
            jobs[staging / "comparison.png"] = functools.partial(_save_plot, comparison)
        for cid, run in tests.items():
            jobs.update(run_jobs(staging, cid, run, band, timeseries_format))
        if result.home_kpis and tests:
            reference = reference_id() if reference_id() in tests else next(iter(tests))
            day = home_day(tests[reference])
            jobs[staging / "home_day.png"] = functools.partial(
                _save_plot,
                functools.partial(plot_home_day, tests, day, band, result.weather.start),
            )
        if result.monthly:
            jobs.update(_season_jobs(result, tests, staging))
        if early is None:
            write_files(jobs)
        else:  # the files the benchmark started while it ran are not written twice
            # The others need every run: forked workers inherit them (a season's would cost
            # hundreds of MB pickled to the background worker) while it ends its queue.
            write_files({path: job for path, job in jobs.items() if path not in early.paths})
            # This process takes the last of that queue too, but not a season's jobs: it holds
            # every run already, and the worker has the season-long series it needs.
            early.pool.wait(here=not result.monthly)
        pngs = {p.stem: p.read_bytes() for p in jobs if p.suffix == ".png"}
        if started is not None:
            wall_time = time.perf_counter() - started
        payload = benchmark_payload(
            result, wall_time=wall_time, max_discomfort=max_discomfort,
            compute_time=compute_time, command_line=command_line,
            weather_source=weather_source, house_preset=house_preset,
        )  # fmt: skip
        io.write_json(staging / "kpis.json", payload)
        page = render_report(
            result, pngs, wall_time=wall_time, version=__version__, study_table=study_table_4(),
            max_discomfort=max_discomfort, sensitivity=sensitivity,
            provenance=payload["provenance"], compute_time=compute_time,
        )  # fmt: skip
        io.write_atomic(staging / "report.html", page)
        return folder.commit(last="report.html")
    finally:
        try:
            if early is not None:  # no job may still be writing into the staging folder
                early.pool.stop()
        finally:
            folder.close()


def weather_job(staging: Path, weather) -> dict[Path, Callable[[Path], Any]]:
    """``weather.png``'s job."""
    return {staging / "weather.png": functools.partial(
        _save_plot, functools.partial(fig.plot_weather, weather))}  # fmt: skip


def identification_job(
    staging: Path, study, weather, warmup_hours: float
) -> dict[Path, Callable[[Path], Any]]:
    """``identification.png``'s job: the study's identification run.

    On the clock of the period with its warm-up.
    """
    start = weather.start - pd.Timedelta(hours=warmup_hours)
    plot = functools.partial(fig.plot_identification_data, study.data, start=start,
                             warmup_hours=warmup_hours)  # fmt: skip
    return {staging / "identification.png": functools.partial(_save_plot, plot)}


def run_jobs(
    staging: Path, cid: str, test, band, timeseries_format: str
) -> dict[Path, Callable[[Path], Any]]:
    """One controller's figure (``run-<id>.png``) and time series (``timeseries/<id>``).

    From its run over the test window.
    """
    writer = io.write_frame_csv if timeseries_format == "csv" else io.write_parquet
    return {  # the figure drawn on the worker's figure of the previous run (same file)
        staging / f"run-{cid}.png": functools.partial(
            fig.save_run_figure, test.plant, band=band, title=cid
        ),
        # The run, not its joined frame: pickled with the figure's job (one pickle holds the
        # plant series once), the join made where the file is written.
        staging / "timeseries" / f"{cid}.{timeseries_format}": functools.partial(
            _write_series, writer, test
        ),
    }


def _write_series(writer: Callable[..., Any], run, path: Path) -> None:
    writer(path, frame=run.timeseries)


def _write_each(jobs: dict[Path, Callable[[Path], Any]]) -> None:
    for path, job in jobs.items():
        job(path)


def start_figure_worker() -> None:
    """A figure worker's start (:class:`~hvaclab.parallel.Background`'s ``initializer``).

    matplotlib is imported once, while the benchmark still runs.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot


class EarlyFiles:
    """
    A benchmark's files that need only part of it, started as their data come.

    They are written while the rest still runs: the weather and identification figures, and each
    controller's figure and time series as its run ends. :func:`write_benchmark` then writes the
    others and waits for all.

    Parameters
    ----------
    staging : Path
        The output folder's staging folder (:attr:`hvaclab.io.OutputFolder.staging`).
    pool : Background
        Where the jobs run (:class:`hvaclab.parallel.Background`).
    band : ComfortBand
        Shaded on the run figures.
    warmup_hours : float
        The warm-up left out of each run's files. [h]
    timeseries_format : {"csv", "parquet"}

    Notes
    -----
    A run resampled for a long period (``resample_step``) is passed as it is kept, so the files
    are those :func:`write_benchmark` alone would write.
    """

    def __init__(self, staging: Path, pool: Background, *, band, warmup_hours: float,
                 timeseries_format: str = "csv"):  # fmt: skip
        if timeseries_format not in ("csv", "parquet"):
            raise ConfigError(f"timeseries format {timeseries_format!r}: csv or parquet")
        self.staging, self.pool, self.band = Path(staging), pool, band
        self.warmup_hours, self.timeseries_format = warmup_hours, timeseries_format
        self.paths: set[Path] = set()
        (self.staging / "timeseries").mkdir(exist_ok=True)

    def _submit(self, jobs: dict[Path, Callable[[Path], Any]]) -> None:
        for path, job in jobs.items():
            self.pool.submit(job, path)
            self.paths.add(path)

    def weather(self, weather) -> None:
        """The period's weather (``weather.png``)."""
        self._submit(weather_job(self.staging, weather))

    def identification(self, study, weather) -> None:
        """The study's identification run (``identification.png``)."""
        self._submit(identification_job(self.staging, study, weather, self.warmup_hours))

    def run(self, cid: str, run) -> None:
        """A controller's run, warm-up included, as :class:`BenchmarkResult` keeps it."""
        test = run.since(self.warmup_hours * SECONDS_PER_HOUR)
        jobs = run_jobs(self.staging, cid, test, self.band, self.timeseries_format)
        # One job for both files: pickled at submission, a queued job holds its data; a year's
        # run is tens of MB, once and not once per file.
        self.pool.submit(_write_each, jobs)
        self.paths.update(jobs)


def _season_jobs(result: BenchmarkResult, tests: dict, staging: Path) -> dict[Path, Callable]:
    """A long run's extra files: ``monthly.csv``, ``weekly.csv`` and three figures."""
    monthly_figure = (
        year_figures.plot_monthly_energy_by_mode if result.scenario.heats
        else season_figures.plot_monthly_energy
    )  # fmt: skip
    monthly = pd.concat(result.monthly, names=["controller"])
    weekly = pd.DataFrame(result.weekly).rename_axis("week")
    jobs: dict[Path, Callable[[Path], Any]] = {
        staging / "monthly.csv": functools.partial(io.write_frame_csv, frame=monthly),
        staging / "weekly.csv": functools.partial(io.write_frame_csv, frame=weekly),
        staging / "monthly.png": functools.partial(
            _save_plot, functools.partial(monthly_figure, result.monthly)
        ),
        staging / "carpet.png": functools.partial(
            _save_plot,
            functools.partial(
                season_figures.plot_carpet,
                {cid: run.plant.timeseries for cid, run in tests.items()},
                result.weather.start,
                result.band,
            ),
        ),
    }
    reference = reference_id()
    if reference in result.weekly and len(result.weekly[reference]):
        savings = season.weekly_savings(result.weekly, reference)
        jobs[staging / "weekly-savings.png"] = functools.partial(
            _save_plot, functools.partial(season_figures.plot_weekly_savings, savings, reference)
        )
    return jobs


def _save_plot(make_plot: Callable[[], Any], path: Path) -> None:
    fig.save_figure(make_plot(), path)


def write_files(jobs: dict[Path, Callable[[Path], Any]], workers: int | None = None) -> None:
    """
    Write files, each by its own job (``job(path)``), on all the machine's cores.

    They run by :func:`hvaclab.parallel.fork_map`: forked workers inherit the data; serial where
    ``fork`` is missing. The first job that fails raises its error here once every job has ended.

    Parameters
    ----------
    jobs : dict
        Destination path to a callable that writes it.
    workers : int, optional
        Worker processes (default: the cores available, at most one per job).
    """
    fork_map(lambda path: jobs[path](path), list(jobs), workers)
