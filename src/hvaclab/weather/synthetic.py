"""
Synthetic design-day profiles for climates other than the study's.

They are built like the bundled ``tirana-2023-07``, so a sweep can compare controllers across
climates without data files.

Each profile is two consecutive ASHRAE-shaped design days (15-16 July 2023, local time,
15-minute stamps, 48 h) at a real site: the temperature from
:func:`~hvaclab.weather.profiles.design_day_temperatures` through a monotone cubic, a clear sky
from pvlib's Ineichen model, a constant humidity ratio and the standard-atmosphere pressure at
the site's altitude. They are RECONSTRUCTIONS, not observations: the maxima, ranges and
humidities below are round values representative of each climate's hot summer days (of the
order of the ASHRAE 0.4 % cooling design conditions at those sites), chosen for hvaclab, not
copied from the Handbook's tables.

===================  ==============================  ========  =======  ==========  =========
name                 site                            T_max     range    humidity    turbidity
                                                     [°C]      [K]      [g/kg]      [-]
===================  ==============================  ========  =======  ==========  =========
``hot-dry``          Phoenix, Arizona (33.43 N,      42 / 43   14       6.5         3.0
                     112.01 W, 337 m)
``hot-humid``        Miami, Florida (25.79 N,        33 / 34   7        19.0        4.5
                     80.29 W, 2 m)
``temperate``        Mannheim, Germany (49.51 N,     30 / 32   12       9.5         3.5
                     8.55 E, 96 m)
===================  ==============================  ========  =======  ==========  =========

(T_max of 15 and 16 July; the Tirana profile for comparison: 38 / 40 °C, 14 K, 10.5 g/kg, 3.5.)

>>> from hvaclab.weather.synthetic import synthetic_profile
>>> synthetic_profile("hot-dry").name
'hot-dry'
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd
from pvlib.location import Location
from scipy.interpolate import PchipInterpolator

from hvaclab import psychro
from hvaclab.errors import WeatherError
from hvaclab.weather.core import Weather
from hvaclab.weather.profiles import (
    PROFILE_SPACING,
    clear_sky_interval_irradiance,
    design_day_temperatures,
)

#: First day of every synthetic profile (the study's dates, so solar geometry is comparable).
PROFILE_START = "2023-07-15"


@dataclass(frozen=True)
class DesignDayClimate:
    """The documented settings of one synthetic profile."""

    name: str
    """Profile name, e.g. ``"hot-dry"``."""
    site: str
    """The site the values represent."""
    latitude: float
    """Latitude, positive north. [deg]"""
    longitude: float
    """Longitude, positive east. [deg]"""
    altitude: float
    """Height above sea level. [m]"""
    timezone: str
    """IANA time zone of the stamps."""
    temp_max: tuple[float, ...]
    """Daily maximum of each day, in order. [°C]"""
    daily_range: float
    """Daily range of every day. [K]"""
    hum_ratio: float
    """Outdoor humidity ratio, held constant. [kg/kg]"""
    linke_turbidity: float
    """Linke turbidity of the clear sky. [-]"""


#: The synthetic climates by name (see the module docstring for the table).
CLIMATES: dict[str, DesignDayClimate] = {
    c.name: c
    for c in (
        DesignDayClimate(
            name="hot-dry",
            site="Phoenix, Arizona",
            latitude=33.43,
            longitude=-112.01,
            altitude=337.0,
            timezone="America/Phoenix",
            temp_max=(42.0, 43.0),
            daily_range=14.0,
            hum_ratio=0.0065,
            linke_turbidity=3.0,
        ),
        DesignDayClimate(
            name="hot-humid",
            site="Miami, Florida",
            latitude=25.79,
            longitude=-80.29,
            altitude=2.0,
            timezone="America/New_York",
            temp_max=(33.0, 34.0),
            daily_range=7.0,
            hum_ratio=0.019,
            linke_turbidity=4.5,
        ),
        DesignDayClimate(
            name="temperate",
            site="Mannheim, Germany",
            latitude=49.51,
            longitude=8.55,
            altitude=96.0,
            timezone="Europe/Berlin",
            temp_max=(30.0, 32.0),
            daily_range=12.0,
            hum_ratio=0.0095,
            linke_turbidity=3.5,
        ),
    )
}


def synthetic_names() -> tuple[str, ...]:
    """Names accepted by :func:`synthetic_profile`."""
    return tuple(CLIMATES)


def design_day_profile(climate: DesignDayClimate) -> Weather:
    """
    Build the design-day weather of a climate.

    Parameters
    ----------
    climate : DesignDayClimate
        Site, daily maxima [°C], daily range [K], humidity ratio [kg/kg], turbidity [-].

    Returns
    -------
    Weather
        ``24 n`` hours from :data:`PROFILE_START` 00:00 local time at 15-minute stamps.

    Notes
    -----
    The same construction as :func:`~hvaclab.weather.tirana_2023_07`: hourly design-day
    temperatures joined continuously across midnight and interpolated with PCHIP; Ineichen
    clear-sky irradiance as interval averages; constant humidity ratio; standard-atmosphere
    pressure at the site's altitude.
    """
    n_days = len(climate.temp_max)
    hourly = pd.date_range(PROFILE_START, periods=24 * n_days + 1, freq="h", tz=climate.timezone)
    stamps = pd.date_range(hourly[0], hourly[-1], freq=pd.Timedelta(seconds=PROFILE_SPACING))
    temps = design_day_temperatures(climate.temp_max, climate.daily_range)
    curve = PchipInterpolator((hourly - hourly[0]).total_seconds(), temps)
    site = Location(
        climate.latitude, climate.longitude, tz=climate.timezone, altitude=climate.altitude
    )
    data = clear_sky_interval_irradiance(stamps, site, climate.linke_turbidity)
    data.insert(0, "temp_out", curve((stamps - stamps[0]).total_seconds()))
    data.insert(1, "hum_ratio_out", climate.hum_ratio)
    data["pressure"] = float(psychro.pressure_at_altitude(climate.altitude))
    maxima = "/".join(f"{t:g}" for t in climate.temp_max)
    return Weather(
        data=data.rename_axis("time"),
        name=climate.name,
        latitude=climate.latitude,
        longitude=climate.longitude,
        altitude=climate.altitude,
        source=(
            f"synthetic: ASHRAE design days for {climate.site} (T_max {maxima} °C, range "
            f"{climate.daily_range:g} K, {1e3 * climate.hum_ratio:g} g/kg), clear sky"
        ),
    )


def synthetic_profile(name: str) -> Weather:
    """
    A synthetic design-day profile by name.

    Parameters
    ----------
    name : str
        One of :func:`synthetic_names` (``hot-dry``, ``hot-humid``, ``temperate``).

    Returns
    -------
    Weather

    Raises
    ------
    WeatherError
        If the name is unknown.
    """
    climate = CLIMATES.get(name)
    if climate is None:
        raise WeatherError(
            f"unknown synthetic profile {name!r}; expected one of {', '.join(CLIMATES)}"
        )
    return design_day_profile(climate)
