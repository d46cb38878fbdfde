"""
The point vocabulary of ``residential_cooling``: its name, inputs, measurements and forecasts.

BOPTEST's names and metadata keys for the test case's points, and hvaclab's quantities as those
points.

BOPTEST's units on the wire: temperatures in K, powers in W; hvaclab's inside: °C.
"""

from __future__ import annotations

from hvaclab.units import KELVIN

#: Test case name, as in ``POST /testcases/residential_cooling/select``.
TESTCASE_NAME = "residential_cooling"
#: Names a client may select the case by besides :data:`TESTCASE_NAME`: BOPTEST's heat pump
#: case, whose clients (BOPTEST-Gym's examples select it by default) then drive this case by
#: its point names (:data:`INPUT_ALIASES`); ``/name`` still answers :data:`TESTCASE_NAME`.
TESTCASE_ALIASES = ("bestest_hydronic_heat_pump",)
#: The command input and its activation (BOPTEST's overwrite block ``oveSpeed``).
INPUT_U = "oveSpeed_u"
INPUT_ACTIVATE = "oveSpeed_activate"
#: Range of the command input. [1]
U_MIN, U_MAX = 0.0, 1.0
#: The same input under the name of BOPTEST's heat pump case (``bestest_hydronic_heat_pump``'s
#: ``oveHeaPumY``, "heat pump modulating signal for compressor speed between 0 (not working)
#: and 1 (working at maximum capacity)"; its ``models/wrapped.mo``): a client written for that
#: case drives the unit unmodified, heating or cooling.
HEAT_PUMP_U = "oveHeaPumY_u"
HEAT_PUMP_ACTIVATE = "oveHeaPumY_activate"
#: Each alias and the input it stands for.
INPUT_ALIASES = {HEAT_PUMP_U: INPUT_U, HEAT_PUMP_ACTIVATE: INPUT_ACTIVATE}

#: ``GET /inputs``: name -> Unit, Description, Minimum, Maximum (BOPTEST's metadata keys).
INPUTS = {
    INPUT_U: {
        "Unit": "1",
        "Description": (
            "Compressor speed command: below 0.115 off, 0.115 to 0.23 minimum speed "
            "(30 rps), 0.23 to 1 linear onto 30 to 120 rps"
        ),
        "Minimum": U_MIN,
        "Maximum": U_MAX,
    },
    INPUT_ACTIVATE: {
        "Unit": None,
        "Description": f"Activation of {INPUT_U} (1: override the baseline controller)",
        "Minimum": None,
        "Maximum": None,
    },
    HEAT_PUMP_U: {
        "Unit": "1",
        "Description": (
            f"Heat pump modulating signal for compressor speed (BOPTEST's heat pump name; the "
            f"same input as {INPUT_U})"
        ),
        "Minimum": U_MIN,
        "Maximum": U_MAX,
    },
    HEAT_PUMP_ACTIVATE: {
        "Unit": None,
        "Description": f"Activation of {HEAT_PUMP_U} (the same flag as {INPUT_ACTIVATE})",
        "Minimum": None,
        "Maximum": None,
    },
}


def _meta(unit: str, description: str) -> dict:
    return {"Unit": unit, "Description": description, "Minimum": None, "Maximum": None}


#: ``GET /measurements``. Powers and states follow :meth:`~hvaclab.plant.plant.Plant.observe`.
MEASUREMENTS = {
    "reaTZon_y": _meta("K", "Zone (indoor) air temperature"),
    "reaXZon_y": _meta("kg/kg", "Zone air humidity ratio"),
    "reaTOut_y": _meta("K", "Outdoor dry-bulb temperature"),
    "weaSta_reaWeaTDryBul_y": _meta("K", "Outdoor dry-bulb temperature (BOPTEST's name)"),
    "reaPEle_y": _meta("W", "Electrical power of the unit, average over the last plant step"),
    "reaSpe_y": _meta("1", "Actual compressor speed in command units (0.23 = 30 rps, 1 = 120)"),
    "reaCom_y": _meta("1", "Compressor command applied (override or baseline)"),
    "reaOn_y": _meta("1", "Compressor running (1) or stopped (0)"),
    "reaPHeaPum_y": _meta(
        "W", "Heat pump electrical power (BOPTEST's heat pump name of reaPEle_y)"
    ),
    "reaHeaPumY_y": _meta(
        "1", "Heat pump modulating signal applied (BOPTEST's heat pump name of reaCom_y)"
    ),
}

