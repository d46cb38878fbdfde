"""Figures of plant runs. Each function takes optional Axes and returns the Axes it drew on."""

from __future__ import annotations

from typing import Any

import numpy as np

from hvaclab.io import atomic_path
from hvaclab.units import SECONDS_PER_HOUR

#: Seconds in an hour (the time axes are in hours).


def new_axes(rows: int, cols: int, figsize, margins=None, **kwargs):
    """
    A new figure's axes, on the non-interactive backend (figures are written to files).

    Every figure of :mod:`hvaclab.report` is made here.

    ``margins`` (left, right, bottom, top, gap between axes; inches) fixes the layout: for
    figures whose labels are known, it is a third of the cost of drawing the figure that
    matplotlib's constrained layout (used otherwise) takes to measure every label first.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    if margins is None:
        _, axes = plt.subplots(rows, cols, figsize=figsize, constrained_layout=True, **kwargs)
        return np.atleast_1d(axes)
    fig, axes = plt.subplots(rows, cols, figsize=figsize, **kwargs)
    left, right, bottom, top, gap = margins
    width, height = figsize
    inner_h = (height - bottom - top - gap * (rows - 1)) / rows
    inner_w = (width - left - right - gap * (cols - 1)) / cols
    fig.subplots_adjust(
        left=left / width, right=1 - right / width, bottom=bottom / height, top=1 - top / height,
        hspace=gap / inner_h, wspace=gap / inner_w,
    )  # fmt: skip
    return np.atleast_1d(axes)


#: Margins of a stack of time axes (:func:`plot_plant_run`, :func:`plot_weather`): y labels
#: and tick labels on the left, a title on top, the date axis with its offset line and label
#: below. [in]
_TIME_MARGINS = (0.8, 0.15, 0.7, 0.3, 0.22)


def clock(seconds, start) -> np.ndarray:
    """
    Plot positions for times ``seconds`` after ``start``: local clock time, or hours.

    The weather's local clock time, as matplotlib date numbers of naive local datetimes, so the
    axis reads day and hour as the site's clocks did (:func:`clock_axis` labels it); or hours from
    the start where no start is known.
    """
    seconds = np.asarray(seconds, dtype=float)
    if start is None:
        return seconds / SECONDS_PER_HOUR
    import matplotlib.dates as mdates
    import pandas as pd

    when = pd.Timestamp(start) + pd.to_timedelta(seconds, unit="s")
    if when.tz is not None:
        when = when.tz_localize(None)
    # Matplotlib's date numbers (days), computed once: plotting floats is faster than letting
    # every line convert thousands of datetimes.
    return np.asarray(mdates.date2num(when.to_numpy()), dtype=float)


def clock_axis(ax, start) -> None:
    """Label a time axis drawn with :func:`clock`: day and hour, or hours."""
    if start is None:
        ax.set_xlabel("time [h]")
        return
    import matplotlib.dates as mdates

    locator = mdates.AutoDateLocator(minticks=4, maxticks=10)
    ax.xaxis.set_major_locator(locator)
    ax.xaxis.set_major_formatter(mdates.ConciseDateFormatter(locator))
    ax.set_xlabel(f"local time ({_zone_name(start)})")


def _zone_name(start) -> str:
    """The time zone's name at ``start`` (CEST, UTC-06:00), or "local" without one."""
    return getattr(start, "tzname", lambda: None)() or "local"


def _axes(ax, n: int, height: float = 2.4, margins=None):
    if ax is not None:
        return np.atleast_1d(ax)
    return new_axes(n, 1, (9, height * n), margins=margins, sharex=True)


