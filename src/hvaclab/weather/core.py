"""
The weather data model: one regular, time-zone-aware series of outdoor conditions and its site.

Conventions (the EPW ones, kept for every source):

- Temperature, humidity ratio and pressure are instantaneous values at the time stamp.
- Irradiance (``ghi``, ``dni``, ``dhi``) is the average over the interval that ENDS at the time
  stamp, so its natural sampling point is the interval midpoint, half a spacing earlier.
- Time in the simulation is counted in seconds from :attr:`Weather.start`, the first stamp.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pandas as pd

from hvaclab.errors import ConfigError, WeatherError
from hvaclab.ranges import WARMUP_MAX_HOURS, is_number
from hvaclab.units import SECONDS_PER_DAY, SECONDS_PER_HOUR

#: Columns of :attr:`Weather.data`, each with the unit fixed by the glossary.
COLUMNS = ("temp_out", "hum_ratio_out", "ghi", "dni", "dhi", "pressure")
#: Columns that hold averages over the interval ending at the stamp.
IRRADIANCE_COLUMNS = ("ghi", "dni", "dhi")
#: Plausible (inclusive) range and unit of each column, checked by :func:`validate_weather_frame`.
#: Pressure is checked too, to catch hPa or kPa given where Pa is expected.
LIMITS = {
    "temp_out": (-60.0, 60.0, "°C"),
    "hum_ratio_out": (0.0, 0.05, "kg/kg"),
    "ghi": (0.0, 1500.0, "W/m2"),
    "dni": (0.0, 1500.0, "W/m2"),
    "dhi": (0.0, 1500.0, "W/m2"),
    "pressure": (30_000.0, 110_000.0, "Pa"),
}
#: Largest relative deviation of a time step from the median step before it counts as a gap. [-]
SPACING_TOLERANCE = 0.01
#: Rows of a full typical year of hourly data (365 days; the EPW standard).
FULL_YEAR_ROWS = 8760
#: Slack allowed beyond [0, duration] in :meth:`Weather.sample`, for rounding in k * dt. [s]
SAMPLE_SLACK = 1e-6

_MONTH_DAY = re.compile(r"(\d{1,2})-(\d{1,2})")


@dataclass(frozen=True, eq=False)
class Weather:
    """
    Outdoor conditions at one site as a regular time series.

    Build one with a reader (:func:`hvaclab.weather.read_epw`, :func:`~hvaclab.weather.read_csv`,
    :func:`~hvaclab.weather.load_weather`) or the bundled profile; the constructor validates the
    data with :func:`validate_weather_frame`. Equality is identity (``eq=False``): comparing two
    DataFrames element-wise has no single truth value.
    """

    data: pd.DataFrame
    """Time-zone-aware DatetimeIndex, strictly increasing, regular spacing (hourly for EPW).
    Columns: ``temp_out`` dry-bulb temperature [°C], ``hum_ratio_out`` humidity ratio [kg/kg]
    and ``pressure`` [Pa], instantaneous at the stamp; ``ghi``, ``dni``, ``dhi`` global
    horizontal, direct normal and diffuse horizontal irradiance [W/m2], averages over the interval
    ENDING at the stamp (EPW convention)."""
    name: str
    """Short name of the site or data set, e.g. ``"tirana-2023-07"`` or ``"Mannheim"``."""
    latitude: float
    """Site latitude, positive north. [deg]"""
    longitude: float
    """Site longitude, positive east. [deg]"""
    altitude: float
    """Site height above sea level. [m]"""
    source: str
    """One line saying where the data came from (a file, or ``"reconstruction: ..."``)."""

    def __post_init__(self) -> None:
        validate_weather_frame(self.data, self.name)
        columns = set(self.data.columns)
        if columns != set(COLUMNS):
            raise WeatherError(
                f"{self.name}: weather data must have exactly the columns {list(COLUMNS)}; "
                f"missing {sorted(set(COLUMNS) - columns)}, "
                f"unexpected {sorted(columns - set(COLUMNS))}"
            )
        if not (-90.0 <= self.latitude <= 90.0 and -180.0 <= self.longitude <= 180.0):
            raise WeatherError(
                f"{self.name}: latitude {self.latitude} / longitude {self.longitude} outside "
                "[-90, 90] / [-180, 180] deg"
            )

    @property
    def start(self) -> pd.Timestamp:
        """First time stamp, the origin of the simulation's seconds (tz-aware)."""
        return self.data.index[0]

    @property
    def duration(self) -> float:
        """Time from the first to the last stamp [s]."""
        return float(self._stamp_seconds[-1])

    @property
    def spacing(self) -> float:
        """Median time between stamps [s]."""
        return float(np.median(np.diff(self._stamp_seconds)))

    @property
    def is_full_year(self) -> bool:
        """True for a typical year of hourly data (8760 rows), which may wrap around."""
        return len(self.data) == FULL_YEAR_ROWS and math.isclose(self.spacing, 3600.0)

    @cached_property
    def _stamp_seconds(self) -> np.ndarray:
        """Stamps in seconds from :attr:`start` [s]."""
        return _seconds_since(self.data.index, self.data.index[0])

    @cached_property
    def _columns(self) -> dict[str, np.ndarray]:
        """Column values as float arrays (pandas column access costs ~20 us each call)."""
        return {column: self.data[column].to_numpy(dtype=float) for column in COLUMNS}

    @cached_property
    def _midpoints(self) -> np.ndarray:
        return self._stamp_seconds - 0.5 * self.spacing

    def sample(self, seconds: np.ndarray) -> dict[str, np.ndarray]:
        """
        Weather at arbitrary times, for every column.

        Parameters
        ----------
        seconds : array_like
            Times from :attr:`start`, within [0, :attr:`duration`]. [s]

        Returns
        -------
        dict of str to ndarray
            One array per column of :attr:`data`, shaped like `seconds`, in the column's unit.

        Raises
        ------
        WeatherError
            If a time lies outside [0, duration] or is not finite.

        Notes
        -----
        Instantaneous columns are interpolated linearly between stamps. Irradiance columns are
        interval averages, so they are interpolated linearly between interval midpoints (stamp
        minus half the spacing), held at the last average over the final half interval, and
        clipped at zero.
        """
        t = np.asarray(seconds, dtype=float)
        self._check_sample_range(t)
        stamps = self._stamp_seconds
        midpoints = self._midpoints
        result = {}
        for column, values in self._columns.items():
            if column in IRRADIANCE_COLUMNS:
                result[column] = np.maximum(np.interp(t, midpoints, values), 0.0)
            else:
                result[column] = np.interp(t, stamps, values)
        return result

    def _check_sample_range(self, t: np.ndarray) -> None:
        outside = ~((t >= -SAMPLE_SLACK) & (t <= self.duration + SAMPLE_SLACK))
        if np.any(outside):
            bad = t[outside].flat[0]
            raise WeatherError(
                f"{self.name}: sample time {bad} s is outside the data, which cover "
                f"[0, {self.duration:g}] s from {self.start}"
            )

    def times(self, seconds: np.ndarray) -> pd.DatetimeIndex:
        """
        Calendar times of simulation times, for solar geometry.

        Parameters
        ----------
        seconds : array_like
            Times from :attr:`start`. [s]

        Returns
        -------
        pandas.DatetimeIndex
            ``start + seconds``, in the data's time zone.
        """
        offsets = pd.to_timedelta(np.atleast_1d(np.asarray(seconds, dtype=float)), unit="s")
        return pd.DatetimeIndex(self.start + offsets)

    def select(
        self, start: str | None = None, hours: float | None = None, *, repeat: bool = False
    ) -> Weather:
        """
        A period of this weather.

        Parameters
        ----------
        start : str, optional
            First day ``"MM-DD"``; the period begins at 00:00 local time of that day. Default:
            the first stamp.
        hours : float, optional
            Length of the period. Default: to the last stamp. [h]
        repeat : bool, default False
            Let a period longer than a full typical year repeat the year (``hvaclab benchmark
            --repeat-weather``). Without it such a period is an error: the same year twice
            is not a longer record.

        Returns
        -------
        Weather
            Same site, with `data` covering [start, start + hours], both ends included (for EPW
            data, 00:00 of day D is the row "hour 24" of day D-1).

        Raises
        ------
        ConfigError
            If `start` is not a calendar date ``MM-DD`` or `hours` is not a positive number,
            or `repeat` is asked of data that are not a full year.
        WeatherError
            If the period lies outside the data, or is longer than a full year without
            `repeat` (the message gives the dates the data cover).

        Notes
        -----
        A full typical year (8760 hourly rows) is treated as periodic: a period of at most a
        year that crosses the year end continues with the file's January, stamped
        consecutively (so ``select("12-31", 48)`` ends on 2 January of the next year).
        """
        if start is None and hours is None:
            return self
        length = None if hours is None else _hours(hours, self)
        year = self.is_full_year
        if repeat and not year:
            raise ConfigError(
                f"{self.name}: only a full year of hourly data ({FULL_YEAR_ROWS} rows) can "
                f"repeat; the data cover {self.coverage()}"
            )
        years = 1  # copies of the year after the first: the wrap-around across its end
        if year and length is not None and length > self._year_seconds / SECONDS_PER_HOUR:
            if not repeat:
                raise WeatherError(
                    f"{self.name}: a period of {length / 24:g} days is longer than the data, "
                    f"which cover {self.coverage()}; repeating the year has to be asked for "
                    "(hvaclab: --repeat-weather; Python: select(..., repeat=True))"
                )
            years = math.ceil(length * SECONDS_PER_HOUR / self._year_seconds)
        frame = _periodic_frame(self.data, self.spacing, years) if year else self.data
        t0 = self.start if start is None else self._midnight(start, frame.index[0])
        t1 = self.data.index[-1] if length is None else t0 + pd.Timedelta(hours=length)
        i0 = frame.index.searchsorted(t0)
        i1 = frame.index.searchsorted(t1)
        if t0 < frame.index[0] or i1 >= len(frame) or frame.index[i0] != t0:
            raise WeatherError(
                f"{self.name}: period {t0:%Y-%m-%d %H:%M} to {t1:%Y-%m-%d %H:%M} is not in "
                f"the data, which cover {self.coverage()}"
            )
        return dataclasses.replace(self, data=frame.iloc[i0 : i1 + 1].copy())

    @property
    def _year_seconds(self) -> float:
        """The time a full typical year spans when it repeats: its rows times its spacing [s]."""
        return len(self.data) * self.spacing

    def coverage(self) -> str:
        """
        The dates the data cover, as error messages give them.

        For example ``"2023-01-01 01:00 to 2024-01-01 00:00 (UTC-06:00), one year of hourly
        data (a typical year: a period of up to 365 days may cross its end)"``.
        """
        first, last = self.data.index[0], self.data.index[-1]
        zone = first.tzname() or str(first.tz)
        text = f"{first:%Y-%m-%d %H:%M} to {last:%Y-%m-%d %H:%M} ({zone})"
        if self.is_full_year:
            days = self._year_seconds / SECONDS_PER_DAY
            return (f"{text}, one year of hourly data (a typical year: a period of up to "
                    f"{days:g} days may cross its end)")  # fmt: skip
        return f"{text}, {self.duration / SECONDS_PER_HOUR:g} h every {self.spacing:g} s"

    def _midnight(self, month_day: str, earliest: pd.Timestamp) -> pd.Timestamp:
        """00:00 local time of `month_day` in the first year at or after `earliest`'s year."""
        month, day = _parse_month_day(month_day, self.name)
        for year in (earliest.year, earliest.year + 1):
            try:
                t0 = pd.Timestamp(year, month, day).tz_localize(earliest.tz)
            except ValueError as exc:  # 02-29 in a common year
                raise WeatherError(f"{self.name}: {month_day} does not exist in {year}") from exc
            if t0 >= earliest:
                return t0
        return t0


