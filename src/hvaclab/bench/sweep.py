"""
Sweeps: run a campaign's cases in parallel, and aggregate the store into tables and figures.

The cases run on Dask (or serially); each result is committed to the store as it arrives, and a
sweep resumes where a previous run stopped.

Execution
---------
The cases are grouped by plant (weather, house, unit, step; :attr:`Case.plant_key`). For each
group whose controllers need identified models, one identification task runs first (the
study's PRBS model for ``mpc`` / ``mpc-gradient``, the economic models for ``mpc-economic``);
its result is handed to every batch of that group that needs it, so identification runs once
per plant however many workers there are. Cases run in batches of a few (one Dask task each),
which amortises the per-task overhead; each worker keeps the plants it built
(:data:`PLANT_CACHE_SIZE`), so a batch pays the plant set-up once. A failing case (an
unreadable weather file, a solver error, ...) comes back as ``failed`` with its message; the
rest go on. Only the driver writes the store.

Each case runs through :func:`hvaclab.bench.case.run_case`: its scenario
(:meth:`Case.scenario`) on the worker's plant, its controller built from the group's
:class:`~hvaclab.design.Design` records (:func:`hvaclab.design.cached_design`).

Dask is imported only when a sweep runs on it (``pip install hvaclab[sweep]``).
"""

from __future__ import annotations

import math
import os
import socket
import threading
import time
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hvaclab import __version__, io
from hvaclab.bench.campaign import Campaign
from hvaclab.bench.case import run_case
from hvaclab.bench.cases import Case
from hvaclab.bench.kpis import KPI_UNITS, TIMING_KPIS
from hvaclab.bench.store import ResultStore
from hvaclab.control import reference_id, spec
from hvaclab.design import Design, cached_design
from hvaclab.errors import ConfigError
from hvaclab.plant.plant import Plant
from hvaclab.ranges import is_number
from hvaclab.sim.scenario import Scenario

#: Plants each worker keeps built (an LRU cache keyed by plant key).
PLANT_CACHE_SIZE = 4
#: Largest automatic batch (cases per task): four 48 h runs take about 1.2 s, against a
#: per-task cost of a few ms to some tens of ms (a scheduler round trip and a commit).
BATCH_MAX = 4
#: Tasks per worker the automatic batch size aims for: the last tasks leave workers idle
#: for at most one batch, so small campaigns get small batches.
TASKS_PER_WORKER = 12
#: Default output folder (the command-line contract: ``results/<command>``).
DEFAULT_OUT = Path("results") / "sweep"
#: How long a sweep waits for a live worker (at the start, or when every worker has gone)
#: before it gives up (``--worker-timeout``). [s]
WORKER_TIMEOUT = 60.0


@dataclass(frozen=True)
class SweepSummary:
    """What a sweep did."""

    done: int
    """Cases finished in this run."""
    failed: int
    """Cases that failed in this run (each recorded with its message)."""
    skipped: int
    """Cases already finished in the store (not run again)."""
    total: int
    """Cases of the campaign (after ``limit``)."""
    wall_time_s: float
    """Wall time of the run, cluster start included. [s]"""
    mode: str
    """``serial``, ``local:N`` (a LocalCluster of N workers) or the scheduler's address."""
    out: str
    """Output folder."""
    gave_up: str = ""
    """Why the sweep stopped before its last case (no live Dask worker within the worker
    timeout); empty when it ran to the end. The store keeps every finished case."""
    compute_time_s: float = 0.0
    """Sum of the cases' own run times (on the workers). [s]"""

    def as_dict(self) -> dict:
        """The summary as a plain dict."""
        return dict(self.__dict__)


# --- worker side -------------------------------------------------------------------------

# A Plant is mutable: each thread of a worker keeps its own (a scheduler's workers may run
# several threads, and two cases stepping one Plant would corrupt each other).
_LOCAL = threading.local()


def _plants() -> OrderedDict:
    if not hasattr(_LOCAL, "plants"):
        _LOCAL.plants = OrderedDict()
    return _LOCAL.plants


def clear_plant_cache() -> None:
    """Forget this thread's cached plants (benchmarks time a cold start with it)."""
    _plants().clear()


def _worker_name() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def _worker_version() -> str:
    """The hvaclab version on a worker (also makes the worker import hvaclab)."""
    from hvaclab.bench import case  # noqa: F401 - warm the imports a case needs

    return __version__