def plot_plant_run(result, ax=None, band=None, title=None):
    """
    Temperatures, compressor command and speed, and powers of one plant run.

    Parameters
    ----------
    result : hvaclab.plant.result.PlantResult
        The run.
    ax : sequence of three Axes, optional
        Where to draw; created if omitted.
    band : ComfortBand, optional
        Comfort band to shade on the temperature axes.
    title : str, optional
        Figure title (default: weather, duration and step).

    Returns
    -------
    ndarray of Axes
    """
    axes = _axes(ax, 3, margins=_TIME_MARGINS)
    ts = result.timeseries
    start = getattr(result, "start", None)
    hours = clock(ts.index.to_numpy(), start)
    a0, a1, a2 = axes[:3]
    heats = _heats(ts)
    for k, x, y, style, step in _run_series(ts, hours, heats):
        if step:
            axes[k].step(x, y, where="post", **style)
        else:
            axes[k].plot(x, y, **style)
    if band is not None:
        a0.axhspan(band.lower, band.upper, color="tab:green", alpha=0.12, label="comfort band")
    a0.set_ylabel("temperature [°C]")
    a0.legend(loc="upper left", ncol=4, fontsize="small")
    a1.set_ylabel("speed [-]")
    a1.set_ylim(-0.05, 1.05)
    a1.legend(loc="upper left", ncol=2, fontsize="small")
    if heats:  # the defrosts shaded
        _shade_defrosts(axes[:3], hours, ts["defrost"].to_numpy())
    a2.set_ylabel("power [kW]")
    clock_axis(a2, start)
    a2.legend(loc="upper left", ncol=4, fontsize="small")
    for a in axes[:3]:
        a.grid(alpha=0.3)
    a0.set_title(_run_title(result, title), fontsize="medium")
    return axes


def _heats(ts) -> bool:
    """Whether a run's series heat at some step."""
    return "mode" in ts and bool((ts["mode"] == 1).any())


def _run_title(result, title: str | None) -> str:
    return title or f"{result.weather_name}: {result.hours:g} h at dt = {result.dt:g} s"


def _run_series(ts, hours: np.ndarray, heats: bool) -> list[tuple[int, Any, Any, dict, bool]]:
    """
    :func:`plot_plant_run`'s lines in the order it draws them.

    Each as (axes index, x, y, style, drawn as steps), long lines as their :func:`envelope`.
    """

    def line(k, column, scale=1.0, **style):
        return (k, *envelope(hours, ts[column].to_numpy() * scale), style, False)

    kw = 1e-3
    # The command wide and pale under the speed: the speed follows it (through the ramp), so a
    # line of the same width drawn over it would hide it.
    wide = {"color": "tab:purple", "lw": 3.5, "alpha": 0.55, "label": "command"}
    series = [
        line(0, "temp_out", color="tab:orange", label="outdoor"),
        line(0, "temp_in", color="tab:blue", label="indoor air"),
        line(0, "temp_mass", color="tab:gray", lw=0.8, label="building mass"),
        line(1, "command", **wide)
        if len(hours) > ENVELOPE_POINTS
        else (1, hours, ts["command"].to_numpy(), wide, True),
        line(1, "speed", color="k", lw=0.8, label="actual speed"),
    ]
    if heats:  # heating: the heat delivered, the outdoor coil's uptake
        series += [
            line(2, "power_heat", kw, color="tab:red", lw=0.8, label="heating"),
            line(2, "power_cond", -kw, color="tab:cyan", lw=0.8, label="from outdoor air"),
        ]
    else:
        series += [
            line(2, "power_cool", kw, color="tab:blue", lw=0.8, label="cooling"),
            line(2, "power_cond", kw, color="tab:red", lw=0.8, label="condenser"),
        ]
    house = "house heat loss" if heats else "house load"
    series += [
        line(2, "power_house", -kw if heats else kw, color="tab:green", lw=0.8, label=house),
        line(2, "power_elec", kw, color="k", lw=0.8, label="electrical"),
    ]
    return series


#: Run figures kept open for the next run of the same layout, by layout
#: (:func:`save_run_figure`).
_RUN_FIGURES: dict[tuple, Any] = {}


