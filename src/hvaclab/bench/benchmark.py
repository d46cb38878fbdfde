"""
The benchmark: design the control models, run every controller, compute their KPIs.

The models are designed on the plant, and every controller runs on the same weather.

Which controllers need which model is the registry's business (:attr:`ControllerSpec.design`):
the benchmark designs each named design once on the simulated plant and hands it to every
controller that names it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from hvaclab.bench import season
from hvaclab.bench.case import run_case
from hvaclab.bench.end_state import EndState, RunOuts, end_state_corrections
from hvaclab.bench.kpis import KPI_UNITS, Kpis, kpis
from hvaclab.bench.parts import LongRunParts, open_loop_in_parts
from hvaclab.bench.provenance import model_order
from hvaclab.bench.ranking import ACCEPTABLE_DISCOMFORT, comfort_limit, recommend
from hvaclab.comfort import ComfortBand
from hvaclab.control import reference_id, registered, spec, specs
from hvaclab.control.registry import check_settings
from hvaclab.design import Design, cached_design, identification, plant_fingerprint, store
from hvaclab.design.builder import design_jobs, is_year_round, remember
from hvaclab.design.experiments import MAX_HOURS as EXPERIMENT_MAX_HOURS
from hvaclab.design.experiments import MIN_HOURS as DESIGN_MIN_HOURS
from hvaclab.design.experiments import STUDY_SIGNAL
from hvaclab.design.records import design_key
from hvaclab.errors import ConfigError
from hvaclab.home.home import Home
from hvaclab.home.meter import HOME_KPI_UNITS, HomeKpis
from hvaclab.ident.pipeline import IdentificationResult
from hvaclab.parallel import fork_map
from hvaclab.plant.result import PlantResult
from hvaclab.ranges import check_resample
from hvaclab.sim import ClosedLoopResult
from hvaclab.sim.scenario import Scenario
from hvaclab.units import SECONDS_PER_HOUR
from hvaclab.weather import Weather

#: Shortest benchmark period: the identification runs need several command levels. [h]
MIN_HOURS = DESIGN_MIN_HOURS
#: The study's set-point: the reference of the comparison figure's temperature error. [°C]
STUDY_SETPOINT = 26.0


def default_controllers(home: bool = False) -> tuple[str, ...]:
    """
    The controllers a benchmark runs by default: the study's six, then hvaclab's own.

    Parameters
    ----------
    home : bool, default False
        Whether the scenario has a home: then the controllers for price-, PV- and grid-aware
        control (:attr:`~hvaclab.control.ControllerSpec.extra`) too.
    """
    return tuple(cid for cid in registered() if home or not spec(cid).extra)


def study_table_4() -> dict[str, tuple[float, float, float]]:
    """The study's Table 4 by controller id (mean power [kW], indoor [°C], cooling [kW])."""
    return {s.id: s.study_table_4 for s in specs() if s.study_table_4 is not None}


