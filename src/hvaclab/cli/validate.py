"""``hvaclab validate``: the plant's steady states beside ASHPC and an independent reference."""

from __future__ import annotations

import contextlib
import time
from pathlib import Path
from typing import Annotated

import typer

from hvaclab.cli.common import log, make_console, open_output, out_path, started


def validate(
    out: Annotated[Path | None, typer.Option(help="Output folder.")] = None,
    source: Annotated[
        list[Path] | None,
        typer.Option(
            help="A further file of variable-speed performance data (the bundled sources' TOML "
            "format, docs/validation.md) to set beside the plant; repeatable."
        ),
    ] = None,
):
    """The plant's steady states beside ASHPC (the study's Table 1) and independent references.

    The references are EnergyPlus's variable-speed DX coil curves (HeatPumpVSAS.idf), cooling
    and heating, and published variable-speed units (NEEP data), none sharing code with the
    plant; also prints the plant's EN 14825 SEER and SCOP (three seasons).
    """
    from hvaclab.sizing import sources

    extra = [unit for path in source or [] for unit in sources.load_source(path)]  # checked first
    out_dir = out_path(out, "validate")
    output = open_output(out_dir, "validate")
    from hvaclab import progress

    doing = "validate: the plant beside ASHPC and the reference, SEER, figure"
    with contextlib.closing(output), progress.task(doing):
        data = _validate_files(output)
        heating = _sources_files(output, extra)
        output.commit()
    wall = time.perf_counter() - started()
    _print_validation(out_dir, wall, *data)
    _print_sources(*heating)


def _sources_files(output, extra) -> tuple:
    """The plant beside the published units, the EnergyPlus heating coil and SCOP: the files."""
    import pandas as pd

    from hvaclab import io
    from hvaclab.plant.heat_pump import HeatPumpParams
    from hvaclab.sizing import heating_rating, plant_sources, sources
    from hvaclab.sizing.cycling import degradation_coefficient
    from hvaclab.sizing.seer import seer

    hp = HeatPumpParams()
    units = [*sources.load_sources(), *extra]
    rows = plant_sources.comparison(hp, units)
    spread = plant_sources.spread_check(hp, units)
    heating = heating_rating.heating_reference_comparison(hp)
    # EN 14825's degradation coefficients from the dynamic plant (its cyclic test).
    cycling = {m: degradation_coefficient(hp, mode=m) for m in ("cool", "heat")}
    cd, cdh = cycling["cool"].cd, cycling["heat"].cd
    scops = {
        "plant": heating_rating.plant_scop(hp),
        f"plant, its own Cdh {cdh:.3f}": heating_rating.plant_scop(hp, cdh=cdh),
        "energyplus": heating_rating.reference_scop(hp),
        **heating_rating.source_scops(units),
    }
    stage = output.staging
    io.write_frame_csv(stage / "sources.csv", pd.DataFrame(rows).set_index("unit"))
    own_seer = seer(hp, cd=cd)
    degradation = {
        m: {"cd": r.cd, "cd_default": r.cd_default, "clf": r.clf, "plf": r.plf}
        for m, r in cycling.items()
    }
    io.write_json(
        stage / "sources.json",
        {"points": rows, "spread": spread, "heating_reference": heating, "scop": scops,
         "rms": {m: plant_sources.rms_residual(rows, m) for m in sources.MODES},
         "degradation": degradation, "seer_own_cd": own_seer["seer"]},
    )  # fmt: skip
    return rows, spread, heating, scops, degradation, own_seer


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
    return rows, comparison, rating


def _print_validation(out_dir: Path, wall: float, rows, comparison, rating) -> None:
    from rich.table import Table
    from rich.text import Text

    # Every table: the plant first, then what it is compared with, then the plant's difference.
    table = Table(title=Text("hvaclab validate: plant / ASHPC [kW], plant vs ASHPC [%]"))
    for name in ("T_out °C", "u", "cooling", "compressor", "condenser"):
        table.add_column(Text(name), justify="right")
    for row in rows:
        a, p, e = row["ashpc"], row["plant"], row["error_pct"]
        cells = [f"{row['temp_out']:g}", f"{row['speed']:g}" + (" *" if row["warning"] else "")]
        cells += [
            f"{p[k] / 1e3:.2f} / {a[k] / 1e3:.2f} {e[k]:+.1f}%"
            for k in ("power_cool", "power_comp", "power_cond")
        ]
        table.add_row(*(Text(c) for c in cells))
    console = make_console()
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
            f"wrote {out_dir}/validation.csv, reference.csv, validation.json, validation.png, "
            f"sources.csv, sources.json in {wall:.2f} s"
        )
    )