def save_run_figure(result, path, band=None, title=None) -> None:
    """
    :func:`plot_plant_run` saved to ``path`` (as :func:`save_figure`), faster for many runs.

    The figure of a run whose layout (heating or not, defrosts, band, clock and its time zone,
    length) an earlier call in this process drew is that figure with the new run's lines and
    title: the axes, legends and ticks are not built again, which halves the time of each figure
    after the first (a benchmark's worker draws seven). The file is the one a new figure gives,
    byte for byte (``tests/report/test_run_figure_reuse.py``).
    """
    ts = result.timeseries
    start = getattr(result, "start", None)
    heats = _heats(ts)
    defrosts = heats and bool((ts["defrost"].to_numpy() > 0).any())
    if defrosts:  # the shading differs from run to run: a new figure
        save_figure(plot_plant_run(result, band=band, title=title), path)
        return
    bounds = None if band is None else (float(band.lower), float(band.upper))
    zone = None if start is None else _zone_name(start)  # the clock axis's label
    key = (heats, bounds, zone, len(ts) > ENVELOPE_POINTS)
    axes = _RUN_FIGURES.get(key)
    if axes is None:
        axes = plot_plant_run(result, band=band, title=title)
        _RUN_FIGURES[key] = axes
    else:
        hours = clock(ts.index.to_numpy(), start)
        lines = [line for a in axes for line in a.get_lines()]
        for line, (_, x, y, _, _) in zip(lines, _run_series(ts, hours, heats), strict=True):
            line.set_data(x, y)
        for a in axes:
            a.relim()
            a.autoscale_view()
        axes[0].set_title(_run_title(result, title), fontsize="medium")
    _write_png(axes[0].figure, path)


def _shade_defrosts(axes, hours, defrost) -> None:
    """Shade each defrost (a run of steps with the cycle reversed) on every axes."""
    flags = np.concatenate([[0], (np.asarray(defrost) > 0).astype(int), [0]])
    edges = np.flatnonzero(np.diff(flags))
    step = float(hours[1] - hours[0]) if len(hours) > 1 else 0.0
    for k, (begin, end) in enumerate(zip(edges[::2], edges[1::2], strict=True)):
        for a in axes:
            a.axvspan(hours[begin], hours[end - 1] + step, color="tab:cyan", alpha=0.25, lw=0,
                      label="defrost" if k == 0 and a is axes[-1] else None)  # fmt: skip


#: Above this many samples a time line is drawn as its envelope (:func:`envelope`). [-]
ENVELOPE_POINTS = 4000


def envelope(x: np.ndarray, y: np.ndarray, points: int = ENVELOPE_POINTS):
    """
    A long line reduced to what a figure can show: each bucket's minimum and maximum.

    The samples are split into ``points // 2`` consecutive buckets, each drawn by its minimum and
    its maximum in time order, so every spike and every on/off edge stays visible (a 48 h run at
    10 s has 17 280 samples for a figure about 1000 pixels wide). Shorter lines are returned as
    they are.

    Returns
    -------
    x, y : ndarray
    """
    x, y = np.asarray(x), np.asarray(y, dtype=float)
    n = y.size
    buckets = points // 2
    if n <= points:
        return x, y
    edges = np.linspace(0, n, buckets + 1).astype(int)
    width = np.diff(edges).max()
    index = np.minimum(edges[:-1, None] + np.arange(width), edges[1:, None] - 1)
    chunk = y[index]  # (buckets, width), each row padded with its own last sample
    low, high = np.nanargmin(chunk, axis=1), np.nanargmax(chunk, axis=1)
    rows = np.arange(buckets)
    first = np.minimum(low, high)
    second = np.maximum(low, high)
    take = np.stack([index[rows, first], index[rows, second]], axis=1).ravel()
    return x[take], y[take]


#: zlib level of the PNG files: 1 encodes a run's figure in a third of the time of the default
#: 6, for files about 8 % larger (113.7 against 123.0 kB for a 48 h run's figure).
PNG_COMPRESSION = 1


def save_figure(axes, path) -> None:
    """
    Save the figure that holds ``axes`` to ``path`` (PNG, 110 dpi) and close it.

    The file is written beside its destination and renamed into place, so a reader never sees half
    an image; zlib level :data:`PNG_COMPRESSION`.
    """
    import matplotlib.pyplot as plt

    fig = np.atleast_1d(axes)[0].figure
    try:
        _write_png(fig, path)
    finally:
        plt.close(fig)


