"""
A sweep's home table: cost, energy, CO2, self-consumption and comfort per tariff and home.

The tariff, PV and battery axes of a campaign (:mod:`hvaclab.bench.campaign`) give one row per
case in the store (:mod:`hvaclab.bench.store`); this aggregates them as the benchmark's cost
table does for one scenario, with each controller's cost beside PI + hysteresis's on the same
weather, house, unit, tariff and home.
"""

from __future__ import annotations

from hvaclab.control import reference_id

__all__ = ["HOME_TABLE_KEYS", "home_table"]

#: What a row of the table is: the weather, the home (tariff, PV, battery) and the controller.
HOME_TABLE_KEYS = ["weather", "tariff", "pv", "battery", "controller"]


def home_table(frame):
    """
    The home KPIs of a sweep per weather, tariff, PV, battery and controller.

    Parameters
    ----------
    frame : DataFrame
        Done rows of the store (:meth:`~hvaclab.bench.store.ResultStore.frame`), with its
        ``tariff``, ``pv`` and ``battery`` columns (empty: none).

    Returns
    -------
    DataFrame
        Index :data:`HOME_TABLE_KEYS` (cases without a tariff left out); columns ``n``,
        ``cost`` [currency of the tariff], ``energy_elec`` and ``energy_import`` [kWh], ``co2``
        [kg], ``self_consumption`` [%], ``discomfort`` [K h] (means over houses, units,
        forecasts and seeds) and ``saving_pct`` [%]: the mean of ``100 (1 - cost / cost_ref)``
        against PI + hysteresis's mean cost on the same weather, house, unit, tariff and home
        (NaN without its run).
    """
    import pandas as pd

    columns = ["n", "cost", "energy_elec", "energy_import", "co2", "self_consumption",
               "discomfort", "saving_pct"]  # fmt: skip
    priced = frame[frame["tariff"].fillna("") != ""]
    if not len(priced):
        return pd.DataFrame(columns=columns)
    keys = ["weather", "house", "unit_scale", "tariff", "pv", "battery"]
    priced = priced.assign(pv=priced["pv"].fillna(""), battery=priced["battery"].fillna(""))
    reference = priced[priced["controller"] == reference_id()]
    base = reference.groupby(keys)["cost"].mean().rename("cost_ref").reset_index()
    merged = priced.merge(base, on=keys, how="left")
    merged["saving_pct"] = 100.0 * (1.0 - merged["cost"] / merged["cost_ref"])
    table = merged.groupby(HOME_TABLE_KEYS, sort=True).agg(
        n=("cost", "size"),
        cost=("cost", "mean"),
        energy_elec=("energy_elec", "mean"),
        energy_import=("energy_import", "mean"),
        co2=("co2", "mean"),
        self_consumption=("self_consumption", "mean"),
        discomfort=("discomfort", "mean"),
        saving_pct=("saving_pct", "mean"),
    )
    return table[columns]