def _error_text(exc: BaseException) -> str:
    text = str(exc).strip() or "(no message)"
    return f"{type(exc).__name__}: {text}"


def plant_for(case: Case) -> tuple[Scenario, Plant]:
    """
    The case's scenario (:meth:`Case.scenario`) and its plant, from this thread's cache.

    The plant is built on first use; the weather is read once per plant.

    Returns
    -------
    scenario : Scenario
    plant : Plant
        ``scenario.plant()`` of the first case of this plant key (a case's run resets it).
    """
    plants = _plants()
    key = case.plant_key
    found = plants.get(key)
    if found is not None:
        plants.move_to_end(key)
        first, plant = found
        return case.scenario(source=first.warmup_source), plant
    scenario = case.scenario()
    plant = scenario.plant()
    plants[key] = (scenario, plant)
    while len(plants) > PLANT_CACHE_SIZE:
        plants.popitem(last=False)
    return scenario, plant


def identify_models(case: Case, needs) -> dict[str, Design]:
    """
    Run the designs the controllers of a plant group need, on the case's plant.

    Parameters
    ----------
    case : Case
        Any case of the group (only its plant is used).
    needs : iterable of str
        Design names (:attr:`~hvaclab.control.ControllerSpec.design`).

    Returns
    -------
    dict
        :class:`~hvaclab.design.Design` records by design name (from this process's design
        cache, :func:`hvaclab.design.cached_design`, when it has them).
    """
    _, plant = plant_for(case)
    return {name: cached_design(name, plant) for name in needs}


def _identify_task(case: Case, needs: tuple[str, ...]) -> dict:
    """Identification of one plant group: ``{"designs": ...}`` or ``{"error": message}``."""
    try:
        return {"designs": identify_models(case, needs), "error": None}
    except Exception as exc:  # recorded against the group's cases, never raised
        return {"designs": None, "error": _error_text(exc)}


def run_sweep_case(
    case: Case, designs: dict[str, Design] | None, *, timeseries: bool = False
) -> dict:
    """
    Run one case (:func:`hvaclab.bench.case.run_case`) as a store record.

    It never raises for a failing case.

    Parameters
    ----------
    case : Case
    designs : dict or None
        Design records by name (:func:`identify_models`) if the controller needs one.
    timeseries : bool
        Return the plant time series too.

    Returns
    -------
    dict
        ``case_id``, ``status`` (``done`` or ``failed``), ``kpis`` (dict or None), ``error``
        (message or None), ``wall_time_s`` [s], ``worker`` and ``timeseries`` (DataFrame or
        None).
    """
    start = time.perf_counter()
    out: dict[str, Any] = {
        "case_id": case.id, "status": "failed", "kpis": None, "error": None,
        "worker": _worker_name(), "timeseries": None,
    }  # fmt: skip
    try:
        scenario, plant = plant_for(case)
        name = spec(case.controller).design
        # A case that heats designs each mode's models on this worker's plant (cached there).
        design = (designs or {}).get(name) if name is not None and case.cools_only else None
        # The forecast of the cached plant's weather (the scenario's, without building it).
        provider = scenario.forecast.provider(plant.weather, seed=scenario.seed)
        result = run_case(scenario, case.controller, settings=dict(case.controller_settings),
                          plant=plant, design=design, provider=provider)  # fmt: skip
        home = result.home_kpis.to_dict() if result.home_kpis is not None else {}
        out["kpis"] = {**result.kpis.to_dict(), **home}
        out["status"] = "done"
        if timeseries:
            out["timeseries"] = result.test_run.plant.timeseries
    except Exception as exc:  # a failing case is a result, not a crash
        out["error"] = _error_text(exc)
    out["wall_time_s"] = time.perf_counter() - start
    return out


def _failed(case: Case, message: str) -> dict:
    return {"case_id": case.id, "status": "failed", "kpis": None, "error": message,
            "worker": _worker_name(), "timeseries": None, "wall_time_s": 0.0}  # fmt: skip