def _write_png(fig, path) -> None:
    """A figure as PNG (110 dpi, zlib level :data:`PNG_COMPRESSION`), renamed into place."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png", pil_kwargs={"compress_level": PNG_COMPRESSION})


def plot_validation(sweep: dict, ax=None):
    """
    Cooling, compressor and condenser power of ASHPC and the plant across outdoor temperature.

    Parameters
    ----------
    sweep : dict
        From :func:`hvaclab.sizing.validation.sweep_outdoor`.
    ax : sequence of three Axes, optional

    Returns
    -------
    ndarray of Axes
    """
    if ax is None:
        ax = new_axes(1, 3, (12, 3.8))
    axes = np.atleast_1d(ax)
    temps = sweep["temps_out"]
    titles = {
        "power_cool": "cooling (evaporator)",
        "power_comp": "compressor input",
        "power_cond": "condenser rejection",
    }
    colours = ["tab:blue", "tab:red", "tab:green", "tab:purple"]
    for a, (key, title) in zip(axes, titles.items(), strict=False):
        for colour, (speed, models) in zip(colours, sweep["speeds"].items(), strict=False):
            a.plot(temps, models["plant"][key] / 1e3, color=colour, label=f"plant, u = {speed:g}")
            a.plot(
                temps,
                models["ashpc"][key] / 1e3,
                color=colour,
                ls="--",
                label=f"ASHPC, u = {speed:g}",
            )
        a.set_title(title, fontsize="medium")
        a.set_xlabel("outdoor temperature [°C]")
        a.set_ylabel("power [kW]")
        a.grid(alpha=0.3)
    axes[0].legend(fontsize="small")
    return axes


def plot_identification_data(data, ax=None, start=None, warmup_hours: float = 0.0):
    """
    The identification run (the study's Fig. 3): command, temperatures and powers.

    Parameters
    ----------
    data : pandas.DataFrame
        From :func:`hvaclab.design.run_excitation`.
    ax : sequence of three Axes, optional
    start : pandas.Timestamp, optional
        The run's first instant (then the time axis reads local day and hour).
    warmup_hours : float, default 0
        The run's first hours that are the warm-up (a benchmark's plant): shaded, and a step of
        the outdoor temperature where it meets the period (the first day repeated before a
        day that does not start where it ends) is named. [h]

    Returns
    -------
    ndarray of Axes
    """
    axes = _axes(ax, 3)
    hours = clock(data.index.to_numpy(), start)
    if warmup_hours > 0:
        _mark_warmup(axes, data, hours, warmup_hours * SECONDS_PER_HOUR)
    axes[0].step(hours, data["speed"], where="post", color="tab:purple")
    axes[0].set_ylabel("command [-]")
    axes[1].plot(hours, data["temp_out"], color="tab:orange", label="outdoor")
    axes[1].plot(hours, data["temp_in"], color="tab:blue", label="indoor")
    axes[1].set_ylabel("temperature [°C]")
    axes[1].legend(fontsize="small")
    for name, colour, label in (
        ("power_elec", "k", "electrical"),
        ("power_cond", "tab:red", "condenser"),
        ("power_cool", "tab:blue", "cooling"),
        ("power_house", "tab:green", "house load"),
    ):
        axes[2].plot(hours, data[name] / 1e3, color=colour, lw=0.9, label=label)
    axes[2].set_ylabel("power [kW]")
    clock_axis(axes[2], start)
    axes[2].legend(fontsize="small", ncol=4, loc="upper left", bbox_to_anchor=(0.0, -0.35))
    for a in axes:
        a.grid(alpha=0.3)
    return axes


#: A jump of the outdoor temperature between two samples larger than this is named. [K]
_WEATHER_STEP = 0.5


def _mark_warmup(axes, data, hours, warmup_s: float) -> None:
    """Shade the warm-up on each axis; name the weather's step where it meets the period."""
    t = data.index.to_numpy(dtype=float)
    join = int(np.searchsorted(t, warmup_s))
    if join <= 0 or join >= len(t):
        return
    for a in axes:
        a.axvspan(hours[0], hours[join], color="0.5", alpha=0.12, lw=0)
    middle = 0.5 * (hours[0] + hours[join])
    axes[0].text(middle, 0.5, "warm-up", ha="center", va="center", fontsize="small", color="0.3",
                 transform=axes[0].get_xaxis_transform())  # fmt: skip
    step = float(data["temp_out"].iloc[join] - data["temp_out"].iloc[join - 1])
    if abs(step) > _WEATHER_STEP:
        axes[1].annotate(
            f"the warm-up's weather meets the period's:\noutdoor temperature steps {step:+.1f} K",
            xy=(hours[join], data["temp_out"].iloc[join]), xytext=(8, -28),
            textcoords="offset points", fontsize="x-small", color="0.25",
            arrowprops={"arrowstyle": "->", "color": "0.4", "lw": 0.8},
        )  # fmt: skip