def _parse_month_day(text: str, where: str) -> tuple[int, int]:
    """Month and day of ``"MM-DD"``; ConfigError unless it is a date of a leap year."""
    match = _MONTH_DAY.fullmatch(str(text).strip())
    month, day = (int(g) for g in match.groups()) if match else (0, 0)
    try:
        pd.Timestamp(2024, month, day)
    except ValueError as exc:
        raise ConfigError(
            f"{where}: start {text!r} is not a calendar date MM-DD such as '07-15'"
        ) from exc
    return month, day


def _hours(hours: float, weather: Weather) -> float:
    """`hours` as a positive finite float, else ConfigError."""
    try:
        value = float(hours)
    except (TypeError, ValueError):
        value = math.nan
    if not (math.isfinite(value) and value > 0.0):
        raise ConfigError(f"{weather.name}: hours must be a positive number, got {hours!r}")
    return value


def _periodic_frame(data: pd.DataFrame, spacing: float, years: int = 1) -> pd.DataFrame:
    """A full year, preceded by its last row and followed by ``years`` copies of itself.

    Each copy is shifted by one more period.
    """
    period = pd.Timedelta(seconds=len(data) * spacing)
    last = data.iloc[[-1]]
    copies = [data.set_axis(data.index + k * period) for k in range(1, years + 1)]
    return pd.concat([last.set_axis(last.index - period), data, *copies])


