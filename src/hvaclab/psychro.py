r"""
Psychrometrics of moist air: pure, vectorised functions.

All temperatures are in °C, pressures in Pa, humidity ratios in kg of water vapour per kg of
dry air, enthalpies in J per kg of dry air. Functions accept floats or numpy arrays.

References
----------
.. [1] ASHRAE Handbook - Fundamentals (2017), chapter 1, Psychrometrics: equations (3) to (6)
   (Hyland-Wexler saturation pressure), (20) (humidity ratio), (32) (enthalpy).
"""

from __future__ import annotations

import numpy as np

#: Ratio of the molar masses of water vapour and dry air. [-]
MOLAR_MASS_RATIO = 0.621945
#: Specific heat of dry air at constant pressure. [J/(kg K)]
CP_DRY_AIR = 1006.0
#: Specific heat of water vapour at constant pressure. [J/(kg K)]
CP_VAPOUR = 1860.0
#: Latent heat of vaporisation of water at 0 °C. [J/kg]
H_FG_0 = 2.501e6
#: Latent heat of condensation of water at typical coil conditions (about 10 °C). [J/kg]
H_FG_COIL = 2.477e6
#: Latent heat of fusion of water at 0 °C (frost melting). [J/kg]
L_FUSION = 333.55e3
#: Specific gas constant of dry air. [J/(kg K)]
R_DRY_AIR = 287.042
#: Standard atmospheric pressure at sea level. [Pa]
P_STANDARD = 101325.0
#: Offset between the Celsius and the Kelvin scale. [K]
ZERO_CELSIUS = 273.15


def pressure_at_altitude(altitude):
    r"""
    Standard-atmosphere barometric pressure at an altitude.

    Parameters
    ----------
    altitude : float or array
        Height above sea level. [m]

    Returns
    -------
    float or array
        Pressure. [Pa]

    Notes
    -----
    :math:`p = 101325 (1 - 2.25577\cdot 10^{-5} z)^{5.2559}`, ASHRAE Fundamentals eq. (3).
    """
    return P_STANDARD * (1.0 - 2.25577e-5 * np.asarray(altitude, dtype=float)) ** 5.2559


def sat_vapour_pressure(temp, *, over_ice=True):
    """
    Saturation pressure of water vapour over liquid water (above 0 °C) or ice (below).

    Parameters
    ----------
    temp : float or array
        Temperature. [°C]
    over_ice : bool, default True
        Below 0 °C, saturation over ice; ``False`` gives saturation over (supercooled) liquid
        water at every temperature, a smooth function (used for coil surfaces).

    Returns
    -------
    float or array
        Saturation pressure. [Pa]

    Notes
    -----
    Hyland-Wexler correlations as given in ASHRAE Fundamentals (2017) eqs. (5) and (6); valid
    from -100 °C to 200 °C.
    """
    t = np.asarray(temp, dtype=float)
    ln_p = _ln_sat_water(t)
    if over_ice:  # the ice correlation only where it applies (it is the costlier one)
        ice = t < 0.0
        if ice.ndim == 0:
            ln_p = _ln_sat_ice(t) if ice else ln_p
        elif ice.any():
            ln_p[ice] = _ln_sat_ice(t[ice])
    result = np.exp(ln_p)
    return result if result.ndim else float(result)


def _ln_sat_ice(temp):
    """Natural log of the saturation pressure over ice [ln Pa], Hyland-Wexler (ASHRAE eq. 5).

    The polynomial in Horner's form (a map's grid solve evaluates it millions of times).
    """
    t = np.asarray(temp, dtype=float) + ZERO_CELSIUS
    poly = 6.3925247 + t * (
        -9.677843e-3 + t * (6.2215701e-7 + t * (2.0747825e-9 - 9.484024e-13 * t))
    )
    return -5.6745359e3 / t + poly + 4.1635019 * np.log(t)


