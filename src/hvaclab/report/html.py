"""
The benchmark's HTML report: one self-contained page that a manager can read.

The recommendation comes first, then the table, the savings, the study's results beside ours, and
the figures (embedded as PNG data). No physics here: everything comes from the benchmark result.
"""

from __future__ import annotations

import base64
import html
import math

from hvaclab.bench.kpis import END_STATE_UNITS, KPI_UNITS
from hvaclab.bench.ranking import (
    ACCEPTABLE_DISCOMFORT,
    LIMIT_HOURS,
    draws,
    ranking_discomfort,
    ranking_energy,
    recommend,
)
from hvaclab.bench.savings import saving_split
from hvaclab.control import reference_id, role_id
from hvaclab.report.home import home_section
from hvaclab.report.year import year_section

#: KPIs shown in the report's table, in order, with their column headings.
TABLE_KPIS = (
    ("energy_elec", "energy"),
    ("heat_stored_end", "heat stored over the period, vs reference"),
    ("energy_elec_corrected", "energy, end-state corrected"),
    ("energy_correction_uncertainty", "± correction"),
    ("power_elec_mean", "mean power"),
    ("power_elec_peak_15min", "peak 15 min"),
    ("temp_in_mean", "mean indoor"),
    ("discomfort", "discomfort"),
    ("violation_max", "worst violation"),
    ("time_in_band", "time in band"),
    ("compressor_starts", "starts"),
    ("cop_mean", "COP"),
    ("solve_time_us_p99", "step p99"),
)
#: Units of the table's columns: the KPIs' and the end-state correction's.
_UNITS = {**KPI_UNITS, **END_STATE_UNITS, "discomfort_attributable": "K h"}

_STYLE = """
body { font-family: -apple-system, "Segoe UI", Roboto, Helvetica, Arial, sans-serif;
       max-width: 1100px; margin: 2em auto; padding: 0 1em; color: #222; line-height: 1.45; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; } h2 { margin-top: 1.8em; }
.lead { font-size: 1.1em; background: #f3f7fb; border-left: 4px solid #2a6fb0;
        padding: 0.8em 1em; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.92em; }
th, td { border-bottom: 1px solid #ddd; padding: 0.3em 0.7em; text-align: right; }
th:first-child, td:first-child { text-align: left; }
th { background: #f0f0f0; } tr.best td { font-weight: 600; background: #eef8ee; }
img { max-width: 100%; height: auto; border: 1px solid #eee; margin: 0.4em 0; }
.note { color: #555; font-size: 0.9em; }
"""


def _fmt(value, digits=2) -> str:
    """A table cell: the same decimals for every value of a column, whatever its size.

    A season's 1054.53 kWh beside 738.59 kWh, not "1,055" beside "738.59".
    """
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "&ndash;"
    if isinstance(value, int) and not isinstance(value, bool):  # counts stay whole
        return f"{value:d}"
    return f"{value:.{digits}f}"


def _img(png: bytes, alt: str) -> str:
    data = base64.b64encode(png).decode("ascii")
    return f'<img src="data:image/png;base64,{data}" alt="{html.escape(alt)}">'


def _saving(kpi_table, cid, reference) -> float | None:
    """The saving against ``reference``: ``100 (1 - E / E_reference)`` [%], positive = less.

    The sign of every saving hvaclab reports (a sweep's, a season's weekly, the sensitivity's);
    on the energy the ranking counts.
    """
    if reference not in kpi_table:
        return None
    ref = ranking_energy(kpi_table[reference])
    return 100.0 * (1.0 - ranking_energy(kpi_table[cid]) / ref) if ref > 0 else None


def _compared(saving_pct: float, noun: str, other: str) -> str:
    """A saving in words.

    ``17 % less energy than X``, ``4 % more than X``, ``about as much as X``.
    """
    if round(saving_pct) == 0:
        return f"about as much {noun}as {other}"
    return f"{abs(saving_pct):.0f} % {'less' if saving_pct > 0 else 'more'} {noun}than {other}"