def _seconds_since(index: pd.DatetimeIndex, origin: pd.Timestamp) -> np.ndarray:
    """Seconds from `origin` to each stamp of `index` [s]."""
    return np.asarray((index - origin).total_seconds(), dtype=float)


def validate_weather_frame(df: pd.DataFrame, where: str) -> None:
    """
    Check that a table can serve as weather data; raise WeatherError naming the problem.

    Parameters
    ----------
    df : pandas.DataFrame
        Candidate data: a DatetimeIndex and columns named as in :attr:`Weather.data` (only
        ``temp_out`` is required here).
    where : str
        Where the data came from (file name or weather name), put first in every message.

    Raises
    ------
    WeatherError
        If the index is not a tz-aware DatetimeIndex, has fewer than 2 stamps, is not strictly
        increasing or has a gap (a step more than 1 % away from the median step); if
        ``temp_out`` is missing; if a value is not a finite number or lies outside the ranges of
        :data:`LIMITS` (the message names the first bad stamp and value).
    """
    if not isinstance(df, pd.DataFrame):
        raise WeatherError(f"{where}: weather data must be a DataFrame, got {type(df).__name__}")
    _check_index(df.index, where)
    if "temp_out" not in df.columns:
        raise WeatherError(
            f"{where}: missing required column 'temp_out' (columns: {list(df.columns)})"
        )
    for column in df.columns:
        _check_column(df[column], where)