@dataclass(frozen=True)
class BenchmarkResult:
    """Everything the benchmark computed."""

    runs: dict[str, ClosedLoopResult]
    """The closed-loop run per controller id."""
    kpis: dict[str, Kpis]
    """KPIs per controller id."""
    identification: IdentificationResult
    """The study's identification (step excitation) on the simulated plant."""
    scenario: Scenario
    """Weather, house, unit, band, step, warm-up, forecast and seed."""
    designs: dict[str, Design] = field(default_factory=dict)
    """The designs the model-based controllers were built from, by design name."""
    plant: dict[str, Any] = field(default_factory=dict)
    """:func:`~hvaclab.design.plant_fingerprint` of the simulated plant (warm-up included)."""
    end_states: dict[str, EndState] = field(default_factory=dict)
    """Heat left in the house at the end relative to the reference run, its worth by the
    run-outs (:mod:`hvaclab.bench.end_state`) and the corrected energy, per controller id."""
    failures: dict[str, str] = field(default_factory=dict)
    """Controllers whose design or run failed, with the error (they have no KPIs; the command
    exits with status 1)."""
    controller_settings: dict[str, dict[str, Any]] = field(default_factory=dict)
    """Each controller's effective settings
    (:func:`~hvaclab.bench.provenance.controller_settings`)."""
    monthly: dict[str, pd.DataFrame] = field(default_factory=dict)
    """A long run's KPIs month by month, per controller id
    (:func:`~hvaclab.bench.season.monthly`); empty for runs of
    :data:`~hvaclab.bench.season.LONG_RUN_HOURS` or less."""
    weekly: dict[str, pd.Series] = field(default_factory=dict)
    """A long run's electrical energy per whole week, per controller id. [kWh]"""
    resample_step: float | None = None
    """The interval :attr:`runs` were resampled to after their KPIs (None: the plant step). [s]"""
    free_floating: Kpis | None = None
    """The house without cooling over the test window (after the same warm-up without
    cooling), scored on the band: the cold discomfort no cooling-only controller can prevent
    (:meth:`kpi_table`'s ``discomfort_attributable``; for a heating-only unit the warm
    discomfort; where the unit heats and cools, nothing is discounted)."""
    runout_weather: str = ""
    """The end-state run-outs' weather: ``"following data"`` or ``"last day repeated"``
    (:func:`~hvaclab.weather.core.with_runout`)."""
    free_floating_run: PlantResult | None = None
    """That run over the test window (resampled as :attr:`runs`), for re-scoring on other
    bands."""
    home_kpis: dict[str, HomeKpis] = field(default_factory=dict)
    """The home's KPIs per controller id (the bill, CO2, grid exchange, self-consumption),
    when the scenario has a home (:attr:`Scenario.home`)."""
    identification_stored: str | None = None
    """The file of the design store the study's identification was read from (an earlier
    command's on this plant, by the same code: :mod:`hvaclab.design.store`); None: run here."""

    @property
    def home(self) -> Home | None:
        """The scenario's home (None: the unit alone)."""
        return self.scenario.home

    @property
    def weather(self) -> Weather:
        """The period (the scenario's weather)."""
        return self.scenario.weather

    def identification_note(self) -> str:
        """
        The study's identification in one line: its structure and the data it ran on.

        Beside what ``hvaclab identify`` runs on, since the two differ: the benchmark
        identifies on its plant, warm-up included.

        Returns
        -------
        str
            E.g. ``"identification (steps excitation): ARX(3,3,0) on the plant's 48 h after
            its 24 h warm-up (run, not recorded); hvaclab identify runs on the bundled 48 h
            without it (--warmup 24: this one)"``.
        """
        ident = self.identification
        period = self.weather.duration / SECONDS_PER_HOUR
        data = min(period, EXPERIMENT_MAX_HOURS)  # a long run's experiment: its first 14 days
        text = f"identification ({ident.signal} excitation): ARX{ident.selected.label} on the "
        text += f"plant's {period:g} h" if data >= period else f"plant's first {data:g} h"
        if self.warmup_hours:
            text += f" after its {self.warmup_hours:g} h warm-up (run, not recorded)"
        if self.identification_stored is not None:
            text += ", read from the design store"
        scenario = self.scenario
        default = Scenario(warmup_hours=scenario.warmup_hours)
        if scenario.plant_fingerprint() == default.plant_fingerprint() and self.warmup_hours:
            # hvaclab identify's plant: the bundled 48 h, with --warmup before it.
            text += (
                f"; hvaclab identify runs on the bundled 48 h without it (--warmup "
                f"{self.warmup_hours:g}: this one)"
            )
        return text

    @property
    def band(self) -> ComfortBand:
        """The comfort band of the KPIs (:attr:`Scenario.score_band`)."""
        return self.scenario.score_band

    @property
    def modes(self) -> tuple[str, ...]:
        """The modes the unit ran in (the scenario's)."""
        return self.scenario.modes

    @property
    def forecast(self) -> str:
        """The forecast's spelling (``perfect``, ``persistence``, ``noisy:RMSE``)."""
        return self.scenario.forecast.label

    @property
    def seed(self) -> int:
        """Seed of the controllers and of the forecast errors."""
        return self.scenario.seed

    @property
    def warmup_hours(self) -> float:
        """Warm-up run before the test window with the same controller, outside the KPIs [h]."""
        return self.scenario.warmup_hours

    @property
    def warmup_weather(self) -> str:
        """Where the warm-up's weather came from.

        One of ``"preceding data"``, ``"first day repeated"`` or ``"none"``.
        """
        return self.scenario.warmup_weather

    def recommend(self, max_discomfort: float = ACCEPTABLE_DISCOMFORT) -> str | None:
        """
        The recommended controller, or None if no controller is within the comfort limit.

        It is the one with the least corrected energy among those within ``max_discomfort`` of
        their own discomfort per 48 h of period (:func:`~hvaclab.bench.ranking.recommend`).

        Parameters
        ----------
        max_discomfort : float, default 0.5
            The limit per 48 h of period (in proportion for other lengths). [K h]
        """
        return recommend(self.kpi_table(), self.comfort_limit(max_discomfort))

    def kpi_frame(self) -> pd.DataFrame:
        """:meth:`kpi_table` as a DataFrame: a row per controller, a column per KPI.

        The units are in ``frame.attrs["units"]``.
        """
        table = self.kpi_table()
        frame = pd.DataFrame.from_dict(table, orient="index")
        frame.index.name = "controller"
        units = KPI_UNITS | VERDICT_UNITS | self.home_units()
        frame.attrs["units"] = {c: units.get(c, "") for c in frame}
        return frame

    def home_units(self) -> dict[str, str]:
        """Units of the home's KPIs, the tariff's currency in place of ``currency``."""
        if not self.home_kpis:
            return {}
        home = self.home
        currency = home.tariff.currency if home is not None and home.tariff else "currency"
        return {k: u.replace("currency", currency) for k, u in HOME_KPI_UNITS.items()}

    def to_pandas(self) -> pd.DataFrame:
        """The KPI table as a DataFrame (:meth:`kpi_frame`)."""
        return self.kpi_frame()

    def plot(self, ax=None, max_discomfort: float = ACCEPTABLE_DISCOMFORT):
        """The benchmark's comparison figure: temperatures, energy and discomfort per controller.

        As the verdict counts them (the recommended controller and the limit of
        ``max_discomfort`` per 48 h marked); returns the Axes
        (:func:`hvaclab.report.figures.plot_comparison`).
        """
        from hvaclab.report.figures import plot_comparison

        tests = {cid: self.test_run(cid) for cid in self.runs}
        limit = self.comfort_limit(max_discomfort)
        return plot_comparison(
            tests, self.kpi_table(), STUDY_SETPOINT, ax=ax, band=self.band,
            recommended=recommend(self.kpi_table(), limit), limit=limit,
        )  # fmt: skip

    def test_run(self, cid: str) -> ClosedLoopResult:
        """A controller's run over the test window (the warm-up left out, times from its start)."""
        return self.runs[cid].since(self.warmup_hours * SECONDS_PER_HOUR)

    def kpi_table(self) -> dict[str, dict[str, float]]:
        """KPIs per controller id as plain dicts (for JSON, CSV and the report).

        They include the end-state correction's ``energy_elec_corrected`` and its uncertainty, and
        the discomfort the ranking counts (``discomfort_attributable``,
        :func:`attributable_discomfort`).
        """
        out = {}
        free = self.free_floating
        for cid, k in self.kpis.items():
            row: dict[str, float] = k.to_dict()
            if free is not None and len(self.modes) == 1:
                row["discomfort_attributable"] = own_discomfort(
                    k.discomfort_hot, k.discomfort_cold, free, self.modes[0]
                )
            end = self.end_states.get(cid)
            if end is not None:
                row["heat_stored_end"] = end.heat_stored
                row["energy_end_correction"] = end.energy_correction
                row["energy_elec_corrected"] = end.energy_corrected
                row["energy_correction_uncertainty"] = end.uncertainty
            if cid in self.home_kpis:
                row.update(self.home_kpis[cid].to_dict())
            out[cid] = row
        return out

    @property
    def cold_without_cooling(self) -> bool:
        """Whether the house falls below the band without cooling, the unit cooling only.

        Then a controller's own discomfort, ``discomfort_attributable``, is less than all of it.
        """
        free = self.free_floating
        return self.modes == ("cool",) and free is not None and free.discomfort_cold > 0.0

    @property
    def discounted(self) -> bool:
        """Whether a controller's own discomfort is less than all of it.

        A cooling-only unit's cold, or a heating-only unit's warmth, that the house has without
        the unit is not counted; a unit that heats and cools answers for all of it.
        """
        free = self.free_floating
        if free is None or len(self.modes) != 1:
            return False
        return (free.discomfort_cold if self.modes == ("cool",) else free.discomfort_hot) > 0.0

    def season_verdicts(self, max_discomfort: float = ACCEPTABLE_DISCOMFORT) -> dict:
        """The verdict of each season of a long run (:func:`.season.season_verdicts`).

        Empty for a run of :data:`~hvaclab.bench.season.LONG_RUN_HOURS` or less.
        """
        return season.season_verdicts(self.monthly, max_discomfort, self.weather.latitude)

    def comfort_limit(self, max_discomfort: float) -> float:
        """The recommendation's limit over this period [K h].

        It is ``max_discomfort`` per 48 h (:func:`~hvaclab.bench.ranking.comfort_limit`).
        """
        return comfort_limit(max_discomfort, self.weather.duration / SECONDS_PER_HOUR)

    def models(self) -> dict[str, dict[str, Any]]:
        """Provenance of each design (``kpis.json``'s ``models``).

        Which plant each was designed on, and whether that is the simulated plant.
        """
        out = {}
        for name, d in self.designs.items():
            record = d.provenance()
            record["designed_on_simulated_plant"] = d.plant.get("hash") == self.plant.get("hash")
            record["controllers"] = [c for c in self.runs if spec(c).design == d.name]
            record["order"] = model_order(d.result)
            out[name] = record
        return out


