"""The sweep's report: a results store's tables and figures (``hvaclab sweep --report``)."""

from __future__ import annotations

import math
from pathlib import Path

from hvaclab import io
from hvaclab.bench.home_table import home_table
from hvaclab.bench.store import ResultStore
from hvaclab.bench.sweep import DEFAULT_OUT, forecast_table, savings_table
from hvaclab.control import reference_id
from hvaclab.report.figures import plot_forecast, plot_savings, save_figure


def report(out=DEFAULT_OUT, console=None) -> dict:
    """
    Aggregate the store in ``out`` into tables and figures, and print the savings table.

    The files are ``report/savings.csv``, ``report/forecast.csv``, ``report/savings.png`` and
    ``report/forecast.png``; with cases that have a tariff, ``report/home.csv``
    (:func:`~hvaclab.bench.home_table.home_table`).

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
    if len(frame) and "tariff" in frame and (frame["tariff"].fillna("") != "").any():
        written["home.csv"] = str(io.write_frame_csv(folder / "home.csv", home_table(frame)))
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
