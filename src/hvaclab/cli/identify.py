"""``hvaclab identify``: the identification study, or a unit's model from a log of ``run``."""

from __future__ import annotations

import contextlib
import time
from pathlib import Path
from typing import Annotated

import typer

from hvaclab.cli.common import RUN, log, make_console, open_output, out_path, started


def identify(
    out: Annotated[Path | None, typer.Option(help="Output folder.")] = None,
    sample_time: Annotated[float, typer.Option(help="Sampling period [s].")] = 600.0,
    signal: Annotated[
        str,
        typer.Option(
            help="Excitation: steps (the study's full-amplitude step, repeated every 6 h), "
            "step (the study's single step), prbs or multilevel."
        ),
    ] = "steps",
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
    warmup: Annotated[
        float,
        typer.Option(
            help="Hours of warm-up before the bundled 48 h, in the excitation run (default 0: "
            "the study's 48 h; 24 is the plant hvaclab benchmark identifies on)."
        ),
    ] = 0.0,
):
    """The identification study: excitation run, ARX order search, chosen model.

    Writes orders.csv, model.json, data.png, criteria.png, predictions.png and prints the best
    structures like the study's Table 2. With --data LOG: orders.csv, model.json, samples.csv
    and mismatch.json (the unit's model against the virtual plant's).
    """
    from rich.text import Text

    from hvaclab import __version__, io, progress
    from hvaclab.design import identification, plant_fingerprint
    from hvaclab.errors import ConfigError
    from hvaclab.ident.excitation import SIGNALS
    from hvaclab.ident.search import ESTIMATORS
    from hvaclab.model.files import save_model
    from hvaclab.ranges import check_warmup
    from hvaclab.report.figures import (
        plot_identification_data,
        plot_order_criteria,
        plot_predictions,
        save_figure,
    )
    from hvaclab.sim.scenario import Scenario

    out_dir = out_path(out, "identify")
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
    check_warmup(warmup, 10.0)
    if warmup and data is not None:
        raise ConfigError("--warmup applies to the virtual plant's run, not to --data")
    output = open_output(out_dir, "identify")
    if data is not None:
        from hvaclab.hardware.identify import write_log_identification

        with contextlib.closing(output), progress.task(f"identify: the log {data}"):
            summary = write_log_identification(
                data, output.staging, sample_time=sample_time, train_fraction=train_fraction,
                estimator=estimator, meta={"command_line": RUN["command_line"],
                                           "hvaclab_version": __version__},
            )  # fmt: skip
            output.commit()
        print(summary)
        print(f"wrote {out_dir}/orders.csv, model.json, samples.csv, mismatch.json")
        return
    doing = f"identify: {signal} excitation, {estimator} order search, figures"
    with contextlib.closing(output), progress.task(doing):
        t0 = time.perf_counter()
        scenario = Scenario(warmup_hours=warmup)
        plant = scenario.plant()  # the benchmark's plant with --warmup 24
        log.info("identify: %s excitation run started", signal)
        result = identification(
            plant, signal, sample_time, seed=seed, train_fraction=train_fraction,
            estimator=estimator, warmup=warmup * 3600.0,
        )  # fmt: skip
        compute = time.perf_counter() - t0
        stage = output.staging
        io.write_frame_csv(stage / "orders.csv", result.table.set_index("output"))
        meta = {**result.meta(), "designed_on": plant_fingerprint(plant),
                "command_line": RUN["command_line"], "hvaclab_version": __version__,
                "seed": seed, "compute_time_s": compute,
                "warmup": {"hours": warmup, "weather": scenario.warmup_weather}}  # fmt: skip
        save_model(stage / "model.json", result.system, arx=result.models, meta=meta)
        data, predictions = result.data, result.predictions()
        for name, axes in (
            (
                "data",
                plot_identification_data(data, start=plant.weather.start, warmup_hours=warmup),
            ),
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
    wall = time.perf_counter() - started()

    console = make_console()
    console.print(_table(result, signal, estimator, sample_time))
    fits = ", ".join(f"{k} {v:.1f} %" for k, v in result.fit_test_pct.items())
    poles = ", ".join(f"{k} {v:.4f}" for k, v in result.pole_max().items())
    console.print(
        Text(
            f"chosen {result.selected.label} (FPE minimum {result.fpe_min.label}, "
            f"nAIC minimum {result.naic_min.label}, both multi-output in °C and kW; unstable "
            f"structures are never chosen); test FIT: {fits}; largest pole modulus: {poles}"
        )
    )
    console.print(Text(_data_note(warmup, plant)))
    console.print(
        Text(
            f"wrote {out_dir}/orders.csv, model.json, figures in {wall:.1f} s (identification "
            f"{compute:.1f} s)"
        )
    )


#: Structures of the printed table (the study's Table 2 shows the best few).
TABLE_ROWS = 6


def _table(result, signal: str, estimator: str, sample_time: float):
    """The best structures by test FIT, and the chosen one and the criteria's minima always.

    Each marked; one the best rows do not hold is added below them.
    """
    from rich.table import Table
    from rich.text import Text

    from hvaclab.ident import summary_table

    rows = summary_table(result.table)
    marks = {result.selected.label: ["chosen"]}
    marks.setdefault(result.fpe_min.label, []).append("FPE minimum")
    marks.setdefault(result.naic_min.label, []).append("nAIC minimum")
    shown = rows.head(TABLE_ROWS)
    extra = rows[rows["structure"].isin(marks) & ~rows["structure"].isin(shown["structure"])]
    table = Table(
        title=Text(f"hvaclab identify: {signal} excitation, {estimator}, Ts = {sample_time:g} s")
    )
    for name in ("structure", "FPE (multi)", "nAIC (multi)", "mean FIT [%]", "stable", ""):
        table.add_column(Text(name), justify="left" if name == "" else "right")
    for _, row in [*shown.iterrows(), *extra.iterrows()]:
        cells = (
            str(row["structure"]),
            f"{row['fpe_multi']:.4g}",
            f"{row['naic_multi']:.2f}",
            f"{row['fit_sim_test']:.2f}",
            "yes" if row["stable"] else "no",
            ", ".join(marks.get(row["structure"], [])),
        )
        table.add_row(*(Text(v) for v in cells), end_section=row.name == shown.index[-1])
    return table


def _data_note(warmup: float, plant) -> str:
    """What the run identified on, beside what ``hvaclab benchmark`` identifies on."""
    hours = plant.weather.duration / 3600.0 - warmup
    if warmup:
        return (
            f"identified on the bundled {hours:g} h after a {warmup:g} h warm-up (run, not "
            "recorded)" + (", as hvaclab benchmark identifies" if warmup == 24.0 else "")
        )
    return (
        f"identified on the bundled {hours:g} h alone (the study's data); hvaclab benchmark "
        "identifies on the 48 h after its 24 h warm-up (run, not recorded; --warmup 24 gives "
        "its choice)"
    )
