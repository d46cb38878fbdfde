"""
The figures of a long run (a season): energy by month, carpet plots, the weekly savings.

Each function returns the Axes it drew on (:mod:`hvaclab.report.figures` has the others).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hvaclab.report.figures import new_axes


def month_bars(monthly: dict) -> tuple[list, list, np.ndarray, float]:
    """
    A monthly bar chart's layout: one group of bars per month, one bar per controller.

    Returns
    -------
    ids, months, offsets, width
        The controllers, the months (the first table's index), each controller's bar
        positions (one row per controller) and the bars' width.
    """
    ids = list(monthly)
    months = list(next(iter(monthly.values())).index) if ids else []
    width = 0.8 / max(len(ids), 1)
    x = np.arange(len(months))
    offsets = np.array([x + (i - (len(ids) - 1) / 2) * width for i in range(len(ids))])
    return ids, months, offsets, width


def plot_monthly_energy(monthly: dict, ax=None):
    """
    Electrical energy month by month, one bar per controller (a season benchmark).

    Parameters
    ----------
    monthly : dict
        Controller id to its :func:`hvaclab.bench.season.monthly` table.
    ax : Axes, optional

    Returns
    -------
    ndarray of Axes
    """
    axes = np.atleast_1d(ax) if ax is not None else new_axes(1, 1, (9, 3.8))
    a = axes[0]
    ids, months, offsets, width = month_bars(monthly)
    for i, cid in enumerate(ids):
        values = monthly[cid]["energy_elec"].reindex(months).to_numpy()
        a.bar(offsets[i], values, width, label=cid)
    a.set_xticks(np.arange(len(months)), months)
    a.set_ylabel("electrical energy [kWh]")
    a.set_title("energy by month", fontsize="medium")
    a.grid(axis="y", alpha=0.3)
    a.legend(fontsize="small", ncol=2, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return axes


#: How far beyond the comfort band the carpet plots' colours reach (the band is where the
#: colours change most; beyond it they saturate, and the colour bar says so). [K]
CARPET_MARGIN = 1.0


def plot_carpet(runs: dict, start, band=None, column: str = "temp_in"):
    """
    Carpet plots of the indoor temperature (hour of day against day), one per controller.

    Parameters
    ----------
    runs : dict
        Controller id to a time series (index: seconds from ``start``; resampled is fine).
    start : pandas.Timestamp
        The first instant, tz-aware (the days and hours are the weather's local time).
    band : ComfortBand, optional
        Its limits set the colour scale's range (:data:`CARPET_MARGIN` beyond each); hours
        beyond it take the end colours, which the colour bar's arrows and label say, with the
        data's own range. Without a band the scale spans the data.
    column : str, default "temp_in"

    Returns
    -------
    ndarray of Axes
    """
    import pandas as pd

    n = len(runs)
    cols = 2 if n > 1 else 1
    rows = -(-n // cols)
    axes = new_axes(rows, cols, (11, 2.6 * rows + 0.4), sharex=True, sharey=True).ravel()
    grids = {}
    for cid, ts in runs.items():
        when = start + pd.to_timedelta(ts.index.to_numpy(), unit="s")
        frame = pd.DataFrame(
            {"day": when.normalize().tz_localize(None), "hour": when.hour, column: ts[column]}
        )
        grids[cid] = frame.pivot_table(index="hour", columns="day", values=column, aggfunc="mean")
    values = np.concatenate([g.to_numpy().ravel() for g in grids.values()]) if grids else None
    data_low, data_high = (
        (float(np.nanmin(values)), float(np.nanmax(values))) if values is not None else (0.0, 1.0)
    )
    if band is not None:
        low, high = band.lower - CARPET_MARGIN, band.upper + CARPET_MARGIN
    else:
        low, high = data_low, data_high
    image = None
    for a, (cid, grid) in zip(axes, grids.items(), strict=False):
        days = grid.columns
        image = a.pcolormesh(
            np.arange(len(days) + 1), np.arange(25), grid.to_numpy(), cmap="coolwarm",
            vmin=low, vmax=high, shading="flat",
        )  # fmt: skip
        step = max(1, len(days) // 6)
        a.set_xticks(
            np.arange(0, len(days), step) + 0.5, [d.strftime("%d %b") for d in days[::step]]
        )
        a.set_yticks([0, 6, 12, 18, 24])
        values = grid.to_numpy()
        a.set_title(f"{cid} ({np.nanmin(values):.1f}-{np.nanmax(values):.1f} °C)",
                    fontsize="small")  # fmt: skip
    for i, a in enumerate(axes):
        if i >= n:
            a.set_visible(False)
        elif i + cols >= n:  # nothing below it: it shows the days
            a.tick_params(labelbottom=True)
    for a in axes[::cols]:
        a.set_ylabel("hour of day")
    if image is not None:
        below, above = data_low < low, data_high > high
        extend = {(True, True): "both", (True, False): "min", (False, True): "max"}
        bar = axes[0].figure.colorbar(
            image, ax=axes[:n].tolist(), shrink=0.8,
            extend=extend.get((below, above), "neither"),
        )  # fmt: skip
        name = {"temp_in": "indoor air", "temp_op": "operative"}.get(column, column)
        bar.set_label(f"{name} temperature [°C]")
        if band is not None:  # the band's limits on the colour bar
            for limit in (band.lower, band.upper):
                bar.ax.axhline(limit, color="k", lw=1.2)
            bar.ax.text(-0.25, 0.5 * (band.lower + band.upper), "comfort band", rotation=90,
                        va="center", ha="right", fontsize="x-small",
                        transform=bar.ax.get_yaxis_transform())  # fmt: skip
        scale = (
            f"colours span {low:g}-{high:g} °C, the comfort band ± {CARPET_MARGIN:g} K"
            + ("; hours beyond take the end colours (arrows)" if below or above else "")
            if band is not None
            else f"colours span the data, {low:.1f}-{high:.1f} °C"
        )
        axes[0].figure.suptitle(
            f"{name} temperature by hour and day, hourly means ({data_low:.1f}-"
            f"{data_high:.1f} °C); {scale}",
            fontsize="small",
        )
    return axes


def _robust_limits(data: list[np.ndarray]) -> tuple[float, float]:
    """The axis range of boxplots that shows every box and whisker, not the farthest weeks.

    The whiskers' extent (1.5 times the inter-quartile range beyond the quartiles, capped at the
    data) over all boxes, zero included, with a margin of a tenth.
    """
    ends = []
    for values in data:
        if values.size == 0:
            continue
        q1, q3 = np.percentile(values, [25, 75])
        reach = 1.5 * (q3 - q1)
        inside = values[(values >= q1 - reach) & (values <= q3 + reach)]
        ends += [float(inside.min()), float(inside.max())]
    if not ends:
        return -1.0, 1.0
    low, high = min(*ends, 0.0), max(*ends, 0.0)
    pad = 0.1 * (high - low or 1.0)
    return low - pad, high + pad


def plot_weekly_savings(savings, reference: str, ax=None):
    """
    The spread of the weekly savings against ``reference``, one box per controller.

    The axis shows every box and whisker; weeks beyond it (a week the reference hardly ran,
    whose saving is -1000 %) are counted at its edge with the farthest value, and the legend
    says what the box, whiskers, median and mean are.

    Parameters
    ----------
    savings : DataFrame
        :func:`hvaclab.bench.season.weekly_savings` (weeks x controllers). [%]
    reference : str
    ax : Axes, optional

    Returns
    -------
    ndarray of Axes
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    axes = np.atleast_1d(ax) if ax is not None else new_axes(1, 1, (9, 4.0))
    a = axes[0]
    ids = [c for c in savings.columns if c != reference]
    data = [savings[c].dropna().to_numpy(dtype=float) for c in ids]
    mean_style: dict[str, Any] = {"marker": "^", "markerfacecolor": "tab:green",
                                  "markeredgecolor": "tab:green"}  # fmt: skip
    a.boxplot(data, tick_labels=ids, showmeans=True, meanprops=mean_style,
              medianprops={"color": "tab:orange"}, flierprops={"markersize": 3})  # fmt: skip
    low, high = _robust_limits(data)
    a.set_ylim(low, high)
    for i, values in enumerate(data, start=1):
        for side, beyond, edge, va in (("below", values < low, low, "bottom"),
                                       ("above", values > high, high, "top")):  # fmt: skip
            if beyond.any():
                far = values[beyond].min() if side == "below" else values[beyond].max()
                a.annotate(
                    f"{'▼' if side == 'below' else '▲'} {int(beyond.sum())} more\nto {far:.0f} %",
                    (i + 0.06, edge), xytext=(0, 3 if va == "bottom" else -3),  # beside fliers
                    textcoords="offset points", ha="left", va=va, fontsize="x-small",
                    color="0.3", bbox={"fc": "white", "ec": "none", "alpha": 0.85, "pad": 1.0},
                )  # fmt: skip
    a.axhline(0.0, color="k", lw=0.8)
    a.set_ylabel(f"weekly saving vs {reference} [%]")
    a.set_title(f"weekly savings against {reference} ({len(savings)} weeks)", fontsize="medium")
    a.tick_params(axis="x", labelrotation=20, labelsize="small")
    a.grid(axis="y", alpha=0.3)
    handles = [
        Line2D([], [], color="tab:orange", label="median"),
        Line2D([], [], ls="none", label="mean", **mean_style),
        Patch(facecolor="none", edgecolor="k", label="box: middle half of the weeks"),
        Line2D([], [], color="k", label="whiskers: to 1.5 box heights"),
        Line2D(
            [],
            [],
            ls="none",
            marker="o",
            markersize=3,
            markerfacecolor="none",
            markeredgecolor="k",
            label="weeks beyond",
        ),
    ]
    a.legend(handles=handles, fontsize="x-small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return axes