def _run_batch(cases: list[Case], ident: dict | None, timeseries: bool) -> list[dict]:
    """One Dask task: run a few cases of one plant group."""
    if ident is not None and ident["error"] is not None:
        message = f"identification failed: {ident['error']}"
        return [_failed(c, message) if c.models_needed else run_sweep_case(c, None,
                timeseries=timeseries) for c in cases]  # fmt: skip
    designs = ident["designs"] if ident is not None else None
    return [run_sweep_case(c, designs, timeseries=timeseries) for c in cases]


# --- driver side -------------------------------------------------------------------------


def _groups(cases) -> dict[str, list[Case]]:
    """Cases by plant key, in first-seen order."""
    groups: dict[str, list[Case]] = {}
    for case in cases:
        groups.setdefault(case.plant_key, []).append(case)
    return groups


def auto_batch_size(n_cases: int, n_workers: int) -> int:
    """Cases per task: about :data:`TASKS_PER_WORKER` tasks per worker.

    At most :data:`BATCH_MAX`, at least 1.
    """
    return max(1, min(BATCH_MAX, math.ceil(n_cases / (TASKS_PER_WORKER * max(1, n_workers)))))


def _chunks(items: list, size: int):
    for i in range(0, len(items), size):
        yield items[i : i + size]


def _row(case: Case, outcome: dict, campaign: str, version: str) -> dict:
    return {
        "case_id": case.id,
        "status": outcome["status"],
        "campaign": campaign,
        "weather": case.weather.label,
        "house": case.house,
        "unit_scale": case.unit_scale,
        "controller": case.controller,
        "forecast_rmse": case.forecast_rmse,
        "seed": case.seed,
        "modes": ",".join(case.modes),
        "tariff": case.tariff_label,
        "pv": case.pv,
        "battery": case.battery,
        "plant_key": case.plant_key,
        "settings": case.settings(),
        "error": outcome["error"],
        "wall_time_s": outcome.get("wall_time_s"),
        "worker": outcome.get("worker"),
        "hvaclab_version": version,
        "kpis": outcome["kpis"],
    }


def _available_cpus() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1


def _import_dask():
    try:
        import distributed
    except ImportError:
        raise ConfigError(
            "sweeps on Dask need dask[distributed]: pip install hvaclab[sweep] "
            "(or run with --serial)"
        ) from None
    return distributed