def render_report(
    result,
    figures: dict[str, bytes],
    *,
    wall_time: float | None,
    version: str,
    study_table: dict,
    max_discomfort: float = ACCEPTABLE_DISCOMFORT,
    sensitivity=None,
    provenance: dict | None = None,
    compute_time: float | None = None,
) -> str:
    """
    The report page.

    Parameters
    ----------
    result : BenchmarkResult
        The benchmark.
    figures : dict of str to bytes
        PNG images by name: ``weather``, ``identification``, ``comparison`` and
        ``run-<id>`` per controller.
    wall_time : float
        Seconds the benchmark took. [s]
    version : str
        hvaclab version.
    study_table : dict
        The study's Table 4 (controller id -> mean power, mean indoor, mean cooling).
    max_discomfort : float, default 0.5
        The recommendation's comfort limit per 48 h of period
        (:meth:`~hvaclab.bench.benchmark.BenchmarkResult.comfort_limit`). [K h]
    sensitivity : Sensitivity, optional
        :func:`hvaclab.bench.sensitivity.ranking_sensitivity`'s tables (``--sensitivity``).
    provenance : dict, optional
        :func:`hvaclab.bench.provenance.provenance`'s record (shown at the end of the page).
    compute_time : float, optional
        Seconds of the designs and runs alone. [s]

    Returns
    -------
    str
        HTML.
    """
    table = result.kpi_table()
    limit = result.comfort_limit(max_discomfort)
    best = recommend(table, limit)
    tied = draws(table, limit)
    reference, thermostat = reference_id(), role_id("thermostat")
    esc = html.escape
    weather = result.weather
    band = result.band
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>hvaclab benchmark: {esc(weather.name)}</title>",
        f"<style>{_STYLE}</style></head><body>",
        "<h1>Residential cooling: controller benchmark</h1>",
        f'<p class="note">{esc(weather.name)}, {weather.duration / 3600:g} h from '
        f"{weather.start:%Y-%m-%d %H:%M}; comfort {esc(band.label)} "
        f"({esc(band.source or 'user-defined')}); "
        f"forecast {esc(result.forecast)}; hvaclab {esc(version)}; "
        f"{_times(wall_time, compute_time)}.</p>",
    ]
    failures = getattr(result, "failures", {}) or {}
    if failures:
        items = "".join(f"<li><b>{esc(c)}</b>: {esc(m)}</li>" for c, m in failures.items())
        parts.append(
            f'<p class="lead"><b>{len(failures)} controller(s) failed</b> and are left out of '
            f"every table below:</p><ul>{items}</ul>"
        )
    if best is not None:
        k = table[best]
        vs_pi = _saving(table, best, reference)
        vs_onoff = _saving(table, best, thermostat)
        clauses = []
        if vs_onoff is not None and best != thermostat:
            clauses.append(_compared(vs_onoff, "energy ", "On-Off"))
        if vs_pi is not None and best != reference:
            clauses.append(_compared(vs_pi, "", "PI with hysteresis"))
        parts.append(
            f'<p class="lead"><b>Recommendation: {esc(best)}.</b> Over the period it used '
            f"{ranking_energy(k):.1f} kWh, counting the heat it left in the house over the "
            "period beyond PI + hysteresis "
            f"({'; '.join(clauses) or 'the least energy'}), kept "
            f"the indoor {band.basis} temperature in the comfort band {k['time_in_band']:.0f} % "
            f"of the time with "
            f"{k['discomfort']:.2f} K h of discomfort{_own_discomfort(result, k)}, and started "
            f"the compressor {k['compressor_starts']:.0f} times. It is the least-energy "
            f"controller among those with at most {_limit_text(result, max_discomfort)} of "
            "discomfort of their own"
            + (
                f"; a draw with {esc(', '.join(tied))}: their corrected energies differ from "
                "its by less than the end-state corrections' uncertainty"
                if tied
                else ""
            )
            + ".</p>"
        )
    else:
        least = min(table, key=lambda c: ranking_discomfort(table[c])) if table else None
        parts.append(
            f'<p class="lead"><b>No recommendation.</b> None of the controllers kept the '
            f"discomfort at or below {_limit_text(result, max_discomfort)} over the period"
            + (
                f" (the least: {esc(least)}, {ranking_discomfort(table[least]):.2f} K h)"
                if least is not None
                else ""
            )
            + ". Widen the limit (<code>--max-discomfort</code>) or compare other "
            "controllers.</p>"
        )
    # KPI table (with each controller's own discomfort where the house is cold on its own).
    columns = list(TABLE_KPIS)
    if result.discounted:
        at = [key for key, _ in columns].index("discomfort") + 1
        columns.insert(at, ("discomfort_attributable", "own discomfort"))
    head = "".join(
        f"<th>{esc(label)}<br><span class='note'>[{esc(_UNITS.get(key, ''))}]</span></th>"
        for key, label in columns
    )
    rows = []
    for cid, k in table.items():
        cls = ' class="best"' if cid == best else ""
        cells = "".join(f"<td>{_fmt(k.get(key))}</td>" for key, _ in columns)
        rows.append(f"<tr{cls}><td>{esc(cid)}</td>{cells}</tr>")
    parts += ["<h2>Results</h2>", f"<table><tr><th>controller</th>{head}</tr>",
              *rows, "</table>"]  # fmt: skip
    # Savings.
    rows = []
    for cid in table:
        split = saving_split(table[reference], table[cid]) if reference in table else {}
        rows.append(
            f"<tr><td>{esc(cid)}</td><td>{_fmt(_saving(table, cid, thermostat), 1)}</td>"
            f"<td>{_fmt(_saving(table, cid, reference), 1)}</td>"
            f"<td>{_fmt(split.get('delivered_less_pct'), 1)}</td>"
            f"<td>{_fmt(split.get('better_cop_pct'), 1)}</td></tr>"
        )
    parts += [
        "<h2>Energy against the baselines</h2>",
        "<p>Saving of electrical energy (end-state corrected), in percent: positive is less "
        "energy, as in the sweeps' and the season's savings. A saving against PI + "
        "hysteresis splits exactly into the electricity PI + hysteresis would have spent on the "
        "cooling the controller did not deliver (<i>delivered less</i>, paid in a warmer house "
        "or heat left in its mass) and what the controller saved on what it did deliver by "
        "running at a better COP (<i>better COP</i>: slower, at part load), both in percent of "
        "PI + hysteresis's energy.</p>",
        "<table><tr><th>controller</th><th>saving vs On-Off [%]</th>"
        "<th>saving vs PI + hysteresis [%]</th><th>saving: delivered less [%]</th>"
        "<th>saving: better COP [%]</th></tr>",
        *rows,
        "</table>",
    ]
    if getattr(result, "home_kpis", None):
        parts += home_section(result, figures)
    if sensitivity is not None:
        parts += sensitivity_section(sensitivity)
    if result.monthly:
        parts += season_section(result, figures)
        if result.scenario.heats:
            parts += year_section(result, max_discomfort)
    # The study beside hvaclab.
    rows = []
    ref_study = study_table.get(reference)
    ref_ours = table.get(reference)
    for cid, (p_study, t_study, q_study) in study_table.items():
        ours = table.get(cid)
        ratio_study = p_study / ref_study[0] if ref_study else None
        ratio_ours = ours["energy_elec"] / ref_ours["energy_elec"] if ours and ref_ours else None
        rows.append(
            f"<tr><td>{esc(cid)}</td><td>{_fmt(ratio_study)}</td><td>{_fmt(ratio_ours)}</td>"
            f"<td>{_fmt(t_study)}</td><td>{_fmt(ours['temp_in_mean'] if ours else None)}</td>"
            f"<td>{_fmt(q_study)}</td>"
            f"<td>{_fmt(ours['power_cool_mean'] if ours else None)}</td></tr>"
        )
    parts += [
        "<h2>The study beside hvaclab</h2>",
        "<p>The study's Table 4 and our run, as energy ratios to PI + hysteresis (the plants "
        "differ, and the study's power column looks mis-scaled against its cooling column, so "
        "absolute powers do not compare). See docs/study-comparison.md for the reasons.</p>",
        "<table><tr><th>controller</th><th>energy ratio, study</th><th>energy ratio, hvaclab"
        "</th><th>mean indoor, study [°C]</th><th>mean indoor, hvaclab [°C]</th>"
        "<th>mean cooling, study [kW]</th><th>mean cooling, hvaclab [kW]</th></tr>",
        *rows,
        "</table>",
    ]
    ident = result.identification
    fits = ", ".join(f"{esc(n)} {v:.1f} %" for n, v in ident.fit_test_pct.items())
    parts += [
        "<h2>Figures</h2>",
        _img(figures["comparison"], "comparison of the controllers"),
        _img(figures["weather"], "outdoor temperature and irradiance"),
        f"<p>{esc(_sentence(result.identification_note()))}. Simulation FIT on the test "
        f"part: {fits}.</p>",
        _img(figures["identification"], "identification run"),
    ]
    for cid in table:
        parts += [f"<h3>{esc(cid)}</h3>", _img(figures[f"run-{cid}"], f"run of {cid}")]
    if provenance is not None:
        parts += provenance_section(provenance)
    parts.append("</body></html>")
    return "\n".join(parts)