#: Units of the columns :meth:`BenchmarkResult.kpi_table` adds for the verdict.
VERDICT_UNITS: dict[str, str] = {"discomfort_attributable": "K h"}


def attributable_discomfort(hot: float, cold: float, free_cold: float) -> float:
    """
    The discomfort a cooling controller answers for [K h].

    All of it above the band, and below it only what lies beyond the house's own without cooling
    (``free_cold``). A cooling-only unit cannot warm the house: the cool nights of June and
    September, when the house floats below the band with the unit off, are the house's, not the
    controller's.
    """
    return hot + max(0.0, cold - free_cold)


def own_discomfort(hot: float, cold: float, free: Kpis, mode: str) -> float:
    """
    The discomfort a single-mode controller answers for [K h].

    Cooling only, :func:`attributable_discomfort`; heating only, its mirror: all of it below
    the band, and above it only what lies beyond the free-floating house's (``free``).
    """
    if mode == "cool":
        return attributable_discomfort(hot, cold, free.discomfort_cold)
    return cold + max(0.0, hot - free.discomfort_hot)


def run_benchmark(
    scenario: Scenario | None = None,
    controllers: Sequence[str] | None = None,
    *,
    settings: dict[str, dict[str, Any]] | None = None,
    designs: dict[str, Design] | None = None,
    progress: Callable[[str], None] | None = None,
    resample_step: float | None = None,
    workers: int | None = None,
    workers_for_designs: int | None = None,
    on_study: Callable[[IdentificationResult], None] | None = None,
    on_run: Callable[[str, ClosedLoopResult], None] | None = None,
) -> BenchmarkResult:
    """
    Design on the scenario's plant, then run each controller on it (:func:`run_case`).

    Parameters
    ----------
    scenario : Scenario, optional
        Weather, house, unit, band, step, warm-up, forecast and seed (default: the bundled
        Tirana 48 h after a 24 h warm-up, the default house and unit, the study's band).
    controllers : sequence of str, optional
        Controller ids (default: :func:`default_controllers` of the scenario).
    settings : dict, optional
        Each controller's own settings, by id.
    designs : dict, optional
        Designs to use instead of designing them on this plant (e.g. a model file), by design
        name; the others are designed here.
    progress : callable, optional
        Called with a short label after each stage.
    resample_step : float, optional
        Keep each run resampled to this interval (:func:`~hvaclab.bench.season.resample`)
        once its KPIs are computed at the plant step: what a season needs to fit in memory. [s]
    workers : int, optional
        Processes for the controllers' runs of a short period (default 1: here, in order, as a
        long run always runs them); the results do not depend on it.
    workers_for_designs : int, optional
        Processes for the study's identification and the designs (default 1: here, in
        order); the results do not depend on it.
    on_study : callable, optional
        Called with the study's identification as soon as it is done.
    on_run : callable, optional
        Called with each controller's id and run (as :attr:`BenchmarkResult.runs` keeps it)
        as soon as it is done: a caller starts its files while the next controller runs
        (:class:`hvaclab.report.files.EarlyFiles`).

    Returns
    -------
    BenchmarkResult
    """
    scenario = scenario if scenario is not None else Scenario()
    own = dict(settings or {})
    ids = (
        tuple(controllers)
        if controllers is not None
        else default_controllers(scenario.home is not None)
    )
    weather = scenario.weather
    if weather.duration < MIN_HOURS * SECONDS_PER_HOUR - 1e-6:
        raise ConfigError(
            f"a benchmark needs at least {MIN_HOURS:g} h of weather (the models are identified "
            f"on the period); got {weather.duration / SECONDS_PER_HOUR:g} h"
        )
    for cid in ids:  # every setting checked before any work
        check_settings(cid, own.get(cid, {}))
    if resample_step is not None:
        check_resample(resample_step, scenario.dt)
    long_run = season.is_long(weather.duration / SECONDS_PER_HOUR)
    warmup_s = scenario.warmup_seconds
    band = scenario.score_band
    year_round = is_year_round(scenario.modes)
    tick = progress or (lambda label: None)
    provider = scenario.provider()
    plant = scenario.plant()
    # The study's identification (its Table 2 and figures) and each design the controllers
    # name, once, on this plant; one that fails fails its controllers, not the rest. They are
    # independent experiments and may run on forked workers (workers_for_designs), but on two
    # cores that is slower: the identification's least squares already use both (BLAS).
    given = dict(designs or {})
    if year_round and given:
        raise ConfigError("a model file serves a run that only cools; this one heats")
    needed = {cid: design_jobs(cid, scenario.modes) for cid in ids}
    wanted = list(dict.fromkeys(job for jobs in needed.values() for job in jobs))
    wanted = [job for job in wanted if job[0] not in given]

    def design_one(job: tuple[str, tuple[str, ...] | None] | None) -> tuple[Any, Exception | None]:
        try:
            if job is None:  # kept in the design store when one is in use
                return store.fetch_or_make(
                    "identification", f"{STUDY_SIGNAL}-warmup{warmup_s:g}",
                    plant_fingerprint(plant)["hash"],
                    lambda: identification(plant, warmup=warmup_s),
                ), None  # fmt: skip
            return cached_design(job[0], plant, modes=job[1]), None
        except Exception as exc:
            return None, exc

    study: IdentificationResult | None = None
    stored: Path | None = None
    done = dict(given)
    failures: dict[str, str] = {}
    design_errors: dict[str, str] = {}
    jobs = [None, *wanted]
    outcomes = (
        (design_one(job) for job in jobs)  # lazily: each tick right after its design
        if (workers_for_designs or 1) == 1
        else fork_map(design_one, jobs, workers_for_designs)
    )
    for job, (value, error) in zip(jobs, outcomes, strict=True):
        if job is None:
            if error is not None:
                raise error  # as it would have been raised here
            study, stored = value
            if on_study is not None:
                on_study(study)
            tick("identification (study)" + (", from the design store" if stored else ""))
            continue
        key = design_key(*job)
        if error is not None:
            design_errors[key] = f"design {key} failed: {_error_text(error)}"
        else:
            done[key] = value
            remember(value)  # a forked worker's design, for build() here
            tick(f"design ({key})" + (", from the design store" if value.stored else ""))

    # The house without cooling (warm-up included): the cold discomfort no cooling-only
    # controller can prevent, which the ranking does not count against it.
    # A long run is taken in parts (bench.parts): its KPI columns at the plant step, the rest
    # resampled as it runs, never the whole period's series at the plant step.
    parts_step = resample_step if long_run else None  # the resampling step of a run in parts
    if parts_step is not None:
        free_parts = LongRunParts(plant.dt, parts_step)
        free = kpis(open_loop_in_parts(plant, 0.0, free_parts).since(warmup_s).timeseries,
                    plant.dt, band)  # fmt: skip
        assert free_parts.resampled is not None
        free_run = free_parts.resampled.since(warmup_s)
    else:
        free_run = plant.run(0.0).since(warmup_s)
        free = kpis(free_run.timeseries, plant.dt, band)
        if resample_step is not None:
            free_run = season.resample_result(free_run, resample_step)
    # The end-state correction's run-outs: each run's start and end continued under the common
    # controllers over the weather after the period (one plant, built once).
    runouts = RunOuts(scenario, own)

    def run_one(cid: str) -> dict[str, Any]:
        """One controller's case and everything computed from it at the plant step."""
        name = spec(cid).design
        # A run that heats builds from the cached designs of each mode (build() finds them).
        design = done.get(name) if name is not None and not year_round else None
        parts = LongRunParts(plant.dt, parts_step) if parts_step is not None else None
        try:
            case = run_case(scenario, cid, settings=own.get(cid), plant=plant, design=design,
                            provider=provider, parts=parts)  # fmt: skip
            start = case.test_run.plant.timeseries.iloc[0]
            outs = runouts.of_run(start, case.run.plant.final)
        except Exception as exc:  # a controller that fails is a result; the others go on
            return {"error": _error_text(exc)}
        run = case.run
        out: dict[str, Any] = {"settings": case.settings, "kpis": case.kpis, "runouts": outs,
                               "home": case.home_kpis}  # fmt: skip
        if long_run:
            ts = case.test_run.plant.timeseries
            out["monthly"] = season.monthly(ts, plant.dt, weather.start, band)
            out["weekly"] = season.weekly_energy(ts, plant.dt, weather.start)
        if resample_step is not None:  # the plant-step series is not kept (a season's is big)
            home = run.home
            if home is not None:
                home = season.resample(home, plant.dt, resample_step)
            resampled = (
                parts.resampled if parts is not None and parts.resampled is not None
                else season.resample_result(run.plant, resample_step)
            )  # fmt: skip
            # The controller log at the written stamps: what the time series' join reads
            # (each stamp takes the last call at or before it); a year of 60 s calls is 30 MB.
            log = run.controller_log
            if len(log):
                log = log.reindex(resampled.timeseries.index, method="ffill")
            run = dataclasses.replace(run, plant=resampled, home=home, controller_log=log)
        out["run"] = run
        return out

    runnable = []
    for cid in ids:
        keys = [design_key(*job) for job in needed[cid]]
        failed = [design_errors[k] for k in keys if k in design_errors]
        if failed:
            failures[cid] = failed[0]
            tick(f"{cid} (failed)")
        else:
            runnable.append(cid)
    # One at a time by default: a 48 h run takes about 0.1 s, less than forking a worker and
    # sending its series back costs, and a season's plant-step series are hundreds of MB each.
    # With workers > 1 (short periods only) forked workers inherit the plant and the designs.
    n_workers = 1 if long_run or workers is None else workers
    records = (
        (run_one(cid) for cid in runnable)  # lazily: each tick right after its run
        if n_workers == 1
        else fork_map(run_one, runnable, n_workers)
    )
    runs, table, used, months, weeks, outs, homes = {}, {}, {}, {}, {}, {}, {}
    for cid, record in zip(runnable, records, strict=True):
        if "error" in record:
            failures[cid] = record["error"]
            tick(f"{cid} (failed)")
            continue
        runs[cid], table[cid], used[cid] = record["run"], record["kpis"], record["settings"]
        outs[cid] = record["runouts"]
        if record["home"] is not None:
            homes[cid] = record["home"]
        if long_run:
            months[cid], weeks[cid] = record["monthly"], record["weekly"]
        if on_run is not None:
            on_run(cid, record["run"])
        tick(cid)
    if study is None:  # pragma: no cover - the first job, raised above if it failed
        raise ConfigError("the study's identification did not run")
    ran = [cid for cid in ids if cid in table]
    reference = reference_id() if reference_id() in ran else (ran[0] if ran else None)
    ends = end_state_corrections(table, reference, outs) if reference is not None else {}
    return BenchmarkResult(
        runs=runs, kpis=table, identification=study, scenario=scenario, designs=done,
        plant=plant_fingerprint(plant), end_states=ends, failures=failures,
        controller_settings=used, monthly=months, weekly=weeks, resample_step=resample_step,
        free_floating=free, free_floating_run=free_run, runout_weather=runouts.weather_source,
        home_kpis=homes, identification_stored=str(stored) if stored is not None else None,
    )  # fmt: skip


def _error_text(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or "(no message)"
    return f"{type(exc).__name__}: {text}"
