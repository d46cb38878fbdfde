"""The synthetic Tirana year and the service's year of weather from an EPW."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from hvaclab import psychro
from hvaclab.errors import ConfigError
from hvaclab.weather import tirana_2023_07
from hvaclab.weather.profiles import design_day_temperatures
from hvaclab.weather.tirana_year import (
    DEW_POINT_DEPRESSION,
    SPLICE_BLEND_HOURS,
    SUNSHINE_HOURS,
    TEMP_MAX_NORMALS,
    TEMP_MIN_NORMALS,
    day_length,
    joined_design_days,
    tirana_year,
)


@pytest.fixture(scope="module")
def year():
    return tirana_year()


def test_joined_design_days_is_the_design_day_with_a_constant_range():
    maxima = [31.0, 38.0, 40.0, 33.0]
    got = joined_design_days(maxima, [t - 14.0 for t in maxima])
    assert np.abs(got - design_day_temperatures(maxima, 14.0)).max() < 1e-12  # same formula
    with pytest.raises(ConfigError):
        joined_design_days([30.0, 31.0], [20.0])


def test_the_year_is_whole_deterministic_and_seeded(year):
    assert year.duration == 365 * 86400.0 and year.spacing == 900.0
    assert year.start.month == 1 and year.start.day == 1 and year.start.hour == 0
    again = tirana_year()
    assert year.data.equals(again.data)  # the same seed: the same values
    other = tirana_year(seed=1)
    assert not year.data["temp_out"].equals(other.data["temp_out"])
    with pytest.raises(ConfigError, match="seed"):
        tirana_year(seed=-1)


def test_the_study_days_are_the_study_profile(year):
    study = tirana_2023_07().data
    part = year.data.loc[study.index]
    for column in study.columns:
        assert np.array_equal(part[column].to_numpy(), study[column].to_numpy())


def test_humidity_is_continuous_across_midnights_and_the_splice(year):
    hum = year.data["hum_ratio_out"]
    # Consecutive 15-minute stamps: the dew point moves linearly between the days' minima and
    # blends into the study's 10.5 g/kg, so no step exceeds 0.2 g/kg (the splice's step was
    # 8.6 g/kg, the midnights' up to several g/kg).
    assert np.abs(np.diff(hum.to_numpy())).max() < 0.2e-3
    study = tirana_2023_07().data
    for edge, side in ((study.index[0], -1), (study.index[-1], 1)):
        far = edge + side * pd.Timedelta(hours=SPLICE_BLEND_HOURS + 1)
        # Beyond the blend the synthetic humidity again: its dew point (the day's minimum less
        # the depression, interpolated) is not the study's.
        assert abs(hum.loc[far] - study["hum_ratio_out"].iloc[0]) > 0.5e-3
    dew = psychro.dew_point(hum.loc["2023-07-18 05:00"], year.data["pressure"].iloc[0])
    t_min = year.data["temp_out"].loc["2023-07-18 04:00":"2023-07-18 06:00"].min()
    assert dew == pytest.approx(t_min - DEW_POINT_DEPRESSION, abs=0.05)


def test_monthly_means_follow_the_normals(year):
    monthly = year.data["temp_out"].resample("MS").agg(["max", "min"]).iloc[:12]
    daily = year.data["temp_out"].resample("D").agg(["max", "min"])
    by_month = daily.groupby(daily.index.month).mean()
    # Daily extremes averaged per month are the normals plus a zero-mean AR(1) anomaly of
    # 2 K: the monthly mean of ~30 correlated anomalies stays within about 2 K.
    assert np.abs(by_month["max"].to_numpy() - TEMP_MAX_NORMALS).max() < 2.5
    assert np.abs(by_month["min"].to_numpy() - TEMP_MIN_NORMALS).max() < 2.5
    assert monthly["max"].idxmax().month in (7, 8)  # the hottest stamp in summer


def test_solar_is_thinned_by_the_sunshine_and_never_negative(year):
    data = year.data
    for column in ("ghi", "dni", "dhi"):
        assert (data[column] >= 0.0).all()
    # Winter is cloudier than summer: sunshine over day length 0.3 in December, 0.77 in July.
    ratios = np.asarray(SUNSHINE_HOURS) / np.array(
        [day_length(np.arange(d0, d0 + n) + 1.0, 41.33).sum() for d0, n in
         zip(np.cumsum([0, 31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30]),
             [31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31], strict=True)]
    )  # fmt: skip
    assert ratios[11] < 0.4 < 0.7 < ratios[6] < 0.95
    # Geometric day length at the solstices, from the declination +-23.44 deg in closed form
    # (no refraction; FAO-56's declination formula is within 0.05 h of it).
    omega = np.degrees(np.arccos(-np.tan(np.radians(41.33)) * np.tan(np.radians(23.44))))
    assert day_length(np.array([172.0]), 41.33)[0] == pytest.approx(omega / 7.5, abs=0.05)
    assert day_length(np.array([355.0]), 41.33)[0] == pytest.approx(24 - omega / 7.5, abs=0.05)


def test_an_epw_year_serves_its_own_periods(shared_weather_dir):
    pytest.importorskip("fastapi")
    from hvaclab.interfaces.boptest.data import TestCaseData

    data = TestCaseData(str(shared_weather_dir / "chicago.epw"))
    assert data.weather.start.month == 1 and data.weather.start.hour == 0  # from 1 Jan 00:00
    assert data.duration == 365 * 86400.0
    assert {"study_48h", "peak_cool_day", "typical_cool_day"} <= set(data.periods)
    peak, typical = data.periods["peak_cool_day"], data.periods["typical_cool_day"]
    load = data.cooling_load()
    day = (data.stamps // 86400).astype(int)
    centre = int((peak.start + 7 * 86400) // 86400)
    assert load[day == centre].max() == pytest.approx(load[(day >= 14) & (day <= 358)].max())
    assert typical.end - typical.start == 14 * 86400 and typical.warmup == 7 * 86400