def plot_order_criteria(table, ax=None):
    """
    FPE and nAIC of every structure (the study's Figs. 5 and 6), one line per output.

    Parameters
    ----------
    table : pandas.DataFrame
        From :func:`hvaclab.ident.search.order_search`.
    ax : sequence of two Axes, optional

    Returns
    -------
    ndarray of Axes
    """
    if ax is None:
        ax = new_axes(2, 1, (11, 6.5), sharex=True)
    axes = np.atleast_1d(ax)
    labels = None
    for output, rows in table.groupby("output", sort=False):
        rows = rows.sort_values(["na", "nb", "nk"])
        labels = [f"({a},{b},{k})" for a, b, k in rows[["na", "nb", "nk"]].to_numpy()]
        x = np.arange(len(rows))
        fpe = rows["fpe"].to_numpy()
        axes[0].semilogy(x, fpe / np.nanmin(fpe), marker=".", lw=0.8, label=output)
        axes[1].plot(x, rows["naic"].to_numpy(), marker=".", lw=0.8, label=output)
    axes[0].set_ylabel("FPE / its minimum [-]")
    axes[1].set_ylabel("nAIC [-]")
    axes[0].legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
    if labels:
        axes[1].set_xticks(np.arange(len(labels)))
        axes[1].set_xticklabels(labels, rotation=90, fontsize=7)
    axes[1].set_xlabel("structure (na, nb, nk)")
    for a in axes:
        a.grid(alpha=0.3)
    return axes


def plot_predictions(data, predictions, fit_pct, ax=None, start=None):
    """
    Model simulation against the plant on the test part, FIT in the legend (the study's Fig. 8).

    Parameters
    ----------
    data : pandas.DataFrame
        Identification data.
    predictions : pandas.DataFrame
        Simulated model outputs on the test part (one column per output).
    fit_pct : dict
        Simulation FIT per output. [%]
    ax : sequence of Axes, optional (one per output)
    start : pandas.Timestamp, optional
        The identification run's first instant (then the axis reads local day and hour).

    Returns
    -------
    ndarray of Axes
    """
    names = list(predictions.columns)
    axes = _axes(ax, len(names), height=1.9)
    hours = clock(predictions.index.to_numpy(), start)
    for a, name in zip(axes, names, strict=False):
        scale, unit = (1.0, "°C") if name.startswith("temp") else (1e-3, "kW")
        a.plot(hours, data.loc[predictions.index, name] * scale, color="k", lw=1.0, label="plant")
        a.plot(
            hours,
            predictions[name] * scale,
            color="tab:red",
            lw=1.0,
            ls="--",
            label=f"model, FIT {fit_pct[name]:.1f} %",
        )
        a.set_ylabel(f"{_NAMES.get(name, name)} [{unit}]", fontsize="small")
        a.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
        a.grid(alpha=0.3)
    clock_axis(axes[-1], start)
    return axes


#: Plain names of the time-series columns, for axis labels.
_NAMES = {
    "temp_in": "indoor air",
    "power_elec": "electrical",
    "power_cool": "cooling",
    "power_cond": "condenser",
    "power_house": "house load",
}