def _ln_sat_water(temp):
    """Natural log of the saturation pressure over liquid water [ln Pa] (ASHRAE eq. 6).

    The polynomial in Horner's form.
    """
    t = np.asarray(temp, dtype=float) + ZERO_CELSIUS
    poly = 1.3914993 + t * (-4.8640239e-2 + t * (4.1764768e-5 - 1.4452093e-8 * t))
    return -5.8002206e3 / t + poly + 6.5459673 * np.log(t)


def sat_water_and_slope(temp):
    """Saturation pressure over liquid water [Pa] and its log's derivative [1/K] (ASHRAE eq. 6).

    Both at once, for Newton iterations on saturated air (the analytic slope where a finite
    difference would cost a second evaluation).

    Parameters
    ----------
    temp : float or array
        Temperature. [°C]

    Returns
    -------
    p_sat, slope : float or array
        :func:`sat_vapour_pressure` over liquid water [Pa] and d ln(p_sat) / dT [1/K].
    """
    t = np.asarray(temp, dtype=float) + ZERO_CELSIUS
    inv = 1.0 / t
    poly = 1.3914993 + t * (-4.8640239e-2 + t * (4.1764768e-5 - 1.4452093e-8 * t))
    slope = -4.8640239e-2 + t * (2.0 * 4.1764768e-5 - 3.0 * 1.4452093e-8 * t)
    p_sat = np.exp(-5.8002206e3 * inv + poly + 6.5459673 * np.log(t))
    return p_sat, inv * (5.8002206e3 * inv + 6.5459673) + slope


def hum_ratio_from_vapour_pressure(vapour_pressure, pressure=P_STANDARD):
    """
    Humidity ratio from the partial pressure of water vapour.

    Parameters
    ----------
    vapour_pressure : float or array
        Partial pressure of water vapour. [Pa]
    pressure : float or array, default 101325
        Total pressure. [Pa]

    Returns
    -------
    float or array
        Humidity ratio. [kg/kg]
    """
    pw = np.asarray(vapour_pressure, dtype=float)
    return MOLAR_MASS_RATIO * pw / (np.asarray(pressure, dtype=float) - pw)


def vapour_pressure_from_hum_ratio(hum_ratio, pressure=P_STANDARD):
    """
    Partial pressure of water vapour from the humidity ratio.

    Parameters
    ----------
    hum_ratio : float or array
        Humidity ratio. [kg/kg]
    pressure : float or array, default 101325
        Total pressure. [Pa]

    Returns
    -------
    float or array
        Partial pressure of water vapour. [Pa]
    """
    w = np.asarray(hum_ratio, dtype=float)
    return np.asarray(pressure, dtype=float) * w / (MOLAR_MASS_RATIO + w)


def hum_ratio_sat(temp, pressure=P_STANDARD, *, over_ice=True):
    """
    Humidity ratio of saturated air.

    Parameters
    ----------
    temp : float or array
        Temperature. [°C]
    pressure : float or array, default 101325
        Total pressure. [Pa]
    over_ice : bool, default True
        See :func:`sat_vapour_pressure`.

    Returns
    -------
    float or array
        Saturation humidity ratio. [kg/kg]
    """
    return hum_ratio_from_vapour_pressure(sat_vapour_pressure(temp, over_ice=over_ice), pressure)


def hum_ratio_from_dew_point(temp_dew, pressure=P_STANDARD):
    """
    Humidity ratio from the dew-point temperature.

    Parameters
    ----------
    temp_dew : float or array
        Dew-point temperature. [°C]
    pressure : float or array, default 101325
        Total pressure. [Pa]

    Returns
    -------
    float or array
        Humidity ratio. [kg/kg]
    """
    return hum_ratio_sat(temp_dew, pressure)


