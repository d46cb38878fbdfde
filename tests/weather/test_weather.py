"""Tests of hvaclab.weather: the bundled profile, the EPW and CSV readers, periods, sampling."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from pvlib.location import Location

from hvaclab import psychro
from hvaclab.errors import ConfigError, HvaclabError, InputFileError, WeatherError
from hvaclab.weather import (
    Weather,
    bundled_names,
    load_weather,
    read_csv,
    read_epw,
    tirana_2023_07,
    validate_weather_frame,
)

EPW_FILES = ["chicago.epw", "long_beach_2021.epw", "tokyo.epw", "mannheim.epw"]


@pytest.fixture(scope="module")
def tirana() -> Weather:
    return tirana_2023_07()


@pytest.fixture(scope="module")
def chicago(shared_weather_dir) -> Weather:
    return read_epw(shared_weather_dir / "chicago.epw")


def _epw_row(path, month, day, hour) -> list[str]:
    """The raw fields of one EPW data row, read without hvaclab: an independent oracle."""
    for line in path.read_text(encoding="latin-1").splitlines()[8:]:
        fields = line.split(",")
        if [int(f) for f in fields[1:4]] == [month, day, hour]:
            return fields
    raise LookupError((month, day, hour))


def _hourly_frame(temps, ghi=None, start="2023-07-15 00:00", tz="UTC") -> pd.DataFrame:
    n = len(temps)
    ghi = np.zeros(n) if ghi is None else np.asarray(ghi, dtype=float)
    return pd.DataFrame(
        {
            "temp_out": np.asarray(temps, dtype=float),
            "hum_ratio_out": np.linspace(0.008, 0.012, n),
            "ghi": ghi,
            "dni": 0.5 * ghi,
            "dhi": 0.25 * ghi,
            "pressure": np.full(n, 101325.0),
        },
        index=pd.date_range(start, periods=n, freq="h", tz=tz),
    )


def _weather(frame: pd.DataFrame) -> Weather:
    return Weather(frame, name="hand-made", latitude=0.0, longitude=0.0, altitude=0.0, source="t")


def _write_csv(tmp_path, text, name="site.csv"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


GOOD_CSV = "time,temp_out\n2023-07-15T00:00,25\n2023-07-15T01:00,24\n2023-07-15T02:00,23.5\n"


# --- bundled default profile ---------------------------------------------------------------


def test_default_profile_spans_48_h_from_15_july_at_15_min(tirana):
    assert tirana.name == "tirana-2023-07"
    assert tirana.start == pd.Timestamp("2023-07-15 00:00", tz="Europe/Tirane")
    assert tirana.duration == 48 * 3600.0
    assert tirana.spacing == 900.0
    assert len(tirana.data) == 193
    assert "reconstruction" in tirana.source
    assert "tirana-2023-07" in bundled_names()


def test_default_profile_hits_the_design_day_extremes(tirana):
    temp = tirana.data["temp_out"]
    # 0.05 K: PCHIP is monotone between hourly points, so it keeps the hourly maxima/minima
    # (and hits them exactly at the hour); 0.05 K would still catch a wrong T_max or range.
    assert temp.loc["2023-07-15"].max() == pytest.approx(38.0, abs=0.05)
    assert temp.loc["2023-07-16"].max() == pytest.approx(40.0, abs=0.05)
    day2 = temp.loc["2023-07-16 01:00":"2023-07-17 00:00"]
    assert day2.min() == pytest.approx(40.0 - 14.0, abs=0.05)
    assert abs(
        day2.idxmin() - pd.Timestamp("2023-07-16 05:00", tz="Europe/Tirane")
    ) <= pd.Timedelta(minutes=30)
    # 00:00 of the 15th uses hour 24's fraction 0.82 with day 1's maximum.
    assert temp.iloc[0] == pytest.approx(38.0 - 0.82 * 14.0, abs=1e-9)
    # Smooth between hours: no 15-min step larger than the steepest hourly slope (0.19 * 14 K/h).
    assert np.abs(np.diff(temp.to_numpy())).max() < 0.19 * 14.0 / 4 * 1.5


def test_default_profile_sun_peaks_near_solar_noon_and_is_dark_at_night(tirana):
    ghi = tirana.data["ghi"]
    # Clear sky at 41 N in mid-July with Linke turbidity 3.5: about 900 W/m2 at noon.
    assert 800.0 <= ghi.max() <= 1000.0
    # Solar noon at 19.82 E in CEST is about 12:45 (plus the equation of time, ~ +6 min); the
    # peak of interval averages is within one 15-min stamp of that.
    peak = ghi.loc["2023-07-15"].idxmax()
    noon = pd.Timestamp("2023-07-15 12:45", tz="Europe/Tirane")
    assert abs(peak - noon) <= pd.Timedelta(minutes=30)
    hours = ghi.index.hour
    assert (ghi[(hours < 4) | (hours >= 22)] == 0.0).all()
    assert np.isfinite(tirana.data.to_numpy()).all()


@pytest.mark.filterwarnings("ignore:.*dayofyear:DeprecationWarning")  # pvlib 0.16 on pandas 3
def test_default_profile_irradiance_is_the_interval_average_convention(tirana):
    # Each stamp closes a 15-min interval, so its value is the clear sky at stamp - 7.5 min.
    site = Location(41.33, 19.82, tz="Europe/Tirane", altitude=110.0)
    stamps = pd.DatetimeIndex([pd.Timestamp("2023-07-15 08:00", tz="Europe/Tirane")])
    at_mid = site.get_clearsky(stamps - pd.Timedelta(minutes=7.5), linke_turbidity=3.5)
    at_stamp = site.get_clearsky(stamps, linke_turbidity=3.5)
    row = tirana.data.loc[stamps[0]]
    # Same model and inputs: agreement to 1e-9 relative; in the morning the sun climbs fast
    # enough (about 3 W/m2 per minute) that the at-stamp value differs by far more.
    for column in ("ghi", "dni", "dhi"):
        assert row[column] == pytest.approx(at_mid[column].iloc[0], rel=1e-9)
    assert abs(row["ghi"] - at_stamp["ghi"].iloc[0]) > 5.0


def test_default_profile_humidity_and_pressure(tirana):
    pressure = psychro.pressure_at_altitude(110.0)
    assert (tirana.data["hum_ratio_out"] == 0.0105).all()
    assert np.allclose(tirana.data["pressure"], pressure, rtol=0, atol=1e-9)
    # The documented dew point of the assumed humidity, to 0.1 K as stated in the docstring.
    assert psychro.dew_point(0.0105, pressure) == pytest.approx(14.6, abs=0.1)


# --- real EPW files -----------------------------------------------------------------------


@pytest.mark.parametrize("file_name", EPW_FILES)
def test_real_epw_files_load_as_a_regular_hourly_year(shared_weather_dir, file_name):
    weather = read_epw(shared_weather_dir / file_name)
    data = weather.data
    assert list(data.columns) == ["temp_out", "hum_ratio_out", "ghi", "dni", "dhi", "pressure"]
    assert len(data) == 8760
    assert weather.spacing == 3600.0
    assert data.index.is_monotonic_increasing and data.index.is_unique
    assert data.index.tz is not None
    assert np.isfinite(data.to_numpy()).all()
    # First row is "hour 1" of 1 January, stamped at its end: 01:00.
    assert (data.index[0].month, data.index[0].day, data.index[0].hour) == (1, 1, 1)
    assert weather.is_full_year


def test_latin1_epw_reads_its_header(shared_weather_dir):
    weather = read_epw(shared_weather_dir / "mannheim.epw")
    assert weather.name == "Mannheim"
    assert (weather.latitude, weather.longitude, weather.altitude) == (49.52, 8.55, 96.0)


@pytest.mark.parametrize(
    ("file_name", "july_max"), [("chicago.epw", 35.0), ("long_beach_2021.epw", 32.8)]
)
def test_epw_july_maximum_matches_the_data_readme(shared_weather_dir, file_name, july_max):
    data = read_epw(shared_weather_dir / file_name).data
    # Exact to the file's one decimal: the reader must not alter values.
    assert data.loc[data.index.month == 7, "temp_out"].max() == pytest.approx(july_max, abs=1e-9)


def test_epw_humidity_comes_from_the_dew_point(shared_weather_dir, chicago):
    fields = _epw_row(shared_weather_dir / "chicago.epw", 7, 15, 14)
    row = chicago.data.loc[pd.Timestamp("2023-07-15 14:00", tz=chicago.start.tz)]
    expected = psychro.hum_ratio_from_dew_point(float(fields[7]), float(fields[9]))
    assert row["hum_ratio_out"] == pytest.approx(expected, rel=1e-12)
    assert row["pressure"] == float(fields[9])
    assert row["ghi"] == float(fields[13])


def test_select_two_days_starts_at_local_midnight_with_hour_24(shared_weather_dir, chicago):
    period = chicago.select("07-15", 48)
    assert len(period.data) == 49
    assert period.start == pd.Timestamp("2023-07-15 00:00", tz=chicago.start.tz)
    assert period.duration == 48 * 3600.0
    # 00:00 of 15 July is the EPW row "14 July, hour 24"; 00:00 of 17 July is "16 July, hour 24".
    first = _epw_row(shared_weather_dir / "chicago.epw", 7, 14, 24)
    last = _epw_row(shared_weather_dir / "chicago.epw", 7, 16, 24)
    assert period.data["temp_out"].iloc[0] == float(first[6])
    assert period.data["temp_out"].iloc[-1] == float(last[6])


def test_select_wraps_around_the_year_end_of_a_full_year(chicago):
    period = chicago.select("12-31", 48)
    data = period.data
    assert len(data) == 49
    assert data.index[0] == pd.Timestamp("2023-12-31 00:00", tz=chicago.start.tz)
    assert data.index[-1] == pd.Timestamp("2024-01-02 00:00", tz=chicago.start.tz)
    assert (np.diff(data.index.asi8) == np.diff(data.index.asi8)[0]).all()
    year = chicago.data["temp_out"]
    # 1 January 00:00 is the file's last row; 1 January 01:00 of the next year is its first.
    assert data["temp_out"].iloc[24] == year.iloc[-1]
    assert data["temp_out"].iloc[25] == year.iloc[0]
    assert data["temp_out"].iloc[-1] == year.iloc[23]


def test_select_on_new_year_starts_with_the_last_row(chicago):
    period = chicago.select("01-01", 24)
    assert period.start == pd.Timestamp("2023-01-01 00:00", tz=chicago.start.tz)
    assert period.data["temp_out"].iloc[0] == chicago.data["temp_out"].iloc[-1]


def test_select_outside_a_partial_period_names_the_covered_dates(tirana):
    with pytest.raises(WeatherError, match=r"tirana-2023-07.*2023-07-15.*2023-07-17"):
        tirana.select("08-01", 24)
    with pytest.raises(WeatherError, match="tirana-2023-07"):
        tirana.select("07-16", 25)  # one hour past the end; no wrap for a partial period
    assert len(tirana.select("07-16", 24).data) == 97


@pytest.fixture(scope="module")
def typical_year() -> Weather:
    """A full typical year of hourly data (8760 rows, as an EPW file has): periodic."""
    hours = np.arange(8760)
    temps = 15.0 + 10.0 * np.sin(2 * np.pi * hours / 8760.0) + 5.0 * np.sin(2 * np.pi * hours / 24)
    return _weather(_hourly_frame(temps, start="2023-01-01 01:00"))


@pytest.mark.parametrize("days", [366, 400, 800])
def test_a_period_longer_than_the_year_is_an_error_naming_the_files_range(typical_year, days):
    # The year is not a longer record: repeating it has to be asked for, and the message
    # gives the file's own range (one year), not the wrap-around's two.
    with pytest.raises(WeatherError) as info:
        typical_year.select("06-01", days * 24.0)
    message = str(info.value)
    assert f"a period of {days} days is longer than the data" in message
    assert "2023-01-01 01:00 to 2024-01-01 00:00 (UTC), one year of hourly data" in message
    assert "2024-12-31" not in message and "2025" not in message
    assert "repeat" in message


def test_a_year_repeats_when_asked(typical_year):
    period = typical_year.select("06-01", 400 * 24.0, repeat=True)
    assert period.duration == pytest.approx(400 * 86400.0)
    values = period.data["temp_out"].to_numpy()
    np.testing.assert_array_equal(values[:-8760], values[8760:])  # the same year again
    # A year (or less) that crosses the year end still wraps without being asked.
    assert typical_year.select("06-01", 365 * 24.0).duration == pytest.approx(365 * 86400.0)
    with pytest.raises(ConfigError, match="only a full year of hourly data"):
        tirana_2023_07().select("07-15", 24.0, repeat=True)


def test_a_period_outside_a_year_names_its_real_range(typical_year):
    # Outside even the wrap-around: the range stated is still the file's one year.
    short = _weather(_hourly_frame(np.full(100, 20.0), start="2023-03-01 00:00"))
    with pytest.raises(WeatherError, match=r"2023-03-01 00:00 to 2023-03-05 03:00 \(UTC\), 99 h"):
        short.select("03-02", 96.0)


@pytest.mark.parametrize("start", ["13-40", "july", "02-30", ""])
def test_select_rejects_a_bad_month_day(tirana, start):
    with pytest.raises(ConfigError, match=r"tirana-2023-07.*MM-DD") as info:
        tirana.select(start, 24)
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize("hours", [0, -5, float("nan"), "two"])
def test_select_rejects_non_positive_hours(tirana, hours):
    with pytest.raises(ConfigError, match="hours must be a positive number"):
        tirana.select("07-15", hours)


# --- sampling -----------------------------------------------------------------------------


def test_sample_interpolates_stamps_and_interval_midpoints():
    weather = _weather(_hourly_frame([10.0, 20.0, 40.0], ghi=[0.0, 100.0, 300.0]))
    values = weather.sample(np.array([0.0, 1800.0, 3600.0, 5400.0, 7200.0]))
    # Linear interpolation of exact binary-representable values: exact to 1e-12.
    assert values["temp_out"] == pytest.approx([10.0, 15.0, 20.0, 30.0, 40.0], abs=1e-12)
    # GHI averages sit at midpoints -1800 s, 1800 s, 5400 s (0, 100, 300 W/m2); held after 5400.
    assert values["ghi"] == pytest.approx([50.0, 100.0, 200.0, 300.0, 300.0], abs=1e-12)
    assert values["dni"] == pytest.approx([25.0, 50.0, 100.0, 150.0, 150.0], abs=1e-12)
    assert values["hum_ratio_out"][1] == pytest.approx(0.009, abs=1e-15)
    assert set(values) == {"temp_out", "hum_ratio_out", "ghi", "dni", "dhi", "pressure"}


def test_sample_is_vectorised_over_many_points(tirana):
    seconds = np.linspace(0.0, tirana.duration, 17_280)
    values = tirana.sample(seconds)
    assert values["temp_out"].shape == (17_280,)
    assert (values["ghi"] >= 0.0).all()
    # At the stamps the temperature is the stored value (exact up to float rounding).
    at_stamps = tirana.sample(np.arange(193) * 900.0)["temp_out"]
    assert at_stamps == pytest.approx(tirana.data["temp_out"].to_numpy(), abs=1e-12)


@pytest.mark.parametrize("seconds", [-1.0, 48 * 3600.0 + 1.0])
def test_sample_outside_the_data_raises(tirana, seconds):
    with pytest.raises(WeatherError, match=r"\[0, 172800\] s"):
        tirana.sample(np.array([0.0, seconds]))


def test_times_are_calendar_times_from_start(tirana):
    times = tirana.times(np.array([0.0, 3600.0 * 12.75]))
    assert times[1] == pd.Timestamp("2023-07-15 12:45", tz="Europe/Tirane")
    assert times.tz is not None


# --- CSV reader and load_weather ----------------------------------------------------------


def test_csv_with_metadata_relative_humidity_and_defaults(tmp_path):
    text = (
        "# name: Zürich test\n# latitude: 47.4\n# longitude: 8.5\n# altitude: 400\n"
        "# timezone: Europe/Zurich\n# free comment without a key\n"
        "time,temp_out,rel_hum_out,ghi\n"
        "2023-07-15T00:00,20,50,0\n2023-07-15T01:00,19,60,0\n2023-07-15T02:00,18,70,5\n"
    )
    path = tmp_path / "zurich.csv"
    path.write_bytes(text.encode("latin-1"))  # not UTF-8: the fallback must decode it
    weather = read_csv(path)
    assert weather.name == "Zürich test"
    assert (weather.latitude, weather.longitude, weather.altitude) == (47.4, 8.5, 400.0)
    assert weather.start == pd.Timestamp("2023-07-15 00:00", tz="Europe/Zurich")
    pressure = psychro.pressure_at_altitude(400.0)
    assert weather.data["pressure"].to_numpy() == pytest.approx(pressure, rel=1e-12)
    expected = psychro.hum_ratio_from_rel_hum(19.0, 0.6, pressure)
    assert weather.data["hum_ratio_out"].iloc[1] == pytest.approx(expected, rel=1e-12)
    assert (weather.data["dni"] == 0.0).all()  # absent irradiance columns: no solar gains


def test_csv_defaults_and_offsets(tmp_path):
    path = _write_csv(
        tmp_path, "time,temp_out\n2023-07-15T00:00+02:00,25\n2023-07-14T23:00Z,24\n", "x.csv"
    )
    weather = read_csv(path)
    assert weather.name == "x"
    assert weather.start == pd.Timestamp("2023-07-14 22:00", tz="UTC")
    assert (weather.data["hum_ratio_out"] == 0.0105).all()
    assert weather.latitude == 41.33


def test_load_weather_by_name_and_by_path(tmp_path):
    assert load_weather("tirana-2023-07", start="07-16", hours=12).duration == 12 * 3600.0
    path = _write_csv(tmp_path, GOOD_CSV, "upper.CSV")
    assert len(load_weather(path).data) == 3


def test_load_weather_epw_period(shared_weather_dir):
    weather = load_weather(str(shared_weather_dir / "tokyo.epw"), start="07-15", hours=48)
    assert len(weather.data) == 49


def test_load_weather_rejects_an_unknown_spec():
    with pytest.raises(WeatherError, match=r"tirana-2023-07.*\.epw or \.csv"):
        load_weather("tirana")


# --- errors -------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["nowhere.epw", "nowhere.csv"])
def test_missing_file_raises_input_file_error(tmp_path, name):
    with pytest.raises(InputFileError, match=f"weather file not found: .*{name}") as info:
        load_weather(tmp_path / name)
    assert isinstance(info.value, OSError)


def _raises_weather_error(reader, path, pattern=""):
    with pytest.raises(WeatherError, match=pattern) as info:
        reader(path)
    assert isinstance(info.value, ValueError) and isinstance(info.value, HvaclabError)
    assert path.name in str(info.value)
    return str(info.value)


def test_garbage_file_is_not_an_epw(tmp_path):
    path = tmp_path / "garbage.epw"
    path.write_bytes(b"\x00\xff hello, world\nnot weather at all\n")
    _raises_weather_error(read_epw, path, "not an EPW file")


def test_truncated_epw_raises_weather_error(tmp_path, shared_weather_dir):
    lines = (shared_weather_dir / "chicago.epw").read_text().splitlines()
    path = tmp_path / "truncated.epw"
    path.write_text("\n".join([*lines[:20], "1986,1,1,13,0,?9?9,-3.0"]) + "\n")
    _raises_weather_error(read_epw, path, "data row 13 has 7 fields.*truncated")


def test_epw_with_a_bad_location_line(tmp_path, shared_weather_dir):
    lines = (shared_weather_dir / "chicago.epw").read_text().splitlines()
    path = tmp_path / "badloc.epw"
    path.write_text("\n".join(["LOCATION,Nowhere", *lines[1:30]]) + "\n")
    _raises_weather_error(read_epw, path, "not a readable EPW")


@pytest.mark.parametrize(
    ("text", "pattern"),
    [
        ("time,ghi\n2023-07-15T00:00,0\n2023-07-15T01:00,0\n", "missing required.*temp_out"),
        (
            "time,temp_out\n2023-07-15T01:00,25\n2023-07-15T00:00,24\n2023-07-15T02:00,23\n",
            "not strictly increasing",
        ),
        (
            "time,temp_out\n2023-07-15T00:00,25\n2023-07-15T00:00,24\n2023-07-15T01:00,23\n",
            "duplicated",
        ),
        (
            "time,temp_out\n2023-07-15T00:00,25\n2023-07-15T01:00,24\n2023-07-15T03:00,23\n",
            "gap.*2023-07-15 01:00",
        ),
        (
            "time,temp_out\n2023-07-15T00:00,25\n2023-07-15T01:00,\n",
            "temp_out', data row 2: empty",
        ),
        ("time,temp_out\n2023-07-15T00:00,25\n2023-07-15T01:00,hot\n", "data row 2: 'hot'"),
        (
            "time,temp_out\n2023-07-15T00:00,25\n2023-07-15T01:00,75\n",
            r"temp_out = 75.0 at 2023-07-15 01:00.*-60\.\.60",
        ),
        ("time,temp_out,wind\n2023-07-15T00:00,25,3\n", "unknown column.*'wind'.*allowed: time"),
        ("time,temp_out\nyesterday,25\n2023-07-15T01:00,24\n", "'time', data row 1: 'yesterday'"),
        ("time,temp_out,ghi\n2023-07-15T00:00,25,-3\n2023-07-15T01:00,24,0\n", "ghi = -3"),
        (
            "time,temp_out,hum_ratio_out\n2023-07-15T00:00,25,12\n2023-07-15T01:00,24,0.01\n",
            r"hum_ratio_out = 12.0 .*0\.\.0\.05",
        ),
        ("time,temp_out\n2023-07-15T00:00,25\n", "at least 2 time stamps"),
        ("# timezone: Mars/Olympus\n" + GOOD_CSV, "unknown timezone"),
        ("# colour: blue\n" + GOOD_CSV, "unknown key 'colour'"),
    ],
)
def test_bad_csv_raises_weather_error_naming_the_file(tmp_path, text, pattern):
    _raises_weather_error(read_csv, _write_csv(tmp_path, text, "bad.csv"), pattern)


def test_validate_rejects_nan_and_a_plain_index():
    frame = _hourly_frame([20.0, 21.0, 22.0])
    frame.iloc[1, 0] = np.nan
    with pytest.raises(WeatherError, match=r"frame\.csv: temp_out = nan at .* not a finite"):
        validate_weather_frame(frame, "frame.csv")
    with pytest.raises(WeatherError, match=r"frame\.csv: index must be a DatetimeIndex"):
        validate_weather_frame(_hourly_frame([20.0, 21.0]).reset_index(drop=True), "frame.csv")
    with pytest.raises(WeatherError, match="time zone"):
        validate_weather_frame(_hourly_frame([20.0, 21.0]).tz_localize(None), "frame.csv")


def test_weather_requires_all_six_columns():
    with pytest.raises(WeatherError, match=r"missing \['pressure'\]"):
        _weather(_hourly_frame([20.0, 21.0]).drop(columns="pressure"))


def test_default_profile_falls_steadily_from_one_peak_to_the_next_minimum():
    # The two design days are joined without a midnight step: from the 15th's maximum
    # (15:00) to the 16th's minimum (05:00) the temperature never rises (tolerance 1e-9 K
    # for round-off in the PCHIP evaluation).
    weather = load_weather("tirana-2023-07")
    temps = weather.data["temp_out"]
    falling = temps["2023-07-15 15:00":"2023-07-16 05:00"].to_numpy()
    assert np.all(np.diff(falling) <= 1e-9)
    assert falling[0] == pytest.approx(38.0, abs=1e-9)
    assert falling[-1] == pytest.approx(26.0, abs=1e-9)


@pytest.mark.parametrize("name", bundled_names())
def test_bundled_weather_is_never_supersaturated(name):
    # Every bundled dataset (the study's 48 h, the synthetic climates, the Tirana year):
    # outdoor air never holds more water than saturation at its dry bulb, so its dew point
    # never exceeds the dry bulb (the Tirana year's 17 July once had four hours at 24 °C dew
    # point in 19.7 °C air).
    assert "tirana-2023-07" in bundled_names() and "tirana-year" in bundled_names()
    data = load_weather(name).data
    temp, hum, pressure = (data[c].to_numpy() for c in ("temp_out", "hum_ratio_out", "pressure"))
    assert (hum > 0.0).all()
    assert (hum <= psychro.hum_ratio_sat(temp, pressure) * (1.0 + 1e-12)).all()
    assert (psychro.dew_point(hum, pressure) <= temp + 1e-9).all()
