"""The report's section on a run whose unit heats.

The modes month by month, and each season's verdict.
"""

from __future__ import annotations

import html
import math

#: The monthly columns of a run that heats, with their headers and digits.
YEAR_COLUMNS = (
    ("energy_elec_heat", "heating: electrical energy [kWh]", 1),
    ("energy_heat", "heating: heat delivered [kWh]", 0),
    ("cop_heat", "heating: seasonal COP", 2),
    ("energy_defrost", "defrosts: heat into the outdoor coil [kWh]", 1),
    ("energy_elec_cool", "cooling: electrical energy [kWh]", 1),
    ("energy_cool", "cooling: cooling delivered [kWh]", 0),
    ("cop_cool", "cooling: seasonal COP", 2),
    ("discomfort_cold", "too cold [K h]", 1),
    ("discomfort_hot", "too warm [K h]", 1),
    ("starts", "compressor starts", 0),
    ("changeovers", "changes of mode", 0),
)


def _fmt(value, digits: int) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{value:.{digits}f}"


def year_section(result, max_discomfort: float) -> list[str]:
    """
    A long run that heats, month by month and mode by mode, and the verdict of each season.

    Parameters
    ----------
    result : BenchmarkResult
        With its :attr:`~hvaclab.bench.benchmark.BenchmarkResult.monthly` tables.
    max_discomfort : float
        The recommendation's limit per 48 h. [K h]

    Returns
    -------
    list of str
        HTML fragments.
    """
    esc = html.escape
    ids = list(result.monthly)
    if not ids:
        return []
    months = list(result.monthly[ids[0]].index)
    scenario = result.scenario
    bands = [f"heating {scenario.heating_band.lower:g}-{scenario.heating_band.upper:g} °C",
             f"cooling {scenario.band.lower:g}-{scenario.band.upper:g} °C"]  # fmt: skip
    change = scenario.changeover
    parts = [
        "<h2>Heating and cooling, month by month</h2>",
        f"<p>The unit ran in {esc(' and '.join(scenario.modes))} ({esc(', '.join(bands))} on "
        f"{esc(scenario.band.basis)} temperature; scored on {esc(result.band.label)}: too cold "
        "below it, too warm above it). Changeover: a "
        f"{change.deadband:g} K deadband around the middle of the year's band, at least "
        f"{change.min_hours:g} h between changes. Each mode's electricity counts the steps the "
        "unit was in that mode (standby and the crankcase heater included); the two add up to "
        "the month's energy.</p>",
    ]
    head = "".join(f"<th>{esc(m)}</th>" for m in months)
    for key, label, digits in YEAR_COLUMNS:
        rows = []
        for cid in ids:
            values = result.monthly[cid][key].reindex(months) if key in result.monthly[cid] else []
            cells = "".join(f"<td>{_fmt(v, digits)}</td>" for v in values)
            rows.append(f"<tr><td>{esc(cid)}</td>{cells}</tr>")
        parts += [f"<h3>{esc(label)}</h3>", f"<table><tr><th>controller</th>{head}</tr>",
                  *rows, "</table>"]  # fmt: skip
    verdicts = result.season_verdicts(max_discomfort)
    if verdicts:
        head = "".join(f"<th>{esc(name)}</th>" for name in verdicts)
        rows = []
        for cid in ids:
            cells = "".join(
                f"<td>{_fmt(v['energy_elec'].get(cid), 1)} / {_fmt(v['discomfort'].get(cid), 1)}"
                "</td>"
                for v in verdicts.values()
            )
            rows.append(f"<tr><td>{esc(cid)}</td>{cells}</tr>")
        best = "".join(
            f"<td><b>{esc(v['recommended'] or 'none')}</b> (limit {v['limit']:.1f} K h)</td>"
            for v in verdicts.values()
        )
        parts += [
            "<h3>The seasons: energy [kWh] / discomfort [K h], and each season's verdict</h3>",
            "<p>The least energy within the comfort limit over each season (its length's share "
            "of the limit); not end-state corrected, the correction being the whole run's.</p>",
            f"<table><tr><th>controller</th>{head}</tr>", *rows,
            f"<tr><td>recommended</td>{best}</tr>", "</table>",
        ]  # fmt: skip
    return parts
