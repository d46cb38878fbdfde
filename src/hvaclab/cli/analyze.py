"""``hvaclab analyze``: a log of ``hvaclab run``, its KPIs per period and A/B comparison."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from hvaclab.cli.common import out_path
from hvaclab.errors import ConfigError


def analyze(
    log: Annotated[Path, typer.Argument(help="The SQLite log of hvaclab run.")],
    out: Annotated[Path | None, typer.Option(help="Output folder.")] = None,
    comfort: Annotated[
        str | None, typer.Option(help="Comfort definition of the KPIs (default: study).")
    ] = None,
    base: Annotated[
        str,
        typer.Option(
            help="Base temperature of the cooling degree-hours [°C], or auto: the base at "
            "which the daily fits leave the least residual (variable-base degree-days)."
        ),
    ] = "18",
):
    """The benchmark's KPIs per controller period of a log, and an A/B comparison of daily energy.

    The comparison is weather-normalised (ASHRAE Guideline 14), made when the log has enough days
    of each controller.

    Writes periods.csv, days.csv and analysis.json to --out (default results/analyze).
    """
    from hvaclab.comfort import comfort_definition, default_band
    from hvaclab.hardware.analysis import analyze_log, format_analysis
    from hvaclab.io import write_frame_csv, write_json

    band = comfort_definition(comfort) if comfort is not None else default_band()
    out_dir = out_path(out, "analyze")
    if base == "auto":
        base_temp: float | str = base
    else:
        try:
            base_temp = float(base)
        except ValueError:
            raise ConfigError(f"--base {base!r}: a temperature in °C or auto") from None
        if not -50.0 < base_temp < 60.0:
            raise ConfigError(f"--base {base_temp:g} °C is outside (-50, 60)")
    result = analyze_log(log, band=band, base_temp=base_temp)
    out_dir.mkdir(parents=True, exist_ok=True)
    # First columns that name their rows (the period's number, the day), not a blank index.
    write_frame_csv(out_dir / "periods.csv", result.periods.rename_axis("period"))
    write_frame_csv(out_dir / "days.csv", result.days.set_index("day"))
    write_json(out_dir / "analysis.json", result.to_dict())
    print(format_analysis(result))
    print(f"wrote {out_dir}/periods.csv, days.csv, analysis.json")
