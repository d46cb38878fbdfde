"""
The verdict of a benchmark: which controller to recommend, and which differences are draws.

A draw is a difference too small to rank.
"""

from __future__ import annotations

#: Default discomfort that the recommendation tolerates (``--max-discomfort``), per
#: :data:`LIMIT_HOURS` of period. [K h]
ACCEPTABLE_DISCOMFORT = 0.5

#: The period the limit is given for: the study's 48 h. A period of another length gets the
#: limit in proportion (a 122-day season 30.5 K h: 0.25 K h a day, about a third of a kelvin
#: over 3 % of the hours, the order of the long-term tolerance of EN 15251's Annex G, 3-5 %
#: of the occupied hours outside the range). [h]
LIMIT_HOURS = 48.0


def comfort_limit(max_discomfort: float, hours: float) -> float:
    """The limit over a period of ``hours``: ``max_discomfort`` per :data:`LIMIT_HOURS` [K h]."""
    return max_discomfort * hours / LIMIT_HOURS


def ranking_discomfort(row: dict) -> float:
    """
    The discomfort a ranking uses: the cooling's own where the table has it, else all of it [K h].

    The cooling's own is ``discomfort_attributable``: all of the time above the band, and of the
    time below it only what lies beyond the house's own without cooling, which a cooling-only unit
    cannot prevent.
    """
    return row.get("discomfort_attributable", row["discomfort"])


def recommend(kpi_table: dict, max_discomfort: float = ACCEPTABLE_DISCOMFORT) -> str | None:
    """
    The controller with the least energy among those with little enough discomfort.

    Little enough is at most ``max_discomfort`` of discomfort (:func:`ranking_discomfort`).

    Parameters
    ----------
    kpi_table : dict
        KPIs per controller id (``BenchmarkResult.kpi_table()``).
    max_discomfort : float, default 0.5
        The comfort limit over the whole run (:func:`comfort_limit`). [K h]

    Returns
    -------
    str or None
        None when no controller stays within the limit: then none is recommended.
    """
    ok = {k: v for k, v in kpi_table.items() if ranking_discomfort(v) <= max_discomfort}
    return min(ok, key=lambda k: ranking_energy(ok[k])) if ok else None


def ranking_energy(row: dict) -> float:
    """The energy a ranking uses: end-state-corrected where the table has it [kWh]."""
    return row.get("energy_elec_corrected", row["energy_elec"])


def draws(kpi_table: dict, max_discomfort: float = ACCEPTABLE_DISCOMFORT) -> list[str]:
    """
    The controllers within the comfort limit that the benchmark cannot rank: the draws.

    Their corrected energy differs from the recommended one's by less than the two end-state
    corrections' uncertainties together.
    """
    best = recommend(kpi_table, max_discomfort)
    if best is None:
        return []
    ref = kpi_table[best]
    out = []
    for cid, row in kpi_table.items():
        if cid == best or ranking_discomfort(row) > max_discomfort:
            continue
        margin = row.get("energy_correction_uncertainty", 0.0) + ref.get(
            "energy_correction_uncertainty", 0.0
        )
        if abs(ranking_energy(row) - ranking_energy(ref)) < margin:
            out.append(cid)
    return out