def _sentence(text: str) -> str:
    """``text`` with its first letter upper case (the rest as it is)."""
    return text[:1].upper() + text[1:]


def _limit_text(result, max_discomfort: float) -> str:
    """The recommendation's limit in words.

    It says how discomfort is counted when the house is cold without cooling.
    """
    hours = result.weather.duration / 3600.0
    limit = result.comfort_limit(max_discomfort)
    text = f"{limit:.3g} K h"
    if abs(hours - LIMIT_HOURS) > 1e-9:
        text += f" ({max_discomfort:g} K h per {LIMIT_HOURS:g} h)"
    return text


def _own_discomfort(result, row: dict) -> str:
    """How much of a controller's discomfort is its own, when the house is cold without cooling.

    Nothing when it is not.
    """
    if not result.discounted:
        return ""
    own = ranking_discomfort(row)
    if result.modes == ("heat",):
        return (
            f", {own:.1f} K h of it the heating's own (the other {row['discomfort'] - own:.1f} "
            "K h are above the band, where the house is without heating too: a heating-only "
            "unit cannot cool it)"
        )
    return (
        f", {own:.1f} K h of it the cooling's own (the other {row['discomfort'] - own:.1f} K h "
        "are below the band, where the house is without cooling too: a cooling-only unit "
        "cannot warm it)"
    )


