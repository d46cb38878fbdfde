"""
Bundled weather profiles, built from formulas so the package ships no data files.

References
----------
.. [1] ASHRAE Handbook - Fundamentals (2017), chapter 14, Climatic Design Information:
   fraction of the daily temperature range by hour for design days.
.. [2] P. Ineichen and R. Perez, "A new airmass independent formulation for the Linke
   turbidity coefficient", Solar Energy 73 (2002) 151-157 (the clear-sky model in pvlib).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike
from pvlib.location import Location
from scipy.interpolate import PchipInterpolator

from hvaclab import psychro
from hvaclab._compat import quiet_pvlib
from hvaclab.weather.core import Weather

#: ASHRAE design-day fraction of the daily range below the daily maximum, hours 1..24 [1]. [-]
DESIGN_DAY_FRACTIONS = np.array(
    [0.88, 0.92, 0.95, 0.98, 1.00, 0.98, 0.91, 0.74, 0.55, 0.38, 0.23, 0.13,
     0.05, 0.00, 0.00, 0.06, 0.14, 0.24, 0.39, 0.50, 0.59, 0.68, 0.75, 0.82]
)  # fmt: skip

#: Tirana, Albania: the study's site. [deg N], [deg E], [m]
TIRANA_LATITUDE, TIRANA_LONGITUDE, TIRANA_ALTITUDE = 41.33, 19.82, 110.0
TIRANA_TZ = "Europe/Tirane"
#: Linke turbidity for a hazy Mediterranean summer sky; passing it to pvlib also avoids pvlib's
#: monthly turbidity lookup table (an HDF5 file). [-]
LINKE_TURBIDITY_SUMMER = 3.5
#: Outdoor humidity ratio assumed when none is given: dew point about 14.6 °C at 110 m, typical
#: of Tirana's July afternoons (an assumption, not a measurement). [kg/kg]
HUM_RATIO_DEFAULT = 0.0105
#: The study's period: daily maxima on 15 and 16 July 2023 [°C] and the daily range [K].
TIRANA_2023_07_TEMP_MAX = (38.0, 40.0)
TIRANA_2023_07_DAILY_RANGE = 14.0
#: Spacing of the bundled profile's stamps. [s]
PROFILE_SPACING = 900.0


def design_day_temperatures(temp_max: ArrayLike, daily_range: float) -> np.ndarray:
    r"""
    Hourly dry-bulb temperatures of consecutive ASHRAE design days, joined continuously.

    Parameters
    ----------
    temp_max : array_like
        Daily maximum of each day, in order. [°C]
    daily_range : float
        Daily range (maximum minus minimum) of every day. [K]

    Returns
    -------
    ndarray
        ``24 n + 1`` values at 00:00 of the first day, then 01:00 ... 24:00 of each day. [°C]

    Notes
    -----
    One design day is :math:`T(h) = T_{max} - f(h)\,DR` with the fractions
    :data:`DESIGN_DAY_FRACTIONS` [1] (minimum at 05:00, maximum at 14:00-15:00). Stringing
    days with different maxima together that way would put a step at every midnight (from
    26.5 °C up to 27.7 °C between the study's two days). Instead, each day's rising branch
    (05:00 to 15:00) runs from its own minimum :math:`T_{max,d} - DR` to its maximum, and each
    falling branch (15:00 to 05:00 the next day) runs from the day's maximum to the next day's
    minimum with the same fractions:
    :math:`T = T_{max,d} - f(h)\,(T_{max,d} - T_{max,d+1} + DR)`. The days before the first and
    after the last are taken equal to them. Equal maxima give the plain design day.
    """
    temp_max = np.atleast_1d(np.asarray(temp_max, dtype=float))
    padded = np.concatenate([temp_max[:1], temp_max, temp_max[-1:]])
    f = DESIGN_DAY_FRACTIONS
    hours = np.arange(1, 25)
    values = [padded[0] - f[-1] * (padded[0] - padded[1] + daily_range)]  # 00:00, day 1
    for d in range(1, temp_max.size + 1):
        previous, today, following = padded[d - 1], padded[d], padded[d + 1]
        early = previous - f * (previous - today + daily_range)  # falling from yesterday
        rising = today - f * daily_range
        late = today - f * (today - following + daily_range)  # falling toward tomorrow
        values.extend(np.where(hours < 5, early, np.where(hours <= 15, rising, late)))
    return np.asarray(values)


def clear_sky_interval_irradiance(
    times: pd.DatetimeIndex, location: Location, linke_turbidity: float
) -> pd.DataFrame:
    """
    Clear-sky irradiance as averages over the intervals ending at `times`.

    Parameters
    ----------
    times : pandas.DatetimeIndex
        Regular, tz-aware stamps; each closes one averaging interval.
    location : pvlib.location.Location
        Site (latitude [deg], longitude [deg], altitude [m]).
    linke_turbidity : float
        Linke turbidity of the sky. [-]

    Returns
    -------
    pandas.DataFrame
        Columns ``ghi``, ``dni``, ``dhi`` indexed by `times`. [W/m2]

    Notes
    -----
    The interval average is approximated by the Ineichen-Perez clear sky [2] at the interval
    midpoint (stamp minus half the spacing), matching the EPW convention of :class:`Weather`.
    """
    half = (times[1] - times[0]) / 2
    with quiet_pvlib():
        sky = location.get_clearsky(
            times - half, model="ineichen", linke_turbidity=linke_turbidity
        )
    return sky[["ghi", "dni", "dhi"]].set_axis(times)


def tirana_2023_07() -> Weather:
    """
    The study's weather: Tirana, 15-16 July 2023, 48 h at 15-minute stamps.

    Returns
    -------
    Weather
        Named ``"tirana-2023-07"``, from 15 July 2023 00:00 to 17 July 00:00 local time
        (Europe/Tirane, CEST), 193 stamps.

    Notes
    -----
    This is a RECONSTRUCTION, not observed data. The study's outdoor profile is not in its text;
    what is known (hvaclab REFERENCE section 1) is the national forecast of 37-41 °C for that
    weekend, 40-41 °C reported in Tirana on the 16th and heat-wave nights of about 20-25 °C. The
    profile therefore takes the ASHRAE design-day shape [1] with daily maxima 38 °C (15th) and
    40 °C (16th) and a daily range of 14 K (minima 24 °C and 26 °C near 05:00):

    - temperature: hourly design-day points, joined continuously across midnight
      (:func:`design_day_temperatures`), interpolated with a monotone cubic (PCHIP), so it is
      smooth between hours and keeps the hourly extremes;
    - irradiance: pvlib's Ineichen clear sky with Linke turbidity 3.5 (hazy Mediterranean
      summer), as interval averages (:func:`clear_sky_interval_irradiance`); no clouds;
    - humidity ratio: constant 0.0105 kg/kg (dew point about 14.6 °C), an assumption typical of
      Tirana July afternoons;
    - pressure: standard atmosphere at 110 m (:func:`hvaclab.psychro.pressure_at_altitude`).
    """
    n_days = len(TIRANA_2023_07_TEMP_MAX)
    hourly = pd.date_range("2023-07-15", periods=24 * n_days + 1, freq="h", tz=TIRANA_TZ)
    stamps = pd.date_range(hourly[0], hourly[-1], freq=pd.Timedelta(seconds=PROFILE_SPACING))
    temps = design_day_temperatures(TIRANA_2023_07_TEMP_MAX, TIRANA_2023_07_DAILY_RANGE)
    curve = PchipInterpolator((hourly - hourly[0]).total_seconds(), temps)
    site = Location(TIRANA_LATITUDE, TIRANA_LONGITUDE, tz=TIRANA_TZ, altitude=TIRANA_ALTITUDE)
    data = clear_sky_interval_irradiance(stamps, site, LINKE_TURBIDITY_SUMMER)
    data.insert(0, "temp_out", curve((stamps - stamps[0]).total_seconds()))
    data.insert(1, "hum_ratio_out", HUM_RATIO_DEFAULT)
    data["pressure"] = float(psychro.pressure_at_altitude(TIRANA_ALTITUDE))
    return Weather(
        data=data.rename_axis("time"),
        name="tirana-2023-07",
        latitude=TIRANA_LATITUDE,
        longitude=TIRANA_LONGITUDE,
        altitude=TIRANA_ALTITUDE,
        source="reconstruction: ASHRAE design days (T_max 38/40 °C, range 14 K), clear sky",
    )


#: Bundled profiles by name; each value builds a fresh :class:`Weather`.
BUNDLED: dict[str, Callable[[], Weather]] = {"tirana-2023-07": tirana_2023_07}


def bundled_names() -> tuple[str, ...]:
    """Names accepted by :func:`hvaclab.weather.load_weather` besides file paths."""
    return tuple(sorted(BUNDLED))