def run_sweep(
    campaign: Campaign,
    out=DEFAULT_OUT,
    *,
    scheduler: str | None = None,
    serial: bool = False,
    workers: int | None = None,
    batch_size: int | None = None,
    progress: Callable[[dict, dict], None] | None = None,
    on_start: Callable[[int, int], None] | None = None,
    worker_timeout: float = WORKER_TIMEOUT,
    on_wait: Callable[[str], None] | None = None,
    command_line: str | None = None,
) -> SweepSummary:
    """
    Run a campaign's unfinished cases and commit each result to the store in ``out``.

    Parameters
    ----------
    campaign : Campaign
        The cases (see :func:`~hvaclab.bench.campaign.load_campaign`).
    out : path-like
        Output folder: ``results.sqlite``, ``timeseries/``, ``summary.json``.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``); its workers need the same
        hvaclab installed and the campaign's weather files at the same paths.
    serial : bool
        Run in this process, without Dask (debugging; the results are identical).
    workers : int, optional
        Workers of the LocalCluster (default: one per available CPU); one thread each.
    batch_size : int, optional
        Cases per task (default: the campaign's, else :func:`auto_batch_size`).
    progress : callable, optional
        Called as ``progress(row, counts)`` after each case is committed.
    on_start : callable, optional
        Called as ``on_start(n_to_run, n_skipped)`` before the first case runs.
    worker_timeout : float, default 60
        How long to wait for a live Dask worker, at the start or when every worker has gone,
        before giving up (:attr:`SweepSummary.gave_up`; the store keeps the finished cases). [s]
    on_wait : callable, optional
        Called with a one-line message when the sweep starts waiting for a worker.
    command_line : str, optional
        Recorded in ``summary.json``.

    Returns
    -------
    SweepSummary

    Raises
    ------
    ConfigError
        Contradictory options, Dask missing, an unreachable scheduler, or another sweep
        writing to ``out``.
    """
    if serial and (scheduler is not None or workers is not None):
        raise ConfigError(
            "--serial runs without Dask: do not combine it with --scheduler/--workers"
        )
    if scheduler is not None and workers is not None:
        raise ConfigError("--workers sizes a local cluster: do not combine it with --scheduler")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):  # fmt: skip
        raise ConfigError(f"--workers {workers!r} must be a whole number >= 1")
    if batch_size is not None and (not isinstance(batch_size, int) or batch_size < 1):
        raise ConfigError(f"batch size {batch_size!r} must be a whole number >= 1")
    if not is_number(worker_timeout) or worker_timeout <= 0:
        raise ConfigError(f"--worker-timeout {worker_timeout!r} s must be a number > 0")
    if campaign.timeseries:
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise ConfigError(
                "timeseries = true needs pyarrow: pip install hvaclab[sweep]"
            ) from None
    if not serial:
        _import_dask()

    start = time.perf_counter()
    out = Path(out)
    counts = {"done": 0, "failed": 0, "skipped": 0}
    compute = [0.0]
    gave_up = ""
    with ResultStore(out) as store:
        finished = store.done_ids()
        pending = [c for c in campaign.cases if c.id not in finished]
        counts["skipped"] = len(campaign.cases) - len(pending)
        by_id = {c.id: c for c in pending}

        def commit(outcomes: list[dict]) -> None:
            rows = []
            for outcome in outcomes:
                case = by_id[outcome["case_id"]]
                if outcome["status"] == "done" and outcome.get("timeseries") is not None:
                    store.write_timeseries(case.id, outcome["timeseries"])
                rows.append(_row(case, outcome, campaign.name, __version__))
            store.record(rows)
            compute[0] += sum(o.get("wall_time_s") or 0.0 for o in outcomes)
            for row in rows:
                counts[row["status"]] += 1
                if progress is not None:
                    progress(row, dict(counts))

        if on_start is not None:
            on_start(len(pending), counts["skipped"])
        if serial:
            mode = "serial"
            _run_serial(pending, campaign.timeseries, commit)
        elif pending:
            waiter = _WorkerWait(worker_timeout, on_wait)
            try:
                mode = _run_dask(pending, campaign, commit, scheduler, workers, batch_size,
                                 waiter)  # fmt: skip
            except NoWorkerError as exc:
                mode, gave_up = scheduler or "local", str(exc)
        else:
            mode = "nothing to run"
        summary = SweepSummary(
            done=counts["done"], failed=counts["failed"], skipped=counts["skipped"],
            total=len(campaign.cases), wall_time_s=time.perf_counter() - start, mode=mode,
            out=str(out), gave_up=gave_up, compute_time_s=compute[0],
        )  # fmt: skip
        io.write_json(out / "summary.json", {
            **counts, "total": summary.total, "mode": mode, "gave_up": gave_up or None,
            "campaign": campaign.name, "campaign_source": campaign.source,
            "hvaclab_version": __version__, "command_line": command_line,
            "wall_time_s": summary.wall_time_s, "compute_time_s": summary.compute_time_s,
            "note": "each case's settings, KPIs and error are in results.sqlite",
        })  # fmt: skip
    return summary


class NoWorkerError(Exception):
    """No live Dask worker within the worker timeout (the sweep gives up; not bad input)."""


class _WorkerWait:
    """A wait for workers that gives up when the scheduler has had none for ``timeout`` seconds.

    It says once, through ``on_wait``, that it is waiting.
    """

    def __init__(self, timeout: float, on_wait: Callable[[str], None] | None):
        self.timeout = timeout
        self.on_wait = on_wait or (lambda message: None)
        self.since: float | None = None

    def check(self, n_workers: int, mode: str) -> None:
        if n_workers > 0:
            self.since = None
            return
        now = time.monotonic()
        if self.since is None:
            self.since = now
            self.on_wait(
                f"no live Dask worker on {mode}: waiting up to {self.timeout:g} s for one "
                "(--worker-timeout)"
            )
        elif now - self.since >= self.timeout:
            raise NoWorkerError(
                f"no live Dask worker on {mode} for {self.timeout:g} s; the store keeps every "
                "finished case and a rerun resumes"
            )

    def wait_first(self, client, mode: str, poll: float = 0.25) -> None:
        while True:
            n = len(client.scheduler_info()["workers"])
            self.check(n, mode)
            if n:
                return
            time.sleep(poll)


