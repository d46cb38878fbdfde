"""
Unit conversions and the one table of column units (the glossary's names).

Every module that converts between seconds and hours, joules and kilowatt-hours, or °C and K
takes the constant from here; ``docs/glossary.md`` lists every name of :data:`COLUMN_UNITS`
with the same unit (a test checks it).
"""

from __future__ import annotations

#: Seconds in an hour. [s/h]
SECONDS_PER_HOUR = 3600.0
#: Seconds in a day. [s/d]
SECONDS_PER_DAY = 86400.0
#: Joules in a kilowatt-hour. [J/kWh]
JOULES_PER_KWH = 3.6e6
#: Watts in a kilowatt. [W/kW]
WATTS_PER_KW = 1e3
#: Kelvin at 0 °C: BOPTEST exchanges temperatures in K, hvaclab works in °C. [K]
KELVIN = 273.15

#: Unit of every column of a plant time series and of every signal an identified model names.
COLUMN_UNITS: dict[str, str] = {
    "command": "-",
    "speed": "-",
    "speed_rps": "rps",
    "running": "-",
    "mode": "-",
    "defrost": "-",
    "temp_in": "°C",
    "temp_op": "°C",
    "temp_mass": "°C",
    "hum_ratio_in": "kg/kg",
    "rel_hum_in": "%",
    "temp_out": "°C",
    "hum_ratio_out": "kg/kg",
    "power_elec": "W",
    "power_comp": "W",
    "power_fans": "W",
    "power_fan_in": "W",
    "power_controls": "W",
    "power_crankcase": "W",
    "power_cool": "W",
    "power_heat": "W",
    "power_sens": "W",
    "power_lat": "W",
    "power_cond": "W",
    "power_defrost": "W",
    "power_house": "W",
    "power_solar": "W",
    "power_internal": "W",
    "cond_rate": "kg/s",
    "evap_rate": "kg/s",
    "drain_rate": "kg/s",
    "coil_water": "kg",
    "migrated": "-",
    "frost_mass": "kg",
    "frost_rate": "kg/s",
    "melt_rate": "kg/s",
    "cop": "-",
    "temp_evap": "°C",
    "temp_cond": "°C",
}
