"""``hvaclab sweep``: a campaign with a live progress bar, its summary, and the store's report."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from hvaclab.cli.common import EXIT_FAILURES, RUN, log, make_console, out_path
from hvaclab.errors import ConfigError

if TYPE_CHECKING:
    from hvaclab.bench.sweep import SweepSummary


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
    kind: bool | str = example
    if example and config is not None and str(config) in ("48h", "season"):
        kind, config = str(config), None  # `--example season`: the example's name, not a file
    console = make_console()
    result = sweep_command(
        config=config, out=out if out is not None else out_path(None, "sweep"),
        scheduler=scheduler, serial=serial, workers=workers, example=kind, limit=limit,
        report=report, console=console, worker_timeout=worker_timeout,
        command_line=RUN["command_line"],
    )  # fmt: skip
    if result.get("gave_up") or result.get("failed"):
        raise typer.Exit(EXIT_FAILURES)  # the summary above says how many failed, or why


def sweep_command(
    config=None,
    out=None,
    scheduler: str | None = None,
    serial: bool = False,
    workers: int | None = None,
    example: bool | str = False,
    limit: int | None = None,
    report: bool = False,
    console=None,
    worker_timeout: float | None = None,
    command_line: str | None = None,
) -> dict:
    """
    ``hvaclab sweep``: run a campaign with a live progress bar and write ``summary.json``.

    The campaign is a TOML file or the built-in example; the command prints a summary and
    optionally aggregates the store.

    Parameters
    ----------
    config : path-like, optional
        Campaign TOML file (see :mod:`hvaclab.bench.campaign`).
    out : path-like, optional
        Output folder (default ``results/sweep``).
    scheduler : str, optional
        Address of a running Dask scheduler.
    serial : bool
        Run without Dask.
    workers : int, optional
        LocalCluster size (default: one per CPU).
    example : bool or str
        Run a built-in campaign (:func:`~hvaclab.bench.examples.example_campaign`): True or
        ``"48h"`` the 48 h example, ``"season"`` the season example.
    limit : int, optional
        Run only the first ``limit`` cases of the campaign.
    report : bool
        Aggregate the store into tables and figures (after the run, or alone when neither
        ``config`` nor ``example`` is given).
    console : rich.console.Console, optional
        Where to print (default: a new Console).
    worker_timeout : float, optional
        Seconds to wait for a live Dask worker before giving up (default
        :data:`hvaclab.bench.sweep.WORKER_TIMEOUT`, 60 s). [s]
    command_line : str, optional
        Recorded in ``summary.json``.

    Returns
    -------
    dict
        ``done``, ``failed``, ``skipped``, ``total``, ``wall_time_s``, ``mode``, ``out``,
        ``gave_up`` (absent without a run), and ``report`` (with ``report=True``).

    Raises
    ------
    ConfigError, InputFileError
        Bad input, before anything is written.
    """
    from rich.console import Console
    from rich.text import Text

    from hvaclab.bench.campaign import load_campaign
    from hvaclab.bench.examples import example_campaign
    from hvaclab.bench.sweep import DEFAULT_OUT, WORKER_TIMEOUT
    from hvaclab.io import OutputFolder

    console = console or Console()
    out = Path(out) if out is not None else DEFAULT_OUT
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out} exists and is not a folder")
    if config is not None and example:
        raise ConfigError("give either a campaign file or --example, not both")
    if config is None and not example:
        if not report:
            raise ConfigError("give a campaign file, --example, or --report to aggregate --out")
        if limit is not None:
            raise ConfigError("--limit applies to a run: give a campaign file or --example")
        result = {"report": _report(out, console)}
        return result
    kind = example if isinstance(example, str) else "48h"
    campaign = example_campaign(kind) if example else load_campaign(config)
    campaign = campaign.limited(limit)
    OutputFolder(out, "sweep").open().close()  # an unwritable --out is an error before any work
    if worker_timeout is None:
        worker_timeout = WORKER_TIMEOUT
    summary = _run_with_progress(campaign, out, scheduler, serial, workers, console,
                                 worker_timeout, command_line)  # fmt: skip
    result = summary.as_dict()
    rate = summary.done / summary.wall_time_s if summary.wall_time_s > 0 else 0.0
    console.print(
        Text(
            f"sweep {campaign.name!r} ({summary.mode}): {summary.done} done, "
            f"{summary.failed} failed, {summary.skipped} skipped of {summary.total} in "
            f"{summary.wall_time_s:.1f} s ({rate:.2f} cases/s); wrote {out}/results.sqlite, "
            "summary.json"
        )
    )
    if summary.gave_up:
        console.print(Text(f"stopped: {summary.gave_up}"))
    if summary.failed:
        console.print(Text(f"failed cases keep their message in {out}/results.sqlite "
                           "(column error); a rerun retries them"))  # fmt: skip
    if report:
        result["report"] = _report(out, console)
    return result


def _report(out, console) -> dict:
    from rich.text import Text

    from hvaclab.report.sweep import report

    result = report(out, console)
    console.print(Text(f"wrote {', '.join(sorted(result['written']))} in {out}/report"))
    return result


def _run_with_progress(
    campaign, out, scheduler, serial, workers, console, worker_timeout, command_line=None
) -> SweepSummary:
    from rich.text import Text

    from hvaclab import progress
    from hvaclab.bench.sweep import run_sweep

    name = f"sweep {campaign.name!r}"
    with progress.task(f"{name}: starting") as bar:
        counts = {"failed": 0, "skipped": 0}

        def described() -> str:
            return (f"{name}: {counts['skipped']} already done, {counts['failed']} failed"
                    if counts["skipped"] or counts["failed"] else f"{name}")  # fmt: skip

        def on_start(n_run, n_skipped):
            counts["skipped"] = n_skipped
            bar.update(described(), total=n_run, completed=0)
            log.info("sweep: %d cases to run, %d already done", n_run, n_skipped)

        def tick(row, done):
            log.info("sweep: case %s %s", row["case_id"], row["status"])
            counts["failed"] = done["failed"]
            bar.advance()
            bar.update(described())

        def on_wait(message):
            bar.update(f"{name}: waiting for a Dask worker")
            console.print(Text(message))

        return run_sweep(campaign, out, scheduler=scheduler, serial=serial, workers=workers,
                         progress=tick, on_start=on_start, worker_timeout=worker_timeout,
                         on_wait=on_wait, command_line=command_line)  # fmt: skip
