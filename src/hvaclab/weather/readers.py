"""
Weather readers: EPW and plain CSV files, and :func:`load_weather`, the one entry point.

Readers map foreign column names and units to ours at the boundary and hold no physics beyond
the humidity conversions of :mod:`hvaclab.psychro`. Every problem with a file is raised as an
hvaclab error that names the file: :class:`~hvaclab.errors.InputFileError` when it cannot be
read, :class:`~hvaclab.errors.WeatherError` when its content cannot be used.
"""

from __future__ import annotations

import calendar
import io
import os
import re
from datetime import UTC, datetime
from pathlib import Path
from zoneinfo import ZoneInfo, ZoneInfoNotFoundError

import numpy as np
import pandas as pd
import pvlib

from hvaclab import psychro
from hvaclab.errors import InputFileError, WeatherError
from hvaclab.weather.core import Weather, validate_weather_frame
from hvaclab.weather.profiles import (
    BUNDLED,
    HUM_RATIO_DEFAULT,
    TIRANA_ALTITUDE,
    TIRANA_LATITUDE,
    TIRANA_LONGITUDE,
    bundled_names,
)

#: Header lines of an EPW file before its data rows (LOCATION ... DATA PERIODS).
EPW_HEADER_LINES = 8
#: Fields of an EPW data row up to ``dhi``, the last one read (a full row has 35).
EPW_MIN_FIELDS = 16
#: Year given to a typical year whose rows come from several years (common year, the study's).
EPW_TYPICAL_YEAR = 2023
#: Year given to such a typical year when it has a 29 February.
EPW_TYPICAL_LEAP_YEAR = 2024

#: Columns a weather CSV may have.
CSV_COLUMNS = (
    "time",
    "temp_out",
    "ghi",
    "dni",
    "dhi",
    "hum_ratio_out",
    "rel_hum_out",
    "temp_dew_out",
    "pressure",
)
#: Alternative humidity columns of a CSV; at most one may be given.
CSV_HUMIDITY_COLUMNS = ("hum_ratio_out", "rel_hum_out", "temp_dew_out")
#: ``# key: value`` comment keys of a CSV and their defaults (``name`` defaults to the file stem).
CSV_KEYS = {
    "name": None,
    "latitude": TIRANA_LATITUDE,
    "longitude": TIRANA_LONGITUDE,
    "altitude": TIRANA_ALTITUDE,
    "timezone": "UTC",
}
_CSV_KEY_LINE = re.compile(r"#\s*([A-Za-z_]\w*)\s*:\s*(.*?)\s*")


def _read_text(path: Path) -> str:
    """A file's text: UTF-8 (a BOM dropped), else Latin-1, which decodes any bytes."""
    try:
        raw = path.read_bytes()
    except FileNotFoundError as exc:
        raise InputFileError(f"weather file not found: {path}") from exc
    except OSError as exc:
        raise InputFileError(f"cannot read weather file {path}: {exc.strerror or exc}") from exc
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        return raw.decode("latin-1")


# --- EPW ---------------------------------------------------------------------------------


def read_epw(path: str | os.PathLike) -> Weather:
    """
    Read an EnergyPlus weather (EPW) file.

    Parameters
    ----------
    path : str or path-like
        The ``.epw`` file; UTF-8 or Latin-1 encoded (both occur in published files).

    Returns
    -------
    Weather
        Hourly data named after the file's city, with its latitude, longitude and altitude.
        ``temp_out`` from the dry bulb, ``hum_ratio_out`` from the dew point and pressure,
        ``pressure``, ``ghi``, ``dni`` and ``dhi`` as in the file.

    Raises
    ------
    InputFileError
        If the file does not exist or cannot be read.
    WeatherError
        If it is not an EPW file (no LOCATION line, unparsable or truncated rows) or its values
        fail :func:`~hvaclab.weather.validate_weather_frame` (e.g. EPW missing-value codes).

    Notes
    -----
    Row "hour h" of an EPW holds values at the end of hour h (irradiance averaged over that
    hour). pvlib stamps it at h-1:00; this reader adds one hour, so hour 24 of 31 December
    becomes 00:00 of 1 January of the next year and a full year runs from 1 January 01:00 to
    1 January 00:00, strictly increasing. A typical year assembled from several years is
    stamped as one year (2023, or 2024 if it has a 29 February) through pvlib's
    ``coerce_year``. Times are the file's standard time (a fixed UTC offset). Sub-hourly EPW
    files are not supported.
    """
    path = Path(path)
    text = _read_text(path)
    year = _scan_epw(text, path.name)
    try:
        raw, meta = pvlib.iotools.read_epw(io.StringIO(text), coerce_year=year)
    except (ValueError, KeyError, IndexError, TypeError) as exc:
        raise WeatherError(f"{path.name}: not a readable EPW file ({str(exc).strip()})") from exc
    frame = _epw_frame(raw)
    validate_weather_frame(frame, path.name)
    return Weather(
        data=frame,
        name=meta["city"].strip() or path.stem,
        latitude=meta["latitude"],
        longitude=meta["longitude"],
        altitude=meta["altitude"],
        source=f"EPW file {path.name} ({meta['data_type'].strip()}, WMO {meta['WMO_code']})",
    )