def plot_weather(weather, ax=None):
    """
    Outdoor temperature and global irradiance of the period (the study's Fig. 2).

    Parameters
    ----------
    weather : hvaclab.weather.Weather
    ax : Axes, optional

    Returns
    -------
    Axes
    """
    if ax is None:
        left, _, bottom, top, gap = _TIME_MARGINS
        ax = new_axes(1, 1, (9, 3.2), margins=(left, 0.85, bottom, top, gap))[0]
    data = weather.data
    start = data.index[0]
    hours = clock((data.index - start).total_seconds(), start)
    ax.plot(hours, data["temp_out"], color="tab:orange")
    ax.set_ylabel("outdoor temperature [°C]", color="tab:orange")
    clock_axis(ax, start)
    ax.grid(alpha=0.3)
    twin = ax.twinx()
    twin.fill_between(hours, data["ghi"], color="gold", alpha=0.3, step="pre")
    twin.set_ylabel("global irradiance [W/m2]")
    ax.set_title(f"{weather.name}: from {data.index[0]:%Y-%m-%d %H:%M %Z}", fontsize="medium")
    return ax


def plot_comparison(
    runs: dict,
    kpi_table: dict,
    setpoint: float,
    ax=None,
    *,
    band=None,
    recommended: str | None = None,
    limit: float | None = None,
):
    """
    The controllers side by side (the study's Fig. 17), as the verdict counts them.

    The signed indoor temperature error against the set-point as boxplots (the comfort band
    shaded), the end-state-corrected electrical energy (with its uncertainty) and each
    controller's own discomfort (the recommendation's: above the band, and below it beyond the
    house without cooling) as bars with their values, the recommendation's limit as a line, and
    the recommended controller marked.

    Parameters
    ----------
    runs : dict
        Controller id -> ClosedLoopResult.
    kpi_table : dict
        Controller id -> KPIs (``BenchmarkResult.kpi_table()``; without the corrected energy
        and own discomfort, the plain energy and discomfort are drawn).
    setpoint : float
        Reference of the error. [°C]
    ax : sequence of three Axes, optional
    band : ComfortBand, optional
        Shaded on the error axes (as the error it allows).
    recommended : str, optional
        The recommended controller (marked ``*``, its bars outlined).
    limit : float, optional
        The recommendation's discomfort limit over the period (a dashed line). [K h]

    Returns
    -------
    ndarray of Axes

    Notes
    -----
    The discomfort axis is linear up to the limit and logarithmic above it (``symlog``) when
    the largest value is more than 20 times the limit (a season: tens to thousands of K h), so
    the controllers near the limit stay apart; the values are written on the bars.
    """
    from hvaclab.bench.ranking import ranking_discomfort

    if ax is None:
        ax = new_axes(1, 3, (13, 4.6))
    axes = np.atleast_1d(ax)
    ids = list(runs)
    labels = [f"{i} *" if i == recommended else i for i in ids]
    errors = [runs[i].plant.timeseries["temp_in"].to_numpy() - setpoint for i in ids]
    if band is not None:
        label = f"comfort band {band.lower:g}-{band.upper:g} °C"
        axes[0].axhspan(band.lower - setpoint, band.upper - setpoint, color="tab:green",
                        alpha=0.12, label=label)  # fmt: skip
        axes[0].legend(loc="lower left", fontsize="small")
    axes[0].boxplot(errors, showfliers=False)
    axes[0].set_xticks(range(1, len(ids) + 1))
    axes[0].axhline(0.0, color="k", lw=0.8)
    axes[0].set_ylabel(f"indoor air minus {setpoint:g} °C [K]")
    axes[0].set_title("indoor air temperature", fontsize="medium")
    x = np.arange(len(ids))
    rows = [kpi_table[i] for i in ids]
    corrected = all("energy_elec_corrected" in r for r in rows)
    energy = [r["energy_elec_corrected" if corrected else "energy_elec"] for r in rows]
    spread = [r.get("energy_correction_uncertainty", 0.0) for r in rows] if corrected else None
    own = [ranking_discomfort(r) for r in rows]
    edges = ["k" if i == recommended else "none" for i in ids]
    bars = axes[1].bar(x, energy, color="tab:blue", yerr=spread, capsize=3,
                       edgecolor=edges, linewidth=1.6)  # fmt: skip
    axes[1].bar_label(bars, fmt="%.1f", fontsize="x-small", padding=2)
    axes[1].set_ylabel("electrical energy [kWh]")
    axes[1].set_title("energy, end-state corrected" if corrected else "energy",
                      fontsize="medium")  # fmt: skip
    axes[1].margins(y=0.12)
    bars = axes[2].bar(x, own, color="tab:red", edgecolor=edges, linewidth=1.6)
    axes[2].bar_label(bars, fmt=_short_number, fontsize="x-small", padding=2)
    own_only = any("discomfort_attributable" in r for r in rows)
    axes[2].set_title("own discomfort (the recommendation's)" if own_only else "discomfort",
                      fontsize="medium")  # fmt: skip
    axes[2].set_ylabel("discomfort [K h]")
    if limit is not None:
        axes[2].axhline(limit, color="k", ls="--", lw=1.0, label=f"limit {limit:.3g} K h")
        axes[2].legend(loc="upper left", fontsize="small")
        if limit > 0 and max(own, default=0.0) > 20.0 * limit:
            axes[2].set_yscale("symlog", linthresh=limit)
    axes[2].margins(y=0.12)
    for a in axes:
        a.set_xticks(range(1, len(ids) + 1) if a is axes[0] else x)
        a.set_xticklabels(labels, rotation=45, ha="right", fontsize="small")
        a.grid(alpha=0.3, axis="y")
        for tick in a.get_xticklabels():
            if tick.get_text() == f"{recommended} *":
                tick.set_fontweight("bold")
    if recommended is not None:
        axes[0].figure.suptitle(f"* recommended: {recommended} (least corrected energy within "
                                "the discomfort limit)", fontsize="medium")  # fmt: skip
    return axes


