"""
A benchmark over a season: month-by-month results, weekly savings, and compact time series.

The time series are sized for months of 10 s steps.

The KPIs of a run are computed at the plant step (:func:`hvaclab.bench.kpis.kpis`); here the
same functions run on each calendar month of the test window (local time of the weather), so
the months' energies add up to the season's. The written time series of a long run are
resampled (:func:`resample`): each value the mean over its interval of the plant steps in it,
so energies integrate exactly as at the plant step.

A run whose unit heats has its months split by mode (heat and cooling delivered, each mode's
electricity and seasonal COP, defrosts, changeovers), and :func:`season_table` sums the months
into the year's seasons (meteorological: December to February is winter in the northern
hemisphere, summer in the southern) for a verdict per season (:func:`season_verdicts`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd

from hvaclab.bench.kpis import energy, kpis
from hvaclab.bench.ranking import comfort_limit, recommend
from hvaclab.comfort import ComfortBand
from hvaclab.errors import ConfigError
from hvaclab.ranges import check_resample
from hvaclab.units import SECONDS_PER_DAY, SECONDS_PER_HOUR

#: Runs longer than this are "long": resampled for writing (60 s by default), written as
#: Parquet, and reported month by month. [h]
LONG_RUN_HOURS = 7 * 24.0
#: Default resampling step of a long run's written time series. [s]
RESAMPLE_DEFAULT = 60.0
#: Runs longer than this are written at :data:`RESAMPLE_LONGEST` by default: a year's seven
#: series at 60 s would be 525,600 rows of 45 columns each, 1.3 GB held until they are
#: written. [h]
RESAMPLE_LONGER_HOURS = 150 * 24.0
#: The default resampling step beyond :data:`RESAMPLE_LONGER_HOURS`. [s]
RESAMPLE_LONGEST = 300.0
#: A week of the weekly savings must hold this share of a week's plant steps to count. [-]
WEEK_MIN_SHARE = 0.999

#: Columns of :func:`monthly`, with units.
MONTHLY_UNITS = {
    "days": "d",
    "energy_elec": "kWh",
    "energy_cool": "kWh",
    "cop_seasonal": "-",
    "discomfort": "K h",
    "discomfort_hot": "K h",
    "discomfort_cold": "K h",
    "starts_per_day": "1/d",
    "power_elec_peak_15min": "kW",
    "temp_in_mean": "°C",
    "energy_heat": "kWh",
    "energy_elec_heat": "kWh",
    "energy_elec_cool": "kWh",
    "cop_heat": "-",
    "cop_cool": "-",
    "energy_defrost": "kWh",
    "defrosts": "-",
    "starts": "-",
    "changeovers": "-",
}
#: Columns of :func:`monthly` that add up over months (the rest are recomputed or means).
ADDITIVE = ("days", "energy_elec", "energy_cool", "discomfort", "discomfort_hot",
            "discomfort_cold", "energy_heat", "energy_elec_heat", "energy_elec_cool",
            "energy_defrost", "defrosts", "starts", "changeovers")  # fmt: skip
#: The meteorological seasons of the northern hemisphere by month (south: swapped).
SEASONS = {
    12: "winter", 1: "winter", 2: "winter", 3: "spring", 4: "spring", 5: "spring",
    6: "summer", 7: "summer", 8: "summer", 9: "autumn", 10: "autumn", 11: "autumn",
}  # fmt: skip
_SOUTH = {"winter": "summer", "summer": "winter", "spring": "autumn", "autumn": "spring"}


def resample_result(result, step: float):
    """A plant result with its time series resampled to ``step`` [s].

    The result is a :class:`~hvaclab.plant.result.PlantResult`, its time series :func:`resample`-d
    from its own step.
    """
    small = resample(result.timeseries, result.dt, step)
    return dataclasses.replace(result, timeseries=small, dt=step)


def resample(timeseries: pd.DataFrame, dt: float, step: float) -> pd.DataFrame:
    """
    A time series averaged over intervals of ``step`` (a whole multiple of ``dt``).

    Parameters
    ----------
    timeseries : DataFrame
        One row per plant step; index: time of the step's start [s].
    dt : float
        Plant step. [s]
    step : float
        Interval of the result. [s]

    Returns
    -------
    DataFrame
        One row per interval (the last may be shorter), indexed by the interval's start; each
        column the mean of its plant steps: powers stay step averages, so
        ``sum(power) * step`` equals the plant-step energy (a last, shorter interval is
        weighted by its own length in :func:`resampled_energy`); states become interval means
        (``running`` the share of the interval the compressor ran).
    """
    per = round(check_resample(step, dt) / dt)
    if per == 1:
        return timeseries.copy()
    n = len(timeseries)
    n_full = n // per
    columns = {}
    for name in timeseries.columns:  # column by column: a season's frame is not copied whole
        values = timeseries[name].to_numpy(dtype=float)
        mean = values[: n_full * per].reshape(n_full, per).mean(axis=1)
        if n > n_full * per:  # a last, shorter interval
            mean = np.append(mean, values[n_full * per :].mean())
        if not np.isfinite(values).all():  # the mean of the steps that have a value
            padded = np.full((n_full + (n > n_full * per)) * per, np.nan)
            padded[:n] = values
            blocks = padded.reshape(-1, per)
            have = np.isfinite(blocks).sum(axis=1)
            with np.errstate(invalid="ignore", divide="ignore"):
                mean = np.where(have > 0, np.nansum(blocks, axis=1) / np.maximum(have, 1), np.nan)
        columns[name] = mean
    index = pd.Index(timeseries.index.to_numpy()[::per], name=timeseries.index.name)
    return pd.DataFrame(columns, index=index)


def resampled_energy(resampled: pd.DataFrame, column: str, dt: float, step: float, n: int):
    """Energy [kWh] of ``column`` in a :func:`resample` result of ``n`` plant steps."""
    per = round(step / dt)
    weights = np.full(len(resampled), float(per))
    weights[-1] = n - per * (len(resampled) - 1)
    return float(np.sum(resampled[column].to_numpy() * weights) * dt / 3.6e6)


def _local_times(index: pd.Index, start: pd.Timestamp) -> pd.DatetimeIndex:
    return pd.DatetimeIndex(start + pd.to_timedelta(index.to_numpy(), unit="s"))


def month_slices(index: pd.Index, start: pd.Timestamp) -> dict[str, tuple[int, int]]:
    """
    The rows of each calendar month (the weather's local time) in a sorted time index.

    Parameters
    ----------
    index : pandas.Index
        Seconds from ``start``, increasing.
    start : pandas.Timestamp
        The index's zero (tz-aware, the weather's local time).

    Returns
    -------
    dict
        ``YYYY-MM`` to the month's first row and the row after its last, in order; months
        without a row are left out.
    """
    seconds = index.to_numpy(dtype=float)
    if len(seconds) == 0:
        return {}
    first = start + pd.Timedelta(seconds=float(seconds[0]))
    last = start + pd.Timedelta(seconds=float(seconds[-1]))
    month = first.replace(day=1, hour=0, minute=0, second=0, microsecond=0, nanosecond=0)
    out = {}
    while month <= last:
        following = month + pd.DateOffset(months=1)
        bounds = [(t - start).total_seconds() for t in (month, following)]
        lo, hi = np.searchsorted(seconds, bounds, side="left")
        if hi > lo:
            out[f"{month.year:04d}-{month.month:02d}"] = (int(lo), int(hi))
        month = following
    return out


def monthly(
    timeseries: pd.DataFrame, dt: float, start: pd.Timestamp, band: ComfortBand
) -> pd.DataFrame:
    """
    A run's KPIs month by month (calendar months of the weather's local time).

    Parameters
    ----------
    timeseries : DataFrame
        The test window at the plant step (index: seconds from ``start``).
    dt : float
        Plant step. [s]
    start : pandas.Timestamp
        The test window's first instant (tz-aware, the weather's local time).
    band : ComfortBand
        The comfort definition.

    Returns
    -------
    DataFrame
        Index ``YYYY-MM``; columns :data:`MONTHLY_UNITS`. ``energy_elec`` of the months adds
        up to the run's (the same step sums, partitioned), and so do the energies of each
        mode; ``cop_seasonal`` is the month's cooling and heat over its electricity,
        ``cop_heat`` and ``cop_cool`` each mode's (NaN without it); discomfort is integrated
        within each month (the trapezoid stops at the month's last sample).
    """
    rows = {}
    for label, (first, stop) in month_slices(timeseries.index, start).items():
        part = timeseries.iloc[first:stop]  # a view: a mask would copy a month of 40 columns
        k = kpis(part, dt, band)
        days = len(part) * dt / SECONDS_PER_DAY
        rows[label] = {
            "days": days,
            "energy_elec": k.energy_elec,
            "energy_cool": k.energy_cool,
            "cop_seasonal": (
                (k.energy_cool + k.energy_heat) / k.energy_elec if k.energy_elec > 0 else math.nan
            ),
            "discomfort": k.discomfort,
            "discomfort_hot": k.discomfort_hot,
            "discomfort_cold": k.discomfort_cold,
            "starts_per_day": k.compressor_starts / days if days > 0 else math.nan,
            "power_elec_peak_15min": k.power_elec_peak_15min,
            "temp_in_mean": k.temp_in_mean,
            "energy_heat": k.energy_heat,
            "energy_elec_heat": k.energy_elec_heat,
            "energy_elec_cool": k.energy_elec_cool,
            "cop_heat": k.cop_heat,
            "cop_cool": k.cop_cool,
            "energy_defrost": k.energy_defrost,
            "defrosts": k.defrosts,
            "starts": k.compressor_starts,
            "changeovers": k.changeovers,
        }
    return pd.DataFrame.from_dict(rows, orient="index").rename_axis("month")


def season_of(month: str, latitude: float = 45.0) -> str:
    """The meteorological season of a month ``YYYY-MM`` (the southern hemisphere's swapped)."""
    name = SEASONS[int(month[5:7])]
    return _SOUTH[name] if latitude < 0 else name


def season_table(table: pd.DataFrame, latitude: float = 45.0) -> pd.DataFrame:
    """
    A :func:`monthly` table summed into the seasons its months fall in, in order.

    Parameters
    ----------
    table : DataFrame
        One controller's :func:`monthly` table.
    latitude : float
        The site's latitude (the southern hemisphere's seasons are swapped). [deg]

    Returns
    -------
    DataFrame
        Index: ``winter``, ``spring``, ... (those the months reach, in order; a season met
        twice, the January and the December of one year, is ``winter`` and ``winter (2)``).
        The additive columns (:data:`ADDITIVE`) are sums; the COPs recomputed from them;
        starts per day from the starts; the peak the months' highest; the mean temperature
        weighted by days.
    """
    labels: list[str] = []
    last: str | None = None
    count: dict[str, int] = {}
    for month in table.index:
        name = season_of(str(month), latitude)
        if name != last:
            count[name] = count.get(name, 0) + 1
            last = name
        labels.append(name if count[name] == 1 else f"{name} ({count[name]})")
    index = pd.Index(labels, name="season")
    grouped = table.set_axis(index).groupby(level=0, sort=False)
    out = grouped[list(ADDITIVE)].sum()
    out["power_elec_peak_15min"] = grouped["power_elec_peak_15min"].max()
    weighted = (table["temp_in_mean"] * table["days"]).set_axis(index)
    out["temp_in_mean"] = weighted.groupby(level=0, sort=False).sum() / out["days"]
    elec_heat = out["energy_elec_heat"].where(out["energy_heat"] > 0)  # as kpis.mode_split
    elec_cool = out["energy_elec_cool"].where(out["energy_cool"] > 0)
    out["cop_seasonal"] = (out["energy_cool"] + out["energy_heat"]) / out["energy_elec"]
    out["cop_heat"] = out["energy_heat"] / elec_heat
    out["cop_cool"] = out["energy_cool"] / elec_cool
    out["starts_per_day"] = out["starts"] / out["days"]
    return out[[c for c in MONTHLY_UNITS if c in out]]


def season_verdicts(
    monthly_tables: dict[str, pd.DataFrame], max_discomfort: float, latitude: float = 45.0
) -> dict[str, dict]:
    """
    The verdict of each season: the least energy within the comfort limit over the season.

    Parameters
    ----------
    monthly_tables : dict
        :func:`monthly` tables by controller id.
    max_discomfort : float
        The limit per 48 h of period, in proportion for each season's length
        (:func:`~hvaclab.bench.ranking.comfort_limit`). [K h]
    latitude : float
        The site's latitude. [deg]

    Returns
    -------
    dict
        By season (:func:`season_table`'s index): ``recommended`` (an id, or None),
        ``limit`` [K h], ``days`` [d], and ``energy_elec`` [kWh] and ``discomfort`` [K h] by
        controller. The energies are not end-state corrected (the correction is the whole
        run's).
    """
    tables = {cid: season_table(t, latitude) for cid, t in monthly_tables.items()}
    if not tables:
        return {}
    first = next(iter(tables.values()))
    out: dict[str, dict] = {}
    for name in first.index:
        rows = {cid: {"energy_elec": float(t.loc[name, "energy_elec"]),
                      "discomfort": float(t.loc[name, "discomfort"])}
                for cid, t in tables.items() if name in t.index}  # fmt: skip
        days = float(first.loc[name, "days"])
        limit = comfort_limit(max_discomfort, days * SECONDS_PER_DAY / SECONDS_PER_HOUR)
        out[str(name)] = {
            "recommended": recommend(rows, limit),
            "limit": limit,
            "days": days,
            "energy_elec": {cid: row["energy_elec"] for cid, row in rows.items()},
            "discomfort": {cid: row["discomfort"] for cid, row in rows.items()},
        }
    return out


def weekly_energy(timeseries: pd.DataFrame, dt: float, start: pd.Timestamp) -> pd.Series:
    """
    Electrical energy of each whole week of the test window [kWh].

    Weeks run Monday to Monday, local time; weeks the window cuts short are left out.
    """
    when = _local_times(timeseries.index, start)
    day = when.normalize().tz_localize(None).to_numpy().astype("datetime64[D]").astype(np.int64)
    monday = day - when.day_of_week.to_numpy()  # days since 1970-01-01 of each step's Monday
    power = timeseries["power_elec"].to_numpy()
    per_week = 7 * SECONDS_PER_DAY / dt
    out = {}
    for key in pd.unique(monday):
        inside = monday == key
        if inside.sum() >= WEEK_MIN_SHARE * per_week:
            label = str(np.datetime64(int(key), "D"))
            out[label] = energy(power[inside], dt)
    return pd.Series(out, name="energy_elec", dtype=float).rename_axis("week")


def weekly_savings(weekly: dict[str, pd.Series], reference: str) -> pd.DataFrame:
    """
    Each week's saving against ``reference``: ``100 (1 - E / E_reference)`` [%].

    Returns
    -------
    DataFrame
        Index: the weeks' Mondays; one column per controller (the reference's is 0).
    """
    base = weekly[reference]
    return pd.DataFrame(
        {cid: 100.0 * (1.0 - series / base) for cid, series in weekly.items()}
    ).rename_axis("week")


def savings_spread(savings: pd.DataFrame) -> pd.DataFrame:
    """Mean, standard deviation, minimum and maximum of the weekly savings, per controller."""
    return pd.DataFrame(
        {
            "weeks": savings.count(),
            "mean": savings.mean(),
            "std": savings.std(ddof=1),
            "min": savings.min(),
            "max": savings.max(),
        }
    ).rename_axis("controller")


def default_resample(hours: float) -> float | None:
    """The default resampling step of a run of ``hours`` [s] (None: written at the plant step).

    None up to :data:`LONG_RUN_HOURS`, :data:`RESAMPLE_DEFAULT` up to
    :data:`RESAMPLE_LONGER_HOURS`, :data:`RESAMPLE_LONGEST` beyond.
    """
    if not is_long(hours):
        return None
    return RESAMPLE_DEFAULT if hours <= RESAMPLE_LONGER_HOURS + 1e-9 else RESAMPLE_LONGEST


def is_long(hours: float) -> bool:
    """Whether a test window of ``hours`` is a long run (:data:`LONG_RUN_HOURS`)."""
    return hours > LONG_RUN_HOURS + 1e-9


def season_hours(days: float | None, hours: float | None) -> float | None:
    """``--days`` or ``--hours`` as hours (not both)."""
    if days is not None and hours is not None:
        raise ConfigError("give --days or --hours, not both")
    if days is None:
        return hours
    if isinstance(days, bool) or not (math.isfinite(days) and days > 0):
        raise ConfigError(f"--days {days!r} must be a positive number")
    return days * SECONDS_PER_DAY / SECONDS_PER_HOUR