def _scan_epw(text: str, where: str) -> int:
    """
    Check an EPW's shape before pvlib parses it, and return the year to stamp its rows with.

    The shape is a LOCATION line and data rows with the fields we use (see :func:`read_epw`).
    """
    lines = text.splitlines()
    if not lines or not lines[0].upper().startswith("LOCATION,"):
        raise WeatherError(f"{where}: not an EPW file (its first line must be 'LOCATION,...')")
    rows = [line.split(",") for line in lines[EPW_HEADER_LINES:] if line.strip()]
    if not rows:
        raise WeatherError(f"{where}: EPW file has no data rows after its header")
    for number, row in enumerate(rows, start=1):
        if len(row) < EPW_MIN_FIELDS:
            raise WeatherError(
                f"{where}: EPW data row {number} has {len(row)} fields, expected 35 "
                "(truncated file?)"
            )
    years = {row[0].strip() for row in rows}
    leap_day = any([row[1].strip(), row[2].strip()] == ["2", "29"] for row in rows)
    if len(years) == 1:
        year = years.pop()
        if year.isdigit() and calendar.isleap(int(year)) == leap_day:
            return int(year)
    return EPW_TYPICAL_LEAP_YEAR if leap_day else EPW_TYPICAL_YEAR


def _epw_frame(raw: pd.DataFrame) -> pd.DataFrame:
    """Our columns and stamps from pvlib's EPW table."""
    pressure = raw["atmospheric_pressure"].to_numpy(dtype=float)
    columns = {
        "temp_out": raw["temp_air"].to_numpy(dtype=float),
        "hum_ratio_out": psychro.hum_ratio_from_dew_point(
            raw["temp_dew"].to_numpy(dtype=float), pressure
        ),
        "ghi": raw["ghi"].to_numpy(dtype=float),
        "dni": raw["dni"].to_numpy(dtype=float),
        "dhi": raw["dhi"].to_numpy(dtype=float),
        "pressure": pressure,
    }
    # pvlib stamps "hour h" at the start of the hour; our stamp is its end.
    index = (raw.index + pd.Timedelta(hours=1)).rename("time")
    return pd.DataFrame(columns, index=index)


# --- CSV ---------------------------------------------------------------------------------


def read_csv(path: str | os.PathLike) -> Weather:
    """
    Read weather from a plain CSV file with a header row.

    Parameters
    ----------
    path : str or path-like
        The ``.csv`` file, UTF-8 or Latin-1. Leading comment lines ``# key: value`` may set
        ``name`` (default: the file stem), ``latitude`` [deg N] (default 41.33), ``longitude``
        [deg E] (default 19.82), ``altitude`` [m] (default 110) and ``timezone`` (an IANA name,
        default ``"UTC"``). Comment lines without ``key:`` are ignored.

    Returns
    -------
    Weather
        The file's data. Columns (any order):

        - ``time`` (required): ISO 8601 stamps, all with a UTC offset or all without (then
          local time of ``timezone``); the result is expressed in ``timezone``;
        - ``temp_out`` (required): dry-bulb temperature [°C];
        - ``ghi``, ``dni``, ``dhi``: irradiance averaged over the interval ending at the stamp
          [W/m2]; an absent column is taken as 0, i.e. no solar gains;
        - at most one of ``hum_ratio_out`` [kg/kg], ``rel_hum_out`` [%] or ``temp_dew_out``
          [°C]; absent: the constant 0.0105 kg/kg (dew point about 14.6 °C);
        - ``pressure`` [Pa]; absent: the standard atmosphere at ``altitude``.

    Raises
    ------
    InputFileError
        If the file does not exist or cannot be read.
    WeatherError
        If a column is unknown or missing, a time or number cannot be parsed (the message names
        the column and data row), or the data fail :func:`~hvaclab.weather.validate_weather_frame`.
    """
    path = Path(path)
    where = path.name
    meta, body = _csv_comments(_read_text(path), where)
    table = _csv_table(body, where)
    site = _csv_site(meta, path)
    index = _csv_times(table["time"], site["timezone"], where)
    frame = _csv_frame(table, index, site["altitude"], where)
    validate_weather_frame(frame, where)
    return Weather(
        data=frame,
        name=site["name"],
        latitude=site["latitude"],
        longitude=site["longitude"],
        altitude=site["altitude"],
        source=f"CSV file {where}",
    )


