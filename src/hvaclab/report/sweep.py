"""
The sweep's human side: the report of a results store (tables, figures) and the ``hvaclab
sweep`` command's progress display.
"""

from __future__ import annotations

import math
from pathlib import Path

from hvaclab import io
from hvaclab.bench.campaign import load_campaign
from hvaclab.bench.examples import example_campaign
from hvaclab.bench.store import ResultStore
from hvaclab.bench.sweep import (
    DEFAULT_OUT,
    WORKER_TIMEOUT,
    SweepSummary,
    forecast_table,
    run_sweep,
    savings_table,
)
from hvaclab.control import reference_id
from hvaclab.errors import ConfigError
from hvaclab.io import OutputFolder
from hvaclab.report.figures import plot_forecast, plot_savings, save_figure


def report(out=DEFAULT_OUT, console=None) -> dict:
    """
    Aggregate the store in ``out`` into ``report/savings.csv``, ``report/forecast.csv``,
    ``report/savings.png`` and ``report/forecast.png``, and print the savings table.

    Returns
    -------
    dict
        Rows per status and the written paths.

    Raises
    ------
    ConfigError
        If ``out`` holds no store.
    """

    out = Path(out)
    with ResultStore(out, writer=False) as store:
        frame = store.frame("done")
        counts = store.count()
    folder = out / "report"
    folder.mkdir(parents=True, exist_ok=True)
    written = {}
    savings = savings_table(frame)
    forecast = forecast_table(frame) if len(frame) else savings.iloc[0:0]
    written["savings.csv"] = str(io.write_frame_csv(folder / "savings.csv", savings))
    written["forecast.csv"] = str(io.write_frame_csv(folder / "forecast.csv", forecast))
    if len(frame):
        if savings["saving_pct"].notna().any():
            save_figure(plot_savings(savings, reference_id()), folder / "savings.png")
            written["savings.png"] = str(folder / "savings.png")
        save_figure(plot_forecast(forecast), folder / "forecast.png")
        written["forecast.png"] = str(folder / "forecast.png")
    if console is not None:
        _print_report(console, savings, counts)
    return {"rows": counts, "written": written}


def _print_report(console, savings, counts) -> None:
    from rich.table import Table
    from rich.text import Text

    flat = savings.reset_index()
    if len(flat):
        table = Table(
            title=Text(
                f"energy saving vs {reference_id()} [%] / discomfort [K h] (means over seeds, "
                "houses, units)"
            )
        )
        saving = flat.pivot_table(
            index=["controller", "forecast_rmse"], columns="weather", values="saving_pct"
        )
        discomfort = flat.pivot_table(
            index=["controller", "forecast_rmse"], columns="weather", values="discomfort"
        )
        table.add_column(Text("controller"))
        table.add_column(Text("RMSE [K]"), justify="right")
        for weather in saving.columns:
            table.add_column(Text(str(weather)), justify="right")
        for (cid, rmse), row in saving.iterrows():
            cells = [
                ("" if math.isnan(v) else f"{v:+.1f} %")
                + f" / {discomfort.loc[(cid, rmse), w]:.2f}"
                for w, v in row.items()
            ]
            table.add_row(Text(cid), Text(f"{rmse:g}"), *(Text(c) for c in cells))
        console.print(table)
    console.print(Text(f"store: {counts.get('done', 0)} done, {counts.get('failed', 0)} failed"))


# --- the command -------------------------------------------------------------------------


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
    worker_timeout: float = WORKER_TIMEOUT,
    command_line: str | None = None,
) -> dict:
    """
    ``hvaclab sweep``: run a campaign (a TOML file or the built-in example) with a live
    progress bar, write ``summary.json``, print a summary; optionally aggregate the store.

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
    worker_timeout : float, default 60
        Seconds to wait for a live Dask worker before giving up. [s]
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

    result = report(out, console)
    console.print(Text(f"wrote {', '.join(sorted(result['written']))} in {out}/report"))
    return result


def _run_with_progress(
    campaign, out, scheduler, serial, workers, console, worker_timeout=WORKER_TIMEOUT,
    command_line=None,
) -> SweepSummary:  # fmt: skip
    import logging

    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )
    from rich.text import Text

    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("failed {task.fields[failed]}"),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
    )
    with Progress(*columns, console=console, transient=False) as bar:
        task = bar.add_task("starting", total=None, failed=0)

        def on_start(n_run, n_skipped):
            bar.update(task, total=n_run, description=f"sweep ({n_skipped} already done)")

            log.info("sweep: %d cases to run, %d already done", n_run, n_skipped)

        def tick(row, counts):
            log.info("sweep: case %s %s", row["case_id"], row["status"])
            bar.update(task, advance=1, failed=counts["failed"])

        def on_wait(message):
            bar.update(task, description="waiting for a Dask worker")
            console.print(Text(message))

        log = logging.getLogger("hvaclab.cli")
        return run_sweep(campaign, out, scheduler=scheduler, serial=serial, workers=workers,
                         progress=tick, on_start=on_start, worker_timeout=worker_timeout,
                         on_wait=on_wait, command_line=command_line)  # fmt: skip