def _print_sources(rows, spread, heating, scops, degradation, own_seer) -> None:
    from rich.table import Table
    from rich.text import Text

    from hvaclab.sizing import plant_sources

    console = make_console()
    table = Table(
        title=Text(
            "independent units (NEEP data, AHRI basis: net capacity, whole unit): COP over the "
            "unit's rated COP at the same capacity ratio, plant / source, plant minus source"
        )
    )
    for name in ("mode", "T_out °C", "unit", "speed", "capacity ratio", "COP ratio", "COP"):
        table.add_column(Text(name), justify="right")
    for r in rows:
        mark = "" if r["inside"] else " *"
        table.add_row(
            Text(r["mode"]), Text(f"{r['temp_out']:.1f}"), Text(r["unit"]), Text(r["speed"]),
            Text(f"{r['capacity_ratio']:.2f}{mark}"),
            Text(f"{r['plant_cop_ratio']:.2f} / {r['cop_ratio']:.2f} {r['residual']:+.2f}"),
            Text(f"{r['plant_cop']:.2f} / {r['cop']:.2f}"),
        )  # fmt: skip
    console.print(table)
    console.print(
        Text(
            "* outside the plant's capacity range (left out of the RMS). RMS residual of the "
            f"COP ratio: cooling {plant_sources.rms_residual(rows, 'cooling'):.3f}, heating "
            f"{plant_sources.rms_residual(rows, 'heating'):.3f}"
        )
    )
    for c in spread:
        console.print(
            Text(
                f"minimum speed, {c['mode']} at {c['temp_out']:.1f} °C: plant COP ratio "
                f"{c['plant']:.2f}, sources {c['low']:.2f}..{c['high']:.2f} (median "
                f"{c['median']:.2f}, {c['count']} units) "
                + ("inside" if c["inside"] else "OUTSIDE")
            )
        )
    ref = Table(
        title=Text(
            "independent reference, heating (EnergyPlus HeatPumpVSAS.idf variable-speed heating "
            "coil, its frost and defrost; plant: clean coil): plant / reference"
        )
    )
    for name in ("T_out °C", "capacity fraction", "capacity [kW]", "COP"):
        ref.add_column(Text(name), justify="right")
    for r in heating:
        p, e = r["plant"], r["reference"]
        ref.add_row(
            Text(f"{r['temp_out']:g}"), Text(f"{r['fraction']:.2f}"),
            Text(f"{p['capacity'] / 1e3:.2f} / {e['capacity'] / 1e3:.2f}"),
            Text(f"{p['cop']:.2f} / {e['cop']:.2f}"),
        )  # fmt: skip
    console.print(ref)
    table = Table(
        title=Text("EN 14825 SCOP (reference heating seasons, Reg. (EU) 206/2012): SCOP / SCOPon")
    )
    for name in ("unit", "average", "warmer", "colder"):
        table.add_column(Text(name), justify="right")
    for name, seasons in scops.items():
        table.add_row(
            Text(name),
            *(Text(f"{seasons[c]['scop']:.2f} / {seasons[c]['scop_on']:.2f}")
              for c in ("average", "warmer", "colder")),
        )  # fmt: skip
    console.print(table)
    cool, heat = degradation["cool"], degradation["heat"]
    console.print(
        Text(
            "EN 14825 degradation from the dynamic plant (cyclic test D, 6 min on / 24 min off "
            f"at minimum speed): Cd {cool['cd']:.3f} (cooling), Cdh {heat['cd']:.3f} (heating), "
            f"against the standard's default {cool['cd_default']:g}; SEER with the plant's Cd "
            f"{own_seer['seer']:.2f}"
        )
    )
    console.print(
        Text(
            "the plant's SCOP is its clean coil's (no defrost losses); the sources give no "
            "cooling points at EN 14825's A-D, so no SEER of theirs"
        )
    )