def _csv_comments(text: str, where: str) -> tuple[dict[str, str], str]:
    """The ``# key: value`` pairs of the leading comment lines, and the rest of the text."""
    lines = text.splitlines()
    meta = {}
    n_comments = 0
    for line in lines:
        stripped = line.strip()
        if stripped and not stripped.startswith("#"):
            break
        n_comments += 1
        match = _CSV_KEY_LINE.fullmatch(stripped)
        if match is None:
            continue
        key = match[1].lower()
        if key not in CSV_KEYS:
            raise WeatherError(
                f"{where}: unknown key {match[1]!r} in a '# key: value' line; "
                f"allowed: {', '.join(CSV_KEYS)}"
            )
        meta[key] = match[2]
    return meta, "\n".join(lines[n_comments:])


def _csv_table(body: str, where: str) -> pd.DataFrame:
    """The CSV body as strings, with its column names checked."""
    try:
        table = pd.read_csv(io.StringIO(body), dtype=str, skipinitialspace=True)
    except (ValueError, pd.errors.ParserError) as exc:
        raise WeatherError(f"{where}: not a readable CSV table ({exc})") from exc
    table.columns = [str(column).strip() for column in table.columns]
    unknown = [column for column in table.columns if column not in CSV_COLUMNS]
    if unknown:
        raise WeatherError(
            f"{where}: unknown column(s) {unknown}; allowed: {', '.join(CSV_COLUMNS)}"
        )
    missing = [column for column in ("time", "temp_out") if column not in table.columns]
    if missing:
        raise WeatherError(f"{where}: missing required column(s) {missing}")
    humidity = [column for column in CSV_HUMIDITY_COLUMNS if column in table.columns]
    if len(humidity) > 1:
        raise WeatherError(f"{where}: give at most one humidity column, got {humidity}")
    return table


def _csv_site(meta: dict[str, str], path: Path) -> dict:
    """Site metadata with defaults; numbers converted, the time zone resolved."""
    site: dict = {**CSV_KEYS, "name": path.stem, **meta}
    for key in ("latitude", "longitude", "altitude"):
        try:
            site[key] = float(site[key])
        except ValueError as exc:
            raise WeatherError(f"{path.name}: {key} {site[key]!r} is not a number") from exc
    try:
        site["timezone"] = ZoneInfo(site["timezone"])
    except (ZoneInfoNotFoundError, ValueError) as exc:
        raise WeatherError(
            f"{path.name}: unknown timezone {site['timezone']!r} (use an IANA name such as "
            "'Europe/Tirane' or 'UTC')"
        ) from exc
    return site


def _csv_times(column: pd.Series, tz: ZoneInfo, where: str) -> pd.DatetimeIndex:
    """ISO 8601 strings, all naive (local time of `tz`) or all with an offset, as `tz` stamps."""
    stamps = [_parse_time(value, row, where) for row, value in enumerate(column, start=1)]
    aware = {stamp.tzinfo is not None for stamp in stamps}
    if len(aware) > 1:
        raise WeatherError(f"{where}: column 'time' mixes stamps with and without a UTC offset")
    if aware == {True}:
        utc = [stamp.astimezone(UTC) for stamp in stamps]
        return pd.DatetimeIndex(utc, name="time").tz_convert(tz)
    try:
        return pd.DatetimeIndex(stamps, name="time").tz_localize(tz, ambiguous="infer")
    except ValueError as exc:  # a local time skipped or repeated by a clock change
        raise WeatherError(
            f"{where}: local times in {tz.key} are ambiguous or do not exist ({exc}); "
            "give the stamps a UTC offset"
        ) from exc