def _check_index(index: pd.Index, where: str) -> None:
    if not isinstance(index, pd.DatetimeIndex):
        raise WeatherError(f"{where}: index must be a DatetimeIndex, got {type(index).__name__}")
    if index.tz is None:
        raise WeatherError(f"{where}: time stamps must carry a time zone")
    if len(index) < 2:
        raise WeatherError(f"{where}: need at least 2 time stamps, got {len(index)}")
    steps = np.diff(_seconds_since(index, index[0]))
    if np.any(steps <= 0.0):
        i = int(np.flatnonzero(steps <= 0.0)[0])
        problem = "duplicated" if steps[i] == 0.0 else "out of order"
        raise WeatherError(
            f"{where}: time not strictly increasing: {index[i + 1]} follows {index[i]} ({problem})"
        )
    median = float(np.median(steps))
    irregular = np.abs(steps - median) > SPACING_TOLERANCE * median
    if np.any(irregular):
        i = int(np.flatnonzero(irregular)[0])
        raise WeatherError(
            f"{where}: gap or irregular spacing: {steps[i]:g} s from {index[i]} to "
            f"{index[i + 1]}, expected {median:g} s"
        )


def _check_column(series: pd.Series, where: str) -> None:
    name = series.name
    if not pd.api.types.is_numeric_dtype(series.dtype):
        raise WeatherError(f"{where}: column {name!r} is not numeric (dtype {series.dtype})")
    values = series.to_numpy(dtype=float)
    _first_bad(series, ~np.isfinite(values), where, "is not a finite number")
    if name in LIMITS:
        low, high, unit = LIMITS[name]
        outside = (values < low) | (values > high)
        _first_bad(
            series, outside, where, f"is outside the plausible range {low:g}..{high:g} {unit}"
        )


def _first_bad(series: pd.Series, bad: np.ndarray, where: str, problem: str) -> None:
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise WeatherError(
            f"{where}: {series.name} = {series.iloc[i]} at {series.index[i]} {problem}"
            + (f" ({int(bad.sum())} bad values)" if bad.sum() > 1 else "")
        )


_DAY = pd.Timedelta(days=1)