def hum_ratio_from_rel_hum(temp, rel_hum, pressure=P_STANDARD):
    """
    Humidity ratio from dry-bulb temperature and relative humidity.

    Parameters
    ----------
    temp : float or array
        Dry-bulb temperature. [°C]
    rel_hum : float or array
        Relative humidity, as a fraction in [0, 1]. [-]
    pressure : float or array, default 101325
        Total pressure. [Pa]

    Returns
    -------
    float or array
        Humidity ratio. [kg/kg]
    """
    pw = np.asarray(rel_hum, dtype=float) * sat_vapour_pressure(temp)
    return hum_ratio_from_vapour_pressure(pw, pressure)


def rel_hum(temp, hum_ratio, pressure=P_STANDARD):
    """
    Relative humidity from dry-bulb temperature and humidity ratio.

    Parameters
    ----------
    temp : float or array
        Dry-bulb temperature. [°C]
    hum_ratio : float or array
        Humidity ratio. [kg/kg]
    pressure : float or array, default 101325
        Total pressure. [Pa]

    Returns
    -------
    float or array
        Relative humidity, as a fraction (1 = saturated). [-]
    """
    return vapour_pressure_from_hum_ratio(hum_ratio, pressure) / sat_vapour_pressure(temp)


def dew_point(hum_ratio, pressure=P_STANDARD):
    """
    Dew-point temperature from the humidity ratio.

    Parameters
    ----------
    hum_ratio : float or array
        Humidity ratio. [kg/kg]
    pressure : float or array, default 101325
        Total pressure. [Pa]

    Returns
    -------
    float or array
        Dew-point temperature. [°C]

    Notes
    -----
    Inverts :func:`sat_vapour_pressure` by Newton's method (five iterations from the Magnus
    estimate reach machine precision between -60 °C and 60 °C).
    """
    pw = np.maximum(vapour_pressure_from_hum_ratio(hum_ratio, pressure), 1e-3)
    ln_pw = np.log(pw)

    def invert(ln_p_sat):
        # Magnus first guess, then Newton with a central-difference slope.
        alpha = np.log(pw / 610.94)
        t = 243.04 * alpha / (17.625 - alpha)
        for _ in range(6):
            slope = (ln_p_sat(t + 1e-4) - ln_p_sat(t - 1e-4)) / 2e-4
            t = t - (ln_p_sat(t) - ln_pw) / slope
        return t

    # Above 0 °C the dew point (over water), below it the frost point (over ice), as
    # :func:`sat_vapour_pressure` defines saturation.
    dew = invert(_ln_sat_water)
    t = np.where(dew >= 0.0, dew, invert(_ln_sat_ice))
    return t if np.ndim(t) else float(t)


def enthalpy(temp, hum_ratio):
    """
    Specific enthalpy of moist air per kg of dry air.

    Parameters
    ----------
    temp : float or array
        Dry-bulb temperature. [°C]
    hum_ratio : float or array
        Humidity ratio. [kg/kg]

    Returns
    -------
    float or array
        Enthalpy, zero for dry air and liquid water at 0 °C. [J/kg]

    Notes
    -----
    :math:`h = c_{p,a} T + W (h_{fg,0} + c_{p,v} T)`, ASHRAE Fundamentals eq. (32).
    """
    t = np.asarray(temp, dtype=float)
    w = np.asarray(hum_ratio, dtype=float)
    result = CP_DRY_AIR * t + w * (H_FG_0 + CP_VAPOUR * t)
    return result if result.ndim else float(result)


def density_dry_air(temp, hum_ratio, pressure=P_STANDARD):
    """
    Mass of dry air per unit volume of moist air.

    Parameters
    ----------
    temp : float or array
        Dry-bulb temperature. [°C]
    hum_ratio : float or array
        Humidity ratio. [kg/kg]
    pressure : float or array, default 101325
        Total pressure. [Pa]

    Returns
    -------
    float or array
        Dry-air density. [kg/m3]
    """
    t = np.asarray(temp, dtype=float) + ZERO_CELSIUS
    pw = vapour_pressure_from_hum_ratio(hum_ratio, pressure)
    return (np.asarray(pressure, dtype=float) - pw) / (R_DRY_AIR * t)