def _parse_time(value: object, row: int, where: str) -> datetime:
    try:
        return datetime.fromisoformat(str(value).strip())
    except ValueError as exc:
        problem = "empty value" if pd.isna(value) else f"{value!r} is not an ISO 8601 time"
        raise WeatherError(f"{where}: column 'time', data row {row}: {problem}") from exc


def _csv_frame(
    table: pd.DataFrame, index: pd.DatetimeIndex, altitude: float, where: str
) -> pd.DataFrame:
    """Our six columns from the CSV's, filling the absent optional ones."""

    def number(column: str, default: float) -> np.ndarray:
        if column not in table.columns:
            return np.full(len(table), default)
        return _csv_numbers(table[column], where)

    temp = _csv_numbers(table["temp_out"], where)
    pressure = number("pressure", float(psychro.pressure_at_altitude(altitude)))
    columns = {
        "temp_out": temp,
        "hum_ratio_out": _csv_hum_ratio(table, temp, pressure, where),
        "ghi": number("ghi", 0.0),
        "dni": number("dni", 0.0),
        "dhi": number("dhi", 0.0),
        "pressure": pressure,
    }
    return pd.DataFrame(columns, index=index)


def _csv_hum_ratio(
    table: pd.DataFrame, temp: np.ndarray, pressure: np.ndarray, where: str
) -> np.ndarray:
    """Humidity ratio from whichever humidity column the CSV has [kg/kg]."""
    if "hum_ratio_out" in table.columns:
        return _csv_numbers(table["hum_ratio_out"], where)
    if "rel_hum_out" in table.columns:
        rel_hum = _csv_numbers(table["rel_hum_out"], where)
        outside = (rel_hum < 0.0) | (rel_hum > 100.0)
        if np.any(outside):
            row = int(np.flatnonzero(outside)[0]) + 1
            raise WeatherError(
                f"{where}: column 'rel_hum_out', data row {row}: {rel_hum[row - 1]} is outside "
                "0..100 %"
            )
        return psychro.hum_ratio_from_rel_hum(temp, rel_hum / 100.0, pressure)
    if "temp_dew_out" in table.columns:
        return psychro.hum_ratio_from_dew_point(
            _csv_numbers(table["temp_dew_out"], where), pressure
        )
    return np.full(len(table), HUM_RATIO_DEFAULT)


def _csv_numbers(column: pd.Series, where: str) -> np.ndarray:
    """A column of strings as floats; WeatherError naming the first empty or non-numeric cell."""
    values = pd.to_numeric(column, errors="coerce").to_numpy(dtype=float)
    bad = np.isnan(values)
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        text = column.iloc[i]
        problem = "empty value" if pd.isna(text) else f"{text!r} is not a number"
        raise WeatherError(f"{where}: column {column.name!r}, data row {i + 1}: {problem}")
    return values


# --- entry point -------------------------------------------------------------------------

#: Reader for each accepted file extension (compared in lower case).
READERS = {".epw": read_epw, ".csv": read_csv}


def load_weather(
    spec: str | os.PathLike,
    *,
    start: str | None = None,
    hours: float | None = None,
    repeat: bool = False,
) -> Weather:
    """
    Weather from a bundled name or a file, optionally cut to a period.

    Parameters
    ----------
    spec : str or path-like
        A bundled name (see :func:`~hvaclab.weather.bundled_names`) or a path ending in
        ``.epw`` or ``.csv`` (any case).
    start : str, optional
        First day ``"MM-DD"`` of the period (00:00 local time); see :meth:`Weather.select`.
    hours : float, optional
        Length of the period. [h]
    repeat : bool, default False
        Let a period longer than a full year repeat it (:meth:`Weather.select`).

    Returns
    -------
    Weather

    Raises
    ------
    WeatherError
        If `spec` is neither a bundled name nor an ``.epw`` / ``.csv`` path, or the file's
        content or the period is unusable.
    InputFileError
        If the file does not exist or cannot be read.
    """
    if isinstance(spec, str) and spec in BUNDLED:
        weather = BUNDLED[spec]()
    else:
        reader = READERS.get(Path(spec).suffix.lower())
        if reader is None:
            raise WeatherError(
                f"unknown weather {os.fspath(spec)!r}: expected a bundled name "
                f"({', '.join(bundled_names())}) or a file ending in {' or '.join(READERS)}"
            )
        weather = reader(spec)
    return weather.select(start, hours, repeat=repeat)
