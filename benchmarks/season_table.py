"""
The user guide's season table, from a season benchmark's output folder.

Reads ``kpis.json`` and ``monthly.csv`` of ``hvaclab benchmark --days N`` and prints, per
controller, each month's electrical energy / seasonal COP / hot discomfort / starts per day, the
season's end-state-corrected energy, its own discomfort (the recommendation's:
``discomfort_attributable``) and the weekly saving against the reference (mean ± standard
deviation over the whole weeks), as a Markdown table; then the free-floating house's discomfort
and each controller's saving over the season. docs/user-guide.md's table is this script's output
for the run it names.

Run: ``python benchmarks/season_table.py OUT`` (``OUT`` the benchmark's ``--out`` folder).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pandas as pd


def season_table(out: Path) -> str:
    """The Markdown table and the lines below it for the benchmark written to ``out``."""
    kpis = json.loads((out / "kpis.json").read_text())
    monthly = pd.read_csv(out / "monthly.csv")
    months = list(dict.fromkeys(monthly["month"]))
    spread = kpis["season"]["weekly_savings"]["spread"]
    reference = kpis["season"]["weekly_savings"]["reference"]
    recommended = kpis["recommendation"]["controller"]
    head = (
        ["controller"]
        + [f"{m} kWh / COP / hot K h / starts/d" for m in months]
        + ["season kWh (corrected)", "own discomfort [K h]",
           f"weekly saving vs {reference} mean ± sd [%]"]
    )  # fmt: skip
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for cid, k in kpis["controllers"].items():
        rows = monthly[monthly["controller"] == cid].set_index("month")
        cells = [cid + (" *" if cid == recommended else "")]
        for m in months:
            r = rows.loc[m]
            cells.append(f"{r.energy_elec:.1f} / {r.cop_seasonal:.2f} / {r.discomfort_hot:.1f}"
                         f" / {r.starts_per_day:.1f}")  # fmt: skip
        cells.append(f"{k['energy_elec_corrected']:.1f}")
        cells.append(f"{k['discomfort_attributable']:.1f}")
        s = spread.get(cid) or {}
        mean, sd = s.get("mean"), s.get("std")  # None without a whole week (sd: two)
        saving = "-" if cid == reference or mean is None else f"{mean:+.1f}"
        cells.append(saving + (f" ± {sd:.1f}" if saving != "-" and sd is not None else ""))
        lines.append("| " + " | ".join(cells) + " |")
    free = kpis["free_floating"]["kpis"]
    lines.append("")
    lines.append(f"free-floating house: {free['discomfort_cold']:.0f} K h below the band, "
                 f"{free['discomfort_hot']:.0f} K h above it, "
                 f"{free['temp_in_mean']:.1f} °C mean")  # fmt: skip
    base = kpis["controllers"][reference]["energy_elec_corrected"]
    lines.append("season saving vs " + reference + ": " + ", ".join(
        f"{cid} {100 * (1 - k['energy_elec_corrected'] / base):+.1f} %"
        for cid, k in kpis["controllers"].items() if cid != reference))  # fmt: skip
    made = f"hvaclab {kpis['hvaclab_version']}, {kpis['provenance']['created']}"
    lines.append(f"limit {kpis['recommendation']['limit']:g} K h; {made}")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[1])
    parser.add_argument("out", type=Path, help="the season benchmark's output folder")
    print(season_table(parser.parse_args().out))


if __name__ == "__main__":
    main()