def _run_serial(pending: list[Case], timeseries: bool, commit) -> None:
    for cases in _groups(pending).values():
        ident = None
        for case in cases:
            if case.models_needed and ident is None:
                needs = sorted(set().union(*(c.models_needed for c in cases)))
                ident = _identify_task(case, tuple(needs))
            commit(_run_batch([case], ident if case.models_needed else None, timeseries))


def local_cluster(n_workers: int):
    """
    A LocalCluster for sweeps: ``n_workers`` processes of one thread each, no dashboard.

    Notes
    -----
    Dask's nanny starts workers with ``MALLOC_TRIM_THRESHOLD_=65536`` (to hand memory back
    to the system). Setting that variable also switches off glibc's adaptive mmap threshold,
    so every array of a 48 h run (17 280 floats, 138 kB) is mmap-ed, page-faulted and unmapped
    again: a closed-loop run measured 10 % slower than in a plain process. The workers here
    start without it (BLAS stays single-threaded). Their statistical profiler, which reads
    every thread's stack each 10 ms for the dashboard (not started here), is off: a campaign
    ran 10-20 % faster without it.
    """
    import logging

    distributed = _import_dask()
    import dask

    environ = dict(dask.config.get("distributed.nanny.pre-spawn-environ", {}))
    environ.pop("MALLOC_TRIM_THRESHOLD_", None)
    settings = {"distributed.nanny.pre-spawn-environ": environ,
                "distributed.worker.profile.enabled": False}  # fmt: skip
    with dask.config.set(settings):
        return distributed.LocalCluster(
            n_workers=n_workers, threads_per_worker=1, processes=True,
            dashboard_address=None, silence_logs=logging.ERROR,
        )  # fmt: skip


def _run_dask(pending, campaign, commit, scheduler, workers, batch_size, waiter) -> str:
    distributed = _import_dask()
    cluster = None
    if scheduler is not None:
        try:
            client = distributed.Client(scheduler, timeout=10)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ConfigError(f"cannot reach the Dask scheduler at {scheduler!r}: {exc}") from None
        mode = scheduler
    else:
        n = workers if workers is not None else _available_cpus()
        cluster = local_cluster(n)
        client = distributed.Client(cluster)
        mode = f"local:{n}"
    try:
        waiter.wait_first(client, mode)
        try:
            versions = client.run(_worker_version)  # every worker imports hvaclab now
        except Exception as exc:
            raise ConfigError(f"the Dask workers cannot import hvaclab: {exc}") from None
        others = sorted({v for v in versions.values() if v != __version__})
        if others:
            raise ConfigError(
                f"Dask workers run hvaclab {', '.join(others)}, this process {__version__}: "
                "install the same version on every worker"
            )
        n_workers = max(1, len(client.scheduler_info()["workers"]))
        size = batch_size or campaign.batch_size or auto_batch_size(len(pending), n_workers)
        futures = {}
        for cases in _groups(pending).values():
            needs = sorted(set().union(*(c.models_needed for c in cases)))
            ident = None
            if needs:
                ident = client.submit(_identify_task, cases[0], tuple(needs), pure=False,
                                      priority=10)  # fmt: skip
            # Cases without identified models do not wait for the identification.
            # Longest cases first (LPT): the campaign's tail is then short cases, which keeps
            # both workers busy to the end.
            cases = sorted(cases, key=lambda c: -spec(c.controller).cost)
            for group in ([c for c in cases if not c.models_needed],
                          [c for c in cases if c.models_needed]):  # fmt: skip
                dep = ident if group and group[0].models_needed else None
                for batch in _chunks(group, size):
                    fut = client.submit(_run_batch, batch, dep, campaign.timeseries, pure=False)
                    futures[fut.key] = (fut, batch)
        queue = distributed.as_completed([f for f, _ in futures.values()])
        checked = time.monotonic()
        while not queue.is_empty():
            if not queue.has_ready():
                time.sleep(0.02)
                if time.monotonic() - checked >= 0.5:  # every worker gone: wait, then give up
                    waiter.check(len(client.scheduler_info()["workers"]), mode)
                    checked = time.monotonic()
                continue
            for fut in queue.next_batch(block=False):
                _, batch = futures.pop(fut.key)
                try:
                    outcomes = fut.result()
                except Exception as exc:  # a lost worker, a task that could not be shipped
                    outcomes = [_failed(c, f"task failed: {_error_text(exc)}") for c in batch]
                fut.release()
                commit(outcomes)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return mode