#: ``GET /forecast_points`` (BOPTEST's names, ``docs/design/source/tables``).
FORECAST_POINTS = {
    "TDryBul": {"Unit": "K", "Description": "Outdoor dry-bulb temperature"},
    "HGloHor": {"Unit": "W/m2", "Description": "Global horizontal irradiance"},
    "HDirNor": {"Unit": "W/m2", "Description": "Direct normal irradiance"},
    "HDifHor": {"Unit": "W/m2", "Description": "Diffuse horizontal irradiance"},
    "LowerSetp[1]": {"Unit": "K", "Description": "Lower comfort bound of the zone"},
    "UpperSetp[1]": {"Unit": "K", "Description": "Upper comfort bound of the zone"},
    "LowerSetp": {"Unit": "K", "Description": "Lower comfort bound (alias of LowerSetp[1])"},
    "UpperSetp": {"Unit": "K", "Description": "Upper comfort bound (alias of UpperSetp[1])"},
    "PriceElectricPowerConstant": {
        "Unit": "EUR/kWh",
        "Description": "Completely constant electricity price",
    },
    "PriceElectricPowerDynamic": {
        "Unit": "EUR/kWh",
        "Description": "Electricity price for a day/night tariff",
    },
    "PriceElectricPowerHighlyDynamic": {
        "Unit": "EUR/kWh",
        "Description": "Spot-like electricity price (synthetic)",
    },
    "EmissionsElectricPower": {
        "Unit": "kgCO2/kWh",
        "Description": "Kilograms of carbon dioxide to produce 1 kWh of electricity",
    },
}
#: The forecast point of each ``electricity_price`` scenario.
PRICE_POINTS = {
    "constant": "PriceElectricPowerConstant",
    "dynamic": "PriceElectricPowerDynamic",
    "highly_dynamic": "PriceElectricPowerHighlyDynamic",
}


def measurement_points(values: dict) -> dict:
    """
    BOPTEST's measurements and inputs from hvaclab's quantities (numbers or arrays alike).

    Parameters
    ----------
    values : dict
        ``temp_in`` [°C], ``hum_ratio_in`` [kg/kg], ``temp_out`` [°C], ``power_elec`` [W],
        ``speed`` [-], ``command`` [-] (the command the unit got: the override or the
        baseline's), ``running`` (1 or 0) and ``activate`` (the override's flag, 1 or 0).

    Returns
    -------
    dict
        Every name of :data:`MEASUREMENTS` and :data:`INPUTS`; temperatures in K. ``oveSpeed_u``
        is what the overwrite block passes on: the override, or the baseline's command.
    """
    temp_out = values["temp_out"] + KELVIN
    return {
        "reaTZon_y": values["temp_in"] + KELVIN,
        "reaXZon_y": values["hum_ratio_in"],
        "reaTOut_y": temp_out,
        "weaSta_reaWeaTDryBul_y": temp_out,
        "reaPEle_y": values["power_elec"],
        "reaSpe_y": values["speed"],
        "reaCom_y": values["command"],
        "reaOn_y": values["running"],
        "reaPHeaPum_y": values["power_elec"],
        "reaHeaPumY_y": values["command"],
        INPUT_U: values["command"],
        INPUT_ACTIVATE: values["activate"],
        HEAT_PUMP_U: values["command"],
        HEAT_PUMP_ACTIVATE: values["activate"],
    }