def _times(wall_time, compute_time) -> str:
    if wall_time is None:
        return "time not measured"
    text = f"wall time {wall_time:.1f} s"
    if compute_time is not None:
        text += f" (designs and runs {compute_time:.1f} s)"
    return text


def provenance_section(record: dict) -> list[str]:
    """What produced the page, as a short table and the full record.

    Version, command, weather, house, unit, comfort, settings, models, seeds and times.
    """
    import json

    esc = html.escape
    weather = record.get("weather", {})
    house, unit = record.get("house", {}), record.get("heat_pump", {})
    rows = [
        ("hvaclab", record.get("hvaclab_version")),
        ("command", record.get("command_line") or "(from Python)"),
        ("weather", f"{weather.get('name')} ({weather.get('source')}), {weather.get('start')} "
                    f"to {weather.get('end')}, plant step {weather.get('plant_step_s')} s"),
        ("house", f"{house.get('preset') or 'as configured'} (hash {house.get('hash')})"),
        ("unit", f"{unit.get('preset') or 'as configured'} (hash {unit.get('hash')})"),
        ("comfort", json.dumps(record.get("comfort"))),
        ("seeds", json.dumps(record.get("seeds"))),
        ("models", "; ".join(f"{name}: {json.dumps(m.get('order', m.get('structure')))}"
                             for name, m in record.get("models", {}).items())),
    ]  # fmt: skip
    cells = "".join(f"<tr><td>{esc(k)}</td><td style='text-align:left'>{esc(str(v))}</td></tr>"
                    for k, v in rows)  # fmt: skip
    full = esc(json.dumps(record, indent=2, default=str))
    return [
        "<h2>Provenance</h2>",
        "<p>What produced this page (the same record is in <code>kpis.json</code>, "
        "<code>provenance</code>), each controller's effective settings included.</p>",
        f"<table>{cells}</table>",
        f"<details><summary>full record</summary><pre>{full}</pre></details>",
    ]