def with_warmup(
    window: Weather, hours: float, source: Weather | None = None
) -> tuple[Weather, str]:
    """
    The test window preceded by ``hours`` of warm-up weather.

    Parameters
    ----------
    window : Weather
        The test period.
    hours : float
        Warm-up length, a whole number of the data's steps, 0 to 744. [h]
    source : Weather, optional
        The data the window was cut from. When it holds the hours before the window (a full
        typical year wraps around), the warm-up is those hours, as BOPTEST's warm-up runs the
        days before its test period.

    Returns
    -------
    weather : Weather
        From ``window.start - hours`` to the window's end.
    how : str
        ``"none"``, ``"preceding data"``, or ``"first day repeated"``: without data before
        the window (the bundled 48 h profile), the window's first 24 h (all of it if shorter)
        are repeated backwards.

    Raises
    ------
    ConfigError
        For a negative, non-finite or too long warm-up, or one that is not a whole number of
        the data's steps.
    """
    if not is_number(hours):
        raise ConfigError(f"warm-up {hours!r} h must be a finite number of hours")
    if not 0.0 <= hours <= WARMUP_MAX_HOURS:
        raise ConfigError(f"warm-up {hours:g} h is outside 0..{WARMUP_MAX_HOURS:g} h")
    steps = hours * SECONDS_PER_HOUR / window.spacing
    if abs(steps - round(steps)) > 1e-6:
        raise ConfigError(
            f"warm-up {hours:g} h is not a whole number of the weather's "
            f"{window.spacing:g} s steps"
        )
    if hours == 0.0:
        return window, "none"
    t0, t1 = window.start, window.data.index[-1]
    w0 = t0 - pd.Timedelta(hours=hours)
    if source is not None:
        data = source.data
        if source.is_full_year:
            period = pd.Timedelta(seconds=len(data) * source.spacing)
            data = pd.concat(
                [data.set_axis(data.index - period), data, data.set_axis(data.index + period)]
            )
        i0, i1 = data.index.searchsorted(w0), data.index.searchsorted(t1)
        if i0 < len(data) and data.index[i0] == w0 and i1 < len(data) and data.index[i1] == t1:
            return dataclasses.replace(window, data=data.iloc[i0 : i1 + 1].copy()), (
                "preceding data"
            )
    block_end = min(t0 + _DAY, t1)
    block = window.data[window.data.index < block_end]
    length = block_end - t0
    copies = []
    shift = length
    while t0 - shift + length > w0:  # until the copies reach back to the warm-up's start
        copies.append(block.set_axis(block.index - shift))
        shift += length
    frame = pd.concat([*reversed(copies), window.data])
    frame = frame[frame.index >= w0]
    return dataclasses.replace(window, data=frame.copy()), "first day repeated"


def with_runout(
    window: Weather, hours: float, source: Weather | None = None
) -> tuple[Weather, str]:
    """
    The ``hours`` of weather that follow the window (the mirror of :func:`with_warmup`).

    Parameters
    ----------
    window : Weather
        The test period.
    hours : float
        Length, a whole number of the data's steps, more than 0 and at most 744. [h]
    source : Weather, optional
        The data the window was cut from: when it holds the hours after the window (a full
        typical year wraps around), those.

    Returns
    -------
    weather : Weather
        From the window's last stamp to ``hours`` later.
    how : str
        ``"following data"``, or ``"last day repeated"``: without data after the window, its
        last 24 h (all of it if shorter) are repeated forwards.

    Raises
    ------
    ConfigError
        For a length that is not positive, too long or not a whole number of steps.
    """
    if not is_number(hours) or not 0.0 < hours <= WARMUP_MAX_HOURS:
        raise ConfigError(f"run-out {hours!r} h must be a number of hours in (0, 744]")
    steps = hours * SECONDS_PER_HOUR / window.spacing
    if abs(steps - round(steps)) > 1e-6:
        raise ConfigError(f"run-out {hours:g} h is not a whole number of {window.spacing:g} s")
    t0, t1 = window.data.index[0], window.data.index[-1]
    t2 = t1 + pd.Timedelta(hours=hours)
    if source is not None:
        data = _periodic_frame(source.data, source.spacing) if source.is_full_year else source.data
        i1, i2 = data.index.searchsorted(t1), data.index.searchsorted(t2)
        if i2 < len(data) and data.index[i1] == t1 and data.index[i2] == t2:
            return dataclasses.replace(window, data=data.iloc[i1 : i2 + 1].copy()), (
                "following data"
            )
    block_start = max(t1 - _DAY, t0)
    block = window.data[window.data.index > block_start]  # the last day, its first stamp out
    length = t1 - block_start
    copies = [window.data.iloc[[-1]]]
    while copies[-1].index[-1] < t2:
        copies.append(block.set_axis(block.index + length * len(copies)))
    frame = pd.concat(copies)
    return dataclasses.replace(window, data=frame[frame.index <= t2].copy()), "last day repeated"