def _short_number(value: float) -> str:
    """A bar's value in three significant figures, thousands written out (1055, not 1.06e+03)."""
    if abs(value) >= 100:
        return f"{value:.0f}"
    return f"{value:.3g}" if abs(value) >= 1 else f"{value:.2f}"


def plot_savings(table, baseline: str, ax=None):
    """Bars of the saving against the baseline per controller and climate; returns the Axes.

    At the smallest forecast error of each (from :func:`hvaclab.bench.sweep.savings_table`).
    """
    if ax is None:
        ax = new_axes(1, 1, (9, 4.5))[0]
    flat = table.reset_index()
    flat = flat[flat["forecast_rmse"] == flat.groupby("weather")["forecast_rmse"].transform("min")]
    pivot = flat.pivot_table(index="controller", columns="weather", values="saving_pct")
    x = np.arange(len(pivot.index))
    width = 0.8 / max(1, len(pivot.columns))
    for i, weather in enumerate(pivot.columns):
        ax.bar(x + i * width - 0.4 + width / 2, pivot[weather], width, label=weather)
    ax.set_xticks(x, pivot.index, rotation=30, ha="right")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_ylabel(f"energy saving vs {baseline} [%]")
    ax.set_title("smallest forecast RMSE of each climate; mean over seeds", fontsize=9)
    ax.legend(fontsize=8)
    return ax


def plot_forecast(table, axes=None):
    """Energy and discomfort against the forecast RMSE per controller; returns the two Axes.

    The mean over climates (from :func:`hvaclab.bench.sweep.forecast_table`).
    """
    if axes is None:
        axes = new_axes(1, 2, (12, 4))
    flat = (
        table.reset_index()
        .groupby(["controller", "forecast_rmse"])[["energy_elec", "discomfort"]]
        .mean()
    )
    for controller, part in flat.groupby(level="controller"):
        rmse = part.index.get_level_values("forecast_rmse")
        axes[0].plot(rmse, part["energy_elec"], marker="o", label=controller)
        axes[1].plot(rmse, part["discomfort"], marker="o", label=controller)
    axes[0].set_xlabel("forecast RMSE [K]")
    axes[0].set_ylabel("electrical energy [kWh]")
    axes[1].set_xlabel("forecast RMSE [K]")
    axes[1].set_ylabel("discomfort [K h]")
    # Beside the axes: inside, seven controllers' names covered their lines.
    axes[1].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    return axes
