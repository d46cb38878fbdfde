"""
A synthetic year of Tirana weather (2023, 15-minute stamps).

The default boundary of the BOPTEST-compatible service's year-long test case
``residential_cooling``.

It is a RECONSTRUCTION, not observed data: monthly climate normals joined with ASHRAE
design-day shapes, a clear sky thinned by a seeded daily cloudiness, and, on 15-16 July, the
study's 48 h profile (:func:`~hvaclab.weather.tirana_2023_07`) spliced in unchanged, so the
study period of the year is exactly the study's weather. The same ``seed`` gives the same
year, value for value.

Construction (each step's source in References):

1. **Daily extremes.** Monthly means of the daily maximum and minimum temperature of Tirana,
   1991-2020 [1]_ (December's maximum, missing there, from the Wetter.com table [2]_), placed
   at mid-month and interpolated linearly (periodically) to every day; plus one daily anomaly
   shared by maximum and minimum, a seeded AR(1) series with standard deviation
   :data:`ANOMALY_STD` and lag-one correlation :data:`ANOMALY_LAG1` (assumed: typical of
   day-to-day temperature persistence at mid latitudes; not fitted to Tirana data). The study
   days are fixed: maxima 38 °C on 14-15 July and 40 °C on 16 July, minima 24 °C on 15 July and
   26 °C on 16-17 July (the study profile's design days, REFERENCE section 1).
2. **Hourly shape.** ASHRAE's design-day fractions of the daily range [3]_, each day rising
   from its own minimum to its maximum and falling towards the next day's minimum
   (:func:`joined_design_days`, the construction of
   :func:`~hvaclab.weather.profiles.design_day_temperatures` with a range per day), hourly on
   the local clock, interpolated to the stamps with a monotone cubic (PCHIP).
3. **Solar.** pvlib's Ineichen clear sky [4]_ (Linke turbidity 3.5, as the study profile) as
   interval averages; each day's relative sunshine :math:`s = n/N` is drawn from a Beta
   distribution whose mean is the month's sunshine hours [2]_ over its astronomical day lengths
   (FAO-56 eq. 34 [5]_), concentration :data:`SUNSHINE_CONCENTRATION` (assumed). The global
   irradiance is the clear sky times the Angstrom-Prescott ratio
   :math:`(a_s + b_s s) / (a_s + b_s)` with FAO-56's :math:`a_s = 0.25, b_s = 0.50`
   (eq. 35-36 [5]_); the beam is the clear-sky beam times :math:`s`; the diffuse the remainder.
4. **Humidity.** Each day's dew point = its minimum temperature minus 2 K (FAO-56 Annex 6's
   estimate for sub-humid climates [5]_), placed at the hour of the minimum (05:00) and
   interpolated linearly between days, so it has no step at midnight. Where the air falls
   below that dew point (an evening falling towards a much cooler next day), the humidity
   ratio is capped at saturation: the excess condenses out as dew or fog, so the dew point
   never exceeds the dry bulb. Over :data:`SPLICE_BLEND_HOURS` on each side of the study's
   48 h, the humidity ratio is blended (raised cosine) into the study profile's constant
   10.5 g/kg, so the splice has no step (it had one of up to 8.6 g/kg). Pressure of the
   standard atmosphere at 110 m.

References
----------
.. [1] Climates to Travel, "Tirana climate: average temperatures (1991-2020)",
   https://www.climatestotravel.com/climate/albania/tirana.
.. [2] Wetter.com climate table for Tirana, as reproduced at
   http://www.liquisearch.com/tirana/climate (average highs, monthly sunshine hours).
.. [3] ASHRAE Handbook - Fundamentals (2017), chapter 14: fraction of the daily range by hour.
.. [4] P. Ineichen and R. Perez, Solar Energy 73 (2002) 151-157 (pvlib ``ineichen``).
.. [5] R. G. Allen, L. S. Pereira, D. Raes, M. Smith, "Crop evapotranspiration", FAO
   Irrigation and Drainage Paper 56 (1998): eq. 24 (declination), 25 (sunset hour angle), 34
   (day length), 35-36 (Angstrom), Annex 6 (dew point from the minimum temperature).

>>> from hvaclab.weather.tirana_year import tirana_year
>>> year = tirana_year()                                   # doctest: +SKIP
>>> year.duration / 86400                                  # doctest: +SKIP
365.0
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike
from pvlib.location import Location
from scipy.interpolate import PchipInterpolator

from hvaclab import psychro
from hvaclab.errors import ConfigError
from hvaclab.weather.core import Weather
from hvaclab.weather.profiles import (
    DESIGN_DAY_FRACTIONS,
    LINKE_TURBIDITY_SUMMER,
    PROFILE_SPACING,
    TIRANA_ALTITUDE,
    TIRANA_LATITUDE,
    TIRANA_LONGITUDE,
    TIRANA_TZ,
    clear_sky_interval_irradiance,
    tirana_2023_07,
)

#: Year of the synthetic data (the study's).
YEAR = 2023
#: Name of the synthetic year (``Weather.name``).
NAME = "tirana-2023-synthetic"
#: Monthly mean daily minimum and maximum temperature, January to December (the module's
#: reference [1]; December's maximum from its reference [2]). [°C]
TEMP_MIN_NORMALS = (1.7, 2.9, 5.6, 8.7, 12.7, 16.8, 18.6, 18.4, 15.0, 10.8, 7.0, 3.2)
TEMP_MAX_NORMALS = (12.5, 13.8, 17.0, 20.5, 24.8, 29.3, 32.0, 32.7, 28.1, 23.4, 18.3, 13.0)
#: Mean monthly sunshine hours, January to December (the module's reference [2]). [h]
SUNSHINE_HOURS = (
    127.1,
    124.3,
    158.1,
    204.0,
    266.6,
    297.0,
    353.4,
    328.6,
    264.0,
    217.0,
    126.0,
    86.8,
)
#: Standard deviation [K] and lag-one correlation [-] of the daily temperature anomaly.
ANOMALY_STD = 2.0
ANOMALY_LAG1 = 0.7
#: Concentration (alpha + beta) of the Beta distribution of a day's relative sunshine. [-]
SUNSHINE_CONCENTRATION = 4.0
#: FAO-56's Angstrom coefficients (eq. 35, where no calibration is available). [-]
ANGSTROM_A, ANGSTROM_B = 0.25, 0.50
#: Dew point below the daily minimum temperature (FAO-56 Annex 6). [K]
DEW_POINT_DEPRESSION = 2.0
#: Local hour of the design day's minimum temperature, where each day's dew point is placed. [h]
HOUR_OF_MINIMUM = 5.0
#: Length of the blend of the synthetic humidity into the study's at each end of its 48 h. [h]
SPLICE_BLEND_HOURS = 24.0
#: The study's days, fixed in the year: daily maxima [°C] by (month, day), and minima.
STUDY_TEMP_MAX = {(7, 14): 38.0, (7, 15): 38.0, (7, 16): 40.0}
STUDY_TEMP_MIN = {(7, 15): 24.0, (7, 16): 26.0, (7, 17): 26.0}


def joined_design_days(temp_max: ArrayLike, temp_min: ArrayLike) -> np.ndarray:
    r"""
    Hourly temperatures of consecutive ASHRAE design days with their own extremes.

    Parameters
    ----------
    temp_max, temp_min : array_like
        Daily maximum and minimum of each day, in order (same length). [°C]

    Returns
    -------
    ndarray
        ``24 n + 1`` values: 00:00 of the first day, then 01:00 ... 24:00 of each day. [°C]

    Notes
    -----
    With the design-day fractions :math:`f(h)` (minimum at 05:00, maximum at 14:00-15:00),
    day :math:`d` rises from its minimum to its maximum,
    :math:`T = T_{max,d} - f(h) (T_{max,d} - T_{min,d})` (05:00-15:00), falls after 15:00
    towards the next day's minimum, :math:`T = T_{max,d} - f(h) (T_{max,d} - T_{min,d+1})`,
    and before 05:00 follows the previous day's fall. The day before the first and after the
    last are taken equal to them. With :math:`T_{min} = T_{max} - DR` this is
    :func:`~hvaclab.weather.profiles.design_day_temperatures`.
    """
    t_max = np.atleast_1d(np.asarray(temp_max, dtype=float))
    t_min = np.atleast_1d(np.asarray(temp_min, dtype=float))
    if t_max.shape != t_min.shape or t_max.ndim != 1 or t_max.size == 0:
        raise ConfigError("temp_max and temp_min must be two non-empty series of equal length")
    f = DESIGN_DAY_FRACTIONS
    hours = np.arange(1, 25)
    max_pad = np.concatenate([t_max[:1], t_max, t_max[-1:]])
    min_pad = np.concatenate([t_min[:1], t_min, t_min[-1:]])
    values = [max_pad[0] - f[-1] * (max_pad[0] - min_pad[1])]
    for d in range(1, t_max.size + 1):
        early = max_pad[d - 1] - f * (max_pad[d - 1] - min_pad[d])
        rising = max_pad[d] - f * (max_pad[d] - min_pad[d])
        late = max_pad[d] - f * (max_pad[d] - min_pad[d + 1])
        values.extend(np.where(hours < 5, early, np.where(hours <= 15, rising, late)))
    return np.asarray(values)


def _mid_month_interpolation(values, day_of_year: np.ndarray, days_in_year: int) -> np.ndarray:
    """Monthly values placed at mid-month, interpolated linearly and periodically per day."""
    starts = pd.date_range(f"{YEAR}-01-01", periods=12, freq="MS")
    lengths = starts.days_in_month.to_numpy()
    centres = (starts.day_of_year.to_numpy() - 1) + 0.5 * lengths
    x = np.concatenate([centres - days_in_year, centres, centres + days_in_year])
    y = np.tile(np.asarray(values, dtype=float), 3)
    return np.interp(day_of_year + 0.5, x, y)


def _blend_into(values: np.ndarray, stamps: pd.DatetimeIndex, inner: pd.Series) -> np.ndarray:
    """
    ``values`` blended into ``inner``'s edge values near ``inner``'s period.

    A raised cosine over :data:`SPLICE_BLEND_HOURS` on each side: at the edge of ``inner`` the
    result is its first (or last) value, :data:`SPLICE_BLEND_HOURS` away it is ``values``.
    Inside ``inner``'s period it is left as is (the caller overwrites it).
    """
    out = np.asarray(values, dtype=float).copy()
    width = SPLICE_BLEND_HOURS * 3600.0
    before = np.asarray((inner.index[0] - stamps).total_seconds(), dtype=float)
    after = np.asarray((stamps - inner.index[-1]).total_seconds(), dtype=float)
    for distance, edge in ((before, float(inner.iloc[0])), (after, float(inner.iloc[-1]))):
        near = (distance > 0.0) & (distance < width)
        weight = 0.5 * (1.0 + np.cos(np.pi * distance[near] / width))  # 1 at the edge, 0 away
        out[near] = weight * edge + (1.0 - weight) * out[near]
    return out


def day_length(day_of_year: np.ndarray, latitude: float) -> np.ndarray:
    """
    Astronomical day length (FAO-56 eq. 24, 25, 34).

    Parameters
    ----------
    day_of_year : array
        1 for 1 January. [-]
    latitude : float
        [deg]

    Returns
    -------
    ndarray
        [h]
    """
    phi = np.radians(latitude)
    declination = 0.409 * np.sin(2.0 * np.pi * np.asarray(day_of_year) / 365.0 - 1.39)
    omega = np.arccos(np.clip(-np.tan(phi) * np.tan(declination), -1.0, 1.0))
    return 24.0 / np.pi * omega


def tirana_year(seed: int = 0) -> Weather:
    """
    The synthetic Tirana year 2023 (see the module docstring for its construction).

    Parameters
    ----------
    seed : int, default 0
        Seed of the temperature anomalies and the daily sunshine.

    Returns
    -------
    Weather
        Named :data:`NAME`, 15-minute stamps from 1 January 2023 00:00 to 1 January 2024
        00:00 local time (Europe/Tirane), 35 041 stamps; 15-16 July equal
        :func:`~hvaclab.weather.tirana_2023_07` stamp for stamp.

    Raises
    ------
    ConfigError
        If ``seed`` is not a non-negative integer.
    """
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ConfigError(f"seed = {seed!r} must be a non-negative integer")
    rng = np.random.default_rng(int(seed))
    days = pd.date_range(f"{YEAR}-01-01", f"{YEAR}-12-31", freq="D")
    n_days = len(days)
    doy = np.arange(n_days, dtype=float)
    # 1. Daily extremes: normals plus a shared AR(1) anomaly; the study days fixed.
    shocks = rng.standard_normal(n_days) * ANOMALY_STD * np.sqrt(1.0 - ANOMALY_LAG1**2)
    anomaly = np.empty(n_days)
    anomaly[0] = rng.standard_normal() * ANOMALY_STD
    for d in range(1, n_days):
        anomaly[d] = ANOMALY_LAG1 * anomaly[d - 1] + shocks[d]
    t_max = _mid_month_interpolation(TEMP_MAX_NORMALS, doy, n_days) + anomaly
    t_min = _mid_month_interpolation(TEMP_MIN_NORMALS, doy, n_days) + anomaly
    index_of = {(day.month, day.day): i for i, day in enumerate(days)}
    for key, value in STUDY_TEMP_MAX.items():
        t_max[index_of[key]] = value
    for key, value in STUDY_TEMP_MIN.items():
        t_min[index_of[key]] = value
    # 2. Hourly design-day shape on the local clock, PCHIP to the stamps.
    hourly = joined_design_days(t_max, t_min)
    hourly_clock = np.arange(hourly.size) * 3600.0  # local clock seconds from 1 Jan 00:00
    stamps = pd.date_range(
        pd.Timestamp(f"{YEAR}-01-01").tz_localize(TIRANA_TZ),
        pd.Timestamp(f"{YEAR + 1}-01-01").tz_localize(TIRANA_TZ),
        freq=pd.Timedelta(seconds=PROFILE_SPACING),
    )
    local = stamps.tz_localize(None)
    clock = np.asarray((local - local[0]).total_seconds(), dtype=float)
    temp_out = PchipInterpolator(hourly_clock, hourly)(clock)
    # 3. Clear sky thinned by each day's relative sunshine.
    site = Location(TIRANA_LATITUDE, TIRANA_LONGITUDE, tz=TIRANA_TZ, altitude=TIRANA_ALTITUDE)
    sky = clear_sky_interval_irradiance(stamps, site, LINKE_TURBIDITY_SUMMER)
    lengths = day_length(doy + 1.0, TIRANA_LATITUDE)
    months = days.month.to_numpy() - 1
    possible = np.bincount(months, weights=lengths, minlength=12)
    ratio = np.clip(np.asarray(SUNSHINE_HOURS) / possible, 0.05, 0.95)[months]
    sunshine = rng.beta(ratio * SUNSHINE_CONCENTRATION, (1.0 - ratio) * SUNSHINE_CONCENTRATION)
    # Each stamp closes an interval: its day is the local date of the interval's midpoint.
    mid_local = (stamps - pd.Timedelta(seconds=PROFILE_SPACING / 2)).tz_localize(None)
    day_index = np.clip((mid_local.normalize() - local[0]).days.to_numpy(), 0, n_days - 1)
    s = sunshine[day_index]
    ghi_clear, dni_clear, dhi_clear = (sky[c].to_numpy() for c in ("ghi", "dni", "dhi"))
    ghi = ghi_clear * (ANGSTROM_A + ANGSTROM_B * s) / (ANGSTROM_A + ANGSTROM_B)
    beam_horizontal = s * np.maximum(ghi_clear - dhi_clear, 0.0)
    # 4. Humidity from the daily minimum, continuous in time; standard-atmosphere pressure.
    pressure = float(psychro.pressure_at_altitude(TIRANA_ALTITUDE))
    dew_clock = (np.arange(n_days) * 24.0 + HOUR_OF_MINIMUM) * 3600.0
    dew = np.interp(clock, dew_clock, t_min - DEW_POINT_DEPRESSION)
    study = tirana_2023_07().data
    hum_ratio = _blend_into(
        psychro.hum_ratio_from_dew_point(dew, pressure), stamps, study["hum_ratio_out"]
    )
    # Saturation caps it: air cooled below its dew point loses the excess as dew or fog.
    hum_ratio = np.minimum(hum_ratio, psychro.hum_ratio_sat(temp_out, pressure))
    data = pd.DataFrame(
        {
            "temp_out": temp_out,
            "hum_ratio_out": hum_ratio,
            "ghi": ghi,
            "dni": s * dni_clear,
            "dhi": np.maximum(ghi - beam_horizontal, 0.0),
            "pressure": pressure,
        },
        index=stamps.rename("time"),
    )
    # The study's 48 h, unchanged.
    data.loc[study.index, list(study.columns)] = study.to_numpy()
    return Weather(
        data=data,
        name=NAME,
        latitude=TIRANA_LATITUDE,
        longitude=TIRANA_LONGITUDE,
        altitude=TIRANA_ALTITUDE,
        source=(
            f"synthetic year (seed {seed}): Tirana 1991-2020 monthly normals on ASHRAE design "
            "days, clear sky with daily sunshine, the study's 15-16 July spliced in"
        ),
    )