def sensitivity_section(sensitivity) -> list[str]:
    """The ranking-sensitivity tables: savings and discomfort under each comfort reading."""
    esc = html.escape
    table, recs = sensitivity.table, sensitivity.recommended
    bands = list(dict.fromkeys(table.index.get_level_values("band")))
    head = "".join(
        f"<th>{esc(b)}<br><span class='note'>saving / corrected [%]; discomfort air / "
        "operative [K h]</span></th>"
        for b in bands
    )
    rows = []
    for cid in dict.fromkeys(table.index.get_level_values("controller")):
        cells = []
        for b in bands:
            r = table.loc[(b, cid)]
            cells.append(
                f"<td>{_fmt(r['saving_pct'], 1)} / {_fmt(r['saving_corrected_pct'], 1)}; "
                f"{_fmt(r['discomfort_air'])} / {_fmt(r['discomfort_operative'])}</td>"
            )
        rows.append(f"<tr><td>{esc(cid)}</td>{''.join(cells)}</tr>")
    rec_rows = []
    for (band, basis, corrected), r in recs.iterrows():
        name = r["recommended"] if isinstance(r["recommended"], str) else "none"
        kind = "corrected" if corrected else "uncorrected"
        rec_rows.append(
            f"<tr><td>{esc(band)}</td><td>{esc(basis)}</td><td>{kind}</td><td>{esc(name)}</td></tr>"
        )
    return [
        "<h2>How the verdict depends on the comfort definition</h2>",
        f"<p>Savings against {esc(sensitivity.reference)} and discomfort, with each band's "
        "limits setting the set-points and the MPCs' bounds (study 24-27 °C, EN 16798-1 II "
        "23-26 °C, III 22-27 °C), scored on air and on operative temperature, with and without "
        "the end-state correction.</p>",
        f"<table><tr><th>controller</th>{head}</tr>",
        *rows,
        "</table>",
        "<table><tr><th>band</th><th>scored on</th><th>energy</th><th>recommended</th></tr>",
        *rec_rows,
        "</table>",
    ]


#: The monthly columns the season section shows, with their headers.
SEASON_COLUMNS = (
    ("energy_elec", "energy [kWh]", 1),
    ("cop_seasonal", "seasonal COP", 2),
    ("discomfort", "discomfort [K h]", 1),
    ("starts_per_day", "starts per day", 1),
    ("power_elec_peak_15min", "peak 15 min [kW]", 2),
)


def season_section(result, figures: dict[str, bytes]) -> list[str]:
    """A long run month by month.

    A table per KPI (months x controllers), the weekly savings' spread and the season figures.
    """
    from hvaclab.bench.season import savings_spread, weekly_savings

    esc = html.escape
    ids = list(result.monthly)
    months = list(result.monthly[ids[0]].index)
    head = "".join(f"<th>{esc(m)}</th>" for m in months)
    parts = [
        "<h2>The season, month by month</h2>",
        "<p>Each month's KPIs at the plant step (the months' energies add up to the "
        "season's). Seasonal COP: the month's cooling over its electricity.</p>",
    ]
    for key, label, digits in SEASON_COLUMNS:
        rows = []
        for cid in ids:
            values = result.monthly[cid][key].reindex(months)
            cells = "".join(f"<td>{_fmt(v, digits)}</td>" for v in values)
            rows.append(f"<tr><td>{esc(cid)}</td>{cells}</tr>")
        parts += [f"<h3>{esc(label)}</h3>", f"<table><tr><th>controller</th>{head}</tr>",
                  *rows, "</table>"]  # fmt: skip
    reference = reference_id()
    if reference in result.weekly and len(result.weekly[reference]):
        spread = savings_spread(weekly_savings(result.weekly, reference))
        rows = [
            f"<tr><td>{esc(cid)}</td><td>{int(r['weeks'])}</td><td>{_fmt(r['mean'], 1)}</td>"
            f"<td>{_fmt(r['std'], 1)}</td><td>{_fmt(r['min'], 1)}</td><td>{_fmt(r['max'], 1)}"
            "</td></tr>"
            for cid, r in spread.iterrows()
            if cid != reference
        ]
        parts += [
            f"<h3>Weekly savings against {esc(reference)} [%]</h3>",
            "<table><tr><th>controller</th><th>weeks</th><th>mean</th><th>std</th><th>min</th>"
            "<th>max</th></tr>",
            *rows,
            "</table>",
        ]
    for name, alt in (
        ("monthly", "energy by month"),
        ("weekly-savings", "weekly savings"),
        ("carpet", "indoor temperature by hour and day"),
    ):
        if name in figures:
            parts.append(_img(figures[name], alt))
    return parts