# --- report ------------------------------------------------------------------------------


def savings_table(frame):
    """
    Energy saving of each controller against PI + hysteresis, per climate and forecast.

    Parameters
    ----------
    frame : DataFrame
        Done rows of the store (:meth:`ResultStore.frame`).

    Returns
    -------
    DataFrame
        Index (weather, controller, forecast_rmse); columns ``n``, ``energy_elec`` [kWh] and
        ``discomfort`` [K h] (means over houses, units and seeds), ``saving_pct`` [%]: the
        mean over the same cases of ``100 (1 - E / E_base)``, where ``E_base`` is the
        baseline's energy on the same weather, house and unit (mean over its runs; the
        baseline reads no forecast, so its runs there are identical).
    """
    import pandas as pd

    keys = ["weather", "house", "unit_scale"]
    base_rows = frame[frame["controller"] == reference_id()].groupby(keys)
    base = pd.DataFrame(
        {
            "energy_ref": base_rows["energy_elec"].mean(),
            "heat_ref": base_rows["heat_stored_change"].mean(),
        }
    ).reset_index()
    merged = frame.merge(base, on=keys, how="left")
    merged["saving_pct"] = 100.0 * (1.0 - merged["energy_elec"] / merged["energy_ref"])
    # The end-state correction by the benchmark's former rule (a sweep's store holds no
    # run-outs, hvaclab.bench.end_state): the heat stored over the period beyond
    # the reference's, at the case's COP; a store written before the column has NaN here.
    deferred = (merged["heat_stored_change"] - merged["heat_ref"]).fillna(0.0)
    corrected = merged["energy_elec"] + deferred / merged["cop_mean"]
    merged["saving_corrected_pct"] = 100.0 * (1.0 - corrected / merged["energy_ref"])
    grouped = merged.groupby(["weather", "controller", "forecast_rmse"], sort=True)
    table = grouped.agg(
        n=("energy_elec", "size"),
        energy_elec=("energy_elec", "mean"),
        discomfort=("discomfort", "mean"),
        saving_pct=("saving_pct", "mean"),
        saving_corrected_pct=("saving_corrected_pct", "mean"),
    )
    columns = ["n", "energy_elec", "discomfort", "saving_pct", "saving_corrected_pct"]
    return table if len(table) else pd.DataFrame(columns=columns)


def forecast_table(frame):
    """
    Energy and discomfort against the forecast error, per controller and climate.

    Each also as its change from a perfect forecast.

    Parameters
    ----------
    frame : DataFrame
        Done rows of the store.

    Returns
    -------
    DataFrame
        Index (weather, controller, forecast_rmse); columns ``n``, ``energy_elec`` and
        ``energy_elec_std`` [kWh] (mean and standard deviation over seeds, houses, units),
        ``discomfort`` and ``discomfort_std`` [K h], ``d_energy_elec`` [kWh] and
        ``d_discomfort`` [K h]: the mean over the same weather, house, unit and seed of the
        difference from the case with ``forecast_rmse = 0`` (NaN without one).
    """
    keys = ["weather", "house", "unit_scale", "controller", "seed"]
    perfect = frame[frame["forecast_rmse"] == 0.0][[*keys, "energy_elec", "discomfort"]]
    perfect = perfect.rename(columns={"energy_elec": "e0", "discomfort": "c0"})
    merged = frame.merge(perfect, on=keys, how="left")
    merged["d_energy_elec"] = merged["energy_elec"] - merged["e0"]
    merged["d_discomfort"] = merged["discomfort"] - merged["c0"]
    grouped = merged.groupby(["weather", "controller", "forecast_rmse"], sort=True)
    return grouped.agg(
        n=("energy_elec", "size"),
        energy_elec=("energy_elec", "mean"),
        energy_elec_std=("energy_elec", "std"),
        discomfort=("discomfort", "mean"),
        discomfort_std=("discomfort", "std"),
        d_energy_elec=("d_energy_elec", "mean"),
        d_discomfort=("d_discomfort", "mean"),
    )


#: KPIs compared by the reproducibility check (all but the timing ones).
REPRODUCIBLE_KPIS = tuple(k for k in KPI_UNITS if k not in TIMING_KPIS)
