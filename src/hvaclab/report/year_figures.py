"""Figures of a run whose unit heats and cools: energy by month and mode, and by season."""

from __future__ import annotations

import numpy as np

from hvaclab.report.figures import new_axes
from hvaclab.report.season_figures import month_bars

__all__ = ["plot_monthly_energy_by_mode"]

#: Shades of the two modes' bars (heating warm, cooling cold).
MODE_COLOURS = {"heat": "tab:red", "cool": "tab:blue"}


def plot_monthly_energy_by_mode(monthly: dict, ax=None):
    """
    Electrical energy month by month and by mode, one stacked bar per controller.

    Each bar is the month's heating electricity (below, red) under its cooling electricity
    (above, blue): the two add up to the month's energy (:func:`hvaclab.bench.season.monthly`'s
    ``energy_elec_heat`` and ``energy_elec_cool``); controllers are told apart by their bars'
    outline and the legend.

    Parameters
    ----------
    monthly : dict
        Controller id to its :func:`hvaclab.bench.season.monthly` table.
    ax : Axes, optional

    Returns
    -------
    ndarray of Axes
    """
    axes = np.atleast_1d(ax) if ax is not None else new_axes(1, 1, (10, 4.2))
    a = axes[0]
    ids, months, offsets, width = month_bars(monthly)
    hatches = ("", "//", "\\\\", "xx", "..", "oo", "++", "--", "**")
    for i, cid in enumerate(ids):
        table = monthly[cid].reindex(months)
        heat = table["energy_elec_heat"].fillna(0.0).to_numpy()
        cool = table["energy_elec_cool"].fillna(0.0).to_numpy()
        where = offsets[i]
        hatch = hatches[i % len(hatches)]
        a.bar(where, heat, width, color=MODE_COLOURS["heat"], alpha=0.75, hatch=hatch,
              edgecolor="white", linewidth=0.3, label=cid)  # fmt: skip
        a.bar(where, cool, width, bottom=heat, color=MODE_COLOURS["cool"], alpha=0.75,
              hatch=hatch, edgecolor="white", linewidth=0.3)  # fmt: skip
    a.set_xticks(
        np.arange(len(months)), months, rotation=45 if len(months) > 8 else 0, fontsize="small"
    )
    a.set_ylabel("electrical energy [kWh]")
    a.set_title("energy by month: heating (red) and cooling (blue)", fontsize="medium")
    a.grid(axis="y", alpha=0.3)
    legend = a.legend(fontsize="small", ncol=1, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    for handle in legend.legend_handles:  # the legend tells the controllers by hatch alone
        handle.set_facecolor("lightgrey")
    return axes
